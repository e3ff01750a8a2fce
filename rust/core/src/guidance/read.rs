//! Reading the settings that come in kinds (a path, a segment, a law) with the path of every
//! error (`guidance.path.segments[1].radius`). serde's internally tagged enums buffer a map
//! before they know its kind, and a value read from that buffer no longer knows where it is; so
//! each map is read here key by key through the schema's deserializer into the fields of every
//! kind, then the fields of its `kind` are taken, its missing ones filled with their defaults
//! (defined here, and stated in the fields' docs) and any other refused as an unknown
//! parameter naming the kind's fields. A key given `None` is taken as not given (its default).

use super::los::{AlosSettings, IlosSettings, LawSettings, LosSettings};
use super::path::{
    AfterLast, PaperName, PathSettings, Segment, SegmentSettings, Speed, WaypointSettings,
    PAPER_SPEED, WAYPOINT_SPEED,
};
use serde::de::{self, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use std::fmt;

/// A struct `$raw` of the optional fields of every kind of a setting, read from a map key by
/// key: a key of no kind is kept (the first one) to be refused once the kind is known.
macro_rules! raw_settings {
    ($raw:ident, $kind:ty, { $($field:ident : $ty:ty),* $(,)? }) => {
        #[derive(Default)]
        struct $raw {
            kind: Option<$kind>,
            $($field: Option<$ty>,)*
            unknown: Option<String>,
        }

        impl<'de> Deserialize<'de> for $raw {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                struct V;
                impl<'de> Visitor<'de> for V {
                    type Value = $raw;
                    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                        f.write_str("a dict")
                    }
                    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<$raw, A::Error> {
                        let mut raw = $raw::default();
                        while let Some(key) = map.next_key::<String>()? {
                            match key.as_str() {
                                "kind" => raw.kind = Some(map.next_value()?),
                                $(stringify!($field) => raw.$field = map.next_value()?,)*
                                _ => {
                                    map.next_value::<IgnoredAny>()?;
                                    raw.unknown.get_or_insert(key);
                                }
                            }
                        }
                        Ok(raw)
                    }
                }
                d.deserialize_map(V)
            }
        }
    };
}

/// Refuses a field not of the kind (`given`: each field's name and whether it was given), or
/// the unknown key `unknown`, naming the kind's fields `allowed`.
fn only<E: de::Error>(
    given: &[(&'static str, bool)],
    unknown: Option<String>,
    allowed: &'static [&'static str],
) -> Result<(), E> {
    if let Some(key) = unknown {
        return Err(E::unknown_field(&key, allowed));
    }
    match given
        .iter()
        .find(|(name, is)| *is && !allowed.contains(name))
    {
        Some((name, _)) => Err(E::unknown_field(name, allowed)),
        None => Ok(()),
    }
}

fn need<T, E: de::Error>(value: Option<T>, field: &'static str) -> Result<T, E> {
    value.ok_or_else(|| E::missing_field(field))
}

// ---- paths ----

#[derive(Deserialize)]
#[serde(rename_all = "lowercase")]
enum PathKind {
    Waypoints,
    Segments,
}

raw_settings!(RawPath, PathKind, {
    waypoints: Vec<Exact<2>>,
    speed: Speed,
    switch_radius: f64,
    after_last: AfterLast,
    name: PaperName,
    start: Exact<3>,
    segments: Vec<Segment>,
});

const WAYPOINT_FIELDS: &[&str] = &["waypoints", "speed", "switch_radius", "after_last"];
const SEGMENT_FIELDS: &[&str] = &["name", "start", "segments", "speed", "after_last"];

impl<'de> Deserialize<'de> for PathSettings {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let raw = RawPath::deserialize(d)?;
        let given = [
            ("waypoints", raw.waypoints.is_some()),
            ("switch_radius", raw.switch_radius.is_some()),
            ("name", raw.name.is_some()),
            ("start", raw.start.is_some()),
            ("segments", raw.segments.is_some()),
        ];
        match need(raw.kind, "kind")? {
            PathKind::Waypoints => {
                only(&given, raw.unknown, WAYPOINT_FIELDS)?;
                Ok(PathSettings::Waypoints(WaypointSettings {
                    waypoints: need(raw.waypoints, "waypoints")?
                        .into_iter()
                        .map(|p| p.0)
                        .collect(),
                    speed: raw.speed.unwrap_or(Speed::One(WAYPOINT_SPEED)),
                    switch_radius: raw.switch_radius.unwrap_or(0.0),
                    after_last: raw.after_last.unwrap_or_default(),
                }))
            }
            PathKind::Segments => {
                only(&given, raw.unknown, SEGMENT_FIELDS)?;
                Ok(PathSettings::Segments(SegmentSettings {
                    name: raw.name,
                    start: raw.start.map(|p| p.0),
                    segments: raw.segments.unwrap_or_default(),
                    speed: raw.speed.unwrap_or(Speed::One(PAPER_SPEED)),
                    after_last: raw.after_last.unwrap_or_default(),
                }))
            }
        }
    }
}

#[derive(Deserialize)]
#[serde(rename_all = "lowercase")]
enum SegmentKind {
    Line,
    Arc,
}

raw_settings!(RawSegment, SegmentKind, { length: f64, radius: f64, angle: f64 });

impl<'de> Deserialize<'de> for Segment {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let raw = RawSegment::deserialize(d)?;
        let given = [
            ("length", raw.length.is_some()),
            ("radius", raw.radius.is_some()),
            ("angle", raw.angle.is_some()),
        ];
        match need(raw.kind, "kind")? {
            SegmentKind::Line => {
                only(&given, raw.unknown, &["length"])?;
                Ok(Segment::Line {
                    length: need(raw.length, "length")?,
                })
            }
            SegmentKind::Arc => {
                only(&given, raw.unknown, &["radius", "angle"])?;
                Ok(Segment::Arc {
                    radius: need(raw.radius, "radius")?,
                    angle: need(raw.angle, "angle")?,
                })
            }
        }
    }
}

/// Exactly `N` numbers (a point `[x, y]`, a pose `[x, y, psi]`), each read with its index.
struct Exact<const N: usize>([f64; N]);

impl<'de, const N: usize> Deserialize<'de> for Exact<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<const N: usize>;
        impl<'de, const N: usize> Visitor<'de> for V<N> {
            type Value = Exact<N>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "a list of {N} numbers")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Exact<N>, A::Error> {
                let mut out = Vec::with_capacity(N);
                while let Some(x) = seq.next_element::<f64>()? {
                    out.push(x);
                }
                match <[f64; N]>::try_from(out.as_slice()) {
                    Ok(a) => Ok(Exact(a)),
                    Err(_) => Err(de::Error::invalid_length(out.len(), &self)),
                }
            }
        }
        d.deserialize_seq(V::<N>)
    }
}

/// One number, or a list of numbers (each read with its index).
impl<'de> Deserialize<'de> for Speed {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Speed;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number or a list of numbers (one per leg)")
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<Speed, E> {
                Ok(Speed::One(x))
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> Result<Speed, E> {
                Ok(Speed::One(x as f64))
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> Result<Speed, E> {
                Ok(Speed::One(x as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Speed, A::Error> {
                let mut out = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    out.push(x);
                }
                Ok(Speed::PerLeg(out))
            }
        }
        d.deserialize_any(V)
    }
}

// ---- guidance laws ----

#[derive(Deserialize)]
#[serde(rename_all = "lowercase")]
enum LawKindName {
    Los,
    Ilos,
    Alos,
}

raw_settings!(RawLaw, LawKindName, {
    lookahead: f64,
    lookahead_time: f64,
    kappa: f64,
    e_int0: f64,
    gamma: f64,
    beta_hat0: f64,
});

impl<'de> Deserialize<'de> for LawSettings {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let raw = RawLaw::deserialize(d)?;
        let given = [
            ("kappa", raw.kappa.is_some()),
            ("e_int0", raw.e_int0.is_some()),
            ("gamma", raw.gamma.is_some()),
            ("beta_hat0", raw.beta_hat0.is_some()),
        ];
        let kind = need(raw.kind, "kind")?;
        let allowed: &'static [&'static str] = match kind {
            LawKindName::Los => &["lookahead", "lookahead_time"],
            LawKindName::Ilos => &["lookahead", "lookahead_time", "kappa", "e_int0"],
            LawKindName::Alos => &["lookahead", "lookahead_time", "gamma", "beta_hat0"],
        };
        only(&given, raw.unknown, allowed)?;
        let lookahead = need(raw.lookahead, "lookahead")?;
        let lookahead_time = raw.lookahead_time.unwrap_or(0.0);
        Ok(match kind {
            LawKindName::Los => LawSettings::Los(LosSettings {
                lookahead,
                lookahead_time,
            }),
            LawKindName::Ilos => LawSettings::Ilos(IlosSettings {
                lookahead,
                lookahead_time,
                kappa: need(raw.kappa, "kappa")?,
                e_int0: raw.e_int0.unwrap_or(0.0),
            }),
            LawKindName::Alos => LawSettings::Alos(AlosSettings {
                lookahead,
                lookahead_time,
                gamma: need(raw.gamma, "gamma")?,
                beta_hat0: raw.beta_hat0.unwrap_or(0.0),
            }),
        })
    }
}

//! The environment's settings as the schema holds them ([`crate::schema`]): the fields of the
//! Python classes `usvcore.Current`, `usvcore.Wind` (with `usvcore.WindCoefficients`) and
//! `usvcore.Waves` (with `usvcore.Hull`), with their defaults (CyberShip II scale) and, through
//! the sources' `validate`, their checks. Each builds the source the loop runs.

use super::{Current, GaussMarkov, Hull, Jonswap, WaveSpec, Wind, WindCoefficients};
use crate::error::{CoreError, CoreResult};
use crate::schema::Setting;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize, Serializer};
use std::fmt;

/// CyberShip II's length overall (m), the default of a wind's `length` and a hull's.
pub const CS2_LENGTH: f64 = 1.255;
/// CyberShip II's beam (m).
pub const CS2_BEAM: f64 = 0.29;
pub use super::waves::RHO_WATER;
/// The paper's mass (kg): the default hull's draft is that of a box of this mass.
const CS2_MASS: f64 = 23.8;

fn sixty() -> f64 {
    60.0
}

fn two() -> f64 {
    2.0
}

/// Ocean current: the schema's `current` (Python: `usvcore.Current`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentSettings {
    /// Mean speed (m/s), >= 0.
    pub speed: f64,
    /// Direction the current flows towards (rad); default 0.
    #[serde(default)]
    pub direction: f64,
    /// Standard deviation of the speed's variation (m/s), >= 0; default 0.
    #[serde(default)]
    pub speed_std: f64,
    /// Correlation time of the speed's variation (s), > 0; default 60.
    #[serde(default = "sixty")]
    pub speed_time_constant: f64,
    /// Standard deviation of the direction's variation (rad), >= 0; default 0.
    #[serde(default)]
    pub direction_std: f64,
    /// Correlation time of the direction's variation (s), > 0; default 60.
    #[serde(default = "sixty")]
    pub direction_time_constant: f64,
}

impl CurrentSettings {
    /// The current these settings describe.
    pub fn current(&self) -> Current {
        Current {
            speed: self.speed,
            direction: self.direction,
            speed_variation: GaussMarkov {
                std: self.speed_std,
                time_constant: self.speed_time_constant,
            },
            direction_variation: GaussMarkov {
                std: self.direction_std,
                time_constant: self.direction_time_constant,
            },
        }
    }
}

/// [`Current::validate`].
impl Setting for CurrentSettings {
    fn check(&self, _what: &str) -> CoreResult<()> {
        self.current().validate()
    }
}

/// A wind coefficient: one number (the uniform model) or one per angle (a table).
#[derive(Debug, Clone, PartialEq)]
pub enum Coefficient {
    One(f64),
    PerAngle(Vec<f64>),
}

impl Serialize for Coefficient {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::One(x) => s.serialize_f64(*x),
            Self::PerAngle(v) => v.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Coefficient {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Coefficient;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number (uniform) or one number per angle (table)")
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<Coefficient, E> {
                Ok(Coefficient::One(x))
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> Result<Coefficient, E> {
                Ok(Coefficient::One(x as f64))
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> Result<Coefficient, E> {
                Ok(Coefficient::One(x as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Coefficient, A::Error> {
                let mut out = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    out.push(x);
                }
                Ok(Coefficient::PerAngle(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// Which wind-coefficient model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CoefficientModel {
    /// Fossen's `C_X = -cx cos g`, `C_Y = cy sin g`, `C_N = cn sin 2g`.
    Uniform,
    /// Linear interpolation over the angles `gamma`.
    Table,
}

crate::named::named_choices!(CoefficientModel, "wind.coefficients.kind", "uniform" => Uniform, "table" => Table);

/// The wind coefficients: the schema's `wind.coefficients` (Python:
/// `usvcore.WindCoefficients`). Default: the uniform model with Fossen's mid-range numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoefficientSettings {
    #[serde(default = "uniform")]
    pub kind: CoefficientModel,
    #[serde(default = "cx")]
    pub cx: Coefficient,
    #[serde(default = "cy")]
    pub cy: Coefficient,
    #[serde(default = "cn")]
    pub cn: Coefficient,
    /// The table's angles (rad), increasing, covering [-pi, pi]; a uniform model has none.
    #[serde(default)]
    pub gamma: Option<Vec<f64>>,
}

fn uniform() -> CoefficientModel {
    CoefficientModel::Uniform
}
fn cx() -> Coefficient {
    Coefficient::One(0.7)
}
fn cy() -> Coefficient {
    Coefficient::One(0.8)
}
fn cn() -> Coefficient {
    Coefficient::One(0.1)
}

impl Default for CoefficientSettings {
    fn default() -> Self {
        Self {
            kind: CoefficientModel::Uniform,
            cx: cx(),
            cy: cy(),
            cn: cn(),
            gamma: None,
        }
    }
}

impl CoefficientSettings {
    /// The coefficients these settings describe: a uniform model of three numbers, or a table
    /// of one number per angle with its angles.
    pub fn coefficients(&self) -> CoreResult<WindCoefficients> {
        use Coefficient::{One, PerAngle};
        let numbers = [("cx", &self.cx), ("cy", &self.cy), ("cn", &self.cn)];
        match self.kind {
            CoefficientModel::Uniform => {
                let mut out = [0.0; 3];
                for (slot, (name, c)) in out.iter_mut().zip(numbers) {
                    *slot = match c {
                        One(x) => *x,
                        PerAngle(v) => return Err(shape(name, "a number", v.len())),
                    };
                }
                if self.gamma.is_some() {
                    return Err(CoreError::BadSetting {
                        name: "wind.coefficients.gamma".into(),
                        expected: "none for the uniform model (a table has angles)".into(),
                        got: "angles".into(),
                    });
                }
                Ok(WindCoefficients::Uniform {
                    cx: out[0],
                    cy: out[1],
                    cn: out[2],
                })
            }
            CoefficientModel::Table => {
                let gamma = self.gamma.clone().ok_or_else(|| CoreError::MissingKey {
                    what: "wind.coefficients".into(),
                    key: "gamma".into(),
                })?;
                let mut columns: [Vec<f64>; 3] = Default::default();
                for (slot, (name, c)) in columns.iter_mut().zip(numbers) {
                    *slot = match c {
                        PerAngle(v) => v.clone(),
                        One(_) => return Err(shape(name, "one number per angle", 1)),
                    };
                }
                let [cx, cy, cn] = columns;
                Ok(WindCoefficients::Table { gamma, cx, cy, cn })
            }
        }
    }
}

fn shape(name: &str, expected: &str, got: usize) -> CoreError {
    CoreError::BadSetting {
        name: format!("wind.coefficients.{name}"),
        expected: expected.into(),
        got: format!("{got} values"),
    }
}

/// The model's shape, then [`Wind::validate`]'s checks of the coefficients.
impl Setting for CoefficientSettings {
    fn check(&self, _what: &str) -> CoreResult<()> {
        let wind = WindSettings {
            coefficients: self.clone(),
            ..WindSettings::calm()
        };
        wind.wind()?.validate()
    }
}

fn air_density() -> f64 {
    1.226
}
fn frontal_area() -> f64 {
    0.029
}
fn lateral_area() -> f64 {
    0.126
}
fn cs2_length() -> f64 {
    CS2_LENGTH
}

/// Wind: the schema's `wind` (Python: `usvcore.Wind`). Geometry defaults: CyberShip II scale
/// (the above-water areas are assumed, not published).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSettings {
    /// Mean speed (m/s), >= 0.
    pub speed: f64,
    /// Direction the wind blows towards (rad); default 0.
    #[serde(default)]
    pub direction: f64,
    /// Standard deviation of the gusts (m/s), >= 0; default 0.
    #[serde(default)]
    pub gust_std: f64,
    /// Correlation time of the gusts (s), > 0; default 2.
    #[serde(default = "two")]
    pub gust_time_constant: f64,
    #[serde(default)]
    pub coefficients: CoefficientSettings,
    /// `rho_a` (kg/m^3); default 1.226.
    #[serde(default = "air_density")]
    pub air_density: f64,
    /// `A_Fw` (m^2); default 0.029.
    #[serde(default = "frontal_area")]
    pub frontal_area: f64,
    /// `A_Lw` (m^2); default 0.126.
    #[serde(default = "lateral_area")]
    pub lateral_area: f64,
    /// `L_oa` (m); default 1.255.
    #[serde(default = "cs2_length")]
    pub length: f64,
}

impl WindSettings {
    /// No wind, the defaults elsewhere.
    fn calm() -> Self {
        Self {
            speed: 0.0,
            direction: 0.0,
            gust_std: 0.0,
            gust_time_constant: two(),
            coefficients: CoefficientSettings::default(),
            air_density: air_density(),
            frontal_area: frontal_area(),
            lateral_area: lateral_area(),
            length: CS2_LENGTH,
        }
    }

    /// The wind these settings describe.
    pub fn wind(&self) -> CoreResult<Wind> {
        Ok(Wind {
            speed: self.speed,
            direction: self.direction,
            gust: GaussMarkov {
                std: self.gust_std,
                time_constant: self.gust_time_constant,
            },
            air_density: self.air_density,
            frontal_area: self.frontal_area,
            lateral_area: self.lateral_area,
            length: self.length,
            coefficients: self.coefficients.coefficients()?,
        })
    }
}

/// [`Wind::validate`].
impl Setting for WindSettings {
    fn check(&self, _what: &str) -> CoreResult<()> {
        self.wind()?.validate()
    }
}

fn cs2_beam() -> f64 {
    CS2_BEAM
}
fn cs2_draft() -> f64 {
    CS2_MASS / (RHO_WATER * CS2_LENGTH * CS2_BEAM)
}

/// The box the wave loads act on: the schema's `waves.hull` (Python: `usvcore.Hull`). Default:
/// CyberShip II's length and beam, the draft of a box of the paper's mass.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HullSettings {
    #[serde(default = "cs2_length")]
    pub length: f64,
    #[serde(default = "cs2_beam")]
    pub beam: f64,
    #[serde(default = "cs2_draft")]
    pub draft: f64,
}

impl Default for HullSettings {
    fn default() -> Self {
        Self {
            length: CS2_LENGTH,
            beam: CS2_BEAM,
            draft: cs2_draft(),
        }
    }
}

/// Each dimension finite and > 0.
impl Setting for HullSettings {
    fn check(&self, _what: &str) -> CoreResult<()> {
        for (name, v) in [
            ("length", self.length),
            ("beam", self.beam),
            ("draft", self.draft),
        ] {
            crate::error::positive(format_args!("waves.hull.{name}"), v)?;
        }
        Ok(())
    }
}

fn peak_enhancement() -> f64 {
    3.3
}
fn thirty_two() -> u64 {
    32
}

/// A JONSWAP sea: the schema's `waves` (Python: `usvcore.Waves`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WavesSettings {
    /// Significant wave height (m), >= 0.
    pub hs: f64,
    /// Peak period (s), > 0.
    pub tp: f64,
    /// Propagation direction (rad); default 0.
    #[serde(default)]
    pub direction: f64,
    /// Peak enhancement; default 3.3.
    #[serde(default = "peak_enhancement")]
    pub gamma: f64,
    /// Regular components, 1..=100000; default 32.
    #[serde(default = "thirty_two")]
    pub n_components: u64,
    /// The band (rad/s), `0 < omega_min < omega_max`; none: `[0.5, 3] 2 pi / tp` (written back
    /// filled in).
    #[serde(default)]
    pub omega_range: Option<[f64; 2]>,
    #[serde(default)]
    pub hull: HullSettings,
}

impl WavesSettings {
    /// The band: `omega_range`, or `[0.5, 3] 2 pi / tp` (refused when it overflows a float).
    pub fn band(&self) -> CoreResult<[f64; 2]> {
        if let Some(r) = self.omega_range {
            if !(r[0] > 0.0 && r[0] < r[1] && r[1].is_finite()) {
                return Err(CoreError::BadSetting {
                    name: "waves.omega_range".into(),
                    expected: "0 < omega_min < omega_max".into(),
                    got: format!(
                        "[{}, {}]",
                        crate::schema::py_float(r[0]),
                        crate::schema::py_float(r[1])
                    ),
                });
            }
            return Ok(r);
        }
        crate::error::positive("waves.tp", self.tp)?;
        let wp = std::f64::consts::TAU / self.tp;
        let band = [0.5 * wp, 3.0 * wp];
        if !band[1].is_finite() {
            return Err(CoreError::WaveBandOverflow { tp: self.tp });
        }
        Ok(band)
    }

    /// The wave field's settings.
    pub fn spec(&self) -> CoreResult<WaveSpec> {
        let [omega_min, omega_max] = self.band()?;
        let n = usize::try_from(self.n_components).unwrap_or(usize::MAX);
        Ok(WaveSpec {
            spectrum: Jonswap {
                hs: self.hs,
                tp: self.tp,
                gamma: self.gamma,
            },
            direction: self.direction,
            n_components: n,
            omega_min,
            omega_max,
            hull: Hull {
                length: self.hull.length,
                beam: self.hull.beam,
                draft: self.hull.draft,
            },
        })
    }

    /// The settings with the band filled in.
    pub fn with_band(mut self) -> CoreResult<Self> {
        self.omega_range = Some(self.band()?);
        Ok(self)
    }
}

/// [`WaveSpec::validate`], the band included.
impl Setting for WavesSettings {
    fn check(&self, _what: &str) -> CoreResult<()> {
        self.spec()?.validate()
    }
}

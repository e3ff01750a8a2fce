//! Paths to follow and their geometry: where a point is relative to the path (Fossen 2021,
//! "Handbook of Marine Craft Hydrodynamics and Motion Control", 2nd ed., ch. 12).
//!
//! Frames and signs: NED, `x` north, `y` east, angles from north, clockwise positive. A path
//! is a chain of legs, each a straight line or a circular arc; for a point `(x, y)` and a leg
//! the geometry gives ([`PathPoint`]):
//!
//! - `pi_p`, the path-tangential angle at the closest point, wrapped to (-pi, pi];
//! - `s`, the along-track distance of the closest point from the leg's start (negative before
//!   it, more than the leg's length past its end), and `s_total` from the path's start;
//! - `e`, the signed cross-track error, `> 0` when the point is to starboard of the path (to
//!   the right, looking along it). For a line from `p_k = (x_k, y_k)` at angle `pi_p`:
//!
//!   ```text
//!   s =  (x - x_k) cos(pi_p) + (y - y_k) sin(pi_p)
//!   e = -(x - x_k) sin(pi_p) + (y - y_k) cos(pi_p)
//!   ```
//!   For an arc of radius `R` about the centre `c`, turning with `sigma = +1` (clockwise, to
//!   starboard: the heading increases) or `-1`, the closest point is the radial projection of
//!   the point onto the circle: with `rho = |p - c|`, `e = sigma (R - rho)` (inside the circle is
//!   to starboard of a clockwise turn), the tangent angle there is
//!   `atan2(sigma (x - c_x), -sigma (y - c_y))` and `s = R phi` with `phi` the angle turned
//!   from the arc's start, taken in `(a/2 - pi, a/2 + pi]` about the arc's middle (`a = |angle|
//!   <= pi`, so a point a little behind the start has `s < 0`, not `s` near a full turn). At the
//!   centre (`rho <= 1e-12 R`) every point of the circle is as close: the start is taken
//!   (`s = 0`, `pi_p` the start's tangent, `e = sigma R`).
//! - the signed curvature (`sigma / R` on an arc, 0 on a line: `d pi_p / ds`), the desired
//!   speed, and whether the path is finished.
//!
//! The leg a point is located on is the loop's discrete state, not found from the position
//! (a path that doubles back, A -> B -> A, has two legs through every point of AB):
//! [`Path::locate`] is pure and evaluated at every RK4 stage on the leg held for the step;
//! [`Path::advance`] applies the switching rule once per step. A leg `k` of length `L_k` is
//! left for `k + 1` when `L_k - s <= R` (the along-track distance left is at most the switch
//! radius `R`; `R = 0` for segment paths: when `s` reaches the leg's end), as often as the rule
//! holds in one call; the last leg is passed by the same rule (a waypoint path is finished
//! within `R` of its last waypoint). Past the last leg the index is `legs()` ("finished", for
//! good: the index never decreases): the path is then
//! the tangent line at the last leg's end (a waypoint path's last leg extended, its bearing
//! held), with the desired speed of the last leg (`after_last = "hold"`) or 0 (`"stop"`).

use crate::error::{finite, positive, CoreError, CoreResult};
use crate::kinematics::wrap_turns;
use crate::schema::py_float;
use crate::trajectory::{PaperPath, SET1_JOINTS, SET2_JOINT};
use crate::trig;
use serde::Serialize;
use std::f64::consts::PI;

/// The paper's speed along SET1 and SET2 (m/s), the default of segment paths.
pub const PAPER_SPEED: f64 = 3.0;
/// The default speed of a waypoint path (m/s): CyberShip II's real-scale speed.
pub const WAYPOINT_SPEED: f64 = 1.0;

/// The settings of a path (`"kind"`: `"waypoints"` or `"segments"`), read by the schema
/// (`super::read` holds their reading and defaults).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum PathSettings {
    Waypoints(WaypointSettings),
    Segments(SegmentSettings),
}

/// Straight legs between waypoints (MSS `LOSchi.m`'s path).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WaypointSettings {
    /// The waypoints `[x, y]` (m), at least 2, no two consecutive ones equal.
    pub waypoints: Vec<[f64; 2]>,
    /// The desired speed (m/s), one value or one per leg, each > 0. Default [`WAYPOINT_SPEED`].
    pub speed: Speed,
    /// The switch radius `R` (m), `>= 0` and less than the shortest leg. Default 0.
    pub switch_radius: f64,
    /// What follows the last waypoint. Default: hold.
    pub after_last: AfterLast,
}

/// Line and arc segments from a start pose, or one of the paper's paths by name.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentSettings {
    /// `"SET1"` or `"SET2"`: the paper's curves (45)-(50) (then no `start` nor `segments`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<PaperName>,
    /// The start pose `[x, y, psi]` (m, m, rad).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<[f64; 3]>,
    /// The segments, each tangent-continuous with the one before.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub segments: Vec<Segment>,
    /// The desired speed (m/s), one value or one per segment, each > 0 (SET1 has 4 segments,
    /// SET2 4 half circles). Default: the paper's 3 m/s.
    pub speed: Speed,
    /// What follows the last segment. Default: hold.
    pub after_last: AfterLast,
}

/// One segment of a segment path (`"kind"`: `"line"` or `"arc"`; read by `super::read`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Segment {
    /// A straight line of `length` (m, > 0).
    Line { length: f64 },
    /// An arc of `radius` (m, > 0) turning by `angle` (rad, nonzero, `|angle| <= pi`): `> 0`
    /// turns clockwise, to starboard (the heading increases), `< 0` to port.
    Arc { radius: f64, angle: f64 },
}

/// A desired speed: one for the whole path or one per leg (read by `super::read`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Speed {
    One(f64),
    PerLeg(Vec<f64>),
}

/// The paper's two paths.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PaperName {
    Set1,
    Set2,
}

crate::named::named_choices!(PaperName, "path.name", "SET1" => Set1, "SET2" => Set2);

/// What the path is after its last leg.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AfterLast {
    /// The last leg's tangent line extended, at the last leg's speed.
    #[default]
    Hold,
    /// The same line, at speed 0.
    Stop,
}

crate::named::named_choices!(AfterLast, "path.after_last", "hold" => Hold, "stop" => Stop);

/// Where a point is relative to one leg of a path (see the module doc for the conventions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// The leg the point was located on (the last leg once finished).
    pub leg: usize,
    /// Path-tangential angle at the closest point (rad, wrapped to (-pi, pi]).
    pub pi_p: f64,
    /// Along-track distance from the leg's start (m).
    pub s: f64,
    /// Along-track distance from the path's start (m).
    pub s_total: f64,
    /// Signed cross-track error (m), > 0 to starboard of the path.
    pub e: f64,
    /// Signed curvature `d pi_p / ds` (1/m), > 0 turning clockwise.
    pub curvature: f64,
    /// Desired speed (m/s).
    pub speed: f64,
    /// Whether the path's last leg has been passed.
    pub finished: bool,
}

/// What the guidance needs of the path at every RK4 stage: the cross-track error, the path's
/// direction at the closest point as a unit tangent `(cos pi_p, sin pi_p)`, and the desired
/// speed. On a line `pi_p` is a constant and comes too; on an arc it is not computed (the along
/// track angle costs an `atan2` on the chain of dependent stages, and the line-of-sight angle
/// is taken from the tangent instead, [`crate::guidance::Guidance::heading_at`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StagePoint {
    /// Signed cross-track error (m), > 0 to starboard of the path.
    pub e: f64,
    /// `(cos pi_p, sin pi_p)`.
    pub tangent: (f64, f64),
    /// `pi_p` on a line, `None` on an arc.
    pub pi_p: Option<f64>,
    /// Desired speed (m/s).
    pub speed: f64,
}

impl From<&PathPoint> for StagePoint {
    fn from(p: &PathPoint) -> Self {
        let (s, c) = trig::sin_cos(p.pi_p);
        Self {
            e: p.e,
            tangent: (c, s),
            pi_p: Some(p.pi_p),
            speed: p.speed,
        }
    }
}

/// A straight leg.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Line {
    x0: f64,
    y0: f64,
    pi_p: f64,
    cos: f64,
    sin: f64,
}

impl Line {
    /// `(pi_p, s, e, curvature)` of `(x, y)`.
    #[inline(always)]
    fn project(&self, x: f64, y: f64) -> (f64, f64, f64, f64) {
        let (dx, dy) = (x - self.x0, y - self.y0);
        let s = dx * self.cos + dy * self.sin;
        let e = -dx * self.sin + dy * self.cos;
        (self.pi_p, s, e, 0.0)
    }

    /// `(e, tangent, Some(pi_p))` of `(x, y)` ([`StagePoint`]).
    #[inline(always)]
    fn stage(&self, x: f64, y: f64) -> (f64, (f64, f64), Option<f64>) {
        let e = -(x - self.x0) * self.sin + (y - self.y0) * self.cos;
        (e, (self.cos, self.sin), Some(self.pi_p))
    }
}

/// A circular leg.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Arc {
    cx: f64,
    cy: f64,
    radius: f64,
    /// +1 clockwise (heading increasing), -1 counter-clockwise.
    sigma: f64,
    /// Tangent angle at the start (unwrapped).
    psi0: f64,
    /// `|angle|`.
    sweep: f64,
}

impl Arc {
    #[inline(always)]
    fn project(&self, x: f64, y: f64) -> (f64, f64, f64, f64) {
        let (dx, dy) = (x - self.cx, y - self.cy);
        // sqrt, not hypot: distances on a path neither overflow nor underflow when squared,
        // and libm's hypot (careful about both) is several times slower.
        let rho = (dx * dx + dy * dy).sqrt();
        let phi = if rho <= 1e-12 * self.radius {
            0.0
        } else {
            let psi = trig::atan2(self.sigma * dx, -self.sigma * dy);
            let mid = 0.5 * self.sweep;
            mid + wrap_turns(self.sigma * (psi - self.psi0) - mid)
        };
        let pi_p = wrap_turns(self.psi0 + self.sigma * phi);
        let e = self.sigma * (self.radius - rho);
        (pi_p, self.radius * phi, e, self.sigma / self.radius)
    }

    /// `(e, tangent, None)` of `(x, y)` ([`StagePoint`]): the tangent of the circle at the
    /// closest point, `sigma (-dy, dx) / rho` (the direction [`Arc::project`]'s `atan2` gives
    /// the angle of), with no `atan2`. At the centre, the start's tangent, as there.
    #[inline(always)]
    fn stage(&self, x: f64, y: f64) -> (f64, (f64, f64), Option<f64>) {
        let (dx, dy) = (x - self.cx, y - self.cy);
        let rho = (dx * dx + dy * dy).sqrt();
        let e = self.sigma * (self.radius - rho);
        if rho <= 1e-12 * self.radius {
            let (s, c) = trig::sin_cos(self.psi0);
            return (e, (c, s), Some(wrap_turns(self.psi0)));
        }
        let k = self.sigma / rho;
        (e, (-k * dy, k * dx), None)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    Line(Line),
    Arc(Arc),
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Leg {
    shape: Shape,
    length: f64,
    /// Along-track distance of the leg's start from the path's start.
    s0: f64,
    speed: f64,
}

impl Leg {
    #[inline(always)]
    fn project(&self, x: f64, y: f64) -> (f64, f64, f64, f64) {
        match &self.shape {
            Shape::Line(l) => l.project(x, y),
            Shape::Arc(a) => a.project(x, y),
        }
    }

    #[inline(always)]
    fn stage(&self, x: f64, y: f64) -> (f64, (f64, f64), Option<f64>) {
        match &self.shape {
            Shape::Line(l) => l.stage(x, y),
            Shape::Arc(a) => a.stage(x, y),
        }
    }
}

/// A path, built from checked [`PathSettings`]: its legs, the switching rule and what follows
/// the last leg.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    legs: Vec<Leg>,
    /// The tangent line at the last leg's end.
    tail: Line,
    /// `R` of the switching rule (0 for segment paths).
    switch_radius: f64,
    after_last: AfterLast,
}

impl Path {
    /// The path `settings` describe, checked (`what` names them in the errors: `"path"`).
    pub fn from_settings(settings: &PathSettings, what: &str) -> CoreResult<Self> {
        settings.check_named(what)?;
        Ok(Self::build(settings))
    }

    /// The number of legs (the leg index of a finished path).
    pub fn legs(&self) -> usize {
        self.legs.len()
    }

    /// The total length of the legs (m).
    pub fn length(&self) -> f64 {
        let last = self.legs[self.legs.len() - 1];
        last.s0 + last.length
    }

    /// Where `(x, y)` is relative to leg `leg` (`leg >= legs()`: the line after the last leg,
    /// `finished`). Pure: evaluated at every RK4 stage on the leg held for the step.
    #[inline(always)]
    pub fn locate(&self, leg: usize, x: f64, y: f64) -> PathPoint {
        let n = self.legs.len();
        if leg < n {
            let g = &self.legs[leg];
            let (pi_p, s, e, curvature) = g.project(x, y);
            PathPoint {
                leg,
                pi_p,
                s,
                s_total: g.s0 + s,
                e,
                curvature,
                speed: g.speed,
                finished: false,
            }
        } else {
            let g = &self.legs[n - 1];
            let (pi_p, s_tail, e, _) = self.tail.project(x, y);
            let s = g.length + s_tail;
            PathPoint {
                leg: n - 1,
                pi_p,
                s,
                s_total: g.s0 + s,
                e,
                curvature: 0.0,
                speed: match self.after_last {
                    AfterLast::Hold => g.speed,
                    AfterLast::Stop => 0.0,
                },
                finished: true,
            }
        }
    }

    /// [`Path::locate`]'s cross-track error, tangent and speed at `(x, y)` on leg `leg`: what the
    /// guidance needs at every RK4 stage ([`StagePoint`]).
    #[inline(always)]
    pub fn locate_stage(&self, leg: usize, x: f64, y: f64) -> StagePoint {
        let n = self.legs.len();
        let (g, speed) = if leg < n {
            (&self.legs[leg], self.legs[leg].speed)
        } else {
            let last = &self.legs[n - 1];
            let (e, tangent, pi_p) = self.tail.stage(x, y);
            let speed = match self.after_last {
                AfterLast::Hold => last.speed,
                AfterLast::Stop => 0.0,
            };
            return StagePoint {
                e,
                tangent,
                pi_p,
                speed,
            };
        };
        let (e, tangent, pi_p) = g.stage(x, y);
        StagePoint {
            e,
            tangent,
            pi_p,
            speed,
        }
    }

    /// The leg to hold for the next step, from leg `leg` at `(x, y)`: the switching rule
    /// `L_k - s <= R` applied as often as it holds (several legs in one call if the point is
    /// past several). Returns `legs()` once the last leg is passed. Applied once per step.
    pub fn advance(&self, leg: usize, x: f64, y: f64) -> usize {
        let mut k = leg.min(self.legs.len());
        while k < self.legs.len() {
            let g = &self.legs[k];
            let (_, s, _, _) = g.project(x, y);
            if g.length - s <= self.switch_radius {
                k += 1;
            } else {
                break;
            }
        }
        k
    }

    /// The path of settings already checked.
    pub(super) fn build(settings: &PathSettings) -> Self {
        match settings {
            PathSettings::Waypoints(w) => {
                let speeds = w.speed.per_leg(w.waypoints.len() - 1);
                let mut legs = Vec::with_capacity(speeds.len());
                let mut s0 = 0.0;
                for (k, pair) in w.waypoints.windows(2).enumerate() {
                    let ([x0, y0], [x1, y1]) = (pair[0], pair[1]);
                    let (dx, dy) = (x1 - x0, y1 - y0);
                    let length = dx.hypot(dy);
                    let line = Line {
                        x0,
                        y0,
                        pi_p: dy.atan2(dx),
                        cos: dx / length,
                        sin: dy / length,
                    };
                    legs.push(Leg {
                        shape: Shape::Line(line),
                        length,
                        s0,
                        speed: speeds[k],
                    });
                    s0 += length;
                }
                let Shape::Line(mut tail) = legs[legs.len() - 1].shape else {
                    unreachable!("a waypoint leg is a line")
                };
                let [x, y] = w.waypoints[w.waypoints.len() - 1];
                (tail.x0, tail.y0) = (x, y);
                Self {
                    legs,
                    tail,
                    switch_radius: w.switch_radius,
                    after_last: w.after_last,
                }
            }
            PathSettings::Segments(g) => {
                let (start, segments) = g.resolved();
                let speeds = g.speed.per_leg(segments.len());
                let [mut x, mut y, mut psi] = start;
                let mut legs = Vec::with_capacity(segments.len());
                let mut s0 = 0.0;
                for (k, seg) in segments.iter().enumerate() {
                    let (shape, length) = match *seg {
                        Segment::Line { length } => {
                            let (sin, cos) = psi.sin_cos();
                            let line = Line {
                                x0: x,
                                y0: y,
                                pi_p: wrap_turns(psi),
                                cos,
                                sin,
                            };
                            (x, y) = (x + length * cos, y + length * sin);
                            (Shape::Line(line), length)
                        }
                        Segment::Arc { radius, angle } => {
                            let sigma = angle.signum();
                            let (sin, cos) = psi.sin_cos();
                            // The centre is to starboard (-sin, cos) of a clockwise turn.
                            let (cx, cy) = (x - sigma * radius * sin, y + sigma * radius * cos);
                            let arc = Arc {
                                cx,
                                cy,
                                radius,
                                sigma,
                                psi0: psi,
                                sweep: angle.abs(),
                            };
                            psi += angle;
                            let (sin, cos) = psi.sin_cos();
                            (x, y) = (cx + sigma * radius * sin, cy - sigma * radius * cos);
                            (Shape::Arc(arc), radius * angle.abs())
                        }
                    };
                    legs.push(Leg {
                        shape,
                        length,
                        s0,
                        speed: speeds[k],
                    });
                    s0 += length;
                }
                let (sin, cos) = psi.sin_cos();
                let tail = Line {
                    x0: x,
                    y0: y,
                    pi_p: wrap_turns(psi),
                    cos,
                    sin,
                };
                Self {
                    legs,
                    tail,
                    switch_radius: 0.0,
                    after_last: g.after_last,
                }
            }
        }
    }
}

impl Speed {
    /// One speed per leg of `n` (checked settings: a list of one is one value).
    fn per_leg(&self, n: usize) -> Vec<f64> {
        match self {
            Speed::One(v) => vec![*v; n],
            Speed::PerLeg(v) if v.len() == 1 => vec![v[0]; n],
            Speed::PerLeg(v) => v.clone(),
        }
    }

    fn check(&self, name: &str, n: usize, what: &str) -> CoreResult<()> {
        match self {
            Speed::One(v) => positive(name, *v).map(drop),
            Speed::PerLeg(v) => {
                if v.len() != n && v.len() != 1 {
                    return Err(CoreError::BadSetting {
                        name: name.into(),
                        expected: format!("one value or {n} values (one per {what})"),
                        got: format!("{} values", v.len()),
                    });
                }
                for (i, x) in v.iter().enumerate() {
                    positive(format_args!("{name}[{i}]"), *x)?;
                }
                Ok(())
            }
        }
    }
}

impl SegmentSettings {
    /// The start pose and the segments (the paper's, for a named path).
    pub fn resolved(&self) -> ([f64; 3], Vec<Segment>) {
        match self.name {
            Some(name) => paper_segments(name),
            None => (self.start.unwrap_or_default(), self.segments.clone()),
        }
    }
}

/// The start pose and segments of the paper's paths, derived from the pieces of
/// [`PaperPath::sample`] (speed 3 m/s, SET1's yaw rate 0.25 rad/s, SET2's 0.2 rad/s). SET2's two
/// full circles are two half circles each (an arc turns at most pi).
pub fn paper_segments(name: PaperName) -> ([f64; 3], Vec<Segment>) {
    let u = PAPER_SPEED;
    match name {
        PaperName::Set1 => {
            let [t1, t2, t3] = SET1_JOINTS;
            let s = PaperPath::Set1.sample(0.0).eta;
            let w = 0.25;
            let segments = vec![
                Segment::Line { length: u * t1 },
                Segment::Arc {
                    radius: u / w,
                    angle: w * (t2 - t1),
                },
                Segment::Arc {
                    radius: u / w,
                    angle: -w * (t3 - t2),
                },
                Segment::Line { length: u * 10.0 },
            ];
            ([s[0], s[1], s[2]], segments)
        }
        PaperName::Set2 => {
            let s = PaperPath::Set2.sample(0.0).eta;
            let w = 0.2;
            let half = w * SET2_JOINT / 2.0;
            let cw = Segment::Arc {
                radius: u / w,
                angle: -half,
            };
            let ccw = Segment::Arc {
                radius: u / w,
                angle: half,
            };
            ([s[0], s[1], s[2]], vec![cw, cw, ccw, ccw])
        }
    }
}

impl PathSettings {
    /// The checks of the settings, named `what` (`"path"`, `"controller.guidance.path"`).
    pub(crate) fn check_named(&self, what: &str) -> CoreResult<()> {
        match self {
            PathSettings::Waypoints(w) => w.check_named(what),
            PathSettings::Segments(g) => g.check_named(what),
        }
    }
}

impl WaypointSettings {
    fn check_named(&self, what: &str) -> CoreResult<()> {
        let name = format!("{what}.waypoints");
        for (i, p) in self.waypoints.iter().enumerate() {
            for (j, v) in p.iter().enumerate() {
                finite(format_args!("{name}[{i}][{j}]"), *v)?;
            }
        }
        let n = self.waypoints.len();
        if n < 2 {
            return Err(CoreError::BadSetting {
                name,
                expected: "at least 2 waypoints".into(),
                got: n.to_string(),
            });
        }
        let mut shortest = (0, f64::INFINITY);
        for (k, pair) in self.waypoints.windows(2).enumerate() {
            let length = (pair[1][0] - pair[0][0]).hypot(pair[1][1] - pair[0][1]);
            if length == 0.0 {
                return Err(CoreError::RepeatedWaypoint {
                    name: format!("{name}[{}]", k + 1),
                    index: k,
                    point: pair[1],
                });
            }
            if length < shortest.1 {
                shortest = (k, length);
            }
        }
        self.speed.check(&format!("{what}.speed"), n - 1, "leg")?;
        let r = self.switch_radius;
        let r_name = format!("{what}.switch_radius");
        if !(r.is_finite() && r >= 0.0) {
            return Err(CoreError::NotNonNegative {
                name: r_name,
                value: r,
            });
        }
        if r >= shortest.1 {
            return Err(CoreError::SwitchRadiusTooLarge {
                name: r_name,
                radius: r,
                leg: shortest.0,
                length: shortest.1,
            });
        }
        Ok(())
    }
}

impl SegmentSettings {
    fn check_named(&self, what: &str) -> CoreResult<()> {
        if self.name.is_some() && (self.start.is_some() || !self.segments.is_empty()) {
            return Err(CoreError::Setting {
                name: what.into(),
                detail: "give either name (a paper's path) or start and segments, not both".into(),
            });
        }
        if self.name.is_none() {
            let Some(start) = self.start else {
                return Err(CoreError::MissingKey {
                    what: what.into(),
                    key: "start".into(),
                });
            };
            for (j, v) in start.iter().enumerate() {
                finite(format_args!("{what}.start[{j}]"), *v)?;
            }
            if self.segments.is_empty() {
                return Err(CoreError::BadSetting {
                    name: format!("{what}.segments"),
                    expected: "at least 1 segment".into(),
                    got: "0".into(),
                });
            }
            for (i, seg) in self.segments.iter().enumerate() {
                let name = format!("{what}.segments[{i}]");
                match *seg {
                    Segment::Line { length } => {
                        positive(format_args!("{name}.length"), length)?;
                    }
                    Segment::Arc { radius, angle } => {
                        positive(format_args!("{name}.radius"), radius)?;
                        finite(format_args!("{name}.angle"), angle)?;
                        if angle == 0.0 || angle.abs() > PI {
                            return Err(CoreError::BadSetting {
                                name: format!("{name}.angle"),
                                expected: "a nonzero angle of at most pi in magnitude (a longer \
                                           turn is several arcs)"
                                    .into(),
                                got: py_float(angle),
                            });
                        }
                    }
                }
            }
        }
        let (_, segments) = self.resolved();
        self.speed
            .check(&format!("{what}.speed"), segments.len(), "segment")
    }
}

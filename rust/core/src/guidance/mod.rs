//! Guidance for path following: paths and their geometry ([`path`]), the line-of-sight laws LOS,
//! ILOS and ALOS ([`los`]) and a heading reference filter ([`heading_filter`]), read from one
//! setting, [`GuidanceSettings`], and evaluated by [`GuidanceSystem`]. Pure functions: the loop
//! holds the states.
//!
//! # Path following: geometry and guidance
//!
//! Frames and signs: NED, `x` north, `y` east, the heading `psi` and every angle from north,
//! clockwise positive; a turn to starboard increases the heading.
//!
//! **Paths.** A path is a chain of legs: straight legs between waypoints `p_k = (x_k, y_k)`
//! (kind `"waypoints"`), or line and arc segments from a start pose (kind `"segments"`; the
//! paper's SET1 (45)-(47) and SET2 (48)-(50) by name, followed at a speed, 3 m/s by default).
//! Each leg has a desired speed. For a point `(x, y)` and a straight leg of path angle
//! `pi_p = atan2(y_{k+1} - y_k, x_{k+1} - x_k)` (Fossen 2021, "Handbook of Marine Craft
//! Hydrodynamics and Motion Control", 2nd ed., ch. 12):
//!
//! ```text
//! s =  (x - x_k) cos(pi_p) + (y - y_k) sin(pi_p)      along-track distance from p_k
//! e = -(x - x_k) sin(pi_p) + (y - y_k) cos(pi_p)      cross-track error, > 0 to starboard
//! ```
//! On an arc of radius `R` about `c`, turning clockwise (`sigma = +1`) or counter-clockwise
//! (`sigma = -1`), the closest point is the radial projection: `e = sigma (R - |p - c|)`,
//! `s = R phi` (`phi` the angle turned from the arc's start) and `pi_p` the tangent there.
//!
//! **Switching.** On leg `k` of length `L_k` the vessel goes on to leg `k + 1` when
//! `L_k - s <= R_switch` (`R_switch >= 0` and less than the shortest leg, as MSS `LOSchi.m`
//! has it; 0 for segment paths: at the segment's end). After the last leg the path is its
//! tangent line at the end, followed at the last speed (`after_last = "hold"`) or at speed 0
//! (`"stop"`).
//!
//! **Guidance laws.** With the lookahead distance `Delta = Delta_0 + T_Delta U` (`U = hypot(u,
//! v)`, the speed over ground; MSS uses `Delta` of 2.5 to 10 ship lengths):
//!
//! ```text
//! LOS   psi_d = pi_p - atan(e / Delta)
//! ILOS  psi_d = pi_p - atan((e + kappa e_int) / Delta),   e_int-dot    = Delta e / (Delta^2 + (e + kappa e_int)^2)
//! ALOS  psi_d = pi_p - beta_hat - atan(e / Delta),        beta_hat-dot = gamma Delta e / sqrt(Delta^2 + e^2)
//! ```
//! (LOS: Fossen 2021 ch. 12; ILOS: Borhaug, Pavlov and Pettersen 2008; ALOS: Fossen 2023,
//! IEEE TCST). In a constant current across a straight path LOS settles where the heading
//! `pi_p - atan(e / Delta)` equals the course minus the crab angle `beta`, at
//! `e = Delta tan(beta)`; ILOS and ALOS integrate the error and settle at `e = 0`, with
//! `kappa e_int = Delta tan(beta)` and `beta_hat = beta`.
//!
//! **Heading reference.** Optionally, `psi_d` goes through the second-order filter
//!
//! ```text
//! psi_f-dot = r_f,   r_f-dot = wn^2 wrap(psi_d - psi_f) - 2 zeta wn r_f
//! ```
//! and the heading controller tracks `(psi_ref, r_ref, r_ref-dot) = (psi_f, r_f, r_f-dot)`,
//! so that a waypoint switch does not step the heading command. Without it
//! `(psi_ref, r_ref, r_ref-dot) = (psi_d, 0, 0)`.
//!
//! # State layout (for the loop)
//!
//! [`GUIDANCE_STATES`] = 3 continuous states, `[law, psi_f, r_f]`: the law's state (`e_int`,
//! `beta_hat`, or an unused 0 for LOS) and the filter's two (unused zeros without a filter),
//! integrated with the controller's states; [`GuidanceSystem::initial_state`] gives them at the
//! start. One discrete state: the leg index, held per run, updated by
//! [`GuidanceSystem::advance`] once at the start of each step (and read by
//! [`GuidanceSystem::evaluate`] at every RK4 stage of the step, unchanged within it).

pub mod heading_filter;
pub mod los;
pub mod path;
mod read;

pub use heading_filter::{HeadingFilter, HeadingFilterSettings, HeadingRef};
pub use los::{AlosSettings, Guidance, IlosSettings, LawKind, LawSettings, LosSettings};
pub use path::{
    AfterLast, PaperName, Path, PathPoint, PathSettings, Segment, SegmentSettings, Speed,
    StagePoint, WaypointSettings,
};

use crate::error::CoreResult;
use crate::schema::{self, Setting, Value};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The number of continuous states the guidance needs: `[law state, psi_f, r_f]`.
pub const GUIDANCE_STATES: usize = 3;

/// The whole guidance's settings: a path, a law and an optional heading filter (`None`: no
/// filter), as a controller's settings can hold them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuidanceSettings {
    pub path: PathSettings,
    pub law: LawSettings,
    #[serde(default)]
    pub heading_filter: Option<HeadingFilterSettings>,
}

impl GuidanceSettings {
    /// An example: one 100 m leg north at 1 m/s, LOS with a 10 m lookahead, no filter (what a
    /// path follower's settings show before a path is given; not a default a run takes).
    pub fn example() -> Self {
        Self {
            path: PathSettings::Waypoints(WaypointSettings {
                waypoints: vec![[0.0, 0.0], [100.0, 0.0]],
                speed: Speed::One(1.0),
                switch_radius: 0.0,
                after_last: AfterLast::Hold,
            }),
            law: LawSettings::Los(LosSettings {
                lookahead: 10.0,
                lookahead_time: 0.0,
            }),
            heading_filter: None,
        }
    }
}

impl Setting for GuidanceSettings {
    fn check(&self, what: &str) -> CoreResult<()> {
        self.path.check_named(&format!("{what}.path"))?;
        self.law.check_named(&format!("{what}.law"))?;
        if let Some(f) = &self.heading_filter {
            f.check_named(&format!("{what}.heading_filter"))?;
        }
        Ok(())
    }
}

impl Setting for PathSettings {
    fn check(&self, what: &str) -> CoreResult<()> {
        self.check_named(what)
    }
}

impl Setting for LawSettings {
    fn check(&self, what: &str) -> CoreResult<()> {
        self.check_named(what)
    }
}

impl Setting for HeadingFilterSettings {
    fn check(&self, what: &str) -> CoreResult<()> {
        self.check_named(what)
    }
}

/// The path the settings `value` (a map with its `kind`) describe, checked; errors name it
/// `path`.
pub fn path_from_settings(value: &Value) -> CoreResult<Path> {
    let settings: PathSettings = schema::read(value, "path", &[])?;
    Path::from_settings(&settings, "path")
}

/// The guidance the settings `value` describe, checked; `what` names them in the errors
/// (`"guidance"`, `"controller.guidance"`).
pub fn from_settings(value: &Value, what: &str) -> CoreResult<GuidanceSystem> {
    let settings: GuidanceSettings = schema::read(value, what, &[])?;
    Ok(GuidanceSystem::build(&settings))
}

/// The guidance settings `value` checked and written back whole (each `kind` first, the
/// defaults filled in).
pub fn normalise(value: &Value, what: &str) -> CoreResult<Value> {
    let settings: GuidanceSettings = schema::read(value, what, &[])?;
    Ok(schema::write(&settings))
}

/// What the guidance gives at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceOutput {
    /// Where the vessel is relative to the path (on the leg held for the step): what a stage
    /// needs ([`Path::locate`] gives the along-track distance and `pi_p` too).
    pub point: StagePoint,
    /// The law's desired heading `psi_d` (rad, wrapped to (-pi, pi]).
    pub psi_d: f64,
    /// The heading reference for the heading controller (filtered `psi_d`, or `psi_d`).
    pub reference: HeadingRef,
}

/// A path, a law and an optional heading filter, from checked settings.
#[derive(Debug, Clone, PartialEq)]
pub struct GuidanceSystem {
    pub path: Path,
    pub law: Guidance,
    pub heading_filter: Option<HeadingFilter>,
}

impl GuidanceSystem {
    /// The guidance `settings` describe, checked (`what` names them in the errors).
    pub fn from_settings(settings: &GuidanceSettings, what: &str) -> CoreResult<Self> {
        settings.check(what)?;
        Ok(Self::build(settings))
    }

    fn build(settings: &GuidanceSettings) -> Self {
        Self {
            path: Path::build(&settings.path),
            law: Guidance::build(&settings.law),
            heading_filter: settings.heading_filter.as_ref().map(HeadingFilter::build),
        }
    }

    /// The continuous states `[law, psi_f, r_f]` at the start, the vessel at heading `psi0`
    /// (the filter starts at rest at the vessel's heading).
    pub fn initial_state(&self, psi0: f64) -> [f64; GUIDANCE_STATES] {
        let filter = match self.heading_filter {
            Some(_) => HeadingFilter::initial_state(psi0),
            None => [0.0, 0.0],
        };
        [self.law.initial_state, filter[0], filter[1]]
    }

    /// The leg to hold for the next step from `leg` at `eta` (once per step, at its start).
    pub fn advance(&self, leg: usize, eta: &Vector3<f64>) -> usize {
        self.path.advance(leg, eta[0], eta[1])
    }

    /// The guidance at the pose `eta`, the velocity `nu` (body frame, over ground) and the
    /// states `z`, on leg `leg`: its output and the states' derivatives (every RK4 stage).
    #[inline(always)]
    pub fn evaluate(
        &self,
        leg: usize,
        eta: &Vector3<f64>,
        nu: &Vector3<f64>,
        z: &[f64; GUIDANCE_STATES],
    ) -> (GuidanceOutput, [f64; GUIDANCE_STATES]) {
        let point = self.path.locate_stage(leg, eta[0], eta[1]);
        // The speed over ground only where Delta grows with it (a sqrt at every stage).
        let sog = if self.law.lookahead_time == 0.0 {
            0.0
        } else {
            (nu[0] * nu[0] + nu[1] * nu[1]).sqrt()
        };
        let (psi_d, law_dot) = self.law.heading_at(&point, sog, z[0]);
        let (reference, filter_dot) =
            heading_filter::reference(self.heading_filter.as_ref(), psi_d, [z[1], z[2]]);
        (
            GuidanceOutput {
                point,
                psi_d,
                reference,
            },
            [law_dot, filter_dot[0], filter_dot[1]],
        )
    }
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_laws;

//! Line-of-sight guidance laws: the desired heading `psi_d` from the path geometry of
//! [`super::PathPoint`] (path angle `pi_p`, cross-track error `e`, > 0 to starboard), with one
//! internal state per law (NED, angles clockwise positive, rad).
//!
//! The lookahead distance is `Delta = lookahead + lookahead_time * U` (m), `U = hypot(u, v)`
//! the measured speed over ground; MSS (Fossen's Marine Systems Simulator, `LOSchi.m`,
//! `ILOSpsi.m`, `ALOSpsi.m`) takes a constant `Delta` of 2.5 to 10 ship lengths, larger for
//! smoother, slower convergence to the path.
//!
//! - LOS (Fossen 2021, "Handbook of Marine Craft Hydrodynamics and Motion Control", 2nd ed.,
//!   ch. 12, the proportional LOS law with `Kp = 1 / Delta`):
//!
//!   ```text
//!   psi_d = pi_p - atan(e / Delta)
//!   ```
//!   No state. Under a constant current the vessel crabs: a crab angle `beta` (course minus
//!   heading) with the course along the path needs `psi_d = pi_p - beta`, so LOS settles at
//!   `e = Delta tan(beta)`. For a point moving through the water at speed `U_w` with its
//!   heading, in a current `V_c` across a straight path (to starboard), `sin(beta) = V_c / U_w`
//!   and `e = Delta V_c / sqrt(U_w^2 - V_c^2)` (`= Delta V_c / U`, `U` the speed over ground).
//! - ILOS (Borhaug, Pavlov and Pettersen 2008, "Integral LOS control for path following of
//!   underactuated marine surface vessels in the presence of constant ocean currents", CDC):
//!
//!   ```text
//!   psi_d     = pi_p - atan((e + kappa e_int) / Delta)
//!   e_int-dot = Delta e / (Delta^2 + (e + kappa e_int)^2)
//!   ```
//!   State `e_int` (its derivative is dimensionless: `e_int` in s, `kappa >= 0` in m/s). At
//!   rest `e = 0` and `kappa e_int = Delta tan(beta)`.
//! - ALOS (Fossen 2023, "An adaptive line-of-sight (ALOS) guidance law for path following of
//!   aircraft and marine craft", IEEE TCST):
//!
//!   ```text
//!   psi_d        = pi_p - beta_hat - atan(e / Delta)
//!   beta_hat-dot = gamma Delta e / sqrt(Delta^2 + e^2)
//!   ```
//!   State `beta_hat` (rad), the crab-angle estimate, `gamma >= 0` (rad/(m s)). At rest
//!   `e = 0` and `beta_hat = beta`.
//!
//! `psi_d` is wrapped to (-pi, pi]. The state's derivative is the law's: the loop integrates it
//! with the plant (continuous-time control) or over the control period (sampled-data control).

use super::{PathPoint, StagePoint};
use crate::error::{finite, positive, CoreError, CoreResult};
use crate::kinematics::wrap_turns;
use crate::trig;
use serde::Serialize;

/// The settings of a guidance law (`"kind"`: `"los"`, `"ilos"` or `"alos"`), read by the
/// schema (`super::read` holds their reading and defaults).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum LawSettings {
    Los(LosSettings),
    Ilos(IlosSettings),
    Alos(AlosSettings),
}

/// LOS: `psi_d = pi_p - atan(e / Delta)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LosSettings {
    /// The constant part of `Delta` (m), > 0.
    pub lookahead: f64,
    /// The part growing with the speed over ground (s), >= 0. Default 0.
    pub lookahead_time: f64,
}

/// ILOS: LOS on `e + kappa e_int`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IlosSettings {
    /// The constant part of `Delta` (m), > 0.
    pub lookahead: f64,
    /// The part growing with the speed over ground (s), >= 0. Default 0.
    pub lookahead_time: f64,
    /// The integral gain `kappa`, >= 0.
    pub kappa: f64,
    /// `e_int(0)` (m). Default 0.
    pub e_int0: f64,
}

/// ALOS: LOS with an adaptive crab-angle estimate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AlosSettings {
    /// The constant part of `Delta` (m), > 0.
    pub lookahead: f64,
    /// The part growing with the speed over ground (s), >= 0. Default 0.
    pub lookahead_time: f64,
    /// The adaptation gain `gamma`, >= 0.
    pub gamma: f64,
    /// `beta_hat(0)` (rad). Default 0.
    pub beta_hat0: f64,
}

/// Which law, with its gain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LawKind {
    Los,
    Ilos { kappa: f64 },
    Alos { gamma: f64 },
}

/// A guidance law, built from checked [`LawSettings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Guidance {
    pub kind: LawKind,
    /// The constant part of `Delta` (m).
    pub lookahead: f64,
    /// The part of `Delta` per m/s of speed over ground (s).
    pub lookahead_time: f64,
    /// The state's initial value (`e_int(0)`, `beta_hat(0)`; 0 for LOS).
    pub initial_state: f64,
}

fn non_negative(name: String, value: f64) -> CoreResult<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(CoreError::NotNonNegative { name, value })
    }
}

fn check_lookahead(what: &str, lookahead: f64, lookahead_time: f64) -> CoreResult<()> {
    positive(format_args!("{what}.lookahead"), lookahead)?;
    non_negative(format!("{what}.lookahead_time"), lookahead_time)
}

impl LawSettings {
    /// The checks of the settings, named `what` (`"law"`, `"controller.guidance.law"`).
    pub(crate) fn check_named(&self, what: &str) -> CoreResult<()> {
        match self {
            LawSettings::Los(s) => check_lookahead(what, s.lookahead, s.lookahead_time),
            LawSettings::Ilos(s) => {
                check_lookahead(what, s.lookahead, s.lookahead_time)?;
                non_negative(format!("{what}.kappa"), s.kappa)?;
                finite(format_args!("{what}.e_int0"), s.e_int0).map(drop)
            }
            LawSettings::Alos(s) => {
                check_lookahead(what, s.lookahead, s.lookahead_time)?;
                non_negative(format!("{what}.gamma"), s.gamma)?;
                finite(format_args!("{what}.beta_hat0"), s.beta_hat0).map(drop)
            }
        }
    }
}

/// The line-of-sight angle `pi_p - atan(z / Delta)` at the stage's point `p` (see
/// [`Guidance::heading_at`]), not wrapped.
#[inline(always)]
fn line_of_sight(p: &StagePoint, z: f64, delta: f64) -> f64 {
    match p.pi_p {
        Some(pi_p) => pi_p - trig::atan(z / delta),
        None => {
            let (tx, ty) = p.tangent;
            trig::atan2(delta * ty - z * tx, delta * tx + z * ty)
        }
    }
}

impl Guidance {
    /// The law `settings` describe, checked (`what` names them in the errors).
    pub fn from_settings(settings: &LawSettings, what: &str) -> CoreResult<Self> {
        settings.check_named(what)?;
        Ok(Self::build(settings))
    }

    pub(crate) fn build(settings: &LawSettings) -> Self {
        let (kind, lookahead, lookahead_time, initial_state) = match settings {
            LawSettings::Los(s) => (LawKind::Los, s.lookahead, s.lookahead_time, 0.0),
            LawSettings::Ilos(s) => (
                LawKind::Ilos { kappa: s.kappa },
                s.lookahead,
                s.lookahead_time,
                s.e_int0,
            ),
            LawSettings::Alos(s) => (
                LawKind::Alos { gamma: s.gamma },
                s.lookahead,
                s.lookahead_time,
                s.beta_hat0,
            ),
        };
        Self {
            kind,
            lookahead,
            lookahead_time,
            initial_state,
        }
    }

    /// `Delta = lookahead + lookahead_time * U` at the speed over ground `U` (m).
    #[inline]
    pub fn delta(&self, speed_over_ground: f64) -> f64 {
        self.lookahead + self.lookahead_time * speed_over_ground
    }

    /// `(psi_d, state-dot)` at the path point `pp`, the speed over ground `hypot(u, v)` and the
    /// law's state (`e_int` for ILOS, `beta_hat` for ALOS, unused by LOS, whose derivative is 0).
    #[inline(always)]
    pub fn heading(&self, pp: &PathPoint, speed_over_ground: f64, state: f64) -> (f64, f64) {
        self.heading_at(&StagePoint::from(pp), speed_over_ground, state)
    }

    /// [`Guidance::heading`] at a stage's path point `p`. The line-of-sight angle
    /// `pi_p - atan(z / Delta)` (`z = e`, or `e + kappa e_int` for ILOS) is the angle of the
    /// vector `Delta t - z n` from the vessel to the line-of-sight point, `t = (cos pi_p,
    /// sin pi_p)` the path's tangent and `n = (-sin pi_p, cos pi_p)` its normal (the side of
    /// positive `e`): on a line it is computed as `pi_p - atan(z / Delta)`, on an arc (no `pi_p`)
    /// as `atan2(Delta t_y - z t_x, Delta t_x + z t_y)`, one `atan2` in place of the closest
    /// point's `atan2` and the law's `atan`. The two agree to rounding.
    #[inline(always)]
    pub fn heading_at(&self, p: &StagePoint, speed_over_ground: f64, state: f64) -> (f64, f64) {
        let delta = self.delta(speed_over_ground);
        let e = p.e;
        match self.kind {
            LawKind::Los => (wrap_turns(line_of_sight(p, e, delta)), 0.0),
            LawKind::Ilos { kappa } => {
                let z = e + kappa * state;
                let psi_d = wrap_turns(line_of_sight(p, z, delta));
                (psi_d, delta * e / (delta * delta + z * z))
            }
            LawKind::Alos { gamma } => {
                let psi_d = wrap_turns(line_of_sight(p, e, delta) - state);
                (psi_d, gamma * delta * e / (delta * delta + e * e).sqrt())
            }
        }
    }
}

//! Surge and heading laws on the two degrees of freedom a water-jet actuates: the force `X` and
//! the moment `N` that make the surge speed `u` follow `u_d` and the heading `psi` follow
//! `psi_d`, for an underactuated vessel following a path (the guidance gives `psi_d`, `r_d`,
//! `r_d-dot`; the path gives `u_d`, `u_d-dot`). The derivations are in `docs/surge_heading.md`.
//!
//! - [`pid`]: a PID heading autopilot with a PI surge-speed loop and model feed-forward
//!   (Fossen 2021, ch. 15-16), the baseline.
//! - [`dobsmc`]: the paper's DOB-SMC (15)-(18) with the observer (19)-(21) restricted to surge
//!   and yaw.
//!
//! # Frames and signs
//! NED: `x` north, `y` east, `psi` from north, clockwise positive; `nu = (u, v, r)` in the body
//! frame, `r = psi-dot`. `X > 0` pushes forward, `N > 0` turns clockwise (raises `r`). The
//! errors are `e_u = u - u_d`, `e_psi = wrap(psi - psi_d)` in `(-pi, pi]` and `e_r = r - r_d`:
//! a heading clockwise of the desired one (`e_psi > 0`) calls for `N < 0`.
//!
//! # Evaluation
//! A law is a pure function of the measurement `(nu, psi)`, the reference [`SurgeHeadingRef`]
//! and its internal states ([`LawState`], at most [`MAX_STATES`] = 3 floats; [`pid`] and
//! [`dobsmc`] use 2, the third stays 0). It returns `(X, N)`, the states' time derivative and,
//! for [`dobsmc`], the disturbance estimate `(d_X, d_N)`: evaluated at every RK4 stage under
//! continuous-time control, at the control instants under sampled-data control, as the other
//! controllers are.
//!
//! # The sway force
//! The jet cannot make `N` without a sway force: by (7) `Y = -T sin delta = -N / x_delta`. The
//! laws take the actuator's sway per unit of yaw moment at construction (`jet_x_delta`:
//! `Some(x_delta)` for a water-jet, `Y = -N / x_delta`; `None` for `Y = 0`, a fully actuated
//! vessel or ideal actuators), and [`SurgeHeadingOutput::tau`] gives the body force the law
//! expects the plant to get, `(X, Y, N)`. [`SurgeHeadingLaw::state_dot_applied`] corrects the
//! observer for the force the plant actually got (limits, a lag), as C3 does.

pub mod dobsmc;
pub mod pid;

#[cfg(test)]
mod tests;

pub use dobsmc::{SurgeHeadingDobSmc, SurgeHeadingDobSmcSpec};
pub use pid::{SurgeHeadingPid, SurgeHeadingPidSpec};

use crate::error::{CoreError, CoreResult};
use crate::schema::{self, Value};
use crate::vessel::Vessel;
use nalgebra::{Vector2, Vector3};

/// The most internal states a surge/heading law has.
pub const MAX_STATES: usize = 3;

/// A surge/heading law's internal states (unused entries stay 0).
pub type LawState = Vector3<f64>;

/// What the guidance and the path ask of the two actuated degrees of freedom at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SurgeHeadingRef {
    /// Desired surge speed (m/s).
    pub u_d: f64,
    /// Its time derivative (m/s^2).
    pub u_d_dot: f64,
    /// Desired heading (rad, NED, clockwise from north).
    pub psi_d: f64,
    /// Desired yaw rate (rad/s), `psi_d-dot` (from the guidance's reference filter).
    pub r_d: f64,
    /// Its time derivative (rad/s^2).
    pub r_d_dot: f64,
}

/// What a surge/heading law returns at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurgeHeadingOutput {
    /// Commanded surge force `X` (N).
    pub x: f64,
    /// Commanded yaw moment `N` (N m).
    pub n: f64,
    /// Time derivative of the law's states.
    pub state_dot: LawState,
    /// The disturbance estimate `(d_X, d_N)` for a law with an observer (zero otherwise).
    pub d_hat: Vector2<f64>,
}

impl SurgeHeadingOutput {
    /// The body force `(X, Y, N)` the law expects the plant to get: `Y = -N / x_delta` for a
    /// water-jet at `jet_x_delta = Some(x_delta)`, `Y = 0` for `None`.
    #[inline]
    pub fn tau(&self, jet_x_delta: Option<f64>) -> Vector3<f64> {
        Vector3::new(self.x, sway_per_yaw(jet_x_delta) * self.n, self.n)
    }
}

/// `Y / N` of the actuator: `-1 / x_delta` for a water-jet, 0 without one.
#[inline]
pub fn sway_per_yaw(jet_x_delta: Option<f64>) -> f64 {
    jet_x_delta.map_or(0.0, |x| -1.0 / x)
}

/// A surge/heading law (the module doc says what it sees and returns).
pub trait SurgeHeadingLaw {
    /// How many of the [`MAX_STATES`] states the law uses.
    fn states(&self) -> usize;
    /// Whether [`SurgeHeadingOutput::d_hat`] is meaningful.
    fn has_observer(&self) -> bool;
    /// The states at `t = 0` for the initial measured `nu`.
    fn initial_state(&self, nu: &Vector3<f64>) -> LawState;
    /// `(X, N)`, the states' derivative and the estimate, at the measured `nu` and `psi`.
    fn control(
        &self,
        nu: &Vector3<f64>,
        psi: f64,
        reference: &SurgeHeadingRef,
        state: &LawState,
    ) -> SurgeHeadingOutput;
    /// [`SurgeHeadingLaw::control`], and the nominal model's `(C(nu) + D(nu)) nu` at the
    /// measured `nu` if the law computed it on the way (the loop can then spare the plant
    /// computing it again when the model is the plant, as for C3). Default: `None`.
    #[inline]
    fn control_with_forces(
        &self,
        nu: &Vector3<f64>,
        psi: f64,
        reference: &SurgeHeadingRef,
        state: &LawState,
    ) -> (SurgeHeadingOutput, Option<Vector3<f64>>) {
        (self.control(nu, psi, reference, state), None)
    }
    /// The states' derivative when the plant got the body force `applied` instead of
    /// [`SurgeHeadingOutput::tau`]. Default: `out.state_dot` unchanged.
    #[inline]
    fn state_dot_applied(&self, out: &SurgeHeadingOutput, applied: &Vector3<f64>) -> LawState {
        let _ = applied;
        out.state_dot
    }
}

/// The built-in surge/heading laws, for dispatch at the top of a run.
#[derive(Debug, Clone, PartialEq)]
pub enum SurgeHeading {
    Pid(SurgeHeadingPid),
    DobSmc(SurgeHeadingDobSmc),
}

/// The `kind`s of [`from_settings`].
pub const KINDS: &[&str] = &["pid", "dobsmc"];

/// The law the settings `value` (a map with its `kind`, `"pid"` or `"dobsmc"`) describe,
/// checked; `what` names the setting in the errors (`"controller.law"`), `model` is the nominal
/// vessel and `jet_x_delta` the actuator's sway (module doc).
pub fn from_settings(
    value: &Value,
    what: &str,
    model: &Vessel,
    jet_x_delta: Option<f64>,
) -> CoreResult<SurgeHeading> {
    match schema::kind(value, what)? {
        "pid" => {
            let spec: SurgeHeadingPidSpec = schema::read(value, what, &["kind"])?;
            Ok(SurgeHeading::Pid(SurgeHeadingPid::from_spec(&spec, model)))
        }
        "dobsmc" => {
            let spec: SurgeHeadingDobSmcSpec = schema::read(value, what, &["kind"])?;
            Ok(SurgeHeading::DobSmc(SurgeHeadingDobSmc::from_spec(
                &spec,
                model.clone(),
                jet_x_delta,
            )?))
        }
        other => Err(CoreError::UnknownChoice {
            name: what.into(),
            got: format!("'{other}'"),
            expected: schema::choices(KINDS),
        }),
    }
}

macro_rules! dispatch {
    ($self:expr, $law:ident => $body:expr) => {
        match $self {
            SurgeHeading::Pid($law) => $body,
            SurgeHeading::DobSmc($law) => $body,
        }
    };
}

impl SurgeHeadingLaw for SurgeHeading {
    fn states(&self) -> usize {
        dispatch!(self, l => l.states())
    }
    fn has_observer(&self) -> bool {
        dispatch!(self, l => l.has_observer())
    }
    fn initial_state(&self, nu: &Vector3<f64>) -> LawState {
        dispatch!(self, l => l.initial_state(nu))
    }
    #[inline(always)]
    fn control(
        &self,
        nu: &Vector3<f64>,
        psi: f64,
        reference: &SurgeHeadingRef,
        state: &LawState,
    ) -> SurgeHeadingOutput {
        dispatch!(self, l => l.control(nu, psi, reference, state))
    }
    #[inline(always)]
    fn control_with_forces(
        &self,
        nu: &Vector3<f64>,
        psi: f64,
        reference: &SurgeHeadingRef,
        state: &LawState,
    ) -> (SurgeHeadingOutput, Option<Vector3<f64>>) {
        dispatch!(self, l => l.control_with_forces(nu, psi, reference, state))
    }
    #[inline(always)]
    fn state_dot_applied(&self, out: &SurgeHeadingOutput, applied: &Vector3<f64>) -> LawState {
        dispatch!(self, l => l.state_dot_applied(out, applied))
    }
}

/// `value` finite and `>= 0`, else [`CoreError::NotNonNegative`] naming `name`.
pub(crate) fn non_negative(name: impl std::fmt::Display, value: f64) -> CoreResult<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(CoreError::NotNonNegative {
            name: name.to_string(),
            value,
        })
    }
}

/// A jet's `x_delta`, if any: finite and nonzero (the sway `-N / x_delta` exists).
pub(crate) fn check_jet(jet_x_delta: Option<f64>) -> CoreResult<()> {
    if let Some(x) = jet_x_delta {
        crate::error::finite("actuator.x_delta", x)?;
        if x == 0.0 {
            return Err(CoreError::Setting {
                name: "actuator.x_delta".into(),
                detail: "must be nonzero for a yaw moment (the jet's sway force is -N / x_delta), \
                         got 0"
                    .into(),
            });
        }
    }
    Ok(())
}

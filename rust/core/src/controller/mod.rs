//! Tracking controllers. Each evaluates `tau` from the measured state and the reference, and the
//! time derivative of its own internal states, which the simulation integrates together with the
//! plant (continuous-time control, evaluated at every RK4 stage).
//!
//! - [`dobsmc`]: C3, the paper's sliding-mode controller (15)-(18) with the observer (19)-(21).
//! - [`pid`]: C2, the PID law (42).
//! - [`adsc`]: C1, an adaptive dynamic-surface controller on an identified linear model
//!   (a reconstruction of the paper's reference [11]).
//! - [`open_loop`]: a constant force, for open-loop experiments (identification).
//! - [`callback`]: a law defined outside the core (a C function, a Python callable).

pub mod adsc;
pub mod callback;
pub mod dobsmc;
pub mod open_loop;
pub mod path_following;
pub mod pid;
pub mod surge_heading;

pub use adsc::{Adsc, AdscSpec};
pub use dobsmc::{DobSmc, DobSmcSpec};
pub use open_loop::{OpenLoop, OpenLoopSpec};
pub use path_following::{PathFollowing, PathFollowingSpec};
pub use pid::{Pid, PidSpec};

use crate::error::{CoreError, CoreResult};
use crate::kinematics::Rotation;
use crate::reference::RefSample;
use crate::schema::{self, Value};
use crate::vessel::Vessel;
use nalgebra::{SVector, Vector3};

/// Number of internal controller states the simulation state vector reserves.
pub const CTRL_STATES: usize = 6;

/// A controller's internal state (observer `Z`, PID integral, ...); unused entries stay zero.
pub type CtrlState = SVector<f64, CTRL_STATES>;

/// What a controller sees at one instant.
#[derive(Debug, Clone, Copy)]
pub struct Measurement<'a> {
    pub t: f64,
    pub eta: Vector3<f64>,
    pub nu: Vector3<f64>,
    pub reference: &'a RefSample,
    /// `R(psi)` of (2) at `psi = eta[2]`, computed once for the controller and the plant.
    pub rot: Rotation,
}

impl<'a> Measurement<'a> {
    /// The measurement at `t`, with `R(eta[2])`.
    #[inline]
    pub fn new(t: f64, eta: Vector3<f64>, nu: Vector3<f64>, reference: &'a RefSample) -> Self {
        Self::with_rotation(t, eta, nu, reference, Rotation::new(eta[2]))
    }

    /// The measurement with `rot` already computed (it must be `Rotation::new(eta[2])`): the
    /// paper's loop computes it a stage ahead, off the chain of dependent operations.
    #[inline]
    pub fn with_rotation(
        t: f64,
        eta: Vector3<f64>,
        nu: Vector3<f64>,
        reference: &'a RefSample,
        rot: Rotation,
    ) -> Self {
        Self {
            t,
            eta,
            nu,
            reference,
            rot,
        }
    }
}

/// What a controller returns at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Commanded body-frame force and moment.
    pub tau: Vector3<f64>,
    /// Time derivative of the controller's internal state.
    pub state_dot: CtrlState,
    /// The disturbance estimate, for controllers with an observer (zero otherwise).
    pub d_hat: Vector3<f64>,
}

/// A continuous-time tracking controller.
pub trait Controller {
    /// Whether the law follows a path: it has a discrete state ([`Controller::discrete_update`])
    /// and the path quantities of [`Controller::path_record`] (false: neither is called, and
    /// the loop compiles them away).
    const PATH: bool = false;
    /// Whether [`ControlOutput::d_hat`] is meaningful.
    fn has_observer(&self) -> bool;
    /// Internal state at `t = 0` for the initial measurement.
    fn initial_state(&self, m: &Measurement<'_>) -> CtrlState;
    /// Control output and internal-state derivative.
    fn control(&self, m: &Measurement<'_>, state: &CtrlState) -> ControlOutput;
    /// The nominal model whose `(C(nu) + D(nu)) nu` [`Controller::control_with_forces`] hands
    /// back, if the law evaluates them. Default: none.
    fn nominal_model(&self) -> Option<&Vessel> {
        None
    }
    /// [`Controller::control`], and the nominal model's `(C(nu) + D(nu)) nu` at the measured
    /// `nu` if the law computed them on the way (the loop then spares the plant computing them
    /// again when that model is the plant, [`crate::vessel::VesselDynamics::same_velocity_forces`]).
    /// Default: `control`, and `None`.
    #[inline(always)]
    fn control_with_forces(
        &self,
        m: &Measurement<'_>,
        state: &CtrlState,
    ) -> (ControlOutput, Option<Vector3<f64>>) {
        (self.control(m, state), None)
    }
    /// Internal-state derivative when the plant received `applied` instead of the commanded
    /// `out.tau` (actuator limits, see [`crate::actuator`]). Default: `out.state_dot` unchanged.
    #[inline]
    fn state_dot_applied(&self, out: &ControlOutput, applied: &Vector3<f64>) -> CtrlState {
        let _ = applied;
        out.state_dot
    }
    /// The law's discrete update at the start of a step (continuous-time control) or at a
    /// control instant (sampled-data), on its states `state` (a path follower's leg). Only
    /// called when [`Controller::PATH`]. Default: none.
    #[inline(always)]
    fn discrete_update(&self, m: &Measurement<'_>, state: &mut CtrlState) {
        let _ = (m, state);
    }
    /// A path follower's `[e, s, leg, psi_d]` at `m` with states `state` (cross-track error,
    /// along-track distance from the path's start, leg index, desired heading), recorded with
    /// each sample, and the reference its records and indices take: the path's closest point
    /// with the desired heading, `eta_d = (x_p, y_p, psi_d)`, moving along the path at the
    /// path's speed (`eta_d-dot = (U_d cos pi_p, U_d sin pi_p, r_ref)`). Only called when
    /// [`Controller::PATH`]. Default: zeros.
    fn path_record(&self, m: &Measurement<'_>, state: &CtrlState) -> ([f64; 4], RefSample) {
        let _ = (m, state);
        ([0.0; 4], RefSample::default())
    }
}

/// The controllers the core knows, for dispatch at the top of a run (built once per run, so the
/// size difference between variants does not matter).
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum ControllerSpec {
    DobSmc(DobSmc),
    Pid(Pid),
    Adsc(Adsc),
    OpenLoop(OpenLoop),
    PathFollowing(PathFollowing),
}

/// Binds `$c` to the concrete controller inside `$spec` and evaluates `$body` (the one place
/// that lists the controllers the core is compiled for).
#[macro_export]
macro_rules! with_controller {
    ($spec:expr, $c:ident => $body:expr) => {
        match $spec {
            $crate::controller::ControllerSpec::DobSmc($c) => $body,
            $crate::controller::ControllerSpec::Pid($c) => $body,
            $crate::controller::ControllerSpec::Adsc($c) => $body,
            $crate::controller::ControllerSpec::OpenLoop($c) => $body,
            $crate::controller::ControllerSpec::PathFollowing($c) => $body,
        }
    };
}

impl ControllerSpec {
    /// One evaluation of the law at `m`: its initial state at this measurement, and the output
    /// with internal state `state` (default: that initial state).
    pub fn evaluate(
        &self,
        m: &Measurement<'_>,
        state: Option<&CtrlState>,
    ) -> (CtrlState, ControlOutput) {
        with_controller!(self, c => {
            let z0 = c.initial_state(m);
            (z0, c.control(m, state.unwrap_or(&z0)))
        })
    }

    /// The controller for a run whose actuator is a water-jet at `jet_x_delta` (`None`: no
    /// jet): a path follower's command gets the sway force the jet makes with its yaw moment
    /// (the others are unchanged).
    pub fn for_jet(&self, jet_x_delta: Option<f64>) -> CoreResult<Self> {
        match self {
            Self::PathFollowing(pf) => Ok(Self::PathFollowing(pf.for_jet(jet_x_delta)?)),
            other => Ok(other.clone()),
        }
    }

    /// Whether the controller follows a path (its records have the path's columns).
    pub fn follows_path(&self) -> bool {
        matches!(self, Self::PathFollowing(_))
    }

    /// The nominal model the controller was built with, if any.
    pub fn model(&self) -> Option<&Vessel> {
        with_controller!(self, c => c.nominal_model())
    }
}

/// How errors name a controller's settings.
const WHAT: &str = "controller";

use crate::schema::with_kind;

/// The readers of the built-in controllers' settings, from one list of `kind => spec type =>
/// builder`: [`KINDS`], [`from_settings`], [`normalise`] and [`defaults`].
macro_rules! controller_kinds {
    ($($name:literal => $spec:ty => $build:expr),* $(,)?) => {
        /// The `kind`s of the built-in controllers' settings.
        pub const KINDS: &[&str] = &[$($name),*];

        fn unknown(kind: &str) -> CoreError {
            CoreError::UnknownChoice {
                name: WHAT.into(),
                got: format!("'{kind}'"),
                expected: schema::choices(KINDS),
            }
        }

        /// The controller the settings `value` (a map with its `kind`) describe, checked;
        /// `model` is the nominal vessel of a controller that has one (C3).
        pub fn from_settings(value: &Value, model: Option<Vessel>) -> CoreResult<ControllerSpec> {
            match schema::kind(value, WHAT)? {
                $($name => {
                    let spec: $spec = schema::read(value, WHAT, &["kind"])?;
                    ($build)(&spec, model)
                })*
                other => Err(unknown(other)),
            }
        }

        /// The settings `value` checked and written back whole: `kind` first, then every field
        /// (the defaults filled in, a scalar gain spread to its 3 values).
        pub fn normalise(value: &Value) -> CoreResult<Value> {
            let kind = schema::kind(value, WHAT)?;
            let fields = match kind {
                $($name => schema::write(&schema::read::<$spec>(value, WHAT, &["kind"])?),)*
                other => return Err(unknown(other)),
            };
            Ok(with_kind(kind, fields))
        }

        /// The default settings of `kind` (the paper's gains), written whole.
        pub fn defaults(kind: &str) -> CoreResult<Value> {
            match kind {
                $($name => Ok(with_kind(kind, schema::write(&<$spec>::default()))),)*
                other => Err(unknown(other)),
            }
        }
    };
}

controller_kinds! {
    "dobsmc" => DobSmcSpec => |s: &DobSmcSpec, model: Option<Vessel>| {
        let model = model.ok_or(CoreError::NoModel)?;
        Ok(ControllerSpec::DobSmc(DobSmc::from_spec(s, model)?))
    },
    "pid" => PidSpec => |s: &PidSpec, _: Option<Vessel>| Ok(ControllerSpec::Pid(Pid::from_spec(s))),
    "adsc" => AdscSpec => |s: &AdscSpec, _: Option<Vessel>| Ok(ControllerSpec::Adsc(Adsc::from_spec(s)?)),
    "open_loop" => OpenLoopSpec => |s: &OpenLoopSpec, _: Option<Vessel>| {
        Ok(ControllerSpec::OpenLoop(OpenLoop::new(s.tau.0)?))
    },
    "path_following" => PathFollowingSpec => |s: &PathFollowingSpec, model: Option<Vessel>| {
        let model = model.ok_or(CoreError::NoModel)?;
        Ok(ControllerSpec::PathFollowing(PathFollowing::from_spec(s, model)?))
    },
}

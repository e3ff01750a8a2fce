//! C2: the PID law (42) of the paper,
//!
//! ```text
//! tau = R(psi)^-1 ( Kp (eta_d - eta) + Kd (eta_d-dot - eta-dot) + Ki xi ),   xi-dot = eta_d - eta
//! ```
//! with `eta-dot = R(psi) nu` (1) and the heading error wrapped to (-pi, pi]. The integral `xi`
//! is the controller's internal state; it starts at `xi0` (zero by default).
//!
//! The paper leaves two readings of (42) open, offered as options (the defaults are (42) as
//! printed, above):
//!
//! - [`IntegralFrame::Body`]: the integral is kept in the body frame,
//!   `xi-dot = R(psi)^T (eta_d - eta)` and `tau = R(psi)^T (Kp e + Kd e-dot) + Ki xi`;
//! - [`Derivative::Measurement`]: the derivative acts on the measurement alone,
//!   `Kd (-eta-dot)` in place of `Kd (eta_d-dot - eta-dot)` (no derivative kick from the
//!   reference).

use super::{ControlOutput, Controller, CtrlState, Measurement};
use crate::error::{all_finite, CoreResult};
use crate::kinematics::pose_error;
use crate::schema::{Diag3, Setting};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// C2's settings, as the Python class `usvcore.Pid` and the scenario files give them (the
/// schema's one definition of their names, defaults and checks). Defaults: the paper's gains and
/// (42) as printed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PidSpec {
    /// Diagonal of `Kp`. Paper: 100.
    pub kp: Diag3,
    /// Diagonal of `Kd`. Paper: 100.
    pub kd: Diag3,
    /// Diagonal of `Ki`. Paper: 20.
    pub ki: Diag3,
    /// The frame of the integral.
    pub integral_frame: IntegralFrame,
    /// What the derivative term acts on.
    pub derivative: Derivative,
    /// The integral's initial value `xi(0)`.
    pub xi0: Diag3,
}

impl Default for PidSpec {
    fn default() -> Self {
        Self {
            kp: Diag3::repeat(100.0),
            kd: Diag3::repeat(100.0),
            ki: Diag3::repeat(20.0),
            integral_frame: IntegralFrame::Earth,
            derivative: Derivative::Error,
            xi0: Diag3::repeat(0.0),
        }
    }
}

/// Every value is a finite number or one of its choices: the types check it all.
impl Setting for PidSpec {
    fn check(&self, _what: &str) -> CoreResult<()> {
        Ok(())
    }
}

/// The frame the integral of (42) is kept in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IntegralFrame {
    /// `xi-dot = eta_d - eta`, `Ki xi` rotated with the rest: (42) as printed.
    #[default]
    Earth,
    /// `xi-dot = R(psi)^T (eta_d - eta)`, `Ki xi` added in the body frame.
    Body,
}

crate::named::named_choices!(IntegralFrame, "controller.integral_frame", "earth" => Earth, "body" => Body);

/// What the derivative term of (42) differentiates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Derivative {
    /// `Kd (eta_d-dot - eta-dot)`: the error, (42) as printed.
    #[default]
    Error,
    /// `-Kd eta-dot`: the measurement alone.
    Measurement,
}

crate::named::named_choices!(Derivative, "controller.derivative", "error" => Error, "measurement" => Measurement);

/// PID gains (diagonal) and the readings of (42).
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    pub kp: Vector3<f64>,
    pub kd: Vector3<f64>,
    pub ki: Vector3<f64>,
    /// The frame of the integral ([`IntegralFrame::Earth`], as printed, by default).
    pub integral_frame: IntegralFrame,
    /// What the derivative term acts on ([`Derivative::Error`], as printed, by default).
    pub derivative: Derivative,
    /// The integral's initial value (zero by default).
    pub xi0: Vector3<f64>,
}

impl Pid {
    /// The paper's gains: [`PidSpec::default`] (`Kp = Kd = diag(100)`, `Ki = diag(20)`, (42) as
    /// printed, `xi0 = 0`).
    pub fn paper() -> Self {
        Self::from_spec(&PidSpec::default())
    }

    /// C2 with the settings `spec`.
    pub fn from_spec(spec: &PidSpec) -> Self {
        Self {
            kp: spec.kp.0,
            kd: spec.kd.0,
            ki: spec.ki.0,
            integral_frame: spec.integral_frame,
            derivative: spec.derivative,
            xi0: spec.xi0.0,
        }
    }

    /// The law (42) as printed with gains `kp`, `kd`, `ki` and `xi0 = 0`.
    pub fn new(kp: Vector3<f64>, kd: Vector3<f64>, ki: Vector3<f64>) -> Self {
        Self {
            kp,
            kd,
            ki,
            integral_frame: IntegralFrame::Earth,
            derivative: Derivative::Error,
            xi0: Vector3::zeros(),
        }
    }

    /// Check the gains and the initial integral are finite.
    pub fn validate(&self) -> CoreResult<()> {
        all_finite("controller.kp", self.kp.as_slice())?;
        all_finite("controller.kd", self.kd.as_slice())?;
        all_finite("controller.ki", self.ki.as_slice())?;
        all_finite("controller.xi0", self.xi0.as_slice())
    }
}

impl Controller for Pid {
    fn has_observer(&self) -> bool {
        false
    }

    fn initial_state(&self, _m: &Measurement<'_>) -> CtrlState {
        let mut z = CtrlState::zeros();
        z.fixed_rows_mut::<3>(0).copy_from(&self.xi0);
        z
    }

    #[inline(always)] // one call site per loop: inside the stage evaluation
    fn control(&self, m: &Measurement<'_>, state: &CtrlState) -> ControlOutput {
        let rot = m.rot;
        // eta_d - eta, heading wrapped.
        let err = -pose_error(&m.eta, &m.reference.eta);
        let err_dot = match self.derivative {
            Derivative::Error => m.reference.eta_dot - rot.apply(&m.nu),
            Derivative::Measurement => -rot.apply(&m.nu),
        };
        let xi = Vector3::new(state[0], state[1], state[2]);
        let mut state_dot = CtrlState::zeros();
        let tau = match self.integral_frame {
            IntegralFrame::Earth => {
                let earth = self.kp.component_mul(&err)
                    + self.kd.component_mul(&err_dot)
                    + self.ki.component_mul(&xi);
                state_dot.fixed_rows_mut::<3>(0).copy_from(&err);
                rot.apply_transpose(&earth)
            }
            IntegralFrame::Body => {
                let earth = self.kp.component_mul(&err) + self.kd.component_mul(&err_dot);
                state_dot
                    .fixed_rows_mut::<3>(0)
                    .copy_from(&rot.apply_transpose(&err));
                rot.apply_transpose(&earth) + self.ki.component_mul(&xi)
            }
        };
        ControlOutput {
            tau,
            state_dot,
            d_hat: Vector3::zeros(),
        }
    }
}

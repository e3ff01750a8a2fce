//! C2: the PID law (42) of the paper,
//!
//! ```text
//! tau = R(psi)^-1 ( Kp (eta_d - eta) + Kd (eta_d-dot - eta-dot) + Ki xi ),   xi-dot = eta_d - eta
//! ```
//! with `eta-dot = R(psi) nu` (1) and the heading error wrapped to (-pi, pi]. The integral `xi`
//! starts at zero and is the controller's internal state.

use super::{ControlOutput, Controller, CtrlState, Measurement};
use crate::error::{all_finite, CoreResult};
use crate::kinematics::pose_error;
use nalgebra::Vector3;

/// PID gains (diagonal).
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    pub kp: Vector3<f64>,
    pub kd: Vector3<f64>,
    pub ki: Vector3<f64>,
}

impl Pid {
    /// The paper's gains: `Kp = Kd = diag(100)`, `Ki = diag(20)`.
    pub fn paper() -> Self {
        Self {
            kp: Vector3::repeat(100.0),
            kd: Vector3::repeat(100.0),
            ki: Vector3::repeat(20.0),
        }
    }

    /// Check the gains are finite.
    pub fn validate(&self) -> CoreResult<()> {
        all_finite("controller.kp", self.kp.as_slice())?;
        all_finite("controller.kd", self.kd.as_slice())?;
        all_finite("controller.ki", self.ki.as_slice())
    }
}

impl Controller for Pid {
    fn has_observer(&self) -> bool {
        false
    }

    fn initial_state(&self, _m: &Measurement<'_>) -> CtrlState {
        CtrlState::zeros()
    }

    #[inline(always)] // one call site per loop: inside the stage evaluation
    fn control(&self, m: &Measurement<'_>, state: &CtrlState) -> ControlOutput {
        let rot = m.rot;
        // eta_d - eta, heading wrapped.
        let err = -pose_error(&m.eta, &m.reference.eta);
        let err_dot = m.reference.eta_dot - rot.apply(&m.nu);
        let xi = Vector3::new(state[0], state[1], state[2]);
        let earth = self.kp.component_mul(&err)
            + self.kd.component_mul(&err_dot)
            + self.ki.component_mul(&xi);
        let tau = rot.apply_transpose(&earth);
        let mut state_dot = CtrlState::zeros();
        state_dot.fixed_rows_mut::<3>(0).copy_from(&err);
        ControlOutput {
            tau,
            state_dot,
            d_hat: Vector3::zeros(),
        }
    }
}

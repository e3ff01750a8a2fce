//! A constant body-frame force, no feedback: `tau(t) = tau_0`. For open-loop experiments such
//! as the step responses that identify C1's model (Python, `usvcore.identify`): start the
//! plant at an equilibrium and apply the stepped force from `t = 0`. The water-jet inputs
//! `(T, delta)` of (7) map to `tau_0` by [`crate::vessel::waterjet_tau`].

use super::{ControlOutput, Controller, CtrlState, Measurement};
use crate::error::{all_finite, CoreResult};
use crate::schema::{Diag3, Setting};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The open loop's setting, as the Python class `usvcore.OpenLoop` and the scenario files give
/// it: the force `tau` (default 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OpenLoopSpec {
    /// Body-frame force and moment `[X, Y, N]`.
    pub tau: Diag3,
}

impl Default for OpenLoopSpec {
    fn default() -> Self {
        Self {
            tau: Diag3::repeat(0.0),
        }
    }
}

/// A finite force: the type checks it.
impl Setting for OpenLoopSpec {
    fn check(&self, _what: &str) -> CoreResult<()> {
        Ok(())
    }
}

/// Open loop: the same force at every instant.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenLoop {
    /// Body-frame force and moment `[X, Y, N]`.
    pub tau: Vector3<f64>,
}

impl OpenLoop {
    /// Build and validate (finite).
    pub fn new(tau: Vector3<f64>) -> CoreResult<Self> {
        all_finite("controller.tau", tau.as_slice())?;
        Ok(Self { tau })
    }
}

impl Controller for OpenLoop {
    fn has_observer(&self) -> bool {
        false
    }

    fn initial_state(&self, _m: &Measurement<'_>) -> CtrlState {
        CtrlState::zeros()
    }

    #[inline(always)] // one call site per loop: inside the stage evaluation
    fn control(&self, _m: &Measurement<'_>, _state: &CtrlState) -> ControlOutput {
        ControlOutput {
            tau: self.tau,
            state_dot: CtrlState::zeros(),
            d_hat: Vector3::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::ControllerSpec;
    use crate::disturbance::Disturbance;
    use crate::reference::{RefSample, TimeGrid};
    use crate::simulation::{simulate, RunConfig};
    use crate::vessel::{Vessel, VesselParams};

    #[test]
    fn surge_step_is_the_first_order_response_of_9() {
        // Paper preset, v = r = 0: m11 u-dot = X_u u + T exactly, so
        // u(t) = u_inf + (u0 - u_inf) exp(-t / T_u), u_inf = T / -X_u, T_u = m11 / -X_u.
        let v = Vessel::new(VesselParams::paper(), "vessel").unwrap();
        let thrust = 3.0;
        let grid = TimeGrid::new(1e-2, 40.0).unwrap();
        let reference = vec![RefSample::default(); grid.n_stages() as usize];
        let cfg = RunConfig::new(
            v,
            Disturbance::none(),
            ControllerSpec::OpenLoop(OpenLoop::new(Vector3::new(thrust, 0.0, 0.0)).unwrap()),
            grid,
            Vector3::zeros(),
            Vector3::new(1.0, 0.0, 0.0),
        );
        let out = simulate(&cfg, &reference).unwrap();
        let (x_u, m11) = (-0.72253, 25.8);
        let u_inf = thrust / -x_u;
        for (i, &t) in out.records.t.iter().enumerate() {
            let want = u_inf + (1.0 - u_inf) * (-t * -x_u / m11).exp();
            assert!((out.records.nu[3 * i] - want).abs() < 1e-10, "t = {t}");
            assert_eq!(out.records.nu[3 * i + 1], 0.0);
            assert_eq!(out.records.tau[3 * i], thrust);
        }
    }

    #[test]
    fn non_finite_force_is_named() {
        let err = OpenLoop::new(Vector3::new(0.0, f64::INFINITY, 0.0)).unwrap_err();
        assert_eq!(err.to_string(), "controller.tau[1] must be finite, got inf");
    }
}

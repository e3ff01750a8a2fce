//! A built-in controller run one control instant at a time by the caller (who steps the plant
//! with [`crate::simulation::plant_step`]): [`ControlStepper`] is the sampled-data stage
//! ([`Sampled`], its update and its hold) fed the measurement by the caller. At each instant
//! `t_k`:
//!
//! 1. the law gives `tau_c` and `z-dot` from the measurement and the reference at `t_k`
//!    (C3 (15)-(21), C2 (42), C1, open loop);
//! 2. the actuator delivers `tau = A(tau_c, tau_{k-1})` over the period `T_c`;
//! 3. the controller states take the Euler step `z += T_c z-dot` (with the delivered force
//!    seen by an observer).
//!
//! The states start at the law's initial state for the first measurement. Holding each `tau`
//! for `T_c` in a [`crate::simulation::plant_step::PlantStepper`] gives the loop of
//! `simulate(..., sampling = SampledControl(T_c))` without noise or delay.

use crate::actuator::Actuator;
use crate::controller::{Controller, ControllerSpec, CtrlState, OpenLoop};
use crate::error::{all_finite, finite, positive, CoreError, CoreResult};
use crate::reference::RefSample;
use crate::simulation::config::State;
use crate::simulation::stages::{ActuatorCounts, Sampled, SamplingStage};
use crate::with_controller;
use nalgebra::Vector3;

/// What one control instant gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlUpdate {
    /// The force the actuator delivers (hold it over the period).
    pub tau: Vector3<f64>,
    /// The law's command.
    pub tau_command: Vector3<f64>,
    /// The observer's estimate (zero without an observer).
    pub d_hat: Vector3<f64>,
}

/// What [`ControlStepper::update`] leaves in `spec` while it runs the law taken out of it.
const PLACEHOLDER: ControllerSpec = ControllerSpec::OpenLoop(OpenLoop {
    tau: Vector3::new(0.0, 0.0, 0.0),
});

/// A controller evaluated one control instant at a time (see the module docs).
#[derive(Debug, Clone)]
pub struct ControlStepper {
    spec: ControllerSpec,
    actuator: Actuator,
    /// The controller states and the held output, updated as sampled-data control updates them.
    stage: Sampled,
    started: bool,
}

impl ControlStepper {
    /// `spec` updated every `period` seconds through `actuator`.
    pub fn new(spec: ControllerSpec, actuator: Actuator, period: f64) -> CoreResult<Self> {
        positive("period", period)?;
        finite("period", period)?;
        actuator.validate(true)?;
        let stage = Sampled::exact(period, actuator.initial());
        Ok(Self {
            spec,
            actuator,
            stage,
            started: false,
        })
    }

    /// Forget the states: the next update starts the controller afresh.
    pub fn reset(&mut self) {
        self.stage = Sampled::exact(self.period(), self.actuator.initial());
        self.started = false;
    }

    /// The controller's states now (zero before the first update).
    pub fn states(&self) -> &CtrlState {
        self.stage.states()
    }

    /// The control period.
    pub fn period(&self) -> f64 {
        self.stage.period()
    }

    /// The update at the control instant `t` from the measurement `(eta, nu)` and the
    /// reference `r` at `t`. A non-finite command, delivered force, estimate or next state
    /// (from finite input: the loop has diverged) is an error, and the stepper is left as it
    /// was.
    pub fn update(
        &mut self,
        t: f64,
        eta: &Vector3<f64>,
        nu: &Vector3<f64>,
        r: &RefSample,
    ) -> CoreResult<ControlUpdate> {
        let spec = std::mem::replace(&mut self.spec, PLACEHOLDER);
        let out = with_controller!(&spec, c => self.update_with(c, t, eta, nu, r));
        self.spec = spec;
        out
    }

    /// [`ControlStepper::update`] with `law` in place of the stepper's own controller (a user's
    /// law, `controller::callback`; the stepper's `spec` is then its placeholder). A law that
    /// failed returns NaN ([`crate::controller::callback`]): the caller reads its failure.
    pub fn update_with<C: Controller>(
        &mut self,
        law: &C,
        t: f64,
        eta: &Vector3<f64>,
        nu: &Vector3<f64>,
        r: &RefSample,
    ) -> CoreResult<ControlUpdate> {
        finite("t", t)?;
        all_finite("eta", eta.as_slice())?;
        all_finite("nu", nu.as_slice())?;
        all_finite("reference.eta", r.eta.as_slice())?;
        all_finite("reference.eta_dot", r.eta_dot.as_slice())?;
        all_finite("reference.eta_ddot", r.eta_ddot.as_slice())?;
        let mut x = State::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(eta);
        x.fixed_rows_mut::<3>(3).copy_from(nu);
        // An error puts the states and the hold back: the stepper is left as it was.
        let saved = self.stage.saved();
        let stage = &mut self.stage;
        if !self.started {
            stage.initialise(law, &mut x, eta, nu, r);
        }
        // No divergence bound: the states are checked for finiteness below, with their index.
        let mut counts = ActuatorCounts::default();
        stage.update(law, &self.actuator, 0, t, &x, r, &mut counts, f64::INFINITY);
        let hold = *stage.hold();
        let (tau_command, applied, d_hat) = (*hold.tau_command(), hold.output().tau, *hold.d_hat());
        for (what, value) in [
            ("command tau", tau_command),
            ("delivered force", applied),
            ("estimate d_hat", d_hat),
        ] {
            if value.iter().any(|v| !v.is_finite()) {
                stage.restore(saved);
                return Err(CoreError::ControllerOutputDiverged {
                    what,
                    value: value.into(),
                    time: t,
                });
            }
        }
        let z = *stage.states();
        if let Some(i) = z.iter().position(|v| !v.is_finite()) {
            stage.restore(saved);
            return Err(CoreError::ControllerStateDiverged {
                index: i,
                value: z[i],
                time: t,
            });
        }
        self.started = true;
        Ok(ControlUpdate {
            tau: applied,
            tau_command,
            d_hat,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::{DobSmc, OpenLoop};
    use crate::disturbance::Disturbance;
    use crate::reference::TimeGrid;
    use crate::sampling::Sampling;
    use crate::simulation::plant_step::{PlantConfig, PlantStepper};
    use crate::simulation::{simulate, RunConfig};
    use crate::vessel::{Vessel, VesselParams};

    fn line(t: f64) -> RefSample {
        RefSample {
            eta: Vector3::new(1.0 * t, 0.5, 0.0),
            eta_dot: Vector3::new(1.0, 0.0, 0.0),
            eta_ddot: Vector3::zeros(),
        }
    }

    #[test]
    fn c3_stepped_through_a_plant_is_simulate_with_sampled_control() {
        let v = Vessel::new(VesselParams::paper(), "vessel").unwrap();
        let spec = ControllerSpec::DobSmc(DobSmc::paper(v.clone()).unwrap());
        let (dt, period, tf) = (1e-3, 2e-3, 2.0);
        let grid = TimeGrid::new(dt, tf).unwrap();
        let (eta0, nu0) = (Vector3::new(0.2, 0.0, 0.1), Vector3::zeros());
        let mut cfg = RunConfig::new(
            v.clone(),
            Disturbance::paper(),
            spec.clone(),
            grid,
            eta0,
            nu0,
        );
        cfg.optional_stages.sampling = Some(Sampling {
            period,
            delay: 0.0,
            noise_eta: Vector3::zeros(),
            noise_nu: Vector3::zeros(),
        });
        let reference: Vec<RefSample> = grid.stage_times().into_iter().map(line).collect();
        let out = simulate(&cfg, &reference).unwrap();

        let mut plant = PlantStepper::new(PlantConfig::new(v, Disturbance::paper(), dt)).unwrap();
        plant.reset(eta0, nu0, 0.0, None).unwrap();
        let mut ctrl = ControlStepper::new(spec, Actuator::Ideal, period).unwrap();
        let n = 1000;
        for k in 0..n {
            let t = (2 * k) as f64 * dt;
            let x = plant.state();
            let eta = Vector3::new(x[0], x[1], x[2]);
            let nu = Vector3::new(x[3], x[4], x[5]);
            let u = ctrl.update(t, &eta, &nu, &line(t)).unwrap();
            let i = 3 * 2 * k as usize;
            assert_eq!(u.tau.as_slice(), &out.records.tau[i..i + 3], "k = {k}");
            plant.step(&u.tau, 2).unwrap();
        }
        let last = out.records.t.len() - 1;
        let x = plant.state();
        for i in 0..3 {
            assert!((x[i] - out.records.eta[3 * last + i]).abs() < 1e-12);
            assert!((x[3 + i] - out.records.nu[3 * last + i]).abs() < 1e-12);
        }
    }

    #[test]
    fn a_non_finite_command_is_an_error_and_changes_nothing() {
        let v = Vessel::new(VesselParams::paper(), "vessel").unwrap();
        let spec = ControllerSpec::DobSmc(DobSmc::paper(v).unwrap());
        let mut c = ControlStepper::new(spec, Actuator::Ideal, 0.01).unwrap();
        let huge = Vector3::new(1e308, 0.0, 0.0);
        let err = c.update(0.0, &huge, &Vector3::zeros(), &line(0.0));
        assert!(matches!(
            err,
            Err(CoreError::ControllerOutputDiverged {
                what: "command tau",
                ..
            })
        ));
        assert_eq!(c.states(), &CtrlState::zeros());
        // Not started: the next update starts from the law's initial state.
        let ok = c.update(0.0, &Vector3::zeros(), &Vector3::zeros(), &line(0.0));
        assert!(ok.unwrap().tau.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn a_diverging_state_is_an_error_not_nan() {
        let spec = ControllerSpec::OpenLoop(OpenLoop::new(Vector3::zeros()).unwrap());
        let mut c = ControlStepper::new(spec, Actuator::Ideal, 0.01).unwrap();
        let err = c
            .update(
                0.0,
                &Vector3::new(f64::NAN, 0.0, 0.0),
                &Vector3::zeros(),
                &line(0.0),
            )
            .unwrap_err();
        assert_eq!(err.to_string(), "eta[0] must be finite, got NaN");
        assert!(ControlStepper::new(c.spec.clone(), Actuator::Ideal, 0.0).is_err());
    }
}

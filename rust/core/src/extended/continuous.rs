//! Continuous-time control with actuator magnitude limits and the environment: the controller
//! is evaluated at every RK4 stage, as on the paper's path.

use super::record::{split, state_problem, Sample};
use super::{ExtRun, Mode};
use crate::actuator::{Actuator, ActuatorOutput};
use crate::controller::{ControlOutput, Controller, Measurement, CTRL_STATES};
use crate::environment::{EnvRuntime, EnvStage};
use crate::kinematics::Rotation;
use crate::reference::RefSample;
use crate::simulation::{rk4_step_rotated, second_stage_rotation, RotatedSystem, State};
use crate::vessel::Vessel;
use nalgebra::Vector3;

/// What a continuous-time stage needs: the reference, `d(t)` of (43) and the environment at the
/// stage time.
#[derive(Debug, Clone, Copy)]
pub(super) struct StageIn {
    pub(super) r: RefSample,
    pub(super) d: Vector3<f64>,
    pub(super) env: EnvStage,
}

pub(super) struct Aux {
    pub(super) out: ControlOutput,
    pub(super) act: ActuatorOutput,
    pub(super) d: Vector3<f64>,
}

pub(super) struct ContinuousLoop<'a, C: Controller> {
    pub(super) plant: &'a Vessel,
    pub(super) controller: &'a C,
    pub(super) actuator: &'a Actuator,
    pub(super) idle: ActuatorOutput,
    pub(super) env: &'a EnvRuntime,
}

impl<C: Controller> ContinuousLoop<'_, C> {
    #[inline]
    pub(super) fn evaluate(&self, t: f64, x: &State, inp: &StageIn) -> (State, Aux) {
        self.evaluate_rotated(t, x, inp, Rotation::new(x[2]))
    }

    /// [`ContinuousLoop::evaluate`] with `rot = R(x[2])` computed by the caller.
    #[inline]
    fn evaluate_rotated(&self, t: f64, x: &State, inp: &StageIn, rot: Rotation) -> (State, Aux) {
        let (eta, nu, ctrl) = split(x);
        let m = Measurement::with_rotation(t, eta, nu, &inp.r, rot);
        let out = self.controller.control(&m, &ctrl);
        let act = self.actuator.apply(&out.tau, &self.idle, None);
        let state_dot = if self.actuator.is_active() {
            self.controller.state_dot_applied(&out, &act.tau)
        } else {
            out.state_dot
        };
        let d = inp.d;
        let nu_dot = self
            .env
            .acceleration(self.plant, &inp.env, &eta, &nu, &(act.tau + d));
        let mut dx = State::zeros();
        dx.fixed_rows_mut::<3>(0).copy_from(&rot.apply(&nu)); // kinematics (1)
        dx.fixed_rows_mut::<3>(3).copy_from(&nu_dot);
        dx.fixed_rows_mut::<CTRL_STATES>(6).copy_from(&state_dot);
        (dx, Aux { out, act, d })
    }
}

impl<C: Controller> RotatedSystem for ContinuousLoop<'_, C> {
    type Input = StageIn;
    #[inline]
    fn derivative_rotated(&self, t: f64, x: &State, inp: &StageIn, rot: Rotation) -> State {
        self.evaluate_rotated(t, x, inp, rot).0
    }
}

impl ExtRun {
    pub(super) fn continuous_step<C: Controller>(
        &mut self,
        controller: &C,
        mid: &RefSample,
        end: &RefSample,
    ) {
        let Mode::Continuous { x } = &mut self.mode else {
            return;
        };
        let cfg = &self.cfg;
        let (t, h) = (cfg.grid.step_start(self.step), cfg.grid.step_len(self.step));
        let (eta, nu, _) = split(x);
        let (stages, zeta) = self.env.stages(t, h, &eta, &nu);
        let actuator = &cfg.extras.actuator;
        let k = 2 * self.step;
        let d = [
            self.disturbance.at(k),
            self.disturbance.at(k + 1),
            self.disturbance.at(k + 2),
        ];
        let sys = ContinuousLoop {
            plant: &cfg.plant,
            controller,
            actuator,
            idle: actuator.initial(),
            env: &self.env,
        };
        let inp = [
            StageIn {
                r: self.start,
                d: d[0],
                env: stages[0],
            },
            StageIn {
                r: *mid,
                d: d[1],
                env: stages[1],
            },
            StageIn {
                r: *end,
                d: d[2],
                env: stages[2],
            },
        ];
        let rot2 = second_stage_rotation(x, h);
        let (k1, aux) = sys.evaluate(t, x, &inp[0]);
        if let Some(reason) = state_problem(x, cfg.divergence_bound, false)
            .or_else(|| state_problem(&k1, f64::INFINITY, true))
        {
            self.status = self.diverged(t, reason);
            return;
        }
        self.updates += 1;
        self.limited += u64::from(aux.act.limited);
        let env_load = self.env.load(&cfg.plant, &stages[0], &eta, &nu);
        self.rec.keep(
            &mut self.summary,
            &Sample {
                t,
                eta,
                nu,
                reference: &self.start,
                act: &aux.act,
                tau_command: aux.out.tau,
                d: aux.d,
                d_hat: aux.out.d_hat,
                env_load,
                zeta,
            },
            self.step % cfg.record_every == 0,
        );
        *x = rk4_step_rotated(&sys, t, h, x, (&k1, rot2), &inp[1], &inp[2]).0;
        self.env.advance(h);
        self.step += 1;
    }
}

//! Sampled-data control: the plant under a held force, the measurement, and one step of the
//! loop (a controller update every `T_c`, RK4 sub-steps in between).

use super::record::{problem, state_problem, Sample};
use super::{ExtRun, Mode};
use crate::actuator::ActuatorOutput;
use crate::controller::{Controller, CtrlState, Measurement};
use crate::environment::{EnvRuntime, EnvStage};
use crate::integrator::{rk4_step_from_k1, System};
use crate::kinematics::eta_dot;
use crate::reference::RefSample;
use crate::rng::Rng;
use crate::sampling::{Sampling, Schedule};
use crate::simulation::Status;
use crate::vessel::Vessel;
use nalgebra::{SVector, Vector3};
use std::collections::VecDeque;

/// Plant state `[eta, nu]` of the sampled-data loop.
pub(super) type PlantState = SVector<f64, 6>;

/// What a plant stage needs: `d(t)` of (43) and the environment at the stage time.
#[derive(Debug, Clone, Copy)]
pub(super) struct PlantIn {
    pub(super) d: Vector3<f64>,
    pub(super) env: EnvStage,
}

/// The plant under a held force.
pub(super) struct HeldPlant<'a> {
    pub(super) plant: &'a Vessel,
    pub(super) env: &'a EnvRuntime,
    pub(super) tau: Vector3<f64>,
}

impl HeldPlant<'_> {
    #[inline]
    pub(super) fn evaluate(
        &self,
        t: f64,
        x: &PlantState,
        inp: &PlantIn,
    ) -> (PlantState, Vector3<f64>) {
        let _ = t;
        let eta = Vector3::new(x[0], x[1], x[2]);
        let nu = Vector3::new(x[3], x[4], x[5]);
        let d = inp.d;
        let nu_dot = self
            .env
            .acceleration(self.plant, &inp.env, &eta, &nu, &(self.tau + d));
        let mut dx = PlantState::zeros();
        dx.fixed_rows_mut::<3>(0).copy_from(&eta_dot(eta[2], &nu));
        dx.fixed_rows_mut::<3>(3).copy_from(&nu_dot);
        (dx, d)
    }
}

impl System<6> for HeldPlant<'_> {
    type Input = PlantIn;
    #[inline]
    fn derivative(&self, t: f64, x: &PlantState, inp: &PlantIn) -> PlantState {
        self.evaluate(t, x, inp).0
    }
}

/// Noisy measurement of `[eta, nu]`.
#[inline]
pub(super) fn measure(
    x: &PlantState,
    smp: &Sampling,
    noisy: bool,
    rng: &mut Rng,
) -> (Vector3<f64>, Vector3<f64>) {
    let mut eta = Vector3::new(x[0], x[1], x[2]);
    let mut nu = Vector3::new(x[3], x[4], x[5]);
    if noisy {
        for i in 0..3 {
            eta[i] += smp.noise_eta[i] * rng.normal();
        }
        for i in 0..3 {
            nu[i] += smp.noise_nu[i] * rng.normal();
        }
    }
    (eta, nu)
}

/// What the sampled-data loop keeps between steps.
#[derive(Debug, Clone)]
pub(super) struct SampledState {
    pub(super) schedule: Schedule,
    pub(super) period: f64,
    pub(super) x: PlantState,
    pub(super) z: CtrlState,
    pub(super) rng: Rng,
    /// Measurements waiting out the delay.
    pub(super) delay_line: VecDeque<(Vector3<f64>, Vector3<f64>)>,
    /// The measurement at `t = 0`, taken before the loop, used by the first update.
    pub(super) first: Option<(Vector3<f64>, Vector3<f64>)>,
    pub(super) act: ActuatorOutput,
    pub(super) tau_command: Vector3<f64>,
    pub(super) d_hat: Vector3<f64>,
}

impl ExtRun {
    pub(super) fn sampled_step<C: Controller>(
        &mut self,
        controller: &C,
        mid: &RefSample,
        end: &RefSample,
    ) {
        let Mode::Sampled(s) = &mut self.mode else {
            return;
        };
        let cfg = &self.cfg;
        let (t, h) = (cfg.grid.step_start(self.step), cfg.grid.step_len(self.step));
        if self.step % s.schedule.substeps == 0 {
            let smp = cfg.extras.sampling.as_ref();
            let y = match (s.first.take(), smp) {
                (Some(y0), _) => y0,
                (None, Some(smp)) => measure(&s.x, smp, s.schedule.noisy, &mut s.rng),
                (None, None) => (
                    Vector3::new(s.x[0], s.x[1], s.x[2]),
                    Vector3::new(s.x[3], s.x[4], s.x[5]),
                ),
            };
            s.delay_line.push_back(y);
            let (eta_m, nu_m) = s.delay_line.pop_front().unwrap_or(y);
            let m = Measurement::new(t, eta_m, nu_m, &self.start);
            let out = controller.control(&m, &s.z);
            s.act = cfg.extras.actuator.apply(&out.tau, &s.act, Some(s.period));
            s.z += controller.state_dot_applied(&out, &s.act.tau) * s.period;
            s.tau_command = out.tau;
            s.d_hat = out.d_hat;
            self.updates += 1;
            self.limited += u64::from(s.act.limited);
            let z_name = |i: usize| format!("controller state z[{i}]");
            if let Some(reason) = problem(s.z.as_slice(), z_name, cfg.divergence_bound, false) {
                self.status = Status::Diverged {
                    time: t,
                    reason,
                    last_valid: self.step.checked_sub(1).map(|j| cfg.grid.step_start(j)),
                };
                return;
            }
        }
        let eta = Vector3::new(s.x[0], s.x[1], s.x[2]);
        let nu = Vector3::new(s.x[3], s.x[4], s.x[5]);
        let (stages, zeta) = self.env.stages(t, h, &eta, &nu);
        let k = 2 * self.step;
        let inp = [
            PlantIn {
                d: self.disturbance.at(k),
                env: stages[0],
            },
            PlantIn {
                d: self.disturbance.at(k + 1),
                env: stages[1],
            },
            PlantIn {
                d: self.disturbance.at(k + 2),
                env: stages[2],
            },
        ];
        let sys = HeldPlant {
            plant: &cfg.plant,
            env: &self.env,
            tau: s.act.tau,
        };
        let (k1, d) = sys.evaluate(t, &s.x, &inp[0]);
        if let Some(reason) = state_problem(&s.x, cfg.divergence_bound, false)
            .or_else(|| state_problem(&k1, f64::INFINITY, true))
        {
            self.status = self.diverged(t, reason);
            return;
        }
        let env_load = self.env.load(&cfg.plant, &stages[0], &eta, &nu);
        self.rec.keep(
            &mut self.summary,
            &Sample {
                t,
                eta,
                nu,
                reference: &self.start,
                act: &s.act,
                tau_command: s.tau_command,
                d,
                d_hat: s.d_hat,
                env_load,
                zeta,
            },
            self.step % cfg.record_every == 0,
        );
        s.x = rk4_step_from_k1(&sys, t, h, &s.x, &k1, &inp[1], &inp[2]);
        // The reference samples of the stages are not used by the held plant; the controller
        // reads `self.start` at its updates.
        let _ = (mid, end);
        self.env.advance(h);
        self.step += 1;
    }
}

//! The closed loop: one loop, generic over its stages ([`crate::simulation::stages`]), stepped
//! by the RK4 of [`crate::integrator`] with `R(psi)` computed a stage ahead, or, when the run
//! asks for it ([`LoopSettings::integrator`]), by explicit Euler from the first stage alone
//! (the stage samples are delivered the same way; Euler reads the step starts only).
//!
//! Per step `[t, t + h]`:
//!
//! 1. the sampling stage updates the controller if a control instant is due (sampled-data);
//! 2. the environment gives its stage inputs for the step (current, wind, waves);
//! 3. the first RK4 stage is evaluated: controller (continuous time) or held output (sampled),
//!    actuator, disturbance `d(t)`, plant; the state and its derivative are checked
//!    ([`crate::simulation::divergence`]);
//! 4. the recorder keeps the sample (records every `record_every`-th step, indices always);
//! 5. the RK4 step completes (or the Euler step `x + h k1` is taken) and the environment
//!    advances.
//!
//! The state is `[eta, nu, controller states]` ([`State`]); with continuous-time control the
//! controller states are integrated with the plant, with sampled-data control they are the
//! sampling stage's own and `x[6..]` stays zero.

use crate::actuator::ActuatorOutput;
use crate::controller::{Controller, CtrlState, Measurement, CTRL_STATES};
use crate::error::{CoreError, CoreResult};
use crate::integrator::{euler_step_from_k1, rk4_step_from_k1, Integrator, System};
use crate::kinematics::Rotation;
use crate::metrics::Summary;
use crate::reference::{RefSample, StageSamples, TimeGrid};
use crate::simulation::config::{State, N_STATE};
use crate::simulation::divergence::{divergence, Status};
use crate::simulation::records::{ExtraRecords, Recorder, Records, Sample};
use crate::simulation::stages::{
    ActuatorCounts, ActuatorStage, DisturbanceStage, EnvironmentStage, SamplingStage, StageForce,
    VesselDynamics,
};
use nalgebra::Vector3;

/// What the loop needs at one RK4 stage besides time and state.
#[derive(Debug, Clone, Copy)]
pub struct StageIn<S: Copy> {
    /// The reference at the stage time.
    pub reference: RefSample,
    /// `d(t)` at the stage time.
    pub d: Vector3<f64>,
    /// The environment at the stage time.
    pub env: S,
}

/// The right-hand side of the loop at one RK4 stage: sampling stage (controller or held output),
/// actuator, environment and plant.
pub struct StageSystem<'a, P, C, A, M, E> {
    pub plant: &'a P,
    pub controller: &'a C,
    pub actuator: &'a A,
    /// The actuator's initial output (continuous-time control has no previous output).
    pub idle: ActuatorOutput,
    pub sampling: &'a M,
    pub env: &'a E,
    /// Whether the controller's nominal model has the plant's `(C + D) nu`
    /// ([`shares_velocity_forces`]): the plant then takes those the controller computed at the
    /// stage's `nu` instead of computing them again (the same numbers, bit for bit).
    pub shared_forces: bool,
}

impl<P, C, A, M, E> StageSystem<'_, P, C, A, M, E>
where
    P: VesselDynamics,
    C: Controller,
    A: ActuatorStage,
    M: SamplingStage,
    E: EnvironmentStage,
{
    /// The derivative of the loop state at `(t, x)` with `rot = R(x[2])`, and what the
    /// controller side gave (the first stage of a step, whose sample is recorded).
    ///
    /// Inlined into the loop, as [`StageSystem::derivative_of`], the rotations a stage ahead,
    /// `sin_cos`, the reference's sampling, the divergence check and the recorder are: what
    /// one stage hands the next then stays in registers. Returned through memory, those values
    /// were read back with wider loads than they were stored with, which stalls store
    /// forwarding on the chain of dependent stages (BENCHMARKS.md, "Issue 12, second pass").
    #[inline(always)]
    pub fn evaluate(
        &self,
        t: f64,
        x: &State,
        input: &StageIn<E::Stage>,
        rot: Rotation,
    ) -> (State, StageForce) {
        self.stage(t, x, input, rot)
    }

    /// The derivative alone (the later RK4 stages): what the controller side gave is not
    /// written out.
    #[inline(always)]
    pub fn derivative_of(
        &self,
        t: f64,
        x: &State,
        input: &StageIn<E::Stage>,
        rot: Rotation,
    ) -> State {
        self.stage(t, x, input, rot).0
    }

    /// The first stage of a step at `(t, x)` (or the last sample, at `t_final`): the stage
    /// evaluated with `rot = R(x[2])`, the state and its derivative checked
    /// ([`crate::simulation::divergence`]), and the sample handed to `recorder` (recorded if
    /// `record`, added to the indices in `summary` always; `zeta` is the wave elevation).
    /// Returns the derivative and what the controller side gave, or why the run stops here.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn first_stage<R: Recorder>(
        &self,
        t: f64,
        x: &State,
        input: &StageIn<E::Stage>,
        (rot, zeta): (Rotation, f64),
        set: &LoopSettings<'_>,
        record: bool,
        recorder: &mut R,
        summary: &mut Summary,
    ) -> Result<(State, StageForce), String> {
        let (dx, force) = self.evaluate(t, x, input, rot);
        if let Some(reason) = divergence(x, &dx, set.divergence_bound) {
            return Err(reason);
        }
        let eta = Vector3::new(x[0], x[1], x[2]);
        let nu = Vector3::new(x[3], x[4], x[5]);
        let (path, path_reference) = if C::PATH {
            let m = Measurement::with_rotation(t, eta, nu, &input.reference, rot);
            self.controller
                .path_record(&m, &self.sampling.law_states(x))
        } else {
            ([0.0; 4], RefSample::default())
        };
        let sample = Sample {
            t,
            eta,
            nu,
            reference: if C::PATH {
                &path_reference
            } else {
                &input.reference
            },
            act: &force.act,
            tau_command: force.tau_command,
            d: input.d,
            d_hat: force.d_hat,
            env_load: self.env.load(self.plant, &input.env, &eta, &nu),
            zeta,
            path,
        };
        match recorder.keep(summary, &sample, record) {
            Some(reason) => Err(reason),
            None => Ok((dx, force)),
        }
    }

    #[inline(always)]
    fn stage(
        &self,
        t: f64,
        x: &State,
        input: &StageIn<E::Stage>,
        rot: Rotation,
    ) -> (State, StageForce) {
        let eta = Vector3::new(x[0], x[1], x[2]);
        let nu = Vector3::new(x[3], x[4], x[5]);
        let z = CtrlState::from_fn(|i, _| x[6 + i]);
        let m = Measurement::with_rotation(t, eta, nu, &input.reference, rot);
        let force = self
            .sampling
            .stage(self.controller, self.actuator, &self.idle, &m, &z);
        let plant_forces = if self.shared_forces {
            force.model_forces
        } else {
            None
        };
        let nu_dot = self.env.acceleration(
            self.plant,
            &input.env,
            &eta,
            &nu,
            &(force.act.tau + input.d),
            plant_forces.as_ref(),
        );
        let mut dx = State::zeros();
        dx.fixed_rows_mut::<3>(0).copy_from(&rot.apply(&nu)); // kinematics (1)
        dx.fixed_rows_mut::<3>(3).copy_from(&nu_dot);
        dx.fixed_rows_mut::<CTRL_STATES>(6).copy_from(&force.z_dot);
        (dx, force)
    }
}

/// The vessel's loop computes `R(psi)` one stage ahead: `x[2] = psi`, and the heading entry of
/// the derivative is the yaw rate `x[5]` (the third row of `R` is `[0, 0, 1]`).
impl<P, C, A, M, E> System<N_STATE> for StageSystem<'_, P, C, A, M, E>
where
    P: VesselDynamics,
    C: Controller,
    A: ActuatorStage,
    M: SamplingStage,
    E: EnvironmentStage,
{
    type Input = StageIn<E::Stage>;
    type Ahead = Rotation;
    #[inline(always)]
    fn derivative(&self, t: f64, x: &State, input: &Self::Input, rot: Rotation) -> State {
        self.derivative_of(t, x, input, rot)
    }
    #[inline(always)]
    fn ahead(&self, x: &State) -> Rotation {
        Rotation::new(x[2])
    }
    #[inline(always)]
    fn ahead_of_stage(&self, x0: &State, xs: &State, a: f64) -> Rotation {
        Rotation::new(x0[2] + xs[5] * a)
    }
    #[inline(always)]
    fn ahead_of_result(&self, x0: &State, k: [&State; 3], x4: &State, b: f64) -> Rotation {
        Rotation::new(x0[2] + (k[0][2] + (k[1][2] + k[2][2]) * 2.0 + x4[5]) * b)
    }
}

/// The closed loop in progress, with its stages: disturbance `D`, actuator `A`, sampling `M`,
/// environment `E`, recorder `R` (the plant, controller and reference source are handed to
/// each [`ClosedLoop::advance`]).
///
/// The reference comes in chunks of stage samples, in order: the first chunk holds stages
/// `0..=2 m` (the start and `m` steps), every later chunk the `2 m` samples of its `m` steps, so
/// every chunk ends on a step boundary. One chunk or many give the same result bit for bit. A
/// run that diverges stops stepping; later chunks are accepted and ignored.
#[derive(Debug, Clone)]
pub struct ClosedLoop<D, A, M, E, R> {
    x: State,
    /// Steps taken.
    step: u64,
    /// Stage samples received.
    stages: u64,
    /// The reference and `d` at the start of the next step (stage `2 step`).
    start: (RefSample, Vector3<f64>),
    disturbance: D,
    actuator: A,
    sampling: M,
    env: E,
    recorder: R,
    summary: Summary,
    status: Status,
    counts: ActuatorCounts,
}

/// A loop's state between two steps, borrowed field by field ([`ClosedLoop::parts`]).
pub(crate) struct LoopParts<'a, D, R> {
    pub x: &'a mut State,
    pub step: &'a mut u64,
    pub stages: &'a mut u64,
    pub start: &'a mut (RefSample, Vector3<f64>),
    pub disturbance: &'a mut D,
    pub recorder: &'a mut R,
    pub summary: &'a mut Summary,
    pub status: &'a mut Status,
    pub counts: &'a mut ActuatorCounts,
}

/// The status of a run that stops at the start `t` of step `step` for `reason`.
pub(crate) fn stopped_at(grid: &TimeGrid, step: u64, t: f64, reason: String) -> Status {
    Status::Diverged {
        time: t,
        reason,
        last_valid: step.checked_sub(1).map(|j| grid.step_start(j)),
    }
}

/// What a finished loop hands over.
pub struct Finished {
    pub records: Records,
    pub extras: Option<ExtraRecords>,
    pub summary: Summary,
    pub status: Status,
    pub steps: u64,
    pub t_end: f64,
}

/// The settings the loop reads at every step.
#[derive(Debug, Clone, Copy)]
pub struct LoopSettings<'a> {
    pub grid: &'a TimeGrid,
    pub record_every: u64,
    pub divergence_bound: f64,
    /// The scheme each step takes ([`Integrator::Rk4`] unless the run asks for Euler).
    pub integrator: Integrator,
}

impl<D, A, M, E, R> ClosedLoop<D, A, M, E, R>
where
    D: DisturbanceStage,
    A: ActuatorStage,
    M: SamplingStage,
    E: EnvironmentStage,
    R: Recorder,
{
    /// A loop at the initial plant state `x0 = [eta0, nu0]` (the controller's states are set
    /// from the first reference sample, at the first [`ClosedLoop::advance`]).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        eta0: &Vector3<f64>,
        nu0: &Vector3<f64>,
        disturbance: D,
        actuator: A,
        sampling: M,
        env: E,
        recorder: R,
    ) -> Self {
        Self {
            x: initial_state(eta0, nu0),
            step: 0,
            stages: 0,
            start: (RefSample::default(), Vector3::zeros()),
            disturbance,
            actuator,
            sampling,
            env,
            recorder,
            summary: Summary::new(),
            status: Status::Ok,
            counts: ActuatorCounts::default(),
        }
    }

    /// RK4 steps taken so far.
    pub fn steps_taken(&self) -> u64 {
        self.step
    }

    /// Stage samples received so far (the index of the next one expected).
    pub fn stages_received(&self) -> u64 {
        self.stages
    }

    /// How the run stands: `Ok` while it steps, `Diverged` once it stopped.
    pub fn status(&self) -> &Status {
        &self.status
    }

    /// The loop state `[eta, nu, controller states]` at the start of the next step.
    pub fn state(&self) -> &State {
        &self.x
    }

    /// The sampling stage.
    pub fn sampling(&self) -> &M {
        &self.sampling
    }

    /// The sampling stage, for a caller that sets what it holds between advances (the step API
    /// of [`crate::simulation::plant_step`]).
    pub fn sampling_mut(&mut self) -> &mut M {
        &mut self.sampling
    }

    /// What the lanes of [`crate::simulation::lanes`] read and write of a loop between two
    /// steps: they step it as [`ClosedLoop::advance`] does, several loops at once.
    pub(crate) fn parts(&mut self) -> LoopParts<'_, D, R> {
        LoopParts {
            x: &mut self.x,
            step: &mut self.step,
            stages: &mut self.stages,
            start: &mut self.start,
            disturbance: &mut self.disturbance,
            recorder: &mut self.recorder,
            summary: &mut self.summary,
            status: &mut self.status,
            counts: &mut self.counts,
        }
    }

    /// Take the next chunk of stage samples and step through it.
    pub fn advance<P: VesselDynamics, C: Controller, S: StageSamples + ?Sized>(
        &mut self,
        set: &LoopSettings<'_>,
        plant: &P,
        controller: &C,
        (eta0, nu0): (&Vector3<f64>, &Vector3<f64>),
        samples: &S,
    ) -> CoreResult<()> {
        let grid = set.grid;
        let total = grid.n_stages();
        let received = self.stages + samples.len() as u64;
        if samples.is_empty() || received > total || received % 2 == 0 {
            return Err(CoreError::ChunkBoundary {
                len: samples.len(),
                received: self.stages,
                total,
            });
        }
        // Index in `samples` of the first step's midpoint (the first chunk also holds stage 0).
        let mut k = 0;
        if self.stages == 0 {
            let r0 = samples.get(0);
            self.sampling
                .initialise(controller, &mut self.x, eta0, nu0, &r0);
            self.start = (r0, self.disturbance.at(0));
            k = 1;
        }
        self.stages = received;
        if self.status != Status::Ok {
            return Ok(());
        }
        let (mut x, mut start, mut step) = (self.x, self.start, self.step);
        let mut rot = Rotation::new(x[2]);
        let idle = self.actuator.initial();
        let shared_forces = shares_velocity_forces(plant, controller);
        while k + 1 < samples.len() {
            let t = grid.step_start(step);
            let h = grid.step_len(step);
            if C::PATH {
                let eta = Vector3::new(x[0], x[1], x[2]);
                let nu = Vector3::new(x[3], x[4], x[5]);
                let m = Measurement::with_rotation(t, eta, nu, &start.0, rot);
                self.sampling.discrete_update(controller, &mut x, &m);
            }
            if let Some(reason) = self.sampling.update(
                controller,
                &self.actuator,
                step,
                t,
                &x,
                &start.0,
                &mut self.counts,
                set.divergence_bound,
            ) {
                self.status = stopped_at(grid, step, t, reason);
                break;
            }
            let eta = Vector3::new(x[0], x[1], x[2]);
            let nu = Vector3::new(x[3], x[4], x[5]);
            let (env, zeta) = self.env.stages(t, h, &eta, &nu);
            let sys = StageSystem {
                plant,
                controller,
                actuator: &self.actuator,
                idle,
                sampling: &self.sampling,
                env: &self.env,
                shared_forces,
            };
            let rot2 = sys.ahead_of_stage(&x, &x, 0.5 * h);
            let first = StageIn {
                reference: start.0,
                d: start.1,
                env: env[0],
            };
            let record = step % set.record_every == 0;
            let kept = sys.first_stage(
                t,
                &x,
                &first,
                (rot, zeta),
                set,
                record,
                &mut self.recorder,
                &mut self.summary,
            );
            let (k1, force) = match kept {
                Ok(stage) => stage,
                Err(reason) => {
                    self.status = stopped_at(grid, step, t, reason);
                    break;
                }
            };
            self.sampling.count_step(&force, &mut self.counts);
            if set.integrator == Integrator::Euler {
                // One evaluation per step (the first stage's, above); the midpoint sample is
                // not read, and R(psi) is that of the new state.
                x = euler_step_from_k1(h, &x, &k1);
                rot = Rotation::new(x[2]);
                self.env.advance(h);
                start = (samples.get(k + 1), self.disturbance.at(2 * step + 2));
            } else {
                let mid = StageIn {
                    reference: samples.get(k),
                    d: self.disturbance.at(2 * step + 1),
                    env: env[1],
                };
                let end = StageIn {
                    reference: samples.get(k + 1),
                    d: self.disturbance.at(2 * step + 2),
                    env: env[2],
                };
                (x, rot) = rk4_step_from_k1(&sys, t, h, &x, (&k1, rot2), &mid, &end);
                self.env.advance(h);
                start = (end.reference, end.d);
            }
            step += 1;
            k += 2;
        }
        (self.x, self.start, self.step) = (x, start, step);
        Ok(())
    }

    /// Close the run at `t_final` (or where it diverged): the last sample, and the records.
    pub fn finish<P: VesselDynamics, C: Controller>(
        mut self,
        set: &LoopSettings<'_>,
        plant: &P,
        controller: &C,
    ) -> CoreResult<Finished> {
        let grid = set.grid;
        let n = grid.n_steps();
        let t_end;
        if let Status::Diverged { time, .. } = self.status {
            t_end = time;
        } else if self.step < n {
            return Err(CoreError::Unfinished {
                taken: self.step,
                total: n,
            });
        } else {
            t_end = grid.t_final;
            let x = self.x;
            let eta = Vector3::new(x[0], x[1], x[2]);
            let nu = Vector3::new(x[3], x[4], x[5]);
            let (env, zeta) = self.env.stages(t_end, 0.0, &eta, &nu);
            let sys = StageSystem {
                plant,
                controller,
                actuator: &self.actuator,
                idle: self.actuator.initial(),
                sampling: &self.sampling,
                env: &self.env,
                shared_forces: shares_velocity_forces(plant, controller),
            };
            let last = StageIn {
                reference: self.start.0,
                d: self.start.1,
                env: env[0],
            };
            let rot = Rotation::new(x[2]);
            let kept = sys.first_stage(
                t_end,
                &x,
                &last,
                (rot, zeta),
                set,
                true,
                &mut self.recorder,
                &mut self.summary,
            );
            if let Err(reason) = kept {
                self.status = stopped_at(grid, n, t_end, reason);
            }
        }
        let (records, extras) = self
            .recorder
            .finish(self.counts.updates, self.counts.limited);
        Ok(Finished {
            records,
            extras,
            summary: self.summary,
            status: self.status,
            steps: self.step,
            t_end,
        })
    }
}

/// Whether `controller`'s nominal model has `plant`'s velocity forces, bit for bit
/// ([`StageSystem::shared_forces`]).
pub fn shares_velocity_forces<P: VesselDynamics, C: Controller>(plant: &P, controller: &C) -> bool {
    controller
        .nominal_model()
        .is_some_and(|m| plant.same_velocity_forces(m))
}

/// The loop state at `[eta0, nu0]` with zero controller states.
pub fn initial_state(eta0: &Vector3<f64>, nu0: &Vector3<f64>) -> State {
    let mut x = State::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(eta0);
    x.fixed_rows_mut::<3>(3).copy_from(nu0);
    x
}

#[cfg(test)]
mod tests {
    use crate::actuator::{Actuator, ForceLimits};
    use crate::controller::{ControllerSpec, DobSmc, Pid};
    use crate::disturbance::Disturbance;
    use crate::environment::Current;
    use crate::integrator::Integrator;
    use crate::reference::{RefSample, TimeGrid};
    use crate::sampling::Sampling;
    use crate::simulation::{simulate, RunConfig, Status};
    use crate::vessel::{Vessel, VesselParams};
    use nalgebra::Vector3;

    /// A circle of radius 2 at 0.5 rad/s, sampled on the stage grid (smooth, turning).
    fn circle(grid: &TimeGrid) -> Vec<RefSample> {
        let w = 0.5;
        (0..grid.n_stages())
            .map(|k| {
                let t = grid.stage_time(k);
                let (s, c) = (w * t).sin_cos();
                RefSample {
                    eta: Vector3::new(2.0 * s, 2.0 - 2.0 * c, w * t),
                    eta_dot: Vector3::new(2.0 * w * c, 2.0 * w * s, w),
                    eta_ddot: Vector3::new(-2.0 * w * w * s, 2.0 * w * w * c, 0.0),
                }
            })
            .collect()
    }

    /// The final pose of a 2 s run with `extras` set by `setup`, at step `dt`.
    fn final_pose(
        controller: &ControllerSpec,
        dt: f64,
        scheme: Integrator,
        setup: &dyn Fn(&mut RunConfig),
    ) -> Vector3<f64> {
        let plant = Vessel::new(VesselParams::paper(), "vessel").unwrap();
        let grid = TimeGrid::new(dt, 2.0).unwrap();
        let mut cfg = RunConfig::new(
            plant,
            Disturbance::paper(),
            controller.clone(),
            grid,
            Vector3::new(0.3, -0.2, 0.1),
            Vector3::new(0.5, 0.0, 0.0),
        );
        cfg.integrator = scheme;
        setup(&mut cfg);
        let out = simulate(&cfg, &circle(&cfg.grid)).unwrap();
        assert_eq!(out.status, Status::Ok);
        let n = out.records.len() - 1;
        let e = &out.records.eta;
        Vector3::new(e[3 * n], e[3 * n + 1], e[3 * n + 2])
    }

    /// Euler's global error halves with the step, with every optional stage.
    #[test]
    fn euler_is_first_order_with_every_stage() {
        let model = Vessel::new(VesselParams::paper(), "model").unwrap();
        let controllers = [
            ControllerSpec::DobSmc(DobSmc::paper(model).unwrap()),
            ControllerSpec::Pid(Pid::paper()),
        ];
        let none = |_: &mut RunConfig| {};
        let limits = |c: &mut RunConfig| {
            c.optional_stages.actuator = Actuator::Forces(ForceLimits {
                max: Vector3::repeat(60.0),
                rate: Vector3::repeat(f64::INFINITY),
                initial: Vector3::zeros(),
            })
        };
        let sampled = |c: &mut RunConfig| {
            c.optional_stages.sampling = Some(Sampling {
                period: 0.004,
                delay: 0.0,
                noise_eta: Vector3::zeros(),
                noise_nu: Vector3::zeros(),
            })
        };
        let current = |c: &mut RunConfig| {
            c.optional_stages.environment.current = Some(Current::constant(0.2, 1.0));
        };
        let setups: [&dyn Fn(&mut RunConfig); 4] = [&none, &limits, &sampled, &current];
        for c in &controllers {
            for setup in setups {
                let fine = final_pose(c, 2.5e-4, Integrator::Rk4, setup);
                let e1 = (final_pose(c, 2e-3, Integrator::Euler, setup) - fine).norm();
                let e2 = (final_pose(c, 1e-3, Integrator::Euler, setup) - fine).norm();
                assert!(e2 > 1e-7, "Euler must differ from RK4: {e2}");
                let ratio = e1 / e2;
                assert!((1.9..2.1).contains(&ratio), "ratio {ratio} ({e1}, {e2})");
            }
        }
    }

    /// RK4 set explicitly is the default loop, bit for bit.
    #[test]
    fn rk4_setting_is_the_default() {
        let c = ControllerSpec::Pid(Pid::paper());
        let a = final_pose(&c, 1e-3, Integrator::Rk4, &|_| {});
        let b = final_pose(&c, 1e-3, Integrator::default(), &|_| {});
        assert_eq!(a, b);
    }
}

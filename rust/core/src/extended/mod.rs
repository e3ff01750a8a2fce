//! The closed loop beyond the paper: actuators ([`crate::actuator`]), sampled-data control with
//! measurement noise and delay ([`crate::sampling`]) and the environment
//! ([`crate::environment`]), alone or together, with the paper's lumped disturbance (43) on top.
//!
//! [`crate::simulation::simulate`] hands a run here only when [`Extras::is_active`]; the paper's
//! path is untouched and pays nothing for these features. The choice is made once, at the top of
//! a run, between two loops, each generic over the controller:
//!
//! - **continuous-time** (no control period): the controller is evaluated at every RK4 stage as in
//!   [`crate::simulation`], the actuator's magnitude limits act on each stage's command, the
//!   environment adds its loads and the current its relative velocity. The state is the same
//!   12-vector `[eta, nu, controller states]`;
//! - **sampled-data**: the plant state `[eta, nu]` is integrated by RK4 sub-steps under the held
//!   actuator output, and the controller, its observer and the actuator update once per period.
//!
//! In both, controllers with an observer are driven by the force the plant received
//! ([`crate::controller::Controller::state_dot_applied`]), so actuator limits do not leak into the
//! disturbance estimate. With infinite limits and no environment the continuous-time loop gives
//! the paper path's results bit for bit (a test checks it).
//!
//! Extra records, per recorded sample: the commanded force (`tau` holds the delivered one), the
//! environment's load on the hull (wind + waves + the current's equivalent load, see
//! [`crate::environment::EnvRuntime::load`]), the wave elevation at the body origin, and the
//! water-jet's thrust and nozzle angle. The run also reports the share of actuator updates in
//! which a limit was active.
//!
//! | module | what |
//! |---|---|
//! | this one | [`Extras`], [`ExtRun`] (resumable, fed the reference in chunks), [`simulate`] |
//! | `continuous` | the continuous-time stage system and its step |
//! | `sampled` | the held plant, the noisy delayed measurement and the sampled-data step |
//! | `record` | the records and the divergence checks |

mod continuous;
mod record;
mod sampled;
#[cfg(test)]
mod tests;

use crate::actuator::Actuator;
use crate::controller::{Controller, ControllerSpec, CtrlState, Measurement, CTRL_STATES};
use crate::disturbance::StageDisturbance;
use crate::environment::{EnvRuntime, Environment};
use crate::error::{CoreError, CoreResult};
use crate::metrics::Summary;
use crate::reference::{RefSample, StageSamples};
use crate::rng::{Rng, Stream};
use crate::sampling::{Sampling, Schedule};
use crate::simulation::{RunConfig, RunOutput, State, Status, VALUES_PER_SAMPLE};
use continuous::{ContinuousLoop, StageIn};
use nalgebra::Vector3;
use record::{split, state_problem, Recorder, Sample};
use sampled::{measure, HeldPlant, PlantIn, PlantState, SampledState};
use std::collections::VecDeque;

/// The optional stages of a run. The default is the paper's loop (all off).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Extras {
    pub actuator: Actuator,
    /// Sampled-data control; `None` is continuous-time control.
    pub sampling: Option<Sampling>,
    pub environment: Environment,
    /// Seed of every random source of the run (noise, gusts, current, wave phases).
    pub seed: u64,
}

impl Extras {
    /// Whether the run needs this module's loops.
    pub fn is_active(&self) -> bool {
        self.actuator.is_active() || self.sampling.is_some() || self.environment.is_active()
    }

    /// Validate against the RK4 step; returns the sampled-data schedule, if any.
    pub fn validate(&self, dt: f64) -> CoreResult<Option<Schedule>> {
        let schedule = match &self.sampling {
            Some(s) => Some(s.schedule(dt)?),
            None => None,
        };
        self.actuator.validate(schedule.is_some())?;
        self.environment.validate()?;
        Ok(schedule)
    }

    /// f64 values recorded per sample besides [`VALUES_PER_SAMPLE`].
    pub fn extra_values_per_sample(&self) -> u64 {
        let mut n = 3; // tau_command
        if self.environment.is_active() {
            n += 3;
        }
        if self.environment.waves.is_some() {
            n += 1;
        }
        if matches!(self.actuator, Actuator::WaterJet(_)) {
            n += 2;
        }
        n
    }
}

/// Records of the optional stages, row-major like [`crate::simulation::Records`]; empty when not applicable.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExtraRecords {
    /// The controller's command `(samples, 3)`.
    pub tau_command: Vec<f64>,
    /// Environment's load on the hull `(samples, 3)`, if there is an environment.
    pub environment_load: Vec<f64>,
    /// Wave elevation at the body origin `(samples,)`, if there are waves.
    pub wave_elevation: Vec<f64>,
    /// Water-jet `[thrust, delta]` `(samples, 2)`, for a water-jet.
    pub waterjet: Vec<f64>,
    /// Actuator updates (RK4 steps in continuous time, control periods in sampled data).
    pub actuator_updates: u64,
    /// Updates in which a magnitude or rate limit was active.
    pub limited_updates: u64,
}

/// Binds `$c` to the concrete controller inside `$spec` and evaluates `$body` (the one place
/// here that lists the controllers).
macro_rules! with_controller {
    ($spec:expr, $c:ident => $body:expr) => {
        match $spec {
            ControllerSpec::DobSmc($c) => $body,
            ControllerSpec::Pid($c) => $body,
            ControllerSpec::Adsc($c) => $body,
            ControllerSpec::OpenLoop($c) => $body,
        }
    };
}

/// Run with the optional stages in one chunk. Called by [`crate::simulation::simulate`] after
/// the common validation when `cfg.extras.is_active()`.
pub fn simulate(cfg: &RunConfig, reference: &[RefSample]) -> CoreResult<RunOutput> {
    let mut run = ExtRun::new(cfg.clone())?;
    run.advance(reference)?;
    run.finish()
}

fn check_budget(cfg: &RunConfig) -> CoreResult<()> {
    // The paper path's budget (records and reference) was checked by `cfg.validate()`; here the
    // optional records come on top.
    let per_sample = (VALUES_PER_SAMPLE + cfg.extras.extra_values_per_sample()) * 8;
    let samples = cfg.n_records();
    let bytes = samples.saturating_mul(per_sample);
    if bytes > cfg.max_record_bytes {
        let fit = (cfg.max_record_bytes / per_sample).saturating_sub(2).max(1);
        let suggested = cfg
            .grid
            .n_steps()
            .div_ceil(fit)
            .max(cfg.record_every.saturating_add(1));
        return Err(CoreError::TooLarge {
            samples,
            bytes,
            limit: cfg.max_record_bytes,
            suggested_record_every: suggested,
            note: format!(
                " (with the {} extra values per sample the actuators, sampling and environment \
                 record)",
                cfg.extras.extra_values_per_sample()
            ),
        });
    }
    Ok(())
}

/// The loop-specific state.
#[derive(Debug, Clone)]
enum Mode {
    /// Continuous-time control: plant and controller states in one RK4 state.
    Continuous { x: State },
    /// Sampled-data control.
    Sampled(Box<SampledState>),
}

/// A run with the optional stages in progress, fed its reference in chunks: stage samples in
/// order, the first chunk `2 m + 1` of them (stage 0 and `m` steps), later chunks `2 m`, so every
/// chunk ends on a step boundary. One chunk or many give the same result bit for bit.
#[derive(Debug, Clone)]
pub struct ExtRun {
    cfg: RunConfig,
    env: EnvRuntime,
    mode: Mode,
    /// Steps taken.
    step: u64,
    /// Stage samples received.
    stages: u64,
    /// The reference at the start of the next step.
    start: RefSample,
    rec: Recorder,
    summary: Summary,
    /// `d` of (43) on the stage grid, as the paper's loop tabulates it.
    disturbance: StageDisturbance,
    status: Status,
    updates: u64,
    limited: u64,
}

impl ExtRun {
    /// Validate the settings (`cfg.validate()` and the optional stages) and set up the loop.
    pub fn new(cfg: RunConfig) -> CoreResult<Self> {
        cfg.validate()?;
        let schedule = cfg.extras.validate(cfg.grid.dt)?;
        check_budget(&cfg)?;
        let env = EnvRuntime::new(&cfg.extras.environment, cfg.grid.dt, cfg.extras.seed)?;
        let mut x = PlantState::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&cfg.eta0);
        x.fixed_rows_mut::<3>(3).copy_from(&cfg.nu0);
        let mode = match (schedule, &cfg.extras.sampling) {
            (Some(schedule), Some(smp)) => {
                let mut rng = Rng::stream(cfg.extras.seed, Stream::MeasurementNoise);
                let y0 = measure(&x, smp, schedule.noisy, &mut rng);
                let mut delay_line = VecDeque::with_capacity(schedule.delay_periods + 1);
                for _ in 0..schedule.delay_periods {
                    delay_line.push_back(y0);
                }
                Mode::Sampled(Box::new(SampledState {
                    schedule,
                    period: smp.period,
                    x,
                    z: CtrlState::zeros(),
                    rng,
                    delay_line,
                    first: Some(y0),
                    act: cfg.extras.actuator.initial(),
                    tau_command: Vector3::zeros(),
                    d_hat: Vector3::zeros(),
                }))
            }
            _ => {
                let mut x12 = State::zeros();
                x12.fixed_rows_mut::<6>(0).copy_from(&x);
                Mode::Continuous { x: x12 }
            }
        };
        let observer = with_controller!(&cfg.controller, c => c.has_observer());
        let rec = Recorder::new(&cfg, observer)?;
        let disturbance = StageDisturbance::new(&cfg.disturbance, &cfg.grid);
        Ok(Self {
            cfg,
            env,
            mode,
            step: 0,
            stages: 0,
            start: RefSample::default(),
            rec,
            summary: Summary::new(),
            disturbance,
            status: Status::Ok,
            updates: 0,
            limited: 0,
        })
    }

    /// The status of a run that stops at step start `t` (the current step) for `reason`.
    fn diverged(&self, t: f64, reason: String) -> Status {
        Status::Diverged {
            time: t,
            reason,
            last_valid: self
                .step
                .checked_sub(1)
                .map(|j| self.cfg.grid.step_start(j)),
        }
    }

    /// How the run stands.
    pub fn status(&self) -> &Status {
        &self.status
    }

    /// RK4 steps taken so far.
    pub fn steps_taken(&self) -> u64 {
        self.step
    }

    /// Stage samples received so far.
    pub fn stages_received(&self) -> u64 {
        self.stages
    }

    /// Take the next chunk of stage samples and step through it.
    pub fn advance<S: StageSamples + ?Sized>(&mut self, samples: &S) -> CoreResult<()> {
        let spec = self.cfg.controller.clone();
        with_controller!(&spec, c => self.advance_with(c, samples))
    }

    /// Close the run at `t_final` (or where it diverged) and hand over its records.
    pub fn finish(self) -> CoreResult<RunOutput> {
        let spec = self.cfg.controller.clone();
        with_controller!(&spec, c => self.finish_with(c))
    }

    /// [`ExtRun::advance`] with a controller of the caller's own in place of `cfg.controller`.
    pub fn advance_with<C: Controller, S: StageSamples + ?Sized>(
        &mut self,
        controller: &C,
        samples: &S,
    ) -> CoreResult<()> {
        let total = self.cfg.grid.n_stages();
        let received = self.stages + samples.len() as u64;
        if samples.is_empty() || received > total || received % 2 == 0 {
            return Err(CoreError::Invalid {
                name: "reference".into(),
                reason: format!(
                    "a chunk of {} stage samples after {} of {total} does not end on a step \
                     boundary (the first chunk has 2 m + 1 samples, later ones 2 m)",
                    samples.len(),
                    self.stages
                ),
            });
        }
        let mut k = 0;
        if self.stages == 0 {
            self.start = samples.get(0);
            self.initialise(controller);
            k = 1;
        }
        self.stages = received;
        while k + 1 < samples.len() && self.status == Status::Ok {
            let (mid, end) = (samples.get(k), samples.get(k + 1));
            match &mut self.mode {
                Mode::Continuous { .. } => self.continuous_step(controller, &mid, &end),
                Mode::Sampled(_) => self.sampled_step(controller, &mid, &end),
            }
            self.start = end;
            k += 2;
        }
        Ok(())
    }

    /// The controller's initial state from the first measurement and reference sample.
    fn initialise<C: Controller>(&mut self, controller: &C) {
        let start = self.start;
        match &mut self.mode {
            Mode::Continuous { x } => {
                let m0 = Measurement::new(0.0, self.cfg.eta0, self.cfg.nu0, &start);
                x.fixed_rows_mut::<CTRL_STATES>(6)
                    .copy_from(&controller.initial_state(&m0));
            }
            Mode::Sampled(s) => {
                let (eta, nu) = s.first.unwrap_or((self.cfg.eta0, self.cfg.nu0));
                let m0 = Measurement::new(0.0, eta, nu, &start);
                s.z = controller.initial_state(&m0);
            }
        }
    }

    /// [`ExtRun::finish`] with the controller given to [`ExtRun::advance_with`].
    pub fn finish_with<C: Controller>(mut self, controller: &C) -> CoreResult<RunOutput> {
        let cfg = &self.cfg;
        let n = cfg.grid.n_steps();
        let t_end = match &self.status {
            Status::Diverged { time, .. } => *time,
            Status::Ok if self.step < n => {
                return Err(CoreError::Invalid {
                    name: "reference".into(),
                    reason: format!(
                        "the run has taken {} of its {n} steps; give it the remaining stage \
                         samples before finishing",
                        self.step
                    ),
                });
            }
            Status::Ok => cfg.grid.t_final,
        };
        if self.status == Status::Ok {
            let last = self.start;
            let d_end = self.disturbance.at(2 * n);
            match &self.mode {
                Mode::Continuous { x } => {
                    let (eta, nu, _) = split(x);
                    let (stages, zeta) = self.env.stages(t_end, 0.0, &eta, &nu);
                    let actuator = &cfg.extras.actuator;
                    let sys = ContinuousLoop {
                        plant: &cfg.plant,
                        controller,
                        actuator,
                        idle: actuator.initial(),
                        env: &self.env,
                    };
                    let (dx, aux) = sys.evaluate(
                        t_end,
                        x,
                        &StageIn {
                            r: last,
                            d: d_end,
                            env: stages[0],
                        },
                    );
                    if let Some(reason) = state_problem(x, cfg.divergence_bound, false)
                        .or_else(|| state_problem(&dx, f64::INFINITY, true))
                    {
                        self.status = Status::Diverged {
                            time: t_end,
                            reason,
                            last_valid: n.checked_sub(1).map(|j| cfg.grid.step_start(j)),
                        };
                    } else {
                        let env_load = self.env.load(&cfg.plant, &stages[0], &eta, &nu);
                        self.rec.keep(
                            &mut self.summary,
                            &Sample {
                                t: t_end,
                                eta,
                                nu,
                                reference: &last,
                                act: &aux.act,
                                tau_command: aux.out.tau,
                                d: aux.d,
                                d_hat: aux.out.d_hat,
                                env_load,
                                zeta,
                            },
                            true,
                        );
                    }
                }
                Mode::Sampled(s) => {
                    let eta = Vector3::new(s.x[0], s.x[1], s.x[2]);
                    let nu = Vector3::new(s.x[3], s.x[4], s.x[5]);
                    let (stages, zeta) = self.env.stages(t_end, 0.0, &eta, &nu);
                    let sys = HeldPlant {
                        plant: &cfg.plant,
                        env: &self.env,
                        tau: s.act.tau,
                    };
                    let inp = PlantIn {
                        d: d_end,
                        env: stages[0],
                    };
                    let (dx, d) = sys.evaluate(t_end, &s.x, &inp);
                    if let Some(reason) = state_problem(&s.x, cfg.divergence_bound, false)
                        .or_else(|| state_problem(&dx, f64::INFINITY, true))
                    {
                        self.status = Status::Diverged {
                            time: t_end,
                            reason,
                            last_valid: n.checked_sub(1).map(|j| cfg.grid.step_start(j)),
                        };
                    } else {
                        let env_load = self.env.load(&cfg.plant, &stages[0], &eta, &nu);
                        self.rec.keep(
                            &mut self.summary,
                            &Sample {
                                t: t_end,
                                eta,
                                nu,
                                reference: &last,
                                act: &s.act,
                                tau_command: s.tau_command,
                                d,
                                d_hat: s.d_hat,
                                env_load,
                                zeta,
                            },
                            true,
                        );
                    }
                }
            }
        }
        let mut extra = self.rec.extra;
        extra.actuator_updates = self.updates;
        extra.limited_updates = self.limited;
        let metrics = self.summary.value();
        Ok(RunOutput {
            records: self.rec.records,
            miac: metrics.miac,
            metrics,
            status: self.status,
            steps: self.step,
            t_end,
            extras: Some(extra),
        })
    }
}

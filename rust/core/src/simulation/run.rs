//! Resumable runs: [`Run`] picks the stages of the loop once from its [`RunConfig`] and is fed
//! the reference in chunks; this is the one place that lists the controllers and the stage
//! combinations the loop is compiled for.

use crate::actuator::Actuator;
use crate::controller::{Controller, ControllerSpec};
use crate::disturbance::StageDisturbance;
use crate::environment::EnvRuntime;
use crate::error::{CoreError, CoreResult};
use crate::reference::StageSamples;
use crate::simulation::closed_loop::{initial_state, ClosedLoop, Finished, LoopSettings};
use crate::simulation::config::RunConfig;
use crate::simulation::divergence::Status;
use crate::simulation::lanes::{LaneKey, LaneRun};
use crate::simulation::records::{FullRecorder, PaperRecorder, Recorder, RunOutput};
use crate::simulation::stages::{Continuous, Ideal, Sampled, StillWater};
use crate::trajectory::{PaperPath, PathSamples};
use crate::with_controller;

/// The paper's loop: ideal actuator, continuous-time control, still water, the paper's records.
/// Every stage but the disturbance is zero-sized.
type PaperLoop = ClosedLoop<StageDisturbance, Ideal, Continuous, StillWater, PaperRecorder>;
/// A path follower's loop without optional stages: the paper's zero-sized stages, with the
/// recorder of the path's columns.
type PathLoop = ClosedLoop<StageDisturbance, Ideal, Continuous, StillWater, FullRecorder>;
/// Continuous-time control with the optional actuator and environment.
type ContinuousLoop = ClosedLoop<StageDisturbance, Actuator, Continuous, EnvRuntime, FullRecorder>;
/// Sampled-data control with the optional actuator and environment.
type SampledLoop = ClosedLoop<StageDisturbance, Actuator, Sampled, EnvRuntime, FullRecorder>;

/// Binds `$l` to the loop inside `$stage_loop` and evaluates `$body`.
macro_rules! with_loop {
    ($stage_loop:expr, $l:ident => $body:expr) => {
        match $stage_loop {
            StageLoop::Paper($l) => $body,
            StageLoop::Path($l) => $body,
            StageLoop::Continuous($l) => $body,
            StageLoop::Sampled($l) => $body,
        }
    };
}

/// The stages a run was set up with (chosen once, in [`Run::new`]).
// The paper's loop state stays inline (no indirection on its path); the others are boxed.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum StageLoop {
    Paper(PaperLoop),
    Path(Box<PathLoop>),
    Continuous(Box<ContinuousLoop>),
    Sampled(Box<SampledLoop>),
}

/// A closed-loop run in progress, fed its reference in chunks (see
/// [`crate::simulation::closed_loop::ClosedLoop`] for the chunks it takes). [`Run::finish`]
/// closes it once all `2 N + 1` stage samples are in.
#[derive(Debug, Clone)]
pub struct Run {
    cfg: RunConfig,
    stage_loop: StageLoop,
}

impl Run {
    /// Validate `cfg` and set up the loop with its stages.
    pub fn new(cfg: RunConfig) -> CoreResult<Self> {
        let observer = with_controller!(&cfg.controller, c => c.has_observer());
        Self::build(cfg, observer)
    }

    /// [`Run::new`] for a run driven by `controller` through [`Run::advance_with`] (its records
    /// follow `controller`, not `cfg.controller`).
    pub fn new_with<C: Controller>(cfg: RunConfig, controller: &C) -> CoreResult<Self> {
        Self::build(cfg, controller.has_observer())
    }

    /// The one place a run's settings are checked as a whole (the record budget included).
    fn build(mut cfg: RunConfig, observer: bool) -> CoreResult<Self> {
        cfg.validate()?;
        cfg.controller = cfg
            .controller
            .for_jet(cfg.optional_stages.actuator.jet_x_delta())?;
        let full = cfg.optional_stages.is_active() || cfg.controller.follows_path();
        let schedule = if full {
            cfg.validate_optional_stages()?
        } else {
            None
        };
        if !cfg.keep_records {
            cfg.record_every = u64::MAX; // records t = 0 and the end only
        }
        let disturbance = StageDisturbance::new(&cfg.disturbance, &cfg.grid);
        let (eta0, nu0) = (&cfg.eta0, &cfg.nu0);
        let stage_loop = if !cfg.optional_stages.is_active() && full {
            let rec = FullRecorder::new(&cfg, observer)?;
            StageLoop::Path(Box::new(ClosedLoop::new(
                eta0,
                nu0,
                disturbance,
                Ideal,
                Continuous,
                StillWater,
                rec,
            )))
        } else if !full {
            let rec = PaperRecorder::new(&cfg, observer)?;
            StageLoop::Paper(ClosedLoop::new(
                eta0,
                nu0,
                disturbance,
                Ideal,
                Continuous,
                StillWater,
                rec,
            ))
        } else {
            let e = &cfg.optional_stages;
            let env = EnvRuntime::new(&e.environment, cfg.grid.dt, e.seed)?;
            let rec = FullRecorder::new(&cfg, observer)?;
            let actuator = e.actuator.clone();
            match (schedule, &e.sampling) {
                (Some(schedule), Some(smp)) => {
                    let x0 = initial_state(eta0, nu0);
                    let sampled = Sampled::new(schedule, smp, actuator.initial(), &x0, e.seed);
                    StageLoop::Sampled(Box::new(ClosedLoop::new(
                        eta0,
                        nu0,
                        disturbance,
                        actuator,
                        sampled,
                        env,
                        rec,
                    )))
                }
                _ => StageLoop::Continuous(Box::new(ClosedLoop::new(
                    eta0,
                    nu0,
                    disturbance,
                    actuator,
                    Continuous,
                    env,
                    rec,
                ))),
            }
        };
        Ok(Self { cfg, stage_loop })
    }

    /// The group key of this run for a chunk of `chunk_len` samples, if lanes can step it
    /// there ([`crate::simulation::lanes`]): the paper's loop with C3.
    pub(crate) fn lane_key(&self, chunk_len: usize) -> Option<LaneKey> {
        match (&self.stage_loop, &self.cfg.controller) {
            (StageLoop::Paper(l), ControllerSpec::DobSmc(c)) if *l.status() == Status::Ok => {
                LaneKey::of(
                    &self.cfg,
                    c,
                    l.steps_taken(),
                    l.stages_received(),
                    chunk_len,
                )
            }
            _ => None,
        }
    }

    /// This run as the lanes step it (a run with a [`Run::lane_key`]).
    pub(crate) fn lane_run<'a, S: StageSamples>(
        &'a mut self,
        samples: &'a S,
    ) -> Option<LaneRun<'a, S>> {
        match (&mut self.stage_loop, &self.cfg.controller) {
            (StageLoop::Paper(l), ControllerSpec::DobSmc(controller)) => Some(LaneRun {
                cfg: &self.cfg,
                controller,
                parts: l.parts(),
                samples,
            }),
            _ => None,
        }
    }

    /// The run's settings.
    pub fn config(&self) -> &RunConfig {
        &self.cfg
    }

    fn settings(cfg: &RunConfig) -> LoopSettings<'_> {
        LoopSettings {
            grid: &cfg.grid,
            record_every: cfg.record_every,
            divergence_bound: cfg.divergence_bound,
            integrator: cfg.integrator,
        }
    }

    /// RK4 steps taken so far.
    pub fn steps_taken(&self) -> u64 {
        with_loop!(&self.stage_loop, l => l.steps_taken())
    }

    /// Stage samples received so far (the index of the next one expected).
    pub fn stages_received(&self) -> u64 {
        with_loop!(&self.stage_loop, l => l.stages_received())
    }

    /// How the run stands: `Ok` while it steps, `Diverged` once it stopped.
    pub fn status(&self) -> &Status {
        with_loop!(&self.stage_loop, l => l.status())
    }

    /// Take the next chunk of stage samples and step through it.
    pub fn advance<S: StageSamples + ?Sized>(&mut self, samples: &S) -> CoreResult<()> {
        let Self { cfg, stage_loop } = self;
        with_controller!(&cfg.controller, c => Self::advance_loop(cfg, stage_loop, c, samples))
    }

    /// [`Run::advance`] through the stages up to `stop` (exclusive) of the paper's `path`,
    /// evaluated by the core at each stage time.
    pub fn advance_path(&mut self, path: PaperPath, stop: u64) -> CoreResult<()> {
        let samples = self.path_samples(path, stop)?;
        self.advance(&samples)
    }

    /// The next stage samples up to `stop` (exclusive) of the paper's `path`, checked against
    /// the samples received so far (for [`Run::advance_with`] on a paper path).
    pub fn path_samples(&self, path: PaperPath, stop: u64) -> CoreResult<PathSamples> {
        let (first, n_stages) = (self.stages_received(), self.cfg.grid.n_stages());
        if stop <= first || stop > n_stages {
            return Err(CoreError::PathStop {
                first,
                n_stages,
                stop,
            });
        }
        Ok(PathSamples {
            path,
            grid: self.cfg.grid,
            first,
            len: (stop - first) as usize,
        })
    }

    /// [`Run::advance`] with a controller of the caller's own in place of `cfg.controller`.
    pub fn advance_with<C: Controller, S: StageSamples + ?Sized>(
        &mut self,
        controller: &C,
        samples: &S,
    ) -> CoreResult<()> {
        Self::advance_loop(&self.cfg, &mut self.stage_loop, controller, samples)
    }

    fn advance_loop<C: Controller, S: StageSamples + ?Sized>(
        cfg: &RunConfig,
        stage_loop: &mut StageLoop,
        controller: &C,
        samples: &S,
    ) -> CoreResult<()> {
        let set = Self::settings(cfg);
        let x0 = (&cfg.eta0, &cfg.nu0);
        with_loop!(stage_loop, l => l.advance(&set, &cfg.plant, controller, x0, samples))
    }

    /// Close the run at `t_final` (or where it diverged) and hand over its records and indices.
    pub fn finish(self) -> CoreResult<RunOutput> {
        let Self { cfg, stage_loop } = self;
        with_controller!(&cfg.controller, c => Self::finish_loop(&cfg, stage_loop, c))
    }

    /// [`Run::finish`] with the controller given to [`Run::advance_with`].
    pub fn finish_with<C: Controller>(self, controller: &C) -> CoreResult<RunOutput> {
        Self::finish_loop(&self.cfg, self.stage_loop, controller)
    }

    fn finish_loop<C: Controller>(
        cfg: &RunConfig,
        stage_loop: StageLoop,
        controller: &C,
    ) -> CoreResult<RunOutput> {
        let set = Self::settings(cfg);
        let done: Finished = match stage_loop {
            StageLoop::Paper(l) => l.finish(&set, &cfg.plant, controller)?,
            StageLoop::Path(l) => l.finish(&set, &cfg.plant, controller)?,
            StageLoop::Continuous(l) => l.finish(&set, &cfg.plant, controller)?,
            StageLoop::Sampled(l) => l.finish(&set, &cfg.plant, controller)?,
        };
        let metrics = done.summary.value();
        Ok(RunOutput {
            records: done.records,
            miac: metrics.miac,
            metrics,
            status: done.status,
            steps: done.steps,
            t_end: done.t_end,
            extras: done.extras,
        })
    }
}

//! Stepping the plant from outside (MPC, reinforcement learning): [`PlantStepper`] holds a
//! force `tau` over a period (zero-order hold) and integrates the plant (1)-(6) under it and
//! the disturbance `d(t)` of (3) with RK4 sub-steps of `dt`; [`step_many`] steps many of them
//! across threads in one call.
//!
//! This is the closed loop of [`crate::simulation::closed_loop`] with one stage swapped: the
//! sampling stage is [`Held`], whose control update takes the held force from the caller instead
//! of from a controller (the hold of [`crate::simulation::stages::Sampled`], [`Hold`], with the
//! force set from outside). The recorder is [`NoRecords`] and the reference [`NoReference`] (a
//! plant has no path to track). So holding a sequence of forces gives the states
//! [`crate::simulation::simulate`] gives with an [`crate::controller::OpenLoop`] over that
//! sequence, through the same code: the same RK4 with `R(psi)` one stage ahead, the same
//! tabulated `d(t)`, the same divergence checks, the same actuator and environment stages.
//!
//! Time: a stepper reset at `t0` is at `t0 + k dt` after `k` sub-steps (`k dt` computed as
//! the loop computes its grid). `d(t)` is shifted to start at `t0` exactly (each term's phase
//! moves by `omega t0`); the environment's random processes (current, gusts) and the wave
//! field start afresh at every reset, from the stepper's seed. A time `t` (a reset's, or one a
//! step would reach) where doubles are more than [`TIME_RESOLUTION`] `dt` apart is refused: the
//! plant's time would stop advancing by `dt` there.
//!
//! Checks at the call boundary (none per sub-step beyond the loop's own): a reset state must be
//! within the divergence bound, and the state every step hands back is checked as the loop checks
//! the state at the start of each sub-step (finite, within the bound); one that is not ends the
//! plant as diverged at the step's end ([`PlantStepper::status`]), so no call returns a NaN or
//! out-of-bound state as "ok". One call takes at most [`MAX_CALL_STEPS`] sub-steps, in chunks of
//! [`CHUNK_STEPS`] between which a caller's `stop` is asked whether to go on (Ctrl-C in the
//! binding): a stopped call leaves the plant at the end of its last chunk, at that time.

use crate::actuator::{Actuator, ActuatorOutput};
use crate::batch::{for_each_parallel, Work, DEFAULT_TICK};
use crate::controller::{Controller, CtrlState, Measurement, OpenLoop};
use crate::disturbance::{Disturbance, StageDisturbance};
use crate::environment::{EnvRuntime, Environment};
use crate::error::{all_finite, finite, positive, CoreError, CoreResult};
use crate::metrics::Summary;
use crate::reference::{RefSample, StageSamples, TimeGrid, MAX_STEPS};
use crate::sampling::whole_multiple;
use crate::simulation::closed_loop::{ClosedLoop, LoopSettings};
use crate::simulation::config::{RunConfig, State, DEFAULT_DIVERGENCE_BOUND};
use crate::simulation::divergence::{problem, state_name};
use crate::simulation::lanes::{self, PlantLane};
use crate::simulation::records::{ExtraRecords, Recorder, Records, Sample};
use crate::simulation::stages::{
    ActuatorCounts, ActuatorStage, Hold, SamplingStage, StageForce, StillWater,
};
use crate::simulation::Status;
use crate::vessel::Vessel;
use nalgebra::Vector3;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Sub-steps a stepper may take between resets (a quarter of a run's [`MAX_STEPS`]).
pub const MAX_PLANT_STEPS: u64 = MAX_STEPS / 4;

/// Sub-steps one call may take (`1e8`: 10 to 100 s of work at 0.1 to 1 us a sub-step; a
/// longer hold is several calls).
pub const MAX_CALL_STEPS: u64 = 100_000_000;

/// Sub-steps between two questions to a step's `stop` ([`PlantStepper::step_until`]): about
/// a millisecond of work in still water.
pub const CHUNK_STEPS: u64 = 4096;

/// The coarsest spacing of doubles, as a fraction of `dt`, a plant's time may have.
pub const TIME_RESOLUTION: f64 = 1e-3;

/// The distance from `|t|` to the next double up.
fn spacing(t: f64) -> f64 {
    let a = t.abs();
    f64::from_bits(a.to_bits() + 1) - a
}

/// `t` (named `name`) checked against [`TIME_RESOLUTION`] of `dt`.
fn check_resolution(name: &'static str, t: f64, dt: f64, hint: &'static str) -> CoreResult<()> {
    let gap = spacing(t);
    if gap > TIME_RESOLUTION * dt {
        return Err(CoreError::TimeTooCoarse {
            name,
            t,
            dt,
            spacing: gap,
            fraction: TIME_RESOLUTION,
            hint,
        });
    }
    Ok(())
}

/// The sampling stage of a stepped plant: the force set by [`Held::hold`] goes through the
/// actuator at the next step's update and is held until the next [`Held::hold`]. The hold is
/// that of [`crate::simulation::stages::Sampled`] ([`Hold`]), set from outside instead of by a
/// controller.
#[derive(Debug, Clone)]
pub struct Held {
    hold: Hold,
    /// The force set by [`Held::hold`] and its period, until the next update delivers it.
    pending: Option<(Vector3<f64>, f64)>,
}

impl Held {
    /// Holding the actuator's initial output until the first [`Held::hold`].
    pub fn new(initial: ActuatorOutput) -> Self {
        Self {
            hold: Hold::new(initial, initial.tau),
            pending: None,
        }
    }

    /// Hold `command` from the next step on, for `period` seconds (the actuator's rate limits
    /// act over `period`).
    pub fn hold(&mut self, command: Vector3<f64>, period: f64) {
        self.pending = Some((command, period));
    }

    /// What the actuator delivers now.
    pub fn output(&self) -> &ActuatorOutput {
        self.hold.output()
    }
}

impl SamplingStage for Held {
    #[inline]
    fn initialise<C: Controller>(
        &mut self,
        _: &C,
        _: &mut State,
        _: &Vector3<f64>,
        _: &Vector3<f64>,
        _: &RefSample,
    ) {
    }

    #[inline]
    fn update<C: Controller, A: ActuatorStage>(
        &mut self,
        _: &C,
        actuator: &A,
        _: u64,
        _: f64,
        _: &State,
        _: &RefSample,
        counts: &mut ActuatorCounts,
        _: f64,
    ) -> Option<String> {
        if let Some((command, period)) = self.pending.take() {
            let no_estimate = Vector3::zeros();
            self.hold
                .set(actuator, &command, &no_estimate, period, counts);
        }
        None
    }

    #[inline(always)]
    fn stage<C: Controller, A: ActuatorStage>(
        &self,
        _: &C,
        _: &A,
        _: &ActuatorOutput,
        _: &Measurement<'_>,
        _: &CtrlState,
    ) -> StageForce {
        self.hold.force()
    }

    #[inline]
    fn count_step(&self, _: &StageForce, _: &mut ActuatorCounts) {}
}

/// The recorder of a stepped plant: nothing is recorded (the caller has every state it is
/// handed back).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoRecords;

impl Recorder for NoRecords {
    fn new(_: &RunConfig, _: bool) -> CoreResult<Self> {
        Ok(Self)
    }
    #[inline(always)]
    fn keep(&mut self, _: &mut Summary, _: &Sample<'_>, _: bool) -> Option<String> {
        None
    }
    fn finish(self, _: u64, _: u64) -> (Records, Option<ExtraRecords>) {
        let none = Records::with_capacity(0, false);
        (
            none.unwrap_or_else(|_| unreachable!("no records allocate nothing")),
            None,
        )
    }
}

/// `len` stage samples of no reference (a plant tracks nothing).
#[derive(Debug, Clone, Copy)]
pub struct NoReference(pub usize);

impl StageSamples for NoReference {
    #[inline]
    fn len(&self) -> usize {
        self.0
    }
    #[inline(always)]
    fn get(&self, _: usize) -> RefSample {
        RefSample::default()
    }
}

type StillLoop = ClosedLoop<StageDisturbance, Actuator, Held, StillWater, NoRecords>;
type EnvLoop = ClosedLoop<StageDisturbance, Actuator, Held, EnvRuntime, NoRecords>;

/// The loop of a stepper: still water (no indirection), or with the environment stage.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum HeldLoop {
    Still(StillLoop),
    Env(Box<EnvLoop>),
}

macro_rules! with_loop {
    ($held_loop:expr, $l:ident => $body:expr) => {
        match $held_loop {
            HeldLoop::Still($l) => $body,
            HeldLoop::Env($l) => $body,
        }
    };
}

/// What a stepped plant is made of.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantConfig {
    pub vessel: Vessel,
    pub disturbance: Disturbance,
    /// RK4 sub-step (s).
    pub dt: f64,
    pub actuator: Actuator,
    pub environment: Environment,
    /// Seed of the environment's random sources.
    pub seed: u64,
    /// A state entry beyond this magnitude (or a non-finite state) stops the plant as diverged.
    pub divergence_bound: f64,
}

impl PlantConfig {
    /// `vessel` under `disturbance`, sub-steps of `dt`, ideal actuator, still water.
    pub fn new(vessel: Vessel, disturbance: Disturbance, dt: f64) -> Self {
        Self {
            vessel,
            disturbance,
            dt,
            actuator: Actuator::Ideal,
            environment: Environment::default(),
            seed: 0,
            divergence_bound: DEFAULT_DIVERGENCE_BOUND,
        }
    }

    /// Check every setting.
    pub fn validate(&self) -> CoreResult<()> {
        positive("dt", self.dt)?;
        let max = f64::MAX / MAX_PLANT_STEPS as f64;
        if self.dt > max {
            return Err(CoreError::PlantStepTooLong {
                dt: self.dt,
                max,
                max_steps: MAX_PLANT_STEPS,
            });
        }
        self.disturbance.validate()?;
        self.actuator.validate(true)?;
        self.environment.validate()?;
        positive("divergence_bound", self.divergence_bound)?;
        Ok(())
    }
}

/// A plant stepped from outside: see the module docs.
#[derive(Debug, Clone)]
pub struct PlantStepper {
    cfg: PlantConfig,
    grid: TimeGrid,
    t0: f64,
    eta0: Vector3<f64>,
    nu0: Vector3<f64>,
    /// `d` shifted to start at `t0`.
    disturbance: Disturbance,
    held_loop: HeldLoop,
    /// Set when the state a step ended on was not valid (the loop checks a state only at the
    /// start of the next sub-step): the plant stopped there.
    stopped: Option<Status>,
}

/// The force the loop's stage asks a controller for; a stepped plant has none (the held force
/// replaces it, [`Held::stage`]).
const NO_CONTROLLER: OpenLoop = OpenLoop {
    tau: Vector3::new(0.0, 0.0, 0.0),
};

impl PlantStepper {
    /// A stepper at rest at the origin, `t = 0`.
    pub fn new(cfg: PlantConfig) -> CoreResult<Self> {
        cfg.validate()?;
        let grid = TimeGrid::new(cfg.dt, cfg.dt * MAX_PLANT_STEPS as f64)?;
        let disturbance = cfg.disturbance.clone();
        let held_loop = Self::build(
            &cfg,
            &grid,
            &disturbance,
            &Vector3::zeros(),
            &Vector3::zeros(),
        )?;
        Ok(Self {
            cfg,
            grid,
            t0: 0.0,
            eta0: Vector3::zeros(),
            nu0: Vector3::zeros(),
            disturbance,
            held_loop,
            stopped: None,
        })
    }

    fn build(
        cfg: &PlantConfig,
        grid: &TimeGrid,
        disturbance: &Disturbance,
        eta0: &Vector3<f64>,
        nu0: &Vector3<f64>,
    ) -> CoreResult<HeldLoop> {
        let stage_d = StageDisturbance::new(disturbance, grid);
        let held = Held::new(cfg.actuator.initial());
        let act = cfg.actuator.clone();
        Ok(if cfg.environment.is_active() {
            let env = EnvRuntime::new(&cfg.environment, cfg.dt, cfg.seed)?;
            HeldLoop::Env(Box::new(ClosedLoop::new(
                eta0, nu0, stage_d, act, held, env, NoRecords,
            )))
        } else {
            HeldLoop::Still(ClosedLoop::new(
                eta0, nu0, stage_d, act, held, StillWater, NoRecords,
            ))
        })
    }

    /// The settings.
    pub fn config(&self) -> &PlantConfig {
        &self.cfg
    }

    /// Start again at `(eta, nu)` at time `t0`, with the actuator at its initial output and the
    /// environment's random processes restarted from `seed` (or the configured seed).
    pub fn reset(
        &mut self,
        eta: Vector3<f64>,
        nu: Vector3<f64>,
        t0: f64,
        seed: Option<u64>,
    ) -> CoreResult<()> {
        self.check_reset(&eta, &nu, t0)?;
        if let Some(s) = seed {
            self.cfg.seed = s;
        }
        let mut d = self.cfg.disturbance.clone();
        for term in &mut d.terms {
            term.phase += term.omega * t0;
        }
        self.held_loop = Self::build(&self.cfg, &self.grid, &d, &eta, &nu)?;
        (self.disturbance, self.t0, self.eta0, self.nu0) = (d, t0, eta, nu);
        self.stopped = None;
        Ok(())
    }

    /// What [`PlantStepper::reset`] checks before it changes anything: `eta`, `nu` finite and
    /// within the divergence bound, `t0` finite and fine enough for `dt` ([`TIME_RESOLUTION`]).
    pub fn check_reset(&self, eta: &Vector3<f64>, nu: &Vector3<f64>, t0: f64) -> CoreResult<()> {
        all_finite("eta", eta.as_slice())?;
        all_finite("nu", nu.as_slice())?;
        finite("t", t0)?;
        let bound = self.cfg.divergence_bound;
        for (name, v) in [("eta", eta), ("nu", nu)] {
            if let Some(i) = v.iter().position(|x| x.abs() > bound) {
                return Err(CoreError::ResetBeyondBound {
                    name: format!("{name}[{i}]"),
                    value: v[i],
                    bound,
                });
            }
        }
        check_resolution("t", t0, self.cfg.dt, "start at a smaller |t|")
    }

    /// Sub-steps taken since the last reset.
    pub fn steps_taken(&self) -> u64 {
        with_loop!(&self.held_loop, l => l.steps_taken())
    }

    /// The time now.
    pub fn t(&self) -> f64 {
        match self.status() {
            Status::Diverged { time, .. } => self.t0 + time,
            _ => self.t0 + self.grid.step_start(self.steps_taken()),
        }
    }

    /// `[eta, nu]` now (after a divergence: the state that broke the bound, at [`Self::t`]).
    pub fn state(&self) -> [f64; 6] {
        let x = with_loop!(&self.held_loop, l => *l.state());
        [x[0], x[1], x[2], x[3], x[4], x[5]]
    }

    /// The true disturbance `d` of (3) now.
    pub fn disturbance(&self) -> Vector3<f64> {
        self.disturbance.evaluate(self.t() - self.t0)
    }

    /// The force the actuator delivers now.
    pub fn applied(&self) -> Vector3<f64> {
        with_loop!(&self.held_loop, l => l.sampling().output().tau)
    }

    /// `Ok` while the plant steps, `Diverged` once it stopped.
    pub fn status(&self) -> &Status {
        match &self.stopped {
            Some(s) => s,
            None => with_loop!(&self.held_loop, l => l.status()),
        }
    }

    /// Sub-steps of `dt` in `duration` (a positive whole multiple of `dt`, [`substeps`]).
    pub fn substeps(&self, duration: f64) -> CoreResult<u64> {
        substeps(self.cfg.dt, duration)
    }

    /// Hold `tau` for `n` sub-steps of `dt` (zero-order hold), through the actuator stage.
    /// A plant that diverges on the way, or whose final state is not finite or beyond the
    /// divergence bound, stops there ([`PlantStepper::status`]); stepping it again before a
    /// reset is an error.
    pub fn step(&mut self, tau: &Vector3<f64>, n: u64) -> CoreResult<()> {
        self.step_until(tau, n, &mut || false).map(|_| ())
    }

    /// [`PlantStepper::step`], asking `stop` after every [`CHUNK_STEPS`] sub-steps (not after
    /// the last) whether to stop there. Returns whether every sub-step was taken; a stopped step
    /// leaves the plant at the end of its last chunk (state checked as at the end of a step,
    /// time [`PlantStepper::t`]), the force held on no further.
    pub fn step_until(
        &mut self,
        tau: &Vector3<f64>,
        n: u64,
        stop: &mut dyn FnMut() -> bool,
    ) -> CoreResult<bool> {
        // One hold over the whole call (a rate limit acts over all of it), then the chunks.
        self.hold(tau, n)?;
        let mut left = n;
        let completed = loop {
            let m = left.min(CHUNK_STEPS);
            self.advance_held(m)?;
            left -= m;
            if left == 0 || self.status() != &Status::Ok {
                break true;
            }
            if stop() {
                break false;
            }
        };
        self.check_end();
        Ok(completed)
    }

    /// The start of a step of `n` sub-steps holding `tau`: the checks (an error changes
    /// nothing), then the hold of `tau` over the step's period through the actuator stage.
    fn hold(&mut self, tau: &Vector3<f64>, n: u64) -> CoreResult<()> {
        self.check_step(tau, n)?;
        let period = n as f64 * self.cfg.dt;
        with_loop!(&mut self.held_loop, l => l.sampling_mut().hold(*tau, period));
        Ok(())
    }

    /// The next `m` sub-steps of the held force (one chunk of the loop).
    fn advance_held(&mut self, m: u64) -> CoreResult<()> {
        let set = LoopSettings {
            grid: &self.grid,
            record_every: u64::MAX,
            divergence_bound: self.cfg.divergence_bound,
            integrator: crate::integrator::Integrator::Rk4,
        };
        let (plant, x0) = (&self.cfg.vessel, (&self.eta0, &self.nu0));
        with_loop!(&mut self.held_loop, l => {
            let samples = 2 * m as usize + usize::from(l.stages_received() == 0);
            l.advance(&set, plant, &NO_CONTROLLER, x0, &NoReference(samples))
        })
    }

    /// What a step checks before it holds a force (an error changes nothing).
    fn check_step(&self, tau: &Vector3<f64>, n: u64) -> CoreResult<()> {
        all_finite("tau", tau.as_slice())?;
        if n == 0 {
            return Err(CoreError::NoSubStep);
        }
        if let Status::Diverged { time, reason, .. } = self.status() {
            return Err(CoreError::SteppedAfterDivergence {
                plant: None,
                time: self.t0 + time,
                reason: reason.to_string(),
            });
        }
        let taken = self.steps_taken();
        if taken.saturating_add(n) > MAX_PLANT_STEPS {
            return Err(CoreError::PlantStepsExhausted {
                n,
                taken,
                max: MAX_PLANT_STEPS,
            });
        }
        let t_end = self.t0 + self.grid.step_start(taken + n);
        check_resolution(
            "duration",
            t_end,
            self.cfg.dt,
            "reset the plant to an earlier t",
        )
    }

    /// The start of a step of `n` sub-steps holding `tau`, as [`PlantStepper::step_until`]
    /// begins it: the checks, the hold, and its first sub-step (a chunk of one step).
    fn first_substep(&mut self, tau: &Vector3<f64>, n: u64) -> CoreResult<()> {
        self.hold(tau, n)?;
        self.advance_held(1)
    }

    /// Whether lanes can step this plant ([`crate::simulation::lanes`]): still water.
    fn lane_ready(&self) -> bool {
        matches!(self.held_loop, HeldLoop::Still(_))
    }

    /// This plant as a lane steps it, if it is running in still water.
    fn lane(&mut self) -> Option<PlantLane<'_, NoRecords>> {
        if self.stopped.is_some() {
            return None;
        }
        match &mut self.held_loop {
            HeldLoop::Still(l) if *l.status() == Status::Ok => {
                let tau = l.sampling().output().tau;
                Some(PlantLane {
                    vessel: &self.cfg.vessel,
                    grid: &self.grid,
                    divergence_bound: self.cfg.divergence_bound,
                    parts: l.parts(),
                    tau,
                })
            }
            _ => None,
        }
    }

    /// Stop the plant as diverged if the state a step ended on is not finite or beyond the
    /// bound: the check the loop makes at the start of the next sub-step, made now.
    fn check_end(&mut self) {
        if self.status() != &Status::Ok {
            return;
        }
        let x = self.state();
        let reason = problem(&x, state_name, self.cfg.divergence_bound, false);
        if let Some(reason) = reason {
            let step = self.steps_taken();
            self.stopped = Some(Status::Diverged {
                time: self.grid.step_start(step),
                reason,
                last_valid: step.checked_sub(1).map(|j| self.grid.step_start(j)),
            });
        }
    }
}

/// Sub-steps of `dt` in `duration`: a positive whole multiple of `dt` by the rule of the control
/// period ([`crate::sampling::whole_multiple`], to [`crate::sampling::MULTIPLE_TOLERANCE`]).
pub fn substeps(dt: f64, duration: f64) -> CoreResult<u64> {
    finite("duration", duration)?;
    if duration <= 0.0 {
        return Err(CoreError::DurationNotPositive { duration });
    }
    let n = whole_multiple("duration", duration, dt, "dt")?;
    if n < 1.0 {
        return Err(CoreError::NotMultiple {
            name: "duration",
            value: duration,
            unit: dt,
            unit_name: "dt",
            ratio: duration / dt,
        });
    }
    if n > MAX_CALL_STEPS as f64 {
        return Err(CoreError::TooManySubSteps {
            duration,
            n,
            dt,
            max: MAX_CALL_STEPS,
        });
    }
    Ok(n as u64)
}

/// Step every plant `i` with `taus[i]` for `n` sub-steps, on up to `threads` threads (one
/// thread for little work). Each plant is stepped by one thread with the same code as
/// [`PlantStepper::step`], so the states do not depend on `threads`. Every force and every
/// plant is checked first: a non-finite force (`tau[i, j]`) or a plant that diverged before the
/// call (`plants[i]`) is an error and no plant is stepped. A plant that diverges during the call
/// stops there (its status says so). With `active`, only the plants `i` with `active[i]` are
/// checked and stepped (the others are left as they are: environments being reset).
pub fn step_many(
    plants: &mut [PlantStepper],
    taus: &[Vector3<f64>],
    n: u64,
    threads: usize,
    active: Option<&[bool]>,
) -> CoreResult<()> {
    step_many_until(plants, taus, n, threads, active, true, || true).map(|_| ())
}

/// [`step_many`], calling `monitor` on the calling thread every [`DEFAULT_TICK`] or so while
/// the plants step; once it returns `false` every plant stops at the end of its present chunk
/// of [`CHUNK_STEPS`] sub-steps ([`PlantStepper::step_until`]; plants not started yet are not
/// stepped). With `in_lanes`, plants in still water are stepped several at once, one per SIMD
/// lane ([`crate::simulation::lanes`]; the same bits). Returns whether the call completed.
#[allow(clippy::too_many_arguments)]
pub fn step_many_until(
    plants: &mut [PlantStepper],
    taus: &[Vector3<f64>],
    n: u64,
    threads: usize,
    active: Option<&[bool]>,
    in_lanes: bool,
    mut monitor: impl FnMut() -> bool,
) -> CoreResult<bool> {
    /// RK4 sub-steps below which one thread does the whole call (threads cost tens of
    /// microseconds to start).
    const PARALLEL_WORK: u64 = 4000;
    if taus.len() != plants.len() {
        return Err(CoreError::PerPlantCount {
            name: "tau",
            what: "forces",
            expected: plants.len(),
            got: taus.len(),
        });
    }
    if let Some(a) = active {
        if a.len() != plants.len() {
            return Err(CoreError::PerPlantCount {
                name: "active",
                what: "flags",
                expected: plants.len(),
                got: a.len(),
            });
        }
    }
    let on = |i: usize| active.is_none_or(|a| a[i]);
    for (i, tau) in taus.iter().enumerate().filter(|(i, _)| on(*i)) {
        if let Some(j) = tau.iter().position(|v| !v.is_finite()) {
            return Err(CoreError::NonFinite {
                name: format!("tau[{i}, {j}]"),
                value: tau[j],
            });
        }
    }
    for (i, p) in plants.iter().enumerate().filter(|(i, _)| on(*i)) {
        if let Status::Diverged { time, reason, .. } = p.status() {
            return Err(CoreError::SteppedAfterDivergence {
                plant: Some(i),
                time: p.t0 + time,
                reason: reason.to_string(),
            });
        }
    }
    let mut items: Vec<Item<'_>> = plants
        .iter_mut()
        .zip(taus)
        .enumerate()
        .filter(|(i, _)| on(*i))
        .map(|(_, (p, tau))| (p, *tau, Ok(())))
        .collect();
    let sub_steps = n.saturating_mul(items.len() as u64);
    let mut work = group_plants(&mut items, n, in_lanes);
    // One piece of work (a group of plants in lanes, say) is stepped on this thread, whatever
    // `threads` says: the threads' path would ask the monitor only between pieces, and so never
    // during it (Ctrl-C would wait for the whole step).
    let threads = if sub_steps < PARALLEL_WORK {
        1
    } else {
        threads.min(work.len())
    };
    let cancel = AtomicBool::new(false);
    if threads <= 1 {
        // The monitor between chunks, once a tick has passed, on this (the calling) thread.
        let mut last = Instant::now();
        let mut stop = || {
            if !cancel.load(Ordering::Relaxed) && last.elapsed() >= DEFAULT_TICK {
                last = Instant::now();
                if !monitor() {
                    cancel.store(true, Ordering::Relaxed);
                }
            }
            cancel.load(Ordering::Relaxed)
        };
        for w in &mut work {
            if stop() {
                break;
            }
            step_work(w, n, &mut stop);
        }
    } else {
        let step = |w: &mut Work<&mut Item<'_>>| {
            let mut stop = || cancel.load(Ordering::Relaxed);
            step_work(w, n, &mut stop);
        };
        for_each_parallel(&mut work, threads, &cancel, DEFAULT_TICK, step, monitor);
    }
    drop(work);
    items.into_iter().try_for_each(|(_, _, r)| r)?;
    Ok(!cancel.load(Ordering::Relaxed))
}

/// A plant of a [`step_many`] call, its force, and how its step went.
type Item<'p> = (&'p mut PlantStepper, Vector3<f64>, CoreResult<()>);

/// Step the plants of `w` `n` sub-steps, asking `stop` between chunks.
fn step_work(w: &mut Work<&mut Item<'_>>, n: u64, stop: &mut dyn FnMut() -> bool) {
    match w {
        Work::One(item) => item.2 = item.0.step_until(&item.1, n, stop).map(|_| ()),
        Work::Lanes(group) => step_in_lanes(group, n, stop),
    }
}

/// The plants as work: those in still water in groups of [`lanes::width`] (plants on vessels of
/// one damping form together), the others alone. Steps of one sub-step, or `in_lanes` false:
/// every plant alone.
fn group_plants<'r, 'p>(
    items: &'r mut [Item<'p>],
    n: u64,
    in_lanes: bool,
) -> Vec<Work<&'r mut Item<'p>>> {
    let width = if in_lanes && n > 1 { lanes::width() } else { 1 };
    let mut work = Vec::with_capacity(items.len());
    let mut groups: [Vec<&'r mut Item<'p>>; 2] = [Vec::new(), Vec::new()];
    for item in items.iter_mut() {
        if width > 1 && item.0.lane_ready() {
            let g = &mut groups[usize::from(item.0.cfg.vessel.linear_damping)];
            g.push(item);
            if g.len() == width {
                work.push(Work::Lanes(std::mem::take(g)));
            }
        } else {
            work.push(Work::One(item));
        }
    }
    work.extend(groups.into_iter().filter_map(Work::of_group));
    work
}

/// [`PlantStepper::step_until`] for every plant of `group`, the sub-steps after the first in
/// lanes ([`lanes::advance_plants`]; the same bits): the chunks of [`CHUNK_STEPS`] sub-steps
/// end where they end for a plant alone, and `stop` is asked between them.
fn step_in_lanes(group: &mut [&mut Item<'_>], n: u64, stop: &mut dyn FnMut() -> bool) {
    for item in group.iter_mut() {
        item.2 = item.0.first_substep(&item.1, n);
    }
    let mut left = n - 1;
    let mut m = n.min(CHUNK_STEPS) - 1;
    loop {
        let mut running: Vec<PlantLane<'_, NoRecords>> = group
            .iter_mut()
            .filter(|item| item.2.is_ok())
            .filter_map(|item| item.0.lane())
            .collect();
        if running.is_empty() {
            break;
        }
        lanes::advance_plants(&mut running, m);
        drop(running);
        left -= m;
        if left == 0 || stop() {
            break;
        }
        m = left.min(CHUNK_STEPS);
    }
    for item in group.iter_mut() {
        if item.2.is_ok() {
            item.0.check_end();
        }
    }
}

#[cfg(test)]
mod tests;

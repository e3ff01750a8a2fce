//! The closed loop: plant (1)-(3) driven by a controller, integrated by RK4 on the stage grid of
//! [`crate::reference`], with records and the indices of [`crate::metrics`] (MIAC (44) and the
//! rest) accumulated step by step.
//!
//! State vector (12 entries): `[eta (3), nu (3), controller states (6)]`. The controller is
//! evaluated at every RK4 stage, so observer and PID states are integrated with the plant.
//!
//! A [`Run`] is resumable: it takes the reference in chunks (stage samples in order, each chunk
//! ending on a step boundary) and keeps the full loop state in between, so a long run never
//! needs its whole reference in memory. Feeding the samples in one chunk or in many gives the
//! same result bit for bit; [`simulate`] is the one-chunk case.
//!
//! Work that depends only on time leaves the stage evaluation: the disturbance `d(t)` is
//! evaluated once per stage time for a whole chunk ([`StageDisturbance`], by angle addition),
//! not once per RK4 stage, and handed to the stages with the reference ([`StageInput`]).

use crate::controller::{
    ControlOutput, Controller, ControllerSpec, CtrlState, Measurement, CTRL_STATES,
};
use crate::disturbance::{Disturbance, StageDisturbance};
use crate::error::{all_finite, positive, CoreError, CoreResult};
use crate::extended::{ExtRun, ExtraRecords, Extras};
use crate::kinematics::{pose_error, Rotation};
use crate::metrics::{Metrics, Summary};
use crate::reference::{RefSample, StageSamples, TimeGrid};
use crate::vessel::Vessel;
use nalgebra::{SVector, Vector3};

/// Number of entries in the closed-loop state.
pub const N_STATE: usize = 6 + CTRL_STATES;
/// The closed-loop state.
pub type State = SVector<f64, N_STATE>;

/// f64 values stored per recorded sample (t plus eight 3-vectors).
pub const VALUES_PER_SAMPLE: u64 = 1 + 8 * 3;

/// Default budget for records: 4 GiB.
pub const DEFAULT_MAX_RECORD_BYTES: u64 = 4 << 30;

/// Default bound on |state| entries beyond which a run is declared diverged.
pub const DEFAULT_DIVERGENCE_BOUND: f64 = 1e8;

/// Bytes budgeted per RK4 stage time for the reference: the float arrays the Python layer builds
/// for a chunk, their temporaries while the trajectory is evaluated, and the core's copy
/// (4 x 9 x 8 bytes).
pub const REFERENCE_BYTES_PER_STAGE: u64 = 4 * 9 * 8;

/// RK4 steps per chunk of reference a [`Run`] is fed by the Python layer: a run holds at most
/// `2 CHUNK_STEPS + 1` stage samples at a time, however long it is. Chunks this small (590 kB of
/// reference arrays) stay in the allocator's reused memory and in cache; larger ones cost fresh
/// pages on every call, smaller ones more calls.
pub const CHUNK_STEPS: u64 = 1 << 12;

/// Stage samples a run on `grid` holds at a time when fed in chunks of [`CHUNK_STEPS`].
pub fn stages_at_once(grid: &TimeGrid) -> u64 {
    grid.n_stages().min(2 * CHUNK_STEPS + 1)
}

/// Check, before anything is allocated, that a run on `grid` recording every `record_every`-th
/// step fits in `limit` bytes: first the records (the error names a `record_every` that fits),
/// then the reference samples it holds at a time ([`stages_at_once`], which `record_every` does
/// not shrink but the length of the run does not grow either).
pub fn check_record_budget(grid: &TimeGrid, record_every: u64, limit: u64) -> CoreResult<()> {
    if record_every == 0 {
        return Err(CoreError::Invalid {
            name: "record_every".into(),
            reason: "must be >= 1, got 0".into(),
        });
    }
    let per_sample = VALUES_PER_SAMPLE * 8;
    if limit < 2 * per_sample {
        return Err(CoreError::Invalid {
            name: "max_record_bytes".into(),
            reason: format!(
                "must be at least {} bytes (the first and the last sample), got {limit}",
                2 * per_sample
            ),
        });
    }
    let stages = stages_at_once(grid);
    let ref_bytes = stages.saturating_mul(REFERENCE_BYTES_PER_STAGE);
    let samples = n_records(grid, record_every);
    let bytes = samples.saturating_mul(per_sample);
    if bytes > limit {
        let fit = (limit / per_sample).saturating_sub(2).max(1);
        let suggested = grid
            .n_steps()
            .div_ceil(fit)
            .max(record_every.saturating_add(1));
        let note = if ref_bytes > limit {
            format!(
                "; the reference it holds at a time ({stages} RK4 stage times, {ref_bytes} bytes) \
                 would not fit either, whatever record_every is: also raise max_record_bytes"
            )
        } else {
            String::new()
        };
        return Err(CoreError::TooLarge {
            samples,
            bytes,
            limit,
            suggested_record_every: suggested,
            note,
        });
    }
    if ref_bytes > limit {
        return Err(CoreError::ReferenceTooLarge {
            stages,
            bytes: ref_bytes,
            limit,
        });
    }
    Ok(())
}

/// Number of recorded samples of a run: steps `0, k, 2k, ...` and the final time.
pub fn n_records(grid: &TimeGrid, record_every: u64) -> u64 {
    let n = grid.n_steps();
    let k = record_every.max(1);
    n / k + 1 + u64::from(n % k != 0)
}

/// Everything a run needs besides the reference samples.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// The true plant.
    pub plant: Vessel,
    pub disturbance: Disturbance,
    pub controller: ControllerSpec,
    pub grid: TimeGrid,
    pub eta0: Vector3<f64>,
    pub nu0: Vector3<f64>,
    /// Record every `record_every`-th step (and always the final time).
    pub record_every: u64,
    pub max_record_bytes: u64,
    /// A state entry beyond this magnitude ends the run as diverged.
    pub divergence_bound: f64,
    /// Actuators, sampled-data control, environment ([`crate::extended`]); off by default.
    pub extras: Extras,
}

impl RunConfig {
    /// A run with the default record budget and divergence bound.
    pub fn new(
        plant: Vessel,
        disturbance: Disturbance,
        controller: ControllerSpec,
        grid: TimeGrid,
        eta0: Vector3<f64>,
        nu0: Vector3<f64>,
    ) -> Self {
        Self {
            plant,
            disturbance,
            controller,
            grid,
            eta0,
            nu0,
            record_every: 1,
            max_record_bytes: DEFAULT_MAX_RECORD_BYTES,
            divergence_bound: DEFAULT_DIVERGENCE_BOUND,
            extras: Extras::default(),
        }
    }

    /// Number of recorded samples: steps `0, k, 2k, ...` and the final time.
    pub fn n_records(&self) -> u64 {
        n_records(&self.grid, self.record_every)
    }

    /// Validate the settings and the memory the records need.
    pub fn validate(&self) -> CoreResult<()> {
        all_finite(
            "initial_state",
            &[
                self.eta0[0],
                self.eta0[1],
                self.eta0[2],
                self.nu0[0],
                self.nu0[1],
                self.nu0[2],
            ],
        )?;
        self.disturbance.validate()?;
        positive("divergence_bound", self.divergence_bound)?;
        check_record_budget(&self.grid, self.record_every, self.max_record_bytes)
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Reached `t_final`.
    Ok,
    /// The state became non-finite or left the divergence bound at `time`. Records and MIAC
    /// cover `[0, last_valid]`, the last step start at which the state was still valid (`None`
    /// when even the initial state was not).
    Diverged {
        time: f64,
        reason: String,
        last_valid: Option<f64>,
    },
}

/// Recorded signals, row-major `(samples, 3)` arrays flattened (row `i` is `[3 i, 3 i + 3)`).
#[derive(Debug, Clone, PartialEq)]
pub struct Records {
    pub t: Vec<f64>,
    pub eta: Vec<f64>,
    pub nu: Vec<f64>,
    pub eta_d: Vec<f64>,
    pub eta_d_dot: Vec<f64>,
    pub error: Vec<f64>,
    pub tau: Vec<f64>,
    pub disturbance: Vec<f64>,
    /// Empty for controllers without an observer.
    pub d_hat: Vec<f64>,
    /// Whether every value pushed so far is finite (tracked as they are pushed, so handing the
    /// records over needs no second pass over them).
    finite: bool,
}

/// One recorded sample, as [`Records::push`] takes it.
pub(crate) struct Row<'a> {
    pub t: f64,
    pub eta: Vector3<f64>,
    pub nu: Vector3<f64>,
    pub reference: &'a RefSample,
    pub error: Vector3<f64>,
    pub tau: Vector3<f64>,
    pub d: Vector3<f64>,
    /// `None` for controllers without an observer.
    pub d_hat: Option<Vector3<f64>>,
}

/// A vector of `n` reserved slots, or an error instead of the allocator's abort.
/// A recycled buffer from [`crate::pool`] when one fits.
pub(crate) fn reserve(n: usize) -> CoreResult<Vec<f64>> {
    if let Some(v) = crate::pool::take(n) {
        return Ok(v);
    }
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| CoreError::Allocation {
        what: "the records".into(),
        bytes: (n as u64).saturating_mul(8),
    })?;
    Ok(v)
}

impl Records {
    /// Buffers for `n` samples, reserved fallibly (no `d_hat` column without an observer).
    pub(crate) fn with_capacity(n: usize, observer: bool) -> CoreResult<Self> {
        let n3 = n.saturating_mul(3);
        Ok(Self {
            t: reserve(n)?,
            eta: reserve(n3)?,
            nu: reserve(n3)?,
            eta_d: reserve(n3)?,
            eta_d_dot: reserve(n3)?,
            error: reserve(n3)?,
            tau: reserve(n3)?,
            disturbance: reserve(n3)?,
            d_hat: reserve(if observer { n3 } else { 0 })?,
            finite: true,
        })
    }

    /// Whether every recorded value is finite.
    pub fn is_finite(&self) -> bool {
        self.finite
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Append one sample (the one place both loops record through).
    pub(crate) fn push(&mut self, row: &Row<'_>) {
        let r = row.reference;
        let d_hat = row.d_hat.unwrap_or_default();
        let vectors = [
            &row.eta, &row.nu, &r.eta, &r.eta_dot, &row.error, &row.tau, &row.d, &d_hat,
        ];
        let finite = vectors.iter().fold(row.t.is_finite(), |ok, v| {
            ok & v.iter().fold(true, |a, x| a & x.is_finite())
        });
        self.finite &= finite;
        self.t.push(row.t);
        self.eta.extend_from_slice(row.eta.as_slice());
        self.nu.extend_from_slice(row.nu.as_slice());
        self.eta_d.extend_from_slice(r.eta.as_slice());
        self.eta_d_dot.extend_from_slice(r.eta_dot.as_slice());
        self.error.extend_from_slice(row.error.as_slice());
        self.tau.extend_from_slice(row.tau.as_slice());
        self.disturbance.extend_from_slice(row.d.as_slice());
        if row.d_hat.is_some() {
            self.d_hat.extend_from_slice(d_hat.as_slice());
        }
    }
}

/// What a run returns.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    pub records: Records,
    /// MIAC (44) of x, y, psi over the run (over the valid part if it diverged).
    pub miac: [f64; 3],
    /// MIAC, peak error, control effort and final observer error (over the valid part).
    pub metrics: Metrics,
    pub status: Status,
    /// RK4 steps taken.
    pub steps: u64,
    /// Time the run reached.
    pub t_end: f64,
    /// Records of the optional stages; `None` on the paper's path.
    pub extras: Option<ExtraRecords>,
}

/// What the closed loop needs at one RK4 stage besides time and state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageInput {
    /// The reference at the stage time.
    pub reference: RefSample,
    /// `d(t)` at the stage time.
    pub disturbance: Vector3<f64>,
}

/// Plant plus controller: the derivative of the 12-entry state at one RK4 stage.
struct ClosedLoop<'a, C: Controller> {
    plant: &'a Vessel,
    controller: &'a C,
}

impl<C: Controller> ClosedLoop<'_, C> {
    #[inline]
    fn evaluate(&self, t: f64, x: &State, input: &StageInput) -> (State, ControlOutput) {
        self.evaluate_rotated(t, x, input, Rotation::new(x[2]))
    }

    /// [`ClosedLoop::evaluate`] with `rot = R(x[2])` computed by the caller.
    #[inline]
    fn evaluate_rotated(
        &self,
        t: f64,
        x: &State,
        input: &StageInput,
        rot: Rotation,
    ) -> (State, ControlOutput) {
        let eta = Vector3::new(x[0], x[1], x[2]);
        let nu = Vector3::new(x[3], x[4], x[5]);
        let ctrl = CtrlState::from_fn(|i, _| x[6 + i]);
        let m = Measurement::with_rotation(t, eta, nu, &input.reference, rot);
        let out = self.controller.control(&m, &ctrl);
        let d = input.disturbance;
        let eta_dot = rot.apply(&nu); // kinematics (1)
        let nu_dot = self.plant.acceleration(&nu, &(out.tau + d));
        let mut dx = State::zeros();
        dx.fixed_rows_mut::<3>(0).copy_from(&eta_dot);
        dx.fixed_rows_mut::<3>(3).copy_from(&nu_dot);
        dx.fixed_rows_mut::<CTRL_STATES>(6)
            .copy_from(&out.state_dot);
        (dx, out)
    }
}

/// `R` of the second RK4 stage's heading, `psi + r h/2`, known before `k1` is evaluated.
#[inline]
pub(crate) fn second_stage_rotation(x: &State, h: f64) -> Rotation {
    Rotation::new(x[2] + x[5] * (0.5 * h))
}

/// A closed loop on the 12-entry [`State`] (`x[2] = psi`, `x[5] = r`) whose derivative takes
/// `R(psi)` computed by the caller, and whose heading entry is the yaw rate (kinematics (1):
/// the third row of `R` is `[0, 0, 1]`).
pub(crate) trait RotatedSystem {
    type Input;
    /// `f(t, x, input)` with `rot = R(x[2])`.
    fn derivative_rotated(&self, t: f64, x: &State, input: &Self::Input, rot: Rotation) -> State;
}

/// One RK4 step from `(t, x)` given `(k1, rot2)`, `rot2` from [`second_stage_rotation`], and
/// the inputs at the midpoint and end: the tableau of
/// [`crate::integrator::rk4_step_from_k1`], bit for bit, with each stage's `R(psi)` computed
/// during the stage before. Returns the new state and `R` of its heading.
///
/// Headings of the RK4 stages are known a stage early: the heading entry of `f` is the yaw
/// rate `r`, a state, so stage `j + 1`'s `psi = psi_0 + c h r_j` is fixed once stage `j`'s state
/// is. Computed here, each `R(psi)` runs alongside the stage before instead of heading the
/// chain of dependent operations of its own stage (the loop's speed is that chain's length,
/// and `sin_cos` was the largest part of it).
#[inline]
pub(crate) fn rk4_step_rotated<S: RotatedSystem>(
    sys: &S,
    t: f64,
    h: f64,
    x: &State,
    (k1, rot2): (&State, Rotation),
    mid: &S::Input,
    end: &S::Input,
) -> (State, Rotation) {
    let half = 0.5 * h;
    let x2 = x + k1 * half;
    let rot3 = Rotation::new(x[2] + x2[5] * half); // k2[2] = r of x2
    let k2 = sys.derivative_rotated(t + half, &x2, mid, rot2);
    let x3 = x + k2 * half;
    let rot4 = Rotation::new(x[2] + x3[5] * h);
    let k3 = sys.derivative_rotated(t + half, &x3, mid, rot3);
    let x4 = x + k3 * h;
    // The heading entry of the combination below, with k4[2] = r of x4.
    let rot_next = Rotation::new(x[2] + (k1[2] + (k2[2] + k3[2]) * 2.0 + x4[5]) * (h / 6.0));
    let k4 = sys.derivative_rotated(t + h, &x4, end, rot4);
    (x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0), rot_next)
}

impl<C: Controller> RotatedSystem for ClosedLoop<'_, C> {
    type Input = StageInput;
    #[inline]
    fn derivative_rotated(&self, t: f64, x: &State, input: &StageInput, rot: Rotation) -> State {
        self.evaluate_rotated(t, x, input, rot).0
    }
}

/// Binds `$c` to the concrete controller inside `$spec` and evaluates `$body` (the one place
/// that lists the controllers the loop is compiled for).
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

/// Run the closed loop. `reference` holds the reference at every stage time of `cfg.grid`.
pub fn simulate(cfg: &RunConfig, reference: &[RefSample]) -> CoreResult<RunOutput> {
    let mut run = Run::new(cfg.clone())?;
    check_reference_len(cfg, reference)?;
    run.advance(reference)?;
    run.finish()
}

/// [`simulate`] with a controller of the caller's own (`cfg.controller` is not used), for
/// controllers defined outside the core and for benches (a zero controller gives the bare plant).
pub fn simulate_with<C: Controller>(
    cfg: &RunConfig,
    controller: &C,
    reference: &[RefSample],
) -> CoreResult<RunOutput> {
    let mut run = Run::new(cfg.clone())?;
    check_reference_len(cfg, reference)?;
    run.advance_with(controller, reference)?;
    run.finish_with(controller)
}

fn check_reference_len(cfg: &RunConfig, reference: &[RefSample]) -> CoreResult<()> {
    let expected = cfg.grid.n_stages();
    if reference.len() as u64 != expected {
        return Err(CoreError::ReferenceLength {
            expected: expected as usize,
            got: reference.len(),
        });
    }
    Ok(())
}

/// Why `x` (or, with `derivative`, the derivative `x` of the state) is not valid, if it is not.
fn state_problem(x: &State, bound: f64, derivative: bool) -> Option<String> {
    const NAMES: [&str; N_STATE] = [
        "x", "y", "psi", "u", "v", "r", "z[0]", "z[1]", "z[2]", "z[3]", "z[4]", "z[5]",
    ];
    for (i, name) in NAMES.iter().enumerate() {
        let what = if i < 6 {
            (*name).to_string()
        } else {
            format!("controller state {name}")
        };
        if !x[i].is_finite() {
            return Some(if derivative {
                format!("the derivative of {what} became non-finite ({})", x[i])
            } else {
                format!("{what} became non-finite ({})", x[i])
            });
        }
        if x[i].abs() > bound {
            return Some(format!(
                "|{what}| = {:.3e} exceeded the divergence bound {bound:e}",
                x[i].abs()
            ));
        }
    }
    None
}

/// Why the state `x` with derivative `dx` cannot go on, if it cannot. The cheap test (every entry
/// of `x` within the bound, every entry of `dx` finite; NaN fails both) runs at every step; the
/// message is built only when it fails.
#[inline]
fn divergence(x: &State, dx: &State, bound: f64) -> Option<String> {
    let fine = x.iter().fold(true, |ok, v| ok & (v.abs() <= bound))
        & dx.iter().fold(true, |ok, v| ok & v.is_finite());
    if fine {
        None
    } else {
        state_problem(x, bound, false).or_else(|| state_problem(dx, f64::INFINITY, true))
    }
}

/// A closed-loop run in progress, fed its reference in chunks.
///
/// The stage samples come in order: the first chunk holds stages `0..=2 m` (the start and `m`
/// steps), every later chunk the `2 m` samples of its `m` steps (`t_i + h/2`, `t_{i+1}`, ...), so
/// every chunk ends on a step boundary. [`Run::finish`] closes the run once all `2 N + 1` samples
/// are in. A run that diverges stops stepping; later chunks are accepted and ignored.
#[derive(Debug, Clone)]
pub struct Run {
    cfg: RunConfig,
    imp: Imp,
}

/// The paper's loop, or the loop with the optional stages of [`crate::extended`] (chosen once,
/// in [`Run::new`], from `cfg.extras`).
// The paper's loop state stays inline (no indirection on its path); the extended one is boxed.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Imp {
    Paper(LoopState),
    Extended(Box<ExtRun>),
}

/// Everything that changes while a run steps.
#[derive(Debug, Clone)]
struct LoopState {
    x: State,
    /// Steps taken.
    step: u64,
    /// Stage samples received.
    stages: u64,
    /// The stage input at the start of the next step (stage `2 step`).
    start: StageInput,
    records: Records,
    summary: Summary,
    status: Status,
    observer: bool,
    /// `d` on the stage grid.
    disturbance: StageDisturbance,
}

impl Run {
    /// Validate `cfg` and set up the loop state (the controller's own state is set from the first
    /// reference sample, at the first [`Run::advance`]).
    pub fn new(cfg: RunConfig) -> CoreResult<Self> {
        cfg.validate()?;
        if cfg.extras.is_active() {
            let ext = ExtRun::new(cfg.clone())?;
            return Ok(Self {
                cfg,
                imp: Imp::Extended(Box::new(ext)),
            });
        }
        let observer = with_controller!(&cfg.controller, c => c.has_observer());
        let mut x = State::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&cfg.eta0);
        x.fixed_rows_mut::<3>(3).copy_from(&cfg.nu0);
        let st = LoopState {
            x,
            step: 0,
            stages: 0,
            start: StageInput::default(),
            records: Records::with_capacity(
                usize::try_from(cfg.n_records()).unwrap_or(usize::MAX),
                observer,
            )?,
            summary: Summary::new(),
            status: Status::Ok,
            observer,
            disturbance: StageDisturbance::new(&cfg.disturbance, &cfg.grid),
        };
        Ok(Self {
            cfg,
            imp: Imp::Paper(st),
        })
    }

    /// The run's settings.
    pub fn config(&self) -> &RunConfig {
        &self.cfg
    }

    /// RK4 steps taken so far.
    pub fn steps_taken(&self) -> u64 {
        match &self.imp {
            Imp::Paper(st) => st.step,
            Imp::Extended(e) => e.steps_taken(),
        }
    }

    /// Stage samples received so far (the index of the next one expected).
    pub fn stages_received(&self) -> u64 {
        match &self.imp {
            Imp::Paper(st) => st.stages,
            Imp::Extended(e) => e.stages_received(),
        }
    }

    /// How the run stands: `Ok` while it steps, `Diverged` once it stopped.
    pub fn status(&self) -> &Status {
        match &self.imp {
            Imp::Paper(st) => &st.status,
            Imp::Extended(e) => e.status(),
        }
    }

    /// Take the next chunk of stage samples and step through it.
    pub fn advance<S: StageSamples + ?Sized>(&mut self, samples: &S) -> CoreResult<()> {
        let Self { cfg, imp } = self;
        match imp {
            Imp::Paper(st) => with_controller!(&cfg.controller, c => st.advance(cfg, c, samples)),
            Imp::Extended(e) => e.advance(samples),
        }
    }

    /// [`Run::advance`] with a controller of the caller's own in place of `cfg.controller`.
    pub fn advance_with<C: Controller, S: StageSamples + ?Sized>(
        &mut self,
        controller: &C,
        samples: &S,
    ) -> CoreResult<()> {
        match &mut self.imp {
            Imp::Paper(st) => st.advance(&self.cfg, controller, samples),
            Imp::Extended(e) => e.advance_with(controller, samples),
        }
    }

    /// Close the run at `t_final` (or where it diverged) and hand over its records and indices.
    pub fn finish(self) -> CoreResult<RunOutput> {
        let Self { cfg, imp } = self;
        match imp {
            Imp::Paper(st) => with_controller!(&cfg.controller, c => st.finish(&cfg, c)),
            Imp::Extended(e) => e.finish(),
        }
    }

    /// [`Run::finish`] with the controller given to [`Run::advance_with`].
    pub fn finish_with<C: Controller>(self, controller: &C) -> CoreResult<RunOutput> {
        match self.imp {
            Imp::Paper(st) => st.finish(&self.cfg, controller),
            Imp::Extended(e) => e.finish_with(controller),
        }
    }
}

impl LoopState {
    /// Add the stage-1 evaluation at `(t, x)` to the run's indices (MIAC, peak error, effort,
    /// observer error) and, if `record`, to its records.
    fn keep(&mut self, t: f64, x: &State, input: &StageInput, out: &ControlOutput, record: bool) {
        let (reference, d) = (&input.reference, input.disturbance);
        let eta = Vector3::new(x[0], x[1], x[2]);
        let error = pose_error(&eta, &reference.eta);
        if record {
            self.records.push(&Row {
                t,
                eta,
                nu: Vector3::new(x[3], x[4], x[5]),
                reference,
                error,
                tau: out.tau,
                d,
                d_hat: self.observer.then_some(out.d_hat),
            });
        }
        let observer_error = self.observer.then(|| d - out.d_hat);
        self.summary.add(t, &error, &out.tau, observer_error);
    }

    fn advance<C: Controller, S: StageSamples + ?Sized>(
        &mut self,
        cfg: &RunConfig,
        controller: &C,
        samples: &S,
    ) -> CoreResult<()> {
        let grid = &cfg.grid;
        let total = grid.n_stages();
        let received = self.stages + samples.len() as u64;
        if samples.is_empty() || received > total || received % 2 == 0 {
            return Err(CoreError::Invalid {
                name: "reference".into(),
                reason: format!(
                    "a chunk of {} stage samples after {} of {total} does not end on a step boundary \
                     (the first chunk has 2 m + 1 samples, later ones 2 m)",
                    samples.len(),
                    self.stages
                ),
            });
        }
        // Index in `samples` of the first step's midpoint (the first chunk also holds stage 0).
        let mut k = 0;
        if self.stages == 0 {
            let r0 = samples.get(0);
            let m0 = Measurement::new(0.0, cfg.eta0, cfg.nu0, &r0);
            let z0 = controller.initial_state(&m0);
            self.x.fixed_rows_mut::<CTRL_STATES>(6).copy_from(&z0);
            self.start = StageInput {
                reference: r0,
                disturbance: self.disturbance.at(0),
            };
            k = 1;
        }
        self.stages = received;
        if self.status != Status::Ok {
            return Ok(());
        }

        let sys = ClosedLoop {
            plant: &cfg.plant,
            controller,
        };
        let (mut x, mut start, mut step) = (self.x, self.start, self.step);
        let mut rot = Rotation::new(x[2]);
        while k + 1 < samples.len() {
            let t = grid.step_start(step);
            let h = grid.step_len(step);
            let rot2 = second_stage_rotation(&x, h);
            let (k1, out) = sys.evaluate_rotated(t, &x, &start, rot);
            if let Some(reason) = divergence(&x, &k1, cfg.divergence_bound) {
                self.status = Status::Diverged {
                    time: t,
                    reason,
                    last_valid: step.checked_sub(1).map(|j| grid.step_start(j)),
                };
                break;
            }
            self.keep(t, &x, &start, &out, step % cfg.record_every == 0);
            let mid = StageInput {
                reference: samples.get(k),
                disturbance: self.disturbance.at(2 * step + 1),
            };
            let end = StageInput {
                reference: samples.get(k + 1),
                disturbance: self.disturbance.at(2 * step + 2),
            };
            (x, rot) = rk4_step_rotated(&sys, t, h, &x, (&k1, rot2), &mid, &end);
            start = end;
            step += 1;
            k += 2;
        }
        (self.x, self.start, self.step) = (x, start, step);
        Ok(())
    }

    fn finish<C: Controller>(mut self, cfg: &RunConfig, controller: &C) -> CoreResult<RunOutput> {
        let n = cfg.grid.n_steps();
        let t_end;
        if let Status::Diverged { time, .. } = self.status {
            t_end = time;
        } else if self.step < n {
            return Err(CoreError::Invalid {
                name: "reference".into(),
                reason: format!(
                    "the run has taken {} of its {n} steps; give it the remaining stage samples before finishing",
                    self.step
                ),
            });
        } else {
            let sys = ClosedLoop {
                plant: &cfg.plant,
                controller,
            };
            t_end = cfg.grid.t_final;
            let (dx, out) = sys.evaluate(t_end, &self.x, &self.start);
            if let Some(reason) = divergence(&self.x, &dx, cfg.divergence_bound) {
                self.status = Status::Diverged {
                    time: t_end,
                    reason,
                    last_valid: n.checked_sub(1).map(|j| cfg.grid.step_start(j)),
                };
            } else {
                let (x, start) = (self.x, self.start);
                self.keep(t_end, &x, &start, &out, true);
            }
        }
        let metrics = self.summary.value();
        Ok(RunOutput {
            records: self.records,
            miac: metrics.miac,
            metrics,
            status: self.status,
            steps: self.step,
            t_end,
            extras: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::dobsmc::LawForm;
    use crate::controller::{DobSmc, Pid};
    use crate::integrator::System;
    use crate::vessel::VesselParams;
    use nalgebra::Matrix3;

    /// A straight line at 1 m/s along x, sampled on the stage grid.
    fn line_reference(grid: &TimeGrid) -> Vec<RefSample> {
        (0..grid.n_stages())
            .map(|k| {
                let t = grid.stage_time(k);
                RefSample {
                    eta: Vector3::new(t, 0.0, 0.0),
                    eta_dot: Vector3::new(1.0, 0.0, 0.0),
                    eta_ddot: Vector3::zeros(),
                }
            })
            .collect()
    }

    fn paper_vessel() -> Vessel {
        Vessel::new(VesselParams::paper(), "vessel").unwrap()
    }

    fn run_with(controller: ControllerSpec, d: Disturbance, dt: f64, tf: f64) -> RunOutput {
        let grid = TimeGrid::new(dt, tf).unwrap();
        let reference = line_reference(&grid);
        let cfg = RunConfig::new(
            paper_vessel(),
            d,
            controller,
            grid,
            Vector3::new(0.5, -0.3, 0.2),
            Vector3::new(1.0, 0.0, 0.0),
        );
        simulate(&cfg, &reference).unwrap()
    }

    fn row(v: &[f64], i: usize) -> Vector3<f64> {
        Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2])
    }

    #[test]
    fn observer_error_follows_exp_minus_lt_with_constant_d() {
        // (25): d-tilde-dot = -L d-tilde for constant d, whatever tau does.
        let d = Vector3::new(4.0, -3.0, 2.0);
        let h = Matrix3::new(0.2, 0.03, 0.0, -0.01, 0.15, 0.02, 0.0, 0.01, 0.3);
        let c = DobSmc::new(
            paper_vessel(),
            Vector3::repeat(10.0),
            Vector3::repeat(100.0),
            0.1,
            h,
            Vector3::new(1.0, 1.0, -1.0),
            LawForm::Exact,
        )
        .unwrap();
        let l = c.observer.l;
        let out = run_with(
            ControllerSpec::DobSmc(c),
            Disturbance::constant(d),
            1e-3,
            3.0,
        );
        let rec = &out.records;
        let dt0 = d - row(&rec.d_hat, 0);
        let mut worst: f64 = 0.0;
        for i in (0..rec.len()).step_by(250) {
            let t = rec.t[i];
            let expected = (-l * t).exp() * dt0;
            let got = row(&rec.disturbance, i) - row(&rec.d_hat, i);
            worst = worst.max((got - expected).norm());
        }
        assert!(
            worst < 1e-6,
            "max |d-tilde - exp(-Lt) d-tilde(0)| = {worst:e}"
        );
    }

    fn dobsmc(k: Vector3<f64>, form: LawForm) -> ControllerSpec {
        ControllerSpec::DobSmc(
            DobSmc::new(
                paper_vessel(),
                k,
                Vector3::repeat(100.0),
                0.1,
                Matrix3::identity() * 0.1309,
                Vector3::zeros(),
                form,
            )
            .unwrap(),
        )
    }

    fn max_tau_difference(a: &RunOutput, b: &RunOutput) -> f64 {
        a.records
            .tau
            .iter()
            .zip(&b.records.tau)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn printed_and_exact_forms_of_17_agree_for_scalar_gains() {
        let k = Vector3::repeat(10.0);
        let a = run_with(dobsmc(k, LawForm::Exact), Disturbance::paper(), 1e-3, 2.0);
        let b = run_with(dobsmc(k, LawForm::Printed), Disturbance::paper(), 1e-3, 2.0);
        let diff = max_tau_difference(&a, &b);
        assert!(diff < 1e-9, "tau differs by {diff:e}");
    }

    #[test]
    fn forms_of_17_differ_for_unequal_k() {
        // With K = diag(2, 5, 9) the printed form leaves (K R - R K) nu in s-dot of (16).
        let k = Vector3::new(2.0, 5.0, 9.0);
        let a = run_with(dobsmc(k, LawForm::Exact), Disturbance::none(), 1e-3, 2.0);
        let b = run_with(dobsmc(k, LawForm::Printed), Disturbance::none(), 1e-3, 2.0);
        let diff = max_tau_difference(&a, &b);
        assert!(
            diff > 1e-3,
            "forms should differ for unequal K, differ by {diff:e}"
        );
    }

    /// The closed loop as a plain [`System`], for the generic integrator the pipelined step is
    /// checked against.
    impl<C: Controller> System<N_STATE> for ClosedLoop<'_, C> {
        type Input = StageInput;
        fn derivative(&self, t: f64, x: &State, input: &StageInput) -> State {
            self.evaluate(t, x, input).0
        }
    }

    #[test]
    fn the_pipelined_step_is_the_integrators_step_bit_for_bit() {
        use crate::integrator::rk4_step_from_k1;
        let plant = paper_vessel();
        for spec in [
            dobsmc(Vector3::new(2.0, 5.0, 9.0), LawForm::Exact),
            ControllerSpec::Pid(Pid::paper()),
        ] {
            with_controller!(&spec, c => {
                let sys = ClosedLoop { plant: &plant, controller: c };
                let mut x = State::zeros();
                // Headings near a quadrant boundary and far from zero, a large yaw rate.
                for (i, v) in [3.0, -1.0, 1.57, 0.4, -0.2, 2.5, 0.1, -0.3, 0.2].iter().enumerate() {
                    x[i] = *v;
                }
                let r = |t: f64| crate::trajectory::PaperPath::Set2.sample(t);
                let (start, mid, end) = (
                    StageInput { reference: r(0.3), disturbance: Vector3::new(1.0, -2.0, 0.5) },
                    StageInput { reference: r(0.35), disturbance: Vector3::new(1.1, -2.1, 0.4) },
                    StageInput { reference: r(0.4), disturbance: Vector3::new(1.2, -2.2, 0.3) },
                );
                let h = 2e-3; // RK4 is stable at the paper's gains for h below about 5e-3
                let mut xa = x;
                let mut xb = x;
                let mut rot = Rotation::new(x[2]);
                for step in 0..500 {
                    let t = 0.3 + step as f64 * h;
                    let k1 = sys.evaluate(t, &xa, &start).0;
                    xa = rk4_step_from_k1(&sys, t, h, &xa, &k1, &mid, &end);
                    let rot2 = second_stage_rotation(&xb, h);
                    let k1b = sys.evaluate_rotated(t, &xb, &start, rot).0;
                    (xb, rot) = rk4_step_rotated(&sys, t, h, &xb, (&k1b, rot2), &mid, &end);
                    assert!(xb.iter().all(|v| v.is_finite()));
                    assert_eq!(rot, Rotation::new(xb[2]));
                    let bits = |v: &State| v.iter().map(|e| e.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&xa), bits(&xb), "step {step}");
                }
            });
        }
    }

    #[test]
    fn records_know_whether_every_value_is_finite() {
        let mut rec = Records::with_capacity(2, true).unwrap();
        let r = RefSample::default();
        let v = Vector3::new(1.0, 2.0, 3.0);
        let row = |d_hat: Vector3<f64>| Row {
            t: 0.5,
            eta: v,
            nu: v,
            reference: &r,
            error: v,
            tau: v,
            d: v,
            d_hat: Some(d_hat),
        };
        rec.push(&row(v));
        assert!(rec.is_finite());
        rec.push(&row(Vector3::new(0.0, f64::NAN, 0.0)));
        assert!(!rec.is_finite());
        assert_eq!(rec.len(), 2);
        assert_eq!(rec.d_hat.len(), 6);
    }

    #[test]
    fn records_hold_endpoints_and_record_every() {
        let out = run_with(
            ControllerSpec::Pid(Pid::paper()),
            Disturbance::none(),
            1e-2,
            1.005,
        );
        // 100 full steps + a 0.005 s step: 101 steps, 102 samples.
        assert_eq!(out.steps, 101);
        assert_eq!(out.records.len(), 102);
        assert_eq!(*out.records.t.last().unwrap(), 1.005);
        let grid = TimeGrid::new(1e-2, 1.005).unwrap();
        let mut cfg = RunConfig::new(
            paper_vessel(),
            Disturbance::none(),
            ControllerSpec::Pid(Pid::paper()),
            grid,
            Vector3::zeros(),
            Vector3::zeros(),
        );
        cfg.record_every = 10;
        let sub = simulate(&cfg, &line_reference(&grid)).unwrap();
        // steps 0, 10, ..., 100 and the final time.
        assert_eq!(sub.records.t.len(), 12);
        assert!((sub.records.t[10] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn too_large_is_refused_before_running() {
        let grid = TimeGrid::new(1e-3, 365.0 * 86400.0).unwrap();
        let cfg = RunConfig::new(
            paper_vessel(),
            Disturbance::none(),
            ControllerSpec::Pid(Pid::paper()),
            grid,
            Vector3::zeros(),
            Vector3::zeros(),
        );
        match cfg.validate() {
            Err(CoreError::TooLarge {
                suggested_record_every,
                ..
            }) => {
                // The suggestion fits the records, and that is all a year at 1 kHz needs: the
                // reference comes in chunks, so its 6.3e10 stages are never held at once.
                let mut ok = cfg.clone();
                ok.record_every = suggested_record_every;
                assert_eq!(ok.validate(), Ok(()));
            }
            other => panic!("expected TooLarge, got {other:?}"),
        }
    }

    #[test]
    fn negative_gain_diverges_with_time() {
        let pid = Pid {
            kp: Vector3::repeat(-100.0),
            kd: Vector3::repeat(100.0),
            ki: Vector3::zeros(),
        };
        let out = run_with(ControllerSpec::Pid(pid), Disturbance::none(), 1e-3, 200.0);
        match out.status {
            Status::Diverged { time, .. } => {
                assert!(time > 0.0 && time < 200.0);
                assert!(out.records.eta.iter().all(|v| v.is_finite()));
                assert!(*out.records.t.last().unwrap() <= time);
            }
            Status::Ok => panic!("expected divergence"),
        }
    }
}

#[cfg(test)]
mod chunk_tests {
    use super::*;
    use crate::controller::{DobSmc, Pid};
    use crate::reference::RefColumns;
    use crate::vessel::VesselParams;
    use std::f64::consts::PI;

    /// A circle of radius 15 m at 3 m/s (SET2's first piece): smooth, every channel moving.
    fn circle(t: f64) -> RefSample {
        let (w, a) = (0.2, 0.2 * t);
        let (s, c) = a.sin_cos();
        RefSample {
            eta: Vector3::new(15.0 * s, -15.0 + 15.0 * c, -a),
            eta_dot: Vector3::new(3.0 * c, -3.0 * s, -w),
            eta_ddot: Vector3::new(-0.6 * s, -0.6 * c, 0.0),
        }
    }

    fn config(controller: &str, t_final: f64, record_every: u64) -> RunConfig {
        let plant = Vessel::new(VesselParams::paper(), "vessel").unwrap();
        let spec = match controller {
            "dobsmc" => ControllerSpec::DobSmc(DobSmc::paper(plant.clone()).unwrap()),
            _ => ControllerSpec::Pid(Pid::paper()),
        };
        let mut cfg = RunConfig::new(
            plant,
            Disturbance::paper(),
            spec,
            TimeGrid::new(1e-3, t_final).unwrap(),
            Vector3::new(0.5, 0.0, 0.1),
            Vector3::new(3.0, 0.0, 0.0),
        );
        cfg.record_every = record_every;
        cfg
    }

    fn reference(cfg: &RunConfig) -> Vec<RefSample> {
        cfg.grid.stage_times().into_iter().map(circle).collect()
    }

    #[test]
    fn chunked_runs_equal_one_chunk_bit_for_bit() {
        for ctrl in ["dobsmc", "pid"] {
            // 1234.5 steps: a last partial step, chunk edges inside record intervals.
            let cfg = config(ctrl, 1.2345, 7);
            let r = reference(&cfg);
            let whole = simulate(&cfg, &r).unwrap();
            assert_eq!(whole.status, Status::Ok);
            assert_eq!(whole.steps, 1235);
            for m in [1usize, 2, 100, 617, 1234] {
                let mut run = Run::new(cfg.clone()).unwrap();
                run.advance(&r[..2 * m + 1]).unwrap();
                let mut k = 2 * m + 1;
                while k < r.len() {
                    let end = (k + 2 * m).min(r.len());
                    run.advance(&r[k..end]).unwrap();
                    k = end;
                }
                assert_eq!(run.stages_received(), r.len() as u64);
                let out = run.finish().unwrap();
                assert_eq!(out, whole, "{ctrl}, chunks of {m} steps");
            }
        }
    }

    #[test]
    fn columns_in_place_equal_samples() {
        let cfg = config("dobsmc", 0.3, 1);
        let r = reference(&cfg);
        let flat = |f: fn(&RefSample) -> Vector3<f64>| -> Vec<f64> {
            r.iter()
                .flat_map(|s| f(s).iter().copied().collect::<Vec<_>>())
                .collect()
        };
        let (a, b, c) = (flat(|s| s.eta), flat(|s| s.eta_dot), flat(|s| s.eta_ddot));
        let mut run = Run::new(cfg.clone()).unwrap();
        run.advance(&RefColumns::new(&a[..3 * 101], &b[..3 * 101], &c[..3 * 101]).unwrap())
            .unwrap();
        run.advance(&RefColumns::new(&a[3 * 101..], &b[3 * 101..], &c[3 * 101..]).unwrap())
            .unwrap();
        assert_eq!(run.finish().unwrap(), simulate(&cfg, &r).unwrap());
        let err = RefColumns::new(&a[..6], &b[..3], &c[..6]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "reference: eta_d, eta_d_dot and eta_d_ddot must be (m, 3) arrays of one length, \
             got 6, 3 and 6 values"
        );
    }

    #[test]
    fn records_every_k_and_indices() {
        let cfg = config("dobsmc", 0.01, 3);
        let out = simulate(&cfg, &reference(&cfg)).unwrap();
        // steps 0, 3, 6, 9 and t_final = 10 dt
        let expect: Vec<f64> = [0.0, 3.0, 6.0, 9.0]
            .iter()
            .map(|i| i * 1e-3)
            .chain([0.01])
            .collect();
        assert_eq!(out.records.t, expect);
        assert_eq!(out.records.d_hat.len(), 15);
        let m = out.metrics;
        assert_eq!(m.miac, out.miac);
        // The initial error is (0.5, 0, 0.1); over 10 ms it can only shrink a little.
        assert!(
            m.peak_error[0] >= 0.5 && m.peak_error[0] < 0.51,
            "{:?}",
            m.peak_error
        );
        assert!((m.peak_error[2] - 0.1).abs() < 1e-2);
        let dh = &out.records.d_hat[12..15];
        let d = &out.records.disturbance[12..15];
        let oe = m.observer_error.unwrap();
        for j in 0..3 {
            assert_eq!(oe[j], d[j] - dh[j]);
        }
        let pid = simulate(&config("pid", 0.01, 3), &reference(&cfg)).unwrap();
        assert_eq!(pid.metrics.observer_error, None);
        assert!(pid.metrics.control_effort.iter().all(|v| *v > 0.0));
    }

    #[test]
    fn bad_chunks_and_early_finish_are_refused() {
        let cfg = config("pid", 0.01, 1);
        let r = reference(&cfg);
        let mut run = Run::new(cfg.clone()).unwrap();
        let err = run.advance(&r[..2]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "reference: a chunk of 2 stage samples after 0 of 21 does not end on a step boundary \
             (the first chunk has 2 m + 1 samples, later ones 2 m)"
        );
        run.advance(&r[..5]).unwrap();
        assert_eq!(run.steps_taken(), 2);
        assert!(run.advance(&r[5..20]).is_err());
        let err = run.clone().finish().unwrap_err();
        assert_eq!(
            err.to_string(),
            "reference: the run has taken 2 of its 10 steps; give it the remaining stage samples before finishing"
        );
        run.advance(&r[5..]).unwrap();
        assert_eq!(run.finish().unwrap(), simulate(&cfg, &r).unwrap());
    }

    #[test]
    fn divergence_stops_the_run_and_later_chunks_are_ignored() {
        let mut cfg = config("pid", 2.0, 1);
        cfg.divergence_bound = 4.0; // x (from 0.5 m at about 3 m/s) passes 4 m after about 1.2 s
        let r = reference(&cfg);
        let mut run = Run::new(cfg.clone()).unwrap();
        run.advance(&r[..3001]).unwrap();
        let Status::Diverged { time, reason, .. } = run.status().clone() else {
            panic!("expected divergence")
        };
        assert!(reason.starts_with("|x| = 4.00"), "{reason}");
        assert!(
            reason.ends_with("exceeded the divergence bound 4e0"),
            "{reason}"
        );
        assert!(time > 1.0 && time < 1.4, "{time}");
        run.advance(&r[3001..]).unwrap();
        let out = run.finish().unwrap();
        assert_eq!(out.t_end, time);
        assert_eq!(out, simulate(&cfg, &r).unwrap());
        assert_eq!(*out.records.t.last().unwrap(), time - 1e-3);
    }

    #[test]
    fn heading_offset_of_a_full_turn_is_no_error() {
        let cfg = config("dobsmc", 0.5, 1);
        let mut turned = cfg.clone();
        turned.eta0[2] += 2.0 * PI;
        let (a, b) = (
            simulate(&cfg, &reference(&cfg)).unwrap(),
            simulate(&turned, &reference(&cfg)).unwrap(),
        );
        assert!(a.metrics.peak_error[2] > 0.09, "{:?}", a.metrics.peak_error);
        for j in 0..3 {
            assert!((a.metrics.peak_error[j] - b.metrics.peak_error[j]).abs() < 1e-12);
            assert!((a.metrics.miac[j] - b.metrics.miac[j]).abs() < 1e-12);
        }
    }
}

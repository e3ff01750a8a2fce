//! The core's one error type. Every fallible entry point returns [`CoreError`]; the binding crate
//! maps it to Python exceptions in a single `From<CoreError> for PyErr`. Each variant carries
//! the offending values as fields (no free text): its message is built from them, here, and
//! its kind, parameter, value and expectation are read from them in [`fields`] (the binding
//! sets them as the exception's attributes).

mod fields;
mod law;

pub use crate::numfmt::{short, Short};
pub use fields::Field;
pub use law::{LawFailure, LawFault, LawValue};
use thiserror::Error;

/// What went wrong, with the name of the offending parameter where there is one.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CoreError {
    /// A number that must be finite is NaN or infinite.
    #[error("{name} must be finite, got {}", short(.value))]
    NonFinite { name: String, value: f64 },
    /// The water-jet mapping (7) of finite inputs whose product `x_delta T` (in the yaw
    /// moment `x_delta T sin(delta)`) overflows a float (`evaluate::waterjet_tau`).
    #[error(
        "x_delta: x_delta T in the water-jet's yaw moment x_delta T sin(delta) of (7) \
         overflows a float (x_delta = {}, thrust = {}, delta = {})",
        short(.x_delta), short(.thrust), short(.delta)
    )]
    WaterJetOverflow {
        thrust: f64,
        delta: f64,
        x_delta: f64,
    },
    /// A number that must be strictly positive is not.
    #[error("{name} must be > 0, got {}", short(.value))]
    NotPositive { name: String, value: f64 },
    /// A number that must be `>= 0` is negative.
    #[error("{name}: must be >= 0, got {}", short(.value))]
    Negative { name: String, value: f64 },
    /// A number that must be finite and `>= 0` is not.
    #[error("{name}: must be finite and >= 0, got {}", short(.value))]
    NotNonNegative { name: String, value: f64 },
    /// An upper bound not above its lower bound `other`.
    #[error("{name}: must be > {other} = {}, got {}", short(.bound), short(.value))]
    NotAbove {
        name: &'static str,
        value: f64,
        other: &'static str,
        bound: f64,
    },
    /// A number above its largest admissible value (`limit`, as written).
    #[error("{name}: must be <= {limit}, got {}", short(.value))]
    AboveLimit {
        name: &'static str,
        value: f64,
        limit: &'static str,
    },
    /// A count outside `lo..=hi`.
    #[error("{name}: must be in {lo}..={hi}, got {value}")]
    CountOutOfRange {
        name: &'static str,
        value: usize,
        lo: usize,
        hi: usize,
    },
    /// A disturbance term acting on a channel other than surge, sway and yaw.
    #[error("disturbance.terms[{index}].channel: must be 0, 1 or 2, got {}", short(.channel))]
    BadChannel { index: usize, channel: f64 },
    /// A duration that must be a whole multiple of `unit` (named `unit_name`), by the one rule
    /// of [`crate::sampling::whole_multiple`] (the control period, its delay, a step's duration).
    #[error(
        "{name}: must be a whole multiple of {unit_name} = {}, got {} ({} {unit_name})",
        short(.unit), short(.value), short(to_nano(*.ratio))
    )]
    NotMultiple {
        name: &'static str,
        value: f64,
        unit: f64,
        unit_name: &'static str,
        ratio: f64,
    },
    /// A plant stepped for no sub-step (the step API, `simulation/plant_step.rs`).
    #[error("duration: must be at least one sub-step of dt")]
    NoSubStep,
    /// A step duration that is not positive.
    #[error("duration: must be > 0, got {}", short(.duration))]
    DurationNotPositive { duration: f64 },
    /// A step of more sub-steps than one call may take.
    #[error(
        "duration: {} s is {} sub-steps of dt = {}; one call takes at most {max} (hold the \
         force over several calls)",
        short(.duration), short(.n), short(.dt)
    )]
    TooManySubSteps {
        duration: f64,
        n: f64,
        dt: f64,
        max: u64,
    },
    /// A plant sub-step so long that the sub-steps it may take between resets overflow.
    #[error(
        "dt: must be at most {} (a plant takes up to {max_steps} sub-steps between resets), got {}",
        short(.max), short(.dt)
    )]
    PlantStepTooLong { dt: f64, max: f64, max_steps: u64 },
    /// A plant time `t` (a reset's, or one a step would reach) where the spacing of doubles
    /// is more than [`crate::simulation::plant_step::TIME_RESOLUTION`] of `dt`: the time would not advance.
    #[error(
        "{name}: at t = {} s doubles are {} s apart, more than {} dt (dt = {}), so the \
         plant's time would not advance by dt; {hint}",
        short(.t), short(.spacing), short(.fraction), short(.dt)
    )]
    TimeTooCoarse {
        name: &'static str,
        t: f64,
        dt: f64,
        spacing: f64,
        fraction: f64,
        hint: &'static str,
    },
    /// A reset state beyond the plant's divergence bound.
    #[error(
        "{name}: must be within the divergence_bound {} in magnitude (the plant would start \
         diverged), got {}",
        short(.bound), short(.value)
    )]
    ResetBeyondBound {
        name: String,
        value: f64,
        bound: f64,
    },
    /// A step that would take a plant past the sub-steps it may take between resets.
    #[error("duration: {n} more sub-steps after {taken} exceed the {max} a plant may take between resets")]
    PlantStepsExhausted { n: u64, taken: u64, max: u64 },
    /// A plant stepped again after it diverged (`plant`: `None` for a single plant, else its
    /// index in a batch), without a reset.
    #[error("{}", match plant {
        None => format!("step: the plant diverged at t = {} ({reason}); reset it before stepping again", short(time)),
        Some(i) => format!("plants[{i}]: diverged at t = {} ({reason}); reset it before stepping again", short(time)),
    })]
    SteppedAfterDivergence {
        plant: Option<usize>,
        time: f64,
        reason: String,
    },
    /// One value per plant expected (`name`: "tau" forces or "active" flags).
    #[error("{name}: expected {expected} {what}, one per plant, got {got}")]
    PerPlantCount {
        name: &'static str,
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// A stepped plant given sampled-data control (it has no controller to sample).
    #[error("sampling: a stepped plant has no controller to sample; hold each force for the control period instead (step(tau, duration=period))")]
    PlantSampling,
    /// A batch of stepped plants with none in it.
    #[error("n: a batch needs at least one plant")]
    EmptyPlantBatch,
    /// An index that is not a plant of a batch of `n`.
    #[error("index: {index} is not a plant of the batch (0..{n})")]
    PlantIndex { index: i64, n: usize },
    /// A plant whose RK4 step is not the batch's.
    #[error("plant: its dt = {} differs from the batch's {}", short(.dt), short(.batch_dt))]
    PlantStep { dt: f64, batch_dt: f64 },
    /// An error of plant `index` of a batch.
    #[error("plant {index}: {error}")]
    InPlant { index: usize, error: Box<CoreError> },
    /// A controller stepped one control instant at a time whose state became non-finite.
    #[error(
        "controller: its state z[{index}] became {} at t = {}; the loop has diverged",
        short(.value), short(.time)
    )]
    ControllerStateDiverged { index: usize, value: f64, time: f64 },
    /// A controller stepped one control instant at a time whose output (`what`: its command
    /// `tau`, the delivered force or its estimate `d_hat`) is not finite from a finite input.
    #[error(
        "controller: its {what} [{}, {}, {}] at t = {} is not finite; the loop has diverged",
        short(.value[0]), short(.value[1]), short(.value[2]), short(.time)
    )]
    ControllerOutputDiverged {
        what: &'static str,
        value: [f64; 3],
        time: f64,
    },
    /// A control period shorter than the RK4 step.
    #[error("sampling.period: must be >= dt = {}, got {}", short(.dt), short(.period))]
    PeriodBelowStep { period: f64, dt: f64 },
    /// A measurement delay of more control periods than the delay line holds.
    #[error("sampling.delay: at most {max} control periods, got {periods}")]
    DelayTooLong { periods: u64, max: usize },
    /// A run of more RK4 steps than the grid allows.
    #[error("dt: t_final / dt = {steps:.3e} steps is more than the {max} a run may take")]
    TooManySteps { steps: f64, max: u64 },
    /// A run too short to take a step: `t_final` within the rounding tolerance `1e-9 dt` of 0
    /// (a run shorter than `dt` but longer than that takes one shorter step).
    #[error(
        "t_final: must be more than 1e-9 dt (dt = {}; a shorter run is rounding of \
         t_final / dt, not a step), got {}",
        short(.dt), short(.t_final)
    )]
    ShorterThanStep { t_final: f64, dt: f64 },
    /// Rate limits with continuous-time control.
    #[error(
        "actuator.rate: rate limits need sampled-data control (a control period); with \
         continuous-time control only magnitude limits apply"
    )]
    RateLimitNeedsSampling,
    /// A water-jet first-order lag (`time_constant > 0`) with continuous-time control.
    #[error(
        "actuator.time_constant: a first-order lag needs sampled-data control (a control \
         period), where it is discretised exactly over the period; with continuous-time \
         control set time_constant = 0, got {}",
        short(.time_constant)
    )]
    LagNeedsSampling { time_constant: f64 },
    /// A user's law under a path follower's guidance with more states than the guidance leaves.
    #[error(
        "controller.law: a law under guidance has at most {max} states (the guidance and the leg \
         take the other {taken}), got {got}"
    )]
    GuidedLawStates {
        got: usize,
        max: usize,
        taken: usize,
    },
    /// The observer's `H` of (20) cannot be inverted.
    #[error("controller.h: H must be invertible, got det(H) = {}", short(.det))]
    NonInvertibleObserverGain { det: f64 },
    /// An observer gain `H` with a zero singular value.
    #[error("{name}: H is singular (singular values {singular_values}); the observer (19) needs H^-1, got {h}")]
    SingularObserverGain {
        name: String,
        singular_values: String,
        h: String,
    },
    /// An observer gain `H` whose condition number is over `1e12`.
    #[error(
        "{name}: H is ill-conditioned (condition number {} > 1e12, singular values \
         {singular_values}); the observer (19) needs an accurate H^-1, got {h}",
        crate::numfmt::sig3(*.condition)
    )]
    IllConditionedObserverGain {
        name: String,
        condition: f64,
        singular_values: String,
        h: String,
    },
    /// An input gain of C1 that is zero.
    #[error(
        "controller.b[{index}]: the input gain must be nonzero (the law divides by it), got 0"
    )]
    ZeroInputGain { index: usize },
    /// A wind-coefficient table whose columns differ in length or are too short.
    #[error(
        "wind.coefficients: gamma, cx, cy, cn must have the same length >= 2, got {gamma}, {cx}, {cy}, {cn}"
    )]
    WindTableLengths {
        gamma: usize,
        cx: usize,
        cy: usize,
        cn: usize,
    },
    /// Wind-coefficient angles not strictly increasing.
    #[error("wind.coefficients.gamma: must be strictly increasing")]
    WindAnglesNotIncreasing,
    /// Wind-coefficient angles not covering a full turn.
    #[error("wind.coefficients.gamma: must cover [-pi, pi], got [{}, {}]", short(.first), short(.last))]
    WindAnglesNotCovering { first: f64, last: f64 },
    /// The three reference arrays of a chunk differ in length.
    #[error(
        "reference: eta_d, eta_d_dot and eta_d_ddot must be (m, 3) arrays of one length, got {eta}, {eta_dot} and {eta_ddot} values"
    )]
    ReferenceColumns {
        eta: usize,
        eta_dot: usize,
        eta_ddot: usize,
    },
    /// A reference value that is NaN or infinite.
    #[error("trajectory: the reference is not finite at stage {stage} (column {column}: {})", short(.value))]
    NonFiniteReference {
        stage: u64,
        column: usize,
        value: f64,
    },
    /// A path chunk of a batch call with nothing in it.
    #[error("references: a path chunk needs first < stop, got {first} and {stop}")]
    PathChunk { first: u64, stop: u64 },
    /// A path chunk of a batch call that no run uses.
    #[error("references[{reference}]: no run uses this path chunk")]
    UnusedChunk { reference: usize },
    /// A batch call on no threads.
    #[error("threads: must be >= 1, got 0")]
    ZeroThreads,
    /// A batch call whose reference indices do not match its runs.
    #[error("which: expected one reference index per run ({runs}), got {got}")]
    WhichLength { runs: usize, got: usize },
    /// A run pointing at a reference chunk that does not exist.
    #[error("which[{run}]: no reference {reference}")]
    NoReference { run: usize, reference: usize },
    /// A run whose grid differs from that of the other runs of its path chunk.
    #[error(
        "runs[{run}]: its time grid differs from that of the other runs on reference {reference}"
    )]
    GridMismatch { run: usize, reference: usize },
    /// A run not at the first stage of its chunk.
    #[error("runs[{run}]: has {got} stage samples, its reference chunk starts at stage {first}")]
    ChunkStart { run: usize, got: u64, first: u64 },
    /// The same run twice in one batch call.
    #[error("runs[{run}]: the same run appears twice in one batch")]
    RunTwice { run: usize },
    /// A run used after it finished or failed.
    #[error("run: this run is finished (or failed); make a new one")]
    RunClosed,
    /// A run used (by a progress callback) while a batch call is advancing it.
    #[error(
        "run: this run is being advanced by advance_many (a progress callback cannot use it); \
         use it after the call returns"
    )]
    RunBusy,
    /// A reference chunk of a batch call that is neither form of tuple.
    #[error(
        "references[{index}]: expected (first_stage, eta_d, eta_d_dot, eta_d_ddot) or \
         (first_stage, stop, path), a tuple of 4 or 3 items, got {got} items"
    )]
    ReferenceTuple { index: usize, got: usize },
    /// A name that is not one of the paper's paths.
    #[error("trajectory: the core evaluates 'SET1' and 'SET2', got {name:?}")]
    UnknownPath { name: String },
    /// `advance_path` to a stage outside the run.
    #[error("advance_path: stop must be in ({first}, {n_stages}], got {stop}")]
    PathStop {
        first: u64,
        n_stages: u64,
        stop: u64,
    },
    /// An initial state of the wrong length.
    #[error("initial_state: expected 6 values [x, y, psi, u, v, r], got {got}")]
    InitialStateLength { got: usize },
    /// A Python value of the wrong type (the binding raises a `TypeError`).
    #[error("{name}: expected {expected}, got {got}")]
    WrongType {
        name: String,
        expected: String,
        got: String,
    },
    /// An integer argument out of its range.
    #[error("{name}: must be an integer >= {min} (and < 2**64), got {got}")]
    BadInteger { name: String, min: u64, got: String },
    /// A sequence with the wrong number of values.
    #[error("{name}: expected {expected} values, got {got}")]
    WrongLength {
        name: String,
        expected: usize,
        got: usize,
    },
    /// A setting of the right type outside its domain, or with the wrong number of values
    /// (read through the schema, `crate::schema`).
    #[error("{name}: expected {expected}, got {got}")]
    BadSetting {
        name: String,
        expected: String,
        got: String,
    },
    /// A peak period so small that the default band of the wave spectrum overflows a float.
    #[error(
        "waves.tp: {} s puts the spectrum's band (0.5 to 3 times 2 pi / tp) beyond the largest \
         float; tp must be > 1.05e-307 s",
        crate::numfmt::py_float(*.tp)
    )]
    WaveBandOverflow { tp: f64 },
    /// A name (a controller's `kind`, a choice) that is not one of the known ones.
    #[error("{name}: unknown kind {got}; expected {expected}")]
    UnknownChoice {
        name: String,
        got: String,
        expected: String,
    },
    /// Any other fault of a setting read through the schema.
    #[error("{name}: {detail}")]
    Setting { name: String, detail: String },
    /// A required key missing from a settings dict.
    #[error("{what}: missing key '{key}'")]
    MissingKey { what: String, key: String },
    /// A run's settings that give its time grid twice: as a `TimeGrid` and as `dt`, `t_final`.
    #[error("Run: give either 'grid' or 'dt' and 't_final', not both")]
    GridTwice,
    /// A key that is not a parameter of the vessel.
    #[error("{what}: unknown parameter '{name}'; expected {expected}")]
    UnknownParameter {
        what: String,
        name: String,
        expected: String,
    },
    /// A string setting that is not one of its choices.
    #[error("{name}: expected {expected}, got '{got}'")]
    BadChoice {
        name: String,
        expected: &'static str,
        got: String,
    },
    /// C3 without a nominal model.
    #[error("controller: dobsmc needs a model")]
    NoModel,
    /// An array of the wrong shape.
    #[error("{name}: expected shape {expected}, got {got:?}")]
    WrongShape {
        name: String,
        expected: String,
        got: Vec<usize>,
    },
    /// A disturbance term that is neither a sine nor a cosine.
    #[error("disturbance.terms[{index}].kind: must be 0 (sin) or 1 (cos), got {}", short(.value))]
    BadTermKind { index: usize, value: f64 },
    /// An integer setting below its least value.
    #[error("{name}: must be >= {min}, got {got}")]
    IntegerBelow {
        name: &'static str,
        min: i64,
        got: i64,
    },
    /// An integer setting too large for the platform.
    #[error("{name}: too large")]
    IntegerTooLarge { name: &'static str },
    /// A seed that is not an integer in `[0, 2^64)`.
    #[error("seed: expected an integer in [0, 2^64)")]
    BadSeed,
    /// Times that are not all finite.
    #[error("t: all times must be finite, got {}", short(.value))]
    NonFiniteTimes { value: f64 },
    /// A range of stage indices outside the grid.
    #[error(
        "stage_times: need 0 <= start <= stop <= {n_stages}, got start = {start}, stop = {stop}"
    )]
    StageRange {
        start: u64,
        stop: u64,
        n_stages: u64,
    },
    /// `record_every = 0`.
    #[error("record_every: must be >= 1, got 0")]
    ZeroRecordEvery,
    /// A records budget too small for the first and last sample.
    #[error(
        "max_record_bytes: must be at least {min} bytes (the first and the last sample), got {limit}"
    )]
    BudgetBelowTwoSamples { limit: u64, min: u64 },
    /// A chunk of reference samples that does not end on a step boundary.
    #[error(
        "reference: a chunk of {len} stage samples after {received} of {total} does not end on a step boundary (the first chunk has 2 m + 1 samples, later ones 2 m)"
    )]
    ChunkBoundary {
        len: usize,
        received: u64,
        total: u64,
    },
    /// A run finished before it had all its reference samples.
    #[error(
        "reference: the run has taken {taken} of its {total} steps; give it the remaining stage samples before finishing"
    )]
    Unfinished { taken: u64, total: u64 },
    /// The mass matrix cannot be inverted, or its symmetric part is not positive definite.
    #[error("{name}: the mass matrix M of (4) must be invertible with a positive-definite symmetric part ({problem})")]
    BadMassMatrix { name: String, problem: MassProblem },
    /// The reference handed in does not cover the stage grid.
    #[error("reference: expected {expected} samples on the RK4 stage grid, got {got}")]
    ReferenceLength { expected: usize, got: usize },
    /// The records would not fit in the memory budget (`max_record_bytes`). `note` says whether
    /// the reference samples would not fit either (they do not shrink with `record_every`).
    #[error(
        "record_every: the run would record {samples} samples ({bytes} bytes), over the limit of {limit} bytes \
         (max_record_bytes); use record_every >= {suggested_record_every} or a shorter t_final{note}"
    )]
    TooLarge {
        samples: u64,
        bytes: u64,
        limit: u64,
        suggested_record_every: u64,
        note: BudgetNote,
    },
    /// The reference samples on the RK4 stage grid would not fit in the memory budget.
    #[error(
        "the run needs the reference at {stages} RK4 stage times ({bytes} bytes with temporaries), \
         over the limit of {limit} bytes (max_record_bytes) whatever record_every is; use a larger \
         dt or a shorter t_final"
    )]
    ReferenceTooLarge { stages: u64, bytes: u64, limit: u64 },
    /// The allocator refused memory the budget allowed.
    #[error("could not allocate {bytes} bytes for {what}; lower max_record_bytes or use a larger record_every")]
    Allocation { what: &'static str, bytes: u64 },
    /// A user law with more states than the loop reserves (`controller::callback`).
    #[error("n_states: at most {max} law states, got {got}")]
    LawStates { max: usize, got: usize },
    /// A user law's initial state of the wrong length.
    #[error("initial_state: law {law:?}: expected {expected} values (n_states), got {got}")]
    LawInitialState {
        law: String,
        expected: usize,
        got: usize,
    },
    /// A user law's number of states outside `0..=max` (checked again by `LawStates`).
    #[error("n_states: law {law:?}: expected 0 to {max} states, got {got}")]
    LawStateCount { law: String, max: usize, got: i64 },
    /// A compiled user law whose function address is null.
    #[error("fn: law {law:?}: the function address is 0 (a null pointer)")]
    LawNullAddress { law: String },
    /// A compiled user law whose function address is in the low pages no process maps (below
    /// `min`, `controller::callback::MIN_LAW_ADDRESS`).
    #[error(
        "fn: law {law:?}: the function address {address:#x} is in the null page region (below \
         {min:#x}), which no process maps"
    )]
    LawLowAddress {
        law: String,
        address: usize,
        min: usize,
    },
    /// A compiled user law whose function address is beyond the user-space address range of the
    /// platform (`max`, `controller::callback::MAX_LAW_ADDRESS`, exclusive).
    #[error(
        "fn: law {law:?}: the function address {address:#x} is beyond the user-space address \
         range (below {max:#x})"
    )]
    LawHighAddress {
        law: String,
        address: usize,
        max: usize,
    },
    /// A user law given both a Python function and a C function address.
    #[error("Law: give a Python function or a C function address, not both")]
    LawTwoSources,
    /// A user's law failed during a run: it raised, or returned a bad shape, type or value
    /// (`controller::callback`).
    #[error(transparent)]
    Law(Box<LawFailure>),
    /// A panic inside the core in `what` (an entry point of the binding), caught at the
    /// boundary: a bug, never the user's input.
    #[error(
        "internal error in the usvcore core ({what}); please report this with the inputs that \
         caused it"
    )]
    Internal { what: String },
    /// A finished run whose records or indices are not all finite, although the loop ends a run
    /// as diverged at the first non-finite step: a bug, caught once more at the boundary.
    #[error(
        "internal error: non-finite records or indices {metrics:?} in a run reported \
         '{status}'; please report this with the inputs that caused it"
    )]
    NonFiniteOutput {
        metrics: crate::metrics::Metrics,
        status: &'static str,
    },
    /// A waypoint equal to the one before it, `index` (a path leg of length 0).
    #[error(
        "{name}: equals waypoint {index}, [{}, {}] (two consecutive waypoints make a leg of \
         length 0)",
        short(.point[0]), short(.point[1])
    )]
    RepeatedWaypoint {
        name: String,
        index: usize,
        point: [f64; 2],
    },
    /// A path's switch radius not below its shortest leg's length (as MSS `LOSchi.m` refuses).
    #[error(
        "{name}: must be less than the shortest leg's length, got {} >= {} (leg {leg})",
        short(.radius), short(.length)
    )]
    SwitchRadiusTooLarge {
        name: String,
        radius: f64,
        leg: usize,
        length: f64,
    },
}

/// Why a mass matrix was refused ([`CoreError::BadMassMatrix`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MassProblem {
    #[error("entry {index} (column-major) of M overflows to {}", short(.value))]
    Overflow { index: usize, value: f64 },
    /// The smallest eigenvalue of the symmetric part is not above `threshold`, a relative
    /// tolerance of `1e-12 max|M_ij|` (below it M is numerically singular or indefinite).
    #[error(
        "smallest eigenvalue of (M + M^T)/2 is {}, not above 1e-12 max|M_ij| = {} \
         (M is indefinite or numerically singular)",
        short(.min_eigenvalue), short(.threshold)
    )]
    NotPositiveDefinite { min_eigenvalue: f64, threshold: f64 },
    #[error("M is singular")]
    Singular,
}

/// What [`CoreError::TooLarge`] adds to its advice.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BudgetNote {
    #[error("")]
    None,
    /// The reference samples a run holds at a time would not fit either.
    #[error(
        "; the reference it holds at a time ({stages} RK4 stage times, {bytes} bytes) would not fit either, whatever record_every is: also raise max_record_bytes"
    )]
    ReferenceToo { stages: u64, bytes: u64 },
    /// The records include the optional stages' values.
    #[error(
        " (with the {values} extra values per sample the actuators, sampling and environment record)"
    )]
    ExtraValues { values: u64 },
}

/// `v` rounded to nine decimals, the digits [`crate::sampling::MULTIPLE_TOLERANCE`] looks at (a
/// ratio off a whole number by a float's rounding prints as the ratio meant), unless that would
/// lose its magnitude (at or above `1e9`, or rounding to 0).
fn to_nano(v: f64) -> f64 {
    let rounded = (v * 1e9).round() / 1e9;
    if v.abs() < 1e9 && rounded != 0.0 {
        rounded
    } else {
        v
    }
}

/// Result alias of the core.
pub type CoreResult<T> = Result<T, CoreError>;

/// Check that `value` is finite. The name is formatted only for the error: an indexed name can
/// be passed as `format_args!("bias[{i}]")` at no cost when the value is fine.
pub fn finite(name: impl std::fmt::Display, value: f64) -> CoreResult<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CoreError::NonFinite {
            name: name.to_string(),
            value,
        })
    }
}

/// Check that `value` is finite and strictly positive (the name as for [`finite`]).
pub fn positive(name: impl std::fmt::Display, value: f64) -> CoreResult<f64> {
    finite(&name, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(CoreError::NotPositive {
            name: name.to_string(),
            value,
        })
    }
}

/// An integer argument (already a `u64`) that must be at least `min`.
pub fn at_least(name: &str, value: u64, min: u64) -> CoreResult<u64> {
    if value < min {
        return Err(CoreError::BadInteger {
            name: name.into(),
            min,
            got: value.to_string(),
        });
    }
    Ok(value)
}

/// An integer setting as a count, at least `min`: [`CoreError::IntegerBelow`] below it,
/// [`CoreError::IntegerTooLarge`] beyond `usize`.
pub fn count_at_least(name: &'static str, value: i64, min: i64) -> CoreResult<usize> {
    if value < min {
        return Err(CoreError::IntegerBelow {
            name,
            min,
            got: value,
        });
    }
    usize::try_from(value).map_err(|_| CoreError::IntegerTooLarge { name })
}

/// Whether every entry of `values` is finite. Written without an early exit inside a block so
/// the compiler vectorises it: the records of a run (800,000 values for SET1) are checked in
/// about a tenth of the time of `iter().all(is_finite)`.
pub fn slice_is_finite(values: &[f64]) -> bool {
    values
        .chunks(256)
        .all(|block| block.iter().fold(true, |ok, v| ok & v.is_finite()))
}

/// Check every entry of a slice is finite; the name says which entry failed.
pub fn all_finite(name: &str, values: &[f64]) -> CoreResult<()> {
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(CoreError::NonFinite {
                name: format!("{name}[{i}]"),
                value: v,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;

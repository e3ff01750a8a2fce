//! The fields of a [`CoreError`] a front end hands on beside the message (the binding sets them
//! as attributes of the Python exception): its [`kind`](CoreError::kind), the
//! [`parameter`](CoreError::parameter) it is about, the value it [`got`](CoreError::got), what
//! was [`expected`](CoreError::expected), and the [`reason`](CoreError::reason) (the message
//! without the parameter's name in front), so that a caller can tell errors apart, or name a
//! parameter its own way, without reading the message.

use super::{CoreError, LawFault};

/// One field of an error, as a front end converts it (a float, an integer, a text, a shape, a
/// few floats).
#[derive(Debug, Clone, PartialEq)]
pub enum Field {
    Float(f64),
    Int(i64),
    UInt(u64),
    Text(String),
    Shape(Vec<usize>),
    Floats(Vec<f64>),
}

impl From<f64> for Field {
    fn from(v: f64) -> Self {
        Self::Float(v)
    }
}

impl From<i64> for Field {
    fn from(v: i64) -> Self {
        Self::Int(v)
    }
}

impl From<u64> for Field {
    fn from(v: u64) -> Self {
        Self::UInt(v)
    }
}

impl From<usize> for Field {
    fn from(v: usize) -> Self {
        Self::UInt(v as u64)
    }
}

impl From<&str> for Field {
    fn from(v: &str) -> Self {
        Self::Text(v.to_string())
    }
}

impl From<&String> for Field {
    fn from(v: &String) -> Self {
        Self::Text(v.clone())
    }
}

fn f(v: impl Into<Field>) -> Option<Field> {
    Some(v.into())
}

impl CoreError {
    /// The variant's name (`"NotPositive"`, `"WrongType"`, `"TooLarge"`, `"Law"`, ...): which
    /// kind of error this is, stable where the message's wording is not.
    pub fn kind(&self) -> String {
        // A derived `Debug` starts with the variant's name.
        let debug = format!("{self:?}");
        let end = debug
            .find(|c: char| !c.is_ascii_alphanumeric())
            .unwrap_or(debug.len());
        debug[..end].to_string()
    }

    /// The setting or argument the error is about, as the message names it at its head
    /// (`"dt"`, `"sampling.period"`, `"controller.h"`, `"tau[2, 1]"`); for an error of a plant of
    /// a batch its own error's; for a user law's failure the output at fault (`"tau"`, `"z_dot"`,
    /// `"d_hat"`) where there is one. `None`: no one parameter (a memory or internal error).
    pub fn parameter(&self) -> Option<String> {
        use CoreError as E;
        let fixed = |name: &str| Some(name.to_string());
        match self {
            E::NonFinite { name, .. }
            | E::NotPositive { name, .. }
            | E::Negative { name, .. }
            | E::NotNonNegative { name, .. }
            | E::ResetBeyondBound { name, .. }
            | E::WrongType { name, .. }
            | E::BadInteger { name, .. }
            | E::WrongLength { name, .. }
            | E::BadChoice { name, .. }
            | E::WrongShape { name, .. }
            | E::BadMassMatrix { name, .. }
            | E::RepeatedWaypoint { name, .. }
            | E::SwitchRadiusTooLarge { name, .. } => Some(name.clone()),
            E::NotAbove { name, .. }
            | E::AboveLimit { name, .. }
            | E::CountOutOfRange { name, .. }
            | E::NotMultiple { name, .. }
            | E::TimeTooCoarse { name, .. }
            | E::PerPlantCount { name, .. }
            | E::IntegerBelow { name, .. }
            | E::IntegerTooLarge { name } => fixed(name),
            E::MissingKey { what, .. } | E::UnknownParameter { what, .. } => Some(what.clone()),
            E::WaterJetOverflow { .. } => fixed("x_delta"),
            E::BadChannel { index, .. } => Some(format!("disturbance.terms[{index}].channel")),
            E::BadTermKind { index, .. } => Some(format!("disturbance.terms[{index}].kind")),
            E::NoSubStep
            | E::DurationNotPositive { .. }
            | E::TooManySubSteps { .. }
            | E::PlantStepsExhausted { .. } => fixed("duration"),
            E::PlantStepTooLong { .. } | E::TooManySteps { .. } => fixed("dt"),
            E::SteppedAfterDivergence { plant: None, .. } => fixed("step"),
            E::SteppedAfterDivergence { plant: Some(i), .. } => Some(format!("plants[{i}]")),
            E::PlantSampling => fixed("sampling"),
            E::EmptyPlantBatch => fixed("n"),
            E::PlantIndex { .. } => fixed("index"),
            E::PlantStep { .. } => fixed("plant"),
            E::InPlant { error, .. } => error.parameter(),
            E::ControllerStateDiverged { .. } | E::ControllerOutputDiverged { .. } | E::NoModel => {
                fixed("controller")
            }
            E::PeriodBelowStep { .. } => fixed("sampling.period"),
            E::DelayTooLong { .. } => fixed("sampling.delay"),
            E::ShorterThanStep { .. } => fixed("t_final"),
            E::RateLimitNeedsSampling => fixed("actuator.rate"),
            E::LagNeedsSampling { .. } => fixed("actuator.time_constant"),
            E::GuidedLawStates { .. } => fixed("controller.law"),
            E::NonInvertibleObserverGain { .. } => fixed("controller.h"),
            E::WaveBandOverflow { .. } => fixed("waves.tp"),
            E::SingularObserverGain { name, .. }
            | E::IllConditionedObserverGain { name, .. }
            | E::BadSetting { name, .. }
            | E::UnknownChoice { name, .. }
            | E::Setting { name, .. } => Some(name.clone()),
            E::ZeroInputGain { index } => Some(format!("controller.b[{index}]")),
            E::WindTableLengths { .. } => fixed("wind.coefficients"),
            E::WindAnglesNotIncreasing | E::WindAnglesNotCovering { .. } => {
                fixed("wind.coefficients.gamma")
            }
            E::ReferenceColumns { .. }
            | E::ChunkBoundary { .. }
            | E::Unfinished { .. }
            | E::ReferenceLength { .. } => fixed("reference"),
            E::NonFiniteReference { .. } | E::UnknownPath { .. } => fixed("trajectory"),
            E::PathChunk { .. } => fixed("references"),
            E::UnusedChunk { reference } => Some(format!("references[{reference}]")),
            E::ReferenceTuple { index, .. } => Some(format!("references[{index}]")),
            E::ZeroThreads => fixed("threads"),
            E::WhichLength { .. } => fixed("which"),
            E::NoReference { run, .. } => Some(format!("which[{run}]")),
            E::GridMismatch { run, .. } | E::ChunkStart { run, .. } | E::RunTwice { run } => {
                Some(format!("runs[{run}]"))
            }
            E::RunClosed | E::RunBusy => fixed("run"),
            E::GridTwice => fixed("grid"),
            E::PathStop { .. } => fixed("advance_path"),
            E::InitialStateLength { .. } | E::LawInitialState { .. } => fixed("initial_state"),
            E::BadSeed => fixed("seed"),
            E::NonFiniteTimes { .. } => fixed("t"),
            E::StageRange { .. } => fixed("stage_times"),
            E::ZeroRecordEvery | E::TooLarge { .. } => fixed("record_every"),
            E::BudgetBelowTwoSamples { .. } => fixed("max_record_bytes"),
            E::LawStates { .. } | E::LawStateCount { .. } => fixed("n_states"),
            E::LawNullAddress { .. } | E::LawLowAddress { .. } | E::LawHighAddress { .. } => {
                fixed("fn")
            }
            E::LawTwoSources => fixed("Law"),
            E::Law(failure) => law_output(&failure.fault).map(|v| v.to_string()),
            E::ReferenceTooLarge { .. }
            | E::Allocation { .. }
            | E::Internal { .. }
            | E::NonFiniteOutput { .. } => None,
        }
    }

    /// The value the parameter was given, where the error holds it: a number (the value, a
    /// count, a length), a text (a type's name, a choice) or a shape.
    pub fn got(&self) -> Option<Field> {
        use CoreError as E;
        match self {
            E::NonFinite { value, .. }
            | E::NotPositive { value, .. }
            | E::Negative { value, .. }
            | E::NotNonNegative { value, .. }
            | E::NotAbove { value, .. }
            | E::AboveLimit { value, .. }
            | E::NotMultiple { value, .. }
            | E::ResetBeyondBound { value, .. }
            | E::ControllerStateDiverged { value, .. }
            | E::NonFiniteReference { value, .. }
            | E::BadTermKind { value, .. }
            | E::NonFiniteTimes { value } => f(*value),
            E::SwitchRadiusTooLarge { radius, .. } => f(*radius),
            E::RepeatedWaypoint { point, .. } => Some(Field::Floats(point.to_vec())),
            E::CountOutOfRange { value, .. } => f(*value),
            E::LagNeedsSampling { time_constant } => f(*time_constant),
            E::GuidedLawStates { got, .. } => f(*got),
            E::BadChannel { channel, .. } => f(*channel),
            E::DurationNotPositive { duration } | E::TooManySubSteps { duration, .. } => {
                f(*duration)
            }
            E::PlantStepTooLong { dt, .. } | E::PlantStep { dt, .. } => f(*dt),
            E::TimeTooCoarse { t, .. } => f(*t),
            E::PlantStepsExhausted { n, .. } => f(*n),
            E::PerPlantCount { got, .. }
            | E::WhichLength { got, .. }
            | E::ReferenceTuple { got, .. }
            | E::InitialStateLength { got }
            | E::WrongLength { got, .. }
            | E::ReferenceLength { got, .. }
            | E::LawStates { got, .. }
            | E::LawInitialState { got, .. } => f(*got),
            E::ChunkStart { got, .. } => f(*got),
            E::IntegerBelow { got, .. } | E::LawStateCount { got, .. } => f(*got),
            E::PlantIndex { index, .. } => f(*index),
            E::InPlant { error, .. } => error.got(),
            E::ControllerOutputDiverged { value, .. } => Some(Field::Floats(value.to_vec())),
            E::PeriodBelowStep { period, .. } => f(*period),
            E::DelayTooLong { periods, .. } => f(*periods),
            E::TooManySteps { steps, .. } => f(*steps),
            E::ShorterThanStep { t_final, .. } => f(*t_final),
            E::NonInvertibleObserverGain { det } => f(*det),
            E::WaveBandOverflow { tp } => f(*tp),
            E::SingularObserverGain { h, .. } | E::IllConditionedObserverGain { h, .. } => f(h),
            E::BadSetting { got, .. } | E::UnknownChoice { got, .. } => f(got),
            E::ZeroInputGain { .. } => f(0.0),
            E::ZeroThreads | E::ZeroRecordEvery => f(0u64),
            E::PathStop { stop, .. } => f(*stop),
            E::WrongType { got, .. } | E::BadInteger { got, .. } | E::BadChoice { got, .. } => {
                f(got)
            }
            E::UnknownParameter { name, .. } | E::UnknownPath { name } => f(name),
            E::WrongShape { got, .. } => Some(Field::Shape(got.clone())),
            E::BudgetBelowTwoSamples { limit, .. } => f(*limit),
            E::ReferenceTooLarge { bytes, .. } | E::Allocation { bytes, .. } => f(*bytes),
            E::LawLowAddress { address, .. } | E::LawHighAddress { address, .. } => f(*address),
            E::LawNullAddress { .. } => f(0u64),
            E::Law(failure) => match &failure.fault {
                LawFault::WrongLength { got, .. } => f(*got),
                LawFault::WrongArray { shape, .. } => Some(Field::Shape(shape.clone())),
                LawFault::NotAnArray { type_name, .. } => type_name.as_ref().and_then(f),
                LawFault::NotReal { dtype, .. } => f(dtype),
                LawFault::NotRealEntry { type_name, .. }
                | LawFault::EntryRaised { type_name, .. }
                | LawFault::ArrayRaised { type_name, .. } => f(type_name),
                LawFault::NonFinite { values, .. } | LawFault::PartialEstimate { values } => {
                    Some(Field::Floats(values.clone()))
                }
                _ => None,
            },
            _ => None,
        }
    }

    /// What the parameter had to be, where the error holds it: a bound or a unit (a number),
    /// a count or a length, a type, a shape or the choices (a text).
    pub fn expected(&self) -> Option<Field> {
        use CoreError as E;
        match self {
            E::NotAbove { bound, .. } | E::ResetBeyondBound { bound, .. } => f(*bound),
            E::AboveLimit { limit, .. } => f(*limit),
            E::CountOutOfRange { lo, hi, .. } => f(format!("{lo}..={hi}").as_str()),
            E::NotMultiple { unit, .. } => f(*unit),
            E::PlantStepTooLong { max, .. } => f(*max),
            E::PerPlantCount { expected, .. }
            | E::WrongLength { expected, .. }
            | E::ReferenceLength { expected, .. }
            | E::LawInitialState { expected, .. } => f(*expected),
            E::PlantStep { batch_dt, .. } => f(*batch_dt),
            E::InPlant { error, .. } => error.expected(),
            E::PeriodBelowStep { dt, .. } => f(*dt),
            E::DelayTooLong { max, .. } | E::LawStates { max, .. } => f(*max),
            E::LawStateCount { max, .. } => f(*max),
            E::TooManySteps { max, .. } => f(*max),
            E::WhichLength { runs, .. } => f(*runs),
            E::ChunkStart { first, .. } => f(*first),
            E::InitialStateLength { .. } => f(6u64),
            E::WrongType { expected, .. }
            | E::UnknownParameter { expected, .. }
            | E::WrongShape { expected, .. } => f(expected),
            E::BadChoice { expected, .. } => f(*expected),
            E::BadSetting { expected, .. } | E::UnknownChoice { expected, .. } => f(expected),
            E::BadInteger { min, .. } => f(*min),
            E::IntegerBelow { min, .. } => f(*min),
            E::BudgetBelowTwoSamples { min, .. } => f(*min),
            // The `record_every` that would fit (the value given is not part of the error).
            E::TooLarge {
                suggested_record_every,
                ..
            } => f(*suggested_record_every),
            E::ReferenceTooLarge { limit, .. } => f(*limit),
            E::SwitchRadiusTooLarge { length, .. } => f(*length),
            E::Law(failure) => match &failure.fault {
                LawFault::WrongLength { expected, .. }
                | LawFault::WrongArray { expected, .. }
                | LawFault::NotAnArray { expected, .. }
                | LawFault::NotReal { expected, .. }
                | LawFault::NotRealEntry { expected, .. }
                | LawFault::Masked { expected, .. } => f(*expected),
                LawFault::TauAlone { n_states } => f(*n_states),
                _ => None,
            },
            _ => None,
        }
    }

    /// The message without the parameter's name in front of it (and the `": "` or `" "` after
    /// it): `"must be > 0, got -1"` for `"dt must be > 0, got -1"`. The whole message when it
    /// does not start with the parameter (a plant's error in a batch, a law's failure, an error
    /// without a parameter).
    pub fn reason(&self) -> String {
        let message = self.to_string();
        let rest = self
            .parameter()
            .and_then(|p| message.strip_prefix(p.as_str()).map(str::to_string))
            .and_then(|r| {
                r.strip_prefix(": ")
                    .or_else(|| r.strip_prefix(' '))
                    .map(str::to_string)
            });
        rest.unwrap_or(message)
    }
}

/// The output a law's fault is about, if one.
fn law_output(fault: &LawFault) -> Option<super::LawValue> {
    match fault {
        LawFault::WrongLength { value, .. }
        | LawFault::WrongArray { value, .. }
        | LawFault::NotAnArray { value, .. }
        | LawFault::NonFinite { value, .. }
        | LawFault::NotReal { value, .. }
        | LawFault::NotRealEntry { value, .. }
        | LawFault::EntryRaised { value, .. }
        | LawFault::ArrayRaised { value, .. }
        | LawFault::Masked { value, .. } => Some(*value),
        LawFault::TauAlone { .. } => Some(super::LawValue::ZDot),
        LawFault::PartialEstimate { .. } | LawFault::EstimateChanged { .. } => {
            Some(super::LawValue::DHat)
        }
        LawFault::Raised { .. } => None,
    }
}

//! The failure of a user law (`controller::callback`): which law, what was wrong with what it
//! returned (or that it raised), and when; [`super::CoreError::Law`] carries it.

use super::short;
use thiserror::Error;

/// Why a user law (`controller::callback`) stopped its run: `law "name" returned ... at t = ...`.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("law {law:?} {fault} at t = {}", short(.t))]
pub struct LawFailure {
    /// The law's name.
    pub law: String,
    /// The stage time of the failing call.
    pub t: f64,
    pub fault: LawFault,
}

/// The output of a law a [`LawFault`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LawValue {
    Tau,
    ZDot,
    DHat,
}

impl std::fmt::Display for LawValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Tau => "tau",
            Self::ZDot => "z_dot",
            Self::DHat => "d_hat",
        })
    }
}

/// What was wrong with one call of a law, as the fields its message is built from (the message
/// follows the law's name: `law "name" returned ...`).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LawFault {
    /// The callback raised; `repr` is the exception's `repr` (`None`: it had none).
    #[error("raised {}", or_unknown(.repr))]
    Raised { repr: Option<String> },
    /// An output of the wrong length.
    #[error("returned {value} of shape ({got},), expected ({expected},)")]
    WrongLength {
        value: LawValue,
        got: usize,
        expected: usize,
    },
    /// An output that is an array, but not a 1-D array of floats.
    #[error(
        "returned {value} of shape {shape:?} and dtype {dtype}, expected ({expected},) floats"
    )]
    WrongArray {
        value: LawValue,
        shape: Vec<usize>,
        dtype: String,
        expected: usize,
    },
    /// An output that is not an array (nor a sequence of floats); `type_name` is its type's.
    #[error(
        "returned {value} of type {}, expected an array of {expected} floats",
        or_unknown(.type_name)
    )]
    NotAnArray {
        value: LawValue,
        type_name: Option<String>,
        expected: usize,
    },
    /// `tau` without `z_dot` from a law with states.
    #[error(
        "returned tau alone, expected (tau, z_dot) with z_dot of shape ({n_states},) \
         (n_states = {n_states})"
    )]
    TauAlone { n_states: usize },
    /// An output with a NaN or an infinity (an output left unwritten is NaN).
    #[error("returned a non-finite {value} {values:?}")]
    NonFinite { value: LawValue, values: Vec<f64> },
    /// An output array whose values are not real numbers (numpy's dtype `kind`: `c` complex,
    /// `b` boolean, `U`/`S` text, ...): refused, not converted (numpy would drop an imaginary
    /// part, read `True` as 1, parse `"1.0"`).
    #[error(
        "returned {} {value} (dtype {dtype}), expected {expected} real floats (refused, not \
         converted)",
        kind_name(*.kind)
    )]
    NotReal {
        value: LawValue,
        kind: char,
        dtype: String,
        expected: usize,
    },
    /// An entry of an output (a sequence or an object array) that is not a real number (a
    /// bool, a complex, a string, or of a type without `__float__`).
    #[error(
        "returned {value} whose entry {index} is of type {type_name}, expected {expected} real \
         floats (refused, not converted)"
    )]
    NotRealEntry {
        value: LawValue,
        index: usize,
        type_name: String,
        expected: usize,
    },
    /// An entry of an output whose conversion to float (`float(x)`, its `__float__`) raised;
    /// `repr` is the exception's.
    #[error("returned {value} whose entry {index} (of type {type_name}) raised {} in float()", or_unknown(.repr))]
    EntryRaised {
        value: LawValue,
        index: usize,
        type_name: String,
        repr: Option<String>,
    },
    /// An output numpy could not make an array of (`numpy.asarray` raised: a ragged list, an
    /// object whose `__array__` or `__len__` raised); `repr` is the exception's, kept by the
    /// callback as the failure's cause.
    #[error(
        "returned {value} of type {type_name}, which numpy.asarray could not convert: {}",
        or_unknown(.repr)
    )]
    ArrayRaised {
        value: LawValue,
        type_name: String,
        repr: Option<String>,
    },
    /// An output given as a masked array: its mask would be dropped.
    #[error(
        "returned {value} as a masked array, expected {expected} real floats (its mask would be \
         lost)"
    )]
    Masked { value: LawValue, expected: usize },
    /// A law that gave a disturbance estimate at some calls and none at others (`had`: whether
    /// it gave one at every call from its first, at `since`, up to this one): its recorded
    /// estimate, and the observer error computed from it, would be wrong where it gave none.
    #[error(
        "returned {} (it returned {} at every call from t = {} on; a law returns d_hat at \
         every call or at none)",
        if *.had { "no d_hat" } else { "a d_hat" },
        if *.had { "one" } else { "none" },
        short(.since)
    )]
    EstimateChanged { had: bool, since: f64 },
    /// A compiled law's `d_hat` with NaN in some entries only: written in part (the entries it
    /// did not write are NaN) or not finite.
    #[error(
        "returned a d_hat with NaN in part {values:?} (an entry left unwritten or not finite; a \
         law writes all 3 entries of d_hat at every call, or none at any)"
    )]
    PartialEstimate { values: Vec<f64> },
}

/// What numpy's dtype kind `kind` is, for [`LawFault::NotReal`].
fn kind_name(kind: char) -> &'static str {
    match kind {
        'c' => "a complex",
        'b' => "a boolean",
        'U' | 'S' => "a text",
        'M' | 'm' => "a date/time",
        'V' => "a structured",
        'O' => "an object",
        _ => "a non-numeric",
    }
}

/// `text`, or `?` when there is none.
fn or_unknown(text: &Option<String>) -> &str {
    text.as_deref().unwrap_or("?")
}

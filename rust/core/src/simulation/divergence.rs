//! How a run ends: [`Status`], and the checks that stop a run whose state left the divergence
//! bound or became non-finite (the messages name the entry).

use crate::error::short;
use nalgebra::SVector;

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

impl Status {
    /// `"ok"` or `"diverged"`, as the Python layer reports it.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Diverged { .. } => "diverged",
        }
    }

    /// Why the run diverged; `""` for a run that did not.
    pub fn reason(&self) -> &str {
        match self {
            Self::Ok => "",
            Self::Diverged { reason, .. } => reason,
        }
    }
}

/// Why the entries `values` (named by `name`) are not valid, if they are not: the first
/// non-finite entry, or the first beyond `bound` (its magnitude to four digits and the bound in
/// the exponent form of [`crate::error::Short`], as the bit-for-bit test holds them). With `derivative`, the values are a
/// derivative (only non-finite ones are reported as such).
pub(crate) fn problem(
    values: &[f64],
    name: impl Fn(usize) -> String,
    bound: f64,
    derivative: bool,
) -> Option<String> {
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() {
            let what = name(i);
            return Some(if derivative {
                format!("the derivative of {what} became non-finite ({})", short(v))
            } else {
                format!("{what} became non-finite ({})", short(v))
            });
        }
        if v.abs() > bound {
            return Some(format!(
                "|{}| = {:.3e} exceeded the divergence bound {bound:e}",
                name(i),
                v.abs()
            ));
        }
    }
    None
}

/// The name of entry `i` of the loop state `[eta, nu, controller states]`.
pub(crate) fn state_name(i: usize) -> String {
    const NAMES: [&str; 6] = ["x", "y", "psi", "u", "v", "r"];
    match NAMES.get(i) {
        Some(n) => (*n).to_string(),
        None => format!("controller state z[{}]", i - 6),
    }
}

/// Why the state `x` with derivative `dx` cannot go on, if it cannot. The cheap test (every entry
/// of `x` within the bound, every entry of `dx` finite; NaN fails both) runs at every step; the
/// message is built only when it fails.
#[inline(always)]
pub(crate) fn divergence<const N: usize>(
    x: &SVector<f64, N>,
    dx: &SVector<f64, N>,
    bound: f64,
) -> Option<String> {
    let fine = x.iter().fold(true, |ok, v| ok & (v.abs() <= bound))
        & dx.iter().fold(true, |ok, v| ok & v.is_finite());
    if fine {
        None
    } else {
        problem(x.as_slice(), state_name, bound, false)
            .or_else(|| problem(dx.as_slice(), state_name, f64::INFINITY, true))
    }
}

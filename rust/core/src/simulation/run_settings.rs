//! The run's own settings: the time grid, the initial state, the records, the divergence bound,
//! the seed and the integrator. The schema's one definition of their names, defaults and checks
//! (Python: the scalar fields of `usvcore.RunSpec`, the top-level keys of a scenario file).

use crate::error::{all_finite, positive, CoreError, CoreResult};
use crate::integrator::Integrator;
use crate::schema::Setting;
use crate::simulation::config::{DEFAULT_DIVERGENCE_BOUND, DEFAULT_MAX_RECORD_BYTES};
use serde::{Deserialize, Serialize};

/// A run's settings besides its trajectory, controller, vessel, disturbance and stages. The
/// integers are read whole (`i128`) so that a negative or too large one is named with its range
/// rather than refused as "not a u64".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunSettings {
    /// The step `dt` (s), finite and > 0. Default 1 ms.
    pub dt: f64,
    /// The end time (s), finite and > 0; none: the trajectory's own.
    pub t_final: Option<f64>,
    /// `[x, y, psi, u, v, r]` at `t = 0`, finite; none: the trajectory's.
    pub initial_state: Option<Vec<f64>>,
    /// Record every k-th step (and always the last), >= 1.
    pub record_every: i128,
    /// A state entry beyond this magnitude stops the run as diverged, finite and > 0.
    pub divergence_bound: f64,
    /// The memory budget of the records and the reference (bytes), >= 1.
    pub max_record_bytes: i128,
    /// The seed of every random source, in `[0, 2^64)`.
    pub seed: i128,
    /// The integration scheme.
    pub integrator: Integrator,
}

impl Default for RunSettings {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            t_final: None,
            initial_state: None,
            record_every: 1,
            divergence_bound: DEFAULT_DIVERGENCE_BOUND,
            max_record_bytes: i128::from(DEFAULT_MAX_RECORD_BYTES),
            seed: 0,
            integrator: Integrator::Rk4,
        }
    }
}

/// `name` within the setting `what` (the run's own settings have no prefix).
fn field(what: &str, name: &str) -> String {
    if what.is_empty() {
        name.to_string()
    } else {
        format!("{what}.{name}")
    }
}

/// `value` as a u64 of at least `min`, or the error naming the range.
fn integer(what: &str, name: &str, value: i128, min: u64) -> CoreResult<u64> {
    match u64::try_from(value) {
        Ok(v) if v >= min => Ok(v),
        _ => Err(CoreError::BadInteger {
            name: field(what, name),
            min,
            got: value.to_string(),
        }),
    }
}

/// A count of at least 1 that a scenario file's integer (64 bits, signed) can hold.
fn count(what: &str, name: &str, value: i128) -> CoreResult<u64> {
    let v = integer(what, name, value, 1)?;
    if v > i64::MAX as u64 {
        return Err(CoreError::BadSetting {
            name: field(what, name),
            expected: "at most 2**63 - 1 (a scenario file's largest integer)".into(),
            got: value.to_string(),
        });
    }
    Ok(v)
}

impl RunSettings {
    /// `record_every` as checked.
    pub fn record_every(&self) -> u64 {
        self.record_every as u64
    }

    /// `max_record_bytes` as checked.
    pub fn max_record_bytes(&self) -> u64 {
        self.max_record_bytes as u64
    }

    /// `seed` as checked.
    pub fn seed(&self) -> u64 {
        self.seed as u64
    }
}

impl Setting for RunSettings {
    fn check(&self, what: &str) -> CoreResult<()> {
        positive(field(what, "dt"), self.dt)?;
        if let Some(t_final) = self.t_final {
            positive(field(what, "t_final"), t_final)?;
        }
        if let Some(x0) = &self.initial_state {
            if x0.len() != 6 {
                return Err(CoreError::InitialStateLength { got: x0.len() });
            }
            all_finite(&field(what, "initial_state"), x0)?;
        }
        count(what, "record_every", self.record_every)?;
        positive(field(what, "divergence_bound"), self.divergence_bound)?;
        count(what, "max_record_bytes", self.max_record_bytes)?;
        integer(what, "seed", self.seed, 0)?;
        Ok(())
    }
}

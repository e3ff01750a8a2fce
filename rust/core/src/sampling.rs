//! Sampled-data control: the controller and its observer run at a control period `T_c`, their
//! command is held (zero-order hold) while the plant is integrated by RK4 sub-steps of `dt`.
//!
//! At `t_k = k T_c` the controller sees the measurement
//!
//! ```text
//! y_k = [eta, nu](t_k - D) + n_k,    n_k ~ N(0, diag(sigma_eta^2, sigma_nu^2)), independent in k
//! ```
//!
//! (`D = n_D T_c` an optional measurement delay; before `t = D` it sees the measurement taken at
//! `t = 0`), evaluates its law on `y_k` and the reference at `t_k`, and its internal states (the
//! observer's `Z` of (19), the PID integral of (42)) advance by forward Euler,
//! `z_{k+1} = z_k + T_c z-dot_k`, as a digital implementation would. The actuator
//! ([`crate::actuator`]) turns the command into the delivered force, held over `[t_k, t_{k+1})`.
//!
//! As `T_c -> 0` (with `dt <= T_c`) the loop tends to the continuous-time one of
//! [`crate::simulation`], at first order in `T_c` (Euler and the hold are both first order).
//! `T_c` must be a whole multiple of `dt` so every control instant is an RK4 grid point where the
//! reference is sampled exactly.

use crate::error::{finite, CoreError, CoreResult};
use crate::schema::{spread3, Setting};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Settings of the sampled-data loop: the schema's setting `sampling` (Python:
/// `usvcore.SampledControl`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sampling {
    /// Control period `T_c` (s), > 0.
    pub period: f64,
    /// Measurement delay `D` (s), a whole multiple of `T_c` (0: none).
    #[serde(default)]
    pub delay: f64,
    /// Standard deviations of the noise on `eta` (m, m, rad), >= 0; default 0.
    #[serde(with = "spread3", default)]
    pub noise_eta: Vector3<f64>,
    /// Standard deviations of the noise on `nu` (m/s, m/s, rad/s), >= 0; default 0.
    #[serde(with = "spread3", default)]
    pub noise_nu: Vector3<f64>,
}

/// What needs no `dt`: the period > 0, the delay and the noise finite and >= 0 (that the period
/// is a multiple of `dt` and the delay of the period, [`Sampling::schedule`] checks at a run).
impl Setting for Sampling {
    fn check(&self, _what: &str) -> CoreResult<()> {
        self.check_values()
    }
}

/// A validated schedule on a given RK4 step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    /// RK4 steps per control period.
    pub substeps: u64,
    /// Delay in control periods.
    pub delay_periods: usize,
    pub noisy: bool,
}

/// Largest measurement delay in control periods (the delay line is allocated before the loop).
pub const MAX_DELAY_PERIODS: usize = 1 << 20;

/// The rounding tolerance of "a whole multiple": `value / unit` within `1e-9` of a whole
/// number, relative to the ratio (absolute below 1). It is the time grid's own rule (a remainder
/// of `t_final` under `1e-9 dt` is rounding, [`crate::reference::TimeGrid`]): far above the
/// rounding of a quotient of decimals (a few `1e-16`), and tight enough that the count it gives
/// is the duration meant (a looser rule accepts a period `T_c` that is not `n dt`, and the Euler
/// step of the controller states then uses a `T_c` the plant does not take).
pub const MULTIPLE_TOLERANCE: f64 = 1e-9;

/// `value` (named `name`) as a whole number of `unit` (named `unit_name`), to within
/// [`MULTIPLE_TOLERANCE`]: the one rule for the control period and delay here and for the
/// duration of a step of the step API ([`crate::simulation::plant_step::substeps`]). The count
/// is returned as a float (the caller bounds it).
pub fn whole_multiple(
    name: &'static str,
    value: f64,
    unit: f64,
    unit_name: &'static str,
) -> CoreResult<f64> {
    let ratio = value / unit;
    let n = ratio.round();
    if (ratio - n).abs() > MULTIPLE_TOLERANCE * ratio.max(1.0) {
        return Err(CoreError::NotMultiple {
            name,
            value,
            unit,
            unit_name,
            ratio,
        });
    }
    Ok(n)
}

/// [`whole_multiple`] as a count of at most `2^40`.
fn multiple(name: &'static str, value: f64, unit: f64, unit_name: &'static str) -> CoreResult<u64> {
    let n = whole_multiple(name, value, unit, unit_name)?;
    if n > (1u64 << 40) as f64 {
        return Err(CoreError::NotMultiple {
            name,
            value,
            unit,
            unit_name,
            ratio: value / unit,
        });
    }
    Ok(n as u64)
}

impl Sampling {
    /// The period finite and > 0, the delay finite and >= 0, the noise finite and >= 0.
    pub fn check_values(&self) -> CoreResult<()> {
        finite("sampling.period", self.period)?;
        if self.period <= 0.0 {
            return Err(CoreError::NotPositive {
                name: "sampling.period".into(),
                value: self.period,
            });
        }
        finite("sampling.delay", self.delay)?;
        if self.delay < 0.0 {
            return Err(CoreError::Negative {
                name: "sampling.delay".into(),
                value: self.delay,
            });
        }
        for i in 0..3 {
            for (name, v) in [
                ("noise_eta", self.noise_eta[i]),
                ("noise_nu", self.noise_nu[i]),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(CoreError::NotNonNegative {
                        name: format!("sampling.{name}[{i}]"),
                        value: v,
                    });
                }
            }
        }
        Ok(())
    }

    /// Validate against the RK4 step `dt`.
    pub fn schedule(&self, dt: f64) -> CoreResult<Schedule> {
        self.check_values()?;
        if self.period < dt * (1.0 - 1e-9) {
            return Err(CoreError::PeriodBelowStep {
                period: self.period,
                dt,
            });
        }
        let substeps = multiple("sampling.period", self.period, dt, "dt")?;
        let delay_periods = multiple("sampling.delay", self.delay, self.period, "the period")?;
        if delay_periods as usize > MAX_DELAY_PERIODS {
            return Err(CoreError::DelayTooLong {
                periods: delay_periods,
                max: MAX_DELAY_PERIODS,
            });
        }
        let noisy = self
            .noise_eta
            .iter()
            .chain(self.noise_nu.iter())
            .any(|&v| v > 0.0);
        Ok(Schedule {
            substeps,
            delay_periods: delay_periods as usize,
            noisy,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(period: f64, delay: f64) -> Sampling {
        Sampling {
            period,
            delay,
            noise_eta: Vector3::zeros(),
            noise_nu: Vector3::zeros(),
        }
    }

    #[test]
    fn schedule_counts_substeps_and_delay() {
        let sc = s(0.01, 0.03).schedule(1e-3).unwrap();
        assert_eq!((sc.substeps, sc.delay_periods, sc.noisy), (10, 3, false));
    }

    #[test]
    fn bad_schedules_are_named() {
        assert_eq!(
            s(0.0025, 0.0).schedule(1e-3).unwrap_err().to_string(),
            "sampling.period: must be a whole multiple of dt = 0.001, got 0.0025 (2.5 dt)"
        );
        assert_eq!(
            s(0.0005, 0.0).schedule(1e-3).unwrap_err().to_string(),
            "sampling.period: must be >= dt = 0.001, got 0.0005"
        );
        assert_eq!(
            s(0.01, 0.015).schedule(1e-3).unwrap_err().to_string(),
            "sampling.delay: must be a whole multiple of the period = 0.01, got 0.015 (1.5 the period)"
        );
    }
}

//! First-order Gauss-Markov processes for wind gusts and slowly varying current.
//!
//! `x-dot = -x / T + w`, `w` white noise scaled so that the stationary standard deviation is
//! `sigma` (Fossen 2021, Sec. 10.3, for current speed and direction; the same first-order model
//! serves for gusts about a mean wind). Sampled exactly at step `h`:
//!
//! ```text
//! x[k+1] = a x[k] + sigma sqrt(1 - a^2) n[k],   a = exp(-h / T),   n[k] ~ N(0, 1)
//! ```
//!
//! so the discrete process has the continuous process's stationary variance and correlation
//! `E[x(t) x(t + s)] = sigma^2 exp(-|s| / T)` for every `h`. The process starts from a draw of its
//! stationary distribution.

use crate::error::{CoreError, CoreResult};
use crate::rng::Rng;

/// Parameters of one process.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussMarkov {
    /// Stationary standard deviation (>= 0; 0 switches the process off).
    pub std: f64,
    /// Correlation time `T` (s), > 0.
    pub time_constant: f64,
}

impl GaussMarkov {
    /// A process that stays at zero.
    pub const OFF: Self = Self {
        std: 0.0,
        time_constant: 1.0,
    };

    /// Validate; `name` prefixes the messages.
    pub fn validate(&self, name: &str) -> CoreResult<()> {
        if !(self.std.is_finite() && self.std >= 0.0) {
            return Err(CoreError::NotNonNegative {
                name: format!("{name}_std"),
                value: self.std,
            });
        }
        if !(self.time_constant.is_finite() && self.time_constant > 0.0) {
            return Err(CoreError::NotPositive {
                name: format!("{name}_time_constant"),
                value: self.time_constant,
            });
        }
        Ok(())
    }

    /// Whether the process is not identically zero.
    pub fn is_on(&self) -> bool {
        self.std > 0.0
    }
}

/// A running process with its coefficients for the run's step `dt` computed once.
#[derive(Debug, Clone)]
pub struct GaussMarkovState {
    pub params: GaussMarkov,
    pub value: f64,
    dt: f64,
    a_dt: f64,
    b_dt: f64,
}

impl GaussMarkovState {
    /// Start from the stationary distribution (zero when the process is off).
    pub fn new(params: GaussMarkov, dt: f64, rng: &mut Rng) -> Self {
        let (a_dt, b_dt) = coefficients(&params, dt);
        let value = if params.is_on() {
            params.std * rng.normal()
        } else {
            0.0
        };
        Self {
            params,
            value,
            dt,
            a_dt,
            b_dt,
        }
    }

    /// Advance by `h` (the run's `dt` except a last, shorter step).
    #[inline]
    pub fn advance(&mut self, h: f64, rng: &mut Rng) {
        if !self.params.is_on() {
            return;
        }
        let (a, b) = if h == self.dt {
            (self.a_dt, self.b_dt)
        } else {
            coefficients(&self.params, h)
        };
        self.value = a * self.value + b * rng.normal();
    }
}

fn coefficients(p: &GaussMarkov, h: f64) -> (f64, f64) {
    let a = (-h / p.time_constant).exp();
    (a, p.std * (1.0 - a * a).max(0.0).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stationary_variance_and_correlation() {
        let p = GaussMarkov {
            std: 2.0,
            time_constant: 0.5,
        };
        let dt = 0.01;
        let mut rng = Rng::new(3);
        let mut x = GaussMarkovState::new(p, dt, &mut rng);
        let n = 400_000;
        let lag = 50; // 0.5 s = T: correlation exp(-1)
        let mut hist = vec![0.0; n];
        for v in hist.iter_mut() {
            *v = x.value;
            x.advance(dt, &mut rng);
        }
        let var = hist.iter().map(|v| v * v).sum::<f64>() / n as f64;
        let cov = (0..n - lag).map(|i| hist[i] * hist[i + lag]).sum::<f64>() / (n - lag) as f64;
        // Effective sample count ~ n dt / (2 T) = 4000: relative standard error ~ 2-3 %.
        assert!((var / 4.0 - 1.0).abs() < 0.08, "var {var}");
        assert!(
            (cov / var - (-1f64).exp()).abs() < 0.05,
            "corr {}",
            cov / var
        );
    }
}

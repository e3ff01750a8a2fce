//! The time grid of a run and the reference trajectory sampled on it.
//!
//! A trajectory defined in Python reaches the core as `eta_d`, `eta_d-dot` and `eta_d-ddot` at
//! every RK4 stage time, so the loop never calls back into Python (the paper's SET1 and SET2 the
//! core evaluates itself: [`crate::trajectory`]). A run of `N` steps has `2N + 1`
//! stage times: `t_0, t_0 + h_0/2, t_1, t_1 + h_1/2, ..., t_N`. Steps are `dt` long except a last,
//! shorter one when `t_final` is not a multiple of `dt`, so the run ends exactly at `t_final`.

use crate::error::{positive, CoreError, CoreResult};
use nalgebra::Vector3;

/// The reference at one stage time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RefSample {
    pub eta: Vector3<f64>,
    pub eta_dot: Vector3<f64>,
    pub eta_ddot: Vector3<f64>,
}

/// Stage samples of the reference handed to a run, in order.
pub trait StageSamples {
    /// Number of samples.
    fn len(&self) -> usize;
    /// Whether there are none.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Sample `k` (`k < len`).
    fn get(&self, k: usize) -> RefSample;
}

impl StageSamples for [RefSample] {
    #[inline]
    fn len(&self) -> usize {
        <[RefSample]>::len(self)
    }
    #[inline(always)] // in the loop's step: returned through memory, it stalls (closed_loop.rs)
    fn get(&self, k: usize) -> RefSample {
        self[k]
    }
}

impl<const N: usize> StageSamples for [RefSample; N] {
    #[inline]
    fn len(&self) -> usize {
        N
    }
    #[inline(always)] // in the loop's step: returned through memory, it stalls (closed_loop.rs)
    fn get(&self, k: usize) -> RefSample {
        self[k]
    }
}

/// Stage samples as three row-major `(m, 3)` arrays `eta_d`, `eta_d-dot`, `eta_d-ddot`, the way
/// the Python layer holds them (read in place, not copied).
#[derive(Debug, Clone, Copy)]
pub struct RefColumns<'a> {
    eta: &'a [f64],
    eta_dot: &'a [f64],
    eta_ddot: &'a [f64],
}

impl<'a> RefColumns<'a> {
    /// The three arrays, flattened; they must have the same length, a multiple of 3.
    pub fn new(eta: &'a [f64], eta_dot: &'a [f64], eta_ddot: &'a [f64]) -> CoreResult<Self> {
        if eta.len() % 3 != 0 || eta_dot.len() != eta.len() || eta_ddot.len() != eta.len() {
            return Err(CoreError::ReferenceColumns {
                eta: eta.len(),
                eta_dot: eta_dot.len(),
                eta_ddot: eta_ddot.len(),
            });
        }
        Ok(Self {
            eta,
            eta_dot,
            eta_ddot,
        })
    }
}

impl StageSamples for RefColumns<'_> {
    #[inline]
    fn len(&self) -> usize {
        self.eta.len() / 3
    }
    #[inline(always)] // in the loop's step: returned through memory, it stalls (closed_loop.rs)
    fn get(&self, k: usize) -> RefSample {
        let row = |a: &[f64]| Vector3::new(a[3 * k], a[3 * k + 1], a[3 * k + 2]);
        RefSample {
            eta: row(self.eta),
            eta_dot: row(self.eta_dot),
            eta_ddot: row(self.eta_ddot),
        }
    }
}

/// Steps of a run from 0 to `t_final`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeGrid {
    pub dt: f64,
    pub t_final: f64,
    /// Number of full steps of length `dt`.
    pub n_full: u64,
    /// Whether a last, shorter step closes the run at `t_final`.
    pub partial: bool,
}

/// Largest number of steps a run may take (keeps every index well inside `usize` and `f64`).
pub const MAX_STEPS: u64 = 1 << 40;

impl TimeGrid {
    /// Validate `dt` and `t_final` and lay out the steps.
    pub fn new(dt: f64, t_final: f64) -> CoreResult<Self> {
        positive("dt", dt)?;
        positive("t_final", t_final)?;
        let ratio = t_final / dt;
        if ratio > MAX_STEPS as f64 {
            return Err(CoreError::TooManySteps {
                steps: ratio,
                max: MAX_STEPS,
            });
        }
        // A remainder below 1e-9 dt is rounding in t_final / dt, not a step of its own.
        let n_full = (ratio + 1e-9).floor() as u64;
        let partial = t_final - n_full as f64 * dt > 1e-9 * dt;
        if n_full == 0 && !partial {
            return Err(CoreError::ShorterThanStep { t_final, dt });
        }
        Ok(Self {
            dt,
            t_final,
            n_full,
            partial,
        })
    }

    /// Number of RK4 steps.
    #[inline]
    pub fn n_steps(&self) -> u64 {
        self.n_full + u64::from(self.partial)
    }

    /// Start time of step `i` (and `t_final` for `i = n_steps`).
    #[inline]
    pub fn step_start(&self, i: u64) -> f64 {
        if i >= self.n_steps() {
            self.t_final
        } else {
            // `i < n_steps <= MAX_STEPS = 2^40`, so through i64 it is the same double as
            // `i as f64`, in one instruction (x86-64 has no unsigned conversion before AVX-512).
            i as i64 as f64 * self.dt
        }
    }

    /// Length of step `i`.
    #[inline]
    pub fn step_len(&self, i: u64) -> f64 {
        self.step_start(i + 1) - self.step_start(i)
    }

    /// Number of stage times, `2 n_steps + 1`.
    #[inline]
    pub fn n_stages(&self) -> u64 {
        2 * self.n_steps() + 1
    }

    /// Stage time `k`: `t_{k/2}` for even `k`, the midpoint of step `(k-1)/2` for odd `k`.
    #[inline]
    pub fn stage_time(&self, k: u64) -> f64 {
        let i = k / 2;
        if k % 2 == 0 {
            self.step_start(i)
        } else {
            self.step_start(i) + 0.5 * self.step_len(i)
        }
    }

    /// All stage times.
    pub fn stage_times(&self) -> Vec<f64> {
        (0..self.n_stages()).map(|k| self.stage_time(k)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The step starts are `i dt` as the unsigned conversion gives them, up to the largest grid.
    #[test]
    fn step_starts_are_i_dt_up_to_max_steps() {
        let grid = TimeGrid::new(1e-3, MAX_STEPS as f64 * 1e-3).unwrap();
        let last = grid.n_steps() - 1;
        let mut rng = crate::rng::Rng::new(3);
        let random = (0..100_000).map(|_| (rng.uniform() * last as f64) as u64);
        for i in [0, 1, 2, 3, 1 << 20, (1 << 40) - 3, last - 1, last]
            .into_iter()
            .chain(random)
        {
            assert_eq!(
                grid.step_start(i).to_bits(),
                (i as f64 * 1e-3).to_bits(),
                "i = {i}"
            );
        }
    }

    #[test]
    fn grid_ends_exactly_at_t_final() {
        let tf = 20.0 + 4.0 * std::f64::consts::PI;
        let g = TimeGrid::new(1e-3, tf).unwrap();
        assert_eq!(g.n_full, 32_566);
        assert!(g.partial);
        assert_eq!(g.n_steps(), 32_567);
        assert_eq!(g.step_start(g.n_steps()), tf);
        assert!((g.step_len(32_566) - (tf - 32.566)).abs() < 1e-12);
        let st = g.stage_times();
        assert_eq!(st.len() as u64, g.n_stages());
        assert_eq!(*st.last().unwrap(), tf);
        assert!(st.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn exact_multiple_has_no_partial_step() {
        let g = TimeGrid::new(1e-3, 2.0).unwrap();
        assert_eq!((g.n_full, g.partial), (2000, false));
        assert_eq!(g.stage_time(1), 0.0005);
    }

    #[test]
    fn bad_grid_messages() {
        assert_eq!(
            TimeGrid::new(0.0, 1.0).unwrap_err().to_string(),
            "dt must be > 0, got 0"
        );
        assert_eq!(
            TimeGrid::new(1e-3, -1.0).unwrap_err().to_string(),
            "t_final must be > 0, got -1"
        );
        assert_eq!(
            TimeGrid::new(f64::NAN, 1.0).unwrap_err().to_string(),
            "dt must be finite, got NaN"
        );
    }
}

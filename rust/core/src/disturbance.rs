//! The lumped disturbance `d(t)` of (3): model uncertainty plus external loads, in the body frame.
//!
//! A [`Disturbance`] is a per-channel bias plus sums of `a sin(w t + p)` and `a cos(w t + p)` terms;
//! [`Disturbance::paper`] is the paper's (43).
//!
//! `d` depends on time only, so a run evaluates it once per stage time of its grid, and cheaply:
//! [`StageDisturbance`] uses angle addition on the uniform grid instead of a libm call per term.

use crate::error::{finite, CoreError, CoreResult};
use crate::reference::TimeGrid;
use crate::schema::Setting;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A disturbance's settings, as `usvcore.Disturbance` and scenario files give them: the bias of
/// (43) and the terms' rows `[channel, kind, amplitude, omega, phase]` (channel 0 surge, 1 sway,
/// 2 yaw; kind 0 `a sin(w t + p)`, 1 `a cos(w t + p)`). [`Setting::check`] holds their only
/// checks (finite numbers, the channel and the kind), through [`DisturbanceSettings::build`].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DisturbanceSettings {
    pub bias: [f64; 3],
    pub terms: Vec<[f64; 5]>,
}

impl DisturbanceSettings {
    /// The disturbance these settings describe, checked (errors name `disturbance.<field>`).
    pub fn build(&self) -> CoreResult<Disturbance> {
        let term = |(index, row): (usize, &[f64; 5])| {
            let channel = row[0];
            if !(channel == 0.0 || channel == 1.0 || channel == 2.0) {
                return Err(CoreError::BadChannel { index, channel });
            }
            let kind = match row[1] {
                0.0 => Harmonic::Sin,
                1.0 => Harmonic::Cos,
                value => return Err(CoreError::BadTermKind { index, value }),
            };
            Ok(Term {
                channel: channel as usize,
                kind,
                amplitude: row[2],
                omega: row[3],
                phase: row[4],
            })
        };
        let d = Disturbance {
            bias: Vector3::from(self.bias),
            terms: self
                .terms
                .iter()
                .enumerate()
                .map(term)
                .collect::<CoreResult<_>>()?,
        };
        d.validate()?;
        Ok(d)
    }
}

impl Setting for DisturbanceSettings {
    fn check(&self, _what: &str) -> CoreResult<()> {
        self.build().map(|_| ())
    }
}

/// Whether a harmonic term is a sine or a cosine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Harmonic {
    Sin,
    Cos,
}

/// One term `amplitude * f(omega t + phase)` acting on one channel (0 surge, 1 sway, 2 yaw).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Term {
    pub channel: usize,
    pub kind: Harmonic,
    pub amplitude: f64,
    pub omega: f64,
    pub phase: f64,
}

impl Term {
    /// `amplitude * f(omega t + phase)`.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        let arg = self.omega * t + self.phase;
        self.amplitude
            * match self.kind {
                Harmonic::Sin => arg.sin(),
                Harmonic::Cos => arg.cos(),
            }
    }
}

/// Bias plus harmonic terms per channel.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Disturbance {
    pub bias: Vector3<f64>,
    pub terms: Vec<Term>,
}

impl Disturbance {
    /// No disturbance.
    pub fn none() -> Self {
        Self::default()
    }

    /// A constant body-frame load.
    pub fn constant(d: Vector3<f64>) -> Self {
        Self {
            bias: d,
            terms: Vec::new(),
        }
    }

    /// The paper's disturbance (43).
    pub fn paper() -> Self {
        use Harmonic::{Cos, Sin};
        let t = |channel, kind, amplitude, omega, phase| Term {
            channel,
            kind,
            amplitude,
            omega,
            phase,
        };
        Self {
            bias: Vector3::new(15.0, 17.0, 19.0),
            terms: vec![
                t(0, Sin, 0.2, 0.1 * PI, -PI / 3.0),
                t(0, Cos, 0.3, 0.3 * PI, PI / 4.0),
                t(1, Sin, 0.3, 0.2 * PI, PI / 4.0),
                t(1, Cos, 0.4, 0.1 * PI, -PI / 6.0),
                t(2, Sin, 0.5, 0.3 * PI, PI / 6.0),
                t(2, Cos, 0.15, 0.2 * PI, -PI / 3.0),
            ],
        }
    }

    /// Validate: finite numbers and channels in 0..3.
    pub fn validate(&self) -> CoreResult<()> {
        for i in 0..3 {
            finite(format_args!("disturbance.bias[{i}]"), self.bias[i])?;
        }
        for (i, term) in self.terms.iter().enumerate() {
            if term.channel > 2 {
                return Err(CoreError::BadChannel {
                    index: i,
                    channel: term.channel as f64,
                });
            }
            finite(
                format_args!("disturbance.terms[{i}].amplitude"),
                term.amplitude,
            )?;
            finite(format_args!("disturbance.terms[{i}].omega"), term.omega)?;
            finite(format_args!("disturbance.terms[{i}].phase"), term.phase)?;
        }
        Ok(())
    }

    /// `d(t)`.
    #[inline]
    pub fn evaluate(&self, t: f64) -> Vector3<f64> {
        let mut d = self.bias;
        for term in &self.terms {
            d[term.channel] += term.value(t);
        }
        d
    }
}

/// Stage times per block of [`StageDisturbance`].
pub const BLOCK: usize = 64;

/// `d(t)` at the stage times of one grid, by angle addition.
///
/// On the uniform part of the grid (every stage but those of a last, shorter step) stage `k` is at
/// `t_k = k dt / 2`. Writing `k = B q + j` with `B` = [`BLOCK`],
///
/// ```text
/// w t_k + p = (w q B dt/2 + p) + w j dt/2 = A_q + delta_j
/// sin(A_q + delta_j) = sin A_q cos delta_j + cos A_q sin delta_j
/// cos(A_q + delta_j) = cos A_q cos delta_j - sin A_q sin delta_j
/// ```
///
/// `sin delta_j, cos delta_j` are tabulated once per run, and a block's values are computed
/// together when the run reaches it (one `sin_cos` of `A_q` per term, then two multiplications
/// and an addition per term and stage, in loops the compiler vectorises) instead of a libm call
/// per term and stage. Each factor is within an ulp of its exact
/// value and nothing carries from block to block, so the result stays within a few ulps of
/// direct evaluation at any `t` (no drift over long runs), and it depends on the stage index
/// alone: a run evaluated in chunks gets the same bits. The stages of a last, shorter step are
/// evaluated directly.
#[derive(Debug, Clone, PartialEq)]
pub struct StageDisturbance {
    disturbance: Disturbance,
    grid: TimeGrid,
    /// `(sin delta_j, cos delta_j)` for `j < table_len`, term after term.
    tables: Vec<(f64, f64)>,
    /// `min(B, uniform)`: a grid shorter than a block needs no more.
    table_len: usize,
    /// Stages `0..uniform` lie on the uniform grid.
    uniform: u64,
    /// Stages on the grid.
    n_stages: u64,
    /// The block whose values are in `values`.
    block_q: Option<u64>,
    values: [Vector3<f64>; BLOCK],
}

impl StageDisturbance {
    /// Tabulate `d` for `grid`.
    pub fn new(disturbance: &Disturbance, grid: &TimeGrid) -> Self {
        let half = 0.5 * grid.dt;
        let uniform = 2 * grid.n_full + 1;
        let table_len = BLOCK.min(uniform as usize);
        let tables = disturbance
            .terms
            .iter()
            .flat_map(|term| {
                (0..table_len).map(move |j| (term.omega * (j as f64 * half)).sin_cos())
            })
            .collect();
        Self {
            disturbance: disturbance.clone(),
            grid: *grid,
            tables,
            table_len,
            uniform,
            n_stages: grid.n_stages(),
            block_q: None,
            values: [Vector3::zeros(); BLOCK],
        }
    }

    /// Whether `other` gives the same `d` at every stage (the same disturbance on the same
    /// grid), whatever block each has computed last.
    pub fn same_values(&self, other: &Self) -> bool {
        self.disturbance == other.disturbance && self.grid == other.grid
    }

    /// `d` at stage `k` of the grid.
    #[inline]
    pub fn at(&mut self, k: u64) -> Vector3<f64> {
        let q = k / BLOCK as u64;
        if self.block_q != Some(q) {
            self.fill_block(q);
        }
        self.values[(k % BLOCK as u64) as usize]
    }

    /// Compute the values of block `q`, stages `q B .. min(q B + B, n_stages)`.
    fn fill_block(&mut self, q: u64) {
        let start = q * BLOCK as u64;
        let end = (start + BLOCK as u64).min(self.n_stages);
        let uniform_end = end.min(self.uniform).max(start);
        let (n, n_uniform) = ((end - start) as usize, (uniform_end - start) as usize);
        let block_t = start as f64 * (0.5 * self.grid.dt);
        let values = &mut self.values[..n];
        values.fill(self.disturbance.bias);
        let tables = self.tables.chunks_exact(self.table_len.max(1));
        for (term, table) in self.disturbance.terms.iter().zip(tables) {
            let ch = term.channel;
            let (sin_a, cos_a) = (term.omega * block_t + term.phase).sin_cos();
            let rows = values[..n_uniform].iter_mut().zip(&table[..n_uniform]);
            match term.kind {
                Harmonic::Sin => {
                    for (row, &(sin_d, cos_d)) in rows {
                        row[ch] += term.amplitude * (sin_a * cos_d + cos_a * sin_d);
                    }
                }
                Harmonic::Cos => {
                    for (row, &(sin_d, cos_d)) in rows {
                        row[ch] += term.amplitude * (cos_a * cos_d - sin_a * sin_d);
                    }
                }
            }
            for (i, row) in values.iter_mut().enumerate().skip(n_uniform) {
                row[ch] += term.value(self.grid.stage_time(start + i as u64));
            }
        }
        self.block_q = Some(q);
    }

    /// `d` at stages `first, first + 1, ...`, one per entry of `out`.
    pub fn fill(&mut self, first: u64, out: &mut [Vector3<f64>]) {
        for (k, slot) in (first..).zip(out.iter_mut()) {
            *slot = self.at(k);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The indexed names are formatted only for the error, and name the entry exactly.
    #[test]
    fn validation_names_the_bad_entry() {
        let mut d = Disturbance::paper();
        d.validate().unwrap();
        d.bias[1] = f64::NAN;
        assert_eq!(
            d.validate().unwrap_err().to_string(),
            "disturbance.bias[1] must be finite, got NaN"
        );
        let mut d = Disturbance::paper();
        d.terms[4].omega = f64::INFINITY;
        assert_eq!(
            d.validate().unwrap_err().to_string(),
            "disturbance.terms[4].omega must be finite, got inf"
        );
    }

    #[test]
    fn paper_disturbance_43_at_zero_and_later() {
        let d = Disturbance::paper();
        let d0 = d.evaluate(0.0);
        let x = 15.0 + 0.2 * (-PI / 3.0).sin() + 0.3 * (PI / 4.0).cos();
        let y = 17.0 + 0.3 * (PI / 4.0).sin() + 0.4 * (-PI / 6.0).cos();
        let n = 19.0 + 0.5 * (PI / 6.0).sin() + 0.15 * (-PI / 3.0).cos();
        assert!((d0 - Vector3::new(x, y, n)).norm() < 1e-14);
        let t = 7.3;
        let dt = d.evaluate(t);
        let x =
            15.0 + 0.2 * (0.1 * PI * t - PI / 3.0).sin() + 0.3 * (0.3 * PI * t + PI / 4.0).cos();
        assert!((dt[0] - x).abs() < 1e-14);
    }

    #[test]
    fn stage_disturbance_is_direct_evaluation_to_a_few_ulps_in_any_pieces() {
        let d = Disturbance::paper();
        // An hour at 1 kHz plus a partial step: blocks deep into the run and the direct tail.
        let grid = TimeGrid::new(1e-3, 3600.0005).unwrap();
        let mut table = StageDisturbance::new(&d, &grid);
        let n = grid.n_stages();
        for first in [0, 1, 63, 64, 1000, n - 300] {
            let mut out = vec![Vector3::zeros(); 300];
            table.fill(first, &mut out);
            for (i, v) in out.iter().enumerate() {
                let k = first + i as u64;
                let t = if k < 2 * grid.n_full + 1 {
                    k as f64 * 0.5e-3
                } else {
                    grid.stage_time(k)
                };
                let exact = d.evaluate(t);
                // Arguments reach w t = 0.3 pi 3600 ~ 3400 rad, whose ulp is 4.5e-13.
                let tol = if t > 100.0 { 5e-12 } else { 1e-13 };
                assert!((v - exact).abs().max() < tol, "stage {k}: {v} vs {exact}");
            }
            // The same stages in two pieces: the same bits.
            let mut a = vec![Vector3::zeros(); 117];
            let mut b = vec![Vector3::zeros(); 183];
            table.fill(first, &mut a);
            table.fill(first + 117, &mut b);
            assert!(a.iter().chain(&b).eq(out.iter()));
        }
        // A grid shorter than a block (tables cut to its length) with a partial last step.
        let short = TimeGrid::new(1e-3, 0.0105).unwrap();
        let mut out = vec![Vector3::zeros(); short.n_stages() as usize];
        StageDisturbance::new(&d, &short).fill(0, &mut out);
        for (k, v) in out.iter().enumerate() {
            let exact = d.evaluate(short.stage_time(k as u64));
            assert!((v - exact).abs().max() < 1e-13, "stage {k}");
        }
    }

    #[test]
    fn bad_channel_is_rejected() {
        let mut d = Disturbance::none();
        d.terms.push(Term {
            channel: 3,
            kind: Harmonic::Sin,
            amplitude: 1.0,
            omega: 1.0,
            phase: 0.0,
        });
        assert_eq!(
            d.validate().unwrap_err().to_string(),
            "disturbance.terms[0].channel: must be 0, 1 or 2, got 3"
        );
    }
}

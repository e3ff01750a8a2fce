//! A run's configuration and its validation: the plant, disturbance, controller, time grid,
//! initial state, records budget and divergence bound of [`RunConfig`], and the optional stages
//! of [`OptionalStages`] (actuator, sampled-data control, environment).

use crate::actuator::Actuator;
use crate::controller::{ControllerSpec, CTRL_STATES};
use crate::disturbance::{Disturbance, DisturbanceSettings};
use crate::environment::Environment;
use crate::error::{all_finite, positive, BudgetNote, CoreError, CoreResult};
use crate::integrator::Integrator;
use crate::reference::TimeGrid;
use crate::sampling::{Sampling, Schedule};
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
        return Err(CoreError::ZeroRecordEvery);
    }
    let per_sample = VALUES_PER_SAMPLE * 8;
    if limit < 2 * per_sample {
        return Err(CoreError::BudgetBelowTwoSamples {
            limit,
            min: 2 * per_sample,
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
            BudgetNote::ReferenceToo {
                stages,
                bytes: ref_bytes,
            }
        } else {
            BudgetNote::None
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

/// The stage times of `grid` with index in `start..stop`, refused before allocating if the
/// reference at those times would exceed `max_bytes`.
pub fn stage_times(grid: &TimeGrid, start: u64, stop: u64, max_bytes: u64) -> CoreResult<Vec<f64>> {
    let n_stages = grid.n_stages();
    if start > stop || stop > n_stages {
        return Err(CoreError::StageRange {
            start,
            stop,
            n_stages,
        });
    }
    let stages = stop - start;
    let bytes = stages.saturating_mul(REFERENCE_BYTES_PER_STAGE);
    if bytes > max_bytes {
        return Err(CoreError::ReferenceTooLarge {
            stages,
            bytes,
            limit: max_bytes,
        });
    }
    Ok((start..stop).map(|k| grid.stage_time(k)).collect())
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
    /// Whether the run keeps its records; `false`: only `t = 0` and the end are recorded,
    /// though the budget is checked for `record_every` (a batch that wants only the indices
    /// refuses the runs that a run with records would refuse).
    pub keep_records: bool,
    pub max_record_bytes: u64,
    /// A state entry beyond this magnitude ends the run as diverged.
    pub divergence_bound: f64,
    /// Actuators, sampled-data control, environment; off by default (the paper's loop).
    pub optional_stages: OptionalStages,
    /// The integration scheme ([`Integrator::Rk4`] by default; explicit Euler as an option).
    /// Every stage (actuators, sampled-data control, environment) works with either.
    pub integrator: Integrator,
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
            keep_records: true,
            max_record_bytes: DEFAULT_MAX_RECORD_BYTES,
            divergence_bound: DEFAULT_DIVERGENCE_BOUND,
            optional_stages: OptionalStages::default(),
            integrator: Integrator::Rk4,
        }
    }

    /// Number of recorded samples: steps `0, k, 2k, ...` and the final time.
    pub fn n_records(&self) -> u64 {
        n_records(&self.grid, self.record_every)
    }

    /// Validate the settings and the memory the records need (the optional stages of
    /// [`RunConfig::optional_stages`] are checked by [`RunConfig::validate_optional_stages`]).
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

impl RunConfig {
    /// Validate the optional stages against the RK4 step and the records they add to the
    /// budget; returns the sampled-data schedule, if any.
    pub fn validate_optional_stages(&self) -> CoreResult<Option<Schedule>> {
        let schedule = self.optional_stages.validate(self.grid.dt)?;
        check_budget(self)?;
        Ok(schedule)
    }
}

/// `(eta0, nu0)` from a run's initial state as six plain values `[x, y, psi, u, v, r]`.
pub fn initial_state(values: &[f64]) -> CoreResult<(Vector3<f64>, Vector3<f64>)> {
    match *values {
        [x, y, psi, u, v, r] => Ok((Vector3::new(x, y, psi), Vector3::new(u, v, r))),
        _ => Err(CoreError::InitialStateLength { got: values.len() }),
    }
}

/// A disturbance (41) from plain values, validated: its bias `[b_X, b_Y, b_N]` and its harmonic
/// terms as the rows of a table of `shape` `(n, 5)`, flat and row-major, each row `[channel,
/// kind, amplitude, omega, phase]` with `kind` 0 for a sine and 1 for a cosine.
pub fn disturbance_from_table(
    bias: &[f64],
    terms: &[f64],
    shape: &[usize],
) -> CoreResult<Disturbance> {
    let &[bias_x, bias_y, bias_n] = bias else {
        return Err(CoreError::WrongLength {
            name: "disturbance.bias".into(),
            expected: 3,
            got: bias.len(),
        });
    };
    if shape.len() != 2 || shape[1] != 5 {
        return Err(CoreError::WrongShape {
            name: "disturbance.terms".into(),
            expected: "(n, 5)".into(),
            got: shape.to_vec(),
        });
    }
    let rows = terms
        .chunks_exact(5)
        .map(|r| [r[0], r[1], r[2], r[3], r[4]])
        .collect();
    DisturbanceSettings {
        bias: [bias_x, bias_y, bias_n],
        terms: rows,
    }
    .build()
}

/// The optional stages of a run. The default is the paper's loop (all off).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OptionalStages {
    pub actuator: Actuator,
    /// Sampled-data control; `None` is continuous-time control.
    pub sampling: Option<Sampling>,
    pub environment: Environment,
    /// Seed of every random source of the run (noise, gusts, current, wave phases).
    pub seed: u64,
}

impl OptionalStages {
    /// Whether the run needs this module's loops.
    pub fn is_active(&self) -> bool {
        self.actuator.is_active() || self.sampling.is_some() || self.environment.is_active()
    }

    /// Validate against the RK4 step; returns the sampled-data schedule, if any.
    pub fn validate(&self, dt: f64) -> CoreResult<Option<Schedule>> {
        let schedule = match &self.sampling {
            Some(s) => Some(s.schedule(dt)?),
            None => None,
        };
        self.actuator.validate(schedule.is_some())?;
        self.environment.validate()?;
        Ok(schedule)
    }

    /// f64 values recorded per sample besides [`VALUES_PER_SAMPLE`].
    pub fn extra_values_per_sample(&self) -> u64 {
        let mut n = 3; // tau_command
        if self.environment.is_active() {
            n += 3;
        }
        if self.environment.waves.is_some() {
            n += 1;
        }
        if matches!(self.actuator, Actuator::WaterJet(_)) {
            n += 2;
        }
        n
    }
}

fn check_budget(cfg: &RunConfig) -> CoreResult<()> {
    // The paper path's budget (records and reference) was checked by `cfg.validate()`; here the
    // optional records come on top.
    let path = if cfg.controller.follows_path() { 4 } else { 0 };
    let per_sample = (VALUES_PER_SAMPLE + cfg.optional_stages.extra_values_per_sample() + path) * 8;
    let samples = cfg.n_records();
    let bytes = samples.saturating_mul(per_sample);
    if bytes > cfg.max_record_bytes {
        let fit = (cfg.max_record_bytes / per_sample).saturating_sub(2).max(1);
        let suggested = cfg
            .grid
            .n_steps()
            .div_ceil(fit)
            .max(cfg.record_every.saturating_add(1));
        return Err(CoreError::TooLarge {
            samples,
            bytes,
            limit: cfg.max_record_bytes,
            suggested_record_every: suggested,
            note: BudgetNote::ExtraValues {
                values: cfg.optional_stages.extra_values_per_sample(),
            },
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::disturbance::Harmonic;

    #[test]
    fn disturbance_table_rows_become_terms_and_bad_rows_are_named() {
        let rows = [2.0, 1.0, 0.5, 3.0, -1.0, 0.0, 0.0, 1.5, 2.0, 0.25];
        let d = disturbance_from_table(&[1.0, 2.0, 3.0], &rows, &[2, 5]).unwrap();
        assert_eq!(d.bias, Vector3::new(1.0, 2.0, 3.0));
        assert_eq!((d.terms[0].channel, d.terms[0].kind), (2, Harmonic::Cos));
        assert_eq!((d.terms[1].channel, d.terms[1].kind), (0, Harmonic::Sin));
        assert_eq!(
            (d.terms[0].amplitude, d.terms[0].omega, d.terms[0].phase),
            (0.5, 3.0, -1.0)
        );
        let bad = |bias: &[f64], rows: &[f64], shape: &[usize]| {
            disturbance_from_table(bias, rows, shape).unwrap_err()
        };
        assert!(matches!(
            bad(&[0.0; 2], &[], &[0, 5]),
            CoreError::WrongLength {
                expected: 3,
                got: 2,
                ..
            }
        ));
        assert!(matches!(
            bad(&[0.0; 3], &[0.0; 8], &[2, 4]),
            CoreError::WrongShape { ref got, .. } if got == &[2, 4]
        ));
        let row = |channel, kind| [channel, kind, 1.0, 1.0, 0.0];
        assert!(matches!(
            bad(&[0.0; 3], &row(3.0, 0.0), &[1, 5]),
            CoreError::BadChannel { index: 0, channel } if channel == 3.0
        ));
        assert!(matches!(
            bad(&[0.0; 3], &row(0.0, 0.5), &[1, 5]),
            CoreError::BadTermKind { index: 0, value } if value == 0.5
        ));
    }

    #[test]
    fn initial_state_takes_exactly_six_values() {
        let (eta, nu) = initial_state(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
        assert_eq!(
            (eta, nu),
            (Vector3::new(1.0, 2.0, 3.0), Vector3::new(4.0, 5.0, 6.0))
        );
        let err = initial_state(&[0.0; 7]).unwrap_err();
        assert_eq!(err, CoreError::InitialStateLength { got: 7 });
    }
}

//! What a run keeps: the records of [`Records`] (and [`ExtraRecords`] of the optional stages),
//! and the recorder stage of the loop, which adds each step's sample to the records and to the
//! indices of [`crate::metrics`].

use crate::actuator::ActuatorOutput;
use crate::error::{CoreError, CoreResult};
use crate::kinematics::pose_error;
use crate::metrics::{Metrics, Summary};
use crate::reference::RefSample;
use crate::simulation::config::RunConfig;
use crate::simulation::divergence::Status;
use nalgebra::Vector3;

/// Recorded signals, row-major `(samples, 3)` arrays flattened (row `i` is `[3 i, 3 i + 3)`).
#[derive(Debug, Clone, PartialEq)]
pub struct Records {
    pub t: Vec<f64>,
    pub eta: Vec<f64>,
    pub nu: Vec<f64>,
    pub eta_d: Vec<f64>,
    pub eta_d_dot: Vec<f64>,
    pub error: Vec<f64>,
    pub tau: Vec<f64>,
    pub disturbance: Vec<f64>,
    /// Empty for controllers without an observer.
    pub d_hat: Vec<f64>,
    /// Whether every value pushed so far is finite (tracked as they are pushed, so handing the
    /// records over needs no second pass over them; [`Records::push`] says which checks it
    /// relies on).
    finite: bool,
}

/// One recorded sample, as [`Records::push`] takes it.
pub(crate) struct Row<'a> {
    pub t: f64,
    pub eta: Vector3<f64>,
    pub nu: Vector3<f64>,
    pub reference: &'a RefSample,
    pub error: Vector3<f64>,
    pub tau: Vector3<f64>,
    pub d: Vector3<f64>,
    /// `None` for controllers without an observer.
    pub d_hat: Option<Vector3<f64>>,
}

impl<'a> Row<'a> {
    /// The row of the loop's sample `s`, with its pose error (and `d_hat` if `observer`).
    #[inline(always)]
    fn of(s: &Sample<'a>, error: Vector3<f64>, observer: bool) -> Self {
        Self {
            t: s.t,
            eta: s.eta,
            nu: s.nu,
            reference: s.reference,
            error,
            tau: s.act.tau,
            d: s.d,
            d_hat: observer.then_some(s.d_hat),
        }
    }
}

/// A vector of `n` reserved slots, or an error instead of the allocator's abort.
/// A recycled buffer from [`crate::pool`] when one fits.
pub(crate) fn reserve(n: usize) -> CoreResult<Vec<f64>> {
    if let Some(v) = crate::record_buffers::take(n) {
        return Ok(v);
    }
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| CoreError::Allocation {
        what: "the records",
        bytes: (n as u64).saturating_mul(8),
    })?;
    Ok(v)
}

impl Records {
    /// Buffers for `n` samples, reserved fallibly (no `d_hat` column without an observer).
    pub(crate) fn with_capacity(n: usize, observer: bool) -> CoreResult<Self> {
        let n3 = n.saturating_mul(3);
        Ok(Self {
            t: reserve(n)?,
            eta: reserve(n3)?,
            nu: reserve(n3)?,
            eta_d: reserve(n3)?,
            eta_d_dot: reserve(n3)?,
            error: reserve(n3)?,
            tau: reserve(n3)?,
            disturbance: reserve(n3)?,
            d_hat: reserve(if observer { n3 } else { 0 })?,
            finite: true,
        })
    }

    /// Whether every recorded value is finite.
    pub fn is_finite(&self) -> bool {
        self.finite
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Append one sample (the one place the loop records through).
    #[inline(always)]
    pub(crate) fn push(&mut self, row: &Row<'_>) {
        let r = row.reference;
        let d_hat = row.d_hat.unwrap_or_default();
        // Only eta_d-dot is checked here: the recorder's `keep` pushes a row only after
        // everything else in it was found finite. The loop checked `eta` and `nu` (the state,
        // [`crate::simulation::divergence`]); `keep` checked `error`, `tau` and `d`, and
        // `d - d_hat` (so `d_hat`), and `error = eta - eta_d` (so `eta_d`); `t` is a grid time.
        self.finite &= r.eta_dot.iter().fold(true, |a, x| a & x.is_finite());
        self.t.push(row.t);
        self.eta.extend_from_slice(row.eta.as_slice());
        self.nu.extend_from_slice(row.nu.as_slice());
        self.eta_d.extend_from_slice(r.eta.as_slice());
        self.eta_d_dot.extend_from_slice(r.eta_dot.as_slice());
        self.error.extend_from_slice(row.error.as_slice());
        self.tau.extend_from_slice(row.tau.as_slice());
        self.disturbance.extend_from_slice(row.d.as_slice());
        if row.d_hat.is_some() {
            self.d_hat.extend_from_slice(d_hat.as_slice());
        }
    }
}

/// What a run returns.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    pub records: Records,
    /// MIAC (44) of x, y, psi over the run (over the valid part if it diverged).
    pub miac: [f64; 3],
    /// MIAC, peak error, control effort and final observer error (over the valid part).
    pub metrics: Metrics,
    pub status: Status,
    /// RK4 steps taken.
    pub steps: u64,
    /// Time the run reached.
    pub t_end: f64,
    /// Records of the optional stages; `None` on the paper's path.
    pub extras: Option<ExtraRecords>,
}

impl RunOutput {
    /// Whether every record, optional record and index (MIAC, peak error, control effort,
    /// observer error) is finite. The loop ends a run as diverged at the first step whose
    /// state, derivative or sample is not finite, or whose sample would make an index overflow
    /// ([`Recorder::keep`]), so this holds; the binding checks it once more.
    pub fn is_finite(&self) -> bool {
        let m = &self.metrics;
        let indices = [
            self.miac,
            m.miac,
            m.peak_error,
            m.control_effort,
            m.observer_error.unwrap_or_default(),
        ];
        self.records.is_finite()
            && indices.iter().flatten().all(|x| x.is_finite())
            && self.extras.as_ref().is_none_or(|x| {
                [
                    &x.tau_command,
                    &x.environment_load,
                    &x.wave_elevation,
                    &x.waterjet,
                    &x.path,
                ]
                .iter()
                .all(|v| crate::error::slice_is_finite(v))
            })
    }
}

/// Records of the optional stages, row-major like [`Records`]; empty when not applicable.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExtraRecords {
    /// The controller's command `(samples, 3)`.
    pub tau_command: Vec<f64>,
    /// Environment's load on the hull `(samples, 3)`, if there is an environment.
    pub environment_load: Vec<f64>,
    /// Wave elevation at the body origin `(samples,)`, if there are waves.
    pub wave_elevation: Vec<f64>,
    /// Water-jet `[thrust, delta]` `(samples, 2)`, for a water-jet.
    pub waterjet: Vec<f64>,
    /// A path follower's `[e, s, leg, psi_d]` `(samples, 4)`: signed cross-track error (m),
    /// along-track distance from the path's start (m), leg index (the number of legs once the
    /// path is finished) and the guidance's desired heading (rad).
    pub path: Vec<f64>,
    /// Actuator updates (RK4 steps in continuous time, control periods in sampled data).
    pub actuator_updates: u64,
    /// Updates in which a magnitude or rate limit was active.
    pub limited_updates: u64,
}

/// One step's sample, as the loop hands it to its [`Recorder`]: the state at the step start, the
/// reference, and what the stage evaluation there gave.
pub struct Sample<'a> {
    pub t: f64,
    pub eta: Vector3<f64>,
    pub nu: Vector3<f64>,
    pub reference: &'a RefSample,
    /// What the actuator delivered (`act.tau` is the force on the plant).
    pub act: &'a ActuatorOutput,
    /// The controller's command.
    pub tau_command: Vector3<f64>,
    /// `d(t)` of the disturbance stage.
    pub d: Vector3<f64>,
    /// The observer's estimate (zero without an observer).
    pub d_hat: Vector3<f64>,
    /// The environment's load on the hull (zero without an environment).
    pub env_load: Vector3<f64>,
    /// Wave elevation at the body origin (zero without waves).
    pub zeta: f64,
    /// A path follower's `[e, s, leg, psi_d]` ([`crate::controller::Controller::path_record`];
    /// zeros for other controllers).
    pub path: [f64; 4],
}

/// The recorder stage: what the loop keeps of each step.
pub trait Recorder: Sized {
    /// Buffers for the records of `cfg` (reserved before the loop).
    fn new(cfg: &RunConfig, observer: bool) -> CoreResult<Self>;
    /// Add `s` to the run's indices (MIAC, peak error, effort, observer error) in `summary` and,
    /// if `record`, to the records; or, if a value of the sample or an index after adding it
    /// would not be finite, keep nothing and say why (the loop then ends the run as diverged
    /// here). Checked at every step, recorded or not, so where a run stops does not depend on
    /// `record_every`.
    fn keep(&mut self, summary: &mut Summary, s: &Sample<'_>, record: bool) -> Option<String>;
    /// The records, and those of the optional stages (with the actuator counts).
    fn finish(self, updates: u64, limited: u64) -> (Records, Option<ExtraRecords>);
}

/// The paper's records: the signals of [`Records`] and nothing else.
#[derive(Debug, Clone)]
pub struct PaperRecorder {
    records: Records,
    observer: bool,
}

impl Recorder for PaperRecorder {
    fn new(cfg: &RunConfig, observer: bool) -> CoreResult<Self> {
        let n = usize::try_from(cfg.n_records()).unwrap_or(usize::MAX);
        Ok(Self {
            records: Records::with_capacity(n, observer)?,
            observer,
        })
    }

    #[inline(always)]
    fn keep(&mut self, summary: &mut Summary, s: &Sample<'_>, record: bool) -> Option<String> {
        let error = pose_error(&s.eta, &s.reference.eta);
        let observer_error = self.observer.then(|| s.d - s.d_hat);
        let fine = summary.add(s.t, &error, &s.act.tau, observer_error) & finite3(&s.d);
        if !fine {
            return Some(refusal(summary, s, &error, observer_error, &[]));
        }
        if record {
            self.records.push(&Row::of(s, error, self.observer));
        }
        None
    }

    fn finish(self, _: u64, _: u64) -> (Records, Option<ExtraRecords>) {
        (self.records, None)
    }
}

/// The records of a run with optional stages: [`Records`] plus [`ExtraRecords`].
#[derive(Debug, Clone)]
pub struct FullRecorder {
    records: Records,
    extra: ExtraRecords,
    observer: bool,
    env: bool,
    waves: bool,
    waterjet: bool,
    path: bool,
}

impl Recorder for FullRecorder {
    fn new(cfg: &RunConfig, observer: bool) -> CoreResult<Self> {
        let n = usize::try_from(cfg.n_records()).unwrap_or(usize::MAX);
        let n3 = n.saturating_mul(3);
        let e = &cfg.optional_stages;
        let env = e.environment.is_active();
        let waves = e.environment.waves.is_some();
        let waterjet = matches!(e.actuator, crate::actuator::Actuator::WaterJet(_));
        let path = cfg.controller.follows_path();
        let records = Records::with_capacity(n, observer)?;
        let extra = ExtraRecords {
            tau_command: reserve(n3)?,
            environment_load: reserve(if env { n3 } else { 0 })?,
            wave_elevation: reserve(if waves { n } else { 0 })?,
            waterjet: reserve(if waterjet { 2 * n } else { 0 })?,
            path: reserve(if path { 4 * n } else { 0 })?,
            actuator_updates: 0,
            limited_updates: 0,
        };
        Ok(Self {
            records,
            extra,
            observer,
            env,
            waves,
            waterjet,
            path,
        })
    }

    #[inline]
    fn keep(&mut self, summary: &mut Summary, s: &Sample<'_>, record: bool) -> Option<String> {
        let error = pose_error(&s.eta, &s.reference.eta);
        // The observer sees the lumped disturbance: (43) plus the environment's load.
        let observer_error = self.observer.then(|| s.d + s.env_load - s.d_hat);
        let extras = [
            ("tau_command", s.tau_command.as_slice()),
            ("environment_load", s.env_load.as_slice()),
            ("wave_elevation", std::slice::from_ref(&s.zeta)),
            ("waterjet", &[s.act.thrust, s.act.delta]),
            ("path", &s.path),
        ];
        let extras_fine = extras.iter().fold(finite3(&s.d), |ok, (_, v)| {
            ok & v.iter().fold(true, |a, x| a & x.is_finite())
        });
        // Nothing is added to the indices unless the whole sample is fine.
        if !extras_fine || !summary.add(s.t, &error, &s.act.tau, observer_error) {
            return Some(refusal(summary, s, &error, observer_error, &extras));
        }
        if record {
            self.records.push(&Row::of(s, error, self.observer));
            let x = &mut self.extra;
            x.tau_command.extend_from_slice(s.tau_command.as_slice());
            if self.env {
                x.environment_load.extend_from_slice(s.env_load.as_slice());
            }
            if self.waves {
                x.wave_elevation.push(s.zeta);
            }
            if self.waterjet {
                x.waterjet.extend_from_slice(&[s.act.thrust, s.act.delta]);
            }
            if self.path {
                x.path.extend_from_slice(&s.path);
            }
        }
        None
    }

    fn finish(self, updates: u64, limited: u64) -> (Records, Option<ExtraRecords>) {
        let mut extra = self.extra;
        extra.actuator_updates = updates;
        extra.limited_updates = limited;
        (self.records, Some(extra))
    }
}

/// Whether every entry of `v` is finite.
#[inline(always)]
fn finite3(v: &Vector3<f64>) -> bool {
    v.iter().fold(true, |ok, x| ok & x.is_finite())
}

/// Why a recorder refused the sample `s`: the first non-finite value among the disturbance,
/// the optional stages' values `extras` and what [`Summary::problem`] checks.
#[cold]
#[inline(never)]
fn refusal(
    summary: &Summary,
    s: &Sample<'_>,
    error: &Vector3<f64>,
    observer_error: Option<Vector3<f64>>,
    extras: &[(&str, &[f64])],
) -> String {
    let short = crate::error::short;
    if let Some(j) = s.d.iter().position(|x| !x.is_finite()) {
        return format!(
            "the disturbance d[{j}] became non-finite ({})",
            short(s.d[j])
        );
    }
    for (name, v) in extras {
        if let Some(j) = v.iter().position(|x| !x.is_finite()) {
            return format!("{name}[{j}] became non-finite ({})", short(v[j]));
        }
    }
    summary.problem(s.t, error, &s.act.tau, observer_error)
}

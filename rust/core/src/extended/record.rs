//! Records of the extended loops and the checks that end a run.

use super::ExtraRecords;
use crate::actuator::{Actuator, ActuatorOutput};
use crate::controller::CtrlState;
use crate::error::CoreResult;
use crate::kinematics::pose_error;
use crate::metrics::Summary;
use crate::reference::RefSample;
use crate::simulation::{reserve, Records, Row, RunConfig, State};
use nalgebra::{SVector, Vector3};

/// Why a state (or, with `derivative`, its derivative) is not acceptable, if it is not; the
/// messages are those of [`crate::simulation`]. Entries from 6 on are controller states.
pub(super) fn state_problem<const N: usize>(
    x: &SVector<f64, N>,
    bound: f64,
    derivative: bool,
) -> Option<String> {
    // The cheap test (every entry finite and within the bound; NaN fails it) runs at every
    // step; the message is built only when it fails.
    if x.iter()
        .fold(true, |ok, v| ok & v.is_finite() & (v.abs() <= bound))
    {
        return None;
    }
    const NAMES: [&str; 6] = ["x", "y", "psi", "u", "v", "r"];
    problem(
        x.as_slice(),
        |i| match NAMES.get(i) {
            Some(n) => (*n).to_string(),
            None => format!("controller state z[{}]", i - 6),
        },
        bound,
        derivative,
    )
}

pub(super) fn problem(
    values: &[f64],
    name: impl Fn(usize) -> String,
    bound: f64,
    derivative: bool,
) -> Option<String> {
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() {
            let what = name(i);
            return Some(if derivative {
                format!("the derivative of {what} became non-finite ({v})")
            } else {
                format!("{what} became non-finite ({v})")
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

/// Record builder shared by both loops.
#[derive(Debug, Clone)]
pub(super) struct Recorder {
    pub(super) records: Records,
    pub(super) extra: ExtraRecords,
    pub(super) observer: bool,
    pub(super) env: bool,
    pub(super) waves: bool,
    pub(super) waterjet: bool,
}

/// One recorded sample.
pub(super) struct Sample<'a> {
    pub(super) t: f64,
    pub(super) eta: Vector3<f64>,
    pub(super) nu: Vector3<f64>,
    pub(super) reference: &'a RefSample,
    pub(super) act: &'a ActuatorOutput,
    pub(super) tau_command: Vector3<f64>,
    pub(super) d: Vector3<f64>,
    pub(super) d_hat: Vector3<f64>,
    pub(super) env_load: Vector3<f64>,
    pub(super) zeta: f64,
}

impl Recorder {
    pub(super) fn new(cfg: &RunConfig, observer: bool) -> CoreResult<Self> {
        let n = usize::try_from(cfg.n_records()).unwrap_or(usize::MAX);
        let n3 = n.saturating_mul(3);
        let e = &cfg.extras;
        let env = e.environment.is_active();
        let waves = e.environment.waves.is_some();
        let waterjet = matches!(e.actuator, Actuator::WaterJet(_));
        let records = Records::with_capacity(n, observer)?;
        let extra = ExtraRecords {
            tau_command: reserve(n3)?,
            environment_load: reserve(if env { n3 } else { 0 })?,
            wave_elevation: reserve(if waves { n } else { 0 })?,
            waterjet: reserve(if waterjet { 2 * n } else { 0 })?,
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
        })
    }

    /// Add `s` to the run's indices (MIAC, peak error, effort, observer error) in `summary`
    /// and, if `record`, to the records.
    pub(super) fn keep(&mut self, summary: &mut Summary, s: &Sample<'_>, record: bool) {
        let error = pose_error(&s.eta, &s.reference.eta);
        if record {
            self.push(s, error);
        }
        let observer_error = self.observer.then(|| s.d + s.env_load - s.d_hat);
        summary.add(s.t, &error, &s.act.tau, observer_error);
    }

    fn push(&mut self, s: &Sample<'_>, error: Vector3<f64>) {
        self.records.push(&Row {
            t: s.t,
            eta: s.eta,
            nu: s.nu,
            reference: s.reference,
            error,
            tau: s.act.tau,
            d: s.d,
            d_hat: self.observer.then_some(s.d_hat),
        });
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
    }
}

pub(super) fn split(x: &State) -> (Vector3<f64>, Vector3<f64>, CtrlState) {
    (
        Vector3::new(x[0], x[1], x[2]),
        Vector3::new(x[3], x[4], x[5]),
        CtrlState::from_fn(|i, _| x[6 + i]),
    )
}

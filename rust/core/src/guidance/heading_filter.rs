//! A second-order heading reference filter, so that a waypoint switch (a step of `psi_d`) does
//! not step the heading command (Fossen 2021, "Handbook of Marine Craft Hydrodynamics and Motion
//! Control", 2nd ed., ch. 12, its reference models: a mass-spring-damper, here on the wrapped
//! heading error):
//!
//! ```text
//! psi_f-dot = r_f
//! r_f-dot   = wn^2 wrap(psi_d - psi_f) - 2 zeta wn r_f
//! ```
//! with `wrap` to (-pi, pi], so that the reference turns the short way (from 3 rad to -3 rad it
//! turns through pi, by `2 pi - 6`). `psi_f` is not wrapped (it is continuous). Its outputs are
//! `psi_ref = psi_f`, `r_ref = r_f` and `r_ref-dot = r_f-dot` (the heading, yaw rate and yaw
//! acceleration the heading controller tracks). Without a filter: `psi_ref = psi_d`,
//! `r_ref = r_ref-dot = 0`.
//!
//! For `zeta = 1` and a step of `psi_d` by `a` from rest, `psi_f(t) = psi_f(0) + a (1 - (1 +
//! wn t) e^(-wn t))`, `r_f(t) = a wn^2 t e^(-wn t)`.

use crate::error::{positive, CoreResult};
use crate::kinematics::wrap_turns;
use serde::{Deserialize, Serialize};

/// The filter's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadingFilterSettings {
    /// `wn` (rad/s), > 0.
    pub natural_frequency: f64,
    /// `zeta`, > 0. Default 1 (critically damped).
    #[serde(default = "one")]
    pub damping: f64,
}

fn one() -> f64 {
    1.0
}

impl HeadingFilterSettings {
    /// The checks of the settings, named `what` (`"heading_filter"`).
    pub(crate) fn check_named(&self, what: &str) -> CoreResult<()> {
        positive(
            format_args!("{what}.natural_frequency"),
            self.natural_frequency,
        )?;
        positive(format_args!("{what}.damping"), self.damping).map(drop)
    }
}

/// The heading reference: `psi_ref` (rad), `r_ref` (rad/s), `r_ref-dot` (rad/s^2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingRef {
    pub psi: f64,
    pub r: f64,
    pub r_dot: f64,
}

/// The filter, from checked settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingFilter {
    /// `wn` (rad/s).
    pub natural_frequency: f64,
    /// `zeta`.
    pub damping: f64,
}

impl HeadingFilter {
    /// The filter `settings` describe, checked (`what` names them in the errors).
    pub fn from_settings(settings: &HeadingFilterSettings, what: &str) -> CoreResult<Self> {
        settings.check_named(what)?;
        Ok(Self::build(settings))
    }

    pub(crate) fn build(settings: &HeadingFilterSettings) -> Self {
        Self {
            natural_frequency: settings.natural_frequency,
            damping: settings.damping,
        }
    }

    /// The state `[psi_f, r_f]` to start from at the heading `psi` (at rest).
    pub fn initial_state(psi: f64) -> [f64; 2] {
        [psi, 0.0]
    }

    /// The reference and the state's derivative `[psi_f-dot, r_f-dot]` for the command `psi_d`
    /// and the state `[psi_f, r_f]`.
    #[inline(always)]
    pub fn evaluate(&self, psi_d: f64, state: [f64; 2]) -> (HeadingRef, [f64; 2]) {
        let [psi_f, r_f] = state;
        let wn = self.natural_frequency;
        let r_dot = wn * wn * wrap_turns(psi_d - psi_f) - 2.0 * self.damping * wn * r_f;
        (
            HeadingRef {
                psi: psi_f,
                r: r_f,
                r_dot,
            },
            [r_f, r_dot],
        )
    }
}

/// The reference with or without a filter: without, `(psi_d, 0, 0)` and a zero derivative.
#[inline(always)]
pub fn reference(
    filter: Option<&HeadingFilter>,
    psi_d: f64,
    state: [f64; 2],
) -> (HeadingRef, [f64; 2]) {
    match filter {
        Some(f) => f.evaluate(psi_d, state),
        None => (
            HeadingRef {
                psi: psi_d,
                r: 0.0,
                r_dot: 0.0,
            },
            [0.0, 0.0],
        ),
    }
}

//! Path following for an underactuated vessel: a guidance law ([`crate::guidance`]: a path,
//! LOS / ILOS / ALOS and a heading reference filter) gives the desired heading and the path's
//! speed, and a surge/heading law ([`super::surge_heading`]: a PID autopilot with a PI speed
//! loop, or the paper's DOB-SMC (15)-(21) on the surge and yaw rows) turns them into the surge
//! force `X` and the yaw moment `N`. The command is `tau = (X, Y, N)` with `Y = -N / x_delta`
//! when the run's actuator is a water-jet (the sway force the jet makes with `N`, (7)) and
//! `Y = 0` otherwise (a vessel actuated in surge and yaw alone: twin thrusters, a propeller and
//! rudder modelled as forces).
//!
//! # States (the controller's six)
//! `z = [law state of the guidance (e_int or beta_hat), psi_f, r_f, law state 1, law state 2,
//! leg]`: the first five are continuous (integrated with the plant, or Euler-stepped at the
//! control period under sampled-data control); the leg index is discrete, its derivative is
//! zero and it is advanced by the switching rule ([`crate::guidance::path::Path::advance`])
//! once per step (continuous-time control) or at each control instant (sampled-data), through
//! [`Controller::discrete_update`]. The reference trajectory of the run is not read.

use super::surge_heading::{
    self, LawState, SurgeHeading, SurgeHeadingLaw, SurgeHeadingOutput, SurgeHeadingPidSpec,
    SurgeHeadingRef,
};
use super::{ControlOutput, Controller, CtrlState, Measurement};
use crate::error::{CoreError, CoreResult};
use crate::guidance::{
    GuidanceSettings, GuidanceSystem, HeadingFilterSettings, LawSettings as GuidanceLaw,
    PathSettings, GUIDANCE_STATES,
};
use crate::reference::RefSample;
use crate::schema::{self, Setting, Value};
use crate::vessel::Vessel;
use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// The index of the leg in the controller's states.
const LEG: usize = 5;

/// A surge/heading law's settings (a map with its `kind`, `"pid"` or `"dobsmc"`), kept as data
/// and read by [`surge_heading::from_settings`], whose errors name every field
/// (`controller.law.kp_psi`); written back whole (the defaults filled in). Default: the PID.
#[derive(Debug, Clone, PartialEq)]
pub struct LawSettings(pub Value);

impl Default for LawSettings {
    fn default() -> Self {
        Self(schema::with_kind(
            "pid",
            schema::write(&SurgeHeadingPidSpec::default()),
        ))
    }
}

impl LawSettings {
    /// The settings checked (their values; the vessel-dependent checks come with the vessel)
    /// and written whole, `kind` first.
    fn normalised(&self, what: &str) -> CoreResult<Value> {
        let kind = schema::kind(&self.0, what)?;
        let fields = match kind {
            "pid" => schema::write(&schema::read::<SurgeHeadingPidSpec>(
                &self.0,
                what,
                &["kind"],
            )?),
            "dobsmc" => schema::write(&schema::read::<surge_heading::SurgeHeadingDobSmcSpec>(
                &self.0,
                what,
                &["kind"],
            )?),
            other => {
                return Err(CoreError::UnknownChoice {
                    name: what.into(),
                    got: format!("'{other}'"),
                    expected: schema::choices(surge_heading::KINDS),
                })
            }
        };
        Ok(schema::with_kind(kind, fields))
    }
}

/// A surge/heading law's settings `value` checked and written back whole, `kind` first.
pub fn normalise_law(value: &Value, what: &str) -> CoreResult<Value> {
    LawSettings(value.clone()).normalised(what)
}

impl Serialize for LawSettings {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        // Written after the setting was checked, so it reads; a value that does not is
        // written as given.
        let law = self.normalised("controller.law").unwrap_or(self.0.clone());
        law.serialize(s)
    }
}

impl<'de> Deserialize<'de> for LawSettings {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Value::deserialize(d).map(Self)
    }
}

/// The settings of a path-following controller (kind `"path_following"`; Python:
/// `usvcore.PathFollowing`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathFollowingSpec {
    /// The path (waypoints or segments).
    pub path: PathSettings,
    /// The guidance law (LOS, ILOS or ALOS).
    pub guidance: GuidanceLaw,
    /// The heading reference filter; default none.
    #[serde(default)]
    pub heading_filter: Option<HeadingFilterSettings>,
    /// The surge/heading law; default the PID autopilot with a PI speed loop.
    #[serde(default)]
    pub law: LawSettings,
}

impl PathFollowingSpec {
    /// The guidance part, as [`crate::guidance`] takes it.
    pub fn guidance_settings(&self) -> GuidanceSettings {
        GuidanceSettings {
            path: self.path.clone(),
            law: self.guidance.clone(),
            heading_filter: self.heading_filter.clone(),
        }
    }
}

impl Setting for PathFollowingSpec {
    fn check(&self, what: &str) -> CoreResult<()> {
        self.path.check(&format!("{what}.path"))?;
        self.guidance.check(&format!("{what}.guidance"))?;
        if let Some(f) = &self.heading_filter {
            f.check(&format!("{what}.heading_filter"))?;
        }
        self.law.normalised(&format!("{what}.law")).map(|_| ())
    }
}

/// An example, not a default a run takes (a path follower needs its path): one 100 m leg north
/// at 1 m/s, LOS with a 10 m lookahead, no filter, the PID law.
impl Default for PathFollowingSpec {
    fn default() -> Self {
        let example = GuidanceSettings::example();
        Self {
            path: example.path,
            guidance: example.law,
            heading_filter: None,
            law: LawSettings::default(),
        }
    }
}

/// A guidance law and a surge/heading law, with the vessel model the law is built on.
#[derive(Debug, Clone, PartialEq)]
pub struct PathFollowing {
    pub guidance: GuidanceSystem,
    pub law: SurgeHeading,
    law_settings: Value,
    model: Vessel,
    /// `x_delta` of the run's water-jet, or `None` (no sway force with `N`).
    jet_x_delta: Option<f64>,
}

impl PathFollowing {
    /// The controller `spec` describes on the nominal vessel `model`, for an actuator without
    /// a sway force ([`PathFollowing::for_jet`] sets the water-jet's).
    pub fn from_spec(spec: &PathFollowingSpec, model: Vessel) -> CoreResult<Self> {
        let what = "controller";
        spec.check(what)?;
        let guidance = GuidanceSystem::from_settings(&spec.guidance_settings(), what)?;
        let law_settings = spec.law.normalised("controller.law")?;
        let law = surge_heading::from_settings(&law_settings, "controller.law", &model, None)?;
        Ok(Self {
            guidance,
            law,
            law_settings,
            model,
            jet_x_delta: None,
        })
    }

    /// The controller for a run whose actuator is a water-jet at `x_delta` (`None`: no jet).
    pub fn for_jet(&self, x_delta: Option<f64>) -> CoreResult<Self> {
        if x_delta == self.jet_x_delta {
            return Ok(self.clone());
        }
        let law = surge_heading::from_settings(
            &self.law_settings,
            "controller.law",
            &self.model,
            x_delta,
        )?;
        Ok(Self {
            law,
            jet_x_delta: x_delta,
            ..self.clone()
        })
    }

    /// The water-jet's `x_delta` the command's sway force is for, if any.
    pub fn jet_x_delta(&self) -> Option<f64> {
        self.jet_x_delta
    }

    #[inline(always)]
    fn split(z: &CtrlState) -> ([f64; GUIDANCE_STATES], LawState, usize) {
        (
            [z[0], z[1], z[2]],
            LawState::new(z[3], z[4], 0.0),
            z[LEG] as usize,
        )
    }

    /// The guidance's output and the law's at `m` with states `z`.
    #[inline(always)]
    fn evaluate(
        &self,
        m: &Measurement<'_>,
        z: &CtrlState,
    ) -> (
        crate::guidance::GuidanceOutput,
        [f64; GUIDANCE_STATES],
        SurgeHeadingOutput,
        Option<Vector3<f64>>,
    ) {
        let (g_state, l_state, leg) = Self::split(z);
        let (g, g_dot) = self.guidance.evaluate(leg, &m.eta, &m.nu, &g_state);
        let reference = SurgeHeadingRef {
            u_d: g.point.speed,
            u_d_dot: 0.0,
            psi_d: g.reference.psi,
            r_d: g.reference.r,
            r_d_dot: g.reference.r_dot,
        };
        let (out, forces) = self
            .law
            .control_with_forces(&m.nu, m.eta[2], &reference, &l_state);
        (g, g_dot, out, forces)
    }

    #[inline(always)]
    fn output(&self, g_dot: &[f64; GUIDANCE_STATES], out: &SurgeHeadingOutput) -> ControlOutput {
        let mut state_dot = CtrlState::zeros();
        state_dot[0] = g_dot[0];
        state_dot[1] = g_dot[1];
        state_dot[2] = g_dot[2];
        state_dot[3] = out.state_dot[0];
        state_dot[4] = out.state_dot[1];
        ControlOutput {
            tau: out.tau(self.jet_x_delta),
            state_dot,
            d_hat: Vector3::new(out.d_hat[0], 0.0, out.d_hat[1]),
        }
    }
}

impl Controller for PathFollowing {
    const PATH: bool = true;

    fn has_observer(&self) -> bool {
        self.law.has_observer()
    }

    fn initial_state(&self, m: &Measurement<'_>) -> CtrlState {
        let g = self.guidance.initial_state(m.eta[2]);
        let l = self.law.initial_state(&m.nu);
        let leg = self.guidance.advance(0, &m.eta);
        CtrlState::from_column_slice(&[g[0], g[1], g[2], l[0], l[1], leg as f64])
    }

    #[inline(always)]
    fn control(&self, m: &Measurement<'_>, z: &CtrlState) -> ControlOutput {
        self.control_with_forces(m, z).0
    }

    fn nominal_model(&self) -> Option<&Vessel> {
        Some(&self.model)
    }

    #[inline(always)]
    fn control_with_forces(
        &self,
        m: &Measurement<'_>,
        z: &CtrlState,
    ) -> (ControlOutput, Option<Vector3<f64>>) {
        let (_, g_dot, out, forces) = self.evaluate(m, z);
        (self.output(&g_dot, &out), forces)
    }

    #[inline]
    fn state_dot_applied(&self, out: &ControlOutput, applied: &Vector3<f64>) -> CtrlState {
        let law_out = SurgeHeadingOutput {
            x: out.tau[0],
            n: out.tau[2],
            state_dot: LawState::new(out.state_dot[3], out.state_dot[4], 0.0),
            d_hat: Vector2::new(out.d_hat[0], out.d_hat[2]),
        };
        let dot = self.law.state_dot_applied(&law_out, applied);
        let mut z_dot = out.state_dot;
        z_dot[3] = dot[0];
        z_dot[4] = dot[1];
        z_dot
    }

    #[inline]
    fn discrete_update(&self, m: &Measurement<'_>, z: &mut CtrlState) {
        z[LEG] = self.guidance.advance(z[LEG] as usize, &m.eta) as f64;
    }

    #[inline(always)]
    fn path_record(&self, m: &Measurement<'_>, z: &CtrlState) -> ([f64; 4], RefSample) {
        let (g_state, _, leg) = Self::split(z);
        let (g, _) = self.guidance.evaluate(leg, &m.eta, &m.nu, &g_state);
        let p = &g.point;
        let (c, s) = p.tangent;
        // The closest point: the normal of the path at it is (-sin pi_p, cos pi_p), along
        // which e is measured.
        let reference = RefSample {
            eta: Vector3::new(m.eta[0] + p.e * s, m.eta[1] - p.e * c, g.psi_d),
            eta_dot: Vector3::new(p.speed * c, p.speed * s, g.reference.r),
            eta_ddot: Vector3::zeros(),
        };
        // The along-track distance, once per step (the stages do not need it).
        let along = self.guidance.path.locate(leg, m.eta[0], m.eta[1]).s_total;
        ([p.e, along, z[LEG], g.psi_d], reference)
    }
}

/// The most states a user's law under guidance may have: the guidance takes three of the
/// controller's six, and the leg one.
pub const GUIDED_LAW_STATES: usize = 2;

/// A user's law (`L`, a [`super::callback::CallbackLaw`]) as the surge/heading law under a path
/// follower's guidance: the law sees, as its reference, the path's closest point with the
/// heading reference, `eta_d = (x_p, y_p, psi_ref)`, `eta_d-dot = (U_d cos pi_p, U_d sin pi_p,
/// r_ref)`, `eta_d-ddot = (0, 0, r_ref-dot)` (`U_d` the path's speed; `psi_ref`, `r_ref`,
/// `r_ref-dot` the heading filter's, or `(psi_d, 0, 0)` without one), and returns the whole
/// `tau` (its sway force is the law's: with a water-jet, `-N / x_delta` is what the jet makes).
/// Its states (at most [`GUIDED_LAW_STATES`]) are the controller's `z[3..5]`.
pub struct Guided<'a, L> {
    pub follower: &'a PathFollowing,
    pub law: &'a L,
}

impl<L> Guided<'_, L> {
    fn law_measurement<'r>(
        &self,
        m: &Measurement<'_>,
        z: &CtrlState,
        reference: &'r mut RefSample,
    ) -> (Measurement<'r>, CtrlState, [f64; GUIDANCE_STATES]) {
        let (g_state, _, leg) = PathFollowing::split(z);
        let (g, g_dot) = self
            .follower
            .guidance
            .evaluate(leg, &m.eta, &m.nu, &g_state);
        let p = &g.point;
        let (c, s) = p.tangent;
        *reference = RefSample {
            eta: Vector3::new(m.eta[0] + p.e * s, m.eta[1] - p.e * c, g.reference.psi),
            eta_dot: Vector3::new(p.speed * c, p.speed * s, g.reference.r),
            eta_ddot: Vector3::new(0.0, 0.0, g.reference.r_dot),
        };
        let law_z = CtrlState::from_fn(|i, _| if i < GUIDED_LAW_STATES { z[3 + i] } else { 0.0 });
        (
            Measurement::with_rotation(m.t, m.eta, m.nu, reference, m.rot),
            law_z,
            g_dot,
        )
    }
}

impl<L: Controller> Controller for Guided<'_, L> {
    const PATH: bool = true;

    fn has_observer(&self) -> bool {
        self.law.has_observer()
    }

    fn initial_state(&self, m: &Measurement<'_>) -> CtrlState {
        let g = self.follower.guidance.initial_state(m.eta[2]);
        let leg = self.follower.guidance.advance(0, &m.eta);
        let mut z = CtrlState::from_column_slice(&[g[0], g[1], g[2], 0.0, 0.0, leg as f64]);
        let mut reference = RefSample::default();
        let (lm, _, _) = self.law_measurement(m, &z, &mut reference);
        let law_z = self.law.initial_state(&lm);
        z[3] = law_z[0];
        z[4] = law_z[1];
        z
    }

    #[inline]
    fn control(&self, m: &Measurement<'_>, z: &CtrlState) -> ControlOutput {
        let mut reference = RefSample::default();
        let (lm, law_z, g_dot) = self.law_measurement(m, z, &mut reference);
        let out = self.law.control(&lm, &law_z);
        let mut state_dot = CtrlState::zeros();
        state_dot[0] = g_dot[0];
        state_dot[1] = g_dot[1];
        state_dot[2] = g_dot[2];
        state_dot[3] = out.state_dot[0];
        state_dot[4] = out.state_dot[1];
        ControlOutput {
            tau: out.tau,
            state_dot,
            d_hat: out.d_hat,
        }
    }

    #[inline]
    fn state_dot_applied(&self, out: &ControlOutput, applied: &Vector3<f64>) -> CtrlState {
        let inner = ControlOutput {
            tau: out.tau,
            state_dot: CtrlState::from_fn(|i, _| {
                if i < GUIDED_LAW_STATES {
                    out.state_dot[3 + i]
                } else {
                    0.0
                }
            }),
            d_hat: out.d_hat,
        };
        let dot = self.law.state_dot_applied(&inner, applied);
        let mut z_dot = out.state_dot;
        z_dot[3] = dot[0];
        z_dot[4] = dot[1];
        z_dot
    }

    #[inline]
    fn discrete_update(&self, m: &Measurement<'_>, z: &mut CtrlState) {
        self.follower.discrete_update(m, z);
    }

    #[inline(always)]
    fn path_record(&self, m: &Measurement<'_>, z: &CtrlState) -> ([f64; 4], RefSample) {
        self.follower.path_record(m, z)
    }
}

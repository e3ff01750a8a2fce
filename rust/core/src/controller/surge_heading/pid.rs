//! The PID heading autopilot with a PI surge-speed loop (Fossen 2021, "Handbook of Marine Craft
//! Hydrodynamics and Motion Control", 2nd ed., sec. 15.3 (PID pole placement) and ch. 16
//! (autopilots and speed control)):
//!
//! ```text
//! e_u   = u - u_d,   e_psi = wrap(psi - psi_d) in (-pi, pi],   e_r = r - r_d
//! X     = X_ff - kp_u e_u - ki_u z_u,                     z_u-dot   = e_u
//! N     = N_ff - (kp_psi e_psi + kd_psi e_r + ki_psi z_psi), z_psi-dot = e_psi
//! X_ff  = m11 u_d-dot + d11(nu_d) u_d,   N_ff = m33 r_d-dot + d33(nu_d) r_d
//! nu_d  = (u_d, 0, r_d)
//! ```
//! Signs (NED, `psi` clockwise from north, `N > 0` clockwise): a heading clockwise of the
//! desired one, `e_psi > 0`, gives `N < 0`; a speed above the desired one, `X` below `X_ff`.
//!
//! The feed-forward (`feedforward = true`, the default) is the nominal model's surge damping
//! `D(nu_d) nu_d` at the desired speed and the rigid-body-plus-added inertia times the desired
//! accelerations, so that the integrals are left only the disturbances, the Coriolis terms
//! and the model error; `false` leaves the loops pure PI / PID.
//!
//! States: `(z_u, z_psi, 0)`, starting at 0 (two of the three).
//!
//! # Defaults (CyberShip II at 0.5 to 1 m/s)
//! - surge: `m11 = m - X_u-dot = 25.8`; the slope of `d11(u) u` at 0.75 m/s is
//!   `-X_u - 2 X_|u|u 0.75 - 3 X_uuu 0.75^2 = 12.6`. Fossen's pole placement for a PI loop on a
//!   first-order plant, `w_n = 0.5 rad/s`, `zeta = 1`: `ki_u = m11 w_n^2 = 6.45`,
//!   `kp_u = 2 zeta w_n m11 - 12.6 = 13.2` (closed-loop roots `-0.51`, `-0.49`).
//! - heading: the rule `kp = m33 w_n^2`, `kd = 2 zeta w_n m33 - d33` on the yaw row alone
//!   (`m33 = 2.76`, `d33 = -N_r = 1.9`: `kp = 2.76`, `kd = 3.62` at `w_n = 1`) does not hold
//!   here: the jet's sway force `-N / x_delta` and the Munk moment `(m22 - m11) u v` couple
//!   sway into yaw, and the linearised sway-yaw subsystem at `v = r = 0` is open-loop unstable
//!   (eigenvalues `+0.65`, `-1.29` at 0.5 m/s; `+1.39`, `-2.03` at 1 m/s). With those gains
//!   the linearised loop is unstable at 1 m/s (`0.31 +- 0.35i`) and the nonlinear one settles
//!   into a limit cycle of about 0.75 rad amplitude. Placed on the linearised sway-yaw
//!   subsystem with the jet (states `v, r, psi, z_psi`): `kp_psi = 10`, `kd_psi = 12`,
//!   `ki_psi = 1`
//!   (`ki = kp w / 10`, `w = 1`) give the eigenvalues `-4.43`, `-0.37 +- 0.22i`, `-0.091` at
//!   0.5 m/s and `-4.77`, `-0.20 +- 0.54i`, `-0.088` at 1 m/s (damping ratio of the pair 0.85 and
//!   0.35). A 0.5 rad step asks at most 4.8 N m, within a 20 N jet's
//!   `x_delta T sin(30 deg) = 6.7 N m`.

use super::{non_negative, LawState, SurgeHeadingLaw, SurgeHeadingOutput, SurgeHeadingRef};
use crate::error::{positive, CoreResult};
use crate::kinematics::wrap_turns;
use crate::schema::Setting;
use crate::vessel::Vessel;
use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// The PID autopilot's settings (the schema's one definition of their names, defaults and
/// checks). Defaults: sized for CyberShip II (module doc).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SurgeHeadingPidSpec {
    /// Proportional gain on `e_u` (N s/m), `> 0`.
    pub kp_u: f64,
    /// Integral gain on `e_u` (N/m), `>= 0`.
    pub ki_u: f64,
    /// Proportional gain on `e_psi` (N m/rad), `> 0`.
    pub kp_psi: f64,
    /// Derivative gain on `e_r` (N m s/rad), `>= 0`.
    pub kd_psi: f64,
    /// Integral gain on `e_psi` (N m/(rad s)), `>= 0`.
    pub ki_psi: f64,
    /// Whether to add the model feed-forward `X_ff`, `N_ff`.
    pub feedforward: bool,
}

impl Default for SurgeHeadingPidSpec {
    fn default() -> Self {
        Self {
            kp_u: 13.2,
            ki_u: 6.45,
            kp_psi: 10.0,
            kd_psi: 12.0,
            ki_psi: 1.0,
            feedforward: true,
        }
    }
}

impl Setting for SurgeHeadingPidSpec {
    /// The proportional gains `> 0`, the others `>= 0`, all finite.
    fn check(&self, what: &str) -> CoreResult<()> {
        positive(format_args!("{what}.kp_u"), self.kp_u)?;
        non_negative(format_args!("{what}.ki_u"), self.ki_u)?;
        positive(format_args!("{what}.kp_psi"), self.kp_psi)?;
        non_negative(format_args!("{what}.kd_psi"), self.kd_psi)?;
        non_negative(format_args!("{what}.ki_psi"), self.ki_psi)?;
        Ok(())
    }
}

/// The PID autopilot with its gains and, with feed-forward, the nominal model.
#[derive(Debug, Clone, PartialEq)]
pub struct SurgeHeadingPid {
    pub kp_u: f64,
    pub ki_u: f64,
    pub kp_psi: f64,
    pub kd_psi: f64,
    pub ki_psi: f64,
    /// The model of the feed-forward, `None` without.
    pub feedforward: Option<Vessel>,
}

impl SurgeHeadingPid {
    /// The law with the settings `spec` (checked by [`Setting::check`]) on the nominal `model`.
    pub fn from_spec(spec: &SurgeHeadingPidSpec, model: &Vessel) -> Self {
        Self {
            kp_u: spec.kp_u,
            ki_u: spec.ki_u,
            kp_psi: spec.kp_psi,
            kd_psi: spec.kd_psi,
            ki_psi: spec.ki_psi,
            feedforward: spec.feedforward.then(|| model.clone()),
        }
    }

    /// `(X_ff, N_ff)` of the module doc (zero without feed-forward).
    #[inline(always)]
    pub fn feedforward(&self, r: &SurgeHeadingRef) -> (f64, f64) {
        match &self.feedforward {
            None => (0.0, 0.0),
            Some(model) => {
                let d = model.damping_forces(&Vector3::new(r.u_d, 0.0, r.r_d));
                (
                    model.mass[(0, 0)] * r.u_d_dot + d[0],
                    model.mass[(2, 2)] * r.r_d_dot + d[2],
                )
            }
        }
    }
}

impl SurgeHeadingLaw for SurgeHeadingPid {
    fn states(&self) -> usize {
        2
    }

    fn has_observer(&self) -> bool {
        false
    }

    fn initial_state(&self, _nu: &Vector3<f64>) -> LawState {
        LawState::zeros()
    }

    #[inline(always)]
    fn control(
        &self,
        nu: &Vector3<f64>,
        psi: f64,
        r: &SurgeHeadingRef,
        state: &LawState,
    ) -> SurgeHeadingOutput {
        let e_u = nu[0] - r.u_d;
        let e_psi = wrap_turns(psi - r.psi_d);
        let e_r = nu[2] - r.r_d;
        let (x_ff, n_ff) = self.feedforward(r);
        let x = x_ff - self.kp_u * e_u - self.ki_u * state[0];
        let n = n_ff - (self.kp_psi * e_psi + self.kd_psi * e_r + self.ki_psi * state[1]);
        SurgeHeadingOutput {
            x,
            n,
            state_dot: LawState::new(e_u, e_psi, 0.0),
            d_hat: Vector2::zeros(),
        }
    }
}

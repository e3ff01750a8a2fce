//! The paper's DOB-SMC (15)-(18) with the observer (19)-(21), restricted to the two actuated
//! degrees of freedom, surge and yaw (derivation in `docs/surge_heading.md`).
//!
//! # The actuated rows
//! The plant (3), `M nu-dot + C(nu) nu + D(nu) nu = tau + d`, with `f(nu) = (C + D) nu` and
//! the jet's `tau = (X, Y, N)`, `Y = y N` (`y = -1 / x_delta` for a water-jet, 0 without). M has
//! `m12 = m13 = 0`, so surge is one row; sway and yaw are coupled by `m23`, `m32`. Solving (3)
//! for `r-dot` with the rows of `M^-1` and dividing by `(M^-1)_33 = m22 / det` (the sway
//! acceleration, unactuated, eliminated):
//!
//! ```text
//! m11 u-dot = X + d_X - f_u,                            f_u = f_1
//! m_r r-dot = N_e + d_N - f_N,                          f_N = f_3 - mu f_2
//! m_r = 1 / (M^-1)_33 = m33 - m23 m32 / m22,            mu  = m32 / m22 = -(M^-1)_32 / (M^-1)_33
//! N_e = N - mu Y = k_N N,  k_N = 1 - mu y,             d_N = d_3 - mu d_2
//! ```
//! exact for any `v` (measured). `d_N` is the yaw moment disturbance plus the moment the sway
//! disturbance makes through the added-mass coupling; for `d_2 = 0` it is `d_3`.
//!
//! # The law, (15)-(18) on `nu_a = (u, r)`
//! ```text
//! s_u   = u - u_d                                   (first order, speed)
//! s_psi = e_r + k e_psi,  e_psi = wrap(psi - psi_d),  e_r = r - r_d   (second order)
//! sat_i = clamp(s_i / Delta_i, -1, 1)                                      (18)
//! X     = m11 u_d-dot + f_u - d-hat_X - eps_u sat_u
//! N_e   = m_r (r_d-dot - k e_r) + f_N - d-hat_N - eps_psi sat_psi,   N = N_e / k_N
//! ```
//! so that `m11 s_u-dot = -eps_u sat_u + d-tilde_X` and
//! `m_r s_psi-dot = -eps_psi sat_psi + d-tilde_N`, the 2-DOF form of (35) (the `C s` term of
//! (17) is not needed: `f` is cancelled whole).
//!
//! # The observer, (19)-(21) on the two rows
//! ```text
//! Z-dot = L (f_a - tau_a) - L d-hat,   d-hat = Z + P,   L = H^-1 M_a^-1,   P = H^-1 nu_a
//! M_a = diag(m11, m_r),  H = diag(h_u, h_psi),  f_a = (f_u, f_N),  tau_a = (X, N - mu Y)
//! ```
//! With the plant's rows above, `d-hat-dot = L (d_a - d-hat)`: for a constant `d_a`,
//! `d-tilde(t) = exp(-L t) d-tilde(0)`, rates `1 / (h_u m11)` and `1 / (h_psi m_r)` (25).
//! `tau_a` is what the plant got: [`SurgeHeadingLaw::state_dot_applied`].
//!
//! States: `(Z_X, Z_N, 0)`; `Z(0) = d-hat(0) - H^-1 nu_a(0)`.
//!
//! # Defaults (CyberShip II, `m11 = 25.8`, `m_r = 2.7245`)
//! Inside the boundary layers the surfaces decay at `eps / (Delta m)`: surge
//! `5 / (0.2 * 25.8) = 0.97 /s`, heading `2 / (0.4 * 2.7245) = 1.84 /s`, and on the surface
//! `e_psi` at `k = 1 /s`. The observer: `1 / (0.04 * 25.8) = 0.97 /s` and
//! `1 / (0.2 * 2.7245) = 1.84 /s`, as fast as the loops. `eps_u = 5 N` and `eps_psi = 2 N m`
//! bound the estimation errors the reaching condition covers, and the force asked
//! (within a 20 N jet's 6.7 N m).

use super::{
    check_jet, sway_per_yaw, LawState, SurgeHeadingLaw, SurgeHeadingOutput, SurgeHeadingRef,
};
use crate::error::{finite, positive, CoreError, CoreResult};
use crate::kinematics::wrap_turns;
use crate::schema::Setting;
use crate::vessel::Vessel;
use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// The 2-DOF DOB-SMC's settings (the schema's one definition of their names, defaults and
/// checks). Defaults: sized for CyberShip II (module doc).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SurgeHeadingDobSmcSpec {
    /// `k` of the heading surface `s_psi = e_r + k e_psi` (1/s; the paper's K of (15) on the
    /// heading), `> 0`.
    pub k: f64,
    /// Switching gain of the speed surface (N), `> 0`.
    pub epsilon_u: f64,
    /// Switching gain of the heading surface (N m), `> 0`.
    pub epsilon_psi: f64,
    /// Boundary layer of (18) on `s_u` (m/s), `> 0`.
    pub delta_u: f64,
    /// Boundary layer of (18) on `s_psi` (rad/s), `> 0`.
    pub delta_psi: f64,
    /// Surge entry of the observer gain `H = diag(h_u, h_psi)` (the estimate's rate is
    /// `1 / (h_u m11)`), `> 0`.
    pub h_u: f64,
    /// Yaw entry of `H` (rate `1 / (h_psi m_r)`), `> 0`.
    pub h_psi: f64,
    /// `d-hat_X(0)` (N).
    pub d_hat0_u: f64,
    /// `d-hat_N(0)` (N m).
    pub d_hat0_psi: f64,
}

impl Default for SurgeHeadingDobSmcSpec {
    fn default() -> Self {
        Self {
            k: 1.0,
            epsilon_u: 5.0,
            epsilon_psi: 2.0,
            delta_u: 0.2,
            delta_psi: 0.4,
            h_u: 0.04,
            h_psi: 0.2,
            d_hat0_u: 0.0,
            d_hat0_psi: 0.0,
        }
    }
}

impl Setting for SurgeHeadingDobSmcSpec {
    /// Every gain finite and `> 0`; the initial estimates finite.
    fn check(&self, what: &str) -> CoreResult<()> {
        positive(format_args!("{what}.k"), self.k)?;
        positive(format_args!("{what}.epsilon_u"), self.epsilon_u)?;
        positive(format_args!("{what}.epsilon_psi"), self.epsilon_psi)?;
        positive(format_args!("{what}.delta_u"), self.delta_u)?;
        positive(format_args!("{what}.delta_psi"), self.delta_psi)?;
        positive(format_args!("{what}.h_u"), self.h_u)?;
        positive(format_args!("{what}.h_psi"), self.h_psi)?;
        finite(format_args!("{what}.d_hat0_u"), self.d_hat0_u)?;
        finite(format_args!("{what}.d_hat0_psi"), self.d_hat0_psi)?;
        Ok(())
    }
}

/// The 2-DOF DOB-SMC on its nominal model.
#[derive(Debug, Clone, PartialEq)]
pub struct SurgeHeadingDobSmc {
    /// The model the law and the observer are built on (may differ from the plant).
    pub model: Vessel,
    pub spec: SurgeHeadingDobSmcSpec,
    /// `m11`.
    pub m11: f64,
    /// `m_r = 1 / (M^-1)_33`, yaw's inertia with the sway acceleration eliminated.
    pub m_r: f64,
    /// `mu = m32 / m22`.
    pub mu: f64,
    /// `y = Y / N` of the actuator.
    pub y: f64,
    /// `k_N = 1 - mu y`, `N_e = k_N N`.
    pub k_n: f64,
    /// `L = diag(1 / (h_u m11), 1 / (h_psi m_r))`.
    pub l: Vector2<f64>,
}

impl SurgeHeadingDobSmc {
    /// The law with the settings `spec` (checked by [`Setting::check`]) on `model`, with the
    /// actuator's sway `jet_x_delta` (module doc of [`super`]). Refuses a jet whose sway
    /// cancels its yaw moment in `r-dot` (`k_N <= 0`).
    pub fn from_spec(
        spec: &SurgeHeadingDobSmcSpec,
        model: Vessel,
        jet_x_delta: Option<f64>,
    ) -> CoreResult<Self> {
        spec.check("controller")?;
        check_jet(jet_x_delta)?;
        let (m11, m22, m32) = (model.mass[(0, 0)], model.mass[(1, 1)], model.mass[(2, 1)]);
        let m_r = 1.0 / model.mass_inv[(2, 2)];
        let mu = m32 / m22;
        let y = sway_per_yaw(jet_x_delta);
        let k_n = 1.0 - mu * y;
        if !(k_n.is_finite() && k_n > 1e-9) {
            return Err(CoreError::Setting {
                name: "actuator.x_delta".into(),
                detail: format!(
                    "the jet's yaw moment N and its sway force -N / x_delta cancel in the yaw \
                     acceleration: 1 + m32 / (m22 x_delta) must be > 0, got {}",
                    crate::numfmt::py_float(k_n)
                ),
            });
        }
        let l = Vector2::new(1.0 / (spec.h_u * m11), 1.0 / (spec.h_psi * m_r));
        Ok(Self {
            model,
            spec: spec.clone(),
            m11,
            m_r,
            mu,
            y,
            k_n,
            l,
        })
    }

    /// The actuated rows' `f_a = (f_u, f_N)` of `f = (C(nu) + D(nu)) nu`.
    #[inline]
    pub fn rows(&self, f: &Vector3<f64>) -> Vector2<f64> {
        Vector2::new(f[0], f[2] - self.mu * f[1])
    }

    /// `tau_a = (X, N - mu Y)` of a body force.
    #[inline]
    pub fn actuated(&self, tau: &Vector3<f64>) -> Vector2<f64> {
        Vector2::new(tau[0], tau[2] - self.mu * tau[1])
    }

    /// `d-hat = Z + H^-1 nu_a`.
    #[inline]
    pub fn estimate(&self, nu: &Vector3<f64>, z: &LawState) -> Vector2<f64> {
        Vector2::new(z[0] + nu[0] / self.spec.h_u, z[1] + nu[2] / self.spec.h_psi)
    }

    /// The sliding variables `(s_u, s_psi)`.
    #[inline(always)]
    pub fn surfaces(&self, nu: &Vector3<f64>, psi: f64, r: &SurgeHeadingRef) -> Vector2<f64> {
        let e_psi = wrap_turns(psi - r.psi_d);
        Vector2::new(nu[0] - r.u_d, (nu[2] - r.r_d) + self.spec.k * e_psi)
    }
}

impl SurgeHeadingLaw for SurgeHeadingDobSmc {
    fn states(&self) -> usize {
        2
    }

    fn has_observer(&self) -> bool {
        true
    }

    fn initial_state(&self, nu: &Vector3<f64>) -> LawState {
        LawState::new(
            self.spec.d_hat0_u - nu[0] / self.spec.h_u,
            self.spec.d_hat0_psi - nu[2] / self.spec.h_psi,
            0.0,
        )
    }

    #[inline]
    fn control(
        &self,
        nu: &Vector3<f64>,
        psi: f64,
        r: &SurgeHeadingRef,
        state: &LawState,
    ) -> SurgeHeadingOutput {
        self.control_with_forces(nu, psi, r, state).0
    }

    /// The law and the model's `(C + D) nu` it used.
    #[inline(always)]
    fn control_with_forces(
        &self,
        nu: &Vector3<f64>,
        psi: f64,
        r: &SurgeHeadingRef,
        state: &LawState,
    ) -> (SurgeHeadingOutput, Option<Vector3<f64>>) {
        let sp = &self.spec;
        let cd_nu = self.model.velocity_forces(nu);
        let f = self.rows(&cd_nu);
        let d_hat = self.estimate(nu, state);
        let s = self.surfaces(nu, psi, r);
        let sat_u = (s[0] / sp.delta_u).clamp(-1.0, 1.0);
        let sat_psi = (s[1] / sp.delta_psi).clamp(-1.0, 1.0);
        let e_r = nu[2] - r.r_d;
        let x = self.m11 * r.u_d_dot + f[0] - d_hat[0] - sp.epsilon_u * sat_u;
        let n_e = self.m_r * (r.r_d_dot - sp.k * e_r) + f[1] - d_hat[1] - sp.epsilon_psi * sat_psi;
        let z_dot = self.l.component_mul(&(f - Vector2::new(x, n_e) - d_hat));
        let out = SurgeHeadingOutput {
            x,
            n: n_e / self.k_n,
            state_dot: LawState::new(z_dot[0], z_dot[1], 0.0),
            d_hat,
        };
        (out, Some(cd_nu))
    }

    /// `Z-dot` is linear in `tau_a`: `Z-dot(applied) = Z-dot + L (tau_a - tau_a(applied))`,
    /// with the commanded `tau_a = (X, k_N N)`.
    #[inline]
    fn state_dot_applied(&self, out: &SurgeHeadingOutput, applied: &Vector3<f64>) -> LawState {
        let dz = self
            .l
            .component_mul(&(Vector2::new(out.x, self.k_n * out.n) - self.actuated(applied)));
        LawState::new(out.state_dot[0] + dz[0], out.state_dot[1] + dz[1], 0.0)
    }
}

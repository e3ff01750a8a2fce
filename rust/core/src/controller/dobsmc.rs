//! C3: the disturbance-observer-based sliding-mode controller (15)-(18) with the observer (19)-(21).
//!
//! ```text
//! e   = eta - eta_d   (heading wrapped),   e-dot = R(psi) nu - eta_d-dot
//! s   = K e + e-dot                                                          (15)
//! tau = M R^T ( K eta_d-dot + eta_d-ddot - R-dot nu - eps M^-1 sat(s) - M^-1 C s )
//!       - M R^T K R nu + (C + D) nu - d-hat                                  (17)
//! sat(s)_i = clamp(s_i / Delta, -1, 1)                                       (18)
//! ```
//! The paper prints `- (M K - C - D) nu` in (17). With it, `s-dot` of (16) keeps a residual
//! `(K R - R K) nu`, which vanishes only for `K = k I`; `M R^T K R` in place of `M K` removes it.
//! Likewise the printed `eps M^-1 sat(s)` gives `M s-dot = -M eps M^-1 sat(s) + ...`, which is the
//! `-eps sat(s)` of (35) only for `eps = e I`; [`LawForm::Exact`] writes `M^-1 eps sat(s)`. With
//! both, (35) `M s-dot = -eps sat(s) - C s + M R M^-1 d-tilde` holds exactly for any diagonal
//! `K` and `eps`. [`LawForm::Printed`] keeps the printed form; the two agree for the paper's
//! `K = 10 I`, `eps = 100 I`.
//!
//! Defaults the paper leaves open: boundary layer `Delta = 0.1` and `d-hat(0) = 0`, that is
//! `Z(0) = -H^-1 nu(0)`.

use super::{ControlOutput, Controller, CtrlState, Measurement};
use crate::error::{all_finite, positive, CoreError, CoreResult};
use crate::kinematics::{pose_error, rotation_dot_times, Rotation};
use crate::observer::DisturbanceObserver;
use crate::schema::{py_float, Diag3, Gain3, Setting};
use crate::vessel::Vessel;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Which form of the control law (17) to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LawForm {
    /// `M R^T K R nu` and `M^-1 eps sat(s)`: (35) exact for any diagonal `K`, `eps` (default).
    Exact,
    /// `M K nu` and `eps M^-1 sat(s)`, as printed; equal to `Exact` when `K`, `eps` are scalar.
    Printed,
}

crate::named::named_choices!(LawForm, "controller.form", "exact" => Exact, "printed" => Printed);

/// The paper's observer gain `H = 0.1309 I`: Matlab's `feasp` answer to the LMI (31) with
/// `gamma = 0.1 I` (the one place the number is written; Python reads it from the core).
pub const H_PAPER: f64 = 0.1309;

/// C3's settings, as the Python class `usvcore.DobSmc` and the scenario files give them: the
/// schema's one definition of their names, defaults (the paper's) and checks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DobSmcSpec {
    /// Diagonal of `K` in the sliding surface (15). Paper: 10.
    pub k: Diag3,
    /// Diagonal of `eps` in (17). Paper: 100.
    pub epsilon: Diag3,
    /// The observer gain `H` of (20)-(21). Paper: [`H_PAPER`] `I`.
    pub h: Gain3,
    /// The boundary layer `Delta` of (18), `> 0`. Not in the paper; 0.1.
    pub delta: f64,
    /// The estimate the observer starts from, `d-hat(0)`. Not in the paper; 0.
    pub d_hat0: Diag3,
    /// Which form of (17) to evaluate.
    pub form: LawForm,
}

impl Default for DobSmcSpec {
    fn default() -> Self {
        Self {
            k: Diag3::repeat(10.0),
            epsilon: Diag3::repeat(100.0),
            h: Gain3(Matrix3::identity() * H_PAPER),
            delta: 0.1,
            d_hat0: Diag3::repeat(0.0),
            form: LawForm::Exact,
        }
    }
}

/// A matrix's rows as Python prints a nested list.
fn rows(m: &Matrix3<f64>) -> String {
    let row = |i: usize| {
        format!(
            "[{}, {}, {}]",
            py_float(m[(i, 0)]),
            py_float(m[(i, 1)]),
            py_float(m[(i, 2)])
        )
    };
    format!("[{}, {}, {}]", row(0), row(1), row(2))
}

impl Setting for DobSmcSpec {
    /// `Delta > 0`; `H` invertible and not ill-conditioned: its singular values are nonzero and
    /// their ratio at most `1e12`, so that the observer's `H^-1` of (20)-(21) is accurate.
    fn check(&self, what: &str) -> CoreResult<()> {
        positive(format_args!("{what}.delta"), self.delta)?;
        let h = self.h.0;
        let mut sv: Vec<f64> = h
            .svd(false, false)
            .singular_values
            .iter()
            .copied()
            .collect();
        sv.sort_by(|a, b| b.total_cmp(a));
        let values = format!(
            "[{}]",
            sv.iter()
                .map(|&x| py_float(x))
                .collect::<Vec<_>>()
                .join(", ")
        );
        if sv[2] <= 0.0 {
            return Err(CoreError::SingularObserverGain {
                name: format!("{what}.h"),
                singular_values: values,
                h: rows(&h),
            });
        }
        if sv[2] <= 1e-12 * sv[0] {
            return Err(CoreError::IllConditionedObserverGain {
                name: format!("{what}.h"),
                condition: sv[0] / sv[2],
                singular_values: values,
                h: rows(&h),
            });
        }
        Ok(())
    }
}

/// C3 with its nominal model, gains and observer.
#[derive(Debug, Clone, PartialEq)]
pub struct DobSmc {
    /// The model the controller and observer are built on (may differ from the plant).
    pub model: Vessel,
    /// Diagonal of `K` in (15).
    pub k: Vector3<f64>,
    /// Diagonal of `eps` in (17).
    pub eps: Vector3<f64>,
    /// Boundary-layer width `Delta` of (18).
    pub delta: f64,
    pub observer: DisturbanceObserver,
    pub form: LawForm,
}

impl DobSmc {
    /// Build and validate.
    pub fn new(
        model: Vessel,
        k: Vector3<f64>,
        eps: Vector3<f64>,
        delta: f64,
        h: Matrix3<f64>,
        d_hat0: Vector3<f64>,
        form: LawForm,
    ) -> CoreResult<Self> {
        all_finite("controller.k", k.as_slice())?;
        all_finite("controller.epsilon", eps.as_slice())?;
        positive("controller.delta", delta)?;
        let observer = DisturbanceObserver::new(&model, h, d_hat0)?;
        Ok(Self {
            model,
            k,
            eps,
            delta,
            observer,
            form,
        })
    }

    /// C3 with the settings `spec` (checked by [`Setting::check`]) on `model`.
    pub fn from_spec(spec: &DobSmcSpec, model: Vessel) -> CoreResult<Self> {
        Self::new(
            model,
            spec.k.0,
            spec.epsilon.0,
            spec.delta,
            spec.h.0,
            spec.d_hat0.0,
            spec.form,
        )
    }

    /// The paper's C3 on `model`: [`DobSmcSpec::default`] (`K = diag(10)`, `eps = diag(100)`,
    /// `H = H_PAPER I`, `Delta = 0.1`, `d-hat(0) = 0`).
    pub fn paper(model: Vessel) -> CoreResult<Self> {
        Self::from_spec(&DobSmcSpec::default(), model)
    }

    /// Sliding variable (15): `s = K e + e-dot`, `e-dot = R(psi) nu - eta_d-dot`.
    #[inline]
    pub fn sliding_surface(&self, m: &Measurement<'_>, rot: &Rotation) -> Vector3<f64> {
        let e = pose_error(&m.eta, &m.reference.eta);
        let e_dot = rot.apply(&m.nu) - m.reference.eta_dot;
        self.k.component_mul(&e) + e_dot
    }

    /// Saturation (18), element-wise with boundary layer `Delta`: `s_i` times `1 / Delta`
    /// (within an ulp of `s_i / Delta`; the reciprocal does not wait for `s`, where a division
    /// would add its latency to every RK4 stage).
    #[inline]
    pub fn sat(&self, s: &Vector3<f64>) -> Vector3<f64> {
        let inv_delta = 1.0 / self.delta;
        s.map(|si| (si * inv_delta).clamp(-1.0, 1.0))
    }
}

impl Controller for DobSmc {
    fn has_observer(&self) -> bool {
        true
    }

    fn initial_state(&self, m: &Measurement<'_>) -> CtrlState {
        let mut z = CtrlState::zeros();
        z.fixed_rows_mut::<3>(0)
            .copy_from(&self.observer.initial_z(&m.nu));
        z
    }

    #[inline(always)]
    fn control(&self, m: &Measurement<'_>, state: &CtrlState) -> ControlOutput {
        self.control_with_forces(m, state).0
    }

    fn nominal_model(&self) -> Option<&Vessel> {
        Some(&self.model)
    }

    /// (17) and (19); the model's `(C + D) nu` that both use is handed back.
    #[inline(always)] // one call site per loop: inside the stage evaluation
    fn control_with_forces(
        &self,
        m: &Measurement<'_>,
        state: &CtrlState,
    ) -> (ControlOutput, Option<Vector3<f64>>) {
        let model = &self.model;
        let (nu, r) = (m.nu, m.reference);
        let rot = m.rot;
        let r_nu = rot.apply(&nu); // eta-dot (1)
        let s = self.sliding_surface(m, &rot);
        let sat = self.sat(&s);
        let cd_nu = model.velocity_forces(&nu);
        let c_s = model.coriolis_times(&nu, &s);
        let z = Vector3::new(state[0], state[1], state[2]);
        let d_hat = self.observer.estimate(&z, &nu);

        // The K and eps terms of (17) in the chosen form, and M^-1 C s.
        let (k_term, m_inv_terms) = match self.form {
            LawForm::Exact => (
                self.k.component_mul(&r_nu),
                model.mass_inv_times(&(self.eps.component_mul(&sat) + c_s)),
            ),
            LawForm::Printed => (
                rot.apply(&self.k.component_mul(&nu)),
                self.eps.component_mul(&model.mass_inv_times(&sat)) + model.mass_inv_times(&c_s),
            ),
        };
        // tau = M R^T (K eta_d-dot + eta_d-ddot - R-dot nu - eps-term - M^-1 C s - K-term) + (C + D) nu - d-hat
        let inner = self.k.component_mul(&r.eta_dot) + r.eta_ddot
            - rotation_dot_times(&r_nu, nu[2])
            - m_inv_terms
            - k_term;
        let tau = model.mass_times(&rot.apply_transpose(&inner)) + cd_nu - d_hat;

        let mut state_dot = CtrlState::zeros();
        state_dot
            .fixed_rows_mut::<3>(0)
            .copy_from(&self.observer.z_dot(&cd_nu, &tau, &d_hat));
        let out = ControlOutput {
            tau,
            state_dot,
            d_hat,
        };
        (out, Some(cd_nu))
    }

    /// The observer (19) is driven by the force the plant actually received: `Z-dot` is linear
    /// in `tau`, so `Z-dot(applied) = Z-dot(tau) + L (tau - applied)`.
    #[inline]
    fn state_dot_applied(&self, out: &ControlOutput, applied: &Vector3<f64>) -> CtrlState {
        let mut state_dot = out.state_dot;
        let dz = self.observer.l * (out.tau - applied);
        for i in 0..3 {
            state_dot[i] += dz[i];
        }
        state_dot
    }
}

//! C1: an adaptive dynamic-surface controller on an identified linear model. **A
//! reconstruction**: the paper compares against the controller of Shin, Kwak and Lee (IEEE/ASME
//! Trans. Mechatronics 22(3), 2017, its reference [11]) with `k_v = 100`, `k_c1 = 1`, `k_c2 = 1`,
//! `d_w = 0.1`, `tau = 0.1`, `gamma_u = gamma_beta = gamma_r = 0.01`, but that law is not public
//! in a form that fits the paper's fully actuated tracking problem. This module implements the
//! reconstruction fixed by usvcore's issue 4, built from the same ingredients (virtual control,
//! dynamic surface, adaptive term, robust term):
//!
//! ```text
//! model, per axis i in (surge, sway, yaw):  nu_i-dot = -a_i nu_i + b_i tau_i + w_i
//! z1      = eta - eta_d                          (heading wrapped)
//! alpha   = R(psi)^T (eta_d-dot - k_c1 z1)        virtual body velocity
//! tau_f alpha_f-dot + alpha_f = alpha,            alpha_f(0) = alpha(0)   (dynamic surface)
//! z2      = nu - alpha_f
//! tau_i   = (alpha_f,i-dot + a-hat_i nu_i - k_v z2_i - k_c2 (R^T z1)_i - d_w tanh(z2_i / 0.1)) / b_i
//! a-hat_i-dot = -gamma_i nu_i z2_i,               a-hat_i(0) = a_i
//! ```
//! `w_i` is everything the per-axis model leaves out: the coupling through `M`, `C(nu)` and `D`,
//! and the disturbance `d`. `a_i`, `b_i` come from identification (Python,
//! `usvcore.identify`); the controller does not use a [`crate::vessel::Vessel`].
//! Internal states (6): `[alpha_f (3), a-hat (3)]`.
//!
//! # Lyapunov argument
//! Let `y = alpha_f - alpha` (filter error) and `a-tilde_i = a-hat_i - a_i`. From (1),
//! `z1-dot = R nu - eta_d-dot = R z2 + R y - k_c1 z1` (the wrap does not change the
//! derivative). With the law above, `z2_i-dot = a-tilde_i nu_i - k_v z2_i - k_c2 (R^T z1)_i
//! - d_w tanh(z2_i / 0.1) + w_i`, and `y-dot = -y / tau_f - alpha-dot`. Take
//!
//! ```text
//! V = k_c2/2 |z1|^2 + 1/2 |z2|^2 + sum_i a-tilde_i^2 / (2 gamma_i) + 1/2 |y|^2 .
//! ```
//! The cross terms `k_c2 z1^T R z2` and `-k_c2 z2^T R^T z1` cancel, and the adaptation law makes
//! `sum_i a-tilde_i nu_i z2_i` cancel against `sum_i a-tilde_i a-hat_i-dot / gamma_i`, so
//!
//! ```text
//! V-dot = -k_c1 k_c2 |z1|^2 - k_v |z2|^2 - |y|^2 / tau_f + k_c2 z1^T R y - y^T alpha-dot
//!         + sum_i z2_i (w_i - d_w tanh(z2_i / 0.1)).
//! ```
//! Young's inequality bounds `k_c2 z1^T R y <= k_c1 k_c2/2 |z1|^2 + k_c2/(2 k_c1) |y|^2`, and
//! `z2_i w_i - d_w z2_i tanh(z2_i / e) <= 0.2785 e d_w` when `|w_i| <= d_w` (Polycarpou's bound).
//! `alpha-dot` is a continuous function of `(z1, z2, y)` and the reference; along the straight
//! and circular segments of SET1/SET2 it vanishes at zero error (the body-frame reference
//! velocity is constant there), so on a compact set `|alpha-dot| <= L (|z1| + |z2| + |y|)`. For
//! `1/tau_f` large against `L` and `k_c2 / k_c1`, `V-dot <= -c (|z1|^2 + |z2|^2 + |y|^2) +
//! 0.84 e d_w`: the errors are uniformly ultimately bounded and `a-hat` stays bounded.
//!
//! With no disturbance and the exact parameters of a plant that has no coupling at the
//! reference, `w` vanishes at zero error and the last term is `O(|z2|^2)`, so locally
//! `V-dot <= -c (|z1|^2 + |z2|^2 + |y|^2) <= 0`: `V` is bounded, the errors are square
//! integrable with bounded derivatives, and by Barbalat's lemma `z1, z2, y -> 0`. Without
//! adaptation (`gamma = 0`) the bound holds with `V` itself and the convergence is exponential.
//! With adaptation, `a-tilde` need not vanish: it leaves a slowly decaying residual
//! `z2 ~ a-tilde nu / (k_v + k_c2 / k_c1)` (rate about `gamma u^2 / k_v`). The test
//! `converges_on_a_line_with_exact_parameters` below checks both. With coupling or a
//! disturbance, the bound is only as good as `k_v` against `|w|`: the ultimate `|z2|` is about
//! `|w| / k_v`, and the reproduction (`usvcore reproduce`) shows what that costs.

use super::{ControlOutput, Controller, CtrlState, Measurement};
use crate::error::{all_finite, finite, positive, CoreError, CoreResult};
use crate::kinematics::{pose_error, rotation};
use crate::schema::{Diag3, Setting};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Width of the robust term, `d_w tanh(z2 / ROBUST_WIDTH)`, as the reconstruction fixes it.
pub const ROBUST_WIDTH: f64 = 0.1;

/// C1 (reconstruction): identified per-axis model, gains and adaptation rates.
#[derive(Debug, Clone, PartialEq)]
pub struct Adsc {
    /// Identified decay rates `a_i` of `nu_i-dot = -a_i nu_i + b_i tau_i` (1/s); also `a-hat(0)`.
    pub a: Vector3<f64>,
    /// Identified input gains `b_i` (per N or per N m); nonzero.
    pub b: Vector3<f64>,
    /// Velocity-error gain `k_v`.
    pub k_v: f64,
    /// Position-error gain of the virtual control, `k_c1`.
    pub k_c1: f64,
    /// Cross gain `k_c2` (weight of `|z1|^2` in the Lyapunov function).
    pub k_c2: f64,
    /// Robust gain `d_w`.
    pub d_w: f64,
    /// Dynamic-surface filter time constant `tau` (s).
    pub tau_f: f64,
    /// Adaptation rates `gamma_u, gamma_beta, gamma_r`.
    pub gamma: Vector3<f64>,
}

/// C1's default identified model `nu_i-dot = -a_i nu_i + b_i tau_i`: what
/// `usvcore.identify("paper", u0=3.0)` returns for the paper's vessel at its equilibrium (8), to
/// 5 significant digits (`tests/test_identification.py` checks they agree).
pub const A_PAPER: [f64; 3] = [0.028005, -0.43832, 1.5058];
/// See [`A_PAPER`].
pub const B_PAPER: [f64; 3] = [0.038760, 0.030214, 0.54906];

/// C1's settings, as the Python class `usvcore.Adsc` and the scenario files give them (the
/// schema's one definition of their names, defaults and checks). Defaults: the paper's gains on
/// the model [`A_PAPER`], [`B_PAPER`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdscSpec {
    /// Identified decay rates `a_i` (1/s), also `a-hat(0)`.
    pub a: Diag3,
    /// Identified input gains `b_i`, nonzero.
    pub b: Diag3,
    /// Velocity-error gain, `> 0`. Paper: 100.
    pub k_v: f64,
    /// Position-error gain of the virtual control, `> 0`. Paper: 1.
    pub k_c1: f64,
    /// Cross gain, `> 0`. Paper: 1.
    pub k_c2: f64,
    /// Robust gain, `>= 0`. Paper: 0.1.
    pub d_w: f64,
    /// Dynamic-surface filter time constant (s), `> 0`. Paper: 0.1.
    pub tau: f64,
    /// Adaptation rates `gamma_u, gamma_beta, gamma_r`, `>= 0`. Paper: 0.01.
    pub gamma: Diag3,
}

impl Default for AdscSpec {
    fn default() -> Self {
        Self {
            a: A_PAPER.into(),
            b: B_PAPER.into(),
            k_v: 100.0,
            k_c1: 1.0,
            k_c2: 1.0,
            d_w: 0.1,
            tau: 0.1,
            gamma: Diag3::repeat(0.01),
        }
    }
}

/// The checks of [`Adsc::new`].
impl Setting for AdscSpec {
    fn check(&self, _what: &str) -> CoreResult<()> {
        Adsc::from_spec(self).map(|_| ())
    }
}

impl Adsc {
    /// C1 with the settings `spec`, checked.
    pub fn from_spec(spec: &AdscSpec) -> CoreResult<Self> {
        Self::new(
            spec.a.0,
            spec.b.0,
            spec.k_v,
            spec.k_c1,
            spec.k_c2,
            spec.d_w,
            spec.tau,
            spec.gamma.0,
        )
    }

    /// Build and validate: `b_i != 0`, `k_v, k_c1, k_c2, tau > 0`, `d_w, gamma_i >= 0`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        a: Vector3<f64>,
        b: Vector3<f64>,
        k_v: f64,
        k_c1: f64,
        k_c2: f64,
        d_w: f64,
        tau_f: f64,
        gamma: Vector3<f64>,
    ) -> CoreResult<Self> {
        all_finite("controller.a", a.as_slice())?;
        all_finite("controller.b", b.as_slice())?;
        if let Some(i) = b.iter().position(|&bi| bi == 0.0) {
            return Err(CoreError::ZeroInputGain { index: i });
        }
        positive("controller.k_v", k_v)?;
        positive("controller.k_c1", k_c1)?;
        positive("controller.k_c2", k_c2)?;
        positive("controller.tau", tau_f)?;
        non_negative("controller.d_w", d_w)?;
        for (i, &g) in gamma.iter().enumerate() {
            non_negative(format_args!("controller.gamma[{i}]"), g)?;
        }
        Ok(Self {
            a,
            b,
            k_v,
            k_c1,
            k_c2,
            d_w,
            tau_f,
            gamma,
        })
    }

    /// The paper's gains (`k_v = 100`, `k_c1 = k_c2 = 1`, `d_w = 0.1`, `tau = 0.1`,
    /// `gamma = 0.01`) on an identified model `a`, `b`.
    pub fn paper(a: Vector3<f64>, b: Vector3<f64>) -> CoreResult<Self> {
        Self::new(a, b, 100.0, 1.0, 1.0, 0.1, 0.1, Vector3::repeat(0.01))
    }

    /// Virtual body velocity `alpha = R^T (eta_d-dot - k_c1 z1)` and `R^T z1`.
    #[inline]
    pub fn virtual_control(&self, m: &Measurement<'_>) -> (Vector3<f64>, Vector3<f64>) {
        let rt = rotation(m.eta[2]).transpose();
        let z1 = pose_error(&m.eta, &m.reference.eta);
        (rt * (m.reference.eta_dot - z1 * self.k_c1), rt * z1)
    }
}

fn non_negative(name: impl std::fmt::Display, value: f64) -> CoreResult<f64> {
    finite(&name, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(CoreError::Negative {
            name: name.to_string(),
            value,
        })
    }
}

impl Controller for Adsc {
    fn has_observer(&self) -> bool {
        false
    }

    fn initial_state(&self, m: &Measurement<'_>) -> CtrlState {
        let (alpha, _) = self.virtual_control(m);
        let mut x = CtrlState::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&alpha);
        x.fixed_rows_mut::<3>(3).copy_from(&self.a);
        x
    }

    #[inline(always)] // one call site per loop: inside the stage evaluation
    fn control(&self, m: &Measurement<'_>, state: &CtrlState) -> ControlOutput {
        let (alpha, rt_z1) = self.virtual_control(m);
        let alpha_f = Vector3::new(state[0], state[1], state[2]);
        let a_hat = Vector3::new(state[3], state[4], state[5]);
        let alpha_f_dot = (alpha - alpha_f) / self.tau_f;
        let z2 = m.nu - alpha_f;
        let tau = Vector3::from_fn(|i, _| {
            (alpha_f_dot[i] + a_hat[i] * m.nu[i]
                - self.k_v * z2[i]
                - self.k_c2 * rt_z1[i]
                - self.d_w * (z2[i] / ROBUST_WIDTH).tanh())
                / self.b[i]
        });
        let a_hat_dot = -self.gamma.component_mul(&m.nu.component_mul(&z2));
        let mut state_dot = CtrlState::zeros();
        state_dot.fixed_rows_mut::<3>(0).copy_from(&alpha_f_dot);
        state_dot.fixed_rows_mut::<3>(3).copy_from(&a_hat_dot);
        ControlOutput {
            tau,
            state_dot,
            d_hat: Vector3::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::ControllerSpec;
    use crate::disturbance::Disturbance;
    use crate::reference::{RefSample, TimeGrid};
    use crate::simulation::{simulate, RunConfig, Status};
    use crate::vessel::{Vessel, VesselParams};

    /// A vessel whose per-axis model is exact at a straight-line reference: diagonal `M`
    /// (`m x_g = Y_rdot = N_vdot`), diagonal linear damping, no nonlinear terms.
    fn decoupled_vessel() -> Vessel {
        let mut p = VesselParams::paper();
        p.y_rdot = p.m * p.xg;
        p.n_vdot = p.m * p.xg;
        p.y_r = 0.0;
        p.n_v = 0.0;
        Vessel::new(p, "vessel").unwrap()
    }

    fn exact_model(v: &Vessel) -> (Vector3<f64>, Vector3<f64>) {
        let d = v.damping(&Vector3::zeros());
        let a = Vector3::from_fn(|i, _| d[(i, i)] / v.mass[(i, i)]);
        let b = Vector3::from_fn(|i, _| 1.0 / v.mass[(i, i)]);
        (a, b)
    }

    /// Straight line at 1 m/s along heading `psi_d`, sampled on the RK4 stage grid.
    fn line(grid: &TimeGrid, psi_d: f64) -> Vec<RefSample> {
        let dir = Vector3::new(psi_d.cos(), psi_d.sin(), 0.0);
        grid.stage_times()
            .iter()
            .map(|&t| RefSample {
                eta: dir * t + Vector3::new(0.0, 0.0, psi_d),
                eta_dot: dir,
                eta_ddot: Vector3::zeros(),
            })
            .collect()
    }

    fn run(eta0: Vector3<f64>, t_final: f64, gamma: f64) -> crate::simulation::RunOutput {
        let v = decoupled_vessel();
        let (a, b) = exact_model(&v);
        let mut c = Adsc::paper(a, b).unwrap();
        c.gamma = Vector3::repeat(gamma);
        let grid = TimeGrid::new(1e-3, t_final).unwrap();
        let psi_d = 0.4;
        let cfg = RunConfig::new(
            v,
            Disturbance::none(),
            ControllerSpec::Adsc(c),
            grid,
            eta0,
            Vector3::new(1.0, 0.0, 0.0),
        );
        simulate(&cfg, &line(&grid, psi_d)).unwrap()
    }

    fn error_norms(out: &crate::simulation::RunOutput) -> Vec<f64> {
        let e = &out.records.error;
        (0..out.records.len())
            .map(|i| Vector3::new(e[3 * i], e[3 * i + 1], e[3 * i + 2]).norm())
            .collect()
    }

    #[test]
    fn converges_on_a_line_with_exact_parameters() {
        // Start 0.58 m off the line with a 0.2 rad heading error, no disturbance.
        let eta0 = Vector3::new(0.5, -0.3, 0.6);
        let e0 = (0.5f64.powi(2) + 0.3f64.powi(2) + 0.2f64.powi(2)).sqrt();

        // Without adaptation (gamma = 0) the parameters stay exact and V-dot < 0 is strict:
        // the error decays exponentially (faster than exp(-t), k_c1 = 1) down to round-off.
        let out = run(eta0, 30.0, 0.0);
        assert_eq!(out.status, Status::Ok);
        let e = error_norms(&out);
        assert!((e[0] - e0).abs() < 1e-12);
        for k in 1..=4 {
            let (i0, i1) = ((k - 1) * 5000, k * 5000);
            assert!(
                e[i1] < (-5.0f64).exp() * e[i0],
                "t = {}: {:e} -> {:e}",
                5 * k,
                e[i0],
                e[i1]
            );
        }
        assert!(
            *e.last().unwrap() < 1e-11 * e0,
            "final error {:e}",
            e.last().unwrap()
        );

        // With the paper's gamma = 0.01, a-hat leaves a during the transient; the residual
        // a-tilde then keeps z2 ~ a-tilde u / (k_v + k_c2 / k_c1), which adaptation removes only
        // at the slow rate gamma u^2 / k_v: the error still falls by more than 10^7.
        let out = run(eta0, 30.0, 0.01);
        let e = error_norms(&out);
        assert!(
            *e.last().unwrap() < 1e-7 * e0,
            "final error {:e}",
            e.last().unwrap()
        );
        assert!(e[30_000] <= e[20_000], "error grew after the transient");
    }

    #[test]
    fn initial_state_starts_the_filter_on_alpha_and_a_hat_on_a() {
        let c = Adsc::paper(Vector3::new(0.1, 0.2, 0.3), Vector3::new(1.0, 2.0, 4.0)).unwrap();
        let r = RefSample {
            eta: Vector3::new(1.0, 2.0, 0.5),
            eta_dot: Vector3::new(0.3, -0.2, 0.1),
            eta_ddot: Vector3::zeros(),
        };
        let m = Measurement::new(
            0.0,
            Vector3::new(1.5, 1.0, 0.7),
            Vector3::new(0.2, 0.1, -0.05),
            &r,
        );
        let x0 = c.initial_state(&m);
        let (alpha, _) = c.virtual_control(&m);
        assert_eq!(x0.fixed_rows::<3>(0).clone_owned(), alpha);
        assert_eq!(x0.fixed_rows::<3>(3).clone_owned(), c.a);
        // At the initial state the filter derivative is zero, and the law reduces to
        // tau_i = (a_i nu_i - k_v z2_i - k_c2 (R^T z1)_i - d_w tanh(z2_i / 0.1)) / b_i.
        let out = c.control(&m, &x0);
        let rt = rotation(0.7).transpose();
        let z1 = Vector3::new(0.5, -1.0, 0.2);
        let alpha_hand = rt * (r.eta_dot - z1);
        let z2 = m.nu - alpha_hand;
        let rz1 = rt * z1;
        for i in 0..3 {
            let want =
                (c.a[i] * m.nu[i] - 100.0 * z2[i] - rz1[i] - 0.1 * (z2[i] / 0.1).tanh()) / c.b[i];
            assert!(
                (out.tau[i] - want).abs() < 1e-12 * want.abs().max(1.0),
                "axis {i}"
            );
            assert!(out.state_dot[i].abs() < 1e-15);
            assert!((out.state_dot[3 + i] + 0.01 * m.nu[i] * z2[i]).abs() < 1e-15);
        }
    }

    #[test]
    fn bad_parameters_are_named() {
        let a = Vector3::zeros();
        let err = Adsc::paper(a, Vector3::new(1.0, 0.0, 1.0)).unwrap_err();
        assert_eq!(
            err.to_string(),
            "controller.b[1]: the input gain must be nonzero (the law divides by it), got 0"
        );
        let err = Adsc::new(
            a,
            Vector3::repeat(1.0),
            100.0,
            1.0,
            1.0,
            0.1,
            0.0,
            Vector3::zeros(),
        )
        .unwrap_err();
        assert_eq!(err.to_string(), "controller.tau must be > 0, got 0");
        let err = Adsc::new(
            a,
            Vector3::repeat(1.0),
            100.0,
            1.0,
            1.0,
            -0.1,
            0.1,
            Vector3::zeros(),
        )
        .unwrap_err();
        assert_eq!(err.to_string(), "controller.d_w: must be >= 0, got -0.1");
        let err = Adsc::new(
            a,
            Vector3::repeat(1.0),
            100.0,
            1.0,
            1.0,
            0.1,
            0.1,
            Vector3::new(0.0, f64::NAN, 0.0),
        )
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "controller.gamma[1] must be finite, got NaN"
        );
    }
}

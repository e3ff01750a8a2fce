//! The control laws of the core against independent evaluations of the paper's equations:
//! C3's saturation (18), sliding surface (15), control law (17) and observer (19)-(21) (also
//! driven by the force actually applied under limits), and C2's PID (42).
//!
//! Only the crate's public API is used. The expected values are written out here from the
//! equations with full matrices (R(psi) of (2), C(nu) of (5), D(nu) of (6) with the CyberShip II
//! nonlinear terms of `shared/paper/cybership2.md`, typed in from its table), not from the
//! core's structured products.

use nalgebra::{Matrix3, Vector3};
use std::f64::consts::{PI, TAU};
use usvcore_core::controller::dobsmc::LawForm;
use usvcore_core::controller::{Controller, CtrlState, DobSmc, Measurement, Pid};
use usvcore_core::reference::RefSample;
use usvcore_core::vessel::{Vessel, VesselParams};

/// The published CyberShip II coefficients, typed in from `cybership2.md` (Tables 1, 2, 4).
struct Table {
    m: f64,
    iz: f64,
    xg: f64,
    x_udot: f64,
    y_vdot: f64,
    y_rdot: f64,
    n_vdot: f64,
    n_rdot: f64,
    x_u: f64,
    x_absu_u: f64,
    x_uuu: f64,
    y_v: f64,
    y_absv_v: f64,
    y_absr_v: f64,
    y_r: f64,
    y_absv_r: f64,
    y_absr_r: f64,
    n_v: f64,
    n_absv_v: f64,
    n_absr_v: f64,
    n_r: f64,
    n_absv_r: f64,
    n_absr_r: f64,
}

const CYBERSHIP2: Table = Table {
    m: 23.8,
    iz: 1.76,
    xg: 0.046,
    x_udot: -2.0,
    y_vdot: -10.0,
    y_rdot: 0.0,
    n_vdot: 0.0,
    n_rdot: -1.0,
    x_u: -0.72253,
    x_absu_u: -1.32742,
    x_uuu: -5.86643,
    y_v: -0.88965,
    y_absv_v: -36.47287,
    y_absr_v: -0.805,
    y_r: -7.250,
    y_absv_r: -0.845,
    y_absr_r: -3.450,
    n_v: 0.03130,
    n_absv_v: 3.95645,
    n_absr_v: 0.130,
    n_r: -1.900,
    n_absv_r: 0.080,
    n_absr_r: -0.750,
};

/// Table 1 of the paper as printed: linear damping, `Y_rdot = N_rdot = -0.1`.
const PAPER: Table = Table {
    m: 23.8,
    iz: 1.76,
    xg: 0.046,
    x_udot: -2.0,
    y_vdot: -10.0,
    y_rdot: -0.1,
    n_vdot: 0.0,
    n_rdot: -0.1,
    x_u: -0.72253,
    x_absu_u: 0.0,
    x_uuu: 0.0,
    y_v: -0.88965,
    y_absv_v: 0.0,
    y_absr_v: 0.0,
    y_r: -7.25,
    y_absv_r: 0.0,
    y_absr_r: 0.0,
    n_v: 0.0313,
    n_absv_v: 0.0,
    n_absr_v: 0.0,
    n_r: -1.9,
    n_absv_r: 0.0,
    n_absr_r: 0.0,
};

impl Table {
    /// M of (4).
    fn mass(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.m - self.x_udot,
            0.0,
            0.0,
            0.0,
            self.m - self.y_vdot,
            self.m * self.xg - self.y_rdot,
            0.0,
            self.m * self.xg - self.n_vdot,
            self.iz - self.n_rdot,
        )
    }

    /// C(nu) of (5).
    fn coriolis(&self, nu: &Vector3<f64>) -> Matrix3<f64> {
        let mm = self.mass();
        let a = mm[(1, 1)] * nu[1] + mm[(1, 2)] * nu[2];
        let b = mm[(0, 0)] * nu[0];
        Matrix3::new(0.0, 0.0, -a, 0.0, 0.0, b, a, -b, 0.0)
    }

    /// D(nu): (6) with the nonlinear terms of cybership2.md.
    fn damping(&self, nu: &Vector3<f64>) -> Matrix3<f64> {
        let (u, v, r) = (nu[0], nu[1], nu[2]);
        Matrix3::new(
            -self.x_u - self.x_absu_u * u.abs() - self.x_uuu * u * u,
            0.0,
            0.0,
            0.0,
            -self.y_v - self.y_absv_v * v.abs() - self.y_absr_v * r.abs(),
            -self.y_r - self.y_absv_r * v.abs() - self.y_absr_r * r.abs(),
            0.0,
            -self.n_v - self.n_absv_v * v.abs() - self.n_absr_v * r.abs(),
            -self.n_r - self.n_absv_r * v.abs() - self.n_absr_r * r.abs(),
        )
    }
}

fn r_of(psi: f64) -> Matrix3<f64> {
    let (s, c) = psi.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// `R-dot = r dR/dpsi`.
fn r_dot(psi: f64, r: f64) -> Matrix3<f64> {
    let (s, c) = psi.sin_cos();
    Matrix3::new(-s, -c, 0.0, c, -s, 0.0, 0.0, 0.0, 0.0) * r
}

/// The heading error wrapped to (-pi, pi], written independently of the core's `wrap_angle`.
fn wrapped(a: f64) -> f64 {
    let mut w = a % TAU; // in (-2 pi, 2 pi)
    if w > PI {
        w -= TAU;
    } else if w <= -PI {
        w += TAU;
    }
    w
}

fn error(eta: &Vector3<f64>, eta_d: &Vector3<f64>) -> Vector3<f64> {
    let e = eta - eta_d;
    Vector3::new(e[0], e[1], wrapped(e[2]))
}

fn close(what: &str, got: &Vector3<f64>, want: &Vector3<f64>, rel: f64) {
    let scale = 1.0 + want.amax();
    let diff = (got - want).amax();
    assert!(
        diff <= rel * scale,
        "{what}: got {got:?}, want {want:?}, max |diff| = {diff:e}"
    );
}

/// A state and reference: `psi` far from `psi_d` by whole turns plus a small angle, so the
/// heading error must be wrapped, and a reference in motion.
struct Case {
    eta: Vector3<f64>,
    nu: Vector3<f64>,
    reference: RefSample,
}

fn cases() -> Vec<Case> {
    let reference = |eta: [f64; 3], eta_dot: [f64; 3], eta_ddot: [f64; 3]| RefSample {
        eta: Vector3::from(eta),
        eta_dot: Vector3::from(eta_dot),
        eta_ddot: Vector3::from(eta_ddot),
    };
    vec![
        // the paper's start of SET1, no wrap
        Case {
            eta: Vector3::new(0.1, -0.2, 0.3),
            nu: Vector3::new(1.0, 0.1, -0.05),
            reference: reference([0.0, 0.0, 0.25], [3.0, 0.5, 0.1], [0.0, 0.2, -0.05]),
        },
        // psi = pi - 0.0016 = -psi_d: e_psi = 2 pi - 0.0032, wrapped -0.0032, and R nu close to eta_d-dot:
        // every s_i inside the boundary layer (unwrapped, s_psi would be 62.8)
        Case {
            eta: Vector3::new(5.0, 2.0, PI - 0.0016),
            nu: Vector3::new(2.5, -0.3, 0.04),
            reference: reference(
                [5.001, 1.999, -(PI - 0.0016)],
                [-2.5, 0.3, 0.03],
                [0.1, 0.0, 0.0],
            ),
        },
        // two turns and a bit: psi = 4 pi + 0.5, psi_d = 0.45
        Case {
            eta: Vector3::new(-3.0, 7.0, 4.0 * PI + 0.5),
            nu: Vector3::new(0.4, 0.6, 0.8),
            reference: reference([-3.2, 7.1, 0.45], [0.5, 0.5, 0.7], [0.0, -0.1, 0.3]),
        },
        // psi_d just across -pi from psi: eta - eta_d = 0.3 - 2 pi, wrapped to 0.3
        Case {
            eta: Vector3::new(1.0, 1.0, -PI + 0.1),
            nu: Vector3::new(-0.7, 0.05, -0.4),
            reference: reference([1.0, 1.05, PI - 0.2], [-0.5, 0.0, -0.3], [0.0, 0.0, 0.0]),
        },
    ]
}

fn vessel(params: VesselParams) -> Vessel {
    Vessel::new(params, "vessel").unwrap()
}

/// (17) in the exact form, with d-hat of (19), (21) and Z-dot of (19), all with full matrices.
#[allow(clippy::too_many_arguments)]
fn law_17(
    table: &Table,
    k: &Vector3<f64>,
    eps: &Vector3<f64>,
    delta: f64,
    h: &Matrix3<f64>,
    case: &Case,
    z: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (eta, nu, rf) = (&case.eta, &case.nu, &case.reference);
    let mm = table.mass();
    let m_inv = mm.try_inverse().unwrap();
    let kk = Matrix3::from_diagonal(k);
    let ee = Matrix3::from_diagonal(eps);
    let rot = r_of(eta[2]);
    let c = table.coriolis(nu);
    let d = table.damping(nu);
    let s = kk * error(eta, &rf.eta) + rot * nu - rf.eta_dot; // (15)
    let sat = s.map(|x| (x / delta).clamp(-1.0, 1.0)); // (18)
    let h_inv = h.try_inverse().unwrap();
    let d_hat = z + h_inv * nu; // (19), (21)
    let inner =
        kk * rf.eta_dot + rf.eta_ddot - r_dot(eta[2], nu[2]) * nu - m_inv * (ee * sat + c * s);
    let tau =
        mm * rot.transpose() * inner - mm * rot.transpose() * kk * rot * nu + (c + d) * nu - d_hat;
    let l = h_inv * m_inv; // (20)
    let z_dot = l * ((c + d) * nu - tau - d_hat); // (19)
    (s, tau, z_dot, d_hat)
}

fn head(x: &CtrlState) -> Vector3<f64> {
    Vector3::new(x[0], x[1], x[2])
}

#[test]
fn saturation_18_is_s_over_delta_inside_the_layer_and_the_sign_outside() {
    for &delta in &[0.1, 0.37, 2.0] {
        let c = DobSmc::new(
            vessel(VesselParams::paper()),
            Vector3::repeat(10.0),
            Vector3::repeat(100.0),
            delta,
            Matrix3::identity() * 0.1309,
            Vector3::zeros(),
            LawForm::Exact,
        )
        .unwrap();
        // inside: s / Delta (the core multiplies by 1 / Delta: within an ulp or two)
        let s = Vector3::new(0.5, -0.25, 0.9) * delta;
        close(
            "sat inside",
            &c.sat(&s),
            &Vector3::new(0.5, -0.25, 0.9),
            4e-16,
        );
        // outside: +-1, already just past the layer (a layer of 2 Delta would give 0.75 here)
        let s = Vector3::new(1.5, -1.5, 1.0 + 1e-9) * delta;
        assert_eq!(c.sat(&s), Vector3::new(1.0, -1.0, 1.0), "Delta = {delta}");
        let s = Vector3::new(-30.0, 1e6, 0.0) * delta;
        assert_eq!(c.sat(&s), Vector3::new(-1.0, 1.0, 0.0), "Delta = {delta}");
        // the edge of the layer is continuous: sat(Delta) = 1
        assert!((c.sat(&Vector3::repeat(delta))[0] - 1.0).abs() <= 2.0 * f64::EPSILON);
    }
}

#[test]
fn sliding_surface_15_wraps_the_heading_error() {
    let c = DobSmc::paper(vessel(VesselParams::paper())).unwrap();
    let k = Vector3::repeat(10.0);
    for (i, case) in cases().iter().enumerate() {
        let m = Measurement::new(0.0, case.eta, case.nu, &case.reference);
        let s = c.sliding_surface(&m, &m.rot);
        let want = k.component_mul(&error(&case.eta, &case.reference.eta))
            + r_of(case.eta[2]) * case.nu
            - case.reference.eta_dot;
        close(&format!("s of case {i}"), &s, &want, 1e-13);
        // the heading part is small whenever the wrapped heading error is: no 2 pi * K in it
        assert!(s[2].abs() < 10.0, "case {i}: s_psi = {}", s[2]);
    }
}

#[test]
fn control_law_17_and_observer_19_match_the_equations() {
    let k = Vector3::new(10.0, 8.0, 12.0);
    let eps = Vector3::new(100.0, 90.0, 110.0);
    let h = Matrix3::new(0.13, 0.0, 0.0, 0.0, 0.12, 0.01, 0.0, -0.02, 0.14);
    for (table, params) in [
        (&PAPER, VesselParams::paper()),
        (&CYBERSHIP2, VesselParams::cybership2()),
    ] {
        for &delta in &[0.1, 0.05] {
            let c = DobSmc::new(
                vessel(params),
                k,
                eps,
                delta,
                h,
                Vector3::zeros(),
                LawForm::Exact,
            )
            .unwrap();
            for (i, case) in cases().iter().enumerate() {
                let m = Measurement::new(1.5, case.eta, case.nu, &case.reference);
                let z = Vector3::new(3.0, -2.0, 1.5);
                let mut state = CtrlState::zeros();
                state.fixed_rows_mut::<3>(0).copy_from(&z);
                let out = c.control(&m, &state);
                let (_, tau, z_dot, d_hat) = law_17(table, &k, &eps, delta, &h, case, &z);
                let what = format!("delta {delta}, case {i}");
                close(&format!("tau (17), {what}"), &out.tau, &tau, 1e-12);
                close(&format!("d-hat (19), {what}"), &out.d_hat, &d_hat, 1e-13);
                close(
                    &format!("Z-dot (19), {what}"),
                    &head(&out.state_dot),
                    &z_dot,
                    1e-12,
                );
            }
        }
    }
}

#[test]
fn some_cases_are_inside_and_some_outside_the_boundary_layer() {
    // The law test above is only as good as its cases: they must reach both branches of (18).
    let (mut inside, mut outside) = (0, 0);
    for case in cases() {
        let (s, ..) = law_17(
            &PAPER,
            &Vector3::repeat(10.0),
            &Vector3::repeat(100.0),
            0.1,
            &(Matrix3::identity() * 0.1309),
            &case,
            &Vector3::zeros(),
        );
        for x in s.iter() {
            if x.abs() < 0.1 {
                inside += 1;
            } else {
                outside += 1;
            }
        }
    }
    assert!(
        inside >= 2 && outside >= 2,
        "{inside} inside, {outside} outside"
    );
}

#[test]
fn observer_is_driven_by_the_force_actually_applied() {
    // Under actuator limits the plant gets `applied`, not tau; (19) must see what the plant saw:
    // Z-dot = L ((C + D) nu - applied - d-hat).
    let h = Matrix3::new(0.2, 0.0, 0.0, 0.0, 0.1309, 0.02, 0.0, 0.0, 0.3);
    for (table, params) in [
        (&PAPER, VesselParams::paper()),
        (&CYBERSHIP2, VesselParams::cybership2()),
    ] {
        let c = DobSmc::new(
            vessel(params),
            Vector3::repeat(10.0),
            Vector3::repeat(100.0),
            0.1,
            h,
            Vector3::zeros(),
            LawForm::Exact,
        )
        .unwrap();
        let l = h.try_inverse().unwrap() * table.mass().try_inverse().unwrap();
        for (i, case) in cases().iter().enumerate() {
            let m = Measurement::new(0.0, case.eta, case.nu, &case.reference);
            let mut state = CtrlState::zeros();
            state[0] = 0.7;
            state[2] = -1.1;
            let out = c.control(&m, &state);
            let applied = out.tau.map(|x| x.clamp(-20.0, 20.0)) + Vector3::new(0.0, 3.0, 0.0);
            assert!(
                (applied - out.tau).amax() > 1.0,
                "case {i}: the limit must bite"
            );
            let nu = &case.nu;
            let cd_nu = (table.coriolis(nu) + table.damping(nu)) * nu;
            let want = l * (cd_nu - applied - out.d_hat);
            let got = head(&c.state_dot_applied(&out, &applied));
            close(&format!("Z-dot under limits, case {i}"), &got, &want, 1e-12);
            // and with no limit it is the unlimited Z-dot
            assert_eq!(c.state_dot_applied(&out, &out.tau), out.state_dot);
        }
    }
}

#[test]
fn printed_and_exact_forms_agree_for_scalar_gains_only() {
    let model = vessel(VesselParams::paper());
    let make = |k: Vector3<f64>, form| {
        DobSmc::new(
            model.clone(),
            k,
            Vector3::repeat(100.0),
            0.1,
            Matrix3::identity() * 0.1309,
            Vector3::zeros(),
            form,
        )
        .unwrap()
    };
    let case = &cases()[2];
    let m = Measurement::new(0.0, case.eta, case.nu, &case.reference);
    let state = CtrlState::zeros();
    let scalar = Vector3::repeat(10.0);
    let a = make(scalar, LawForm::Exact).control(&m, &state).tau;
    let b = make(scalar, LawForm::Printed).control(&m, &state).tau;
    close("K = 10 I", &a, &b, 1e-12);
    let diag = Vector3::new(10.0, 4.0, 10.0);
    let a = make(diag, LawForm::Exact).control(&m, &state).tau;
    let b = make(diag, LawForm::Printed).control(&m, &state).tau;
    assert!((a - b).amax() > 1e-3, "K = diag(10, 4, 10): {a:?} vs {b:?}");
}

#[test]
fn pid_42_matches_the_equation_with_the_heading_wrapped() {
    let pid = Pid {
        kp: Vector3::new(100.0, 80.0, 60.0),
        kd: Vector3::new(90.0, 70.0, 50.0),
        ki: Vector3::new(20.0, 10.0, 5.0),
        ..Pid::paper()
    };
    pid.validate().unwrap();
    for (i, case) in cases().iter().enumerate() {
        let m = Measurement::new(0.0, case.eta, case.nu, &case.reference);
        let xi = Vector3::new(0.3, -0.2, 0.05);
        let mut state = CtrlState::zeros();
        state.fixed_rows_mut::<3>(0).copy_from(&xi);
        let out = pid.control(&m, &state);
        let rot = r_of(case.eta[2]);
        let err = -error(&case.eta, &case.reference.eta); // eta_d - eta, heading wrapped
        let err_dot = case.reference.eta_dot - rot * case.nu;
        let want = rot.transpose()
            * (Matrix3::from_diagonal(&pid.kp) * err
                + Matrix3::from_diagonal(&pid.kd) * err_dot
                + Matrix3::from_diagonal(&pid.ki) * xi);
        close(&format!("tau (42), case {i}"), &out.tau, &want, 1e-12);
        close(
            &format!("xi-dot, case {i}"),
            &head(&out.state_dot),
            &err,
            1e-14,
        );
        assert!(
            out.state_dot[2].abs() <= PI,
            "case {i}: xi-dot_psi not wrapped"
        );
        assert_eq!(out.d_hat, Vector3::zeros());
    }
    // Without a wrap the integral of a 2 pi heading jump would grow without bound.
    let pid = Pid::paper();
    assert_eq!(pid.kp, Vector3::repeat(100.0));
    assert_eq!(pid.ki, Vector3::repeat(20.0));
}

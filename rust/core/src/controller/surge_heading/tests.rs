//! The surge/heading laws against independent code written here from the equations: the laws'
//! values at hand-picked states, the closed-loop identities of the sliding surfaces and the
//! observer, a small RK4 of CyberShip II (3-DOF, `vessel.rs`'s dynamics) for the observer's
//! estimates and the step responses, and the settings' messages.

use super::*;
use crate::kinematics::{wrap_angle, Rotation};
use crate::schema::Setting;
use crate::vessel::VesselParams;
use nalgebra::Matrix3;
use std::f64::consts::PI;

const XD: f64 = 0.6735;

fn cs2() -> Vessel {
    Vessel::new(VesselParams::cybership2(), "vessel").unwrap()
}

/// M, C(nu) and D(nu) of CyberShip II written from `cybership2.md` and the paper's (5).
fn matrices(nu: &Vector3<f64>) -> (Matrix3<f64>, Matrix3<f64>, Matrix3<f64>) {
    let p = VesselParams::cybership2();
    let m = Matrix3::new(
        p.m - p.x_udot,
        0.0,
        0.0,
        0.0,
        p.m - p.y_vdot,
        p.m * p.xg - p.y_rdot,
        0.0,
        p.m * p.xg - p.n_vdot,
        p.iz - p.n_rdot,
    );
    let (u, v, r) = (nu[0], nu[1], nu[2]);
    let a = m[(1, 1)] * v + m[(1, 2)] * r;
    let b = m[(0, 0)] * u;
    let c = Matrix3::new(0.0, 0.0, -a, 0.0, 0.0, b, a, -b, 0.0);
    let d = Matrix3::new(
        -p.x_u - p.x_absu_u * u.abs() - p.x_uuu * u * u,
        0.0,
        0.0,
        0.0,
        -p.y_v - p.y_absv_v * v.abs() - p.y_absr_v * r.abs(),
        -p.y_r - p.y_absv_r * v.abs() - p.y_absr_r * r.abs(),
        0.0,
        -p.n_v - p.n_absv_v * v.abs() - p.n_absr_v * r.abs(),
        -p.n_r - p.n_absv_r * v.abs() - p.n_absr_r * r.abs(),
    );
    (m, c, d)
}

/// `nu-dot` of (3) with full matrices and an explicit inverse.
fn nu_dot(nu: &Vector3<f64>, tau: &Vector3<f64>, d: &Vector3<f64>) -> Vector3<f64> {
    let (m, c, dm) = matrices(nu);
    m.try_inverse().unwrap() * (tau + d - (c + dm) * nu)
}

fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w == -PI {
        PI
    } else {
        w
    }
}

fn states() -> Vec<(Vector3<f64>, f64, SurgeHeadingRef, LawState)> {
    vec![
        (
            Vector3::new(0.7, 0.05, -0.1),
            0.4,
            SurgeHeadingRef {
                u_d: 0.8,
                u_d_dot: 0.02,
                psi_d: 0.1,
                r_d: 0.05,
                r_d_dot: -0.01,
            },
            LawState::new(0.3, -0.2, 0.0),
        ),
        (
            Vector3::new(1.1, -0.2, 0.3),
            -3.0,
            SurgeHeadingRef {
                u_d: 0.5,
                u_d_dot: 0.0,
                psi_d: 3.0, // psi - psi_d = -6 wraps to 0.283
                r_d: -0.02,
                r_d_dot: 0.0,
            },
            LawState::new(-1.0, 2.0, 0.0),
        ),
        (
            Vector3::new(0.0, 0.0, 0.0),
            0.0,
            SurgeHeadingRef {
                u_d: 1.0,
                u_d_dot: 0.1,
                psi_d: -2.9, // 2.9 > 0: stays
                r_d: 0.0,
                r_d_dot: 0.0,
            },
            LawState::zeros(),
        ),
    ]
}

#[test]
fn pid_matches_its_equations_and_signs() {
    let model = cs2();
    let spec = SurgeHeadingPidSpec::default();
    let law = SurgeHeadingPid::from_spec(&spec, &model);
    for (nu, psi, r, z) in states() {
        let out = law.control(&nu, psi, &r, &z);
        let (_, _, dd) = matrices(&Vector3::new(r.u_d, 0.0, r.r_d));
        let x_ff = 25.8 * r.u_d_dot + dd[(0, 0)] * r.u_d;
        let n_ff = 2.76 * r.r_d_dot + dd[(2, 2)] * r.r_d;
        let e_psi = wrap(psi - r.psi_d);
        let x = x_ff - 13.2 * (nu[0] - r.u_d) - 6.45 * z[0];
        let n = n_ff - (10.0 * e_psi + 12.0 * (nu[2] - r.r_d) + 1.0 * z[1]);
        assert!(
            (out.x - x).abs() < 1e-12 && (out.n - n).abs() < 1e-12,
            "{out:?}"
        );
        assert_eq!(
            out.state_dot,
            LawState::new(nu[0] - r.u_d, wrap_angle(psi - r.psi_d), 0.0)
        );
        assert!((out.state_dot[1] - e_psi).abs() < 1e-15);
    }
    // Signs: 0.1 rad clockwise of the desired heading, at rest in yaw, no integral, no
    // feed-forward: N = -kp_psi 0.1 (anticlockwise); too fast: X < 0.
    let bare = SurgeHeadingPid::from_spec(
        &SurgeHeadingPidSpec {
            feedforward: false,
            ..spec.clone()
        },
        &model,
    );
    let r = SurgeHeadingRef {
        u_d: 0.5,
        psi_d: 1.0,
        ..Default::default()
    };
    let out = bare.control(&Vector3::new(0.6, 0.0, 0.0), 1.1, &r, &LawState::zeros());
    assert!((out.n + 1.0).abs() < 1e-12 && out.n < 0.0);
    assert!((out.x + 1.32).abs() < 1e-12);
    // Across +-pi: psi = pi - 0.05, psi_d = -pi + 0.05 is 0.1 rad *anticlockwise* of the
    // desired heading (not 2 pi - 0.1 clockwise): N > 0.
    let r = SurgeHeadingRef {
        psi_d: -PI + 0.05,
        ..Default::default()
    };
    let out = bare.control(&Vector3::zeros(), PI - 0.05, &r, &LawState::zeros());
    assert!((out.n - 1.0).abs() < 1e-12, "{}", out.n);
    assert_eq!(out.d_hat, Vector2::zeros());
}

#[test]
fn dobsmc_matches_its_equations() {
    let spec = SurgeHeadingDobSmcSpec::default();
    for jet in [Some(XD), None] {
        let law = SurgeHeadingDobSmc::from_spec(&spec, cs2(), jet).unwrap();
        for (nu, psi, r, z) in states() {
            let out = law.control(&nu, psi, &r, &z);
            // Independently: the rows of M^-1 and (C + D) nu from full matrices.
            let (m, c, d) = matrices(&nu);
            let mi = m.try_inverse().unwrap();
            let f = (c + d) * nu;
            let m_r = 1.0 / mi[(2, 2)];
            let mu = -mi[(2, 1)] / mi[(2, 2)];
            let y = jet.map_or(0.0, |x| -1.0 / x);
            let (f_u, f_n) = (f[0], f[2] - mu * f[1]);
            let d_hat = (z[0] + nu[0] / 0.04, z[1] + nu[2] / 0.2);
            let s_u = nu[0] - r.u_d;
            let s_psi = (nu[2] - r.r_d) + 1.0 * wrap(psi - r.psi_d);
            let sat = |s: f64, w: f64| (s / w).clamp(-1.0, 1.0);
            let x = 25.8 * r.u_d_dot + f_u - d_hat.0 - 5.0 * sat(s_u, 0.2);
            let n_e = m_r * (r.r_d_dot - (nu[2] - r.r_d)) + f_n - d_hat.1 - 2.0 * sat(s_psi, 0.4);
            let n = n_e / (1.0 - mu * y);
            assert!((out.x - x).abs() < 1e-12, "{} {x}", out.x);
            assert!((out.n - n).abs() < 1e-12, "{} {n}", out.n);
            assert!((out.d_hat[0] - d_hat.0).abs() < 1e-12);
            assert!((out.d_hat[1] - d_hat.1).abs() < 1e-12);
            let zx = (f_u - x - d_hat.0) / (0.04 * 25.8);
            let zn = (f_n - n_e - d_hat.1) / (0.2 * m_r);
            assert!((out.state_dot[0] - zx).abs() < 1e-12);
            assert!((out.state_dot[1] - zn).abs() < 1e-12);
            assert_eq!(out.state_dot[2], 0.0);
            // The model's (C + D) nu it used, handed back bit for bit; none from the PID.
            let (same, forces) = law.control_with_forces(&nu, psi, &r, &z);
            assert_eq!(same, out);
            assert_eq!(forces, Some(cs2().velocity_forces(&nu)));
            let pid = SurgeHeadingPid::from_spec(&SurgeHeadingPidSpec::default(), &cs2());
            assert_eq!(pid.control_with_forces(&nu, psi, &r, &z).1, None);
            // With the force it asked for, the applied-force correction is nil.
            let dz = law.state_dot_applied(&out, &out.tau(jet)) - out.state_dot;
            assert!(dz.norm() < 1e-12, "{dz}");
        }
    }
}

#[test]
fn dobsmc_closes_the_2dof_form_of_35_and_25() {
    // The plant (3) driven by the law's force and a disturbance d: the surfaces obey
    // m11 s_u-dot = -eps_u sat_u + d-tilde_X and m_r s_psi-dot = -eps_psi sat_psi + d-tilde_N,
    // and the estimate d-hat-dot = L (d_a - d-hat), d_a = (d_1, d_3 - mu d_2).
    let spec = SurgeHeadingDobSmcSpec::default();
    let law = SurgeHeadingDobSmc::from_spec(&spec, cs2(), Some(XD)).unwrap();
    let dist = Vector3::new(1.5, 0.3, -0.4);
    for (nu, psi, r, z) in states() {
        let out = law.control(&nu, psi, &r, &z);
        let acc = nu_dot(&nu, &out.tau(Some(XD)), &dist);
        let (m, _, _) = matrices(&nu);
        let mi = m.try_inverse().unwrap();
        let (m_r, mu) = (1.0 / mi[(2, 2)], m[(2, 1)] / m[(1, 1)]);
        let d_a = Vector2::new(dist[0], dist[2] - mu * dist[1]);
        let s = law.surfaces(&nu, psi, &r);
        let s_u_dot = acc[0] - r.u_d_dot;
        let s_psi_dot = acc[2] - r.r_d_dot + 1.0 * (nu[2] - r.r_d);
        let sat = |s: f64, w: f64| (s / w).clamp(-1.0, 1.0);
        let tilde = d_a - out.d_hat;
        assert!((25.8 * s_u_dot - (-5.0 * sat(s[0], 0.2) + tilde[0])).abs() < 1e-12);
        assert!((m_r * s_psi_dot - (-2.0 * sat(s[1], 0.4) + tilde[1])).abs() < 1e-12);
        let d_hat_dot = Vector2::new(
            out.state_dot[0] + acc[0] / 0.04,
            out.state_dot[1] + acc[2] / 0.2,
        );
        let expected = Vector2::new(tilde[0] / (0.04 * 25.8), tilde[1] / (0.2 * m_r));
        assert!(
            (d_hat_dot - expected).norm() < 1e-11,
            "{d_hat_dot} {expected}"
        );
        // A force other than the asked one (a limited jet): the observer is driven by it.
        let applied = Vector3::new(out.x * 0.5, -0.2, out.n - 0.3);
        let acc = nu_dot(&nu, &applied, &dist);
        let z_dot = law.state_dot_applied(&out, &applied);
        let d_hat_dot = Vector2::new(z_dot[0] + acc[0] / 0.04, z_dot[1] + acc[2] / 0.2);
        assert!(
            (d_hat_dot - expected).norm() < 1e-11,
            "{d_hat_dot} {expected}"
        );
    }
}

/// A closed-loop run of CyberShip II (3)-(1) under `law` with the jet's sway `Y = -N / x_delta`
/// and the constant disturbance `dist`: RK4 with the law at every stage, `dt`, until `t_end`.
/// Calls `each(t, eta, nu, out)` after every step with the law's output at the new state.
fn run(
    law: &dyn SurgeHeadingLaw,
    r: &SurgeHeadingRef,
    eta0: Vector3<f64>,
    nu0: Vector3<f64>,
    dist: Vector3<f64>,
    t_end: f64,
    each: impl FnMut(f64, &Vector3<f64>, &Vector3<f64>, &SurgeHeadingOutput),
) {
    run_through(law, None, r, eta0, nu0, dist, t_end, each);
}

/// [`run`] with the law's force through `jet` (continuous-time: magnitude limits), the plant
/// getting what the jet delivers and the law's states driven by it
/// ([`SurgeHeadingLaw::state_dot_applied`]).
#[allow(clippy::too_many_arguments)]
fn run_through(
    law: &dyn SurgeHeadingLaw,
    jet: Option<&crate::actuator::WaterJet>,
    r: &SurgeHeadingRef,
    eta0: Vector3<f64>,
    nu0: Vector3<f64>,
    dist: Vector3<f64>,
    t_end: f64,
    mut each: impl FnMut(f64, &Vector3<f64>, &Vector3<f64>, &SurgeHeadingOutput),
) {
    let model = cs2();
    let idle = crate::actuator::ActuatorOutput {
        tau: Vector3::zeros(),
        thrust: 0.0,
        delta: 0.0,
        limited: false,
    };
    let dt = 0.01;
    type S = nalgebra::SVector<f64, 9>;
    let rhs = |x: &S| -> S {
        let eta = Vector3::new(x[0], x[1], x[2]);
        let nu = Vector3::new(x[3], x[4], x[5]);
        let z = LawState::new(x[6], x[7], x[8]);
        let out = law.control(&nu, eta[2], r, &z);
        let (tau, z_dot) = match jet {
            None => (out.tau(Some(XD)), out.state_dot),
            Some(j) => {
                let tau = j.allocate_surge_yaw(&out.tau(Some(XD)), &idle, None).tau;
                (tau, law.state_dot_applied(&out, &tau))
            }
        };
        let eta_dot = Rotation::new(eta[2]).apply(&nu);
        let acc = model.acceleration(&nu, &(tau + dist));
        let mut d = S::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&eta_dot);
        d.fixed_rows_mut::<3>(3).copy_from(&acc);
        d.fixed_rows_mut::<3>(6).copy_from(&z_dot);
        d
    };
    let mut x = S::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(&eta0);
    x.fixed_rows_mut::<3>(3).copy_from(&nu0);
    x.fixed_rows_mut::<3>(6).copy_from(&law.initial_state(&nu0));
    let steps = (t_end / dt).round() as usize;
    for k in 1..=steps {
        let k1 = rhs(&x);
        let k2 = rhs(&(x + k1 * (dt / 2.0)));
        let k3 = rhs(&(x + k2 * (dt / 2.0)));
        let k4 = rhs(&(x + k3 * dt));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        let eta = Vector3::new(x[0], x[1], x[2]);
        let nu = Vector3::new(x[3], x[4], x[5]);
        let out = law.control(&nu, eta[2], r, &LawState::new(x[6], x[7], x[8]));
        each(k as f64 * dt, &eta, &nu, &out);
    }
}

#[test]
fn observer_estimates_constant_surge_and_yaw_disturbances() {
    let law =
        SurgeHeadingDobSmc::from_spec(&SurgeHeadingDobSmcSpec::default(), cs2(), Some(XD)).unwrap();
    let r = SurgeHeadingRef {
        u_d: 0.8,
        psi_d: 0.3,
        ..Default::default()
    };
    let mu = 1.0948 / 33.8; // m32 / m22 of CyberShip II
    for dist in [Vector3::new(1.5, 0.0, -0.4), Vector3::new(-2.0, 0.3, 0.25)] {
        let d_a = Vector2::new(dist[0], dist[2] - mu * dist[1]);
        let mut last = None;
        run(
            &law,
            &r,
            Vector3::zeros(),
            Vector3::new(0.5, 0.0, 0.0),
            dist,
            60.0,
            |t, eta, nu, out| {
                if t >= 40.0 {
                    assert!((out.d_hat - d_a).norm() < 1e-6, "{t}: {} {d_a}", out.d_hat);
                    assert!((nu[0] - 0.8).abs() < 1e-6 && (eta[2] - 0.3).abs() < 1e-6);
                }
                last = Some(out.d_hat);
            },
        );
        assert!((last.unwrap() - d_a).norm() < 1e-9);
    }
}

#[test]
fn observer_through_a_limited_jet_is_driven_by_the_delivered_force() {
    // A 12 N jet, 30 degrees: a 90-degree turn at 1 m/s from 0.3 m/s saturates the thrust and
    // the angle for seconds. Driven by the force the plant got (its sway too), the observer
    // does not take the saturation for a disturbance: its error is (25) exactly,
    // d-tilde_i(t) = d_a,i exp(-l_i t) from d-hat(0) = 0, through the saturation.
    let jet = crate::actuator::WaterJet {
        x_delta: XD,
        thrust_min: 0.0,
        thrust_max: 12.0,
        delta_max: 30f64.to_radians(),
        thrust_rate: f64::INFINITY,
        delta_rate: f64::INFINITY,
        weights: Vector3::repeat(1.0),
        initial_thrust: 0.0,
        initial_delta: 0.0,
        allocation: crate::actuator::Allocation::SurgeYaw,
        time_constant: 0.0,
    };
    let law =
        SurgeHeadingDobSmc::from_spec(&SurgeHeadingDobSmcSpec::default(), cs2(), Some(XD)).unwrap();
    let r = SurgeHeadingRef {
        u_d: 1.0,
        psi_d: PI / 2.0,
        ..Default::default()
    };
    let dist = Vector3::new(-1.0, 0.2, 0.3);
    let d_a = Vector2::new(dist[0], dist[2] - (1.0948 / 33.8) * dist[1]);
    let (mut saturated, mut worst_late) = (0usize, 0.0f64);
    run_through(
        &law,
        Some(&jet),
        &r,
        Vector3::zeros(),
        Vector3::new(0.3, 0.0, 0.0),
        dist,
        80.0,
        |t, eta, nu, out| {
            let delivered = jet.allocate_surge_yaw(&out.tau(Some(XD)), &law_idle(), None);
            saturated += usize::from(delivered.limited);
            let tilde = d_a - out.d_hat;
            for i in 0..2 {
                let analytic = d_a[i] * (-law.l[i] * t).exp();
                assert!(
                    (tilde[i] - analytic).abs() < 1e-9,
                    "{t}: {tilde} {analytic}"
                );
            }
            if t >= 60.0 {
                worst_late = worst_late.max((out.d_hat - d_a).norm());
                assert!((nu[0] - 1.0).abs() < 1e-6 && (eta[2] - PI / 2.0).abs() < 1e-6);
            }
        },
    );
    assert!(
        saturated > 100,
        "the jet saturated for {saturated} steps only"
    );
    assert!(worst_late < 1e-6, "{worst_late}");
}

fn law_idle() -> crate::actuator::ActuatorOutput {
    crate::actuator::ActuatorOutput {
        tau: Vector3::zeros(),
        thrust: 0.0,
        delta: 0.0,
        limited: false,
    }
}

/// The last time after which `|u - u_d|` and `|e_psi|` stay below 1e-3.
fn settling(law: &dyn SurgeHeadingLaw, t_end: f64) -> f64 {
    let r = SurgeHeadingRef {
        u_d: 1.0,
        psi_d: 0.5,
        ..Default::default()
    };
    let mut settled = 0.0;
    run(
        law,
        &r,
        Vector3::zeros(),
        Vector3::new(0.5, 0.0, 0.0),
        Vector3::zeros(),
        t_end,
        |t, eta, nu, _| {
            if (nu[0] - 1.0).abs() >= 1e-3 || wrap(eta[2] - 0.5).abs() >= 1e-3 {
                settled = t;
            }
        },
    );
    settled
}

#[test]
fn both_laws_track_a_step_in_speed_and_heading() {
    // From u = 0.5 m/s, psi = 0 to u_d = 1 m/s, psi_d = 0.5 rad, no disturbance.
    let pid = SurgeHeadingPid::from_spec(&SurgeHeadingPidSpec::default(), &cs2());
    let smc =
        SurgeHeadingDobSmc::from_spec(&SurgeHeadingDobSmcSpec::default(), cs2(), Some(XD)).unwrap();
    // To 1e-3 in u and psi: the PID in 29.8 s (its slow integral pole, -0.09 /s linearised),
    // the DOB-SMC in 7.0 s (e_psi at k = 1 /s once on the surface).
    let (t_pid, t_smc) = (settling(&pid, 120.0), settling(&smc, 120.0));
    assert!(t_pid < 32.0 && t_pid > 27.0, "PID settles in {t_pid} s");
    assert!(t_smc < 7.5 && t_smc > 6.5, "DOB-SMC settles in {t_smc} s");
}

#[test]
fn bad_gains_are_refused_by_name() {
    let read_pid = |key: &str, v: f64| {
        let value = Value::Map(vec![
            ("kind".into(), Value::Str("pid".into())),
            (key.into(), Value::Float(v)),
        ]);
        from_settings(&value, "controller", &cs2(), Some(XD))
            .unwrap_err()
            .to_string()
    };
    assert_eq!(read_pid("kp_u", 0.0), "controller.kp_u must be > 0, got 0");
    assert_eq!(
        read_pid("kp_psi", f64::NAN),
        "controller.kp_psi must be finite, got NaN"
    );
    assert_eq!(
        read_pid("kd_psi", -1.0),
        "controller.kd_psi: must be finite and >= 0, got -1"
    );
    assert_eq!(
        read_pid("ki_u", f64::NAN),
        "controller.ki_u: must be finite and >= 0, got NaN"
    );
    let read_smc = |key: &str, v: f64| {
        let value = Value::Map(vec![
            ("kind".into(), Value::Str("dobsmc".into())),
            (key.into(), Value::Float(v)),
        ]);
        from_settings(&value, "controller.law", &cs2(), Some(XD))
            .unwrap_err()
            .to_string()
    };
    assert_eq!(read_smc("k", 0.0), "controller.law.k must be > 0, got 0");
    assert_eq!(
        read_smc("epsilon_psi", -2.0),
        "controller.law.epsilon_psi must be > 0, got -2"
    );
    assert_eq!(
        read_smc("delta_u", f64::NAN),
        "controller.law.delta_u must be finite, got NaN"
    );
    assert_eq!(
        read_smc("h_u", 0.0),
        "controller.law.h_u must be > 0, got 0"
    );
    assert_eq!(
        read_smc("d_hat0_psi", f64::INFINITY),
        "controller.law.d_hat0_psi must be finite, got inf"
    );
    // A jet whose sway force cancels its yaw moment in r-dot: 1 + m32 / (m22 x_delta) = 0.
    let x_bad = -1.0948 / 33.8;
    let err = SurgeHeadingDobSmc::from_spec(&SurgeHeadingDobSmcSpec::default(), cs2(), Some(x_bad))
        .unwrap_err();
    assert!(
        err.to_string().starts_with(
            "actuator.x_delta: the jet's yaw moment N and its sway force -N / x_delta cancel"
        ),
        "{err}"
    );
    let err = SurgeHeadingDobSmc::from_spec(&SurgeHeadingDobSmcSpec::default(), cs2(), Some(0.0))
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "actuator.x_delta: must be nonzero for a yaw moment (the jet's sway force is -N / \
         x_delta), got 0"
    );
    // Unknown kinds and keys.
    let value = Value::Map(vec![("kind".into(), Value::Str("lqr".into()))]);
    assert_eq!(
        from_settings(&value, "controller.law", &cs2(), None)
            .unwrap_err()
            .to_string(),
        "controller.law: unknown kind 'lqr'; expected 'pid' or 'dobsmc'"
    );
    // A good setting builds the law its spec gives (the enum dispatches to it).
    let value = Value::Map(vec![
        ("kind".into(), Value::Str("dobsmc".into())),
        ("k".into(), Value::Float(0.7)),
    ]);
    let spec = SurgeHeadingDobSmcSpec {
        k: 0.7,
        ..Default::default()
    };
    let direct = SurgeHeadingDobSmc::from_spec(&spec, cs2(), Some(XD)).unwrap();
    let law = from_settings(&value, "controller.law", &cs2(), Some(XD)).unwrap();
    assert_eq!(law, SurgeHeading::DobSmc(direct.clone()));
    let (nu, psi, r, z) = states()[0];
    assert_eq!(
        law.control(&nu, psi, &r, &z),
        direct.control(&nu, psi, &r, &z)
    );
    assert_eq!((law.states(), law.has_observer()), (2, true));
    let value = Value::Map(vec![("kind".into(), Value::Str("pid".into()))]);
    let law = from_settings(&value, "controller.law", &cs2(), None).unwrap();
    assert_eq!(
        law,
        SurgeHeading::Pid(SurgeHeadingPid::from_spec(
            &SurgeHeadingPidSpec::default(),
            &cs2()
        ))
    );
    assert_eq!((law.states(), law.has_observer()), (2, false));
    // The defaults pass their own checks, and the written form reads back the same.
    SurgeHeadingPidSpec::default().check("c").unwrap();
    SurgeHeadingDobSmcSpec::default().check("c").unwrap();
    let written = crate::schema::write(&SurgeHeadingDobSmcSpec::default());
    let back: SurgeHeadingDobSmcSpec = crate::schema::read(&written, "c", &[]).unwrap();
    assert_eq!(back, SurgeHeadingDobSmcSpec::default());
}

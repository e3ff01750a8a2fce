//! Unit tests of the loop's options against hand computations (issue 25): the reference and
//! `d` an Euler step samples, the body-frame integral of the PID (42), the measurement delay of
//! sampled-data control, the control effort of the delivered (not the commanded) force, and
//! the rotational term of a current's rate.
//!
//! Each expected number is written out here from the documented equations (the module docs of
//! `integrator.rs`, `controller/pid.rs`, `sampling.rs`, `metrics.rs`, `environment/current.rs`),
//! with Table 1's numbers typed in and `sin_cos` of the standard library, so a plausible slip in
//! the loop (an Euler step reading the midpoint sample, an integral kept in the earth frame, a
//! delay one period short, the command integrated instead of the delivered force, the current's
//! rate without its rotational term) changes them.

use super::*;
use crate::actuator::{Actuator, ForceLimits};
use crate::controller::pid::IntegralFrame;
use crate::controller::{Controller, ControllerSpec, CtrlState, Measurement, Pid};
use crate::disturbance::{Disturbance, Harmonic, Term};
use crate::integrator::Integrator;
use crate::reference::{RefSample, TimeGrid};
use crate::sampling::Sampling;
use crate::vessel::{Vessel, VesselParams};
use nalgebra::Vector3;

/// Table 1: `m11 = m - X_u-dot = 23.8 + 2` and `d11 = -X_u`.
const M11: f64 = 25.8;
const D11: f64 = 0.72253;

fn row(v: &[f64], i: usize) -> Vector3<f64> {
    Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2])
}

/// `R(psi)^T v` of (2), written out.
fn rot_t(psi: f64, v: &Vector3<f64>) -> Vector3<f64> {
    let (s, c) = psi.sin_cos();
    Vector3::new(c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2])
}

/// `R(psi) v` of (2), written out.
fn rot(psi: f64, v: &Vector3<f64>) -> Vector3<f64> {
    let (s, c) = psi.sin_cos();
    Vector3::new(c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])
}

/// `a` wrapped to (-pi, pi].
fn wrap(a: f64) -> f64 {
    let pi = std::f64::consts::PI;
    pi - (pi - a).rem_euclid(2.0 * pi)
}

/// The reference `f(t)` sampled at every stage time of `grid`.
fn sampled(grid: &TimeGrid, f: impl Fn(f64) -> RefSample) -> Vec<RefSample> {
    (0..grid.n_stages())
        .map(|k| f(grid.stage_time(k)))
        .collect()
}

fn config(
    controller: ControllerSpec,
    d: Disturbance,
    grid: TimeGrid,
    eta0: Vector3<f64>,
    nu0: Vector3<f64>,
) -> RunConfig {
    let plant = Vessel::new(VesselParams::paper(), "vessel").unwrap();
    RunConfig::new(plant, d, controller, grid, eta0, nu0)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

// ------------------------------------------------------------------------------------------
// Euler: one evaluation per step, the reference and d at the step's start
// ------------------------------------------------------------------------------------------

/// Surge only (`y = psi = 0`, `v = r = 0` stay exactly zero: `C(nu) nu = 0` and `M` does not
/// couple surge), so Euler on the PID loop is the scalar recursion
///
/// ```text
/// x' = x + h u
/// u' = u + h (kp (x_d - x) + kd (x_d-dot - u) + ki xi + d_x - d11 u) / m11
/// xi' = xi + h (x_d - x)
/// ```
///
/// with `x_d`, `x_d-dot` and `d_x` at the step's start `t_n`, never at its midpoint or end.
#[test]
fn euler_samples_the_reference_and_d_at_each_steps_start() {
    let (h, n) = (0.01, 20);
    let (kp, kd, ki) = (100.0, 30.0, 20.0);
    let xd = |t: f64| 0.5 + 2.0 * t + 3.0 * t * t;
    let xd_dot = |t: f64| 2.0 + 6.0 * t;
    let dx = |t: f64| 3.0 + 2.0 * (5.0 * t + 0.3).sin();
    let pid = Pid::new(
        Vector3::repeat(kp),
        Vector3::repeat(kd),
        Vector3::repeat(ki),
    );
    let d = Disturbance {
        bias: Vector3::new(3.0, 0.0, 0.0),
        terms: vec![Term {
            channel: 0,
            kind: Harmonic::Sin,
            amplitude: 2.0,
            omega: 5.0,
            phase: 0.3,
        }],
    };
    let grid = TimeGrid::new(h, h * f64::from(n)).unwrap();
    assert_eq!(grid.n_steps(), 20);
    let mut cfg = config(
        ControllerSpec::Pid(pid),
        d,
        grid,
        Vector3::zeros(),
        Vector3::new(0.1, 0.0, 0.0),
    );
    cfg.integrator = Integrator::Euler;
    let reference = sampled(&cfg.grid, |t| RefSample {
        eta: Vector3::new(xd(t), 0.0, 0.0),
        eta_dot: Vector3::new(xd_dot(t), 0.0, 0.0),
        eta_ddot: Vector3::new(6.0, 0.0, 0.0),
    });
    let out = simulate(&cfg, &reference).unwrap();
    assert_eq!(out.status, Status::Ok);
    let rec = &out.records;
    assert_eq!(rec.len(), 21);
    let (mut x, mut u, mut xi) = (0.0, 0.1, 0.0);
    for i in 0..=20usize {
        let t = h * i as f64;
        let tau = kp * (xd(t) - x) + kd * (xd_dot(t) - u) + ki * xi;
        assert_eq!(rec.t[i], cfg.grid.step_start(i as u64));
        let (eta, nu) = (row(&rec.eta, i), row(&rec.nu, i));
        assert!(close(eta[0], x, 1e-13), "x at step {i}: {} vs {x}", eta[0]);
        assert!(close(nu[0], u, 1e-13), "u at step {i}: {} vs {u}", nu[0]);
        assert_eq!([eta[1], eta[2], nu[1], nu[2]], [0.0; 4], "step {i}");
        let got = row(&rec.tau, i);
        assert!(
            close(got[0], tau, 1e-13),
            "tau at step {i}: {} vs {tau}",
            got[0]
        );
        assert!(close(row(&rec.eta_d, i)[0], xd(t), 1e-15));
        assert!(close(row(&rec.disturbance, i)[0], dx(t), 1e-13));
        (x, u, xi) = (
            x + h * u,
            u + h * (tau + dx(t) - D11 * u) / M11,
            xi + h * (xd(t) - x),
        );
    }
}

// ------------------------------------------------------------------------------------------
// PID (42): the integral kept in the body frame
// ------------------------------------------------------------------------------------------

fn pid_with(frame: IntegralFrame) -> Pid {
    let mut pid = Pid::new(
        Vector3::new(10.0, 20.0, 30.0),
        Vector3::new(1.0, 2.0, 3.0),
        Vector3::new(4.0, 5.0, 6.0),
    );
    pid.integral_frame = frame;
    pid
}

/// At `psi = pi/2`, `R^T [a, b, c] = [b, -a, c]`: with `eta_d - eta = [2, -1, 0.2]`,
/// `eta_d-dot - R nu = [0.2, -0.2, -0.05]` and `xi = [0.5, -0.25, 1]`,
///
/// - body: `xi-dot = R^T (eta_d - eta) = [-1, -2, 0.2]`,
///   `tau = R^T (Kp e + Kd e-dot) + Ki xi = R^T [20.2, -20.4, 5.85] + [2, -1.25, 6]
///   = [-18.4, -21.45, 11.85]`;
/// - earth (as printed): `xi-dot = [2, -1, 0.2]`, `tau = R^T [22.2, -21.65, 11.85]
///   = [-21.65, -22.2, 11.85]`.
#[test]
fn body_frame_pid_integral_by_hand() {
    let half_pi = std::f64::consts::FRAC_PI_2;
    let reference = RefSample {
        eta: Vector3::new(3.0, 1.0, half_pi + 0.2),
        eta_dot: Vector3::new(0.4, 0.3, 0.05),
        eta_ddot: Vector3::zeros(),
    };
    let m = Measurement::new(
        0.7,
        Vector3::new(1.0, 2.0, half_pi),
        Vector3::new(0.5, -0.2, 0.1),
        &reference,
    );
    let mut z = CtrlState::zeros();
    z[0] = 0.5;
    z[1] = -0.25;
    z[2] = 1.0;
    let cases = [
        (
            IntegralFrame::Body,
            [-1.0, -2.0, 0.2],
            [-18.4, -21.45, 11.85],
        ),
        (
            IntegralFrame::Earth,
            [2.0, -1.0, 0.2],
            [-21.65, -22.2, 11.85],
        ),
    ];
    for (frame, xi_dot, tau) in cases {
        let out = pid_with(frame).control(&m, &z);
        for j in 0..3 {
            assert!(
                close(out.state_dot[j], xi_dot[j], 1e-14),
                "{frame:?} xi-dot: {:?}",
                out.state_dot
            );
            assert!(
                close(out.tau[j], tau[j], 1e-14),
                "{frame:?} tau: {:?}",
                out.tau
            );
        }
        assert!(out.state_dot.rows(3, 3).iter().all(|&v| v == 0.0));
    }
}

/// In the loop (Euler, a turning reference): the recorded `tau` of every step is
/// `R^T (Kp e + Kd e-dot) + Ki xi` with `xi` the Euler sum of `h R(psi)^T (eta_d - eta)` over
/// the recorded steps before it, and not the earth-frame sum.
#[test]
fn body_frame_pid_integral_in_the_loop() {
    let (h, n) = (0.01, 200u32);
    let w = 0.5;
    let grid = TimeGrid::new(h, h * f64::from(n)).unwrap();
    let circle = |t: f64| {
        let (s, c) = (w * t).sin_cos();
        RefSample {
            eta: Vector3::new(2.0 * s, 2.0 - 2.0 * c, w * t),
            eta_dot: Vector3::new(2.0 * w * c, 2.0 * w * s, w),
            eta_ddot: Vector3::new(-2.0 * w * w * s, 2.0 * w * w * c, 0.0),
        }
    };
    let pid = pid_with(IntegralFrame::Body);
    let mut cfg = config(
        ControllerSpec::Pid(pid.clone()),
        Disturbance::paper(),
        grid,
        Vector3::new(0.3, -0.2, 0.1),
        Vector3::new(0.5, 0.0, 0.0),
    );
    cfg.integrator = Integrator::Euler;
    let out = simulate(&cfg, &sampled(&cfg.grid, circle)).unwrap();
    assert_eq!(out.status, Status::Ok);
    let rec = &out.records;
    let (mut body, mut earth) = (Vector3::zeros(), Vector3::zeros());
    let mut apart: f64 = 0.0;
    for i in 0..rec.len() {
        let (eta, nu) = (row(&rec.eta, i), row(&rec.nu, i));
        let psi = eta[2];
        let mut e = row(&rec.eta_d, i) - eta;
        e[2] = wrap(e[2]);
        let e_dot = row(&rec.eta_d_dot, i) - rot(psi, &nu);
        let pd = rot_t(
            psi,
            &(pid.kp.component_mul(&e) + pid.kd.component_mul(&e_dot)),
        );
        let want = pd + pid.ki.component_mul(&body);
        let got = row(&rec.tau, i);
        assert!(
            (got - want).norm() < 1e-10 * (1.0 + want.norm()),
            "step {i}: {got} vs {want}"
        );
        apart = apart.max((pid.ki.component_mul(&(body - earth))).norm());
        body += rot_t(psi, &e) * h;
        earth += e * h;
    }
    // The two frames' integrals differ in tau by far more than the tolerance.
    assert!(apart > 1e-2, "{apart}");
}

// ------------------------------------------------------------------------------------------
// Sampled-data control: the measurement delay
// ------------------------------------------------------------------------------------------

/// With `T_c = 2 dt` and `D = 2 T_c`, the command of control instant `k` is the PID law on
/// the state recorded at instant `k - 2` (at `t = 0` before `t = D`) and the reference at
/// `t_k`, its integral the Euler sum `T_c (eta_d(t_j) - eta_m,j)` of the earlier instants; the
/// command is held (ideal actuator: `tau` is the command) over the period.
#[test]
fn measurement_delay_is_whole_periods_by_hand() {
    let (dt, substeps, delay_periods) = (0.005, 2usize, 2usize);
    let period = dt * substeps as f64;
    let grid = TimeGrid::new(dt, 0.4).unwrap();
    let w = 0.5;
    let circle = |t: f64| {
        let (s, c) = (w * t).sin_cos();
        RefSample {
            eta: Vector3::new(2.0 * s, 2.0 - 2.0 * c, w * t),
            eta_dot: Vector3::new(2.0 * w * c, 2.0 * w * s, w),
            eta_ddot: Vector3::new(-2.0 * w * w * s, 2.0 * w * w * c, 0.0),
        }
    };
    let pid = Pid::new(
        Vector3::new(10.0, 20.0, 30.0),
        Vector3::new(5.0, 6.0, 7.0),
        Vector3::new(4.0, 5.0, 6.0),
    );
    let mut cfg = config(
        ControllerSpec::Pid(pid.clone()),
        Disturbance::paper(),
        grid,
        Vector3::new(0.3, -0.2, 0.1),
        Vector3::new(0.5, 0.0, 0.0),
    );
    let law = |delay: usize, rec: &Records| -> Vec<Vector3<f64>> {
        let mut xi = Vector3::zeros();
        let mut commands = Vec::new();
        for k in 0..(rec.len() - 1) / substeps {
            let i = k * substeps; // the step of control instant k
            let j = k.saturating_sub(delay) * substeps; // the step measured
            let (eta, nu) = (row(&rec.eta, j), row(&rec.nu, j));
            let mut e = row(&rec.eta_d, i) - eta;
            e[2] = wrap(e[2]);
            let e_dot = row(&rec.eta_d_dot, i) - rot(eta[2], &nu);
            let earth =
                pid.kp.component_mul(&e) + pid.kd.component_mul(&e_dot) + pid.ki.component_mul(&xi);
            commands.push(rot_t(eta[2], &earth));
            xi += e * period;
        }
        commands
    };
    cfg.optional_stages.sampling = Some(Sampling {
        period,
        delay: period * delay_periods as f64,
        noise_eta: Vector3::zeros(),
        noise_nu: Vector3::zeros(),
    });
    let out = simulate(&cfg, &sampled(&cfg.grid, circle)).unwrap();
    assert_eq!(out.status, Status::Ok);
    let rec = &out.records;
    let extras = out.extras.as_ref().unwrap();
    let expected = law(delay_periods, rec);
    assert_eq!(expected.len(), 40);
    for (k, want) in expected.iter().enumerate() {
        for s in 0..substeps {
            let i = k * substeps + s;
            let got = row(&rec.tau, i);
            assert!(
                (got - want).norm() < 1e-10 * (1.0 + want.norm()),
                "step {i}: {got} vs {want}"
            );
            assert_eq!(row(&extras.tau_command, i), got);
        }
    }
    // A delay one period shorter (or none) is another command: the test tells them apart.
    for other in [delay_periods - 1, 0] {
        let worst = law(other, rec)
            .iter()
            .zip(&expected)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(worst > 1e-3, "delay {other}: {worst}");
    }
}

// ------------------------------------------------------------------------------------------
// Control effort: the delivered force
// ------------------------------------------------------------------------------------------

/// Limits `[5, 5, 2]` and a PD command of the order of 1e5 N (the reference 1.4 km away at 45
/// degrees, and 3 rad of heading; `Kd = Ki = 0`): in 0.5 s the heading turns by less than 0.15
/// rad, so every channel is clipped at every step, `|tau| = [5, 5, 2]` throughout, and the
/// effort (the mean of `|tau|`) is exactly the limits; the command's would be about
/// `[1e5, 1e5, 300]`.
/// On a circle the limits bite part of the time: the effort is the trapezoid of `|tau|` of the
/// delivered force over every step.
#[test]
fn control_effort_is_that_of_the_delivered_force() {
    let limits = Vector3::new(5.0, 5.0, 2.0);
    let actuator = Actuator::Forces(ForceLimits {
        max: limits,
        rate: Vector3::repeat(f64::INFINITY),
        initial: Vector3::zeros(),
    });
    let pd = Pid::new(Vector3::repeat(100.0), Vector3::zeros(), Vector3::zeros());
    let grid = TimeGrid::new(1e-3, 0.5).unwrap();
    let mut cfg = config(
        ControllerSpec::Pid(pd),
        Disturbance::none(),
        grid,
        Vector3::zeros(),
        Vector3::zeros(),
    );
    cfg.optional_stages.actuator = actuator.clone();
    let far = RefSample {
        eta: Vector3::new(1000.0, 1000.0, 3.0),
        eta_dot: Vector3::zeros(),
        eta_ddot: Vector3::zeros(),
    };
    let out = simulate(&cfg, &sampled(&cfg.grid, |_| far)).unwrap();
    assert_eq!(out.status, Status::Ok);
    let (rec, extras) = (&out.records, out.extras.as_ref().unwrap());
    for i in 0..rec.len() {
        let (tau, cmd) = (row(&rec.tau, i), row(&extras.tau_command, i));
        assert_eq!(tau.abs(), limits, "step {i}: {tau}");
        // the command is 20 times the limits or more in every channel
        assert!((cmd.abs() - limits * 20.0).min() > 0.0, "step {i}: {cmd}");
    }
    assert_eq!(extras.limited_updates, extras.actuator_updates);
    assert!(row(&rec.eta, rec.len() - 1)[2].abs() < 0.15);
    let effort = out.metrics.control_effort;
    for j in 0..3 {
        // 500 trapezoids summed: round-off of about 1e-14 relative
        assert!(close(effort[j], limits[j], 1e-12), "{effort:?}");
    }

    // Limits that bite part of the time: the trapezoid of the delivered |tau| over every step.
    let w = 0.5;
    let circle = |t: f64| {
        let (s, c) = (w * t).sin_cos();
        RefSample {
            eta: Vector3::new(2.0 * s, 2.0 - 2.0 * c, w * t),
            eta_dot: Vector3::new(2.0 * w * c, 2.0 * w * s, w),
            eta_ddot: Vector3::new(-2.0 * w * w * s, 2.0 * w * w * c, 0.0),
        }
    };
    let grid = TimeGrid::new(1e-3, 2.0).unwrap();
    let mut cfg = config(
        ControllerSpec::Pid(Pid::paper()),
        Disturbance::none(),
        grid,
        Vector3::new(0.3, -0.2, 0.1),
        Vector3::new(0.5, 0.0, 0.0),
    );
    cfg.optional_stages.actuator = Actuator::Forces(ForceLimits {
        max: Vector3::new(15.0, 18.0, 20.0),
        rate: Vector3::repeat(f64::INFINITY),
        initial: Vector3::zeros(),
    });
    let out = simulate(&cfg, &sampled(&cfg.grid, circle)).unwrap();
    assert_eq!(out.status, Status::Ok);
    let (rec, extras) = (&out.records, out.extras.as_ref().unwrap());
    let share = extras.limited_updates as f64 / extras.actuator_updates as f64;
    assert!((0.05..0.95).contains(&share), "limited in {share}");
    let trapezoid = |v: &[f64]| {
        let mut acc = Vector3::zeros();
        for i in 1..rec.len() {
            acc += (row(v, i).abs() + row(v, i - 1).abs()) * (0.5 * (rec.t[i] - rec.t[i - 1]));
        }
        acc / (rec.t[rec.len() - 1] - rec.t[0])
    };
    let (delivered, commanded) = (trapezoid(&rec.tau), trapezoid(&extras.tau_command));
    let effort = out.metrics.control_effort;
    for j in 0..3 {
        assert!(
            close(effort[j], delivered[j], 1e-12),
            "{effort:?} vs {delivered}"
        );
    }
    // ... which is not the command's (0.9 N more in surge, 13 %)
    assert!(
        (commanded - delivered).amax() > 0.5,
        "{commanded} vs {delivered}"
    );
}

// ------------------------------------------------------------------------------------------
// Current: the rotational term of its rate
// ------------------------------------------------------------------------------------------

/// A vessel spinning at `r` while it drifts with a constant current `V_c`: `nu_r = [0, 0, r]`,
/// held there by the constant force `tau = (C(nu_r) + D(nu_r)) nu_r = [-m23 r^2, d23 r, d33 r]`
/// (Table 1: `m23 = m x_G - Y_r-dot = 1.1948`, `d23 = -Y_r = 7.25`, `d33 = -N_r = 1.9`). Then
/// `nu_r-dot = 0`, so `nu-dot = nu_c-dot = [r v_c, -r u_c, 0]` (the body frame turning under the
/// current), and the exact motion is `psi = psi0 + r t`, `nu = R(psi)^T V_c + [0, 0, r]`,
/// `(x, y) = (x0, y0) + V_c t`: it drifts with the water. Without the rotational term the body
/// velocity would stay constant and the vessel would go round in circles.
#[test]
fn a_vessel_spinning_in_a_current_drifts_with_it() {
    use crate::controller::OpenLoop;
    use crate::environment::Current;
    let (speed, beta, r): (f64, f64, f64) = (0.3, 0.8, 0.5);
    let vc = Vector3::new(speed * beta.cos(), speed * beta.sin(), 0.0);
    let (x0, y0, psi0) = (1.0, -2.0, 0.4);
    let tau = Vector3::new(-1.1948 * r * r, 7.25 * r, 1.9 * r);
    let grid = TimeGrid::new(1e-3, 4.0).unwrap();
    let mut cfg = config(
        ControllerSpec::OpenLoop(OpenLoop::new(tau).unwrap()),
        Disturbance::none(),
        grid,
        Vector3::new(x0, y0, psi0),
        rot_t(psi0, &vc) + Vector3::new(0.0, 0.0, r),
    );
    cfg.optional_stages.environment.current = Some(Current::constant(speed, beta));
    cfg.record_every = 100;
    let rest = RefSample {
        eta: Vector3::zeros(),
        eta_dot: Vector3::zeros(),
        eta_ddot: Vector3::zeros(),
    };
    let out = simulate(&cfg, &sampled(&cfg.grid, |_| rest)).unwrap();
    assert_eq!(out.status, Status::Ok);
    let rec = &out.records;
    assert_eq!(rec.len(), 41);
    for i in 0..rec.len() {
        let t = rec.t[i];
        let psi = psi0 + r * t;
        let eta = Vector3::new(x0 + vc[0] * t, y0 + vc[1] * t, psi);
        let nu = rot_t(psi, &vc) + Vector3::new(0.0, 0.0, r);
        let (got_eta, got_nu) = (row(&rec.eta, i), row(&rec.nu, i));
        assert!(
            (got_eta - eta).amax() < 1e-11, // RK4 round-off over 4000 steps: 2.3e-13
            "t = {t}: eta {got_eta} vs {eta}"
        );
        assert!((got_nu - nu).amax() < 1e-12, "t = {t}: nu {got_nu} vs {nu}");
    }
    // Two radians of turn: the body velocity did change, by the whole current's.
    let last = rec.len() - 1;
    assert!((row(&rec.nu, last) - row(&rec.nu, 0)).norm() > 0.5 * speed);
}

//! The exact two-DOF inverse of (7) (`allocation = "surge_yaw"`) and the first-order lag:
//! round trips against (7), the limits against a brute-force search of the admissible box, the
//! lag against its analytic step response, and the checks' messages.

use super::*;

const XD: f64 = 0.6735;

fn jet(thrust_min: f64) -> WaterJet {
    WaterJet {
        x_delta: XD,
        thrust_min,
        thrust_max: 40.0,
        delta_max: 0.5,
        thrust_rate: f64::INFINITY,
        delta_rate: f64::INFINITY,
        weights: Vector3::new(1.0, 1.0, 1.0),
        initial_thrust: 0.0,
        initial_delta: 0.0,
        allocation: Allocation::SurgeYaw,
        time_constant: 0.0,
    }
}

fn at(thrust: f64, delta: f64) -> ActuatorOutput {
    ActuatorOutput {
        tau: waterjet_tau(thrust, delta, XD),
        thrust,
        delta,
        limited: false,
    }
}

/// The surge/yaw error of (7) at `(t, d)` for the command `(x, n)`, written from (7) directly.
fn cost(t: f64, d: f64, x: f64, n: f64) -> f64 {
    let ex = t * d.cos() - x;
    let en = XD * t * d.sin() - n;
    ex * ex + (en / XD) * (en / XD)
}

#[test]
fn surge_yaw_inverse_round_trips_through_7() {
    // Over a grid of (T, delta) inside the limits, forward and (with a bucket) reversed thrust:
    // the command (7) makes is delivered exactly, whatever the commanded sway.
    for (bucket, t_min) in [(false, 0.0), (true, -20.0)] {
        let j = jet(t_min);
        let prev = at(0.0, 0.0);
        for i in 0..=12 {
            let t = if bucket {
                -20.0 + 5.0 * f64::from(i)
            } else {
                40.0 * f64::from(i) / 12.0
            };
            for k in 0..=10 {
                let d = -0.5 + 0.1 * f64::from(k);
                let (x, n) = (t * d.cos(), XD * t * d.sin());
                let out = j.allocate_surge_yaw(&Vector3::new(x, 123.0, n), &prev, None);
                assert!((out.tau[0] - x).abs() < 1e-12, "{t} {d}: {}", out.tau);
                assert!((out.tau[2] - n).abs() < 1e-12, "{t} {d}: {}", out.tau);
                // The sway force the jet then makes: -T sin delta = -N / x_delta.
                assert!((out.tau[1] + n / XD).abs() < 1e-12);
                // On the edge of the box (delta = +-delta_max, T = thrust_max or thrust_min),
                // atan2 or hypot may land an ulp outside: then the limits clamp it (to the
                // same force, to rounding).
                let edge = (d.abs() - 0.5).abs() < 1e-12 || t == 40.0 || t == t_min;
                assert!(!out.limited || edge, "{t} {d}");
                if t != 0.0 {
                    assert!((out.thrust - t).abs() < 1e-12 && (out.delta - d).abs() < 1e-12);
                }
            }
        }
    }
}

#[test]
fn surge_yaw_x_negative_needs_the_bucket() {
    let (x, n) = (-12.0, 1.5);
    // With a bucket: the reversed solution, exact.
    let out = jet(-20.0).allocate_surge_yaw(&Vector3::new(x, 0.0, n), &at(0.0, 0.0), None);
    let r = x.hypot(n / XD);
    assert!((out.thrust + r).abs() < 1e-12);
    assert!((out.delta - (-n / XD).atan2(-x)).abs() < 1e-15);
    assert!((out.tau[0] - x).abs() < 1e-12 && (out.tau[2] - n).abs() < 1e-12);
    assert!(!out.limited);
    // Without: the forward branch at the angle limit nearer the command, the thrust its
    // projection, T* = X cos(0.5) + (N / x_delta) sin(0.5) = -12 * 0.87758 + 2.22717 * 0.47943
    // < 0, clamped to thrust_min = 0: no thrust at all.
    let out = jet(0.0).allocate_surge_yaw(&Vector3::new(x, 0.0, n), &at(0.0, 0.0), None);
    assert_eq!((out.thrust, out.delta), (0.0, 0.5));
    assert_eq!(out.tau, waterjet_tau(0.0, 0.5, XD));
    assert!(out.limited);
    // A small reverse with a large yaw moment: T* > 0 at delta = -0.5 (N < 0).
    let (x, n) = (-1.0, -6.0);
    let out = jet(0.0).allocate_surge_yaw(&Vector3::new(x, 0.0, n), &at(0.0, 0.0), None);
    let t_star = x * 0.5f64.cos() + (n / XD) * (-0.5f64).sin();
    assert_eq!(out.delta, -0.5);
    assert!(
        (out.thrust - t_star).abs() < 1e-14 && t_star > 0.0,
        "{t_star}"
    );
}

#[test]
fn surge_yaw_at_the_angle_and_thrust_limits() {
    let j = jet(0.0);
    let prev = at(0.0, 0.0);
    // Angle: the command needs delta = 0.8 > 0.5 at T = 20.
    let (x, n) = (20.0 * 0.8f64.cos(), XD * 20.0 * 0.8f64.sin());
    let out = j.allocate_surge_yaw(&Vector3::new(x, 0.0, n), &prev, None);
    assert_eq!(out.delta, 0.5);
    // On delta = 0.5 the best T is the projection: 20 cos(0.8 - 0.5).
    assert!((out.thrust - 20.0 * 0.3f64.cos()).abs() < 1e-12);
    assert!(out.limited);
    // Thrust: 60 N at delta = 0.2 asked, 40 N delivered at the same angle.
    let (x, n) = (60.0 * 0.2f64.cos(), XD * 60.0 * 0.2f64.sin());
    let out = j.allocate_surge_yaw(&Vector3::new(x, 0.0, n), &prev, None);
    assert_eq!(out.thrust, 40.0);
    assert!((out.delta - 0.2).abs() < 1e-15);
    // Reversing bucket down to -10 N, -30 N asked at delta = 0.1.
    let jb = jet(-10.0);
    let (x, n) = (-30.0 * 0.1f64.cos(), -XD * 30.0 * 0.1f64.sin());
    let out = jb.allocate_surge_yaw(&Vector3::new(x, 0.0, n), &prev, None);
    assert_eq!(out.thrust, -10.0);
    assert!((out.delta - 0.1).abs() < 1e-15);
}

/// The admissible box searched on a grid: nothing in it is nearer the command than the
/// delivered pair, which lies in the box.
fn check_against_grid(
    j: &WaterJet,
    cmd: &Vector3<f64>,
    prev: &ActuatorOutput,
    period: Option<f64>,
) {
    let out = j.allocate_surge_yaw(cmd, prev, period);
    let ((t_lo, t_hi), (d_lo, d_hi)) = j.intervals(prev, period);
    assert!(
        (t_lo..=t_hi).contains(&out.thrust),
        "{} not in [{t_lo}, {t_hi}]",
        out.thrust
    );
    assert!(
        (d_lo..=d_hi).contains(&out.delta),
        "{} not in [{d_lo}, {d_hi}]",
        out.delta
    );
    assert_eq!(out.tau, waterjet_tau(out.thrust, out.delta, XD));
    let best = cost(out.thrust, out.delta, cmd[0], cmd[2]);
    const G: i32 = 300;
    for i in 0..=G {
        let t = t_lo + (t_hi - t_lo) * f64::from(i) / f64::from(G);
        for k in 0..=G {
            let d = d_lo + (d_hi - d_lo) * f64::from(k) / f64::from(G);
            let c = cost(t, d, cmd[0], cmd[2]);
            assert!(
                c >= best - 1e-9 * (1.0 + best),
                "{cmd}: ({t}, {d}) gives {c} < {best} at ({}, {})",
                out.thrust,
                out.delta
            );
        }
    }
}

#[test]
fn surge_yaw_delivers_the_nearest_admissible_force() {
    let commands = [
        Vector3::new(30.0, 0.0, 12.0),
        Vector3::new(-25.0, 0.0, -3.0),
        Vector3::new(-2.0, 0.0, 8.0),
        Vector3::new(5.0, 0.0, -20.0),
        Vector3::new(80.0, 0.0, 1.0),
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(-50.0, 0.0, 0.0),
    ];
    let mut rated = jet(-15.0);
    rated.thrust_rate = 50.0;
    rated.delta_rate = 2.0;
    let cases = [
        (jet(0.0), at(0.0, 0.0), None),
        (jet(-15.0), at(0.0, 0.0), None),
        // Rate limits around a previous output: T in [7.5, 12.5], delta in [0, 0.2].
        (rated.clone(), at(10.0, 0.1), Some(0.05)),
        // ... around a reversed one: T in [-6.5, -1.5], delta in [-0.5, -0.3].
        (rated.clone(), at(-4.0, -0.4), Some(0.05)),
        // ... straddling zero thrust: both branches compete.
        (rated, at(1.0, 0.45), Some(0.05)),
    ];
    for (j, prev, period) in &cases {
        for cmd in &commands {
            check_against_grid(j, cmd, prev, *period);
        }
    }
}

#[test]
fn surge_yaw_ignores_the_commanded_sway() {
    let j = jet(-10.0);
    let prev = at(3.0, 0.2);
    for cmd in [Vector3::new(10.0, 0.0, 2.0), Vector3::new(-50.0, 0.0, 9.0)] {
        let mut with_sway = cmd;
        with_sway[1] = -77.0;
        assert_eq!(
            j.allocate_surge_yaw(&cmd, &prev, None),
            j.allocate_surge_yaw(&with_sway, &prev, None)
        );
    }
    // And the actuator dispatches on the setting.
    let act = Actuator::WaterJet(j.clone());
    assert_eq!(
        act.apply(&Vector3::new(10.0, 5.0, 2.0), &prev, None),
        j.allocate_surge_yaw(&Vector3::new(10.0, 5.0, 2.0), &prev, None)
    );
    let mut ls = j.clone();
    ls.allocation = Allocation::LeastSquares;
    assert_eq!(
        Actuator::WaterJet(ls.clone()).apply(&Vector3::new(10.0, 5.0, 2.0), &prev, None),
        ls.allocate(&Vector3::new(10.0, 5.0, 2.0), &prev, None)
    );
}

#[test]
fn lag_step_response_is_the_exponential_at_control_instants() {
    let (tau_t, h) = (0.5, 0.1);
    for allocation in [Allocation::SurgeYaw, Allocation::LeastSquares] {
        let mut j = jet(0.0);
        j.time_constant = tau_t;
        j.allocation = allocation;
        let act = Actuator::WaterJet(j.clone());
        act.validate(true).unwrap();
        // A step to (T, delta) = (10, 0.3), realisable: the allocation gives it exactly.
        let cmd = waterjet_tau(10.0, 0.3, XD);
        let mut out = act.initial();
        for k in 1..=60 {
            out = act.apply(&cmd, &out, Some(h));
            let g = 1.0 - (-f64::from(k) * h / tau_t).exp();
            assert!((out.thrust - 10.0 * g).abs() < 1e-12, "{k}: {}", out.thrust);
            assert!((out.delta - 0.3 * g).abs() < 1e-12, "{k}: {}", out.delta);
            assert_eq!(out.tau, waterjet_tau(out.thrust, out.delta, XD));
        }
    }
}

#[test]
fn lag_comes_after_the_limits_and_keeps_them() {
    // Rate 20 N/s over 0.1 s: the allocation asks at most 2 N more than the previous output,
    // the lag delivers a fraction alpha of that.
    let (tau_t, h) = (0.3, 0.1);
    let mut j = jet(0.0);
    j.time_constant = tau_t;
    j.thrust_rate = 20.0;
    let act = Actuator::WaterJet(j.clone());
    let cmd = waterjet_tau(35.0, 0.0, XD);
    let alpha = 1.0 - (-h / tau_t).exp();
    let mut out = act.initial();
    for _ in 0..200 {
        let next = act.apply(&cmd, &out, Some(h));
        let limited = (out.thrust + 20.0 * h).min(35.0);
        let expected = out.thrust + alpha * (limited - out.thrust);
        assert!((next.thrust - expected).abs() < 1e-12);
        assert!(next.thrust - out.thrust <= 20.0 * h && next.thrust <= 40.0);
        out = next;
    }
    assert!((out.thrust - 35.0).abs() < 1e-9);
    // Continuous-time control: the lag is not applied (and validate refuses it).
    let free = Actuator::WaterJet(jet(0.0));
    assert_eq!(
        act.apply(&cmd, &act.initial(), None),
        free.apply(&cmd, &free.initial(), None)
    );
}

#[test]
fn time_constant_and_allocation_are_checked() {
    let mut j = jet(0.0);
    j.time_constant = 0.2;
    let act = Actuator::WaterJet(j.clone());
    act.validate(true).unwrap();
    let err = act.validate(false).unwrap_err();
    assert_eq!(
        err.to_string(),
        "actuator.time_constant: a first-order lag needs sampled-data control (a control \
         period), where it is discretised exactly over the period; with continuous-time control \
         set time_constant = 0, got 0.2"
    );
    assert_eq!(err.parameter().as_deref(), Some("actuator.time_constant"));
    for (bad, text) in [(-1.0, "-1"), (f64::NAN, "NaN"), (f64::INFINITY, "inf")] {
        j.time_constant = bad;
        assert_eq!(
            Actuator::WaterJet(j.clone())
                .validate(true)
                .unwrap_err()
                .to_string(),
            format!("actuator.time_constant: must be finite and >= 0, got {text}")
        );
    }
    // Through the schema: defaults, a bad choice, and the written form.
    let value = |extra: Vec<(String, Value)>| {
        let mut pairs = vec![
            ("kind".to_string(), Value::Str("waterjet".into())),
            ("thrust_max".to_string(), Value::Float(40.0)),
        ];
        pairs.extend(extra);
        Value::Map(pairs)
    };
    match from_settings(&value(vec![])).unwrap() {
        Actuator::WaterJet(w) => {
            assert_eq!(w.allocation, Allocation::LeastSquares);
            assert_eq!(w.time_constant, 0.0);
        }
        other => panic!("{other:?}"),
    }
    let written = normalise(&value(vec![(
        "allocation".into(),
        Value::Str("surge_yaw".into()),
    )]))
    .unwrap();
    assert_eq!(
        written.get("allocation"),
        Some(&Value::Str("surge_yaw".into()))
    );
    assert_eq!(written.get("time_constant"), Some(&Value::Float(0.0)));
    let err = from_settings(&value(vec![(
        "allocation".into(),
        Value::Str("exact".into()),
    )]))
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "actuator.allocation: expected 'least_squares' or 'surge_yaw', got 'exact'"
    );
}

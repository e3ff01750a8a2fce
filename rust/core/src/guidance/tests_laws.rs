//! Tests of the guidance laws (hand-computed points, a kinematic closed loop under a current
//! with its predicted offsets) and of the heading reference filter (analytic step responses).

use super::tests::{f, map, points, s};
use super::*;
use std::f64::consts::TAU;

fn law(value: Value) -> Guidance {
    let settings: LawSettings = schema::read(&value, "law", &[]).unwrap();
    Guidance::from_settings(&settings, "law").unwrap()
}

fn point(pi_p: f64, e: f64) -> PathPoint {
    PathPoint {
        leg: 0,
        pi_p,
        s: 0.0,
        s_total: 0.0,
        e,
        curvature: 0.0,
        speed: 1.0,
        finished: false,
    }
}

#[test]
fn each_law_at_hand_computed_points() {
    // lookahead 4 m + 0.5 s * 2 m/s: Delta = 5 m; pi_p = 0.3, e = 2.
    let common = [("lookahead", f(4.0)), ("lookahead_time", f(0.5))];
    let with = |kind: &str, extra: &[(&str, Value)]| {
        let mut pairs = vec![("kind", s(kind))];
        pairs.extend(common.iter().cloned());
        pairs.extend(extra.iter().cloned());
        law(map(&pairs))
    };
    let los = with("los", &[]);
    assert_eq!(los.delta(2.0), 5.0);
    let pp = point(0.3, 2.0);
    // LOS: 0.3 - atan(0.4).
    let (psi_d, dot) = los.heading(&pp, 2.0, 123.0);
    assert!((psi_d - -0.08050637711236491).abs() < 1e-15 && dot == 0.0);
    // ILOS, kappa = 0.5, e_int = 1: 0.3 - atan(2.5 / 5); e_int-dot = 5 * 2 / (25 + 6.25).
    let ilos = with("ilos", &[("kappa", f(0.5))]);
    let (psi_d, dot) = ilos.heading(&pp, 2.0, 1.0);
    assert!((psi_d - -0.1636476090008061).abs() < 1e-15);
    assert!((dot - 0.32).abs() < 1e-15);
    // ALOS, gamma = 0.1, beta_hat = 0.05: 0.3 - 0.05 - atan(0.4); 0.1 * 5 * 2 / sqrt(29).
    let alos = with("alos", &[("gamma", f(0.1))]);
    let (psi_d, dot) = alos.heading(&pp, 2.0, 0.05);
    assert!((psi_d - -0.1305063771123649).abs() < 1e-15);
    assert!((dot - 0.18569533817705186).abs() < 1e-15);
    // psi_d is wrapped: pi_p = 3, e = -10, Delta = 1 gives 3 + atan(10) - 2 pi.
    let sharp = law(map(&[("kind", s("los")), ("lookahead", f(1.0))]));
    let (psi_d, _) = sharp.heading(&point(3.0, -10.0), 0.0, 0.0);
    assert!((psi_d - -1.8120576328758515).abs() < 1e-15);
}

#[test]
fn the_states_integrate_toward_the_side_of_the_error() {
    let ilos = law(map(&[
        ("kind", s("ilos")),
        ("lookahead", f(5.0)),
        ("kappa", f(0.3)),
    ]));
    let alos = law(map(&[
        ("kind", s("alos")),
        ("lookahead", f(5.0)),
        ("gamma", f(0.02)),
    ]));
    for g in [ilos, alos] {
        for state in [-0.4, 0.0, 0.4] {
            let (_, up) = g.heading(&point(1.0, 0.7), 1.0, state);
            let (_, down) = g.heading(&point(1.0, -0.7), 1.0, state);
            let (_, none) = g.heading(&point(1.0, 0.0), 1.0, state);
            assert!(up > 0.0 && down < 0.0 && none == 0.0, "{g:?} at {state}");
        }
    }
    // The initial states are settings.
    let g = law(map(&[
        ("kind", s("alos")),
        ("lookahead", f(5.0)),
        ("gamma", f(0.02)),
        ("beta_hat0", f(0.1)),
    ]));
    assert_eq!(g.initial_state, 0.1);
}

/// A point moving through the water at `u_w` with its heading equal to the law's `psi_d`, in a
/// current `v_c` to the east, across a leg heading north from the origin; RK4 of `[x, y, z]`
/// for `t_final` s. Returns the states and the last heading.
fn kinematic_run(g: &Guidance, y0: f64, u_w: f64, v_c: f64, t_final: f64) -> ([f64; 3], f64) {
    let path = path_from_settings(&map(&[
        ("kind", s("waypoints")),
        ("waypoints", points(&[[0.0, 0.0], [1e6, 0.0]])),
        ("speed", f(1.0)),
    ]))
    .unwrap();
    let heading = |x: &[f64; 3]| {
        let pp = path.locate(0, x[0], x[1]);
        // The speed over ground depends on the heading: a fixed point (Delta's speed term).
        let mut sog = u_w;
        let mut out = (0.0, 0.0);
        let rounds = if g.lookahead_time > 0.0 { 60 } else { 1 };
        for _ in 0..rounds {
            out = g.heading(&pp, sog, x[2]);
            let (sn, cs) = out.0.sin_cos();
            sog = (u_w * cs).hypot(u_w * sn + v_c);
        }
        out
    };
    let rhs = |x: &[f64; 3]| {
        let (psi, z_dot) = heading(x);
        [u_w * psi.cos(), u_w * psi.sin() + v_c, z_dot]
    };
    let dt = 0.05;
    let mut x = [0.0, y0, g.initial_state];
    let add = |x: &[f64; 3], k: &[f64; 3], h: f64| std::array::from_fn(|i| x[i] + h * k[i]);
    for _ in 0..(t_final / dt).round() as usize {
        let k1 = rhs(&x);
        let k2 = rhs(&add(&x, &k1, dt / 2.0));
        let k3 = rhs(&add(&x, &k2, dt / 2.0));
        let k4 = rhs(&add(&x, &k3, dt));
        x = std::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    (x, heading(&x).0)
}

#[test]
fn los_settles_at_the_offset_its_equation_predicts_under_a_current() {
    let (u_w, v_c) = (1.0f64, 0.2f64);
    // Course along the path needs the crab angle beta = asin(v_c / u_w): heading -beta, and
    // LOS gives it at e = Delta tan(beta) = Delta v_c / sqrt(u_w^2 - v_c^2).
    let beta = (v_c / u_w).asin();
    let sog = (u_w * u_w - v_c * v_c).sqrt();
    for (lookahead, lookahead_time) in [(5.0, 0.0), (3.0, 4.0)] {
        let g = law(map(&[
            ("kind", s("los")),
            ("lookahead", f(lookahead)),
            ("lookahead_time", f(lookahead_time)),
        ]));
        let delta = lookahead + lookahead_time * sog;
        let want = delta * v_c / sog;
        let (x, psi) = kinematic_run(&g, 0.0, u_w, v_c, 600.0);
        assert!(
            (x[1] - want).abs() < 1e-6,
            "Delta = {delta}: e = {} vs {want}",
            x[1]
        );
        // The measured crab angle: course (north, the path) minus heading.
        let crab = 0.0 - psi;
        assert!((crab - beta).abs() < 1e-7);
        assert!((x[1] - delta * crab.tan()).abs() < 1e-6);
    }
}

#[test]
fn ilos_and_alos_drive_the_error_below_a_millimetre_under_a_current() {
    let (u_w, v_c, delta) = (1.0f64, 0.2f64, 5.0);
    let beta = (v_c / u_w).asin();
    let ilos = law(map(&[
        ("kind", s("ilos")),
        ("lookahead", f(delta)),
        ("kappa", f(0.25)),
    ]));
    let alos = law(map(&[
        ("kind", s("alos")),
        ("lookahead", f(delta)),
        ("gamma", f(0.01)),
    ]));
    // From 3 m to port of the path.
    let (x, _) = kinematic_run(&ilos, -3.0, u_w, v_c, 400.0);
    assert!(x[1].abs() < 1e-3, "ILOS: e = {}", x[1]);
    // At rest: kappa e_int = Delta tan(beta).
    assert!((0.25 * x[2] - delta * beta.tan()).abs() < 1e-3);
    let (x, _) = kinematic_run(&alos, -3.0, u_w, v_c, 400.0);
    assert!(x[1].abs() < 1e-3, "ALOS: e = {}", x[1]);
    assert!((x[2] - beta).abs() < 1e-3, "beta_hat = {} vs {beta}", x[2]);
    // Where LOS stays off by about 1 m.
    let los = law(map(&[("kind", s("los")), ("lookahead", f(delta))]));
    assert!(kinematic_run(&los, -3.0, u_w, v_c, 400.0).0[1] > 1.0);
}

#[test]
fn without_a_current_a_point_started_on_the_path_stays_on_it() {
    for kind in [("los", "kappa"), ("ilos", "kappa"), ("alos", "gamma")] {
        let mut pairs = vec![("kind", s(kind.0)), ("lookahead", f(4.0))];
        if kind.0 != "los" {
            pairs.push((kind.1, f(0.5)));
        }
        let (x, psi) = kinematic_run(&law(map(&pairs)), 0.0, 1.0, 0.0, 100.0);
        assert_eq!((x[1], x[2], psi), (0.0, 0.0, 0.0), "{}", kind.0);
        assert!((x[0] - 100.0).abs() < 1e-9);
    }
}

// ---- the heading reference filter ----

fn filter(wn: f64, zeta: f64) -> HeadingFilter {
    HeadingFilter::from_settings(
        &HeadingFilterSettings {
            natural_frequency: wn,
            damping: zeta,
        },
        "heading_filter",
    )
    .unwrap()
}

/// RK4 of the filter from `psi_f(0) = psi0` at rest, the command `psi_d` held: `[psi_f, r_f]`
/// at each step, with `r_f-dot`.
fn step_response(h: &HeadingFilter, psi0: f64, psi_d: f64, dt: f64, n: usize) -> Vec<[f64; 3]> {
    let mut x = HeadingFilter::initial_state(psi0);
    let rhs = |x: [f64; 2]| h.evaluate(psi_d, x).1;
    let mut out = Vec::with_capacity(n + 1);
    for _ in 0..=n {
        let (r, _) = h.evaluate(psi_d, x);
        out.push([r.psi, r.r, r.r_dot]);
        let k1 = rhs(x);
        let k2 = rhs([x[0] + dt / 2.0 * k1[0], x[1] + dt / 2.0 * k1[1]]);
        let k3 = rhs([x[0] + dt / 2.0 * k2[0], x[1] + dt / 2.0 * k2[1]]);
        let k4 = rhs([x[0] + dt * k3[0], x[1] + dt * k3[1]]);
        x = std::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    out
}

#[test]
fn a_critically_damped_step_response_is_the_analytic_one() {
    let (wn, a, dt) = (0.5, 1.0, 0.01);
    let h = filter(wn, 1.0);
    for (k, [psi, r, _]) in step_response(&h, 0.0, a, dt, 2000).into_iter().enumerate() {
        let t = k as f64 * dt;
        let decay = (-wn * t).exp();
        assert!(
            (psi - a * (1.0 - (1.0 + wn * t) * decay)).abs() < 1e-9,
            "t = {t}"
        );
        assert!((r - a * wn * wn * t * decay).abs() < 1e-9, "t = {t}");
    }
    // An under-damped one too: zeta = 0.5.
    let (zeta, wd) = (0.5, wn * 0.75f64.sqrt());
    let h = filter(wn, zeta);
    for (k, [psi, _, _]) in step_response(&h, 0.0, a, dt, 2000).into_iter().enumerate() {
        let t = k as f64 * dt;
        let decay = (-zeta * wn * t).exp();
        let want = a
            * (1.0 - decay * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()));
        assert!((psi - want).abs() < 1e-9, "t = {t}");
    }
}

#[test]
fn the_filter_turns_the_short_way_across_pi() {
    let (wn, dt) = (0.8, 0.01);
    let h = filter(wn, 1.0);
    // From 3 rad to -3 rad: the error wraps to 2 pi - 6 > 0 (through pi), not -6.
    let (r, dot) = h.evaluate(-3.0, [3.0, 0.0]);
    assert_eq!((r.psi, r.r), (3.0, 0.0));
    assert_eq!(r.r_dot, wn * wn * (TAU - 6.0));
    assert_eq!(dot, [0.0, r.r_dot]);
    let a = TAU - 6.0;
    for (k, [psi, _, _]) in step_response(&h, 3.0, -3.0, dt, 1500)
        .into_iter()
        .enumerate()
    {
        let t = k as f64 * dt;
        let want = 3.0 + a * (1.0 - (1.0 + wn * t) * (-wn * t).exp());
        assert!((psi - want).abs() < 1e-9, "t = {t}: {psi} vs {want}");
        assert!((3.0..TAU - 3.0 + 1e-12).contains(&psi), "t = {t}: {psi}"); // past pi, not back
    }
    // Damping acts on r_f: r_f-dot = wn^2 wrap(.) - 2 zeta wn r_f.
    let (r, _) = filter(2.0, 0.7).evaluate(1.0, [0.5, 0.3]);
    assert!((r.r_dot - (4.0 * 0.5 - 2.0 * 0.7 * 2.0 * 0.3)).abs() < 1e-15);
    // No filter: the command itself, no rate, no state.
    let (r, dot) = heading_filter::reference(None, 0.7, [5.0, 6.0]);
    assert_eq!((r.psi, r.r, r.r_dot, dot), (0.7, 0.0, 0.0, [0.0, 0.0]));
}

// ---- the whole guidance ----

#[test]
fn the_guidance_system_composes_path_law_and_filter() {
    let value = map(&[
        (
            "path",
            map(&[
                ("kind", s("waypoints")),
                (
                    "waypoints",
                    points(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]),
                ),
                ("speed", f(0.8)),
                ("switch_radius", f(2.0)),
            ]),
        ),
        (
            "law",
            map(&[
                ("kind", s("alos")),
                ("lookahead", f(4.0)),
                ("lookahead_time", f(2.0)),
                ("gamma", f(0.05)),
                ("beta_hat0", f(0.02)),
            ]),
        ),
        (
            "heading_filter",
            map(&[("natural_frequency", f(0.4)), ("damping", f(0.9))]),
        ),
    ]);
    let g = from_settings(&value, "guidance").unwrap();
    assert_eq!(GUIDANCE_STATES, 3);
    assert_eq!(g.initial_state(0.25), [0.02, 0.25, 0.0]);
    let eta = Vector3::new(5.0, 1.0, 0.1);
    let nu = Vector3::new(0.6, 0.8, 0.05); // speed over ground 1: Delta = 6
    let z = [0.03, 0.2, 0.01];
    let (out, dot) = g.evaluate(0, &eta, &nu, &z);
    // By hand: e = 1, pi_p = 0; psi_d = -0.03 - atan(1/6); beta_hat-dot = 0.05 * 6 / sqrt(37).
    let psi_d = -0.03 - (1.0f64 / 6.0).atan();
    assert!((out.psi_d - psi_d).abs() < 1e-15);
    assert_eq!(
        (out.point.e, out.point.speed, out.point.pi_p),
        (1.0, 0.8, Some(0.0))
    );
    assert_eq!(g.path.locate(0, 5.0, 1.0).s, 5.0);
    assert!((dot[0] - 0.3 / 37f64.sqrt()).abs() < 1e-15);
    let r_dot = 0.16 * (psi_d - 0.2) - 2.0 * 0.9 * 0.4 * 0.01;
    assert_eq!((out.reference.psi, out.reference.r), (0.2, 0.01));
    assert!((out.reference.r_dot - r_dot).abs() < 1e-15);
    assert_eq!(dot[1], 0.01);
    assert!((dot[2] - r_dot).abs() < 1e-15);
    // The switch: 2 m before the first waypoint.
    assert_eq!(g.advance(0, &Vector3::new(7.9, 0.0, 0.0)), 0);
    assert_eq!(g.advance(0, &Vector3::new(8.0, 0.0, 0.0)), 1);
    // Without a filter the filter's states are unused zeros.
    let Value::Map(mut pairs) = value else {
        unreachable!()
    };
    pairs.retain(|(k, _)| k != "heading_filter");
    let g = from_settings(&Value::Map(pairs), "guidance").unwrap();
    assert_eq!(g.initial_state(0.25), [0.02, 0.0, 0.0]);
    let (out, dot) = g.evaluate(0, &eta, &nu, &[0.03, 0.0, 0.0]);
    assert_eq!((out.reference.psi, out.reference.r), (out.psi_d, 0.0));
    assert_eq!((dot[1], dot[2]), (0.0, 0.0));
}

//! Tests of the path geometry and the settings (hand-computed cases, exact messages). The laws'
//! and the filter's tests are in `tests_laws.rs`.

use super::*;
use crate::kinematics::wrap_angle;
use crate::trajectory::PaperPath;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

// ---- plain data, as a front end hands it over ----

pub(super) fn s(x: &str) -> Value {
    Value::Str(x.into())
}

pub(super) fn f(x: f64) -> Value {
    Value::Float(x)
}

pub(super) fn map(pairs: &[(&str, Value)]) -> Value {
    Value::Map(
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect(),
    )
}

pub(super) fn points(p: &[[f64; 2]]) -> Value {
    Value::List(
        p.iter()
            .map(|q| Value::List(vec![f(q[0]), f(q[1])]))
            .collect(),
    )
}

fn waypoints(p: &[[f64; 2]], speed: f64, radius: f64) -> Value {
    map(&[
        ("kind", s("waypoints")),
        ("waypoints", points(p)),
        ("speed", f(speed)),
        ("switch_radius", f(radius)),
    ])
}

fn path(value: &Value) -> Path {
    path_from_settings(value).unwrap()
}

fn refused(value: &Value) -> String {
    path_from_settings(value).unwrap_err().to_string()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

// ---- geometry of straight legs ----

#[test]
fn a_waypoint_path_without_a_speed_takes_the_default() {
    let value = map(&[
        ("kind", s("waypoints")),
        ("waypoints", points(&[[0.0, 0.0], [5.0, 0.0]])),
    ]);
    let p = path(&value);
    assert_eq!(
        p.locate(0, 1.0, 0.0).speed,
        crate::guidance::path::WAYPOINT_SPEED
    );
}

#[test]
fn cross_track_sign_and_along_track_for_legs_north_east_and_south_west() {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    // (leg end from the origin, point, s, e): e > 0 to starboard.
    let cases = [
        // North: starboard is east (+y).
        ([10.0, 0.0], [3.0, 2.0], 3.0, 2.0),
        ([10.0, 0.0], [3.0, -2.0], 3.0, -2.0),
        // East: starboard is south (-x).
        ([0.0, 10.0], [-1.0, 4.0], 4.0, 1.0),
        ([0.0, 10.0], [1.0, 4.0], 4.0, -1.0),
        // South-west: starboard is north-west.
        ([-6.0, -6.0], [1.0, -1.0], 0.0, 2.0 * h),
        ([-6.0, -6.0], [-4.0, -2.0], 6.0 * h, -2.0 * h),
    ];
    for (end, p, s_want, e_want) in cases {
        let pp = path(&waypoints(&[[0.0, 0.0], end], 1.0, 0.0)).locate(0, p[0], p[1]);
        assert!(close(pp.s, s_want, 1e-12), "{end:?} {p:?}: s = {}", pp.s);
        assert!(close(pp.e, e_want, 1e-12), "{end:?} {p:?}: e = {}", pp.e);
        assert_eq!(pp.pi_p, end[1].atan2(end[0]));
        assert_eq!(
            (pp.curvature, pp.speed, pp.leg, pp.finished),
            (0.0, 1.0, 0, false)
        );
    }
    // The path angles of the three: 0, pi/2, -3 pi/4.
    let sw = path(&waypoints(&[[0.0, 0.0], [-6.0, -6.0]], 1.0, 0.0)).locate(0, 0.0, 0.0);
    assert!(close(sw.pi_p, -3.0 * FRAC_PI_4, 1e-15));
}

#[test]
fn s_total_adds_the_legs_before() {
    // Legs of 10, 5 and 10 m; (7, 9) is on the third leg, 5 m along it.
    let p = path(&waypoints(
        &[[0.0, 0.0], [10.0, 0.0], [10.0, 5.0], [4.0, 13.0]],
        1.5,
        0.0,
    ));
    assert_eq!(p.legs(), 3);
    assert_eq!(p.length(), 25.0);
    let pp = p.locate(2, 7.0, 9.0);
    assert!(close(pp.s, 5.0, 1e-12) && close(pp.s_total, 20.0, 1e-12));
    assert!(close(pp.e, 0.0, 1e-12));
    assert!(close(pp.pi_p, 8f64.atan2(-6.0), 1e-15));
    // The same point on the first leg: 7 m along, 9 m to starboard.
    let pp = p.locate(0, 7.0, 9.0);
    assert_eq!((pp.s, pp.s_total, pp.e), (7.0, 7.0, 9.0));
}

#[test]
fn switching_exactly_at_the_radius_and_several_legs_at_once() {
    let p = path(&waypoints(
        &[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [20.0, 10.0]],
        1.0,
        2.0,
    ));
    // L - s = 2 = R exactly: switches; a hair before: does not.
    assert_eq!(p.advance(0, 8.0, 0.5), 1);
    assert_eq!(p.advance(0, 8.0f64.next_down(), 0.5), 0);
    // Already past the first two legs' ends: two switches in one call; the third leg's 5 m left
    // are more than R.
    assert_eq!(p.advance(0, 15.0, 10.0), 2);
    // Within R of the last waypoint: finished (index legs()).
    assert_eq!(p.advance(0, 19.0, 10.0), 3);
    assert_eq!(p.advance(3, 0.0, 0.0), 3);
    // A leg index is never lowered.
    assert_eq!(p.advance(2, 0.0, 0.0), 2);
}

#[test]
fn a_path_that_doubles_back_is_followed_on_the_leg_held() {
    // A -> B -> A: every point of AB lies on both legs.
    let p = path(&waypoints(&[[0.0, 0.0], [10.0, 0.0], [0.0, 0.0]], 1.0, 1.0));
    let mut leg = 0;
    let mut legs = Vec::new();
    // Out along y = 0.3, then back along y = 0.3.
    let out = (0..=19).map(|i| 0.5 * i as f64);
    let back = (1..=19).rev().map(|i| 0.5 * i as f64);
    for x in out.chain(back) {
        leg = p.advance(leg, x, 0.3);
        legs.push((x, leg));
        if (2.0..8.0).contains(&x) && legs.len() > 19 {
            // On the way back: the second leg (heading south), where y = 0.3 is to port.
            let pp = p.locate(leg, x, 0.3);
            assert_eq!((pp.leg, pp.pi_p), (1, PI));
            assert!(close(pp.e, -0.3, 1e-12) && close(pp.s, 10.0 - x, 1e-12));
            assert!(close(pp.s_total, 20.0 - x, 1e-12));
        }
    }
    // Switched at x = 9 (1 m left), finished at x = 1 on the way back.
    let first_switch = legs.iter().position(|&(_, k)| k == 1).unwrap();
    assert_eq!(legs[first_switch].0, 9.0);
    assert!(legs[first_switch..37].iter().all(|&(_, k)| k == 1));
    assert_eq!((legs[37], legs[38]), ((1.0, 2), (0.5, 2)));
    assert_eq!(legs.len(), 39);
}

#[test]
fn after_the_last_waypoint_hold_or_stop() {
    for (after, speed) in [("hold", 2.0), ("stop", 0.0)] {
        let value = map(&[
            ("kind", s("waypoints")),
            (
                "waypoints",
                points(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]),
            ),
            ("speed", Value::List(vec![f(1.0), f(2.0)])),
            ("switch_radius", f(1.0)),
            ("after_last", s(after)),
        ]);
        let p = path(&value);
        assert_eq!(p.locate(0, 1.0, 0.0).speed, 1.0);
        assert_eq!(p.locate(1, 10.0, 1.0).speed, 2.0);
        assert_eq!(p.advance(1, 10.2, 9.0), 2);
        // Past the end: the last leg's line extended (bearing east), the last leg reported.
        let pp = p.locate(2, 10.5, 14.0);
        assert_eq!(pp.leg, 1);
        assert!(pp.finished);
        assert_eq!((pp.pi_p, pp.curvature, pp.speed), (FRAC_PI_2, 0.0, speed));
        assert!(close(pp.s, 14.0, 1e-12) && close(pp.s_total, 24.0, 1e-12));
        assert!(close(pp.e, -0.5, 1e-12), "{}", pp.e);
    }
}

// ---- arcs ----

/// One arc of radius 10 from the origin heading north, turning by `angle`, then a line of 5 m.
fn arc_path(angle: f64) -> Path {
    path(&map(&[
        ("kind", s("segments")),
        ("start", Value::List(vec![f(0.0), f(0.0), f(0.0)])),
        (
            "segments",
            Value::List(vec![
                map(&[("kind", s("arc")), ("radius", f(10.0)), ("angle", f(angle))]),
                map(&[("kind", s("line")), ("length", f(5.0))]),
            ]),
        ),
        ("speed", f(1.0)),
    ]))
}

#[test]
fn an_arc_is_located_by_radial_projection() {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    // Clockwise (to starboard): the centre is at (0, 10), east of the start.
    let p = arc_path(FRAC_PI_2);
    assert!(close(p.length(), 5.0 * PI + 5.0, 1e-12));
    for (rho, e) in [(10.0, 0.0), (8.0, 2.0), (12.0, -2.0)] {
        // At 45 degrees round: the closest point is (10 h, 10 - 10 h).
        let pp = p.locate(0, rho * h, 10.0 - rho * h);
        assert!(close(pp.e, e, 1e-12), "rho = {rho}: e = {}", pp.e);
        assert!(close(pp.s, 2.5 * PI, 1e-12) && close(pp.pi_p, FRAC_PI_4, 1e-15));
        assert_eq!(pp.curvature, 0.1);
    }
    // Counter-clockwise: centre (0, -10); inside the turn is to port.
    let p = arc_path(-FRAC_PI_2);
    let pp = p.locate(0, 8.0 * h, -10.0 + 8.0 * h);
    assert!(close(pp.e, -2.0, 1e-12) && close(pp.s, 2.5 * PI, 1e-12));
    assert!(close(pp.pi_p, -FRAC_PI_4, 1e-15));
    assert_eq!(pp.curvature, -0.1);
    // A little behind the start: s < 0 (not nearly a full turn).
    let pp = arc_path(FRAC_PI_2).locate(0, -1.0, 0.0);
    assert!(close(pp.s, -10.0 * (0.1f64).atan(), 1e-12), "{}", pp.s);
    assert!(close(pp.e, 10.0 - 101f64.sqrt(), 1e-12));
}

#[test]
fn at_an_arcs_centre_the_start_is_taken() {
    let pp = arc_path(FRAC_PI_2).locate(0, 0.0, 10.0);
    assert_eq!((pp.s, pp.pi_p, pp.e, pp.finished), (0.0, 0.0, 10.0, false));
    let pp = arc_path(-FRAC_PI_2).locate(0, 0.0, -10.0);
    assert_eq!((pp.s, pp.pi_p, pp.e), (0.0, 0.0, -10.0));
    // Next to the centre (beyond the guard) the projection is the radial one again.
    let pp = arc_path(FRAC_PI_2).locate(0, 1e-6, 10.0);
    assert!(close(pp.s, 5.0 * PI, 1e-9) && close(pp.e, 10.0 - 1e-6, 1e-12));
}

#[test]
fn segments_switch_at_their_ends_and_the_tail_is_the_end_tangent() {
    let p = arc_path(FRAC_PI_2); // arc ends at (10, 10) heading east; line to (10, 15)
    let before = 0.01f64;
    let (sb, cb) = (FRAC_PI_2 - before).sin_cos();
    assert_eq!(p.advance(0, 10.0 * sb, 10.0 - 10.0 * cb), 0);
    assert_eq!(p.advance(0, 10.0, 10.0), 1);
    assert_eq!(p.advance(0, 10.0, 14.0), 1);
    assert_eq!(p.advance(0, 9.0, 15.0), 2);
    // After the end: the line's extension; north of an eastward line is to port.
    let pp = p.locate(2, 11.0, 17.0);
    assert!(pp.finished && pp.leg == 1 && pp.speed == 1.0);
    assert!(close(pp.s, 7.0, 1e-12) && close(pp.e, -1.0, 1e-12));
    assert!(close(pp.s_total, 5.0 * PI + 7.0, 1e-12));
    // A path ending in an arc: the tangent at the arc's end.
    let end_arc = path(&map(&[
        ("kind", s("segments")),
        ("start", Value::List(vec![f(0.0), f(0.0), f(0.0)])),
        (
            "segments",
            Value::List(vec![map(&[
                ("kind", s("arc")),
                ("radius", f(10.0)),
                ("angle", f(FRAC_PI_2)),
            ])]),
        ),
        ("after_last", s("stop")),
    ]));
    let pp = end_arc.locate(1, 9.0, 13.0);
    assert!(pp.finished && pp.speed == 0.0 && pp.curvature == 0.0);
    assert!(close(pp.pi_p, FRAC_PI_2, 1e-15) && close(pp.e, 1.0, 1e-12));
    assert!(close(pp.s, 5.0 * PI + 3.0, 1e-12));
}

/// The points of the paper's `PaperPath::sample(t)` lie on the named path: `e = 0`, the tangent
/// is `psi_d`, `s_total = 3 t`, the curvature is `psi_d-dot / 3`.
fn check_paper_path(name: &str, paper: PaperPath, t_end: f64, joints: &[f64]) {
    let p = path(&map(&[("kind", s("segments")), ("name", s(name))]));
    let mut leg = 0;
    let n = (t_end / 0.05).floor() as usize;
    for i in 0..=n {
        let t = i as f64 * 0.05;
        let r = paper.sample(t);
        let (x, y) = (r.eta[0], r.eta[1]);
        leg = p.advance(leg, x, y);
        let pp = p.locate(leg, x, y);
        assert!(pp.e.abs() < 1e-9, "{name} t = {t}: e = {}", pp.e);
        assert!(
            wrap_angle(pp.pi_p - r.eta[2]).abs() < 1e-9,
            "{name} t = {t}"
        );
        assert!(
            close(pp.s_total, 3.0 * t, 1e-9),
            "{name} t = {t}: {}",
            pp.s_total
        );
        if joints.iter().all(|tj| (t - tj).abs() > 1e-6) {
            assert!(
                close(pp.curvature, r.eta_dot[2] / 3.0, 1e-12),
                "{name} t = {t}"
            );
        }
        assert_eq!(pp.speed, 3.0);
        assert!(!pp.finished || i == n, "{name} t = {t}");
    }
    let r = paper.sample(t_end + 0.01);
    assert_eq!(
        p.advance(leg, r.eta[0], r.eta[1]),
        p.legs(),
        "{name} finishes at its end"
    );
    assert!(close(p.length(), 3.0 * t_end, 1e-9));
}

#[test]
fn the_paper_paths_points_lie_on_set1_and_set2() {
    use crate::trajectory::{SET1_JOINTS, SET2_JOINT};
    check_paper_path("SET1", PaperPath::Set1, 20.0 + 4.0 * PI, &SET1_JOINTS);
    check_paper_path(
        "SET2",
        PaperPath::Set2,
        20.0 * PI,
        &[SET2_JOINT / 2.0, SET2_JOINT, 1.5 * SET2_JOINT],
    );
    // A settable speed.
    let p = path(&map(&[
        ("kind", s("segments")),
        ("name", s("SET1")),
        ("speed", f(0.7)),
    ]));
    assert_eq!((p.legs(), p.locate(3, 6.0, 60.0).speed), (4, 0.7));
}

// ---- refusals ----

#[test]
fn bad_waypoint_paths_are_refused_naming_the_parameter() {
    let nan = f64::NAN;
    let two = [[0.0, 0.0], [10.0, 0.0]];
    let cases: Vec<(Value, &str)> =
        vec![
        (
            waypoints(&[[0.0, 0.0]], 1.0, 0.0),
            "path.waypoints: expected at least 2 waypoints, got 1",
        ),
        (
            waypoints(&[[0.0, 0.0], [5.0, 5.0], [5.0, 5.0]], 1.0, 0.0),
            "path.waypoints[2]: equals waypoint 1, [5, 5] (two consecutive waypoints make a \
             leg of length 0)",
        ),
        (
            waypoints(&[[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]], 1.0, 5.0),
            "path.switch_radius: must be less than the shortest leg's length, got 5 >= 5 (leg 1)",
        ),
        (
            waypoints(&[[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]], 1.0, 7.5),
            "path.switch_radius: must be less than the shortest leg's length, got 7.5 >= 5 (leg 1)",
        ),
        (
            waypoints(&two, 1.0, -1.0),
            "path.switch_radius: must be finite and >= 0, got -1",
        ),
        (waypoints(&two, 0.0, 0.0), "path.speed must be > 0, got 0"),
        (waypoints(&two, -2.0, 0.0), "path.speed must be > 0, got -2"),
        (
            waypoints(&[[0.0, 0.0], [1.0, nan]], 1.0, 0.0),
            "path.waypoints[1][1] must be finite, got NaN",
        ),
        (waypoints(&two, nan, 0.0), "path.speed must be finite, got NaN"),
        (
            waypoints(&two, 1.0, nan),
            "path.switch_radius: must be finite and >= 0, got NaN",
        ),
    ];
    for (value, message) in cases {
        assert_eq!(refused(&value), message);
    }
    let speeds = |v: Vec<f64>| {
        map(&[
            ("kind", s("waypoints")),
            ("waypoints", points(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])),
            ("speed", Value::List(v.into_iter().map(f).collect())),
        ])
    };
    assert_eq!(
        refused(&speeds(vec![1.0, -1.0])),
        "path.speed[1] must be > 0, got -1"
    );
    assert_eq!(
        refused(&speeds(vec![1.0, 1.0, 1.0])),
        "path.speed: expected one value or 2 values (one per leg), got 3 values"
    );
    // A list of one is one value for every leg.
    let p = path(&speeds(vec![0.4]));
    assert_eq!(
        (p.locate(0, 0.0, 0.0).speed, p.locate(1, 0.0, 0.0).speed),
        (0.4, 0.4)
    );
    // The radius equal to a leg's length is refused, just below it taken.
    assert!(path_from_settings(&waypoints(&two, 10f64.next_down(), 0.0)).is_ok());
}

fn segments(start: [f64; 3], segs: Vec<Value>) -> Value {
    map(&[
        ("kind", s("segments")),
        ("start", Value::List(start.iter().map(|v| f(*v)).collect())),
        ("segments", Value::List(segs)),
    ])
}

fn arc(radius: f64, angle: f64) -> Value {
    map(&[
        ("kind", s("arc")),
        ("radius", f(radius)),
        ("angle", f(angle)),
    ])
}

#[test]
fn bad_segment_paths_and_kinds_are_refused() {
    let line = map(&[("kind", s("line")), ("length", f(3.0))]);
    let cases: Vec<(Value, &str)> = vec![
        (
            segments([0.0; 3], vec![line.clone(), arc(0.0, 1.0)]),
            "path.segments[1].radius must be > 0, got 0",
        ),
        (
            segments([0.0; 3], vec![arc(-2.0, 1.0)]),
            "path.segments[0].radius must be > 0, got -2",
        ),
        (
            segments([0.0; 3], vec![arc(f64::NAN, 1.0)]),
            "path.segments[0].radius must be finite, got NaN",
        ),
        (
            segments([0.0; 3], vec![arc(1.0, 0.0)]),
            "path.segments[0].angle: expected a nonzero angle of at most pi in magnitude (a \
             longer turn is several arcs), got 0.0",
        ),
        (
            segments([0.0; 3], vec![arc(1.0, -4.0)]),
            "path.segments[0].angle: expected a nonzero angle of at most pi in magnitude (a \
             longer turn is several arcs), got -4.0",
        ),
        (
            segments([0.0, f64::NAN, 0.0], vec![line.clone()]),
            "path.start[1] must be finite, got NaN",
        ),
        (
            segments(
                [0.0; 3],
                vec![map(&[("kind", s("line")), ("length", f(0.0))])],
            ),
            "path.segments[0].length must be > 0, got 0",
        ),
        (
            segments([0.0; 3], vec![]),
            "path.segments: expected at least 1 segment, got 0",
        ),
        (
            map(&[
                ("kind", s("segments")),
                ("segments", Value::List(vec![line.clone()])),
            ]),
            "path: missing key 'start'",
        ),
        (
            map(&[
                ("kind", s("segments")),
                ("name", s("SET1")),
                ("start", Value::List(vec![f(0.0), f(0.0), f(0.0)])),
            ]),
            "path: give either name (a paper's path) or start and segments, not both",
        ),
        (
            map(&[("kind", s("spline"))]),
            "path.kind: unknown kind 'spline'; expected 'waypoints' or 'segments'",
        ),
        (map(&[("speed", f(1.0))]), "path: missing key 'kind'"),
        (
            map(&[("kind", s("segments")), ("name", s("SET3"))]),
            "path.name: expected 'SET1' or 'SET2', got 'SET3'",
        ),
        (
            map(&[
                ("kind", s("waypoints")),
                ("waypoints", points(&[[0.0, 0.0], [1.0, 0.0]])),
                ("speed", f(1.0)),
                ("radius", f(1.0)),
            ]),
            "path: unknown parameter 'radius'; expected waypoints, speed, switch_radius, \
             after_last",
        ),
    ];
    for (value, message) in cases {
        assert_eq!(refused(&value), message);
    }
    // An arc of exactly pi is taken.
    assert!(path_from_settings(&segments([0.0; 3], vec![arc(1.0, PI)])).is_ok());
}

// ---- the whole setting ----

fn guidance_value() -> Value {
    map(&[
        ("path", waypoints(&[[0.0, 0.0], [10.0, 0.0]], 1.0, 0.0)),
        (
            "law",
            map(&[
                ("kind", s("ilos")),
                ("lookahead", f(5.0)),
                ("kappa", f(0.25)),
            ]),
        ),
        ("heading_filter", map(&[("natural_frequency", f(0.5))])),
    ])
}

#[test]
fn the_guidance_settings_normalise_with_defaults_filled_in() {
    let v = normalise(&guidance_value(), "guidance").unwrap();
    let want = map(&[
        (
            "path",
            map(&[
                ("kind", s("waypoints")),
                ("waypoints", points(&[[0.0, 0.0], [10.0, 0.0]])),
                ("speed", f(1.0)),
                ("switch_radius", f(0.0)),
                ("after_last", s("hold")),
            ]),
        ),
        (
            "law",
            map(&[
                ("kind", s("ilos")),
                ("lookahead", f(5.0)),
                ("lookahead_time", f(0.0)),
                ("kappa", f(0.25)),
                ("e_int0", f(0.0)),
            ]),
        ),
        (
            "heading_filter",
            map(&[("natural_frequency", f(0.5)), ("damping", f(1.0))]),
        ),
    ]);
    assert_eq!(v, want);
    assert_eq!(normalise(&v, "guidance").unwrap(), v);
    // No filter: None, written as None.
    let bare = map(&[
        ("path", map(&[("kind", s("segments")), ("name", s("SET2"))])),
        ("law", map(&[("kind", s("los")), ("lookahead", f(3.0))])),
    ]);
    let v = normalise(&bare, "guidance").unwrap();
    assert_eq!(v.get("heading_filter"), Some(&Value::Null));
    assert_eq!(
        v.get("path"),
        Some(&map(&[
            ("kind", s("segments")),
            ("name", s("SET2")),
            ("speed", f(3.0)),
            ("after_last", s("hold")),
        ]))
    );
    let g = from_settings(&v, "guidance").unwrap();
    assert_eq!((g.path.legs(), g.heading_filter), (4, None));
}

#[test]
fn bad_guidance_settings_name_their_path() {
    let with = |key: &str, value: Value| {
        let Value::Map(mut pairs) = guidance_value() else {
            unreachable!()
        };
        pairs.iter_mut().find(|(k, _)| k == key).unwrap().1 = value;
        from_settings(&Value::Map(pairs), "controller.guidance")
            .unwrap_err()
            .to_string()
    };
    let law = |pairs: &[(&str, Value)]| with("law", map(pairs));
    assert_eq!(
        law(&[("kind", s("los")), ("lookahead", f(0.0))]),
        "controller.guidance.law.lookahead must be > 0, got 0"
    );
    assert_eq!(
        law(&[("kind", s("los")), ("lookahead", f(-1.0))]),
        "controller.guidance.law.lookahead must be > 0, got -1"
    );
    assert_eq!(
        law(&[
            ("kind", s("los")),
            ("lookahead", f(2.0)),
            ("lookahead_time", f(-1.0))
        ]),
        "controller.guidance.law.lookahead_time: must be finite and >= 0, got -1"
    );
    assert_eq!(
        law(&[
            ("kind", s("ilos")),
            ("lookahead", f(2.0)),
            ("kappa", f(-0.1))
        ]),
        "controller.guidance.law.kappa: must be finite and >= 0, got -0.1"
    );
    assert_eq!(
        law(&[
            ("kind", s("alos")),
            ("lookahead", f(2.0)),
            ("gamma", f(f64::NAN))
        ]),
        "controller.guidance.law.gamma: must be finite and >= 0, got NaN"
    );
    assert_eq!(
        law(&[
            ("kind", s("alos")),
            ("lookahead", f(2.0)),
            ("gamma", f(0.1)),
            ("beta_hat0", f(f64::INFINITY))
        ]),
        "controller.guidance.law.beta_hat0 must be finite, got inf"
    );
    assert_eq!(
        law(&[("kind", s("los")), ("lookahead", f(2.0)), ("kappa", f(1.0))]),
        "controller.guidance.law: unknown parameter 'kappa'; expected lookahead, lookahead_time"
    );
    assert_eq!(
        law(&[("kind", s("pure_pursuit")), ("lookahead", f(2.0))]),
        "controller.guidance.law.kind: unknown kind 'pure_pursuit'; expected 'los', 'ilos' or \
         'alos'"
    );
    assert_eq!(
        with("heading_filter", map(&[("natural_frequency", f(0.0))])),
        "controller.guidance.heading_filter.natural_frequency must be > 0, got 0"
    );
    assert_eq!(
        with(
            "heading_filter",
            map(&[("natural_frequency", f(1.0)), ("damping", f(-1.0))])
        ),
        "controller.guidance.heading_filter.damping must be > 0, got -1"
    );
    assert_eq!(
        with("path", waypoints(&[[0.0, 0.0]], 1.0, 0.0)),
        "controller.guidance.path.waypoints: expected at least 2 waypoints, got 1"
    );
}

#[test]
fn type_errors_name_the_field_at_fault() {
    let wp = points(&[[0.0, 0.0], [1.0, 1.0]]);
    let start = Value::List(vec![f(0.0), f(0.0), f(0.0)]);
    let waypoint_path = |extra: &[(&str, Value)]| {
        let mut pairs = vec![("kind", s("waypoints")), ("waypoints", wp.clone())];
        pairs.extend(extra.iter().cloned());
        map(&pairs)
    };
    let one_segment = |seg: &[(&str, Value)]| {
        map(&[
            ("kind", s("segments")),
            ("start", start.clone()),
            ("segments", Value::List(vec![map(seg)])),
        ])
    };
    let cases: Vec<(Value, &str)> =
        vec![
        (
            map(&[("kind", s("waypoints")), ("waypoints", s("abc")), ("speed", f(1.0))]),
            "path.waypoints: expected a list, got 'abc'",
        ),
        (
            waypoint_path(&[("speed", s("fast"))]),
            "path.speed: expected a number or a list of numbers (one per leg), got 'fast'",
        ),
        (
            waypoint_path(&[("speed", Value::List(vec![f(1.0), s("a")]))]),
            "path.speed[1]: expected a float, got 'a'",
        ),
        (
            map(&[
                ("kind", s("waypoints")),
                ("waypoints", Value::List(vec![Value::List(vec![f(0.0), s("a")])])),
                ("speed", f(1.0)),
            ]),
            "path.waypoints[0][1]: expected a float, got 'a'",
        ),
        (
            map(&[
                ("kind", s("waypoints")),
                ("waypoints", Value::List(vec![Value::List(vec![f(0.0), f(1.0), f(2.0)])])),
                ("speed", f(1.0)),
            ]),
            "path.waypoints[0]: expected a list of 2 numbers, got 3 values",
        ),
        (
            waypoint_path(&[("speed", f(1.0)), ("after_last", s("loop"))]),
            "path.after_last: expected 'hold' or 'stop', got 'loop'",
        ),
        (map(&[("kind", Value::Int(3))]), "path.kind: expected a str, got 3"),
        (f(3.0), "path: expected a dict, got 3.0"),
        (
            map(&[("kind", s("waypoints"))]),
            "path: missing key 'waypoints'",
        ),
        (
            waypoint_path(&[("speed", f(1.0)), ("name", s("SET1"))]),
            "path: unknown parameter 'name'; expected waypoints, speed, switch_radius, after_last",
        ),
        (
            map(&[("kind", s("segments")), ("start", Value::List(vec![f(0.0), f(0.0)]))]),
            "path.start: expected a list of 3 numbers, got 2 values",
        ),
        (
            one_segment(&[("kind", s("line")), ("len", f(1.0))]),
            "path.segments[0]: unknown parameter 'len'; expected length",
        ),
        (
            one_segment(&[("kind", s("arc")), ("radius", f(1.0))]),
            "path.segments[0]: missing key 'angle'",
        ),
        (
            one_segment(&[("kind", s("arc")), ("radius", s("x")), ("angle", f(1.0))]),
            "path.segments[0].radius: expected a float, got 'x'",
        ),
        (
            one_segment(&[("kind", s("circle"))]),
            "path.segments[0].kind: unknown kind 'circle'; expected 'line' or 'arc'",
        ),
    ];
    for (value, message) in cases {
        assert_eq!(refused(&value), message);
    }
    // None is a key not given: its default.
    let p = path(&waypoint_path(&[
        ("speed", f(1.0)),
        ("switch_radius", Value::Null),
    ]));
    assert_eq!((p.advance(0, 1.0, 0.9), p.advance(0, 2.0, 2.0)), (0, 1));
}

/// A stage's point on an arc (no `pi_p`, the tangent instead) and each law's heading from it
/// agree with the full point's (`pi_p` by `atan2`, then `pi_p - atan(z / Delta)`), on both
/// turning directions and on every side of the circle, inside and outside it.
#[test]
fn a_stage_on_an_arc_gives_the_laws_the_same_heading_without_its_angle() {
    let laws = [
        map(&[("kind", s("los")), ("lookahead", f(3.0))]),
        map(&[
            ("kind", s("ilos")),
            ("lookahead", f(3.0)),
            ("kappa", f(0.4)),
        ]),
        map(&[
            ("kind", s("alos")),
            ("lookahead", f(3.0)),
            ("gamma", f(0.01)),
        ]),
    ];
    for angle in [FRAC_PI_2, -FRAC_PI_2, 3.0, -3.0] {
        let p = arc_path(angle);
        for i in 0..72 {
            let a = i as f64 * 5f64.to_radians() + 0.01;
            for r in [0.5, 7.0, 10.0, 13.5, 40.0] {
                let sign = angle.signum();
                let (x, y) = (r * a.cos(), sign * 10.0 + r * a.sin());
                let full = p.locate(0, x, y);
                let stage = p.locate_stage(0, x, y);
                assert_eq!(stage.pi_p, None);
                assert_eq!((stage.e, stage.speed), (full.e, full.speed));
                let (c, sn) = stage.tangent;
                assert!(close(c, full.pi_p.cos(), 1e-15) && close(sn, full.pi_p.sin(), 1e-15));
                for value in &laws {
                    let settings: crate::guidance::LawSettings =
                        schema::read(value, "law", &[]).unwrap();
                    let g = crate::guidance::Guidance::from_settings(&settings, "law").unwrap();
                    for state in [0.0, 0.3, -2.0] {
                        let (a1, d1) = g.heading(&full, 0.0, state);
                        let (a2, d2) = g.heading_at(&stage, 0.0, state);
                        let diff = crate::kinematics::wrap_turns(a1 - a2).abs();
                        assert!(diff < 1e-14, "{value:?} at ({x}, {y}): {a1} vs {a2}");
                        assert!(close(d1, d2, 1e-15));
                    }
                }
            }
        }
    }
}

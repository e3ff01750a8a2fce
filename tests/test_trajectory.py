"""Tests for usvcore.trajectory: SET1 (45)-(47), SET2 (48)-(50), segment paths, user arrays."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from usvcore.errors import ConfigurationError
from usvcore.trajectory import (
    Arc,
    ArrayTrajectory,
    Line,
    PaperSet1,
    PaperSet2,
    SegmentTrajectory,
    Trajectory,
    get_trajectory,
    set1,
    set2,
)

PI = math.pi


def set1_segments() -> SegmentTrajectory:
    return SegmentTrajectory(
        (30.0, 0.0, PI / 2), 3.0, [Line(30), Arc(12, PI / 2), Arc(12, -PI / 2), Line(30)]
    )


def set2_segments() -> SegmentTrajectory:
    return SegmentTrajectory((0.0, 0.0, 0.0), 3.0, [Arc(15, -2 * PI), Arc(15, 2 * PI)])


def mixed_segments() -> SegmentTrajectory:
    return SegmentTrajectory(
        start=(1.0, -2.0, 0.3),
        speed=1.7,
        segments=[Arc(4.0, 1.0), Line(5.0), Arc(2.5, -2.5), Arc(6.0, 0.7), Line(3.0)],
        t0=2.0,
        name="mixed",
    )


def circle_samples(t: np.ndarray, radius: float = 10.0, w: float = 0.3):
    """Counter-clockwise circle about the origin, heading tangent (exact derivatives)."""
    th = w * t
    eta = np.column_stack([radius * np.cos(th), radius * np.sin(th), th + PI / 2])
    deta = np.column_stack([-radius * w * np.sin(th), radius * w * np.cos(th), np.full_like(t, w)])
    ddeta = np.column_stack(
        [-radius * w * w * np.cos(th), -radius * w * w * np.sin(th), np.zeros_like(t)]
    )
    return eta, deta, ddeta


def wrap(a: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * a))


def dense_grid(traj: Trajectory, margin: float = 5.0, n: int = 20001) -> np.ndarray:
    """Grid over [t0 - margin, t_final + margin] including the joints exactly."""
    t0 = getattr(traj, "t0", 0.0)
    grid = np.linspace(t0 - margin, traj.t_final + margin, n)
    return np.sort(np.concatenate([grid, traj.breakpoints]))


ANALYTIC = {
    "SET1": set1,
    "SET2": set2,
    "SET1-segments": set1_segments,
    "SET2-segments": set2_segments,
    "mixed-segments": mixed_segments,
}


# ------------------------------------------------------------------------------------------
# paper definitions
# ------------------------------------------------------------------------------------------


def test_set1_constants_and_initial_state():
    traj = set1()
    assert isinstance(traj, PaperSet1)
    assert traj.name == "SET1"
    assert traj.t_final == pytest.approx(20 + 4 * PI, abs=1e-14)
    np.testing.assert_allclose(traj.breakpoints, [10, 10 + 2 * PI, 10 + 4 * PI], atol=1e-14)
    np.testing.assert_array_equal(traj.eta0, [30, 0, PI / 2])
    np.testing.assert_array_equal(traj.nu0, [3, 0, 0])
    np.testing.assert_array_equal(traj.initial_state, [30, 0, PI / 2, 3, 0, 0])


def test_set2_constants_and_initial_state():
    traj = set2()
    assert isinstance(traj, PaperSet2)
    assert traj.name == "SET2"
    assert traj.t_final == pytest.approx(20 * PI, abs=1e-14)
    np.testing.assert_allclose(traj.breakpoints, [10 * PI], atol=1e-14)
    np.testing.assert_array_equal(traj.eta0, [0, 0, 0])
    np.testing.assert_array_equal(traj.nu0, [3, 0, 0])


@pytest.mark.parametrize("factory", [set1, set2], ids=["SET1", "SET2"])
def test_paper_initial_state_lies_on_reference(factory):
    traj = factory()
    eta, deta, _ = traj.evaluate(0.0)
    np.testing.assert_allclose(eta[0], traj.eta0, atol=1e-14)
    psi = traj.eta0[2]
    c, s = math.cos(psi), math.sin(psi)
    body = np.array([c * deta[0, 0] + s * deta[0, 1], -s * deta[0, 0] + c * deta[0, 1], deta[0, 2]])
    # SET1/SET2 have r_d(0) = 0 resp. -0.2 while the paper starts with r(0) = 0: only u, v agree.
    np.testing.assert_allclose(body[:2], traj.nu0[:2], atol=1e-14)


def test_set1_printed_values():
    traj = set1()
    t1, t2, t3 = traj.breakpoints
    t = np.array([0.0, 5.0, t1, t1 + PI, t2, t2 + PI, t3, t3 + 5.0])
    eta, deta, _ = traj.evaluate(t)
    a = 0.25 * PI
    expected = np.array(
        [
            [30, 0, PI / 2],
            [30, 15, PI / 2],
            [30, 30, PI / 2],
            [18 + 12 * math.cos(a), 30 + 12 * math.sin(a), PI / 2 + a],
            [18, 42, PI],
            [18 - 12 * math.sin(a), 54 - 12 * math.cos(a), PI - a],
            [6, 54, PI / 2],
            [6, 69, PI / 2],
        ]
    )
    np.testing.assert_allclose(eta, expected, atol=1e-12)
    np.testing.assert_allclose(deta[[1, 3, 5, 7], 2], [0, 0.25, -0.25, 0], atol=1e-15)


def test_set2_printed_values_and_continuous_heading():
    traj = set2()
    t1 = traj.breakpoints[0]
    t = np.array([0.0, 2.5 * PI, t1, t1 + 2.5 * PI, traj.t_final])
    eta, _, _ = traj.evaluate(t)
    expected = np.array(
        [
            [0, 0, 0],
            [15, -15, -PI / 2],
            [0, 0, -2 * PI],
            [15, 15, -2 * PI + PI / 2],
            [0, 0, 0],
        ]
    )
    np.testing.assert_allclose(eta, expected, atol=1e-12)


def test_boundary_convention_joint_belongs_to_earlier_piece():
    traj = set1()
    t1, t2, t3 = traj.breakpoints
    _, deta, _ = traj.evaluate([t1, np.nextafter(t1, np.inf), t2, t3, np.nextafter(t3, np.inf)])
    np.testing.assert_array_equal(deta[:, 2], [0.0, 0.25, 0.25, -0.25, 0.0])
    seg = set1_segments()
    _, deta_seg, _ = seg.evaluate([t1, np.nextafter(t1, np.inf)])
    np.testing.assert_array_equal(deta_seg[:, 2], [0.0, 0.25])


def test_paper_sets_extend_first_and_last_pieces():
    traj = set1()
    eta, deta, _ = traj.evaluate([-2.0, traj.t_final + 1.0])
    np.testing.assert_allclose(eta, [[30, -6, PI / 2], [6, 87, PI / 2]], atol=1e-12)
    np.testing.assert_allclose(deta, [[0, 3, 0], [0, 3, 0]], atol=1e-15)
    traj2 = set2()
    eta2, _, _ = traj2.evaluate([-2.5 * PI, traj2.t_final + 5 * PI])
    # before 0: clockwise circle about (0, -15) run backwards; after T2: second circle continues
    np.testing.assert_allclose(eta2, [[-15, -15, PI / 2], [0, 30, PI]], atol=1e-12)


# ------------------------------------------------------------------------------------------
# properties of all analytic trajectories
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("factory", list(ANALYTIC.values()), ids=list(ANALYTIC))
def test_analytic_derivatives_match_central_differences(factory):
    traj = factory()
    h = 1e-5
    t = dense_grid(traj, n=4001)
    distance = np.min(np.abs(t[:, None] - traj.breakpoints[None, :]), axis=1)
    t = t[distance > 10 * h]
    eta, deta, ddeta = traj.evaluate(t)
    eta_p, deta_p, _ = traj.evaluate(t + h)
    eta_m, deta_m, _ = traj.evaluate(t - h)
    np.testing.assert_allclose(deta, (eta_p - eta_m) / (2 * h), atol=1e-6, rtol=0)
    np.testing.assert_allclose(ddeta, (deta_p - deta_m) / (2 * h), atol=1e-6, rtol=0)


@pytest.mark.parametrize("factory", list(ANALYTIC.values()), ids=list(ANALYTIC))
def test_position_and_planar_velocity_continuous_at_joints(factory):
    traj = factory()
    assert traj.breakpoints.size > 0
    for tj in traj.breakpoints:
        delta = 1e-9
        eta, deta, ddeta = traj.evaluate([tj - delta, tj, tj + delta])
        np.testing.assert_allclose(eta[0], eta[2], atol=1e-7)
        np.testing.assert_allclose(eta[1], eta[2], atol=1e-7)
        np.testing.assert_allclose(deta[0, :2], deta[2, :2], atol=1e-7)
        # the path curvature changes at every joint, so the yaw rate and the acceleration jump
        assert abs(deta[2, 2] - deta[0, 2]) > 0.05
        assert np.linalg.norm(ddeta[2] - ddeta[0]) > 0.05


def test_yaw_rate_jumps_of_paper_sets():
    for traj, jumps in [(set1(), [0.25, -0.5, 0.25]), (set2(), [0.4])]:
        tj = traj.breakpoints
        _, left, _ = traj.evaluate(tj)
        _, right, _ = traj.evaluate(tj + 1e-9)
        np.testing.assert_allclose(right[:, 2] - left[:, 2], jumps, atol=1e-15)


@pytest.mark.parametrize(
    ("paper", "segments"), [(set1, set1_segments), (set2, set2_segments)], ids=["SET1", "SET2"]
)
def test_paper_sets_equal_their_segment_forms(paper, segments):
    p, s = paper(), segments()
    assert s.t_final == pytest.approx(p.t_final, abs=1e-12)
    np.testing.assert_allclose(s.breakpoints, p.breakpoints, atol=1e-12, rtol=0)
    np.testing.assert_array_equal(s.eta0, p.eta0)
    np.testing.assert_array_equal(s.nu0, p.nu0)
    t = dense_grid(p)
    for a, b in zip(p.evaluate(t), s.evaluate(t), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12, rtol=0)


@pytest.mark.parametrize("factory", list(ANALYTIC.values()), ids=list(ANALYTIC))
def test_constant_speed_everywhere(factory):
    traj = factory()
    _, deta, ddeta = traj.evaluate(dense_grid(traj))
    expected = traj.speed if isinstance(traj, SegmentTrajectory) else 3.0
    np.testing.assert_allclose(np.hypot(deta[:, 0], deta[:, 1]), expected, rtol=1e-14)
    # constant speed: acceleration is normal to the velocity
    np.testing.assert_allclose(np.sum(deta[:, :2] * ddeta[:, :2], axis=1), 0.0, atol=1e-12)


@pytest.mark.parametrize("factory", list(ANALYTIC.values()), ids=list(ANALYTIC))
def test_heading_is_path_tangent(factory):
    traj = factory()
    eta, deta, _ = traj.evaluate(dense_grid(traj))
    np.testing.assert_allclose(wrap(eta[:, 2] - np.arctan2(deta[:, 1], deta[:, 0])), 0, atol=1e-12)


# ------------------------------------------------------------------------------------------
# segment trajectories
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("angle", "end"),
    [(PI / 2, (5.0, 5.0, PI / 2)), (-PI / 2, (5.0, -5.0, -PI / 2))],
    ids=["left", "right"],
)
def test_arc_sign_convention(angle, end):
    traj = SegmentTrajectory((0, 0, 0), 2.0, [Arc(5.0, angle)], t0=1.0)
    assert traj.t_final == pytest.approx(1.0 + 5.0 * PI / 2 / 2.0)
    eta, deta, ddeta = traj.evaluate(traj.t_final)
    np.testing.assert_allclose(eta[0], end, atol=1e-12)
    assert deta[0, 2] == pytest.approx(math.copysign(2.0 / 5.0, angle))
    # centripetal acceleration v^2 / R towards the centre (0, +-5)
    _, _, dd0 = traj.evaluate(1.0)
    np.testing.assert_allclose(dd0[0], [0, math.copysign(4.0 / 5.0, angle), 0], atol=1e-14)


def test_segment_defaults_offset_and_extension():
    traj = mixed_segments()
    assert traj.name == "mixed"
    np.testing.assert_array_equal(traj.eta0, [1.0, -2.0, 0.3])
    np.testing.assert_array_equal(traj.nu0, [1.7, 0, 0])
    assert traj.length == pytest.approx(4 + 5 + 2.5 * 2.5 + 6 * 0.7 + 3)
    assert traj.t_final == pytest.approx(2.0 + traj.length / 1.7)
    eta, deta, _ = traj.evaluate([2.0, 1.0, traj.t_final + 2.0])
    np.testing.assert_allclose(eta[0], [1.0, -2.0, 0.3], atol=1e-14)
    # heading is not wrapped: total turn 1 - 2.5 + 0.7
    end, _, _ = traj.evaluate(traj.t_final)
    assert end[0, 2] == pytest.approx(0.3 + 1.0 - 2.5 + 0.7, abs=1e-12)
    # before t0 the first arc continues backwards, after the end the last line continues
    assert deta[1, 2] == pytest.approx(1.7 / 4.0)
    direction = np.array([math.cos(end[0, 2]), math.sin(end[0, 2])])
    np.testing.assert_allclose(eta[2, :2], end[0, :2] + 2.0 * 1.7 * direction, atol=1e-12)
    custom = SegmentTrajectory((0, 0, 0), 1.0, [Line(1.0)], eta0=(0, 1, 0), nu0=(0, 0, 0))
    np.testing.assert_array_equal(custom.eta0, [0, 1, 0])
    np.testing.assert_array_equal(custom.nu0, [0, 0, 0])


def test_single_segment_and_tuple_accepted():
    a = SegmentTrajectory((0, 0, 0), 1.0, Line(2.0))
    b = SegmentTrajectory((0, 0, 0), 1.0, (Line(2.0),))
    assert a == b
    assert a.segments == (Line(2.0),)
    assert a.t_final == 2.0


# ------------------------------------------------------------------------------------------
# array trajectories
# ------------------------------------------------------------------------------------------


@pytest.fixture
def circle():
    t = np.linspace(0.0, 20.0, 401)
    eta, deta, ddeta = circle_samples(t)
    wrapped = eta.copy()
    wrapped[:, 2] = wrap(eta[:, 2])  # the user gives a heading in (-pi, pi]
    assert np.max(np.abs(np.diff(wrapped[:, 2]))) > PI  # the samples really jump
    return t, wrapped, deta, ddeta


def test_array_trajectory_reproduces_circle(circle):
    t, wrapped, _, _ = circle
    traj = ArrayTrajectory.from_arrays(t, wrapped)
    tq = np.linspace(0.0, 20.0, 1001)
    eta, deta, ddeta = traj.evaluate(tq)
    eta_x, deta_x, ddeta_x = circle_samples(tq)
    np.testing.assert_allclose(eta, eta_x, atol=1e-7, rtol=0)  # heading unwrapped
    np.testing.assert_allclose(deta, deta_x, atol=1e-5, rtol=0)
    np.testing.assert_allclose(ddeta, ddeta_x, atol=1e-3, rtol=0)
    assert traj.t_final == 20.0
    np.testing.assert_array_equal(traj.eta0, wrapped[0])
    # nu0 = R(psi0)^T eta_d_dot(0) = (R w, 0, w) for a tangent heading
    np.testing.assert_allclose(traj.nu0, [3.0, 0.0, 0.3], atol=1e-5)


def test_array_trajectory_uses_given_derivatives(circle):
    t, wrapped, deta_s, ddeta_s = circle
    hermite = ArrayTrajectory.from_arrays(t, wrapped, deta_s)
    _, deta, _ = hermite.evaluate(t)
    np.testing.assert_allclose(deta, deta_s, atol=1e-12, rtol=0)
    np.testing.assert_allclose(hermite.nu0, [3.0, 0.0, 0.3], atol=1e-12)

    quintic = ArrayTrajectory.from_arrays(t, wrapped, deta_s, ddeta_s, name="circle")
    assert quintic.name == "circle"
    _, deta, ddeta = quintic.evaluate(t)
    np.testing.assert_allclose(deta, deta_s, atol=1e-12, rtol=0)
    np.testing.assert_allclose(ddeta, ddeta_s, atol=1e-9, rtol=0)  # rounding ~ eps / dt^2
    tq = np.linspace(0.0, 20.0, 777)
    for got, exact in zip(quintic.evaluate(tq), circle_samples(tq), strict=True):
        np.testing.assert_allclose(got, exact, atol=1e-9, rtol=0)


def test_array_trajectory_range_and_explicit_initial_state(circle):
    t, wrapped, _, _ = circle
    traj = ArrayTrajectory.from_arrays(t, wrapped, eta0=(1, 2, 3), nu0=(4, 5, 6))
    np.testing.assert_array_equal(traj.initial_state, [1, 2, 3, 4, 5, 6])
    eta, _, _ = traj.evaluate([20.0 + 1e-12, -1e-12])  # rounding of a time grid is tolerated
    np.testing.assert_allclose(eta[:, :2], [wrapped[-1, :2], wrapped[0, :2]], atol=1e-9)
    with pytest.raises(ConfigurationError, match=r"t must lie within .*\[0, 20\].*20\.1"):
        traj.evaluate([10.0, 20.1])
    with pytest.raises(ConfigurationError, match=r"t must lie within"):
        traj.evaluate(-0.5)


def test_array_trajectory_two_samples_is_linear():
    traj = ArrayTrajectory.from_arrays([0.0, 2.0], [[0, 0, 0], [4, 2, 1]])
    eta, deta, ddeta = traj.evaluate(1.0)
    np.testing.assert_allclose(eta, [[2, 1, 0.5]], atol=1e-14)
    np.testing.assert_allclose(deta, [[2, 1, 0.5]], atol=1e-14)
    np.testing.assert_allclose(ddeta, 0.0, atol=1e-14)


# ------------------------------------------------------------------------------------------
# evaluate() interface, immutability, equality
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "traj",
    [set1(), set2(), mixed_segments(), ArrayTrajectory.from_arrays([0, 1, 2], np.eye(3))],
    ids=["SET1", "SET2", "segments", "arrays"],
)
def test_evaluate_shapes(traj):
    for t, n in [
        (0.5, 1),
        (np.float64(0.5), 1),
        (np.array(0.5), 1),
        ([0.0, 1.0], 2),
        (np.linspace(0, 2, 7), 7),
        (np.array([], dtype=float), 0),
        (np.arange(3), 3),
    ]:
        out = traj.evaluate(t)
        assert len(out) == 3
        for arr in out:
            assert arr.shape == (n, 3)
            assert arr.dtype == np.float64
    with pytest.raises(ConfigurationError, match=r"t must be a scalar or a 1-D array.*\(2, 2\)"):
        traj.evaluate(np.zeros((2, 2)))
    with pytest.raises(ConfigurationError, match="t must be finite"):
        traj.evaluate([0.0, np.nan])
    with pytest.raises(TypeError, match="t must"):
        traj.evaluate("0.5")
    with pytest.raises(TypeError, match="t must"):
        traj.evaluate(np.array([1j]))


def test_frozen_and_read_only():
    traj = mixed_segments()
    with pytest.raises(dataclasses.FrozenInstanceError):
        traj.speed = 2.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        set1().name = "x"  # type: ignore[misc]
    arr = ArrayTrajectory.from_arrays([0, 1, 2], np.eye(3), np.eye(3))
    for a in (
        traj.start,
        traj.eta0,
        traj.nu0,
        set1().eta0,
        set2().nu0,
        arr.t,
        arr.eta_d,
        arr.eta_d_dot,
        arr.eta0,
        arr.nu0,
    ):
        assert not a.flags.writeable
        with pytest.raises(ValueError, match="read-only"):
            a[0] = 1.0


def test_inputs_are_copied():
    start = np.array([0.0, 0.0, 0.0])
    traj = SegmentTrajectory(start, 1.0, [Line(1.0)])
    start[0] = 99.0
    assert traj.start[0] == 0.0
    t = np.array([0.0, 1.0, 2.0])
    eta = np.eye(3)
    arr = ArrayTrajectory.from_arrays(t, eta)
    eta[0, 0] = 99.0
    t[2] = 5.0
    assert arr.eta_d[0, 0] == 1.0
    assert arr.t_final == 2.0
    assert arr.evaluate(0.0)[0][0, 0] == pytest.approx(1.0)


def test_repr_is_short():
    for traj in (
        set1(),
        set2(),
        mixed_segments(),
        ArrayTrajectory.from_arrays(np.linspace(0, 1, 1000), np.zeros((1000, 3))),
    ):
        text = repr(traj)
        assert len(text) < 120
        assert traj.name in text
        assert type(traj).__name__ in text


def test_equality_and_hash():
    assert set1() == set1()
    assert set1() != set2()
    assert set1_segments() == set1_segments()
    assert set1_segments() != set2_segments()
    assert PaperSet1(eta0=(0, 0, 0)) != set1()
    assert hash(set1()) == hash(set1())
    assert len({set1(), set1(), set2()}) == 2


def test_trajectory_is_abstract():
    with pytest.raises(TypeError):
        Trajectory()  # type: ignore[abstract]


# ------------------------------------------------------------------------------------------
# get_trajectory
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("spec", "cls"), [("SET1", PaperSet1), ("set2", PaperSet2), ("Set1", PaperSet1)]
)
def test_get_trajectory_by_name(spec, cls):
    traj = get_trajectory(spec)
    assert type(traj) is cls
    assert traj == cls()


def test_get_trajectory_passes_instances_through():
    traj = mixed_segments()
    assert get_trajectory(traj) is traj


def test_get_trajectory_errors():
    assert issubclass(ConfigurationError, ValueError)
    with pytest.raises(ConfigurationError, match=r"trajectory.*'SET1', 'SET2'.*'SET3'"):
        get_trajectory("SET3")
    with pytest.raises(TypeError, match=r"trajectory must be .*got int"):
        get_trajectory(1)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="trajectory"):
        get_trajectory(None)  # type: ignore[arg-type]


# ------------------------------------------------------------------------------------------
# validation messages
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("make", "exc", "pattern"),
    [
        (lambda: Line(0.0), ConfigurationError, r"length must be positive, got 0\.0"),
        (lambda: Line(-3), ConfigurationError, "length must be positive"),
        (lambda: Line(np.inf), ConfigurationError, "length must be finite"),
        (lambda: Line("3"), TypeError, "length must be a real number"),
        (lambda: Line(True), TypeError, "length must be a real number"),
        (lambda: Arc(0.0, 1.0), ConfigurationError, "radius must be positive"),
        (lambda: Arc(np.nan, 1.0), ConfigurationError, "radius must be finite"),
        (lambda: Arc(1.0, 0.0), ConfigurationError, "angle must be non-zero"),
        (lambda: Arc(1.0, np.inf), ConfigurationError, "angle must be finite"),
        (
            lambda: SegmentTrajectory((0, 0, 0), 0.0, [Line(1)]),
            ConfigurationError,
            "speed must be positive",
        ),
        (
            lambda: SegmentTrajectory((0, 0, 0), np.nan, [Line(1)]),
            ConfigurationError,
            "speed must be finite",
        ),
        (
            lambda: SegmentTrajectory((0, 0, 0), "fast", [Line(1)]),
            TypeError,
            "speed must be a real number",
        ),
        (  # found by tests/test_hypothesis.py: speed^2 overflowed into NaN accelerations
            lambda: SegmentTrajectory((0, 0, 0), 1.3407807929942597e154, [Line(1)]),
            ConfigurationError,
            r"speed must be below 1\.34e154 m/s, got 1\.34078e\+154 \(its square",
        ),
        (  # the distance travelled overflows far beyond the end (the last piece continues)
            lambda: SegmentTrajectory((0, 0, 0), 1e150, [Line(1)]).evaluate([0.0, 1e200]),
            ConfigurationError,
            r"trajectory: 'segments' is not finite at t = 1e\+200 s \(speed 1e\+150 m/s",
        ),
        (
            lambda: SegmentTrajectory((0, 0, 0), 1.0, []),
            ConfigurationError,
            "segments must contain at least one",
        ),
        (
            lambda: SegmentTrajectory((0, 0, 0), 1.0, [Line(1), 3.0]),
            TypeError,
            r"segments\[1\] must be a Line or an Arc",
        ),
        (lambda: SegmentTrajectory((0, 0, 0), 1.0, 5), TypeError, "segments must be an iterable"),
        (
            lambda: SegmentTrajectory((0, 0), 1.0, [Line(1)]),
            ConfigurationError,
            r"start must have shape \(3,\), got shape \(2,\)",
        ),
        (
            lambda: SegmentTrajectory((0, 0, np.inf), 1.0, [Line(1)]),
            ConfigurationError,
            "start must be finite",
        ),
        (
            lambda: SegmentTrajectory((0, 0, 0), 1.0, [Line(1)], t0=np.nan),
            ConfigurationError,
            "t0 must be finite",
        ),
        (
            lambda: SegmentTrajectory((0, 0, 0), 1.0, [Line(1)], nu0=(1, 2)),
            ConfigurationError,
            r"nu0 must have shape \(3,\)",
        ),
        (
            lambda: SegmentTrajectory((0, 0, 0), 1.0, [Line(1)], name=3),
            TypeError,
            "name must be a str",
        ),
        (lambda: PaperSet1(eta0=(0, 0, "a")), TypeError, "eta0 must contain real numbers"),
        (lambda: PaperSet2(nu0=[1, 2, np.nan]), ConfigurationError, "nu0 must be finite"),
    ],
)
def test_segment_and_paper_validation(make, exc, pattern):
    with pytest.raises(exc, match=pattern):
        make()


@pytest.mark.parametrize(
    ("kwargs", "exc", "pattern"),
    [
        (
            {"t": [0, 1, 1], "eta_d": np.zeros((3, 3))},
            ConfigurationError,
            r"t must be strictly increasing, got t\[1\] = 1\.0 >= t\[2\] = 1\.0",
        ),
        (
            {"t": [0, 2, 1], "eta_d": np.zeros((3, 3))},
            ConfigurationError,
            "t must be strictly increasing",
        ),
        (
            {"t": [0.0], "eta_d": np.zeros((1, 3))},
            ConfigurationError,
            "t must contain at least 2 samples, got 1",
        ),
        (
            {"t": np.zeros((2, 2)), "eta_d": np.zeros((2, 3))},
            ConfigurationError,
            r"t must be a 1-D array, got shape \(2, 2\)",
        ),
        ({"t": [0, np.inf], "eta_d": np.zeros((2, 3))}, ConfigurationError, "t must be finite"),
        (
            {"t": [0, 1, 2], "eta_d": np.zeros((3, 2))},
            ConfigurationError,
            r"eta_d must have shape \(len\(t\), 3\) = \(3, 3\), got shape \(3, 2\)",
        ),
        (
            {"t": [0, 1, 2], "eta_d": np.zeros((2, 3))},
            ConfigurationError,
            r"eta_d must have shape .*got shape \(2, 3\)",
        ),
        (
            {"t": [0, 1], "eta_d": [[0, 0, 0], [1, np.nan, 0]]},
            ConfigurationError,
            "eta_d must be finite",
        ),
        (
            {"t": [0, 1], "eta_d": np.zeros((2, 3)), "eta_d_dot": np.zeros((3, 3))},
            ConfigurationError,
            r"eta_d_dot must have shape",
        ),
        (
            {"t": [0, 1], "eta_d": np.zeros((2, 3)), "eta_d_ddot": np.zeros((2, 3))},
            ConfigurationError,
            "eta_d_ddot requires eta_d_dot",
        ),
        (
            {"t": [0, 1], "eta_d": np.zeros((2, 3)), "eta0": (0, 0)},
            ConfigurationError,
            r"eta0 must have shape \(3,\)",
        ),
        ({"t": "01", "eta_d": np.zeros((2, 3))}, TypeError, "t must be numeric"),
        ({"t": [0, 1], "eta_d": [["a", "b", "c"]] * 2}, TypeError, "eta_d must contain real"),
        ({"t": [0, 1], "eta_d": np.zeros((2, 3)), "name": None}, TypeError, "name must be a str"),
    ],
)
def test_array_validation(kwargs, exc, pattern):
    with pytest.raises(exc, match=pattern):
        ArrayTrajectory.from_arrays(**kwargs)


@pytest.mark.parametrize(
    "traj",
    [
        set1(),
        set2(),
        mixed_segments(),
        ArrayTrajectory.from_arrays([0, 1, 2], np.eye(3)),
        ArrayTrajectory.from_arrays([0, 1, 2], np.eye(3), np.eye(3)),
        ArrayTrajectory.from_arrays([0, 1, 2], np.eye(3), np.eye(3), np.eye(3)),
    ],
    ids=["SET1", "SET2", "segments", "spline", "hermite", "quintic"],
)
def test_pickle_and_copy_round_trip(traj):
    import copy
    import pickle

    t = np.linspace(0.0, 2.0, 11)
    for clone in (pickle.loads(pickle.dumps(traj)), copy.deepcopy(traj)):
        assert clone == traj
        for a, b in zip(clone.evaluate(t), traj.evaluate(t), strict=True):
            np.testing.assert_array_equal(a, b)

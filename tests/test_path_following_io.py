"""Path following (issue 24): bad input named exactly, the actuators a path follower runs with,
and its scenario files, result files, tables, batches and ``path_metrics`` (the metrics against
a trapezoid computed here from ``res.path`` and ``res.t``).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import usvcore
from usvcore.errors import ConfigurationError

WP = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]
PATH = usvcore.WaypointPath(WP)
LOS = usvcore.Los(5.0)
NAN = math.nan


# ---- 4. bad input --------------------------------------------------------------------------

BAD = [
    # (constructor, error, exact message)
    (
        lambda: usvcore.WaypointPath([[0.0, 0.0]]),
        ConfigurationError,
        "path.waypoints: expected at least 2 waypoints, got 1",
    ),
    (
        lambda: usvcore.WaypointPath([[0.0, 0.0], [1.0, 2.0], [1.0, 2.0]]),
        ConfigurationError,
        "path.waypoints[2]: equals waypoint 1, [1, 2] (two consecutive waypoints make a leg of "
        "length 0)",
    ),
    (
        lambda: usvcore.WaypointPath(WP, switch_radius=10.0),
        ConfigurationError,
        "path.switch_radius: must be less than the shortest leg's length, got 10 >= 10 (leg 0)",
    ),
    (
        lambda: usvcore.WaypointPath([[0.0, 0.0], [10.0, 0.0], [10.0, 4.0]], switch_radius=5.0),
        ConfigurationError,
        "path.switch_radius: must be less than the shortest leg's length, got 5 >= 4 (leg 1)",
    ),
    (
        lambda: usvcore.WaypointPath(WP, switch_radius=-1.0),
        ConfigurationError,
        "path.switch_radius: must be finite and >= 0, got -1",
    ),
    (
        lambda: usvcore.WaypointPath(WP, speed=0.0),
        ConfigurationError,
        "path.speed must be > 0, got 0",
    ),
    (
        lambda: usvcore.WaypointPath(WP, speed=[1.0, -0.5]),
        ConfigurationError,
        "path.speed[1] must be > 0, got -0.5",
    ),
    (
        lambda: usvcore.WaypointPath(WP, speed=[1.0, 1.0, 1.0]),
        ConfigurationError,
        "path.speed: expected one value or 2 values (one per leg), got 3 values",
    ),
    (
        lambda: usvcore.WaypointPath(WP, after_last="park"),  # type: ignore[arg-type]
        ConfigurationError,
        "path.after_last: expected 'hold' or 'stop', got 'park'",
    ),
    (lambda: usvcore.Los(0.0), ConfigurationError, "guidance.lookahead must be > 0, got 0"),
    (lambda: usvcore.Los(-2.0), ConfigurationError, "guidance.lookahead must be > 0, got -2"),
    (
        lambda: usvcore.Ilos(0.0, kappa=1.0),
        ConfigurationError,
        "guidance.lookahead must be > 0, got 0",
    ),
    (
        lambda: usvcore.Los(5.0, lookahead_time=-1.0),
        ConfigurationError,
        "guidance.lookahead_time: must be finite and >= 0, got -1",
    ),
    (
        lambda: usvcore.Ilos(5.0, kappa=-0.1),
        ConfigurationError,
        "guidance.kappa: must be finite and >= 0, got -0.1",
    ),
    (
        lambda: usvcore.Alos(5.0, gamma=-0.1),
        ConfigurationError,
        "guidance.gamma: must be finite and >= 0, got -0.1",
    ),
    (
        lambda: usvcore.HeadingFilter(0.0),
        ConfigurationError,
        "heading_filter.natural_frequency must be > 0, got 0",
    ),
    (
        lambda: usvcore.HeadingFilter(-1.0),
        ConfigurationError,
        "heading_filter.natural_frequency must be > 0, got -1",
    ),
    (
        lambda: usvcore.HeadingFilter(1.0, damping=0.0),
        ConfigurationError,
        "heading_filter.damping must be > 0, got 0",
    ),
    # NaN anywhere
    (
        lambda: usvcore.WaypointPath([[0.0, 0.0], [NAN, 0.0]]),
        ConfigurationError,
        "path.waypoints[1][0] must be finite, got NaN",
    ),
    (
        lambda: usvcore.WaypointPath([[0.0, 0.0], [1.0, 0.0], [1.0, NAN]]),
        ConfigurationError,
        "path.waypoints[2][1] must be finite, got NaN",
    ),
    (
        lambda: usvcore.WaypointPath(WP, speed=NAN),
        ConfigurationError,
        "path.speed must be finite, got NaN",
    ),
    (
        lambda: usvcore.WaypointPath(WP, speed=[1.0, NAN]),
        ConfigurationError,
        "path.speed[1] must be finite, got NaN",
    ),
    (
        lambda: usvcore.WaypointPath(WP, switch_radius=NAN),
        ConfigurationError,
        "path.switch_radius: must be finite and >= 0, got NaN",
    ),
    (lambda: usvcore.Los(NAN), ConfigurationError, "guidance.lookahead must be finite, got NaN"),
    (
        lambda: usvcore.Ilos(5.0, kappa=NAN),
        ConfigurationError,
        "guidance.kappa: must be finite and >= 0, got NaN",
    ),
    (
        lambda: usvcore.Ilos(5.0, kappa=1.0, e_int0=NAN),
        ConfigurationError,
        "guidance.e_int0 must be finite, got NaN",
    ),
    (
        lambda: usvcore.Alos(5.0, gamma=NAN),
        ConfigurationError,
        "guidance.gamma: must be finite and >= 0, got NaN",
    ),
    (
        lambda: usvcore.Alos(5.0, gamma=1.0, beta_hat0=math.inf),
        ConfigurationError,
        "guidance.beta_hat0 must be finite, got inf",
    ),
    (
        lambda: usvcore.HeadingFilter(NAN),
        ConfigurationError,
        "heading_filter.natural_frequency must be finite, got NaN",
    ),
    (
        lambda: usvcore.SurgeHeadingPid(kp_psi=NAN),
        ConfigurationError,
        "law.kp_psi must be finite, got NaN",
    ),
    (lambda: usvcore.SurgeHeadingPid(kp_u=0.0), ConfigurationError, "law.kp_u must be > 0, got 0"),
    (
        lambda: usvcore.SurgeHeadingDobSmc(h_u=NAN),
        ConfigurationError,
        "law.h_u must be finite, got NaN",
    ),
    (lambda: usvcore.SurgeHeadingDobSmc(k=0.0), ConfigurationError, "law.k must be > 0, got 0"),
    # wrong types
    (
        lambda: usvcore.PathFollowing(path=PATH, guidance="los"),  # type: ignore[arg-type]
        TypeError,
        "controller.guidance: expected Los or Ilos or Alos, got str",
    ),
    (
        lambda: usvcore.PathFollowing(PATH, LOS, law="pid"),  # type: ignore[arg-type]
        TypeError,
        "controller.law: expected SurgeHeadingPid or SurgeHeadingDobSmc or PythonLaw or CompiledLaw, got str",
    ),
    (
        lambda: usvcore.PathFollowing(PATH, LOS, heading_filter=1.0),  # type: ignore[arg-type]
        TypeError,
        "controller.heading_filter: expected HeadingFilter, got float",
    ),
    (
        lambda: usvcore.PathFollowing(42, LOS),  # type: ignore[arg-type]
        TypeError,
        "path: expected a WaypointPath, a SegmentPath, 'SET1', 'SET2' or waypoints, got int",
    ),
    (
        lambda: usvcore.PathFollowing("SET3", LOS),  # type: ignore[arg-type]
        ConfigurationError,
        "path: unknown path 'SET3'; expected 'SET1', 'SET2', a WaypointPath or a SegmentPath",
    ),
    (lambda: usvcore.Los("5"), TypeError, "guidance.lookahead: expected a float, got '5'"),  # type: ignore[arg-type]
    (lambda: usvcore.WaypointPath("abc"), TypeError, "path.waypoints: expected a list, got 'abc'"),  # type: ignore[arg-type]
    (
        lambda: usvcore.WaypointPath(np.zeros((3, 3))),
        ConfigurationError,
        "path.waypoints[0]: expected a list of 2 numbers, got 3 values",
    ),
]


@pytest.mark.parametrize(("make", "error", "message"), BAD, ids=[m for _, _, m in BAD])
def test_bad_input_is_named(make, error, message) -> None:
    with pytest.raises(error, match=f"^{re.escape(message)}$"):
        make()


FILE = {
    "path": {"kind": "waypoints", "waypoints": WP, "speed": 1.0},
    "guidance": {"kind": "los", "lookahead": 5.0},
}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            {"guidance": {"kind": "los", "lookahead": 0.0}},
            "controller.guidance.lookahead must be > 0, got 0",
        ),
        (
            {"guidance": {"kind": "ilos", "lookahead": 5.0, "kappa": -1.0}},
            "controller.guidance.kappa: must be finite and >= 0, got -1",
        ),
        (
            {"guidance": {"kind": "los", "lookahead": 5.0, "kappa": 1.0}},
            "controller.guidance: unknown parameter 'kappa'; expected lookahead, lookahead_time",
        ),
        (
            {"guidance": {"kind": "lox", "lookahead": 5.0}},
            "controller.guidance.kind: unknown kind 'lox'; expected 'los', 'ilos' or 'alos'",
        ),
        (
            {"heading_filter": {"natural_frequency": 0.0}},
            "controller.heading_filter.natural_frequency must be > 0, got 0",
        ),
        ({"law": {"kind": "pid", "kp_psi": NAN}}, "controller.law.kp_psi must be finite, got NaN"),
        (
            {"path": {"kind": "waypoints", "waypoints": [[0.0, 0.0]], "speed": 1.0}},
            "controller.path.waypoints: expected at least 2 waypoints, got 1",
        ),
        (
            {"path": {**FILE["path"], "switch_radius": 10.0}},
            "controller.path.switch_radius: must be less than the shortest leg's length, got 10 >= "
            "10 (leg 0)",
        ),
    ],
)
def test_settings_read_from_a_file_name_their_path(change, message) -> None:
    with pytest.raises(ConfigurationError, match=f"^{re.escape(message)}$"):
        usvcore.PathFollowing.from_settings({**FILE, **change})


def test_a_nan_in_a_scenario_file_is_named() -> None:
    text = _scenario().to_toml()
    assert "lookahead = 5.0" in text
    with pytest.raises(
        ConfigurationError,
        match=r"^scenario: controller\.guidance\.lookahead must be finite, got NaN$",
    ):
        usvcore.Scenario.from_toml(text.replace("lookahead = 5.0", "lookahead = nan"))


# ---- actuators: a force actuator (Y = 0) and the water-jet (Y = -N / x_delta) --------------


def _run(actuator, law=None, **kw):
    ctl = usvcore.PathFollowing(
        usvcore.WaypointPath(WP, switch_radius=3.0), LOS, law=law or usvcore.SurgeHeadingPid()
    )
    return usvcore.simulate(
        None, ctl, vessel="cybership2", disturbance="none", dt=0.02, t_final=30.0,
        environment=usvcore.Current(0.1, 1.0), actuator=actuator, **kw,
    )  # fmt: skip


@pytest.mark.parametrize("law", [usvcore.SurgeHeadingPid(), usvcore.SurgeHeadingDobSmc()])
def test_a_force_actuator_gets_no_sway_force_and_a_jet_its_own(law) -> None:
    limits = usvcore.ForceLimits(max=np.array([20.0, 20.0, 5.0]))
    res = _run(limits, law)
    assert res.ok
    np.testing.assert_array_equal(res.tau[:, 1], 0.0)  # Y = 0: surge and yaw alone
    np.testing.assert_array_equal(res.tau_command[:, 1], 0.0)
    assert np.max(np.abs(res.tau[:, 2])) <= 5.0  # the limit on N kept
    if isinstance(law, usvcore.SurgeHeadingPid):  # (and reached: the 90 degree turn)
        assert np.max(np.abs(res.tau_command[:, 2])) > 5.0
    assert res.path[-1, 2] == 2.0 and abs(res.path[-1, 0]) < 0.5  # and it followed the path
    x_delta = usvcore.Vessel.cybership2().to_dict()["x_delta"]
    for allocation in ("surge_yaw", "least_squares"):
        jet = _run(usvcore.WaterJet(thrust_max=20.0, allocation=allocation), law)
        cmd = jet.tau_command
        assert np.max(np.abs(cmd[:, 2])) > 1.0
        np.testing.assert_allclose(cmd[:, 1], -cmd[:, 2] / x_delta, rtol=1e-14, atol=1e-14)
        if allocation == "surge_yaw":  # what the jet makes, (7): -T sin(delta) = -N / x_delta
            np.testing.assert_allclose(jet.tau[:, 1], -jet.tau[:, 2] / x_delta, rtol=0, atol=1e-12)


# ---- 5. files and tables -------------------------------------------------------------------


def _scenario(law=None, guidance=LOS, **kw):
    ctl = usvcore.PathFollowing(
        usvcore.WaypointPath(WP, speed=[1.0, 0.8], switch_radius=3.0),
        guidance,
        usvcore.HeadingFilter(1.0),
        law or usvcore.SurgeHeadingPid(),
    )
    base = dict(
        vessel="cybership2",
        disturbance="none",
        dt=0.01,
        t_final=30.0,
        environment=usvcore.Current(0.1, 1.0),
        actuator=usvcore.WaterJet(thrust_max=20.0, allocation="surge_yaw"),
    )
    return usvcore.Scenario(None, ctl, **{**base, **kw})  # type: ignore[arg-type]


RECORDS = ("t", "eta", "nu", "eta_d", "tau", "tau_command", "path", "disturbance_estimate")


def _same_records(a, b) -> None:
    for name in RECORDS:
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None and y is None) or np.array_equal(x, y), name


@pytest.mark.parametrize(
    "law", [usvcore.SurgeHeadingPid(), usvcore.SurgeHeadingDobSmc(d_hat0_u=0.3)], ids=repr
)
def test_a_scenario_round_trips_through_toml_and_runs_bit_for_bit(law) -> None:
    sc = _scenario(law, usvcore.Ilos(5.0, kappa=0.4, e_int0=0.1))
    text = sc.to_toml()
    back = usvcore.Scenario.from_toml(text)
    assert back == sc and back.to_toml() == text
    assert back.controller.guidance == usvcore.Ilos(5.0, kappa=0.4, e_int0=0.1)
    assert back.controller.law == law
    _same_records(sc.run(), back.run())


def test_a_result_file_keeps_the_path_records(tmp_path) -> None:
    res = _scenario().run()
    assert res.path is not None and res.path[-1, 2] == 2.0
    usvcore.save_result(res, tmp_path / "r.npz")
    back = usvcore.load_result(tmp_path / "r.npz")
    _same_records(res, back)
    assert back.path_metrics(transient=5.0) == res.path_metrics(transient=5.0)


def test_a_result_file_of_a_dobsmc_path_follower_loads(tmp_path) -> None:
    res = _scenario(usvcore.SurgeHeadingDobSmc()).run()
    assert res.disturbance_estimate is not None
    usvcore.save_result(res, tmp_path / "r.npz")
    _same_records(res, usvcore.load_result(tmp_path / "r.npz"))


def test_the_dataframe_has_the_path_columns() -> None:
    res = _scenario().run()
    df = res.to_dataframe()
    for k, name in enumerate(("cross_track_error", "along_track", "leg", "psi_los")):
        np.testing.assert_array_equal(df[name].to_numpy(), res.path[:, k])
    # The reference columns are the path's closest point: x_e, y_e its offset, |.| = |e|.
    np.testing.assert_allclose(np.hypot(df["x_e"], df["y_e"]), np.abs(res.path[:, 0]), atol=1e-12)


def test_a_batch_of_path_followers_gives_the_records_of_simulate() -> None:
    scenarios = [
        _scenario(),
        _scenario(usvcore.SurgeHeadingDobSmc(), usvcore.Alos(5.0, gamma=0.01)),
        _scenario(guidance=usvcore.Ilos(4.0, kappa=0.3), sampling=usvcore.SampledControl(0.05)),
    ]
    batch = usvcore.simulate_batch(scenarios, threads=2, metrics_only=False)
    assert batch.status.tolist() == ["ok"] * 3 and batch.results is not None
    for sc, got in zip(scenarios, batch.results, strict=True):
        _same_records(sc.run(), got)


def _trapezoid(y: np.ndarray, t: np.ndarray) -> float:
    return float(sum((t[i + 1] - t[i]) * (y[i + 1] + y[i]) / 2.0 for i in range(len(t) - 1)))


@pytest.mark.parametrize("transient", [0.0, 5.0, 12.345])
def test_path_metrics_against_a_trapezoid_of_the_records(transient) -> None:
    res = _scenario(t_final=40.0, dt=0.02).run()
    t, e, leg = res.t, res.path[:, 0], res.path[:, 2]
    m = usvcore.path_metrics(res, transient=transient)
    assert m == res.path_metrics(transient=transient)
    after = t >= transient
    ta, ea = t[after], e[after]
    assert m.transient == transient
    assert m.rms_cross_track == pytest.approx(
        math.sqrt(_trapezoid(ea**2, ta) / (ta[-1] - ta[0])), rel=1e-12
    )
    assert m.max_cross_track == np.max(np.abs(ea))
    assert m.iae_cross_track == pytest.approx(_trapezoid(np.abs(e), t), rel=1e-12)
    # Two legs, 10 m at 1 m/s then 10 m at 0.8 m/s, switched 3 m early: about 18 s.
    assert leg[-1] == 2.0
    assert m.finish_time == t[np.argmax(leg == 2.0)] and 14.0 < m.finish_time < 22.0
    effort = res.control_effort()
    assert (m.effort_x, m.effort_n) == (effort["X"], effort["N"])
    d = m.to_dict()
    assert d["finish_time"] == m.finish_time and d["rms_cross_track"] == m.rms_cross_track
    # Unfinished: None.
    short = _scenario(t_final=5.0).run()
    assert usvcore.path_metrics(short, transient=0.0).finish_time is None


def test_path_metrics_errors() -> None:
    with pytest.raises(
        ConfigurationError,
        match=r"^path_metrics: the run has no path records; its controller is not a PathFollowing$",
    ):
        usvcore.path_metrics(usvcore.simulate("SET1", "pid", t_final=1.0))
    res = _scenario(t_final=10.0).run()
    for bad in (-1.0, 10.0, NAN):
        with pytest.raises(
            ConfigurationError,
            match=rf"^transient: must be >= 0 and less than the run's end \(10 s\), got {bad!r}$",
        ):
            res.path_metrics(transient=bad)

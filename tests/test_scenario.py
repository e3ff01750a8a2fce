"""Scenario files (TOML) and result files (NPZ): round trips to the identical result, and every
bad key named."""

from __future__ import annotations

import math
import pickle
import re
import subprocess
import sys

import numpy as np
import pytest
import usvcore
from usvcore import ConfigurationError, Scenario
from usvcore.trajectory import Arc, Line, SegmentTrajectory

try:
    from .test_reliability import _assert_identical
except ImportError:
    from test_reliability import _assert_identical


def _custom() -> Scenario:
    """Every part of the format in use: custom vessel and model, gains, disturbance, segments."""
    plant = usvcore.Vessel.cybership2().replace(m=24.5, name="heavier")
    traj = SegmentTrajectory(
        start=(1.0, -2.0, 0.3),
        speed=2.5,
        segments=[Line(10.0), Arc(8.0, math.pi / 3), Arc(5.0, -1.0), Line(0.1 + 0.2)],
        name="zigzag",
    )
    dist = usvcore.Disturbance.sinusoids(
        bias=[1.0, -2.0, 0.5], sin=[(1, 0.3, 0.7, 0.1)], cos=[(2, 0.2, 1.3, -0.4)], name="gusts"
    )
    ctrl = usvcore.DobSmc(
        k=[9.0, 10.0, 11.0],
        epsilon=80.0,
        h=[[0.2, 0.01, 0.0], [0.0, 0.15, 0.0], [0.0, 0.0, 0.13]],
        delta=0.05,
        d_hat0=[1.0, 2.0, 3.0],
        form="printed",
        model=usvcore.Vessel.paper(),
    )
    return Scenario(
        traj,
        ctrl,
        vessel=plant,
        disturbance=dist,
        dt=2e-3,
        t_final=4.0,
        initial_state=[1.5, -2.0, 0.25, 2.0, 0.1, 0.0],
        record_every=3,
        divergence_bound=1e6,
    )


SCENARIOS = {
    "presets": Scenario("SET1", "dobsmc", t_final=2.0),
    "pid_set2": Scenario(
        "SET2",
        usvcore.Pid(kp=[90.0, 100.0, 110.0]),
        vessel="cybership2",
        disturbance="none",
        t_final=3.0,
        record_every=5,
    ),
    "custom": _custom(),
    "arrays": Scenario(
        usvcore.ArrayTrajectory.from_arrays(
            np.linspace(0.0, 2.0, 11),
            np.column_stack([np.linspace(0, 6, 11), np.zeros(11), np.zeros(11)]),
        ),
        "pid",
        t_final=2.0,
    ),
    "set1_moved": Scenario(
        usvcore.trajectory.PaperSet1(eta0=(29.0, 1.0, 1.5)), "dobsmc", t_final=1.0
    ),
}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_saved_and_loaded_scenario_runs_to_the_identical_result(name, tmp_path) -> None:
    s = SCENARIOS[name]
    path = tmp_path / f"{name}.toml"
    s.save(path)
    loaded = Scenario.load(path)
    assert loaded == s
    assert loaded.to_toml() == s.to_toml()
    _assert_identical(s.run(), loaded.run())
    # And through pickle, as batches and process pools send it.
    _assert_identical(s.run(), pickle.loads(pickle.dumps(s)).run())


def test_file_is_readable_and_presets_stay_names() -> None:
    text = SCENARIOS["presets"].to_toml()
    assert 'trajectory = "SET1"' in text and 'controller = "dobsmc"' in text
    assert 'vessel = "paper"' in text and 'disturbance = "paper"' in text
    custom = _custom().to_toml()
    # tomli-w writes the segments as an array of inline tables
    assert '{ type = "line", length = 10.0 }' in custom and "[controller.model]" not in custom
    assert 'model = "paper"' in custom
    assert "length = 0.30000000000000004" in custom  # repr: the exact double


@pytest.mark.parametrize("name", ["presets", "custom"])
def test_result_npz_round_trip(name, tmp_path) -> None:
    res = SCENARIOS[name].run()
    path = tmp_path / "run.npz"
    res.save(path)
    back = usvcore.load_result(path)
    _assert_identical(res, back)
    assert back.spec == res.spec
    _assert_identical(Scenario.of(back.spec).run(), res)
    with np.load(path, allow_pickle=False) as raw:  # plain numpy can read it, no pickle
        assert int(raw["usvcore_result"]) == 1
        assert Scenario.from_toml(str(raw["scenario"])) == res.spec


def test_diverged_result_round_trip(tmp_path) -> None:
    res = Scenario("SET1", usvcore.DobSmc(k=-10.0), t_final=5.0).run()
    res.save(tmp_path / "bad.npz")
    back = usvcore.load_result(tmp_path / "bad.npz")
    _assert_identical(res, back)
    assert back.last_valid_time == res.last_valid_time


def test_user_trajectory_cannot_be_written(tmp_path) -> None:
    class Still(usvcore.Trajectory):
        name, t_final, eta0, nu0 = "still", 1.0, np.zeros(3), np.zeros(3)

        def evaluate(self, t):
            z = np.zeros((np.atleast_1d(t).size, 3))
            return z, z, z

    res = usvcore.simulate(Still(), "pid")
    with pytest.raises(ConfigurationError, match="^trajectory: a Still cannot be written"):
        res.save(tmp_path / "x.npz")


GOOD = """\
usvcore_scenario = 1
dt = 0.001
t_final = 1.0
controller = "pid"
trajectory = "SET2"
"""


@pytest.mark.parametrize(
    ("text", "exc", "message"),
    [
        (
            GOOD + "colour = 'red'\n",
            ConfigurationError,
            "scenario: colour: unknown key in scenario; expected one of ['actuator', "
            "'controller', 'disturbance', 'divergence_bound', 'dt', 'environment', "
            "'initial_state', 'integrator', 'max_record_bytes', 'record_every', 'sampling', 'seed', "
            "'t_final', 'trajectory', 'usvcore_scenario', 'vessel']",
        ),
        (
            GOOD.replace("dt = 0.001", "dt = 'fast'"),
            TypeError,
            "scenario: dt: expected a float, got 'fast'",
        ),
        (
            GOOD.replace("dt = 0.001", "dt = -1.0"),
            ConfigurationError,
            "scenario: dt must be > 0, got -1",
        ),
        (
            GOOD.replace("dt = 0.001", "dt = nan"),
            ConfigurationError,
            "scenario: dt must be finite, got NaN",
        ),
        (
            GOOD.replace("t_final = 1.0", "t_final = true"),
            TypeError,
            "scenario: t_final: expected a float, got True",
        ),
        (
            GOOD + "record_every = 2.0\n",
            TypeError,
            "scenario: record_every: expected an integer, got 2.0",
        ),
        (
            GOOD + "initial_state = [1, 2, 'x', 4, 5, 6]\n",
            TypeError,
            "scenario: initial_state[2]: expected a float, got 'x'",
        ),
        (
            GOOD + "initial_state = [1, 2]\n",
            ConfigurationError,
            "scenario: initial_state: expected 6 values [x, y, psi, u, v, r], got 2",
        ),
        (
            GOOD.replace('controller = "pid"', 'controller = "lqr"'),
            ConfigurationError,
            "scenario: controller: unknown preset 'lqr'; expected one of ['adsc', 'dobsmc', 'pid'] or a table",
        ),
        (
            GOOD.replace('controller = "pid"', "controller = 3"),
            TypeError,
            "scenario: controller: expected a preset name or a table, got int 3",
        ),
        (
            GOOD.replace('controller = "pid"\n', "")
            + "[controller]\nkind = 'dobsmc'\ndelta = -1.0\n",
            ConfigurationError,
            "scenario: controller.delta must be > 0, got -1",
        ),
        (GOOD + "[vessel]\nm = 23.8\n", ConfigurationError, "scenario: vessel.iz: missing key"),
        (
            GOOD + "[disturbance]\nbias = [1, 2, 3]\nwind = 3\n",
            ConfigurationError,
            "scenario: disturbance.wind: unknown key in disturbance; expected one of ['bias', "
            "'name', 'terms']",
        ),
        (
            GOOD.replace('trajectory = "SET2"\n', "") + "[trajectory]\nkind = 'segments'\n"
            "start = [0, 0, 0]\nspeed = 3.0\n[[trajectory.segments]]\ntype = 'arc'\nradius = 5.0\n"
            "angle = 0.0\n",
            ConfigurationError,
            "scenario: trajectory.segments[0]: angle must be non-zero, got 0.0",
        ),
        (
            GOOD.replace('trajectory = "SET2"\n', "") + "[trajectory]\nkind = 'segments'\n"
            "start = [0, 0, 0]\nspeed = 3.0\n[[trajectory.segments]]\ntype = 'spiral'\n",
            ConfigurationError,
            "scenario: trajectory.segments[0].type: expected 'line' or 'arc', got 'spiral'",
        ),
        (
            GOOD.replace("usvcore_scenario = 1", "usvcore_scenario = 2"),
            ConfigurationError,
            "scenario: usvcore_scenario: this usvcore reads format 1, got 2",
        ),
        ("dt = [", ConfigurationError, None),
    ],
)
def test_bad_scenario_files_name_the_key(text, exc, message) -> None:
    with pytest.raises(exc) as info:
        Scenario.from_toml(text)
    if message is None:
        assert str(info.value).startswith("scenario: not valid TOML: ")
    else:
        assert str(info.value) == message


def test_load_names_the_file(tmp_path) -> None:
    path = tmp_path / "s.toml"
    path.write_text(GOOD + "extra = 1\n")
    with pytest.raises(ConfigurationError, match=rf"^{path}: extra: unknown key"):
        usvcore.load_scenario(path)
    with pytest.raises(ConfigurationError, match="No such file"):
        usvcore.load_scenario(tmp_path / "missing.toml")


def test_bad_result_file(tmp_path) -> None:
    np.savez(tmp_path / "r.npz", t=np.zeros(3))
    with pytest.raises(ConfigurationError) as info:
        usvcore.load_result(tmp_path / "r.npz")
    assert str(info.value) == (
        f"{tmp_path / 'r.npz'}: not a usvcore result file (an NPZ archive without 'usvcore_result')"
    )
    (tmp_path / "junk.npz").write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(ConfigurationError, match=r"not a usvcore result file \(a damaged NPZ"):
        usvcore.load_result(tmp_path / "junk.npz")


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "usvcore", *args], capture_output=True, text=True, check=False
    )


def test_cli_runs_a_scenario_and_writes_the_result(tmp_path) -> None:
    s = SCENARIOS["custom"]
    s.save(tmp_path / "s.toml")
    out = _cli("simulate", "--scenario", str(tmp_path / "s.toml"), "--out", str(tmp_path / "r.npz"))
    assert out.returncode == 0, out.stderr
    expected = s.run()
    for name, value in expected.miac().items():
        assert f"| {name}_e | {value:.6g} |" in out.stdout
    _assert_identical(usvcore.load_result(tmp_path / "r.npz"), expected)


def test_cli_scenario_errors_and_divergence(tmp_path) -> None:
    (tmp_path / "bad.toml").write_text(GOOD + "oops = 1\n")
    out = _cli("simulate", "--scenario", str(tmp_path / "bad.toml"))
    assert out.returncode == 2 and "oops: unknown key" in out.stderr
    out = _cli("simulate", "SET1", "--scenario", str(tmp_path / "bad.toml"))
    assert out.returncode == 2 and "drop TRAJECTORY" in out.stderr
    Scenario("SET1", usvcore.DobSmc(k=-10.0), t_final=5.0).save(tmp_path / "unstable.toml")
    out = _cli("simulate", "--scenario", str(tmp_path / "unstable.toml"))
    assert out.returncode == 3 and "run diverged at t = " in out.stderr
    assert "MIAC" not in out.stdout


@pytest.mark.parametrize(("path", "shown"), [(3, "int"), (None, "NoneType"), (b"r.npz", "bytes")])
def test_result_files_refuse_a_path_that_is_not_one(tmp_path, path, shown) -> None:
    res = usvcore.simulate("SET1", "pid", t_final=0.01)
    message = f"path: expected a str or os.PathLike, got {shown}"
    for call in (res.save, lambda p: usvcore.save_result(res, p), usvcore.load_result):
        with pytest.raises(TypeError, match=f"^{re.escape(message)}$"):
            call(path)

"""C2 = PID (42) readings (issue 17): ``integral_frame``, ``derivative`` and ``xi0``.

- each option's law equals an independent numpy implementation of (42) with that reading, at
  single evaluations (``_core.controller_output``: tau, the integral's derivative, the
  initial state) and over a short closed-loop run (``reference_loop.ReferencePid``);
- the defaults are (42) as printed, bit for bit;
- the options round-trip through Scenario TOML and result files, and are written only when set;
- bad values are refused with exact messages, by the Python layer and by the core.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import usvcore
from usvcore import Pid, _core

try:  # tests/ as a package
    from . import reference_loop as ref
except ImportError:  # tests/ on sys.path
    import reference_loop as ref

READINGS = list(itertools.product(("earth", "body"), ("error", "measurement")))
GAINS = {"kp": [100.0, 80.0, 60.0], "kd": [90.0, 70.0, 50.0], "ki": [20.0, 10.0, 5.0]}


def _numpy_pid(frame, derivative, eta, nu, eta_d, eta_d_dot, xi):
    """(42) written out here: e = eta_d - eta (heading wrapped), eta-dot = R nu (1)."""
    kp, kd, ki = (np.array(GAINS[k]) for k in ("kp", "kd", "ki"))
    c, s = math.cos(eta[2]), math.sin(eta[2])
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    e = eta_d - eta
    e[2] = (e[2] + math.pi) % (2 * math.pi) - math.pi
    eta_dot = rot @ nu
    e_dot = eta_d_dot - eta_dot if derivative == "error" else -eta_dot
    if frame == "earth":
        return rot.T @ (kp * e + kd * e_dot + ki * xi), e
    return rot.T @ (kp * e + kd * e_dot) + ki * xi, rot.T @ e


@pytest.mark.parametrize(("frame", "derivative"), READINGS)
def test_law_equals_numpy_at_random_states(frame, derivative) -> None:
    rng = np.random.default_rng(17)
    c = usvcore.Pid(**GAINS, integral_frame=frame, derivative=derivative, xi0=[0.3, -0.2, 0.1])
    for _ in range(50):
        eta = rng.normal(size=3) * [5.0, 5.0, 2.0]
        nu = rng.normal(size=3)
        row = rng.normal(size=9)
        xi = rng.normal(size=3)
        out = _core.controller_output(
            controller=c.to_core(),
            model=None,
            t=0.3,
            eta=list(eta),
            nu=list(nu),
            reference=list(row),
            state=[*xi, 0.0, 0.0, 0.0],
        )
        tau, xi_dot = _numpy_pid(frame, derivative, eta, nu, row[0:3], row[3:6], xi)
        np.testing.assert_allclose(out["tau"], tau, rtol=1e-13, atol=1e-11)
        np.testing.assert_allclose(out["state_dot"][:3], xi_dot, rtol=1e-13, atol=1e-13)
        assert out["state_dot"][3:] == [0.0, 0.0, 0.0]
        assert out["initial_state"] == [0.3, -0.2, 0.1, 0.0, 0.0, 0.0]


def test_readings_differ_where_they_should() -> None:
    """At psi != 0 the body integral differs; with a moving reference the derivative does."""
    args = dict(
        model=None, t=0.0, eta=[1.0, 2.0, 0.7], nu=[0.5, 0.1, 0.2], state=[1.0, 2.0, 3.0, 0, 0, 0]
    )
    ref_row = [2.0, 1.0, 0.5, 1.0, 0.5, 0.1, 0.0, 0.0, 0.0]
    taus = {
        r: _core.controller_output(
            controller=usvcore.Pid(integral_frame=r[0], derivative=r[1]).to_core(),
            reference=ref_row,
            **args,
        )["tau"]
        for r in READINGS
    }
    assert len({tuple(t) for t in taus.values()}) == 4


@pytest.mark.parametrize(("frame", "derivative"), READINGS)
@pytest.mark.parametrize("traj", ["SET1", "SET2"])
def test_closed_loop_equals_numpy_reference(traj, frame, derivative) -> None:
    xi0 = [0.5, -0.4, 0.05]
    c = usvcore.Pid(**GAINS, integral_frame=frame, derivative=derivative, xi0=xi0)
    res = usvcore.simulate(traj, c, t_final=2.0)
    rr = ref.simulate(
        traj,
        ref.ReferencePid(**GAINS, integral_frame=frame, derivative=derivative, xi0=xi0),
        t_final=2.0,
        dt=1e-3,
    )
    np.testing.assert_allclose(res.eta, rr.eta, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.nu, rr.nu, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.tau, rr.tau, rtol=0, atol=1e-7)


def test_xi0_enters_at_t0() -> None:
    """tau(0) carries R^T Ki xi0 (earth) or Ki xi0 (body) on top of the xi0 = 0 force."""
    xi0 = np.array([0.5, -0.4, 0.05])
    ki = np.array(GAINS["ki"])
    base = usvcore.simulate("SET1", usvcore.Pid(**GAINS), t_final=0.01)
    psi0 = base.eta[0, 2]
    c, s = math.cos(psi0), math.sin(psi0)
    rot_t = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    for frame, extra in (("earth", rot_t @ (ki * xi0)), ("body", ki * xi0)):
        res = usvcore.simulate(
            "SET1", usvcore.Pid(**GAINS, integral_frame=frame, xi0=xi0), t_final=0.01
        )
        np.testing.assert_allclose(res.tau[0] - base.tau[0], extra, rtol=1e-12, atol=1e-12)


def test_defaults_are_42_as_printed_bit_for_bit() -> None:
    a = usvcore.simulate("SET1", "pid", t_final=2.0)
    b = usvcore.simulate(
        "SET1",
        usvcore.Pid(integral_frame="earth", derivative="error", xi0=[0.0, 0.0, 0.0]),
        t_final=2.0,
    )
    for name in ("eta", "nu", "tau"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    p = usvcore.Pid()
    assert (p.integral_frame, p.derivative, p.xi0.tolist()) == ("earth", "error", [0.0] * 3)


def test_scenario_toml_and_result_file_round_trip(tmp_path) -> None:
    c = usvcore.Pid(integral_frame="body", derivative="measurement", xi0=[0.1, 0.2, 0.3])
    s = usvcore.Scenario("SET2", c, t_final=1.0)
    text = s.to_toml()
    for line in ('integral_frame = "body"', 'derivative = "measurement"', "xi0 = ["):
        assert line in text
    back = usvcore.Scenario.from_toml(text)
    assert back == s
    assert (back.controller.integral_frame, back.controller.derivative) == ("body", "measurement")
    assert back.controller.xi0.tolist() == [0.1, 0.2, 0.3]
    res = s.run()
    assert np.array_equal(back.run().tau, res.tau)
    res.save(tmp_path / "pid.npz")
    loaded = usvcore.load_result(tmp_path / "pid.npz")
    assert loaded.spec == s and np.array_equal(loaded.tau, res.tau)
    # The paper's law writes the preset name; any other writes every setting (the core's
    # settings table, defaults included), and a file with the gains alone still loads.
    assert 'controller = "pid"' in usvcore.Scenario("SET1", "pid").to_toml()
    written = usvcore.Scenario("SET1", Pid(kp=50.0)).to_toml()
    for key in ("integral_frame", "derivative", "xi0"):
        assert f"\n{key} = " in written
    minimal = 'usvcore_scenario = 1\ntrajectory = "SET1"\n[controller]\nkind = "pid"\nkp = 50.0\n'
    assert usvcore.Scenario.from_toml(minimal).controller.to_core() == Pid(kp=50.0).to_core()
    # Each option alone round-trips.
    for one in (
        usvcore.Pid(integral_frame="body"),
        usvcore.Pid(derivative="measurement"),
        usvcore.Pid(xi0=[0.0, 0.0, -1.0]),
    ):
        sc = usvcore.Scenario("SET1", one)
        assert usvcore.Scenario.from_toml(sc.to_toml()) == sc


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        (
            {"integral_frame": "world"},
            usvcore.ConfigurationError,
            "controller.integral_frame: expected 'earth' or 'body', got 'world'",
        ),
        (
            {"integral_frame": None},
            usvcore.ConfigurationError,
            "controller.integral_frame: expected 'earth' or 'body', got None",
        ),
        (
            {"derivative": "Error"},
            usvcore.ConfigurationError,
            "controller.derivative: expected 'error' or 'measurement', got 'Error'",
        ),
        (
            {"derivative": 1},
            usvcore.ConfigurationError,
            "controller.derivative: expected 'error' or 'measurement', got 1",
        ),
        (
            {"xi0": [1.0, 2.0]},
            usvcore.ConfigurationError,
            "controller.xi0: expected a scalar or 3 values, got 2 values",
        ),
        (
            {"xi0": [math.nan, 0.0, 0.0]},
            usvcore.ConfigurationError,
            "controller.xi0[0]: expected a finite number, got nan",
        ),
        ({"xi0": "a"}, TypeError, "controller.xi0: expected a scalar or 3 values, got 'a'"),
    ],
)
def test_bad_options_are_refused(kwargs, error, message) -> None:
    with pytest.raises(error) as info:
        usvcore.Pid(**kwargs)
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        (
            "integral_frame",
            "world",
            "controller.integral_frame: expected 'earth' or 'body', got 'world'",
        ),
        (
            "derivative",
            "kick",
            "controller.derivative: expected 'error' or 'measurement', got 'kick'",
        ),
        ("xi0", [0.0, math.inf, 0.0], "controller.xi0[1]: expected a finite number, got inf"),
        ("xi0", [0.0, 1.0], "controller.xi0: expected a scalar or 3 values, got 2 values"),
    ],
)
def test_core_refuses_bad_options(key, value, message) -> None:
    d = usvcore.Pid().to_core() | {key: value}
    with pytest.raises(usvcore.ConfigurationError) as info:
        _core.controller_output(
            controller=d, model=None, t=0.0, eta=[0, 0, 0], nu=[0, 0, 0], reference=[0.0] * 9
        )
    assert str(info.value) == message


def test_scenario_file_with_a_bad_option_names_the_key() -> None:
    text = usvcore.Scenario("SET1", usvcore.Pid(integral_frame="body")).to_toml()
    with pytest.raises(usvcore.ConfigurationError) as info:
        usvcore.Scenario.from_toml(text.replace('"body"', '"world"'))
    assert "controller.integral_frame: expected 'earth' or 'body', got 'world'" in str(info.value)

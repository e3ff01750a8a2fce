"""Bad input everywhere: each public entry point raises a usvcore exception (or TypeError for a
wrong type) whose message names the argument, shows the value and says what was expected.

The low-level ``usvcore._core`` functions are held to the same rule: they are reachable from
Python, so no argument may make a Rust panic (or an abort) reach the interpreter.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
import usvcore
from usvcore import _core
from usvcore.errors import ConfigurationError, MemoryLimitError, UsvcoreError

try:
    from .core_run import core_simulate
except ImportError:  # tests/ on sys.path
    from core_run import core_simulate

CE, ME = ConfigurationError, MemoryLimitError


def _raises(exc: type[BaseException], message: str, fn, *args, **kwargs) -> None:
    with pytest.raises(exc) as info:
        fn(*args, **kwargs)
    assert str(info.value) == message, str(info.value)


SIM_CASES = [
    ({"dt": 0.0}, CE, "dt must be > 0, got 0"),
    ({"dt": -1e-3}, CE, "dt must be > 0, got -0.001"),
    ({"dt": float("nan")}, CE, "dt must be finite, got NaN"),
    ({"dt": "0.001"}, TypeError, "dt: expected a float, got '0.001'"),
    ({"dt": True}, TypeError, "dt: expected a float, got True"),
    ({"t_final": -2.0}, CE, "t_final must be > 0, got -2"),
    ({"t_final": float("inf")}, CE, "t_final must be finite, got inf"),
    ({"t_final": "long"}, TypeError, "t_final: expected a float, got 'long'"),
    (
        {"dt": 1e-300, "t_final": 1.0},
        CE,
        "dt: t_final / dt = 1.000e300 steps is more than the 1099511627776 a run may take",
    ),
    ({"record_every": 0}, CE, "record_every: must be an integer >= 1 (and < 2**64), got 0"),
    ({"record_every": 2.5}, TypeError, "record_every: expected an integer, got 2.5"),
    (
        {"max_record_bytes": -5},
        CE,
        "max_record_bytes: must be an integer >= 1 (and < 2**64), got -5",
    ),
    ({"divergence_bound": 0.0}, CE, "divergence_bound must be > 0, got 0"),
    (
        {"initial_state": [0.0] * 5},
        CE,
        "initial_state: expected 6 values [x, y, psi, u, v, r], got 5",
    ),
    (
        {"initial_state": [0, 0, float("nan"), 0, 0, 0]},
        CE,
        "initial_state[2] must be finite, got NaN",
    ),
    ({"initial_state": "abc"}, TypeError, "initial_state: expected a list, got 'abc'"),
    (  # a boolean is not a number here (it would become 1.0 or 0.0), as for real()
        {"initial_state": [0.0, 0.0, 0.0, True, 0.0, 0.0]},
        TypeError,
        "initial_state[3]: expected a float, got True",
    ),
    (
        {"initial_state": np.zeros(6, dtype=bool)},
        TypeError,
        "initial_state[0]: expected a float, got False",
    ),
    (
        {"vessel": "titanic"},
        CE,
        "vessel: unknown preset 'titanic'; expected one of ['cybership2', 'paper'] or a Vessel",
    ),
    ({"vessel": 3}, TypeError, "vessel: expected a preset name or a usvcore.Vessel, got int"),
    (
        {"disturbance": "storm"},
        CE,
        "disturbance: unknown preset 'storm'; expected one of ['none', 'paper'] or a Disturbance",
    ),
]


@pytest.mark.parametrize(("kwargs", "exc", "message"), SIM_CASES)
def test_simulate_rejects_bad_arguments(kwargs, exc, message) -> None:
    _raises(exc, message, usvcore.simulate, "SET1", "dobsmc", **{"t_final": 1.0, **kwargs})


def test_simulate_rejects_bad_names() -> None:
    _raises(
        CE,
        "controller: unknown name 'lqr'; expected one of ['adsc', 'c1', 'c2', 'c3', 'dobsmc', "
        "'pid'] or a DobSmc, Pid, Adsc, OpenLoop, PathFollowing, PythonLaw or CompiledLaw instance",
        usvcore.simulate,
        "SET1",
        "lqr",
    )
    _raises(
        TypeError,
        "controller: expected a name or a usvcore controller object, got list",
        usvcore.simulate,
        "SET1",
        [1],
    )
    with pytest.raises(CE, match=re.escape("trajectory must be one of 'SET1', 'SET2'")):
        usvcore.simulate("SET3", "pid")


def test_memory_guard_message_for_a_year_at_1khz() -> None:
    _raises(
        ME,
        "record_every: the run would record 31536000001 samples (6307200000200 bytes), over the limit of "
        "4294967296 bytes (max_record_bytes); use record_every >= 1469 or a shorter t_final",
        usvcore.simulate,
        "SET1",
        "dobsmc",
        t_final=365 * 86400.0,
    )
    assert issubclass(ME, CE) and issubclass(ME, ValueError)


def test_memory_guard_suggests_the_smallest_record_every_that_fits() -> None:
    # 10 s at 1 kHz: 10001 records of 200 bytes. The reference a run holds at a time (one chunk
    # of 8193 of the 20001 stage times, 288 bytes each, not shrunk by record_every) needs more
    # than the budget too, so it is named.
    budget = 1_000_000
    with pytest.raises(ME) as info:
        usvcore.simulate("SET1", "pid", t_final=10.0, max_record_bytes=budget)
    msg = str(info.value)
    assert msg.startswith(
        "record_every: the run would record 10001 samples (2000200 bytes), over the limit of "
        "1000000 bytes (max_record_bytes); use record_every >= 3 or a shorter"
    )
    assert msg.endswith(
        "the reference it holds at a time (8193 RK4 stage times, 2359584 bytes) would not "
        "fit either, whatever record_every is: also raise max_record_bytes"
    )

    def samples(k: int) -> int:  # steps 0, k, 2k, ... and the final time
        return 10000 // k + 1 + (10000 % k != 0)

    assert samples(3) * 200 <= budget < samples(2) * 200


def test_controller_and_vessel_constructors() -> None:
    _raises(CE, "controller.delta must be > 0, got -0.1", usvcore.DobSmc, delta=-0.1)
    # k=False used to be taken as the gain 0 (found by tests/test_public_api_hypothesis.py).
    _raises(
        TypeError, "controller.k: expected a scalar or 3 values, got False", usvcore.DobSmc, k=False
    )
    _raises(
        CE,
        "controller.k: expected a scalar or 3 values, got 2 values",
        usvcore.DobSmc,
        k=[1.0, 2.0],
    )
    _raises(
        CE,
        "controller.form: expected 'exact' or 'printed', got 'typo'",
        usvcore.DobSmc,
        form="typo",
    )
    _raises(
        CE,
        "controller.h: H is singular (singular values [0.0, 0.0, 0.0]); the observer (19) needs "
        "H^-1, got [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]",
        usvcore.DobSmc,
        h=np.zeros((3, 3)),
    )
    _raises(
        CE,
        "controller.h: H is ill-conditioned (condition number 1e+13 > 1e12, singular values "
        "[1.0, 1.0, 1e-13]); the observer (19) needs an accurate H^-1, got "
        "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1e-13]]",
        usvcore.DobSmc,
        h=np.diag([1.0, 1.0, 1e-13]),
    )
    _raises(
        TypeError,
        "controller.model: expected a usvcore.Vessel, got str",
        usvcore.DobSmc,
        model="paper",
    )
    _raises(CE, "controller.kp: expected a finite number, got inf", usvcore.Pid, kp=float("inf"))
    _raises(CE, "vessel.m must be finite, got NaN", usvcore.Vessel.paper().replace, m=float("nan"))
    _raises(
        TypeError, "vessel.name: expected a str, got int", usvcore.Vessel.paper().replace, name=3
    )
    _raises(CE, "vessel.m must be > 0, got -1", usvcore.Vessel.paper().replace, m=-1.0)
    with pytest.raises(CE, match=r"^vessel: the mass matrix M of \(4\) must be invertible"):
        usvcore.Vessel.paper().replace(iz=1e-9, n_rdot=0.0, xg=10.0)


def test_disturbance_constructors() -> None:
    _raises(
        CE,
        "disturbance.terms[0].channel: must be 0, 1 or 2, got 3",
        usvcore.Disturbance,
        terms=[[3, 0, 1, 1, 0]],
    )
    _raises(
        CE,
        "disturbance.terms[0]: expected 5 values, got 4 values",
        usvcore.Disturbance,
        terms=[[0, 0, 1, 1]],
    )
    _raises(
        TypeError,
        "disturbance.sin: expected (channel, amplitude, omega, phase) tuples, got int",
        usvcore.Disturbance.sinusoids,
        sin=5,
    )
    _raises(
        TypeError, "disturbance.name: expected a str, got NoneType", usvcore.Disturbance, name=None
    )
    _raises(CE, "d: all values must be finite, got nan", usvcore.Disturbance.constant, float("nan"))


def test_waterjet_and_matrices() -> None:
    _raises(CE, "thrust: must be finite, got inf", usvcore.waterjet_tau, float("inf"), 0.0)
    _raises(
        CE,
        "nu: expected a scalar or 3 values, got shape (2,)",
        usvcore.Vessel.paper().coriolis,
        [1.0, 2.0],
    )


class _BadShapes(usvcore.Trajectory):
    name, t_final = "bad", 1.0
    eta0 = np.zeros(3)
    nu0 = np.zeros(3)

    def evaluate(self, t):
        t = np.atleast_1d(t)
        return np.zeros((t.size, 2)), np.zeros((t.size, 3)), np.zeros((t.size, 3))


class _NaNReference(_BadShapes):
    def evaluate(self, t):
        t = np.atleast_1d(t)
        eta = np.zeros((t.size, 3))
        eta[5, 1] = np.nan
        return eta, np.zeros_like(eta), np.zeros_like(eta)


def test_user_trajectories_that_misbehave() -> None:
    _raises(
        CE,
        "trajectory: _BadShapes.evaluate must return three arrays of shape (2001, 3), got "
        "shapes [(2001, 2), (2001, 3), (2001, 3)]",
        usvcore.simulate,
        _BadShapes(),
        "pid",
    )
    _raises(
        CE,
        "trajectory: _NaNReference.evaluate returned nan in eta_d[:, 1] at t = 0.0025 s",
        usvcore.simulate,
        _NaNReference(),
        "pid",
    )


# -- the compiled entry points ------------------------------------------------------------------

PAPER = usvcore.Vessel.paper().to_dict()
GOOD = {
    "plant": PAPER,
    "controller": usvcore.DobSmc().to_core(),
    "controller_model": None,
    "disturbance_bias": [0.0, 0.0, 0.0],
    "disturbance_terms": np.zeros((0, 5)),
    "dt": 0.1,
    "t_final": 0.2,
    "initial_state": [0.0] * 6,
    "reference": np.zeros((5, 9)),
    "record_every": 1,
    "max_record_bytes": 1 << 20,
    "divergence_bound": 1e8,
}

CORE_CASES = [
    ({"record_every": -1}, CE, "record_every: must be an integer >= 1 (and < 2**64), got -1"),
    (
        {"record_every": 2**70},
        CE,
        "record_every: must be an integer >= 1 (and < 2**64), got 1180591620717411303424",
    ),
    ({"record_every": "1"}, TypeError, "record_every: expected an integer, got '1'"),
    ({"record_every": True}, TypeError, "record_every: expected an integer, got True"),
    ({"max_record_bytes": 0}, CE, "max_record_bytes: must be an integer >= 1 (and < 2**64), got 0"),
    ({"divergence_bound": float("nan")}, CE, "divergence_bound must be finite, got NaN"),
    (
        {"initial_state": [0.0] * 7},
        CE,
        "initial_state: expected 6 values [x, y, psi, u, v, r], got 7",
    ),
    ({"initial_state": [float("inf")] + [0.0] * 5}, CE, "initial_state[0] must be finite, got inf"),
    (
        {"reference": np.zeros((4, 9))},
        CE,
        "reference: a chunk of 4 stage samples after 0 of 5 does not end on a step boundary "
        "(the first chunk has 2 m + 1 samples, later ones 2 m)",
    ),
    (
        {"reference": np.zeros((5, 8))},
        CE,
        "reference.eta_d_ddot: expected shape (5, 3), got [5, 2]",
    ),
    ({"plant": None}, TypeError, "failed to extract field RunSettings.plant"),
    ({"plant": {**PAPER, "mass": 1.0}}, CE, None),
    ({"plant": {k: v for k, v in PAPER.items() if k != "m"}}, CE, "vessel: missing key 'm'"),
    ({"plant": {**PAPER, "m": "heavy"}}, TypeError, "vessel.m: expected a float, got 'heavy'"),
    ({"controller": {"kind": 3}}, TypeError, "controller.kind: expected a str, got 3"),
    (
        {"controller": {"kind": "lqr"}},
        CE,
        "controller: unknown kind 'lqr'; expected 'dobsmc', 'pid', 'adsc', 'open_loop' or 'path_following'",
    ),
    (
        {"controller": {**usvcore.DobSmc().to_core(), "h": [0.0] * 9}},
        CE,
        "controller.h: H is singular (singular values [0.0, 0.0, 0.0]); the observer (19) needs "
        "H^-1, got [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]",
    ),
    (
        {"controller": {**usvcore.DobSmc().to_core(), "k": [1.0, float("nan"), 1.0]}},
        CE,
        "controller.k[1]: expected a finite number, got nan",
    ),
    (
        {"disturbance_terms": np.array([[0.0, 2.0, 1.0, 1.0, 0.0]])},
        CE,
        "disturbance.terms[0].kind: must be 0 (sin) or 1 (cos), got 2",
    ),
    (
        {"disturbance_terms": np.array([[np.nan, 0.0, 1.0, 1.0, 0.0]])},
        CE,
        "disturbance.terms[0].channel: must be 0, 1 or 2, got NaN",
    ),
    ({"disturbance_bias": [0.0, 0.0]}, CE, "disturbance.bias: expected 3 values, got 2"),
    (
        {"disturbance_terms": np.zeros((2, 4))},
        CE,
        "disturbance.terms: expected shape (n, 5), got [2, 4]",
    ),
    ({"dt": 1e-6, "t_final": 1e4}, ME, None),
]


@pytest.mark.parametrize(("change", "exc", "message"), CORE_CASES)
def test_core_run_entry_point(change, exc, message) -> None:
    with pytest.raises(exc) as info:
        core_simulate(**{**GOOD, **change})
    if message is not None:
        assert str(info.value) == message
    assert isinstance(info.value, (UsvcoreError, TypeError))


def test_core_run_names_a_missing_setting() -> None:
    settings = {k: v for k, v in GOOD.items() if k not in ("plant", "reference")}
    _raises(CE, "Run: missing key 'plant'", _core.Run, settings)


def test_core_reads_a_strided_disturbance_table_as_a_contiguous_one() -> None:
    terms = np.array([[0.0, 1.0, 2.0, 3.0, 0.5], [2.0, 0.0, 1.0, 2.0, -0.5]])
    strided = np.zeros((2, 10))
    strided[:, ::2] = terms
    assert not strided[:, ::2].flags.c_contiguous
    a = core_simulate(**{**GOOD, "disturbance_terms": terms})
    b = core_simulate(**{**GOOD, "disturbance_terms": strided[:, ::2]})
    assert a["disturbance"].tolist() == b["disturbance"].tolist()
    assert a["disturbance"][-1, 0] != 0.0


def test_core_entry_point_runs_with_good_arguments() -> None:
    out = core_simulate(**GOOD)
    assert out["status"] == "ok" and out["t"].tolist() == [0.0, 0.1, 0.2]


def test_core_small_entry_points() -> None:
    _raises(
        ME,
        "the run needs the reference at 20000000001 RK4 stage times (5760000000288 bytes "
        "with temporaries), over the limit of 4294967296 bytes (max_record_bytes) whatever "
        "record_every is; use a larger dt or a shorter t_final",
        _core.TimeGrid(1e-9, 10.0).stage_times,
        0,
        20_000_000_001,
    )
    _raises(CE, "nu: expected 3 values, got 2", _core.vessel_matrices, PAPER, [0.0, 0.0])
    _raises(CE, "nu[2] must be finite, got NaN", _core.vessel_matrices, PAPER, [0.0, 0.0, np.nan])
    _raises(CE, "delta must be finite, got NaN", _core.waterjet_tau, 1.0, np.nan, 0.5)
    with pytest.raises(TypeError):
        _core.TimeGrid("a", 1.0)

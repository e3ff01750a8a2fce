"""A property test over the step API, the environments and the user laws (issue 25).

Every example calls one constructor or method of ``Plant``, ``PlantBatch``, ``ControlStepper``,
``PathTrackingEnv``, the vector env, ``PythonLaw`` or ``CompiledLaw`` with a valid baseline of
arguments in which at most one argument is replaced by a drawn value (valid variants, values
at the edges of the float range, and junk of every type). Whatever is drawn:

- the only exceptions are usvcore's (:class:`usvcore.UsvcoreError`, a ValueError) or a
  ``TypeError``, and the message names the argument that was replaced (``tau: ...``); never
  numpy's, numba's, gymnasium's or a builtin ``OverflowError``/``MemoryError``;
- a state returned with status ``"ok"`` is finite and within the divergence bound; a
  ``ControlStepper`` command is finite; an environment's observation and reward are finite,
  whether the episode goes on or ends;
- time advances: a plant reset at ``t`` is past ``t`` after one step;
- nothing crashes the interpreter (a crash fails the whole run) and nothing hangs (every call
  is refused or done within the test's deadline).

Each test draws several hundred examples (2,450 in all); CI runs them derandomised (the
hypothesis profile ``CI=true`` selects, ``tests/conftest.py``).
"""

from __future__ import annotations

import ctypes
import math
import re
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
import usvcore
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from usvcore import UsvcoreError

gym = pytest.importorskip("gymnasium")
import usvcore.envs  # noqa: E402  (registers the environments)
from usvcore.envs import PathTrackingEnv  # noqa: E402
from usvcore.envs.vector import PathTrackingVectorEnv  # noqa: E402

SETTINGS = settings(
    max_examples=250,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)

BOUND = 1e8

# Junk of every type, and numbers at the edges of what a float can hold.
JUNK: list[Any] = [
    None,
    True,
    False,
    "",
    "x",
    b"1",
    math.nan,
    math.inf,
    -math.inf,
    -1,
    0,
    -1.0,
    0.0,
    1.5,
    1e300,
    1e-300,
    -1e300,
    2**63,
    2**64,
    2**70,
    -(2**63),
    1j,
    np.float32(0.5),
    np.int64(2),
    np.uint64(3),
    np.bool_(True),
    [1.0, 2.0],
    [[1.0]],
    [1.0, 2.0, 3.0, 4.0],
    [math.nan, 0.0, 0.0],
    [1e308, 1e308, 1e308],
    [True, False, True],
    ["1", "2", "3"],
    [1j, 0, 0],
    {"a": 1},
    object(),
    np.ma.masked_array([1.0, 2.0, 3.0], mask=[1, 0, 0]),
    np.array([1.0, 2.0, 3.0]) + 0j,
    np.zeros((3, 3)),
    np.zeros((2, 3)),
    np.array([1, 2, 3], dtype=object),
]


def _named(exc: BaseException, names: tuple[str, ...]) -> bool:
    text = str(exc).lower()
    return any(n.lower() in text for n in names)


def check_call(
    fn: Callable[[], Any], param: str | None, names: tuple[str, ...] | None = None
) -> Any:
    """``fn()``; None if it raised an allowed error that names ``param`` (or one of ``names``).

    A foreign exception, or a usvcore one that does not say which argument is wrong when an
    argument was replaced, fails the example.
    """
    try:
        return fn()
    except (UsvcoreError, TypeError) as exc:
        if param is None:
            raise AssertionError(f"the valid baseline raised {type(exc).__name__}: {exc}") from exc
        want = names if names is not None else (param,)
        assert _named(exc, want), (
            f"{type(exc).__name__} for a bad {param!r} does not name it (nor {want}): {exc}"
        )
        event(f"{param}: {type(exc).__name__}")
        return None


@st.composite
def one_replaced(draw: Any, variants: dict[str, list[Any]]) -> tuple[str | None, Any]:
    """``(None, None)`` (the baseline) once in ten, else a parameter and a drawn value: one of
    its own variants or junk."""
    if draw(st.integers(0, 9)) == 0:
        return None, None
    param = draw(st.sampled_from(sorted(variants)))
    pool = variants[param] + JUNK
    return param, draw(st.sampled_from(pool))


def finite_ok(state: np.ndarray, bound: float = BOUND) -> None:
    assert np.all(np.isfinite(state)), state
    assert np.all(np.abs(state) <= bound), state


# ---------------------------------------------------------------------------------- Plant

_ENVS = [
    None,
    usvcore.Current(0.2, 0.5),
    (usvcore.Current(0.1, 1.0), usvcore.Waves(0.03, 1.2)),
    usvcore.Wind(5.0, 0.0),
]
_ACTUATORS = [
    None,
    usvcore.ForceLimits(max=[50.0, 50.0, 20.0]),
    usvcore.ForceLimits(max=[50.0, 50.0, 20.0], rate=[100.0, 100.0, 50.0]),
    usvcore.WaterJet(thrust_max=200.0, thrust_rate=400.0, delta_rate=1.0),
]
PLANT_BASE = {
    "vessel": "paper",
    "disturbance": "paper",
    "dt": 1e-3,
    "environment": None,
    "actuator": None,
    "seed": 0,
    "divergence_bound": BOUND,
}
PLANT_VARIANTS = {
    "vessel": ["cybership2", "PAPER", "nope", usvcore.Vessel.cybership2()],
    "disturbance": ["none", None, "nope"],
    "dt": [5e-4, 2e-3, 0.01, 1e-9, 1e300, np.float32(1e-3)],
    "environment": _ENVS,
    "actuator": _ACTUATORS,
    "seed": [1, 2**64 - 1, 2**64, -1, 1.5, np.uint64(5)],
    "divergence_bound": [1.0, 1e300, 1.7e308, 0.5],
}
STEP_VARIANTS = {
    "tau": [
        [20.0, 0.0, 0.0],
        [1e308, 0.0, 0.0],
        [-1e308, 1e308, 1e308],
        [1e6, 1e6, 1e6],
        np.array([1.0, 2.0, 3.0], dtype=np.float32),
        (5, 5, 5),
    ],
    "duration": [None, 2e-3, 0.1, 1.0, 0.0015, 1e-300, 1e20, 1e300, np.float32(0.01), 2**63],
}
RESET_VARIANTS = {
    "eta": [[1.0, 2.0, 0.5], [1e300, 0.0, 0.0], [0.0, 0.0, 1e10]],
    "nu": [[1.0, 0.0, 0.0], [1e9, 0.0, 0.0], [1e300, 0.0, 0.0]],
    "t": [5.0, 1e6, 1e12, 1e17, 1e300, -5.0, np.float32(2.0)],
    "seed": [None, 7, 2**64 - 1, 2**64, -1, 1.5],
}
# Aliases a message may use for the argument (a state beyond the bound names the state).
PLANT_NAMES: dict[str, tuple[str, ...]] = {
    "eta": ("eta", "state"),
    "nu": ("nu", "state"),
    "tau": ("tau",),
    "duration": ("duration",),
}


def _plant(**kw: Any) -> usvcore.Plant:
    return usvcore.Plant(**{**PLANT_BASE, **kw})


def _check_plant(p: usvcore.Plant, state: np.ndarray, bound: float = BOUND) -> None:
    assert state.shape == (6,)
    if p.status == "ok":
        finite_ok(state, bound)
    else:
        assert p.status == "diverged", p.status
        assert p.status_reason, "a diverged plant says why"


@SETTINGS
@given(one_replaced(PLANT_VARIANTS))
def test_plant_constructor_then_use(change: tuple[str | None, Any]) -> None:
    param, value = change
    kw = {} if param is None else {param: value}
    p = check_call(lambda: _plant(**kw), param)
    if p is None:
        return
    bound = PLANT_BASE["divergence_bound"] if param != "divergence_bound" else float(value)
    # A start beyond the bound is refused (the plant would start diverged), naming the entry.
    s = check_call(
        lambda: p.reset(eta=[0.0, 0.0, 0.0], nu=[1.0, 0.0, 0.0]), param, ("nu[0]", "bound")
    )
    if s is None:
        return
    finite_ok(s, bound)
    out = check_call(lambda: p.step([20.0, 0.0, 0.0], duration=10 * p.dt), "dt", ("duration",))
    if out is not None and p.status == "ok":
        finite_ok(out, bound)


@SETTINGS
@given(one_replaced(STEP_VARIANTS), st.booleans())
def test_plant_step(change: tuple[str | None, Any], twice: bool) -> None:
    param, value = change
    kw: dict[str, Any] = {"tau": [20.0, 0.0, 0.0], "duration": 0.01}
    if param is not None:
        kw[param] = value
    p = _plant(actuator=usvcore.ForceLimits(max=[1e300, 1e300, 1e300]) if twice else None)
    p.reset(nu=[1.0, 0.0, 0.0])
    out = check_call(lambda: p.step(**kw), param, PLANT_NAMES.get(param or "", None))
    if out is None:
        return
    _check_plant(p, out)
    if p.status == "ok":
        t0 = p.t
        out = p.step([0.0, 0.0, 0.0])
        assert p.t > t0
        _check_plant(p, out)
    else:
        # A diverged plant refuses to step until reset, then steps again.
        with pytest.raises(UsvcoreError, match="diverged"):
            p.step([0.0, 0.0, 0.0])
        finite_ok(p.reset())


@SETTINGS
@given(one_replaced(RESET_VARIANTS))
def test_plant_reset(change: tuple[str | None, Any]) -> None:
    param, value = change
    kw: dict[str, Any] = {"eta": [0.0, 0.0, 0.0], "nu": [1.0, 0.0, 0.0], "t": 0.0}
    if param is not None:
        kw[param] = value
    p = _plant(environment=usvcore.Current(0.1, 1.0))
    out = check_call(lambda: p.reset(**kw), param, PLANT_NAMES.get(param or "", None))
    if out is None:
        return
    _check_plant(p, out)
    if p.status != "ok":
        return
    t0 = p.t
    out = check_call(lambda: p.step([10.0, 0.0, 0.0]), None)
    assert p.t > t0, f"time did not advance from t = {t0}"
    _check_plant(p, out)


# ------------------------------------------------------------------------------ PlantBatch

N = 3
BATCH_BASE = {"n": N, "dt": 1e-3, "seed": 0, "threads": 1, "divergence_bound": BOUND}
BATCH_VARIANTS = {
    "n": [1, 2, 10**12, np.int64(2), 2.0],
    "vessel": [
        "cybership2",
        [usvcore.Vessel.paper()] * N,
        [usvcore.Vessel.paper()] * (N + 1),
        ["paper", "cybership2", "paper"],
        ["paper", "nope", "paper"],
    ],
    "disturbance": ["none", ["none"] * N, ["none"] * (N - 1)],
    "dt": [2e-3, 1e300, 1e-300, np.float32(1e-3)],
    "seed": [2**64 - 1, 2**64, -1, 1.5],
    "threads": [2, 3, 0, -1, 1.7, 2**64, np.int64(2)],
    "actuator": _ACTUATORS,
    "environment": _ENVS,
}
BATCH_RESET_VARIANTS = {
    "eta": [np.zeros((N, 3)), np.zeros((N + 1, 3)), np.full((N, 3), 1e300)],
    "nu": [np.ones((N, 3)), [1.0, 0.0, 0.0]],
    "t": [1.0, [0.0, 1.0, 2.0], [0.0, 1.0], 1e17, [0.0, 0.0, 1e300]],
    "indices": [
        [0, 2],
        [2],
        np.array([1, 0]),
        [True, False, True],
        [1.7],
        [3],
        [-1],
        [2**64],
        np.array([0.0, 1.0]),
        [0, 0],
    ],
    "seeds": [[1, 2, 3], [1, 2], [1.5, 2, 3], [-1, 0, 0], [2**64, 0, 0], [True, 1, 2]],
}
BATCH_STEP_VARIANTS = {
    "tau": [
        np.zeros((N, 3)),
        np.full((N, 3), 1e308),
        np.zeros((N, 2)),
        np.zeros(3),
        [[1.0, 2.0, 3.0]] * N,
        np.zeros((N, 3), dtype=np.float32),
    ],
    "duration": [None, 0.01, 1e-300, 1e300, 1e20, 0.0015],
}
BATCH_NAMES: dict[str, tuple[str, ...]] = {
    "eta": ("eta", "state"),
    "nu": ("nu", "state"),
    "indices": ("indices", "index"),
    "seeds": ("seeds", "seed"),
    "vessel": ("vessel", "preset"),
    "disturbance": ("disturbance",),
}


def _check_batch(b: usvcore.PlantBatch, states: np.ndarray) -> None:
    assert states.shape == (b.n, 6)
    ok = ~np.asarray(b.diverged)
    finite_ok(states[ok])
    for i in np.flatnonzero(~ok):
        assert b.status_reason(int(i))


@SETTINGS
@given(one_replaced(BATCH_VARIANTS))
def test_plant_batch_constructor(change: tuple[str | None, Any]) -> None:
    param, value = change
    kw = dict(BATCH_BASE)
    if param is not None:
        kw[param] = value
    b = check_call(lambda: usvcore.PlantBatch(**kw), param, BATCH_NAMES.get(param or "", None))
    if b is None:
        return
    assert len(b) == kw["n"]
    _check_batch(b, b.reset(nu=[1.0, 0.0, 0.0]))
    _check_batch(b, b.step(np.tile([20.0, 0.0, 0.0], (b.n, 1)), 5 * b.dt))


@SETTINGS
@given(
    st.sampled_from(["reset", "step"]),
    one_replaced(BATCH_RESET_VARIANTS),
    one_replaced(BATCH_STEP_VARIANTS),
)
def test_plant_batch_calls(
    which: str, reset_change: tuple[str | None, Any], step_change: tuple[str | None, Any]
) -> None:
    b = usvcore.PlantBatch(**BATCH_BASE)
    b.reset(nu=[1.0, 0.0, 0.0])
    param, value = reset_change if which == "reset" else step_change
    if which == "reset":
        kw: dict[str, Any] = {}
        if param is not None:
            kw[param] = value
        out = check_call(lambda: b.reset(**kw), param, BATCH_NAMES.get(param or "", None))
    else:
        kw = {"tau": np.tile([20.0, 0.0, 0.0], (N, 1)), "duration": 0.01}
        if param is not None:
            kw[param] = value
        out = check_call(lambda: b.step(**kw), param, BATCH_NAMES.get(param or "", None))
    if out is None:
        return
    _check_batch(b, out)
    t0 = np.array(b.t)
    ok = ~np.asarray(b.diverged)
    if ok.all():
        _check_batch(b, b.step(np.zeros((N, 3))))
        assert np.all(np.array(b.t) > t0)


# -------------------------------------------------------------------------- ControlStepper

REF = np.array([[1.0, 0.5, 0.1], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])


def _pd(t: float, eta: np.ndarray, nu: np.ndarray, ref: np.ndarray, z: np.ndarray) -> Any:
    return 50.0 * (ref[0] - eta) - 20.0 * nu, ref[0] - eta


STEPPER_BASE = {"controller": "pid", "period": 0.002}
STEPPER_VARIANTS = {
    "controller": [
        "dobsmc",
        "adsc",
        "c3",
        "nope",
        usvcore.DobSmc(k=5.0),
        usvcore.Pid(kp=[10.0, 10.0, 10.0]),
        usvcore.PythonLaw(_pd, n_states=3, name="pd"),
    ],
    "period": [1e-3, 0.1, 1e-300, 1e300, np.float32(0.002), 0.0],
    "vessel": ["cybership2", "nope", usvcore.Vessel.cybership2()],
    "actuator": _ACTUATORS,
}
UPDATE_VARIANTS = {
    "t": [0.5, 1e300, -1.0, np.float32(0.1)],
    "state": [
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        [1e308, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1e308, 1e308, 1e308],
        [0.0, 0.0, 1e300, 0.0, 0.0, 0.0],
        [1e154, 1e154, 0.0, 1e154, 0.0, 0.0],
        np.zeros(5),
    ],
    "reference": [
        REF,
        np.full((3, 3), 1e308),
        np.zeros(9),
        np.zeros((3, 2)),
        np.array([[1e308, -1e308, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]),
    ],
}


@SETTINGS
@given(one_replaced(STEPPER_VARIANTS), one_replaced(UPDATE_VARIANTS), st.integers(1, 3))
def test_control_stepper(
    ctor: tuple[str | None, Any], update: tuple[str | None, Any], calls: int
) -> None:
    param, value = ctor
    kw = dict(STEPPER_BASE)
    if param is not None:
        kw[param] = value
    names = {"vessel": ("vessel", "preset"), "controller": ("controller",)}
    c = check_call(lambda: usvcore.ControlStepper(**kw), param, names.get(param or ""))
    if c is None:
        return
    uparam, uvalue = update
    args: dict[str, Any] = {"t": 0.0, "state": [0.0, 0.0, 0.0, 1.0, 0.0, 0.0], "reference": REF}
    if uparam is not None:
        args[uparam] = uvalue
    for _ in range(calls):
        # A command that cannot be finite from these values is refused, naming what is wrong:
        # the state or the reference it came from, or the command itself; a user law that
        # raises on them (numpy's overflow warning, an error here) is a LawError naming the law.
        tau = check_call(
            lambda: c.update(**args),
            uparam,
            (uparam or "", "state", "reference", "tau", "command", "diverged", "controller", "law"),
        )
        if tau is None:
            return
        assert tau.shape == (3,)
        assert np.all(np.isfinite(tau)), tau
        args["t"] = float(args["t"]) + c.period if uparam != "t" else args["t"]


# ----------------------------------------------------------------------------- environments

ENV_VARIANTS: dict[str, list[Any]] = {
    "trajectory": ["SET2", "random", "nope", np.zeros((5, 3))],
    "disturbance": ["none", "random", "nope"],
    "vessel": ["cybership2", usvcore.Vessel.cybership2(), "nope"],
    "control_period": [0.05, 0.2, 0.0015, 1e-300, 1e300, np.float32(0.1), True],
    "dt": [2e-3, 1e-2, 1e300, np.float32(1e-3)],
    "force_limits": [(100.0, 100.0, 50.0), (1e308,) * 3, (1e38,) * 3, (1e-300,) * 3, (1.0, 2.0)],
    "reward_weights": [(1.0, 0.0, 0.0), (1e308,) * 3, (1e300, 1e300, 1e300), (-1.0, 0.0, 0.0)],
    "error_bound": [1.0, 1e300, 1e-300],
    "initial_offset": [(0.5, 0.5, 0.1), (1e300, 0.0, 0.0), (1e39, 0.0, 0.0), (1.0, 1.0)],
    "random_segments": [1, 8, 10**6, 0, 2.0, 10**20],
    "random_speed": [(1.0, 2.0), (1e-6, 1e-6), (1e6, 1e6), (2.0, 1.0), (0.0, 1.0), (1.0,)],
}
ACTIONS: list[Any] = [
    np.zeros(3, dtype=np.float32),
    np.array([1e30, -1e30, 1e30], dtype=np.float32),
    np.array([200.0, 0.0, 0.0]),
]


def _finite_obs(obs: np.ndarray, space: Any) -> None:
    assert np.all(np.isfinite(obs)), obs
    assert obs.dtype == np.float32
    assert space.shape == obs.shape


@SETTINGS
@given(one_replaced(ENV_VARIANTS), st.integers(0, 2**32 - 1), st.sampled_from(ACTIONS))
def test_path_tracking_env(change: tuple[str | None, Any], seed: int, action: Any) -> None:
    param, value = change
    kw: dict[str, Any] = {"trajectory": "random", "random_segments": 2}
    if param is not None:
        kw[param] = value
    env = check_call(lambda: PathTrackingEnv(**kw), param)
    if env is None:
        return
    reset = check_call(lambda: env.reset(seed=seed), param)
    if reset is None:
        return
    obs, info = reset
    _finite_obs(obs, env.observation_space)
    for _ in range(3):
        obs, reward, terminated, truncated, info = env.step(action)
        _finite_obs(obs, env.observation_space)
        assert math.isfinite(reward), reward
        if terminated or truncated:
            break


VEC_VARIANTS: dict[str, list[Any]] = {
    "num_envs": [1, 4, 0, -1, 1.5, True, 10**12, np.int64(2)],
    "threads": [None, 1, 2, 0, -1, 1.7, 2**64],
    "force_limits": [(1e308,) * 3, (100.0, 100.0, 50.0)],
    "random_speed": [(1e-6, 1e-6), (1.0, 2.0)],
}
VEC_RESET_VARIANTS: dict[str, list[Any]] = {
    "seed": [0, 2**64, -1, [1, 2], [1, 2, 3], [None, None], [-1, 0], 1.5, "a", [1.5, 2.0]],
    "options": [
        {"reset_mask": np.array([True, False])},
        {"reset_mask": [True]},
        {"reset_mask": np.array([1.5, 0.0])},
        {"initial_offset": (1e300, 0.0, 0.0)},
        {"trajectory": "SET2"},
        {"nope": 1},
        "not a dict",
    ],
}


@SETTINGS
@given(one_replaced(VEC_VARIANTS), one_replaced(VEC_RESET_VARIANTS), st.sampled_from(ACTIONS))
def test_vector_env(
    ctor: tuple[str | None, Any], reset: tuple[str | None, Any], action: Any
) -> None:
    param, value = ctor
    kw: dict[str, Any] = {"num_envs": 2, "threads": 1, "trajectory": "random"}
    if param is not None:
        kw[param] = value
    env = check_call(lambda: PathTrackingVectorEnv(**kw), param)
    if env is None:
        return
    rparam, rvalue = reset
    rkw: dict[str, Any] = {"seed": 0}
    if rparam is not None:
        rkw[rparam] = rvalue
    names = ("seed", "options", "reset_mask", "initial_offset", "trajectory", "nope")
    out = check_call(lambda: env.reset(**rkw), rparam, names)
    if out is None:
        return
    obs, info = out
    assert np.all(np.isfinite(obs))
    if (
        rparam == "options"
        and isinstance(rvalue, dict)
        and not np.all(rvalue.get("reset_mask", True))
    ):
        # The environments left out of a first reset are not started: stepping says so.
        with pytest.raises(UsvcoreError, match=re.escape("call reset() before the first step")):
            env.step(np.zeros((env.num_envs, 3), dtype=np.float32))
        return
    actions = np.tile(np.asarray(action, dtype=np.float32), (env.num_envs, 1))
    for _ in range(3):
        obs, reward, terminated, truncated, info = env.step(actions)
        assert np.all(np.isfinite(obs)), obs
        assert np.all(np.isfinite(reward)), reward


# ------------------------------------------------------------------------------ user laws


def _returns(value: Any) -> Callable[..., Any]:
    def law(t: float, eta: Any, nu: Any, ref: Any, z: Any) -> Any:
        return value

    law.__name__ = "returns"
    return law


def _raises(t: float, eta: Any, nu: Any, ref: Any, z: Any) -> Any:
    raise ZeroDivisionError("the user's own bug")


class _BadFloat:
    def __float__(self) -> float:
        raise RuntimeError("no float here")


def _estimate_sometimes(t: float, eta: Any, nu: Any, ref: Any, z: Any) -> Any:
    tau = 50.0 * (ref[0] - eta) - 20.0 * nu
    return (tau, np.zeros(0), np.ones(3)) if t < 0.01 else (tau, np.zeros(0))


LAW_FNS: list[Any] = [
    _returns([1.0, 2.0, 3.0]),
    _returns([1j, 0.0, 0.0]),
    _returns(np.array([True, False, True])),
    _returns([math.nan, 0.0, 0.0]),
    _returns([1e308, 1e308, 1e308]),
    _returns(["1", "2", "3"]),
    _returns([_BadFloat(), 0.0, 0.0]),
    _returns(np.ma.masked_array([1.0, 2.0, 3.0], mask=[1, 0, 0])),
    _returns(None),
    _returns((np.zeros(3), np.zeros(7))),
    _returns((np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))),
    _raises,
    _estimate_sometimes,
]
PYLAW_VARIANTS: dict[str, list[Any]] = {
    "fn": LAW_FNS,
    "n_states": [0, 3, 7, -1, 10**6, 1.0],
    "initial_state": [None, np.ones(3), np.ones(2), lambda eta, nu: 1 / 0, lambda eta, nu: "x"],
    "name": ["my law", "", 5],
}
LAW_RUN_NAMES = ("law", "fn", "initial_state", "n_states", "name")


def _pd3(t: float, eta: Any, nu: Any, ref: Any, z: Any) -> Any:
    return 50.0 * (ref[0] - eta) - 20.0 * nu, ref[0] - eta


def _run_law(law: Any) -> None:
    """The law in a short run and in a ControlStepper: a usvcore error or finite records."""
    res = check_call(lambda: usvcore.simulate("SET1", law, t_final=0.02), "law", LAW_RUN_NAMES)
    if res is not None:
        # "ok", or "diverged" with its time and reason: either way, what is recorded is finite.
        assert res.status in ("ok", "diverged"), res.status
        if res.status == "diverged":
            assert res.status_reason
        for name in ("eta", "nu", "tau", "error"):
            assert np.all(np.isfinite(getattr(res, name))), name
        if res.disturbance_estimate is not None:
            assert np.all(np.isfinite(res.disturbance_estimate))
    c = check_call(lambda: usvcore.ControlStepper(law, 0.002), "law", LAW_RUN_NAMES)
    if c is not None:
        tau = check_call(
            lambda: c.update(0.0, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0], REF), "law", LAW_RUN_NAMES
        )
        if tau is not None:
            assert np.all(np.isfinite(tau))


@SETTINGS
@given(one_replaced(PYLAW_VARIANTS))
def test_python_law(change: tuple[str | None, Any]) -> None:
    param, value = change
    kw: dict[str, Any] = {"fn": _pd3, "n_states": 3}
    if param is not None:
        kw[param] = value
    if param == "fn" and any(value is f for f in LAW_FNS):
        kw["n_states"] = 0
    law = check_call(lambda: usvcore.PythonLaw(**kw), param)
    if law is not None:
        _run_law(law)


numba = pytest.importorskip("numba")


@numba.cfunc(usvcore.LAW_SIGNATURE)
def _compiled_pd(t, eta, nu, ref, z, p, tau, z_dot, d_hat):  # pragma: no cover (native)
    for i in range(3):
        tau[i] = 50.0 * (ref[i] - eta[i]) - 20.0 * nu[i]


@numba.cfunc("void(float64)")
def _wrong_signature(t):  # pragma: no cover (native)
    pass


def _not_compilable(t, eta, nu, ref, z, p, tau, z_dot, d_hat):
    tau[0] = {"a": object()}  # numba cannot type this


_CALLBACK_TYPE = ctypes.CFUNCTYPE(None, ctypes.c_double, *[ctypes.POINTER(ctypes.c_double)] * 8)


def _ctypes_law(t, eta, nu, ref, z, p, tau, z_dot, d_hat):
    for i in range(3):
        tau[i] = 50.0 * (ref[i] - eta[i]) - 20.0 * nu[i]


COMPILED_VARIANTS: dict[str, list[Any]] = {
    "fn": [
        _compiled_pd,
        _wrong_signature,
        _not_compilable,
        0,
        -1,
        12345,
        4095,
        2**47 + 4096,
        2**63,
        2**64,
        2**64 + 1,
        ctypes.c_void_p(None),
        ctypes.c_void_p(0),
        "fn",
        _CALLBACK_TYPE(_ctypes_law),
    ],
    "n_states": [0, 2, -1, 10**6, 1.5],
    "params": [(), [1.0], np.ones(4), [math.nan], [[1.0]], "ab", [1e308], np.ones(10_000)],
    "initial_state": [None, [1.0, 2.0], lambda eta, nu: 1 / 0],
    "name": ["my law", ""],
}


@settings(SETTINGS, max_examples=200)
@given(one_replaced(COMPILED_VARIANTS))
def test_compiled_law(change: tuple[str | None, Any]) -> None:
    param, value = change
    kw: dict[str, Any] = {"fn": _compiled_pd}
    if param is not None:
        kw[param] = value
    if param == "initial_state" and isinstance(value, list) and len(value) == 2:
        kw["n_states"] = 2  # the variant [1.0, 2.0], for two states
    names = {"fn": ("fn",), "params": ("params",), "initial_state": ("initial_state", "n_states")}
    law = check_call(lambda: usvcore.CompiledLaw(**kw), param, names.get(param or ""))
    if law is not None:
        _run_law(law)


def test_examples_add_up() -> None:
    """The budget the module docstring states: at least 2,000 examples in all."""
    tests = [v for k, v in globals().items() if k.startswith("test_") and hasattr(v, "hypothesis")]
    total = sum(t._hypothesis_internal_use_settings.max_examples for t in tests)
    assert len(tests) == 10
    assert total == 2450
    assert re.search(r"\b2,450 in all\b", __doc__ or "")

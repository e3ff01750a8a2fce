"""Issue 25, the step API: no crash, no silent NaN, no lost call in ``Plant``, ``PlantBatch``
and ``ControlStepper`` (Ctrl-C, bounds, checked states, user laws, refused coercions)."""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
import usvcore
from usvcore import (
    CompiledLaw,
    ConfigurationError,
    ControlStepper,
    LawError,
    OpenLoop,
    Plant,
    PlantBatch,
    PythonLaw,
)
from usvcore.plant import CHUNK_STEPS, MAX_BATCH, MAX_CALL_STEPS, TIME_RESOLUTION


def _raises(exc: type[BaseException], message: str):  # type: ignore[no-untyped-def]
    return pytest.raises(exc, match="^" + re.escape(message) + "$")


# ------------------------------------------------------------------------------------------
# 1. Ctrl-C stops a step within a fraction of a second, the plant left consistent
# ------------------------------------------------------------------------------------------

_INTERRUPTED = """
import time
import numpy as np
import usvcore
{make}
print("ready", flush=True)
try:
    {call}
except KeyboardInterrupt:
    print("interrupted", time.perf_counter(), flush=True)
    {check}
    print("consistent", flush=True)
"""

_SINGLE = (
    "p = usvcore.Plant(disturbance='none', seed=0); p.reset(nu=[1.0, 0.0, 0.0])",
    "p.step([10.0, 0.0, 0.0], 1e5)",  # 1e8 sub-steps: tens of seconds
    "k = round(p.t / p.dt)\n"
    "    assert k % 4096 == 0 and 0 < k < 10**8, k\n"
    "    assert p.status == 'ok' and np.all(np.isfinite(p.state)), p.state\n"
    "    p.step([0.0, 0.0, 0.0], 0.01)\n"
    "    assert round(p.t / p.dt) == k + 10",
)


def _batch(threads: int) -> tuple[str, str, str]:
    return (
        f"b = usvcore.PlantBatch(3, disturbance='none', seed=0, threads={threads}); b.reset()",
        "b.step(np.full((3, 3), 10.0), 4e4)",  # 4e7 sub-steps per vessel
        "k = np.round(b.t / b.dt).astype(np.int64)\n"
        "    assert np.all(k % 4096 == 0) and k.max() > 0 and k.max() < 4 * 10**7, k\n"
        "    assert not b.diverged.any() and np.all(np.isfinite(b.state))\n"
        "    b.step(np.zeros((3, 3)), 0.01)\n"
        "    assert np.array_equal(np.round(b.t / b.dt), k + 10)",
    )


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a child process")
@pytest.mark.parametrize(
    "case",
    [_SINGLE, _batch(1), _batch(2)],
    ids=["Plant", "PlantBatch-1-thread", "PlantBatch-2-threads"],
)
def test_ctrl_c_stops_a_long_step_at_a_chunk_end(case: tuple[str, str, str]) -> None:
    make, call, check = case
    code = textwrap.dedent(_INTERRUPTED).format(make=make, call=call, check=check)
    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(0.5)  # well inside the step
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    lines = out.split()
    assert lines[0] == "interrupted" and lines[-1] == "consistent", (out, err)
    # perf_counter is system-wide on Linux: the step stopped well within a second.
    assert float(lines[1]) - sent < 1.0


def test_a_long_step_in_chunks_equals_simulate_with_open_loop_bit_for_bit() -> None:
    # 2.5 chunks in one call, with an environment: chunking changes no bit.
    env = (usvcore.Current(0.4, 1.0), usvcore.Waves(0.05, 1.5))
    tau = np.array([20.0, 3.0, -1.0])
    x0 = np.array([0.0, 0.0, 0.3, 1.0, 0.0, 0.0])
    n = 2 * CHUNK_STEPS + CHUNK_STEPS // 2
    res = usvcore.simulate(
        "SET1", OpenLoop(tau), t_final=n * 1e-3, initial_state=x0, environment=env, seed=3
    )
    p = Plant(environment=env, seed=3)
    p.reset(x0[:3], x0[3:])
    got = p.step(tau, n * 1e-3)
    assert got.tolist() == [*res.eta[-1], *res.nu[-1]]
    b = PlantBatch(2, environment=env, seed=3, threads=2)
    b.reset(x0[:3], x0[3:])
    b._core.replace(1, p._core)  # a copy of p after its step: not stepped again here
    b.reset(x0[:3], x0[3:], indices=[0], seeds=[3])
    b.step(np.zeros((2, 3)) + tau, n * 1e-3)
    assert b.state[0].tolist() == got.tolist()


# ------------------------------------------------------------------------------------------
# 2. A bound on one call
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("dt", "duration", "message"),
    [
        (
            1e-3,
            1e5 + 1e-3,
            "duration: 100000.001 s is 100000001 sub-steps of dt = 0.001; one call takes at "
            "most 100000000 (hold the force over several calls)",
        ),
        (
            1e-3,
            1e300,
            "duration: 1e300 s is 1e303 sub-steps of dt = 0.001; one call takes at most "
            "100000000 (hold the force over several calls)",
        ),
        (
            0.5,
            3e8,
            "duration: 300000000 s is 600000000 sub-steps of dt = 0.5; one call takes at most "
            "100000000 (hold the force over several calls)",
        ),
    ],
)
def test_one_call_takes_at_most_max_call_steps(dt: float, duration: float, message: str) -> None:
    assert MAX_CALL_STEPS == 10**8
    p = Plant(dt=dt)
    with _raises(ConfigurationError, message):
        p.step([0.0, 0.0, 0.0], duration)
    b = PlantBatch(2, dt=dt)
    with _raises(ConfigurationError, message):
        b.step(np.zeros((2, 3)), duration)
    assert p.t == 0.0 and b.t.tolist() == [0.0, 0.0]


# ------------------------------------------------------------------------------------------
# 3. Every returned state is checked
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("tau", "nu", "bound", "reason"),
    [
        ([1e308, 0.0, 0.0], [0.0, 0.0, 0.0], None, "x became non-finite (NaN)"),
        ([0.0, 1e308, 0.0], [0.0, 0.0, 0.0], None, "x became non-finite (NaN)"),
        ([0.0, 0.0, 1e308], [0.0, 0.0, 0.0], None, "x became non-finite (NaN)"),
        (
            [1e4, 0.0, 0.0],
            [9.99, 0.0, 0.0],
            10.0,
            "|u| = 1.038e1 exceeded the divergence bound 1e1",
        ),
    ],
)
def test_the_last_sub_step_of_a_step_is_checked(
    tau: list[float], nu: list[float], bound: float | None, reason: str
) -> None:
    kw = {} if bound is None else {"divergence_bound": bound}
    p = Plant(**kw)
    p.reset(nu=nu)
    p.step(tau)  # one sub-step: the state it ends on is the one returned
    assert (p.status, p.status_reason, p.t) == ("diverged", reason, 1e-3)
    b = PlantBatch(3, threads=1, **kw)
    b.reset(nu=nu)
    taus = np.zeros((3, 3))
    taus[1] = tau
    b.step(taus)
    assert b.diverged.tolist() == [False, True, False]
    assert (b.status_reason(1), b.t[1]) == (reason, 1e-3)
    assert (b.status_reason(0), b.status_reason(2)) == ("", "")


def test_a_reset_state_beyond_the_bound_is_refused() -> None:
    p = Plant(divergence_bound=10.0)
    with _raises(
        ConfigurationError,
        "nu[0]: must be within the divergence_bound 10 in magnitude (the plant would start "
        "diverged), got 11",
    ):
        p.reset(nu=[11.0, 0.0, 0.0])
    with _raises(
        ConfigurationError,
        "eta[2]: must be within the divergence_bound 10 in magnitude (the plant would start "
        "diverged), got -20",
    ):
        p.reset(eta=[0.0, 0.0, -20.0])
    assert p.status == "ok" and p.state.tolist() == [0.0] * 6


# ------------------------------------------------------------------------------------------
# 4. ControlStepper runs a user's law, bit for bit as simulate with SampledControl
# ------------------------------------------------------------------------------------------


def _pd(t, eta, nu, ref, z):  # type: ignore[no-untyped-def]
    e = ref[0] - eta
    return 40.0 * e - 15.0 * nu + 2.0 * z + 5.0 * ref[2], e


def _pd_c(t, eta, nu, ref, z, params, tau, z_dot, d_hat):  # type: ignore[no-untyped-def]
    for i in range(3):
        e = ref[i] - eta[i]
        tau[i] = params[0] * e - params[1] * nu[i] + 2.0 * z[i] + 5.0 * ref[6 + i]
        z_dot[i] = e


def _laws() -> list[object]:
    laws: list[object] = [
        PythonLaw(_pd, n_states=3, initial_state=lambda e0, n0: 0.1 * e0),
    ]
    try:
        import numba  # noqa: F401
    except ImportError:
        return laws
    laws.append(CompiledLaw(_pd_c, n_states=3, params=[40.0, 15.0], initial_state=[0.1, 0, 0]))
    return laws


@pytest.mark.parametrize("law", _laws(), ids=lambda law: type(law).__name__)
@pytest.mark.parametrize("actuator", [None, usvcore.ForceLimits(max=60.0, rate=200.0)])
def test_a_user_law_stepped_equals_simulate_with_sampled_control(
    law: object, actuator: object
) -> None:
    traj = usvcore.get_trajectory("SET2")
    period, m, steps = 0.01, 10, 200
    res = usvcore.simulate(
        "SET2",
        law,
        t_final=steps * period,
        actuator=actuator,
        sampling=usvcore.SampledControl(period),
    )
    times = res.t[::m]
    refs = np.stack(traj.evaluate(times), axis=1)
    plant = Plant(dt=1e-3, actuator=actuator)
    state = plant.reset(traj.eta0, traj.nu0)
    ctrl = ControlStepper(law, period, actuator=actuator)  # type: ignore[arg-type]
    states, taus = [state], []
    for k in range(steps):
        taus.append(ctrl.update(times[k], state, refs[k]))
        state = plant.step(taus[-1], period)
        states.append(state)
    theirs = np.concatenate([res.eta[::m], res.nu[::m]], axis=1)
    assert np.array(states).tolist() == theirs.tolist()
    assert np.array(taus).tolist() == res.tau[::m][:steps].tolist()
    assert np.abs(np.array(taus)).max() > 1.0  # the law acted: not the zero placeholder
    # reset: the law starts afresh from its initial state.
    ctrl.reset()
    assert ctrl.update(times[0], states[0], refs[0]).tolist() == taus[0].tolist()


def test_a_failing_user_law_raises_law_error_until_reset() -> None:
    calls = []

    def law(t, eta, nu, ref, z):  # type: ignore[no-untyped-def]
        calls.append(t)
        if len(calls) == 2:
            raise RuntimeError("boom")
        return -nu

    ctrl = ControlStepper(PythonLaw(law), 0.01)
    x, ref = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0]), np.zeros((3, 3))
    assert ctrl.update(0.0, x, ref).tolist() == [-1.0, -0.0, -0.0]
    with pytest.raises(LawError) as info:
        ctrl.update(0.01, x, ref)
    assert str(info.value) == "law \"law\" raised RuntimeError('boom') at t = 0.01"
    assert isinstance(info.value.__cause__, RuntimeError)
    with _raises(LawError, "law \"law\" raised RuntimeError('boom') at t = 0.01"):
        ctrl.update(0.02, x, ref)
    ctrl.reset()
    assert ctrl.update(0.0, x, ref).tolist() == [-1.0, -0.0, -0.0]
    nan_law = PythonLaw(lambda t, eta, nu, ref, z: [np.nan, 0.0, 0.0], name="nan_law")
    with _raises(LawError, 'law "nan_law" returned a non-finite tau [NaN, 0.0, 0.0] at t = 0'):
        ControlStepper(nan_law, 0.01).update(0.0, x, ref)


# ------------------------------------------------------------------------------------------
# 5. ControlStepper never returns a non-finite force
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("controller", "state", "message"),
    [
        (
            "pid",
            [1e308, 0, 0, 0, 0, 0],
            "controller: its command tau [-inf, NaN, 0] at t = 0 is not finite; the loop has "
            "diverged",
        ),
        (
            "pid",
            [0, 0, 0, 0, 0, 1e308],
            "controller: its command tau [0, 0, -inf] at t = 0 is not finite; the loop has "
            "diverged",
        ),
        (
            "dobsmc",
            [1e308, 0, 0, 0, 0, 0],
            "controller: its command tau [NaN, NaN, NaN] at t = 0 is not finite; the loop has "
            "diverged",
        ),
        (
            "adsc",
            [0, 0, 0, 1e308, 0, 0],
            "controller: its command tau [-inf, 0, 0] at t = 0 is not finite; the loop has "
            "diverged",
        ),
    ],
)
def test_a_non_finite_command_is_an_error(controller: object, state: list, message: str) -> None:
    ctrl = ControlStepper(controller, 0.002)  # type: ignore[arg-type]
    with _raises(ConfigurationError, message):
        ctrl.update(0.0, state, np.zeros((3, 3)))
    assert ctrl.states.tolist() == [0.0] * 6  # left as it was


# ------------------------------------------------------------------------------------------
# 6. PlantBatch refuses what it used to coerce
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "exc", "message"),
    [
        ({"indices": [True, False, True]}, TypeError, "indices[0]: expected an integer, got True"),
        ({"indices": [1.7]}, TypeError, "indices[0]: expected an integer, got 1.7"),
        ({"indices": ["a"]}, TypeError, "indices[0]: expected an integer, got 'a'"),
        ({"indices": "01"}, TypeError, "indices: expected integers, got '01'"),
        (
            {"indices": [3]},
            ConfigurationError,
            "indices[0]: 3 is not a vessel of the batch (0..3)",
        ),
        (
            {"indices": [0, -1]},
            ConfigurationError,
            "indices[1]: -1 is not a vessel of the batch (0..3)",
        ),
        (
            {"indices": [2**70]},
            ConfigurationError,
            "indices[0]: 1180591620717411303424 is not a vessel of the batch (0..3)",
        ),
        (
            {"indices": [1, 2, 1]},
            ConfigurationError,
            "indices[2]: vessel 1 is already reset by indices[0]",
        ),
        (
            {"indices": [[0, 1]]},
            ConfigurationError,
            "indices: expected a 1-D sequence, got shape (1, 2)",
        ),
        ({"seeds": [1.5, 1, 2]}, TypeError, "seeds[0]: expected an integer, got 1.5"),
        ({"seeds": [1, True, 2]}, TypeError, "seeds[1]: expected an integer, got True"),
        (
            {"seeds": [1, 2, 2**64]},
            ConfigurationError,
            "seeds[2]: must be in [0, 2^64), got 18446744073709551616",
        ),
        ({"seeds": [1, -1, 2]}, ConfigurationError, "seeds[1]: must be in [0, 2^64), got -1"),
        ({"seeds": [1, 2]}, ConfigurationError, "seeds: expected 3 values, got 2"),
        (
            {"t": [0.0, 1e17, 0.0]},
            ConfigurationError,
            "plant 1: t: at t = 1e17 s doubles are 16 s apart, more than 0.001 dt (dt = 0.001), "
            "so the plant's time would not advance by dt; start at a smaller |t|",
        ),
        (
            {"nu": [[0, 0, 0], [0, 0, 0], [2e8, 0, 0]]},
            ConfigurationError,
            "plant 2: nu[0]: must be within the divergence_bound 100000000 in magnitude (the "
            "plant would start diverged), got 200000000",
        ),
    ],
)
def test_batch_reset_refuses_and_resets_nothing(
    kwargs: dict, exc: type[BaseException], message: str
) -> None:
    b = PlantBatch(3, disturbance="none", seed=0)
    b.reset()
    b.step(np.full((3, 3), 5.0), 0.1)
    before = (b.state.tolist(), b.t.tolist())
    with _raises(exc, message):
        b.reset(**kwargs)
    assert (b.state.tolist(), b.t.tolist()) == before


def test_batch_reset_with_numpy_integers_and_a_scalar_seed() -> None:
    b = PlantBatch(3, disturbance="none", seed=0)
    b.reset(indices=np.array([2, 0]), seeds=np.array([5, 6], dtype=np.uint64))
    b.reset(indices=1, seeds=7, nu=[1.0, 0.0, 0.0])
    assert b.state[1].tolist() == [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]
    b.reset(indices=[])
    assert b.state[1].tolist() == [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]


@pytest.mark.parametrize(
    ("kwargs", "exc", "message"),
    [
        (
            {"n": 10**12},
            ConfigurationError,
            f"n: must be <= {MAX_BATCH} (the vessels a batch may hold), got 1000000000000",
        ),
        (
            {"n": 2**70},
            ConfigurationError,
            f"n: must be <= {MAX_BATCH} (the vessels a batch may hold), got 1180591620717411303424",
        ),
        (
            {"n": np.int64(10**12)},
            ConfigurationError,
            f"n: must be <= {MAX_BATCH} (the vessels a batch may hold), got 1000000000000",
        ),
        ({"n": 0}, ConfigurationError, "n: must be >= 1, got 0"),
        ({"n": -5}, ConfigurationError, "n: must be >= 1, got -5"),
        ({"n": 1.5}, TypeError, "n: expected an integer, got 1.5"),
        ({"n": True}, TypeError, "n: expected an integer, got True"),
        ({"n": 2, "threads": 1.7}, TypeError, "threads: expected an integer, got 1.7"),
        ({"n": 2, "threads": "4"}, TypeError, "threads: expected an integer, got '4'"),
        ({"n": 2, "threads": True}, TypeError, "threads: expected an integer, got True"),
        ({"n": 2, "threads": 0}, ConfigurationError, "threads: must be >= 1, got 0"),
        ({"n": 2, "threads": -1}, ConfigurationError, "threads: must be >= 1, got -1"),
        (
            {"n": 2, "threads": 2**70},
            ConfigurationError,
            "threads: must be <= 2**63 - 1, got 1180591620717411303424",
        ),
        (
            {"n": 2, "seed": 2**64},
            ConfigurationError,
            "seed: must be in [0, 2^64), got 18446744073709551616",
        ),
        ({"n": 2, "seed": 1.5}, TypeError, "seed: expected an integer, got 1.5"),
    ],
)
def test_batch_sizes_threads_and_seeds_are_refused_with_usvcore_errors(
    kwargs: dict, exc: type[BaseException], message: str
) -> None:
    with _raises(exc, message):
        PlantBatch(**kwargs)


@pytest.mark.parametrize(
    ("tau", "exc", "message"),
    [
        (
            [["a", 0, 0], [0, 0, 0]],
            TypeError,
            "tau: expected an (2, 3) array of numbers, got [['a', 0, 0], [0, 0, 0]]",
        ),
        ("abc", TypeError, "tau: expected an (2, 3) array of numbers, got 'abc'"),
        (None, TypeError, "tau: expected an (2, 3) array of numbers, got None"),
        (
            [[1j, 0, 0], [0, 0, 0]],
            TypeError,
            "tau: expected an (2, 3) array of numbers, got [[1j, 0, 0], [0, 0, 0]]",
        ),
        (
            [[10**400, 0, 0], [0, 0, 0]],
            ConfigurationError,
            "tau: a value is too large for a float (over 1.8e308)",
        ),
    ],
)
def test_batch_step_refuses_a_tau_that_is_not_numbers(
    tau: object, exc: type[BaseException], message: str
) -> None:
    with _raises(exc, message):
        PlantBatch(2).step(tau)


def test_plant_step_refuses_a_huge_integer_force() -> None:
    with _raises(ConfigurationError, "tau: a value is too large for a float (over 1.8e308)"):
        Plant().step([10**400, 0, 0])


# ------------------------------------------------------------------------------------------
# 7. Times too coarse for dt
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("dt", "t", "ok", "message"),
    [
        (
            1e-3,
            1e17,
            2.0**33 - 1,
            "t: at t = 1e17 s doubles are 16 s apart, more than 0.001 dt (dt = 0.001), so the "
            "plant's time would not advance by dt; start at a smaller |t|",
        ),
        (
            1e-3,
            -1e17,
            -(2.0**33) + 1,
            "t: at t = -1e17 s doubles are 16 s apart, more than 0.001 dt (dt = 0.001), so the "
            "plant's time would not advance by dt; start at a smaller |t|",
        ),
        (
            1e-4,
            2.0**30,
            2.0**29 - 1,
            "t: at t = 1073741824 s doubles are 2.384185791015625e-7 s apart, more than 0.001 "
            "dt (dt = 0.0001), so the plant's time would not advance by dt; start at a smaller "
            "|t|",
        ),
    ],
)
def test_a_start_time_too_coarse_for_dt_is_refused(
    dt: float, t: float, ok: float, message: str
) -> None:
    assert TIME_RESOLUTION == 1e-3
    p = Plant(dt=dt)
    with _raises(ConfigurationError, message):
        p.reset(t=t)
    assert p.t == 0.0
    # Just inside the limit is fine, and the time advances by dt.
    p.reset(t=ok)
    p.step([0.0, 0.0, 0.0])
    assert p.t > ok


def test_a_step_that_would_reach_a_too_coarse_time_is_refused() -> None:
    p = Plant(dt=1e-3)
    p.reset(t=2.0**33 - 0.5)  # doubles 9.5e-7 s apart: fine
    with _raises(
        ConfigurationError,
        "duration: at t = 8589934592.5 s doubles are 1.9073486328125e-6 s apart, more than "
        "0.001 dt (dt = 0.001), so the plant's time would not advance by dt; reset the plant "
        "to an earlier t",
    ):
        p.step([0.0, 0.0, 0.0], 1.0)
    assert p.t == 2.0**33 - 0.5
    p.step([0.0, 0.0, 0.0], 0.4)
    assert p.t == pytest.approx(2.0**33 - 0.1, abs=1e-5)


# ------------------------------------------------------------------------------------------
# 8. Messages: short numbers, the right parameter, what a batch accepts
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("duration", "message"),
    [
        (1e-300, "duration: must be a whole multiple of dt = 0.001, got 1e-300 (1e-297 dt)"),
        (-1e300, "duration: must be > 0, got -1e300"),
        (-1e-300, "duration: must be > 0, got -1e-300"),
        (0.0015, "duration: must be a whole multiple of dt = 0.001, got 0.0015 (1.5 dt)"),
    ],
)
def test_duration_messages_use_the_short_number_form(duration: float, message: str) -> None:
    with _raises(ConfigurationError, message):
        Plant().step([0.0, 0.0, 0.0], duration)


def test_a_plant_dt_too_long_names_dt() -> None:
    message = (
        "dt: must be at most 6.539969526283369e296 (a plant takes up to 274877906944 sub-steps "
        "between resets), got 1e300"
    )
    with _raises(ConfigurationError, message):
        Plant(dt=1e300)
    with _raises(ConfigurationError, message):
        PlantBatch(2, dt=1e300)


@pytest.mark.parametrize(
    ("kwargs", "exc", "message"),
    [
        (
            {"vessel": 3},
            TypeError,
            "vessel: expected a Vessel or a preset name, or a sequence of 2 of them, got int",
        ),
        (
            {"vessel": ["paper", 3]},
            TypeError,
            "vessel[1]: expected a Vessel or a preset name, got int",
        ),
        (
            {"disturbance": 3.0},
            TypeError,
            "disturbance: expected a Disturbance, a preset name or None, or a sequence of 2 of "
            "them, got float",
        ),
        (
            {"disturbance": [None, 3.0]},
            TypeError,
            "disturbance[1]: expected a Disturbance, a preset name or None, got float",
        ),
        (
            {"vessel": ["paper"] * 3},
            ConfigurationError,
            "vessel: expected one per vessel (2), got 3",
        ),
    ],
)
def test_batch_vessel_and_disturbance_say_a_sequence_is_allowed(
    kwargs: dict, exc: type[BaseException], message: str
) -> None:
    with _raises(exc, message):
        PlantBatch(2, **kwargs)


# ------------------------------------------------------------------------------------------
# 9. Rate-limited actuators over the whole hold
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "actuator",
    [
        usvcore.ForceLimits(max=[60.0, 60.0, 40.0], rate=[40.0, 30.0, 20.0]),
        usvcore.WaterJet(thrust_max=80.0, thrust_rate=30.0, delta_rate=0.5),
    ],
    ids=["ForceLimits", "WaterJet"],
)
@pytest.mark.parametrize("period", [0.05, 0.2])
def test_rate_limits_act_over_the_held_duration_as_sampled_control(
    actuator: object, period: float
) -> None:
    tau = np.array([50.0, 20.0, 10.0])
    m, holds = round(period / 1e-3), round(2.0 / period)
    res = usvcore.simulate(
        "SET1",
        OpenLoop(tau),
        t_final=2.0,
        actuator=actuator,
        disturbance="none",
        sampling=usvcore.SampledControl(period),
    )
    assert res.limited_fraction > 0.5  # the rate limits acted
    x0 = np.concatenate([res.eta[0], res.nu[0]])
    p = Plant(actuator=actuator, disturbance="none")  # type: ignore[arg-type]
    p.reset(x0[:3], x0[3:])
    b = PlantBatch(3, actuator=actuator, disturbance="none", threads=2)  # type: ignore[arg-type]
    b.reset(x0[:3], x0[3:])
    ours, batch = [], []
    for _ in range(holds):
        ours.append(p.step(tau, period))
        batch.append(b.step(np.tile(tau, (3, 1)), period))
    theirs = np.concatenate([res.eta[m::m], res.nu[m::m]], axis=1)
    assert np.array(ours).tolist() == theirs.tolist()
    for i in range(3):
        assert np.array(batch)[:, i].tolist() == theirs.tolist()
    assert p.applied.tolist() == res.tau[-1].tolist()


# ------------------------------------------------------------------------------------------
# Siblings: booleans, complex values and floats refused elsewhere in the step API
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("tau", "message"),
    [
        ([True, False, True], "tau: expected numbers, got [True, False, True] (a boolean in it)"),
        (
            np.array([True, False, True]),
            "tau: expected numbers, got array([ True, False,  True]) (a boolean in it)",
        ),
        ([1, np.bool_(True), 0], "tau: expected numbers, got [1, np.True_, 0] (a boolean in it)"),
        (
            np.array([1j, 0, 0]),
            "tau: expected real numbers, got complex values (the imaginary part would be dropped)",
        ),
        ([1j, 0, 0], "tau: expected 3 numbers [X, Y, N], got [1j, 0, 0]"),
    ],
)
def test_plant_step_refuses_booleans_and_complex_forces(tau: object, message: str) -> None:
    p = Plant()
    with _raises(TypeError, message):
        p.step(tau)
    assert p.t == 0.0


@pytest.mark.parametrize(
    ("tau", "message"),
    [
        (
            [[1, 0, 0], [0, True, 0]],
            "tau: expected numbers, got [[1, 0, 0], [0, True, 0]] (a boolean in it)",
        ),
        (
            np.zeros((2, 3), dtype=complex),
            "tau: expected real numbers, got complex values (the imaginary part would be dropped)",
        ),
        ([[1, 0], [0, 0, 0]], "tau: expected an (2, 3) array of numbers, got [[1, 0], [0, 0, 0]]"),
    ],
)
def test_batch_step_refuses_booleans_complex_and_ragged_forces(tau: object, message: str) -> None:
    b = PlantBatch(2)
    with _raises(TypeError, message):
        b.step(tau)
    assert b.t.tolist() == [0.0, 0.0]


@pytest.mark.parametrize(
    ("i", "exc", "message"),
    [
        (1.7, TypeError, "i: expected an integer, got 1.7"),
        (True, TypeError, "i: expected an integer, got True"),
        (-1, ConfigurationError, "i: -1 is not a vessel of the batch (0..2)"),
        (
            2**70,
            ConfigurationError,
            "i: 1180591620717411303424 is not a vessel of the batch (0..2)",
        ),
    ],
)
def test_batch_status_reason_refuses_what_is_not_a_vessel(
    i: object, exc: type[BaseException], message: str
) -> None:
    with _raises(exc, message):
        PlantBatch(2).status_reason(i)  # type: ignore[arg-type]
    assert PlantBatch(2).status_reason(np.int64(1)) == ""


@pytest.mark.parametrize(
    ("tau", "error", "message"),
    [
        ([True, 0, 0], TypeError, "tau: expected numbers, got [True, 0, 0] (a boolean in it)"),
        (
            [10**400, 0, 0],
            ConfigurationError,
            "tau: a value is too large for a float (over 1.8e308)",
        ),
        ([math.nan, 0.0, 0.0], ConfigurationError, "tau[0] must be finite, got nan"),
        ((1.0, 2.0), ConfigurationError, "tau: expected shape (3,) [X, Y, N], got (2,)"),
        (np.array([0.0, math.inf, 0.0]), ConfigurationError, "tau[1] must be finite, got inf"),
    ],
)
def test_the_fast_path_of_a_plant_force_refuses_what_the_general_path_refuses(
    tau: object, error: type, message: str
) -> None:
    """Plant.step takes 3 Python numbers or a float64 array of 3 without numpy's conversion
    (a step of an RL loop: 12 -> 5 us here); what that path does not take goes the general way,
    with the same messages."""
    p = usvcore.Plant(seed=0)
    with pytest.raises(error, match="^" + re.escape(message) + "$"):
        p.step(tau)
    # Both paths hold the same force: ints, floats, float32 (the general path) alike.
    a, b = usvcore.Plant(seed=0), usvcore.Plant(seed=0)
    assert a.step((20, 0.0, 1)).tolist() == b.step(np.array([20, 0, 1], dtype=np.float32)).tolist()

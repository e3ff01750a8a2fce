"""Issue 15, the parts in the Rust core and the binding: no non-finite number under any status
(the loop ends a run as diverged at the first step whose sample or indices would not be
finite), no internal error reachable through the public API, the binding's integer and
reference arguments refused as usvcore errors naming them, a progress callback that touches a
run of its batch, and the corrected core messages (floats in short form). Exact texts."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import usvcore
from hypothesis import event, given, settings
from hypothesis import strategies as st
from usvcore import ConfigurationError, ForceLimits, OpenLoop, SampledControl, _core
from usvcore.simulation import _prepare

RECORDS = ("t", "eta", "nu", "eta_d", "eta_d_dot", "error", "tau", "disturbance")
HUGE = 1.7e308


def _raises(exc: type[BaseException], message: str, fn, *args, **kwargs) -> None:
    with pytest.raises(exc) as info:
        fn(*args, **kwargs)
    assert str(info.value) == message


def _all_finite(res: usvcore.SimulationResult) -> bool:
    """Every record and every index the core returned for ``res`` is finite (the indices as
    the core gave them: over the valid part of a diverged run)."""
    arrays = [getattr(res, name) for name in RECORDS]
    if res.disturbance_estimate is not None:
        arrays.append(res.disturbance_estimate)
    values = [*res._miac, *res._peak_error, *res._control_effort, *(res._observer_error or ())]
    return all(np.isfinite(a).all() for a in arrays) and bool(np.isfinite(values).all())


# --- 1. an index that overflows ends the run as diverged -----------------------------------


def test_overflowing_control_effort_is_a_divergence_not_an_ok_inf() -> None:
    # |tau_X| ~ 9e307: finite, but the trapezoid of the effort (|tau_0| + |tau_1|) / 2 overflows.
    res = usvcore.simulate(
        "SET1", "dobsmc", t_final=2.0, vessel=usvcore.Vessel.paper().replace(x_absu_u=-1e307)
    )
    assert res.status == "diverged"
    assert res.status_time == 0.001
    assert res.status_reason == (
        "the control effort integral of X overflowed (|tau_X| = 8.999999999999999e307)"
    )
    assert res.last_valid_time == 0.0 and res.steps == 1 and len(res.t) == 1
    assert _all_finite(res)


# --- 2. the two paths to "internal error: non-finite records" -------------------------------


@pytest.mark.parametrize(
    ("sampled", "waves", "record_every"),
    list(itertools.product([False, True], [False, True], [1, 3])),
)
def test_huge_initial_state_with_huge_bound_diverges_on_the_miac(sampled, waves, record_every):
    # x0 = 1.7e308 under a bound of 1.7e308: the state stays valid (open loop, no force), but
    # the MIAC (44) trapezoid (|e_0| + |e_1|) / 2 overflows at the second step.
    res = usvcore.simulate(
        "SET1",
        OpenLoop(),
        t_final=0.1,
        initial_state=[HUGE, 0, 0, 0, 0, 0],
        divergence_bound=HUGE,
        record_every=record_every,
        sampling=SampledControl(period=0.01) if sampled else None,
        environment=usvcore.Environment(waves=usvcore.Waves(hs=2.0, tp=8.0)) if waves else None,
    )
    assert (res.status, res.status_time, res.last_valid_time) == ("diverged", 0.001, 0.0)
    assert res.status_reason == "the MIAC (44) integral of x overflowed (|e_x| = 1.7e308)"
    assert _all_finite(res)


@pytest.mark.parametrize(
    ("sampled", "record_every"), list(itertools.product([False, True], [1, 3]))
)
def test_infinite_command_clipped_by_force_limits_diverges(sampled, record_every) -> None:
    # C1's command at x0 = 1e308 is -inf; ForceLimits clips the delivered force to 1 N, so the
    # plant's state stays finite, but the recorded command would not be.
    res = usvcore.simulate(
        "SET1",
        "adsc",
        t_final=0.1,
        initial_state=[1e308, 0, 0, 0, 0, 0],
        divergence_bound=HUGE,
        actuator=ForceLimits(max=np.ones(3)),
        sampling=SampledControl(period=0.01) if sampled else None,
        record_every=record_every,
    )
    assert (res.status, res.status_time, res.last_valid_time) == ("diverged", 0.0, None)
    assert res.status_reason == "tau_command[0] became non-finite (-inf)"
    assert len(res.t) == 0
    assert _all_finite(res)


def test_no_internal_error_near_the_float_limit() -> None:
    """A grid over huge initial states, all controllers, force limits, sampled control, waves
    and record_every: only "ok" with finite numbers, or "diverged", never an internal error."""
    states = []
    for v, i in itertools.product([1e308, -HUGE, 1e200, 1e154], range(6)):
        s = [0.0] * 6
        s[i] = v
        states.append(s)
    actuators = [None, ForceLimits(max=np.ones(3)), ForceLimits(max=np.full(3, 1e308))]
    n_ok = 0
    for state, ctrl, act, sampled, waves, every in itertools.product(
        states, ["dobsmc", "pid", "adsc"], actuators, [False, True], [False, True], [1, 3]
    ):
        res = usvcore.simulate(
            "SET1",
            ctrl,
            t_final=0.05,
            initial_state=state,
            divergence_bound=HUGE,
            actuator=act,
            sampling=SampledControl(period=0.01) if sampled else None,
            environment=usvcore.Environment(waves=usvcore.Waves(hs=2.0, tp=8.0)) if waves else None,
            record_every=every,
        )
        assert res.status in ("ok", "diverged")
        assert _all_finite(res), (state, ctrl, act, sampled, waves, every)
        n_ok += res.ok
    assert n_ok > 0  # some of them do run through (a huge heading, a huge sway speed under limits)


# --- 3. the binding's arguments --------------------------------------------------------------


def test_negative_integers_name_the_parameter() -> None:
    grid = _core.TimeGrid(1e-3, 1.0)
    _raises(
        ConfigurationError,
        "start: must be an integer >= 0 (and < 2**64), got -1",
        grid.stage_times,
        -1,
        5,
        1 << 20,
    )
    _raises(
        ConfigurationError,
        "stop: must be an integer >= 0 (and < 2**64), got -5",
        grid.stage_times,
        0,
        -5,
        1 << 20,
    )
    _raises(
        ConfigurationError,
        "max_bytes: must be an integer >= 0 (and < 2**64), got -1",
        grid.stage_times,
        0,
        5,
        -1,
    )
    _raises(TypeError, "start: expected an integer, got 1.5", grid.stage_times, 1.5, 5, 8)
    assert grid.stage_times(0, 3).tolist() == [0.0, 0.0005, 0.001]
    run = _prepare("SET1", "dobsmc", t_final=1.0).new_run()
    _raises(
        ConfigurationError,
        "stop: must be an integer >= 0 (and < 2**64), got -3",
        run.advance_path,
        "SET1",
        -3,
    )


def test_negative_seed_of_the_wave_functions_is_named() -> None:
    waves = usvcore.Waves(hs=2.0, tp=8.0).to_core()
    t = np.array([0.0, 1.0])
    for fn, args in (
        (_core.wave_components, (waves, -1)),
        (_core.wave_elevation, (waves, -1, t, 0.0, 0.0)),
        (_core.wave_loads, (waves, -1, t, [0.0, 0.0, 0.0])),
    ):
        _raises(
            ConfigurationError, "seed: must be an integer >= 0 (and < 2**64), got -1", fn, *args
        )
    assert _core.wave_elevation(waves, 3, t, 0.0, 0.0).shape == (2,)


def test_advance_many_arguments_are_named() -> None:
    prep = _prepare("SET1", "dobsmc", t_final=1.0)
    runs = [prep.new_run(), prep.new_run()]
    n = runs[0].n_stages
    _raises(
        ConfigurationError,
        "references[0]: expected (first_stage, eta_d, eta_d_dot, eta_d_ddot) or (first_stage, "
        "stop, path), a tuple of 4 or 3 items, got 2 items",
        _core.advance_many,
        runs,
        [(0, n)],
        [0, 0],
        threads=1,
    )
    _raises(
        ConfigurationError,
        "references[0][0]: must be an integer >= 0 (and < 2**64), got -1",
        _core.advance_many,
        runs,
        [(-1, n, "SET1")],
        [0, 0],
        threads=1,
    )
    _raises(
        TypeError,
        "references[0][2]: expected a str, got 3",
        _core.advance_many,
        runs,
        [(0, n, 3)],
        [0, 0],
        threads=1,
    )
    _raises(
        TypeError,
        "references[0]: expected a tuple, got [0, 1, 'SET1']",
        _core.advance_many,
        runs,
        [[0, 1, "SET1"]],
        [0, 0],
        threads=1,
    )
    _raises(
        ConfigurationError,
        "which[1]: must be an integer >= 0 (and < 2**64), got -1",
        _core.advance_many,
        runs,
        [(0, n, "SET1")],
        [0, -1],
        threads=1,
    )
    _raises(
        ConfigurationError,
        "threads: must be an integer >= 0 (and < 2**64), got -1",
        _core.advance_many,
        runs,
        [(0, n, "SET1")],
        [0, 0],
        threads=-1,
    )
    # Nothing was taken out of the runs by the refused calls.
    assert _core.advance_many(runs, [(0, n, "SET1")], [0, 0], threads=1) == [None, None]
    assert [r.finish()["status"] for r in runs] == ["ok", "ok"]


@pytest.mark.parametrize(("n_runs", "lanes"), [(2, False), (8, True)])
def test_progress_callback_reading_a_run_of_its_batch(n_runs: int, lanes: bool) -> None:
    # Runs of 500 s on one thread: the callback runs between the work items (a run alone, or a
    # group of runs in lanes: 8 runs are at least two groups) once a tick (20 ms) has passed,
    # while the runs are out. An item must outlast the tick on the fastest machine: a 100 s run
    # alone took 17 ms on a Zen 5 (CI once saw no call); a 500 s run takes about 5 ticks.
    prep = _prepare("SET1", "dobsmc", t_final=500.0)
    runs = [prep.new_run() for _ in range(n_runs)]
    n = runs[0].n_stages
    seen: list[str] = []

    def progress(steps: int) -> None:
        try:
            seen.append(str(runs[0].steps_taken))
        except usvcore.UsvcoreError as exc:
            seen.append(str(exc))

    out = _core.advance_many(
        runs, [(0, n, "SET1")], [0] * n_runs, threads=1, progress=progress, lanes=lanes
    )
    assert out == [None] * n_runs
    assert seen, "the callback never ran"
    assert set(seen) == {
        "run: this run is being advanced by advance_many (a progress callback cannot use it); "
        "use it after the call returns"
    }
    assert [r.steps_taken for r in runs] == [500_000] * n_runs
    serial = usvcore.simulate("SET1", "dobsmc", t_final=500.0)
    out = runs[1].finish()
    assert out["miac"] == tuple(serial.miac().values())
    np.testing.assert_array_equal(out["eta"], serial.eta)


# --- 4. the core's messages ------------------------------------------------------------------


def test_too_short_a_run_states_the_real_condition() -> None:
    # dt > t_final runs: one step of length t_final.
    res = usvcore.simulate("SET1", OpenLoop(), dt=100.0, t_final=2.0)
    assert (res.status, res.steps, res.t.tolist()) == ("ok", 1, [0.0, 2.0])
    _raises(
        ConfigurationError,
        "t_final: must be more than 1e-9 dt (dt = 1e300; a shorter run is rounding of "
        "t_final / dt, not a step), got 2",
        usvcore.simulate,
        "SET1",
        "dobsmc",
        dt=1e300,
        t_final=2.0,
    )
    _raises(
        ConfigurationError,
        "t_final: must be more than 1e-9 dt (dt = 0.001; a shorter run is rounding of "
        "t_final / dt, not a step), got 1e-300",
        usvcore.simulate,
        "SET1",
        "dobsmc",
        t_final=1e-300,
    )


def test_mass_matrix_refusal_says_what_is_tested() -> None:
    # m - X_udot = 1e13: (M + M^T)/2 has a positive smallest eigenvalue (1.8), but not above
    # the relative tolerance 1e-12 max|M_ij| = 10.
    _raises(
        ConfigurationError,
        "vessel: the mass matrix M of (4) must be invertible with a positive-definite symmetric "
        "part (smallest eigenvalue of (M + M^T)/2 is 1.8190204222227564, not above 1e-12 "
        "max|M_ij| = 10.000000000023801 (M is indefinite or numerically singular))",
        usvcore.Vessel.paper().replace,
        x_udot=-1e13,
    )


def test_core_floats_print_short() -> None:
    # The core's own messages (not the Python layer's): shortest round-trip digits, exponent
    # form outside [1e-4, 1e16) (1e-300 printed as "0.000...0001" before).
    _raises(
        ConfigurationError,
        "sampling.period: must be a whole multiple of dt = 0.001, got 0.0025 (2.5 dt)",
        usvcore.simulate,
        "SET1",
        "dobsmc",
        t_final=1.0,
        sampling=SampledControl(period=0.0025),
    )
    _raises(
        ConfigurationError,
        "sampling.period: must be >= dt = 0.001, got 1e-300",
        usvcore.simulate,
        "SET1",
        "dobsmc",
        t_final=1.0,
        sampling=SampledControl(period=1e-300),
    )
    _raises(
        ConfigurationError,
        "sampling.delay: must be a whole multiple of the period = 0.01, got 1e-7 (1e-5 the period)",
        usvcore.simulate,
        "SET1",
        "dobsmc",
        t_final=1.0,
        sampling=SampledControl(period=0.01, delay=1e-7),
    )


# --- a property test near the float limit ----------------------------------------------------

near_limit = st.fixed_dictionaries(
    {
        "trajectory": st.sampled_from(["SET1", "SET2"]),
        "controller": st.sampled_from(["dobsmc", "pid", "adsc", "open_loop"]),
        # |tau_X| ~ 9 |X_|u|u|| on SET1: in [1e307, 2e307] the control is finite but its
        # effort's trapezoid overflows.
        "damping": st.one_of(
            st.just(0.0),
            st.floats(300.0, 308.25).map(lambda e: -(10.0**e)),
            st.floats(1e307, 2e307).map(lambda v: -v),
        ),
        # The trajectory's own initial state half the time (the damping's overflow needs the
        # vessel to move), else one with an entry or two near the limit.
        "state": st.one_of(
            st.none(),
            st.lists(
                st.sampled_from([0.0, 0.0, 0.0, 1.0, 1e154, 1e307, 1e308, -HUGE]),
                min_size=6,
                max_size=6,
            ),
        ),
        "bound": st.sampled_from([1e8, 1e300, HUGE]),
        "limits": st.one_of(st.none(), st.sampled_from([1.0, 1e300, HUGE])),
        "sampled": st.booleans(),
        "waves": st.booleans(),
        "record_every": st.integers(1, 4),
    }
)


@settings(max_examples=500, deadline=None, derandomize=True)
@given(near_limit)
def test_near_the_float_limit_only_finite_results(case) -> None:
    """Huge damping, huge initial states under a huge bound, limits that clip infinite
    commands: every run ends "ok" or "diverged" (never an internal error), every number it
    returns is finite, and where it stops does not depend on record_every."""
    kw = {
        "t_final": 0.05,
        "vessel": usvcore.Vessel.paper().replace(x_absu_u=case["damping"]),
        "initial_state": case["state"],
        "divergence_bound": case["bound"],
        "actuator": None if case["limits"] is None else ForceLimits(max=np.full(3, case["limits"])),
        "sampling": SampledControl(period=0.01) if case["sampled"] else None,
        "environment": usvcore.Environment(waves=usvcore.Waves(hs=2.0, tp=8.0))
        if case["waves"]
        else None,
    }
    controller = OpenLoop() if case["controller"] == "open_loop" else case["controller"]
    res = usvcore.simulate(case["trajectory"], controller, record_every=case["record_every"], **kw)
    event(f"{res.status}: {res.status_reason.split(' became')[0].split(' (')[0][:40]}")
    assert res.status in ("ok", "diverged")
    assert _all_finite(res)
    if case["record_every"] > 1:
        every = usvcore.simulate(case["trajectory"], controller, **kw)
        assert (res.status, res.status_time, res.status_reason, res.steps) == (
            every.status,
            every.status_time,
            every.status_reason,
            every.steps,
        )


def test_a_runs_time_grid_is_laid_out_once_and_given_to_its_run() -> None:
    prep = _prepare("SET1", "dobsmc", t_final=1.0005)
    grid = prep.grid
    assert (grid.dt, grid.t_final, grid.n_steps, grid.n_stages) == (1e-3, 1.0005, 1001, 2003)
    assert repr(grid) == "TimeGrid(dt=0.001, t_final=1.0005, n_steps=1001)"
    # Written from the grid's definition: step starts i dt (the last at t_final), midpoints
    # halfway, the same operations as the core's.
    starts = [i * 1e-3 for i in range(1001)] + [1.0005]
    expected = [
        starts[k // 2]
        if k % 2 == 0
        else starts[k // 2] + 0.5 * (starts[k // 2 + 1] - starts[k // 2])
        for k in range(5, 2003)
    ]
    np.testing.assert_array_equal(grid.stage_times(5, 2003), expected)
    run = prep.new_run()
    assert (run.n_steps, run.n_stages) == (1001, 2003)
    _raises(
        usvcore.MemoryLimitError,
        "the run needs the reference at 4 RK4 stage times (1152 bytes with temporaries), over the "
        "limit of 1000 bytes (max_record_bytes) whatever record_every is; use a larger dt or a "
        "shorter t_final",
        grid.stage_times,
        0,
        4,
        1000,
    )
    _raises(TypeError, "start: expected an integer, got 1.5", grid.stage_times, 1.5, 3)
    _raises(ConfigurationError, "dt must be > 0, got 0", _core.TimeGrid, 0.0, 1.0)
    settings = prep.settings()
    _raises(
        ConfigurationError,
        "Run: give either 'grid' or 'dt' and 't_final', not both",
        _core.Run,
        {**settings, "dt": 1e-3},
    )
    del settings["grid"]
    _raises(ConfigurationError, "Run: missing key 'dt'", _core.Run, settings)
    _raises(ConfigurationError, "Run: missing key 't_final'", _core.Run, {**settings, "dt": 1e-3})
    raw = _core.Run({**settings, "dt": 1e-3, "t_final": 1.0005})
    assert raw.n_stages == 2003

"""simulate_batch: equal to simulate run one by one, bit for bit; chunked runs; failures reported;
Ctrl-C; pickling. No timing here: throughput is measured in benches/compare.py."""

from __future__ import annotations

import _thread
import math
import pickle
import re
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import usvcore
from usvcore import _core
from usvcore._run import chunks, result
from usvcore.errors import ConfigurationError, MemoryLimitError
from usvcore.simulation import _prepare
from usvcore.trajectory import Arc, Line, SegmentTrajectory

ARRAYS = ("t", "eta", "nu", "eta_d", "eta_d_dot", "error", "tau", "disturbance")


def _scenarios() -> list[usvcore.Scenario]:
    base = usvcore.Scenario("SET1", "dobsmc", t_final=1.5)
    return [
        base,
        base.replace(controller=usvcore.DobSmc(k=[4.0, 6.0, 8.0], delta=0.05)),
        base.replace(controller="pid", vessel="cybership2"),
        base.replace(trajectory="SET2", t_final=2.0005),  # a last, shorter step
        base.replace(dt=2e-3, record_every=7),
        base.replace(initial_state=[29.0, 1.0, 1.5, 2.0, 0.1, 0.0], disturbance="none"),
        base.replace(controller=usvcore.DobSmc(k=-10.0), t_final=20.0),  # diverges
        # 40000 steps: several chunks of reference (CHUNK_STEPS = 4096 steps).
        base.replace(t_final=40.0, record_every=100),
        # Sampled in Python and fed as arrays, in the same core calls as the SET1/SET2 runs
        # whose reference the core evaluates itself.
        base.replace(
            trajectory=SegmentTrajectory((30.0, 0.0, math.pi / 2), 3.0, [Line(3), Arc(12, 1.0)])
        ),
    ]


def _serial_triples(res: usvcore.SimulationResult) -> dict[str, tuple[float, ...]]:
    return {
        "miac": tuple(res.miac(allow_diverged=True).values()),
        "peak_error": tuple(res.peak_error(allow_diverged=True).values()),
        "control_effort": tuple(res.control_effort(allow_diverged=True).values()),
    }


@pytest.fixture(scope="module")
def serial() -> list[usvcore.SimulationResult]:
    return [s.run() for s in _scenarios()]


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_batch_indices_equal_serial_runs_bit_for_bit(serial, threads) -> None:
    batch = usvcore.simulate_batch(_scenarios(), threads=threads)
    assert len(batch) == len(serial)
    assert batch.status.tolist() == [r.status for r in serial]
    assert batch.status.tolist().count("diverged") == 1
    for i, res in enumerate(serial):
        for name, values in _serial_triples(res).items():
            assert tuple(getattr(batch, name)[i]) == values, (i, name)
        assert batch.steps[i] == res.steps
        assert batch.messages[i] == res.status_reason
        if res.final_observer_error is None:
            assert np.isnan(batch.observer_error[i]).all()
        else:
            assert np.array_equal(batch.observer_error[i], res.final_observer_error)
    # The scenarios do differ, so the equality above says something.
    assert len({tuple(m) for m in batch.miac}) == len(serial)


def test_batch_records_equal_serial_runs_bit_for_bit(serial) -> None:
    batch = usvcore.simulate_batch(_scenarios(), threads=2, metrics_only=False)
    assert batch.results is not None
    for res, got in zip(serial, batch.results, strict=True):
        assert got is not None
        for name in (*ARRAYS, "disturbance_estimate"):
            a, b = getattr(res, name), getattr(got, name)
            assert (a is None and b is None) or np.array_equal(a, b), name
        assert got.status == res.status and got.last_valid_time == res.last_valid_time
        assert not got.eta.flags.writeable


def test_a_run_fed_in_any_chunks_equals_one_chunk_bit_for_bit() -> None:
    # SET1 crosses its joints at 10 s and 10 + 2 pi s; 12.3456 s ends on a partial step.
    prep = _prepare("SET1", "dobsmc", t_final=12.3456, record_every=3)
    outputs = []
    for chunk_steps in (1, 7, 1000, 5000, 20000):
        run = prep.new_run()
        for start, stop in prep.chunks(chunk_steps):
            run.advance(*prep.sample(start, stop))
        outputs.append(result(run.finish(), prep))
    whole = usvcore.simulate("SET1", "dobsmc", t_final=12.3456, record_every=3)
    for res in outputs:
        for name in (*ARRAYS, "disturbance_estimate"):
            assert np.array_equal(getattr(res, name), getattr(whole, name)), name
        assert res.miac() == whole.miac() and res.peak_error() == whole.peak_error()


def test_chunks_cover_the_stage_grid_on_step_boundaries() -> None:
    assert list(chunks(21, 4)) == [(0, 9), (9, 17), (17, 21)]
    assert list(chunks(9, 4)) == [(0, 9)]
    assert list(chunks(3, 4)) == [(0, 3)]


def test_diverged_runs_are_reported_not_raised() -> None:
    bad = usvcore.Scenario("SET1", usvcore.DobSmc(k=-10.0), t_final=20.0)
    batch = usvcore.simulate_batch([bad, usvcore.Scenario("SET1", "pid", t_final=0.5)])
    assert batch.status.tolist() == ["diverged", "ok"]
    assert batch.ok.tolist() == [False, True]
    assert "exceeded the divergence bound" in batch.messages[0] and batch.messages[1] == ""
    res = bad.run()
    assert batch.last_valid_time[0] == res.last_valid_time < 20.0
    assert batch.last_valid_time[1] == 0.5
    assert repr(batch) == "BatchResult(2 runs: ok 1, diverged 1)"


def test_a_scenario_that_cannot_run_fails_alone_naming_its_index() -> None:
    good = usvcore.Scenario("SET1", "pid", t_final=0.1)
    year = good.replace(t_final=365 * 86400.0)
    batch = usvcore.simulate_batch([good, year, good], metrics_only=False)
    assert batch.status.tolist() == ["ok", "failed", "ok"]
    assert batch.messages[1].startswith("scenarios[1]: record_every: the run would")
    assert batch.results is not None and batch.results[1] is None
    np.testing.assert_array_equal(batch.results[2].eta, good.run().eta)
    assert np.isnan(batch.miac[1]).all() and batch.steps[1] == 0
    with pytest.raises(MemoryLimitError, match=r"^record_every: the run would"):
        year.run()
    with pytest.raises(TypeError, match=r"^scenarios\[0\]: expected a usvcore.Scenario, got dict"):
        usvcore.simulate_batch([{"trajectory": "SET1"}])  # type: ignore[list-item]
    with pytest.raises(ConfigurationError, match=r"^threads: must be >= 1, got 0$"):
        usvcore.simulate_batch([good], threads=0)
    with pytest.raises(TypeError, match=r"^threads: expected an integer or None"):
        usvcore.simulate_batch([good], threads=1.5)  # type: ignore[arg-type]


def test_empty_batch_and_concatenate() -> None:
    empty = usvcore.simulate_batch([])
    assert len(empty) == 0 and empty.miac.shape == (0, 3)
    a = usvcore.simulate_batch([usvcore.Scenario("SET1", "pid", t_final=0.2)])
    b = usvcore.simulate_batch([usvcore.Scenario("SET2", "dobsmc", t_final=0.3)] * 2)
    ab = usvcore.BatchResult.concatenate([a, empty, b])
    assert len(ab) == 3 and ab.scenarios == (*a.scenarios, *b.scenarios)
    assert np.array_equal(ab.miac, np.vstack([a.miac, b.miac]))
    assert ab.status.tolist() == ["ok"] * 3
    with pytest.raises(ValueError, match="some batches have results and some do not"):
        full = usvcore.simulate_batch(a.scenarios, metrics_only=False)
        usvcore.BatchResult.concatenate([a, full])


def test_scenarios_and_results_pickle() -> None:
    sc = _scenarios()[:3]
    assert pickle.loads(pickle.dumps(sc)) == sc
    batch = usvcore.simulate_batch(sc, metrics_only=False)
    back = pickle.loads(pickle.dumps(batch))
    assert back.scenarios == batch.scenarios and back.messages == batch.messages
    for name in ("status", "steps", "miac", "peak_error", "control_effort", "observer_error"):
        assert np.array_equal(getattr(back, name), getattr(batch, name), equal_nan=name != "status")
        assert not getattr(back, name).flags.writeable
    assert back.results is not None and batch.results is not None
    r0, b0 = back.results[0], batch.results[0]
    assert r0 is not None and b0 is not None
    assert np.array_equal(r0.eta, b0.eta) and not r0.eta.flags.writeable
    assert r0.miac() == b0.miac()


def test_progress_bar_counts_the_steps(capsys) -> None:
    sc = [usvcore.Scenario("SET1", "pid", t_final=0.5)] * 3
    usvcore.simulate_batch(sc, progress=True)
    err = capsys.readouterr().err
    assert "simulate_batch (3 runs)" in err
    assert "1.50k/1.50k" in err  # 3 x 500 steps


def test_ctrl_c_stops_a_batch() -> None:
    # 300 SET1 runs of 300 s (90 M run-steps) take seconds even in lanes on 2 threads (full
    # length ones took 0.29 s on a Zen 5); Ctrl-C (here: interrupt_main) arrives after 0.2 s.
    sc = [usvcore.Scenario("SET1", "dobsmc", t_final=300.0, record_every=1000)] * 300
    timer = threading.Timer(0.2, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            usvcore.simulate_batch(sc, threads=2)
    finally:
        timer.cancel()


def test_core_batch_entry_point_refuses_misuse() -> None:
    prep = _prepare("SET1", "pid", t_final=0.01)
    run = prep.new_run()
    ref = (0, *prep.sample(0, 21))
    with pytest.raises(ConfigurationError, match=r"^runs\[1\]: the same run appears twice"):
        _core.advance_many([run, run], [ref], [0, 0], threads=1)
    with pytest.raises(ConfigurationError, match=r"^which\[0\]: no reference 3$"):
        _core.advance_many([run], [ref], [3], threads=1)
    later = (5, *prep.sample(5, 21))
    with pytest.raises(ConfigurationError, match=r"has 0 stage samples, its reference chunk"):
        _core.advance_many([run], [later], [0], threads=1)
    with pytest.raises(ConfigurationError, match=r"the core evaluates 'SET1' and 'SET2'"):
        _core.advance_many([run], [(0, 21, "S3")], [0], threads=1)
    with pytest.raises(ConfigurationError, match=r"a path chunk needs first < stop, got 21 and 21"):
        _core.advance_many([run], [(21, 21, "SET1")], [0], threads=1)
    other = _prepare("SET1", "pid", t_final=0.01, dt=5e-4).new_run()
    with pytest.raises(ConfigurationError, match=r"^runs\[1\]: its time grid differs"):
        _core.advance_many([run, other], [(0, 21, "SET1")], [0, 0], threads=1)
    with pytest.raises(ConfigurationError, match=r"^references\[1\]: no run uses this path chunk$"):
        _core.advance_many([run], [ref, (0, 21, "SET1")], [0], threads=1)
    assert _core.advance_many([run], [(0, 21, "SET1")], [0], threads=1) == [None]
    out = run.finish()
    assert out["steps"] == 10 and math.isfinite(out["miac"][0])
    with pytest.raises(ConfigurationError, match=r"this run is finished"):
        run.finish()


def test_a_batch_in_waves_equals_one_wave(serial, monkeypatch) -> None:
    # A large batch is built and stepped WAVE runs at a time; three at a time here.
    monkeypatch.setattr(usvcore.batch, "WAVE", 3)
    batch = usvcore.simulate_batch(_scenarios(), threads=2, metrics_only=False)
    assert batch.results is not None
    for i, res in enumerate(serial):
        assert tuple(batch.miac[i]) == _serial_triples(res)["miac"]
        got = batch.results[i]
        assert got is not None and np.array_equal(got.eta, res.eta)


NO_VALID_PART = [
    # the initial state beyond the divergence bound: nothing valid (last_valid_time None)
    ("SET1", "dobsmc", {"initial_state": [1e9, 0.0, 0.0, 0.0, 0.0, 0.0]}),
    ("SET1", "pid", {"initial_state": [1e9, 0.0, 0.0, 0.0, 0.0, 0.0]}),
    # a valid initial state, a first step that is not: last_valid_time 0, an empty interval
    ("SET1", usvcore.DobSmc(k=-1e200), {}),
    ("SET2", usvcore.OpenLoop(tau=[1e308, 0.0, 0.0]), {}),
]


@pytest.mark.parametrize(("trajectory", "controller", "options"), NO_VALID_PART)
def test_a_run_with_no_valid_part_has_nan_indices_not_zeros(
    trajectory, controller, options
) -> None:
    bad = usvcore.Scenario(trajectory, controller, t_final=0.1, **options)
    good = usvcore.Scenario("SET1", "pid", t_final=0.1)
    batch = usvcore.simulate_batch([good, bad], metrics_only=False)
    assert batch.status.tolist() == ["ok", "diverged"]
    assert not batch.last_valid_time[1] > 0.0  # NaN or 0
    for name in ("miac", "peak_error", "control_effort"):
        values = getattr(batch, name)
        assert np.isnan(values[1]).all(), name
        assert np.isfinite(values[0]).all(), name
        np.testing.assert_array_equal(np.nanmin(values, axis=0), values[0])
    # the single run refuses the same indices
    res = batch.results[1]
    message = (
        f"miac: the run diverged at t = {res.status_time!r} ({res.status_reason}) before it "
        "had a valid step"
    )
    with pytest.raises(usvcore.DivergenceError, match=f"^{re.escape(message)}$"):
        res.miac(allow_diverged=True)


def test_observer_error_of_a_run_with_no_valid_part() -> None:
    base = usvcore.Scenario("SET1", "dobsmc", t_final=0.1)
    start = base.replace(initial_state=[1e9, 0.0, 0.0, 0.0, 0.0, 0.0])  # no valid state
    first = base.replace(controller=usvcore.DobSmc(k=-1e200))  # the state at t = 0 is valid
    batch = usvcore.simulate_batch([start, first], metrics_only=False)
    assert np.isnan(batch.observer_error[0]).all()
    # d - d-hat at the last valid time, t = 0: a value, as the run's final_observer_error
    np.testing.assert_array_equal(batch.observer_error[1], batch.results[1].final_observer_error)


def test_a_diverged_run_with_a_valid_part_keeps_its_indices() -> None:
    bad = usvcore.Scenario("SET1", usvcore.DobSmc(k=-1e6), t_final=0.1)
    batch = usvcore.simulate_batch([bad], metrics_only=False)
    res = batch.results[0]
    assert batch.status[0] == "diverged" and res.last_valid_time > 0.0
    np.testing.assert_array_equal(batch.miac[0], list(res.miac(allow_diverged=True).values()))
    np.testing.assert_array_equal(
        batch.control_effort[0], list(res.control_effort(allow_diverged=True).values())
    )


def test_concatenate_names_a_part_that_is_not_a_batch() -> None:
    batch = usvcore.simulate_batch([usvcore.Scenario("SET1", "pid", t_final=0.01)])
    with pytest.raises(TypeError, match=r"^parts\[1\]: expected a usvcore.BatchResult, got int$"):
        usvcore.BatchResult.concatenate([batch, 3])  # type: ignore[list-item]


@pytest.mark.parametrize(
    ("bins", "exc", "message"),
    [
        (0, ConfigurationError, "bins: must be between 1 and 100000, got 0"),
        (-1, ConfigurationError, "bins: must be between 1 and 100000, got -1"),
        (10**30, ConfigurationError, f"bins: must be between 1 and 100000, got {10**30}"),
        (100_001, ConfigurationError, "bins: must be between 1 and 100000, got 100001"),
        (
            "best",
            ConfigurationError,
            "bins: unknown estimator 'best'; expected an int >= 1 or one of ['auto', 'fd', "
            "'doane', 'scott', 'stone', 'rice', 'sturges', 'sqrt']",
        ),
        (1.5, TypeError, "bins: expected an int or a str, got float"),
        (True, TypeError, "bins: expected an int or a str, got bool"),
    ],
)
def test_batch_plot_names_bad_bins(bins, exc, message) -> None:
    batch = usvcore.simulate_batch([usvcore.Scenario("SET1", "pid", t_final=0.01)])
    with pytest.raises(exc, match=f"^{re.escape(message)}$"):
        batch.plot(bins=bins)


class _CountedStart(usvcore.Trajectory):
    """A straight line whose default initial pose counts its reads (a hook that preparing a
    run resolves)."""

    name = "counted start"
    t_final = 0.2
    nu0 = np.array([1.0, 0.0, 0.0])

    def __init__(self) -> None:
        self.reads = 0

    @property
    def eta0(self) -> np.ndarray:  # type: ignore[override]
        self.reads += 1
        return np.zeros(3)

    def evaluate(self, t):
        t = np.atleast_1d(t)
        eta = np.column_stack([t, 0.0 * t, 0.0 * t])
        return eta, np.tile([1.0, 0.0, 0.0], (t.size, 1)), np.zeros((t.size, 3))


@pytest.mark.parametrize("how", ["simulate_batch", "sweep"])
def test_each_scenario_is_prepared_once(how: str) -> None:
    # An initial_state callable and a trajectory's initial pose are read once per scenario,
    # whatever the batch does with the run afterwards (progress total, waves, groups).
    calls = []

    def start(eta0, nu0):
        calls.append(1)
        return np.zeros(1)

    law = usvcore.PythonLaw(lambda t, eta, nu, ref, z: ([0.0, 0.0, 0.0], [0.0]), 1, start)
    traj = _CountedStart()
    scenarios = [usvcore.Scenario("SET1", law, t_final=0.05, dt=0.01 * (k + 1)) for k in range(3)]
    scenarios += [usvcore.Scenario(traj, "pid", t_final=0.1 + 0.05 * k) for k in range(4)]
    before = traj.reads
    if how == "simulate_batch":
        batch = usvcore.simulate_batch(scenarios, progress=False)
    else:
        # In this process (Python laws would go to worker processes), so the calls count here.
        with ThreadPoolExecutor(1) as pool:
            batch = usvcore.sweep(scenarios, chunk_size=3, progress=False, executor=pool)
    assert batch.status.tolist() == ["ok"] * 7
    assert len(calls) == 3
    assert traj.reads - before == 4


def test_a_metrics_only_batch_checks_the_record_budget_as_simulate_does() -> None:
    # The runs of a metrics-only batch keep only their end points, but a scenario whose records
    # would not fit fails there as simulate refuses it (the budget is checked once, for the
    # scenario's record_every, when the core builds the run).
    s = usvcore.Scenario("SET1", "dobsmc", max_record_bytes=2_000_000)
    with pytest.raises(MemoryLimitError) as info:
        s.run()
    for metrics_only in (True, False):
        batch = usvcore.simulate_batch([s], metrics_only=metrics_only)
        assert batch.messages == (f"scenarios[0]: {info.value}",)
    assert "record_every: the run would record 32568 samples" in str(info.value)

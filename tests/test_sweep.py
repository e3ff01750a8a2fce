"""sweep: chunks of scenarios on executors (the default threads, a process pool, a real Dask
LocalCluster) give the local results bit for bit."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest
import usvcore
from usvcore.errors import ConfigurationError

FIELDS = (
    "status",
    "steps",
    "last_valid_time",
    "miac",
    "peak_error",
    "control_effort",
    "observer_error",
)


def _scenarios() -> list[usvcore.Scenario]:
    base = usvcore.Scenario("SET1", "dobsmc", t_final=1.0)
    out = [base.replace(controller=usvcore.DobSmc(k=4.0 + i)) for i in range(4)]
    out += [base.replace(trajectory="SET2", controller="pid"), base.replace(dt=5e-4)]
    out.append(base.replace(controller=usvcore.DobSmc(k=-10.0), t_final=20.0))  # diverges
    return out


def _assert_same(a: usvcore.BatchResult, b: usvcore.BatchResult) -> None:
    assert a.scenarios == b.scenarios and a.messages == b.messages
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape and np.array_equal(x, y, equal_nan=name != "status"), name


@pytest.fixture(scope="module")
def local() -> usvcore.BatchResult:
    """The default sweep: chunks on threads of this process."""
    return usvcore.sweep(_scenarios(), chunk_size=3)


def test_default_threads_equal_the_batch(local) -> None:
    _assert_same(local, usvcore.simulate_batch(_scenarios()))
    assert local.status.tolist().count("diverged") == 1


def test_process_pool_equals_the_local_run(local) -> None:
    # Spawned workers (the start method that needs the __main__ guard in a script), results
    # pickled back.
    spawn = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(2, mp_context=spawn) as ex:
        _assert_same(usvcore.sweep(_scenarios(), executor=ex, chunk_size=3), local)


def test_thread_pool_equals_the_local_run(local) -> None:
    with ThreadPoolExecutor(2) as ex:
        _assert_same(usvcore.sweep(_scenarios(), executor=ex, chunk_size=2), local)


def test_dask_local_cluster_equals_the_local_run(local) -> None:
    distributed = pytest.importorskip("distributed")
    # A real scheduler and workers (in this process: tasks and their arguments are still
    # serialized by Dask, as for a remote cluster).
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        res = usvcore.sweep(_scenarios(), executor=client.get_executor(), chunk_size=2)
    _assert_same(res, local)


def test_full_records_travel_back(local) -> None:
    with ThreadPoolExecutor(2) as ex:
        res = usvcore.sweep(_scenarios()[:3], executor=ex, chunk_size=1, metrics_only=False)
    assert res.results is not None
    for got, sc in zip(res.results, res.scenarios, strict=True):
        assert got is not None
        assert np.array_equal(got.eta, sc.run().eta)


def test_bad_arguments_and_failing_chunks() -> None:
    sc = _scenarios()[:2]
    with pytest.raises(TypeError, match=r"^executor: expected a concurrent.futures.Executor"):
        usvcore.sweep(sc, executor="dask")  # type: ignore[arg-type]
    with pytest.raises(ConfigurationError, match=r"^chunk_size: must be >= 1, got 0$"):
        usvcore.sweep(sc, chunk_size=0)
    with pytest.raises(TypeError, match=r"^scenarios\[1\]: expected a usvcore.Scenario"):
        usvcore.sweep([sc[0], "SET1"])  # type: ignore[list-item]
    year = sc[0].replace(t_final=365 * 86400.0)
    # The message names the scenario's place in the sweep, not in its chunk.
    with ThreadPoolExecutor(2) as ex:
        got = usvcore.sweep([sc[0], sc[1], sc[0], year], executor=ex, chunk_size=2)
    assert got.status.tolist() == ["ok", "ok", "ok", "failed"]
    assert got.messages[3].startswith("scenarios[3]: record_every: the run would")
    assert len(usvcore.sweep([])) == 0

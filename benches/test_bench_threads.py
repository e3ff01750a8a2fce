"""Wall time of 8 ``simulate`` calls: one after another, and from 8 Python threads at once.

``simulate`` releases the interpreter while the core integrates, so on a machine with ``c``
cores the threaded batch should take about ``1/min(c, 8)`` of the serial time. Run with::

    python -m pytest benches/test_bench_threads.py --benchmark-enable -s

It prints both medians and their ratio (also stored as ``ratio_threads_to_serial`` in the
threaded benchmark's ``extra_info``, so ``--benchmark-json`` keeps it). The ratio is reported,
never asserted: it depends on what else the machine runs. The unit tests check bit identity and
that the interpreter is released, never time.
"""

from __future__ import annotations

import os
import threading

import pytest
import usvcore

CASES = [("SET1", "dobsmc"), ("SET2", "dobsmc"), ("SET1", "pid"), ("SET2", "pid")] * 2
MEDIANS: dict[str, float] = {}


def _one(i: int) -> None:
    traj, ctrl = CASES[i]
    usvcore.simulate(traj, ctrl, record_every=10)  # a full paper run, 32567 or 62832 RK4 steps


def _serial() -> None:
    for i in range(8):
        _one(i)


def _threaded() -> None:
    threads = [threading.Thread(target=_one, args=(i,)) for i in range(8)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()


@pytest.mark.parametrize("how", ["serial", "threads"])
def test_eight_runs(benchmark, how) -> None:
    fn = _serial if how == "serial" else _threaded
    benchmark.pedantic(fn, rounds=5, warmup_rounds=1)
    if benchmark.stats is None:  # --benchmark-disable: nothing was timed
        return
    MEDIANS[how] = benchmark.stats.stats.median
    if how == "threads" and "serial" in MEDIANS:
        # A report, not a pass/fail check: on a shared machine the ratio depends on the load
        # (1.0 at load average 3.5 on 2 cores), so it goes into the benchmark's JSON and the log.
        ratio = MEDIANS["threads"] / MEDIANS["serial"]
        benchmark.extra_info["ratio_threads_to_serial"] = ratio
        benchmark.extra_info["cpu_count"] = os.cpu_count()
        benchmark.extra_info["load_average_1min"] = os.getloadavg()[0]
        print(
            f"\n8 x simulate on {os.cpu_count()} cores (load {os.getloadavg()[0]:.1f}): "
            f"serial {MEDIANS['serial'] * 1e3:.1f} ms, 8 threads {MEDIANS['threads'] * 1e3:.1f} ms, "
            f"ratio {ratio:.2f}"
        )

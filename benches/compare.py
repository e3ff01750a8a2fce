"""usvcore against the routes a Python user would take, and the issue's other speed targets.

Run from the repository root (after ``pip install '.[bench]'``)::

    python benches/compare.py            # about two and a half minutes on 2 cores
    python benches/compare.py --quick    # fewer repetitions, 200-run batch

Prints Markdown tables (the ones recorded in BENCHMARKS.md):

1. C3 on SET1 (paper settings, dt = 1e-3, 32,567 RK4 steps) four ways: ``usvcore.simulate``, a
   plain numpy RK4 loop, ``scipy.integrate.solve_ivp`` (RK45) with a numpy right-hand side,
   with scipy's default tolerances (adaptive steps) and with its step bounded by the paper's
   dt, and the scalar closed loop compiled with numba two ways (``benches/routes.py``): the
   tight peer (the best a numba user would write: scalar code, the reference and d(t)
   computed inline, no arrays in the right-hand side), and the first numba route (reference
   sampled beforehand, small arrays in the right-hand side).
   Every route's MIAC is checked against usvcore's to 1% before it is timed; medians and ratios.
2. Where usvcore's time goes: trajectory sampling, the core, the rest.
3. The calling overhead: ``simulate`` of 10 steps.
4. ``simulate_batch`` throughput on 1000 SET1 runs, 1 thread against 2 (bit-identical results).
5. Memory: one simulated hour at 1 kHz with ``record_every=100``, peak RSS growth.

The core alone (one RK4 step, the bare plant, a whole run without Python) is timed by the
criterion benches: ``cargo bench -p usvcore-core --bench core``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import routes  # noqa: E402
import usvcore  # noqa: E402
from usvcore._run import feed  # noqa: E402
from usvcore.simulation import _prepare  # noqa: E402

TARGET_NUMBA = 0.5  # usvcore time / the tight numba peer's time, at most
NUMBA_TIGHT = "numba, tight scalar peer (reference and d(t) inline, no arrays in the RHS)"
NUMBA_FIRST = "numba, first route (reference sampled beforehand, arrays in the RHS)"
TARGET_IVP = 200.0  # solve_ivp time / usvcore time, at least
TARGET_OVERHEAD_US = 50.0
TARGET_THREADS = 1.8


def median_time(fn: Callable[[], object], repeat: int) -> float:
    """Median wall time of ``repeat`` calls (seconds)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def fmt_time(seconds: float) -> str:
    if seconds >= 1.0:
        return f"{seconds:.2f} s"
    if seconds >= 1e-3:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds * 1e6:.1f} us"


def machine() -> dict[str, str]:
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = {}
    for mod in ("numpy", "scipy", "numba"):
        try:
            versions[mod] = __import__(mod).__version__
        except ImportError:
            versions[mod] = "not installed"
    try:
        rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout
    except OSError:
        rustc = "?"
    return {
        "cpu": cpu,
        "cores": str(usvcore.batch.default_threads()),
        "python": platform.python_version(),
        "rustc": rustc.strip() or "?",
        **versions,
        "load average (1 min) at start": f"{os.getloadavg()[0]:.2f}",
    }


def four_way(quick: bool) -> dict[str, float]:
    s = routes.paper_set1()
    ref = routes.usvcore_route(s)
    t0 = time.perf_counter()
    routes.numba_tight(s)  # compile
    compile_s = time.perf_counter() - t0
    routes.numba_rk4(s)  # compile the first route too
    # (name, route, timed calls per round). The routes are timed in rounds, each route its
    # share of calls per round, so that the load of this shared machine, which drifts over
    # seconds, falls on every route alike; medians over all rounds.
    rows = [
        ("usvcore.simulate", routes.usvcore_route, 10),
        (NUMBA_TIGHT, routes.numba_tight, 10),
        (NUMBA_FIRST, routes.numba_rk4, 10),
        ("numpy RK4 loop", routes.numpy_rk4, 1),
        ("scipy solve_ivp (RK45)", routes.scipy_solve_ivp, 1),
        ("scipy solve_ivp (RK45, max_step = dt)", routes.scipy_solve_ivp_paper_step, 1),
        (
            "(not a target) solve_ivp (RK45), usvcore's SET1.evaluate in the RHS",
            routes.scipy_solve_ivp_core_set1,
            1,
        ),
    ]
    rounds = 1 if quick else 3
    miacs: dict[str, np.ndarray] = {}
    diffs: dict[str, float] = {}
    for name, fn, _ in rows:
        miac = fn(s)
        diff = float(np.max(np.abs(miac / ref - 1.0)))
        if diff > 0.01:
            raise SystemExit(f"{name}: MIAC {miac} differs from usvcore's {ref} by {diff:.2%}")
        miacs[name], diffs[name] = miac, diff
    samples: dict[str, list[float]] = {name: [] for name, _, _ in rows}
    for _ in range(rounds):
        for name, fn, calls in rows:
            for _ in range(calls):
                t0 = time.perf_counter()
                fn(s)
                samples[name].append(time.perf_counter() - t0)
    print("### C3 on SET1: four routes\n")
    print(
        f"Timed in {rounds} interleaved round(s): per round 10 calls of usvcore and of each numba "
        "route, one of each other route; medians (and minima, less sensitive to the load of "
        "the shared machine, for the usvcore/numba ratios).\n"
    )
    print("| route | median | time / usvcore | MIAC x, y, psi | max MIAC difference |")
    print("|---|---|---|---|---|")
    medians = {name: float(np.median(v)) for name, v in samples.items()}
    for name, _, _ in rows:
        m = ", ".join(f"{v:.4e}" for v in miacs[name])
        print(
            f"| {name} | {fmt_time(medians[name])} | "
            f"{medians[name] / medians['usvcore.simulate']:.2f} | {m} | {diffs[name]:.1e} |"
        )
    u = medians["usvcore.simulate"]
    r_numba = u / medians[NUMBA_TIGHT]
    minima = {name: float(np.min(v)) for name, v in samples.items()}
    r_min = minima["usvcore.simulate"] / minima[NUMBA_TIGHT]
    print(f"\nnumba compile time of the tight peer (excluded above): {compile_s:.1f} s")
    print(
        f"\n- usvcore / tight numba peer = {r_numba:.2f} by medians, {r_min:.2f} by minima "
        f"(target <= {TARGET_NUMBA}) {'met' if max(r_numba, r_min) <= TARGET_NUMBA else 'NOT met'}"
    )
    print(
        f"- first numba route / tight numba peer = "
        f"{medians[NUMBA_FIRST] / medians[NUMBA_TIGHT]:.2f} by medians, "
        f"{minima[NUMBA_FIRST] / minima[NUMBA_TIGHT]:.2f} by minima"
    )
    for name in ("scipy solve_ivp (RK45)", "scipy solve_ivp (RK45, max_step = dt)"):
        r = medians[name] / u
        print(
            f"- {name} / usvcore = {r:.0f} (target >= {TARGET_IVP:.0f})"
            f" {'met' if r >= TARGET_IVP else 'NOT met'}"
        )
    print()
    return medians


def breakdown(quick: bool) -> None:
    prep = _prepare("SET1", "dobsmc")
    n = prep.grid.n_stages
    repeat = 10 if quick else 30
    ref = prep.sample(0, n)

    def fed() -> None:
        run = prep.new_run()
        run.advance(*ref)
        run.finish()

    def native(records: bool = True) -> None:
        run = prep.new_run(records=records)
        feed(run, prep)
        run.finish()

    parts = {
        "sample": lambda: prep.sample(0, n),
        "fed": fed,
        "native": native,
        "bare": lambda: native(False),
        "total": lambda: usvcore.simulate("SET1", "dobsmc"),
    }
    times: dict[str, list[float]] = {k: [] for k in parts}
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(repeat):  # interleaved, as the routes above
        for k, fn in parts.items():
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    faults = (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults) / repeat
    sample, fed_t, native_t, bare_t, total = (float(np.median(times[k])) for k in parts)
    print("### Where usvcore.simulate's time goes (SET1, C3, every step recorded)\n")
    print("| part | median |")
    print("|---|---|")
    print(
        f"| `SET1.evaluate` on the 65,135 stage times (the core's code, called from Python) "
        f"| {fmt_time(sample)} |"
    )
    print(f"| core fed those arrays, records handed over | {fmt_time(fed_t)} |")
    print(
        f"| core evaluating SET1 itself at each stage, records handed over | {fmt_time(native_t)} |"
    )
    print(f"| the same, nothing recorded but t = 0 and t_final | {fmt_time(bare_t)} |")
    print(f"| whole call (the core evaluates SET1) | {fmt_time(total)} |\n")
    print(f"Page faults per round of the five (getrusage, this process): {faults:.0f}\n")


def overhead(quick: bool) -> float:
    for _ in range(200):
        usvcore.simulate("SET1", "dobsmc", t_final=0.01)
    t = median_time(
        lambda: usvcore.simulate("SET1", "dobsmc", t_final=0.01), 500 if quick else 3000
    )
    print(
        f"### Calling overhead\n\n`simulate('SET1', 'dobsmc', t_final=0.01)` (10 RK4 steps): "
        f"median {t * 1e6:.1f} us (target < {TARGET_OVERHEAD_US:.0f} us) "
        f"{'met' if t * 1e6 < TARGET_OVERHEAD_US else 'NOT met'}\n"
    )
    return t


def batch(quick: bool) -> None:
    n = 200 if quick else 1000
    base = usvcore.Scenario("SET1", "dobsmc")
    scenarios = [base.replace(controller=usvcore.DobSmc(k=8.0 + 4.0 * i / n)) for i in range(n)]
    usvcore.simulate_batch(scenarios[:4])
    t1 = time.perf_counter()
    one = usvcore.simulate_batch(scenarios, threads=1)
    t1 = time.perf_counter() - t1
    t2 = time.perf_counter()
    two = usvcore.simulate_batch(scenarios, threads=2)
    t2 = time.perf_counter() - t2
    same = np.array_equal(one.miac, two.miac) and np.array_equal(one.peak_error, two.peak_error)
    ratio = t1 / t2
    print(f"### simulate_batch: {n} SET1 runs (C3, K from 8 to 12, metrics only)\n")
    print("| threads | wall time | runs/s |")
    print("|---|---|---|")
    print(f"| 1 | {t1:.2f} s | {n / t1:.0f} |")
    print(f"| 2 | {t2:.2f} s | {n / t2:.0f} |")
    print(
        f"\nthroughput 2 threads / 1 thread = {ratio:.2f} (target >= {TARGET_THREADS}) "
        f"{'met' if ratio >= TARGET_THREADS else 'NOT met'}; results identical: {same}\n"
    )


MEMORY_SCRIPT = r"""
import json, usvcore

def kib(key):
    with open("/proc/self/status") as fh:
        return next(int(line.split()[1]) for line in fh if line.startswith(key))

usvcore.simulate("SET1", "dobsmc", t_final=1.0, record_every=100)  # imports, caches
with open("/proc/self/clear_refs", "w") as fh:
    fh.write("5")  # reset the peak RSS to the current RSS
before = kib("VmRSS")
res = usvcore.simulate("SET1", "dobsmc", t_final=3600.0, record_every=100)
print(json.dumps({"kb": kib("VmHWM") - before, "samples": int(res.t.size), "steps": res.steps}))
"""


def memory() -> None:
    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", MEMORY_SCRIPT], capture_output=True, text=True, check=True
    )
    wall = time.perf_counter() - t0
    m = json.loads(out.stdout)
    mb = m["kb"] * 1024 / 1e6
    print(
        f"### Memory\n\nOne simulated hour at 1 kHz ({m['steps']} steps), record_every=100 "
        f"({m['samples']} samples kept, 7.2 MB of records): the run's peak RSS over the RSS "
        f"before it, {mb:.1f} MB (target < 50 MB) {'met' if mb < 50 else 'NOT met'}; "
        f"the whole subprocess took {wall:.1f} s\n"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer repetitions, a 200-run batch")
    p.add_argument("--no-batch", action="store_true", help="skip the 1000-run batch")
    args = p.parse_args()
    info = machine()
    print("### Machine\n")
    for k, v in info.items():
        print(f"- {k}: {v}")
    print()
    four_way(args.quick)
    breakdown(args.quick)
    overhead(args.quick)
    if not args.no_batch:
        batch(args.quick)
    memory()
    print(f"load average (1 min) at the end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()

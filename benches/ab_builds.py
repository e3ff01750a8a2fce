"""A/B of two (or more) builds of usvcore against the tight numba peer, on a shared machine.

Each argument is a directory that holds a ``usvcore`` package (the Python sources with a built
``_core.abi3.so``), for example an unpacked wheel::

    maturin build --release --out /tmp/whl-a      # on the first commit
    unzip -q /tmp/whl-a/*.whl 'usvcore/*' -d /tmp/pkg-a
    ...                                           # the same for the second commit, /tmp/pkg-b
    python benches/ab_builds.py --rounds 4 /tmp/pkg-a /tmp/pkg-b

A directory followed by ``:norec`` runs its build with nothing recorded (``record_every``
huge). Each round runs every build once, in its own process (``PYTHONPATH`` set to its
directory), alternating, so that the drift of the machine's load falls on all of them alike.
A process times 15 calls of ``usvcore.simulate("SET1", "dobsmc")`` (paper settings, every step
recorded) and 15 calls of the tight numba peer (``benches/routes.py``), interleaved, and prints
the ratio of their medians; the table gives every round's ratio and the medians of the times.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

BENCHES = Path(__file__).resolve().parent

_ONE = """
import os, sys, time
import numpy as np
sys.path.insert(0, {benches!r})
import routes
import usvcore

s = routes.paper_set1()
if os.environ.get("USVCORE_AB_NOREC"):
    def route(s):
        usvcore.simulate(
            "SET1", "dobsmc", dt=s.dt, t_final=s.t_final, record_every=10**9
        ).miac()
else:
    route = routes.usvcore_route
routes.numba_tight(s)  # compile
route(s)
u, n = [], []
for _ in range({calls}):
    t0 = time.perf_counter(); route(s); u.append(time.perf_counter() - t0)
    t0 = time.perf_counter(); routes.numba_tight(s); n.append(time.perf_counter() - t0)
print(np.median(u), np.median(n), np.median(u) / np.median(n), usvcore.__file__)
"""


def run_one(directory: str, norec: bool, calls: int) -> tuple[float, float, float]:
    """One process on the build in ``directory``: (usvcore median, peer median, ratio)."""
    env = {**os.environ, "PYTHONPATH": directory}
    env.pop("USVCORE_AB_NOREC", None)
    if norec:
        env["USVCORE_AB_NOREC"] = "1"
    code = _ONE.format(benches=str(BENCHES), calls=calls)
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=False
    )
    if out.returncode != 0:
        raise SystemExit(f"{directory}: the timing process failed:\n{out.stderr}")
    u, n, ratio, where = out.stdout.split()
    if not Path(where).resolve().is_relative_to(Path(directory).resolve()):
        raise SystemExit(f"{directory}: imported usvcore from {where}, not from this directory")
    return float(u), float(n), float(ratio)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("builds", nargs="+", help="directories holding a usvcore package")
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--calls", type=int, default=15, help="timed calls per process")
    args = parser.parse_args()
    builds = [(b.removesuffix(":norec"), b.endswith(":norec"), b) for b in args.builds]
    results: dict[str, list[tuple[float, float, float]]] = {label: [] for *_, label in builds}
    for _ in range(args.rounds):
        for directory, norec, label in builds:
            results[label].append(run_one(directory, norec, args.calls))
    print("| build | usvcore / peer, each round | usvcore median | peer median |")
    print("|---|---|---|---|")
    for label, rows in results.items():
        ratios = ", ".join(f"{r:.3f}" for _, _, r in rows)
        u = statistics.median(r[0] for r in rows) * 1e3
        n = statistics.median(r[1] for r in rows) * 1e3
        print(f"| {label} | {ratios} | {u:.2f} ms | {n:.2f} ms |")


if __name__ == "__main__":
    main()

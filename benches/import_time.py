"""How long ``import usvcore`` takes against ``import numpy``, in fresh processes.

``python benches/import_time.py [--rounds N]`` measures two ways, interleaved so that the load of
a shared machine falls on both alike:

1. ``python -X importtime -c "import X"``: the cumulative import time of the top-level module
   as the interpreter reports it (the interpreter's own start-up not included);
2. wall time of ``python -c "import X"`` in a fresh process, minus that of ``python -c pass``
   (the start-up), from ``time.perf_counter`` around ``subprocess.run``.

It prints the median of each, the ratio usvcore / numpy (the target of issue 16: at most 2.5)
and which of scipy, matplotlib, cvxpy, pandas, control, tqdm, tomli_w ``import usvcore`` loaded
(none, when they load on first use).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

HEAVY = ("scipy", "matplotlib", "cvxpy", "pandas", "control", "tqdm", "tomli_w")


def importtime(module: str) -> float:
    """Cumulative ``-X importtime`` microseconds of ``module``."""
    out = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", f"import {module}"],
        capture_output=True,
        text=True,
        check=True,
    ).stderr
    for line in out.splitlines():
        parts = [p.strip() for p in line.removeprefix("import time:").split("|")]
        if len(parts) == 3 and parts[2] == module:
            return float(parts[1])
    raise RuntimeError(f"no importtime line for {module}")


def wall(code: str) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=30)
    args = parser.parse_args()
    it: dict[str, list[float]] = {"numpy": [], "usvcore": []}
    wt: dict[str, list[float]] = {"pass": [], "numpy": [], "usvcore": []}
    wall("import usvcore")  # warm the file cache
    for r in range(args.rounds):
        order = ["numpy", "usvcore"] if r % 2 == 0 else ["usvcore", "numpy"]
        for m in order:
            it[m].append(importtime(m) * 1e-3)
        for m in ["pass", *order]:
            wt[m].append(wall("pass" if m == "pass" else f"import {m}") * 1e3)
    med = {k: statistics.median(v) for k, v in it.items()}
    base = statistics.median(wt["pass"])
    wmed = {k: statistics.median(v) - base for k, v in wt.items() if k != "pass"}
    loaded = json.loads(
        subprocess.run(
            [
                sys.executable,
                "-c",
                f"import json, sys, usvcore; print(json.dumps([m for m in {HEAVY!r} "
                "if m in sys.modules]))",
            ],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    )
    print(f"{args.rounds} interleaved rounds, Python {sys.version.split()[0]}")
    print("| measure | numpy | usvcore | usvcore / numpy |")
    print("|---|---|---|---|")
    print(
        f"| -X importtime, cumulative (median) | {med['numpy']:.1f} ms | {med['usvcore']:.1f} ms "
        f"| {med['usvcore'] / med['numpy']:.2f} |"
    )
    print(
        f"| fresh process wall time - `python -c pass` ({base:.1f} ms), median "
        f"| {wmed['numpy']:.1f} ms | {wmed['usvcore']:.1f} ms "
        f"| {wmed['usvcore'] / wmed['numpy']:.2f} |"
    )
    print(f"\nheavy modules loaded by `import usvcore`: {loaded or 'none'}")


if __name__ == "__main__":
    main()

"""Speed of a path-following run against a C3 run (issue 24's target: at most 1.3x per step).

In one process, interleaved, by medians (and minima) of repeated timings, in wall time and in the
process's CPU time: a ``PathFollowing`` run on the ``cybership2`` vessel (SET1's curve followed at
0.75 m/s, LOS guidance with the heading filter), dt = 1 ms, 60 s, with the PID and the DOB-SMC
surge/heading law, each without an actuator and with the water-jet (``allocation="surge_yaw"``),
and the PID on straight legs only (a lawn-mower waypoint survey),
against the built-in C3 ``dobsmc`` on the same vessel, SET1 with ``t_final = 60``, the same dt.
Every run records every step. The ratio is per RK4 step (both runs take 60 000 steps).

    python benches/path_following.py [--repeats N]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from typing import Any

import usvcore

DT, T_FINAL = 1e-3, 60.0


def timed(f: Callable[[], Any]) -> tuple[float, float, int]:
    """Wall time, CPU time of the process, and the RK4 steps of the run ``f`` returns."""
    w0, c0 = time.perf_counter(), time.process_time()
    res = f()
    return time.perf_counter() - w0, time.process_time() - c0, int(res.steps)


def c3() -> usvcore.SimulationResult:
    return usvcore.simulate("SET1", "dobsmc", vessel="cybership2", dt=DT, t_final=T_FINAL)


#: Straight legs only: a lawn-mower survey of 40 m legs 8 m apart (the common waypoint case).
LAWN_MOWER = usvcore.WaypointPath(
    [[0, 0], [40, 0], [40, 8], [0, 8], [0, 16], [40, 16]], speed=0.75, switch_radius=3.0
)


def path_following(law: Any, jet: bool, path: Any = None) -> Callable[[], usvcore.SimulationResult]:
    ctrl = usvcore.PathFollowing(
        usvcore.SegmentPath.paper("SET1", speed=0.75) if path is None else path,
        usvcore.Los(3.1375),
        usvcore.HeadingFilter(1.0),
        law,
    )
    actuator = usvcore.WaterJet(thrust_max=11.3, allocation="surge_yaw") if jet else None

    def run() -> usvcore.SimulationResult:
        return usvcore.simulate(
            None,
            ctrl,
            vessel="cybership2",
            disturbance="paper",
            actuator=actuator,
            dt=DT,
            t_final=T_FINAL,
        )

    return run


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=9)
    args = ap.parse_args()
    cases = {
        f"{name}{' + jet' if jet else ''}": path_following(law, jet)
        for name, law in (
            ("PID", usvcore.SurgeHeadingPid()),
            ("DOB-SMC", usvcore.SurgeHeadingDobSmc()),
        )
        for jet in (False, True)
    }
    cases["PID, straight legs (lawn-mower)"] = path_following(
        usvcore.SurgeHeadingPid(), False, LAWN_MOWER
    )
    c3()  # warm up
    for f in cases.values():
        f()
    times: dict[str, list[tuple[float, float, int]]] = {"C3": [], **{k: [] for k in cases}}
    for _ in range(args.repeats):
        for name, f in cases.items():
            times["C3"].append(timed(c3))
            times[name].append(timed(f))
    steps = {k: v[0][2] for k, v in times.items()}
    for kind, i in (("wall", 0), ("cpu", 1)):
        ref = [t[i] / t[2] for t in times["C3"]]
        mref, nref = statistics.median(ref), min(ref)
        print(
            f"[{kind}] C3 dobsmc, SET1, cybership2: {mref * 1e9:.0f} ns/step median "
            f"(min {nref * 1e9:.0f}), {steps['C3']} steps"
        )
        for name in cases:
            xs = [t[i] / t[2] for t in times[name]]
            m, n = statistics.median(xs), min(xs)
            print(
                f"[{kind}] path following, {name}: {m * 1e9:.0f} ns/step median "
                f"(min {n * 1e9:.0f}), {steps[name]} steps; ratio to C3 {m / mref:.2f} by "
                f"medians, {n / nref:.2f} by minima"
            )


if __name__ == "__main__":
    main()

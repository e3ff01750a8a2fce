"""Time of the environments' ``render()`` (``render_mode="rgb_array"``): an episode's first
frame in a fresh interpreter (what a user meets: the drawing's imports and fonts included), and
the later frames, for ``usvcore/PathTracking-v0`` and ``usvcore/PathFollowing-v0``. Medians of
``--runs`` fresh processes; the environment is made, reset and stepped 20 times before the
first frame is timed.

    pip install '.[gym]' && python benches/bench_envs_render.py [--runs 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys

CHILD = r"""
import json, sys, time
import gymnasium as gym
import numpy as np
import usvcore.envs

env_id, dims = sys.argv[1], int(sys.argv[2])
env = gym.make(env_id, render_mode="rgb_array")
env.reset(seed=0)
action = np.full(dims, 0.1, dtype=np.float32)
for _ in range(20):
    env.step(action)
t0 = time.perf_counter()
env.render()
first = time.perf_counter() - t0
later = []
for _ in range(20):
    env.step(action)
    t0 = time.perf_counter()
    env.render()
    later.append(time.perf_counter() - t0)
print(json.dumps({"first": first, "later": sorted(later)[len(later) // 2]}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    print("| environment | first frame (median) | range | later frames (median) |")
    print("|---|---|---|---|")
    for env_id, dims in (("usvcore/PathTracking-v0", 3), ("usvcore/PathFollowing-v0", 2)):
        runs = []
        for _ in range(args.runs):
            out = subprocess.run(
                [sys.executable, "-c", CHILD, env_id, str(dims)],
                check=True,
                capture_output=True,
                text=True,
            ).stdout
            runs.append(json.loads(out.strip().splitlines()[-1]))
        first = [r["first"] for r in runs]
        later = statistics.median(r["later"] for r in runs)
        print(
            f"| {env_id} | {1e3 * statistics.median(first):.1f} ms | "
            f"{1e3 * min(first):.1f}-{1e3 * max(first):.1f} ms | {1e3 * later:.1f} ms |"
        )


if __name__ == "__main__":
    main()

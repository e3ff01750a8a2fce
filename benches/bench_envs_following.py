"""Env-steps per second of ``usvcore/PathFollowing-v0`` against ``usvcore/PathTracking-v0`` (issue
24's target: the path-following vector env at N = 256 at least as fast as the tracking one), both
vector entry points, N = 256, seeded random actions in [-1, 1] (both envs' default, normalised
action spaces), interleaved rounds, medians. Each env at its defaults, and PathFollowing-v0 at
PathTracking-v0's dt = 1 ms (with and without its random current).

    pip install '.[gym]' && python benches/bench_envs_following.py [--rounds 5] [--steps 200]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np
import usvcore.envs  # noqa: F401  (registers the envs)

N = 256


def rate(env: gym.vector.VectorEnv, acts: np.ndarray) -> float:
    """Env-steps per second over the action sequence ``acts`` (n_steps, N, dims)."""
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in acts:
        env.step(a)
    return acts.shape[0] * acts.shape[1] / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=200)
    args = ap.parse_args()
    rng = np.random.default_rng(1)
    tracking = gym.make_vec(
        "usvcore/PathTracking-v0", num_envs=N, vectorization_mode="vector_entry_point"
    )
    routes = {
        "PathTracking-v0 (defaults, dt = 1 ms)": (
            tracking,
            rng.uniform(-1.0, 1.0, (args.steps, N, 3)),
        ),
    }
    for name, kw in (
        ("PathFollowing-v0 (defaults)", {}),
        ("PathFollowing-v0, dt = 1 ms", {"dt": 1e-3}),
        ("PathFollowing-v0, dt = 1 ms, no current", {"dt": 1e-3, "current_speed": (0.0, 0.0)}),
    ):
        env = gym.make_vec(
            "usvcore/PathFollowing-v0", num_envs=N, vectorization_mode="vector_entry_point", **kw
        )
        routes[name] = (env, rng.uniform(-1.0, 1.0, (args.steps, N, 2)))
    rates: dict[str, list[float]] = {k: [] for k in routes}
    for _ in range(args.rounds):
        for name, (env, acts) in routes.items():
            rates[name].append(rate(env, acts))
    base = statistics.median(rates["PathTracking-v0 (defaults, dt = 1 ms)"])
    for name, r in rates.items():
        m = statistics.median(r)
        print(
            f"{name}: {m:,.0f} env-steps/s (median of {args.rounds}), {m / base:.2f}x PathTracking-v0"
        )


if __name__ == "__main__":
    main()

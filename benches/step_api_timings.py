"""Per-call times of the step API and the environments, for an A/B of two installs.

Run it once under each install, alternating (these machines are shared and noisy, so compare
rounds run side by side, never against a number from another day)::

    python benches/step_api_timings.py old    # with the install of the base commit
    python benches/step_api_timings.py new    # with this checkout's install

Each figure is the best of 7 repeats: ``Plant.step`` of one sub-step (a list of 3 floats),
``PlantBatch.step`` of 256 vessels over 0.1 s on 2 threads, one step of the vector env at
``num_envs=256``, one step of the scalar env, one ``simulate("SET1", "dobsmc")`` (best of 10
repeats of 5) and the calling overhead, ``simulate`` of 10 steps.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np
import usvcore
import usvcore.envs  # noqa: F401  (registers the environments)


def best(f: Callable[[], object], n: int, reps: int = 7) -> float:
    """The best over ``reps`` repeats of the mean time of ``n`` calls of ``f`` (s)."""
    times = []
    for _ in range(reps):
        start = time.perf_counter()
        for _ in range(n):
            f()
        times.append((time.perf_counter() - start) / n)
    return min(times)


def main(label: str) -> None:
    plant = usvcore.Plant(seed=0)
    plant.reset(nu=[1.0, 0.0, 0.0])
    batch = usvcore.PlantBatch(256, seed=0, threads=2)
    batch.reset(nu=[1.0, 0.0, 0.0])
    forces = np.zeros((256, 3))
    venv = gym.make_vec(
        "usvcore/PathTracking-v0", num_envs=256, vectorization_mode="vector_entry_point"
    )
    venv.reset(seed=0)
    actions = np.zeros((256, 3), dtype=np.float32)
    env = gym.make("usvcore/PathTracking-v0")
    env.reset(seed=0)
    action = np.zeros(3, dtype=np.float32)

    def short_run() -> None:
        usvcore.simulate("SET1", "dobsmc", t_final=0.01)

    def env_step() -> None:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()

    print(
        label,
        f"plant_step_us {best(lambda: plant.step([1.0, 0.0, 0.0]), 2000) * 1e6:.2f}",
        f"batch256_0.1s_ms {best(lambda: batch.step(forces, 0.1), 20) * 1e3:.3f}",
        f"vector_env256_step_us {best(lambda: venv.step(actions), 100) * 1e6:.1f}",
        f"env_step_us {best(env_step, 300) * 1e6:.1f}",
        f"simulate_SET1_ms {best(lambda: usvcore.simulate('SET1', 'dobsmc'), 5, 10) * 1e3:.2f}",
        f"simulate_10_steps_us {best(short_run, 2000, 5) * 1e6:.1f}",
    )


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "this")

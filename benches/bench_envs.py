"""Env-steps per second of ``usvcore/PathTracking-v0`` (issue 14), all routes in one run:

- usvcore's vector env (``make_vec(..., vectorization_mode="vector_entry_point")``), N = 256:
  all vessels stepped in one core call per step, on all cores (and on one thread);
- gymnasium's ``SyncVectorEnv`` over usvcore's scalar env (``vectorization_mode="sync"``),
  N = 256;
- a plain numpy env of the same vessel at the same accuracy (RK4, dt = 1 ms, one vessel a
  step; ``benches/numpy_envs.py``);
- a TUD_RL-like numpy env: one Euler step per action.

All on SET1 under the disturbance (43), control period 0.1 s, the same seeded random forces
within the force limits: usvcore's envs take them as their default normalised actions
(``a`` in ``[-1, 1]``, the force ``a * force_limits``), the numpy envs as the forces
``a * force_limits`` (episodes that end are reset, as autoreset does). The routes are timed
in interleaved rounds; the table gives the median of the rounds. Then the accuracy: the states
of each plant integration over 10 s and 32.5 s of one action sequence against RK4 at dt = 0.1 ms.

    pip install '.[gym]' && python benches/bench_envs.py [--rounds 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np
import usvcore
import usvcore.envs

sys.path.insert(0, str(Path(__file__).resolve().parent))
from numpy_envs import NumpyEulerEnv, NumpyRK4Env  # noqa: E402

ID = "usvcore/PathTracking-v0"
N = 256
LIMITS = np.array([200.0, 200.0, 150.0])


def actions(n_steps: int, n_envs: int, seed: int) -> np.ndarray:
    """Normalised actions in ``[-1, 1]`` ``(n_steps, n_envs, 3)`` (usvcore's envs)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, size=(n_steps, n_envs, 3)).astype(np.float32)


def forces(n_steps: int, n_envs: int, seed: int) -> np.ndarray:
    """The forces of :func:`actions` (the numpy envs take forces)."""
    return (actions(n_steps, n_envs, seed) * LIMITS.astype(np.float32)).astype(np.float32)


def time_vector(env: gym.vector.VectorEnv, acts: np.ndarray) -> float:
    """Env-steps per second of a vector env over ``acts`` ``(steps, N, 3)``."""
    env.reset(seed=0)
    start = time.perf_counter()
    for a in acts:
        env.step(a)
    return acts.shape[0] * acts.shape[1] / (time.perf_counter() - start)


def time_scalar(env: gym.Env, acts: np.ndarray) -> float:
    """Env-steps per second of a scalar env over ``acts`` ``(steps, 3)``, resetting ended
    episodes."""
    env.reset(seed=0)
    start = time.perf_counter()
    for a in acts:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return acts.shape[0] / (time.perf_counter() - start)


def accuracy() -> list[tuple[str, float, float, float, str]]:
    """Largest position and heading errors over 10 s and 32.5 s against RK4 at dt = 0.1 ms
    (usvcore ``Plant``), replaying open loop C3's forces on SET1 under (43) taken every 0.1 s
    (realistic actions: the vessel moves at about 3 m/s)."""
    res = usvcore.simulate("SET1", "dobsmc")
    acts = res.tau[::100][:325]
    x0 = np.concatenate([res.eta[0], res.nu[0]])

    def plant_run(dt: float) -> np.ndarray:
        p = usvcore.Plant(dt=dt, seed=0)
        p.reset(x0[:3], x0[3:])
        return np.array([x0] + [p.step(a, 0.1) for a in acts])

    def numpy_run(env: NumpyRK4Env) -> np.ndarray:
        env.reset()
        out = [env.x]
        for a in acts:
            env._advance(np.clip(a, -env.limits, env.limits))
            out.append(env.x)
        return np.array(out)

    truth = plant_run(1e-4)
    rows = []
    for name, states in (
        ("usvcore (RK4, dt = 1 ms)", plant_run(1e-3)),
        ("numpy RK4 env (dt = 1 ms)", numpy_run(NumpyRK4Env(error_bound=1e9))),
        ("numpy Euler env (one step of 0.1 s)", numpy_run(NumpyEulerEnv(error_bound=1e9))),
    ):
        with np.errstate(invalid="ignore", over="ignore"):
            pos = np.hypot(*(states[:, :2] - truth[:, :2]).T)
            head = np.abs(states[:, 2] - truth[:, 2])
            bad = ~np.isfinite(pos) | (pos > 1.0)
        note = "stays within 1 m"
        if bad.any():
            k = int(np.argmax(bad))
            gone = np.flatnonzero(~np.isfinite(states).all(axis=1))
            note = f"error > 1 m from t = {0.1 * k:.1f} s"
            if gone.size:
                note += f", non-finite (diverged) from t = {0.1 * gone[0]:.1f} s"
        rows.append((name, float(pos[:101].max()), float(pos.max()), float(head.max()), note))
    return rows


def one_step_errors() -> list[tuple[str, float, float]]:
    """Largest error of one action period: from the states of C3's run on SET1 at every 0.1 s,
    hold C3's force there for 0.1 s, against RK4 at dt = 0.1 ms from the same state."""
    res = usvcore.simulate("SET1", "dobsmc")
    idx = np.arange(0, 32500, 100)
    states = np.concatenate([res.eta[idx], res.nu[idx]], axis=1)
    out = {"usvcore (RK4, dt = 1 ms)": [], "numpy Euler env (one step of 0.1 s)": []}
    truth, fast = usvcore.Plant(dt=1e-4, seed=0), usvcore.Plant(dt=1e-3, seed=0)
    euler = NumpyEulerEnv()
    for k, x in zip(idx, states, strict=True):
        t = float(res.t[k])
        tau = res.tau[k]
        truth.reset(x[:3], x[3:], t=t)
        want = truth.step(tau, 0.1)
        fast.reset(x[:3], x[3:], t=t)
        euler.x, euler.t = x.copy(), t
        euler._advance(tau)
        for name, got in zip(out, (fast.step(tau, 0.1), euler.x), strict=True):
            out[name].append((np.hypot(*(got[:2] - want[:2])), np.abs(got[3:] - want[3:]).max()))
    return [(n, max(e[0] for e in v), max(e[1] for e in v)) for n, v in out.items()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    vec = gym.make_vec(ID, num_envs=N, vectorization_mode="vector_entry_point")
    vec1 = gym.make_vec(ID, num_envs=N, vectorization_mode="vector_entry_point", threads=1)
    sync = gym.make_vec(ID, num_envs=N, vectorization_mode="sync")
    rk4 = NumpyRK4Env()
    euler = NumpyEulerEnv()
    routes: dict[str, Callable[[int], float]] = {
        "usvcore vector env (one core call a step)": lambda r: time_vector(vec, actions(20, N, r)),
        "usvcore vector env, one thread": lambda r: time_vector(vec1, actions(20, N, r)),
        "SyncVectorEnv over usvcore's scalar env": lambda r: time_vector(sync, actions(4, N, r)),
        "numpy RK4 env, dt = 1 ms (same accuracy)": lambda r: time_scalar(
            rk4, forces(40, 1, r)[:, 0]
        ),
        "numpy Euler env, one step an action (TUD_RL-like)": lambda r: time_scalar(
            euler, forces(3000, 1, r)[:, 0]
        ),
    }
    for f in routes.values():  # warm-up (imports, first allocations)
        f(99)
    rates: dict[str, list[float]] = {k: [] for k in routes}
    for r in range(args.rounds):
        for name, f in routes.items():
            rates[name].append(f(r))
    med = {k: statistics.median(v) for k, v in rates.items()}
    vec_rate = med["usvcore vector env (one core call a step)"]
    load = os.getloadavg()[0]
    print(f"N = {N}, control period 0.1 s, {args.rounds} interleaved rounds, load {load:.1f}")
    print(f"threads of the core: {os.cpu_count()}\n")
    print(
        "| route | env-steps/s (median) | range | vector env's speed-up (medians) "
        "| speed-up per round (min-max) |"
    )
    print("|---|---|---|---|---|")
    vec_rounds = rates["usvcore vector env (one core call a step)"]
    for name, v in rates.items():
        m = med[name]
        paired = [a / b for a, b in zip(vec_rounds, v, strict=True)]
        print(
            f"| {name} | {m:,.0f} | {min(v):,.0f}-{max(v):,.0f} | {vec_rate / m:,.1f}x "
            f"| {min(paired):,.1f}-{max(paired):,.1f}x |"
        )
    print("\nAccuracy against RK4 at dt = 0.1 ms (C3's forces on SET1 replayed open loop):")
    print(
        "| integration | max position error, 10 s | max position error, 32.5 s | "
        "max heading error, 32.5 s | |"
    )
    print("|---|---|---|---|---|")
    for name, p10, p32, h, note in accuracy():
        cells = [
            f"{v:.2e} {u}" if np.isfinite(v) else "non-finite"
            for v, u in ((p10, "m"), (p32, "m"), (h, "rad"))
        ]
        print(f"| {name} | {' | '.join(cells)} | {note} |")
    print("\nError of one action period (0.1 s) from C3's states on SET1, against RK4 at 0.1 ms:")
    print("| integration | max position error | max velocity error |")
    print("|---|---|---|")
    for name, pe, ve in one_step_errors():
        print(f"| {name} | {pe:.2e} m | {ve:.2e} (m/s, rad/s) |")


if __name__ == "__main__":
    main()

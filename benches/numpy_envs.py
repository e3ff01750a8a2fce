"""The peers of the vector environment's benchmark (``benches/bench_envs.py``): path-tracking
Gymnasium environments written in plain numpy, one vessel a step, as the RL community writes
CyberShip II environments.

- :class:`NumpyRK4Env`: the same vessel (1)-(6), disturbance (43), observation and reward as
  ``usvcore/PathTracking-v0``, and the same accuracy: the action held over the control period
  with RK4 sub-steps of ``dt = 1e-3``.
- :class:`NumpyEulerEnv`: the same, but one explicit Euler step per action (``dt`` = the
  control period), as TUD_RL's CyberShip II environments step their plant.

The model numbers (M, D, the terms of (43)) are read from usvcore's preset objects; the
dynamics share no code with usvcore. The reference is evaluated once per episode at the
control instants (not timed per step), as the usvcore environments do.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import usvcore
from gymnasium import spaces
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class _Model:
    """M^-1, the entries of C(nu) (5) and D (6), and the terms of d(t) (43), as numpy arrays."""

    def __init__(self, vessel: usvcore.Vessel, disturbance: usvcore.Disturbance) -> None:
        m = vessel.mass_matrix()
        self.m_inv = np.linalg.inv(m)
        self.m11, self.m22, self.m23 = m[0, 0], m[1, 1], m[1, 2]
        self.d = vessel.damping()
        self.bias = np.asarray(disturbance.bias, dtype=np.float64)
        terms = np.asarray(disturbance.terms, dtype=np.float64).reshape(-1, 5)
        self.channel = terms[:, 0].astype(np.int64)
        self.is_cos = terms[:, 1] == 1.0
        self.amp, self.omega, self.phase = terms[:, 2], terms[:, 3], terms[:, 4]

    def disturbance(self, t: float) -> FloatArray:
        arg = self.omega * t + self.phase
        vals = self.amp * np.where(self.is_cos, np.cos(arg), np.sin(arg))
        return self.bias + np.bincount(self.channel, weights=vals, minlength=3)

    def derivative(self, t: float, x: FloatArray, tau: FloatArray) -> FloatArray:
        """``[R(psi) nu, M^-1 (tau + d - C(nu) nu - D nu)]`` of (1)-(3)."""
        psi, nu = x[2], x[3:]
        c, s = math.cos(psi), math.sin(psi)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        a = self.m22 * nu[1] + self.m23 * nu[2]
        b = self.m11 * nu[0]
        cor = np.array([[0.0, 0.0, -a], [0.0, 0.0, b], [a, -b, 0.0]])
        nu_dot = self.m_inv @ (tau + self.disturbance(t) - cor @ nu - self.d @ nu)
        return np.concatenate([rot @ nu, nu_dot])


class NumpyRK4Env(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """One vessel tracking SET1; the action held for ``control_period`` with ``substeps``
    RK4 steps (the default: 100 steps of 1 ms, usvcore's accuracy)."""

    def __init__(
        self,
        control_period: float = 0.1,
        substeps: int = 100,
        force_limits: tuple[float, float, float] = (200.0, 200.0, 150.0),
        reward_weights: tuple[float, float, float] = (1.0, 1.0, 0.01),
        error_bound: float = 10.0,
    ) -> None:
        self.model = _Model(usvcore.Vessel.paper(), usvcore.Disturbance.paper())
        self.period = control_period
        self.substeps = substeps
        self.h = control_period / substeps
        self.limits = np.asarray(force_limits, dtype=np.float64)
        self.weights = np.asarray(reward_weights, dtype=np.float64)
        self.error_bound = error_bound
        lim = self.limits.astype(np.float32)
        self.action_space = spaces.Box(-lim, lim, shape=(3,), dtype=np.float32)
        big = np.finfo(np.float32).max
        self.observation_space = spaces.Box(-big, big, shape=(12,), dtype=np.float32)
        traj = usvcore.get_trajectory("SET1")
        self.k_final = math.floor(traj.t_final / control_period + 1e-9)
        times = np.arange(self.k_final + 1) * control_period
        self.reference = np.concatenate(traj.evaluate(times), axis=1)
        self.x0 = np.concatenate([traj.eta0, traj.nu0]).astype(np.float64)
        self.x = self.x0.copy()
        self.k = 0
        self.t = 0.0

    def _observe(self) -> tuple[NDArray[np.float32], float]:
        x, r = self.x, self.reference[self.k]
        c, s = math.cos(x[2]), math.sin(x[2])
        ex, ey = x[0] - r[0], x[1] - r[1]
        e_psi = (x[2] - r[2] + math.pi) % (2 * math.pi) - math.pi
        obs = np.array(
            [
                c * ex + s * ey,
                -s * ex + c * ey,
                e_psi,
                x[3],
                x[4],
                x[5],
                c * r[3] + s * r[4],
                -s * r[3] + c * r[4],
                r[5],
                c * r[6] + s * r[7],
                -s * r[6] + c * r[7],
                r[8],
            ],
            dtype=np.float32,
        )
        return obs, ex * ex + ey * ey

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        self.x, self.k, self.t = self.x0.copy(), 0, 0.0
        return self._observe()[0], {}

    def _advance(self, tau: FloatArray) -> None:
        f, h, x, t = self.model.derivative, self.h, self.x, self.t
        for _ in range(self.substeps):
            k1 = f(t, x, tau)
            k2 = f(t + h / 2, x + h / 2 * k1, tau)
            k3 = f(t + h / 2, x + h / 2 * k2, tau)
            k4 = f(t + h, x + h * k3, tau)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            t += h
        self.x, self.t = x, t

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        tau = np.clip(np.asarray(action, dtype=np.float64), -self.limits, self.limits)
        self._advance(tau)
        self.k += 1
        obs, e2 = self._observe()
        w = self.weights
        effort = float(np.sum((tau / self.limits) ** 2))
        reward = -(w[0] * e2 + w[1] * float(obs[2]) ** 2 + w[2] * effort)
        terminated = bool(math.sqrt(e2) > self.error_bound or not np.all(np.isfinite(self.x)))
        truncated = self.k >= self.k_final and not terminated
        return obs, reward, terminated, truncated, {"state": self.x}


class NumpyEulerEnv(NumpyRK4Env):
    """:class:`NumpyRK4Env` with one explicit Euler step per action (TUD_RL's stepping)."""

    def __init__(self, **kw: Any) -> None:
        super().__init__(substeps=1, **kw)

    def _advance(self, tau: FloatArray) -> None:
        # A diverging state (Euler at this step is unstable for this vessel) ends the episode
        # as terminated (non-finite), without numpy's overflow warnings.
        with np.errstate(over="ignore", invalid="ignore"):
            self.x = self.x + self.period * self.model.derivative(self.t, self.x, tau)
        self.t += self.period

"""The path-following task of ``usvcore/PathFollowing-v0``, shared by the scalar and the vector
environment: episodes (path, current, initial state) drawn from each environment's own random
generator, ``n`` plants stepped through one :class:`usvcore.PlantBatch` call and ``n`` paths
located through one core call per step.

The scalar environment is this with ``n = 1``; the vector environment with ``n = num_envs``.
Both draw an environment's episode from its own generator in the same order (path, current,
initial offset) and evaluate observations and rewards with the same array code, so environment
``i`` of a vector env seeded ``s`` follows the same episode as a scalar env seeded ``s + i``.

Conventions: NED, ``x`` north, ``y`` east, ``psi`` from north, clockwise positive; the path's
geometry is the core's (``rust/core/src/guidance/path.rs``): the path angle ``pi_p``, the
along-track distance ``s`` and the signed cross-track error ``e`` (> 0 to starboard), on the
leg held, the leg advanced by the switching rule once per control period (as the core's loop
advances it once per step).

**Action** ``a = [a_T, a_delta]`` in ``[-1, 1]^2`` (float32; values outside are clipped): the
water-jet's thrust and nozzle angle of the ``jet`` option,

``T = T_min + (a_T + 1) / 2 (T_max - T_min)``,  ``delta = a_delta delta_max``,

held for the control period; the force on the plant is (7),
``tau = [T cos(delta), -T sin(delta), x_delta T sin(delta)]`` (:func:`usvcore.waterjet_tau`).

**Observation** (12 values, float32), after the leg is advanced:

====== ================================================================ ==================
index  value                                                            unit (scale)
====== ================================================================ ==================
0      ``e``, the cross-track error (> 0: the vessel is to starboard)   m (the corridor)
1      ``wrap(psi - pi_p)`` in ``[-pi, pi)``: heading minus path angle  rad (pi)
2-4    ``u, v, r``                                                      m/s, m/s, rad/s
5      the leg's desired speed ``U_d``                                  m/s (1)
6      the path's curvature at the closest point (0 on a line)          1/m (0.1)
7      the along-track distance left on the leg (< 0 past the end)      m (a leg's length)
8      ``wrap(pi_p,next - pi_p)``: the turn to the next leg (0 on the   rad (pi)
       last leg)
9      the progress ``s_total / L`` (0 at the start, 1 at the end)      1
10-11  the previous action ``a`` (0 after a reset)                      1
====== ================================================================ ==================

``pi_p,next`` is the next leg's path angle at the vessel's closest point on it (on a straight
leg, its direction). The along-track distances and the leg lengths are the core's.

**Reward** for the step from ``t_k`` to ``t_{k+1}``, with ``reward_weights = (w_s, w_e, w_a)``:

``r = w_s (s_total,k+1 - s_total,k) - w_e e_{k+1}^2 - w_a effort_k``,
``effort_k = (T / T_big)^2 + (delta / delta_max)^2``

(``T_big = max(|T_min|, |T_max|)``, ``(T, delta)`` of the action held), minus
``corridor_penalty`` on the step that leaves the corridor. ``s_total`` is the along-track
distance from the path's start on the leg held after each step, so the progress terms of an
episode add up to ``s_total`` at its end minus at its start (at a leg switch ``s_total`` jumps
by the difference of the two legs' projections, of the order of the switch radius and
``|e|``).

**Episode end.** ``terminated``: the path is finished (its last leg passed, the core's rule:
within the switch radius of the last waypoint, along track), or the vessel left the corridor
(``|e| > corridor``, or ``s_total < -corridor``: more than ``corridor`` behind the path's start;
``info["status"] == "left_corridor"``), or the vessel diverged.
``truncated``: ``t >= time_limit`` (and not terminated).

Observations and rewards are always finite: a vessel that diverges (its state not finite or
beyond the divergence bound 1e8) ends its episode (``terminated``, ``status`` ``"diverged"``)
with the observation, reward and state of its last valid state.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _core
from ..actuators import WaterJet
from ..environment import Current
from ..errors import ConfigurationError, renamed
from ..path_following import SegmentPath, WaypointPath
from ..plant import Plant, _core_plant
from ..simulation import DIVERGENCE_BOUND
from ..trajectory import Line
from ..vessel import get_vessel
from ._following_options import (  # noqa: F401  (re-exported)
    ACTION_SIZE,
    EPISODE_OPTIONS,
    MAX_INITIAL_OFFSET,
    OBS_SIZE,
    REWARD_WEIGHT_MAX,
    STATUSES,
    FollowingOptions,
    _bounded,
    _default_jet,
    _pair,
    _positive,
    path_options,
)
from ._options import FLOAT32_MAX, MAX_CALL_STEPS, MAX_PLANT_STEPS, _count, _short
from ._tracking import STATE_NAMES, _action_array, _problem, wrap


def random_path(rng: np.random.Generator, opts: FollowingOptions) -> WaypointPath:
    """A waypoint path from ``rng`` (draws: speed, first heading, then per leg its length and,
    after the first, its turn).

    Parameters
    ----------
    rng : numpy.random.Generator
        The environment's generator.
    opts : FollowingOptions
        ``random_legs``, ``random_leg_length``, ``random_turn`` and ``random_speed``.

    Returns
    -------
    WaypointPath
        From the origin, switch radius 0, ``after_last="hold"``.
    """
    speed = float(rng.uniform(*opts.random_speed))
    heading = float(rng.uniform(-math.pi, math.pi))
    points = [[0.0, 0.0]]
    for k in range(opts.random_legs):
        length = float(rng.uniform(*opts.random_leg_length))
        if k:
            heading += float(rng.uniform(-opts.random_turn, opts.random_turn))
        x, y = points[-1]
        points.append([x + length * math.cos(heading), y + length * math.sin(heading)])
    return WaypointPath(np.array(points), speed=speed)


def path_start(path: WaypointPath | SegmentPath) -> tuple[NDArray[np.float64], float]:
    """The path's start pose ``[x, y, psi]`` and its first leg's speed."""
    if isinstance(path, WaypointPath):
        return path.start, float(path.speeds()[0])
    return path.start_pose, float(path.speeds()[0])


def nominal_duration(path: WaypointPath | SegmentPath) -> float:
    """The time the path takes at its desired speeds (s): each leg's length over its speed."""
    if isinstance(path, WaypointPath):
        lengths = np.hypot(*np.diff(path.waypoints, axis=0).T)
        return float(np.sum(lengths / path.speeds()))
    speeds = path.speeds()
    if speeds.size == 1:
        return path.length / float(speeds[0])
    if path.name is not None:  # the paper's curves: 4 legs of the named path
        return path.length / float(np.mean(speeds))
    lengths = [s.length if isinstance(s, Line) else s.radius * abs(s.angle) for s in path.segments]
    return float(np.sum(np.array(lengths) / speeds))


@dataclass(frozen=True)
class Episode:
    """One episode: its path, current, initial state and time limit.

    Parameters
    ----------
    path : WaypointPath or SegmentPath
    current : Current or None
    state0 : (6,)
        ``[x, y, psi, u, v, r]`` at the start.
    time_limit : float
        The truncation time (s).
    """

    path: WaypointPath | SegmentPath
    current: Current | None
    state0: NDArray[np.float64]
    time_limit: float


def draw_episode(rng: np.random.Generator, opts: FollowingOptions) -> Episode:
    """An episode from ``rng``: the path (if random), the current (if random), the offset.

    Parameters
    ----------
    rng : numpy.random.Generator
        The environment's generator.
    opts : FollowingOptions
        The task.

    Returns
    -------
    Episode
    """
    path = random_path(rng, opts) if opts.path == "random" else opts.path
    assert isinstance(path, (WaypointPath, SegmentPath))
    current: Current | None
    if opts.current == "random":
        speed = float(rng.uniform(*opts.current_speed))
        current = Current(speed, float(rng.uniform(-math.pi, math.pi)))
    else:
        current = opts.current  # type: ignore[assignment]
    offset = rng.uniform(-1.0, 1.0, size=3) * np.asarray(opts.initial_offset)
    pose, speed0 = path_start(path)
    state0 = np.concatenate([pose + offset, [speed0, 0.0, 0.0]])
    limit = opts.time_limit if opts.time_limit is not None else 2.0 * nominal_duration(path)
    return Episode(path, current, state0, float(limit))


def longest_episode(opts: FollowingOptions) -> float:
    """The longest an episode of ``opts`` can last (s)."""
    if opts.time_limit is not None:
        return opts.time_limit
    if opts.path == "random":
        return 2.0 * opts.random_legs * opts.random_leg_length[1] / opts.random_speed[0]
    assert isinstance(opts.path, (WaypointPath, SegmentPath))
    return 2.0 * nominal_duration(opts.path)


def check_steps(opts: FollowingOptions) -> None:
    """Refuse a control period or an episode longer than a plant may step (the core's
    :data:`usvcore.envs._options.MAX_CALL_STEPS` per call, :data:`MAX_PLANT_STEPS` between
    resets).

    Raises
    ------
    ConfigurationError
        The message names ``control_period`` or ``time_limit``.
    """
    cp, dt = opts.control_period, opts.dt
    if cp / dt > MAX_CALL_STEPS:
        raise ConfigurationError(
            f"control_period: {_short(cp)} s is {_count(cp / dt)} sub-steps of dt = {_short(dt)} "
            f"s, over the {MAX_CALL_STEPS} a plant takes in one step; use a shorter "
            "control_period or a larger dt"
        )
    t_final = longest_episode(opts)
    if t_final / dt > MAX_PLANT_STEPS:
        raise ConfigurationError(
            f"time_limit: an episode may last {_short(t_final)} s, {_count(t_final / dt)} "
            f"sub-steps of dt = {_short(dt)} s, over the {MAX_PLANT_STEPS} a plant may take "
            "between resets; use a shorter time_limit or a larger dt"
        )


def jet_force(
    action: NDArray[np.float64], jet: WaterJet, x_delta: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The thrust, angle and force (7) of actions ``(m, 2)`` (clipped to ``[-1, 1]``).

    Returns
    -------
    thrust, delta : (m,)
        ``T`` (N) and ``delta`` (rad).
    tau : (m, 3)
        ``[T cos(delta), -T sin(delta), x_delta T sin(delta)]``.
    """
    a = np.clip(action, -1.0, 1.0)
    lo, hi = jet.thrust_min, jet.thrust_max
    thrust = lo + 0.5 * (a[:, 0] + 1.0) * (hi - lo)
    delta = a[:, 1] * jet.delta_max
    s, c = np.sin(delta), np.cos(delta)
    tau = np.empty((a.shape[0], 3))
    tau[:, 0] = thrust * c
    tau[:, 1] = -thrust * s
    tau[:, 2] = x_delta * thrust * s
    return thrust, delta, tau


class Follower:
    """``n`` path-following environments on one plant batch and one path batch (see the module).

    Parameters
    ----------
    n : int
        Number of environments.
    opts : FollowingOptions
        The task (checked by :class:`FollowingOptions`).
    threads : int, optional
        Threads of the core's batch step; default ``os.cpu_count()``.

    Raises
    ------
    ConfigurationError
        ``control_period`` not a positive whole multiple of ``dt``, or an episode longer than a
        plant may step (:func:`check_steps`).
    """

    def __init__(self, n: int, opts: FollowingOptions, threads: int | None = None) -> None:
        check_steps(opts)
        self.n = n
        self.opts = opts
        self.vessel = get_vessel(opts.vessel)
        jet = opts.jet
        self.x_delta = float(jet.x_delta if jet.x_delta is not None else self.vessel.x_delta)
        self.thrust_big = max(abs(jet.thrust_min), abs(jet.thrust_max))
        self.weights = np.asarray(opts.reward_weights, dtype=np.float64)
        probe = Plant(self.vessel, "none", opts.dt, seed=0)
        try:
            self.substeps = probe._core.substeps(float(opts.control_period))
        except ConfigurationError as exc:
            raise renamed(exc, "control_period") from None
        self._core = _core.PlantBatchCore([probe._core] * n)
        self._plain = self._plant(None)
        self._fixed_current: _core.PlantCore | None = None
        self._fixed_current_of: Current | None = None
        self.threads = threads if threads is not None else (os.cpu_count() or 1)
        start = WaypointPath(np.array([[0.0, 0.0], [1.0, 0.0]]))
        self._paths = _core.PathBatchCore([start.to_core()] * n)
        self.episodes: list[Episode | None] = [None] * n
        self.legs = np.zeros(n, dtype=np.int64)
        #: ``(n,)`` the environments reset but not yet located on their new paths.
        self._pending = np.zeros(n, dtype=bool)
        self.lengths = self._paths.lengths()
        self.geometry = self._paths.locate(np.zeros((n, 2)), self.legs, advance=False)
        self.prev_action = np.zeros((n, ACTION_SIZE))
        self.limits = np.full(n, np.inf)
        self.done = np.ones(n, dtype=bool)
        self.started = np.zeros(n, dtype=bool)
        self.states = self._core.states()
        self.times = self._core.times()
        self.status = np.full(n, "ok", dtype=object)
        self.reasons = np.full(n, "", dtype=object)
        self.diverged = np.zeros(n, dtype=bool)
        self.interrupted = np.zeros(n, dtype=bool)
        #: ``(n, 2)`` and ``(n, 3)``: the jet's ``(T, delta)`` and the force of the last step.
        self.jet = np.zeros((n, 2))
        self.tau = np.zeros((n, 3))

    def _plant(self, current: Current | None) -> _core.PlantCore:
        return _core_plant(self.vessel, "none", self.opts.dt, current, None, 0, DIVERGENCE_BOUND)[0]

    def set_options(self, opts: FollowingOptions) -> None:
        """Use ``opts`` for the next resets (checked against the plant's step budget)."""
        if opts is not self.opts:
            check_steps(opts)
        self.opts = opts

    def reset(self, i: int, rng: np.random.Generator) -> None:
        """Draw environment ``i``'s next episode from ``rng`` and put its plant at the start."""
        ep = draw_episode(rng, self.opts)
        if ep.current is None:
            plant = self._plain
        elif self.opts.current == "random":
            plant = self._plant(ep.current)
        else:
            if self._fixed_current is None or self._fixed_current_of is not ep.current:
                self._fixed_current = self._plant(ep.current)
                self._fixed_current_of = ep.current
            plant = self._fixed_current
        self._paths.replace(i, ep.path.to_core())
        self._core.replace(i, plant)
        self._core.reset(i, ep.state0.tolist(), 0.0)
        self.episodes[i] = ep
        self.limits[i] = ep.time_limit
        self.states[i] = ep.state0
        self.times[i] = 0.0
        self.legs[i] = 0
        self._pending[i] = True
        self.prev_action[i] = 0.0
        self.jet[i] = 0.0
        self.tau[i] = 0.0
        self.done[i] = False
        self.started[i] = True
        self.status[i] = "ok"
        self.reasons[i] = ""
        self.diverged[i] = False
        self.interrupted[i] = False

    def refresh(self) -> None:
        """Locate the environments reset since the last call on their paths (one core call for
        all of them): the leg at the start is the switching rule applied at the initial
        position."""
        if not self._pending.any():
            return
        pending = self._pending
        geo = self._paths.locate(self.states[:, :2], self.legs, advance=True)
        for key, value in self.geometry.items():
            value[pending] = geo[key][pending]
        self.legs[pending] = geo["leg"][pending]
        self.lengths[pending] = self._paths.lengths()[pending]
        self._pending = np.zeros(self.n, dtype=bool)

    def observe(self) -> NDArray[np.float32]:
        """``(n, 12)`` float32: the observations of the module's table, now."""
        self.refresh()
        return observe(self.states, self.geometry, self.lengths, self.prev_action)

    def check_actions(self, actions: Any, shape: tuple[int, ...]) -> NDArray[np.float64]:
        """``actions`` as float64 of ``shape``; a wrong shape or a value that is not finite is a
        ConfigurationError, what is not real numbers a TypeError (as PathTracking-v0's)."""
        if type(actions) is np.ndarray and actions.dtype.kind == "f":
            a = np.asarray(actions, dtype=np.float64)
        else:
            a = _action_array(actions, shape)
        if a.shape != shape:
            raise ConfigurationError(f"action: expected shape {shape}, got {a.shape}")
        bad = np.argwhere(~np.isfinite(a))
        if bad.size:
            where = ", ".join(str(int(v)) for v in bad[0])
            raise ConfigurationError(f"action[{where}] must be finite, got {a[tuple(bad[0])]}")
        return a

    def step(
        self, action: NDArray[np.float64], active: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
        """Hold the jet's ``action`` (``(n, 2)``) on the ``active`` environments for one control
        period: the observations, rewards, terminations and truncations after it (the module's
        rules; the inactive environments keep their state, with reward 0 and both flags false).
        """
        self.refresh()
        thrust, delta, tau = jet_force(action, self.opts.jet, self.x_delta)
        try:
            self._core.step(tau, self.substeps, self.threads, active.tolist())
        except KeyboardInterrupt:
            self.done |= active
            self.interrupted |= active
            raise
        state = self._core.states()
        times = self._core.times()
        flagged = self._core.diverged()
        if flagged.any() or not np.abs(state).max() <= DIVERGENCE_BOUND:
            valid = (np.abs(state) <= DIVERGENCE_BOUND).all(axis=1)
            diverged = active & (flagged | ~valid)
            self._diverged(np.flatnonzero(diverged), state, times)
        else:
            diverged = flagged
        s_before = self.geometry["s_total"]
        geo = self._paths.locate(state[:, :2], self.legs, advance=True)
        keep = ~active | diverged
        if keep.any():  # the inactive and diverged environments keep their leg and geometry
            for key, value in geo.items():
                value[keep] = self.geometry[key][keep]
        self.states, self.times, self.geometry = state, times, geo
        self.legs = geo["leg"].copy()
        moved = active & ~diverged
        self.prev_action[moved] = np.clip(action[moved], -1.0, 1.0)
        self.jet[moved, 0], self.jet[moved, 1] = thrust[moved], delta[moved]
        self.tau[moved] = tau[moved]
        reward = self.reward(s_before, geo, thrust, delta)
        finished = geo["finished"]
        corridor = self.opts.corridor
        left = (np.abs(geo["e"]) > corridor) | (geo["s_total"] < -corridor)
        reward[left] -= self.opts.corridor_penalty
        terminated = active & (diverged | finished | left)
        truncated = active & ~terminated & (self.times >= self.limits - 1e-9 * self.limits)
        reward[~active] = 0.0
        self.status[active & finished & ~diverged] = "finished"
        self.status[active & left & ~finished & ~diverged] = "left_corridor"
        self.done |= terminated | truncated
        return self.observe(), reward, terminated, truncated

    def reward(
        self,
        s_before: NDArray[np.float64],
        geo: Mapping[str, NDArray[Any]],
        thrust: NDArray[np.float64],
        delta: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """The reward of the module's docstring (without the corridor penalty)."""
        w = self.weights
        effort = (thrust / self.thrust_big) ** 2 + (delta / self.opts.jet.delta_max) ** 2
        return np.asarray(w[0] * (geo["s_total"] - s_before) - w[1] * geo["e"] ** 2 - w[2] * effort)

    def _diverged(
        self, idx: NDArray[np.intp], state: NDArray[np.float64], times: NDArray[np.float64]
    ) -> None:
        for i in idx:
            status, reason = self._core.status(int(i))
            if status == "ok":
                j = int(np.argmin(np.abs(state[i]) <= DIVERGENCE_BOUND))
                reason = _problem(STATE_NAMES[j], float(state[i, j]))
            self.status[i] = "diverged"
            self.reasons[i] = reason
        self.diverged[idx] = True
        state[idx] = self.states[idx]
        times[idx] = self.times[idx]


def observe(
    state: NDArray[np.float64],
    geo: Mapping[str, NDArray[Any]],
    lengths: NDArray[np.float64],
    prev_action: NDArray[np.float64],
) -> NDArray[np.float32]:
    """Observations ``(m, 12)`` (the module's table) of states ``(m, 6)`` and their geometry
    (``PathBatchCore.locate``'s dict).

    Returns
    -------
    ndarray, shape (m, 12), float32
    """
    obs = np.empty((state.shape[0], OBS_SIZE))
    obs[:, 0] = geo["e"]
    obs[:, 1] = wrap(state[:, 2] - geo["pi_p"])
    obs[:, 2:5] = state[:, 3:6]
    obs[:, 5] = geo["speed"]
    obs[:, 6] = geo["curvature"]
    obs[:, 7] = geo["to_go"]
    obs[:, 8] = geo["turn"]
    obs[:, 9] = geo["s_total"] / lengths
    obs[:, 10:12] = prev_action
    np.clip(obs, -FLOAT32_MAX, FLOAT32_MAX, out=obs)
    return obs.astype(np.float32)

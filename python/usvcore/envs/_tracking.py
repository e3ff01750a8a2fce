"""The path-tracking task shared by the scalar and the vector environment: episodes (reference,
initial state, disturbance) drawn from each environment's own random generator, and ``n``
environments stepped through one :class:`usvcore.PlantBatch` call.

The scalar environment is this with ``n = 1``; the vector environment with ``n = num_envs``.
Both draw an environment's episode from its own generator in the same order and evaluate
observations and rewards with the same array code, so environment ``i`` of a vector env seeded
``s`` follows the same trajectory as a scalar env seeded ``s + i``.

Observation (12 values, float32), at the control instant ``t`` with ``R = R(psi)`` of (2):

====== ===================================================================
index  value
====== ===================================================================
0-1    ``R^T [x - x_d, y - y_d]``: the position error in the body frame (m)
2      ``wrap(psi - psi_d)`` in ``[-pi, pi)``: the heading error (rad)
3-5    ``nu = [u, v, r]`` (m/s, m/s, rad/s)
6-8    ``R^T eta_d-dot``: the reference velocity in the body frame
9-11   ``R^T eta_d-ddot``: the reference acceleration in the body frame
====== ===================================================================

Action: with ``action_space="normalized"`` (the default) ``a`` in ``[-1, 1]^3`` (values
outside are clipped), the force asked for ``tau = a * action_scale`` (default
``action_scale = force_limits``: an action of 1 is the actuator's limit); with
``action_space="force"``, ``tau = a``. The actuator saturates ``tau`` at ``force_limits``.

Reward after holding ``tau`` for one control period, with weights ``(w_p, w_psi, w_tau)``
(option ``reward_weights``) and the actuator limits ``tau_max``:
``-(w_p |e_xy|^2 + w_psi e_psi^2 + w_tau sum((tau / tau_max)^2))``.

Observations and rewards are always finite (``docs/reliability.md``): :class:`TaskOptions`
refuses the options that could make them overflow, and a vessel
that diverges ends its episode at its last valid state (:class:`Tracker`). Before anything is
allocated, :func:`check_budget` refuses references that would not fit in ``max_record_bytes``
(:class:`usvcore.MemoryLimitError`) and :func:`check_steps` episodes a plant could not finish.
"""

from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _core
from .._validate import _describe, refuse_lossy
from ..actuators import ForceLimits
from ..disturbance import Disturbance
from ..errors import ConfigurationError, MemoryLimitError, renamed
from ..plant import Plant, _core_plant
from ..simulation import DIVERGENCE_BOUND
from ..trajectory import Arc, Line, SegmentTrajectory, Trajectory, get_trajectory
from ..vessel import get_vessel
from ._options import (  # the task's options and budgets, read through this module too
    OBS_SIZE,
    TaskOptions,
    _short,
    check_budget,
    check_steps,
)


@dataclass(frozen=True)
class Episode:
    """One episode: the reference at every control instant, the initial state, ``d``.

    Built by :func:`draw_episode`; the constructor's parameters are its attributes.

    Parameters
    ----------
    trajectory : Trajectory
        The path of the episode.
    reference : (K + 1, 9)
        Rows ``[eta_d, eta_d-dot, eta_d-ddot]`` at the control instants ``t_k = k m dt``
        (``m`` RK4 sub-steps per control period).
    state0 : (6,)
        The initial state ``[x, y, psi, u, v, r]``: the trajectory's, the pose offset.
    disturbance : Disturbance
        The true ``d(t)`` of (3) of the episode.
    """

    trajectory: Trajectory
    #: ``(K + 1, 9)``: rows ``[eta_d, eta_d-dot, eta_d-ddot]`` at ``t_k = k m dt``.
    reference: NDArray[np.float64]
    state0: NDArray[np.float64]
    disturbance: Disturbance


def random_path(rng: np.random.Generator, opts: TaskOptions) -> SegmentTrajectory:
    """Line and arc segments from ``rng``: lines 10-30 m, arcs of radius 10-25 m turning 30 to
    180 degrees either way, at a speed uniform in ``opts.random_speed``.

    Parameters
    ----------
    rng : numpy.random.Generator
        The source of the draws (speed, initial heading, then each segment).
    opts : TaskOptions
        ``random_segments`` and ``random_speed`` are read.

    Returns
    -------
    SegmentTrajectory
        Starting at the origin with a uniform heading in ``[-pi, pi)``, named ``"random"``.
    """
    speed = float(rng.uniform(*opts.random_speed))
    psi0 = float(rng.uniform(-math.pi, math.pi))
    segments: list[Line | Arc] = []
    for _ in range(opts.random_segments):
        if rng.uniform() < 0.5:
            segments.append(Line(float(rng.uniform(10.0, 30.0))))
        else:
            radius = float(rng.uniform(10.0, 25.0))
            angle = float(rng.uniform(math.pi / 6, math.pi)) * (1 if rng.uniform() < 0.5 else -1)
            segments.append(Arc(radius, angle))
    return SegmentTrajectory(np.array([0.0, 0.0, psi0]), speed, segments, name="random")


def random_disturbance(rng: np.random.Generator) -> Disturbance:
    """A bias uniform in ``+-(15, 17, 19)`` and two sines per channel (see TaskOptions).

    Parameters
    ----------
    rng : numpy.random.Generator
        The source of the draws.

    Returns
    -------
    Disturbance
        Bias (N, N, N m) plus, per channel, two sines of amplitude uniform in ``[0, 0.5]``,
        period uniform in ``[4, 40]`` s and phase uniform in ``[-pi, pi)``; named
        ``"random"``.
    """
    bias = rng.uniform(-1.0, 1.0, size=3) * np.array([15.0, 17.0, 19.0])
    sin = []
    for ch in range(3):
        for _ in range(2):
            amp = float(rng.uniform(0.0, 0.5))
            omega = 2 * math.pi / float(rng.uniform(4.0, 40.0))
            sin.append((ch, amp, omega, float(rng.uniform(-math.pi, math.pi))))
    return Disturbance.sinusoids(bias, sin=sin, name="random")


_FIXED_DISTURBANCE = {"paper": Disturbance.paper, "none": Disturbance.none}


@functools.cache
def _fixed_disturbance(name: str) -> Disturbance:
    """The preset disturbance ``name``, built once: it is immutable, and building it (checked
    by the core) at every reset was a third of a vector env's step time when episodes end
    often."""
    return _FIXED_DISTURBANCE[name]()


@functools.lru_cache(maxsize=32)
def _control_reference(name: str, substeps: int, dt: float) -> NDArray[np.float64]:
    """The reference rows of a named trajectory at its control instants (read-only)."""
    ref = _reference_rows(get_trajectory(name), substeps, dt)
    ref.setflags(write=False)
    return ref


def _reference_rows(traj: Trajectory, substeps: int, dt: float) -> NDArray[np.float64]:
    # The control instants k m dt, computed as the core computes its step times.
    k_final = int(math.floor(traj.t_final / (substeps * dt) + 1e-9))
    times = np.arange(k_final + 1, dtype=np.float64) * substeps
    times = times * dt
    eta_d, eta_d_dot, eta_d_ddot = traj.evaluate(times)
    return np.concatenate([eta_d, eta_d_dot, eta_d_ddot], axis=1)


def draw_episode(rng: np.random.Generator, opts: TaskOptions, substeps: int) -> Episode:
    """An episode from ``rng`` (draws in a fixed order: path, disturbance, initial offset).

    Parameters
    ----------
    rng : numpy.random.Generator
        The environment's generator.
    opts : TaskOptions
        The task.
    substeps : int
        RK4 sub-steps per control period (the reference is sampled every ``substeps * dt``).

    Returns
    -------
    Episode
    """
    if opts.trajectory == "random":
        traj: Trajectory = random_path(rng, opts)
        default_offset: tuple[float, float, float] = (1.0, 1.0, 0.2)
        reference = _reference_rows(traj, substeps, opts.dt)
    else:
        traj = get_trajectory(opts.trajectory)
        default_offset = (0.0, 0.0, 0.0)
        reference = _control_reference(opts.trajectory, substeps, opts.dt)
    if opts.disturbance == "random":
        dist = random_disturbance(rng)
    else:
        dist = _fixed_disturbance(opts.disturbance)
    half = np.asarray(
        default_offset if opts.initial_offset is None else opts.initial_offset, dtype=np.float64
    )
    offset = rng.uniform(-1.0, 1.0, size=3) * half
    state0 = np.concatenate([np.asarray(traj.eta0) + offset, np.asarray(traj.nu0)])
    return Episode(traj, reference, state0, dist)


def wrap(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angles in ``[-pi, pi)``.

    Parameters
    ----------
    a : ndarray
        Angles (rad).

    Returns
    -------
    ndarray
        ``a`` shifted by multiples of ``2 pi`` into ``[-pi, pi)``, same shape.
    """
    return np.asarray((a + np.pi) % (2 * np.pi) - np.pi)


def observe(
    state: NDArray[np.float64], ref: NDArray[np.float64]
) -> tuple[NDArray[np.float32], NDArray[np.float64]]:
    """Observations ``(m, 12)`` and position errors ``(m, 2)`` (earth frame) of states
    ``(m, 6)`` against reference rows ``(m, 9)``.

    Parameters
    ----------
    state : (m, 6)
        States ``[x, y, psi, u, v, r]``.
    ref : (m, 9)
        Reference rows ``[eta_d, eta_d-dot, eta_d-ddot]``.

    Returns
    -------
    obs : (m, 12) float32
        The observations of the module docstring's table (rotations by ``R(psi)^T`` of (2)).
    error : (m, 2) float64
        ``[x - x_d, y - y_d]``, earth frame.
    """
    c, s = np.cos(state[:, 2]), np.sin(state[:, 2])
    e = state[:, :2] - ref[:, :2]
    obs = np.empty((state.shape[0], OBS_SIZE), dtype=np.float64)
    obs[:, 0] = c * e[:, 0] + s * e[:, 1]
    obs[:, 1] = -s * e[:, 0] + c * e[:, 1]
    obs[:, 2] = wrap(state[:, 2] - ref[:, 2])
    obs[:, 3:6] = state[:, 3:6]
    for j, col in ((6, 3), (9, 6)):
        obs[:, j] = c * ref[:, col] + s * ref[:, col + 1]
        obs[:, j + 1] = -s * ref[:, col] + c * ref[:, col + 1]
        obs[:, j + 2] = ref[:, col + 2]
    return obs.astype(np.float32), e


class Tracker:
    """``n`` path-tracking environments on one :class:`usvcore.PlantBatch` (see the module).

    A vessel that diverges (the plant reports it, or its state is not finite or beyond the
    divergence bound 1e8) ends its episode: the step is ``terminated``, its observation and
    reward are those of its last valid state (finite), :attr:`status` says ``"diverged"`` and
    :attr:`reasons` why. The environments never return a non-finite observation or reward.

    Parameters
    ----------
    n : int
        Number of environments.
    opts : TaskOptions
        The task (checked already by :class:`TaskOptions`).
    threads : int, optional
        Threads of the core's batch step; default ``os.cpu_count()``.
    render : bool
        Whether the environments keep the states of each step for rendering (counted in the
        memory budget).

    Raises
    ------
    MemoryLimitError
        The references of ``n`` environments would not fit in ``opts.max_record_bytes``
        (:func:`check_budget`).
    ConfigurationError
        ``opts.control_period`` is not a positive whole multiple of ``opts.dt``, or an
        episode could need more sub-steps than a plant may take (:func:`check_steps`).
    """

    def __init__(
        self, n: int, opts: TaskOptions, threads: int | None = None, render: bool = False
    ) -> None:
        check_budget(n, opts, render)
        check_steps(opts)
        self.n = n
        self.opts = opts
        self.render = render
        self.vessel = get_vessel(opts.vessel)
        self.limits = np.asarray(opts.force_limits, dtype=np.float64)
        self.weights = np.asarray(opts.reward_weights, dtype=np.float64)
        scale = opts.force_scale
        #: ``(3,)`` the force of an action of 1, or None when an action is the force.
        self.scale = None if scale is None else np.asarray(scale, dtype=np.float64)
        self.actuator = ForceLimits(max=self.limits)
        probe = Plant(self.vessel, "none", opts.dt, actuator=self.actuator, seed=0)
        try:
            self.substeps = probe._core.substeps(float(opts.control_period))
        except ConfigurationError as exc:
            # The core names the step's duration; here it is the task's control period.
            raise renamed(exc, "control_period") from None
        self._core = _core.PlantBatchCore([probe._core] * n)
        self._plain = {name: self._plant(f()) for name, f in _FIXED_DISTURBANCE.items()}
        self.threads = threads if threads is not None else (os.cpu_count() or 1)
        #: Whether still-water plants are stepped several at once in SIMD lanes (the same bits
        #: as alone; False steps each alone, to compare: see the guide's page on batches).
        self.lanes = True
        self.episodes: list[Episode | None] = [None] * n
        #: Each environment's reference rows, padded with its last row: ``(n, K_max + 1, 9)``.
        self._refs = np.zeros((n, 1, 9))
        self._last = np.zeros(n, dtype=np.int64)
        self._rows = np.arange(n)
        self.k = np.zeros(n, dtype=np.int64)
        self.done = np.ones(n, dtype=bool)
        self.started = np.zeros(n, dtype=bool)
        #: ``(n, 6)`` and ``(n,)``: each vessel's last valid state and its time.
        self.states = self._core.states()
        self.times = self._core.times()
        #: ``(n,)`` ``"ok"`` or ``"diverged"``, and why it diverged (``""`` while ok).
        self.status = np.full(n, "ok", dtype=object)
        self.reasons = np.full(n, "", dtype=object)
        #: ``(n,)`` whether each vessel diverged this episode.
        self.diverged = np.zeros(n, dtype=bool)
        #: ``(n,)`` whether a step of this episode was interrupted (KeyboardInterrupt).
        self.interrupted = np.zeros(n, dtype=bool)
        #: ``(n, 3)`` the force each vessel held over its last step, as the actuator
        #: delivered it (saturated at ``force_limits``); zero after a reset.
        self.tau = np.zeros((n, 3))

    def _plant(self, dist: Disturbance) -> _core.PlantCore:
        return _core_plant(
            self.vessel, dist, self.opts.dt, None, self.actuator, 0, DIVERGENCE_BOUND
        )[0]

    def set_options(self, opts: TaskOptions) -> None:
        """Use ``opts`` (the environment's options with a reset's episode options) for the next
        resets; a ``trajectory`` other than the environment's is checked against the memory
        budget first (:func:`check_budget`).

        Parameters
        ----------
        opts : TaskOptions
            The options of the episodes to draw.

        Raises
        ------
        MemoryLimitError
            The references of that trajectory would not fit.
        ConfigurationError
            Its episodes could need more sub-steps than a plant may take
            (:func:`check_steps`).
        """
        if opts.trajectory != self.opts.trajectory:
            check_budget(self.n, opts, self.render)
            check_steps(opts)
        self.opts = opts

    def reset(self, i: int, rng: np.random.Generator) -> None:
        """Draw environment ``i``'s next episode from ``rng`` and put its plant at the start.

        Parameters
        ----------
        i : int
            The environment.
        rng : numpy.random.Generator
            Its generator (:func:`draw_episode`).

        Raises
        ------
        ConfigurationError
            ``i`` is not an environment of the tracker, or the episode's trajectory or
            disturbance is refused (an unknown preset in ``opts``).
        MemoryLimitError
            The allocator refused the memory of the episode's reference (the budget allowed
            it).
        """
        try:
            ep = draw_episode(rng, self.opts, self.substeps)
            rows = ep.reference.shape[0]
            if rows > self._refs.shape[1]:
                grown = np.empty((self.n, rows, 9))
                grown[:, : self._refs.shape[1]] = self._refs
                grown[:, self._refs.shape[1] :] = self._refs[:, -1:]
                self._refs = grown
        except MemoryError:
            raise MemoryLimitError(
                f"trajectory: could not allocate the reference of a {self.opts.trajectory!r} "
                f"episode for {self.n} environments; lower max_record_bytes, use fewer "
                "environments or a longer control_period"
            ) from None
        if self.opts.disturbance == "random":
            self._core.replace(i, self._plant(ep.disturbance))
        else:
            self._core.replace(i, self._plain[self.opts.disturbance])
        self._core.reset(i, ep.state0.tolist(), 0.0)
        self.episodes[i] = ep
        self._refs[i, :rows] = ep.reference
        self._refs[i, rows:] = ep.reference[-1]
        self._last[i] = rows - 1
        self.k[i] = 0
        self.done[i] = False
        self.started[i] = True
        self.states[i] = ep.state0
        self.times[i] = 0.0
        self.status[i] = "ok"
        self.reasons[i] = ""
        self.diverged[i] = False
        self.interrupted[i] = False
        self.tau[i] = 0.0

    def references(self) -> NDArray[np.float64]:
        """``(n, 9)``: each environment's reference at its present control instant.

        Returns
        -------
        ndarray, shape (n, 9)
            Rows ``[eta_d, eta_d-dot, eta_d-ddot]``; past its episode's end, the last row.
        """
        return self._refs[self._rows, np.minimum(self.k, self._last)]

    def observe(self) -> NDArray[np.float32]:
        """The observations of every environment now.

        Returns
        -------
        ndarray, shape (n, 12), float32
            As :func:`observe` of the last valid states against :meth:`references`.
        """
        return observe(self.states, self.references())[0]

    def check_actions(self, actions: Any, shape: tuple[int, ...]) -> NDArray[np.float64]:
        """``actions`` as a float array of ``shape``; a wrong shape or NaN is an error.

        Parameters
        ----------
        actions : array_like
            The actions (of the task's ``action_space``).
        shape : tuple of int
            ``(3,)`` (one environment) or ``(n, 3)``.

        Returns
        -------
        ndarray
            ``actions`` as float64 of ``shape`` (not clipped: the actuator saturates them).

        Raises
        ------
        TypeError
            ``actions`` is not real numbers: strings, booleans, complex numbers (whose
            imaginary part would be dropped) or a masked array (whose mask would be).
        ConfigurationError
            A shape other than ``shape``, a value that is not finite (the entry is named), or
            an integer too large for a float.
        """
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

    def forces(self, actions: NDArray[np.float64]) -> NDArray[np.float64]:
        """The forces ``tau`` asked for by checked ``actions`` (:meth:`check_actions`).

        Parameters
        ----------
        actions : (..., 3)
            Actions of the task's ``action_space``.

        Returns
        -------
        ndarray, same shape
            ``clip(actions, -1, 1) * action_scale`` (``"normalized"``), or ``actions``
            themselves (``"force"``).
        """
        if self.scale is None:
            return actions
        return np.asarray(np.clip(actions, -1.0, 1.0) * self.scale)

    def step(
        self, tau: NDArray[np.float64], active: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], Any]:
        """Hold ``tau`` (``(n, 3)``) on the ``active`` environments for one control period.

        Parameters
        ----------
        tau : (n, 3)
            The forces asked for (saturated by the actuator at ``force_limits``).
        active : (n,) bool
            The environments to step; the others keep their state and control instant.

        Returns
        -------
        obs : (n, 12) float32
            Observations after the step (finite; of the last valid state for a vessel that
            diverged).
        reward : (n,)
            ``-(w_p |e_xy|^2 + w_psi e_psi^2 + w_tau sum((tau / tau_max)^2))`` with the
            saturated ``tau`` (finite).
        terminated : (n,) bool
            Active environments that diverged or whose position error passed ``error_bound``.
        truncated : (n,) bool
            Active environments at their trajectory's end (and not terminated).
        state : (n, 6)
            The states ``[x, y, psi, u, v, r]`` after the step (the last valid ones).

        Raises
        ------
        KeyboardInterrupt
            Ctrl-C during the step (the core stops the plants part-way through the period):
            the active environments are done (:attr:`interrupted`) until they are reset.
        """
        try:
            self._core.step(
                np.ascontiguousarray(tau), self.substeps, self.threads, active.tolist(), self.lanes
            )
        except KeyboardInterrupt:
            # Ctrl-C stops the plants part-way through the period: their episodes cannot go on.
            self.done |= active
            self.interrupted |= active
            raise
        self.k[active] += 1
        state = self._core.states()
        times = self._core.times()
        flagged = self._core.diverged()
        # NaN fails the comparison too: a state not finite or past the bound is not valid.
        if flagged.any() or not np.abs(state).max() <= DIVERGENCE_BOUND:
            valid = (np.abs(state) <= DIVERGENCE_BOUND).all(axis=1)
            diverged = active & (flagged | ~valid)
            self._diverged(np.flatnonzero(diverged), state, times)
        else:
            diverged = flagged
        self.states, self.times = state, times
        ref = self.references()
        obs, e = observe(state, ref)
        applied = np.clip(tau, -self.limits, self.limits)
        self.tau[active] = applied[active]
        effort = np.sum((applied / self.limits) ** 2, axis=1)
        w = self.weights
        e2 = e[:, 0] ** 2 + e[:, 1] ** 2
        e_psi = wrap(state[:, 2] - ref[:, 2])
        reward = -(w[0] * e2 + w[1] * e_psi**2 + w[2] * effort)
        terminated = active & (diverged | (np.sqrt(e2) > self.opts.error_bound))
        truncated = active & (self.k >= self._last) & ~terminated
        self.done |= terminated | truncated
        return obs, reward, terminated, truncated, state

    def _diverged(
        self, idx: NDArray[np.intp], state: NDArray[np.float64], times: NDArray[np.float64]
    ) -> None:
        """Put the vessels ``idx`` that diverged back at their last valid state and control
        instant, and record why."""
        for i in idx:
            status, reason = self._core.status(int(i))
            if status == "ok":  # a state the plant let through: say what is wrong with it
                j = int(np.argmin(np.abs(state[i]) <= DIVERGENCE_BOUND))
                reason = _problem(STATE_NAMES[j], float(state[i, j]))
            self.status[i] = "diverged"
            self.reasons[i] = reason
        self.diverged[idx] = True
        state[idx] = self.states[idx]
        times[idx] = self.times[idx]
        self.k[idx] -= 1


#: The names of the state entries, as the core's divergence reasons name them.
STATE_NAMES = ("x", "y", "psi", "u", "v", "r")


def _problem(name: str, v: float) -> str:
    """Why a state entry is not valid, worded as the core's ``divergence::problem``."""
    if not math.isfinite(v):
        return f"{name} became non-finite ({_short(v)})"
    mantissa, exp = f"{abs(v):.3e}".split("e")
    return f"|{name}| = {mantissa}e{int(exp)} exceeded the divergence bound 1e8"


def _action_array(actions: Any, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """``actions`` (not a plain float array) as float64, or the TypeError of
    :meth:`Tracker.check_actions`."""
    if _has_bool(actions):
        raise TypeError(f"action: expected numbers of shape {shape}, got booleans")
    expected = f"action: expected numbers of shape {shape}, got {_describe(actions)}"
    try:
        refuse_lossy("action", actions)
    except TypeError as exc:  # complex or masked (worded by refuse_lossy), or ragged
        if "expected numbers, got" in str(exc):
            raise TypeError(expected) from None
        raise
    try:
        raw = np.asarray(actions)
        if raw.dtype.kind not in "fiuO":
            raise TypeError(f"not numbers: {raw.dtype}")
        return np.asarray(raw, dtype=np.float64)
    except OverflowError:
        raise ConfigurationError(
            "action: a value is too large for a float (over 1.8e308)"
        ) from None
    except (TypeError, ValueError) as exc:
        raise TypeError(expected) from exc


def _has_bool(value: Any) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return True
    if isinstance(value, np.ndarray):
        return value.dtype == np.bool_
    if isinstance(value, (list, tuple)):
        return any(_has_bool(v) for v in value)
    return False

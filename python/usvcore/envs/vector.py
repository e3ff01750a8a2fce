"""The vector environment of ``usvcore/PathTracking-v0``: ``num_envs`` vessels stepped in one
core call per :meth:`PathTrackingVectorEnv.step` (across threads, the interpreter released).

``gymnasium.make_vec("usvcore/PathTracking-v0", num_envs=N,
vectorization_mode="vector_entry_point")`` returns it. Autoreset is Gymnasium 1.x's default,
next-step: the step after an environment terminates or truncates resets it (its action is
ignored) and returns its first observation with reward 0 and both flags false. Environment
``i`` is seeded ``seed + i`` (as ``SyncVectorEnv`` seeds its environments), so it follows the
same trajectory as a scalar ``PathTrackingEnv`` reset with ``seed + i``.

A vessel that diverges ends its episode as in the scalar environment (``terminated``, the
observation and reward of its last valid state, ``infos["status"][i] == "diverged"`` and
``infos["status_reason"][i]`` saying why); the other vessels go on. Observations and rewards are
always finite.

Actions are those of the scalar environment, one row per environment: by default normalised
(``[-1, 1]``, the force ``a * action_scale``), with ``action_space="force"`` the forces
themselves. :meth:`PathTrackingVectorEnv.render` draws ``x`` (north) horizontal and ``y``
(east) vertical, as the figures of :mod:`usvcore.plots`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from .._validate import _describe, positive_int
from ..errors import ConfigurationError, MemoryLimitError
from ._options import EpisodeError, TaskOptions
from ._tracking import Tracker
from .path_tracking import check_seed, episode_options, spaces_of


class PathTrackingVectorEnv(VectorEnv[NDArray[np.float32], NDArray[np.float32], Any]):
    """``num_envs`` path-tracking vessels (options as :class:`PathTrackingEnv`; ``threads``:
    worker threads of the core, default the CPUs available).

    Parameters
    ----------
    num_envs : int
        Number of environments, >= 1 (a Python or numpy integer); as many as fit in the
        memory budget ``max_record_bytes`` (about 16 KB per environment plus its reference:
        a larger ``num_envs`` is refused with :class:`usvcore.MemoryLimitError`).
    threads : int, optional
        Worker threads of the core's step, >= 1; default ``os.cpu_count()``.
    render_mode : None or "rgb_array"
        ``"rgb_array"``: :meth:`render` draws one image per environment.
    **options
        The fields of :class:`usvcore.envs.TaskOptions`, shared by all environments.

    Raises
    ------
    TypeError
        ``num_envs`` or ``threads`` not an integer (a bool included), an unknown option, or
        a value :class:`usvcore.envs.TaskOptions` refuses as a TypeError.
    ConfigurationError
        ``num_envs`` or ``threads`` < 1 (or over ``2**63 - 1``), an option
        :class:`usvcore.envs.TaskOptions` refuses, or a ``control_period`` that is not a
        multiple of ``dt``.
    MemoryLimitError
        ``num_envs`` environments, or one environment's reference, would not fit in
        ``max_record_bytes`` (the message says what would); checked before anything is
        allocated.
    ValueError
        A ``render_mode`` other than None or ``"rgb_array"``.
    """

    metadata: dict[str, Any] = {
        "render_modes": ["rgb_array"],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int,
        threads: int | None = None,
        render_mode: str | None = None,
        **options: Any,
    ) -> None:
        if isinstance(num_envs, (bool, np.bool_)) or not isinstance(num_envs, (int, np.integer)):
            raise TypeError(f"num_envs: expected an integer, got {_describe(num_envs)}")
        if num_envs < 1:
            raise ConfigurationError(f"num_envs: must be >= 1, got {num_envs}")
        self.num_envs = positive_int("num_envs", num_envs)
        if threads is not None:
            threads = positive_int("threads", threads)
        if render_mode is not None and not (
            isinstance(render_mode, str) and render_mode == "rgb_array"
        ):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.options = TaskOptions(**options)
        self.render_mode = render_mode
        try:
            # The budget is checked first (Tracker), before the spaces' arrays are made.
            self._task = Tracker(
                self.num_envs, self.options, threads=threads, render=render_mode is not None
            )
            self.single_action_space, self.single_observation_space = spaces_of(self.options)
            self.action_space = batch_space(self.single_action_space, self.num_envs)
            self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        except MemoryError:
            raise MemoryLimitError(
                f"num_envs: could not allocate {self.num_envs} environments (the budget "
                f"max_record_bytes = {self.options.max_record_bytes} allowed them); use fewer "
                "or lower max_record_bytes"
            ) from None
        # With render_mode: the states after every step, and where each episode starts.
        self._history: list[NDArray[np.float64]] = []
        self._start = np.zeros(self.num_envs, dtype=np.int64)
        self._rngs: list[np.random.Generator] = [
            seeding.np_random(None)[0] for _ in range(self.num_envs)
        ]
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Reset all environments (or those of ``options["reset_mask"]``); ``seed`` an int
        (environment ``i`` gets ``seed + i``) or one seed per environment.

        Every argument is checked before any environment is reset: a refused call changes
        nothing.

        Parameters
        ----------
        seed : int, list of (int or None), optional
            Reseeds; an environment without a seed keeps its generator (a fresh one on its
            first reset). Integers >= 0, Python or numpy; a list, tuple or 1-d array of
            ``num_envs`` of them.
        options : dict, optional
            ``reset_mask`` (``(num_envs,)`` bool: the environments to reset) and the episode
            options ``trajectory``, ``disturbance``, ``initial_offset``.

        Returns
        -------
        observations : (num_envs, 12) float32
        infos : dict
            ``t``, ``state``, ``tau``, ``status`` and ``status_reason`` of every environment
            (with Gymnasium's ``_t``, ``_state``, ... masks).

        Raises
        ------
        ConfigurationError
            A negative seed, a seed list of the wrong length, a ``reset_mask`` of the wrong
            shape, an unknown option, or a value :class:`usvcore.envs.TaskOptions` refuses.
        TypeError
            A seed that is not an integer, None or a sequence of them, ``options`` not a
            dict, a ``reset_mask`` that is not booleans, or an option value
            :class:`usvcore.envs.TaskOptions` refuses as a TypeError.
        MemoryLimitError
            A ``trajectory`` option whose references would not fit in ``max_record_bytes``.
        """
        n = self.num_envs
        seeds = self._seeds(seed)
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(f"options: expected a dict or None, got {_describe(options)}")
        opts = dict(options or {})
        mask = _reset_mask(opts.pop("reset_mask", None), n)
        self._task.set_options(episode_options(self.options, opts))
        try:
            for i in np.flatnonzero(mask):
                if seeds[i] is not None or not self._task.started[i]:
                    self._rngs[i] = seeding.np_random(seeds[i])[0]
                self._task.reset(int(i), self._rngs[i])
        finally:
            self._task.opts = self.options
        self._autoreset[mask] = False
        self._record(mask)
        return self._task.observe(), self._infos()

    def _seeds(self, seed: Any) -> list[int | None]:
        """One checked seed (or None) per environment from ``reset``'s ``seed``."""
        n = self.num_envs
        if seed is None:
            return [None] * n
        if isinstance(seed, (bool, np.bool_, int, np.integer)):
            first = check_seed("seed", seed)
            assert first is not None
            return [first + i for i in range(n)]
        if not isinstance(seed, (list, tuple, np.ndarray)) or np.ndim(seed) != 1:
            raise TypeError(
                f"seed: expected an integer >= 0, None or a sequence of {n} of them, got "
                f"{_describe(seed)}"
            )
        if len(seed) != n:
            raise ConfigurationError(f"seed: expected {n} seeds, got {len(seed)}")
        return [check_seed(f"seed[{i}]", s) for i, s in enumerate(seed)]

    def _record(self, started: NDArray[np.bool_]) -> None:
        """Keep the states for :meth:`render` (episodes in ``started`` begin now)."""
        if self.render_mode is None:
            return
        self._history.append(self._task.states.copy())
        self._start[started] = len(self._history) - 1
        drop = int(self._start.min())
        if drop:
            del self._history[:drop]
            self._start -= drop

    def render(self) -> tuple[NDArray[np.uint8], ...] | None:
        """One image per environment (``render_mode="rgb_array"``): its path, its track since
        its episode began and the vessel.

        Returns
        -------
        tuple of ndarray of uint8, or None
            ``num_envs`` RGB images ``(height, width, 3)``; None without ``render_mode``.
        """
        if self.render_mode is None:
            return None
        from ._render import draw

        refs = self._task.references()
        frames = []
        for i, ep in enumerate(self._task.episodes):
            track = np.array([h[i] for h in self._history[self._start[i] :]])
            frames.append(draw(None if ep is None else ep.reference, track, refs[i]))
        return tuple(frames)

    def _infos(self) -> dict[str, Any]:
        task = self._task
        every = np.ones(self.num_envs, dtype=bool)
        return {
            "t": task.times.copy(),
            "_t": every,
            "state": task.states.copy(),
            "_state": every,
            "tau": task.tau.copy(),
            "_tau": every,
            "status": task.status.copy(),
            "_status": every,
            "status_reason": task.reasons.copy(),
            "_status_reason": task.diverged.copy(),
        }

    def step(
        self, actions: NDArray[np.float32]
    ) -> tuple[
        NDArray[np.float32],
        NDArray[np.float64],
        NDArray[np.bool_],
        NDArray[np.bool_],
        dict[str, Any],
    ]:
        """Hold row ``i`` of ``actions`` on environment ``i`` for one control period, with
        next-step autoreset (module docstring).

        Parameters
        ----------
        actions : (num_envs, 3)
            Normalised actions in ``[-1, 1]`` (clipped; the forces ``a * action_scale``) or,
            with ``action_space="force"``, forces ``[X, Y, N]``; the actuator saturates the
            forces at ``force_limits``.

        Returns
        -------
        observations : (num_envs, 12) float32
        rewards : (num_envs,)
            0 for the environments reset by this step.
        terminations, truncations : (num_envs,) bool
        infos : dict
            ``t``, ``state``, ``tau`` (the force held, saturated), ``status`` and
            ``status_reason`` of every environment (a vessel that diverged: ``terminated``,
            ``status`` ``"diverged"``, and the observation, reward, ``t`` and ``state`` of its
            last valid state).

        Raises
        ------
        EpisodeError
            ``step`` before every environment was reset once.
        KeyboardInterrupt
            Ctrl-C during the step: the plants stepped stopped part-way through the control
            period, so the next step resets them (as after their episodes' end).
        ConfigurationError
            ``actions`` not of shape ``(num_envs, 3)``, not finite, or an integer too large
            for a float.
        TypeError
            ``actions`` is not real numbers (strings, booleans, complex numbers, a masked
            array).
        """
        if not np.all(self._task.started):
            raise EpisodeError("step: call reset() before the first step()")
        tau = self._task.forces(self._task.check_actions(actions, (self.num_envs, 3)))
        again = self._autoreset.copy()
        for i in np.flatnonzero(again):
            self._task.reset(int(i), self._rngs[i])
        try:
            obs, reward, terminated, truncated, _ = self._task.step(tau, ~again)
        except KeyboardInterrupt:
            # The stepped plants stopped part-way through the period: the next step resets them.
            self._autoreset = ~again
            self._record(again)
            raise
        reward[again] = 0.0
        terminated[again] = False
        truncated[again] = False
        self._autoreset = terminated | truncated
        self._record(again)
        return obs, reward, terminated, truncated, self._infos()


def _reset_mask(value: Any, n: int) -> NDArray[np.bool_]:
    """``options["reset_mask"]``: ``(n,)`` booleans (default all)."""
    if value is None:
        return np.ones(n, dtype=bool)
    if isinstance(value, np.ndarray):
        ok = value.dtype == np.bool_
    elif isinstance(value, (list, tuple)):
        ok = all(isinstance(v, (bool, np.bool_)) for v in value)
    else:
        ok = False
    if not ok:
        raise TypeError(f"options['reset_mask']: expected ({n},) booleans, got {_describe(value)}")
    mask = np.asarray(value, dtype=bool)
    if mask.shape != (n,):
        raise ConfigurationError(f"options['reset_mask']: expected shape ({n},), got {mask.shape}")
    return mask

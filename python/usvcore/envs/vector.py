"""The vector environment of ``usvcore/PathTracking-v0``: ``num_envs`` vessels stepped in one
core call per :meth:`PathTrackingVectorEnv.step` (across threads, the interpreter released).

``gymnasium.make_vec("usvcore/PathTracking-v0", num_envs=N,
vectorization_mode="vector_entry_point")`` returns it. Autoreset is Gymnasium 1.x's default,
next-step: the step after an environment terminates or truncates resets it (its action is
ignored) and returns its first observation with reward 0 and both flags false. Environment
``i`` is seeded ``seed + i`` (as ``SyncVectorEnv`` seeds its environments), so it follows the
same trajectory as a scalar ``PathTrackingEnv`` reset with ``seed + i``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from ..errors import ConfigurationError
from ._tracking import EpisodeError, TaskOptions, Tracker
from .path_tracking import episode_options, spaces_of


class PathTrackingVectorEnv(VectorEnv[NDArray[np.float32], NDArray[np.float32], Any]):
    """``num_envs`` path-tracking vessels (options as :class:`PathTrackingEnv`; ``threads``:
    worker threads of the core, default the CPUs available).

    Parameters
    ----------
    num_envs : int
        Number of environments, >= 1.
    threads : int, optional
        Worker threads of the core's step; default ``os.cpu_count()``.
    render_mode : None or "rgb_array"
        ``"rgb_array"``: :meth:`render` draws one image per environment.
    **options
        The fields of :class:`usvcore.envs.TaskOptions`, shared by all environments.

    Raises
    ------
    TypeError
        ``num_envs`` not an integer, or an unknown option.
    ConfigurationError
        ``num_envs`` < 1, an option :class:`usvcore.envs.TaskOptions` refuses, or a
        ``control_period`` that is not a multiple of ``dt``.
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
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise TypeError(f"num_envs: expected an integer, got {num_envs!r}")
        if num_envs < 1:
            raise ConfigurationError(f"num_envs: must be >= 1, got {num_envs}")
        if render_mode is not None and render_mode != "rgb_array":
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.num_envs = int(num_envs)
        self.options = TaskOptions(**options)
        self.single_action_space, self.single_observation_space = spaces_of(self.options)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.render_mode = render_mode
        self._task = Tracker(self.num_envs, self.options, threads=threads)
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

        Parameters
        ----------
        seed : int, list of (int or None), optional
            Reseeds; an environment without a seed keeps its generator (a fresh one on its
            first reset).
        options : dict, optional
            ``reset_mask`` (``(num_envs,)`` bool: the environments to reset) and the episode
            options ``trajectory``, ``disturbance``, ``initial_offset``.

        Returns
        -------
        observations : (num_envs, 12) float32
        infos : dict
            ``t`` and ``state`` of every environment (with Gymnasium's ``_t``, ``_state``
            masks).

        Raises
        ------
        ConfigurationError
            A seed list of the wrong length, a ``reset_mask`` of the wrong shape, an unknown
            option, or a value :class:`usvcore.envs.TaskOptions` refuses.
        """
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ConfigurationError(f"seed: expected {n} seeds, got {len(seeds)}")
        opts = dict(options or {})
        mask = np.asarray(opts.pop("reset_mask", np.ones(n, dtype=bool)), dtype=bool)
        if mask.shape != (n,):
            raise ConfigurationError(f"options['reset_mask']: expected shape ({n},)")
        self._task.opts = episode_options(self.options, opts)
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

    def _record(self, started: NDArray[np.bool_]) -> None:
        """Keep the states for :meth:`render` (episodes in ``started`` begin now)."""
        if self.render_mode is None:
            return
        self._history.append(self._task._core.states())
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
        n = self.num_envs
        every = np.ones(n, dtype=bool)
        return {
            "t": self._task._core.times(),
            "_t": every,
            "state": self._task._core.states(),
            "_state": every,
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
            Forces ``[X, Y, N]``; values beyond ``force_limits`` are saturated.

        Returns
        -------
        observations : (num_envs, 12) float32
        rewards : (num_envs,)
            0 for the environments reset by this step.
        terminations, truncations : (num_envs,) bool
        infos : dict
            ``t`` and ``state`` of every environment.

        Raises
        ------
        EpisodeError
            ``step`` before every environment was reset once.
        ConfigurationError
            ``actions`` not of shape ``(num_envs, 3)`` or not finite.
        TypeError
            ``actions`` is not numbers.
        """
        if not np.all(self._task.started):
            raise EpisodeError("step: call reset() before the first step()")
        tau = self._task.check_actions(actions, (self.num_envs, 3))
        again = self._autoreset.copy()
        for i in np.flatnonzero(again):
            self._task.reset(int(i), self._rngs[i])
        obs, reward, terminated, truncated, _ = self._task.step(tau, ~again)
        reward[again] = 0.0
        terminated[again] = False
        truncated[again] = False
        self._autoreset = terminated | truncated
        self._record(again)
        return obs, reward, terminated, truncated, self._infos()

"""The vector environment of ``usvcore/PathFollowing-v0``: ``num_envs`` vessels stepped in one
core call per :meth:`PathFollowingVectorEnv.step` (across threads, the interpreter released)
and their paths located in one more.

``gymnasium.make_vec("usvcore/PathFollowing-v0", num_envs=N,
vectorization_mode="vector_entry_point")`` returns it. Autoreset is Gymnasium 1.x's default,
next-step: the step after an environment terminates or truncates resets it (its action is
ignored) and returns its first observation with reward 0 and both flags false. Environment
``i`` is seeded ``seed + i`` (as ``SyncVectorEnv`` seeds its environments), so it follows the
same episode as a scalar ``PathFollowingEnv`` reset with ``seed + i``.

Actions are those of the scalar environment, one row per environment: ``[a_T, a_delta]`` in
``[-1, 1]`` (the normalised default of ``PathTracking-v0`` too). :meth:`PathFollowingVectorEnv.
render` draws ``x`` (north) horizontal and ``y`` (east) vertical, as the figures of
:mod:`usvcore.plots`.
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
from ..errors import ConfigurationError
from ._following import ACTION_SIZE, Follower, FollowingOptions, path_options
from ._options import EpisodeError
from .path_following import draw_one, following_spaces
from .path_tracking import check_seed
from .vector import _reset_mask


class PathFollowingVectorEnv(VectorEnv[NDArray[np.float32], NDArray[np.float32], Any]):
    """``num_envs`` path-following vessels (options as :class:`PathFollowingEnv`; ``threads``:
    worker threads of the core, default the CPUs available).

    Parameters
    ----------
    num_envs : int
        Number of environments, >= 1.
    threads : int, optional
        Worker threads of the core's step, >= 1; default ``os.cpu_count()``.
    render_mode : None or "rgb_array"
        ``"rgb_array"``: :meth:`render` draws one image per environment.
    **options
        The fields of :class:`usvcore.envs.FollowingOptions`, shared by all environments.

    Raises
    ------
    TypeError
        ``num_envs`` or ``threads`` not an integer, an unknown option, or a value refused as
        a TypeError.
    ConfigurationError
        ``num_envs`` or ``threads`` < 1, an option :class:`FollowingOptions` refuses, or a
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
        self.options = FollowingOptions(**options)
        self.render_mode = render_mode
        self._task = Follower(self.num_envs, self.options, threads=threads)
        self.single_action_space, self.single_observation_space = following_spaces()
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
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

        Every argument is checked before any environment is reset.

        Parameters
        ----------
        seed : int, list of (int or None), optional
            Reseeds; an environment without a seed keeps its generator.
        options : dict, optional
            ``reset_mask`` (``(num_envs,)`` bool) and the episode options ``path``,
            ``current``, ``initial_offset``.

        Returns
        -------
        observations : (num_envs, 12) float32
        infos : dict
            ``t``, ``state``, ``leg``, ``e``, ``s_total``, ``status`` and ``status_reason`` of
            every environment (with Gymnasium's ``_t``, ``_state``, ... masks).

        Raises
        ------
        ConfigurationError, TypeError
            As :meth:`usvcore.envs.PathTrackingVectorEnv.reset`.
        """
        n = self.num_envs
        seeds = self._seeds(seed)
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(f"options: expected a dict or None, got {_describe(options)}")
        opts = dict(options or {})
        mask = _reset_mask(opts.pop("reset_mask", None), n)
        self._task.set_options(path_options(self.options, opts))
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
        its episode began, its closest point and the vessel; None without ``render_mode``."""
        if self.render_mode is None:
            return None
        from ._render import draw

        frames = []
        for i in range(self.num_envs):
            track = np.array([h[i] for h in self._history[self._start[i] :]])
            frames.append(draw_one(self._task, i, track, draw))
        return tuple(frames)

    def _infos(self) -> dict[str, Any]:
        task = self._task
        every = np.ones(self.num_envs, dtype=bool)
        task.refresh()
        geo = task.geometry
        return {
            "t": task.times.copy(),
            "_t": every,
            "state": task.states.copy(),
            "_state": every,
            "leg": geo["leg"].copy(),
            "_leg": every,
            "e": geo["e"].copy(),
            "_e": every,
            "s_total": geo["s_total"].copy(),
            "_s_total": every,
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
        """Hold row ``i`` of ``actions`` (``(num_envs, 2)``, ``[a_T, a_delta]``) on environment
        ``i`` for one control period, with next-step autoreset (module docstring).

        Raises
        ------
        EpisodeError
            ``step`` before every environment was reset once.
        ConfigurationError
            ``actions`` not of shape ``(num_envs, 2)`` or not finite.
        TypeError
            ``actions`` is not real numbers.
        """
        task = self._task
        if not np.all(task.started):
            raise EpisodeError("step: call reset() before the first step()")
        a = task.check_actions(actions, (self.num_envs, ACTION_SIZE))
        again = self._autoreset.copy()
        for i in np.flatnonzero(again):
            task.reset(int(i), self._rngs[i])
        try:
            obs, reward, terminated, truncated = task.step(a, ~again)
        except KeyboardInterrupt:
            self._autoreset = ~again
            self._record(again)
            raise
        self._autoreset = terminated | truncated
        self._record(again)
        return obs, reward, terminated, truncated, self._infos()

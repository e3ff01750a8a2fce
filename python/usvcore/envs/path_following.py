"""``usvcore/PathFollowing-v0``: one underactuated vessel following a path with its water-jet,
a Gymnasium 1.x environment.

The task (action, observation, reward, termination, options) is documented in
the API reference's Gymnasium page and :class:`usvcore.envs.FollowingOptions`. An action is
``[a_T, a_delta]`` in ``[-1, 1]^2`` (float32): the jet's thrust and nozzle angle scaled to
their ranges, held for the control period; the force on the plant is (7).
``info``: ``t`` (s), ``state`` ``[eta, nu]``, ``leg``, ``e`` (m), ``s_total`` (m), ``thrust``
(N) and ``delta`` (rad) of the last step, ``tau`` (its force (7)), ``time_limit`` (s),
``status`` (``"ok"``, ``"finished"``, ``"left_corridor"`` or ``"diverged"``) and, once the
vessel diverged, ``status_reason``.

``render_mode="rgb_array"`` draws the plane as the figures of :mod:`usvcore.plots` and
``PathTracking-v0`` do: ``x`` (north) horizontal, ``y`` (east) vertical, equal scale (NED
headings are clockwise from north, so a turn to starboard draws counterclockwise).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from ._following import ACTION_SIZE, OBS_SIZE, Follower, FollowingOptions, path_options
from ._options import FLOAT32_MAX, EpisodeError
from .path_tracking import check_seed


def following_spaces() -> tuple[spaces.Box, spaces.Box]:
    """The action space (``(2,)`` float32 in ``[-1, 1]``) and the observation space (``(12,)``
    float32, any finite value) of one environment."""
    action = spaces.Box(-1.0, 1.0, shape=(ACTION_SIZE,), dtype=np.float32)
    observation = spaces.Box(-FLOAT32_MAX, FLOAT32_MAX, shape=(OBS_SIZE,), dtype=np.float32)
    return action, observation


def path_points(path: Any) -> NDArray[np.float64]:
    """``(m, 2)`` points ``[x, y]`` along a path, to draw it."""
    return np.asarray(path.points(), dtype=np.float64)


def info_of(task: Follower, i: int) -> dict[str, Any]:
    """``info`` of environment ``i`` (the scalar environment's)."""
    task.refresh()
    geo = task.geometry
    info: dict[str, Any] = {
        "t": float(task.times[i]),
        "state": task.states[i].copy(),
        "leg": int(geo["leg"][i]),
        "e": float(geo["e"][i]),
        "s_total": float(geo["s_total"][i]),
        "thrust": float(task.jet[i, 0]),
        "delta": float(task.jet[i, 1]),
        "tau": task.tau[i].copy(),
        "time_limit": float(task.limits[i]),
        "status": task.status[i],
    }
    if task.reasons[i]:
        info["status_reason"] = task.reasons[i]
    return info


class PathFollowingEnv(gym.Env[NDArray[Any], NDArray[Any]]):
    """One vessel following a random or given path with its water-jet (see the module docs).

    Parameters
    ----------
    render_mode : None or "rgb_array"
        ``"rgb_array"`` draws the path, the vessel's track, its closest point and the vessel
        (``x`` horizontal, ``y`` vertical).
    **options
        The fields of :class:`usvcore.envs.FollowingOptions` (``path``, ``jet``, ``current``,
        ``control_period``, ``dt``, ``reward_weights``, ``corridor``, ...).

    Raises
    ------
    ValueError
        A ``render_mode`` other than None or ``"rgb_array"``.
    ConfigurationError
        An option :class:`usvcore.envs.FollowingOptions` refuses, or a ``control_period``
        that is not a multiple of ``dt``.
    TypeError
        An unknown option, or a value refused as a TypeError.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and not (
            isinstance(render_mode, str) and render_mode in self.metadata["render_modes"]
        ):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.options = FollowingOptions(**options)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.options.control_period}
        self.action_space, self.observation_space = following_spaces()
        self._task = Follower(1, self.options, threads=1)
        self._track: list[NDArray[np.float64]] = []

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[Any], dict[str, Any]]:
        """Start a new episode drawn from the environment's generator.

        Parameters
        ----------
        seed : int, optional
            Reseed the generator (Gymnasium's rule: only when given, or on the first reset).
        options : dict, optional
            ``path``, ``current`` and/or ``initial_offset`` for this episode only.

        Returns
        -------
        observation : (12,) float32
        info : dict
            See the module docs.

        Raises
        ------
        ConfigurationError
            A negative seed, an unknown option, or a value :class:`FollowingOptions` refuses.
        TypeError
            A seed that is not an integer, ``options`` not a dict, or a value refused as a
            TypeError.
        """
        seed = check_seed("seed", seed)
        self._task.set_options(path_options(self.options, options))
        try:
            super().reset(seed=seed)
            self._task.reset(0, self.np_random)
        finally:
            self._task.opts = self.options
        self._track = [self._task.states[0].copy()]
        return self._task.observe()[0], info_of(self._task, 0)

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Hold the jet's ``action`` for one control period.

        Parameters
        ----------
        action : (2,)
            ``[a_T, a_delta]``; values outside ``[-1, 1]`` are clipped.

        Returns
        -------
        observation : (12,) float32
        reward : float
        terminated : bool
            The path is finished, the vessel left the corridor, or it diverged.
        truncated : bool
            ``t >= time_limit``.
        info : dict

        Raises
        ------
        EpisodeError
            ``step`` before ``reset``, after the episode ended, or after an interrupted step.
        ConfigurationError
            ``action`` not of shape (2,) or not finite.
        TypeError
            ``action`` is not real numbers.
        """
        task = self._task
        if not task.started[0]:
            raise EpisodeError("step: call reset() before the first step()")
        if task.interrupted[0]:
            raise EpisodeError(
                "step: the last step was interrupted (KeyboardInterrupt) part-way through its "
                "control period; call reset() before stepping again"
            )
        if task.done[0]:
            raise EpisodeError(
                "step: the episode has ended (terminated or truncated); call reset() before "
                "stepping again"
            )
        a = task.check_actions(action, (ACTION_SIZE,))
        obs, reward, terminated, truncated = task.step(a[None, :], np.ones(1, dtype=bool))
        self._track.append(task.states[0].copy())
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), info_of(task, 0)

    def render(self) -> NDArray[np.uint8] | None:
        """The path, the vessel's track this episode, its closest point and the vessel.

        Returns
        -------
        ndarray of uint8, shape (height, width, 3), or None
            None (with a warning) without ``render_mode="rgb_array"``.
        """
        if self.render_mode is None:
            gym.logger.warn("render: the environment was made without render_mode='rgb_array'")
            return None
        from ._render import draw

        return draw_one(self._task, 0, np.asarray(self._track), draw)


def draw_one(task: Follower, i: int, track: NDArray[np.float64], draw: Any) -> NDArray[np.uint8]:
    """Environment ``i``'s image: its path, ``track`` and the path's closest point now."""
    task.refresh()
    ep = task.episodes[i]
    points = None if ep is None else path_points(ep.path)
    geo = task.geometry
    e, pi_p = float(geo["e"][i]), float(geo["pi_p"][i])
    x, y = task.states[i, 0], task.states[i, 1]
    closest = np.array([x + e * np.sin(pi_p), y - e * np.cos(pi_p)])
    return np.asarray(draw(points, track, closest))

"""``usvcore/PathTracking-v0``: one vessel tracking a path, a Gymnasium 1.x environment.

The task (observation, reward, options) is documented in the API reference's Gymnasium page. An
action asks for the body-frame force ``tau = [X, Y, N]``, held for the control period. By
default it is normalised: ``a`` in ``[-1, 1]^3`` (a float32 Box; values outside are clipped)
and ``tau = a * action_scale``, the scale per degree of freedom in N, N, N m, by default the
actuator's ``force_limits`` (``(200, 200, 150)``: an action of ``[1, 0, -0.5]`` asks for
``[200, 0, -75]``). With ``action_space="force"`` an action is the force itself (a Box within
``+-force_limits``). Either way the actuator saturates the force at ``force_limits``.
``terminated``: the vessel diverged or its position error passed ``error_bound``;
``truncated``: the trajectory's end. ``info``: ``t`` (s), ``state`` ``[eta, nu]``,
``reference`` (``[eta_d, eta_d-dot, eta_d-ddot]`` at ``t``), ``tau`` (the force held over the
last step, saturated; zero after a reset), ``status`` (``"ok"`` or ``"diverged"``) and, once
the vessel diverged, ``status_reason`` (e.g. ``|x| = 2.437e21 exceeded the divergence bound
1e8``).

``render_mode="rgb_array"`` draws the plane as the figures of :mod:`usvcore.plots` do:
``x`` (north) horizontal, ``y`` (east) vertical, equal scale (NED headings are clockwise from
north, so a turn to starboard draws counterclockwise).

Observations and rewards are always finite: the options that could make them overflow (float32
for the observation, float64 for the reward) are refused by :class:`TaskOptions`, and a vessel
that diverges (its state not finite or beyond the divergence bound 1e8) ends its episode
(``terminated``) with the observation, reward, ``t`` and ``state`` of its last valid state.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from .._validate import _describe
from ..errors import ConfigurationError
from ._options import OBS_SIZE, EpisodeError, TaskOptions, with_episode_options
from ._tracking import Tracker


def check_seed(name: str, seed: Any) -> int | None:
    """``seed`` as an int >= 0 (a Python or numpy integer) or None, as Gymnasium seeds.

    Parameters
    ----------
    name : str
        The parameter (in the messages).
    seed : int or None
        The seed.

    Returns
    -------
    int or None

    Raises
    ------
    TypeError
        Not an integer or None (a bool included).
    ConfigurationError
        A negative integer.
    """
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"{name}: expected an integer >= 0 or None, got {_describe(seed)}")
    if seed < 0:
        raise ConfigurationError(f"{name}: must be >= 0, got {seed}")
    return int(seed)


def spaces_of(opts: TaskOptions) -> tuple[spaces.Box, spaces.Box]:
    """The action and observation spaces of one environment.

    Parameters
    ----------
    opts : TaskOptions
        ``action_space`` (and, with ``"force"``, ``force_limits``) bounds the action space.

    Returns
    -------
    action : gymnasium.spaces.Box
        ``(3,)`` float32 in ``[-1, 1]`` (``action_space="normalized"``) or within
        ``+-force_limits`` (``"force"``).
    observation : gymnasium.spaces.Box
        ``(12,)`` float32, any finite value.
    """
    if opts.action_space == "force":
        lim = np.asarray(opts.force_limits, dtype=np.float32)
        action = spaces.Box(-lim, lim, shape=(3,), dtype=np.float32)
    else:
        action = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
    # Any finite float32 (the states are finite: a plant past its divergence bound stops).
    big = np.finfo(np.float32).max
    observation = spaces.Box(-big, big, shape=(OBS_SIZE,), dtype=np.float32)
    return action, observation


EPISODE_OPTIONS = ("trajectory", "disturbance", "initial_offset")


def episode_options(opts: TaskOptions, options: dict[str, Any] | None) -> TaskOptions:
    """``opts`` with the reset ``options`` (``trajectory``, ``disturbance``,
    ``initial_offset``) for one episode.

    Parameters
    ----------
    opts : TaskOptions
        The environment's options.
    options : dict or None
        The ``options`` of ``reset``: any of :data:`EPISODE_OPTIONS`.

    Returns
    -------
    TaskOptions
        ``opts`` itself when ``options`` is empty or None, else a checked copy.

    Raises
    ------
    TypeError
        ``options`` is not a dict, or a value :class:`TaskOptions` refuses as a TypeError.
    ConfigurationError
        An option other than :data:`EPISODE_OPTIONS`, or a value :class:`TaskOptions`
        refuses.
    """
    return with_episode_options(opts, options, EPISODE_OPTIONS)


class PathTrackingEnv(gym.Env[NDArray[Any], NDArray[Any]]):
    """One vessel tracking SET1, SET2 or a random path (see the module docs).

    Parameters
    ----------
    render_mode : None or "rgb_array"
        ``"rgb_array"`` draws the path, the vessel's track and the vessel (``x`` horizontal,
        ``y`` vertical).
    **options
        The fields of :class:`usvcore.envs.TaskOptions` (``trajectory``, ``disturbance``,
        ``control_period``, ``dt``, ``force_limits``, ``reward_weights``, ``action_space``,
        ``action_scale``, ...).

    Raises
    ------
    ValueError
        A ``render_mode`` other than None or ``"rgb_array"``.
    ConfigurationError
        An option :class:`usvcore.envs.TaskOptions` refuses, or a ``control_period`` that is
        not a multiple of ``dt``.
    MemoryLimitError
        The episode's reference could not fit in ``max_record_bytes`` (at its longest, for a
        random path: see :class:`usvcore.envs.TaskOptions`).
    TypeError
        An unknown option, or a value :class:`usvcore.envs.TaskOptions` refuses as a
        TypeError.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and not (
            isinstance(render_mode, str) and render_mode in self.metadata["render_modes"]
        ):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.options = TaskOptions(**options)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.options.control_period}
        self.action_space, self.observation_space = spaces_of(self.options)
        self._task = Tracker(1, self.options, threads=1, render=render_mode is not None)
        self._track: list[NDArray[np.float64]] = []

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[Any], dict[str, Any]]:
        """Start a new episode drawn from the environment's generator.

        Parameters
        ----------
        seed : int, optional
            Reseed the generator (Gymnasium's rule: only when given, or on the first reset);
            an integer >= 0 (Python or numpy).
        options : dict, optional
            ``trajectory``, ``disturbance`` and/or ``initial_offset`` for this episode only.

        Returns
        -------
        observation : (12,) float32
            The first observation.
        info : dict
            ``t`` (s), ``state`` ``[eta, nu]``, ``reference`` at ``t``, ``tau`` (zero) and
            ``status``.

        Raises
        ------
        ConfigurationError
            A negative seed, an unknown option, or a value :class:`usvcore.envs.TaskOptions`
            refuses.
        TypeError
            A seed that is not an integer, ``options`` not a dict, or an option value
            :class:`usvcore.envs.TaskOptions` refuses as a TypeError.
        MemoryLimitError
            A ``trajectory`` option whose reference would not fit in ``max_record_bytes``.
        """
        seed = check_seed("seed", seed)
        self._task.set_options(episode_options(self.options, options))
        try:
            super().reset(seed=seed)
            self._task.reset(0, self.np_random)
        finally:
            self._task.opts = self.options
        obs = self._task.observe()[0]
        self._track = [self._task.states[0].copy()]
        return obs, self._info()

    def _info(self) -> dict[str, Any]:
        task = self._task
        info = {
            "t": float(task.times[0]),
            "state": task.states[0].copy(),
            "reference": task.references()[0],
            "tau": task.tau[0].copy(),
            "status": task.status[0],
        }
        if task.reasons[0]:
            info["status_reason"] = task.reasons[0]
        return info

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Hold the force ``action`` asks for over one control period.

        Parameters
        ----------
        action : (3,)
            ``a`` in ``[-1, 1]`` (clipped), the force ``a * action_scale``; with
            ``action_space="force"``, ``[X (N), Y (N), N (N m)]``. The actuator saturates the
            force at ``force_limits``.

        Returns
        -------
        observation : (12,) float32
        reward : float
            See the task in the API reference's Gymnasium page.
        terminated : bool
            The vessel diverged (``info["status"] == "diverged"``, and
            ``info["status_reason"]`` says why; the observation, reward and ``info`` are then
            those of its last valid state) or its position error passed ``error_bound``.
        truncated : bool
            The trajectory's end.
        info : dict
            ``t``, ``state``, ``reference``, ``tau`` (the force held, saturated), ``status``
            and, after a divergence, ``status_reason``.

        Raises
        ------
        EpisodeError
            ``step`` before ``reset``, after the episode ended, or after a step that was
            interrupted.
        KeyboardInterrupt
            Ctrl-C during the step: the plant stopped part-way through the control period,
            so the episode has ended (reset it).
        ConfigurationError
            ``action`` not of shape (3,), not finite, or an integer too large for a float.
        TypeError
            ``action`` is not real numbers (strings, booleans, complex numbers, a masked
            array).
        """
        if not self._task.started[0]:
            raise EpisodeError("step: call reset() before the first step()")
        if self._task.interrupted[0]:
            raise EpisodeError(
                "step: the last step was interrupted (KeyboardInterrupt) part-way through its "
                "control period; call reset() before stepping again"
            )
        if self._task.done[0]:
            raise EpisodeError(
                "step: the episode has ended (terminated or truncated); call reset() before "
                "stepping again"
            )
        tau = self._task.forces(self._task.check_actions(action, (3,)))
        obs, reward, terminated, truncated, state = self._task.step(
            tau[None, :], np.ones(1, dtype=bool)
        )
        self._track.append(state[0].copy())
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), self._info()

    def render(self) -> NDArray[np.uint8] | None:
        """The path, the vessel's track this episode and the vessel, as an image.

        Returns
        -------
        ndarray of uint8, shape (height, width, 3), or None
            The RGB image; None (with a warning) without ``render_mode="rgb_array"``.
        """
        if self.render_mode is None:
            gym.logger.warn("render: the environment was made without render_mode='rgb_array'")
            return None
        from ._render import draw

        ep = self._task.episodes[0]
        ref = None if ep is None else ep.reference
        return draw(ref, np.asarray(self._track), self._task.references()[0])

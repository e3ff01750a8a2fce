"""The options of ``usvcore/PathFollowing-v0`` (:class:`FollowingOptions`), checked, and what an
episode's options change (:func:`path_options`); the task itself is in :mod:`._following`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import _describe, positive_int, real_array
from ..actuators import WaterJet
from ..environment import Current
from ..errors import ConfigurationError
from ..path_following import SegmentPath, WaypointPath
from ..vessel import Vessel, get_vessel
from ._options import _short, with_episode_options

OBS_SIZE = 12
ACTION_SIZE = 2
#: The largest reward weight: with it the reward of any state within the divergence bound is
#: finite (``w (1e8 + 1e8)^2`` and ``w 2e8`` stay far below 1.8e308).
REWARD_WEIGHT_MAX = 1e100
#: The largest half-width of ``initial_offset`` (as PathTracking-v0's: the initial pose stays
#: within the divergence bound 1e8).
MAX_INITIAL_OFFSET = 1e7
#: The statuses of an environment in ``info["status"]``.
STATUSES = ("ok", "finished", "left_corridor", "diverged")
EPISODE_OPTIONS = ("path", "current", "initial_offset")


def _default_jet() -> WaterJet:
    return WaterJet(thrust_max=20.0)


def _pair(name: str, value: Any, lo_min: float, hi_max: float, unit: str) -> tuple[float, float]:
    try:
        arr = real_array(name, value, (2,))
    except ConfigurationError:  # a wrong shape or a value that is not finite
        arr = np.full(2, np.nan)
    lo, hi = (float(v) for v in arr)
    if not (lo_min <= lo <= hi <= hi_max):
        raise ConfigurationError(
            f"{name}: expected {_short(lo_min)} <= low <= high <= {_short(hi_max)} ({unit}), "
            f"got {_describe(value)}"
        )
    return lo, hi


def _positive(name: str, value: Any) -> float:
    from ._options import _positive as positive

    return positive(name, value)


@dataclass(frozen=True)
class FollowingOptions:
    """The options of ``usvcore/PathFollowing-v0`` (keyword arguments of ``gymnasium.make``).

    Numbers may be Python or numpy numbers; the options hold them as Python floats and ints,
    and pairs as tuples.

    Parameters
    ----------
    path : "random", WaypointPath or SegmentPath
        The path of every episode, or ``"random"``: a waypoint path drawn at each reset from the
        environment's generator: ``random_legs`` legs from the origin, the first heading uniform
        in ``[-pi, pi)``, each leg ``random_leg_length`` long, turning by up to ``random_turn``
        either way from the one before, all at one speed uniform in ``random_speed``.
    vessel : "cybership2", "paper" or Vessel
    jet : WaterJet
        The thrust range ``[thrust_min, thrust_max]`` and angle range ``+-delta_max`` the
        action spans, and ``x_delta`` (default the vessel's). Default
        ``WaterJet(thrust_max=20.0)``: 0 to 20 N, +-30 degrees, sized for CyberShip II at 0.5 to
        1 m/s (its surge damping is 1.4 N at 0.5 m/s and 7.9 N at 1 m/s; ``docs/surge_heading.md``).
        Its rate limits and lag are refused (the action is the jet's state itself); its
        allocation and weights do not apply.
    current : "random", Current or None
        The ocean current: drawn at each reset (``"random"``: speed uniform in
        ``current_speed``, direction uniform in ``[-pi, pi)``), fixed, or none.
    current_speed : (float, float)
        The range of the random current's speed (m/s), ``0 <= low <= high <= 10``.
    control_period : float
        How long each action is held (s).
    dt : float
        RK4 sub-step of the plant (s); ``control_period`` must be a multiple of it.
    reward_weights : (3,)
        ``(w_s, w_e, w_a)``, each in ``[0, 1e100]``.
    corridor : float
        The episode terminates when ``|e|`` exceeds it, or the vessel is more than it behind the
        path's start (``s_total < -corridor``) (m).
    corridor_penalty : float
        Subtracted from the reward of the step that leaves the corridor, in ``[0, 1e100]``.
    time_limit : float, optional
        The episode is truncated at this time (s); default twice the path's length over its
        speed (each leg's length over its speed, summed).
    initial_offset : (3,)
        Half-widths of a uniform offset of the initial pose from the path's start (m, m, rad),
        each in ``[0, 1e7]``; the vessel starts at the first leg's speed, ``v = r = 0``.
    random_legs : int
        Legs of a random path, >= 1.
    random_leg_length : (float, float)
        Range of their lengths (m), ``0 < low <= high <= 1e6``.
    random_turn : float
        The largest turn between two legs of a random path (rad), in ``[0, pi)``.
    random_speed : (float, float)
        Range of a random path's speed (m/s), ``0 < low <= high <= 100``.

    Raises
    ------
    ConfigurationError
        A value out of its range (the message names it), a path that is not a
        ``WaypointPath``/``SegmentPath``/``"random"``, a jet with a rate limit or a lag, or an
        unknown vessel preset. (That ``control_period`` is a multiple of ``dt`` is checked by
        the environment.)
    TypeError
        A number option that is not a number, an integer option that is not an integer, or a
        ``jet`` / ``current`` / ``vessel`` of the wrong type.
    """

    path: str | WaypointPath | SegmentPath = "random"
    vessel: str | Vessel = "cybership2"
    jet: WaterJet = field(default_factory=_default_jet)
    current: str | Current | None = "random"
    current_speed: tuple[float, float] = (0.0, 0.2)
    control_period: float = 0.1
    dt: float = 0.01
    reward_weights: tuple[float, float, float] = (1.0, 0.05, 0.01)
    corridor: float = 10.0
    corridor_penalty: float = 10.0
    time_limit: float | None = None
    initial_offset: tuple[float, float, float] = (2.0, 2.0, 0.3)
    random_legs: int = 4
    random_leg_length: tuple[float, float] = (10.0, 30.0)
    random_turn: float = 2.0
    random_speed: tuple[float, float] = (0.5, 1.0)

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        if not (
            isinstance(self.path, (WaypointPath, SegmentPath))
            or (isinstance(self.path, str) and self.path == "random")
        ):
            raise ConfigurationError(
                "path: expected 'random', a usvcore.WaypointPath or a usvcore.SegmentPath, got "
                f"{_describe(self.path)}"
            )
        if not isinstance(self.jet, WaterJet):
            raise TypeError(f"jet: expected a usvcore.WaterJet, got {_describe(self.jet)}")
        jet = self.jet
        if jet.has_rate_limit or jet.time_constant != 0.0:
            raise ConfigurationError(
                "jet: the action is the jet's thrust and angle themselves; rate limits and a lag "
                f"are not supported, got thrust_rate={_short(jet.thrust_rate)}, delta_rate="
                f"{_short(jet.delta_rate)}, time_constant={_short(jet.time_constant)}"
            )
        if not (
            self.current is None
            or isinstance(self.current, Current)
            or (isinstance(self.current, str) and self.current == "random")
        ):
            got = _describe(self.current)
            raise TypeError(f"current: expected 'random', a usvcore.Current or None, got {got}")
        put("current_speed", _pair("current_speed", self.current_speed, 0.0, 10.0, "m/s"))
        for name in ("control_period", "dt", "corridor"):
            put(name, _positive(name, getattr(self, name)))
        w = _bounded("reward_weights", self.reward_weights, 3, REWARD_WEIGHT_MAX)
        put("reward_weights", tuple(float(v) for v in w))
        pen = _bounded("corridor_penalty", [self.corridor_penalty], 1, REWARD_WEIGHT_MAX)
        put("corridor_penalty", float(pen[0]))
        if self.time_limit is not None:
            put("time_limit", _positive("time_limit", self.time_limit))
        off = _bounded("initial_offset", self.initial_offset, 3, MAX_INITIAL_OFFSET)
        put("initial_offset", tuple(float(v) for v in off))
        put("random_legs", positive_int("random_legs", self.random_legs))
        put("random_leg_length", _pair("random_leg_length", self.random_leg_length, 0.0, 1e6, "m"))
        if self.random_leg_length[0] <= 0:
            raise ConfigurationError(
                f"random_leg_length: expected 0 < low, got {_describe(self.random_leg_length)}"
            )
        try:
            turn = _bounded("random_turn", [self.random_turn], 1, math.pi)[0]
        except ConfigurationError:
            turn = math.pi
        if turn >= math.pi:
            raise ConfigurationError(
                f"random_turn: expected a value in [0, pi) (rad), got {_describe(self.random_turn)}"
            )
        put("random_turn", float(turn))
        put("random_speed", _pair("random_speed", self.random_speed, 0.0, 100.0, "m/s"))
        if self.random_speed[0] <= 0:
            raise ConfigurationError(
                f"random_speed: expected 0 < low, got {_describe(self.random_speed)}"
            )
        get_vessel(self.vessel)


def _bounded(name: str, value: Any, n: int, limit: float) -> NDArray[np.float64]:
    """``n`` finite floats in ``[0, limit]`` (the message names ``name``)."""
    if isinstance(value, (list, tuple)) and n == 1 and len(value) == 1:
        scalar = value[0]
        if isinstance(scalar, (bool, np.bool_)) or not isinstance(
            scalar, (int, float, np.integer, np.floating)
        ):
            raise TypeError(f"{name}: expected a number, got {_describe(scalar)}")
        shown = _describe(scalar)
    else:
        shown = _describe(value)
    try:
        arr = real_array(name, value)
    except ConfigurationError:
        arr = np.full(1, np.nan)
    what = "a value" if n == 1 else f"{n} values"
    if arr.shape != (n,) or not (np.all(np.isfinite(arr)) and np.all((arr >= 0) & (arr <= limit))):
        raise ConfigurationError(f"{name}: expected {what} in [0, {_short(limit)}], got {shown}")
    return arr


def path_options(opts: FollowingOptions, options: Mapping[str, Any] | None) -> FollowingOptions:
    """``opts`` with the reset ``options`` (``path``, ``current``, ``initial_offset``).

    Parameters
    ----------
    opts : FollowingOptions
        The environment's options.
    options : dict or None
        ``reset``'s options: any of :data:`EPISODE_OPTIONS`.

    Returns
    -------
    FollowingOptions
        ``opts`` when ``options`` is empty or None, else a checked copy.

    Raises
    ------
    TypeError
        ``options`` not a dict, or a value :class:`FollowingOptions` refuses as a TypeError.
    ConfigurationError
        An unknown option, or a value :class:`FollowingOptions` refuses.
    """
    return with_episode_options(opts, options, EPISODE_OPTIONS)

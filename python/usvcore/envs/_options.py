"""The options of the path-tracking task (:class:`TaskOptions`, every value checked) and the
budgets checked before anything is allocated: the references' memory (:func:`check_budget`,
``max_record_bytes``) and the RK4 sub-steps a plant may take (:func:`check_steps`).

:class:`TaskOptions` refuses the options whose observations, spaces or rewards could not be
represented (float32 spaces, a finite float64 reward), so that the environments never return
NaN or inf (``docs/reliability.md``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _core
from .._validate import _describe, positive_int, real_array
from ..errors import ConfigurationError, MemoryLimitError, UsvcoreError
from ..simulation import DIVERGENCE_BOUND
from ..trajectory import get_trajectory
from ..vessel import Vessel, get_vessel

OBS_SIZE = 12
TRAJECTORIES = ("SET1", "SET2", "random")
DISTURBANCES = ("paper", "none", "random")
#: The action spaces: ``[-1, 1]^3`` scaled by ``action_scale``, or the force itself.
ACTION_SPACES = ("normalized", "force")


class EpisodeError(UsvcoreError):
    """``step`` before ``reset`` or after the episode ended."""


#: The largest float32, what the observation and action spaces can hold.
FLOAT32_MAX = float(np.finfo(np.float32).max)
#: The smallest normal float32: a force limit below it is 0 or imprecise in the action space.
FLOAT32_TINY = float(np.finfo(np.float32).tiny)
#: Largest weights of the reward: with them, the reward of any observation float32 can hold is
#: finite (``w_p 2 FLOAT32_MAX^2 + w_psi pi^2 + 3 w_tau`` < 1.8e308).
REWARD_WEIGHT_MAX = (1e230, 1e300, 1e300)
#: The largest half-width of ``initial_offset``: with it, the initial pose (the path's, within
#: 30 m and pi of the origin, plus the offset) stays within the divergence bound 1e8.
MAX_INITIAL_OFFSET = 1e7
#: The longest segment of a random path: an arc of radius 25 m turning pi (a line is <= 30 m).
MAX_SEGMENT_LENGTH = 25.0 * math.pi


def _short(v: float) -> str:
    """A float as the core prints it in messages (``numfmt.rs`` ``Short``): the shortest digits,
    positional for ``1e-4 <= |v| < 1e16`` (``0.001``, ``2``, ``12.5``), else with an exponent
    (``1e300``, ``-2.5e-7``)."""
    if math.isnan(v):
        return "NaN"
    text = repr(float(v))
    if "e" in text:
        mantissa, exp = text.split("e")
        return f"{mantissa}e{int(exp)}"
    return text.removesuffix(".0")


def _count(v: float) -> str:
    """A count or a number of bytes: all its digits below 1e16, else :func:`_short`."""
    return str(int(v)) if v < 1e16 else _short(v)


def _choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    if not (isinstance(value, str) and value in choices):
        raise ConfigurationError(f"{name}: expected one of {list(choices)}, got {_describe(value)}")
    return value


def _positive(name: str, value: Any) -> float:
    """A finite float > 0 from a Python or numpy number (a float32 is read as the decimal it
    prints as: ``np.float32(0.1)`` is 0.1, not 0.10000000149011612, so it stays a multiple of
    a ``dt`` of 1e-3)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise TypeError(f"{name}: expected a number, got {_describe(value)}")
    try:
        if isinstance(value, np.floating) and value.dtype.itemsize < 8:
            x = float(str(value))
        else:
            x = float(value)
    except OverflowError:
        raise ConfigurationError(
            f"{name}: must be a finite number > 0, got an integer of {len(str(abs(value)))} "
            "digits (over 1.8e308)"
        ) from None
    if isinstance(value, np.floating) and np.isfinite(value) and not math.isfinite(x):
        raise ConfigurationError(
            f"{name}: must be a finite number > 0, got {value!r} (over 1.8e308 as a float)"
        )
    if not (math.isfinite(x) and x > 0):
        shown = value if isinstance(value, (int, float)) else x
        raise ConfigurationError(f"{name}: must be a finite number > 0, got {shown!r}")
    return x


def _reals(name: str, value: Any, n: int, expected: str) -> NDArray[np.float64]:
    """``n`` finite floats: TypeError for what is not numbers, else ``expected`` in the
    message of the ConfigurationError for a wrong count or a value that is not finite."""
    try:
        arr = real_array(name, value)
    except ConfigurationError:  # not finite, or over 1.8e308
        arr = np.full(1, np.nan)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ConfigurationError(f"{name}: expected {expected}, got {_describe(value)}")
    return arr


def _shown(arr: NDArray[np.float64]) -> str:
    return "(" + ", ".join(_short(float(v)) for v in arr) + ")"


@dataclass(frozen=True)
class TaskOptions:
    """The options of ``usvcore/PathTracking-v0`` (keyword arguments of ``gymnasium.make``).

    Every number may be a Python or a numpy number (``np.float32``, ``np.float64``,
    ``np.int64``, ...); the options hold them as Python floats and ints, and the sequences as
    tuples. A numpy float32 scalar is read as the decimal it prints as
    (``control_period=np.float32(0.1)`` is 0.1).

    Parameters
    ----------
    trajectory : "SET1", "SET2" or "random"
        The paper's paths (45)-(50), or a path of line and arc segments drawn at each reset
        (``random_segments`` of them, speed uniform in ``random_speed``).
    disturbance : "paper", "none" or "random"
        The paper's (43), none, or drawn at each reset: a bias uniform in ``+-(15, 17, 19)``
        and two harmonics per channel (amplitude up to 0.5, period 4 to 40 s, any phase).
    vessel : "paper", "cybership2" or Vessel
    control_period : float
        How long each action is held (s).
    dt : float
        RK4 sub-step of the plant (s): a larger one is faster and less accurate.
    force_limits : (3,)
        ``|tau_i| <= force_limits[i]`` (N, N, N m): the actuator's limits (and the bounds of
        the action space with ``action_space="force"``). Each in
        ``[1.1754944e-38, 3.4028235e38]``, the normal float32 range (the action space is
        float32).
    reward_weights : (3,)
        ``(w_p, w_psi, w_tau)`` of the reward, ``0 <= w_p <= 1e230`` and
        ``0 <= w_psi, w_tau <= 1e300`` (:data:`REWARD_WEIGHT_MAX`: the reward of any
        observation float32 can hold is then finite).
    error_bound : float
        The episode terminates when the position error exceeds this (m).
    initial_offset : (3,), optional
        Half-widths of a uniform offset added to the trajectory's initial pose (m, m, rad),
        each in ``[0, 1e7]`` (:data:`MAX_INITIAL_OFFSET`: the initial pose stays within the
        plant's divergence bound 1e8, which a reset state may not pass); default zero on
        SET1/SET2 (the paper's initial conditions) and ``(1, 1, 0.2)`` on random paths.
    random_segments : int
        Number of segments of the random paths, >= 1.
    random_speed : (float, float)
        Range ``(low, high)`` of the random paths' speed (m/s), ``0 < low <= high <= 1e8``
        (the vessel starts at the path's speed, and a state beyond the divergence bound 1e8 has
        diverged).
    max_record_bytes : int
        Memory budget (bytes) of the references of the environments, default 4 GiB as
        :func:`usvcore.simulate`'s: the environment refuses, when it is made, options whose
        references (at their longest: a random path of ``random_segments`` segments of 78.5 m
        at the low speed) would not fit, with :class:`usvcore.MemoryLimitError`.
    action_space : "normalized" or "force"
        ``"normalized"`` (the default): an action ``a`` is in ``[-1, 1]^3`` (float32; values
        outside are clipped) and the force asked for is ``tau = a * action_scale``.
        ``"force"``: an action is the force ``tau = [X, Y, N]`` itself, in a Box of
        ``+-force_limits``.
    action_scale : (3,), optional
        The force of an action of 1 per degree of freedom (N, N, N m), 3 finite values > 0,
        with ``action_space="normalized"`` only; default ``force_limits`` (an action of
        ``[1, 0, -0.5]`` asks for ``[X_max, 0, -N_max / 2]``). A scale above the limits
        reaches them before 1 (the actuator saturates the force), one below them never does.

    Raises
    ------
    ConfigurationError
        An unknown ``trajectory`` or ``disturbance``; ``control_period``, ``dt`` or
        ``error_bound`` not a finite number > 0; ``force_limits`` not 3 finite values > 0
        or outside the float32 range; ``reward_weights`` not 3 finite values >= 0 or over
        their limits; ``initial_offset`` not 3 finite values in ``[0, 1e7]``;
        ``random_segments`` or ``max_record_bytes`` < 1; ``random_speed`` not
        ``0 < low <= high <= 1e8``; an unknown vessel preset; an ``action_space`` other
        than ``"normalized"`` or ``"force"``; ``action_scale`` not 3 finite values > 0, or
        given with ``action_space="force"``. (That ``control_period`` is a
        multiple of ``dt`` is checked by the environment.)
    TypeError
        A number option (``control_period``, ``dt``, ``error_bound``) that is not a number
        (a bool included), an integer option (``random_segments``, ``max_record_bytes``)
        that is not an integer, a sequence option holding something that is not a number,
        or a vessel that is neither a name nor a Vessel.
    """

    trajectory: str = "SET1"
    disturbance: str = "paper"
    vessel: str | Vessel = "paper"
    control_period: float = 0.1
    dt: float = 1e-3
    force_limits: tuple[float, float, float] = (200.0, 200.0, 150.0)
    reward_weights: tuple[float, float, float] = (1.0, 1.0, 0.01)
    error_bound: float = 10.0
    initial_offset: tuple[float, float, float] | None = None
    random_segments: int = 4
    random_speed: tuple[float, float] = (1.5, 3.0)
    max_record_bytes: int = _core.DEFAULT_MAX_RECORD_BYTES
    action_space: str = "normalized"
    action_scale: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        put("trajectory", _choice("trajectory", self.trajectory, TRAJECTORIES))
        put("disturbance", _choice("disturbance", self.disturbance, DISTURBANCES))
        for name in ("control_period", "dt", "error_bound"):
            put(name, _positive(name, getattr(self, name)))
        lim = _reals("force_limits", self.force_limits, 3, "3 finite values > 0")
        if np.any(lim <= 0):
            raise ConfigurationError(
                f"force_limits: expected 3 finite values > 0, got {_describe(self.force_limits)}"
            )
        if np.any(lim > FLOAT32_MAX) or np.any(lim < FLOAT32_TINY):
            raise ConfigurationError(
                "force_limits: expected 3 values in [1.1754944e-38, 3.4028235e38] (the normal "
                f"float32 range: the action space is float32), got {_shown(lim)}"
            )
        put("force_limits", tuple(float(v) for v in lim))
        w = _reals("reward_weights", self.reward_weights, 3, "3 finite values >= 0")
        if np.any(w < 0):
            raise ConfigurationError(
                "reward_weights: expected 3 finite values >= 0, got "
                f"{_describe(self.reward_weights)}"
            )
        if np.any(w > np.array(REWARD_WEIGHT_MAX)):
            raise ConfigurationError(
                "reward_weights: expected w_p <= 1e230 and w_psi, w_tau <= 1e300 (larger ones "
                f"can make the reward overflow), got {_shown(w)}"
            )
        put("reward_weights", tuple(float(v) for v in w))
        if self.initial_offset is not None:
            off = _reals("initial_offset", self.initial_offset, 3, "3 finite values >= 0")
            if np.any(off < 0):
                raise ConfigurationError(
                    "initial_offset: expected 3 finite values >= 0, got "
                    f"{_describe(self.initial_offset)}"
                )
            if np.any(off > MAX_INITIAL_OFFSET):
                raise ConfigurationError(
                    "initial_offset: expected 3 values <= 1e7 (the initial pose must stay within "
                    f"the divergence bound 1e8 of the plant's state), got {_shown(off)}"
                )
            put("initial_offset", tuple(float(v) for v in off))
        put("random_segments", positive_int("random_segments", self.random_segments))
        try:
            speed = real_array("random_speed", self.random_speed, (2,))
        except ConfigurationError:  # a wrong shape or a value that is not finite
            speed = np.full(2, np.nan)
        lo, hi = (float(v) for v in speed)
        if not 0 < lo <= hi:
            raise ConfigurationError(
                f"random_speed: expected 0 < low <= high, got {_describe(self.random_speed)}"
            )
        if hi > DIVERGENCE_BOUND:
            raise ConfigurationError(
                "random_speed: expected high <= 1e8 m/s (the vessel starts at the path's speed, "
                f"and the divergence bound of its state is 1e8), got {_shown(speed)}"
            )
        put("random_speed", (lo, hi))
        put("max_record_bytes", positive_int("max_record_bytes", self.max_record_bytes))
        get_vessel(self.vessel)
        put("action_space", _choice("action_space", self.action_space, ACTION_SPACES))
        if self.action_scale is not None:
            if self.action_space == "force":
                raise ConfigurationError(
                    "action_scale: applies to action_space='normalized' only (with "
                    f"action_space='force' an action is the force itself), got "
                    f"{_describe(self.action_scale)}"
                )
            scale = _reals("action_scale", self.action_scale, 3, "3 finite values > 0")
            if np.any(scale <= 0):
                raise ConfigurationError(
                    "action_scale: expected 3 finite values > 0, got "
                    f"{_describe(self.action_scale)}"
                )
            put("action_scale", tuple(float(v) for v in scale))

    @property
    def force_scale(self) -> tuple[float, float, float] | None:
        """The force of an action of 1 (N, N, N m): ``action_scale``, or ``force_limits``
        when it is not given; None with ``action_space="force"``."""
        if self.action_space == "force":
            return None
        return self.action_scale if self.action_scale is not None else self.force_limits


#: Bytes an environment holds whatever its reference: its plant, generator, episode and
#: bookkeeping (measured: 14.9 KB per environment of a vector env of 20000 on a 4-row
#: reference, with either disturbance).
ENV_BYTES = 16384
#: Bytes per reference row (control instant) and environment: the padded table of
#: :class:`Tracker` (72); on random paths also the episode's own rows (72) and the copy made
#: when the table grows (72). (SET1 measured: 38.1 KB per environment of 20000, estimated
#: 39.9 KB.)
ROW_BYTES, RANDOM_ROW_BYTES = 72, 216
#: Bytes per reference row while one episode's reference is evaluated (the temporaries of
#: :meth:`usvcore.SegmentTrajectory.evaluate`, measured 192).
EVAL_ROW_BYTES = 256
#: Bytes per segment of a random path (its Line or Arc and the path's arrays, measured 215).
SEGMENT_BYTES = 256
#: Bytes per control instant kept for rendering: a state per environment and a step's array.
TRACK_ROW_BYTES, TRACK_STEP_BYTES = 48, 320


#: Sub-steps a plant may take between resets (the core's): an episode must fit in them.
MAX_PLANT_STEPS: int = _core.MAX_PLANT_STEPS
#: Sub-steps one step of a plant may take (the core's): a control period must fit in them.
MAX_CALL_STEPS: int = _core.MAX_CALL_STEPS


def _longest(opts: TaskOptions) -> tuple[float, str]:
    """The longest an episode of ``opts`` can last (s), and how that reads in a message."""
    if opts.trajectory == "random":
        t_final = opts.random_segments * MAX_SEGMENT_LENGTH / opts.random_speed[0]
        what = (
            f"a 'random' path of {opts.random_segments} segments (up to "
            f"{MAX_SEGMENT_LENGTH:.1f} m each) at the low random_speed "
            f"{_short(opts.random_speed[0])} m/s lasts up to {_short(t_final)} s"
        )
        return t_final, what
    t_final = get_trajectory(opts.trajectory).t_final
    return t_final, f"{opts.trajectory!r} lasts {_short(t_final)} s"


def check_steps(opts: TaskOptions) -> None:
    """Refuse an episode that could need more RK4 sub-steps than a plant may take between
    resets (:data:`MAX_PLANT_STEPS`), which would fail part-way.

    Parameters
    ----------
    opts : TaskOptions
        The task.

    Raises
    ------
    ConfigurationError
        The longest episode (as :func:`check_budget` takes it) over ``dt`` exceeds
        :data:`MAX_PLANT_STEPS`.
    """
    t_final, what = _longest(opts)
    cp, dt = opts.control_period, opts.dt
    if cp / dt > MAX_CALL_STEPS:  # (the core refuses it too, at the first step)
        raise ConfigurationError(
            f"control_period: {_short(cp)} s is {_count(cp / dt)} sub-steps of dt = {_short(dt)} "
            f"s, over the {MAX_CALL_STEPS} a plant takes in one step; use a shorter "
            "control_period or a larger dt"
        )
    steps = t_final / dt
    if steps > MAX_PLANT_STEPS:
        fix = (
            "fewer random_segments, a larger low random_speed or a larger dt"
            if opts.trajectory == "random"
            else "a larger dt"
        )
        raise ConfigurationError(
            f"dt: {what}, {_count(steps)} sub-steps of dt = {_short(opts.dt)} s, over the "
            f"{MAX_PLANT_STEPS} a plant may take between resets; use {fix}"
        )


def check_budget(n: int, opts: TaskOptions, render: bool = False, name: str = "num_envs") -> None:
    """Refuse, before anything is allocated, ``n`` environments whose references could not fit
    in ``opts.max_record_bytes``.

    The estimate takes each episode at its longest: the named path's reference, or a random
    path of ``random_segments`` segments of :data:`MAX_SEGMENT_LENGTH` at the low
    ``random_speed``, sampled every ``control_period``; with ``render``, the states kept for
    the drawing.

    Parameters
    ----------
    n : int
        Number of environments.
    opts : TaskOptions
        The task.
    render : bool
        Whether the states of each step are kept for rendering.
    name : str
        The parameter that says ``n`` (named in the message when ``n`` environments do not fit
        but one does).

    Raises
    ------
    MemoryLimitError
        One environment's reference does not fit (the message names the options to change),
        or ``n`` of them do not (the message says how many would).
    """
    cp = opts.control_period
    segments, row = 0, ROW_BYTES
    if opts.trajectory == "random":
        segments, row = opts.random_segments, RANDOM_ROW_BYTES
    t_final, what = _longest(opts)
    rows = math.floor(min(t_final / cp, 1e300)) + 1.0
    per_env = ENV_BYTES + rows * (row + render * TRACK_ROW_BYTES) + segments * SEGMENT_BYTES
    once = rows * (EVAL_ROW_BYTES + render * TRACK_STEP_BYTES)
    limit = opts.max_record_bytes
    if per_env + once > limit:
        if opts.trajectory == "random":
            fix = "fewer random_segments, a larger low random_speed or a longer control_period"
        else:
            fix = "a longer control_period"
        raise MemoryLimitError(
            f"trajectory: {what}, a reference of {_count(rows)} control instants of "
            f"{_short(cp)} s ({_count(per_env + once)} bytes for one environment), over the "
            f"limit of {limit} bytes (max_record_bytes); use {fix}"
        )
    if n * per_env + once > limit:
        fits = int((limit - once) // per_env)
        raise MemoryLimitError(
            f"{name}: {_count(n)} environments would need {_count(n * per_env + once)} bytes "
            f"({_count(per_env)} each, a reference of {_count(rows)} control instants), over "
            f"the limit of {limit} bytes (max_record_bytes); use {name} <= {fits}"
        )


def with_episode_options(
    opts: Any, options: Mapping[str, Any] | None, allowed: Sequence[str]
) -> Any:
    """The options dataclass ``opts`` with ``reset``'s ``options`` (names of ``allowed``) for one
    episode: ``opts`` itself when ``options`` is empty or None, else a copy checked by the
    dataclass. The one reader of both environments' reset options.

    Parameters
    ----------
    opts : TaskOptions or FollowingOptions
        The environment's options.
    options : dict or None
        ``reset``'s options.
    allowed : sequence of str
        The fields an episode may change.

    Returns
    -------
    TaskOptions or FollowingOptions
        ``opts``, or its checked copy.

    Raises
    ------
    TypeError
        ``options`` not a dict, or a value the dataclass refuses as a TypeError.
    ConfigurationError
        An option not in ``allowed``, or a value the dataclass refuses.
    """
    if options is None:
        return opts
    if not isinstance(options, Mapping):
        raise TypeError(f"options: expected a dict or None, got {_describe(options)}")
    if not options:
        return opts
    unknown = [k for k in options if k not in allowed]
    if unknown:
        try:
            unknown = sorted(unknown)
        except TypeError:  # keys of several types
            pass
        raise ConfigurationError(f"options: unknown {unknown}; reset takes {list(allowed)}")
    return dataclasses.replace(opts, **options)

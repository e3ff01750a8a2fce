"""Path following for an underactuated vessel: paths, line-of-sight guidance and a surge/heading
law, run by the core (``rust/core/src/guidance/``, ``rust/core/src/controller/path_following.rs``
and ``controller/surge_heading/``). The guide page ``docs/path_following.md`` has the equations.

- Paths: :class:`WaypointPath` (straight legs, a switch radius) and :class:`SegmentPath` (lines
  and arcs, or the paper's SET1 and SET2 curves followed at a speed).
- Guidance: :class:`Los`, :class:`Ilos` (Borhaug, Pavlov and Pettersen 2008), :class:`Alos`
  (Fossen 2023), with an optional :class:`HeadingFilter`.
- Surge/heading laws on the two actuated degrees of freedom: :class:`SurgeHeadingPid` (a PID
  autopilot with a PI speed loop) and :class:`SurgeHeadingDobSmc` (the paper's (15)-(21) on the
  surge and yaw rows).
- :class:`PathFollowing`: the controller that combines them, given to :func:`usvcore.simulate`
  with ``trajectory=None`` (the path is the reference).

Conventions (Fossen's): NED, ``x`` north, ``y`` east, ``psi`` from north, clockwise positive; the
path angle ``pi_p``, the along-track distance ``s`` and the signed cross-track error
``e = -(x - x_k) sin pi_p + (y - y_k) cos pi_p`` (> 0 to starboard of the path).

Every class hands its fields to the core's checker at construction (the messages name the
parameter); their values are the core's (defaults filled in, numbers as floats).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from . import _core
from ._settings import _python, check, settings, stage_default
from ._validate import frozen
from .laws import CompiledLaw, PythonLaw, is_law
from .surge_heading import SurgeHeadingDobSmc, SurgeHeadingLaw, SurgeHeadingPid
from .trajectory import Arc, Line, PaperSet1, PaperSet2
from .trajectory._base import EvaluateResult, Trajectory
from .vessel import Vessel


def _store(obj: Any, checked: dict[str, Any], skip: tuple[str, ...] = ()) -> None:
    for name, value in checked.items():
        if name == "kind" or name in skip:
            continue
        object.__setattr__(obj, name, _python(value))
    object.__setattr__(obj, "_settings", checked)


# ---- paths ----------------------------------------------------------------------------------


def locate(path: Any, x: Any, y: Any, leg: Any = 0, *, advance: bool = True) -> dict[str, Any]:
    """Where the points ``(x, y)`` are relative to ``path``: the core's geometry, the one a run
    follows (``rust/core/src/guidance/path.rs``).

    Parameters
    ----------
    path : WaypointPath or SegmentPath
    x, y : float or array_like
        Positions (m), NED (broadcast together).
    leg : int or array_like
        The leg each point is on (0 = the first); with ``advance``, the switching rule
        ``L_k - s <= R`` is applied first from it (as a run does at each step start).
    advance : bool
        Apply the switching rule before locating.

    Returns
    -------
    dict of str to ndarray
        ``e`` (the signed cross-track error, > 0 to starboard), ``s`` (along the leg), ``s_total``
        (from the path's start), ``pi_p`` (the path angle), ``curvature``, ``speed`` (desired),
        ``leg`` and ``finished`` (past the path's end), each of the points' shape.

    Raises
    ------
    ConfigurationError
        A position not finite, a leg outside ``0 ..= legs``.
    """
    xs, ys, legs = np.broadcast_arrays(
        np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64), np.asarray(leg)
    )
    shape = xs.shape
    n = max(xs.size, 1)
    core = _core.PathBatchCore([path.to_core()] * n)
    positions = np.ascontiguousarray(np.stack([xs.ravel(), ys.ravel()], axis=1).reshape(n, 2))
    out = core.locate(positions, np.ascontiguousarray(legs.ravel(), dtype=np.int64), advance)
    keys = ("e", "s", "s_total", "pi_p", "curvature", "speed", "leg", "finished")
    return {k: np.asarray(out[k]).reshape(shape) for k in keys}


class _PathMethods:
    """What both kinds of path do with their settings: locate points, write the settings,
    compare."""

    def locate(self, x: Any, y: Any, leg: Any = 0, *, advance: bool = True) -> dict[str, Any]:
        """:func:`usvcore.path_following.locate` on this path.

        Parameters
        ----------
        x, y : float or array_like
            Positions (m).
        leg : int or array_like
            The leg (segment) each point is on.
        advance : bool
            Apply the switching rule first.

        Returns
        -------
        dict of str to ndarray
            ``e``, ``s``, ``s_total``, ``pi_p``, ``curvature``, ``speed``, ``leg``, ``finished``.
        """
        return locate(self, x, y, leg, advance=advance)

    def to_core(self) -> dict[str, Any]:
        """The settings as the core takes them.

        Returns
        -------
        dict
            ``kind`` and every field.
        """
        return settings(self)

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and self.to_core() == other.to_core()  # type: ignore[attr-defined]

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True, eq=False)
class WaypointPath(_PathMethods):
    """Straight legs between waypoints (the path of MSS ``LOSchi.m``).

    On leg ``k`` (from waypoint ``k`` to ``k + 1``, length ``L_k``) the vessel switches to the next
    leg when the along-track distance left, ``L_k - s``, is at most ``switch_radius``.

    Parameters
    ----------
    waypoints : (n, 2)
        ``[x, y]`` of each waypoint (m), ``n >= 2``, no two consecutive ones equal.
    speed : float or (n - 1,)
        The desired speed (m/s), one for all legs or one per leg, each > 0.
    switch_radius : float
        ``R`` (m), ``>= 0`` and less than the shortest leg (as MSS refuses). Default 0.
    after_last : {"hold", "stop"}
        After the last waypoint: keep following the last leg's line at its speed (``"hold"``),
        or at speed 0 (``"stop"``).

    Raises
    ------
    ConfigurationError
        A bad value, named (``path.switch_radius: must be less than the shortest leg's length,
        ...``).
    TypeError
        A value of the wrong type.
    """

    waypoints: NDArray[np.float64]
    speed: float | NDArray[np.float64] = stage_default(
        "path", "speed", kind="waypoints", waypoints=((0.0, 0.0), (1.0, 0.0))
    )
    switch_radius: float = 0.0
    after_last: Literal["hold", "stop"] = "hold"

    kind = "waypoints"

    def __post_init__(self) -> None:
        check(self, "path")

    @property
    def legs(self) -> int:
        """The number of legs."""
        return len(self.waypoints) - 1

    @property
    def length(self) -> float:
        """The length of the legs together (m)."""
        return float(np.sum(np.hypot(*np.diff(self.waypoints, axis=0).T)))

    @property
    def start(self) -> NDArray[np.float64]:
        """``[x, y, psi]`` at the first waypoint, heading along the first leg."""
        (x0, y0), (x1, y1) = self.waypoints[0], self.waypoints[1]
        return np.array([x0, y0, math.atan2(y1 - y0, x1 - x0)])

    def speeds(self) -> NDArray[np.float64]:
        """The desired speed of each leg.

        Returns
        -------
        ndarray, shape (legs,)
            One speed per leg (m/s).
        """
        return np.broadcast_to(np.asarray(self.speed, dtype=np.float64), (self.legs,)).copy()

    def points(self, n: int = 200) -> NDArray[np.float64]:
        """The path as points to draw.

        Parameters
        ----------
        n : int
            Unused (the legs are straight: the waypoints draw them).

        Returns
        -------
        ndarray, shape (m, 2)
            The waypoints ``[x, y]``.
        """
        del n
        return np.array(self.waypoints)


def _segment_data(segment: Any) -> dict[str, Any]:
    if isinstance(segment, Line):
        return {"kind": "line", "length": segment.length}
    if isinstance(segment, Arc):
        return {"kind": "arc", "radius": segment.radius, "angle": segment.angle}
    return segment  # the core names what is wrong with it


@dataclass(frozen=True, eq=False)
class SegmentPath(_PathMethods):
    """Line and arc segments from a start pose (the geometry of :class:`usvcore.SegmentTrajectory`,
    followed at a speed), or the paper's SET1 / SET2 curves by name (:meth:`paper`).

    Parameters
    ----------
    segments : sequence of Line or Arc
        Each tangent-continuous with the one before; an arc's ``angle > 0`` turns the heading up
        (clockwise in NED, to starboard), at most pi per arc.
    start : (3,)
        ``[x, y, psi]`` where the first segment starts.
    speed : float or sequence
        The desired speed (m/s), one or one per segment; default 3 (the paper's).
    after_last : {"hold", "stop"}
        After the last segment: its tangent line at its speed, or at speed 0.
    name : {"SET1", "SET2"}, optional
        The paper's curve (45)-(47) or (48)-(50) instead of ``segments`` and ``start``.

    Raises
    ------
    ConfigurationError, TypeError
        A bad value, named (``path.segments[0].radius must be > 0, got 0``).
    """

    segments: tuple[Line | Arc, ...] = ()
    start: NDArray[np.float64] | None = None
    speed: float | NDArray[np.float64] = stage_default(
        "path", "speed", kind="segments", name="SET1"
    )
    after_last: Literal["hold", "stop"] = "hold"
    name: Literal["SET1", "SET2"] | None = None

    kind = "segments"

    def __post_init__(self) -> None:
        data: dict[str, Any] = {"kind": self.kind, "speed": self.speed}
        data["after_last"] = self.after_last
        if self.name is not None:
            data["name"] = self.name
        if self.start is not None:
            data["start"] = self.start
        if self.name is None or self.segments:
            segments = self.segments
            if not isinstance(segments, (list, tuple)):
                raise TypeError(
                    f"path.segments: expected a sequence of Line and Arc, got "
                    f"{type(segments).__name__}"
                )
            data["segments"] = [_segment_data(s) for s in segments]
            object.__setattr__(self, "segments", tuple(segments))
        checked = _core.check_setting("path", data)
        _store(self, checked, skip=("segments",))

    @classmethod
    def paper(cls, name: Literal["SET1", "SET2"], speed: float = 3.0) -> SegmentPath:
        """The paper's curve ``name`` followed at ``speed``.

        Parameters
        ----------
        name : {"SET1", "SET2"}
            The curve, (45)-(47) or (48)-(50).
        speed : float
            The desired speed (m/s), > 0.

        Returns
        -------
        SegmentPath
        """
        return cls(name=name, speed=speed)

    def _trajectory(self) -> Trajectory:
        if self.name == "SET1":
            return PaperSet1()
        if self.name == "SET2":
            return PaperSet2()
        from .trajectory import SegmentTrajectory

        assert self.start is not None  # the core refused a segment path without one
        return SegmentTrajectory(segments=list(self.segments), start=self.start, speed=1.0)

    @property
    def length(self) -> float:
        """The length of the curve (m)."""
        if self.name is not None:
            return 3.0 * self._trajectory().t_final  # the paper's curves at 3 m/s
        return float(
            sum(s.length if isinstance(s, Line) else s.radius * abs(s.angle) for s in self.segments)
        )

    @property
    def legs(self) -> int:
        """The number of segments the core follows (SET1: 4, SET2: 4 half circles)."""
        if self.name is not None:
            return 4
        return len(self.segments)

    @property
    def start_pose(self) -> NDArray[np.float64]:
        """``[x, y, psi]`` where the path starts."""
        if self.name is not None:
            # evaluate(0.0) gives (1, 3) rows: the pose is its one row
            return np.asarray(self._trajectory().evaluate(0.0)[0], dtype=np.float64).reshape(3)
        assert self.start is not None
        return np.array(self.start)

    def speeds(self) -> NDArray[np.float64]:
        """The desired speed.

        Returns
        -------
        ndarray
            One value, or one per segment (m/s).
        """
        return np.atleast_1d(np.asarray(self.speed, dtype=np.float64)).copy()

    def points(self, n: int = 400) -> NDArray[np.float64]:
        """Points along the curve, to draw it.

        Parameters
        ----------
        n : int
            How many.

        Returns
        -------
        ndarray, shape (n, 2)
            ``[x, y]`` evenly spaced in the curve's parameter.
        """
        traj = self._trajectory()
        t = np.linspace(0.0, traj.t_final, n)
        return np.asarray(traj.evaluate(t)[0], dtype=np.float64)[:, :2]


Path = WaypointPath | SegmentPath


def get_path(spec: Any) -> Path:
    """The path ``spec`` names.

    Parameters
    ----------
    spec : WaypointPath, SegmentPath, str or array_like
        A path, ``"SET1"`` / ``"SET2"`` (the paper's curves at 3 m/s), or an ``(n, 2)`` array
        of waypoints (at 1 m/s).

    Returns
    -------
    WaypointPath or SegmentPath

    Raises
    ------
    ConfigurationError
        An unknown path name, or bad waypoints (named).
    TypeError
        ``spec`` is none of these.
    """
    if isinstance(spec, (WaypointPath, SegmentPath)):
        return spec
    if isinstance(spec, str):
        if spec.upper() in ("SET1", "SET2"):
            return SegmentPath.paper(spec.upper())  # type: ignore[arg-type]
        raise _core_error_unknown_path(spec)
    if isinstance(spec, (list, tuple, np.ndarray)):
        return WaypointPath(np.asarray(spec))
    raise TypeError(
        f"path: expected a WaypointPath, a SegmentPath, 'SET1', 'SET2' or waypoints, got "
        f"{type(spec).__name__}"
    )


def _core_error_unknown_path(name: str) -> Exception:
    from .errors import ConfigurationError

    return ConfigurationError(
        f"path: unknown path {name!r}; expected 'SET1', 'SET2', a WaypointPath or a SegmentPath"
    )


# ---- guidance -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Los:
    """Line-of-sight guidance: ``psi_d = pi_p - atan(e / Delta)`` (Fossen 2021, ch. 12).

    In a current across the path it settles at an offset: ``e = Delta tan(beta)`` for the crab
    angle ``beta`` (``sin beta = V_c / U``); :class:`Ilos` and :class:`Alos` remove it.

    Parameters
    ----------
    lookahead : float
        The constant part of ``Delta`` (m), > 0. MSS uses 2.5 to 10 ship lengths.
    lookahead_time : float
        ``Delta = lookahead + lookahead_time U`` with ``U`` the speed over ground (s), >= 0.
    """

    lookahead: float
    lookahead_time: float = 0.0

    kind = "los"

    def __post_init__(self) -> None:
        check(self, "guidance")


@dataclass(frozen=True)
class Ilos:
    """Integral LOS (Borhaug, Pavlov and Pettersen 2008):
    ``psi_d = pi_p - atan((e + kappa e_int) / Delta)``,
    ``e_int-dot = Delta e / (Delta^2 + (e + kappa e_int)^2)``.

    Parameters
    ----------
    lookahead, lookahead_time : float
        As :class:`Los`.
    kappa : float
        The integral gain, >= 0 (0: LOS).
    e_int0 : float
        ``e_int(0)`` (m).
    """

    lookahead: float
    kappa: float
    lookahead_time: float = 0.0
    e_int0: float = 0.0

    kind = "ilos"

    def __post_init__(self) -> None:
        check(self, "guidance")


@dataclass(frozen=True)
class Alos:
    """Adaptive LOS (Fossen 2023): ``psi_d = pi_p - beta_hat - atan(e / Delta)``,
    ``beta_hat-dot = gamma Delta e / sqrt(Delta^2 + e^2)``: ``beta_hat`` estimates the crab
    angle.

    Parameters
    ----------
    lookahead, lookahead_time : float
        As :class:`Los`.
    gamma : float
        The adaptation gain (1/(m s)), >= 0 (0: LOS).
    beta_hat0 : float
        ``beta_hat(0)`` (rad).
    """

    lookahead: float
    gamma: float
    lookahead_time: float = 0.0
    beta_hat0: float = 0.0

    kind = "alos"

    def __post_init__(self) -> None:
        check(self, "guidance")


Guidance = Los | Ilos | Alos


@dataclass(frozen=True)
class HeadingFilter:
    """A second-order reference filter on the guidance's heading, so that a waypoint switch does
    not step the heading command: ``psi_f'' = wn^2 wrap(psi_d - psi_f) - 2 zeta wn psi_f'``; the
    heading law tracks ``psi_f`` with ``r_d = psi_f'`` and ``r_d-dot = psi_f''``.

    Parameters
    ----------
    natural_frequency : float
        ``wn`` (rad/s), > 0.
    damping : float
        ``zeta``, > 0; default 1 (critically damped).
    """

    natural_frequency: float
    damping: float = 1.0

    def __post_init__(self) -> None:
        check(self, "heading_filter")


_GUIDANCE = {"los": Los, "ilos": Ilos, "alos": Alos}
_LAWS = {"pid": SurgeHeadingPid, "dobsmc": SurgeHeadingDobSmc}


# ---- the controller -------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PathFollowing:
    """Path following on the two actuated degrees of freedom: ``guidance`` steers toward
    ``path``, ``law`` commands the surge force ``X`` and yaw moment ``N``.

    The command is ``(X, Y, N)`` with ``Y = -N / x_delta`` when the run's actuator is a
    :class:`usvcore.WaterJet` (the sway force the jet makes with ``N``, (7); give the jet
    ``allocation="surge_yaw"`` for the exact two-DOF inverse and its limits) and ``Y = 0``
    otherwise (a vessel actuated in surge and yaw alone). Run it with ``trajectory=None``:
    ``usvcore.simulate(None, PathFollowing(...), vessel="cybership2", ...)``. The result's
    ``path`` holds ``[e, s, leg, psi_d]``, its ``eta_d`` the path's closest point with ``psi_d``
    (so ``error``, :meth:`~usvcore.SimulationResult.miac` and the plots measure the distance to
    the path), and :func:`usvcore.path_metrics` the cross-track figures.

    Parameters
    ----------
    path : WaypointPath, SegmentPath, "SET1", "SET2" or (n, 2) waypoints
    guidance : Los, Ilos or Alos
    heading_filter : HeadingFilter, optional
    law : SurgeHeadingPid, SurgeHeadingDobSmc, PythonLaw or CompiledLaw
        Default: :class:`SurgeHeadingPid` with its defaults. A user's law (at most 2 states)
        is called with the guidance's reference: ``eta_d = (x_p, y_p, psi_ref)`` (the path's
        closest point and the heading reference), ``eta_d-dot = (U_d cos pi_p, U_d sin pi_p,
        r_ref)``, ``eta_d-ddot = (0, 0, r_ref-dot)``, and returns the whole ``tau`` (with a
        water-jet, the sway the jet makes, ``-N / x_delta``, is the law's to give).
    model : Vessel, optional
        The nominal model of the law (the feed-forward, the observer); default: the simulated
        vessel.

    Raises
    ------
    ConfigurationError, TypeError
        A bad setting, named (``controller.guidance.lookahead must be > 0, got 0``).
    """

    path: Path
    guidance: Guidance
    heading_filter: HeadingFilter | None = None
    law: SurgeHeadingLaw = dataclasses.field(default_factory=SurgeHeadingPid)
    model: Vessel | None = None

    kind = "path_following"

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", get_path(self.path))
        kinds = {
            "guidance": (Los, Ilos, Alos),
            "law": (SurgeHeadingPid, SurgeHeadingDobSmc, PythonLaw, CompiledLaw),
            "heading_filter": (HeadingFilter, type(None)),
            "model": (Vessel, type(None)),
        }
        for name, allowed in kinds.items():
            value = getattr(self, name)
            if not isinstance(value, allowed):
                names = " or ".join(t.__name__ for t in allowed if t is not type(None))
                raise TypeError(f"controller.{name}: expected {names}, got {type(value).__name__}")
        if is_law(self.law):  # a user's law: the core's default law stands in for its data
            check(self, skip=("model", "law"), open_=("law",))
        else:
            check(self, skip=("model",))

    @classmethod
    def from_settings(cls, data: dict[str, Any], model: Vessel | None = None) -> PathFollowing:
        """The controller of its core settings, checked by the core.

        Parameters
        ----------
        data : dict
            The settings without ``kind`` (a scenario file's table): ``path``, ``guidance``,
            ``heading_filter``, ``law``.
        model : Vessel, optional
            The law's nominal model (default: the simulated vessel).

        Returns
        -------
        PathFollowing

        Raises
        ------
        ConfigurationError
            A bad setting, named.
        """
        checked = _core.check_setting("controller", {"kind": cls.kind, **data})
        path_data = dict(checked["path"])
        if path_data.pop("kind") == "waypoints":
            path: Path = WaypointPath(**path_data)
        else:
            segments = [
                Line(s["length"]) if s["kind"] == "line" else Arc(s["radius"], s["angle"])
                for s in path_data.pop("segments", [])
            ]
            path = SegmentPath(segments=tuple(segments), **path_data)
        g = dict(checked["guidance"])
        guidance = _GUIDANCE[g.pop("kind")](**g)
        lw = dict(checked["law"])
        law = _LAWS[lw.pop("kind")](**lw)
        hf = checked["heading_filter"]
        heading_filter = None if hf is None else HeadingFilter(**hf)
        return cls(path, guidance, heading_filter, law, model)

    def to_core(self) -> dict[str, Any]:
        """The settings as the core takes them.

        Returns
        -------
        dict
            ``kind``, the path, the guidance, the heading filter and the law.
        """
        return settings(self)

    def reference(self) -> PathReference:
        """The run's reference: none to track (the path is followed), starting on the path.

        Returns
        -------
        PathReference
        """
        return PathReference(self.path)

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return self.to_core() == other.to_core() and self.model == other.model  # type: ignore[attr-defined]

    __hash__ = None  # type: ignore[assignment]


class PathReference(Trajectory):
    """The reference of a path-following run: nothing to track in time (the core's ``"STILL"``:
    the records take the path's closest point), the vessel starting at the path's start,
    heading along it at its first speed, and ``t_final`` the time to cover the path at its
    slowest speed plus a quarter.

    Parameters
    ----------
    path : WaypointPath or SegmentPath
        The path followed.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        start = path.start if isinstance(path, WaypointPath) else path.start_pose
        self.name = "path"
        self.eta0 = frozen(np.asarray(start, dtype=np.float64))
        self.nu0 = frozen(np.array([float(path.speeds()[0]), 0.0, 0.0]))
        self.t_final = 1.25 * path.length / float(np.min(path.speeds()))

    def evaluate(self, t: Any) -> EvaluateResult:
        """Nothing to track: zeros (the core's records take the path's closest point).

        Parameters
        ----------
        t : float or array_like
            Time(s) (s).

        Returns
        -------
        tuple of ndarray
            ``(eta_d, eta_d_dot, eta_d_ddot)``, each zeros of shape ``t.shape + (3,)``.

        Raises
        ------
        TypeError
            If ``t`` is not numeric.
        ConfigurationError
            If ``t`` is not finite.
        """
        t = self._as_time_array(t)
        zeros = np.zeros(t.shape + (3,))
        return zeros, zeros.copy(), zeros.copy()

    @property
    def _core_path(self) -> str | None:
        return "STILL"

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and self.path == other.path  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        # Every path's reference is the same "STILL" one (a batch groups runs by reference).
        return hash((PathReference, "STILL"))

    def __repr__(self) -> str:
        return f"PathReference({self.path!r})"


__all__ = [
    "Alos",
    "HeadingFilter",
    "Ilos",
    "Los",
    "PathFollowing",
    "PathReference",
    "SegmentPath",
    "SurgeHeadingDobSmc",
    "SurgeHeadingPid",
    "WaypointPath",
    "get_path",
    "locate",
]

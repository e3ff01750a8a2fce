"""Constant-speed paths of straight and circular segments (SET1 and SET2 are special cases)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ConfigurationError
from ._base import (
    EvaluateResult,
    Trajectory,
    _check_name,
    _piece_index,
    _readonly,
    _real_scalar,
    _vector3,
)

# --------------------------------------------------------------------------------------------
# line / arc segment paths
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Line:
    """Straight path segment.

    Parameters
    ----------
    length : float
        Segment length [m], finite and positive.

    Raises
    ------
    TypeError
        If ``length`` is not a real number.
    ConfigurationError
        If ``length`` is not finite and positive.
    """

    length: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "length", _real_scalar(self.length, "length", positive=True))

    @property
    def curvature(self) -> float:
        """Signed curvature, 0 for a line [1/m]."""
        return 0.0


@dataclass(frozen=True)
class Arc:
    """Circular path segment.

    Parameters
    ----------
    radius : float
        Turn radius [m], finite and positive.
    angle : float
        Signed turn angle [rad], finite and non-zero. ``angle > 0`` turns left
        (counter-clockwise, the heading increases), ``angle < 0`` turns right. Values beyond
        ``2 pi`` in magnitude travel the circle several times.

    Raises
    ------
    TypeError
        If a value is not a real number.
    ConfigurationError
        If ``radius`` is not finite and positive or ``angle`` is not finite and non-zero.
    """

    radius: float
    angle: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _real_scalar(self.radius, "radius", positive=True))
        object.__setattr__(self, "angle", _real_scalar(self.angle, "angle", nonzero=True))

    @property
    def length(self) -> float:
        """Arc length ``radius * |angle|`` [m]."""
        return self.radius * abs(self.angle)

    @property
    def curvature(self) -> float:
        """Signed curvature ``sign(angle) / radius`` [1/m]."""
        return math.copysign(1.0, self.angle) / self.radius


Segment = Line | Arc


@dataclass(frozen=True, eq=False, repr=False)
class SegmentTrajectory(Trajectory):
    """Constant-speed path made of straight lines and circular arcs.

    The reference point moves along the path at ``speed`` and the desired heading is the path
    tangent direction, ``psi_d = psi_start + (accumulated signed turn angle)``, continuous and not
    wrapped. With ``s = speed (t - t_k)`` the distance travelled in segment ``k`` and ``kappa``
    its signed curvature::

        psi_d     = psi_k + kappa s
        eta_d_dot = speed [cos psi_d, sin psi_d, kappa]
        eta_d_ddot = speed^2 kappa [-sin psi_d, cos psi_d, 0]

    The SET1 path (45)-(47) is ``SegmentTrajectory((30, 0, pi/2), 3, [Line(30), Arc(12, pi/2),
    Arc(12, -pi/2), Line(30)])`` and the SET2 path (48)-(50) is ``SegmentTrajectory((0, 0, 0), 3,
    [Arc(15, -2 pi), Arc(15, 2 pi)])``.

    Parameters
    ----------
    start : array_like, shape (3,)
        Start pose ``(x, y, psi)`` at time ``t0``; ``psi`` is the initial tangent direction.
    speed : float
        Path speed [m/s], finite and positive.
    segments : iterable of Line or Arc
        At least one segment.
    t0 : float, default 0.0
        Time at which the path starts.
    name : str, default "segments"
    eta0 : array_like, shape (3,), optional
        Default initial pose; ``start`` if omitted.
    nu0 : array_like, shape (3,), optional
        Default initial body velocity; ``(speed, 0, 0)`` if omitted.

    Attributes
    ----------
    t_final : float
        ``t0 + total length / speed``.

    Raises
    ------
    TypeError
        If ``segments`` is not an iterable of :class:`Line` and :class:`Arc`, a value is not
        numeric, or ``name`` is not a str.
    ConfigurationError
        If ``segments`` is empty, ``start``, ``eta0`` or ``nu0`` is not 3 finite values, or
        ``speed`` is not finite and positive.

    Notes
    -----
    A time exactly at a joint belongs to the earlier segment. Before ``t0`` the first segment
    and after ``t_final`` the last segment are continued (a line straight on, an arc around its
    circle).
    """

    start: np.ndarray
    speed: float
    segments: Sequence[Segment]
    t0: float = 0.0
    name: str = "segments"
    eta0: np.ndarray = None  # type: ignore[assignment]
    nu0: np.ndarray = None  # type: ignore[assignment]
    t_final: float = field(init=False)
    _t_start: np.ndarray = field(init=False, repr=False, compare=False)
    _p_start: np.ndarray = field(init=False, repr=False, compare=False)
    _psi_start: np.ndarray = field(init=False, repr=False, compare=False)
    _kappa: np.ndarray = field(init=False, repr=False, compare=False)
    _center: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        start = _vector3(self.start, "start")
        speed = _real_scalar(self.speed, "speed", positive=True)
        if not math.isfinite(speed * speed):
            raise ConfigurationError(
                f"speed must be below 1.34e154 m/s, got {speed:.6g} (its square, in "
                "eta_d-ddot = speed^2 kappa, overflows double precision)"
            )
        t0 = _real_scalar(self.t0, "t0")
        name = _check_name(self.name)
        if isinstance(self.segments, Line | Arc):
            segments: tuple[Segment, ...] = (self.segments,)
        elif isinstance(self.segments, str | bytes) or not isinstance(self.segments, Iterable):
            raise TypeError(
                f"segments must be an iterable of Line/Arc, got {type(self.segments).__name__}"
            )
        else:
            segments = tuple(self.segments)
        if not segments:
            raise ConfigurationError("segments must contain at least one Line or Arc, got none")
        for i, seg in enumerate(segments):
            if not isinstance(seg, Line | Arc):
                raise TypeError(f"segments[{i}] must be a Line or an Arc, got {type(seg).__name__}")

        n = len(segments)
        t_start = np.empty(n)
        p_start = np.empty((n, 2))
        psi_start = np.empty(n)
        kappa = np.empty(n)
        center = np.full((n, 2), np.nan)
        p = start[:2].astype(np.float64).copy()
        psi = float(start[2])
        t = t0
        for i, seg in enumerate(segments):
            t_start[i], p_start[i], psi_start[i] = t, p, psi
            kappa[i] = seg.curvature
            if isinstance(seg, Line):
                p = p + seg.length * np.array([math.cos(psi), math.sin(psi)])
            else:
                rho = 1.0 / kappa[i]  # signed radius, > 0 for a left turn
                c = p + rho * np.array([-math.sin(psi), math.cos(psi)])
                center[i] = c
                psi = psi + seg.angle
                p = c + rho * np.array([math.sin(psi), -math.cos(psi)])
            # radius / speed * |angle| keeps e.g. 15 / 3 * 2 pi == 10 pi exact in floating point
            if isinstance(seg, Line):
                t = t + seg.length / speed
            else:
                t = t + seg.radius / speed * abs(seg.angle)

        object.__setattr__(self, "start", start)
        object.__setattr__(self, "speed", speed)
        object.__setattr__(self, "segments", segments)
        object.__setattr__(self, "t0", t0)
        object.__setattr__(self, "name", name)
        eta0 = start if self.eta0 is None else self.eta0
        nu0 = (speed, 0.0, 0.0) if self.nu0 is None else self.nu0
        object.__setattr__(self, "eta0", _vector3(eta0, "eta0"))
        object.__setattr__(self, "nu0", _vector3(nu0, "nu0"))
        object.__setattr__(self, "t_final", float(t))
        object.__setattr__(self, "_t_start", _readonly(t_start))
        object.__setattr__(self, "_p_start", _readonly(p_start))
        object.__setattr__(self, "_psi_start", _readonly(psi_start))
        object.__setattr__(self, "_kappa", _readonly(kappa))
        object.__setattr__(self, "_center", _readonly(center))

    @property
    def length(self) -> float:
        """Total path length [m]."""
        return float(sum(seg.length for seg in self.segments))

    @property
    def breakpoints(self) -> np.ndarray:
        """Interior joint times (start times of segments 2..n)."""
        return np.array(self._t_start[1:])

    def evaluate(self, t: Any) -> EvaluateResult:
        """Evaluate the path pose and its analytic derivatives; see :meth:`Trajectory.evaluate`.

        Parameters
        ----------
        t : float or array_like, shape (n,)
            Times (s); a scalar is one time.

        Returns
        -------
        eta_d, eta_d_dot, eta_d_ddot : numpy.ndarray, each shape (n, 3)
            The desired pose ``[x_d, y_d, psi_d]`` (heading continuous, not wrapped) and its
            first and second time derivatives.

        Raises
        ------
        TypeError
            If ``t`` is not numeric.
        ConfigurationError
            If ``t`` is not a finite scalar or 1-D array, or the reference is not finite at
            some ``t`` (a speed, length or radius so large that ``speed t`` or
            ``speed^2 kappa`` overflows).
        """
        t = self._as_time_array(t)
        with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported below
            eta, deta, ddeta = self._evaluate(t)
        finite = np.isfinite(eta).all(1) & np.isfinite(deta).all(1) & np.isfinite(ddeta).all(1)
        if not finite.all():
            i = int(np.argmin(finite))
            raise ConfigurationError(
                f"trajectory: {self.name!r} is not finite at t = {t[i]:.9g} s (speed "
                f"{self.speed:.6g} m/s: the distance travelled or the acceleration speed^2 kappa "
                "overflows double precision)"
            )
        return eta, deta, ddeta

    def _evaluate(self, t: np.ndarray) -> EvaluateResult:
        """The pose and its derivatives at the times ``t`` (checked by :meth:`evaluate`)."""
        k = _piece_index(t, self._t_start[1:])
        s = self.speed * (t - self._t_start[k])
        kappa = self._kappa[k]
        psi0 = self._psi_start[k]
        psi = psi0 + kappa * s
        cos_psi, sin_psi = np.cos(psi), np.sin(psi)

        xy = np.empty((t.size, 2))
        line = kappa == 0.0
        if np.any(line):
            xy[line, 0] = self._p_start[k[line], 0] + s[line] * np.cos(psi0[line])
            xy[line, 1] = self._p_start[k[line], 1] + s[line] * np.sin(psi0[line])
        arc = ~line
        if np.any(arc):
            rho = 1.0 / kappa[arc]
            xy[arc, 0] = self._center[k[arc], 0] + rho * sin_psi[arc]
            xy[arc, 1] = self._center[k[arc], 1] - rho * cos_psi[arc]

        eta = np.column_stack([xy, psi])
        v = self.speed
        deta = np.column_stack([v * cos_psi, v * sin_psi, v * kappa])
        a = v * v * kappa
        ddeta = np.column_stack([-a * sin_psi, a * cos_psi, np.zeros(t.size)])
        return eta, deta, ddeta

    def __repr__(self) -> str:
        return (
            f"SegmentTrajectory(name={self.name!r}, segments={len(self.segments)}, "
            f"speed={self.speed:.6g}, t0={self.t0:.6g}, t_final={self.t_final:.6g})"
        )

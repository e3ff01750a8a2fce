"""User-sampled trajectories, interpolated by splines."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ConfigurationError
from ._base import (
    EvaluateResult,
    Trajectory,
    _check_name,
    _numeric_array,
    _readonly,
    _rotation_transpose_apply,
    _vector3,
)

# --------------------------------------------------------------------------------------------
# user samples
# --------------------------------------------------------------------------------------------


def _samples(value: Any, param: str, n: int) -> np.ndarray:
    arr = _numeric_array(value, param)
    if arr.shape != (n, 3):
        raise ConfigurationError(
            f"{param} must have shape (len(t), 3) = ({n}, 3), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ConfigurationError(f"{param} must be finite, got non-finite values")
    return arr


@dataclass(frozen=True, eq=False, repr=False)
class ArrayTrajectory(Trajectory):
    """Trajectory interpolated from user samples.

    Prefer the constructor :meth:`from_arrays`; the dataclass constructor takes the same
    arguments and validates them identically.

    Interpolation (per component, after ``np.unwrap`` of the heading samples):

    * only ``eta_d`` given: ``scipy.interpolate.CubicSpline`` (not-a-knot), derivatives from
      the spline;
    * ``eta_d_dot`` given: cubic Hermite interpolation (``CubicHermiteSpline``) through the
      samples and slopes, so the returned ``eta_d_dot`` reproduces the given samples;
    * ``eta_d_dot`` and ``eta_d_ddot`` given: quintic Hermite interpolation
      (``BPoly.from_derivatives``) matching all three at every sample.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times, finite and strictly increasing, ``n >= 2``.
    eta_d : array_like, shape (n, 3)
        Desired poses ``[x_d, y_d, psi_d]``; the heading may be wrapped.
    eta_d_dot, eta_d_ddot : array_like, shape (n, 3), optional
        Time derivatives at the samples. ``eta_d_ddot`` requires ``eta_d_dot``.
    name : str, default "arrays"
    eta0 : array_like, shape (3,), optional
        Default initial pose; ``eta_d[0]`` if omitted.
    nu0 : array_like, shape (3,), optional
        Default initial body velocity; ``R(psi0)^T eta_d_dot(t[0])`` if omitted, with ``R`` of
        eq. (1) and ``eta_d_dot(t[0])`` the given or spline derivative.

    Attributes
    ----------
    t_final : float
        ``t[-1]``.

    Raises
    ------
    TypeError
        If an argument is not numeric or ``name`` is not a str.
    ConfigurationError
        If ``t`` is not 1-D, finite and strictly increasing with at least 2 samples, a sample
        array is not ``(len(t), 3)`` and finite, or ``eta_d_ddot`` is given without
        ``eta_d_dot``.

    Notes
    -----
    Evaluating outside ``[t[0], t[-1]]`` raises :class:`~usvcore.errors.ConfigurationError`;
    times within ``1e-9 * max(1, |t[0]|, |t[-1]|)`` of the ends are accepted (clamped) to absorb
    rounding of a simulation time grid. The returned heading is the unwrapped (continuous) one.
    """

    t: np.ndarray
    eta_d: np.ndarray
    eta_d_dot: np.ndarray | None = None
    eta_d_ddot: np.ndarray | None = None
    name: str = "arrays"
    eta0: np.ndarray = None  # type: ignore[assignment]
    nu0: np.ndarray = None  # type: ignore[assignment]
    t_final: float = field(init=False)
    _splines: tuple[Any, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        name = _check_name(self.name)
        t = _numeric_array(self.t, "t")
        if t.ndim != 1:
            raise ConfigurationError(f"t must be a 1-D array, got shape {t.shape}")
        if t.size < 2:
            raise ConfigurationError(f"t must contain at least 2 samples, got {t.size}")
        if not np.all(np.isfinite(t)):
            raise ConfigurationError("t must be finite, got non-finite values")
        steps = np.diff(t)
        if not np.all(steps > 0.0):
            i = int(np.argmax(steps <= 0.0))
            raise ConfigurationError(
                f"t must be strictly increasing, got t[{i}] = {float(t[i])!r} "
                f">= t[{i + 1}] = {float(t[i + 1])!r}"
            )
        n = t.size
        eta = _samples(self.eta_d, "eta_d", n)
        deta = None if self.eta_d_dot is None else _samples(self.eta_d_dot, "eta_d_dot", n)
        ddeta = None if self.eta_d_ddot is None else _samples(self.eta_d_ddot, "eta_d_ddot", n)
        if ddeta is not None and deta is None:
            raise ConfigurationError("eta_d_ddot requires eta_d_dot to be given as well")

        eta_u = eta.copy()
        eta_u[:, 2] = np.unwrap(eta[:, 2])
        # scipy piecewise polynomials (picklable): one vector-valued spline, or one per component.
        # Imported here: scipy.interpolate alone took most of `import usvcore`'s time.
        from scipy.interpolate import BPoly, CubicHermiteSpline, CubicSpline

        splines: tuple[Any, ...]
        if deta is None:
            splines = (CubicSpline(t, eta_u, axis=0),)
        elif ddeta is None:
            splines = (CubicHermiteSpline(t, eta_u, deta, axis=0),)
        else:
            splines = tuple(
                BPoly.from_derivatives(t, np.column_stack([eta_u[:, j], deta[:, j], ddeta[:, j]]))
                for j in range(3)
            )

        if self.eta0 is None:
            eta0 = eta[0]
        else:
            eta0 = _vector3(self.eta0, "eta0")
        if self.nu0 is None:
            deta0 = splines[0](t[0], 1) if deta is None else deta[0]
            nu0 = _rotation_transpose_apply(float(eta0[2]), deta0)
        else:
            nu0 = _vector3(self.nu0, "nu0")

        object.__setattr__(self, "name", name)
        object.__setattr__(self, "t", _readonly(t))
        object.__setattr__(self, "eta_d", _readonly(eta))
        object.__setattr__(self, "eta_d_dot", None if deta is None else _readonly(deta))
        object.__setattr__(self, "eta_d_ddot", None if ddeta is None else _readonly(ddeta))
        object.__setattr__(self, "eta0", _vector3(eta0, "eta0"))
        object.__setattr__(self, "nu0", _vector3(nu0, "nu0"))
        object.__setattr__(self, "t_final", float(t[-1]))
        object.__setattr__(self, "_splines", splines)

    @classmethod
    def from_arrays(
        cls,
        t: Any,
        eta_d: Any,
        eta_d_dot: Any = None,
        eta_d_ddot: Any = None,
        *,
        name: str = "arrays",
        eta0: Any = None,
        nu0: Any = None,
    ) -> ArrayTrajectory:
        """Build a trajectory from samples.

        Parameters
        ----------
        t : array_like, shape (n,)
            Sample times (s), finite and strictly increasing, ``n >= 2``.
        eta_d : array_like, shape (n, 3)
            Desired poses ``[x_d, y_d, psi_d]``; the heading may be wrapped.
        eta_d_dot, eta_d_ddot : array_like, shape (n, 3), optional
            Time derivatives at the samples, which select the interpolation (see the class).
            ``eta_d_ddot`` requires ``eta_d_dot``.
        name : str
            A label; default ``"arrays"``.
        eta0 : array_like, shape (3,), optional
            Default initial pose of a simulation; ``eta_d[0]`` if omitted.
        nu0 : array_like, shape (3,), optional
            Default initial body velocity; ``R(psi0)^T eta_d_dot(t[0])`` if omitted.

        Returns
        -------
        ArrayTrajectory
            The interpolating trajectory, defined on ``[t[0], t[-1]]``.

        Raises
        ------
        TypeError
            If an argument is not numeric or ``name`` is not a str.
        ConfigurationError
            If the samples are not admissible (see the class).

        Examples
        --------
        >>> import numpy as np
        >>> t = np.linspace(0.0, 10.0, 11)
        >>> eta = np.column_stack([2.0 * t, np.zeros_like(t), np.zeros_like(t)])
        >>> traj = ArrayTrajectory.from_arrays(t, eta)
        >>> traj.evaluate(2.5)[0].tolist()
        [[5.0, 0.0, 0.0]]
        """
        return cls(
            t=t,
            eta_d=eta_d,
            eta_d_dot=eta_d_dot,
            eta_d_ddot=eta_d_ddot,
            name=name,
            eta0=eta0,
            nu0=nu0,
        )

    def evaluate(self, t: Any) -> EvaluateResult:
        """Interpolate the samples; see :meth:`Trajectory.evaluate`.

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
            If ``t`` is not a finite scalar or 1-D array, or any time lies outside
            ``[t[0], t[-1]]`` (beyond the rounding tolerance).
        """
        t = self._as_time_array(t)
        lo, hi = float(self.t[0]), float(self.t[-1])
        if t.size:
            tol = 1e-9 * max(1.0, abs(lo), abs(hi))
            t_min, t_max = float(t.min()), float(t.max())
            if t_min < lo - tol or t_max > hi + tol:
                raise ConfigurationError(
                    f"t must lie within the sampled range [{lo:.9g}, {hi:.9g}] of trajectory "
                    f"{self.name!r}, got values in [{t_min:.9g}, {t_max:.9g}]"
                )
            t = np.clip(t, lo, hi)
        return self._interp(t, 0), self._interp(t, 1), self._interp(t, 2)

    def _interp(self, x: np.ndarray, order: int) -> np.ndarray:
        if len(self._splines) == 1:
            return np.asarray(self._splines[0](x, order), dtype=np.float64)
        return np.column_stack([p(x, order) for p in self._splines])

    def __repr__(self) -> str:
        return (
            f"ArrayTrajectory(name={self.name!r}, samples={self.t.size}, "
            f"t=[{self.t[0]:.6g}, {self.t[-1]:.6g}])"
        )

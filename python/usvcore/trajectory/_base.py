"""The trajectory interface and the helpers its implementations share.

Conventions: ``eta = [x, y, psi]`` in the earth frame, ``nu = [u, v, r]`` in the body frame,
``eta_dot = R(psi) nu`` with ``R`` the rotation of eq. (1). Headings returned by ``evaluate`` are
continuous (not wrapped to ``(-pi, pi]``).
"""

from __future__ import annotations

import abc
import bisect
import dataclasses
import math
import numbers
from collections.abc import Iterator
from typing import Any

import numpy as np

from ..errors import ConfigurationError

_TWO_PI = 2.0 * math.pi

EvaluateResult = tuple[np.ndarray, np.ndarray, np.ndarray]


# --------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------


def _readonly(array: np.ndarray) -> np.ndarray:
    """Return a C-contiguous float64 read-only copy of ``array``."""
    out = np.array(array, dtype=np.float64, copy=True, order="C")
    out.setflags(write=False)
    return out


def _real_scalar(value: Any, param: str, *, positive: bool = False, nonzero: bool = False) -> float:
    """Validate a finite real scalar and return it as ``float``."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise TypeError(f"{param} must be a real number, got {type(value).__name__} {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ConfigurationError(f"{param} must be finite, got {out!r}")
    if positive and not out > 0.0:
        raise ConfigurationError(f"{param} must be positive, got {out!r}")
    if nonzero and out == 0.0:
        raise ConfigurationError(f"{param} must be non-zero, got {out!r}")
    return out


def _numeric_array(value: Any, param: str) -> np.ndarray:
    """Convert ``value`` to a float64 array, raising ``TypeError`` for non-numeric input."""
    if isinstance(value, str | bytes):
        raise TypeError(f"{param} must be numeric array-like, got {type(value).__name__}")
    if isinstance(value, np.ma.MaskedArray):
        raise TypeError(
            f"{param} must be a plain array, got a masked array (its mask would be lost)"
        )
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested sequences
        raise ConfigurationError(f"{param} must be a rectangular numeric array: {exc}") from exc
    if raw.dtype.kind == "O":
        try:
            raw = raw.astype(np.float64)
        except (TypeError, ValueError) as exc:
            raise TypeError(
                f"{param} must be numeric array-like, got elements that are not real numbers"
            ) from exc
    if raw.dtype.kind not in "iuf":
        raise TypeError(f"{param} must contain real numbers, got dtype {raw.dtype}")
    return raw.astype(np.float64, copy=False)


def _vector3(value: Any, param: str) -> np.ndarray:
    """Validate a finite 3-vector and return a read-only float64 copy."""
    arr = _numeric_array(value, param)
    if arr.shape != (3,):
        raise ConfigurationError(f"{param} must have shape (3,), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigurationError(f"{param} must be finite, got {arr.tolist()}")
    return _readonly(arr)


def _check_name(name: Any) -> str:
    if not isinstance(name, str):
        raise TypeError(f"name must be a str, got {type(name).__name__}")
    return name


def _rotation_transpose_apply(psi: float, vec: np.ndarray) -> np.ndarray:
    """Return ``R(psi)^T vec`` with ``R`` the earth-from-body rotation of eq. (1)."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([c * vec[0] + s * vec[1], -s * vec[0] + c * vec[1], vec[2]])


def _values_equal(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)):
            return False
        return a.shape == b.shape and bool(np.array_equal(a, b))
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_values_equal(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


# --------------------------------------------------------------------------------------------
# abstract interface
# --------------------------------------------------------------------------------------------


class Trajectory(abc.ABC):
    """Abstract desired trajectory ``eta_d(t)``.

    Attributes
    ----------
    name : str
        Human-readable name (``"SET1"``, ``"SET2"``, ...).
    t_final : float
        Default end time of a simulation of this trajectory [s].
    eta0 : numpy.ndarray, shape (3,)
        Default initial pose ``[x, y, psi]`` of the vessel.
    nu0 : numpy.ndarray, shape (3,)
        Default initial body velocity ``[u, v, r]`` of the vessel.

    Notes
    -----
    Concrete subclasses in this module are frozen dataclasses whose array attributes are
    read-only. A user subclass must provide the four attributes above and implement
    :meth:`evaluate`; :meth:`_as_time_array` performs the standard input handling.
    Equality compares the type and all dataclass fields (arrays element-wise).
    """

    name: str
    t_final: float
    eta0: np.ndarray
    nu0: np.ndarray

    @abc.abstractmethod
    def evaluate(self, t: Any) -> EvaluateResult:
        """Evaluate the reference and its time derivatives.

        Parameters
        ----------
        t : float or array_like, shape (n,)
            Time(s) [s]. A scalar is treated as a one-element array.

        Returns
        -------
        eta_d, eta_d_dot, eta_d_ddot : numpy.ndarray, each shape (n, 3)
            Desired pose ``[x_d, y_d, psi_d]`` and its first and second time derivatives.
        """

    @property
    def _core_path(self) -> str | None:
        """Name of the path the core evaluates itself for this trajectory (``"SET1"``,
        ``"SET2"``), or None: the run is then fed samples of :meth:`evaluate`."""
        return None

    @property
    def initial_state(self) -> np.ndarray:
        """Default initial state ``[x, y, psi, u, v, r]`` (``eta0`` followed by ``nu0``)."""
        return np.concatenate([self.eta0, self.nu0])

    @staticmethod
    def _as_time_array(t: Any) -> np.ndarray:
        """Validate ``t`` and return it as a 1-D float64 array (scalars become length 1)."""
        arr = _numeric_array(t, "t")
        if arr.ndim == 0:
            arr = arr.reshape(1)
        elif arr.ndim != 1:
            raise ConfigurationError(
                f"t must be a scalar or a 1-D array, got an array of shape {arr.shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise ConfigurationError("t must be finite, got non-finite values")
        return arr

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        if not dataclasses.is_dataclass(self):
            return self is other
        return all(
            _values_equal(getattr(self, f.name), getattr(other, f.name))
            for f in dataclasses.fields(self)
            if f.compare
        )

    def __hash__(self) -> int:
        return hash((type(self).__name__, self.name, self.t_final))


def _piece_index(t: np.ndarray, interior_breaks: np.ndarray) -> np.ndarray:
    """Index ``k`` of the piece containing each time: ``b[k-1] < t <= b[k]``.

    Times before the first interior break belong to piece 0 and times after the last to the
    last piece (the first and last pieces are extended).
    """
    return np.searchsorted(interior_breaks, t, side="left")


def _pieces(
    t: np.ndarray, interior_breaks: np.ndarray
) -> Iterator[tuple[int, slice | np.ndarray, np.ndarray]]:
    """``(piece, selector, times)`` for each piece holding some of ``t`` (see :func:`_piece_index`).

    For increasing times (a simulation's stage grid) every piece is a contiguous range and the
    selector a slice, which spares the boolean masks; otherwise it is a mask.
    """
    if t.size == 0:
        return
    breaks = interior_breaks.tolist()
    first = bisect.bisect_left(breaks, float(t.min()))
    if first == bisect.bisect_left(breaks, float(t.max())):
        yield first, slice(None), t  # one piece holds them all (a short grid, say)
        return
    if bool(np.all(t[1:] >= t[:-1])):
        # Piece k holds b[k-1] < t <= b[k]: its range ends where t passes b[k].
        ends = np.searchsorted(t, interior_breaks, side="right").tolist()
        start = 0
        for piece, stop in enumerate([*ends, t.size]):
            if stop > start:
                sel = slice(start, stop)
                yield piece, sel, t[sel]
                start = stop
        return
    k = _piece_index(t, interior_breaks)
    for hit in np.flatnonzero(np.bincount(k, minlength=interior_breaks.size + 1)):
        mask = k == hit
        yield int(hit), mask, t[mask]

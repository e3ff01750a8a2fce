"""The paper's reference trajectories: SET1 (45)-(47) and SET2 (48)-(50), as printed, with
analytic first and second derivatives."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .. import _core
from ._base import EvaluateResult, Trajectory, _check_name, _vector3

# --------------------------------------------------------------------------------------------
# paper trajectories
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False, repr=False)
class PaperSet1(Trajectory):
    """SET1 of the paper, eqs. (45)-(47): line, left quarter circle, right quarter circle, line.

    ``T1 = 10``, ``T2 = 10 + 2 pi``, ``T3 = 10 + 4 pi``, ``T4 = 20 + 4 pi``; speed 3 m/s, turn
    radius 12 m, yaw rate +-0.25 rad/s on the arcs. A time with ``t <= T1`` belongs to the first
    piece, ``T1 < t <= T2`` to the second, and so on; before ``t = 0`` the first piece and after
    ``T4`` the last piece are continued. Derivatives are analytic per piece (the position and
    ``(x_d_dot, y_d_dot)`` are continuous, ``psi_d_dot`` and ``eta_d_ddot`` jump at the joints).

    Parameters
    ----------
    name : str, default "SET1"
    eta0 : array_like, shape (3,), optional
        Initial pose; default the paper's ``(30, 0, pi/2)``.
    nu0 : array_like, shape (3,), optional
        Initial body velocity; default the paper's ``(3, 0, 0)``.

    Attributes
    ----------
    t_final : float
        ``T4 = 20 + 4 pi``.

    Raises
    ------
    TypeError
        If ``name`` is not a str or ``eta0``/``nu0`` is not numeric.
    ConfigurationError
        If ``eta0`` or ``nu0`` is not 3 finite values.
    """

    T1: ClassVar[float] = 10.0
    T2: ClassVar[float] = 10.0 + 2.0 * math.pi
    T3: ClassVar[float] = 10.0 + 4.0 * math.pi
    T4: ClassVar[float] = 20.0 + 4.0 * math.pi
    _BREAKS: ClassVar[np.ndarray] = np.array([T1, T2, T3])

    name: str = "SET1"
    eta0: np.ndarray = None  # type: ignore[assignment]
    nu0: np.ndarray = None  # type: ignore[assignment]
    t_final: float = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", _check_name(self.name))
        eta0 = (30.0, 0.0, math.pi / 2.0) if self.eta0 is None else self.eta0
        nu0 = (3.0, 0.0, 0.0) if self.nu0 is None else self.nu0
        object.__setattr__(self, "eta0", _vector3(eta0, "eta0"))
        object.__setattr__(self, "nu0", _vector3(nu0, "nu0"))
        object.__setattr__(self, "t_final", self.T4)

    @property
    def breakpoints(self) -> np.ndarray:
        """Interior joint times ``(T1, T2, T3)``."""
        return self._BREAKS.copy()

    def evaluate(self, t: Any) -> EvaluateResult:
        """Evaluate eqs. (45)-(47) with analytic derivatives (see :meth:`Trajectory.evaluate`).

        Computed by the core (``usvcore_core::trajectory``), the code a run on SET1 evaluates at
        its RK4 stage times, so these are, bit for bit, the values the run tracks.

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
            If ``t`` is not a finite scalar or 1-D array.
        """
        return _core.paper_path("SET1", self._as_time_array(t))

    @property
    def _core_path(self) -> str | None:
        """The core's name of this path, unless a subclass changed :meth:`evaluate`."""
        return "SET1" if type(self).evaluate is PaperSet1.evaluate else None

    def __repr__(self) -> str:
        return f"PaperSet1(name={self.name!r}, t_final={self.t_final:.6g})"


@dataclass(frozen=True, eq=False, repr=False)
class PaperSet2(Trajectory):
    """SET2 of the paper, eqs. (48)-(50): a figure eight of two full circles of radius 15 m.

    ``T1 = 10 pi``, ``T2 = 20 pi``; speed 3 m/s, yaw rate -0.2 rad/s (clockwise circle about
    ``(0, -15)``) then +0.2 rad/s (counter-clockwise circle about ``(0, 15)``). The heading of the
    second piece, ``0.2 (t - T1) - 2 pi``, is continuous with the first, so ``psi_d`` runs from 0
    to ``-2 pi`` and back to 0. Boundary convention and extension as in :class:`PaperSet1`.

    Parameters
    ----------
    name : str, default "SET2"
    eta0 : array_like, shape (3,), optional
        Initial pose; default the paper's ``(0, 0, 0)``.
    nu0 : array_like, shape (3,), optional
        Initial body velocity; default the paper's ``(3, 0, 0)``.

    Attributes
    ----------
    t_final : float
        ``T2 = 20 pi``.

    Raises
    ------
    TypeError
        If ``name`` is not a str or ``eta0``/``nu0`` is not numeric.
    ConfigurationError
        If ``eta0`` or ``nu0`` is not 3 finite values.
    """

    T1: ClassVar[float] = 10.0 * math.pi
    T2: ClassVar[float] = 20.0 * math.pi
    _BREAKS: ClassVar[np.ndarray] = np.array([T1])

    name: str = "SET2"
    eta0: np.ndarray = None  # type: ignore[assignment]
    nu0: np.ndarray = None  # type: ignore[assignment]
    t_final: float = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", _check_name(self.name))
        eta0 = (0.0, 0.0, 0.0) if self.eta0 is None else self.eta0
        nu0 = (3.0, 0.0, 0.0) if self.nu0 is None else self.nu0
        object.__setattr__(self, "eta0", _vector3(eta0, "eta0"))
        object.__setattr__(self, "nu0", _vector3(nu0, "nu0"))
        object.__setattr__(self, "t_final", self.T2)

    @property
    def breakpoints(self) -> np.ndarray:
        """Interior joint times ``(T1,)``."""
        return self._BREAKS.copy()

    def evaluate(self, t: Any) -> EvaluateResult:
        """Evaluate eqs. (48)-(50) with analytic derivatives (see :meth:`Trajectory.evaluate`).

        Computed by the core, the code a run on SET2 evaluates at its RK4 stage times.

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
            If ``t`` is not a finite scalar or 1-D array.
        """
        return _core.paper_path("SET2", self._as_time_array(t))

    @property
    def _core_path(self) -> str | None:
        """The core's name of this path, unless a subclass changed :meth:`evaluate`."""
        return "SET2" if type(self).evaluate is PaperSet2.evaluate else None

    def __repr__(self) -> str:
        return f"PaperSet2(name={self.name!r}, t_final={self.t_final:.6g})"


def set1() -> PaperSet1:
    """The SET1 trajectory of eqs. (45)-(47) with the paper's initial state.

    Returns
    -------
    PaperSet1
        SET1; ``usvcore.get_trajectory("SET1")`` returns a shared instance of it.
    """
    return PaperSet1()


def set2() -> PaperSet2:
    """The SET2 trajectory of eqs. (48)-(50) with the paper's initial state.

    Returns
    -------
    PaperSet2
        SET2; ``usvcore.get_trajectory("SET2")`` returns a shared instance of it.
    """
    return PaperSet2()

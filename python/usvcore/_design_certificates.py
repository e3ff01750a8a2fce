"""What an observer gain H guarantees, computed with numpy only: :class:`ObserverDesign`, the
checks of the inputs (gamma of (29), M of (4), H) and the certificates of a given H, the margins
of (29) and (29'), the decay rate of V_d (27) from (D) and the eigenvalues of the error dynamics
(25) (:mod:`usvcore.design`'s docstring derives them).

:func:`usvcore.design.observer_gain` finds an H; this module says what any H gives
(:func:`evaluate_gain`, :func:`decay_rate`) and whether it meets a design's requirements
(:class:`_Requirements`). It does not import cvxpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from .errors import DesignError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ObserverDesign:
    """An observer gain H and what it guarantees. All arrays are read-only.

    Built by :func:`observer_gain` and :func:`evaluate_gain`; the constructor's parameters are its
    attributes.

    Parameters
    ----------
    h : ndarray, shape (3, 3)
        H of (20)-(21); pass it as ``usvcore.DobSmc(h=design.h)`` (or ``h=design``).
    gain : ndarray, shape (3, 3)
        The observer gain ``L = H^-1 M^-1`` (20).
    eigenvalues : ndarray, shape (3,), complex
        Eigenvalues of ``-L``, the error dynamics (25), slowest (largest real part) first.
    margin : float
        ``min eig(H + H^T - gamma)``, the margin of (29) as printed.
    margin_corrected : float
        ``min eig(G H + H^T G^T - gamma)`` with ``G = M^-T Ms``: the margin of (29'), the
        condition that gives ``V_d' <= -d~^T gamma d~`` for a non-symmetric M. Equal to
        ``margin`` when M is symmetric.
    decay_rate : float
        The largest alpha with ``V_d' <= -alpha V_d`` (27) for every d~ (``d' = 0``).
    slowest_rate : float
        ``min Re eig(L)``: the asymptotic exponential rate of ``||d~||``
        (``>= decay_rate / 2``).
    gain_norm : float
        ``||L||_2``, the spectral norm.
    gamma : ndarray, shape (3, 3)
        The gamma of (29) the design was made for.
    mass_matrix : ndarray, shape (3, 3)
        The M used.
    method : str
        ``"center"``, ``"fastest"``, ``"paper"`` or ``"given"`` (:func:`evaluate_gain`).
    solver : str or None
        The cvxpy solver that produced H (None for ``"paper"`` and ``"given"``).
    status : str
        The solver's final status (``"optimal"``...), or ``"fixed"`` when nothing was solved.
    gain_bound : float or None
        The bound on ``||L||_2`` the design honoured.
    min_decay_rate : float or None
        The lower bound on ``decay_rate`` the design honoured.
    restoration : float
        Fraction of the way H was moved towards the analytic center to pass the numpy checks
        (0.0 when the solver's answer passed as it was).
    notes : tuple of str
        Solver warnings, what was done about them (tolerances, polish, fallback) and the numpy
        optimality check.
    optimality : float or None
        The method's optimality measure, recomputed with numpy on the returned H:
        ``"center"``, the Newton decrement of the log-det barrier (0 at the exact center,
        ``<=`` :data:`CENTER_DECREMENT`); ``"fastest"``, the relative gap between the dual upper
        bound on the decay rate and the certified rate, less the back-off (``<=``
        :data:`FASTEST_GAP`); None for ``"paper"`` and ``"given"``.
    """

    h: FloatArray
    gain: FloatArray
    eigenvalues: NDArray[np.complex128]
    margin: float
    margin_corrected: float
    decay_rate: float
    slowest_rate: float
    gain_norm: float
    gamma: FloatArray
    mass_matrix: FloatArray
    method: str
    solver: str | None
    status: str
    gain_bound: float | None = None
    min_decay_rate: float | None = None
    restoration: float = 0.0
    notes: tuple[str, ...] = field(default_factory=tuple)
    optimality: float | None = None

    @property
    def time_constant(self) -> float:
        """``1 / slowest_rate``: time constant of the slowest observer mode (s)."""
        return 1.0 / self.slowest_rate


def _readonly(a: NDArray[Any]) -> NDArray[Any]:
    out = np.array(a)
    out.setflags(write=False)
    return out


def _gamma_matrix(gamma: ArrayLike) -> FloatArray:
    """gamma of (29) as a symmetric positive-definite 3x3 matrix."""
    try:
        g = np.array(gamma, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DesignError(f"gamma: expected numbers, got {gamma!r}") from exc
    if not np.all(np.isfinite(g)):
        raise DesignError(f"gamma is not finite: {g.tolist()}")
    if g.ndim == 0:
        g = float(g) * np.eye(3)
    elif g.shape == (3,):
        g = np.diag(g)
    elif g.shape != (3, 3):
        raise DesignError(
            f"gamma: expected a scalar, 3 values (diagonal) or a 3x3 matrix, got shape {g.shape}"
        )
    if not np.allclose(g, g.T, rtol=0.0, atol=1e-12 * max(1.0, float(np.abs(g).max()))):
        raise DesignError(f"gamma is not symmetric: {g.tolist()}")
    g = (g + g.T) / 2.0
    lam = float(np.linalg.eigvalsh(g).min())
    if not lam > 0.0:
        raise DesignError(
            f"gamma is not positive definite: smallest eigenvalue {lam:.6g} <= 0 "
            f"(gamma = {g.tolist()}); (29) needs gamma > 0"
        )
    return g


def _mass_from_vessel(vessel: Any) -> FloatArray:
    if isinstance(vessel, str):
        from .vessel import get_vessel  # lazy: the vessel presets need the compiled core

        return np.asarray(get_vessel(vessel).mass_matrix(), dtype=np.float64)
    mass = getattr(vessel, "mass_matrix", None)
    if callable(mass):
        return np.asarray(mass(), dtype=np.float64)
    try:
        return np.array(vessel, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DesignError(
            "vessel: expected 'paper', 'cybership2', a usvcore.Vessel or a 3x3 mass matrix, "
            f"got {type(vessel).__name__}"
        ) from exc


def _check_mass(m: FloatArray) -> FloatArray:
    """Validate M of (4): finite, 3x3, invertible, with a positive-definite symmetric part."""
    if m.shape != (3, 3):
        raise DesignError(f"mass matrix M: expected shape (3, 3), got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise DesignError(f"mass matrix M is not finite: {m.tolist()}")
    sv = np.linalg.svd(m, compute_uv=False)
    if not sv[-1] > 1e-12 * sv[0]:
        raise DesignError(
            f"mass matrix M is singular: singular values {sv.tolist()}; "
            "L = H^-1 M^-1 (20) does not exist"
        )
    lam = float(np.linalg.eigvalsh((m + m.T) / 2.0).min())
    if not lam > 0.0:
        raise DesignError(
            f"mass matrix M has a symmetric part that is not positive definite (smallest "
            f"eigenvalue {lam:.6g}): V_d (27) is then not a Lyapunov function"
        )
    return m


def mass_matrix_of(vessel: Any) -> FloatArray:
    """M of (4) from ``"paper"``, ``"cybership2"``, a Vessel or a 3x3 array, validated.

    Parameters
    ----------
    vessel : str, Vessel, object with ``mass_matrix()`` or (3, 3) array_like
        Source of M: a preset name, anything with a ``mass_matrix()`` method, or M itself.

    Returns
    -------
    ndarray, shape (3, 3)
        M (float64).

    Raises
    ------
    ConfigurationError
        An unknown preset name.
    DesignError
        If ``vessel`` is none of the above, or M is not 3x3, not finite, singular, or its
        symmetric part is not positive definite.
    """
    return _check_mass(_mass_from_vessel(vessel))


def _positive(name: str, value: float | None) -> float | None:
    if value is None:
        return None
    x = float(value)
    if not (math.isfinite(x) and x > 0.0):
        raise DesignError(f"{name}: must be a finite number > 0, got {value!r}")
    return x


def _inv(a: FloatArray) -> FloatArray:
    return np.asarray(np.linalg.inv(a), dtype=np.float64)


def _structure(m: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(Ms, M^-1, G = M^-T Ms)``."""
    ms = (m + m.T) / 2.0
    m_inv = _inv(m)
    return ms, m_inv, m_inv.T @ ms


def _sym_min_eig(a: FloatArray) -> float:
    return float(np.linalg.eigvalsh((a + a.T) / 2.0).min())


def _decay_from_q(q: FloatArray, ms: FloatArray, g: FloatArray) -> float:
    a = q.T @ g + g.T @ q
    return float(scipy.linalg.eigh((a + a.T) / 2.0, ms, eigvals_only=True).min())


def decay_rate(h: ArrayLike, vessel: Any = "paper") -> float:
    """The largest certified decay rate of V_d (27): ``V_d' <= -alpha V_d`` for every d~.

    ``alpha`` is the smallest generalised eigenvalue of ``(Q^T G + G^T Q, Ms)`` with
    ``Q = H^-1``, ``G = M^-T Ms`` (module docstring, item 3). It assumes ``d' = 0``.

    Parameters
    ----------
    h : scalar, (3,) or (3, 3)
        Observer matrix H (scalar -> h I, vector -> diag).
    vessel : str, Vessel or (3, 3) array
        Source of M.

    Returns
    -------
    float
        alpha (negative if V_d is not decreasing in some direction).

    Raises
    ------
    ConfigurationError
        An unknown vessel preset name.
    DesignError
        H is not a finite scalar, 3 values or 3x3 matrix, or is singular; or M is invalid (as
        :func:`mass_matrix_of`).
    ValueError
        ``h`` holds something that is not a number (numpy's conversion error).
    """
    m = mass_matrix_of(vessel)
    ms, _, g = _structure(m)
    return _decay_from_q(_inv(_h_matrix(h)), ms, g)


def _h_matrix(h: ArrayLike) -> FloatArray:
    hh = np.array(getattr(h, "h", h), dtype=np.float64)
    if hh.ndim == 0:
        hh = float(hh) * np.eye(3)
    elif hh.shape == (3,):
        hh = np.diag(hh)
    if hh.shape != (3, 3) or not np.all(np.isfinite(hh)):
        raise DesignError(
            f"h: expected a finite scalar, 3 values or a 3x3 matrix, got {hh.tolist()}"
        )
    sv = np.linalg.svd(hh, compute_uv=False)
    if not sv[-1] > 1e-12 * sv[0]:
        raise DesignError(f"h: H must be invertible, singular values {sv.tolist()}")
    return hh


def _design(
    h: FloatArray,
    m: FloatArray,
    gamma: FloatArray,
    *,
    method: str,
    solver: str | None,
    status: str,
    gain_bound: float | None,
    min_decay_rate: float | None,
    restoration: float = 0.0,
    notes: tuple[str, ...] = (),
    optimality: float | None = None,
) -> ObserverDesign:
    ms, m_inv, g = _structure(m)
    q = _inv(h)
    gain = q @ m_inv
    eig = np.linalg.eigvals(-gain).astype(np.complex128)
    eig = eig[np.lexsort((eig.imag, -eig.real))]
    return ObserverDesign(
        h=_readonly(h),
        gain=_readonly(gain),
        eigenvalues=_readonly(eig),
        margin=_sym_min_eig(h + h.T - gamma),
        margin_corrected=_sym_min_eig(g @ h + h.T @ g.T - gamma),
        decay_rate=_decay_from_q(q, ms, g),
        slowest_rate=float(-eig.real.max()),
        gain_norm=float(np.linalg.norm(gain, 2)),
        gamma=_readonly(gamma),
        mass_matrix=_readonly(m),
        method=method,
        solver=solver,
        status=status,
        gain_bound=gain_bound,
        min_decay_rate=min_decay_rate,
        restoration=restoration,
        notes=notes,
        optimality=optimality,
    )


def evaluate_gain(h: ArrayLike, vessel: Any = "paper", gamma: ArrayLike = 0.1) -> ObserverDesign:
    """Certificates of a given H (no optimisation): margins of (29)/(29'), decay rate, eigenvalues.

    Parameters
    ----------
    h : scalar, (3,), (3, 3) or an object with ``.h``
        Observer matrix H.
    vessel : str, Vessel or (3, 3) array
        Source of M.
    gamma : scalar, (3,) or (3, 3)
        gamma of (29).

    Returns
    -------
    ObserverDesign
        With ``method="given"``, ``solver=None``, ``status="fixed"``.

    Raises
    ------
    ConfigurationError
        An unknown vessel preset name.
    DesignError
        H is not a finite scalar, 3 values or 3x3 matrix, or is singular; gamma is not a
        finite, symmetric, positive-definite scalar, 3 values or 3x3 matrix; or M is invalid
        (as :func:`mass_matrix_of`).
    ValueError
        ``h`` holds something that is not a number (numpy's conversion error).
    """
    m = mass_matrix_of(vessel)
    return _design(
        _h_matrix(h),
        m,
        _gamma_matrix(gamma),
        method="given",
        solver=None,
        status="fixed",
        gain_bound=None,
        min_decay_rate=None,
    )


def _violations(
    d: ObserverDesign, symmetric: bool, gain_bound: float | None, min_decay: float | None
) -> list[str]:
    out = []
    if d.margin < 0.0:
        out.append(f"(29) H + H^T >= gamma fails, margin {d.margin:.6g}")
    if not symmetric and d.margin_corrected < 0.0:
        out.append(f"(29') G H + H^T G^T >= gamma fails, margin {d.margin_corrected:.6g}")
    if gain_bound is not None and d.gain_norm > gain_bound:
        out.append(f"||L||_2 = {d.gain_norm:.6g} > gain_bound = {gain_bound:.6g}")
    if min_decay is not None and d.decay_rate < min_decay:
        out.append(f"decay rate {d.decay_rate:.6g} < min_decay_rate = {min_decay:.6g}")
    return out


@dataclass(frozen=True)
class _Requirements:
    """What a design must meet: (29) and, for a non-symmetric M, (29') for ``gamma``, and the
    optional bounds on ``||L||_2`` and on the decay rate."""

    m: FloatArray
    gamma: FloatArray
    gain_bound: float | None
    min_decay_rate: float | None

    @property
    def symmetric(self) -> bool:
        return bool(np.array_equal(self.m, self.m.T))

    def design(self, h: FloatArray, **kw: Any) -> ObserverDesign:
        """The certificates of ``h`` under these requirements (``kw``: as :func:`_design`)."""
        return _design(
            h,
            self.m,
            self.gamma,
            gain_bound=self.gain_bound,
            min_decay_rate=self.min_decay_rate,
            **kw,
        )

    def violations(self, d: ObserverDesign) -> list[str]:
        return _violations(d, self.symmetric, self.gain_bound, self.min_decay_rate)

    def passes(self, q: FloatArray) -> bool:
        """Whether ``H = Q^-1`` meets every requirement, by the numpy checks."""
        try:
            h = _inv(q)
        except np.linalg.LinAlgError:
            return False
        if not np.all(np.isfinite(h)):
            return False
        return not self.violations(self.design(h, method="", solver=None, status=""))

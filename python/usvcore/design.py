r"""Observer gain H of the disturbance observer (19)-(21) by LMI, (25)-(31).

The observer (19) with ``L = H^-1 M^-1`` (20) has the estimation-error dynamics (23)-(25)::

    d~' = d' - L d~,        L = H^-1 M^-1 = (M H)^-1                               (25)

(``d' = 0`` under Assumption 1). The paper certifies it with the Lyapunov function (27) and asks
for any H with ``H + H^T >= gamma`` (29), written in ``Q = H^-1`` as the LMI (31). This module
chooses one H for a stated reason (``method``) and reports what that H guarantees.

Derivation (what holds for a non-symmetric M)
---------------------------------------------
Write ``Ms = (M + M^T)/2`` (positive definite for every physical vessel; checked) and
``G = M^-T Ms`` (``G = I`` when M is symmetric).

1. The quadratic form (27) only sees the symmetric part of ``H^T M H``::

       V_d = d~^T H^T M H d~ = d~^T H^T Ms H d~  > 0   for d~ != 0.

2. Along (25) with ``d' = 0``::

       V_d' = 2 d~^T H^T Ms H d~' = -2 d~^T H^T Ms M^-1 d~ = -d~^T (G H + H^T G^T) d~.

   The paper's (28), ``V_d' = -d~^T (H + H^T) d~``, uses ``M^-T M = I``: it is exact only for a
   symmetric M. Table 1 as printed gives ``m23 = 1.1948 != m32 = 1.0948``, so for the ``paper``
   vessel the condition that really gives ``V_d' <= -d~^T gamma d~`` is

       G H + H^T G^T >= gamma                                                     (29')

   which in Q (congruence with Q, then a Schur complement as in (30)-(31)) is the LMI

       [[Q^T G + G^T Q, Q^T], [Q, gamma^-1]] >= 0.                                (31')

   Every designed H here satisfies (29) as printed *and* (29'); both margins are reported.

3. Decay-rate certificate. ``V_d' <= -alpha V_d`` for all d~ iff
   ``G H + H^T G^T >= alpha H^T Ms H``. This is quadratic in H, but the congruence with
   ``Q = H^-1`` turns it into

       Q^T G + G^T Q >= alpha Ms,                                                  (D)

   which is *jointly linear* in ``(Q, alpha)`` because M is a constant. So the largest
   certified rate of a given H is the smallest generalised eigenvalue of
   ``(Q^T G + G^T Q, Ms)``, and maximising alpha over Q is a semidefinite program. V_d decays
   like ``exp(-alpha t)``, hence ``||d~|| <= sqrt(cond) exp(-alpha t / 2)``, and therefore
   ``alpha <= 2 min Re eig(L) <= 2 ||L||_2``.

4. Gain bound. ``||L||_2 = ||Q M^-1||_2 <= ell`` is the LMI
   ``[[ell I, Q M^-1], [(Q M^-1)^T, ell I]] >= 0``. The observer feeds the measured velocity
   through ``P = H^-1 nu`` (21) and ``L``; a larger gain amplifies measurement noise.

5. The set of (31) is bounded. With ``W = gamma^1/2 Q gamma^1/2``, (31) is equivalent to
   ``W + W^T - W^T W >= 0``, i.e. ``||I - W||_2 <= 1``: a spectral-norm ball around
   ``Q = gamma^-1``. Hence ``||H^-1||_2 <= 2 / lambda_min(gamma)`` and
   ``||L||_2 <= 2 ||M^-1||_2 / lambda_min(gamma)`` on the whole LMI set: this is the bound within
   which ``"center"`` is the analytic center when no ``gain_bound`` is given. The set is always
   strictly feasible (``Q = c M`` for small ``c > 0`` satisfies (31), (31') and any gain bound),
   so the design is infeasible only when ``min_decay_rate`` asks for more than the other
   constraints allow.

Methods
-------
``"center"``
    The analytic center of the LMI set: maximise the sum of ``log det`` of the slack matrices of
    (31), (31') (if M is not symmetric), the gain bound (if ``gain_bound``) and (D) with
    ``alpha = min_decay_rate`` (if given). The set is bounded by item 5 (and by ``gain_bound``
    when given). For a symmetric M and no further bounds the center is exactly ``H = gamma``.
``"fastest"``
    The largest certified decay rate alpha of V_d (27): maximise alpha subject to (D), (31),
    (31') and ``||L||_2 <= gain_bound``. The maximiser is not unique (a face of the set), so a
    second stage picks, among the H with ``alpha >= (1 - 1e-4) alpha*``, the one of least
    ``||L||_F`` (strictly convex, so unique and solver-independent). For symmetric M and
    ``gamma``: ``alpha* = min(2 ell, 4 / lambda_max(gamma^1/2 M gamma^1/2))``, with
    ``L = alpha/2 I``.
``"paper"``
    The published ``H = 0.1309 I``, checked against (29), (29') and the optional bounds.

Solvers, and what is checked after them
---------------------------------------
Clarabel (default), SCS as fallback, both through cvxpy. Solver warnings are recorded in
``notes``, not raised, and nothing a solver returns is taken on trust:

* ``"center"``: the analytic-center problem is solved with Clarabel tolerances of 1e-12 (retried
  at the defaults if that fails). An ``optimal`` or ``optimal_inaccurate`` answer is only a
  starting point: it is *polished* by damped Newton steps on the smooth barrier
  ``phi(Q) = -sum log det S_i(Q)`` (the slacks above, affine in Q, built with numpy), from the
  solver's point if it is strictly inside the set. The optimality condition of the center is
  ``grad phi = 0``; its scale-free measure is the Newton decrement
  ``lambda = (grad^T hess^-1 grad)^1/2``, reported as ``optimality``. ``phi`` is
  self-concordant, so ``||Q - Q*||_hess <= lambda / (1 - lambda)`` for ``lambda < 1``: the
  distance to the exact center follows from ``lambda`` (:data:`CENTER_DECREMENT` is the
  target). A solver point that cannot be polished to it (not strictly feasible, or Newton
  stalls) makes the next solver run.
* ``"fastest"``: the decay-rate problem's answer is certified with numpy: weak duality with
  the solver's dual matrices ``Z_i`` (projected on the PSD cone) gives an upper bound on alpha*
  valid for every feasible Q (the stationarity residual is charged against the bound of item 5
  on the set), and the certified rate of the returned H must be within
  :data:`FASTEST_GAP` of it, relative, besides the documented back-off. ``optimality`` is that
  relative gap. An ``optimal_inaccurate`` answer is accepted only if the solver reports
  residuals and gap below :data:`INACCURATE_ACCEPT` (SCS does); otherwise the next tolerance
  set, then the next solver, is tried.
* Both: margins of (29)/(29') and the bounds with numpy eigenvalues; a point that misses them
  by round-off is moved along the segment towards the (strictly interior) analytic center until
  it passes (the set is convex in Q); the fraction moved is reported as ``restoration``.

For the paper's ``gamma = 0.1 I`` see ``docs/observer_design.md`` for the numbers.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import cvxpy as cp
import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ._settings import defaults
from .errors import DesignError

__all__ = ["ObserverDesign", "decay_rate", "evaluate_gain", "mass_matrix_of", "observer_gain"]

Method = Literal["center", "fastest", "paper"]
FloatArray = NDArray[np.float64]

#: The paper's H (Section IV.A): Matlab's feasp answer to (31) for gamma = 0.1 I (defined in
#: the core, ``rust/core/src/controller/dobsmc.rs``).
H_PAPER: float = defaults("dobsmc")["h"][0][0]

#: Relative back-off of the decay rate in the second stage of ``"fastest"``.
FASTEST_BACKOFF = 1e-4

#: Newton decrement at which the polished analytic center is accepted. With ``lambda <= 1e-9``
#: the self-concordance bound puts Q within ``1e-9`` of the exact center in the barrier's own
#: metric (about ``1e-9 / sqrt(smallest Hessian eigenvalue)`` in Frobenius norm); round-off
#: in the 6x6 slacks stops Newton near 1e-13.
CENTER_DECREMENT = 1e-9

#: Largest accepted relative gap ``(bound - alpha) / bound`` between the numpy dual bound on the
#: maximum decay rate and the certified rate of the returned ``"fastest"`` H, beyond the
#: back-off :data:`FASTEST_BACKOFF` it is allowed by construction.
FASTEST_GAP = 1e-5

#: Solvers tried when ``solver=None``, in order.
DEFAULT_SOLVERS: tuple[str, ...] = ("CLARABEL", "SCS")

#: Options passed to each solver unless the caller overrides them.
SOLVER_DEFAULTS: dict[str, dict[str, Any]] = {
    "CLARABEL": {},
    "SCS": {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 200_000},
}

#: Tighter tolerances, for the analytic-center problem first and as a retry of the others: the
#: center's objective is flat at the optimum, so the solver's center is only as accurate as the
#: square root of its duality gap (hence the Newton polish, :func:`_polish_center`).
CENTER_TOLERANCES: dict[str, dict[str, Any]] = {
    "CLARABEL": {
        "tol_gap_abs": 1e-12,
        "tol_gap_rel": 1e-12,
        "tol_feas": 1e-12,
        "tol_ktratio": 1e-10,
    },
}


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


# ---------------------------------------------------------------------------------------------
# Input handling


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


# ---------------------------------------------------------------------------------------------
# Certificates computed with numpy only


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


# ---------------------------------------------------------------------------------------------
# The convex programs


def _sym(x: cp.Expression) -> cp.Expression:
    return (x + x.T) / 2


class _Lmis:
    """The LMIs of the design in the variable Q = H^-1 (module docstring)."""

    def __init__(
        self,
        m: FloatArray,
        gamma: FloatArray,
        gain_bound: float | None,
        min_decay: float | None,
    ) -> None:
        self.ms, self.m_inv, self.g = _structure(m)
        self.symmetric = bool(np.array_equal(m, m.T))
        self.gamma_inv = _inv(gamma)
        self.gain_bound = gain_bound
        self.min_decay = min_decay
        self.q = cp.Variable((3, 3), name="Q")

    def _schur(self, a: FloatArray) -> cp.Expression:
        # [[Q^T A + A^T Q, Q^T], [Q, gamma^-1]]: (31) for A = I, (31') for A = G.
        q = self.q
        return _sym(cp.bmat([[q.T @ a + a.T @ q, q.T], [q, self.gamma_inv]]))

    def slacks(self) -> list[cp.Expression]:
        """Matrices that must be PSD; their log det is the barrier of the set."""
        out = [self._schur(np.eye(3))]
        if not self.symmetric:
            out.append(self._schur(self.g))
        if self.gain_bound is not None:
            lq = self.q @ self.m_inv
            ell = self.gain_bound * np.eye(3)
            out.append(_sym(cp.bmat([[ell, lq], [lq.T, ell]])))
        if self.min_decay is not None:
            out.append(self.decay_slack(self.min_decay))
        return out

    def decay_slack(self, alpha: float | cp.Expression) -> cp.Expression:
        """Slack of (D): ``Q^T G + G^T Q - alpha Ms``."""
        q = self.q
        return _sym(q.T @ self.g + self.g.T @ q) - alpha * self.ms

    def center(self) -> cp.Problem:
        slacks = self.slacks()
        return cp.Problem(cp.Maximize(sum(cp.log_det(s) for s in slacks)), [s >> 0 for s in slacks])

    def fastest(self) -> tuple[cp.Problem, cp.Variable]:
        """Maximise alpha; the constraints are those of :meth:`np_slacks` with ``alpha``."""
        alpha = cp.Variable(name="alpha")
        cons = [s >> 0 for s in self.slacks()] + [self.decay_slack(alpha) >> 0]
        return cp.Problem(cp.Maximize(alpha), cons), alpha

    def least_gain(self, alpha: float) -> cp.Problem:
        cons = [s >> 0 for s in self.slacks()] + [self.decay_slack(alpha) >> 0]
        return cp.Problem(cp.Minimize(cp.norm(self.q @ self.m_inv, "fro")), cons)

    def np_slacks(self, q: FloatArray, alpha: float | None = None) -> list[FloatArray]:
        """The slacks of :meth:`slacks` (and of (D) at ``alpha`` if given) in numpy, same order."""

        def sym(a: FloatArray) -> FloatArray:
            return (a + a.T) / 2.0

        def schur(a: FloatArray) -> FloatArray:
            return sym(np.block([[q.T @ a + a.T @ q, q.T], [q, self.gamma_inv]]))

        def decay(x: float) -> FloatArray:
            return sym(q.T @ self.g + self.g.T @ q) - x * self.ms

        out = [schur(np.eye(3))]
        if not self.symmetric:
            out.append(schur(self.g))
        if self.gain_bound is not None:
            lq = q @ self.m_inv
            ell = self.gain_bound * np.eye(3)
            out.append(sym(np.block([[ell, lq], [lq.T, ell]])))
        if self.min_decay is not None:
            out.append(decay(self.min_decay))
        if alpha is not None:
            out.append(decay(alpha))
        return out

    def q_norm_bound(self) -> float:
        """``||Q||_F <= 2 sqrt(3) / lambda_min(gamma)`` on the whole set of (31) (item 5)."""
        return 2.0 * math.sqrt(3.0) * float(np.linalg.eigvalsh(self.gamma_inv).max())

    def alpha_bound(self) -> float:
        """``alpha <= 2 ||L||_2 <= 2 ||Q||_2 ||M^-1||_2`` on the set (items 3, 5)."""
        return 2.0 * self.q_norm_bound() * float(np.linalg.norm(self.m_inv, 2))


class _Affine:
    """Symmetric matrices affine in ``x``: ``S_i(x) = C_i + sum_k x_k A_ik``, from a function.

    The function is linear in x up to its constant, so the coefficients are its values at 0 and
    at the unit vectors (exact up to round-off).
    """

    def __init__(self, fn: Callable[[FloatArray], list[FloatArray]], n: int) -> None:
        self.c = fn(np.zeros(n))
        unit = [fn(e) for e in np.eye(n)]
        self.a = [np.stack([u[i] - c for u in unit]) for i, c in enumerate(self.c)]

    def at(self, x: FloatArray) -> list[FloatArray]:
        return [c + np.tensordot(x, a, axes=1) for c, a in zip(self.c, self.a, strict=True)]

    def barrier(self, x: FloatArray) -> float | None:
        """``-sum log det S_i(x)``, or None outside the interior (a Cholesky fails)."""
        total = 0.0
        for s in self.at(x):
            try:
                chol = np.linalg.cholesky(s)
            except np.linalg.LinAlgError:
                return None
            total -= 2.0 * float(np.log(np.diag(chol)).sum())
        return total

    def derivatives(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Gradient and Hessian of the barrier at an interior x."""
        n = x.size
        grad, hess = np.zeros(n), np.zeros((n, n))
        for s, a in zip(self.at(x), self.a, strict=True):
            chol = np.linalg.cholesky(s)
            # B_k = L^-1 A_k L^-T: grad_k = -tr B_k, hess_kl = <B_k, B_l>.
            half = np.linalg.solve(chol, a)  # (n, p, p): L^-1 A_k
            b = np.linalg.solve(chol, np.swapaxes(half, 1, 2))
            grad -= np.trace(b, axis1=1, axis2=2)
            flat = b.reshape(n, -1)
            hess += flat @ flat.T
        return grad, hess


@dataclass(frozen=True)
class _Polished:
    q: FloatArray
    decrement: float  # Newton decrement at q
    decrement0: float  # ... at the starting point
    steps: int
    distance: float  # bound on ||Q - Q*||_F from self-concordance


def _newton_decrement(aff: _Affine, x: FloatArray) -> tuple[float, FloatArray, float]:
    grad, hess = aff.derivatives(x)
    hess = (hess + hess.T) / 2.0
    step = np.asarray(-np.linalg.solve(hess, grad), dtype=np.float64)
    lam = math.sqrt(max(float(-grad @ step), 0.0))
    return lam, step, float(np.linalg.eigvalsh(hess).min())


def _polish_center(lmis: _Lmis, q0: FloatArray | None, max_steps: int = 60) -> _Polished | None:
    """Damped Newton on the barrier of the center problem from ``q0`` (None if not interior).

    The barrier is self-concordant, so damped Newton from any interior point converges, and
    quadratically near the center; it stops at :data:`CENTER_DECREMENT` / 1e3 or when round-off
    stops the decrease.
    """
    if q0 is None or not np.all(np.isfinite(q0)):
        return None
    aff = _Affine(lambda x: lmis.np_slacks(x.reshape(3, 3)), 9)
    x = np.asarray(q0, dtype=np.float64).ravel().copy()
    f = aff.barrier(x)
    if f is None:
        return None
    lam, step, mu = _newton_decrement(aff, x)
    lam0, steps = lam, 0
    while steps < max_steps and lam > CENTER_DECREMENT * 1e-3:
        t = 1.0 if lam < 0.25 else 1.0 / (1.0 + lam)  # damped phase, then full steps
        while True:
            f_new = aff.barrier(x + t * step)
            if f_new is not None and f_new <= f - 0.25 * t * lam * lam + 1e-15 * abs(f):
                break
            t /= 2.0
            if t < 1e-10:
                break
        if t < 1e-10:
            break
        x, f, steps = x + t * step, float(f_new), steps + 1  # type: ignore[arg-type]
        lam_new, step, mu = _newton_decrement(aff, x)
        if lam_new >= lam and lam < CENTER_DECREMENT:
            lam = lam_new
            break  # at the round-off floor
        lam = lam_new
    distance = lam / (1.0 - lam) / math.sqrt(mu) if lam < 1.0 and mu > 0.0 else math.inf
    return _Polished(x.reshape(3, 3), lam, lam0, steps, distance)


def _center_decrement(lmis: _Lmis, q: FloatArray) -> float:
    """Newton decrement of the center's barrier at q (inf outside the interior)."""
    aff = _Affine(lambda x: lmis.np_slacks(x.reshape(3, 3)), 9)
    if aff.barrier(q.ravel()) is None:
        return math.inf
    return _newton_decrement(aff, q.ravel())[0]


def _decay_dual_bound(lmis: _Lmis, problem: cp.Problem, alpha_at_least: float) -> float | None:
    """Upper bound on the maximum decay rate from the solver's duals, by weak duality in numpy.

    For ``max alpha`` s.t. ``S_i(x) >= 0`` (x = (Q, alpha)) and any PSD ``Z_i``, every feasible
    x with ``alpha >= alpha_at_least`` has
    ``alpha <= sum <Z_i, C_i> + x^T r``, ``r = e_alpha + sum A_i^*(Z_i)``; with the bounds of
    ``||Q||_F`` and alpha on the set, ``x^T r`` is bounded. None if the duals are missing.
    """
    duals = []
    for con in problem.constraints:
        z = con.dual_value
        if z is None:
            return None
        z = np.asarray(z, dtype=np.float64)
        z = (z + z.T) / 2.0
        w, v = np.linalg.eigh(z)
        duals.append((v * np.clip(w, 0.0, None)) @ v.T)  # nearest PSD matrix

    def fn(x: FloatArray) -> list[FloatArray]:
        return lmis.np_slacks(x[:9].reshape(3, 3), float(x[9]))

    aff = _Affine(fn, 10)
    if len(aff.c) != len(duals):
        return None
    r = np.zeros(10)
    r[9] = 1.0
    base = 0.0
    for c, a, z in zip(aff.c, aff.a, duals, strict=True):
        base += float(np.sum(c * z))
        r += np.tensordot(a, z, axes=([1, 2], [0, 1]))
    a_hi = lmis.alpha_bound()
    slack_q = float(np.linalg.norm(r[:9])) * lmis.q_norm_bound()
    slack_alpha = max(r[9] * alpha_at_least, r[9] * a_hi)
    return base + slack_q + slack_alpha

    def least_gain(self, alpha: float) -> cp.Problem:
        cons = [s >> 0 for s in self.slacks()] + [self.decay_slack(alpha) >> 0]
        return cp.Problem(cp.Minimize(cp.norm(self.q @ self.m_inv, "fro")), cons)


class _SolverFailed(Exception):
    pass


class _Infeasible(Exception):
    pass


#: An ``optimal_inaccurate`` answer is accepted only if the solver reports primal and dual
#: residuals and duality gap below this (relative to ``1 + |objective|``); only SCS reports them.
INACCURATE_ACCEPT = 1e-6


def _residuals_small(problem: cp.Problem) -> str | None:
    """The residuals as text if the solver reported them and they are small, else None."""
    extra = getattr(problem.solver_stats, "extra_stats", None)
    info = extra.get("info") if isinstance(extra, dict) else None
    if not isinstance(info, dict):
        return None
    try:
        scale = 1.0 + abs(float(info["pobj"]))
        vals = {k: abs(float(info[k])) for k in ("res_pri", "res_dual", "gap")}
    except (KeyError, TypeError, ValueError):
        return None
    if all(v <= INACCURATE_ACCEPT * scale for v in vals.values()):
        return ", ".join(f"{k} = {v:.2g}" for k, v in vals.items())
    return None


def _run(
    problem: cp.Problem,
    solver: str,
    attempts: list[dict[str, Any]],
    what: str,
    *,
    polish: bool = False,
) -> tuple[str, tuple[str, ...]]:
    """Solve with the first options in ``attempts`` that give an answer; (status, notes).

    With ``polish`` (the analytic center, which :func:`_polish_center` refines), an
    ``optimal_inaccurate`` point is an answer too. Raises _Infeasible if the solver certifies
    infeasibility, _SolverFailed otherwise.
    """
    notes: tuple[str, ...] = ()
    tried = []
    for options in attempts:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                problem.solve(solver=solver, **options)
            except cp.error.SolverError as exc:
                tried.append(f"SolverError: {exc}")
                continue
        notes += tuple(f"{solver} ({what}): {w.message}" for w in caught)
        status = str(problem.status)
        if status == "infeasible":
            raise _Infeasible(f"{solver} reports {status} for the {what}")
        if status == "optimal":
            return status, notes
        if status == "optimal_inaccurate" and polish:
            if all(v.value is not None for v in problem.variables()):
                return status, notes + (
                    f"{solver} ({what}): status {status!r}, its point only starts the Newton "
                    "polish",
                )
        if status == "optimal_inaccurate":
            residuals = _residuals_small(problem)
            if residuals is not None:
                return status, notes + (f"{solver} ({what}): accepted, {residuals}",)
        tried.append(f"status {status!r}")
    raise _SolverFailed(f"{solver} failed on the {what} ({'; '.join(tried)})")


def _solvers(solver: str | None) -> list[str]:
    installed = {s.upper() for s in cp.installed_solvers()}
    if solver is None:
        usable = [s for s in DEFAULT_SOLVERS if s in installed]
        if not usable:
            raise DesignError(
                "solver missing: neither CLARABEL nor SCS is installed for cvxpy "
                f"(installed: {sorted(installed)}); pip install clarabel scs"
            )
        return usable
    name = str(solver).upper()
    if name not in installed:
        raise DesignError(
            f"solver missing: {solver!r} is not installed for cvxpy "
            f"(installed: {sorted(installed)})"
        )
    return [name]


def _restore(
    q_opt: FloatArray,
    q_int: FloatArray,
    check: Callable[[FloatArray], bool],
) -> tuple[FloatArray, float] | None:
    """Smallest theta with check((1 - theta) q_opt + theta q_int); None if q_int fails too."""
    if check(q_opt):
        return q_opt, 0.0
    if not check(q_int):
        return None
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = (lo + hi) / 2.0
        if check((1.0 - mid) * q_opt + mid * q_int):
            hi = mid
        else:
            lo = mid
    return (1.0 - hi) * q_opt + hi * q_int, hi


def observer_gain(
    vessel: Any = "paper",
    gamma: ArrayLike = 0.1,
    *,
    method: Method = "center",
    solver: str | None = None,
    gain_bound: float | None = None,
    min_decay_rate: float | None = None,
    solver_options: Mapping[str, Any] | None = None,
) -> ObserverDesign:
    """Design the observer matrix H of (20)-(21) from the LMI (29)-(31).

    Parameters
    ----------
    vessel : {"paper", "cybership2"}, Vessel or array_like (3, 3)
        Where M (4) comes from: a preset name, a ``usvcore.Vessel`` (anything with
        ``.mass_matrix()``) or the matrix itself. M may be non-symmetric (the paper's is).
    gamma : scalar, (3,) or (3, 3)
        gamma of (29): a scalar (gamma I), a vector (diagonal) or a symmetric positive-definite
        matrix. Paper: 0.1.
    method : {"center", "fastest", "paper"}
        How to pick one H from the LMI set (module docstring).
    solver : str, optional
        cvxpy solver name. Default: Clarabel, falling back to SCS if Clarabel fails.
    gain_bound : float, optional
        Upper bound on ``||L||_2`` (spectral norm). Constrains ``"center"`` and ``"fastest"``,
        checked for ``"paper"``.
    min_decay_rate : float, optional
        Lower bound on the certified decay rate of V_d (27). Constrains ``"center"`` and
        ``"fastest"``, checked for ``"paper"``.
    solver_options : mapping, optional
        Keyword arguments for ``cvxpy.Problem.solve`` (override :data:`SOLVER_DEFAULTS`).

    Returns
    -------
    ObserverDesign
        H, L, eigenvalues of -L, margins of (29) and (29'), decay rate, solver and status.
        Its ``h`` satisfies (29) and (29') with margin >= 0 as computed by numpy.

    Raises
    ------
    DesignError
        gamma not positive definite (or not symmetric/finite/3x3); M singular, non-finite or with
        an indefinite symmetric part; an infeasible design (``min_decay_rate`` too large for the
        other constraints, or the paper's H failing a check); a solver that is missing or fails.
    """
    g = _gamma_matrix(gamma)
    m = mass_matrix_of(vessel)
    ell = _positive("gain_bound", gain_bound)
    a_min = _positive("min_decay_rate", min_decay_rate)
    symmetric = bool(np.array_equal(m, m.T))

    def finish(h: FloatArray, **kw: Any) -> ObserverDesign:
        return _design(h, m, g, gain_bound=ell, min_decay_rate=a_min, **kw)

    if method == "paper":
        d = finish(H_PAPER * np.eye(3), method="paper", solver=None, status="fixed")
        bad = _violations(d, symmetric, ell, a_min)
        if bad:
            raise DesignError(
                "infeasible: the paper's H = 0.1309 I does not meet the requirements: "
                + "; ".join(bad)
            )
        return d
    if method not in ("center", "fastest"):
        raise DesignError(f"method must be 'center', 'fastest' or 'paper', got {method!r}")

    def check(q: FloatArray) -> bool:
        try:
            h = _inv(q)
        except np.linalg.LinAlgError:
            return False
        if not np.all(np.isfinite(h)):
            return False
        return not _violations(
            finish(h, method=method, solver=None, status=""), symmetric, ell, a_min
        )

    failures: list[str] = []
    for name in _solvers(solver):
        base = {**SOLVER_DEFAULTS.get(name, {}), **dict(solver_options or {})}
        tight = {
            **SOLVER_DEFAULTS.get(name, {}),
            **CENTER_TOLERANCES.get(name, {}),
            **dict(solver_options or {}),
        }
        lmis = _Lmis(m, g, ell, a_min)
        optimality: float
        bound = math.nan  # the dual bound of "fastest"
        try:
            center = lmis.center()
            status, notes = _run(
                center,
                name,
                [tight, base] if tight != base else [base],
                "analytic-center problem",
                polish=True,
            )
            raw = lmis.q.value
            pol = _polish_center(lmis, None if raw is None else np.asarray(raw, dtype=np.float64))
            if pol is None:
                raise _SolverFailed(
                    f"{name}: its analytic center is not strictly inside the LMI set, "
                    "so it cannot be polished"
                )
            if not pol.decrement <= CENTER_DECREMENT:
                raise _SolverFailed(
                    f"{name}: Newton polish of its analytic center stalled at decrement "
                    f"{pol.decrement:.3g} > {CENTER_DECREMENT:g} after {pol.steps} steps"
                )
            q_c = pol.q
            notes += (
                f"analytic center polished by {pol.steps} Newton steps on the log-det barrier: "
                f"Newton decrement {pol.decrement0:.3g} at {name}'s point, {pol.decrement:.3g} "
                f"after; ||Q - Q*||_F <= {pol.distance:.3g}",
            )
            if method == "center":
                q_opt = q_c
            else:
                fastest, alpha = lmis.fastest()
                try:
                    status, more = _run(
                        fastest,
                        name,
                        [base, tight] if tight != base else [base],
                        "maximum-decay-rate problem",
                    )
                    notes += more
                    q_1 = np.asarray(lmis.q.value, dtype=np.float64)
                    fix = _restore(q_1, q_c, check)
                    if fix is None:
                        raise _SolverFailed(f"{name}: the analytic center fails the numpy checks")
                    # Certified rate of a verified point, backed off so that the second stage is
                    # strictly feasible.
                    alpha_star = _decay_from_q(fix[0], lmis.ms, lmis.g)
                    dual = _decay_dual_bound(lmis, fastest, alpha_star)
                    if dual is None:
                        raise _SolverFailed(f"{name}: no dual solution for the decay-rate bound")
                    bound = dual
                    notes += (
                        f"maximum decay rate alpha* = {alpha_star:.10g} "
                        f"(solver: {float(np.asarray(alpha.value)):.10g}); numpy dual bound "
                        f"alpha* <= {bound:.10g}",
                    )
                    least = lmis.least_gain(alpha_star * (1.0 - FASTEST_BACKOFF))
                    status, more = _run(
                        least,
                        name,
                        [base, tight] if tight != base else [base],
                        "least-gain problem",
                    )
                    notes += more
                except _Infeasible as exc:
                    # The analytic center exists, so these problems are feasible.
                    raise _SolverFailed(f"{exc}, although the analytic center exists") from None
                q_opt = np.asarray(lmis.q.value, dtype=np.float64)
        except _Infeasible as exc:
            raise DesignError(
                "infeasible: no H satisfies (31)"
                + ("" if symmetric else ", (31')")
                + (f", ||L||_2 <= {ell:g}" if ell is not None else "")
                + (f" and decay rate >= {a_min:g}" if a_min is not None else "")
                + f" for gamma = {g.tolist()} ({exc})"
            ) from None
        except _SolverFailed as exc:
            failures.append(str(exc))
            continue
        fix = _restore(q_opt, q_c, check)
        if fix is None:
            failures.append(f"{name}: its answer fails the numpy checks of (29)/(29')/bounds")
            continue
        q_fin, theta = fix
        # The method's own optimality condition, on the H that is returned.
        if method == "center":
            optimality = _center_decrement(lmis, q_fin)
            ok = optimality <= CENTER_DECREMENT
            what = f"Newton decrement {optimality:.3g} (accepted <= {CENTER_DECREMENT:g})"
        else:
            rate = _decay_from_q(q_fin, lmis.ms, lmis.g)
            optimality = max(0.0, (bound - rate) / bound - FASTEST_BACKOFF)
            ok = optimality <= FASTEST_GAP
            what = (
                f"decay rate {rate:.10g} is {optimality:.3g} (relative, beyond the back-off "
                f"{FASTEST_BACKOFF:g}) below the dual bound; accepted <= {FASTEST_GAP:g}"
            )
        if not ok:
            failures.append(f"{name}: its answer fails the optimality check: {what}")
            continue
        notes = tuple(f"fallback: {f}" for f in failures) + notes
        notes += (
            f"numpy check: (29) margin {_sym_min_eig(_inv(q_fin) + _inv(q_fin).T - g):.6g}; "
            + what,
        )
        return finish(
            _inv(q_fin),
            method=method,
            solver=name,
            status=status,
            restoration=theta,
            notes=notes,
            optimality=optimality,
        )
    raise DesignError("solver failed: " + "; ".join(failures))

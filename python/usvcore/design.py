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

Where the parts are: the LMIs and their numpy twins in :mod:`usvcore._design_lmis`, the solve
and the checks after it in :mod:`usvcore._design_solve`, :class:`ObserverDesign` and the
certificates of a given H in :mod:`usvcore._design_certificates` (numpy only); this module
chooses H (:func:`observer_gain`) and names the public items of all three.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from ._design_certificates import FloatArray as FloatArray
from ._design_certificates import (
    ObserverDesign,
    _decay_from_q,
    _gamma_matrix,
    _inv,
    _positive,
    _Requirements,
    _sym_min_eig,
    decay_rate,
    evaluate_gain,
    mass_matrix_of,
)
from ._design_lmis import _Lmis
from ._design_solve import (
    CENTER_DECREMENT,
    _center_decrement,
    _decay_dual_bound,
    _Infeasible,
    _polish_center,
    _restore,
    _run,
    _SolverFailed,
    _solvers,
)
from ._design_solve import CENTER_TOLERANCES as CENTER_TOLERANCES
from ._design_solve import DEFAULT_SOLVERS as DEFAULT_SOLVERS
from ._design_solve import INACCURATE_ACCEPT as INACCURATE_ACCEPT
from ._design_solve import SOLVER_DEFAULTS as SOLVER_DEFAULTS
from ._settings import defaults
from .errors import DesignError

__all__ = ["ObserverDesign", "decay_rate", "evaluate_gain", "mass_matrix_of", "observer_gain"]

Method = Literal["center", "fastest", "paper"]

#: The paper's H (Section IV.A): Matlab's feasp answer to (31) for gamma = 0.1 I (defined in
#: the core, ``rust/core/src/controller/dobsmc.rs``).
H_PAPER: float = defaults("dobsmc")["h"][0][0]

#: Relative back-off of the decay rate in the second stage of ``"fastest"``.
FASTEST_BACKOFF = 1e-4

#: Largest accepted relative gap ``(bound - alpha) / bound`` between the numpy dual bound on the
#: maximum decay rate and the certified rate of the returned ``"fastest"`` H, beyond the
#: back-off :data:`FASTEST_BACKOFF` it is allowed by construction.
FASTEST_GAP = 1e-5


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
    req = _Requirements(
        m, g, _positive("gain_bound", gain_bound), _positive("min_decay_rate", min_decay_rate)
    )
    if method == "paper":
        return _paper_design(req)
    if method not in ("center", "fastest"):
        raise DesignError(f"method must be 'center', 'fastest' or 'paper', got {method!r}")
    failures: list[str] = []
    for name in _solvers(solver):
        try:
            answer = _solve(req, method, name, solver_options)
        except _Infeasible as exc:
            ell, a_min = req.gain_bound, req.min_decay_rate
            raise DesignError(
                "infeasible: no H satisfies (31)"
                + ("" if req.symmetric else ", (31')")
                + (f", ||L||_2 <= {ell:g}" if ell is not None else "")
                + (f" and decay rate >= {a_min:g}" if a_min is not None else "")
                + f" for gamma = {g.tolist()} ({exc})"
            ) from None
        except _SolverFailed as exc:
            failures.append(str(exc))
            continue
        return req.design(
            _inv(answer.q),
            method=method,
            solver=name,
            status=answer.status,
            restoration=answer.restoration,
            notes=tuple(f"fallback: {f}" for f in failures) + answer.notes,
            optimality=answer.optimality,
        )
    raise DesignError("solver failed: " + "; ".join(failures))


def _paper_design(req: _Requirements) -> ObserverDesign:
    """``method="paper"``: the published H, checked against the requirements."""
    d = req.design(H_PAPER * np.eye(3), method="paper", solver=None, status="fixed")
    bad = req.violations(d)
    if bad:
        raise DesignError(
            f"infeasible: the paper's H = {H_PAPER} I does not meet the requirements: "
            + "; ".join(bad)
        )
    return d


@dataclass(frozen=True)
class _Answer:
    """One solver's design, checked: ``Q = H^-1`` and what the returned design reports."""

    q: FloatArray
    restoration: float
    status: str
    notes: tuple[str, ...]
    optimality: float


def _solve(
    req: _Requirements, method: str, name: str, solver_options: Mapping[str, Any] | None
) -> _Answer:
    """The design of ``method`` with solver ``name``: the analytic center, then (``"fastest"``)
    the largest decay rate and the least gain at it, every answer checked with numpy.

    Raises _Infeasible if the solver certifies the LMI set empty, _SolverFailed if this solver's
    answer cannot be used (the next solver is tried).
    """
    base = {**SOLVER_DEFAULTS.get(name, {}), **dict(solver_options or {})}
    tight = {
        **SOLVER_DEFAULTS.get(name, {}),
        **CENTER_TOLERANCES.get(name, {}),
        **dict(solver_options or {}),
    }
    lmis = _Lmis(req.m, req.gamma, req.gain_bound, req.min_decay_rate)
    q_c, status, notes = _analytic_center(lmis, name, [tight, base] if tight != base else [base])
    bound = math.nan  # the dual bound of "fastest"
    if method == "center":
        q_opt = q_c
    else:
        q_opt, bound, status, more = _fastest(
            lmis, name, [base, tight] if tight != base else [base], q_c, req
        )
        notes += more
    fix = _restore(q_opt, q_c, req.passes)
    if fix is None:
        raise _SolverFailed(f"{name}: its answer fails the numpy checks of (29)/(29')/bounds")
    q_fin, theta = fix
    optimality, ok, what = _optimality(method, lmis, q_fin, bound)
    if not ok:
        raise _SolverFailed(f"{name}: its answer fails the optimality check: {what}")
    notes += (
        f"numpy check: (29) margin {_sym_min_eig(_inv(q_fin) + _inv(q_fin).T - req.gamma):.6g}; "
        + what,
    )
    return _Answer(q_fin, theta, status, notes, optimality)


def _analytic_center(
    lmis: _Lmis, name: str, attempts: list[dict[str, Any]]
) -> tuple[FloatArray, str, tuple[str, ...]]:
    """The analytic center of the LMI set, polished by Newton to :data:`CENTER_DECREMENT`:
    ``(Q, solver status, notes)``."""
    status, notes = _run(lmis.center(), name, attempts, "analytic-center problem", polish=True)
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
    notes += (
        f"analytic center polished by {pol.steps} Newton steps on the log-det barrier: "
        f"Newton decrement {pol.decrement0:.3g} at {name}'s point, {pol.decrement:.3g} "
        f"after; ||Q - Q*||_F <= {pol.distance:.3g}",
    )
    return pol.q, status, notes


def _fastest(
    lmis: _Lmis,
    name: str,
    attempts: list[dict[str, Any]],
    q_c: FloatArray,
    req: _Requirements,
) -> tuple[FloatArray, float, str, tuple[str, ...]]:
    """``"fastest"``: the largest certified decay rate, bounded from above by the duals, then
    the least gain at that rate less :data:`FASTEST_BACKOFF`: ``(Q, dual bound, status, notes)``.
    """
    fastest, alpha = lmis.fastest()
    try:
        _, notes = _run(fastest, name, attempts, "maximum-decay-rate problem")
        q_1 = np.asarray(lmis.q.value, dtype=np.float64)
        fix = _restore(q_1, q_c, req.passes)
        if fix is None:
            raise _SolverFailed(f"{name}: the analytic center fails the numpy checks")
        # Certified rate of a verified point, backed off so that the second stage is strictly
        # feasible.
        alpha_star = _decay_from_q(fix[0], lmis.ms, lmis.g)
        bound = _decay_dual_bound(lmis, fastest, alpha_star)
        if bound is None:
            raise _SolverFailed(f"{name}: no dual solution for the decay-rate bound")
        notes += (
            f"maximum decay rate alpha* = {alpha_star:.10g} "
            f"(solver: {float(np.asarray(alpha.value)):.10g}); numpy dual bound "
            f"alpha* <= {bound:.10g}",
        )
        least = lmis.least_gain(alpha_star * (1.0 - FASTEST_BACKOFF))
        status, more = _run(least, name, attempts, "least-gain problem")
        notes += more
    except _Infeasible as exc:
        # The analytic center exists, so these problems are feasible.
        raise _SolverFailed(f"{exc}, although the analytic center exists") from None
    return np.asarray(lmis.q.value, dtype=np.float64), bound, status, notes


def _optimality(method: str, lmis: _Lmis, q: FloatArray, bound: float) -> tuple[float, bool, str]:
    """The method's own optimality condition on the H that is returned: ``(measure, accepted,
    as text)``."""
    if method == "center":
        optimality = _center_decrement(lmis, q)
        what = f"Newton decrement {optimality:.3g} (accepted <= {CENTER_DECREMENT:g})"
        return optimality, optimality <= CENTER_DECREMENT, what
    rate = _decay_from_q(q, lmis.ms, lmis.g)
    optimality = max(0.0, (bound - rate) / bound - FASTEST_BACKOFF)
    what = (
        f"decay rate {rate:.10g} is {optimality:.3g} (relative, beyond the back-off "
        f"{FASTEST_BACKOFF:g}) below the dual bound; accepted <= {FASTEST_GAP:g}"
    )
    return optimality, optimality <= FASTEST_GAP, what

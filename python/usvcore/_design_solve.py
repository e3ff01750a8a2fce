"""Solving the LMIs of the observer design (:mod:`usvcore._design_lmis`), and what is checked
after a solver with numpy: the solvers tried and their options, an answer accepted only with
its status (or small residuals), the Newton polish of the analytic center on the log-det
barrier, the dual bound on the largest decay rate, and the move of a point that misses a check
by round-off towards the analytic center (:mod:`usvcore.design`'s docstring, "Solvers, and what
is checked after them").
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

from ._design_certificates import FloatArray
from ._design_lmis import _Lmis
from .errors import DesignError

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

#: Newton decrement at which the polished analytic center is accepted. With ``lambda <= 1e-9``
#: the self-concordance bound puts Q within ``1e-9`` of the exact center in the barrier's own
#: metric (about ``1e-9 / sqrt(smallest Hessian eigenvalue)`` in Frobenius norm); round-off
#: in the 6x6 slacks stops Newton near 1e-13.
CENTER_DECREMENT = 1e-9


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

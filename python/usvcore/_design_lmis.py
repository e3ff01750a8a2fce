"""The LMIs of the observer design in the variable ``Q = H^-1``: (31), (31') for a
non-symmetric M, the gain bound and the decay-rate condition (D) (:mod:`usvcore.design`'s
docstring, items 2-5), as cvxpy problems (the analytic center, the largest decay rate, the
least gain at a given rate) and, for the checks after a solver, the same slack matrices in
numpy.
"""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np

from ._design_certificates import FloatArray, _inv, _structure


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

r"""Numerical stability certificates of a DOB-SMC run: the Theorem of Section III.C, (27)-(41).

``certify(result)`` evaluates along a simulated C3 run

- ``V_s = 1/2 s^T M s`` with ``s = K e + e'``, ``e' = R(psi) nu - eta_d'`` (15), (33);
- ``V_d = d~^T H^T M H d~`` (27) with ``d~ = d - d^`` (true minus estimated disturbance);
- ``V_m = V_s + V_d`` (33), and ``V_m'`` by finite differences of the recorded samples;

and checks the Theorem's three statements:

1. the hypothesis (38), ``||eps|| > ||M R(psi) M^-1 d~(0)||``;
2. outside the boundary layer (``||s|| > Delta``), ``V_m' <= 0`` (37)-(39);
3. inside it (``||s|| <= Delta``), the bound (32)/(41)
   ``V_m(t) <= exp(-sigma t) V(0) + mu / sigma (1 - exp(-sigma t))``.

How the paper's quantities are read (the proof is loose; this is the reading used)
-----------------------------------------------------------------------------------
Write ``Ms = (M + M^T)/2``, ``N = Ms M^-1``, ``G = M^-T Ms``, ``P = H^T Ms H``, ``E = diag(eps)``.
The closed loop of (3), (17) and (19) gives (``form="exact"``; the printed form is equal for the
paper's scalar gains)::

    M s' = -E sat(s) - C(nu) s + M R M^-1 d~                                     (35)

so that, exactly (``d/dt (s^T M s / 2) = s^T Ms s'``)::

    V_s' = s^T N (-E sat(s) - C s + M R M^-1 d~)
    V_d' = -d~^T (G H + H^T G^T) d~ + 2 d~^T P d'                                 (derived)

The paper's (36) instead has ``s^T (-E sat(s) - C s + M R M^-1 d~) - d~^T (H + H^T) d~``. The two
agree when M is symmetric (``N = G = I``; then ``s^T C s = 0`` because C of (5) is skew) *and*
``d' = 0`` (Assumption 1). Table 1 as printed makes M non-symmetric, and the paper's own
disturbance (43) is not constant; :attr:`Certificate.identity_error_paper` and
:attr:`Certificate.identity_error_derived` integrate both expressions along the run and measure
how far they drift from the recorded ``V_m``. A derived drift above ``1e-3 max V_m`` is noted:
the records are then not an accurate solution (e.g. ``dt`` beyond RK4's stability limit for the
boundary-layer dynamics).

(38)
    ``||eps||`` is read as ``min_i eps_i`` (what ``s^T E sat(s) >= min(eps) ||s||`` needs; equal
    to ``||eps||_2`` for the paper's ``eps = 100 I``). ``psi`` is free in (38), and the proof uses
    it for all t, so the right-hand side is the maximum over the run's headings
    ``max_t ||M R(psi(t)) M^-1 d~(0)||``. The proof also assumes ``||d~(t)|| <= ||d~(0)||``, which
    V_d' <= 0 does not give (V_d is a weighted norm) and which ``d' != 0`` can break; the
    certificate reports it and the quantity the proof really needs,
    ``max_t ||M R M^-1 d~(t)||`` (``margin_38_run``).
V_m' <= 0 outside the layer
    Central differences ``D_h`` of the recorded ``V_m`` (``numpy.gradient``, second order). The
    tolerance at each sample is ``|D_2h - D_h|`` (``D_2h``: the same stencil with every other
    sample; about three times the truncation error of ``D_h`` where V_m is smooth, larger at the
    kinks of sat) plus ``tol * max|V_m'|``. The four samples whose stencils straddle a
    discontinuity of ``eta_d'`` (at the trajectory's breakpoints; the paper assumes ``eta_d'``
    continuous, but SET1 and SET2 change the heading rate abruptly, so s and V_m jump there)
    are left out of the check and listed in :attr:`Certificate.discontinuities`.
sigma and mu of (40)-(41), "printed" reading
    (40) writes ``-(eps/Delta) s^T s + ... = -sigma V_m + mu`` with
    ``mu = s^T M R M^-1 d~ - d~^T gamma d~``. No constant sigma gives
    ``(eps/Delta) s^T s >= sigma V_m`` (V_m contains V_d, and s can vanish while d~ does not);
    the only constant reading is ``(eps/Delta) s^T s >= sigma V_s``, i.e.
    ``sigma = 2 min(eps) / (Delta lambda_max(Ms))``; mu, a function of time in (40), is taken as
    its supremum over the stretch in the layer. The bound is evaluated as printed, with
    ``V_s(t_a)`` (``V_s(0)`` in (32)) at the start ``t_a`` of each stretch in the layer.
    ``gamma`` defaults to ``H + H^T``, the largest gamma (29) allows (the most favourable to the
    paper).
sigma and mu, "derived" reading (what holds)
    In the layer ``sat(s) = s / Delta``, and the two exact derivatives above give
    ``V_m' + sigma V_m <= mu(t)`` with ``sigma = min(sigma_s, alpha)``, where
    ``sigma_s = (2/Delta) lambda_min(sym(N E), Ms)`` (generalised eigenvalue; equals the printed
    sigma for symmetric M and scalar eps), ``alpha`` is the certified decay rate of V_d
    (:func:`usvcore.design.decay_rate`), and
    ``mu(t) = s^T N (M R M^-1 d~ - C s) + 2 d~^T P d'``. (For ``form="printed"`` the law gives
    ``s' = -E M^-1 sat(s) - M^-1 C s + R M^-1 d~ + (K R - R K) nu``: ``N E`` becomes
    ``Ms E M^-1`` and mu gains ``s^T Ms (K R - R K) nu``.) With ``mu = sup mu(t)`` over the
    stretch, the comparison lemma gives (32) with ``V_m(t_a)`` in place of ``V_s(0)``. This
    bound is checked against the recorded V_m with tolerance ``tol * max V_m``; it is what
    :attr:`Certificate.passed` uses.

``passed`` is ``hypothesis_38_holds and decrease_outside_holds and bound_holds``. Every claim of
the paper that the run contradicts is listed in :attr:`Certificate.paper_discrepancies`.

The series along the run (V_s, V_d, V_m and the terms of (35)-(40)) are computed in
:mod:`usvcore._stability_loop`; this module checks the three statements on them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._design_certificates import decay_rate
from ._stability_loop import (
    FloatArray,
    _discontinuities,
    _fmt_times,
    _gen_min_eig,
    _integrated_drift,
    _Loop,
    _loop,
    _quad,
    _readonly,
    _rotate,
    _stretches,
)
from .controllers import DobSmc
from .errors import ConfigurationError
from .simulation import SimulationResult

__all__ = ["Certificate", "certify"]


@dataclass(frozen=True)
class Certificate:
    """What the Theorem of Section III.C guarantees for one run, checked numerically.

    Arrays are read-only, one entry per recorded sample (``A[i]`` at ``t[i]``). Times of
    violations are arrays of sample times (empty when the statement held).

    Built by :func:`certify`; the constructor's parameters are its attributes.

    Parameters
    ----------
    passed : bool
        ``hypothesis_38_holds and decrease_outside_holds and bound_holds``.
    hypothesis_38_holds : bool
        (38): ``min(eps) > max_t ||M R(psi(t)) M^-1 d~(0)||``.
    epsilon_min : float
        ``min_i eps_i``, the ``||eps||`` of (38).
    term_38 : float
        ``max_t ||M R(psi(t)) M^-1 d~(0)||``.
    term_38_at_start : float
        ``||M R(psi(0)) M^-1 d~(0)||``.
    margin_38 : float
        ``epsilon_min - term_38`` (> 0 when (38) holds).
    margin_38_run : float
        ``epsilon_min - max_t ||M R(psi(t)) M^-1 d~(t)||``: the condition the proof needs.
    decrease_outside_holds : bool
        ``V_m' <= 0`` (within the tolerance) at every checked sample with ``||s|| > Delta``.
    n_outside : int
        Number of checked samples outside the boundary layer (0: the statement is vacuous).
    decrease_violations : ndarray
        Times where ``V_m' > tolerance`` outside the layer.
    max_vm_dot_outside : float
        ``max V_m'`` over the checked samples outside the layer (nan if none).
    bound_holds : bool
        The derived bound (32) with ``sigma``, ``mu`` (module docstring) held in the layer.
    bound_violations : ndarray
        Times in the layer where ``V_m`` exceeded the derived bound.
    bound_margin : float
        ``min (bound - V_m)`` over the samples in the layer (nan if none).
    sigma, mu : float
        The derived sigma and mu (mu: the largest over the stretches in the layer).
    sigma_s : float
        ``(2/Delta) lambda_min(sym(N E), Ms)``, the rate of the ``-eps/Delta s^T s`` term.
    observer_decay_rate : float
        alpha, the certified decay rate of V_d (27).
    bound_printed_holds : bool
        (32) as printed: ``V_m <= exp(-sigma_p t) V_s(t_a) + mu_p / sigma_p (1 - exp(-sigma_p t))``.
    bound_printed_violations : ndarray
        Times where the printed bound failed.
    bound_printed_margin : float
        ``min (bound_printed - V_m)`` over the samples in the layer.
    sigma_printed, mu_printed : float
        ``2 min(eps) / (Delta lambda_max(Ms))`` and the largest supremum of the paper's
        ``mu(t) = s^T M R M^-1 d~ - d~^T gamma d~`` over the stretches in the layer.
    identity_error_paper, identity_error_derived : float
        ``max |V_m(t) - V_m(t_a) - integral_{t_a}^t V_m'(expression)|`` (trapezoidal, restarted
        at every discontinuity t_a), for the paper's (36) with (28) and for the derived
        expression. The derived one closes to the integration error; the paper's does not when
        M is non-symmetric or ``d' != 0``.
    fd_error : float
        The largest finite-difference tolerance ``|D_2h - D_h|`` over the checked samples (0.0
        when no sample could be checked; ``notes`` then says so).
    d_tilde_bounded_by_initial : bool
        Whether ``||d~(t)|| <= ||d~(0)||`` held (the proof assumes it).
    max_d_dot : float
        ``max_t ||d'(t)||`` (Assumption 1 asks for 0).
    discontinuities : ndarray, shape (k, 2)
        ``[time, ||jump of eta_d'||]`` of the reference's discontinuities within the run.
    t, v_s, v_d, v_m, v_m_dot, s_norm : ndarray
        The series along the run (``v_m_dot`` from finite differences).
    in_layer : ndarray of bool
        ``||s|| <= Delta``.
    gamma : ndarray, shape (3, 3)
        The gamma used in the printed mu.
    tol : float
        The relative tolerance used.
    paper_discrepancies : tuple of str
        The paper's claims that this run contradicts, with the numbers.
    notes : tuple of str
        Other remarks (diverged run, form of the control law...).
    """

    passed: bool
    hypothesis_38_holds: bool
    epsilon_min: float
    term_38: float
    term_38_at_start: float
    margin_38: float
    margin_38_run: float
    decrease_outside_holds: bool
    n_outside: int
    decrease_violations: FloatArray
    max_vm_dot_outside: float
    bound_holds: bool
    bound_violations: FloatArray
    bound_margin: float
    sigma: float
    mu: float
    sigma_s: float
    observer_decay_rate: float
    bound_printed_holds: bool
    bound_printed_violations: FloatArray
    bound_printed_margin: float
    sigma_printed: float
    mu_printed: float
    identity_error_paper: float
    identity_error_derived: float
    fd_error: float
    d_tilde_bounded_by_initial: bool
    max_d_dot: float
    discontinuities: FloatArray
    t: FloatArray
    v_s: FloatArray
    v_d: FloatArray
    v_m: FloatArray
    v_m_dot: FloatArray
    s_norm: FloatArray
    in_layer: NDArray[np.bool_]
    gamma: FloatArray
    tol: float
    paper_discrepancies: tuple[str, ...] = field(default_factory=tuple)
    notes: tuple[str, ...] = field(default_factory=tuple)

    def summary(self) -> str:
        """A few lines: what held, the margins, and the paper's claims that failed.

        Returns
        -------
        str
            Newline-separated lines, the first ``certificate: PASSED`` or ``FAILED``.
        """

        def yn(b: bool) -> str:
            return "holds" if b else "FAILS"

        lines = [
            f"certificate: {'PASSED' if self.passed else 'FAILED'}",
            f"  (38) min(eps) = {self.epsilon_min:.6g} > max ||M R M^-1 d~(0)|| = "
            f"{self.term_38:.6g}: {yn(self.hypothesis_38_holds)} (margin {self.margin_38:.6g}; "
            f"along the run {self.margin_38_run:.6g})",
            f"  V_m' <= 0 outside the layer: {yn(self.decrease_outside_holds)} "
            f"({self.n_outside} samples, max V_m' {self.max_vm_dot_outside:.6g}, "
            f"{self.decrease_violations.size} violations)",
            f"  (32) derived, sigma = {self.sigma:.6g}, mu = {self.mu:.6g}: "
            f"{yn(self.bound_holds)} (margin {self.bound_margin:.6g})",
            f"  (32) as printed, sigma = {self.sigma_printed:.6g}, mu = {self.mu_printed:.6g}: "
            f"{yn(self.bound_printed_holds)} (margin {self.bound_printed_margin:.6g})",
        ]
        lines += [f"  paper: {d}" for d in self.paper_discrepancies]
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


def _checked_controller(result: Any, tol: float) -> tuple[DobSmc, float]:
    """The run's C3 and ``tol``, or the error that says why the Theorem does not apply."""
    if not isinstance(result, SimulationResult):
        raise TypeError(
            f"result: expected a usvcore.SimulationResult (a run of usvcore.simulate), got "
            f"{type(result).__name__}"
        )
    ctrl = result.controller
    if result.disturbance_estimate is None or not isinstance(ctrl, DobSmc):
        raise ConfigurationError(
            f"result: certify needs a run of the DOB-SMC controller (C3), whose observer (19) "
            f"gives d-hat; this run used {ctrl.kind!r} without "
            "an observer, so V_d (27) and the Theorem do not apply"
        )
    if ctrl.model is not None and ctrl.model != result.vessel:
        raise ConfigurationError(
            "result: the controller's model differs from the simulated vessel; the observer then "
            "estimates d plus the model error, which the run does not record, so d~ and the "
            "Theorem's terms cannot be evaluated"
        )
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.integer, np.floating)):
        raise TypeError(f"tol: expected a number, got {type(tol).__name__}")
    tol = float(tol)
    if not (np.isfinite(tol) and tol >= 0.0):
        raise ConfigurationError(f"tol: must be a finite number >= 0, got {tol!r}")
    return ctrl, tol


def _cuts(
    result: SimulationResult, n: int
) -> tuple[list[tuple[float, float, int]], NDArray[np.bool_], NDArray[np.bool_]]:
    """The discontinuities, the samples checked, and the cuts between samples.

    Samples whose difference stencils straddle a discontinuity of the reference are left out:
    the jump between samples j and j+1 reaches D_h at j, j+1 and D_2h at j-1 .. j+2.
    """
    disc = _discontinuities(result)
    excluded = np.zeros(n, dtype=bool)
    cuts = np.zeros(n - 1, dtype=bool)
    for _, _, j in disc:
        excluded[max(0, j - 1) : j + 3] = True
        cuts[j] = True
    return disc, ~excluded, cuts


def _hypothesis_38(lp: _Loop) -> dict[str, Any]:
    """(38): ``min(eps) > max_t ||M R(psi(t)) M^-1 d~(0)||``."""
    eps_min = float(lp.eps.min())
    w0 = np.tile(lp.m_inv @ lp.d_tilde[0], (lp.t.size, 1))
    term0 = np.linalg.norm(_rotate(lp.psi, w0) @ lp.m.T, axis=1)
    term_38 = float(term0.max())
    term_run = float(np.linalg.norm(lp.mrm_d, axis=1).max())
    return {
        "hypothesis_38_holds": bool(eps_min > term_38),
        "epsilon_min": eps_min,
        "term_38": term_38,
        "term_38_at_start": float(term0[0]),
        "margin_38": eps_min - term_38,
        "margin_38_run": eps_min - term_run,
    }


def _decrease_outside(
    lp: _Loop, checked: NDArray[np.bool_], tol: float
) -> tuple[dict[str, Any], NDArray[np.bool_]]:
    """``V_m' <= 0`` outside the layer; the fields and the samples that violate it."""
    scale_dot = float(np.abs(lp.vm_dot[checked]).max()) if checked.any() else 0.0
    outside = (~lp.in_layer) & checked
    viol_out = outside & (lp.vm_dot > lp.fd_err + tol * scale_dot)
    n_out = int(outside.sum())
    fields = {
        "decrease_outside_holds": not bool(viol_out.any()),
        "n_outside": n_out,
        "decrease_violations": _readonly(lp.t[viol_out]),
        "max_vm_dot_outside": float(lp.vm_dot[outside].max()) if n_out else float("nan"),
    }
    return fields, viol_out


def _bound_32(
    lp: _Loop, cuts: NDArray[np.bool_], tol: float
) -> tuple[dict[str, Any], NDArray[np.bool_]]:
    """(32) in the layer, derived and printed readings; the fields and the samples where the
    printed bound fails."""
    t, v_m, in_layer = lp.t, lp.v_m, lp.in_layer
    n_mat = lp.ms @ lp.m_inv
    alpha = decay_rate(lp.h, lp.m)
    sigma_s = (2.0 / lp.delta) * _gen_min_eig(lp.ms @ lp.a_mat, lp.ms)
    sigma = min(sigma_s, alpha)
    mu_t = (
        _quad(lp.s, n_mat, lp.mrm_d - lp.c_s)
        + _quad(lp.s, lp.ms, lp.b_res)
        + 2.0 * _quad(lp.d_tilde, lp.p, lp.d_dot)
    )
    eps_min = float(lp.eps.min())
    sigma_p = 2.0 * eps_min / (lp.delta * float(np.linalg.eigvalsh(lp.ms).max()))
    mu_p_t = np.einsum("ni,ni->n", lp.s, lp.mrm_d) - _quad(lp.d_tilde, lp.gam, lp.d_tilde)
    scale_v = float(v_m.max())
    bound = np.full(t.size, np.nan)
    bound_p = np.full(t.size, np.nan)
    mu = mu_p = -np.inf
    stretches = _stretches(in_layer, cuts)
    for a, b in stretches:
        tt = t[a : b + 1] - t[a]
        mu_ab = float(mu_t[a : b + 1].max())
        mu_p_ab = float(mu_p_t[a : b + 1].max())
        mu, mu_p = max(mu, mu_ab), max(mu_p, mu_p_ab)
        if sigma > 0.0:
            decay = np.exp(-sigma * tt)
            bound[a : b + 1] = decay * v_m[a] + mu_ab / sigma * (1.0 - decay)
        decay_p = np.exp(-sigma_p * tt)
        bound_p[a : b + 1] = decay_p * lp.v_s[a] + mu_p_ab / sigma_p * (1.0 - decay_p)
    layer_idx = np.flatnonzero(in_layer)
    starts = np.array([a for a, _ in stretches], dtype=int)
    after_start = np.setdiff1d(layer_idx, starts)
    slack = bound - v_m
    slack_p = bound_p - v_m
    viol_b = in_layer & ~(slack >= -tol * scale_v)  # nan (sigma <= 0) counts as a violation
    viol_bp = in_layer & ~(slack_p >= -tol * scale_v)
    fields = {
        "bound_holds": (not viol_b.any()) and (sigma > 0.0 or layer_idx.size == 0),
        "bound_violations": _readonly(t[viol_b]),
        "bound_margin": (
            float(np.nanmin(slack[after_start])) if after_start.size and sigma > 0 else float("nan")
        ),
        "sigma": float(sigma),
        "mu": float(mu),
        "sigma_s": float(sigma_s),
        "observer_decay_rate": float(alpha),
        "bound_printed_holds": not bool(viol_bp.any()),
        "bound_printed_violations": _readonly(t[viol_bp]),
        "bound_printed_margin": (
            float(np.nanmin(slack_p[layer_idx])) if layer_idx.size else float("nan")
        ),
        "sigma_printed": float(sigma_p),
        "mu_printed": float(mu_p),
    }
    return fields, viol_bp


def _notes(
    result: SimulationResult, lp: _Loop, f: dict[str, Any], checked: NDArray[np.bool_]
) -> tuple[str, ...]:
    """Remarks on the run: diverged, vacuous statements, inaccurate records, sigma <= 0."""
    notes: list[str] = []
    if result.status != "ok":
        notes.append(
            f"the run did not reach t_final ({result.status}); only its records are checked"
        )
    if not checked.any():
        notes.append(
            f"no sample could be checked: each of the {lp.t.size} samples has a difference "
            "stencil across a discontinuity of the reference (record more densely, with a "
            "smaller record_every)"
        )
    if f["n_outside"] == 0:
        notes.append(
            "||s|| <= Delta at every checked sample: 'V_m' <= 0 outside the layer' is vacuous"
        )
    if f["identity_error_derived"] > 1e-3 * max(1.0, float(lp.v_m.max())):
        lam = float(np.abs(np.linalg.eigvals(lp.a_mat)).max()) / lp.delta
        notes.append(
            f"the derived V_m' does not integrate to the recorded V_m (drift "
            f"{f['identity_error_derived']:.3g}): "
            "the records are not an accurate solution of the closed loop; the boundary-layer "
            f"dynamics s' = -(1/Delta) M^-1 eps s have rate {lam:.4g} 1/s, and RK4 needs "
            f"dt < 2.785 / rate = {2.785 / lam:.3g} s (this run: {result.dt:.3g} s)"
        )
    if f["sigma"] <= 0.0:
        notes.append(f"sigma = {f['sigma']:.6g} <= 0: the derived bound (32) gives nothing")
    return tuple(notes)


def _discrepancies(
    lp: _Loop,
    f: dict[str, Any],
    disc: list[tuple[float, float, int]],
    viol_out: NDArray[np.bool_],
    viol_bp: NDArray[np.bool_],
    tol: float,
) -> tuple[str, ...]:
    """The paper's claims that the run contradicts, with the numbers."""
    m, t = lp.m, lp.t
    out: list[str] = []
    if not np.array_equal(m, m.T):
        out.append(
            f"M is not symmetric (m23 = {m[1, 2]:.6g}, m32 = {m[2, 1]:.6g}): (28) and (34)-(36) "
            "use M^-T M = I and d/dt(s^T M s / 2) = s^T M s'; the exact derivatives carry "
            "N = Ms M^-1 and G = M^-T Ms"
        )
    id_paper, id_derived = f["identity_error_paper"], f["identity_error_derived"]
    if id_paper > 10.0 * id_derived + tol * float(lp.v_m.max()):
        out.append(
            f"V_m' of (36) with (28), integrated along the run, drifts from the recorded V_m by "
            f"up to {id_paper:.4g} (the derived expression: {id_derived:.3g})"
        )
    if f["max_d_dot"] > 0.0:
        out.append(
            f"Assumption 1 (d' = 0) fails for this disturbance: max ||d'|| = "
            f"{f['max_d_dot']:.4g}, "
            "which adds 2 d~^T H^T Ms H d' to V_d' and keeps d~ from converging to 0"
        )
    if not f["d_tilde_bounded_by_initial"]:
        dt_norm = np.linalg.norm(lp.d_tilde, axis=1)
        i = int(np.argmax(dt_norm))
        out.append(
            f"||d~(t)|| <= ||d~(0)|| (used for (38)) fails: ||d~|| = {dt_norm[i]:.4g} at "
            f"t = {t[i]:.4g} > ||d~(0)|| = {dt_norm[0]:.4g}"
        )
    eps_min, term_run = f["epsilon_min"], f["epsilon_min"] - f["margin_38_run"]
    if f["hypothesis_38_holds"] and eps_min <= term_run:
        out.append(
            f"(38) holds for d~(0) but not along the run: max ||M R M^-1 d~(t)|| = {term_run:.4g} "
            f">= min(eps) = {eps_min:.4g}"
        )
    if viol_bp.any():
        first = t[np.flatnonzero(viol_bp)[0]]
        out.append(
            f"(32) as printed fails at {int(viol_bp.sum())} samples in the layer (first "
            f"t = {first:.4g} s, worst excess {-f['bound_printed_margin']:.4g}): (40) equates "
            f"-(eps/Delta) s^T s with -sigma V_m, but V_m also contains V_d (V_d(0) = "
            f"{lp.v_d[0]:.4g}), which decays at most at the observer's rate (alpha = "
            f"{f['observer_decay_rate']:.4g}, not sigma = {f['sigma_printed']:.4g}) and which "
            "d' != 0 keeps away from 0; the paper's mu subtracts d~^T gamma d~ instead of "
            "bounding it"
        )
    if disc:
        out.append(
            "eta_d' is discontinuous at t = "
            + ", ".join(f"{tb:.6g} s (jump {jump:.3g})" for tb, jump, _ in disc)
            + ": the paper assumes it continuous; s and V_m jump there (excluded from the checks)"
        )
    if viol_out.any():
        out.append(f"V_m' <= 0 outside the layer (39) fails: {_fmt_times(t[viol_out])}")
    return tuple(out)


def certify(result: Any, *, gamma: ArrayLike | None = None, tol: float = 1e-9) -> Certificate:
    """Check the Theorem of Section III.C along a DOB-SMC run (module docstring for the reading).

    Parameters
    ----------
    result : SimulationResult
        A run of ``usvcore.simulate`` with a :class:`usvcore.DobSmc` controller whose nominal
        model is the simulated vessel.
    gamma : scalar, (3,) or (3, 3), optional
        gamma of (29)/(40), used in the paper's mu. Default ``H + H^T``, the largest gamma (29)
        allows for the run's H.
    tol : float
        Relative tolerance: ``V_m' <= |D_2h - D_h| + tol * max|V_m'|`` outside the layer and
        ``V_m <= bound + tol * max V_m`` inside.

    Returns
    -------
    Certificate

    Raises
    ------
    TypeError
        ``result`` is not a :class:`usvcore.SimulationResult`, or ``tol`` is not a number.
    ConfigurationError
        ``result`` comes from a controller without an observer (PID), from a DobSmc whose model
        differs from the simulated vessel (the lumped disturbance the observer estimates is then
        not recorded), or has fewer than 5 samples; ``tol`` is not a finite number >= 0.
    """
    ctrl, tol = _checked_controller(result, tol)
    lp = _loop(result, ctrl, gamma)
    disc, checked, cuts = _cuts(result, lp.t.size)
    fields: dict[str, Any] = _hypothesis_38(lp)
    decrease, viol_out = _decrease_outside(lp, checked, tol)
    bound, viol_bp = _bound_32(lp, cuts, tol)
    fields.update(decrease)
    fields.update(bound)
    dt_norm = np.linalg.norm(lp.d_tilde, axis=1)
    fields.update(
        identity_error_paper=_integrated_drift(lp.t, lp.v_m, lp.vm_dot_paper, cuts),
        identity_error_derived=_integrated_drift(lp.t, lp.v_m, lp.vm_dot_derived, cuts),
        fd_error=float(lp.fd_err[checked].max()) if checked.any() else 0.0,
        d_tilde_bounded_by_initial=bool(np.all(dt_norm <= dt_norm[0] * (1.0 + 1e-12) + 1e-12)),
        max_d_dot=float(np.linalg.norm(lp.d_dot, axis=1).max()),
    )
    passed = fields["hypothesis_38_holds"] and fields["decrease_outside_holds"]
    return Certificate(
        passed=bool(passed and fields["bound_holds"]),
        **fields,
        discontinuities=_readonly(np.array([(tb, jump) for tb, jump, _ in disc]).reshape(-1, 2)),
        t=_readonly(lp.t),
        v_s=_readonly(lp.v_s),
        v_d=_readonly(lp.v_d),
        v_m=_readonly(lp.v_m),
        v_m_dot=_readonly(lp.vm_dot),
        s_norm=_readonly(lp.s_norm),
        in_layer=_readonly(lp.in_layer),
        gamma=_readonly(lp.gam),
        tol=tol,
        paper_discrepancies=_discrepancies(lp, fields, disc, viol_out, viol_bp, tol),
        notes=_notes(result, lp, fields, checked),
    )

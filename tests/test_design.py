"""Observer design by LMI (29)-(31): usvcore.design.observer_gain and its certificates.

Every certificate is recomputed here with numpy/scipy from H and M alone, independently of cvxpy
and of usvcore.design's own helpers.
"""

from __future__ import annotations

import warnings

import cvxpy as cp
import numpy as np
import pytest
import scipy.linalg as sl
import usvcore
from usvcore import DesignError
from usvcore.design import (
    CENTER_DECREMENT,
    FASTEST_BACKOFF,
    FASTEST_GAP,
    H_PAPER,
    decay_rate,
    evaluate_gain,
    observer_gain,
)

M_PAPER = np.array([[25.8, 0.0, 0.0], [0.0, 33.8, 1.1948], [0.0, 1.0948, 1.86]])
GAMMA_FULL = np.array([[0.1, 0.02, 0.0], [0.02, 0.12, 0.01], [0.0, 0.01, 0.08]])
CONST_D = [15.0, 17.0, 19.0]


def margin_29(h: np.ndarray, gamma: np.ndarray) -> float:
    """min eig(H + H^T - gamma), numpy."""
    return float(np.linalg.eigvalsh(h + h.T - gamma).min())


def margin_29_corrected(h: np.ndarray, m: np.ndarray, gamma: np.ndarray) -> float:
    """min eig(G H + H^T G^T - gamma), G = M^-T Ms: V_d' <= -d~^T gamma d~ for non-symmetric M."""
    g = np.linalg.inv(m).T @ ((m + m.T) / 2)
    a = g @ h + h.T @ g.T - gamma
    return float(np.linalg.eigvalsh((a + a.T) / 2).min())


def alpha_of(h: np.ndarray, m: np.ndarray) -> float:
    """Largest alpha with V_d' <= -alpha V_d: min eig of P^-1/2 (-(L^T P + P L)) P^-1/2, P = H^T Ms H."""
    ms = (m + m.T) / 2
    p = h.T @ ms @ h
    lgain = np.linalg.inv(h) @ np.linalg.inv(m)
    a = lgain.T @ p + p @ lgain
    return float(sl.eigh(a, p, eigvals_only=True).min())


@pytest.fixture(scope="module")
def designs() -> dict[str, usvcore.design.ObserverDesign]:
    return {m: observer_gain("paper", 0.1, method=m) for m in ("paper", "center", "fastest")}


def test_paper_mass_matrix_is_the_non_symmetric_table_1():
    m = usvcore.Vessel.paper().mass_matrix()
    np.testing.assert_allclose(m, M_PAPER, rtol=1e-12)
    assert m[1, 2] != m[2, 1]


@pytest.mark.parametrize("method", ["paper", "center", "fastest"])
def test_every_method_satisfies_29_checked_with_numpy(designs, method):
    d = designs[method]
    gamma = 0.1 * np.eye(3)
    assert margin_29(d.h, gamma) >= -1e-7
    assert margin_29_corrected(d.h, M_PAPER, gamma) >= -1e-7
    assert d.margin == pytest.approx(margin_29(d.h, gamma), abs=1e-12)
    assert d.margin_corrected == pytest.approx(margin_29_corrected(d.h, M_PAPER, gamma), abs=1e-12)
    # L = H^-1 M^-1 (20) and the eigenvalues of -L (25), slowest first
    np.testing.assert_allclose(d.gain, np.linalg.inv(d.h) @ np.linalg.inv(M_PAPER), rtol=1e-10)
    eig = np.linalg.eigvals(-d.gain)
    np.testing.assert_allclose(np.sort(eig.real), np.sort(d.eigenvalues.real), rtol=1e-10)
    assert d.eigenvalues[0].real == pytest.approx(eig.real.max(), rel=1e-10)
    assert d.decay_rate == pytest.approx(alpha_of(d.h, M_PAPER), rel=1e-9)
    assert d.gain_norm == pytest.approx(np.linalg.norm(d.gain, 2), rel=1e-12)
    # the certified V_d rate never beats twice the slowest mode
    assert d.decay_rate <= 2 * d.slowest_rate * (1 + 1e-9)
    assert not d.h.flags.writeable


def test_paper_method_is_the_published_h(designs):
    d = designs["paper"]
    np.testing.assert_array_equal(d.h, H_PAPER * np.eye(3))
    assert d.method == "paper" and d.solver is None and d.status == "fixed"
    assert d.margin == pytest.approx(2 * 0.1309 - 0.1, abs=1e-12)
    assert d.slowest_rate == pytest.approx(0.2257451505, rel=1e-8)
    assert d.decay_rate == pytest.approx(0.4513902312, rel=1e-8)
    # the vessel may be given as a name, a Vessel or the matrix itself
    for vessel in (usvcore.Vessel.paper(), M_PAPER):
        other = observer_gain(vessel, 0.1, method="paper")
        np.testing.assert_array_equal(other.mass_matrix, d.mass_matrix)


def test_designed_h_plugs_into_dobsmc(designs):
    c = usvcore.DobSmc(h=designs["fastest"].h)
    np.testing.assert_array_equal(c.h, designs["fastest"].h)
    c2 = usvcore.DobSmc(h=designs["center"])  # the result itself, through its .h
    np.testing.assert_array_equal(c2.h, designs["center"].h)


def barrier_31(q: np.ndarray, gamma: np.ndarray) -> float:
    """-log det of the slack of (31), [[Q^T + Q, Q^T], [Q, gamma^-1]] (symmetric M: the only one)."""
    s = np.block([[q.T + q, q.T], [q, np.linalg.inv(gamma)]])
    sign, logdet = np.linalg.slogdet((s + s.T) / 2)
    assert sign > 0
    return -logdet


def center_error_bound(decrement: float, gamma: np.ndarray) -> float:
    """Bound on max |H - gamma| that a Newton decrement guarantees at the center of (31).

    The barrier is self-concordant, so ||Q - Q*||_hess <= lambda / (1 - lambda); in Frobenius
    norm that is divided by sqrt(mu), mu the smallest Hessian eigenvalue, here by central
    differences of barrier_31 at Q* = gamma^-1 (generous: mu is taken at half its value). Then
    H = Q^-1 moves by at most ||H||^2 ||dQ|| / (1 - ||H|| ||dQ||), plus round-off of inverting.
    """
    q0, step = np.linalg.inv(gamma), 1e-3 * np.linalg.norm(np.linalg.inv(gamma), 2)
    basis = np.eye(9).reshape(9, 3, 3)
    hess = np.empty((9, 9))
    for i in range(9):
        for j in range(9):
            f = [
                barrier_31(q0 + step * (a * basis[i] + b * basis[j]), gamma)
                for a, b in ((1, 1), (1, -1), (-1, 1), (-1, -1))
            ]
            hess[i, j] = (f[0] - f[1] - f[2] + f[3]) / (4 * step * step)
    mu = 0.5 * np.linalg.eigvalsh((hess + hess.T) / 2).min()
    assert mu > 0
    dq = decrement / (1 - decrement) / np.sqrt(mu)
    hn = np.linalg.norm(gamma, 2)
    return hn * hn * dq / (1 - hn * dq) + 64 * np.finfo(float).eps * hn


def test_center_is_gamma_for_a_symmetric_mass_matrix():
    """(31) is the ball ||I - gamma^1/2 Q gamma^1/2|| <= 1: its analytic center is Q = gamma^-1.

    The tolerance is what the method guarantees, not what one solver version happens to give:
    observer_gain polishes the solver's center by Newton steps until the Newton decrement (its
    optimality condition, recomputed on the returned H) is <= CENTER_DECREMENT, and the
    decrement bounds the distance to the exact center (center_error_bound). Clarabel 0.11.1
    once returned a center 6.4e-6 off; the bound here is about 1e-12.
    """
    m = usvcore.Vessel.cybership2().mass_matrix()
    assert np.array_equal(m, m.T)
    for gamma in (0.1, GAMMA_FULL):
        d = observer_gain("cybership2", gamma, method="center")
        g = gamma * np.eye(3) if np.isscalar(gamma) else gamma
        assert d.optimality is not None and d.optimality <= CENTER_DECREMENT
        bound = center_error_bound(d.optimality, g)
        assert bound < 1e-9
        np.testing.assert_allclose(d.h, g, rtol=0, atol=bound)
        # Clarabel 0.9 at tolerance 1e-12 ends optimal_inaccurate here, 0.11 optimal: the polish
        # makes either exact, and says so
        assert d.solver == "CLARABEL" and d.status in ("optimal", "optimal_inaccurate")
        assert any("polished by" in n for n in d.notes)


def _inaccurate_solve(monkeypatch, solver_name: str, spoil=None):
    """Make cvxpy's solves by ``solver_name`` loose (tolerances 1e-3) and report them as
    ``optimal_inaccurate`` with cvxpy's warning, as Clarabel 0.11.1 did; ``spoil(problem)``
    may then damage the point."""
    real = cp.Problem.solve

    def solve(self, *args, **kwargs):
        if kwargs.get("solver") != solver_name:
            return real(self, *args, **kwargs)
        kwargs = {k: v for k, v in kwargs.items() if not k.startswith("tol_")}
        out = real(self, *args, tol_gap_abs=1e-3, tol_gap_rel=1e-3, tol_feas=1e-3, **kwargs)
        self._status = "optimal_inaccurate"
        warnings.warn("Solution may be inaccurate.", UserWarning, stacklevel=2)
        if spoil is not None:
            spoil(self)
        return out

    monkeypatch.setattr(cp.Problem, "solve", solve)


def test_an_inaccurate_center_is_polished_and_said_so(monkeypatch):
    exact = observer_gain("paper", GAMMA_FULL, method="center")
    _inaccurate_solve(monkeypatch, "CLARABEL")
    d = observer_gain("paper", GAMMA_FULL, method="center")
    assert (d.solver, d.status) == ("CLARABEL", "optimal_inaccurate")
    text = "\n".join(d.notes)
    assert "Solution may be inaccurate" in text
    assert "only starts the Newton polish" in text
    assert "polished by" in text and "numpy check" in text
    assert d.optimality is not None and d.optimality <= CENTER_DECREMENT
    # the loose solve starts far from the center, the polish ends where the accurate one does
    first = float(text.split("Newton decrement ")[1].split(" at CLARABEL")[0])
    assert first > 1e3 * CENTER_DECREMENT
    np.testing.assert_allclose(d.h, exact.h, rtol=0, atol=1e-10)


def test_a_center_outside_the_set_falls_back_to_the_other_solver(monkeypatch):
    def outside(problem):
        for v in problem.variables():
            v.value = np.zeros(v.shape)  # Q = 0: the slack of (31) is singular

    exact = observer_gain("paper", 0.1, method="center")
    _inaccurate_solve(monkeypatch, "CLARABEL", spoil=outside)
    d = observer_gain("paper", 0.1, method="center")
    assert d.solver == "SCS"
    assert any(
        n.startswith("fallback: CLARABEL: its analytic center is not strictly inside")
        for n in d.notes
    )
    np.testing.assert_allclose(d.h, exact.h, rtol=0, atol=1e-10)


@pytest.mark.parametrize("vessel", ["paper", "cybership2"])
def test_fastest_is_within_the_numpy_dual_bound(vessel):
    """ "fastest" is checked by weak duality in numpy: its decay rate is within FASTEST_GAP
    (beyond the documented back-off) of an upper bound valid for every H of the set."""
    d = observer_gain(vessel, GAMMA_FULL, method="fastest")
    assert d.optimality is not None and 0.0 <= d.optimality <= FASTEST_GAP
    note = next(n for n in d.notes if "numpy dual bound" in n)
    bound = float(note.split("alpha* <= ")[1])
    assert d.decay_rate <= bound
    assert d.decay_rate >= bound * (1 - FASTEST_BACKOFF - FASTEST_GAP)
    if vessel == "cybership2":  # symmetric M: alpha* in closed form, the bound is above it
        gh = sl.sqrtm(GAMMA_FULL).real
        alpha_star = 4 / np.linalg.eigvalsh(gh @ d.mass_matrix @ gh).max()
        assert alpha_star <= bound <= alpha_star * (1 + 1e-6)


@pytest.mark.parametrize("gain_bound", [None, 0.2, 10.0])
def test_fastest_matches_the_closed_form_for_symmetric_m(gain_bound):
    """Symmetric M: alpha* = min(2 ell, 4 / lambda_max(gamma^1/2 M gamma^1/2)), L = alpha/2 I."""
    m = usvcore.Vessel.cybership2().mass_matrix()
    gh = sl.sqrtm(GAMMA_FULL).real
    alpha_star = 4 / np.linalg.eigvalsh(gh @ m @ gh).max()
    if gain_bound is not None:
        alpha_star = min(alpha_star, 2 * gain_bound)
    d = observer_gain(m, GAMMA_FULL, method="fastest", gain_bound=gain_bound)
    # within the documented back-off of 1e-4 below the supremum, never above it
    assert alpha_star * (1 - 1.01e-4) <= d.decay_rate <= alpha_star * (1 + 1e-9)
    assert alpha_of(d.h, m) == pytest.approx(d.decay_rate, rel=1e-9)
    np.testing.assert_allclose(d.gain, d.decay_rate / 2 * np.eye(3), atol=1e-5 * alpha_star)
    if gain_bound is not None:
        assert np.linalg.norm(d.gain, 2) <= gain_bound


def test_fastest_is_strictly_faster_than_paper_under_the_papers_own_gain_bound(designs):
    paper = designs["paper"]
    bound = float(np.linalg.norm(paper.gain, 2))  # the paper's H meets it with equality
    fast = observer_gain("paper", 0.1, method="fastest", gain_bound=bound)
    assert np.linalg.norm(fast.gain, 2) <= bound
    assert alpha_of(fast.h, M_PAPER) > 2.5 * alpha_of(paper.h, M_PAPER)  # 1.18 vs 0.45
    assert fast.slowest_rate > 2.5 * paper.slowest_rate  # 0.59 vs 0.23 1/s
    assert margin_29(fast.h, 0.1 * np.eye(3)) >= -1e-7
    # ... and its gain is far smaller: the paper's H has a 4.2 1/s yaw mode it does not need
    assert np.linalg.norm(fast.gain, 2) < 0.2 * bound


def test_fastest_gives_the_smaller_estimation_error_in_simulation(designs):
    paper, fast = designs["paper"], designs["fastest"]
    err = {}
    for name, d in (("paper", paper), ("fastest", fast)):
        for dist in ("paper", "constant"):
            dd = usvcore.Disturbance.constant(CONST_D) if dist == "constant" else "paper"
            res = usvcore.simulate("SET1", usvcore.DobSmc(h=d.h), disturbance=dd)
            err[name, dist] = (res.t, np.linalg.norm(res.disturbance_error, axis=1))
    t, e_fast = err["fastest", "constant"]
    _, e_paper = err["paper", "constant"]
    late = t >= 1.0
    assert np.all(e_fast[late] < e_paper[late])
    for dist in ("paper", "constant"):
        t, ef = err["fastest", dist]
        _, ep = err["paper", dist]
        assert np.trapezoid(ef**2, t) < 0.75 * np.trapezoid(ep**2, t)


@pytest.mark.parametrize("method", ["center", "fastest"])
def test_non_diagonal_gamma_and_non_symmetric_m_solve(method):
    d = observer_gain("paper", GAMMA_FULL, method=method)
    assert d.status in ("optimal", "optimal_inaccurate")
    assert margin_29(d.h, GAMMA_FULL) >= -1e-7
    assert margin_29_corrected(d.h, M_PAPER, GAMMA_FULL) >= -1e-7
    np.testing.assert_allclose(d.gamma, GAMMA_FULL)
    assert abs(d.h[1, 2] - d.h[2, 1]) > 1e-6  # not assumed diagonal, nor symmetric


def test_gamma_as_a_vector_is_diagonal():
    d = observer_gain("paper", [0.1, 0.2, 0.05], method="center")
    np.testing.assert_allclose(d.gamma, np.diag([0.1, 0.2, 0.05]))
    assert margin_29(d.h, np.diag([0.1, 0.2, 0.05])) >= -1e-7


@pytest.mark.parametrize(
    ("method", "gamma"), [("paper", 0.1), ("center", GAMMA_FULL), ("fastest", GAMMA_FULL)]
)
def test_eigenvalues_match_the_simulated_decay_with_constant_d(method, gamma):
    d = observer_gain("paper", gamma, method=method)
    res = usvcore.simulate(
        "SET2",
        usvcore.DobSmc(h=d.h),
        disturbance=usvcore.Disturbance.constant(CONST_D),
        t_final=5.0,
    )
    dt = res.disturbance_error
    scale = np.abs(dt[0]).max()
    # d~(t) = expm(-L t) d~(0) (25)
    for i in range(0, res.t.size, 250):
        pred = sl.expm(-d.gain * res.t[i]) @ dt[0]
        np.testing.assert_allclose(dt[i], pred, atol=1e-6 * scale)
    if method == "fastest":
        # L is (nearly) lambda I, so the run cannot separate the modes; its norm decays at
        # lambda up to ||L - lambda I||: |log(|d~(t)| / |d~(0)|) / t + lambda| <= ||L - lambda I||
        lam = -float(np.mean(d.eigenvalues.real))
        rate = np.log(np.linalg.norm(dt[-1]) / np.linalg.norm(dt[0])) / res.t[-1]
        assert abs(rate + lam) <= np.linalg.norm(d.gain - lam * np.eye(3), 2) + 1e-9
        assert np.ptp(d.eigenvalues.real) < 1e-6 * lam
        return
    # the generator identified from the run alone: d~(t + tau) = Phi d~(t), A = logm(Phi) / tau
    lag = 200
    x, y = dt[:-lag:10].T, dt[lag::10].T
    a_est = sl.logm(y @ np.linalg.pinv(x)).real / (res.t[lag] - res.t[0])
    np.testing.assert_allclose(a_est, -d.gain, atol=1e-6 * np.abs(d.gain).max())
    est = np.sort(np.linalg.eigvals(a_est).real)
    np.testing.assert_allclose(est, np.sort(d.eigenvalues.real), rtol=1e-6)


def test_scs_fallback_when_clarabel_is_missing(monkeypatch):
    ref = observer_gain("paper", 0.1, method="center")
    monkeypatch.setattr(cp, "installed_solvers", lambda: ["SCS", "OSQP"])
    d = observer_gain("paper", 0.1, method="center")
    assert d.solver == "SCS"
    assert margin_29(d.h, 0.1 * np.eye(3)) >= -1e-7
    # both centers are polished to the optimality condition (CENTER_DECREMENT), so they agree
    # far below the solvers' own tolerances
    np.testing.assert_allclose(d.h, ref.h, rtol=0, atol=1e-10)


def test_scs_and_clarabel_agree_on_fastest():
    a = observer_gain("cybership2", 0.1, method="fastest", solver="CLARABEL")
    b = observer_gain("cybership2", 0.1, method="fastest", solver="scs")
    assert (a.solver, b.solver) == ("CLARABEL", "SCS")
    np.testing.assert_allclose(a.h, b.h, rtol=1e-5, atol=1e-7)


def test_gain_bound_and_min_decay_rate_are_honoured():
    d = observer_gain("paper", 0.1, method="center", gain_bound=1.0, min_decay_rate=0.3)
    assert np.linalg.norm(d.gain, 2) <= 1.0
    assert alpha_of(d.h, M_PAPER) >= 0.3
    f = observer_gain("paper", 0.1, method="fastest", gain_bound=0.2)
    assert np.linalg.norm(f.gain, 2) <= 0.2
    assert f.decay_rate == pytest.approx(0.4, rel=2e-4)  # 2 ell, the bound alpha <= 2 ||L||


def test_evaluate_gain_and_decay_rate_of_any_h():
    e = evaluate_gain(0.1309, "paper", 0.1)
    assert e.method == "given" and e.margin == pytest.approx(0.1618, abs=1e-12)
    assert decay_rate(0.1309, M_PAPER) == pytest.approx(alpha_of(0.1309 * np.eye(3), M_PAPER))


# --------------------------------------------------------------------------------------------
# DesignError: which and why


@pytest.mark.parametrize(
    ("gamma", "match"),
    [
        (-0.1, r"gamma is not positive definite: smallest eigenvalue -0\.1"),
        ([0.1, 0.0, 0.1], "gamma is not positive definite"),
        (np.array([[0.1, 0.05, 0], [0, 0.1, 0], [0, 0, 0.1]]), "gamma is not symmetric"),
        (np.nan, "gamma is not finite"),
        (np.ones((2, 2)), r"gamma: expected a scalar, 3 values \(diagonal\) or a 3x3 matrix"),
    ],
)
def test_bad_gamma(gamma, match):
    with pytest.raises(DesignError, match=match):
        observer_gain("paper", gamma)


@pytest.mark.parametrize(
    ("m", "match"),
    [
        (
            np.diag([1.0, 1.0, 0.0]),
            r"mass matrix M is singular.*L = H\^-1 M\^-1 \(20\) does not exist",
        ),
        (np.diag([1.0, np.inf, 1.0]), "mass matrix M is not finite"),
        (np.diag([1.0, 1.0, -1.0]), r"symmetric part that is not positive definite.*V_d \(27\)"),
        (np.eye(2), r"mass matrix M: expected shape \(3, 3\)"),
    ],
)
def test_bad_mass_matrix(m, match):
    with pytest.raises(DesignError, match=match):
        observer_gain(m)


@pytest.mark.parametrize("method", ["center", "fastest"])
def test_infeasible_design(method):
    # alpha <= 2 ||L||: a decay rate of 1 is impossible with ||L|| <= 0.1
    with pytest.raises(
        DesignError,
        match=r"infeasible: no H satisfies \(31\), \(31'\), "
        r"\|\|L\|\|_2 <= 0\.1 and decay rate >= 1.*reports infeasible",
    ):
        observer_gain("paper", 0.1, method=method, gain_bound=0.1, min_decay_rate=1.0)


def test_paper_h_failing_the_requirements_is_infeasible():
    with pytest.raises(DesignError, match=r"infeasible: the paper's H = 0\.1309 I .*\(29\)"):
        observer_gain("paper", 1.0, method="paper")
    with pytest.raises(
        DesignError, match=r"infeasible: the paper's H .*\|\|L\|\|_2 = 4\.19958 > gain_bound"
    ):
        observer_gain("paper", 0.1, method="paper", gain_bound=1.0)


def test_missing_solver():
    with pytest.raises(DesignError, match=r"solver missing: 'MOSEK' is not installed"):
        observer_gain("paper", solver="MOSEK")


def test_no_default_solver_installed(monkeypatch):
    monkeypatch.setattr(cp, "installed_solvers", lambda: ["OSQP"])
    with pytest.raises(DesignError, match="solver missing: neither CLARABEL nor SCS is installed"):
        observer_gain("paper")


def test_failing_solver():
    with pytest.raises(
        DesignError,
        match=r"solver failed: CLARABEL failed on the analytic-center "
        r"problem \(status 'user_limit'",
    ):
        observer_gain("paper", solver="CLARABEL", solver_options={"max_iter": 1})
    # an inaccurate center (2 iterations) is only a starting point, and this one is not inside
    # the set, so nothing is returned
    with pytest.raises(
        DesignError, match=r"solver failed: SCS: its analytic center is not strictly inside"
    ):
        observer_gain("paper", method="fastest", solver="SCS", solver_options={"max_iters": 2})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"method": "feasp"}, "method must be 'center', 'fastest' or 'paper', got 'feasp'"),
        ({"gain_bound": -1.0}, "gain_bound: must be a finite number > 0"),
        ({"min_decay_rate": float("nan")}, "min_decay_rate: must be a finite number > 0"),
    ],
)
def test_bad_options(kwargs, match):
    with pytest.raises(DesignError, match=match):
        observer_gain("paper", **kwargs)

"""Numerical certificates of the Theorem (27)-(41): usvcore.certify (module usvcore.stability)."""

from __future__ import annotations

import numpy as np
import pytest
import usvcore
from usvcore import ConfigurationError, certify
from usvcore.design import observer_gain

CONST_D = [15.0, 17.0, 19.0]


def rot(psi: float) -> np.ndarray:
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.fixture(scope="module")
def c3_runs() -> dict[str, usvcore.SimulationResult]:
    return {traj: usvcore.simulate(traj, "dobsmc") for traj in ("SET1", "SET2")}


@pytest.mark.parametrize("traj", ["SET1", "SET2"])
def test_certify_passes_on_c3_with_the_papers_gains(c3_runs, traj):
    res = c3_runs[traj]
    cert = certify(res)
    assert cert.passed, cert.summary()
    assert cert.hypothesis_38_holds and cert.decrease_outside_holds and cert.bound_holds
    # the boundary layer is left only right after the reference's heading-rate jumps, and there
    # V_m decreases with margin
    assert 1 <= cert.n_outside <= 20
    assert cert.max_vm_dot_outside < -5.0
    assert cert.bound_margin >= 0.0
    # (38): 100 against ~38 N, recomputed here
    m = res.vessel.mass_matrix()
    d0 = res.disturbance[0] - res.disturbance_estimate[0]
    term = max(np.linalg.norm(m @ rot(psi) @ np.linalg.solve(m, d0)) for psi in res.eta[:, 2])
    assert cert.term_38 == pytest.approx(term, rel=1e-10)
    assert cert.margin_38 == pytest.approx(100.0 - term, rel=1e-10)
    assert 30.0 < term < 45.0


@pytest.mark.parametrize("traj", ["SET1", "SET2"])
def test_lyapunov_series_match_an_independent_computation(c3_runs, traj):
    res = c3_runs[traj]
    cert = certify(res)
    m, h = res.vessel.mass_matrix(), res.controller.h
    for i in (0, 1234, res.t.size - 1):
        e_dot = rot(res.eta[i, 2]) @ res.nu[i] - res.eta_d_dot[i]
        s = 10.0 * res.error[i] + e_dot
        dt = res.disturbance[i] - res.disturbance_estimate[i]
        assert cert.v_s[i] == pytest.approx(0.5 * s @ m @ s, rel=1e-10, abs=1e-14)
        assert cert.v_d[i] == pytest.approx(dt @ h.T @ m @ h @ dt, rel=1e-10)
        assert cert.s_norm[i] == pytest.approx(np.linalg.norm(s), rel=1e-10, abs=1e-14)
    np.testing.assert_allclose(cert.v_m, cert.v_s + cert.v_d)
    # V_d(0) with d-hat(0) = 0: 0.1309^2 d(0)^T M d(0)
    d0 = res.disturbance[0]
    assert cert.v_d[0] == pytest.approx(0.1309**2 * d0 @ m @ d0, rel=1e-10)


def test_what_the_paper_gets_wrong_on_its_own_settings(c3_runs):
    """Reported, not hidden: see the module docstring of usvcore.stability."""
    cert = certify(c3_runs["SET1"])
    # (32) as printed: V_m(t) <= V_s(0) e^{-sigma t} + mu/sigma fails already at t = 0, since
    # V_m(0) = V_d(0) ~ 304 while V_s(0) = 0 (SET1 starts on the reference)
    assert not cert.bound_printed_holds
    assert cert.bound_printed_violations[0] == 0.0
    assert cert.v_s[0] < 1e-20 and cert.v_d[0] > 300
    # (36) with (28) is not V_m' for the non-symmetric M and d' != 0; the derived one is
    assert cert.identity_error_paper > 1.0
    assert cert.identity_error_derived < 1e-2
    text = " ".join(cert.paper_discrepancies)
    assert "M is not symmetric" in text
    assert "Assumption 1 (d' = 0) fails" in text
    assert "(32) as printed fails" in text
    # SET1 changes the heading rate abruptly at T1, T2, T3: eta_d' is not continuous
    np.testing.assert_allclose(cert.discontinuities[:, 0], [10.0, 10 + 2 * np.pi, 10 + 4 * np.pi])
    np.testing.assert_allclose(cert.discontinuities[:, 1], [0.25, 0.5, 0.25], rtol=1e-6)
    # the derived sigma is the observer's rate (the -eps/Delta s^T s term is 130 times faster)
    assert cert.sigma == pytest.approx(cert.observer_decay_rate)
    assert cert.sigma_s > 100 * cert.sigma


def test_symmetric_m_and_constant_d_make_the_papers_identity_exact():
    """With Assumption 1 true and M symmetric (CyberShip II), (36) with (28) is exact."""
    res = usvcore.simulate(
        "SET1", "dobsmc", vessel="cybership2", disturbance=usvcore.Disturbance.constant(CONST_D)
    )
    cert = certify(res)
    assert cert.passed, cert.summary()
    assert cert.max_d_dot == 0.0
    assert cert.identity_error_paper < 1e-2
    assert cert.identity_error_paper == pytest.approx(cert.identity_error_derived, rel=1e-6)
    assert not any("M is not symmetric" in d for d in cert.paper_discrepancies)
    # ... and the printed (32) still fails: it leaves V_d out
    assert not cert.bound_printed_holds


def test_certify_reports_a_violation_of_38():
    """d-hat(0) far from d: ||M R M^-1 d~(0)|| ~ 171 N > eps = 100."""
    res = usvcore.simulate("SET1", usvcore.DobSmc(d_hat0=(-60.0, -60.0, -60.0)), t_final=10.0)
    cert = certify(res)
    assert not cert.hypothesis_38_holds
    assert not cert.passed
    assert cert.margin_38 < -50.0
    m = res.vessel.mass_matrix()
    d0 = res.disturbance[0] - np.array([-60.0, -60.0, -60.0])
    term = max(np.linalg.norm(m @ rot(psi) @ np.linalg.solve(m, d0)) for psi in res.eta[:, 2])
    assert cert.margin_38 == pytest.approx(100.0 - term, rel=1e-10)
    assert "FAILS" in cert.summary().splitlines()[1]
    # the observer error pushes s out of the boundary layer for a while
    assert cert.n_outside > 100


def test_certify_finds_v_m_increasing_outside_the_layer():
    """The printed (17) with non-scalar K, eps leaves (K R - R K) nu and eps M^-1 in s'; (35)
    and the decrease (39) then fail, and the certificate says where."""
    ctrl = usvcore.DobSmc(k=(10.0, 5.0, 8.0), epsilon=(100.0, 50.0, 80.0), form="printed")
    cert = certify(usvcore.simulate("SET1", ctrl, t_final=5.0))
    assert not cert.decrease_outside_holds and not cert.passed
    assert cert.decrease_violations.size > 100
    assert cert.max_vm_dot_outside > 1.0
    assert np.all(np.diff(cert.decrease_violations) > 0)
    # the exact form of (17) with the same gains is certified
    exact = certify(
        usvcore.simulate("SET1", usvcore.DobSmc(k=ctrl.k, epsilon=ctrl.epsilon), t_final=5.0)
    )
    assert exact.passed, exact.summary()


def test_too_coarse_a_step_is_flagged():
    """dt = 10 ms is beyond RK4's stability limit for the boundary-layer dynamics (~5 ms)."""
    cert = certify(usvcore.simulate("SET1", "dobsmc", dt=1e-2))
    assert cert.identity_error_derived > 1.0
    assert any("not an accurate solution" in n for n in cert.notes)


def test_certify_rejects_pid():
    res = usvcore.simulate("SET1", "pid", t_final=1.0)
    with pytest.raises(
        ConfigurationError, match=r"certify needs a run of the DOB-SMC .*'pid' without an observer"
    ):
        certify(res)


def test_certify_rejects_a_model_mismatch():
    ctrl = usvcore.DobSmc(model=usvcore.Vessel.cybership2())
    res = usvcore.simulate("SET1", ctrl, t_final=1.0)
    with pytest.raises(
        ConfigurationError, match="controller's model differs from the simulated vessel"
    ):
        certify(res)


def test_certify_with_a_designed_gain_and_an_explicit_gamma():
    d = observer_gain("paper", 0.1, method="fastest")
    res = usvcore.simulate("SET2", usvcore.DobSmc(h=d.h))
    cert = certify(res, gamma=0.1)
    assert cert.passed, cert.summary()
    np.testing.assert_allclose(cert.gamma, 0.1 * np.eye(3))
    assert cert.sigma == pytest.approx(d.decay_rate, rel=1e-9)
    with pytest.raises(ConfigurationError, match="tol: must be a finite number >= 0"):
        certify(res, tol=-1.0)


@pytest.mark.parametrize("vessel", ["paper", "cybership2"])
def test_certify_uses_the_cores_coriolis_which_is_linear_in_nu(vessel) -> None:
    # certify builds C(nu) s from the three C(e_k) of Vessel.coriolis (the core's C of (5)):
    # exact only because C is linear in nu, checked here against the core at random velocities.
    from usvcore._stability_loop import _coriolis_times

    v = usvcore.get_vessel(vessel)
    rng = np.random.default_rng(5)
    nu = rng.normal(size=(20, 3)) * [3.0, 1.0, 0.5]
    x = rng.normal(size=(20, 3))
    want = np.array([v.coriolis(n) @ xi for n, xi in zip(nu, x, strict=True)])
    np.testing.assert_allclose(_coriolis_times(v, nu, x), want, rtol=1e-13, atol=1e-12)


def test_certify_of_something_that_is_not_a_result() -> None:
    with pytest.raises(TypeError) as info:
        certify({"t": [0.0]})
    assert str(info.value) == (
        "result: expected a usvcore.SimulationResult (a run of usvcore.simulate), got dict"
    )
    res = usvcore.simulate("SET1", "dobsmc", t_final=0.05)
    with pytest.raises(TypeError, match=r"^tol: expected a number, got str$"):
        certify(res, tol="1e-9")  # type: ignore[arg-type]


def test_certify_with_no_sample_clear_of_the_discontinuities():
    """A short, sparsely recorded run on a sampled line with a kink: every sample's difference
    stencil crosses a discontinuity of eta_d-dot, so nothing can be checked. certify says so in
    its notes and returns a certificate (fd_error 0.0, no checked sample outside the layer)
    instead of a numpy error (found by tests/test_public_api_hypothesis.py)."""
    t = np.linspace(0.0, 0.2, 21)
    line = usvcore.ArrayTrajectory(t, np.column_stack([2.0 * t, 0.5 * t, 0.0 * t]), name="line")
    res = usvcore.simulate(
        line,
        usvcore.DobSmc(k=0.0, delta=1.0),
        initial_state=[0.0, 0.0, 0.0, 0.0, 14.0, 31.0],
        record_every=29,
    )
    assert res.status == "ok" and res.t.size == 8
    cert = certify(res)
    assert cert.fd_error == 0.0
    assert cert.n_outside == 0 and np.isnan(cert.max_vm_dot_outside)
    assert cert.notes[0] == (
        "no sample could be checked: each of the 8 samples has a difference stencil across a "
        "discontinuity of the reference (record more densely, with a smaller record_every)"
    )
    assert len(cert.discontinuities) >= 1

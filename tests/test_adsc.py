"""C1 (usvcore's reconstruction of the adaptive dynamic-surface controller) and the open-loop
controller: the core's law against an independent numpy implementation, the closed loop against
``reference_loop``, the Python API and its errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
import usvcore
from usvcore import _core

try:
    from . import reference_adsc, reference_loop
except ImportError:
    import reference_adsc
    import reference_loop

A = np.array([0.028, -0.44, 1.5])
B = np.array([0.0388, 0.0302, 0.549])


def _core_law(ctrl: usvcore.Adsc, t, eta, nu, ref_row, state=None) -> dict:
    return _core.controller_output(
        controller=ctrl.to_core(),
        model=None,
        t=t,
        eta=list(eta),
        nu=list(nu),
        reference=list(ref_row),
        state=None if state is None else list(state),
    )


def test_law_matches_numpy_at_random_states() -> None:
    rng = np.random.default_rng(7)
    ctrl = usvcore.Adsc(
        a=A, b=B, k_v=80.0, k_c1=1.3, k_c2=0.7, d_w=0.2, tau=0.05, gamma=[0.01, 0.02, 0.03]
    )
    ref = reference_adsc.ReferenceAdsc(
        a=A, b=B, k_v=80.0, k_c1=1.3, k_c2=0.7, d_w=0.2, tau_f=0.05, gamma=[0.01, 0.02, 0.03]
    )
    for _ in range(20):
        eta = rng.normal(size=3) * [10, 10, 3]
        nu = rng.normal(size=3) * [2, 0.5, 0.3]
        row = rng.normal(size=9)
        state = np.concatenate([rng.normal(size=3), A + 0.1 * rng.normal(size=3)])
        got = _core_law(ctrl, 1.0, eta, nu, row, state)
        tau, dot, _ = ref.evaluate(1.0, eta, nu, state, row[:3], row[3:6], row[6:])
        np.testing.assert_allclose(got["tau"], tau, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(got["state_dot"], dot, rtol=1e-12, atol=1e-12)
        assert got["d_hat"] == [0.0, 0.0, 0.0]


def test_initial_state_and_heading_wrap() -> None:
    ctrl = usvcore.Adsc(a=A, b=B)
    # Heading 3.1 against a reference of -3.1: the wrapped error is 0.2 - 2 pi + ... = -0.0832.
    eta, nu = [1.0, 2.0, 3.1], [1.0, 0.1, 0.0]
    row = [0.5, 2.5, -3.1, 1.0, 0.0, 0.2, 0.0, 0.0, 0.0]
    got = _core_law(ctrl, 0.0, eta, nu, row)
    alpha0 = reference_adsc.ReferenceAdsc(a=A, b=B).alpha(
        np.array(eta), np.array(row[:3]), np.array(row[3:6])
    )
    np.testing.assert_allclose(got["initial_state"][:3], alpha0, rtol=1e-13)
    np.testing.assert_allclose(got["initial_state"][3:], A, rtol=0)
    z_psi = 3.1 - (-3.1) - 2 * math.pi
    assert abs(alpha0[2] - (0.2 - z_psi)) < 1e-13  # alpha_r = psi_d-dot - k_c1 z1_psi
    # At the initial state the filter derivative vanishes.
    np.testing.assert_allclose(got["state_dot"][:3], 0.0, atol=1e-15)


@pytest.mark.parametrize("traj", ["SET1", "SET2"])
def test_closed_loop_matches_numpy_reference(traj: str) -> None:
    """2 s of SET1/SET2 under the paper's disturbance: usvcore's run equals the numpy loop."""
    t_final = 2.0
    res = usvcore.simulate(traj, usvcore.Adsc(a=A, b=B), t_final=t_final)
    rtraj = reference_loop.TRAJECTORIES[traj]
    rr = reference_loop.simulate(
        traj, reference_adsc.ReferenceAdsc(a=A, b=B, trajectory=rtraj), t_final=t_final
    )
    np.testing.assert_allclose(res.eta, rr.eta, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.nu, rr.nu, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.tau, rr.tau, rtol=0, atol=1e-6)
    np.testing.assert_allclose(list(res.miac().values()), rr.miac(), rtol=0, atol=1e-10)
    assert res.disturbance_estimate is None


def test_converges_on_paper_vessel_without_disturbance_with_exact_diagonal() -> None:
    """No disturbance, exact per-axis parameters of the paper's vessel: the coupling the model
    leaves out (mass coupling, Coriolis) keeps a bounded error on the arcs, but on SET1's last
    straight leg the error settles to a small value (well below the arc's peak)."""
    lin = usvcore.linearize("paper", 3.0)
    a = -np.diag(lin.A_nu)
    b = np.diag(lin.B_nu)
    res = usvcore.simulate("SET1", usvcore.Adsc(a=a, b=b), disturbance="none", record_every=10)
    assert res.ok
    err = np.linalg.norm(res.error, axis=1)
    t3 = 10 + 4 * math.pi
    arc = (res.t > 10) & (res.t < t3)
    end = res.t > res.t[-1] - 1.0
    assert err[end].max() < 0.02 * err[arc].max()


def test_open_loop_surge_step_is_first_order() -> None:
    """OpenLoop from rest at u = 1: u(t) = u_inf + (1 - u_inf) exp(-t / T_u) for the paper's
    linear surge, T_u = m11 / -X_u, u_inf = X / -X_u; v = r = 0 stay exact."""
    thrust = 3.0
    line = usvcore.SegmentTrajectory((0, 0, 0), 1.0, [usvcore.Line(10.0)])
    res = usvcore.simulate(
        line,
        usvcore.OpenLoop([thrust, 0, 0]),
        disturbance="none",
        dt=1e-2,
        initial_state=[0, 0, 0, 1, 0, 0],
    )
    x_u, m11 = -0.72253, 25.8
    u_inf = thrust / -x_u
    want = u_inf + (1 - u_inf) * np.exp(res.t * x_u / m11)
    np.testing.assert_allclose(res.nu[:, 0], want, rtol=0, atol=1e-10)
    assert np.all(res.nu[:, 1:] == 0.0)
    np.testing.assert_array_equal(res.tau, np.tile([thrust, 0, 0], (res.t.size, 1)))


def test_defaults_names_and_identified() -> None:
    c = usvcore.get_controller("c1")
    assert isinstance(c, usvcore.Adsc) and isinstance(usvcore.get_controller("adsc"), usvcore.Adsc)
    assert (c.k_v, c.k_c1, c.k_c2, c.d_w, c.tau) == (100.0, 1.0, 1.0, 0.1, 0.1)
    np.testing.assert_array_equal(c.gamma, [0.01] * 3)
    np.testing.assert_array_equal(c.a, usvcore.controllers.ADSC_A_PAPER)
    np.testing.assert_array_equal(c.b, usvcore.controllers.ADSC_B_PAPER)
    ident = usvcore.identify("cybership2")
    cs = ident.adsc(k_v=50.0)
    np.testing.assert_array_equal(cs.a, ident.a)
    np.testing.assert_array_equal(cs.b, ident.b)
    assert cs.k_v == 50.0
    with pytest.raises(
        TypeError,
        match=r"^adsc: unknown gain 'a'; expected one of \['d_w', 'gamma', 'k_c1', 'k_c2', 'k_v', 'tau'\]$",
    ):
        ident.adsc(a=[1.0, 1.0, 1.0])


@pytest.mark.parametrize(
    ("kwargs", "exc", "msg"),
    [
        (
            {"b": [1.0, 0.0, 1.0]},
            usvcore.ConfigurationError,
            "controller.b[1]: the input gain must be nonzero (the law divides by it), got 0",
        ),
        ({"tau": 0.0}, usvcore.ConfigurationError, "controller.tau must be > 0, got 0"),
        ({"k_v": -1.0}, usvcore.ConfigurationError, "controller.k_v must be > 0, got -1"),
        ({"d_w": -0.1}, usvcore.ConfigurationError, "controller.d_w: must be >= 0, got -0.1"),
        (
            {"gamma": [0.1, -0.1, 0]},
            usvcore.ConfigurationError,
            "controller.gamma[1]: must be >= 0, got -0.1",
        ),
        (
            {"a": [0.0, math.nan, 0.0]},
            usvcore.ConfigurationError,
            "controller.a[1]: expected a finite number, got nan",
        ),
        (
            {"a": [1.0, 2.0]},
            usvcore.ConfigurationError,
            "controller.a: expected a scalar or 3 values",
        ),
        ({"k_c1": "1"}, TypeError, "controller.k_c1: expected a float, got '1'"),
    ],
)
def test_bad_parameters_name_themselves(kwargs, exc, msg) -> None:
    with pytest.raises(exc) as info:
        usvcore.Adsc(**kwargs)
    assert str(info.value).startswith(msg)


def test_core_rejects_what_python_would() -> None:
    """The core validates too (for dicts built by hand)."""
    d = usvcore.Adsc().to_core() | {"b": [1.0, 0.0, 1.0]}
    with pytest.raises(usvcore.ConfigurationError, match=r"controller\.b\[1\]: the input gain"):
        _core.controller_output(
            controller=d, model=None, t=0.0, eta=[0, 0, 0], nu=[0, 0, 0], reference=[0.0] * 9
        )
    with pytest.raises(usvcore.ConfigurationError, match=r"^nu\[1\] must be finite, got NaN$"):
        _core.controller_output(
            controller=usvcore.Adsc().to_core(),
            model=None,
            t=0.0,
            eta=[0, 0, 0],
            nu=[0, math.nan, 0],
            reference=[0.0] * 9,
        )
    with pytest.raises(usvcore.ConfigurationError, match="controller.tau"):
        usvcore.OpenLoop([0.0, math.inf, 0.0])


@pytest.mark.parametrize(
    "ctrl",
    [
        usvcore.Adsc(),
        usvcore.Adsc(a=A, b=B, k_v=50.0, tau=0.2, gamma=[0.0, 0.01, 0.02]),
        usvcore.OpenLoop([1.0, -0.5, 0.25]),
    ],
)
def test_scenario_files_hold_c1_and_open_loop(ctrl, tmp_path) -> None:
    s = usvcore.Scenario("SET1", ctrl, t_final=0.5)
    path = tmp_path / "c.toml"
    s.save(path)
    loaded = usvcore.Scenario.load(path)
    assert loaded.to_toml() == s.to_toml()
    assert type(loaded.controller) is type(ctrl)
    np.testing.assert_array_equal(loaded.run().tau, s.run().tau)
    if isinstance(ctrl, usvcore.Adsc) and ctrl.k_v == 100.0:
        assert 'controller = "adsc"' in s.to_toml()

"""The linear model (8)-(14): ``usvcore.linearize`` against a finite-difference Jacobian of the
nonlinear model (3) with the water-jet (7), computed here from the core's M, C(nu), D(nu)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import usvcore

U0 = 3.0


def _f(vessel: usvcore.Vessel, x: np.ndarray, inp: np.ndarray) -> np.ndarray:
    """Nonlinear ``x-dot`` in the paper's coordinates ``x = [u, beta, psi, r]``,
    ``beta = atan2(v, u)``, inputs ``[T, delta]``; no disturbance."""
    u, beta, _, r = x
    v = u * math.tan(beta)
    nu = np.array([u, v, r])
    tau = usvcore.waterjet_tau(inp[0], inp[1], vessel.x_delta)
    m = vessel.mass_matrix()
    nu_dot = np.linalg.solve(m, tau - (vessel.coriolis(nu) + vessel.damping(nu)) @ nu)
    beta_dot = (u * nu_dot[1] - v * nu_dot[0]) / (u * u + v * v)
    return np.array([nu_dot[0], beta_dot, r, nu_dot[2]])


def _fd_jacobian(vessel: usvcore.Vessel, u0: float, t0: float) -> tuple[np.ndarray, np.ndarray]:
    x0 = np.array([u0, 0.0, 0.0, 0.0])
    i0 = np.array([t0, 0.0])
    assert np.abs(_f(vessel, x0, i0)[[0, 1, 3]]).max() < 1e-12, "not an equilibrium"
    h = 1e-7
    a = np.column_stack(
        [(_f(vessel, x0 + h * e, i0) - _f(vessel, x0 - h * e, i0)) / (2 * h) for e in np.eye(4)]
    )
    b = np.column_stack(
        [(_f(vessel, x0, i0 + h * e) - _f(vessel, x0, i0 - h * e)) / (2 * h) for e in np.eye(2)]
    )
    return a, b


@pytest.mark.parametrize("name", ["paper", "cybership2"])
def test_exact_linearisation_is_the_jacobian(name: str) -> None:
    lin = usvcore.linearize(name, U0)
    a_fd, b_fd = _fd_jacobian(usvcore.get_vessel(name), U0, lin.T0)
    # CyberShip II's |v| v terms have a kink at v = 0: a central difference of step h in beta
    # is off by h u0 |Y_|v|v| / m22 ~ 3e-7 there (the slope itself is 0), hence atol.
    np.testing.assert_allclose(lin.A_exact, a_fd, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(lin.B_exact, b_fd, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("name", ["paper", "cybership2"])
def test_paper_model_agrees_where_its_simplifications_hold(name: str) -> None:
    """(13)-(14) equal the Jacobian in the surge row and column (also with CyberShip II's
    nonlinear surge damping: a_u is the local slope) and in psi-dot = r."""
    lin = usvcore.linearize(name, U0)
    a_fd, b_fd = _fd_jacobian(usvcore.get_vessel(name), U0, lin.T0)
    np.testing.assert_allclose(lin.A[0], a_fd[0], rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(lin.A[:, 0], a_fd[:, 0], rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(lin.B[0], b_fd[0], rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(lin.A[2], a_fd[2], rtol=0, atol=1e-9)


def test_paper_model_disagrees_in_the_sway_yaw_block() -> None:
    """Where (10)-(11) neglect coupling, the paper's diagonal entries are far off (the sideslip
    entry even has the wrong sign), and the exact sway-yaw pair at 3 m/s is unstable. The
    sideslip's yaw-rate entry -K_beta / tau_beta is close (2 %): there the decoupling holds."""
    lin = usvcore.linearize("paper", U0)
    a_fd, b_fd = _fd_jacobian(usvcore.Vessel.paper(), U0, lin.T0)
    assert lin.A[1, 1] < 0 < a_fd[1, 1]
    assert abs(lin.A[3, 3] - a_fd[3, 3]) > 0.5 * abs(a_fd[3, 3])
    assert lin.A[1, 3] == pytest.approx(a_fd[1, 3], rel=0.03)
    # Munk moment: sideslip drives yaw, about -39 1/s^2 per rad; (13) has 0.
    assert lin.A[3, 1] == 0.0 and -40 < a_fd[3, 1] < -39
    # The nozzle's side force: (14) has no sideslip input.
    assert lin.B[1, 1] == 0.0 and abs(b_fd[1, 1]) > 1e-3
    assert abs(lin.B[3, 1] - b_fd[3, 1]) > 0.1 * abs(b_fd[3, 1])
    eig = np.linalg.eigvals(a_fd)
    assert eig.real.max() > 5.0
    assert np.linalg.eigvals(lin.A).real.max() <= 0.0  # (13) is stable by construction


def test_decoupled_vessel_agrees_except_the_two_printed_slips() -> None:
    """A vessel on which the paper's decoupling is exact (M diagonal, m11 = m22 so no Munk
    moment, N_v = 0): A of (13) equals the Jacobian entry by entry. B still differs in the two
    places the paper's (10)-(11) get wrong: the jet's side force (B[1, 1] = 0) and b_r, which
    as printed is B[3, 1] itself, so b_r / tau_r is off by 1 / tau_r."""
    p = usvcore.Vessel.paper()
    v = p.replace(x_udot=p.y_vdot, y_rdot=p.m * p.xg, n_vdot=p.m * p.xg, n_v=0.0, name="decoupled")
    lin = usvcore.linearize(v, U0)
    a_fd, b_fd = _fd_jacobian(v, U0, lin.T0)
    np.testing.assert_allclose(lin.A, a_fd, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(lin.A, lin.A_exact, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(lin.B[0], b_fd[0], rtol=1e-7)
    m22 = v.mass_matrix()[1, 1]
    assert lin.B[1, 1] == 0.0
    assert b_fd[1, 1] == pytest.approx(-lin.T0 / (m22 * U0), rel=1e-7)
    assert b_fd[3, 1] == pytest.approx(lin.b_r, rel=1e-7)
    assert lin.B[3, 1] == pytest.approx(lin.b_r / lin.tau_r, rel=1e-14)


def test_coefficients_as_printed() -> None:
    lin = usvcore.linearize()  # paper vessel, u0 = 3, T0 = -X_u u0, x_delta = 0.6735
    m, x_udot, x_u = 23.8, -2.0, -0.72253
    assert lin.x_delta == 0.6735 == usvcore.Vessel.paper().x_delta
    assert lin.T0 == pytest.approx(-x_u * U0, rel=1e-15)
    assert lin.a_u == pytest.approx(x_u / (m - x_udot), rel=1e-15)
    assert lin.b_u == pytest.approx(1 / (m - x_udot), rel=1e-15)
    assert lin.b_r == pytest.approx(lin.T0 * 0.6735 / (1.76 + 0.1), rel=1e-14)
    assert lin.tau_r == pytest.approx(1.86 / (1.1948 * U0 + 1.9), rel=1e-14)
    assert lin.tau_beta == pytest.approx(33.8 / 0.88965, rel=1e-14)
    assert lin.K_beta == pytest.approx((25.8 * U0 + 7.25) / (0.88965 * U0), rel=1e-14)
    assert set(lin.coefficients()) == {"a_u", "b_u", "tau_r", "b_r", "tau_beta", "K_beta"}
    other = usvcore.linearize("paper", U0, lin.T0, 0.5)
    assert other.b_r == pytest.approx(lin.b_r * 0.5 / 0.6735, rel=1e-14)


def test_bad_input() -> None:
    with pytest.raises(
        usvcore.ConfigurationError,
        match=r"^T0: \(8\) is an equilibrium only for T0 = d11\(u0\) u0 = 2.16759 N "
        r"at u0 = 3 m/s, got 2$",
    ):
        usvcore.linearize("paper", 3.0, 2.0)
    with pytest.raises(usvcore.ConfigurationError, match=r"^u0: must be > 0, got 0.0$"):
        usvcore.linearize("paper", 0.0)
    with pytest.raises(usvcore.ConfigurationError, match="^x_delta: must be finite"):
        usvcore.linearize("paper", 3.0, None, math.nan)
    with pytest.raises(TypeError, match="^u0: expected a number"):
        usvcore.linearize("paper", "3")


@pytest.mark.parametrize(
    ("u0", "text"),
    [
        (3.0, "3"),
        (30.0, "30"),
        (2.5, "25e-1"),
        (0.001, "1e-3"),
        (1.5e20, "15e19"),
        (2.123456789, "212346e-5"),
        (1e-5, "1e-05"),
    ],
)
@pytest.mark.parametrize("which", ["paper", "exact", "body"])
def test_statespace_of_any_u0_has_a_name_python_control_takes(u0, text, which) -> None:
    pytest.importorskip("control")
    sys_ = usvcore.linearize("cybership2", u0=u0).to_statespace(which)
    assert sys_.name == f"usvcore linear model ({which}, u0 = {text} m/s)"


def _refused(message: str, **kwargs) -> None:
    with pytest.raises(usvcore.ConfigurationError, match=f"^{re.escape(message)}$"):
        usvcore.linearize("paper", **kwargs)


@pytest.mark.parametrize("x_delta", [1e308, -1e308])
def test_an_x_delta_that_overflows_is_blamed_not_u0(x_delta) -> None:
    _refused(
        f"x_delta: the water-jet's yaw moment per radian of (7), x_delta T0 = {x_delta!r} m * "
        "2.16759 N, overflows; use a nozzle-to-CG distance of the vessel's size",
        x_delta=x_delta,
    )


def test_an_x_delta_whose_b_r_over_tau_r_overflows_is_refused() -> None:
    tau_r = usvcore.linearize("paper").tau_r
    b_r = float(2.16759 * 8e307 / usvcore.Vessel.paper().mass_matrix()[2, 2])
    _refused(
        f"x_delta: B[3, 1] = b_r / tau_r of (14) overflows (b_r = T0 x_delta / m33 = {b_r!r}, "
        f"tau_r = {tau_r!r} s); use a nozzle-to-CG distance of the vessel's size",
        x_delta=8e307,
    )
    assert np.isfinite(usvcore.linearize("paper", x_delta=5e307).B).all()


def test_a_tiny_u0_is_still_blamed_on_u0() -> None:
    _refused(
        "u0: the Jacobian of (3) at the equilibrium (8), u0 = 1e-310 m/s, overflows; use a "
        "speed the vessel can hold",
        u0=1e-310,
    )


@pytest.mark.parametrize("which", ["nu", 5, ["paper"]])
def test_statespace_of_an_unknown_which_is_a_configuration_error(which) -> None:
    message = (
        "to_statespace: which must be 'paper', 'exact', 'body', 'body_with_heading' or "
        f"'body_with_pose', got {which!r}"
    )
    with pytest.raises(usvcore.ConfigurationError, match=f"^{re.escape(message)}$"):
        usvcore.linearize().to_statespace(which)

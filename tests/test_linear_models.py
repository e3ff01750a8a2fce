"""The linear models by name (``LinearModel.matrices``, ``to_statespace``): their state and input
names, the body-force models against finite differences of the nonlinear model (6) and of
``usvcore.Plant``'s own flow, and the messages for a bad ``which`` and a missing python-control."""

from __future__ import annotations

import math
import re
import sys

import numpy as np
import pytest
import usvcore
from usvcore.linear import BODY_INPUTS, MODELS

U0 = 3.0
NAMES = ("paper", "exact", "body", "body_with_heading", "body_with_pose")
WHICH_MESSAGE = (
    "which must be 'paper', 'exact', 'body', 'body_with_heading' or 'body_with_pose', got {!r}"
)


def test_the_models_and_their_names() -> None:
    assert tuple(MODELS) == NAMES
    assert BODY_INPUTS == ("X", "Y", "N")
    assert MODELS["paper"] == MODELS["exact"] == (("u", "beta", "psi", "r"), ("T", "delta_r"))
    assert MODELS["body"] == (("u", "v", "r"), ("X", "Y", "N"))
    assert MODELS["body_with_heading"] == (("psi", "u", "v", "r"), ("X", "Y", "N"))
    assert MODELS["body_with_pose"] == (("x_e", "y_e", "psi", "u", "v", "r"), ("X", "Y", "N"))
    with pytest.raises(TypeError):
        MODELS["mine"] = MODELS["body"]  # type: ignore[index]


@pytest.mark.parametrize("which", NAMES)
def test_statespace_carries_the_names_and_the_matrices(which: str) -> None:
    control = pytest.importorskip("control")
    lin = usvcore.linearize("paper", U0)
    sys_ = lin.to_statespace(which)
    states, inputs = MODELS[which]
    assert isinstance(sys_, control.StateSpace) and sys_.isctime()
    assert sys_.state_labels == list(states)
    assert sys_.output_labels == list(states)
    assert sys_.input_labels == list(inputs)
    assert sys_.name == f"usvcore linear model ({which}, u0 = 3 m/s)"
    a, b = lin.matrices(which)
    assert a.shape == (len(states), len(states)) and b.shape == (len(states), len(inputs))
    np.testing.assert_array_equal(sys_.A, a)
    np.testing.assert_array_equal(sys_.B, b)
    np.testing.assert_array_equal(sys_.C, np.eye(len(states)))
    np.testing.assert_array_equal(sys_.D, np.zeros(b.shape))


def test_the_default_is_the_papers_model_with_water_jet_inputs() -> None:
    lin = usvcore.linearize("paper", U0)
    a, b = lin.matrices()
    np.testing.assert_array_equal(a, lin.A)
    np.testing.assert_array_equal(b, lin.B)
    control = pytest.importorskip("control")
    sys_ = lin.to_statespace()
    assert isinstance(sys_, control.StateSpace)
    assert sys_.input_labels == ["T", "delta_r"]
    np.testing.assert_array_equal(sys_.B, lin.B)


@pytest.mark.parametrize("which", NAMES)
def test_matrices_are_read_only(which: str) -> None:
    a, b = usvcore.linearize("paper", U0).matrices(which)
    with pytest.raises(ValueError, match="read-only"):
        a[0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        b[0, 0] = 1.0


def _nu_dot(vessel: usvcore.Vessel, nu: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """(6) without disturbance: ``M nu-dot = tau - C(nu) nu - D(nu) nu``."""
    m = vessel.mass_matrix()
    return np.linalg.solve(m, tau - (vessel.coriolis(nu) + vessel.damping(nu)) @ nu)


def _pose_dot(vessel: usvcore.Vessel, s: np.ndarray, tau: np.ndarray, u0: float) -> np.ndarray:
    """The nonlinear (1) and (6) in the line's frame: ``s = [x_e, y_e, psi, u, v, r]`` with the
    pose relative to a point running at ``u0`` along the line, ``psi`` the heading relative to
    the line's; ``(x_e, y_e)-dot = R(psi) [u, v] - [u0, 0]``."""
    _, _, psi, u, v, r = s
    c, sn = math.cos(psi), math.sin(psi)
    return np.array(
        [c * u - sn * v - u0, sn * u + c * v, r, *_nu_dot(vessel, np.array([u, v, r]), tau)]
    )


def _central(f, x0: np.ndarray, h: float) -> np.ndarray:
    return np.column_stack([(f(x0 + h * e) - f(x0 - h * e)) / (2 * h) for e in np.eye(x0.size)])


@pytest.mark.parametrize("name", ["paper", "cybership2"])
def test_body_model_is_the_jacobian_of_the_nonlinear_model(name: str) -> None:
    vessel = usvcore.get_vessel(name)
    lin = usvcore.linearize(name, U0)
    nu0 = np.array([U0, 0.0, 0.0])
    tau0 = np.array([lin.T0, 0.0, 0.0])
    assert np.abs(_nu_dot(vessel, nu0, tau0)).max() < 1e-12, "not an equilibrium"
    a_fd = _central(lambda nu: _nu_dot(vessel, nu, tau0), nu0, 1e-7)
    b_fd = _central(lambda tau: _nu_dot(vessel, nu0, tau), tau0, 1e-3)
    a, b = lin.matrices("body")
    # CyberShip II's |v| v terms have a kink at v = 0 (slope 0): a central difference of step h
    # is off by h |Y_|v|v| / m22| there, hence atol.
    np.testing.assert_allclose(a, a_fd, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(b, b_fd, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b, np.linalg.inv(vessel.mass_matrix()), rtol=1e-12)


@pytest.mark.parametrize("name", ["paper", "cybership2"])
def test_pose_model_is_the_jacobian_of_the_nonlinear_model_in_the_lines_frame(name: str) -> None:
    vessel = usvcore.get_vessel(name)
    lin = usvcore.linearize(name, U0)
    s0 = np.array([0.0, 0.0, 0.0, U0, 0.0, 0.0])
    tau0 = np.array([lin.T0, 0.0, 0.0])
    assert np.abs(_pose_dot(vessel, s0, tau0, U0)).max() < 1e-12, "not an equilibrium"
    a_fd = _central(lambda s: _pose_dot(vessel, s, tau0, U0), s0, 1e-7)
    b_fd = _central(lambda tau: _pose_dot(vessel, s0, tau, U0), tau0, 1e-3)
    a, b = lin.matrices("body_with_pose")
    np.testing.assert_allclose(a, a_fd, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(b, b_fd, rtol=1e-9, atol=1e-12)


def test_heading_and_pose_models_hold_the_body_model_and_the_kinematics() -> None:
    lin = usvcore.linearize("paper", U0)
    a3, b3 = lin.matrices("body")
    a4, b4 = lin.matrices("body_with_heading")
    expect_a4 = np.zeros((4, 4))
    expect_a4[0, 3] = 1.0  # psi-dot = r
    expect_a4[1:, 1:] = a3
    np.testing.assert_array_equal(a4, expect_a4)
    np.testing.assert_array_equal(b4, np.vstack([np.zeros((1, 3)), b3]))
    a6, b6 = lin.matrices("body_with_pose")
    expect_a6 = np.zeros((6, 6))
    expect_a6[0, 3] = 1.0  # x_e-dot = u
    expect_a6[1, 2], expect_a6[1, 4] = U0, 1.0  # y_e-dot = u0 psi + v
    expect_a6[2, 5] = 1.0  # psi-dot = r
    expect_a6[3:, 3:] = a3
    np.testing.assert_array_equal(a6, expect_a6)
    np.testing.assert_array_equal(b6, np.vstack([np.zeros((3, 3)), b3]))
    # The heading model is the pose model without x_e, y_e; at another speed y_e-dot follows u0.
    np.testing.assert_array_equal(a6[2:, 2:], a4)
    assert usvcore.linearize("paper", 1.5).matrices("body_with_pose")[0][1, 2] == 1.5


def _plant_jacobian(name: str, psi0: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Phi_h(s0 + eps e) - Phi_h(s0 - eps e)) / (2 eps h)`` with ``Phi_h`` one RK4 step of
    ``usvcore.Plant`` from the straight run along a line at heading ``psi0``, read in the line's
    frame, minus ``I / h``: ``A + h A^2 / 2 + O(h^2)`` (and ``B + h A B / 2`` for the inputs)."""
    lin = usvcore.linearize(name, U0)
    plant = usvcore.Plant(name, "none", dt=h, seed=0)
    c, s = math.cos(psi0), math.sin(psi0)
    rot = np.array([[c, -s], [s, c]])
    tau0 = np.array([lin.T0, 0.0, 0.0])

    def flow(dev: np.ndarray, tau: np.ndarray) -> np.ndarray:
        pos = rot @ dev[:2]
        plant.reset([pos[0], pos[1], psi0 + dev[2]], [U0 + dev[3], dev[4], dev[5]])
        state = plant.step(tau)
        out = np.empty(6)
        out[:2] = rot.T @ state[:2] - [U0 * h, 0.0]
        out[2:] = state[2:] - [psi0, U0, 0.0, 0.0]
        return out

    eps = 1e-5
    zero = np.zeros(6)
    a = _central(lambda d: flow(d, tau0), zero, eps)
    b = _central(lambda t: flow(zero, t), tau0, 1e-3)
    return (a - np.eye(6)) / h, b / h


@pytest.mark.parametrize("name", ["paper", "cybership2"])
def test_pose_model_is_the_plants_own_linearisation(name: str) -> None:
    """Independent of the model's formulas: one RK4 step of the plant, on a line at 40 degrees
    (so the frame's rotation counts), Richardson-extrapolated over the step to its Jacobian."""
    psi0 = math.radians(40.0)
    a1, b1 = _plant_jacobian(name, psi0, 2e-4)
    a2, b2 = _plant_jacobian(name, psi0, 4e-4)
    a_plant, b_plant = 2 * a1 - a2, 2 * b1 - b2
    a, b = usvcore.linearize(name, U0).matrices("body_with_pose")
    scale = np.abs(a).max()
    # Richardson leaves O(h^2): 2.5e-6 of the largest entry for CyberShip II.
    np.testing.assert_allclose(a, a_plant, rtol=0, atol=2e-5 * scale)
    np.testing.assert_allclose(b, b_plant, rtol=0, atol=2e-5 * np.abs(b).max())


@pytest.mark.parametrize("caller", ["matrices", "to_statespace"])
@pytest.mark.parametrize("which", ["nu", "Body", 5, None, ["paper"]])
def test_an_unknown_model_is_refused_by_name(caller: str, which: object) -> None:
    lin = usvcore.linearize()
    message = f"{caller}: " + WHICH_MESSAGE.format(which)
    with pytest.raises(usvcore.ConfigurationError, match=f"^{re.escape(message)}$"):
        getattr(lin, caller)(which)


def test_missing_python_control_says_what_to_install(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "control", None)
    message = (
        "to_statespace needs python-control, an optional dependency of usvcore: pip install control"
    )
    with pytest.raises(ImportError, match=f"^{re.escape(message)}$"):
        usvcore.linearize().to_statespace("body_with_pose")
    # The matrices need no python-control.
    assert usvcore.linearize().matrices("body_with_pose")[0].shape == (6, 6)

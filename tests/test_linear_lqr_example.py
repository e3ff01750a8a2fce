"""examples/lqr_on_plant.py: an LQR designed on the linear body-force model, closing the loop on
``usvcore.Plant``, against C3 on SET1. A shortened run (the first straight leg and the start of
the turn) keeps the errors bounded, and the table it prints holds what independent code finds."""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
import usvcore

pytest.importorskip("control")

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "lqr_on_plant.py"
T_FINAL = 14.0  # the straight leg ends near 10.2 s; the turn follows


@pytest.fixture(scope="module")
def example() -> ModuleType:
    spec = importlib.util.spec_from_file_location("lqr_on_plant", EXAMPLE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_the_design_stabilises_the_directionally_unstable_straight_run(example) -> None:
    gains = example.design()
    lin = usvcore.linearize("paper", 3.0)
    assert np.linalg.eigvals(lin.A_nu).real.max() > 0.4  # the open-loop sway-yaw pair
    assert gains.K.shape == (3, 9)
    # The closed loop of the design model with integral action, rebuilt here.
    a, b = lin.matrices("body_with_pose")
    a_aug = np.block([[a, np.zeros((6, 3))], [np.eye(3, 6), np.zeros((3, 3))]])
    b_aug = np.vstack([b, np.zeros((3, 3))])
    poles = np.linalg.eigvals(a_aug - b_aug @ gains.K)
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(gains.poles), rtol=1e-8)
    assert poles.real.max() < -1.0


def test_the_feedforward_on_a_straight_leg_is_the_equilibrium_thrust(example) -> None:
    traj = usvcore.get_trajectory("SET1")
    vessel = usvcore.Vessel.paper()
    eta_d, nu_d, tau_ff = example.reference(traj, np.array([0.0, 5.0]), vessel)
    np.testing.assert_allclose(nu_d, [[3.0, 0.0, 0.0]] * 2, atol=1e-12)
    t0 = usvcore.linearize("paper", 3.0).T0
    np.testing.assert_allclose(tau_ff, [[t0, 0.0, 0.0]] * 2, rtol=1e-12, atol=1e-12)
    # In the turn (r_d = 0.25 rad/s on a radius of 12 m) the feedforward holds the reference.
    _, nu_t, tau_t = example.reference(traj, np.array([16.28]), vessel)
    nu_dot = np.linalg.solve(
        vessel.mass_matrix(),
        tau_t[0] - (vessel.coriolis(nu_t[0]) + vessel.damping(nu_t[0])) @ nu_t[0],
    )
    np.testing.assert_allclose(nu_t[0], [3.0, 0.0, 0.25], atol=1e-9)
    np.testing.assert_allclose(nu_dot, 0.0, atol=1e-9)


def test_metrics_are_simulates_miac_on_a_simulate_result(example) -> None:
    res = usvcore.simulate("SET1", "dobsmc", t_final=3.0)
    got = example.metrics(res.t, res.error)
    for k, v in res.miac().items():
        assert got[f"miac_{k}"] == pytest.approx(v, rel=1e-9)
    rms = np.sqrt(np.mean(res.error[1:-1] ** 2, axis=0))  # the samples, equally spaced
    for j, k in enumerate(("x", "y", "psi")):
        assert got[f"rms_{k}"] == pytest.approx(rms[j], rel=2e-2)


def test_the_shortened_example_keeps_the_errors_bounded_and_prints_its_numbers(
    example, capsys
) -> None:
    table = example.main(T_FINAL)
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0] == "LQR gain K on [x_e, y_e, psi, u, v, r, z_x, z_y, z_psi] (rows X, Y, N):"
    assert "closed-loop poles of the design model: slowest -1.98+0j 1/s" in lines
    title = "SET1 under the disturbance (43), 0 to 14.000 s, RK4 dt = 1 ms"
    assert title in lines
    body = lines[lines.index(title) + 3 : lines.index(title) + 6]
    labels = ("LQR on Plant, T_c = 2 ms", "C3, T_c = 2 ms", "C3")
    assert [row[0] for row in table] == list(labels)

    # The LQR's row: its loop again, scored here by a sum of trapezoids over the 1 ms steps.
    run = example.lqr_run(example.design(), T_FINAL)
    assert run["t"].size == 14001 and run["t"][-1] == pytest.approx(T_FINAL, abs=1e-12)
    err = run["error"]
    assert np.abs(err).max(axis=0).max() < 0.02  # m and rad: bounded through the turn's start
    assert np.abs(err[-1]).max() < 0.01
    mid = 0.5 * (np.abs(err[1:]) + np.abs(err[:-1]))
    miac = mid.sum(axis=0) * 1e-3 / T_FINAL
    rms = np.sqrt((0.5 * (err[1:] ** 2 + err[:-1] ** 2)).sum(axis=0) * 1e-3 / T_FINAL)
    c3 = usvcore.simulate("SET1", "dobsmc", t_final=T_FINAL).miac()
    c3_sampled = usvcore.simulate(
        "SET1", "dobsmc", t_final=T_FINAL, sampling=usvcore.SampledControl(0.002)
    ).miac()
    expected = {
        labels[0]: [*miac, *rms],
        labels[1]: [c3_sampled["x"], c3_sampled["y"], c3_sampled["psi"]],
        labels[2]: [c3["x"], c3["y"], c3["psi"]],
    }
    for line, label in zip(body, labels, strict=True):
        assert line.startswith(label + "  ")
        values = [float(v) for v in line[len(label) :].split()]
        assert len(values) == 6
        want = expected[label]
        np.testing.assert_allclose(values[: len(want)], want, rtol=5e-3)  # 3 digits printed
    # The LQR's errors are larger than C3's, within a factor of 10 here.
    lqr_miac, c3_miac = table[0][1:4], table[2][1:4]
    assert all(1.0 < a / b < 10.0 for a, b in zip(lqr_miac, c3_miac, strict=True))
    assert re.fullmatch(r"\(\d+\.\d s for the three runs\)", lines[-1])


def test_the_guide_quotes_the_full_examples_table(example, capsys) -> None:
    """docs/linear_design.md shows the table the full example prints, digit for digit."""
    guide = (EXAMPLE.parents[1] / "docs" / "linear_design.md").read_text(encoding="utf-8")
    quoted = guide.split("<!-- lqr-table -->\n```text\n", 1)[1].split("\n```", 1)[0]
    table = example.main()
    capsys.readouterr()
    assert str(table) == quoted

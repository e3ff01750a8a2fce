"""SimulationResult.plot and BatchResult.plot: the figures hold the result's own arrays, in the
axes and with the labels the docs promise (the figures were also checked as images once)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import usvcore  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def c3() -> usvcore.SimulationResult:
    return usvcore.simulate("SET1", "dobsmc", t_final=4.0, record_every=5)


@pytest.fixture(scope="module")
def pid() -> usvcore.SimulationResult:
    return usvcore.simulate("SET2", "pid", t_final=3.0, record_every=5)


def _line(ax, label: str):
    found = [ln for ln in ax.get_lines() if ln.get_label() == label]
    assert len(found) == 1, (label, [ln.get_label() for ln in ax.get_lines()])
    return found[0]


def test_all_with_an_observer_has_path_errors_tau_and_disturbance(c3) -> None:
    fig = c3.plot()
    assert isinstance(fig, Figure)
    assert fig in map(plt.figure, plt.get_fignums())  # a pyplot figure: plt.show() shows it
    axes = fig.axes
    assert len(axes) == 1 + 3 * 3
    path = axes[0]
    assert (path.get_xlabel(), path.get_ylabel()) == ("x (m)", "y (m)")
    ref, vessel = _line(path, "reference"), _line(path, "vessel")
    np.testing.assert_array_equal(ref.get_xdata(), c3.eta_d[:, 0])
    np.testing.assert_array_equal(ref.get_ydata(), c3.eta_d[:, 1])
    np.testing.assert_array_equal(vessel.get_xdata(), c3.eta[:, 0])
    np.testing.assert_array_equal(vessel.get_ydata(), c3.eta[:, 1])
    errors, tau, dist = axes[1:4], axes[4:7], axes[7:10]
    for j in range(3):
        (e,) = errors[j].get_lines()
        np.testing.assert_array_equal(e.get_xdata(), c3.t)
        np.testing.assert_array_equal(e.get_ydata(), c3.error[:, j])
        (u,) = tau[j].get_lines()
        np.testing.assert_array_equal(u.get_ydata(), c3.tau[:, j])
        np.testing.assert_array_equal(_line(dist[j], "d").get_ydata(), c3.disturbance[:, j])
        hat = _line(dist[j], r"$\hat d$").get_ydata()
        assert c3.disturbance_estimate is not None
        np.testing.assert_array_equal(hat, c3.disturbance_estimate[:, j])
    assert [a.get_ylabel() for a in errors] == [r"$x_e$ (m)", r"$y_e$ (m)", r"$\psi_e$ (rad)"]
    assert [a.get_ylabel() for a in tau] == ["X (N)", "Y (N)", "N (N m)"]
    assert errors[2].get_xlabel() == "t (s)"
    assert fig.get_suptitle() == "SET1, controller dobsmc, vessel paper: t_final = 4 s"


def test_all_without_an_observer_has_no_disturbance_column(pid) -> None:
    fig = pid.plot()
    assert len(fig.axes) == 1 + 2 * 3
    assert not any("hat" in ln.get_label() for a in fig.axes for ln in a.get_lines())


def test_single_kinds_on_new_and_given_axes(c3, pid) -> None:
    fig = c3.plot(kind="path")
    assert len(fig.axes) == 1
    fig = pid.plot(kind="disturbance")  # no observer: d alone
    assert len(fig.axes) == 3
    for j, ax in enumerate(fig.axes):
        (d,) = ax.get_lines()
        np.testing.assert_array_equal(d.get_ydata(), pid.disturbance[:, j])
    # One given axes: the three channels in it, labelled by channel.
    own, ax = plt.subplots()
    assert c3.plot(ax=ax, kind="errors") is own
    got = {ln.get_label(): ln.get_ydata() for ln in ax.get_lines()}
    assert list(got) == [r"$x_e$ (m)", r"$y_e$ (m)", r"$\psi_e$ (rad)"]
    for j, values in enumerate(got.values()):
        np.testing.assert_array_equal(values, c3.error[:, j])
    # Three given axes: one channel in each.
    own, axes = plt.subplots(1, 3)
    assert c3.plot(ax=axes, kind="tau") is own
    for j in range(3):
        np.testing.assert_array_equal(axes[j].get_lines()[0].get_ydata(), c3.tau[:, j])


def test_command_is_drawn_where_it_differs_from_the_delivered_force() -> None:
    res = usvcore.simulate(
        "SET1", "dobsmc", t_final=1.0, actuator=usvcore.ForceLimits(max=[20.0, 20.0, 20.0])
    )
    assert res.tau_command is not None
    fig = res.plot(kind="tau")
    for j, ax in enumerate(fig.axes):
        np.testing.assert_array_equal(_line(ax, "delivered").get_ydata(), res.tau[:, j])
        np.testing.assert_array_equal(_line(ax, "command").get_ydata(), res.tau_command[:, j])


def test_bad_plot_arguments(c3) -> None:
    with pytest.raises(ValueError, match=r"^plot: kind must be one of 'all', 'path'.*got 'bode'$"):
        c3.plot(kind="bode")
    _, ax = plt.subplots()
    with pytest.raises(ValueError, match=r"^plot: kind='all' draws a figure of its own"):
        c3.plot(ax=ax)
    with pytest.raises(
        TypeError, match=r"^plot: ax must be None, a matplotlib Axes or a sequence of 3"
    ):
        c3.plot(ax="left", kind="errors")
    _, two = plt.subplots(1, 2)
    with pytest.raises(TypeError, match=r"sequence of 3 Axes for kind='tau', got ndarray$"):
        c3.plot(ax=two, kind="tau")


def test_batch_plot_histograms_hold_every_ok_run() -> None:
    base = usvcore.Scenario("SET1", "dobsmc", t_final=2.0)
    runs = [base.replace(controller=usvcore.DobSmc(k=k)) for k in (4.0, 6.0, 8.0, 10.0, 12.0)]
    runs.append(base.replace(controller=usvcore.DobSmc(k=-10.0), t_final=20.0))  # diverges
    batch = usvcore.simulate_batch(runs)
    assert batch.status.tolist().count("diverged") == 1
    fig = batch.plot(bins=3)
    assert len(fig.axes) == 6
    assert fig.get_suptitle() == "5 of 6 runs reached t_final (1 diverged)"
    ok = batch.ok
    for row, metric in enumerate((batch.miac, batch.control_effort)):
        for j in range(3):
            ax = fig.axes[3 * row + j]
            counts = [p.get_height() for p in ax.patches]
            assert len(counts) == 3 and sum(counts) == 5
            np.testing.assert_array_equal(_line(ax, "runs").get_xdata(), metric[ok, j])
            assert ax.get_ylabel() == "runs"
    assert fig.axes[0].get_xlabel() == r"MIAC (44), $x_e$ (m)"
    assert fig.axes[5].get_xlabel() == "control effort, N (N m)"


def test_a_diverged_run_plots_its_valid_part() -> None:
    res = usvcore.simulate("SET1", usvcore.DobSmc(k=-10.0), t_final=20.0)
    assert res.status == "diverged" and res.status_time is not None
    fig = res.plot()
    assert fig.get_suptitle().endswith(f"diverged at t = {res.status_time:.4g} s of 20 s")
    np.testing.assert_array_equal(_line(fig.axes[0], "vessel").get_xdata(), res.eta[:, 0])


def test_batch_plot_with_no_ok_run_says_so() -> None:
    bad = usvcore.Scenario("SET1", usvcore.DobSmc(k=-10.0), t_final=20.0)
    with pytest.raises(ValueError, match=r"^plot: none of the 1 runs reached t_final"):
        usvcore.simulate_batch([bad]).plot()


def test_plots_module_is_public_and_documented() -> None:
    import usvcore.plots as plots

    assert usvcore.plots is plots
    for name in ("plot_result", "plot_batch"):
        assert name in plots.__all__
        doc = getattr(plots, name).__doc__
        assert "Parameters" in doc and "Returns" in doc and "Raises" in doc
    assert "plot_result" in plots.__doc__ and "plot_batch" in plots.__doc__

"""Figures of runs and batches (matplotlib), and the reproduction's Figs. 3-8.

Figures of any result, as :meth:`SimulationResult.plot` and :meth:`BatchResult.plot` draw
them (each returns the :class:`matplotlib.figure.Figure`; with ``ax=None`` it is a new pyplot
figure, so it shows in a notebook or with ``plt.show()``):

- :func:`plot_result`: one run: ``kind="path"`` (the vessel's path against the reference in
  the plane; for a path-following run, :func:`plot_path_following`), ``"errors"``
  (``e = eta - eta_d``, heading wrapped), ``"tau"`` (the control, and the command where
  actuators or sampling make them differ), ``"disturbance"`` (``d`` of (43) and the observer's
  ``d-hat`` of (19), where the controller has an observer), or ``"all"``;
- :func:`plot_batch`: a batch: histograms of MIAC (44) and of the control effort per channel,
  with one tick per run.

The reproduction's figures (``usvcore reproduce``), each written to a PNG file whose path is
returned, drawn on figures that need no display or pyplot (so they can be drawn from any
thread, whatever the user's backend):

- :func:`desired_trajectory`: Fig. 3 (SET1) / Fig. 6 (SET2), the path and ``eta_d(t)``;
- :func:`tracking`: Fig. 4 / Fig. 7, the paths of C1, C2, C3 and their tracking errors;
- :func:`observer`: Fig. 5 / Fig. 8, C3's estimate ``d-hat`` against ``d`` and the error;
- :func:`identification`: the step responses and the identified models' responses;
- :func:`path_tracks` and :func:`cross_track`: the path-following study's tracks and ``e(t)``
  (``usvcore pathfollow``).

Axes of the plane (every figure here): ``x`` (north) horizontal, ``y`` (east) vertical, equal
scale; NED headings are clockwise from north, so a turn to starboard draws counterclockwise.

Importing this module imports matplotlib (``import usvcore`` does not).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ._plot_base import _FORCE, _MARGINS, COLORS, _axes_for, _new_figure, _save
from .path_plots import (  # noqa: F401  (re-exported: plots.plot_path_following, ...)
    PATH_LABELS,
    _path_following,
    cross_track,
    path_tracks,
    plot_path_following,
)

# The result types are named here for the reader only. Importing them, even under
# TYPE_CHECKING, would make this module and the result classes (whose methods call it) import
# each other in a circle; the functions take the results duck-typed.
SimulationResult = Any
BatchResult = Any
Identification = Any
Trajectory = Any


def desired_trajectory(traj: Trajectory, fig_no: int, path: Path) -> Path:
    """The desired path ``(x_d, y_d)`` and ``x_d, y_d, psi_d`` against time.

    Parameters
    ----------
    traj : Trajectory
        The reference ((45)-(50) for the paper's SETs), sampled at 2001 times over
        ``[0, traj.t_final]``.
    fig_no : int
        The figure number in the title.
    path : Path
        The image file to write (its suffix picks the format; PNG at 100 dpi for ``.png``).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OSError
        ``path`` cannot be written.
    """
    t = np.linspace(0.0, traj.t_final, 2001)
    eta_d, _, _ = traj.evaluate(t)
    fig = Figure(figsize=(11, 5))
    margins = _MARGINS | {"top": 0.87, "bottom": 0.1}
    grid = fig.add_gridspec(3, 2, width_ratios=(1.0, 1.3), **margins, wspace=0.22, hspace=0.35)
    ax = fig.add_subplot(grid[:, 0])
    ax.plot(eta_d[:, 0], eta_d[:, 1], color=COLORS["desired"], label="desired path")
    ax.plot(
        *eta_d[0, :2],
        "o",
        color="tab:red",
        label=f"start, t = 0 s ({eta_d[0, 0]:g}, {eta_d[0, 1]:g})",
    )
    ax.plot(*eta_d[-1, :2], "s", color="tab:purple", label=f"end, t = {traj.t_final:.4g} s")
    for k in range(1, 8):
        i = k * (len(t) - 1) // 8
        d = eta_d[i + 1, :2] - eta_d[i, :2]
        ax.annotate(
            "",
            xy=eta_d[i, :2] + d,
            xytext=(eta_d[i, 0], eta_d[i, 1]),
            arrowprops={"arrowstyle": "->", "color": "gray", "lw": 1.5},
        )
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("(a) desired path (arrows: direction of travel)")
    names = (r"$x_d$ (m)", r"$y_d$ (m)", r"$\psi_d$ (rad)")
    for j in range(3):
        axj = fig.add_subplot(grid[j, 1])
        axj.plot(t, eta_d[:, j], color=COLORS["desired"], label=names[j].split(" ")[0])
        axj.set_ylabel(names[j])
        axj.grid(True, alpha=0.3)
        axj.legend(loc="best", fontsize=8)
        if j == 0:
            axj.set_title(r"(b) $\eta_d(t)$")
        if j == 2:
            axj.set_xlabel("t (s)")
    fig.suptitle(f"Fig. {fig_no}: the desired trajectory of {traj.name}")
    return _save(fig, path)


def tracking(runs: Mapping[str, SimulationResult], fig_no: int, path: Path) -> Path:
    """Paths of the controllers against the desired one, and ``|e|`` per channel (log scale).

    Parameters
    ----------
    runs : mapping of str to SimulationResult
        The runs by label, ``"C1"``, ``"C2"`` and/or ``"C3"`` (the labels pick the colours);
        the first one's reference is drawn as the desired path.
    fig_no : int
        The figure number in the title.
    path : Path
        The image file to write (its suffix picks the format; PNG at 100 dpi for ``.png``).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    KeyError
        A label other than ``"C1"``, ``"C2"``, ``"C3"``.
    StopIteration
        ``runs`` is empty.
    OSError
        ``path`` cannot be written.
    """
    first = next(iter(runs.values()))
    fig = Figure(figsize=(12, 6.5))
    grid = fig.add_gridspec(3, 2, width_ratios=(1.0, 1.4), **_MARGINS, wspace=0.2, hspace=0.3)
    ax = fig.add_subplot(grid[:, 0])
    ax.plot(
        first.eta_d[:, 0],
        first.eta_d[:, 1],
        "--",
        color=COLORS["desired"],
        lw=2.5,
        label="desired",
        zorder=1,
    )
    for name, res in runs.items():
        ax.plot(res.eta[:, 0], res.eta[:, 1], color=COLORS[name], lw=1.2, label=name, zorder=2)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("(a) tracking (the paths overlap at this scale)")
    labels = (r"$|x_e|$ (m)", r"$|y_e|$ (m)", r"$|\psi_e|$ (rad)")
    for j in range(3):
        axj = fig.add_subplot(grid[j, 1])
        for name, res in runs.items():
            axj.semilogy(
                res.t,
                np.maximum(np.abs(res.error[:, j]), 1e-9),
                color=COLORS[name],
                lw=1.0,
                label=name,
            )
        axj.set_ylabel(labels[j])
        axj.set_ylim(1e-9, None)
        axj.grid(True, which="major", alpha=0.3)
        axj.legend(loc="lower right", fontsize=8, ncol=3)
        if j == 0:
            axj.set_title(r"(b) tracking errors $e = \eta - \eta_d$ (log scale, floor $10^{-9}$)")
        if j == 2:
            axj.set_xlabel("t (s)")
    fig.suptitle(
        f"Fig. {fig_no}: tracking of {first.trajectory.name} with C1, C2 and C3 "
        "(paper vessel, disturbance (43))"
    )
    return _save(fig, path)


def observer(res: SimulationResult, fig_no: int, path: Path) -> Path:
    """C3's disturbance estimate against the true ``d`` and the estimation error.

    Parameters
    ----------
    res : SimulationResult
        A run with an observer (C3): its ``d`` (43) against ``d-hat`` (19), and
        ``d~ = d - d-hat`` on a log scale.
    fig_no : int
        The figure number in the title.
    path : Path
        The image file to write (its suffix picks the format; PNG at 100 dpi for ``.png``).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        The run has no disturbance estimate (its controller has no observer).
    OSError
        ``path`` cannot be written.
    """
    if res.disturbance_estimate is None or res.disturbance_error is None:
        raise ValueError("observer: the run has no disturbance estimate (not C3)")
    fig = Figure(figsize=(12, 6.5))
    axes = fig.subplots(3, 2, sharex=True)
    fig.subplots_adjust(**_MARGINS, wspace=0.22, hspace=0.12)
    for j, (name, what, unit) in enumerate(_FORCE):
        ax = axes[j, 0]
        ax.plot(res.t, res.disturbance[:, j], color="tab:red", lw=1.6, label=f"d ({name})")
        ax.plot(
            res.t,
            res.disturbance_estimate[:, j],
            "--",
            color="tab:blue",
            lw=1.2,
            label=rf"$\hat d$ ({name})",
        )
        ax.set_ylabel(f"{what} {name} ({unit})")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
        err = np.abs(res.disturbance_error[:, j])
        ax = axes[j, 1]
        ax.semilogy(
            res.t,
            np.maximum(err, 1e-9),
            color="tab:purple",
            lw=1.0,
            label=rf"$|\tilde d|$ ({name})",
        )
        ax.set_ylabel(rf"$|\tilde d|$ ({unit})")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[0, 0].set_title(r"(a) true $d$ (43) and observer estimate $\hat d$ (19), body frame")
    axes[0, 1].set_title(r"(b) estimation error $\tilde d = d - \hat d$ (log scale)")
    axes[2, 0].set_xlabel("t (s)")
    axes[2, 1].set_xlabel("t (s)")
    fig.suptitle(
        f"Fig. {fig_no}: the observation performance of observer (19) in {res.trajectory.name} (C3)"
    )
    return _save(fig, path)


def identification(ident: Identification, path: Path) -> Path:
    """Step responses of the nonlinear plant and of the identified linear models.

    Parameters
    ----------
    ident : Identification
        What :func:`usvcore.identification.identify` returned (its surge, sway and yaw
        responses).
    path : Path
        The image file to write (its suffix picks the format; PNG at 100 dpi for ``.png``).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OSError
        ``path`` cannot be written.
    """
    fig = Figure(figsize=(13, 4))
    axes = fig.subplots(1, 3)
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.13, top=0.85, wspace=0.33)
    surge, sway, yaw = ident.responses
    ax = axes[0]
    ax.plot(surge.t, surge.measured[:, 0], color="black", lw=2.5, label="nonlinear plant")
    ax.plot(surge.t, surge.fitted[:, 0], "--", color="tab:red", lw=1.2, label="identified model")
    ax.set_title(f"(a) surge: thrust step {surge.step[0]:.3g} N")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"$\Delta u$ (m/s)")
    for ax, resp, what in (
        (axes[1], sway, "side-force step {:.0e} N"),
        (axes[2], yaw, "yaw-moment step {:.0e} N m"),
    ):
        size = resp.step[1] if resp.name == "sway" else resp.step[2]
        ax.plot(resp.t, resp.measured[:, 0], color="black", lw=2.5, label="v, nonlinear plant")
        ax.plot(resp.t, resp.fitted[:, 0], "--", color="tab:red", lw=1.2, label="v, identified")
        ax.plot(
            resp.t, resp.measured[:, 1], color="lightskyblue", lw=3.0, label="r, nonlinear plant"
        )
        ax.plot(resp.t, resp.fitted[:, 1], ":", color="navy", lw=1.5, label="r, identified")
        ax.set_title(f"({'b' if resp.name == 'sway' else 'c'}) {resp.name}: " + what.format(size))
        ax.set_xlabel("t (s)")
        ax.set_ylabel("v (m/s), r (rad/s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.suptitle(
        f"Identification: open-loop step responses at u0 = {ident.u0:g} m/s "
        f"({ident.vessel.name} vessel; sway-yaw is open-loop unstable)"
    )
    return _save(fig, path)


# -- figures of any result -------------------------------------------------------------------

#: The kinds of :func:`plot_result`.
KINDS = ("all", "path", "errors", "tau", "disturbance")

_ERROR_LABELS = (r"$x_e$ (m)", r"$y_e$ (m)", r"$\psi_e$ (rad)")
_TAU_LABELS = ("X (N)", "Y (N)", "N (N m)")
_D_LABELS = (r"$d_X$ (N)", r"$d_Y$ (N)", r"$d_N$ (N m)")


def _path(ax: Axes, res: SimulationResult) -> None:
    if getattr(res, "path", None) is not None:
        _path_following(ax, res)
        return
    ax.plot(
        res.eta_d[:, 0], res.eta_d[:, 1], "--", color=COLORS["desired"], lw=2.0, label="reference"
    )
    ax.plot(res.eta[:, 0], res.eta[:, 1], color="tab:blue", lw=1.2, label="vessel")
    ax.plot(res.eta[:1, 0], res.eta[:1, 1], "o", color="tab:red", label="start (t = 0)")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("path in the plane (earth frame)")


def _channels(
    axes: list[Axes],
    t: np.ndarray,
    series: Sequence[tuple[np.ndarray, str, dict[str, Any]]],
    labels: Sequence[str],
    title: str,
) -> None:
    """Channel ``j`` of every series on ``axes[j]``; when all three axes are one, the channels
    share it in colours of their own (the series told apart by line style)."""
    shared = len(set(map(id, axes))) == 1
    channel_colors = ("tab:blue", "tab:orange", "tab:green")
    for j in range(3):
        ax = axes[j]
        for values, name, style in series:
            if shared:
                style = {**style, "color": channel_colors[j]}
                label = labels[j] if len(series) == 1 else f"{name}, {labels[j]}"
            else:
                label = name
            ax.plot(t, values[:, j], label=label, **style)
        if not shared:
            ax.set_ylabel(labels[j])
        ax.grid(True, alpha=0.3)
        if shared or len(series) > 1:
            ax.legend(loc="best", fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("t (s)")


def _errors(axes: list[Axes], res: SimulationResult) -> None:
    _channels(
        axes,
        res.t,
        [(res.error, "error", {"color": "tab:blue", "lw": 1.0})],
        _ERROR_LABELS,
        r"tracking error $e = \eta - \eta_d$",
    )


def _tau(axes: list[Axes], res: SimulationResult) -> None:
    series: list[tuple[np.ndarray, str, dict[str, Any]]] = [
        (res.tau, "delivered" if res.tau_command is not None else "tau", {"lw": 1.0})
    ]
    if res.tau_command is not None:
        series.append((res.tau_command, "command", {"ls": "--", "lw": 0.8}))
    _channels(axes, res.t, series, _TAU_LABELS, r"control $\tau$ (body frame)")


def _disturbance(axes: list[Axes], res: SimulationResult) -> None:
    series: list[tuple[np.ndarray, str, dict[str, Any]]] = [
        (res.disturbance, "d", {"color": "tab:red", "lw": 1.6})
    ]
    title = "disturbance d (body frame)"
    if res.disturbance_estimate is not None:
        series.append(
            (res.disturbance_estimate, r"$\hat d$", {"color": "tab:blue", "ls": "--", "lw": 1.2})
        )
        title = r"disturbance $d$ and observer estimate $\hat d$ (19)"
    _channels(axes, res.t, series, _D_LABELS, title)


_PANELS = {"errors": _errors, "tau": _tau, "disturbance": _disturbance}


def plot_result(res: SimulationResult, ax: Any = None, kind: str = "all") -> Figure:
    """A figure of one run.

    Parameters
    ----------
    res : SimulationResult
    ax : matplotlib Axes, sequence of Axes, optional
        Where to draw. None: a new pyplot figure, laid out for ``kind``. One Axes: ``"path"``
        there, or the three channels of ``"errors"``, ``"tau"`` or ``"disturbance"`` in it
        together. A sequence of three Axes: one channel in each. ``kind="all"`` needs None.
    kind : {"all", "path", "errors", "tau", "disturbance"}
        ``"path"``: the vessel's ``(x, y)`` against the reference's ``(x_d, y_d)``; for a
        :class:`usvcore.PathFollowing` run, the path, its waypoints and the track
        (:func:`plot_path_following`);
        ``"errors"``: ``x_e, y_e, psi_e`` against ``t``; ``"tau"``: ``X, Y, N`` (and the command,
        dashed, where it differs from what was delivered); ``"disturbance"``: ``d`` and, with an
        observer, ``d-hat``; ``"all"``: every one of them in one figure (the disturbance only
        where the controller has an observer).

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.

    Raises
    ------
    ValueError
        An unknown ``kind``, or ``kind="all"`` with ``ax`` given.
    TypeError
        ``ax`` is not an Axes or a sequence of three of them (one for ``"path"``).
    """
    if kind not in KINDS:
        raise ValueError(f"plot: kind must be one of {', '.join(map(repr, KINDS))}, got {kind!r}")
    if kind == "path":
        fig, axes = _axes_for(kind, ax, 1, (6.0, 5.5))
        _path(axes[0], res)
        return fig
    if kind != "all":
        fig, axes = _axes_for(kind, ax, 3, (8.0, 6.5))
        _PANELS[kind](axes, res)
        return fig
    if ax is not None:
        raise ValueError("plot: kind='all' draws a figure of its own; give ax=None or one kind")
    columns = ["errors", "tau"] + (["disturbance"] if res.disturbance_estimate is not None else [])
    fig = _new_figure((5.0 + 4.5 * len(columns), 7.0))
    grid = fig.add_gridspec(
        3,
        1 + len(columns),
        width_ratios=(1.25, *[1.0] * len(columns)),
        left=0.05,
        right=0.99,
        bottom=0.08,
        top=0.9,
        wspace=0.3,
        hspace=0.15,
    )
    _path(fig.add_subplot(grid[:, 0]), res)
    for c, name in enumerate(columns, start=1):
        first = fig.add_subplot(grid[0, c])
        axes = [first] + [fig.add_subplot(grid[j, c], sharex=first) for j in (1, 2)]
        for a in axes[:2]:
            a.tick_params(labelbottom=False)
        _PANELS[name](axes, res)
    status = (
        f"t_final = {res.t_final:.4g} s"
        if res.ok or res.status_time is None
        else f"{res.status} at t = {res.status_time:.4g} s of {res.t_final:.4g} s"
    )
    fig.suptitle(
        f"{res.trajectory.name}, controller {res.controller.kind}, vessel {res.vessel.name}: "
        + status
    )
    return fig


_BATCH_METRICS = (
    ("miac", (r"$x_e$", r"$y_e$", r"$\psi_e$"), ("m", "m", "rad"), "MIAC (44)"),
    ("control_effort", ("X", "Y", "N"), ("N", "N", "N m"), "control effort"),
)


def plot_batch(batch: BatchResult, *, bins: int | str = "auto") -> Figure:
    """Histograms of MIAC (44) and control effort over the runs of a batch that reached
    ``t_final`` (diverged and failed runs are counted in the title, not drawn).

    Parameters
    ----------
    batch : BatchResult
    bins : int or str
        As :func:`numpy.histogram_bin_edges` takes them (default ``"auto"``).

    Returns
    -------
    matplotlib.figure.Figure
        A new pyplot figure: row 0 MIAC of ``x_e, y_e, psi_e``, row 1 the effort of
        ``X, Y, N``; each axes has the histogram and a tick per run at its bottom.

    Raises
    ------
    ValueError
        No run of the batch reached ``t_final``.
    """
    ok = np.asarray(batch.ok)
    if not ok.any():
        raise ValueError(f"plot: none of the {len(batch)} runs reached t_final; nothing to show")
    fig = _new_figure((12.0, 6.5))
    axes = fig.subplots(2, 3, squeeze=False)
    fig.subplots_adjust(left=0.07, right=0.99, bottom=0.09, top=0.88, wspace=0.28, hspace=0.45)
    for row, (name, channels, units, what) in enumerate(_BATCH_METRICS):
        values = np.asarray(getattr(batch, name))[ok]
        for j in range(3):
            ax = axes[row, j]
            v = values[:, j]
            ax.hist(v, bins=np.histogram_bin_edges(v, bins=bins), color="tab:blue", alpha=0.7)
            # One tick per run along the bottom (in axes height, whatever the counts).
            ax.plot(
                v,
                np.full_like(v, 0.03),
                "|",
                color="black",
                ms=10,
                label="runs",
                transform=ax.get_xaxis_transform(),
            )
            ax.xaxis.set_major_locator(MaxNLocator(4))
            ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 4), useOffset=False)
            ax.set_xlabel(f"{what}, {channels[j]} ({units[j]})")
            ax.set_ylabel("runs")
            ax.grid(True, alpha=0.3)
            ax.set_title(f"median {np.median(v):.4g}, max {v.max():.4g}", fontsize=9)
    counts = {
        s: int(np.count_nonzero(np.asarray(batch.status) == s)) for s in ("diverged", "failed")
    }
    others = ", ".join(f"{n} {s}" for s, n in counts.items() if n)
    fig.suptitle(
        f"{int(ok.sum())} of {len(batch)} runs reached t_final" + (f" ({others})" if others else "")
    )
    return fig


__all__ = [
    "COLORS",
    "KINDS",
    "desired_trajectory",
    "identification",
    "observer",
    "cross_track",
    "path_tracks",
    "plot_batch",
    "plot_path_following",
    "plot_result",
    "tracking",
]

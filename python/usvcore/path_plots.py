"""The figures of path following (:class:`usvcore.PathFollowing` runs): the path with its
waypoints and switch circles and the vessel's track in the plane (x, north, horizontal; y, east,
vertical; equal scale, as the other plots), and the cross-track error over time. Used by
:meth:`usvcore.SimulationResult.plot` (``kind="path"``) and the study ``usvcore pathfollow``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ._plot_base import COLORS, _axes_for, _save

# The result type is named for the reader only (the functions take results duck-typed).
SimulationResult = Any

#: What the path-following figures call the lines (the tests find them by these labels).
PATH_LABELS = {
    "path": "path",
    "waypoints": "waypoints",
    "switch": "switch radius",
    "ends": "path start, end",
    "track": "vessel",
    "start": "start (t = 0)",
}


def _path_points(path: Any) -> tuple[np.ndarray, np.ndarray | None]:
    """The path as ``(m, 2)`` points, and its waypoints (None for a curve)."""
    waypoints = getattr(path, "waypoints", None)
    if waypoints is not None:
        return np.asarray(waypoints, dtype=np.float64), np.asarray(waypoints, dtype=np.float64)
    return np.asarray(path.points(), dtype=np.float64), None


def _draw_path(ax: Axes, path: Any) -> None:
    """The path, its waypoints and switch circles (a waypoint path), or its ends (a curve)."""
    points, waypoints = _path_points(path)
    ax.plot(
        points[:, 0], points[:, 1], "--", color=COLORS["desired"], lw=1.6, label=PATH_LABELS["path"]
    )
    if waypoints is not None:
        ax.plot(
            waypoints[:, 0],
            waypoints[:, 1],
            "s",
            color="tab:purple",
            ms=5,
            label=PATH_LABELS["waypoints"],
        )
        radius = float(getattr(path, "switch_radius", 0.0))
        if radius > 0.0:
            a = np.append(np.linspace(0.0, 2.0 * np.pi, 61), np.nan)
            cx = (waypoints[1:-1, 0, None] + radius * np.cos(a)).ravel()
            cy = (waypoints[1:-1, 1, None] + radius * np.sin(a)).ravel()
            ax.plot(cx, cy, ":", color="tab:purple", lw=0.8, label=PATH_LABELS["switch"])
    else:
        ends = points[[0, -1]]
        ax.plot(ends[:, 0], ends[:, 1], "s", color="tab:purple", ms=5, label=PATH_LABELS["ends"])


def _plane_axes(ax: Axes) -> None:
    ax.set_xlabel("x, north (m)")
    ax.set_ylabel("y, east (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)


def _path_following(ax: Axes, res: SimulationResult) -> None:
    path = res.spec.controller.path
    _draw_path(ax, path)
    ax.plot(res.eta[:, 0], res.eta[:, 1], color="tab:blue", lw=1.2, label=PATH_LABELS["track"])
    ax.plot(res.eta[:1, 0], res.eta[:1, 1], "o", color="tab:red", label=PATH_LABELS["start"])
    _plane_axes(ax)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"path following: {type(path).__name__}, {res.controller.guidance.kind} guidance")


def plot_path_following(res: SimulationResult, ax: Axes | None = None) -> Figure:
    """The path of a path-following run, its waypoints and the vessel's track in the plane.

    ``x`` (north) horizontal, ``y`` (east) vertical, equal scale. Drawn: the path (``"path"``:
    a waypoint path's legs, or a curve's :meth:`points`), the waypoints (``"waypoints"``) and
    the switch circles around the inner ones (``"switch radius"``, when the radius is > 0), or
    a curve's two ends (``"path start, end"``), the track ``(x, y)`` (``"vessel"``) and its
    start (``"start (t = 0)"``).

    Parameters
    ----------
    res : SimulationResult
        A run of a :class:`usvcore.PathFollowing` controller.
    ax : matplotlib Axes, optional
        Where to draw; default a new pyplot figure.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        The run has no path records (its controller is not a PathFollowing).
    TypeError
        ``ax`` is not an Axes.
    """
    if getattr(res, "path", None) is None:
        raise ValueError(
            "plot: the run has no path records; its controller is not a PathFollowing "
            f"(it is {res.controller.kind!r})"
        )
    fig, axes = _axes_for("path", ax, 1, (6.0, 5.5))
    _path_following(axes[0], res)
    return fig


#: Line colours of the guidance laws in the study's figures, line styles of the laws.
GUIDANCE_COLORS = {"LOS": "tab:orange", "ILOS": "tab:green", "ALOS": "tab:blue"}
LAW_STYLES = {"PID": "-", "DOB-SMC": "--"}


def path_tracks(runs: Mapping[tuple[str, str], SimulationResult], title: str, path: Path) -> Path:
    """The tracks of the path-following study's runs on one path, with the path and its
    waypoints (as :func:`plot_path_following`).

    Parameters
    ----------
    runs : mapping of (guidance, law) to SimulationResult
        The runs on one path, keyed by guidance (``"LOS"``, ``"ILOS"``, ``"ALOS"``: the colour)
        and law (``"PID"``, ``"DOB-SMC"``: the line style); the first one's path is drawn.
    title : str
        The figure's title.
    path : Path
        The image file to write (PNG at 100 dpi for ``.png``).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    KeyError
        A guidance or law name other than those above.
    StopIteration
        ``runs`` is empty.
    OSError
        ``path`` cannot be written.
    """
    first = next(iter(runs.values()))
    fig = Figure(figsize=(8.0, 6.5))
    ax = fig.add_subplot(1, 1, 1)
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.09, top=0.9)
    _draw_path(ax, first.spec.controller.path)
    for (guidance, law), res in runs.items():
        ax.plot(
            res.eta[:, 0],
            res.eta[:, 1],
            LAW_STYLES[law],
            color=GUIDANCE_COLORS[guidance],
            lw=1.0,
            label=f"{guidance} + {law}",
        )
    _plane_axes(ax)
    ax.legend(loc="best", fontsize=8)
    fig.suptitle(title)
    return _save(fig, path)


def cross_track(runs: Mapping[tuple[str, str], SimulationResult], title: str, path: Path) -> Path:
    """The cross-track error ``e(t)`` of each run on one path: one panel per law (in the order
    of ``runs``), one line per guidance law (colours as :func:`path_tracks`).

    Parameters
    ----------
    runs : mapping of (guidance, law) to SimulationResult
        As :func:`path_tracks`; ``e`` is column 0 of each run's ``path`` records.
    title : str
        The figure's title.
    path : Path
        The image file to write.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    KeyError
        A guidance name other than those of :func:`path_tracks`.
    OSError
        ``path`` cannot be written.
    """
    laws = list(dict.fromkeys(law for _, law in runs))
    fig = Figure(figsize=(10.0, 2.2 + 2.3 * len(laws)))
    axes = np.atleast_1d(fig.subplots(len(laws), 1, sharex=True, squeeze=False)[:, 0])
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.1, top=0.88, hspace=0.15)
    for ax, law in zip(axes, laws, strict=True):
        for (guidance, lw), res in runs.items():
            if lw == law:
                ax.plot(
                    res.t, res.path[:, 0], color=GUIDANCE_COLORS[guidance], lw=1.0, label=guidance
                )
        ax.axhline(0.0, color="black", lw=0.6)
        ax.set_ylabel(f"e (m), {law}")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=3)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(title)
    return _save(fig, path)

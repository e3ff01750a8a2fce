"""``render_mode="rgb_array"``: the path, the vessel's track and the vessel, drawn off-screen."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: Image size (pixels).
WIDTH, HEIGHT = 480, 480


def _hull(eta: NDArray[np.float64], length: float) -> NDArray[np.float64]:
    """Corners of a pointed hull outline at pose ``eta`` (earth frame, x north, y east)."""
    body = np.array([[0.6, 0.0], [0.2, 0.25], [-0.4, 0.25], [-0.4, -0.25], [0.2, -0.25]])
    body = body * length
    c, s = np.cos(eta[2]), np.sin(eta[2])
    rot = np.array([[c, -s], [s, c]])
    return np.asarray(eta[:2] + body @ rot.T)


def draw(
    reference: NDArray[np.float64] | None,
    track: NDArray[np.float64],
    now: NDArray[np.float64],
) -> NDArray[np.uint8]:
    """An ``(HEIGHT, WIDTH, 3)`` image: the reference path (grey), the track so far (blue),
    the reference point now (red) and the vessel (drawn 4 % of the view long)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(WIDTH / 100, HEIGHT / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    pts = [track[:, :2]] if track.size else []
    if reference is not None:
        ax.plot(reference[:, 1], reference[:, 0], color="0.6", lw=1.5)
        pts.append(reference[:, :2])
    allp = np.concatenate(pts) if pts else np.zeros((1, 2))
    span = float(np.ptp(allp, axis=0).max()) + 2.0
    if track.size:
        ax.plot(track[:, 1], track[:, 0], color="tab:blue", lw=1.2)
        hull = _hull(track[-1, :3], 0.04 * span)
        ax.fill(hull[:, 1], hull[:, 0], color="tab:blue")
    ax.plot(now[1], now[0], "o", color="tab:red", ms=4)
    ax.set_aspect("equal")
    ax.set_xlabel("y (m)")
    ax.set_ylabel("x (m)")
    fig.tight_layout()
    canvas.draw()
    img = np.asarray(canvas.buffer_rgba())[:, :, :3]
    return np.array(img, dtype=np.uint8)

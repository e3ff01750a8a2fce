"""``render_mode="rgb_array"``: the path, the vessel's track and the vessel, drawn off-screen.

The plane is drawn as the figures of :mod:`usvcore.plots` draw it: ``x`` (north) horizontal,
increasing to the right, ``y`` (east) vertical, increasing upwards, equal scale, with ticks and
the axis labels ``x, north (m)`` and ``y, east (m)``. NED headings are clockwise from north, so
a turn to starboard draws counterclockwise.

The image is drawn with Pillow (which matplotlib, a dependency of usvcore, installs), at twice
the size and then halved, which smooths the lines. It does not import matplotlib, whose figure
and Agg canvas take 0.4 s or more to import (most of an episode's first frame when the image
is a matplotlib figure) and a figure about 50 ms to lay out and draw: with Pillow a frame, the
first included, takes milliseconds (``benches/bench_envs_render.py``).
"""

from __future__ import annotations

import functools
import importlib.util
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: Image size (pixels).
WIDTH, HEIGHT = 480, 480
#: The axis labels, as :func:`usvcore.path_plots.plot_path_following` writes them.
XLABEL, YLABEL = "x, north (m)", "y, east (m)"
#: The drawing's oversampling: drawn at this multiple of the size, then reduced.
_SS = 2
#: Margins of the axes box (pixels of the image): left, right, top, bottom.
_LEFT, _RIGHT, _TOP, _BOTTOM = 62, 14, 14, 46
#: Colours (those of matplotlib's ``tab:`` palette and grey 0.6, as the figures use).
PATH_GREY, TRACK_BLUE, POINT_RED = (153, 153, 153), (31, 119, 180), (214, 39, 40)
_TEXT_PT = 11


def _pil() -> Any:
    try:
        from PIL import Image, ImageDraw, ImageFont
    except ImportError as exc:  # pragma: no cover - Pillow comes with matplotlib
        raise ImportError(
            "render: drawing the environment needs Pillow, which matplotlib installs; "
            "reinstall matplotlib (pip install --force-reinstall matplotlib)"
        ) from exc
    return Image, ImageDraw, ImageFont


@functools.lru_cache(maxsize=4)
def _font(size: int) -> Any:
    """DejaVu Sans (the figures' font, from matplotlib's data, found without importing
    matplotlib) at ``size`` pixels, or Pillow's own font where it is not found."""
    _, _, image_font = _pil()
    spec = importlib.util.find_spec("matplotlib")
    if spec is not None and spec.submodule_search_locations:
        for root in spec.submodule_search_locations:
            ttf = Path(root) / "mpl-data" / "fonts" / "ttf" / "DejaVuSans.ttf"
            if ttf.is_file():
                return image_font.truetype(str(ttf), size)
    return image_font.load_default(size)


def _hull(eta: NDArray[np.float64], length: float) -> NDArray[np.float64]:
    """Corners of a pointed hull outline at pose ``eta`` (earth frame, x north, y east)."""
    body = np.array([[0.6, 0.0], [0.2, 0.25], [-0.4, 0.25], [-0.4, -0.25], [0.2, -0.25]])
    body = body * length
    c, s = np.cos(eta[2]), np.sin(eta[2])
    rot = np.array([[c, -s], [s, c]])
    return np.asarray(eta[:2] + body @ rot.T)


def ticks(lo: float, hi: float, most: int = 6) -> NDArray[np.float64]:
    """Round tick values in ``[lo, hi]`` (steps of 1, 2, 2.5 or 5 times a power of ten), at
    most ``most`` of them.

    Parameters
    ----------
    lo, hi : float
        The axis' limits, ``lo < hi``.
    most : int
        The largest number of ticks.

    Returns
    -------
    ndarray
        The ticks, increasing.
    """
    span = hi - lo
    raw = span / max(most - 1, 1)
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * power >= raw)
    first = math.ceil(lo / step - 1e-9) * step
    values = first + step * np.arange(int((hi - first) / step + 1e-9) + 1)
    return np.asarray(values + 0.0)  # no -0


def _label(v: float) -> str:
    text = f"{v:.6g}"
    return "0" if text in ("-0", "0") else text.replace("-", "\N{MINUS SIGN}")


class _View:
    """The map of the plane's ``(x, y)`` to the image's pixels (oversampled): ``x`` to the
    right, ``y`` upwards, equal scale, the points' box centred in the axes."""

    def __init__(self, points: NDArray[np.float64]) -> None:
        lo, hi = points.min(axis=0), points.max(axis=0)
        span = float(np.max(hi - lo)) + 2.0
        pad = 0.05 * span
        lo, hi = lo - pad, hi + pad
        self.box = (_LEFT * _SS, _TOP * _SS, (WIDTH - _RIGHT) * _SS, (HEIGHT - _BOTTOM) * _SS)
        width, height = self.box[2] - self.box[0], self.box[3] - self.box[1]
        self.scale = min(width / (hi[0] - lo[0]), height / (hi[1] - lo[1]))
        mid = (lo + hi) / 2
        self.x0 = mid[0] - width / 2 / self.scale
        self.y0 = mid[1] - height / 2 / self.scale
        self.x1 = self.x0 + width / self.scale
        self.y1 = self.y0 + height / self.scale

    def pixels(self, xy: NDArray[np.float64]) -> list[tuple[float, float]]:
        """Pixels ``(column, row)`` of points ``(m, 2)`` ``[x, y]``."""
        col = self.box[0] + (xy[:, 0] - self.x0) * self.scale
        row = self.box[3] - (xy[:, 1] - self.y0) * self.scale
        return list(zip(col.tolist(), row.tolist(), strict=True))


def _axes(image: Any, draw: Any, view: _View) -> None:
    """The axes' box, ticks, tick labels and axis labels."""
    image_mod, image_draw, _ = _pil()
    font = _font(_TEXT_PT * _SS)
    left, top, right, bottom = view.box
    black, tick = (0, 0, 0), 4 * _SS
    draw.rectangle(view.box, outline=black, width=_SS)
    for v in ticks(view.x0, view.x1):
        ((c, _),) = view.pixels(np.array([[v, view.y0]]))
        draw.line([(c, bottom), (c, bottom + tick)], fill=black, width=_SS)
        draw.text((c, bottom + tick + _SS), _label(v), fill=black, font=font, anchor="mt")
    for v in ticks(view.y0, view.y1):
        ((_, r),) = view.pixels(np.array([[view.x0, v]]))
        draw.line([(left - tick, r), (left, r)], fill=black, width=_SS)
        draw.text((left - tick - 2 * _SS, r), _label(v), fill=black, font=font, anchor="rm")
    draw.text(
        ((left + right) / 2, image.height - 3 * _SS), XLABEL, fill=black, font=font, anchor="md"
    )
    # The y label, written along the axis (rotated a quarter turn counterclockwise).
    x0, y0, x1, y1 = font.getbbox(YLABEL)
    text = image_mod.new("L", (x1 - x0 + 2, y1 - y0 + 2), 0)
    image_draw.Draw(text).text((1 - x0, 1 - y0), YLABEL, fill=255, font=font)
    text = text.rotate(90, expand=True)
    at = (3 * _SS, int((top + bottom) / 2 - text.height / 2))
    image.paste(image_mod.new("RGB", text.size, black), at, text)


def draw(
    reference: NDArray[np.float64] | None,
    track: NDArray[np.float64],
    now: NDArray[np.float64],
) -> NDArray[np.uint8]:
    """An ``(HEIGHT, WIDTH, 3)`` image: the reference path (grey), the track so far (blue),
    the reference point now (red) and the vessel (drawn 4 % of the view long); ``x``
    horizontal, ``y`` vertical (module docstring).

    Parameters
    ----------
    reference : (m, >= 2), optional
        Points ``[x, y, ...]`` of the path.
    track : (k, >= 3)
        The vessel's states ``[x, y, psi, ...]`` so far (may be empty).
    now : (>= 2,)
        The point drawn in red: the reference now, or the path's closest point.

    Returns
    -------
    ndarray of uint8, shape (HEIGHT, WIDTH, 3)
    """
    image_mod, image_draw, _ = _pil()
    pts = [track[:, :2]] if track.size else []
    if reference is not None:
        pts.append(reference[:, :2])
    pts.append(np.asarray(now[:2], dtype=np.float64)[None, :])
    view = _View(np.concatenate(pts))
    image = image_mod.new("RGB", (WIDTH * _SS, HEIGHT * _SS), (255, 255, 255))
    pen = image_draw.Draw(image)
    pen.rectangle(view.box, fill=(255, 255, 255))
    if reference is not None and len(reference) > 1:
        pen.line(view.pixels(reference[:, :2]), fill=PATH_GREY, width=3 * _SS)
    if track.size:
        if len(track) > 1:
            pen.line(view.pixels(track[:, :2]), fill=TRACK_BLUE, width=2 * _SS)
        span = max(view.x1 - view.x0, view.y1 - view.y0)
        pen.polygon(view.pixels(_hull(track[-1, :3], 0.04 * span)), fill=TRACK_BLUE)
    ((c, r),) = view.pixels(np.asarray(now[:2], dtype=np.float64)[None, :])
    dot = 3 * _SS
    pen.ellipse((c - dot, r - dot, c + dot, r + dot), fill=POINT_RED)
    # Whatever reaches past the axes (a line's width) is cut at the box.
    left, top, right, bottom = view.box
    white = (255, 255, 255)
    for box in (
        (0, 0, left - 1, image.height),
        (right + 1, 0, image.width, image.height),
        (0, 0, image.width, top - 1),
        (0, bottom + 1, image.width, image.height),
    ):
        pen.rectangle(box, fill=white)
    _axes(image, pen, view)
    small = image.reduce(_SS)
    return np.array(small, dtype=np.uint8)

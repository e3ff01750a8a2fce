"""Animations of runs: the vessel moving in the plane, written to a GIF or an MP4 file.

:meth:`SimulationResult.animate` and :meth:`BatchResult.animate` call :func:`animate` and
:func:`animate_batch`. Each frame shows, in the plane of the report's figures (``x``, north,
horizontal; ``y``, east, vertical; equal scale, as :mod:`usvcore.plots`):

- the reference ``eta_d`` as a dashed line and the reference point now, or, for a
  path-following run (:class:`usvcore.PathFollowing`), the path and its waypoints, as
  :func:`usvcore.plots.plot_path_following` draws them;
- the track so far, and the hull: the pointed outline the environments' ``rgb_array`` render
  draws, at the recorded pose ``(x, y, psi)``;
- the force arrow: the planar part ``(X, Y)`` of the control ``tau`` (body frame), rotated into
  the earth frame, with its scale in the caption (the yaw moment ``N`` is not drawn);
- the time.

A batch draws all its recorded runs at once, one colour each.

Frames are recorded samples: the one at or before each frame's time (no interpolation), so a
frame shows a pose the run had. By default a run becomes :data:`DEFAULT_FRAMES` frames; give
``speed`` (simulated seconds per second of the file), ``every`` (every how many recorded
samples) or ``frames`` instead.

The scene is drawn off-screen: its static part (axes, reference, path, legend) once, and each
frame restores it and draws the moving artists, made once and updated, on it (blitting). A
file gets these frames; without a path, the returned ``FuncAnimation`` shows them as an image,
so that a frame costs its moving parts only, in a notebook as in a file.

Writers: ``.gif`` through Pillow (installed with matplotlib), ``.mp4`` through ffmpeg, where
matplotlib finds it (``matplotlib.animation.writers.is_available("ffmpeg")``). No other
dependency. Importing this module imports matplotlib (``import usvcore`` does not).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.animation import FuncAnimation, writers
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from numpy.typing import NDArray

from ._plot_base import COLORS, _new_figure
from ._validate import positive_int, real
from .errors import ConfigurationError
from .path_plots import _draw_path, _path_points

# The result types are named for the reader only: the functions take them duck-typed (the
# result classes' methods call this module).
SimulationResult = Any
BatchResult = Any

#: Frames of an animation when neither ``speed``, ``every`` nor ``frames`` is given.
DEFAULT_FRAMES = 60

#: The most frames an animation may have (a GIF's frames are kept in memory until it is
#: written, a byte a pixel).
MAX_FRAMES = 10_000

#: The file suffixes written, and matplotlib's writer for each.
WRITERS = {".gif": "pillow", ".mp4": "ffmpeg"}

#: The hull outline in body coordinates, in hull lengths (bow at +x): the shape the
#: environments' ``rgb_array`` render draws.
HULL = np.array([[0.6, 0.0], [0.2, 0.25], [-0.4, 0.25], [-0.4, -0.25], [0.2, -0.25]])

# Where the plane's axes sit in the figure (fractions of its width and height).
_AXES = (0.12, 0.13, 0.84, 0.8)

#: The longest force arrow, in hull lengths (drawn for the largest ``|(X, Y)|`` of the runs).
ARROW_HULLS = 2.5


def hull_outline(eta: NDArray[np.float64], length: float) -> NDArray[np.float64]:
    """The corners of the hull outline at pose ``eta``, earth frame.

    Parameters
    ----------
    eta : (3,) array
        ``[x (m), y (m), psi (rad)]``: the body origin and the heading (from north, clockwise).
    length : float
        The drawn hull length (m).

    Returns
    -------
    (5, 2) ndarray
        ``(x, y)`` of the corners, bow first.
    """
    c, s = math.cos(eta[2]), math.sin(eta[2])
    body = HULL * length
    return np.column_stack(
        (eta[0] + c * body[:, 0] - s * body[:, 1], eta[1] + s * body[:, 0] + c * body[:, 1])
    )


def animate(
    result: SimulationResult,
    path: str | os.PathLike[str] | None = None,
    *,
    fps: float = 10.0,
    speed: float | None = None,
    every: int | None = None,
    frames: int | None = None,
    dpi: float = 80.0,
    figsize: tuple[float, float] = (6.0, 5.0),
    hull_length: float | None = None,
) -> Path | FuncAnimation:
    """Animate one run: the hull along the reference, the track, the force arrow and the time.

    Parameters
    ----------
    result : SimulationResult
        The run (a diverged run is animated over its valid part).
    path : str or os.PathLike, optional
        The file to write: ``.gif`` (Pillow) or ``.mp4`` (ffmpeg). None: no file; the
        :class:`matplotlib.animation.FuncAnimation` is returned (on a pyplot figure, to show
        in a notebook with ``IPython.display.HTML(anim.to_jshtml())`` or in a window with
        ``plt.show()``).
    fps : float
        Frames per second of the file.
    speed : float, optional
        Simulated seconds per second of the file: a frame every ``speed / fps`` seconds.
    every : int, optional
        A frame every ``every`` recorded samples.
    frames : int, optional
        The number of frames, evenly spaced in time over the run. At most one of ``speed``,
        ``every`` and ``frames``; with none, :data:`DEFAULT_FRAMES` frames. The last recorded
        sample is always the last frame.
    dpi : float
        Pixels per inch of the frames (``figsize`` times ``dpi`` is the frame size in pixels).
    figsize : (float, float)
        Width and height of the figure (inches).
    hull_length : float, optional
        The drawn hull length (m); default 4 % of the plane shown (plus 2 m), as the
        environments' render draws the vessel, so that it is seen at any scale.

    Returns
    -------
    pathlib.Path or matplotlib.animation.FuncAnimation
        The file written, or the animation when ``path`` is None.

    Raises
    ------
    ConfigurationError
        An unknown suffix, a writer that is not available (ffmpeg for ``.mp4``), ``fps``,
        ``speed``, ``dpi``, ``figsize`` or ``hull_length`` not > 0, ``every`` or ``frames``
        < 1, more than one of ``speed``, ``every`` and ``frames``, more than
        :data:`MAX_FRAMES` frames, or a run without a recorded sample.
    TypeError
        An option of the wrong type.
    OSError
        The file cannot be written.
    """
    return _animate([result], None, path, fps, speed, every, frames, dpi, figsize, hull_length)


def animate_batch(
    batch: BatchResult,
    path: str | os.PathLike[str] | None = None,
    *,
    fps: float = 10.0,
    speed: float | None = None,
    every: int | None = None,
    frames: int | None = None,
    dpi: float = 80.0,
    figsize: tuple[float, float] = (6.0, 5.0),
    hull_length: float | None = None,
    cmap: str | None = None,
) -> Path | FuncAnimation:
    """Animate the runs of a batch together: one hull, track and arrow per run, one colour each.

    Runs end at their own times (a diverged run at the end of its valid part) and then stay
    where they ended; the frames cover the longest. ``every`` counts the samples of the
    longest run. Failed runs (no records) are left out.

    Parameters
    ----------
    batch : BatchResult
        A batch run with ``simulate_batch(..., metrics_only=False)`` (which keeps the records).
    path : str or os.PathLike, optional
        As :func:`animate`.
    fps, speed, every, frames, dpi, figsize, hull_length
        As :func:`animate`.
    cmap : str, optional
        A matplotlib colormap name for the runs' colours; default ``"tab10"`` for up to ten
        runs, ``"viridis"`` beyond.

    Returns
    -------
    pathlib.Path or matplotlib.animation.FuncAnimation
        The file written, or the animation when ``path`` is None.

    Raises
    ------
    ConfigurationError
        The batch kept no records or has no run with records, an unknown ``cmap``, or a bad
        option (as :func:`animate`).
    TypeError
        An option of the wrong type.
    OSError
        The file cannot be written.
    """
    if batch.results is None:
        raise ConfigurationError(
            "animate: the batch kept no records; run it with "
            "simulate_batch(scenarios, metrics_only=False)"
        )
    runs = [(i, r) for i, r in enumerate(batch.results) if r is not None]
    if not runs:
        raise ConfigurationError(
            f"animate: none of the batch's {len(batch.results)} runs has records (all failed)"
        )
    if cmap is not None and not isinstance(cmap, str):
        raise TypeError(f"cmap: expected a colormap name, got {type(cmap).__name__}")
    import matplotlib

    name = cmap or ("tab10" if len(runs) <= 10 else "viridis")
    if name not in matplotlib.colormaps:
        raise ConfigurationError(f"cmap: unknown colormap {name!r}")
    colormap = matplotlib.colormaps[name]
    n = len(runs)
    if getattr(colormap, "N", 256) <= 20:  # a qualitative map: its colours one after another
        colors = [colormap(k % colormap.N) for k in range(n)]
    else:
        colors = [colormap(k / max(n - 1, 1)) for k in range(n)]
    labels = [f"scenarios[{i}]: {r.controller.kind}" for i, r in runs]
    return _animate(
        [r for _, r in runs],
        (labels, colors),
        path,
        fps,
        speed,
        every,
        frames,
        dpi,
        figsize,
        hull_length,
    )


def _writer_for(path: str | os.PathLike[str]) -> tuple[Path, str]:
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path: expected a str, an os.PathLike or None, got {type(path).__name__}")
    out = Path(path)
    suffix = out.suffix.lower()
    if suffix not in WRITERS:
        what = repr(out.suffix) if suffix else "a file without a suffix"
        raise ConfigurationError(
            f"path: cannot write an animation to {what} ({out.name}); expected '.gif' "
            "(Pillow) or '.mp4' (ffmpeg)"
        )
    name = WRITERS[suffix]
    if not writers.is_available(name):
        raise ConfigurationError(
            f"path: writing {suffix!r} needs matplotlib's {name!r} writer, which is not "
            f"available here (install {name} so that matplotlib finds it, or write a '.gif')"
        )
    return out, name


def _frame_times(
    t_end: float,
    t_long: NDArray[np.float64],
    fps: float,
    speed: float | None,
    every: int | None,
    frames: int | None,
) -> NDArray[np.float64]:
    given = [
        k for k, v in (("speed", speed), ("every", every), ("frames", frames)) if v is not None
    ]
    if len(given) > 1:
        raise ConfigurationError(
            f"animate: give at most one of speed, every and frames, got {' and '.join(given)}"
        )
    if speed is not None:
        step = real("speed", speed, positive=True) / fps
        count = math.floor(t_end / step) + 2 if t_end / step < MAX_FRAMES else MAX_FRAMES + 1
        what = f"speed={speed!r} at fps={fps!r}"
    elif every is not None:
        every = positive_int("every", every)
        count = -(-t_long.size // every) + 1
        what = f"every={every}"
    else:
        count = DEFAULT_FRAMES if frames is None else positive_int("frames", frames)
        what = f"frames={count}"
    if count > MAX_FRAMES:
        raise ConfigurationError(
            f"animate: {what} makes more than MAX_FRAMES = {MAX_FRAMES} frames for "
            f"{t_end:g} s; ask for fewer frames"
        )
    if speed is not None:
        times = np.arange(count - 1) * step
        times = times[times < t_end]
    elif every is not None:
        times = t_long[:-1:every]
    else:
        return np.linspace(0.0, t_end, count) if count > 1 else np.array([t_end])
    return np.append(times, t_end)


def _check_options(
    fps: Any, dpi: Any, figsize: Any, hull_length: Any
) -> tuple[float, float, tuple[float, float], float | None]:
    fps = real("fps", fps, positive=True)
    dpi = real("dpi", dpi, positive=True)
    if isinstance(figsize, (str, bytes)) or not isinstance(figsize, (Sequence, np.ndarray)):
        raise TypeError(
            f"figsize: expected (width, height) in inches, got {type(figsize).__name__}"
        )
    if len(figsize) != 2:
        raise ConfigurationError(
            f"figsize: expected (width, height) in inches, got {len(figsize)} values"
        )
    size = (
        real("figsize[0]", figsize[0], positive=True),
        real("figsize[1]", figsize[1], positive=True),
    )
    length = None if hull_length is None else real("hull_length", hull_length, positive=True)
    return fps, dpi, size, length


def _animate(
    runs: list[SimulationResult],
    batch: tuple[list[str], list[Any]] | None,
    path: str | os.PathLike[str] | None,
    fps: Any,
    speed: Any,
    every: Any,
    frames: Any,
    dpi: Any,
    figsize: Any,
    hull_length: Any,
) -> Path | FuncAnimation:
    fps, dpi, size, length = _check_options(fps, dpi, figsize, hull_length)
    target = None if path is None else _writer_for(path)
    for k, r in enumerate(runs):
        if r.t.size == 0:
            where = "the run" if batch is None else batch[0][k]
            raise ConfigurationError(f"animate: {where} has no recorded sample")
    longest = max(runs, key=lambda r: float(r.t[-1]))
    t_end = float(longest.t[-1])
    times = _frame_times(t_end, longest.t, fps, speed, every, frames)
    # The sample shown in each frame: the last one at or before the frame's time.
    index = [np.clip(np.searchsorted(r.t, times, side="right") - 1, 0, r.t.size - 1) for r in runs]

    # The scene is drawn off-screen, its static part once; each frame restores it and draws
    # the moving artists on it (blitting). The animation shows the frames as an image, so
    # that writing or showing a frame costs one image, not a figure's text and ticks.
    scene_fig = Figure(figsize=size, dpi=dpi)
    canvas = FigureCanvasAgg(scene_fig)
    ax = scene_fig.add_axes(_AXES)
    scene = _Scene(ax, runs, batch, length)
    canvas.draw()
    background = canvas.copy_from_bbox(scene_fig.bbox)

    def frame(k: int) -> NDArray[np.uint8]:
        canvas.restore_region(background)
        for artist in scene.show([int(ix[k]) for ix in index], float(times[k])):
            ax.draw_artist(artist)
        return np.array(canvas.buffer_rgba())

    if target is not None and target[1] == "pillow":
        return _write_gif(target[0], frame, len(times), fps)
    first = frame(0)
    h, w = first.shape[:2]
    # (A hair over w, h pixels: the figure's size in pixels is truncated to whole pixels.)
    shown = (w + 1e-6) / dpi, (h + 1e-6) / dpi
    fig = _new_figure(shown) if target is None else Figure(figsize=shown)
    fig.set_dpi(dpi)
    image = fig.figimage(first, origin="upper")

    def update(k: int) -> list[Any]:
        image.set_data(first if k == 0 else frame(k))
        return [image]

    anim = FuncAnimation(
        fig, update, frames=len(times), interval=1000.0 / fps, blit=False, repeat=False
    )
    if target is None:
        return anim
    out, name = target
    anim.save(out, writer=writers[name](fps=fps), dpi=dpi)
    return out


def _write_gif(
    out: Path, frame: Callable[[int], NDArray[np.uint8]], count: int, fps: float
) -> Path:
    """``count`` frames as a looping GIF, through Pillow: one palette for all of them (that of
    the first and the last frame, which has the whole tracks), so that colours do not flicker.
    Each frame is reduced to the palette (a byte a pixel) as it is drawn."""
    from PIL import Image

    ends = np.concatenate([frame(0)[:, :, :3], frame(count - 1)[:, :, :3]], axis=1)
    palette = Image.fromarray(ends).quantize(colors=255, method=Image.Quantize.MEDIANCUT)

    def indexed(k: int) -> Image.Image:
        rgb = Image.fromarray(np.ascontiguousarray(frame(k)[:, :, :3]))
        return rgb.quantize(palette=palette, dither=Image.Dither.NONE)

    indexed(0).save(
        out,
        save_all=True,
        append_images=(indexed(k) for k in range(1, count)),
        duration=max(int(round(1000.0 / fps)), 10),
        loop=0,
    )
    return out


class _Scene:
    """The artists of an animation, made once; :meth:`show` moves them to a frame."""

    def __init__(
        self,
        ax: Any,
        runs: list[SimulationResult],
        batch: tuple[list[str], list[Any]] | None,
        length: float | None,
    ) -> None:
        size = ax.get_figure().get_size_inches()
        self.runs = runs
        self.single = batch is None
        labels, colors = batch if batch is not None else (["vessel"], ["tab:blue"])
        points = [r.eta[:, :2] for r in runs]
        drawn_paths: list[Any] = []
        drawn_refs: list[Any] = []
        self.refs: list[bool] = []
        for r in runs:
            fpath = getattr(r.spec.controller, "path", None) if r.path is not None else None
            self.refs.append(fpath is None)
            if fpath is not None:
                if not any(fpath is p or fpath == p for p in drawn_paths):
                    drawn_paths.append(fpath)
                    _draw_path(ax, fpath)
                    points.append(_path_points(fpath)[0])  # a curve's points, the waypoints
            elif not any(r.trajectory is tr for tr in drawn_refs):
                drawn_refs.append(r.trajectory)
                ax.plot(
                    r.eta_d[:, 0],
                    r.eta_d[:, 1],
                    "--",
                    color=COLORS["desired"],
                    lw=1.0,
                    label="reference" if len(drawn_refs) == 1 else None,
                )
                points.append(r.eta_d[:, :2])
        allp = np.concatenate([p[np.isfinite(p).all(axis=1)] for p in points])
        span = float(np.ptp(allp, axis=0).max()) + 2.0
        self.length = 0.04 * span if length is None else length
        lo = allp.min(axis=0) - 1.5 * self.length
        hi = allp.max(axis=0) + 1.5 * self.length
        # Equal scale: the shorter range widened (about its middle) to the axes' shape.
        box = ax.get_position().width * size[0], ax.get_position().height * size[1]
        half = 0.5 * max((hi[0] - lo[0]) / box[0], (hi[1] - lo[1]) / box[1]) * np.array(box)
        mid = 0.5 * (lo + hi)
        ax.set_xlim(mid[0] - half[0], mid[0] + half[0])
        ax.set_ylim(mid[1] - half[1], mid[1] + half[1])
        ax.set_aspect("equal", adjustable="box")
        ax.set_autoscale_on(False)
        ax.set_xlabel("x, north (m)")
        ax.set_ylabel("y, east (m)")
        ax.grid(True, alpha=0.3)

        self.tracks = [
            ax.plot([], [], color=c, lw=1.2, alpha=0.5, zorder=2, animated=True)[0] for c in colors
        ]
        self.hulls = [
            ax.add_patch(
                Polygon(HULL, closed=True, fc=c, ec="none", label=lab, zorder=3, animated=True)
            )
            for c, lab in zip(colors, labels, strict=True)
        ]
        planar = [np.hypot(r.tau[:, 0], r.tau[:, 1]) for r in runs]
        peak = max((float(np.nanmax(p)) for p in planar if p.size), default=0.0)
        self.scale = ARROW_HULLS * self.length / peak if peak > 0 else 0.0
        zeros = np.zeros(len(runs))
        self.arrows = ax.quiver(
            zeros,
            zeros,
            zeros,
            zeros,
            color=colors,
            alpha=0.7,
            angles="xy",
            scale_units="xy",
            scale=1.0,
            width=0.006,
            zorder=4,
            animated=True,
        )
        self.now = ax.plot([], [], "o", color=COLORS["desired"], ms=2.5, zorder=2.5, animated=True)[
            0
        ]
        self.text = ax.text(
            0.02,
            0.97,
            "",
            transform=ax.transAxes,
            va="top",
            fontsize=8,
            family="monospace",
            bbox={"fc": "white", "ec": "0.7", "alpha": 0.8},
            animated=True,
        )
        first = runs[0]
        if not self.single:
            title = f"{len(runs)} runs"
        elif self.refs[0]:
            title = f"{first.trajectory.name}, {first.controller.kind}"
        else:
            guidance = getattr(getattr(first.controller, "guidance", None), "kind", "")
            title = f"path following: {type(first.spec.controller.path).__name__}" + (
                f", {guidance} guidance" if guidance else ""
            )
        ax.set_title(title, fontsize=10)
        if len(labels) <= 10:
            ax.legend(loc="lower right", fontsize=7)
        hull_n = peak / ARROW_HULLS
        fig = ax.get_figure()
        fig.text(
            0.5,
            0.015,
            f"arrow: force (X, Y), earth frame; one hull length ({self.length:.3g} m) = "
            f"{hull_n:.3g} N",
            ha="center",
            fontsize=7,
        )

    def artists(self) -> list[Any]:
        return [*self.tracks, *self.hulls, self.arrows, self.now, self.text]

    def show(self, samples: list[int], t: float) -> list[Any]:
        offsets = np.empty((len(self.runs), 2))
        uv = np.empty((len(self.runs), 2))
        now = []
        for k, (r, i) in enumerate(zip(self.runs, samples, strict=True)):
            eta = r.eta[i]
            self.tracks[k].set_data(r.eta[: i + 1, 0], r.eta[: i + 1, 1])
            self.hulls[k].set_xy(hull_outline(eta, self.length))
            c, s = math.cos(eta[2]), math.sin(eta[2])
            fx, fy = r.tau[i, 0], r.tau[i, 1]
            offsets[k] = eta[:2]
            uv[k] = (self.scale * (c * fx - s * fy), self.scale * (s * fx + c * fy))
            if self.refs[k]:
                now.append(r.eta_d[i, :2])
        self.arrows.set_offsets(offsets)
        self.arrows.set_UVC(uv[:, 0], uv[:, 1])
        pts = np.array(now).reshape(-1, 2)
        self.now.set_data(pts[:, 0], pts[:, 1])
        self.text.set_text(f"t = {t:8.2f} s")
        return self.artists()


__all__ = [
    "ARROW_HULLS",
    "DEFAULT_FRAMES",
    "HULL",
    "MAX_FRAMES",
    "WRITERS",
    "animate",
    "animate_batch",
    "hull_outline",
]

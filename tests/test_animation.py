"""Animations of runs and batches (``usvcore.animation``): the frames are read back from the
written GIF with Pillow and checked against the runs' records."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
import usvcore
from matplotlib.animation import FuncAnimation, writers
from PIL import Image
from usvcore import ConfigurationError, Los, PathFollowing, Scenario, WaypointPath
from usvcore.animation import HULL, MAX_FRAMES, animate, hull_outline

#: tab10's first four colours (the hulls of a batch's first runs; a run's hull is the first).
BLUE, ORANGE, GREEN, RED = (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40)


@pytest.fixture(scope="module")
def c3() -> usvcore.SimulationResult:
    return usvcore.simulate("SET1", "dobsmc")


def _frames(path) -> list[np.ndarray]:
    with Image.open(path) as im:
        out = []
        for k in range(im.n_frames):
            im.seek(k)
            out.append(np.asarray(im.convert("RGB"), dtype=np.int64))
    return out


def _count(path) -> int:
    with Image.open(path) as im:
        return im.n_frames


def _near(frame: np.ndarray, color: tuple[int, int, int], tol: float = 40.0) -> np.ndarray:
    return np.linalg.norm(frame - np.array(color), axis=2) < tol


def _moving(frames: list[np.ndarray], color: tuple[int, int, int]) -> list[np.ndarray]:
    """The pixels of ``color`` in each frame, without those of it in every frame (the
    legend)."""
    masks = [_near(f, color) for f in frames]
    static = np.logical_and.reduce(masks)
    return [m & ~static for m in masks]


def _centroid(mask: np.ndarray) -> np.ndarray:
    rows, cols = np.nonzero(mask)
    return np.array([cols.mean(), rows.mean()])


def test_gif_frames_follow_the_run(c3, tmp_path) -> None:
    out = c3.animate(
        tmp_path / "run.gif", frames=12, dpi=50, figsize=(6.0, 5.0), fps=5, hull_length=5.0
    )
    assert out == tmp_path / "run.gif"
    with Image.open(out) as im:
        assert (im.n_frames, im.size, im.info["duration"]) == (12, (300, 250), 200)
    frames = _frames(out)
    hulls = _moving(frames, BLUE)
    assert all(m.sum() > 5 for m in hulls)
    assert not any(_near(f, ORANGE).any() or _near(f, GREEN).any() for f in frames)
    # The frames' poses: the last recorded sample at or before each frame's time.
    times = np.linspace(0.0, c3.t[-1], 12)
    pose = c3.eta[np.searchsorted(c3.t, times, side="right") - 1, :2]
    seen = np.array([_centroid(m) for m in hulls])
    # x (north) to the right, y (east) up, one scale: column = s x + a, row = -s y + b.
    a = np.zeros((24, 3))
    a[0::2, 0], a[0::2, 1] = pose[:, 0], 1.0
    a[1::2, 0], a[1::2, 2] = -pose[:, 1], 1.0
    (scale, _, _), *_ = np.linalg.lstsq(a, seen.ravel(), rcond=None)
    residual = seen.ravel() - a @ np.linalg.lstsq(a, seen.ravel(), rcond=None)[0]
    assert scale > 0.5  # pixels per metre: the plane is ~95 m across ~250 pixels
    assert np.abs(residual).max() < 2.0
    moved, run = seen[-1] - seen[0], (pose[-1] - pose[0]) * [1.0, -1.0]
    assert moved @ run / (np.linalg.norm(moved) * np.linalg.norm(run)) > 0.99


def test_frame_counts_of_speed_every_and_frames(c3, tmp_path) -> None:
    # 2 s of the run per frame (speed 10 at 5 fps): t = 0, 2, ..., 32 and the end, 32.57 s.
    p = animate(c3, tmp_path / "speed.gif", speed=10.0, fps=5, dpi=20)
    assert _count(p) == 18
    # Samples 0, 5000, ..., 30000 of 32568 and the last one.
    p = animate(c3, tmp_path / "every.gif", every=5000, dpi=20)
    assert _count(p) == 8
    p = animate(c3, tmp_path / "one.gif", frames=1, dpi=20)
    assert _count(p) == 1
    assert _count(animate(c3, tmp_path / "d.gif", dpi=20)) == 60


def test_batch_draws_a_hull_per_run_in_its_colour(tmp_path) -> None:
    start = [[30.0 + dx, 0.0, math.pi / 2, 0.0, 0.0, 0.0] for dx in (-12.0, 0.0, 12.0)]
    runs = [Scenario("SET1", "pid", initial_state=s, t_final=8.0) for s in start]
    runs.insert(1, Scenario("SET1", "pid", t_final=365 * 86400.0))  # fails: records over the budget
    batch = usvcore.simulate_batch(runs, metrics_only=False)
    assert list(batch.status) == ["ok", "failed", "ok", "ok"]
    out = batch.animate(tmp_path / "batch.gif", frames=6, dpi=50)
    frames = _frames(out)
    assert len(frames) == 6
    first = {c: _moving(frames, c)[0] for c in (BLUE, ORANGE, GREEN, RED)}
    assert [first[c].sum() > 5 for c in (BLUE, ORANGE, GREEN, RED)] == [True, True, True, False]
    # The three hulls start 12 m apart along x (north): left to right in the runs' order.
    cols = [_centroid(first[c])[0] for c in (BLUE, ORANGE, GREEN)]
    assert cols == sorted(cols) and min(np.diff(cols)) > 10.0


def test_path_following_run_draws_its_path_and_waypoints(tmp_path) -> None:
    path = WaypointPath([[0, 0], [30, 0], [30, 20]], speed=1.0, switch_radius=3.0)
    res = usvcore.simulate(
        None, PathFollowing(path, Los(6.0)), vessel="cybership2", disturbance="none", t_final=30.0
    )
    frames = _frames(res.animate(tmp_path / "pf.gif", frames=4, dpi=50))
    purple = (148, 103, 189)  # the waypoints, as plots.plot_path_following draws them
    assert all(_near(f, purple).sum() > 20 for f in frames)
    hulls = _moving(frames, BLUE)
    moved = _centroid(hulls[-1]) - _centroid(hulls[0])
    assert moved[0] > 20.0 and abs(moved[1]) < 0.5 * moved[0]  # along the first leg, north


def test_without_a_path_the_animation_is_returned(c3, tmp_path) -> None:
    import matplotlib.pyplot as plt

    anim = c3.animate(frames=3, dpi=30)
    try:
        assert isinstance(anim, FuncAnimation)
        anim.save(tmp_path / "shown.gif", writer="pillow", fps=10)
    finally:
        plt.close("all")
    shown = _frames(tmp_path / "shown.gif")
    written = _frames(c3.animate(tmp_path / "written.gif", frames=3, dpi=30))
    assert len(shown) == len(written) == 3
    assert shown[0].shape == written[0].shape
    # The same pixels, up to the two GIF writers' palettes (a few levels per channel).
    for s, w in zip(shown, written, strict=True):
        assert (np.abs(s - w).sum(axis=2) > 30).mean() < 1e-3


def test_hull_is_the_renders_outline() -> None:
    from usvcore.envs._render import _hull

    eta = np.array([3.0, -2.0, 0.7])
    assert np.allclose(hull_outline(eta, 2.5), _hull(eta, 2.5))
    assert np.allclose(hull_outline(np.zeros(3), 1.0), HULL)


@pytest.mark.skipif(not writers.is_available("ffmpeg"), reason="no ffmpeg")
def test_mp4_is_written(c3, tmp_path) -> None:
    out = c3.animate(tmp_path / "run.mp4", frames=5, dpi=40)
    assert out.stat().st_size > 1000
    assert out.read_bytes()[4:8] == b"ftyp"


def test_mp4_without_ffmpeg_names_the_writer(c3, tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(writers, "is_available", lambda name: name != "ffmpeg")
    with pytest.raises(ConfigurationError) as err:
        c3.animate(tmp_path / "run.mp4")
    assert str(err.value) == (
        "path: writing '.mp4' needs matplotlib's 'ffmpeg' writer, which is not available here "
        "(install ffmpeg so that matplotlib finds it, or write a '.gif')"
    )
    assert not (tmp_path / "run.mp4").exists()


BAD = [
    (
        {"path": "run.png"},
        ConfigurationError,
        "path: cannot write an animation to '.png' "
        "(run.png); expected '.gif' (Pillow) or '.mp4' (ffmpeg)",
    ),
    (
        {"path": "run"},
        ConfigurationError,
        "path: cannot write an animation to a file without "
        "a suffix (run); expected '.gif' (Pillow) or '.mp4' (ffmpeg)",
    ),
    ({"path": 3}, TypeError, "path: expected a str, an os.PathLike or None, got int"),
    ({"fps": 0}, ConfigurationError, "fps: must be > 0, got 0.0"),
    ({"fps": -2.0}, ConfigurationError, "fps: must be > 0, got -2.0"),
    ({"fps": "10"}, TypeError, "fps: expected a number, got '10'"),
    ({"speed": 0.0}, ConfigurationError, "speed: must be > 0, got 0.0"),
    ({"every": 0}, ConfigurationError, "every: must be >= 1, got 0"),
    ({"every": 2.5}, TypeError, "every: expected an integer, got 2.5"),
    ({"frames": 0}, ConfigurationError, "frames: must be >= 1, got 0"),
    (
        {"frames": MAX_FRAMES + 1},
        ConfigurationError,
        f"animate: frames={MAX_FRAMES + 1} makes "
        f"more than MAX_FRAMES = {MAX_FRAMES} frames for 32.5664 s; ask for fewer frames",
    ),
    (
        {"speed": 1e-3},
        ConfigurationError,
        "animate: speed=0.001 at fps=10.0 makes more than "
        f"MAX_FRAMES = {MAX_FRAMES} frames for 32.5664 s; ask for fewer frames",
    ),
    (
        {"speed": 2.0, "frames": 5},
        ConfigurationError,
        "animate: give at most one of speed, every and frames, got speed and frames",
    ),
    ({"dpi": -1}, ConfigurationError, "dpi: must be > 0, got -1.0"),
    (
        {"figsize": (6.0,)},
        ConfigurationError,
        "figsize: expected (width, height) in inches, got 1 values",
    ),
    ({"figsize": (6.0, 0.0)}, ConfigurationError, "figsize[1]: must be > 0, got 0.0"),
    ({"figsize": 6.0}, TypeError, "figsize: expected (width, height) in inches, got float"),
    ({"hull_length": math.nan}, ConfigurationError, "hull_length: must be finite, got nan"),
]


@pytest.mark.parametrize(("kwargs", "kind", "message"), BAD)
def test_bad_options_are_named(c3, tmp_path, monkeypatch, kwargs, kind, message) -> None:
    monkeypatch.chdir(tmp_path)
    kwargs = {"path": "run.gif"} | kwargs
    with pytest.raises(kind) as err:
        c3.animate(**kwargs)
    assert str(err.value) == message
    assert list(tmp_path.iterdir()) == []


def test_batch_errors(tmp_path) -> None:
    metrics = usvcore.simulate_batch([Scenario("SET1", "pid", t_final=1.0)])
    with pytest.raises(ConfigurationError) as err:
        metrics.animate(tmp_path / "b.gif")
    assert str(err.value) == (
        "animate: the batch kept no records; run it with "
        "simulate_batch(scenarios, metrics_only=False)"
    )
    failed = usvcore.simulate_batch(
        [Scenario("SET1", "pid", t_final=365 * 86400.0)] * 2, metrics_only=False
    )
    with pytest.raises(ConfigurationError) as err:
        failed.animate(tmp_path / "b.gif")
    assert str(err.value) == "animate: none of the batch's 2 runs has records (all failed)"
    ok = usvcore.simulate_batch([Scenario("SET1", "pid", t_final=1.0)], metrics_only=False)
    with pytest.raises(ConfigurationError) as err:
        ok.animate(tmp_path / "b.gif", cmap="no such map")
    assert str(err.value) == "cmap: unknown colormap 'no such map'"
    with pytest.raises(TypeError) as err:
        ok.animate(tmp_path / "b.gif", cmap=3)
    assert str(err.value) == "cmap: expected a colormap name, got int"
    assert list(tmp_path.iterdir()) == []

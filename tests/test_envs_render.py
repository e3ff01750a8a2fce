"""The environments' renders: x (north) horizontal, y (east) vertical, as usvcore.plots draws
the plane, read back from the images by drawn markers."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import usvcore  # noqa: E402
from usvcore.envs import PathFollowingEnv, PathTrackingEnv, _render  # noqa: E402


def _centre(img: np.ndarray, colour: tuple[int, int, int]) -> np.ndarray:
    """(column, row) centroid of the pixels within 40 of ``colour``."""
    near = np.abs(img.astype(int) - np.array(colour)).max(axis=2) < 40
    rows, cols = np.nonzero(near)
    assert rows.size > 5, f"no {colour} pixels"
    return np.array([cols.mean(), rows.mean()])


def test_the_drawing_puts_x_to_the_right_and_y_up() -> None:
    hull = np.array([[0.0, 0.0, 0.0]])  # at the origin, heading north
    for now, sign in (([20.0, 0.0], (1, 0)), ([-20.0, 0.0], (-1, 0)), ([0.0, 20.0], (0, -1))):
        img = _render.draw(None, hull, np.array(now))
        assert img.shape == (_render.HEIGHT, _render.WIDTH, 3) and img.dtype == np.uint8
        d = _centre(img, _render.POINT_RED) - _centre(img, _render.TRACK_BLUE)
        for got, want in zip(d, sign, strict=True):
            assert (abs(got) < 3) if want == 0 else (got * want > 50), (now, d)
    # The hull (twice as long as wide) lies along its heading: horizontal heading north,
    # vertical heading east.
    for psi, along in ((0.0, 1), (np.pi / 2, 0)):
        img = _render.draw(None, np.array([[0.0, 0.0, psi]]), np.array([30.0, 30.0]))
        blue = np.abs(img.astype(int) - np.array(_render.TRACK_BLUE)).max(axis=2) < 40
        extent = [np.ptp(v) for v in np.nonzero(blue)]  # rows, columns
        assert extent[along] > 1.5 * extent[1 - along], (psi, extent)


def test_the_tracking_render_moves_the_reference_point_as_x_and_y() -> None:
    """SET1 at t = 0 and 3 s: eta_d moves 9 m along +y, x unchanged; in the image the red
    point moves up by 9 m at the axes' scale, not sideways."""
    env = PathTrackingEnv(render_mode="rgb_array", trajectory="SET1", disturbance="none")
    env.reset(seed=0)
    first = _centre(env.render(), _render.POINT_RED)
    for _ in range(30):
        *_, info = env.step(np.zeros(3, dtype=np.float32))
    later = _centre(env.render(), _render.POINT_RED)
    eta_d = usvcore.get_trajectory("SET1").evaluate(np.array([0.0, 3.0]))[0]
    assert np.allclose(info["reference"][:3], eta_d[1])
    d = later - first
    assert d[1] < -20 and abs(d[0]) < 2


def test_the_following_render_draws_a_northward_path_left_to_right() -> None:
    path = usvcore.WaypointPath(np.array([[0.0, 0.0], [40.0, 0.0]]), speed=1.0)
    env = PathFollowingEnv(render_mode="rgb_array", path=path, current=None)
    env.reset(seed=0)
    img = env.render()
    grey = np.abs(img.astype(int) - np.array(_render.PATH_GREY)).max(axis=2) < 30
    inside = grey[_render._TOP + 3 : -_render._BOTTOM - 3, _render._LEFT + 3 : -_render._RIGHT - 3]
    rows, cols = np.nonzero(inside)
    assert np.ptp(cols) > 200 and np.ptp(rows) < 8  # a horizontal line
    start = _centre(img, _render.TRACK_BLUE)
    for _ in range(60):
        env.step(np.array([1.0, 0.0], dtype=np.float32))
    moved = _centre(env.render(), _render.TRACK_BLUE)
    assert moved[0] - start[0] > 20

"""The environments' action spaces: normalised by default, the raw forces as an option."""

from __future__ import annotations

import hashlib
import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from usvcore import ConfigurationError  # noqa: E402
from usvcore.envs import (  # noqa: E402
    PathFollowingVectorEnv,
    PathTrackingEnv,
    PathTrackingVectorEnv,
    TaskOptions,
)

TRACKING, FOLLOWING = "usvcore/PathTracking-v0", "usvcore/PathFollowing-v0"


@pytest.mark.parametrize("env_id", [TRACKING, FOLLOWING])
def test_check_env_passes_without_a_warning(env_id: str) -> None:
    """pyproject turns warnings into errors: the normalised space draws none."""
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id, render_mode="rgb_array")
        check_env(env.unwrapped, skip_render_check=False)
    space = env.action_space
    assert np.all(space.low == -1.0) and np.all(space.high == 1.0)


def test_the_raw_forces_are_the_old_box_and_draw_the_checkers_recommendation() -> None:
    from gymnasium.utils.env_checker import check_env

    env = PathTrackingEnv(action_space="force", force_limits=(120.0, 90.0, 60.0))
    assert list(env.action_space.high) == [120.0, 90.0, 60.0]
    assert list(env.action_space.low) == [-120.0, -90.0, -60.0]
    with pytest.warns(UserWarning, match="symmetric and normalized space"):
        check_env(env, skip_render_check=True)


def test_both_vector_envs_take_rows_of_normalised_actions() -> None:
    for venv in (PathTrackingVectorEnv(3), PathFollowingVectorEnv(3)):
        assert venv.single_action_space.low.tolist() == [-1.0] * venv.single_action_space.shape[0]
        assert venv.single_action_space.high.tolist() == [1.0] * venv.single_action_space.shape[0]
        assert venv.action_space.shape[0] == 3
    forced = PathTrackingVectorEnv(2, action_space="force")
    assert forced.single_action_space.high.tolist() == [200.0, 200.0, 150.0]


@pytest.mark.parametrize(
    ("kw", "action", "tau"),
    [
        ({}, [1.0, 0.0, -0.5], [200.0, 0.0, -75.0]),  # the default scale: force_limits
        ({"force_limits": (100.0, 80.0, 40.0)}, [1.0, 0.0, -0.5], [100.0, 0.0, -20.0]),
        ({"action_scale": (50.0, 20.0, 30.0)}, [1.0, 0.0, -0.5], [50.0, 0.0, -15.0]),
        # Outside [-1, 1]: clipped, then scaled.
        ({"action_scale": (50.0, 20.0, 30.0)}, [3.0, -2.0, 0.5], [50.0, -20.0, 15.0]),
        # A scale above the limits: the actuator saturates the force at force_limits.
        ({"action_scale": (400.0, 400.0, 400.0)}, [1.0, 0.25, -0.5], [200.0, 100.0, -150.0]),
    ],
)
def test_an_action_asks_for_the_force_its_scale_says(kw, action, tau) -> None:
    env = PathTrackingEnv(**kw)
    _, info = env.reset(seed=0)
    assert info["tau"].tolist() == [0.0, 0.0, 0.0]
    *_, info = env.step(np.array(action, dtype=np.float32))
    assert info["tau"].tolist() == tau
    # The same state as the raw force itself gives (the force is exact in float32).
    forced = PathTrackingEnv(
        action_space="force", **{k: v for k, v in kw.items() if k != "action_scale"}
    )
    forced.reset(seed=0)
    *_, want = forced.step(np.array(tau, dtype=np.float32))
    assert np.array_equal(info["state"], want["state"])
    assert want["tau"].tolist() == tau


def test_the_vector_env_scales_each_row_and_reports_the_forces() -> None:
    venv = PathTrackingVectorEnv(2, threads=1, action_scale=(100.0, 100.0, 100.0))
    venv.reset(seed=0)
    *_, infos = venv.step(np.array([[1.0, 0.0, -0.5], [-0.25, 0.5, 2.0]], dtype=np.float32))
    assert infos["tau"].tolist() == [[100.0, 0.0, -50.0], [-25.0, 50.0, 100.0]]
    assert infos["_tau"].tolist() == [True, True]
    scalar = PathTrackingEnv(action_scale=(100.0, 100.0, 100.0))
    scalar.reset(seed=1)
    *_, info = scalar.step(np.array([-0.25, 0.5, 2.0], dtype=np.float32))
    assert np.array_equal(info["state"], infos["state"][1])


def _scalar_digest(**opts: object) -> str:
    env = PathTrackingEnv(action_space="force", **opts)
    rng = np.random.default_rng(7)
    h = hashlib.sha256()
    obs, info = env.reset(seed=3)
    h.update(obs.tobytes())
    h.update(info["state"].tobytes())
    for _ in range(120):
        obs, r, te, tr, info = env.step(rng.uniform(-250, 250, 3).astype(np.float32))
        h.update(obs.tobytes())
        h.update(np.float64(r).tobytes())
        h.update(info["state"].tobytes())
        if te or tr:
            obs, info = env.reset()
    return h.hexdigest()[:16]


def _vector_digest(**opts: object) -> str:
    env = PathTrackingVectorEnv(3, threads=1, action_space="force", **opts)
    rng = np.random.default_rng(8)
    h = hashlib.sha256()
    obs, _ = env.reset(seed=5)
    h.update(obs.tobytes())
    for _ in range(120):
        obs, r, te, tr, infos = env.step(rng.uniform(-250, 250, (3, 3)).astype(np.float32))
        for v in (obs, r, te, tr, infos["state"]):
            h.update(np.ascontiguousarray(v).tobytes())
    return h.hexdigest()[:16]


def test_the_raw_forces_reproduce_the_force_action_env_bit_for_bit() -> None:
    """Digests of the observations, rewards and states of seeded force actions (beyond the
    limits too), written by the environment whose only action space was the forces."""
    assert _scalar_digest(trajectory="SET1") == "3b2d2f7c9de6e691"
    random_task = {"trajectory": "random", "disturbance": "random"}
    assert _scalar_digest(**random_task, force_limits=(120.0, 90.0, 60.0)) == "9cd88631a54afdd6"
    assert _vector_digest(**random_task) == "ea2d28ee26e767dd"


@pytest.mark.parametrize(
    ("kw", "error", "message"),
    [
        (
            {"action_space": "newtons"},
            ConfigurationError,
            "action_space: expected one of ['normalized', 'force'], got 'newtons'",
        ),
        (
            {"action_space": "force", "action_scale": (1.0, 1.0, 1.0)},
            ConfigurationError,
            "action_scale: applies to action_space='normalized' only (with "
            "action_space='force' an action is the force itself), got (1.0, 1.0, 1.0)",
        ),
        (
            {"action_scale": (1.0, 0.0, 1.0)},
            ConfigurationError,
            "action_scale: expected 3 finite values > 0, got (1.0, 0.0, 1.0)",
        ),
        (
            {"action_scale": (1.0, 2.0)},
            ConfigurationError,
            "action_scale: expected 3 finite values > 0, got (1.0, 2.0)",
        ),
        (
            {"action_scale": (1.0, float("inf"), 1.0)},
            ConfigurationError,
            "action_scale: expected 3 finite values > 0, got (1.0, inf, 1.0)",
        ),
    ],
)
def test_bad_action_options_are_named(kw, error, message) -> None:
    with pytest.raises(error) as info:
        TaskOptions(**kw)
    assert str(info.value) == message
    with pytest.raises(error):
        PathTrackingEnv(**kw)


def test_the_force_scale_defaults_to_the_limits() -> None:
    assert TaskOptions().force_scale == (200.0, 200.0, 150.0)
    assert TaskOptions(force_limits=(1.0, 2.0, 3.0)).force_scale == (1.0, 2.0, 3.0)
    assert TaskOptions(action_scale=[4, 5, 6]).force_scale == (4.0, 5.0, 6.0)
    assert TaskOptions(action_space="force").force_scale is None

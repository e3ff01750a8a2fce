"""usvcore.envs: the Gymnasium environments of issue 14 (skipped without gymnasium)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import usvcore  # noqa: E402
import usvcore.envs  # noqa: E402
from usvcore import ConfigurationError  # noqa: E402
from usvcore.envs import EpisodeError, PathTrackingEnv, PathTrackingVectorEnv  # noqa: E402

ID = "usvcore/PathTracking-v0"

# Gymnasium's checker recommends a normalised action space; the raw forces
# (action_space="force") are a Box within the actuator's limits, which it warns about.
NORMALISED = ".*symmetric and normalized space"


def test_check_env_passes_for_every_trajectory_and_render_mode() -> None:
    """Without a warning (pyproject makes warnings errors) with the default action space."""
    from gymnasium.utils.env_checker import check_env

    for kw in (
        {"trajectory": "SET1"},
        {"trajectory": "SET2", "disturbance": "none"},
        {"trajectory": "random", "disturbance": "random", "render_mode": "rgb_array"},
    ):
        check_env(gym.make(ID, **kw).unwrapped, skip_render_check=False)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=NORMALISED)
        check_env(gym.make(ID, action_space="force").unwrapped)


def _body(psi: float, v: np.ndarray) -> np.ndarray:
    c, s = np.cos(psi), np.sin(psi)
    return np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]])


def test_observation_and_reward_against_their_definitions() -> None:
    w = (2.0, 3.0, 0.5)
    lim = np.array([100.0, 80.0, 50.0])
    env = PathTrackingEnv(
        trajectory="SET2",
        initial_offset=(2.0, 2.0, 0.5),
        reward_weights=w,
        force_limits=lim,
        action_space="force",
    )
    obs, info = env.reset(seed=4)
    traj = usvcore.get_trajectory("SET2")
    x = info["state"]
    assert np.any(x[:3] != traj.eta0)  # the offset was drawn
    for _ in range(3):
        tau = np.array([150.0, -20.0, 10.0], dtype=np.float32)  # X beyond its limit
        obs, reward, term, trunc, info = env.step(tau)
        t, x = info["t"], info["state"]
        eta_d, eta_d_dot, eta_d_ddot = (a[0] for a in traj.evaluate(np.array([t])))
        e = x[:3] - eta_d
        e_psi = (e[2] + np.pi) % (2 * np.pi) - np.pi
        want = np.concatenate(
            [_body(x[2], e)[:2], [e_psi], x[3:], _body(x[2], eta_d_dot), _body(x[2], eta_d_ddot)]
        )
        np.testing.assert_allclose(obs, want.astype(np.float32), rtol=1e-6, atol=1e-6)
        applied = np.clip(tau, -lim, lim)
        r = -(
            w[0] * (e[0] ** 2 + e[1] ** 2) + w[1] * e_psi**2 + w[2] * np.sum((applied / lim) ** 2)
        )
        assert reward == pytest.approx(r, rel=1e-12)
        assert not term and not trunc
    assert t == pytest.approx(0.3, abs=1e-12)


def test_the_episode_truncates_at_the_trajectory_end_and_then_needs_a_reset() -> None:
    env = PathTrackingEnv(trajectory="SET1", disturbance="none", error_bound=1e6)
    env.reset(seed=0)
    steps = 0
    trunc = False
    while not trunc:
        _, _, term, trunc, info = env.step(np.zeros(3, dtype=np.float32))
        assert not term
        steps += 1
    # SET1 ends at 20 + 4 pi = 32.57 s: the last control instant of 0.1 s is 32.5 s.
    assert steps == 325 and info["t"] == pytest.approx(32.5, abs=1e-9)
    with pytest.raises(EpisodeError, match=r"the episode has ended .*call reset\(\)"):
        env.step(np.zeros(3, dtype=np.float32))
    env.reset()
    env.step(np.zeros(3, dtype=np.float32))


def test_it_terminates_when_the_error_passes_the_bound() -> None:
    env = PathTrackingEnv(trajectory="SET1", error_bound=1.0)
    env.reset(seed=0)
    steps = 0
    term = trunc = False
    while not (term or trunc) and steps < 200:
        _, _, term, trunc, info = env.step(np.array([-200.0, 200.0, 0.0], dtype=np.float32))
        steps += 1
    assert term and not trunc and steps < 100
    ref = info["reference"]
    assert np.hypot(*(info["state"][:2] - ref[:2])) > 1.0


def test_bad_actions_and_steps_before_reset() -> None:
    env = PathTrackingEnv()
    with pytest.raises(EpisodeError, match=r"call reset\(\) before the first step\(\)"):
        env.step(np.zeros(3, dtype=np.float32))
    env.reset(seed=1)
    with pytest.raises(ConfigurationError, match=r"action: expected shape \(3,\), got \(2,\)"):
        env.step(np.zeros(2))
    with pytest.raises(ConfigurationError, match=r"action\[1\] must be finite, got nan"):
        env.step(np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ConfigurationError, match="trajectory: expected one of"):
        PathTrackingEnv(trajectory="SET3")
    with pytest.raises(ConfigurationError, match="control_period: must be a whole multiple of dt"):
        PathTrackingEnv(control_period=0.0105)
    with pytest.raises(ConfigurationError, match=r"options: unknown \['speed'\]"):
        env.reset(options={"speed": 2.0})
    # gym.make's order enforcing raises gymnasium's own error before a reset.
    made = gym.make(ID)
    with pytest.raises(gym.error.ResetNeeded):
        made.step(np.zeros(3, dtype=np.float32))


def _rollout_scalar(seeds: list[int], actions: np.ndarray, **kw: object) -> tuple:
    """N scalar envs stepped as next-step autoreset would step them."""
    n, steps = len(seeds), actions.shape[0]
    envs = [PathTrackingEnv(**kw) for _ in range(n)]
    obs = np.zeros((steps + 1, n, 12), dtype=np.float32)
    rew = np.zeros((steps, n))
    term = np.zeros((steps, n), dtype=bool)
    trunc = np.zeros((steps, n), dtype=bool)
    for i, (env, s) in enumerate(zip(envs, seeds, strict=True)):
        obs[0, i] = env.reset(seed=s)[0]
    done = np.zeros(n, dtype=bool)
    for k in range(steps):
        for i, env in enumerate(envs):
            if done[i]:
                obs[k + 1, i] = env.reset()[0]
                done[i] = False
                continue
            o, r, te, tr, _ = env.step(actions[k, i])
            obs[k + 1, i], rew[k, i], term[k, i], trunc[k, i] = o, r, te, tr
            done[i] = te or tr
    return obs, rew, term, trunc


def test_the_vector_env_follows_n_scalar_envs_through_autoresets() -> None:
    kw = {
        "trajectory": "random",
        "disturbance": "random",
        "random_segments": 1,
        "error_bound": 3.0,
        "initial_offset": (1.5, 1.5, 0.5),
    }
    n, steps = 5, 120
    actions = np.random.default_rng(0).uniform(-150, 150, (steps, n, 3)).astype(np.float32)
    venv = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    assert isinstance(venv, PathTrackingVectorEnv)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    vobs = np.zeros((steps + 1, n, 12), dtype=np.float32)
    vrew = np.zeros((steps, n))
    vterm = np.zeros((steps, n), dtype=bool)
    vtrunc = np.zeros((steps, n), dtype=bool)
    vobs[0] = venv.reset(seed=10)[0]
    for k in range(steps):
        vobs[k + 1], vrew[k], vterm[k], vtrunc[k], _ = venv.step(actions[k])
    sobs, srew, sterm, strunc = _rollout_scalar(list(range(10, 10 + n)), actions, **kw)
    assert np.array_equal(vobs, sobs)
    assert np.array_equal(vrew, srew)
    assert np.array_equal(vterm, sterm) and np.array_equal(vtrunc, strunc)
    # Episodes ended both ways and restarted, so the autoreset path was compared.
    assert vterm.sum() >= 3 and vtrunc.sum() >= 1
    # After an episode ends, the next step is the reset: reward 0 and no flags.
    k, i = np.argwhere(vterm | vtrunc)[0]
    assert vrew[k + 1, i] == 0.0 and not vterm[k + 1, i] and not vtrunc[k + 1, i]


def test_seeds_reproduce_episodes_exactly() -> None:
    def episode(seed: int) -> np.ndarray:
        env = PathTrackingEnv(trajectory="random", disturbance="random")
        obs = [env.reset(seed=seed)[0]]
        rng = np.random.default_rng(3)
        for _ in range(30):
            obs.append(env.step(rng.uniform(-0.5, 0.5, 3).astype(np.float32))[0])
        return np.array(obs)

    a, b, c = episode(5), episode(5), episode(6)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    venv = PathTrackingVectorEnv(3, trajectory="random")
    o1 = venv.reset(seed=2)[0]
    o2 = venv.reset(seed=2)[0]
    assert np.array_equal(o1, o2) and not np.array_equal(o1[0], o1[1])


def test_vector_env_bad_input() -> None:
    venv = PathTrackingVectorEnv(4)
    with pytest.raises(EpisodeError, match="call reset"):
        venv.step(np.zeros((4, 3), dtype=np.float32))
    venv.reset(seed=0)
    with pytest.raises(ConfigurationError, match=r"action: expected shape \(4, 3\), got \(3,\)"):
        venv.step(np.zeros(3, dtype=np.float32))
    bad = np.zeros((4, 3))
    bad[3, 2] = np.inf
    with pytest.raises(ConfigurationError, match=r"action\[3, 2\] must be finite, got inf"):
        venv.step(bad)


def test_dt_is_an_option_that_trades_accuracy_for_speed() -> None:
    def final(dt: float) -> np.ndarray:
        env = PathTrackingEnv(trajectory="SET1", dt=dt)
        env.reset(seed=0)
        for _ in range(30):
            *_, info = env.step(np.array([30.0, 5.0, 0.5], dtype=np.float32))
        return info["state"]

    fine = final(1e-3)
    e20, e10 = (np.abs(final(dt) - fine).max() for dt in (2e-2, 1e-2))
    # RK4: halving dt divides the error by about 2^4 = 16.
    assert 0.0 < e10 < e20
    assert 10.0 < e20 / e10 < 22.0


def test_render_draws_the_path_and_the_vessel() -> None:
    env = PathTrackingEnv(render_mode="rgb_array", trajectory="SET2")
    env.reset(seed=0)
    for _ in range(20):
        env.step(np.array([20.0, 0.0, 5.0], dtype=np.float32))
    img = env.render()
    assert img is not None and img.shape == (480, 480, 3) and img.dtype == np.uint8
    colours = {tuple(p) for p in img.reshape(-1, 3)[::7]}
    assert len(colours) > 20  # not a blank canvas
    blue = np.sum((img[:, :, 2] > 150) & (img[:, :, 0] < 80))
    assert blue > 50  # the track and the hull


def test_the_vector_env_renders_each_episode_since_its_start() -> None:
    venv = gym.make_vec(
        ID,
        num_envs=2,
        vectorization_mode="vector_entry_point",
        render_mode="rgb_array",
        trajectory="SET2",
    )
    venv.reset(seed=0)
    for _ in range(5):
        venv.step(np.array([[20.0, 0.0, 5.0], [0.0, 0.0, 0.0]], dtype=np.float32))
    frames = venv.render()
    assert isinstance(frames, tuple) and len(frames) == 2
    assert all(f.shape == (480, 480, 3) and f.dtype == np.uint8 for f in frames)
    assert not np.array_equal(frames[0], frames[1])  # different tracks
    assert len(venv.unwrapped._history) == 6
    with pytest.raises(ValueError, match="render_mode: expected None or 'rgb_array'"):
        PathTrackingVectorEnv(2, render_mode="human")

"""usvcore/PathFollowing-v0: the scalar and vector environments and the path-geometry binding
they step, against numpy code written from the definitions in ``usvcore.envs._following``."""

from __future__ import annotations

import math

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import usvcore  # noqa: E402
import usvcore.envs  # noqa: E402
from usvcore import _core  # noqa: E402
from usvcore.envs import PathFollowingEnv, PathFollowingVectorEnv  # noqa: E402

ID = "usvcore/PathFollowing-v0"
WPS = np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 15.0], [5.0, 25.0]])
X_DELTA = usvcore.Vessel.cybership2().x_delta


def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def leg_geometry(wps, k, x, y):
    """``(e, s, s_total, pi_p, to_go)`` of ``(x, y)`` on straight leg ``k`` (issue 24's formulas)."""
    (x0, y0), (x1, y1) = wps[k], wps[k + 1]
    pi_p = math.atan2(y1 - y0, x1 - x0)
    s = (x - x0) * math.cos(pi_p) + (y - y0) * math.sin(pi_p)
    e = -(x - x0) * math.sin(pi_p) + (y - y0) * math.cos(pi_p)
    lengths = np.hypot(*np.diff(wps, axis=0).T)
    s0 = float(np.sum(lengths[:k]))
    return e, s, s0 + s, pi_p, lengths[k] - s


def test_check_env_passes_for_random_waypoint_and_segment_paths() -> None:
    from gymnasium.utils.env_checker import check_env

    seg = usvcore.SegmentPath(
        [usvcore.Line(10.0), usvcore.Arc(8.0, 1.5), usvcore.Line(5.0)], start=[0, 0, 0], speed=0.8
    )
    for kw in (
        {},
        {"path": usvcore.WaypointPath(WPS, speed=0.7), "current": usvcore.Current(0.1, 1.0)},
        {"path": seg, "current": None, "render_mode": "rgb_array"},
    ):
        with np.errstate(all="raise"):
            check_env(gym.make(ID, **kw).unwrapped, skip_render_check=False)


def test_registered_with_both_entry_points() -> None:
    env = gym.make(ID)
    assert isinstance(env.unwrapped, PathFollowingEnv)
    venv = gym.make_vec(ID, num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(venv, PathFollowingVectorEnv)
    assert venv.observation_space.shape == (3, 12)
    assert venv.action_space.shape == (3, 2)


def _rollout(env, seed, steps, action_seed=1):
    rng = np.random.default_rng(action_seed)
    obs, info = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, r, te, tr, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        out.append(np.append(obs, r))
        if te or tr:
            break
    return out, info


def test_seeds_reproduce_episodes_exactly_and_different_seeds_differ() -> None:
    a, ia = _rollout(PathFollowingEnv(), 7, 50)
    b, ib = _rollout(PathFollowingEnv(), 7, 50)
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(ia["state"], ib["state"])
    c, _ = _rollout(PathFollowingEnv(), 8, 50)
    assert not np.array_equal(a[0], c[0])
    # A reset without a seed continues the generator: a new episode, not the first one again.
    env = PathFollowingEnv()
    first = env.reset(seed=7)[0]
    assert not np.array_equal(env.reset()[0], first)


def test_observation_against_numpy_geometry_through_leg_switches() -> None:
    path = usvcore.WaypointPath(WPS, speed=0.8, switch_radius=2.0)
    env = PathFollowingEnv(path=path, current=usvcore.Current(0.1, 2.0), time_limit=400.0)
    obs, info = env.reset(seed=3)
    leg, prev = 0, np.zeros(2)
    length = float(np.sum(np.hypot(*np.diff(WPS, axis=0).T)))
    lengths = np.hypot(*np.diff(WPS, axis=0).T)
    legs_seen = set()
    te = tr = False
    for _ in range(1500):
        x, y, psi, u, v, r = info["state"]
        # The switching rule L_k - s <= R, applied as often as it holds.
        while leg < 3 and leg_geometry(WPS, leg, x, y)[4] <= 2.0:
            leg += 1
        assert info["leg"] == leg
        legs_seen.add(leg)
        assert te == (leg == 3)
        if te or tr:
            break
        e, s, s_total, pi_p, to_go = leg_geometry(WPS, leg, x, y)
        turn = 0.0
        if leg < 2:
            nx = WPS[leg + 2] - WPS[leg + 1]
            turn = float(wrap(math.atan2(nx[1], nx[0]) - pi_p))
        expected = [e, wrap(psi - pi_p), u, v, r, 0.8, 0.0, to_go, turn, s_total / length, *prev]
        np.testing.assert_allclose(obs, np.float32(expected), rtol=2e-7, atol=2e-6)
        assert lengths[leg] - s == pytest.approx(to_go)
        # A heading autopilot on the observation (LOS with a 4 m lookahead).
        a_delta = np.clip(-1.5 * (obs[1] + np.arctan(obs[0] / 4.0)) - 1.5 * obs[4], -1, 1)
        prev = np.array([0.0, a_delta], dtype=np.float32).astype(np.float64)
        obs, _, te, tr, info = env.step(prev.astype(np.float32))
    assert legs_seen == {0, 1, 2, 3}
    assert info["status"] == "finished" and te and not tr


def test_the_force_is_the_jets_mapping_7_and_the_plant_gets_it() -> None:
    jet = usvcore.WaterJet(thrust_max=16.0, thrust_min=-4.0, delta_max=0.4)
    path = usvcore.WaypointPath([[0, 0], [50, 0]], speed=0.6)
    cur = usvcore.Current(0.15, 1.2)
    env = PathFollowingEnv(path=path, jet=jet, current=cur, initial_offset=(0, 0, 0))
    _, info = env.reset(seed=0)
    plant = usvcore.Plant("cybership2", "none", 0.01, environment=cur)
    plant.reset(eta=info["state"][:3], nu=info["state"][3:])
    for a in ([0.0, 0.5], [1.0, -1.0], [-1.0, 1.0], [0.25, 3.0]):
        _, _, _, _, info = env.step(np.array(a, dtype=np.float32))
        ac = np.clip(a, -1, 1)
        thrust = -4.0 + (ac[0] + 1) / 2 * 20.0
        delta = ac[1] * 0.4
        assert info["thrust"] == thrust and info["delta"] == delta
        np.testing.assert_allclose(
            info["tau"], usvcore.waterjet_tau(thrust, delta, X_DELTA), rtol=1e-15, atol=1e-15
        )
        plant.step(info["tau"], 0.1)
        np.testing.assert_array_equal(info["state"], plant.state)
    # a = [0, 0.5] on the 0..20 N, +-0.4 rad jet: T = 6 N, delta = 0.2 rad, by hand.
    assert -4.0 + 0.5 * 20.0 == 6.0


def test_reward_is_progress_minus_cross_track_and_effort() -> None:
    w = (2.0, 0.3, 0.05)
    path = usvcore.WaypointPath([[0, 0], [100, 0]], speed=0.9)
    env = PathFollowingEnv(path=path, current=None, initial_offset=(0, 0, 0), reward_weights=w)
    _, info = env.reset(seed=0)
    # Coasting straight along the path (T = 0): e stays 0, the reward is w_s times the progress.
    _, r, te, tr, info = env.step(np.array([-1.0, 0.0], dtype=np.float32))
    x = info["state"][0]
    assert info["state"][1] == 0.0 and not (te or tr)
    assert r == w[0] * x
    # Thrust 15 N at -20 degrees: effort (15/20)^2 + (-20/30)^2.
    s_before = info["s_total"]
    _, r, _, _, info = env.step(np.array([0.5, -2.0 / 3.0], dtype=np.float32))
    x, y = info["state"][:2]
    a_delta = float(np.float32(-2.0 / 3.0))  # the action as the float32 it was given
    effort = (15.0 / 20.0) ** 2 + (a_delta * math.radians(30) / math.radians(30)) ** 2
    expected = w[0] * (x - s_before) - w[1] * y**2 - w[2] * effort
    assert r == pytest.approx(expected, rel=1e-12, abs=1e-15)


def test_finishing_the_path_terminates_at_the_last_waypoint() -> None:
    path = usvcore.WaypointPath([[0, 0], [1.0, 0]], speed=1.0)
    env = PathFollowingEnv(path=path, current=None, initial_offset=(0, 0, 0))
    env.reset(seed=0)
    for _ in range(30):
        _, _, te, tr, info = env.step(np.array([-1.0, 0.0], dtype=np.float32))
        if te:
            break
        assert info["state"][0] < 1.0 and info["status"] == "ok"
    assert te and not tr and info["status"] == "finished" and info["leg"] == 1
    assert info["state"][0] >= 1.0
    with pytest.raises(usvcore.envs.EpisodeError, match="the episode has ended"):
        env.step(np.zeros(2, dtype=np.float32))


@pytest.mark.parametrize("direction, where", [(math.pi / 2, "side"), (math.pi, "behind")])
def test_leaving_the_corridor_terminates_with_the_penalty(direction, where) -> None:
    """A 0.5 m/s current pushes a coasting vessel off the path (across it or back past its
    start); the step where |e| > corridor or s_total < -corridor terminates it, with the
    penalty on its reward."""
    path = usvcore.WaypointPath([[0, 0], [100, 0]], speed=0.05)
    w = (1.0, 0.05, 0.01)
    env = PathFollowingEnv(
        path=path,
        current=usvcore.Current(0.5, direction),
        initial_offset=(0, 0, 0),
        corridor=0.3,
        corridor_penalty=7.0,
    )
    _, info = env.reset(seed=0)
    for _ in range(100):
        s_before = info["s_total"]
        _, r, te, tr, info = env.step(np.array([-1.0, 0.0], dtype=np.float32))
        x, y = info["state"][:2]
        base = w[0] * (x - s_before) - w[1] * y**2
        out = abs(y) > 0.3 or x < -0.3
        assert te == out and not tr
        assert r == pytest.approx(base - 7.0 * out, rel=1e-12, abs=1e-15)
        if te:
            break
    assert te and info["status"] == "left_corridor"
    assert (abs(info["state"][1]) > 0.3) if where == "side" else (info["state"][0] < -0.3)


def test_truncation_at_the_time_limit_and_the_default_limit() -> None:
    path = usvcore.WaypointPath([[0, 0], [30, 0], [30, 10]], speed=[0.5, 1.0])
    env = PathFollowingEnv(path=path, current=None, time_limit=1.0)
    env.reset(seed=0)
    for _ in range(10):
        _, _, te, tr, info = env.step(np.array([0.0, 0.0], dtype=np.float32))
    assert (te, tr, info["t"]) == (False, True, pytest.approx(1.0))
    # Default: twice each leg's length over its speed, summed: 2 (30 / 0.5 + 10 / 1) = 140 s.
    _, info = PathFollowingEnv(path=path).reset(seed=0)
    assert info["time_limit"] == pytest.approx(140.0)


def test_the_vector_env_equals_n_scalar_envs_through_autoresets() -> None:
    n, seed = 4, 11
    kw = {"random_legs": 1, "random_leg_length": (1.0, 3.0), "corridor": 3.0}
    venv = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    envs = [PathFollowingEnv(**kw) for _ in range(n)]
    vobs, vinfo = venv.reset(seed=seed)
    for i, env in enumerate(envs):
        obs, info = env.reset(seed=seed + i)
        np.testing.assert_array_equal(vobs[i], obs)
        np.testing.assert_array_equal(vinfo["state"][i], info["state"])
    rng = np.random.default_rng(0)
    done = np.zeros(n, dtype=bool)
    ended = 0
    for _ in range(120):
        actions = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        vobs, vr, vte, vtr, vinfo = venv.step(actions)
        for i, env in enumerate(envs):
            if done[i]:
                obs, _ = env.reset()
                r, te, tr = 0.0, False, False
            else:
                obs, r, te, tr, _ = env.step(actions[i])
            np.testing.assert_array_equal(vobs[i], obs)
            assert (vr[i], vte[i], vtr[i]) == (r, te, tr)
            done[i] = te or tr
            ended += done[i]
    assert ended >= n  # every environment went through an autoreset at least once


def test_path_batch_binding_against_numpy_lines_and_arcs() -> None:
    wp = usvcore.WaypointPath(WPS, speed=[0.5, 0.6, 0.7], switch_radius=1.5)
    seg = usvcore.SegmentPath([usvcore.Line(10.0), usvcore.Arc(5.0, -2.0)], start=[1, 2, 0.3])
    batch = _core.PathBatchCore([wp.to_core(), seg.to_core()])
    assert len(batch) == 2 and batch.legs().tolist() == [3, 2]
    lengths = np.hypot(*np.diff(WPS, axis=0).T)
    np.testing.assert_allclose(batch.lengths(), [lengths.sum(), 10.0 + 10.0], rtol=1e-15)
    rng = np.random.default_rng(4)
    for _ in range(200):
        xy = rng.uniform(-10, 35, (2, 2))
        legs = np.array([rng.integers(0, 4), rng.integers(0, 3)])
        got = batch.locate(xy, legs, advance=False)
        # Waypoint path, leg legs[0] (3: finished, the last leg's line beyond its end).
        k = int(legs[0])
        e, s, s_total, pi_p, to_go = leg_geometry(WPS, min(k, 2), *xy[0])
        assert got["finished"][0] == (k == 3) and got["leg"][0] == k
        np.testing.assert_allclose(
            [got["e"][0], got["s_total"][0], got["pi_p"][0], got["speed"][0], got["to_go"][0]],
            [e, s_total, pi_p, [0.5, 0.6, 0.7][min(k, 2)], to_go],
            rtol=1e-12,
            atol=1e-12,
        )
        # Segment path, leg 1: the arc turning -2 rad (counter-clockwise, sigma = -1) of
        # radius 5 from the end of the line.
        if legs[1] == 1:
            psi0 = 0.3
            x1, y1 = 1 + 10 * math.cos(psi0), 2 + 10 * math.sin(psi0)
            cx, cy = x1 + 5 * math.sin(psi0), y1 - 5 * math.cos(psi0)  # to port
            rho = math.hypot(xy[1, 0] - cx, xy[1, 1] - cy)
            assert got["e"][1] == pytest.approx(-(5.0 - rho), abs=1e-12)
            assert got["curvature"][1] == pytest.approx(-1 / 5.0)
    # advance: the switching rule, several legs in one call if the point is past them.
    got = batch.locate(np.array([[20.0, 14.0], [0.0, 0.0]]), np.array([0, 0]))
    assert got["leg"].tolist() == [2, 0]  # L_1 - s = 15 - 14 = 1 <= 1.5: on to leg 2
    got = batch.locate(np.array([[18.6, 1.0], [0.0, 0.0]]), np.array([0, 0]))
    assert got["leg"][0] == 1  # L_0 - s = 1.4 <= 1.5


def test_path_batch_binding_refuses_bad_arguments_with_usvcore_errors() -> None:
    wp = usvcore.WaypointPath([[0, 0], [10, 0], [10, 10]]).to_core()
    batch = _core.PathBatchCore([wp, wp])
    cases = [
        (
            lambda: batch.locate(np.zeros((3, 2)), np.zeros(2, np.int64)),
            usvcore.ConfigurationError,
            "positions: expected shape (2, 2), got [3, 2]",
        ),
        (
            lambda: batch.locate(np.zeros((2, 2)), np.zeros(2)),
            TypeError,
            "legs: expected a (2,) int64 array, got array([0., 0.])",
        ),
        (
            lambda: batch.locate([[0, 0], [0, 0]], np.zeros(2, np.int64)),
            TypeError,
            "positions: expected a (2, 2) float64 array, got [[0, 0], [0, 0]]",
        ),
        (
            lambda: batch.locate(np.zeros((2, 2)), np.array([0, 3])),
            usvcore.ConfigurationError,
            "legs[1]: expected a leg index in 0..=2 (2: finished), got 3",
        ),
        (
            lambda: batch.locate(np.zeros((2, 2)), np.array([-1, 0])),
            usvcore.ConfigurationError,
            "legs[0]: expected a leg index in 0..=2 (2: finished), got -1",
        ),
        (
            lambda: batch.locate(np.array([[0.0, 0.0], [np.inf, 0.0]]), np.zeros(2, np.int64)),
            usvcore.ConfigurationError,
            "positions[1, 0] must be finite, got inf",
        ),
        (
            lambda: batch.replace(2, wp),
            usvcore.ConfigurationError,
            "i: expected a path index in 0..2, got 2",
        ),
        (
            lambda: _core.PathBatchCore([]),
            usvcore.ConfigurationError,
            "paths: expected at least 1 path, got 0",
        ),
        (
            lambda: _core.PathBatchCore([wp, {**wp, "waypoints": [[0, 0]]}]),
            usvcore.ConfigurationError,
            "paths[1].waypoints: expected at least 2 waypoints, got 1",
        ),
        (
            lambda: batch.replace(0, {**wp, "switch_radius": -1.0}),
            usvcore.ConfigurationError,
            "path.switch_radius: must be finite and >= 0, got -1",
        ),
    ]
    for call, kind, message in cases:
        with pytest.raises(kind) as info:
            call()
        assert str(info.value) == message
    # A refused replace changed nothing.
    assert batch.legs().tolist() == [2, 2]


BAD_OPTIONS = [
    (
        {"path": "SET1"},
        usvcore.ConfigurationError,
        "path: expected 'random', a usvcore.WaypointPath or a usvcore.SegmentPath, got 'SET1'",
    ),
    (
        {"jet": usvcore.WaterJet(thrust_max=20.0, thrust_rate=5.0)},
        usvcore.ConfigurationError,
        "jet: the action is the jet's thrust and angle themselves; rate limits and a lag are not "
        "supported, got thrust_rate=5, delta_rate=inf, time_constant=0",
    ),
    ({"jet": 3}, TypeError, "jet: expected a usvcore.WaterJet, got 3"),
    (
        {"current": "strong"},
        TypeError,
        "current: expected 'random', a usvcore.Current or None, got 'strong'",
    ),
    (
        {"reward_weights": (1, -1, 0)},
        usvcore.ConfigurationError,
        "reward_weights: expected 3 values in [0, 1e100], got (1, -1, 0)",
    ),
    ({"corridor": 0}, usvcore.ConfigurationError, "corridor: must be a finite number > 0, got 0"),
    (
        {"corridor_penalty": -1},
        usvcore.ConfigurationError,
        "corridor_penalty: expected a value in [0, 1e100], got -1",
    ),
    (
        {"control_period": 0.015},
        usvcore.ConfigurationError,
        "control_period: must be a whole multiple of dt = 0.01, got 0.015 (1.5 dt)",
    ),
    (
        {"random_turn": 4},
        usvcore.ConfigurationError,
        "random_turn: expected a value in [0, pi) (rad), got 4",
    ),
    (
        {"random_speed": (0, 1)},
        usvcore.ConfigurationError,
        "random_speed: expected 0 < low, got (0.0, 1.0)",
    ),
    (
        {"current_speed": (0.3, 0.1)},
        usvcore.ConfigurationError,
        "current_speed: expected 0 <= low <= high <= 10 (m/s), got (0.3, 0.1)",
    ),
    ({"random_legs": 0}, usvcore.ConfigurationError, "random_legs: must be >= 1, got 0"),
    (
        {"time_limit": 1e9, "dt": 1e-3},
        usvcore.ConfigurationError,
        "time_limit: an episode may last 1000000000 s, 1000000000000 sub-steps of dt = 0.001 s, "
        "over the 274877906944 a plant may take between resets; use a shorter time_limit or a "
        "larger dt",
    ),
]


@pytest.mark.parametrize("options, kind, message", BAD_OPTIONS)
def test_bad_options_raise_usvcore_errors_with_exact_messages(options, kind, message) -> None:
    with pytest.raises(kind) as info:
        PathFollowingEnv(**options)
    assert str(info.value) == message
    with pytest.raises(kind) as info:
        PathFollowingVectorEnv(2, **options)
    assert str(info.value) == message


def test_bad_actions_resets_and_steps() -> None:
    env = PathFollowingEnv()
    with pytest.raises(usvcore.envs.EpisodeError, match=r"call reset\(\) before"):
        env.step(np.zeros(2, dtype=np.float32))
    env.reset(seed=0)
    for action, kind, message in (
        ([0, 0, 0], usvcore.ConfigurationError, "action: expected shape (2,), got (3,)"),
        ([0, np.nan], usvcore.ConfigurationError, "action[1] must be finite, got nan"),
        (["a", "b"], TypeError, "action: expected numbers of shape (2,), got ['a', 'b']"),
    ):
        with pytest.raises(kind) as info:
            env.step(action)
        assert str(info.value) == message
    with pytest.raises(usvcore.ConfigurationError) as info:
        env.reset(options={"foo": 1})
    assert str(info.value) == (
        "options: unknown ['foo']; reset takes ['path', 'current', 'initial_offset']"
    )
    # An episode option holds for that episode only.
    short = usvcore.WaypointPath([[0, 0], [3, 4]], speed=0.5)
    _, info = env.reset(seed=0, options={"path": short, "initial_offset": (0, 0, 0)})
    np.testing.assert_array_equal(info["state"], [0, 0, math.atan2(4, 3), 0.5, 0, 0])
    assert info["time_limit"] == pytest.approx(20.0)
    _, info = env.reset(seed=0)
    assert info["time_limit"] != pytest.approx(20.0)
    venv = PathFollowingVectorEnv(2)
    venv.reset(seed=0)
    with pytest.raises(usvcore.ConfigurationError) as info:
        venv.step(np.zeros((3, 2), dtype=np.float32))
    assert str(info.value) == "action: expected shape (2, 2), got (3, 2)"


def test_render_draws_the_path_track_and_vessel() -> None:
    env = PathFollowingEnv(render_mode="rgb_array")
    env.reset(seed=2)
    for _ in range(5):
        env.step(np.array([0.5, 0.1], dtype=np.float32))
    img = env.render()
    assert img.shape == (480, 480, 3) and img.dtype == np.uint8 and img.std() > 0
    venv = PathFollowingVectorEnv(2, render_mode="rgb_array")
    venv.reset(seed=2)
    venv.step(np.zeros((2, 2), dtype=np.float32))
    frames = venv.render()
    assert len(frames) == 2 and frames[0].shape == (480, 480, 3)
    assert PathFollowingVectorEnv(1).render() is None


def test_a_vessel_that_diverges_ends_at_its_last_valid_state() -> None:
    """A jet of 1e12 N throws the vessel past the divergence bound 1e8 in one step: the step
    terminates with the observation, reward and state of the start (all finite)."""
    env = PathFollowingEnv(jet=usvcore.WaterJet(thrust_max=1e12), current=None)
    obs0, info0 = env.reset(seed=0)
    obs, r, te, tr, info = env.step(np.array([1.0, 1.0], dtype=np.float32))
    assert te and not tr and info["status"] == "diverged"
    assert info["status_reason"].endswith("exceeded the divergence bound 1e8")
    np.testing.assert_array_equal(info["state"], info0["state"])
    assert info["t"] == 0.0 and np.isfinite(r)
    # The jet's effort of T = 1e12 N at 30 degrees; no progress, e unchanged.
    assert r == pytest.approx(-0.05 * info0["e"] ** 2 - 0.01 * 2.0, rel=1e-12)
    np.testing.assert_array_equal(obs[:10], obs0[:10])
    # In a vector env, the others go on.
    venv = PathFollowingVectorEnv(2, jet=usvcore.WaterJet(thrust_max=1e12), current=None)
    venv.reset(seed=0)
    _, _, te, _, infos = venv.step(np.array([[1.0, 1.0], [-1.0, 0.0]], dtype=np.float32))
    assert te.tolist() == [True, False]
    assert infos["status"].tolist() == ["diverged", "ok"]
    assert infos["t"].tolist() == [0.0, pytest.approx(0.1)]

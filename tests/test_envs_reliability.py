"""usvcore.envs, issue 25: no crash, no foreign exception, no NaN or inf in what the
environments return (skipped without gymnasium)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
import time
import warnings
from typing import Any

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import usvcore.envs  # noqa: E402
from usvcore import ConfigurationError, MemoryLimitError  # noqa: E402
from usvcore.envs import (  # noqa: E402
    PathTrackingEnv,
    PathTrackingVectorEnv,
    TaskOptions,
    _options,  # noqa: E402
)

ID = "usvcore/PathTracking-v0"
F32 = "[1.1754944e-38, 3.4028235e38] (the normal float32 range: the action space is float32)"

# --------------------------------------------------------------------------------------------
# 1. The reference has a size bound: MemoryLimitError before anything is allocated.
# --------------------------------------------------------------------------------------------

RANDOM_SLOW = (
    "trajectory: a 'random' path of 4 segments (up to 78.5 m each) at the low random_speed "
    "1e-6 m/s lasts up to 314159265.35897934 s, a reference of 3141592654 control instants of "
    "0.1 s (1482831750096 bytes for one environment), over the limit of 4294967296 bytes "
    "(max_record_bytes); use fewer random_segments, a larger low random_speed or a longer "
    "control_period"
)
MEMORY_CASES = {
    "random_speed": (
        "PathTrackingEnv(trajectory='random', random_speed=(1e-6, 1e-6))",
        RANDOM_SLOW,
    ),
    "random_segments": (
        "PathTrackingEnv(trajectory='random', random_segments=10**6)",
        "trajectory: a 'random' path of 1000000 segments (up to 78.5 m each) at the low "
        "random_speed 1.5 m/s lasts up to 52359877.55982989 s, a reference of 523598776 control "
        "instants of 0.1 s (247394638656 bytes for one environment), over the limit of "
        "4294967296 bytes (max_record_bytes); use fewer random_segments, a larger low "
        "random_speed or a longer control_period",
    ),
    "random_segments_fast": (
        "PathTrackingEnv(trajectory='random', random_segments=10**9, random_speed=(1e8, 1e8))",
        "trajectory: a 'random' path of 1000000000 segments (up to 78.5 m each) at the low "
        "random_speed 100000000 m/s lasts up to 785.3981633974482 s, a reference of 7854 "
        "control instants of 0.1 s (256003723472 bytes for one environment), over the limit of "
        "4294967296 bytes (max_record_bytes); use fewer random_segments, a larger low "
        "random_speed or a longer control_period",
    ),
    "reset_option": (
        "PathTrackingEnv(random_speed=(1e-6, 1e-6)).reset(seed=0, "
        "options={'trajectory': 'random'})",
        RANDOM_SLOW,
    ),
    "vector_reset_option": (
        "PathTrackingVectorEnv(2, random_speed=(1e-6, 1e-6)).reset(seed=0, "
        "options={'trajectory': 'random'})",
        RANDOM_SLOW,
    ),
    "named_path": (
        "PathTrackingEnv(control_period=1e-9, dt=1e-9)",
        "trajectory: 'SET1' lasts 32.56637061435917 s, a reference of 32566370615 control "
        "instants of 1e-9 s (10681769578104 bytes for one environment), over the limit of "
        "4294967296 bytes (max_record_bytes); use a longer control_period",
    ),
    "num_envs": (
        "gym.make_vec(ID, num_envs=10**12, vectorization_mode='vector_entry_point')",
        "num_envs: 1000000000000 environments would need 3.985600000008346e16 bytes (39856 "
        "each, a reference of 326 control instants), over the limit of 4294967296 bytes "
        "(max_record_bytes); use num_envs <= 107760",
    ),
    "num_envs_random": (
        "PathTrackingVectorEnv(1000, trajectory='random', random_segments=1000)",
        "num_envs: 1000 environments would need 113503809344 bytes (113369768 each, a reference "
        "of 523599 control instants), over the limit of 4294967296 bytes (max_record_bytes); "
        "use num_envs <= 36",
    ),
    "budget_option": (
        "PathTrackingVectorEnv(100, max_record_bytes=10**6)",
        "num_envs: 100 environments would need 4069056 bytes (39856 each, a reference of 326 "
        "control instants), over the limit of 1000000 bytes (max_record_bytes); use num_envs "
        "<= 22",
    ),
}


def test_oversized_references_are_refused_fast_under_a_memory_limit() -> None:
    """Every case in one subprocess limited to 1 GiB of address space: each is refused with
    MemoryLimitError in well under a second (before, the first asked for 11 GiB and was
    killed, the second ran for minutes)."""
    cases = {k: v[0] for k, v in MEMORY_CASES.items()}
    code = textwrap.dedent(
        f"""
        import json, resource, time
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))
        import gymnasium as gym
        import usvcore.envs
        from usvcore.envs import PathTrackingEnv, PathTrackingVectorEnv
        ID = "usvcore/PathTracking-v0"
        out = {{}}
        for name, expr in {cases!r}.items():
            t = time.perf_counter()
            try:
                eval(expr)
                out[name] = ["no error", "", 0.0]
            except Exception as exc:
                out[name] = [type(exc).__name__, str(exc), time.perf_counter() - t]
        print(json.dumps(out))
        """
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    for name, (_, message) in MEMORY_CASES.items():
        kind, text, seconds = out[name]
        assert (kind, text) == ("MemoryLimitError", message), name
        assert seconds < 1.0, name


def test_memory_limit_error_is_a_value_error_and_the_suggestion_fits() -> None:
    with pytest.raises(MemoryLimitError, match=re.escape("use num_envs <= 22")):
        PathTrackingVectorEnv(23, max_record_bytes=10**6)
    assert isinstance(MemoryLimitError("x"), ValueError)
    venv = PathTrackingVectorEnv(22, max_record_bytes=10**6)
    venv.reset(seed=0)
    venv.step(np.zeros((22, 3)))


def test_the_budget_estimate_is_above_what_the_environments_take() -> None:
    """The estimate (ENV_BYTES + rows * ROW_BYTES on SET1) against the resident memory each
    environment adds: the slope between 1000 and 3000 environments, each in a fresh process, so
    that what the first reset and step allocate once (a few MB: numpy's and gymnasium's caches,
    which vary between their releases) does not count as the environments'. The estimate is an
    upper bound, and a close one (within 15%)."""
    code = textwrap.dedent(
        """
        import sys
        import numpy as np
        from usvcore.envs import PathTrackingVectorEnv
        def rss():
            return int(open("/proc/self/statm").read().split()[1]) * 4096
        n = int(sys.argv[1])
        r0 = rss()
        v = PathTrackingVectorEnv(n, disturbance="random")
        v.reset(seed=0)
        v.step(np.zeros((n, 3)))
        print(rss() - r0)
        """
    )
    added = {}
    for n in (1000, 3000):
        args = [sys.executable, "-c", code, str(n)]
        proc = subprocess.run(args, capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
        added[n] = int(proc.stdout)
    per_env = (added[3000] - added[1000]) / 2000
    estimate = _options.ENV_BYTES + 326 * _options.ROW_BYTES
    assert 0.85 * estimate < per_env < estimate, (per_env, estimate)


# --------------------------------------------------------------------------------------------
# 2. Options whose results cannot be represented (float32 spaces, a finite reward).
# --------------------------------------------------------------------------------------------

REPRESENTABLE = [
    (
        {"force_limits": (1e308,) * 3},
        f"force_limits: expected 3 values in {F32}, got (1e308, 1e308, 1e308)",
    ),
    (
        {"force_limits": (1.0, 1.0, 3.5e38)},
        f"force_limits: expected 3 values in {F32}, got (1, 1, 3.5e38)",
    ),
    (
        {"force_limits": (1e-300, 1.0, 1.0)},
        f"force_limits: expected 3 values in {F32}, got (1e-300, 1, 1)",
    ),
    (
        {"reward_weights": (1e231, 1.0, 1.0)},
        "reward_weights: expected w_p <= 1e230 and w_psi, w_tau <= 1e300 (larger ones can make "
        "the reward overflow), got (1e231, 1, 1)",
    ),
    (
        {"reward_weights": (1.0, 1.0, 1e308)},
        "reward_weights: expected w_p <= 1e230 and w_psi, w_tau <= 1e300 (larger ones can make "
        "the reward overflow), got (1, 1, 1e308)",
    ),
    (
        {"initial_offset": (1e300, 0.0, 0.0)},
        "initial_offset: expected 3 values <= 1e7 (the initial pose must stay within the "
        "divergence bound 1e8 of the plant's state), got (1e300, 0, 0)",
    ),
    (
        {"initial_offset": (0.0, 0.0, np.nextafter(1e7, 1e8))},
        "initial_offset: expected 3 values <= 1e7 (the initial pose must stay within the "
        "divergence bound 1e8 of the plant's state), got (0, 0, 10000000.000000002)",
    ),
    (
        {"random_speed": (1.0, 1e20)},
        "random_speed: expected high <= 1e8 m/s (the vessel starts at the path's speed, and the "
        "divergence bound of its state is 1e8), got (1, 1e20)",
    ),
]


@pytest.mark.parametrize(("kw", "message"), REPRESENTABLE)
def test_options_that_cannot_be_represented_are_refused(kw: dict[str, Any], message: str) -> None:
    with pytest.raises(ConfigurationError, match=re.escape(message)):
        PathTrackingEnv(**kw)
    with pytest.raises(ConfigurationError, match=re.escape(message)):
        gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point", **kw)


@pytest.mark.parametrize(
    "kw",
    [
        # The limits themselves are accepted, and so is the random_speed=(1e6, 1e6).
        {"force_limits": (3.4028234e38,) * 3, "reward_weights": (1e230, 1e300, 1e300)},
        {"force_limits": (1.2e-38,) * 3},
        {"initial_offset": (1e7, 1e7, 1e7), "reward_weights": (1e230, 1e300, 1e300)},
        {"trajectory": "random", "random_speed": (1e6, 1e6)},
        {"trajectory": "random", "random_speed": (1e8, 1e8), "disturbance": "random"},
        {"trajectory": "SET2", "control_period": 5.0, "dt": 0.5},
        {"trajectory": "random", "random_speed": (1e-3, 1e-3), "control_period": 100.0},
    ],
)
def test_accepted_extremes_give_finite_observations_and_rewards(kw: dict[str, Any]) -> None:
    """The issue's promise: never NaN or inf, and a diverged vessel ends its episode."""
    env = PathTrackingEnv(**kw)
    lim = np.asarray(env.options.force_limits)
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
        rng = np.random.default_rng(seed)
        for _ in range(20):
            action = (rng.uniform(-2, 2, 3) * lim).astype(np.float64)
            obs, reward, term, trunc, info = env.step(action)
            assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
            assert np.isfinite(reward) and isinstance(reward, float)
            assert np.all(np.isfinite(info["state"])) and np.isfinite(info["t"])
            if info["status"] == "diverged":
                assert term and info["status_reason"]
            if term or trunc:
                break


def test_a_diverged_vessel_ends_its_episode_at_its_last_valid_state() -> None:
    """random_speed=(1e6, 1e6) gave inf observations and a reward of -7e43 (or -inf)."""
    env = PathTrackingEnv(trajectory="random", random_speed=(1e6, 1e6))
    obs0, info0 = env.reset(seed=0)
    obs, reward, term, trunc, info = env.step(np.zeros(3))
    assert term and not trunc
    assert info["status"] == "diverged"
    assert info["status_reason"] == "|x| = 2.437e21 exceeded the divergence bound 1e8"
    assert np.array_equal(obs, obs0) and info["t"] == 0.0
    assert np.array_equal(info["state"], info0["state"])
    assert reward == pytest.approx(-0.5408903019818119, rel=1e-12)
    assert info0["status"] == "ok" and "status_reason" not in info0
    env.reset(seed=1)
    assert env.step(np.zeros(3))[4]["status"] == "diverged"


class _NaNPlants:
    """A plant batch that lets a NaN (or a state past the bound) through with status ok, as the
    core may before the plant's own fix: the environments must not pass it on."""

    def __init__(self, core: Any, bad: float) -> None:
        self._inner, self._bad = core, bad

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)

    def states(self) -> np.ndarray:
        s = self._inner.states()
        if np.any(self._inner.times() > 0):
            s[-1, 3] = self._bad
        return s

    def diverged(self) -> np.ndarray:
        return np.zeros(len(self._inner), dtype=bool)


@pytest.mark.parametrize(
    ("bad", "reason"),
    [
        (np.nan, "u became non-finite (NaN)"),
        (-np.inf, "u became non-finite (-inf)"),
        (3e40, "|u| = 3.000e40 exceeded the divergence bound 1e8"),
    ],
)
def test_a_state_the_plant_lets_through_still_ends_the_episode(bad: float, reason: str) -> None:
    env = PathTrackingEnv()
    env.reset(seed=0)
    env._task._core = _NaNPlants(env._task._core, bad)  # type: ignore[assignment]
    obs, reward, term, trunc, info = env.step(np.zeros(3))
    assert term and info["status"] == "diverged" and info["status_reason"] == reason
    assert np.all(np.isfinite(obs)) and np.isfinite(reward)
    venv = PathTrackingVectorEnv(3)
    venv.reset(seed=0)
    venv._task._core = _NaNPlants(venv._task._core, bad)  # type: ignore[assignment]
    obs, rewards, term, trunc, infos = venv.step(np.zeros((3, 3)))
    assert list(term) == [False, False, True] and not trunc.any()
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rewards))
    assert list(infos["status"]) == ["ok", "ok", "diverged"]
    assert infos["status_reason"][2] == reason and list(infos["_status_reason"]) == [0, 0, 1]
    assert np.all(np.isfinite(infos["state"]))


def test_the_vector_env_resets_a_diverged_vessel_and_keeps_the_others() -> None:
    venv = PathTrackingVectorEnv(2)
    venv.reset(seed=0)
    huge = np.array([[0.0, 0.0, 0.0], [200.0, 200.0, 150.0]])
    _, _, term, _, infos = venv.step(huge)
    venv._task._core = _NaNPlants(venv._task._core, np.nan)  # type: ignore[assignment]
    _, _, term, _, infos = venv.step(huge)
    assert list(term) == [False, True]
    t_before = infos["t"].copy()
    venv._task._core = venv._task._core._inner
    obs, rewards, term, trunc, infos = venv.step(huge)  # the autoreset step
    assert rewards[1] == 0.0 and not term.any() and not trunc.any()
    assert list(infos["status"]) == ["ok", "ok"] and infos["t"][1] == 0.0
    assert infos["t"][0] == pytest.approx(t_before[0] + 0.1)


@pytest.mark.parametrize(
    "kw",
    [
        {"trajectory": "SET1"},
        {"trajectory": "random", "random_speed": (1e6, 1e6), "force_limits": (3e38,) * 3},
        {"trajectory": "SET2", "control_period": np.float32(0.1), "dt": np.float64(1e-3)},
    ],
)
def test_check_env_passes_with_the_checked_options(kw: dict[str, Any]) -> None:
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*is not within the observation space")
        check_env(gym.make(ID, **kw).unwrapped)


# --------------------------------------------------------------------------------------------
# 3. No foreign exceptions from the options, and 4. numpy scalars are numbers.
# --------------------------------------------------------------------------------------------

BAD_OPTIONS = [
    (
        {"trajectory": np.array(["SET1"])},
        ConfigurationError,
        "trajectory: expected one of ['SET1', 'SET2', 'random'], got array(['SET1'], dtype='<U4')",
    ),
    (
        {"disturbance": np.array([1, 2])},
        ConfigurationError,
        "disturbance: expected one of ['paper', 'none', 'random'], got array([1, 2])",
    ),
    ({"initial_offset": "abc"}, TypeError, "initial_offset: expected numbers, got 'abc'"),
    (
        {"initial_offset": (1, 2)},
        ConfigurationError,
        "initial_offset: expected 3 finite values >= 0, got (1, 2)",
    ),
    (
        {"initial_offset": (1, 2, np.nan)},
        ConfigurationError,
        "initial_offset: expected 3 finite values >= 0, got (1, 2, nan)",
    ),
    (
        {"initial_offset": (1, -2, 0)},
        ConfigurationError,
        "initial_offset: expected 3 finite values >= 0, got (1, -2, 0)",
    ),
    (
        {"initial_offset": (True, 1, 1)},
        TypeError,
        "initial_offset: expected numbers, got (True, 1, 1) (a boolean in it)",
    ),
    (
        {"initial_offset": (1j, 1, 1)},
        TypeError,
        "initial_offset: expected real numbers, got complex values (the imaginary part would be dropped)",
    ),
    ({"random_segments": 1.5}, TypeError, "random_segments: expected an integer, got 1.5"),
    ({"random_segments": "4"}, TypeError, "random_segments: expected an integer, got '4'"),
    ({"random_segments": True}, TypeError, "random_segments: expected an integer, got True"),
    ({"random_segments": 0}, ConfigurationError, "random_segments: must be >= 1, got 0"),
    (
        {"random_segments": 2**64},
        ConfigurationError,
        "random_segments: must be <= 2**63 - 1, got 18446744073709551616",
    ),
    (
        {"random_speed": (1, 2, 3)},
        ConfigurationError,
        "random_speed: expected 0 < low <= high, got (1, 2, 3)",
    ),
    ({"random_speed": 2.0}, ConfigurationError, "random_speed: expected 0 < low <= high, got 2.0"),
    ({"random_speed": "ab"}, TypeError, "random_speed: expected numbers, got 'ab'"),
    (
        {"random_speed": (None, 1)},
        ConfigurationError,
        "random_speed: expected 0 < low <= high, got (None, 1)",
    ),
    (
        {"random_speed": (1, np.inf)},
        ConfigurationError,
        "random_speed: expected 0 < low <= high, got (1, inf)",
    ),
    (
        {"random_speed": (2, 1)},
        ConfigurationError,
        "random_speed: expected 0 < low <= high, got (2, 1)",
    ),
    (
        {"random_speed": (10**400, 1)},
        ConfigurationError,
        "random_speed: expected 0 < low <= high, got (1000000000",
    ),
    ({"control_period": True}, TypeError, "control_period: expected a number, got True"),
    ({"dt": np.bool_(True)}, TypeError, "dt: expected a number, got np.True_"),
    ({"error_bound": "10"}, TypeError, "error_bound: expected a number, got '10'"),
    ({"control_period": None}, TypeError, "control_period: expected a number, got None"),
    (
        {"dt": 10**400},
        ConfigurationError,
        "dt: must be a finite number > 0, got an integer of 401 digits (over 1.8e308)",
    ),
    (
        {"error_bound": np.float32(-1)},
        ConfigurationError,
        "error_bound: must be a finite number > 0, got -1.0",
    ),
    (
        {"control_period": float("nan")},
        ConfigurationError,
        "control_period: must be a finite number > 0, got nan",
    ),
    ({"force_limits": "abc"}, TypeError, "force_limits: expected numbers, got 'abc'"),
    (
        {"force_limits": (10**400, 1, 1)},
        ConfigurationError,
        "force_limits: expected 3 finite values > 0, got (1000000000",
    ),
    (
        {"force_limits": (1, 1)},
        ConfigurationError,
        "force_limits: expected 3 finite values > 0, got (1, 1)",
    ),
    (
        {"force_limits": (1, 0, 1)},
        ConfigurationError,
        "force_limits: expected 3 finite values > 0, got (1, 0, 1)",
    ),
    (
        {"reward_weights": ("a", 1, 1)},
        TypeError,
        "reward_weights: expected numbers, got ('a', 1, 1)",
    ),
    (
        {"reward_weights": (1, -1, 1)},
        ConfigurationError,
        "reward_weights: expected 3 finite values >= 0, got (1, -1, 1)",
    ),
    ({"max_record_bytes": 0}, ConfigurationError, "max_record_bytes: must be >= 1, got 0"),
    (
        {"max_record_bytes": 1e9},
        TypeError,
        "max_record_bytes: expected an integer, got 1000000000.0",
    ),
    (
        {"force_limits": [[1, 2], [3]]},
        TypeError,
        "force_limits: expected numbers, got [[1, 2], [3]]",
    ),
    (
        {"random_speed": [[1], [2, 3]]},
        TypeError,
        "random_speed: expected numbers, got [[1], [2, 3]]",
    ),
    (
        {"dt": np.longdouble("1e400")},
        ConfigurationError,
        "dt: must be a finite number > 0, got np.longdouble('1e+400') (over 1.8e308 as a float)",
    ),
    ({"vessel": 1}, TypeError, "vessel: expected a preset name or a usvcore.Vessel, got int"),
]


@pytest.mark.parametrize(("kw", "exc", "message"), BAD_OPTIONS)
def test_task_options_refuse_bad_values_with_usvcore_errors(
    kw: dict[str, Any], exc: type[Exception], message: str
) -> None:
    with pytest.raises(exc, match="^" + re.escape(message)) as info:
        TaskOptions(**kw)
    assert type(info.value) is exc
    # The same through gym.make, the vector env and a reset's episode options.
    with pytest.raises(exc, match="^" + re.escape(message)):
        gym.make(ID, **kw)
    with pytest.raises(exc, match="^" + re.escape(message)):
        PathTrackingVectorEnv(2, **kw)
    if set(kw) <= {"trajectory", "disturbance", "initial_offset"}:
        with pytest.raises(exc, match="^" + re.escape(message)):
            PathTrackingEnv().reset(seed=0, options=kw)
        with pytest.raises(exc, match="^" + re.escape(message)):
            PathTrackingVectorEnv(2).reset(seed=0, options=kw)


@pytest.mark.parametrize(
    ("name", "value", "want"),
    [
        ("control_period", np.float32(0.1), 0.1),
        ("control_period", np.float64(0.2), 0.2),
        ("control_period", np.int64(1), 1.0),
        ("dt", np.float32(0.002), 0.002),
        ("dt", np.float16(0.05), 0.05),
        ("error_bound", np.int32(5), 5.0),
        ("error_bound", np.float32(2.5), 2.5),
    ],
)
def test_numpy_scalars_are_taken_as_python_floats(name: str, value: Any, want: float) -> None:
    opts = TaskOptions(**{name: value})
    got = getattr(opts, name)
    assert type(got) is float and got == want
    env = PathTrackingEnv(**{name: value})
    env.reset(seed=0)
    env.step(np.zeros(3))


def test_sequences_and_counts_are_held_as_python_numbers() -> None:
    opts = TaskOptions(
        trajectory="random",
        force_limits=np.array([100, 100, 50], dtype=np.float32),
        reward_weights=[np.float64(1), 2, np.int64(3)],
        initial_offset=np.array([1.0, 1.0, 0.1]),
        random_segments=np.int64(3),
        random_speed=np.array([1, 2]),
        max_record_bytes=np.uint64(2**32),
    )
    assert opts.force_limits == (100.0, 100.0, 50.0)
    assert opts.reward_weights == (1.0, 2.0, 3.0)
    assert opts.initial_offset == (1.0, 1.0, 0.1)
    assert opts.random_speed == (1.0, 2.0)
    assert type(opts.random_segments) is int and opts.random_segments == 3
    assert type(opts.max_record_bytes) is int
    assert all(type(v) is float for v in opts.force_limits + opts.random_speed)
    hash(opts)  # tuples, so the frozen options hash
    PathTrackingEnv(**{f: getattr(opts, f) for f in opts.__dataclass_fields__}).reset(seed=0)


# --------------------------------------------------------------------------------------------
# 3. The arguments of reset and step, of both environments.
# --------------------------------------------------------------------------------------------

BAD_VECTOR = [
    ({"num_envs": 0}, ConfigurationError, "num_envs: must be >= 1, got 0"),
    ({"num_envs": -1}, ConfigurationError, "num_envs: must be >= 1, got -1"),
    ({"num_envs": 1.5}, TypeError, "num_envs: expected an integer, got 1.5"),
    ({"num_envs": True}, TypeError, "num_envs: expected an integer, got True"),
    ({"num_envs": np.bool_(True)}, TypeError, "num_envs: expected an integer, got np.True_"),
    ({"num_envs": "4"}, TypeError, "num_envs: expected an integer, got '4'"),
    (
        {"num_envs": 10**30},
        ConfigurationError,
        "num_envs: must be <= 2**63 - 1, got 1000000000000000000000000000000",
    ),
    ({"num_envs": 2, "threads": 0}, ConfigurationError, "threads: must be >= 1, got 0"),
    ({"num_envs": 2, "threads": -1}, ConfigurationError, "threads: must be >= 1, got -1"),
    ({"num_envs": 2, "threads": 1.5}, TypeError, "threads: expected an integer, got 1.5"),
    ({"num_envs": 2, "threads": True}, TypeError, "threads: expected an integer, got True"),
    (
        {"num_envs": 2, "threads": 10**30},
        ConfigurationError,
        "threads: must be <= 2**63 - 1, got 1000000000000000000000000000000",
    ),
]


@pytest.mark.parametrize(("kw", "exc", "message"), BAD_VECTOR)
def test_vector_env_sizes_and_threads(
    kw: dict[str, Any], exc: type[Exception], message: str
) -> None:
    with pytest.raises(exc, match="^" + re.escape(message) + "$") as info:
        PathTrackingVectorEnv(**kw)
    assert type(info.value) is exc
    with pytest.raises(exc, match="^" + re.escape(message) + "$"):
        gym.make_vec(ID, vectorization_mode="vector_entry_point", **kw)


def test_numpy_integers_and_large_threads_are_accepted() -> None:
    venv = PathTrackingVectorEnv(np.int64(2), threads=np.int32(10**6))
    assert venv.num_envs == 2 and type(venv.num_envs) is int
    venv.reset(seed=np.uint64(3))
    venv.step(np.zeros((2, 3)))


BAD_SEEDS = [
    (-1, ConfigurationError, "seed: must be >= 0, got -1"),
    (1.5, TypeError, "seed: expected an integer >= 0, None or a sequence of 2 of them, got 1.5"),
    ("ab", TypeError, "seed: expected an integer >= 0, None or a sequence of 2 of them, got 'ab'"),
    (True, TypeError, "seed: expected an integer >= 0 or None, got True"),
    (
        {1: 2, 3: 4},
        TypeError,
        "seed: expected an integer >= 0, None or a sequence of 2 of them, got {1: 2, 3: 4}",
    ),
    (
        np.zeros((2, 1), dtype=int),
        TypeError,
        "seed: expected an integer >= 0, None or a sequence of 2 of them, got array([[0],",
    ),
    ([1, 2, 3], ConfigurationError, "seed: expected 2 seeds, got 3"),
    ([1.5, 2], TypeError, "seed[0]: expected an integer >= 0 or None, got 1.5"),
    ([0, -1], ConfigurationError, "seed[1]: must be >= 0, got -1"),
    ([0, False], TypeError, "seed[1]: expected an integer >= 0 or None, got False"),
    (
        np.array([1.0, 2.0]),
        TypeError,
        "seed[0]: expected an integer >= 0 or None, got np.float64(1.0)",
    ),
]


@pytest.mark.parametrize(("seed", "exc", "message"), BAD_SEEDS)
def test_vector_env_seeds(seed: Any, exc: type[Exception], message: str) -> None:
    venv = PathTrackingVectorEnv(2)
    with pytest.raises(exc, match="^" + re.escape(message)) as info:
        venv.reset(seed=seed)
    assert type(info.value) is exc
    assert not venv._task.started.any()  # nothing was reset


@pytest.mark.parametrize(
    ("seed", "exc", "message"),
    [
        (-1, ConfigurationError, "seed: must be >= 0, got -1"),
        (1.5, TypeError, "seed: expected an integer >= 0 or None, got 1.5"),
        (True, TypeError, "seed: expected an integer >= 0 or None, got True"),
        ("a", TypeError, "seed: expected an integer >= 0 or None, got 'a'"),
        ([1], TypeError, "seed: expected an integer >= 0 or None, got [1]"),
    ],
)
def test_scalar_env_seeds(seed: Any, exc: type[Exception], message: str) -> None:
    env = PathTrackingEnv()
    with pytest.raises(exc, match="^" + re.escape(message) + "$"):
        env.reset(seed=seed)


def test_seeds_of_every_integer_kind_are_the_same_seed() -> None:
    a = PathTrackingEnv(trajectory="random").reset(seed=7)[0]
    for s in (np.int64(7), np.uint8(7), np.int32(7)):
        assert np.array_equal(PathTrackingEnv(trajectory="random").reset(seed=s)[0], a)
    venv = PathTrackingVectorEnv(2, trajectory="random")
    ref = venv.reset(seed=[7, 8])[0]
    for seeds in (np.array([7, 8]), (np.int64(7), 8), 7, np.int16(7)):
        assert np.array_equal(venv.reset(seed=seeds)[0], ref)
    assert np.array_equal(venv.reset(seed=2**70)[0], venv.reset(seed=[2**70, 2**70 + 1])[0])


@pytest.mark.parametrize(
    ("options", "exc", "message"),
    [
        ([1], TypeError, "options: expected a dict or None, got [1]"),
        ("trajectory", TypeError, "options: expected a dict or None, got 'trajectory'"),
        (
            {1: 2, "x": 3},
            ConfigurationError,
            "options: unknown [1, 'x']; reset takes ['trajectory', 'disturbance', 'initial_offset']",
        ),
        (
            {"reset_mask": [0, 1]},
            TypeError,
            "options['reset_mask']: expected (2,) booleans, got [0, 1]",
        ),
        (
            {"reset_mask": ["a", "b"]},
            TypeError,
            "options['reset_mask']: expected (2,) booleans, got ['a', 'b']",
        ),
        (
            {"reset_mask": np.array([1, 0])},
            TypeError,
            "options['reset_mask']: expected (2,) booleans, got array([1, 0])",
        ),
        (
            {"reset_mask": True},
            TypeError,
            "options['reset_mask']: expected (2,) booleans, got True",
        ),
        (
            {"reset_mask": [True] * 3},
            ConfigurationError,
            "options['reset_mask']: expected shape (2,), got (3,)",
        ),
    ],
)
def test_vector_env_reset_options(options: Any, exc: type[Exception], message: str) -> None:
    venv = PathTrackingVectorEnv(2)
    with pytest.raises(exc, match="^" + re.escape(message) + "$"):
        venv.reset(seed=0, options=options)
    assert not venv._task.started.any()
    if "reset_mask" not in str(message):
        with pytest.raises(exc, match="^" + re.escape(message) + "$"):
            PathTrackingEnv().reset(seed=0, options=options)


BAD_ACTIONS = [
    (
        np.array([1 + 1j, 0, 0]),
        TypeError,
        "action: expected real numbers, got complex values (the imaginary part would be dropped)",
    ),
    (
        np.ma.masked_array([1.0, 0, 0], mask=[1, 0, 0]),
        TypeError,
        "action: expected a plain array of real numbers, got a masked array",
    ),
    ([True, False, True], TypeError, "action: expected numbers of shape (3,), got booleans"),
    (
        np.array([True, False, True]),
        TypeError,
        "action: expected numbers of shape (3,), got booleans",
    ),
    (["1", "2", "3"], TypeError, "action: expected numbers of shape (3,), got ['1', '2', '3']"),
    (
        [10**400, 0, 0],
        ConfigurationError,
        "action: a value is too large for a float (over 1.8e308)",
    ),
    ([None, 0, 0], ConfigurationError, "action[0] must be finite, got nan"),
    ([[1, 2], [3]], TypeError, "action: expected numbers of shape (3,), got [[1, 2], [3]]"),
]


@pytest.mark.parametrize(("action", "exc", "message"), BAD_ACTIONS)
def test_bad_actions_are_refused_with_usvcore_errors(
    action: Any, exc: type[Exception], message: str
) -> None:
    env = PathTrackingEnv()
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning either
        with pytest.raises(exc, match="^" + re.escape(message)):
            env.step(action)
    env.step(np.zeros(3))  # the episode goes on


def test_integer_and_float32_actions_are_taken() -> None:
    env = PathTrackingEnv()
    env.reset(seed=0)
    a = env.step(np.array([10, 0, 1]))[0]
    env.reset(seed=0)
    b = env.step([10.0, 0.0, 1.0])[0]
    env.reset(seed=0)
    c = env.step(np.array([10, 0, 1], dtype=np.float32))[0]
    assert np.array_equal(a, b) and np.array_equal(b, c)


def test_the_scalar_env_refuses_a_reset_before_touching_its_generator() -> None:
    env = PathTrackingEnv(trajectory="random")
    first = env.reset(seed=3)[0]
    with pytest.raises(ConfigurationError):
        env.reset(seed=-1)
    with pytest.raises(ConfigurationError):
        env.reset(seed=3, options={"initial_offset": (1, 1, -1)})
    second = env.reset()[0]
    again = PathTrackingEnv(trajectory="random")
    again.reset(seed=3)
    assert np.array_equal(again.reset()[0], second) and not np.array_equal(first, second)


def test_the_checks_are_fast() -> None:
    start = time.perf_counter()
    for _ in range(200):
        TaskOptions(trajectory="random", random_speed=(1e-6, 1e-6))
    assert time.perf_counter() - start < 1.0


def test_the_float32_limits_are_those_of_the_docs() -> None:
    assert str(np.float32(_options.FLOAT32_MAX)) == "3.4028235e+38"
    assert str(np.float32(_options.FLOAT32_TINY)) == "1.1754944e-38"
    f32 = np.finfo(np.float32).max
    w = _options.REWARD_WEIGHT_MAX
    assert np.isfinite(w[0] * 2 * float(f32) ** 2 + w[1] * np.pi**2 + 3 * w[2])
    assert usvcore.envs.TaskOptions is TaskOptions


STEPS = "over the 274877906944 a plant may take between resets"
CALL = "over the 100000000 a plant takes in one step"


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        (
            {"control_period": 1e300},
            f"control_period: 1e300 s is 1e303 sub-steps of dt = 0.001 s, {CALL}; use a shorter "
            "control_period or a larger dt",
        ),
        (
            {"dt": 1e-300},
            f"control_period: 0.1 s is 1e299 sub-steps of dt = 1e-300 s, {CALL}; use a shorter "
            "control_period or a larger dt",
        ),
        (
            {"control_period": 1e12, "dt": 1.0},
            f"control_period: 1000000000000 s is 1000000000000 sub-steps of dt = 1 s, {CALL}; "
            "use a shorter control_period or a larger dt",
        ),
        (
            # Within a plant's budget between resets, over what one step may take.
            {"control_period": 200.0, "dt": 1e-6},
            f"control_period: 200 s is 200000000 sub-steps of dt = 1e-6 s, {CALL}; "
            "use a shorter control_period or a larger dt",
        ),
        (
            {
                "trajectory": "random",
                "random_speed": (1e-6, 1e-6),
                "control_period": 20.0,
                "max_record_bytes": 2**40,
            },
            "dt: a 'random' path of 4 segments (up to 78.5 m each) at the low random_speed 1e-6 "
            f"m/s lasts up to 314159265.35897934 s, 314159265358 sub-steps of dt = 0.001 s, {STEPS}"
            "; use fewer random_segments, a larger low random_speed or a larger dt",
        ),
    ],
)
def test_episodes_a_plant_could_not_finish_are_refused(kw: dict[str, Any], message: str) -> None:
    """Such an episode would fail part-way (the core refuses the step that passes the plant's
    sub-step budget), and the whole batch step of a vector env with it."""
    for make in (PathTrackingEnv, lambda **k: PathTrackingVectorEnv(2, **k)):
        with pytest.raises(ConfigurationError, match="^" + re.escape(message) + "$"):
            make(**kw)


def test_the_plant_step_budget_is_the_cores() -> None:
    """MAX_PLANT_STEPS as the core words it: in the refusal of a step past it, or (with the
    step API's per-call bound) in the refusal of a dt whose steps would overflow it."""
    import usvcore

    messages = []
    for attempt in (
        lambda: usvcore.Plant("paper", "none", 1.0, seed=0)._core.substeps(1e12),
        lambda: usvcore.Plant("paper", "none", 1e300, seed=0),
    ):
        with pytest.raises(ConfigurationError) as info:
            attempt()
        messages.append(str(info.value))
    assert any(str(_options.MAX_PLANT_STEPS) in m for m in messages)
    assert _options.MAX_PLANT_STEPS == 2**38
    assert _options.MAX_CALL_STEPS == usvcore.plant.MAX_CALL_STEPS == 10**8


@pytest.mark.parametrize("mode", ["human", np.array(["rgb_array", "x"]), ["rgb_array"], 1])
def test_render_mode_is_refused_as_before_whatever_its_type(mode: Any) -> None:
    want = f"render_mode: expected None or 'rgb_array', got {mode!r}"
    with pytest.raises(ValueError, match="^" + re.escape(want) + "$"):
        PathTrackingEnv(render_mode=mode)
    with pytest.raises(ValueError, match="^" + re.escape(want) + "$"):
        PathTrackingVectorEnv(2, render_mode=mode)


def _log(lo: float, hi: float) -> Any:
    from hypothesis import strategies as st

    return st.floats(np.log10(lo), np.log10(hi)).map(lambda e: float(10.0**e))


def test_any_accepted_options_give_finite_observations_and_rewards() -> None:
    """Options drawn over their whole accepted ranges (log-uniform), actions up to 10**6 times
    the limits: every observation and reward is finite, terminated or not."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    limit = _log(1.2e-38, 3.4e38)
    weight = st.one_of(st.just(0.0), _log(1e-300, 1e230))

    @settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
    @given(
        trajectory=st.sampled_from(["SET1", "SET2", "random"]),
        disturbance=st.sampled_from(["paper", "none", "random"]),
        force_limits=st.tuples(limit, limit, limit),
        reward_weights=st.tuples(weight, weight, weight),
        initial_offset=st.tuples(*[st.one_of(st.just(0.0), _log(1e-300, 1e7))] * 3),
        speed=_log(1.0, 1e8),  # (slower ones: long references, tested above)
        substeps=st.sampled_from([1, 10, 100]),
        dt=_log(1e-2, 1.0),
        scale=_log(1e-3, 1e6),
        seed=st.integers(0, 2**32),
    )
    def run(
        trajectory: str,
        disturbance: str,
        force_limits: tuple[float, float, float],
        reward_weights: tuple[float, float, float],
        initial_offset: tuple[float, float, float],
        speed: float,
        substeps: int,
        dt: float,
        scale: float,
        seed: int,
    ) -> None:
        env = PathTrackingEnv(
            trajectory=trajectory,
            disturbance=disturbance,
            force_limits=force_limits,
            reward_weights=reward_weights,
            initial_offset=initial_offset,
            random_speed=(speed, speed),
            random_segments=1,
            dt=dt,
            control_period=substeps * dt,
        )
        obs, _ = env.reset(seed=seed)
        assert np.all(np.isfinite(obs))
        rng = np.random.default_rng(seed)
        lim = np.asarray(force_limits)
        for _ in range(5):
            obs, reward, term, trunc, info = env.step(rng.uniform(-scale, scale, 3) * lim)
            assert np.all(np.isfinite(obs)) and np.isfinite(reward), info
            if term or trunc:
                break

    run()


class _Interrupted(_NaNPlants):
    """Ctrl-C during the core's step (the step API's core checks for it between chunks)."""

    def __init__(self, core: Any) -> None:
        super().__init__(core, 0.0)

    def states(self) -> np.ndarray:
        return self._inner.states()

    def diverged(self) -> np.ndarray:
        return self._inner.diverged()

    def step(self, *args: Any) -> None:
        raise KeyboardInterrupt


def test_an_interrupted_step_ends_the_episodes_it_was_stepping() -> None:
    env = PathTrackingEnv()
    env.reset(seed=0)
    env.step(np.zeros(3))
    inner = env._task._core
    env._task._core = _Interrupted(inner)  # type: ignore[assignment]
    with pytest.raises(KeyboardInterrupt):
        env.step(np.zeros(3))
    env._task._core = inner
    with pytest.raises(
        usvcore.envs.EpisodeError,
        match="^"
        + re.escape(
            "step: the last step was interrupted (KeyboardInterrupt) part-way through its "
            "control period; call reset() before stepping again"
        )
        + "$",
    ):
        env.step(np.zeros(3))
    env.reset(seed=0)
    env.step(np.zeros(3))

    venv = PathTrackingVectorEnv(2)
    venv.reset(seed=0)
    inner = venv._task._core
    venv._task._core = _Interrupted(inner)  # type: ignore[assignment]
    with pytest.raises(KeyboardInterrupt):
        venv.step(np.zeros((2, 3)))
    venv._task._core = inner
    _, rewards, term, trunc, infos = venv.step(np.zeros((2, 3)))  # resets both
    assert list(rewards) == [0.0, 0.0] and not term.any() and not trunc.any()
    assert list(infos["t"]) == [0.0, 0.0]
    venv.step(np.zeros((2, 3)))


@pytest.mark.parametrize("trajectory", ["SET1", "SET2", "random"])
def test_the_largest_initial_offset_keeps_the_reset_state_within_the_bound(
    trajectory: str,
) -> None:
    """The step API's plants refuse a reset state beyond the divergence bound."""
    env = PathTrackingEnv(trajectory=trajectory, initial_offset=(1e7, 1e7, 1e7))
    for seed in range(20):
        state = env.reset(seed=seed)[1]["state"]
        assert np.all(np.abs(state) <= 1e8)

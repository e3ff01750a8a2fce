"""usvcore.Plant and usvcore.PlantBatch: the plant stepped from outside (issue 14)."""

from __future__ import annotations

import numpy as np
import pytest
import usvcore
from usvcore import ConfigurationError, Disturbance, OpenLoop, Plant, PlantBatch

try:
    from . import reference_loop as ref
except ImportError:  # tests/ on sys.path
    import reference_loop as ref  # type: ignore[no-redef]


def test_a_sequence_of_forces_equals_simulate_with_open_loop() -> None:
    # Without d(t), each held force is an OpenLoop run from where the last one ended.
    rng = np.random.default_rng(0)
    forces = rng.uniform(-40, 40, size=(6, 3))
    x = np.array([1.0, -2.0, 0.3, 0.5, 0.1, -0.05])
    p = Plant(disturbance="none", seed=0)
    p.reset(eta=x[:3], nu=x[3:])
    for tau in forces:
        res = usvcore.simulate(
            "SET1", OpenLoop(tau), disturbance="none", t_final=0.25, initial_state=x
        )
        got = p.step(tau, duration=0.25)
        x = np.concatenate([res.eta[-1], res.nu[-1]])
        np.testing.assert_allclose(got, x, rtol=0, atol=1e-12)
    assert p.t == pytest.approx(1.5, abs=1e-12)
    # The states move: the comparison above is not between constants.
    assert np.ptp(x) > 1.0


def test_pieces_of_one_force_equal_one_simulate_run_with_the_paper_disturbance() -> None:
    tau = np.array([25.0, -3.0, 4.0])
    x0 = np.array([0.0, 0.0, 0.2, 1.0, 0.0, 0.0])
    res = usvcore.simulate("SET1", OpenLoop(tau), t_final=1.0, initial_state=x0)
    p = Plant()
    p.reset(x0[:3], x0[3:])
    done = 0
    for n in (1, 99, 400, 500):
        state = p.step(tau, duration=n * 1e-3)
        done += n
        np.testing.assert_allclose(state[:3], res.eta[done], rtol=0, atol=1e-12)
        np.testing.assert_allclose(state[3:], res.nu[done], rtol=0, atol=1e-12)
        np.testing.assert_allclose(p.disturbance, res.disturbance[done], rtol=0, atol=1e-12)


def _rk4_numpy(x: np.ndarray, tau: np.ndarray, t: float, dt: float, n: int) -> np.ndarray:
    """Classic RK4 of (1)-(3) with the paper's matrices of tests/reference_loop.py."""
    m_inv = np.linalg.inv(ref.mass_matrix())
    d_mat = ref.damping()

    def f(t: float, x: np.ndarray) -> np.ndarray:
        nu = x[3:]
        nu_dot = m_inv @ (tau + ref.paper_disturbance(t) - ref.coriolis(nu) @ nu - d_mat @ nu)
        return np.concatenate([ref.rotation(x[2]) @ nu, nu_dot])

    for i in range(n):
        ti = t + i * dt
        k1 = f(ti, x)
        k2 = f(ti + dt / 2, x + dt / 2 * k1)
        k3 = f(ti + dt / 2, x + dt / 2 * k2)
        k4 = f(ti + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def test_stepping_matches_an_independent_numpy_rk4_of_the_model() -> None:
    rng = np.random.default_rng(1)
    x = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    p = Plant(dt=2e-3)
    p.reset(x[:3], x[3:], t=3.0)
    t = 3.0
    for _ in range(5):
        tau = rng.uniform(-50, 50, 3)
        x = _rk4_numpy(x, tau, t, 2e-3, 50)
        t += 0.1
        np.testing.assert_allclose(p.step(tau, 0.1), x, rtol=0, atol=1e-10)
    assert p.t == pytest.approx(3.5, abs=1e-12)
    np.testing.assert_allclose(p.disturbance, ref.paper_disturbance(3.5), atol=1e-12)


def test_the_default_duration_is_dt_and_the_state_is_a_copy() -> None:
    p = Plant(dt=5e-3)
    s0 = p.reset(nu=[1.0, 0.0, 0.0])
    s0[:] = 99.0
    eta = p.eta
    eta[:] = 99.0
    assert p.state.tolist() == [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]
    p.step([0.0, 0.0, 0.0])
    assert p.t == 5e-3
    np.testing.assert_allclose(
        p.disturbance, Disturbance.paper().evaluate(np.array([5e-3]))[0], atol=1e-12
    )
    assert p.state[0] > 0.0


@pytest.mark.parametrize(
    ("tau", "message"),
    [
        ([1.0, 2.0], r"tau: expected shape \(3,\) \[X, Y, N\], got \(2,\)"),
        (np.zeros((1, 3)), r"tau: expected shape \(3,\) \[X, Y, N\], got \(1, 3\)"),
        ([1.0, np.nan, 0.0], r"tau\[1\] must be finite, got nan"),
        ([1.0, 0.0, np.inf], r"tau\[2\] must be finite, got inf"),
    ],
)
def test_a_bad_force_is_named(tau: object, message: str) -> None:
    p = Plant()
    with pytest.raises(ConfigurationError, match=message):
        p.step(tau, 0.1)
    assert p.t == 0.0


@pytest.mark.parametrize(
    ("duration", "message"),
    [
        (0.0, "duration: must be > 0, got 0"),
        (-0.1, r"duration: must be > 0, got -0.1"),
        (0.0015, r"duration: must be a whole multiple of dt = 0.001, got 0.0015 \(1.5 dt\)"),
        (float("nan"), "duration: must be finite, got nan"),
    ],
)
def test_a_bad_duration_is_named(duration: float, message: str) -> None:
    with pytest.raises(ConfigurationError, match=message):
        Plant().step([0.0, 0.0, 0.0], duration)


def test_a_diverged_plant_must_be_reset() -> None:
    p = Plant(disturbance="none", divergence_bound=50.0)
    p.reset(nu=[1.0, 0.0, 0.0])
    p.step([1e4, 0.0, 0.0], duration=2.0)
    assert p.status == "diverged"
    assert "exceeded the divergence bound 5e1" in p.status_reason
    assert 0.0 < p.t < 2.0
    # The state kept is the first one past the bound, at t (finite: never NaN).
    assert np.all(np.isfinite(p.state)) and np.abs(p.state).max() > 50.0
    with pytest.raises(ConfigurationError, match=r"step: the plant diverged at t = .*reset it"):
        p.step([0.0, 0.0, 0.0], 0.1)
    p.reset()
    assert p.status == "ok"
    p.step([0.0, 0.0, 0.0], 0.1)


def test_seeds_reproduce_the_environment_and_none_draws_a_fresh_one() -> None:
    env = usvcore.Current(0.3, 0.5, speed_std=0.1, speed_time_constant=2.0)
    runs = []
    for seed in (7, 7, 8):
        p = Plant(environment=env, seed=seed)
        p.reset()
        runs.append(p.step([0.0, 0.0, 0.0], 5.0))
    assert runs[0].tolist() == runs[1].tolist()
    assert runs[0].tolist() != runs[2].tolist()
    # reset(seed=...) restarts the environment from a new seed.
    p = Plant(environment=env, seed=8)
    p.reset(seed=7)
    assert p.step([0.0, 0.0, 0.0], 5.0).tolist() == runs[0].tolist()
    assert Plant(seed=None).seed != Plant(seed=None).seed


def test_with_a_current_and_waves_stepping_equals_simulate_with_open_loop() -> None:
    # The environment stage (relative velocity, wave loads) is the same stage as simulate's.
    env = (usvcore.Current(0.4, 1.0), usvcore.Waves(0.05, 1.5))
    tau = np.array([20.0, 3.0, -1.0])
    x0 = np.array([0.0, 0.0, 0.3, 1.0, 0.0, 0.0])
    res = usvcore.simulate(
        "SET1", OpenLoop(tau), t_final=2.0, initial_state=x0, environment=env, seed=3
    )
    p = Plant(environment=env, seed=3)
    p.reset(x0[:3], x0[3:])
    for k in range(1, 5):
        state = p.step(tau, 0.5)
        np.testing.assert_allclose(state[:3], res.eta[500 * k], rtol=0, atol=1e-12)
        np.testing.assert_allclose(state[3:], res.nu[500 * k], rtol=0, atol=1e-12)
    # The environment moved the vessel: without it the states differ.
    calm = usvcore.simulate("SET1", OpenLoop(tau), t_final=2.0, initial_state=x0)
    assert np.abs(calm.eta[-1] - res.eta[-1]).max() > 1e-3


def test_force_limits_saturate_the_held_force() -> None:
    limits = usvcore.ForceLimits(max=[10.0, 10.0, 5.0])
    a = Plant(actuator=limits, disturbance="none")
    b = Plant(disturbance="none")
    a.reset(), b.reset()
    a.step([100.0, -100.0, 2.0], 0.5)
    b.step([10.0, -10.0, 2.0], 0.5)
    assert a.state.tolist() == b.state.tolist()
    assert a.applied.tolist() == [10.0, -10.0, 2.0]


def test_sampling_is_refused_by_the_core() -> None:
    with pytest.raises(ConfigurationError, match="sampling: a stepped plant"):
        usvcore._core.PlantCore(
            vessel=usvcore.Vessel.paper().to_dict(),
            disturbance_bias=[0.0, 0.0, 0.0],
            disturbance_terms=np.zeros((0, 5)),
            dt=1e-3,
            divergence_bound=1e8,
            extras={
                "sampling": {
                    "period": 0.01,
                    "delay": 0.0,
                    "noise_eta": [0, 0, 0],
                    "noise_nu": [0, 0, 0],
                }
            },
        )


# ------------------------------------------------------------------------------------------
# PlantBatch
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_a_batch_of_own_plants_equals_plants_one_by_one(threads: int) -> None:
    n = 5
    vessels = [usvcore.random_plant(usvcore.Vessel.paper(), i) for i in range(n)]
    dists = [Disturbance.paper() if i % 2 else Disturbance.constant([i, -i, 0.5]) for i in range(n)]
    rng = np.random.default_rng(2)
    eta0 = rng.uniform(-1, 1, (n, 3))
    taus = rng.uniform(-30, 30, (3, n, 3))
    batch = PlantBatch(n, vessel=vessels, disturbance=dists, threads=threads)
    batch.reset(eta=eta0, nu=[1.0, 0.0, 0.0])
    singles = [Plant(vessels[i], dists[i]) for i in range(n)]
    for i, s in enumerate(singles):
        s.reset(eta0[i], [1.0, 0.0, 0.0])
    for tau in taus:
        states = batch.step(tau, 1.0)
        want = np.array([s.step(tau[i], 1.0) for i, s in enumerate(singles)])
        assert states.tolist() == want.tolist()
    assert batch.t.tolist() == [3.0] * n
    np.testing.assert_allclose(batch.disturbance, [s.disturbance for s in singles], atol=0)
    # The vessels differ, so the equality above compares different trajectories.
    assert len({tuple(r) for r in batch.state.round(6)}) == n


def test_a_batch_resets_a_subset_and_names_bad_input() -> None:
    batch = PlantBatch(4, disturbance="none", seed=0)
    batch.reset(nu=[1.0, 0.0, 0.0])
    batch.step(np.full((4, 3), 5.0), 0.2)
    moved = batch.state
    batch.reset(indices=[1, 3], eta=[[1.0, 1.0, 0.0], [2.0, 2.0, 0.0]], t=[0.0, 4.0])
    s = batch.state
    assert s[0].tolist() == moved[0].tolist()
    assert s[1].tolist() == [1.0, 1.0, 0.0, 0.0, 0.0, 0.0]
    assert batch.t.tolist() == [0.2, 0.0, 0.2, 4.0]
    with pytest.raises(ConfigurationError, match=r"tau: expected shape \(4, 3\), got \(3, 3\)"):
        batch.step(np.zeros((3, 3)), 0.1)
    bad = np.zeros((4, 3))
    bad[2, 1] = np.nan
    with pytest.raises(ConfigurationError, match=r"tau\[2, 1\] must be finite, got NaN"):
        batch.step(bad, 0.1)
    with pytest.raises(ConfigurationError, match="duration: must be a whole multiple of dt"):
        batch.step(np.zeros((4, 3)), 0.0105)
    with pytest.raises(ConfigurationError, match=r"vessel: expected one per vessel \(4\), got 2"):
        PlantBatch(4, vessel=["paper", "paper"])
    # Nothing was stepped by the failed calls.
    assert batch.t.tolist() == [0.2, 0.0, 0.2, 4.0]


def test_a_diverged_vessel_of_a_batch_is_named_until_reset() -> None:
    batch = PlantBatch(3, disturbance="none", divergence_bound=50.0, threads=1)
    batch.reset()
    tau = np.zeros((3, 3))
    tau[1, 0] = 1e4
    batch.step(tau, 2.0)
    assert batch.diverged.tolist() == [False, True, False]
    assert batch.t[0] == pytest.approx(2.0) and batch.t[1] < 2.0
    with pytest.raises(ConfigurationError, match=r"plants\[1\]: diverged at t = "):
        batch.step(np.zeros((3, 3)), 0.1)
    batch.reset(indices=[1])
    batch.step(np.zeros((3, 3)), 0.1)
    assert batch.diverged.tolist() == [False, False, False]

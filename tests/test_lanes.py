"""Runs stepped several at once in SIMD lanes (``simulate_batch(lanes=True)``, the default) give
the bits of the same runs simulated alone."""

from __future__ import annotations

import numpy as np
import pytest
import usvcore

FIELDS = ("t", "eta", "nu", "eta_d", "error", "tau", "disturbance_estimate")


def _mixed() -> list[usvcore.Scenario]:
    """A batch of runs that differ in every setting lanes carry per run, with runs lanes do not
    step mixed in (C2, an actuator, the printed form), a heading error past pi and a run that
    diverges."""
    rng = np.random.default_rng(5)
    base = usvcore.Scenario("SET1", "dobsmc", t_final=6.0, dt=2e-3)
    start = np.array(usvcore.get_trajectory("SET1").eta0)
    out = []
    for i in range(13):
        c = usvcore.DobSmc(
            k=rng.uniform(6.0, 14.0, 3),
            epsilon=rng.uniform(60.0, 140.0, 3),
            delta=float(rng.uniform(0.05, 0.2)),
            h=np.diag(rng.uniform(0.1, 0.2, 3)),
            model=usvcore.Vessel.cybership2() if i == 3 else None,
        )
        eta0 = start + rng.uniform(-0.5, 0.5, 3)
        if i == 2:
            eta0[2] += 3.5  # the heading error is wrapped lane by lane
        s = base.replace(
            controller=c,
            initial_state=np.concatenate([eta0, [0.3, 0.0, 0.0]]),
            vessel="cybership2" if i % 4 == 1 else "paper",
            record_every=1 + i % 3,
        )
        if i == 5:
            s = s.replace(trajectory="SET2")
        if i == 7:
            s = s.replace(controller="pid")
        if i == 8:
            s = s.replace(actuator=usvcore.ForceLimits(max=[40.0, 40.0, 30.0]))
        if i == 9:
            s = s.replace(controller=usvcore.DobSmc(form="printed"))
        if i == 11:
            s = s.replace(divergence_bound=40.0, t_final=20.0)  # SET1 passes y = 40 m
        out.append(s)
    return out


def test_a_mixed_batch_in_lanes_is_each_run_alone_bit_for_bit() -> None:
    scenarios = _mixed()
    lanes = usvcore.simulate_batch(scenarios, metrics_only=False, threads=2)
    apart = usvcore.simulate_batch(scenarios, metrics_only=False, lanes=False, threads=1)
    assert lanes.status.tolist() == apart.status.tolist()
    # Run 11 passes its bound; run 3 (a CyberShip II model in the law on the paper vessel)
    # diverges too: two lanes stop early, in different groups' chunks.
    assert np.flatnonzero(lanes.status == "diverged").tolist() == [3, 11]
    for name in ("miac", "peak_error", "control_effort", "observer_error", "steps"):
        a, b = np.asarray(getattr(lanes, name)), np.asarray(getattr(apart, name))
        assert np.array_equal(a, b, equal_nan=True), name
    for i, (s, r) in enumerate(zip(scenarios, lanes.results, strict=True)):
        alone = s.run()
        for f in FIELDS:
            a, b = getattr(r, f), getattr(alone, f)
            if a is None:
                assert b is None, (i, f)
                continue
            assert np.array_equal(np.asarray(a), np.asarray(b)), (i, f)
        assert r.status == alone.status and r.status_reason == alone.status_reason, i
    # The runs differ, so the equalities compare different runs.
    assert len({tuple(m) for m in lanes.miac.round(12)}) == len(scenarios)


def test_lanes_must_be_a_bool() -> None:
    s = usvcore.Scenario("SET1", "dobsmc", t_final=0.1)
    with pytest.raises(TypeError, match=r"^lanes: expected True or False, got int$"):
        usvcore.simulate_batch([s], lanes=1)  # type: ignore[arg-type]


def _plants(actuator: object) -> usvcore.PlantBatch:
    """Nine plants that differ in what a lane carries (vessel, disturbance, reset time, start),
    the same actuator for all."""
    vessels = ["paper", "cybership2", usvcore.Vessel.paper().replace(m=30.0)] * 3
    dists = ["paper", "none", "paper"] * 3
    b = usvcore.PlantBatch(9, vessels, dists, actuator=actuator, seed=4, threads=2)
    rng = np.random.default_rng(9)
    b.reset(rng.uniform(-1.0, 1.0, (9, 3)), rng.uniform(-0.2, 0.4, (9, 3)), t=0.01 * np.arange(9))
    return b


@pytest.mark.parametrize(
    "actuator",
    [None, usvcore.ForceLimits(max=[20.0, 20.0, 5.0])],
    ids=["no actuator", "force limits"],
)
def test_plants_in_lanes_are_each_plant_alone_bit_for_bit(actuator: object) -> None:
    lanes, alone = _plants(actuator), _plants(actuator)
    rng = np.random.default_rng(2)
    for n in (1, 7, usvcore.plant.CHUNK_STEPS + 3, 40):  # sub-steps per call
        tau = rng.uniform(-30.0, 30.0, (9, 3))
        lanes._core.step(tau, n, 2)
        alone._core.step(tau, n, 1, lanes=False)
        assert np.array_equal(lanes.state.view(np.uint64), alone.state.view(np.uint64)), n
        assert np.array_equal(lanes.t, alone.t), n
    assert not np.array_equal(lanes.state[0], lanes.state[1])  # the plants differ


def test_the_vector_env_in_lanes_gives_what_it_gives_alone() -> None:
    gym = pytest.importorskip("gymnasium")
    import usvcore.envs  # noqa: F401  (registers the envs)

    out = []
    for alone in (False, True):
        env = gym.make_vec(
            "usvcore/PathTracking-v0", num_envs=8, vectorization_mode="vector_entry_point"
        )
        env.unwrapped._task.lanes = not alone  # type: ignore[attr-defined]
        obs, _ = env.reset(seed=3)
        rows = [obs]
        rng = np.random.default_rng(1)
        for _ in range(30):
            obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, (8, 3)))
            rows += [obs, reward, terminated, truncated]
        env.close()
        out.append(rows)
    for a, b in zip(*out, strict=True):
        assert np.array_equal(np.asarray(a), np.asarray(b))

"""Sampled-data control: convergence to continuous time, the zero-order hold, noise and delay."""

from __future__ import annotations

import numpy as np
import pytest
import usvcore
from usvcore import ConfigurationError, SampledControl

DT = 2.5e-4


def _deviation(res, base) -> float:
    """Sum over x, y, psi of the relative MIAC deviation from the continuous-time run."""
    return sum(abs(res.miac()[k] - base.miac()[k]) / base.miac()[k] for k in base.miac())


@pytest.mark.parametrize(
    ("controller", "periods"),
    [
        ("dobsmc", [0.002, 0.001, 0.0005, 0.00025]),
        ("pid", [0.008, 0.004, 0.002, 0.001, 0.0005, 0.00025]),
    ],
)
def test_sampled_miac_converges_to_continuous_as_period_shrinks(
    controller: str, periods: list[float]
) -> None:
    """First-order convergence (Euler observer, zero-order hold): the log-log slope of the MIAC
    deviation against T_c is about 1. Single points scatter (the SET1 corners fall at different
    phases of a control period for different T_c), so the slope is a least-squares fit."""
    base = usvcore.simulate("SET1", controller, dt=DT)
    devs = [
        _deviation(usvcore.simulate("SET1", controller, dt=DT, sampling=tc), base) for tc in periods
    ]
    slope = np.polyfit(np.log(periods), np.log(devs), 1)[0]
    assert 0.7 < slope < 1.6, (devs, slope)
    assert devs[-1] < devs[0] / 4 and devs[-1] < 0.01, devs


def test_dobsmc_boundary_layer_limit_on_the_period() -> None:
    """In the boundary layer M s-dot = -(eps / Delta) s (35): its forward-Euler/hold version is
    stable for T_c < 2 Delta / (eps lambda_max(M^-1)) = 3.64 ms with the paper's M, eps, Delta.
    Below it the sampled MIAC stays close to continuous time; above it psi chatters."""
    m = usvcore.Vessel.paper().mass_matrix()
    limit = 2 * 0.1 / (100.0 * np.max(np.abs(np.linalg.eigvals(np.linalg.inv(m)))))
    assert 3.6e-3 < limit < 3.7e-3
    base = usvcore.simulate("SET1", "dobsmc").miac()["psi"]
    below = usvcore.simulate("SET1", "dobsmc", sampling=0.003).miac()["psi"]
    above = usvcore.simulate("SET1", "dobsmc", sampling=0.004).miac()["psi"]
    assert abs(below / base - 1) < 0.1
    assert above / base > 10
    # A wider boundary layer moves the limit: Delta = 1 is smooth at 4 ms.
    wide = usvcore.DobSmc(delta=1.0)
    b1 = usvcore.simulate("SET1", wide).miac()["psi"]
    s1 = usvcore.simulate("SET1", wide, sampling=0.004).miac()["psi"]
    assert abs(s1 / b1 - 1) < 0.1


def test_hold_keeps_the_force_constant_between_samples() -> None:
    res = usvcore.simulate("SET2", "dobsmc", t_final=1.0, sampling=0.01)
    # dt = 1 ms: 10 steps per period; samples k..k+9 of a period are equal.
    tau = res.tau[:-1].reshape(-1, 10, 3)
    assert np.all(tau == tau[:, :1, :])
    assert np.any(np.diff(tau[:, 0, :], axis=0) != 0)
    assert res.actuator_updates == 100


def test_noise_is_seeded_and_has_the_requested_size() -> None:
    smp = SampledControl(0.01, noise_eta=[0.05, 0.05, 0.01], noise_nu=0.02)
    a = usvcore.simulate("SET1", "pid", t_final=5.0, sampling=smp, seed=11)
    b = usvcore.simulate("SET1", "pid", t_final=5.0, sampling=smp, seed=11)
    c = usvcore.simulate("SET1", "pid", t_final=5.0, sampling=smp, seed=12)
    np.testing.assert_array_equal(a.eta, b.eta)
    np.testing.assert_array_equal(a.tau, b.tau)
    assert not np.array_equal(a.eta, c.eta)
    # PID (42) is linear in the measurement: the noise part of tau is R^T (-Kp n_eta - Kd R n_nu)
    # to first order, so the command's sample-to-sample jitter reflects the noise level.
    quiet = usvcore.simulate("SET1", "pid", t_final=5.0, sampling=0.01)
    jitter = np.std(a.tau[::10] - quiet.tau[::10], axis=0)
    # Kp sigma_eta = 100 * 0.05 = 5 N and Kd sigma_nu = 100 * 0.02 = 2 N in surge and sway.
    expect = np.hypot(100 * 0.05, 100 * 0.02)
    assert 0.6 * expect < jitter[0] < 1.6 * expect, jitter


def test_delay_shifts_the_measurement() -> None:
    """With a delay of one period the controller sees the initial state at t = 0 and again at
    t = T_c: its first command equals the undelayed one, its second does not."""
    delayed = usvcore.simulate(
        "SET1", "pid", t_final=0.05, sampling=SampledControl(0.01, delay=0.01)
    )
    no_delay = usvcore.simulate("SET1", "pid", t_final=0.05, sampling=0.01)
    np.testing.assert_array_equal(delayed.tau_command[0], no_delay.tau_command[0])
    assert not np.array_equal(delayed.tau_command[10], no_delay.tau_command[10])
    # Longer delays degrade tracking.
    m0 = sum(usvcore.simulate("SET1", "dobsmc", sampling=0.002).miac().values())
    m1 = sum(
        usvcore.simulate("SET1", "dobsmc", sampling=SampledControl(0.002, delay=0.004))
        .miac()
        .values()
    )
    assert m1 > m0


@pytest.mark.parametrize(
    ("kwargs", "exc", "pattern"),
    [
        (
            {"sampling": 0.0025},
            ConfigurationError,
            r"^sampling\.period: must be a whole multiple of dt = 0\.001",
        ),
        ({"sampling": 0.0005}, ConfigurationError, r"^sampling\.period: must be >= dt = 0\.001"),
        (
            {"sampling": SampledControl(0.01, delay=0.015)},
            ConfigurationError,
            r"^sampling\.delay: must be a whole multiple",
        ),
        ({"sampling": "fast"}, TypeError, r"^sampling: expected None, a period"),
        (
            {"seed": -1},
            ConfigurationError,
            r"^seed: must be an integer >= 0 \(and < 2\*\*64\), got -1$",
        ),
    ],
)
def test_bad_sampling(kwargs, exc, pattern) -> None:
    with pytest.raises(exc, match=pattern):
        usvcore.simulate("SET1", "pid", t_final=0.1, **kwargs)


@pytest.mark.parametrize(
    ("make", "pattern"),
    [
        (lambda: SampledControl(0.0), r"^sampling\.period must be > 0, got 0$"),
        (lambda: SampledControl(0.01, delay=-0.01), r"^sampling\.delay: must be >= 0"),
        (
            lambda: SampledControl(0.01, noise_eta=[0.1, -0.1, 0]),
            r"^sampling\.noise_eta\[1\]: must be finite and >= 0, got -0\.1$",
        ),
    ],
)
def test_bad_sampled_control(make, pattern) -> None:
    with pytest.raises(ConfigurationError, match=pattern):
        make()


def test_scenarios_and_result_files_carry_the_optional_stages(tmp_path) -> None:
    """A scenario with every optional stage round-trips through TOML bit for bit, and a saved
    result loads with its stage records and reruns to the identical result."""
    import math

    env = usvcore.Environment(
        current=usvcore.Current(0.1, 1.0, speed_std=0.01),
        wind=usvcore.Wind(
            2.0,
            gust_std=0.3,
            coefficients=usvcore.WindCoefficients.table(
                np.linspace(-math.pi, math.pi, 5), [0, 1, 0, 1, 0], [0] * 5, [0] * 5
            ),
        ),
        waves=usvcore.Waves(0.03, 1.1, omega_range=(3, 15), hull=usvcore.Hull(draft=0.05)),
    )
    sc = usvcore.Scenario(
        "SET1",
        "dobsmc",
        t_final=1.0,
        actuator=usvcore.ForceLimits(max=[50, 50, 30], rate=[1000, 1000, np.inf]),
        sampling=SampledControl(0.002, delay=0.004, noise_eta=0.01),
        environment=env,
        seed=2**63 + 5,
    )
    back = usvcore.Scenario.from_toml(sc.to_toml())
    assert back == sc and back.seed == 2**63 + 5
    a, b = sc.run(), back.run()
    np.testing.assert_array_equal(a.eta, b.eta)
    jet = usvcore.Scenario(
        "SET2",
        "pid",
        t_final=1.0,
        sampling=0.01,
        actuator=usvcore.WaterJet(thrust_max=40, thrust_rate=200),
    )
    res = jet.run()
    res.save(tmp_path / "r.npz")
    loaded = usvcore.load_result(tmp_path / "r.npz")
    np.testing.assert_array_equal(loaded.waterjet, res.waterjet)
    np.testing.assert_array_equal(loaded.tau_command, res.tau_command)
    assert loaded.limited_updates == res.limited_updates and loaded.actuator == res.actuator
    np.testing.assert_array_equal(usvcore.Scenario.of(loaded.spec).run().tau, res.tau)
    with pytest.raises(ConfigurationError, match=r"actuator\.maximum: unknown key"):
        usvcore.Scenario.from_toml(jet.to_toml().replace("thrust_rate", "maximum"))
    with pytest.raises(ConfigurationError, match=r"sampling\.period: missing key"):
        usvcore.Scenario.from_toml(jet.to_toml().replace("period = 0.01", ""))


def test_batches_of_stage_scenarios_equal_serial_runs_bit_for_bit() -> None:
    base = usvcore.Scenario(
        "SET1",
        "dobsmc",
        t_final=3.0,
        actuator=usvcore.ForceLimits(max=[60, 60, 40]),
        sampling=SampledControl(0.002, noise_eta=0.01, noise_nu=0.01),
        environment=(usvcore.Current(0.1, 1.0), usvcore.Waves(0.03, 1.2, 2.0)),
    )
    runs = [base.replace(seed=s) for s in (1, 2)] + [
        base.replace(controller="pid", seed=3),
        base.replace(sampling=None, actuator=usvcore.ForceLimits(max=[60, 60, 40])),
    ]
    batch = usvcore.simulate_batch(runs, threads=2, metrics_only=False)
    for i, sc in enumerate(runs):
        one = sc.run()
        got = batch.results[i]
        for name in ("eta", "tau", "tau_command", "environment_load", "wave_elevation"):
            np.testing.assert_array_equal(getattr(got, name), getattr(one, name))
        np.testing.assert_array_equal(batch.miac[i], list(one.miac().values()))
        np.testing.assert_array_equal(batch.control_effort[i], list(one.control_effort().values()))
        assert batch.limited_fraction[i] == one.limited_fraction
    assert batch.limited_fraction[0] > 0
    metrics = usvcore.simulate_batch(runs, threads=1)
    np.testing.assert_array_equal(metrics.miac, batch.miac)
    np.testing.assert_array_equal(metrics.limited_fraction, batch.limited_fraction)

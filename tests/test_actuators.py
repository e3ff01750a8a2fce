"""Actuator limits and the water-jet allocation (usvcore.ForceLimits, usvcore.WaterJet).

The property tests drive ``simulate`` with random limits, control periods, noise and delays and
check every recorded actuator output against its limits and rates.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import usvcore
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from usvcore import ConfigurationError, ForceLimits, SampledControl, WaterJet

T_FINAL = 3.0

limit = st.floats(5.0, 120.0)
rate = st.one_of(st.just(math.inf), st.floats(20.0, 3000.0))
period = st.sampled_from([0.001, 0.002, 0.005, 0.01])


def _rounding(x: np.ndarray) -> np.ndarray:
    """Allowance for floating-point rounding in ``prev + rate * T_c``."""
    return 1e-12 * np.maximum(1.0, np.abs(x))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    max_=st.tuples(limit, limit, limit),
    rate_=st.tuples(rate, rate, rate),
    tc=period,
    delay=st.integers(0, 2),
    noise=st.floats(0.0, 0.05),
    controller=st.sampled_from(["dobsmc", "pid"]),
    trajectory=st.sampled_from(["SET1", "SET2"]),
    seed=st.integers(0, 2**64 - 1),
)
def test_recorded_forces_never_exceed_limits_or_rates(
    max_, rate_, tc, delay, noise, controller, trajectory, seed
) -> None:
    act = ForceLimits(max=max_, rate=rate_)
    smp = SampledControl(tc, delay=delay * tc, noise_eta=noise, noise_nu=noise)
    res = usvcore.simulate(
        trajectory, controller, t_final=T_FINAL, actuator=act, sampling=smp, seed=seed
    )
    tau = res.tau
    assert np.all(np.abs(tau) <= np.asarray(max_)), "a force exceeds its magnitude limit"
    step = np.abs(np.diff(tau, axis=0))
    allowed = np.asarray(rate_) * tc + _rounding(tau[:-1])
    assert np.all(step <= allowed), (
        f"a force changes faster than its rate: {np.max(step - allowed)}"
    )
    # The command is recorded beside the delivered force, and the residual is their difference.
    np.testing.assert_array_equal(res.allocation_residual, res.tau_command - tau)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    thrust_max=st.floats(10.0, 150.0),
    thrust_min=st.sampled_from([0.0, -20.0]),
    delta_max=st.floats(0.05, math.pi / 2),
    thrust_rate=rate,
    delta_rate=st.one_of(st.just(math.inf), st.floats(0.2, 20.0)),
    tc=period,
    controller=st.sampled_from(["dobsmc", "pid"]),
    seed=st.integers(0, 1000),
)
def test_waterjet_outputs_never_exceed_limits_or_rates(
    thrust_max, thrust_min, delta_max, thrust_rate, delta_rate, tc, controller, seed
) -> None:
    jet = WaterJet(
        thrust_max=thrust_max,
        thrust_min=thrust_min,
        delta_max=delta_max,
        thrust_rate=thrust_rate,
        delta_rate=delta_rate,
    )
    res = usvcore.simulate(
        "SET1",
        controller,
        t_final=T_FINAL,
        actuator=jet,
        sampling=SampledControl(tc, noise_nu=0.01),
        seed=seed,
    )
    thrust, delta = res.waterjet[:, 0], res.waterjet[:, 1]
    assert np.all((thrust >= thrust_min) & (thrust <= thrust_max))
    assert np.all(np.abs(delta) <= delta_max)
    assert np.all(np.abs(np.diff(thrust)) <= thrust_rate * tc + _rounding(thrust[:-1]))
    assert np.all(np.abs(np.diff(delta)) <= delta_rate * tc + _rounding(delta[:-1]))
    # The delivered tau is exactly (7) of the recorded (T, delta).
    x_d = res.vessel.x_delta
    tau7 = np.stack(
        [thrust * np.cos(delta), -thrust * np.sin(delta), x_d * thrust * np.sin(delta)], axis=1
    )
    np.testing.assert_allclose(res.tau, tau7, rtol=0, atol=1e-12 * max(1.0, thrust_max))


@settings(max_examples=20, deadline=None)
@given(max_=st.tuples(limit, limit, limit), controller=st.sampled_from(["dobsmc", "pid"]))
def test_continuous_time_magnitude_limits(max_, controller) -> None:
    res = usvcore.simulate("SET2", controller, t_final=T_FINAL, actuator=ForceLimits(max=max_))
    assert np.all(np.abs(res.tau) <= np.asarray(max_))
    assert res.sampling is None


def test_waterjet_least_squares_residual_against_numpy() -> None:
    """Unconstrained allocation of a fixed command equals the closed-form weighted LS solution."""
    x_d = usvcore.Vessel.paper().x_delta
    w = np.array([1.0, 2.0, 0.5])
    # C3's command at t = 0, started off the reference, against an independent solution.
    jet = WaterJet(thrust_max=1e6, thrust_min=-1e6, delta_max=math.pi / 2, weights=w)
    res = usvcore.simulate(
        "SET1", "dobsmc", t_final=0.01, actuator=jet, initial_state=[31, 1, 1.4, 3, 0, 0]
    )
    cmd, tau = res.tau_command[0], res.tau[0]
    # Minimise sum w (A f - cmd)^2 over f = (T cos d, T sin d): A = [[1, 0], [0, -1], [0, x_d]].
    a = np.array([[1.0, 0.0], [0.0, -1.0], [0.0, x_d]])
    f = np.linalg.lstsq(np.sqrt(w)[:, None] * a, np.sqrt(w) * cmd, rcond=None)[0]
    np.testing.assert_allclose(tau, a @ f, rtol=1e-10, atol=1e-10)
    assert np.linalg.norm(res.allocation_residual[0]) > 1.0  # C3's first command is not realisable


def test_limits_slow_the_response_and_are_reported() -> None:
    ctrl = usvcore.DobSmc(delta=0.3)
    free = usvcore.simulate("SET1", ctrl, sampling=0.002)
    tight = usvcore.simulate(
        "SET1", ctrl, sampling=0.002, actuator=ForceLimits(max=[60, 60, 40], rate=[1000, 1000, 500])
    )
    assert tight.limited_updates > 0 and tight.actuator_updates == free.actuator_updates
    assert 0 < tight.limited_fraction < 0.5
    assert sum(tight.miac().values()) > sum(free.miac().values())


def test_rate_limits_need_sampled_data_control() -> None:
    with pytest.raises(
        ConfigurationError, match=r"^actuator\.rate: rate limits need sampled-data control"
    ):
        usvcore.simulate("SET1", "dobsmc", t_final=1.0, actuator=ForceLimits(max=50, rate=100))


@pytest.mark.parametrize(
    ("make", "exc", "pattern"),
    [
        (
            lambda: ForceLimits(max=[1, 0, 1]),
            ConfigurationError,
            r"^actuator\.max\[1\] must be > 0, got 0$",
        ),
        (
            lambda: ForceLimits(max=[1, 2]),
            ConfigurationError,
            r"^actuator\.max: expected a scalar or 3 values",
        ),
        (lambda: ForceLimits(max=float("nan")), ConfigurationError, r"^actuator\.max"),
        (lambda: ForceLimits(max="big"), TypeError, r"^actuator\.max: expected a scalar or 3"),
        (
            lambda: WaterJet(thrust_max=10, thrust_min=20),
            ConfigurationError,
            r"^actuator\.thrust_max: must be > thrust_min",
        ),
        (
            lambda: WaterJet(thrust_max=10, delta_max=2.0),
            ConfigurationError,
            r"^actuator\.delta_max: must be <= pi/2",
        ),
        (
            lambda: WaterJet(thrust_max=10, thrust_rate=-1),
            ConfigurationError,
            r"^actuator\.thrust_rate must be > 0, got -1$",
        ),
        (
            lambda: usvcore.simulate("SET1", "pid", t_final=0.1, actuator="jet"),
            TypeError,
            r"^actuator: expected",
        ),
    ],
)
def test_bad_actuators(make, exc, pattern) -> None:
    with pytest.raises(exc, match=pattern):
        make()


OVERFLOW = (
    "x_delta: x_delta T in the water-jet's yaw moment x_delta T sin(delta) of (7) overflows a "
    "float (x_delta = {x}, thrust = {t}, delta = {d})"
)


@pytest.mark.parametrize(
    ("thrust", "delta", "x_delta", "shown"),
    [
        (1e308, 1.0, 1e308, ("1e308", "1e308", "1")),
        (-1e308, -1.0, 1e308, ("1e308", "-1e308", "-1")),
        (1e308, 0.0, 1e308, ("1e308", "1e308", "0")),  # inf * 0 would be NaN
        (1e200, 0.5, 1e200, ("1e200", "1e200", "0.5")),
    ],
)
@pytest.mark.parametrize("fn", [usvcore.waterjet_tau, usvcore._core.waterjet_tau])
def test_waterjet_tau_refuses_a_force_it_cannot_represent(fn, thrust, delta, x_delta, shown):
    x, t, d = shown
    with pytest.raises(ConfigurationError, match=f"^{re.escape(OVERFLOW.format(x=x, t=t, d=d))}$"):
        fn(thrust, delta, x_delta)


def test_waterjet_tau_at_the_largest_representable_values() -> None:
    tau = usvcore.waterjet_tau(1e308, 1.0, 1.0)
    assert np.isfinite(tau).all()
    np.testing.assert_array_equal(
        tau, [1e308 * math.cos(1.0), -1e308 * math.sin(1.0)] + [1.0 * 1e308 * math.sin(1.0)]
    )


TOO_LARGE = (
    "expected a number a float can hold (at most 1.8e308 in magnitude; inf for no limit), got"
)


@pytest.mark.parametrize(
    ("make", "exc", "message"),
    [
        (
            lambda: ForceLimits(max=10**400),
            ConfigurationError,
            f"actuator.max: {TOO_LARGE} {str(10**400)[:77]}...",
        ),
        (
            lambda: ForceLimits(max=[1.0, 2.0, 10**400]),
            ConfigurationError,
            f"actuator.max[2]: {TOO_LARGE} {str(10**400)[:77]}...",
        ),
        (
            lambda: ForceLimits(max=np.longdouble("1e400")),
            ConfigurationError,
            f"actuator.max: {TOO_LARGE} np.longdouble('1e+400')",
        ),
        (
            lambda: ForceLimits(max=1.0, rate=10**400),
            ConfigurationError,
            f"actuator.rate: {TOO_LARGE} {str(10**400)[:77]}...",
        ),
        (
            lambda: ForceLimits(max=True),
            TypeError,
            "actuator.max: expected a scalar or 3 values, got True",
        ),
        (
            lambda: ForceLimits(max=[True, 1.0, 1.0]),
            TypeError,
            "actuator.max[0]: expected a float, got True",
        ),
        (
            lambda: ForceLimits(max=np.array([True, False, True])),
            TypeError,
            "actuator.max[0]: expected a float, got True",
        ),
        (
            lambda: WaterJet(thrust_max=1.0, thrust_rate=10**400),
            ConfigurationError,
            f"actuator.thrust_rate: {TOO_LARGE} {str(10**400)[:77]}...",
        ),
        (
            lambda: WaterJet(thrust_max=1.0, delta_rate=np.longdouble("1e400")),
            ConfigurationError,
            f"actuator.delta_rate: {TOO_LARGE} np.longdouble('1e+400')",
        ),
    ],
)
def test_limits_beyond_a_float_are_refused_not_taken_as_none(make, exc, message) -> None:
    with pytest.raises(exc, match=f"^{re.escape(message)}$"):
        make()


@pytest.mark.parametrize(
    ("actuator", "vessel", "name"),
    [
        (WaterJet(thrust_max=1e308, x_delta=1e308), "paper", "actuator.x_delta"),
        (WaterJet(thrust_max=1.0, thrust_min=-1e308, x_delta=1e308), "paper", "actuator.x_delta"),
        (
            WaterJet(thrust_max=1e308),
            usvcore.Vessel.paper().replace(x_delta=1e308),
            "vessel.x_delta",
        ),
    ],
)
def test_a_waterjet_whose_yaw_moment_overflows_is_refused_before_the_run(actuator, vessel, name):
    message = (
        f"{name}: the water-jet's largest yaw moment x_delta |T| = 1e+308 m * 1e+308 N overflows "
        "a float; use limits and a nozzle distance it can hold"
    )
    with pytest.raises(ConfigurationError, match=f"^{re.escape(message)}$"):
        usvcore.simulate("SET1", "pid", t_final=0.1, actuator=actuator, vessel=vessel)
    scenario = usvcore.Scenario("SET1", "pid", t_final=0.1, actuator=actuator, vessel=vessel)
    batch = usvcore.simulate_batch([scenario])
    assert batch.messages == (f"scenarios[0]: {message}",)

"""The water-jet's exact two-DOF inverse of (7) (``allocation="surge_yaw"``) and its first-order
lag (``time_constant``), through ``usvcore.simulate``, against numpy written from (7) and from
the lag's exact discretisation."""

from __future__ import annotations

import math

import numpy as np
import pytest
import usvcore
from usvcore import ConfigurationError, SampledControl, WaterJet

TC = 0.01  # control period (s), ten plant steps of the default dt = 0.001 s


def _inverse(cmd: np.ndarray, x_d: float) -> tuple[np.ndarray, np.ndarray]:
    """(T, delta) of (7) for the commands' surge and yaw, forward for X >= 0 and reversed
    (T < 0) otherwise: the unconstrained solution within |delta| <= pi/2."""
    fx, fs = cmd[:, 0], cmd[:, 2] / x_d
    forward = fx >= 0
    thrust = np.where(forward, 1.0, -1.0) * np.hypot(fx, fs)
    delta = np.where(forward, np.arctan2(fs, fx), np.arctan2(-fs, -fx))
    return thrust, delta


def _free_jet(**kw: float | str) -> WaterJet:
    return WaterJet(
        thrust_max=1e6, thrust_min=-1e6, delta_max=math.pi / 2, allocation="surge_yaw", **kw
    )


def test_surge_yaw_delivers_the_commanded_surge_and_yaw() -> None:
    res = usvcore.simulate("SET1", "dobsmc", t_final=2.0, actuator=_free_jet())
    x_d = res.vessel.x_delta
    cmd, tau = res.tau_command, res.tau
    scale = 1e-12 * np.maximum(1.0, np.abs(cmd))
    assert np.all(np.abs(tau[:, 0] - cmd[:, 0]) <= scale[:, 0])
    assert np.all(np.abs(tau[:, 2] - cmd[:, 2]) <= scale[:, 2])
    # The sway force the jet makes, not the one commanded.
    np.testing.assert_allclose(tau[:, 1], -tau[:, 2] / x_d, rtol=1e-12, atol=1e-12)
    assert np.max(np.abs(tau[:, 1] - cmd[:, 1])) > 1.0
    thrust, delta = _inverse(cmd, x_d)
    np.testing.assert_allclose(res.waterjet[:, 0], thrust, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(res.waterjet[:, 1], delta, rtol=0, atol=1e-12)


def test_lag_is_the_exact_discretisation_at_control_instants() -> None:
    tau_t = 0.05
    res = usvcore.simulate(
        "SET1",
        "dobsmc",
        t_final=2.0,
        actuator=_free_jet(time_constant=tau_t),
        sampling=SampledControl(TC),
    )
    every = round(TC / 0.001)
    cmd = res.tau_command[::every]
    jet = res.waterjet[::every]
    t_cmd, d_cmd = _inverse(cmd, res.vessel.x_delta)
    alpha = 1.0 - math.exp(-TC / tau_t)
    t_prev = d_prev = 0.0  # the jet's initial state
    # The sample at t_final holds the last update's command and output (there is no update at
    # t_final): left out.
    for k in range(len(cmd) - 1):
        t_prev += alpha * (t_cmd[k] - t_prev)
        d_prev += alpha * (d_cmd[k] - d_prev)
        assert jet[k, 0] == pytest.approx(t_prev, rel=1e-10, abs=1e-10)
        assert jet[k, 1] == pytest.approx(d_prev, rel=1e-10, abs=1e-10)
    # Held between control instants.
    np.testing.assert_array_equal(res.waterjet[1:every], np.repeat(jet[:1], every - 1, axis=0))


def test_defaults_and_bad_values() -> None:
    jet = WaterJet(thrust_max=10.0)
    assert (jet.allocation, jet.time_constant) == ("least_squares", 0.0)
    with pytest.raises(
        ConfigurationError,
        match=r"^actuator\.time_constant: must be finite and >= 0, got -1$",
    ):
        WaterJet(thrust_max=10.0, time_constant=-1.0)
    with pytest.raises(
        ConfigurationError,
        match=r"^actuator\.time_constant: must be finite and >= 0, got NaN$",
    ):
        WaterJet(thrust_max=10.0, time_constant=float("nan"))
    with pytest.raises(
        ConfigurationError,
        match=r"^actuator\.allocation: expected 'least_squares' or 'surge_yaw', got 'exact'$",
    ):
        WaterJet(thrust_max=10.0, allocation="exact")


def test_lag_needs_sampled_data_control() -> None:
    with pytest.raises(ConfigurationError) as info:
        usvcore.simulate("SET1", "dobsmc", t_final=1.0, actuator=_free_jet(time_constant=0.1))
    assert str(info.value) == (
        "actuator.time_constant: a first-order lag needs sampled-data control (a control "
        "period), where it is discretised exactly over the period; with continuous-time control "
        "set time_constant = 0, got 0.1"
    )
    assert info.value.parameter == "actuator.time_constant"

"""usvcore.ControlStepper: built-in controllers one control instant at a time, and the example
that closes the loop in Python (issue 14)."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
import usvcore
from usvcore import ConfigurationError, ControlStepper, Plant

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "python_loop_c3.py"


def _example() -> ModuleType:
    spec = importlib.util.spec_from_file_location("python_loop_c3", EXAMPLE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_the_example_matches_simulate_with_sampled_control_on_all_of_set1() -> None:
    diff = _example().compare()
    assert diff["t_end"] == pytest.approx(32.566, abs=1e-3)
    assert diff["instants"] == 16284
    assert diff["state"] < 1e-9
    assert diff["tau"] < 1e-9
    assert diff["time"] < 1e-12


def _python_loop(controller, *, actuator=None, t_final=3.0, period=0.01):
    traj = usvcore.get_trajectory("SET2")
    m = round(period / 1e-3)
    k_final = math.floor(t_final / period + 1e-9)
    times = (np.arange(k_final + 1) * m) * 1e-3
    refs = np.stack(traj.evaluate(times), axis=1)
    plant = Plant(dt=1e-3)
    state = plant.reset(traj.eta0, traj.nu0)
    ctrl = ControlStepper(controller, period, actuator=actuator)
    out = [state]
    for k in range(k_final):
        state = plant.step(ctrl.update(times[k], state, refs[k]), period)
        out.append(state)
    return np.array(out), m


@pytest.mark.parametrize("controller", ["pid", "dobsmc", "adsc"])
def test_each_builtin_law_with_rate_limits_matches_simulate(controller: str) -> None:
    # The actuator (magnitude and rate limits over the period) runs in the stepper.
    act = usvcore.ForceLimits(max=[60.0, 60.0, 40.0], rate=[400.0, 400.0, 300.0])
    ours, m = _python_loop(controller, actuator=act)
    res = usvcore.simulate(
        "SET2",
        controller,
        t_final=3.0,
        actuator=act,
        sampling=usvcore.SampledControl(0.01),
    )
    idx = np.arange(ours.shape[0]) * m
    theirs = np.concatenate([res.eta[idx], res.nu[idx]], axis=1)
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-9)
    assert res.limited_fraction > 0.0  # the limits acted: the comparison covers them


def test_states_reset_and_bad_input() -> None:
    ctrl = ControlStepper("dobsmc", 0.01)
    ref = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    x = np.array([0.0, 0.5, 0.0, 1.0, 0.0, 0.0])
    tau0 = ctrl.update(0.0, x, ref)
    assert np.any(ctrl.states != 0.0)
    ctrl.update(0.01, x, ref)
    ctrl.reset()
    assert ctrl.update(0.0, x, ref).tolist() == tau0.tolist()
    with pytest.raises(ConfigurationError, match=r"state: expected shape \(6,\), got \(3,\)"):
        ctrl.update(0.0, x[:3], ref)
    with pytest.raises(ConfigurationError, match=r"reference: expected shape \(3, 3\)"):
        ctrl.update(0.0, x, ref[:2])
    with pytest.raises(ConfigurationError, match="state: all values must be finite"):
        ctrl.update(0.0, np.full(6, np.nan), ref)
    with pytest.raises(ConfigurationError, match="period: must be > 0, got 0"):
        ControlStepper("pid", 0.0)

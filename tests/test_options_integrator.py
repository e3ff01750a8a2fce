"""The integration scheme of a run (issue 17): ``integrator="rk4"`` (default) or ``"euler"``.

- Euler equals an independent numpy Euler loop written from the paper's equations
  (``reference_loop.simulate(..., integrator="euler")``) for C3 and C2;
- its global error on the closed loop is of order 1 (halving dt halves it, against a fine RK4
  run), RK4's of order 4 (halving dt divides it by 16);
- it works with sampled-data control, actuator limits and the environment, and with
  ``simulate_batch``; it is part of the RunSpec, so of Scenario TOML and result files;
- bad values are refused with an exact message, by the Python layer and by the core.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import usvcore
from usvcore import _core

try:  # tests/ as a package
    from . import reference_loop as ref
except ImportError:  # tests/ on sys.path
    import reference_loop as ref


def _final(res) -> np.ndarray:
    return np.concatenate([res.eta[-1], res.nu[-1]])


@pytest.mark.parametrize(
    ("ctrl", "reference"), [("dobsmc", ref.ReferenceDobSmc()), ("pid", ref.ReferencePid())]
)
@pytest.mark.parametrize("traj", ["SET1", "SET2"])
def test_euler_equals_an_independent_numpy_euler_loop(ctrl, reference, traj) -> None:
    res = usvcore.simulate(traj, ctrl, t_final=2.0, integrator="euler")
    rr = ref.simulate(traj, reference, t_final=2.0, dt=1e-3, integrator="euler")
    assert res.spec.integrator == "euler"
    np.testing.assert_allclose(res.t, rr.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.eta, rr.eta, rtol=0, atol=1e-10)
    np.testing.assert_allclose(res.nu, rr.nu, rtol=0, atol=1e-10)
    np.testing.assert_allclose(res.tau, rr.tau, rtol=0, atol=1e-8)
    if ctrl == "dobsmc":
        np.testing.assert_allclose(
            res.disturbance_estimate, rr.disturbance_estimate, rtol=0, atol=1e-10
        )
    # ... and not the RK4 run: the scheme was really switched.
    rk4 = usvcore.simulate(traj, ctrl, t_final=2.0)
    assert np.abs(rk4.eta - res.eta).max() > 1e-6


def test_euler_with_a_last_shorter_step() -> None:
    """t_final not a multiple of dt: the last Euler step is shorter, as RK4's."""
    res = usvcore.simulate("SET1", "pid", t_final=0.2505, dt=1e-3, integrator="euler")
    rr = ref.simulate("SET1", ref.ReferencePid(), t_final=0.2505, dt=1e-3, integrator="euler")
    assert res.t[-1] == 0.2505
    np.testing.assert_allclose(res.eta, rr.eta, rtol=0, atol=1e-11)


def _errors(scheme: str, dts: list[float], fine: np.ndarray, **kw) -> list[float]:
    return [
        float(
            np.abs(
                _final(usvcore.simulate("SET1", "pid", dt=dt, integrator=scheme, **kw)) - fine
            ).max()
        )
        for dt in dts
    ]


def test_global_error_orders_on_the_closed_loop() -> None:
    """Euler: error ratio 2 per halving of dt; RK4: 16 (C2 on SET1, 4 s, paper disturbance)."""
    fine = _final(usvcore.simulate("SET1", "pid", t_final=4.0, dt=2.5e-4))
    e = _errors("euler", [4e-3, 2e-3, 1e-3], fine, t_final=4.0)
    for a, b in zip(e[:-1], e[1:], strict=True):
        assert 1.9 < a / b < 2.1, e
    r = _errors("rk4", [0.01, 0.005, 0.0025], fine, t_final=4.0)
    for a, b in zip(r[:-1], r[1:], strict=True):
        assert 14.0 < a / b < 21.0, r


_SAMPLED = {"sampling": usvcore.SampledControl(0.004)}
_LIMITS = {"actuator": usvcore.ForceLimits(max=[150.0, 150.0, 100.0])}
_CURRENT = {"environment": usvcore.Current(0.2, 1.0)}


@pytest.mark.parametrize(
    ("ctrl", "stages"),
    [
        ("pid", {**_SAMPLED, **_LIMITS, **_CURRENT}),
        ("pid", _SAMPLED),
        ("dobsmc", {**_LIMITS, **_CURRENT}),
    ],
)
def test_euler_works_with_the_optional_stages(ctrl, stages) -> None:
    """Sampled-data control, force limits and a current: order 1 against a fine RK4 run.

    (C3 sampled at 4 ms on SET1 is left out: there the sampled loop itself does not converge
    smoothly in dt, with either scheme.)"""
    fine = _final(usvcore.simulate("SET1", ctrl, dt=2.5e-4, t_final=2.0, **stages))
    e = [
        float(
            np.abs(
                _final(
                    usvcore.simulate("SET1", ctrl, dt=dt, t_final=2.0, integrator="euler", **stages)
                )
                - fine
            ).max()
        )
        for dt in (2e-3, 1e-3)
    ]
    assert e[1] > 1e-8
    assert 1.9 < e[0] / e[1] < 2.1, e


def test_default_is_rk4_bit_for_bit() -> None:
    a = usvcore.simulate("SET1", "dobsmc", t_final=1.0)
    b = usvcore.simulate("SET1", "dobsmc", t_final=1.0, integrator="rk4")
    assert np.array_equal(a.eta, b.eta) and np.array_equal(a.tau, b.tau)
    assert a.spec.integrator == "rk4"


def test_scenario_toml_and_result_file_round_trip(tmp_path) -> None:
    s = usvcore.Scenario("SET1", "pid", t_final=1.0, integrator="euler")
    text = s.to_toml()
    assert 'integrator = "euler"' in text
    assert "integrator" not in usvcore.Scenario("SET1", "pid", t_final=1.0).to_toml()
    back = usvcore.Scenario.from_toml(text)
    assert back == s and back.integrator == "euler"
    res = s.run()
    assert np.array_equal(back.run().eta, res.eta)
    path = tmp_path / "euler.npz"
    res.save(path)
    loaded = usvcore.load_result(path)
    assert loaded.spec.integrator == "euler"
    assert np.array_equal(loaded.eta, res.eta)
    # A file without the key is RK4.
    assert (
        usvcore.Scenario.from_toml(text.replace('integrator = "euler"\n', "")).integrator == "rk4"
    )


def test_simulate_batch_runs_each_scheme() -> None:
    runs = [
        usvcore.Scenario("SET1", "pid", t_final=1.0),
        usvcore.Scenario("SET1", "pid", t_final=1.0, integrator="euler"),
    ]
    b = usvcore.simulate_batch(runs)
    for i, s in enumerate(runs):
        np.testing.assert_array_equal(b.miac[i], list(s.run().miac().values()))
    assert not np.array_equal(b.miac[0], b.miac[1])
    assert dataclasses.replace(runs[0], integrator="euler") == runs[1]


@pytest.mark.parametrize(
    ("value", "shown"), [("rk45", "'rk45'"), ("RK4", "'RK4'"), (4, "4"), (None, "None")]
)
def test_bad_integrator_is_refused(value, shown) -> None:
    msg = f"integrator: expected 'rk4' or 'euler', got {shown}"
    with pytest.raises(usvcore.ConfigurationError) as info:
        usvcore.simulate("SET1", "pid", t_final=0.1, integrator=value)
    assert str(info.value) == msg
    with pytest.raises(usvcore.ConfigurationError) as info:
        usvcore.Scenario.from_toml(
            usvcore.Scenario("SET1", "pid")
            .to_toml()
            .replace("max_record_bytes", f'integrator = "{value}"\nmax_record_bytes')
        ) if isinstance(value, str) else usvcore.Scenario("SET1", "pid", integrator=value)
    assert str(info.value).endswith(msg)


def test_core_refuses_an_unknown_scheme() -> None:
    from usvcore.simulation import prepare

    core = prepare(usvcore.Scenario("SET1", "pid", t_final=0.1)).settings()
    with pytest.raises(usvcore.ConfigurationError) as info:
        _core.Run({**core, "integrator": "midpoint"})
    assert str(info.value) == "integrator: expected 'rk4' or 'euler', got 'midpoint'"

"""The foundation's closed-loop claims, result layout and bad-input messages."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import usvcore
from usvcore import ConfigurationError, MemoryLimitError, UsvcoreError


@pytest.fixture(scope="module")
def runs() -> dict[tuple[str, str], usvcore.SimulationResult]:
    return {(s, c): usvcore.simulate(s, c) for s in ("SET1", "SET2") for c in ("dobsmc", "pid")}


@pytest.mark.parametrize("traj", ["SET1", "SET2"])
def test_c3_beats_c2_in_every_channel(runs, traj):
    c3, c2 = runs[(traj, "dobsmc")].miac(), runs[(traj, "pid")].miac()
    for ch in ("x", "y", "psi"):
        assert c3[ch] < c2[ch], (traj, ch, c3[ch], c2[ch])


@pytest.mark.parametrize("traj", ["SET1", "SET2"])
def test_observer_estimate_within_3_percent_at_t_final(runs, traj):
    res = runs[(traj, "dobsmc")]
    d, d_hat = res.disturbance[-1], res.disturbance_estimate[-1]
    rel = np.linalg.norm(d - d_hat) / np.linalg.norm(d)
    assert rel < 0.03, rel
    # ... and it really was estimated: at t = 0 the estimate is the paper-default zero.
    np.testing.assert_array_equal(res.disturbance_estimate[0], 0.0)


def test_result_layout_and_paper_initial_states(runs):
    res = runs[("SET1", "dobsmc")]
    tf = 20 + 4 * np.pi
    assert res.t[0] == 0.0 and res.t[-1] == tf
    assert res.steps == 32_567  # 32,566 full steps of 1 ms plus one of 0.37 ms
    n = res.t.size
    assert n == res.steps + 1
    for name in (
        "eta",
        "nu",
        "eta_d",
        "eta_d_dot",
        "error",
        "tau",
        "disturbance",
        "disturbance_estimate",
    ):
        arr = getattr(res, name)
        assert arr.shape == (n, 3), name
        assert not arr.flags.writeable, name
    np.testing.assert_array_equal(res.eta[0], [30.0, 0.0, np.pi / 2])
    np.testing.assert_array_equal(res.nu[0], [3.0, 0.0, 0.0])
    np.testing.assert_array_equal(runs[("SET2", "pid")].eta[0], [0.0, 0.0, 0.0])
    assert runs[("SET2", "pid")].t[-1] == 20 * np.pi
    assert runs[("SET2", "pid")].disturbance_estimate is None
    np.testing.assert_allclose(
        res.disturbance, usvcore.Disturbance.paper().evaluate(res.t), atol=1e-13
    )
    err = res.eta - res.eta_d
    err[:, 2] = (err[:, 2] + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(res.error, err, atol=1e-12)


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"actuator": usvcore.ForceLimits(max=[40.0, 40.0, 20.0]), "sampling": 0.01},
        {"environment": usvcore.Current(speed=0.2, direction=1.0)},
        {"controller": "pid", "divergence_bound": 31.0, "t_final": 30.0},  # x leaves 31 m
    ],
    ids=["paper", "stages", "current", "diverged"],
)
def test_result_built_without_init_is_the_dataclass(options):
    """``_result`` fills the frozen dataclass without ``__init__`` (the calling overhead):
    every field is set, nothing else, and every array is read-only and cannot be made
    writeable again; the same fields through ``__init__`` give an equal result."""
    import dataclasses

    from usvcore.simulation import SimulationResult

    options = {"controller": "dobsmc", "t_final": 0.5, **options}
    res = usvcore.simulate("SET1", **options)
    names = {f.name for f in dataclasses.fields(SimulationResult)}
    assert set(vars(res)) == names
    arrays = 0
    for name in names:
        value = getattr(res, name)
        if isinstance(value, np.ndarray):
            arrays += 1
            assert not value.flags.writeable, name
            with pytest.raises(ValueError, match="read-only"):
                value[...] = 0.0
            with pytest.raises(ValueError, match="WRITEABLE"):
                value.setflags(write=True)
    assert arrays >= 8
    again = SimulationResult(**{n: getattr(res, n) for n in names})
    assert repr(again) == repr(res)
    assert again.miac(allow_diverged=True) == res.miac(allow_diverged=True)
    assert res.status == ("diverged" if "divergence_bound" in options else "ok")


def test_miac_equals_trapezoid_of_recorded_errors(runs):
    res = runs[("SET2", "pid")]
    expected = np.trapezoid(np.abs(res.error), res.t, axis=0) / res.t[-1]
    np.testing.assert_allclose(list(res.miac().values()), expected, rtol=1e-12)


def test_record_every_keeps_every_kth_step_and_the_end(runs):
    full = runs[("SET1", "dobsmc")]
    sub = usvcore.simulate("SET1", "dobsmc", record_every=100)
    np.testing.assert_array_equal(sub.t[:-1], full.t[:-1:100])
    assert sub.t[-1] == full.t[-1]
    np.testing.assert_array_equal(sub.eta[:-1], full.eta[:-1:100])
    np.testing.assert_array_equal(sub.eta[-1], full.eta[-1])
    assert sub.miac() == full.miac()  # MIAC uses every step, not the records


def test_initial_state_override_and_determinism():
    a = usvcore.simulate("SET1", "pid", t_final=1.0, initial_state=[29.0, 1.0, 1.5, 2.0, 0.1, 0.0])
    b = usvcore.simulate("SET1", "pid", t_final=1.0, initial_state=[29.0, 1.0, 1.5, 2.0, 0.1, 0.0])
    np.testing.assert_array_equal(a.eta[0], [29.0, 1.0, 1.5])
    np.testing.assert_array_equal(a.eta, b.eta)
    np.testing.assert_array_equal(a.tau, b.tau)


def test_cybership2_runs_and_differs_from_paper():
    a = usvcore.simulate("SET1", "dobsmc", vessel="cybership2", t_final=5.0)
    b = usvcore.simulate("SET1", "dobsmc", vessel="paper", t_final=5.0)
    assert a.ok and b.ok
    assert np.abs(a.tau - b.tau).max() > 1.0  # nonlinear damping changes the control effort


def test_dobsmc_h_matrix_forms():
    assert np.array_equal(usvcore.DobSmc(h=0.2).h, 0.2 * np.eye(3))
    assert np.array_equal(usvcore.DobSmc(h=[0.1, 0.2, 0.3]).h, np.diag([0.1, 0.2, 0.3]))


def test_waterjet_mapping_7():
    t = usvcore.waterjet_tau(2.0, np.pi / 6, x_delta=0.5)
    np.testing.assert_allclose(t, [np.sqrt(3), -1.0, 0.5], atol=1e-15)


def test_vessel_matrices_from_core():
    v = usvcore.Vessel.paper()
    m = v.mass_matrix()
    np.testing.assert_allclose(m, [[25.8, 0, 0], [0, 33.8, 1.1948], [0, 1.0948, 1.86]], atol=1e-12)
    c = v.coriolis([1.0, 0.5, -0.2])
    np.testing.assert_allclose(c, -c.T, atol=1e-15)
    np.testing.assert_allclose(
        v.damping(), [[0.72253, 0, 0], [0, 0.88965, 7.25], [0, -0.0313, 1.9]]
    )


# ---- bad input: each raises a usvcore exception (ValueError subclass) naming the parameter ----

BAD = [
    (dict(dt=0.0), ConfigurationError, r"dt must be > 0, got 0$"),
    (dict(dt=-1e-3), ConfigurationError, r"dt must be > 0, got -0.001"),
    (dict(dt=float("nan")), ConfigurationError, r"dt must be finite, got NaN"),
    (dict(t_final=0.0), ConfigurationError, r"t_final must be > 0, got 0$"),
    (dict(t_final=float("inf")), ConfigurationError, r"t_final must be finite, got inf"),
    (
        dict(initial_state=[0, 0, 0]),
        ConfigurationError,
        r"initial_state: expected 6 values \[x, y, psi, u, v, r\], got 3",
    ),
    (
        dict(initial_state=[0, 0, np.nan, 0, 0, 0]),
        ConfigurationError,
        r"initial_state\[2\] must be finite, got NaN",
    ),
    (dict(vessel="titanic"), ConfigurationError, r"vessel: unknown preset 'titanic'"),
    (dict(disturbance="storm"), ConfigurationError, r"disturbance: unknown preset 'storm'"),
    (
        dict(record_every=0),
        ConfigurationError,
        r"record_every: must be an integer >= 1 \(and < 2\*\*64\), got 0",
    ),
    (
        dict(dt=1e-7, t_final=1e4),
        MemoryLimitError,
        r"record_every: the run would record 100000000001 samples \(20000000000200 bytes\), "
        r"over the limit of 4294967296 bytes \(max_record_bytes\); use record_every >= 4657 or a "
        r"shorter t_final$",
    ),
    (
        dict(dt=1e-9, t_final=1e4),
        ConfigurationError,
        r"dt: t_final / dt = 1.000e13 steps is more than",
    ),
]


@pytest.mark.parametrize(("kwargs", "exc", "match"), BAD)
def test_bad_input_messages(kwargs, exc, match):
    with pytest.raises(exc, match=match) as info:
        usvcore.simulate("SET1", "dobsmc", **kwargs)
    assert isinstance(info.value, ValueError) and isinstance(info.value, UsvcoreError)


def test_unknown_names():
    with pytest.raises(ConfigurationError, match=r"controller: unknown name 'lqr'"):
        usvcore.simulate("SET1", "lqr")
    with pytest.raises(ConfigurationError, match=r"trajectory"):
        usvcore.simulate("SET3", "pid")
    with pytest.raises(TypeError, match=r"controller: expected a name"):
        usvcore.simulate("SET1", 42)


def test_singular_or_indefinite_mass_matrix():
    with pytest.raises(
        ConfigurationError, match=r"vessel: the mass matrix M of \(4\) must be invertible"
    ):
        usvcore.Vessel.paper().replace(m=1.0, x_udot=1.0)
    with pytest.raises(ConfigurationError, match=r"vessel.iz must be finite, got NaN"):
        usvcore.Vessel.paper().replace(iz=float("nan"))


def test_bad_controller_parameters():
    with pytest.raises(ConfigurationError, match=r"controller.delta must be > 0, got 0"):
        usvcore.DobSmc(delta=0.0)
    with pytest.raises(ConfigurationError, match=r"controller.h: H is singular"):
        usvcore.DobSmc(h=np.zeros((3, 3)))
    with pytest.raises(
        ConfigurationError, match=r"controller.k: expected a scalar or 3 values, got 2 values"
    ):
        usvcore.DobSmc(k=[1.0, 2.0])
    with pytest.raises(
        ConfigurationError, match=r"controller.kp\[1\]: expected a finite number, got inf"
    ):
        usvcore.Pid(kp=[1.0, np.inf, 1.0])


def test_record_memory_guard_names_record_every():
    # A year at 1 kHz: refused before allocating, with a record_every that fits.
    with pytest.raises(MemoryLimitError, match=r"use record_every >= \d+"):
        usvcore.simulate("SET1", "pid", t_final=365 * 86400.0, dt=1.0, max_record_bytes=10_000_000)


def test_cli_prints_miac_table():
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "usvcore",
            "simulate",
            "SET1",
            "--controller",
            "dobsmc",
            "--t-final",
            "2",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    res = usvcore.simulate("SET1", "dobsmc", t_final=2.0)
    assert "| MIAC (44) | value |" in out
    assert f"| x_e | {res.miac()['x']:.6g} |" in out
    bad = subprocess.run(
        [sys.executable, "-m", "usvcore", "simulate", "SET1", "--dt", "-1"],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "dt must be > 0" in bad.stderr

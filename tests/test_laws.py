"""User control laws (usvcore.PythonLaw, usvcore.CompiledLaw): the paper's C2 and C3 written
from the paper's equations (examples/) match the built-in laws; bad laws and bad parameters
give usvcore errors naming the law, the parameter and the time."""

from __future__ import annotations

import math
import pickle
import sys
import traceback
from pathlib import Path

import numpy as np
import pytest
import usvcore
from usvcore.errors import ConfigurationError

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))

from c2_python_law import c2_law  # noqa: E402

numba = pytest.importorskip("numba")

from c3_compiled_law import c3_cfunc, c3_law  # noqa: E402

RECORDS = ("eta", "nu", "tau", "error")


def _match(mine: usvcore.SimulationResult, ref: usvcore.SimulationResult) -> None:
    assert mine.status == ref.status == "ok"
    for k, v in ref.miac().items():
        assert mine.miac()[k] == pytest.approx(v, rel=1e-9, abs=0)
    for a in RECORDS:
        np.testing.assert_allclose(getattr(mine, a), getattr(ref, a), rtol=0, atol=1e-8)


def test_c2_as_a_python_law_matches_the_built_in_pid() -> None:
    mine = usvcore.simulate("SET1", c2_law())
    _match(mine, usvcore.simulate("SET1", "pid"))
    assert mine.disturbance_estimate is None  # C2 returns no d_hat
    assert mine.controller.name == "c2_python"


@pytest.mark.parametrize("path", ["SET1", "SET2"])
def test_c3_as_a_compiled_law_matches_the_built_in_dobsmc(path: str) -> None:
    ref = usvcore.simulate(path, "dobsmc")
    mine = usvcore.simulate(path, c3_law())
    _match(mine, ref)
    np.testing.assert_allclose(mine.disturbance_estimate, ref.disturbance_estimate, atol=1e-8)


def test_c3_with_another_model_and_gains_through_params_only() -> None:
    c3 = usvcore.DobSmc(k=[6.0, 8.0, 12.0], epsilon=[80.0, 90.0, 120.0], d_hat0=[0.5, 0, 0])
    # A nominal model other than the plant (10 % heavier): params come from c3.model.
    model = usvcore.get_vessel("paper")
    model = model.replace(m=1.1 * model.m)
    c3 = usvcore.DobSmc(k=c3.k, epsilon=c3.epsilon, d_hat0=c3.d_hat0, model=model)
    ref = usvcore.simulate("SET2", c3, t_final=5.0)
    mine = usvcore.simulate("SET2", c3_law("paper", c3), t_final=5.0)
    _match(mine, ref)


def test_a_raw_address_is_the_same_law() -> None:
    law = c3_law()
    raw = usvcore.CompiledLaw(
        c3_cfunc.address, n_states=3, params=law.params, initial_state=law.initial_state
    )
    assert raw.name == f"law at {c3_cfunc.address:#x}"
    a = usvcore.simulate("SET1", law, t_final=2.0)
    b = usvcore.simulate("SET1", raw, t_final=2.0)
    np.testing.assert_array_equal(a.eta, b.eta)


def test_a_plain_python_function_compiles_with_numba() -> None:
    def pd(t, eta_, nu_, ref_, z_, p_, tau_, z_dot_, d_hat_):
        eta = numba.carray(eta_, 3)
        nu = numba.carray(nu_, 3)
        ref = numba.carray(ref_, 9)
        p = numba.carray(p_, 2)
        tau = numba.carray(tau_, 3)
        for i in range(3):
            tau[i] = p[0] * (ref[i] - eta[i]) - p[1] * nu[i]

    def pd_py(t, eta, nu, ref, z):
        return 50.0 * (ref[0] - eta) - 20.0 * nu

    a = usvcore.simulate("SET1", usvcore.CompiledLaw(pd, params=[50.0, 20.0]), t_final=2.0)
    b = usvcore.simulate("SET1", usvcore.PythonLaw(pd_py), t_final=2.0)
    np.testing.assert_allclose(a.eta, b.eta, atol=1e-12)
    assert a.disturbance_estimate is None


def test_the_law_states_are_integrated_with_rk4() -> None:
    # z-dot = 1 (a clock), tau = 0: z(t) = t exactly; tau_x = z recorded at each step reads it.
    def clock(t, eta, nu, ref, z):
        return np.array([0.0, 0.0, 0.0]), np.array([1.0]), np.array([z[0], t, 0.0])

    res = usvcore.simulate("SET1", usvcore.PythonLaw(clock, n_states=1), t_final=0.01)
    np.testing.assert_allclose(res.disturbance_estimate[:, 0], res.t, atol=1e-15)
    np.testing.assert_array_equal(res.disturbance_estimate[:, 1], res.t)


def test_initial_state_array_or_callable() -> None:
    def f(t, eta, nu, ref, z):
        return np.zeros(3), np.zeros(2), np.array([z[0], z[1], 0.0])

    res = usvcore.simulate("SET1", usvcore.PythonLaw(f, 2, [3.0, 4.0]), t_final=0.01)
    np.testing.assert_array_equal(res.disturbance_estimate[:, :2], [[3.0, 4.0]] * res.t.size)
    seen = []

    def start(eta0, nu0):
        seen.append((eta0.copy(), nu0.copy()))
        return [eta0[0], nu0[0]]

    x0 = [1.5, -2.0, 0.1, 0.25, 0.0, 0.0]
    res = usvcore.simulate("SET1", usvcore.PythonLaw(f, 2, start), t_final=0.01, initial_state=x0)
    np.testing.assert_array_equal(res.disturbance_estimate[0, :2], [1.5, 0.25])
    np.testing.assert_array_equal(seen[0][0], x0[:3])


def test_a_law_runs_under_sampled_control() -> None:
    smp = usvcore.SampledControl(0.002)  # below C3's boundary-layer limit (3.64 ms)
    a = usvcore.simulate("SET1", c3_law(), t_final=3.0, sampling=smp)
    b = usvcore.simulate("SET1", "dobsmc", t_final=3.0, sampling=smp)
    np.testing.assert_allclose(a.eta, b.eta, atol=1e-9)
    calls = []

    def counting(t, eta, nu, ref, z):
        calls.append(t)
        return np.zeros(3)

    usvcore.simulate("SET1", usvcore.PythonLaw(counting), t_final=0.1, sampling=smp)
    # At the control instants 0, 0.002, ... before t_final only, not at every RK4 stage.
    np.testing.assert_allclose(calls, 0.002 * np.arange(50), rtol=0, atol=1e-12)


# --- bad laws: the run stops with LawError naming the law and t ----------------------------


def _run(fn, **kw):
    return usvcore.simulate("SET1", usvcore.PythonLaw(fn, **kw), t_final=1.0)


def test_a_raising_law_stops_the_run_chained_with_its_traceback() -> None:
    def flaky(t, eta, nu, ref, z):
        if t > 0.5:
            raise RuntimeError("sensor lost")
        return np.zeros(3)

    with pytest.raises(usvcore.LawError) as info:
        _run(flaky)
    msg = str(info.value)
    assert msg.startswith("law \"flaky\" raised RuntimeError('sensor lost') at t = 0.50")
    cause = info.value.__cause__
    assert isinstance(cause, RuntimeError) and str(cause) == "sensor lost"
    frames = [f.name for f in traceback.extract_tb(cause.__traceback__)]
    assert frames[-1] == "flaky"


@pytest.mark.parametrize(
    ("ret", "message"),
    [
        (np.zeros(4), "returned tau of shape (4,), expected (3,)"),
        (np.zeros((3, 1)), "returned tau of shape [3, 1] and dtype float64, expected (3,) floats"),
        ("abc", "returned tau of type str, expected an array of 3 floats"),
        (None, "returned tau of type NoneType, expected an array of 3 floats"),
        (np.array([1.0, math.nan, 0.0]), "returned a non-finite tau [1.0, NaN, 0.0]"),
        (np.array([1.0, 0.0, math.inf]), "returned a non-finite tau [1.0, 0.0, inf]"),
    ],
)
def test_a_bad_tau_names_the_law_and_t(ret, message) -> None:
    def bad(t, eta, nu, ref, z):
        return ret if t > 0.25 else np.zeros(3)

    with pytest.raises(usvcore.LawError, match=r"at t = 0\.25") as info:
        _run(bad)
    assert str(info.value).startswith(f'law "bad" {message} at t = 0.25')


def test_bad_states_and_estimates() -> None:
    with pytest.raises(
        usvcore.LawError, match=r'law "f" returned tau alone, expected \(tau, z_dot\)'
    ):
        _run(lambda t, eta, nu, ref, z: np.zeros(3), n_states=2, name="f")
    with pytest.raises(usvcore.LawError, match=r"returned z_dot of shape \(3,\), expected \(2,\)"):
        _run(lambda t, eta, nu, ref, z: (np.zeros(3), np.zeros(3)), n_states=2)
    with pytest.raises(usvcore.LawError, match=r"non-finite z_dot \[NaN\] at t = 0"):
        _run(lambda t, eta, nu, ref, z: (np.zeros(3), [math.nan]), n_states=1)
    with pytest.raises(usvcore.LawError, match=r"non-finite d_hat \[1.0, inf, 0.0\]"):
        _run(lambda t, eta, nu, ref, z: (np.zeros(3), [], [1.0, math.inf, 0.0]))


def test_a_compiled_law_that_forgets_tau_is_reported() -> None:
    @numba.cfunc(usvcore.LAW_SIGNATURE)
    def lazy(t, eta, nu, ref, z, p, tau, z_dot, d_hat):
        pass

    with pytest.raises(usvcore.LawError, match=r'^law "lazy" returned a non-finite tau \[NaN'):
        usvcore.simulate("SET1", usvcore.CompiledLaw(lazy), t_final=1.0)


# --- bad parameters: ConfigurationError / TypeError naming the parameter ------------------


def _f(t, eta, nu, ref, z):
    return np.zeros(3)


def test_bad_parameters_of_a_law() -> None:
    with pytest.raises(
        ConfigurationError,
        match=r"^n_states: law '_f': expected 0 to 6 states \(the core's cap\), got -1",
    ):
        usvcore.PythonLaw(_f, n_states=-1)
    with pytest.raises(ConfigurationError, match=r"^n_states: .* got 7$"):
        usvcore.PythonLaw(_f, n_states=7)
    with pytest.raises(TypeError, match=r"^n_states: law '_f': expected an int, got float"):
        usvcore.PythonLaw(_f, n_states=1.0)
    with pytest.raises(
        ConfigurationError,
        match=r"^initial_state: law '_f': the array has shape \(3,\), expected \(2,\)",
    ):
        usvcore.PythonLaw(_f, n_states=2, initial_state=[0.0, 0.0, 0.0])
    with pytest.raises(
        ConfigurationError, match=r"^initial_state: law '_f': the array is not finite"
    ):
        usvcore.PythonLaw(_f, n_states=1, initial_state=[math.nan])
    law = usvcore.PythonLaw(_f, n_states=2, initial_state=lambda eta0, nu0: np.zeros(5))
    with pytest.raises(
        ConfigurationError,
        match=r"the value of initial_state\(eta0, nu0\) has shape \(5,\), expected \(2,\)",
    ):
        usvcore.simulate("SET1", law, t_final=0.1)
    with pytest.raises(TypeError, match=r"^fn: expected a callable"):
        usvcore.PythonLaw(3.0)  # type: ignore[arg-type]
    with pytest.raises(ConfigurationError, match=r"^params: law 'c3_cfunc': not finite"):
        usvcore.CompiledLaw(c3_cfunc, params=[1.0, math.inf])
    with pytest.raises(
        ConfigurationError, match=r"^fn: law 'law at 0x0': the function address is 0"
    ):
        usvcore.CompiledLaw(0)
    with pytest.raises(TypeError, match=r"^fn: expected a numba cfunc"):
        usvcore.CompiledLaw("c3")


def test_a_cfunc_of_another_signature_is_refused() -> None:
    @numba.cfunc("float64(float64)")
    def other(x):
        return x

    with pytest.raises(ConfigurationError) as info:
        usvcore.CompiledLaw(other)
    assert str(info.value) == (
        "fn: law 'other': the cfunc was compiled with signature (float64,) -> float64, "
        f"expected {usvcore.LAW_SIGNATURE} (usvcore.LAW_SIGNATURE)"
    )


def test_a_plain_function_as_controller_says_what_to_wrap_it_in() -> None:
    with pytest.raises(
        TypeError, match=r"wrap a function fn\(t, eta, nu, ref, z\) in usvcore.PythonLaw"
    ):
        usvcore.simulate("SET1", _f)  # type: ignore[arg-type]


def test_without_numba_compiled_law_names_the_extra(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "numba", None)
    with pytest.raises(ImportError) as info:
        usvcore.CompiledLaw(_f)
    assert str(info.value) == (
        "CompiledLaw: compiling a Python function needs numba, which could not be imported: "
        "pip install numba (the jit extra: pip install '.[jit]' from a checkout of usvcore); "
        "or pass a C function (a ctypes function object or its address)"
    )
    assert usvcore.laws.JIT_EXTRA in str(info.value)
    assert "usvcore[jit]" not in str(info.value)  # no such package on an index


# --- batches, sweeps, scenarios and files --------------------------------------------------


def test_compiled_laws_in_a_batch_equal_serial_runs_on_every_thread_count() -> None:
    base = usvcore.Scenario("SET1", c3_law(), t_final=2.0)
    gains = [usvcore.DobSmc(k=k) for k in (6.0, 8.0, 10.0, 12.0)]
    scenarios = [base.replace(controller=c3_law(c3=c)) for c in gains]
    serial = [s.run() for s in scenarios]
    for threads in (1, 2):
        batch = usvcore.simulate_batch(scenarios, threads=threads, metrics_only=False)
        assert list(batch.status) == ["ok"] * 4
        for one, res in zip(serial, batch.results, strict=True):
            np.testing.assert_array_equal(res.eta, one.eta)
            np.testing.assert_array_equal(res.disturbance_estimate, one.disturbance_estimate)


def test_a_raising_law_fails_only_its_own_run_in_a_batch() -> None:
    def bad(t, eta, nu, ref, z):
        if t > 0.5:
            raise ValueError("no")
        return np.zeros(3)

    base = usvcore.Scenario("SET1", "dobsmc", t_final=1.0)
    scenarios = [
        base,
        base.replace(controller=usvcore.PythonLaw(bad)),
        base.replace(controller=c2_law()),
    ]
    # Two Python laws on two threads take turns at the interpreter: said by a warning.
    with pytest.warns(usvcore.PythonLawSerialWarning, match=r"^simulate_batch: 2 runs use"):
        batch = usvcore.simulate_batch(scenarios, threads=2, metrics_only=False)
    assert list(batch.status) == ["ok", "failed", "ok"]
    assert batch.messages[1].startswith(
        "scenarios[1]: law \"bad\" raised ValueError('no') at t = 0.50"
    )
    np.testing.assert_array_equal(batch.results[0].eta, base.run().eta)
    np.testing.assert_array_equal(batch.results[2].eta, scenarios[2].run().eta)


def test_a_compiled_law_pickles_as_its_function_and_compiles_again() -> None:
    law = c3_law()
    back = pickle.loads(pickle.dumps(law))
    assert back.name == law.name and back.address != 0
    np.testing.assert_array_equal(back.params, law.params)
    a = usvcore.simulate("SET1", law, t_final=1.0)
    b = usvcore.simulate("SET1", back, t_final=1.0)
    np.testing.assert_array_equal(a.eta, b.eta)
    with pytest.raises(TypeError, match="made from a function address"):
        pickle.dumps(usvcore.CompiledLaw(c3_cfunc.address))


def test_sweep_sends_compiled_laws_to_other_processes() -> None:
    base = usvcore.Scenario("SET1", "dobsmc", t_final=1.0)
    scenarios = [base.replace(controller=c3_law(c3=usvcore.DobSmc(k=k))) for k in (8.0, 10.0)]
    swept = usvcore.sweep(scenarios, chunk_size=1)  # a process pool (spawn)
    local = usvcore.simulate_batch(scenarios, threads=1)
    np.testing.assert_array_equal(swept.miac, local.miac)
    assert list(swept.status) == ["ok", "ok"]


def test_scenarios_refuse_toml_and_result_files_record_the_name(tmp_path) -> None:
    s = usvcore.Scenario("SET1", c2_law(), t_final=0.2)
    with pytest.raises(
        ConfigurationError,
        match=r"^controller: a PythonLaw \('c2_python'\) cannot be written to a TOML scenario",
    ):
        s.save(tmp_path / "s.toml")
    res = s.run()
    path = tmp_path / "r.npz"
    res.save(path)
    with np.load(path) as npz:
        assert str(npz["law_name"]) == "c2_python" and str(npz["law_kind"]) == "PythonLaw"
    with pytest.raises(
        ConfigurationError, match=r"holds a run of the user law 'c2_python' \(PythonLaw\)"
    ):
        usvcore.load_result(path)
    back = usvcore.load_result(path, law=s.controller)
    np.testing.assert_array_equal(back.eta, res.eta)
    assert back.controller is s.controller


def test_a_keyboard_interrupt_inside_a_law_passes_as_it_is() -> None:
    def stop(t, eta, nu, ref, z):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _run(stop)


def test_super_twisting_beside_c3_under_43() -> None:
    from super_twisting import sta_law

    sta = usvcore.simulate("SET1", sta_law(), t_final=10.0)
    c3 = usvcore.simulate("SET1", "dobsmc", t_final=10.0)
    assert sta.status == "ok" and sta.disturbance_estimate is None
    # No boundary layer: the position error left inside C3's is gone, for the same effort.
    assert sta.miac()["x"] < 0.01 * c3.miac()["x"] and sta.miac()["y"] < 0.01 * c3.miac()["y"]
    for k, v in c3.control_effort().items():
        assert sta.control_effort()[k] == pytest.approx(v, rel=0.05)


def test_sweep_sends_compiled_laws_to_dask_worker_processes() -> None:
    distributed = pytest.importorskip("distributed")
    base = usvcore.Scenario("SET1", "dobsmc", t_final=1.0)
    scenarios = [base.replace(controller=c3_law(c3=usvcore.DobSmc(k=k))) for k in (8.0, 10.0)]
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        swept = usvcore.sweep(scenarios, executor=client.get_executor(), chunk_size=1)
    np.testing.assert_array_equal(swept.miac, usvcore.simulate_batch(scenarios, threads=1).miac)


def test_fn_is_called_at_every_rk4_stage() -> None:
    calls = []

    def f(t, eta, nu, ref, z):
        calls.append(t)
        return np.zeros(3)

    usvcore.simulate("SET1", usvcore.PythonLaw(f), t_final=0.003, dt=1e-3)
    # t = 0 (the first step's k1), then per step [t, t + h] the stages k2, k3 at t + h/2, k4 at
    # t + h, and the next step's k1 (the recorded sample) at the new state at t + h.
    expected = [0.0] + [x for k in range(3) for x in (k + 0.5, k + 0.5, k + 1, k + 1)]
    np.testing.assert_allclose(calls, 1e-3 * np.array(expected), rtol=0, atol=1e-15)


def test_with_params_reuses_the_compiled_function() -> None:
    other = usvcore.DobSmc(k=7.0, epsilon=60.0)
    law = c3_law().with_params(c3_law(c3=other).params)
    assert law.address == c3_law().address  # no new compilation
    a = usvcore.simulate("SET1", law, t_final=2.0)
    b = usvcore.simulate("SET1", other, t_final=2.0)
    np.testing.assert_allclose(a.eta, b.eta, rtol=0, atol=1e-10)

"""Results as tables: to_dict / to_dataframe of SimulationResult and BatchResult hold the
result's own numbers under the documented column names; without pandas, a clear message."""

from __future__ import annotations

import sys

import numpy as np
import pytest
import usvcore

pd = pytest.importorskip("pandas")

CORE_COLUMNS = [
    "t",
    "x",
    "y",
    "psi",
    "u",
    "v",
    "r",
    "x_d",
    "y_d",
    "psi_d",
    "x_d_dot",
    "y_d_dot",
    "psi_d_dot",
    "x_e",
    "y_e",
    "psi_e",
    "X",
    "Y",
    "N",
    "d_X",
    "d_Y",
    "d_N",
]


@pytest.fixture(scope="module")
def c3() -> usvcore.SimulationResult:
    return usvcore.simulate("SET1", "dobsmc", t_final=2.0, record_every=7)


def test_result_columns_are_the_records(c3) -> None:
    cols = c3.to_dict()
    assert list(cols) == [*CORE_COLUMNS, "d_hat_X", "d_hat_Y", "d_hat_N"]
    n = c3.t.size
    assert all(v.shape == (n,) for v in cols.values())
    np.testing.assert_array_equal(cols["t"], c3.t)
    for j, c in enumerate(("x", "y", "psi")):
        np.testing.assert_array_equal(cols[c], c3.eta[:, j])
        np.testing.assert_array_equal(cols[f"{c}_d"], c3.eta_d[:, j])
        np.testing.assert_array_equal(cols[f"{c}_d_dot"], c3.eta_d_dot[:, j])
        np.testing.assert_array_equal(cols[f"{c}_e"], c3.error[:, j])
    for j, c in enumerate(("u", "v", "r")):
        np.testing.assert_array_equal(cols[c], c3.nu[:, j])
    assert c3.disturbance_estimate is not None
    for j, c in enumerate(("X", "Y", "N")):
        np.testing.assert_array_equal(cols[c], c3.tau[:, j])
        np.testing.assert_array_equal(cols[f"d_{c}"], c3.disturbance[:, j])
        np.testing.assert_array_equal(cols[f"d_hat_{c}"], c3.disturbance_estimate[:, j])
    # The error column is x - x_d where no heading wrap intervenes.
    np.testing.assert_allclose(cols["x_e"], cols["x"] - cols["x_d"], rtol=0, atol=1e-12)


def test_result_dataframe_one_row_per_sample(c3) -> None:
    df = c3.to_dataframe()
    assert isinstance(df, pd.DataFrame)
    assert len(df) == c3.t.size == 1 + 2000 // 7 + 1  # t = 0, every 7th step, t_final
    pd.testing.assert_frame_equal(df, pd.DataFrame(c3.to_dict()))
    assert df["psi_e"].abs().max() == pytest.approx(np.abs(c3.error[:, 2]).max(), rel=0)
    # Without an observer there is no estimate; with the extended stages their records appear.
    pid = usvcore.simulate("SET2", "pid", t_final=0.5)
    assert list(pid.to_dataframe().columns) == CORE_COLUMNS
    ext = usvcore.simulate(
        "SET1",
        "pid",
        t_final=0.5,
        actuator=usvcore.WaterJet(thrust_max=200.0, delta_max=0.5),
        environment=usvcore.Waves(0.03, 1.2),
        seed=2,
    )
    cols = ext.to_dict()
    for name in ("X_cmd", "load_X", "wave_elevation", "jet_thrust", "jet_angle"):
        assert name in cols, name
    assert ext.waterjet is not None and ext.wave_elevation is not None
    np.testing.assert_array_equal(cols["jet_angle"], ext.waterjet[:, 1])
    np.testing.assert_array_equal(cols["wave_elevation"], ext.wave_elevation)


def test_batch_rows_hold_parameters_and_metrics() -> None:
    base = usvcore.Scenario("SET1", "dobsmc", t_final=1.0)
    runs = [base.replace(controller=usvcore.DobSmc(k=k)) for k in (4.0, 8.0)]
    runs.append(base.replace(controller="pid", dt=5e-4, seed=3, integrator="euler"))
    runs.append(base.replace(controller=usvcore.DobSmc(k=-10.0), t_final=20.0))  # diverges
    runs[1] = runs[1].replace(vessel=usvcore.Vessel.paper().replace(coriolis_form="symmetric"))
    batch = usvcore.simulate_batch(runs)
    df = batch.to_dataframe()
    assert len(df) == 4
    pd.testing.assert_frame_equal(df, pd.DataFrame(batch.to_dict()))
    assert df["controller"].tolist() == ["dobsmc", "dobsmc", "pid", "dobsmc"]
    assert df["controller.k[0]"].tolist()[:2] == [4.0, 8.0]
    assert np.isnan(df["controller.k[0]"][2])  # a PID has no k
    assert df["controller.kp[1]"][2] == usvcore.Pid().kp[1]
    assert df["controller.h[1,1]"][0] == usvcore.DobSmc().h[1, 1]
    assert df["dt"].tolist() == [1e-3, 1e-3, 5e-4, 1e-3]
    assert df["integrator"].tolist() == ["rk4", "rk4", "euler", "rk4"]
    assert df["vessel.coriolis_form"].tolist() == ["printed", "symmetric", "printed", "printed"]
    assert df["controller.integral_frame"][2] == "earth" and df["controller.xi0[1]"][2] == 0.0
    assert df["controller.derivative"][2] == "error"
    assert df["t_final"].tolist() == [1.0, 1.0, 1.0, 20.0]
    assert df["seed"].tolist() == [0, 0, 3, 0] and df["seed"].dtype == np.int64
    assert df["vessel.m"].tolist() == [usvcore.Vessel.paper().m] * 4
    assert df["status"].tolist() == ["ok", "ok", "ok", "diverged"]
    for j, c in enumerate(("x", "y", "psi")):
        np.testing.assert_array_equal(df[f"miac_{c}"], batch.miac[:, j])
        np.testing.assert_array_equal(df[f"peak_error_{c}"], batch.peak_error[:, j])
    for j, c in enumerate(("X", "Y", "N")):
        np.testing.assert_array_equal(df[f"control_effort_{c}"], batch.control_effort[:, j])
        np.testing.assert_array_equal(
            df[f"observer_error_{c}"], batch.observer_error[:, j], strict=False
        )
    # One run of the batch equals simulate: the table's MIAC is the run's.
    assert df["miac_y"][1] == runs[1].run().miac()["y"]
    assert df["message"][3] != "" and df["message"][0] == ""


def test_batch_rows_with_stages_and_sorting() -> None:
    base = usvcore.Scenario("SET1", "pid", t_final=0.5)
    runs = [
        base,
        base.replace(
            actuator=usvcore.ForceLimits(max=[100.0, 90.0, 80.0]),
            sampling=usvcore.SampledControl(0.01),
            environment=usvcore.Current(0.2, 1.0),
        ),
    ]
    cols = usvcore.simulate_batch(runs).to_dict()
    assert cols["actuator.kind"].tolist() == [None, "forces"]
    assert np.isnan(cols["actuator.max[1]"][0]) and cols["actuator.max[1]"][1] == 90.0
    assert cols["sampling.period"][1] == 0.01
    assert cols["environment.current.speed"][1] == 0.2
    assert len(usvcore.simulate_batch([]).to_dict()["status"]) == 0


def test_without_pandas_the_message_says_how_to_get_it(c3, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now raises ImportError
    with pytest.raises(ImportError) as info:
        c3.to_dataframe()
    assert str(info.value) == (
        "SimulationResult.to_dataframe needs pandas, an optional dependency of usvcore: "
        "pip install pandas (the pandas extra: pip install '.[pandas]' from a checkout); "
        "SimulationResult.to_dict gives the same columns as numpy arrays"
    )
    assert "SimulationResult.to_dict gives the same columns" in str(info.value)
    with pytest.raises(ImportError, match=r"^BatchResult.to_dataframe needs pandas"):
        usvcore.simulate_batch([usvcore.Scenario("SET1", "pid", t_final=0.1)]).to_dataframe()
    assert c3.to_dict()["t"] is c3.t  # the dict needs no pandas

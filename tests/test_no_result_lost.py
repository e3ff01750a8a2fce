"""Issue 15: complete result files, every error a usvcore error naming the parameter, one bad run
never sinks a batch, and the corrected messages. Each case is checked with its exact message."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import usvcore
from usvcore import ConfigurationError, Scenario
from usvcore.cli import main


def _raises(exc: type[BaseException], message: str, fn, *args, **kwargs) -> None:
    with pytest.raises(exc) as info:
        fn(*args, **kwargs)
    assert str(info.value) == message


def _metrics(res: usvcore.SimulationResult) -> dict[str, object]:
    ok = not res.ok
    return {
        "miac": res.miac(allow_diverged=ok),
        "peak_error": res.peak_error(allow_diverged=ok),
        "control_effort": res.control_effort(allow_diverged=ok),
        "final_observer_error": None
        if res.final_observer_error is None
        else res.final_observer_error.tolist(),
        "limited_fraction": res.limited_fraction,
        "steps": res.steps,
        "status": (res.status, res.status_time, res.status_reason, res.last_valid_time),
    }


# -- result files -------------------------------------------------------------------------------

ROUND_TRIPS = {
    "dobsmc": Scenario("SET1", "dobsmc", t_final=2.0, record_every=7),
    "pid": Scenario("SET2", "pid", t_final=1.5),
    "stages": Scenario(
        "SET1",
        usvcore.DobSmc(model=usvcore.Vessel.paper()),
        t_final=1.0,
        actuator=usvcore.ForceLimits(max=[20.0, 20.0, 5.0]),
        sampling=usvcore.SampledControl(0.002, noise_eta=0.01),
        environment=usvcore.Waves(0.03, 1.2),
        seed=3,
    ),
    "diverged": Scenario("SET1", usvcore.DobSmc(k=-10.0), t_final=5.0),
}


@pytest.mark.parametrize("name", list(ROUND_TRIPS))
def test_a_result_file_gives_back_every_metric_equal(name, tmp_path) -> None:
    res = ROUND_TRIPS[name].run()
    res.save(tmp_path / "r.npz")
    back = usvcore.load_result(tmp_path / "r.npz")
    assert _metrics(back) == _metrics(res)
    if res.ok:  # a run with an observer has its final error; every metric is a number
        assert all(math.isfinite(v) for v in res.peak_error().values())
        assert (res.final_observer_error is None) == (name == "pid")
    else:
        assert name == "diverged"
    for key in ("t", "eta", "nu", "tau", "disturbance", "tau_command", "wave_elevation"):
        a, b = getattr(res, key), getattr(back, key)
        assert (a is None and b is None) or np.array_equal(a, b), key


def _tampered(tmp_path, change) -> str:
    res = ROUND_TRIPS["dobsmc"].run()
    res.save(tmp_path / "r.npz")
    with np.load(tmp_path / "r.npz", allow_pickle=False) as npz:
        data = {k: npz[k] for k in npz.files}
    change(data)
    path = tmp_path / "bad.npz"
    np.savez(path, **data)
    return str(path)


def _set(key, value):
    def change(data):
        data[key] = value

    return change


def _nan_at(key, index):
    def change(data):
        arr = data[key].copy()
        arr[index] = np.nan
        data[key] = arr

    return change


def _swap_t(data):
    t = data["t"].copy()
    t[1], t[2] = t[2], t[1]
    data["t"] = t


def _other_scenario(data):
    data["scenario"] = np.array(ROUND_TRIPS["dobsmc"].replace(dt=5e-4).to_toml())


LOAD_CHECKS = [
    (_nan_at("eta", (3, 1)), "eta: holds NaN or inf; a result's records are finite"),
    (
        _set("peak_error", np.array([np.inf, 0.1, 0.1])),
        "peak_error: must be finite under status 'ok', got [inf, 0.1, 0.1]",
    ),
    (_swap_t, "t: must increase, got t[1] = 0.014 then t[2] = 0.007"),
    (_set("status", np.array("great")), "status: expected one of ['ok', 'diverged'], got 'great'"),
    (_set("steps", np.array(-1, dtype=np.int64)), "steps: must be >= 0, got -1"),
    (_other_scenario, "steps: the scenario's run takes 4000 steps, got 2000"),
    (_set("status_time", np.array([1.0])), "status_time: must be empty when ok, got 1.0"),
    (lambda d: d.pop("control_effort"), "missing key 'control_effort'"),
    (lambda d: d.pop("observer_error"), "missing key 'observer_error'"),
    (
        _set("eta", np.zeros((287, 3))),
        "eta: the first sample does not match the scenario's initial state "
        "[30.0, 0.0, 1.5707963267948966, 3.0, 0.0, 0.0]",
    ),
]


@pytest.mark.parametrize(("change", "message"), LOAD_CHECKS)
def test_load_result_checks_its_file_and_names_the_field(tmp_path, change, message) -> None:
    path = _tampered(tmp_path, change)
    _raises(ConfigurationError, f"{path}: {message}", usvcore.load_result, path)


def test_text_and_npy_files_are_not_result_files(tmp_path) -> None:
    text = tmp_path / "notes.txt"
    text.write_text("hello\n")
    npy = tmp_path / "a.npy"
    np.save(npy, np.zeros(3))
    for path in (text, npy):
        _raises(
            ConfigurationError,
            f"{path}: not a usvcore result file (an NPZ archive written by SimulationResult.save)",
            usvcore.load_result,
            path,
        )
    _raises(
        ConfigurationError,
        f"{tmp_path / 'none.npz'}: cannot read the file (No such file or directory)",
        usvcore.load_result,
        tmp_path / "none.npz",
    )


# -- foreign exceptions -------------------------------------------------------------------------

HEAD = 'usvcore_scenario = 1\ntrajectory = "SET1"\ncontroller = "pid"\n'


def test_toml_overflow_and_recursion_are_usvcore_errors(tmp_path) -> None:
    big = "9" * 400
    _raises(
        ConfigurationError,
        "scenario: dt: expected a number a float can hold (at most 1.8e308 in magnitude; inf "
        "for no limit), got " + "9" * 77 + "...",
        Scenario.from_toml,
        HEAD + f"dt = {big}\n",
    )
    _raises(
        ConfigurationError,
        "scenario: initial_state[2]: expected a number a float can hold (at most 1.8e308 in "
        "magnitude; inf for no limit), got " + "9" * 77 + "...",
        Scenario.from_toml,
        HEAD + f"initial_state = [0, 0, {big}, 0, 0, 0]\n",
    )
    _raises(
        ConfigurationError,
        "scenario: not a scenario: arrays or tables nested too deeply for TOML's reader",
        Scenario.from_toml,
        HEAD + "initial_state = " + "[" * 5000 + "]" * 5000 + "\n",
    )
    _raises(
        TypeError,
        "scenario: initial_state[0]: expected a float, got "
        + "[" * 15
        + "a value nested more than 16 deep"
        + "]" * 15,
        Scenario.from_toml,
        HEAD + "initial_state = " + "[" * 50 + "]" * 50 + "\n",
    )
    deep = _tampered(
        tmp_path,
        _set("scenario", np.array(HEAD + "initial_state = " + "[" * 5000 + "]" * 5000 + "\n")),
    )
    _raises(
        ConfigurationError,
        f"{deep}: scenario: not a scenario: arrays or tables nested too deeply for TOML's reader",
        usvcore.load_result,
        deep,
    )
    path = tmp_path / "deep.toml"
    path.write_text(HEAD + "initial_state = " + "[" * 5000 + "]" * 5000 + "\n")
    out = _cli("simulate", "--scenario", str(path))
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr == (
        f"usvcore: error: {path}: not a scenario: arrays or tables nested too deeply for TOML's "
        "reader\n"
    )


def test_a_trajectory_subclass_without_t_final() -> None:
    class NoEnd(usvcore.Trajectory):
        name = "no end"
        eta0 = np.zeros(3)
        nu0 = np.zeros(3)

        def evaluate(self, t):
            z = np.zeros((np.atleast_1d(t).size, 3))
            return z, z, z

    message = (
        "trajectory.t_final: NoEnd has no attribute 't_final'; a Trajectory subclass must set "
        "name (str), t_final (s), eta0 and nu0 (3 values each)"
    )
    _raises(TypeError, message, usvcore.simulate, NoEnd(), "pid")
    _raises(TypeError, message, Scenario, NoEnd(), "pid")


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "usvcore", *args], capture_output=True, text=True, check=False
    )


def test_cli_refuses_unwritable_outputs_before_the_run(tmp_path) -> None:
    missing = tmp_path / "no" / "such" / "dir"
    for option, name in (("--out", "r.npz"), ("--save-scenario", "s.toml")):
        out = _cli("simulate", "SET1", option, str(missing / name))
        assert out.returncode == 2 and out.stdout == ""  # nothing ran
        assert out.stderr == (
            f"usvcore: error: {option}: cannot write '{missing / name}' (No such file or "
            "directory)\n"
        )
    out = _cli("simulate", "SET1", "--out", str(tmp_path))
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr == f"usvcore: error: --out: '{tmp_path}' is a directory, not a file\n"
    assert main(["simulate", "SET1", "--t-final", "0.01", "--out", str(tmp_path / "ok.npz")]) == 0
    assert usvcore.load_result(tmp_path / "ok.npz").ok


def test_cli_reproduce_refuses_bad_dt_and_a_file_as_out(tmp_path, capsys) -> None:
    for dt in ("nan", "inf", "-1"):
        assert main(["reproduce", "--dt", dt, "--out", str(tmp_path / "rep")]) == 2
        said = {"nan": "must be finite, got NaN", "inf": "must be finite, got inf"}
        word = said.get(dt, "must be > 0, got -1")
        assert capsys.readouterr().err == f"usvcore: error: dt {word}\n"
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert main(["reproduce", "--out", str(afile)]) == 2
    assert (
        capsys.readouterr().err == f"usvcore: error: --out: '{afile}' is a file, not a directory\n"
    )
    assert main(["robustness", "--n", "1", "--out", str(afile)]) == 2
    assert (
        capsys.readouterr().err == f"usvcore: error: --out: '{afile}' is a file, not a directory\n"
    )
    from usvcore.paper.reproduce import reproduce

    _raises(ConfigurationError, f"out: '{afile}' is a file, not a directory", reproduce, afile)
    _raises(ConfigurationError, "workers: must be >= 1, got 0", reproduce, tmp_path, workers=0)


def test_cli_ctrl_c_in_robustness_is_one_line(tmp_path, capsys, monkeypatch) -> None:
    import usvcore.paper.robustness

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(usvcore.paper.robustness, "run_study", interrupted)
    assert main(["robustness", "--n", "2", "--out", str(tmp_path / "rob")]) == 130
    assert capsys.readouterr().err == "usvcore: interrupted (Ctrl-C)\n"


def test_cli_errors_are_one_line_with_status_2(tmp_path, capsys) -> None:
    assert main(["simulate", "SET1", "--dt", "nan"]) == 2
    assert capsys.readouterr().err == "usvcore: error: dt must be finite, got NaN\n"
    assert main(["simulate", "SET1", "--record-every", "0"]) == 2
    assert (
        capsys.readouterr().err
        == "usvcore: error: record_every: must be an integer >= 1 (and < 2**64), got 0\n"
    )
    with pytest.raises(SystemExit):
        main(["robustness", "--seed", "١٢"])
    assert capsys.readouterr().err.endswith(
        "argument --seed: expected an integer in ASCII digits, got '١٢'\n"
    )


# -- one bad run never sinks a batch ------------------------------------------------------------


def _line(t_end: float) -> usvcore.ArrayTrajectory:
    t = np.linspace(0.0, t_end, 51)
    return usvcore.ArrayTrajectory(t, np.column_stack([3.0 * t, 0.0 * t, 0.0 * t]), name="line")


class _NanAfter(usvcore.Trajectory):
    """A user trajectory whose evaluate returns NaN after t = 0.5 s."""

    name = "nan after 0.5 s"
    t_final = 1.0
    eta0 = np.zeros(3)
    nu0 = np.array([3.0, 0.0, 0.0])

    def evaluate(self, t):
        t = np.atleast_1d(t)
        eta = np.column_stack([3.0 * t, 0.0 * t, 0.0 * t])
        eta[t > 0.5, 1] = np.nan
        dot = np.tile([3.0, 0.0, 0.0], (t.size, 1))
        return eta, dot, np.zeros((t.size, 3))


def test_one_bad_run_does_not_sink_a_batch() -> None:
    ok = Scenario("SET1", "pid", t_final=0.5)
    short = Scenario(_line(5.0), "pid", t_final=10.0)
    nan = Scenario(_NanAfter(), "pid")
    batch = usvcore.simulate_batch([ok, short, nan, ok], metrics_only=False)
    assert batch.status.tolist() == ["ok", "failed", "failed", "ok"]
    span = "t_final: 10.0 s is after the end of trajectory 'line' (t = 5.0 s); use t_final <= 5.0 or a longer trajectory"
    assert batch.messages[1] == f"scenarios[1]: {span}"
    nan_msg = "trajectory: _NanAfter.evaluate returned nan in eta_d[:, 1] at t = 0.5005 s"
    assert batch.messages[2] == f"scenarios[2]: {nan_msg}"
    want = ok.run()
    assert batch.results is not None
    for i in (0, 3):
        np.testing.assert_array_equal(batch.results[i].eta, want.eta)
        assert batch.miac[i].tolist() == list(want.miac().values())
    # simulate refuses the same runs, the span before the run starts
    _raises(ConfigurationError, span, short.run)
    _raises(ConfigurationError, nan_msg, nan.run)


# -- messages -----------------------------------------------------------------------------------


def test_corrected_messages() -> None:
    _raises(
        ConfigurationError,
        "waves.tp: 1e-308 s puts the spectrum's band (0.5 to 3 times 2 pi / tp) beyond the "
        "largest float; tp must be > 1.05e-307 s",
        usvcore.Waves,
        0.03,
        1e-308,
    )
    _raises(
        ConfigurationError,
        "actuator.weights[0] must be > 0, got 0",
        usvcore.WaterJet,
        thrust_max=100.0,
        weights=[0, 0, 0],
    )
    _raises(
        ConfigurationError,
        "u0: the experiments start at u = u0, which must be below their divergence bound 1e+08 "
        "m/s, got 1e+300",
        usvcore.identify,
        u0=1e300,
    )
    _raises(
        ConfigurationError,
        "u0: the Jacobian of (3) at the equilibrium (8), u0 = 1e+300 m/s, overflows; use a "
        "speed the vessel can hold",
        usvcore.linearize,
        "paper",
        1e300,
    )
    res = usvcore.simulate("SET1", "pid", t_final=1.0, initial_state=[1e9, 0, 0, 0, 0, 0])
    assert repr(res) == (
        "SimulationResult(SET1, pid, t_final=1, samples=0, status='diverged', diverged at t = 0: "
        "|x| = 1.000e9 exceeded the divergence bound 1e8)"
    )


def test_refused_not_converted(tmp_path) -> None:
    _raises(
        TypeError,
        "initial_state: expected real numbers, got complex values (the imaginary part would be "
        "dropped)",
        usvcore.simulate,
        "SET1",
        "pid",
        initial_state=np.zeros(6) + 1j,
    )
    _raises(
        TypeError,
        "initial_state: expected a plain array of real numbers, got a masked array (its mask "
        "would be dropped); pass value.filled(...) or the unmasked part",
        usvcore.simulate,
        "SET1",
        "pid",
        initial_state=np.ma.masked_array(np.zeros(6), mask=[1, 0, 0, 0, 0, 0]),
    )
    _raises(
        TypeError,
        "scenario: seed: expected an integer, got '١٢'",
        Scenario.from_toml,
        HEAD + 'seed = "١٢"\n',
    )
    assert Scenario.from_toml(HEAD + 'seed = "12"\n').seed == 12
    _raises(
        TypeError,
        "actuator.max[0]: expected a float, got (1+0j)",
        usvcore.ForceLimits,
        max=np.array([1.0, 2.0, 3.0]) + 0j,
    )
    _raises(
        TypeError,
        "t must be a plain array, got a masked array (its mask would be lost)",
        usvcore.ArrayTrajectory,
        np.ma.masked_array([0.0, 1.0], mask=[0, 1]),
        np.zeros((2, 3)),
    )
    _raises(
        ConfigurationError,
        "record_every: expected at most 2**63 - 1 (a scenario file's largest integer), got "
        "9223372036854775808",
        Scenario,
        "SET1",
        "pid",
        record_every=2**63,
    )
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + HEAD.encode())
    assert usvcore.load_scenario(path) == Scenario("SET1", "pid")


def test_simulate_takes_the_keyword_set_of_runspec() -> None:
    import inspect

    from usvcore.spec import RunSpec

    params = inspect.signature(usvcore.simulate).parameters
    assert list(params) == list(RunSpec.fields())
    assert params["dt"].default == 1e-3 and params["dt"].kind is inspect.Parameter.KEYWORD_ONLY
    _raises(
        TypeError,
        "simulate: unexpected keyword argument 'dT'; expected one of ['vessel', 'disturbance', "
        "'dt', 't_final', 'initial_state', 'record_every', 'divergence_bound', "
        "'max_record_bytes', 'actuator', 'sampling', 'environment', 'seed', 'integrator']",
        usvcore.simulate,
        "SET1",
        "pid",
        dT=0.01,
    )
    res = usvcore.simulate("SET1", "pid", t_final=0.05)
    assert res.spec == Scenario("SET1", "pid", t_final=0.05)
    assert (res.dt, res.t_final, res.record_every) == (1e-3, 0.05, 1)


def test_reproduce_at_a_coarse_dt_writes_n_a_for_the_runs_that_diverged(tmp_path, capsys) -> None:
    # dt = 0.5 s is beyond RK4's stability limit for every main run: no numpy warning (they are
    # errors here), no misleading "nu: all values must be finite", the runs named instead.
    import json

    assert main(["reproduce", "--dt", "0.5", "--out", str(tmp_path)]) == 0
    runs = "SET1/C1, SET1/C2, SET1/C3, SET2/C1, SET2/C2, SET2/C3"
    err = capsys.readouterr().err
    assert err == f"note: at dt = 0.5 s these runs diverged (their numbers are n/a): {runs}\n"
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert f"**Diverged at dt = 0.5 s:** {runs}: these runs did not reach t_final" in report
    assert "| MIAC_x_e | n/a | 0.0066 |" in report
    results = json.loads((tmp_path / "results.json").read_text(encoding="utf-8"))
    assert results["miac"]["SET1"]["C3"] == {"x": None, "y": None, "psi": None}
    assert results["c1_heading"]["w3"] is None

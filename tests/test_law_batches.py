"""Runs of user laws and user trajectories in batches, tables and result files (issue 25): a user
callable that raises while a batch is prepared or fed fails its own run, not the batch;
``to_dict`` / ``to_dataframe`` describe a law; ``load_result(law=...)`` checks the law against
what the file records and refuses ``law=`` for a built-in run."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest
import usvcore
from usvcore.errors import ConfigurationError

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))

from c2_python_law import c2_law  # noqa: E402

numba = pytest.importorskip("numba")

from c3_compiled_law import c3_law  # noqa: E402

OK = usvcore.Scenario("SET1", "pid", t_final=0.1)


def _zero(t, eta, nu, ref, z):
    return np.zeros(3), np.zeros(1)


def _broken_start(eta0, nu0):
    return 1 / 0


def _no_args():
    return [0.0]


class _Boom(usvcore.Trajectory):
    """A user trajectory whose evaluate raises."""

    name, t_final = "boom", 0.1
    eta0 = np.zeros(3)
    nu0 = np.zeros(3)

    def evaluate(self, t):
        raise KeyError("no such segment")


START_RAISES = "initial_state: law 'start': initial_state(eta0, nu0) raised "
CASES = [
    (_broken_start, START_RAISES + "ZeroDivisionError('division by zero')", ZeroDivisionError),
    (
        _no_args,
        START_RAISES + "TypeError('_no_args() takes 0 positional arguments but 2 were given')",
        TypeError,
    ),
]


@pytest.mark.parametrize(("start", "message", "cause"), CASES)
def test_a_raising_initial_state_is_a_law_error_chained_to_the_users(start, message, cause):
    law = usvcore.PythonLaw(_zero, n_states=1, initial_state=start, name="start")
    with pytest.raises(usvcore.LawError, match=f"^{re.escape(message)}$") as info:
        usvcore.simulate("SET1", law, t_final=0.1)
    assert isinstance(info.value.__cause__, cause)
    assert isinstance(info.value, usvcore._core.LawError)


@pytest.mark.parametrize("run", [usvcore.simulate_batch, usvcore.sweep])
@pytest.mark.parametrize(("start", "message", "cause"), CASES)
def test_a_raising_initial_state_fails_only_its_run_of_a_batch(run, start, message, cause):
    law = usvcore.PythonLaw(_zero, n_states=1, initial_state=start, name="start")
    batch = run([OK, OK.replace(controller=law), OK])
    assert batch.status.tolist() == ["ok", "failed", "ok"]
    assert batch.messages == ("", f"scenarios[1]: {message}", "")
    assert np.isnan(batch.miac[1]).all()
    np.testing.assert_array_equal(batch.miac[0], batch.miac[2])


BOOM = "trajectory: _Boom.evaluate raised KeyError('no such segment') at the stage times 0 to 0.1 s"


def test_a_user_trajectory_that_raises_is_a_configuration_error_chained_to_it() -> None:
    with pytest.raises(ConfigurationError, match=f"^{re.escape(BOOM)}$") as info:
        usvcore.simulate(_Boom(), "pid")
    assert isinstance(info.value.__cause__, KeyError)


@pytest.mark.parametrize("run", [usvcore.simulate_batch, usvcore.sweep])
def test_a_user_trajectory_that_raises_fails_only_its_run_of_a_batch(run) -> None:
    batch = run([OK, usvcore.Scenario(_Boom(), "pid"), OK])
    assert batch.status.tolist() == ["ok", "failed", "ok"]
    assert batch.messages == ("", f"scenarios[1]: {BOOM}", "")


# -- tables of batches with laws -------------------------------------------------------------


def test_batch_columns_describe_python_and_compiled_laws_beside_built_in_controllers() -> None:
    python, compiled = c2_law(), c3_law()
    batch = usvcore.simulate_batch(
        [OK, OK.replace(controller=python), OK.replace(controller=compiled)]
    )
    cols = batch.to_dict()
    assert cols["controller"].tolist() == ["pid", "law", "law"]
    assert cols["controller.name"].tolist() == [None, "c2_python", "c3_compiled"]
    assert cols["controller.type"].tolist() == [None, "PythonLaw", "CompiledLaw"]
    np.testing.assert_array_equal(cols["controller.n_states"], [np.nan, 3.0, 3.0])
    params = [k for k in cols if k.startswith("controller.params[")]
    assert params == [f"controller.params[{i}]" for i in range(compiled.params.size)]
    np.testing.assert_array_equal(
        [cols[k][2] for k in params], compiled.params
    )  # the compiled law's own params
    assert all(np.isnan(cols[k][:2]).all() for k in params)
    np.testing.assert_array_equal(cols["controller.kp[0]"], [100.0, np.nan, np.nan])
    np.testing.assert_array_equal(cols["miac_x"], batch.miac[:, 0])
    pd = pytest.importorskip("pandas")
    frame = batch.to_dataframe()
    assert frame.shape == (3, len(cols))
    pd.testing.assert_frame_equal(frame, pd.DataFrame(cols))


@pytest.mark.parametrize("which", ["python", "compiled"])
def test_a_batch_of_laws_alone_has_integer_state_counts(which) -> None:
    law = c2_law() if which == "python" else c3_law()
    cols = usvcore.simulate_batch([OK.replace(controller=law)] * 2).to_dict()
    assert cols["controller.n_states"].dtype == np.int64
    assert cols["controller.n_states"].tolist() == [3, 3]
    assert cols["controller.type"].tolist() == [type(law).__name__] * 2
    assert ("controller.params[0]" in cols) == (which == "compiled")


# -- result files of laws --------------------------------------------------------------------


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("laws")
    out = {}
    for key, controller in (("python", c2_law()), ("compiled", c3_law()), ("pid", "pid")):
        out[key] = d / f"{key}.npz"
        usvcore.simulate("SET1", controller, t_final=0.1).save(out[key])
    return out


def _refused(path: Path, law, message: str, exc: type[Exception] = ConfigurationError) -> None:
    with pytest.raises(exc, match=f"^{re.escape(message)}$"):
        usvcore.load_result(path, law=law)


def test_result_files_record_the_laws_kind_states_and_params(files) -> None:
    with np.load(files["python"]) as npz:
        assert int(npz["law_n_states"]) == 3 and "law_params" not in npz.files
    with np.load(files["compiled"]) as npz:
        assert int(npz["law_n_states"]) == 3
        np.testing.assert_array_equal(npz["law_params"], c3_law().params)
    assert usvcore.load_result(files["python"], law=c2_law()).controller.name == "c2_python"
    assert usvcore.load_result(files["compiled"], law=c3_law()).controller.name == "c3_compiled"


def test_load_result_checks_the_law_against_the_file(files) -> None:
    py, cc = c2_law(), c3_law()
    held = f"law: {files['python']} holds a run of the user law 'c2_python' (PythonLaw)"
    _refused(
        files["python"],
        cc,
        f"{held}, whose code a result file cannot hold; pass it: load_result(path, law=...), "
        "got a law named 'c3_compiled'",
    )
    renamed = usvcore.CompiledLaw(cc._cfunc, n_states=3, params=cc.params, name="c2_python")
    _refused(files["python"], renamed, f"{held}, got a CompiledLaw of that name")
    fewer = usvcore.PythonLaw(py.fn, n_states=2, name="c2_python")
    _refused(files["python"], fewer, f"{held} with n_states = 3, got a law with n_states = 2")
    held = f"law: {files['compiled']} holds a run of the user law 'c3_compiled' (CompiledLaw)"
    _refused(
        files["compiled"],
        usvcore.PythonLaw(py.fn, n_states=3, name="c3_compiled"),
        f"{held}, got a PythonLaw of that name",
    )
    other = cc.with_params(cc.params * 2.0)
    _refused(
        files["compiled"],
        other,
        f"{held} with params[0] = {float(cc.params[0])!r}, got a law with params[0] = "
        f"{float(other.params[0])!r}",
    )
    # (with_params refuses params of another size for a law made with a LawParams)
    shorter = usvcore.CompiledLaw(
        cc._cfunc, n_states=3, params=cc.params[:5], initial_state=cc.initial_state, name=cc.name
    )
    _refused(files["compiled"], shorter, f"{held} with {cc.params.size} params, got a law with 5")


def test_load_result_refuses_a_law_for_a_built_in_run_and_a_non_law(files) -> None:
    _refused(
        files["pid"],
        c2_law(),
        f"law: {files['pid']} holds a run of the built-in controller 'pid', not of a user law; "
        "drop law=",
    )
    _refused(
        files["pid"],
        "pid",
        "law: expected a usvcore.PythonLaw or usvcore.CompiledLaw, got str",
        TypeError,
    )
    assert usvcore.load_result(files["pid"]).controller.kind == "pid"


def test_an_older_file_without_states_is_checked_by_name_and_kind(files, tmp_path) -> None:
    with np.load(files["compiled"]) as npz:
        arrays = {k: npz[k] for k in npz.files if k not in ("law_n_states", "law_params")}
    old = tmp_path / "old.npz"
    np.savez(old, **arrays)
    other = c3_law().with_params(c3_law().params * 2.0)
    assert usvcore.load_result(old, law=other).controller is other

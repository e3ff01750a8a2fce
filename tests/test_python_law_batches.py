"""Batches and sweeps of Python laws: a PythonLaw is called with the interpreter held, so runs of
Python laws on threads take turns. ``simulate_batch`` steps them on one thread by default and
warns (PythonLawSerialWarning) when threads > 1 are asked for two or more of them; ``sweep``
runs them on worker processes by default, refusing a law that cannot get there, and warns when
asked for threads or when a script calls it outside its ``__main__`` guard. The results equal
serial runs bit for bit everywhere."""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
import textwrap
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import usvcore
from usvcore.sweep import _is_main_guard

# The module (usvcore.sweep, the attribute, is the function).
sweep_module = sys.modules["usvcore.sweep"]

#: The law's calls made in this process (a run in a worker process adds nothing here).
CALLS: list[float] = []


def pd_law(t, eta, nu, ref, z):
    """A PD law at module level (it pickles by name)."""
    CALLS.append(t)
    return 50.0 * (ref[0] - eta) + 20.0 * (ref[1] - nu)


BASE = usvcore.Scenario("SET1", "pid", t_final=0.2)


def _laws(n: int, **kw) -> list[usvcore.Scenario]:
    law = usvcore.PythonLaw(pd_law, name="pd")
    return [BASE.replace(controller=law, dt=1e-3 * (k + 1), **kw) for k in range(n)]


def _warning(where: str, n: int, asked: str, advice: str) -> str:
    return (
        f"{where}: {n} runs use a PythonLaw, which is called with the Python interpreter held, "
        f"so on {asked} they run one at a time, and slower than on one thread; {advice}"
    )


BATCH_ADVICE = (
    "leave threads at its default to step them on one thread (the other runs on every core), "
    "run them on processes with usvcore.sweep, or write the law as a CompiledLaw"
)
SWEEP_ADVICE = (
    "leave threads at 1 and the executor at its default to run them on processes, or write the "
    "law as a CompiledLaw"
)


def _serial_warnings(f) -> list[warnings.WarningMessage]:
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        f()
    return [w for w in got if issubclass(w.category, usvcore.PythonLawSerialWarning)]


def _assert_same(batch: usvcore.BatchResult, scenarios: list[usvcore.Scenario]) -> None:
    assert batch.status.tolist() == ["ok"] * len(scenarios)
    assert batch.results is not None
    for got, s in zip(batch.results, scenarios, strict=True):
        one = s.run()
        assert got is not None
        for name in ("t", "eta", "nu", "tau"):
            np.testing.assert_array_equal(getattr(got, name), getattr(one, name))
        assert got.miac() == one.miac()


def test_the_warning_is_a_public_user_warning() -> None:
    assert issubclass(usvcore.PythonLawSerialWarning, UserWarning)
    assert usvcore.PythonLawSerialWarning is usvcore.errors.PythonLawSerialWarning
    assert "PythonLawSerialWarning" in usvcore.__all__


@pytest.mark.parametrize("threads", [2, 3])
def test_a_batch_of_python_laws_on_threads_warns_with_its_message(threads) -> None:
    scenarios = _laws(2) + [BASE]
    got = _serial_warnings(lambda: usvcore.simulate_batch(scenarios, threads=threads))
    assert [str(w.message) for w in got] == [
        _warning("simulate_batch", 2, f"threads={threads}", BATCH_ADVICE)
    ]
    assert got[0].filename == __file__  # it points at the caller's line


def test_no_warning_where_the_runs_do_not_take_turns() -> None:
    numba = pytest.importorskip("numba")

    @numba.cfunc(usvcore.LAW_SIGNATURE)
    def pd_c(t, eta, nu, ref, z, params, tau, z_dot, d_hat):
        for j in range(3):
            tau[j] = 50.0 * (ref[j] - eta[j]) + 20.0 * (ref[3 + j] - nu[j])

    compiled = usvcore.CompiledLaw(pd_c)
    cases = {
        "threads=1": (_laws(3), 1),
        "default threads": (_laws(3), None),
        "one Python law": (_laws(1) + [BASE, BASE], 2),
        "compiled laws": ([BASE.replace(controller=compiled)] * 3, 2),
        "built-in controllers": ([BASE, BASE.replace(controller="dobsmc")], 2),
    }
    for name, (scenarios, threads) in cases.items():
        got = _serial_warnings(lambda s=scenarios, t=threads: usvcore.simulate_batch(s, threads=t))
        assert got == [], name


def test_default_threads_step_python_laws_apart_and_equal_serial_runs() -> None:
    # Python laws among built-in runs: stepped on one thread apart from them, results unchanged.
    scenarios = [BASE, *_laws(2), BASE.replace(controller="dobsmc"), *_laws(1, t_final=0.3)]
    batch = usvcore.simulate_batch(scenarios, metrics_only=False)
    _assert_same(batch, scenarios)
    with pytest.warns(usvcore.PythonLawSerialWarning):
        asked = usvcore.simulate_batch(scenarios, threads=2, metrics_only=False)
    _assert_same(asked, scenarios)  # the threads asked for are used, with the same results


def test_the_progress_text_says_how_many_runs_are_of_python_laws(capsys) -> None:
    usvcore.simulate_batch([*_laws(2), BASE], progress=True)
    err = capsys.readouterr().err
    assert "simulate_batch (3 runs; 2 of Python laws, one at a time)" in err
    assert "500/500" in err  # 200 + 100 steps of the laws (dt 1e-3, 2e-3), 200 of the pid


def test_a_sweep_asked_for_threads_for_python_laws_warns() -> None:
    scenarios = _laws(3)
    got = _serial_warnings(lambda: usvcore.sweep(scenarios, threads=2, progress=False))
    assert [str(w.message) for w in got] == [_warning("sweep", 3, "threads=2", SWEEP_ADVICE)]
    assert got[0].filename == __file__
    with ThreadPoolExecutor(2) as pool:
        got = _serial_warnings(lambda: usvcore.sweep(scenarios, executor=pool, progress=False))
    assert [str(w.message) for w in got] == [
        _warning("sweep", 3, "a thread pool of 2 workers", SWEEP_ADVICE)
    ]
    with ThreadPoolExecutor(1) as pool:
        assert _serial_warnings(lambda: usvcore.sweep(scenarios, executor=pool)) == []
    # Short Python-law sweeps stay on threads (below PROCESS_MIN_LAW_STEPS), without a warning.
    assert _serial_warnings(lambda: usvcore.sweep(scenarios, progress=False)) == []


@pytest.fixture
def processes_for_any_length(monkeypatch):
    monkeypatch.setattr(sweep_module, "PROCESS_MIN_LAW_STEPS", 0)
    if usvcore.batch.default_threads() < 2:
        pytest.skip("a sweep runs on processes only on more than one core")


def test_a_sweep_of_python_laws_runs_on_processes_and_equals_serial_runs(
    processes_for_any_length,
) -> None:
    scenarios = _laws(4)
    CALLS.clear()
    swept = usvcore.sweep(scenarios, metrics_only=False, progress=False)
    assert CALLS == []  # no call of the law in this process: the runs were elsewhere
    _assert_same(swept, scenarios)
    assert CALLS  # the serial runs of _assert_same, here


def test_a_law_that_does_not_pickle_is_refused_saying_what_to_do(
    processes_for_any_length,
) -> None:
    law = usvcore.PythonLaw(lambda t, eta, nu, ref, z: np.zeros(3), name="zero")
    scenarios = [BASE, BASE.replace(controller=law), BASE.replace(controller=law)]
    with pytest.raises(TypeError) as info:
        usvcore.sweep(scenarios)
    text = str(info.value)
    assert text.startswith(
        "scenarios[1]: the PythonLaw 'zero' cannot be sent to the worker processes on which "
        "sweep runs Python laws: it does not pickle ("
    )
    assert "<lambda>" in text
    assert text.endswith(
        "). Define its function (and a callable initial_state) at module level in a file (a "
        "lambda or a function defined inside another does not pickle), or run it in this "
        "process, one run at a time, with executor=concurrent.futures.ThreadPoolExecutor(1)"
    )
    with ThreadPoolExecutor(1) as pool:  # what the message offers works
        assert usvcore.sweep(scenarios, executor=pool).status.tolist() == ["ok"] * 3


def _run_script(tmp_path: Path, body: str, *args: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    if args:
        return subprocess.run(
            [sys.executable, *args, textwrap.dedent(body)],
            capture_output=True,
            text=True,
            env=env,
            cwd=tmp_path,
            timeout=300,
        )
    script = tmp_path / "sweep_script.py"
    script.write_text(textwrap.dedent(body))
    return subprocess.run(
        [sys.executable, str(script)],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=300,
    )


SCRIPT_HEAD = """\
import numpy as np
import sys
import usvcore

sys.modules["usvcore.sweep"].PROCESS_MIN_LAW_STEPS = 0
CALLS = []

def pd(t, eta, nu, ref, z):
    CALLS.append(t)
    return 50.0 * (ref[0] - eta) + 20.0 * (ref[1] - nu)

def scenarios():
    law = usvcore.PythonLaw(pd)
    return [usvcore.Scenario("SET1", law, t_final=0.1, dt=1e-3 * (k + 1)) for k in range(4)]

def check(res):
    serial = usvcore.simulate_batch(scenarios(), threads=1)
    assert res.status.tolist() == ["ok"] * 4 and np.array_equal(res.miac, serial.miac)
"""


def test_a_script_with_the_guard_runs_python_laws_on_processes(tmp_path) -> None:
    if usvcore.batch.default_threads() < 2:
        pytest.skip("a sweep runs on processes only on more than one core")
    body = SCRIPT_HEAD + textwrap.dedent(
        """
        if __name__ == "__main__":
            res = usvcore.sweep(scenarios(), progress=False)
            print("calls here:", len(CALLS))
            check(res)
        """
    )
    out = _run_script(tmp_path, body)
    assert out.returncode == 0, out.stderr
    assert out.stdout == "calls here: 0\n" and out.stderr == ""


def test_a_script_without_the_guard_runs_python_laws_here_and_says_why(tmp_path) -> None:
    if usvcore.batch.default_threads() < 2:
        pytest.skip("a sweep runs on processes only on more than one core")
    body = SCRIPT_HEAD + textwrap.dedent(
        """
        res = usvcore.sweep(scenarios(), progress=False)
        print("calls here:", len(CALLS) > 0)
        check(res)
        """
    )
    out = _run_script(tmp_path, body)
    assert out.returncode == 0, out.stderr
    assert out.stdout == "calls here: True\n"
    script = tmp_path / "sweep_script.py"
    message = _warning(
        "sweep",
        4,
        "threads of this process",
        f"worker processes cannot run them here: the script {script} calls sweep outside an "
        'if __name__ == "__main__": block (each worker would run the script again), so they run '
        "on one thread of this process. Put the script's work under that guard to run them on 2 "
        "processes",
    )
    line = body.splitlines().index("res = usvcore.sweep(scenarios(), progress=False)") + 1
    assert out.stderr.startswith(f"{script}:{line}: PythonLawSerialWarning: {message}\n")


def test_a_law_typed_at_the_prompt_is_refused_saying_what_to_do(tmp_path) -> None:
    if usvcore.batch.default_threads() < 2:
        pytest.skip("a sweep runs on processes only on more than one core")
    body = SCRIPT_HEAD + textwrap.dedent(
        """
        try:
            usvcore.sweep(scenarios(), progress=False)
        except TypeError as exc:
            print(exc)
        """
    )
    out = _run_script(tmp_path, body, "-c")
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith(
        "scenarios[0]: the PythonLaw 'pd' cannot be sent to the worker processes on which sweep "
        "runs Python laws: its function is defined in an interactive session (__main__), where "
        "worker processes cannot import it. Define its function"
    )


@pytest.mark.parametrize(
    ("source", "guard"),
    [
        ('if __name__ == "__main__":\n    pass', True),
        ("if '__main__' == __name__:\n    pass", True),
        ('if __name__ != "__main__":\n    pass', False),
        ('if name == "__main__":\n    pass', False),
        ('if __name__ == "__main__" == x:\n    pass', False),
        ("x = 1", False),
    ],
)
def test_the_main_guard_is_recognised(source, guard) -> None:
    assert _is_main_guard(ast.parse(source).body[0]) is guard


def test_a_sweep_of_built_in_controllers_is_unchanged() -> None:
    # No Python law: threads of this process, no warning, even with threads asked for.
    scenarios = [BASE, BASE.replace(controller="dobsmc")] * 2
    got = _serial_warnings(lambda: usvcore.sweep(scenarios, threads=2, progress=False))
    assert got == []
    assert re.fullmatch(r"BatchResult\(4 runs: ok 4\)", repr(usvcore.sweep(scenarios)))


def push(t, eta, nu, ref, z):
    """A law under path guidance, at module level: a constant surge force."""
    CALLS.append(t)
    return np.array([10.0, 0.0, 0.0])


def _guided(n: int) -> list[usvcore.Scenario]:
    from usvcore.path_following import Los, PathFollowing, WaypointPath

    law = usvcore.PythonLaw(push)
    pf = PathFollowing(WaypointPath([[0, 0], [10, 0]]), Los(5.0), law=law)
    return [
        usvcore.Scenario(None, pf, vessel="cybership2", t_final=0.5, dt=0.01 * (k + 1))
        for k in range(n)
    ]


def test_a_python_law_under_path_guidance_counts_as_a_python_law() -> None:
    scenarios = _guided(2)
    got = _serial_warnings(lambda: usvcore.simulate_batch(scenarios, threads=2))
    assert [str(w.message) for w in got] == [
        _warning("simulate_batch", 2, "threads=2", BATCH_ADVICE)
    ]
    _assert_same(usvcore.simulate_batch(scenarios, metrics_only=False), scenarios)


def test_a_sweep_sends_a_python_law_under_guidance_to_processes(processes_for_any_length) -> None:
    scenarios = _guided(3)
    CALLS.clear()
    swept = usvcore.sweep(scenarios, metrics_only=False, progress=False)
    assert CALLS == []
    _assert_same(swept, scenarios)

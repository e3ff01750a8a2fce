"""What a new user meets first: the import (what it loads), dir(), the version, the CLI's
--quiet and progress bars, the sweep example of the README run as a script, the docstrings."""

from __future__ import annotations

import _thread
import importlib.metadata
import json
import re
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import pytest
import usvcore
from usvcore.controllers import _NAMES

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("scipy", "matplotlib", "cvxpy", "pandas", "control", "tomli_w", "tqdm")


def _python(code: str, **kwargs) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, **kwargs
    )


def test_import_loads_none_of_the_heavy_dependencies() -> None:
    out = _python(
        f"import json, sys, usvcore; print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    )
    assert json.loads(out.stdout) == []


def test_lazy_names_load_on_first_use() -> None:
    out = _python(
        "import json, sys, usvcore\n"
        "before = 'cvxpy' in sys.modules\n"
        "usvcore.observer_gain\n"
        "plots = usvcore.plots.plot_result\n"
        "traj = usvcore.ArrayTrajectory.from_arrays([0.0, 1.0, 2.0], [[0, 0, 0], [1, 0, 0], [2, 0, 0]])\n"
        "print(json.dumps([before, 'cvxpy' in sys.modules, 'matplotlib' in sys.modules,\n"
        "                  'scipy.interpolate' in sys.modules]))"
    )
    assert json.loads(out.stdout) == [False, True, True, True]


def test_dir_lists_the_lazy_names_and_no_stray_ones() -> None:
    names = dir(usvcore)
    for name in ("observer_gain", "certify", "Certificate", "design", "plots", "frames"):
        assert name in names, name
    assert "annotations" not in names
    assert names == sorted(names)
    for name in usvcore.__all__:
        assert name in names and getattr(usvcore, name) is not None, name
    with pytest.raises(AttributeError, match=r"^module 'usvcore' has no attribute 'nope'$"):
        usvcore.nope  # noqa: B018


def test_version_on_the_command_line_and_in_the_metadata() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "usvcore", "--version"], capture_output=True, text=True, check=True
    )
    assert out.stdout == f"usvcore {usvcore.__version__}\n"
    assert usvcore.__version__ == importlib.metadata.version("usvcore")


def test_simulate_docstring_names_every_controller() -> None:
    doc = usvcore.simulate.__doc__
    assert doc is not None
    for name in _NAMES:
        assert f'"{name}"' in doc, name
    for cls in ("DobSmc", "Pid", "Adsc", "OpenLoop"):
        assert f":class:`usvcore.{cls}`" in doc, cls


def test_quiet_prints_nothing(tmp_path, capsys) -> None:
    from usvcore.cli import main

    assert (
        main(["simulate", "SET1", "--t-final", "0.5", "-q", "--out", str(tmp_path / "r.npz")]) == 0
    )
    assert capsys.readouterr().out == ""
    assert (tmp_path / "r.npz").exists()
    assert main(["simulate", "SET1", "--t-final", "0.5"]) == 0
    assert "| x_e |" in capsys.readouterr().out


def _robustness(tmp_path: Path, *flags: str) -> tuple[str, str]:
    # stderr is a pipe here, as in a CI log; bytes decoded as they are (a redraw is a "\r").
    out = subprocess.run(
        [sys.executable, "-m", "usvcore", "robustness", "--n", "2", "--seed", "5"]
        + ["--out", str(tmp_path / "r"), *flags],
        capture_output=True,
        check=True,
    )
    return out.stdout.decode(), out.stderr.decode()


def test_robustness_draws_no_progress_bar_into_a_pipe_unless_asked(tmp_path) -> None:
    out, err = _robustness(tmp_path)
    assert "\r" not in err and "simulate_batch" not in err
    assert "runs in" in out
    out, err = _robustness(tmp_path, "--progress")
    assert "simulate_batch (6 runs)" in err and "\r" in err
    out, err = _robustness(tmp_path, "--quiet", "--progress")
    assert out == "" and err == ""
    assert (tmp_path / "r" / "report.md").exists()


def _readme_sweep_block() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    (block,) = [b for b in blocks if "usvcore.sweep(" in b]
    return block


def test_readme_sweep_example_runs_pasted_into_a_script(tmp_path) -> None:
    script = tmp_path / "example.py"
    # A plain script: no `if __name__ == "__main__":` guard; t_final shortened for the test.
    block = _readme_sweep_block().replace(
        'Scenario("SET1", "dobsmc")', 'Scenario("SET1", "dobsmc", t_final=2.0)'
    )
    assert "t_final=2.0" in block
    script.write_text(
        "import numpy as np\n"
        + textwrap.dedent(block)
        + "\nassert np.array_equal(b.miac, usvcore.simulate_batch(runs).miac)\nprint(len(b))\n",
        encoding="utf-8",
    )
    out = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "3"


def test_default_sweep_runs_on_threads_of_this_process() -> None:
    sc = [usvcore.Scenario("SET1", usvcore.DobSmc(k=4.0 + i), t_final=0.5) for i in range(6)]
    seen: set[str] = set()
    real = usvcore.sweep.__globals__["_run_chunk"]

    def spy(*args, **kwargs):
        seen.add(threading.current_thread().name)
        return real(*args, **kwargs)

    usvcore.sweep.__globals__["_run_chunk"] = spy
    try:
        res = usvcore.sweep(sc, chunk_size=2)
    finally:
        usvcore.sweep.__globals__["_run_chunk"] = real
    assert seen and all(name.startswith("usvcore-sweep") for name in seen)
    batch = usvcore.simulate_batch(sc)
    assert (res.miac == batch.miac).all() and res.scenarios == batch.scenarios


def test_ctrl_c_stops_a_threaded_sweep() -> None:
    # 300 SET1 runs of 300 s (90 M run-steps) take seconds even in lanes on 2 threads (full
    # length ones took 0.29 s on a Zen 5); Ctrl-C (here: interrupt_main) arrives after 0.2 s.
    sc = [usvcore.Scenario("SET1", "dobsmc", t_final=300.0, record_every=1000)] * 300
    timer = threading.Timer(0.2, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            usvcore.sweep(sc, chunk_size=10)
    finally:
        timer.cancel()
    # The pool made by sweep is shut down: none of its threads is left running.
    assert not [t for t in threading.enumerate() if t.name.startswith("usvcore-sweep")]


BAD_ARGUMENTS = [
    (["reproduce", "--dt", "-1"], "dt must be > 0, got -1"),
    (["reproduce", "--dt", "nan"], "dt must be finite, got NaN"),
    (
        ["robustness", "--n", "1", "--trajectory", "SET9"],
        "--trajectory: unknown trajectory 'SET9'; expected one of SET1, SET2 (case-insensitive)",
    ),
    (["robustness", "--n", "1", "--threads", "0"], "threads: must be >= 1, got 0"),
    (
        ["robustness", "--n", "1", "--control-period", "-1"],
        "--control-period: must be > 0, got -1",
    ),
    (
        ["robustness", "--n", "1", "--rate-limits", "-1", "1", "1"],
        "--rate-limits: X must be > 0, got -1",
    ),
    (["robustness", "--n", "0"], "n: expected an integer >= 1, got 0"),
]


@pytest.mark.parametrize(("argv", "message"), BAD_ARGUMENTS)
def test_a_bad_argument_leaves_no_out_directory_behind(tmp_path, capsys, argv, message) -> None:
    from usvcore.cli import main

    out = tmp_path / "deep" / "out"
    assert main([*argv, "--out", str(out)]) == 2
    assert capsys.readouterr().err == f"usvcore: error: {message}\n"
    assert not (tmp_path / "deep").exists()


def test_simulate_writes_no_scenario_for_a_run_it_refuses(tmp_path, capsys) -> None:
    from usvcore.cli import main

    saved, result = tmp_path / "s.toml", tmp_path / "r.npz"
    argv = ["simulate", "SET1", "--t-final", "1e9", "--save-scenario", str(saved)]
    assert main([*argv, "--out", str(result)]) == 2
    assert capsys.readouterr().err == (
        "usvcore: error: record_every: the run would record 1000000000001 samples "
        "(200000000000200 bytes), over the limit of 4294967296 bytes (max_record_bytes); use "
        "record_every >= 46567 or a shorter t_final\n"
    )
    assert list(tmp_path.iterdir()) == []
    assert main(["simulate", "SET1", "--t-final", "0.01", "--save-scenario", str(saved)]) == 0
    assert saved.exists()


#: The paper's studies moved to usvcore.paper; the old modules keep their public names for one
#: release: old module -> {name: the module of usvcore.paper that now has it}.
OLD_PATHS = {
    "reproduce": {
        "reproduce": "reproduce",
        "Reproduction": "reproduce",
        "build_results": "reproduce",
        "DELTAS": "_miac",
        "DTS": "_miac",
        "RK4_LIMIT": "reproduce",
        "ROBUST_WIDTH": "reproduce",
        "RECORD_EVERY": "reproduce",
        "PAPER_PERCENT_TEXT": "reproduce",
        "render_report": "reproduce_report",
        "diverged_runs": "reproduce_report",
        "PAPER_MIAC": "_miac",
        "PAPER_MIAC_PRINTED": "_miac",
        "CHANNELS": "_miac",
        "CONTROLLERS": "_miac",
        "SETS": "_miac",
        "fmt": "_miac",
        "committed_fit": "fit",
        "run_fit": "fit",
        "render_section": "fit_report",
    },
    "fit": {
        "fit_controller": "fit",
        "run_fit": "fit",
        "write_fit": "fit",
        "log_residual": "fit",
        "worst_factor": "fit",
        "default_reading": "fit",
        "NOT_SEARCHED": "fit",
        "Reading": "readings",
        "D_HAT0_READINGS": "readings",
        "RECORD_EVERY": "readings",
        "render_section": "fit_report",
        "jsonable": "_miac",
    },
    "robustness": {
        "run_study": "robustness",
        "StudySettings": "robustness",
        "LABELS": "robustness",
    },
    "robustness_report": {
        "write_report": "robustness_report",
        "report_markdown": "robustness_report",
    },
    "convergence": {"convergence_table": "convergence"},
}


@pytest.mark.parametrize("old", sorted(OLD_PATHS))
def test_the_old_paths_of_the_paper_studies_still_work(old: str) -> None:
    import importlib

    module = importlib.import_module(f"usvcore.{old}")
    for name, new in OLD_PATHS[old].items():
        assert getattr(module, name) is getattr(
            importlib.import_module(f"usvcore.paper.{new}"), name
        ), name
    assert set(module.__all__) <= set(vars(module))
    # from usvcore.<old> import <name> works for every name it had before the move
    exec(f"from usvcore.{old} import {', '.join(OLD_PATHS[old])}", {})


def test_the_paper_subpackage_loads_on_first_use() -> None:
    out = _python(
        "import json, sys, usvcore\n"
        "before = [m for m in sys.modules if m.startswith('usvcore.paper')]\n"
        "usvcore.paper\n"
        "after = sorted(m for m in sys.modules if m.startswith('usvcore.paper'))\n"
        "print(json.dumps([before, after, 'matplotlib' in sys.modules]))"
    )
    assert json.loads(out.stdout) == [[], ["usvcore.paper"], False]

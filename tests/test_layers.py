"""The package's dependencies run one way (issue 12): no module imports one of a higher layer,
at any depth of the file (function-local and TYPE_CHECKING imports included), so there is no
import circle either."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
import usvcore

#: The package's sources: the source tree in an editable install, site-packages for a wheel.
PACKAGE = Path(usvcore.__file__).resolve().parent

#: 0 base, 1 model, 2 control, 3 simulation, 4 files, 5 studies, 6 CLI, 7 the package itself.
LAYERS: dict[str, int] = {
    "_core": 0,
    "_version": 0,
    "errors": 0,
    "_validate": 0,
    "_toml": 0,
    "_settings": 0,
    "plots": 0,
    "_plot_base": 0,
    "path_plots": 0,
    "animation": 0,
    "vessel": 1,
    "disturbance": 1,
    "environment": 1,
    "trajectory": 1,
    "actuators": 1,
    "linear": 1,
    "uncertainty": 1,
    "laws": 1,
    "law_params": 1,
    "controllers": 2,
    "path_following": 2,
    "surge_heading": 2,
    "design": 2,
    "_design_certificates": 2,
    "_design_lmis": 2,
    "_design_solve": 2,
    "sampling": 2,
    "spec": 3,
    "_resultformat": 3,
    "result": 3,
    "_run": 3,
    "simulation": 3,
    "identification": 3,
    "plant": 3,
    "control_step": 3,
    "frames": 3,
    "path_metrics": 3,
    "tables": 3,
    "scenario": 4,
    "_scenario_stages": 4,
    "resultfile": 4,
    "batch": 5,
    "sweep": 5,
    "reproduce": 5,
    "fit": 5,
    "robustness": 5,
    "robustness_report": 5,
    "stability": 5,
    "_stability_loop": 5,
    "convergence": 5,
    "paper": 5,
    "_pathfollow_cases": 5,
    "envs": 5,
    "pathfollow": 5,
    "cli": 6,
    "__main__": 6,
    "__init__": 7,
}


def _module(path: Path) -> str:
    """The top-level module of the package a file belongs to (``trajectory`` for its files)."""
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _imports(path: Path) -> set[str]:
    """The package's top-level modules a file imports (``from . import x`` counts as ``x``)."""
    depth = len(path.relative_to(PACKAGE).parts) - 1
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level == 0:
                parts = (node.module or "").split(".")
                if parts[0] != "usvcore":
                    continue
                rest = parts[1:]
            elif node.level == depth + 1:
                rest = (node.module or "").split(".") if node.module else []
            else:
                continue  # within a subpackage
            if rest:
                out.add(rest[0])
            else:
                out.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.Import):
            for a in node.names:
                parts = a.name.split(".")
                if parts[0] == "usvcore":
                    out.add(parts[1] if len(parts) > 1 else "__init__")
    return out


FILES = sorted(PACKAGE.rglob("*.py"))


def test_every_module_has_a_layer() -> None:
    assert {_module(p) for p in FILES} <= set(LAYERS)
    assert set(LAYERS) - {"_core"} <= {_module(p) for p in FILES}


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_imports_a_higher_layer(path: Path) -> None:
    here = _module(path)
    names = {n if n in LAYERS else "__init__" for n in _imports(path)}  # e.g. __version__
    above = sorted(n for n in names if LAYERS[n] > LAYERS[here])
    assert not above, f"{here} (layer {LAYERS[here]}) imports {above}"
    same = sorted(n for n in names if LAYERS[n] == LAYERS[here] and n != here)
    for other in same:  # within a layer, one way only
        files = [p for p in FILES if _module(p) == other]
        assert all(here not in _imports(p) for p in files), f"{here} <-> {other}"


def test_the_checker_sees_function_local_imports(tmp_path: Path) -> None:
    (tmp_path / "x.py").write_text("def f():\n    from .cli import main\n    return main\n")
    global PACKAGE
    saved, PACKAGE = PACKAGE, tmp_path
    try:
        assert _imports(tmp_path / "x.py") == {"cli"}
    finally:
        PACKAGE = saved

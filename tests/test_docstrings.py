"""Every public item of the covered modules has a numpydoc docstring with the sections it needs.

Checked by introspection (no docstring tool needed): a public function or method documents each
of its parameters under ``Parameters`` (and no parameter it does not have), has a ``Returns``
section when it returns something, and a ``Raises`` section, naming real exception classes,
when it raises: a ``raise`` in its body or in a private helper it calls (``_validate``'s
checks count as private helpers). A public class documents its constructor's parameters (and
what its constructor raises) in the class docstring, as numpydoc puts them; a public property
has a docstring.

To cover another module, add its name to ``COVERED_MODULES``.
"""

from __future__ import annotations

import ast
import builtins
import dataclasses
import doctest
import functools
import importlib
import inspect
import re
import textwrap
import types
from collections.abc import Callable, Iterator
from typing import Any

import pytest

COVERED_MODULES = [
    "usvcore.vessel",
    "usvcore.animation",
    "usvcore.law_params",
    "usvcore.envs",
    "usvcore.disturbance",
    "usvcore.environment",
    "usvcore.actuators",
    "usvcore.sampling",
    "usvcore.uncertainty",
    "usvcore.controllers",
    "usvcore.trajectory",
    "usvcore.trajectory._base",
    "usvcore.trajectory.arrays",
    "usvcore.trajectory.paper",
    "usvcore.trajectory.segments",
    "usvcore.simulation",
    "usvcore.result",
    "usvcore.batch",
    "usvcore.scenario",
    "usvcore.resultfile",
    "usvcore.spec",
    "usvcore.design",
    "usvcore._design_certificates",
    "usvcore.stability",
    "usvcore.linear",
    "usvcore.identification",
    "usvcore.paper.reproduce",
    "usvcore.paper.reproduce_report",
    "usvcore.paper.fit",
    "usvcore.paper.fit_report",
    "usvcore.paper.readings",
    "usvcore.paper.robustness",
    "usvcore.paper.robustness_report",
    "usvcore.sweep",
    "usvcore.paper.convergence",
    "usvcore.plots",
    "usvcore.frames",
    "usvcore.tables",
    "usvcore.errors",
    "usvcore.plant",
    "usvcore.control_step",
    "usvcore.envs._options",
    "usvcore.envs._tracking",
    "usvcore.envs.path_tracking",
    "usvcore.envs.vector",
    "usvcore.path_following",
    "usvcore.surge_heading",
    "usvcore.path_plots",
    "usvcore.path_metrics",
]

_HEADER = re.compile(r"^-{3,}$")


# --------------------------------------------------------------------------------------------
# reading a numpydoc docstring
# --------------------------------------------------------------------------------------------


def sections(doc: str | None) -> dict[str, list[str]]:
    """``{section title: its lines}`` of a numpydoc docstring; ``""`` holds the summary part."""
    lines = inspect.cleandoc(doc or "").splitlines()
    out: dict[str, list[str]] = {"": []}
    current = ""
    i = 0
    while i < len(lines):
        line = lines[i]
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if line.strip() and not line.startswith(" ") and _HEADER.match(nxt.strip()):
            current = line.strip()
            out[current] = []
            i += 2
            continue
        out[current].append(line)
        i += 1
    return out


def entry_names(lines: list[str]) -> list[str]:
    """The names an entry list declares: the unindented ``name : type`` lines (``a, b : t``
    declares both; a leading ``*`` or ``**`` is dropped)."""
    names = []
    for line in lines:
        if not line.strip() or line.startswith((" ", "\t")):
            continue
        head = line.split(" : ", 1)[0] if " : " in line else line
        names += [n.strip().lstrip("*") for n in head.split(",") if n.strip()]
    return names


# --------------------------------------------------------------------------------------------
# what an item needs
# --------------------------------------------------------------------------------------------


def _is_helper(obj: Any, caller: Callable[..., Any]) -> bool:
    """A private function (of the package or of the caller's module), or a check of
    ``usvcore._validate``: its raises count as its caller's."""
    if not isinstance(obj, types.FunctionType):
        return False
    module = getattr(obj, "__module__", "") or ""
    if module == "usvcore._validate":
        return True
    own = module.startswith("usvcore") or module == getattr(caller, "__module__", None)
    return own and obj.__name__.startswith("_")


def _source_tree(func: Callable[..., Any]) -> ast.AST | None:
    try:
        return ast.parse(textwrap.dedent(inspect.getsource(func)))
    except (OSError, TypeError):
        return None


def raises(
    func: Callable[..., Any], owner: type | None = None, seen: set[int] | None = None
) -> bool:
    """Whether ``func`` has a ``raise``, or calls a private helper (or ``self._x``) that does."""
    func = inspect.unwrap(func)
    seen = set() if seen is None else seen
    if id(func) in seen:
        return False
    seen.add(id(func))
    tree = _source_tree(func)
    if tree is None:
        return False
    globs = getattr(func, "__globals__", {})
    for node in ast.walk(tree):
        if isinstance(node, ast.Raise):
            return True
        if not isinstance(node, ast.Call):
            continue
        callee: Any = None
        if isinstance(node.func, ast.Name):
            callee = globs.get(node.func.id)
        elif (
            isinstance(node.func, ast.Attribute)
            and isinstance(node.func.value, ast.Name)
            and node.func.value.id in ("self", "cls")
            and node.func.attr.startswith("_")
            and owner is not None
        ):
            callee = inspect.getattr_static(owner, node.func.attr, None)
            callee = getattr(callee, "__func__", callee)
        if _is_helper(callee, func) and raises(callee, owner, seen):
            return True
    return False


def _returns_value(func: Callable[..., Any]) -> bool:
    ann = inspect.signature(func).return_annotation
    if ann is not inspect.Signature.empty:
        return ann not in (None, "None")
    tree = _source_tree(func)
    return tree is not None and any(
        isinstance(n, ast.Return) and n.value is not None for n in ast.walk(tree)
    )


def _parameters(func: Callable[..., Any], bound: bool) -> list[str]:
    params = list(inspect.signature(func).parameters.values())
    if bound and params:
        params = params[1:]  # self or cls
    return [p.name for p in params]


def _check_raises_names(where: str, lines: list[str], globs: dict[str, Any]) -> list[str]:
    """Each name under Raises must be an exception class: of the module, builtin or usvcore's."""
    errors = importlib.import_module("usvcore.errors")
    problems = []
    for name in entry_names(lines):
        exc = globs.get(name, getattr(builtins, name, getattr(errors, name, None)))
        if not (isinstance(exc, type) and issubclass(exc, BaseException)):
            problems.append(f"{where}: Raises names {name!r}, which is not an exception class")
    return problems


def check_function(
    where: str, func: Callable[..., Any], *, bound: bool = False, owner: type | None = None
) -> list[str]:
    """What the docstring of a function or method lacks (empty when it is complete)."""
    func = inspect.unwrap(func)
    doc = inspect.getdoc(func) if func.__doc__ else None
    if not doc or not doc.strip():
        return [f"{where}: no docstring"]
    secs = sections(doc)
    problems = []
    if not "".join(secs[""]).strip():
        problems.append(f"{where}: no summary line")
    params = _parameters(func, bound)
    documented = entry_names(secs.get("Parameters", []))
    if params and "Parameters" not in secs:
        problems.append(f"{where}: takes {params} but has no Parameters section")
    else:
        for p in params:
            if p not in documented:
                problems.append(f"{where}: parameter {p!r} is not under Parameters")
        for d in documented:
            if d not in params:
                problems.append(f"{where}: Parameters lists {d!r}, which it does not take")
    if _returns_value(func) and "Returns" not in secs and "Yields" not in secs:
        problems.append(f"{where}: returns a value but has no Returns section")
    if raises(func, owner):
        if "Raises" not in secs:
            problems.append(f"{where}: raises but has no Raises section")
    problems += _check_raises_names(where, secs.get("Raises", []), func.__globals__)
    return problems


def check_class(where: str, cls: type) -> list[str]:
    """What the class docstring lacks for its constructor (numpydoc documents it there)."""
    if not cls.__doc__ or not cls.__doc__.strip():
        return [f"{where}: no docstring"]
    secs = sections(cls.__doc__)
    problems = []
    init = cls.__dict__.get("__init__")
    if dataclasses.is_dataclass(cls):
        params = [f.name for f in dataclasses.fields(cls) if f.init]
    elif init is not None:
        params = _parameters(init, bound=True)
    else:
        params = []
    documented = entry_names(secs.get("Parameters", []))
    if params and "Parameters" not in secs:
        problems.append(f"{where}: its constructor takes {params} but it has no Parameters")
    else:
        for p in params:
            if p not in documented:
                problems.append(f"{where}: constructor parameter {p!r} is not under Parameters")
        for d in documented:
            if d not in params:
                problems.append(f"{where}: Parameters lists {d!r}, which the constructor lacks")
    builders = [cls.__dict__[n] for n in ("__init__", "__post_init__") if n in cls.__dict__]
    if any(raises(b, cls) for b in builders) and "Raises" not in secs:
        problems.append(f"{where}: its constructor raises but it has no Raises section")
    module = importlib.import_module(cls.__module__)
    problems += _check_raises_names(where, secs.get("Raises", []), vars(module))
    return problems


# --------------------------------------------------------------------------------------------
# the public items of a module
# --------------------------------------------------------------------------------------------


def public_items(module_name: str) -> Iterator[tuple[str, Callable[[], list[str]]]]:
    """``(qualified name, check)`` for each public class, function, method and property that
    ``module_name`` defines (its ``__all__`` if it has one, else the names without ``_``)."""
    module = importlib.import_module(module_name)
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n in vars(module) if not n.startswith("_")]
    for name in names:
        obj = getattr(module, name)
        if getattr(obj, "__module__", None) != module_name:
            continue  # imported: checked where it is defined
        where = f"{module_name}.{name}"
        if inspect.isclass(obj):
            yield where, functools.partial(check_class, where, obj)
            yield from _members(where, obj)
        elif inspect.isfunction(obj):
            yield where, functools.partial(check_function, where, obj)


def _members(where: str, cls: type) -> Iterator[tuple[str, Callable[[], list[str]]]]:
    for name, attr in vars(cls).items():
        if name.startswith("_"):
            continue
        w = f"{where}.{name}"
        if isinstance(attr, property):
            doc = attr.fget.__doc__ if attr.fget is not None else None
            yield w, functools.partial(lambda w, doc: [] if doc else [f"{w}: no docstring"], w, doc)
        elif isinstance(attr, functools.cached_property):
            doc = attr.func.__doc__
            yield w, functools.partial(lambda w, doc: [] if doc else [f"{w}: no docstring"], w, doc)
        elif isinstance(attr, (classmethod, staticmethod)):
            bound = isinstance(attr, classmethod)
            yield w, functools.partial(check_function, w, attr.__func__, bound=bound, owner=cls)
        elif inspect.isfunction(attr):
            yield w, functools.partial(check_function, w, attr, bound=True, owner=cls)


ITEMS = [item for m in COVERED_MODULES for item in public_items(m)]


@pytest.mark.parametrize(("where", "check"), ITEMS, ids=[w for w, _ in ITEMS])
def test_docstring_is_complete(where: str, check: Callable[[], list[str]]) -> None:
    problems = check()
    assert not problems, "\n".join(problems)


def test_every_covered_module_has_public_items() -> None:
    counts = {m: sum(1 for w, _ in ITEMS if w.startswith(m + ".")) for m in COVERED_MODULES}
    assert all(counts[m] > 0 for m in COVERED_MODULES), counts
    assert len(ITEMS) >= 80


@pytest.mark.parametrize("module_name", COVERED_MODULES)
def test_docstring_examples_run(module_name: str) -> None:
    """The ``>>>`` examples of the covered modules' docstrings give what they show."""
    module = importlib.import_module(module_name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(module, module_name, globs=vars(module).copy()):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed"


def test_some_covered_docstrings_have_examples() -> None:
    finder = doctest.DocTestFinder(exclude_empty=True)
    examples = sum(
        len(t.examples) for m in COVERED_MODULES for t in finder.find(importlib.import_module(m), m)
    )
    assert examples >= 4


# --------------------------------------------------------------------------------------------
# the checker itself finds what is missing
# --------------------------------------------------------------------------------------------


def _helper_that_raises(x: float) -> float:
    if x < 0:
        raise ValueError("negative")
    return x


def _undocumented(a: int, b: int) -> int:
    """Add.

    Parameters
    ----------
    a : int
    c : int
    """
    return a + _helper_that_raises(b)


def _documented(a: int, *rest: int) -> None:
    """Check.

    Parameters
    ----------
    a : int
    *rest : int

    Raises
    ------
    ValueError
        If ``a`` is negative.
    """
    if a < 0:
        raise ValueError("a")


def _wrong_raises() -> None:
    """Nothing.

    Raises
    ------
    NotAnError
    """


@dataclasses.dataclass(frozen=True)
class _Sample:
    """A sample.

    Parameters
    ----------
    x : float
    """

    x: float
    y: float = 0.0

    def __post_init__(self) -> None:
        if self.x < 0:
            raise ValueError("x")


def test_checker_reports_missing_sections() -> None:
    problems = check_function("f", _undocumented)
    assert "f: parameter 'b' is not under Parameters" in problems
    assert "f: Parameters lists 'c', which it does not take" in problems
    assert "f: returns a value but has no Returns section" in problems
    assert "f: raises but has no Raises section" in problems  # through the private helper
    assert len(problems) == 4
    assert check_function("g", _documented) == []
    assert check_function("h", _wrong_raises) == [
        "h: Raises names 'NotAnError', which is not an exception class"
    ]
    assert check_class("S", _Sample) == [
        "S: constructor parameter 'y' is not under Parameters",
        "S: its constructor raises but it has no Raises section",
    ]


def test_sections_and_entries() -> None:
    secs = sections(_documented.__doc__)
    assert list(secs) == ["", "Parameters", "Raises"]
    assert entry_names(secs["Parameters"]) == ["a", "rest"]
    assert entry_names(["a, b : (3,)", "    description", "thrust_rate, delta_rate : float"]) == [
        "a",
        "b",
        "thrust_rate",
        "delta_rate",
    ]

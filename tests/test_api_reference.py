"""The API reference documents every public name, each under a public path.

The reference is the ``::: dotted.name`` directives of ``docs/api/*.md``, which mkdocstrings
renders (``mkdocs.yml``). A directive on a class, function or attribute documents that object;
one on a module documents the module and the members mkdocstrings renders of it: those its
``members`` option lists, or without that option, as the site's settings have it
(``filters: ["!^_"]``, no submodules, no member without a docstring), the names the module
defines with a docstring and the names it imports and lists in ``__all__``.

Checked against that, read without building the site:

- every public name (``usvcore.__all__`` and ``dir(usvcore)``, the ``__all__`` of each public
  subpackage) has an entry under a public path (no component starting with ``_``) that is the
  same object under the same name;
- every public module has a directive of its own, or is one of :data:`NOT_IN_REFERENCE`;
- every directive and every ``members`` entry names something that exists;
- a directive on a private path shows no heading and no members (the prose of its docstring
  only), so that no private path appears as a heading of the reference;
- every public exception, and every subclass of ``usvcore.UsvcoreError``, is shown in a
  traceback under a public path that imports it (``__module__``), or is documented under one.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
import re
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import usvcore

pytest.importorskip("gymnasium")  # usvcore.envs, a public subpackage, needs it

ROOT = Path(__file__).resolve().parents[1]
API = ROOT / "docs" / "api"

#: Public modules the reference does not document with a directive of their own, and why.
NOT_IN_REFERENCE = {
    "usvcore": "its names are documented with the modules that define them",
    "usvcore.cli": "the command line, documented by `usvcore --help`",
    "usvcore.control_step": "its one name, ControlStepper, is documented with usvcore.plant",
    "usvcore.convergence": "old path of usvcore.paper.convergence, re-exporting its names",
    "usvcore.fit": "old path of usvcore.paper.fit, re-exporting its names",
    "usvcore.reproduce": "old path of usvcore.paper.reproduce, re-exporting its names",
    "usvcore.robustness": "old path of usvcore.paper.robustness, re-exporting its names",
    "usvcore.robustness_report": "old path of usvcore.paper.robustness_report, re-exporting",
}

_DIRECTIVE = re.compile(r"^::: +(\S+) *$")
_OPTION = re.compile(r"^\s+(\w+):\s*(.*?)\s*$")


@dataclass(frozen=True)
class Directive:
    where: str  # page:line
    path: str
    members: tuple[str, ...] | bool | None  # the ``members`` option (None: not given)
    show_root_heading: bool | None


def _value(text: str, where: str) -> tuple[str, ...] | bool:
    if text in ("true", "false"):
        return text == "true"
    if text.startswith("[") and text.endswith("]"):
        return tuple(n.strip().strip("'\"") for n in text[1:-1].split(",") if n.strip())
    raise ValueError(f"{where}: cannot read the option value {text!r}")


def parse_directives(text: str, page: str) -> list[Directive]:
    """The ``:::`` directives of a page (outside code fences) with their ``members`` and
    ``show_root_heading`` options."""
    lines = text.splitlines()
    found: list[Directive] = []
    fence = False
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.lstrip().startswith("```"):
            fence = not fence
        m = None if fence else _DIRECTIVE.match(line)
        i += 1
        if m is None:
            continue
        where = f"{page}:{i}"
        options: dict[str, tuple[str, ...] | bool] = {}
        while i < len(lines) and lines[i][:1] in (" ", "\t"):
            opt = _OPTION.match(lines[i])
            i += 1
            if opt is None or opt.group(1) not in ("members", "show_root_heading"):
                continue
            raw = opt.group(2)
            if raw == "":  # a YAML block list: "- name" lines
                items = []
                while i < len(lines) and lines[i].strip().startswith("- "):
                    items.append(lines[i].strip()[2:].strip().strip("'\""))
                    i += 1
                options[opt.group(1)] = tuple(items)
            else:
                options[opt.group(1)] = _value(raw, where)
        heading = options.get("show_root_heading")
        found.append(
            Directive(
                where,
                m.group(1),
                options.get("members"),
                heading if isinstance(heading, bool) else None,
            )
        )
    return found


def reference_directives() -> list[Directive]:
    return [
        d
        for page in sorted(API.glob("*.md"))
        for d in parse_directives(page.read_text(encoding="utf-8"), page.name)
    ]


def resolve(path: str) -> Any:
    """The object at a dotted path: the longest importable module, then attributes.
    LookupError when there is none."""
    parts = path.split(".")
    for k in range(len(parts), 0, -1):
        name = ".".join(parts[:k])
        try:
            obj: Any = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name is not None and (name == exc.name or name.startswith(exc.name + ".")):
                continue  # that module does not exist: try the attribute of a shorter one
            raise
        for attr in parts[k:]:
            if not hasattr(obj, attr):
                raise LookupError(f"{path}: {'.'.join(parts[:k])} has no {attr!r}")
            obj = getattr(obj, attr)
        return obj
    raise LookupError(path)


def is_private(path: str) -> bool:
    return any(part.startswith("_") for part in path.split("."))


def _targets(node: ast.stmt) -> list[str]:
    if isinstance(node, ast.Assign):
        return [t.id for t in node.targets if isinstance(t, ast.Name)]
    if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
        return [node.target.id]
    return []


def top_level(module: Any) -> tuple[set[str], set[str], set[str]]:
    """The names ``module``'s source defines at its top level (inside ``if``/``try`` blocks
    too): by a ``class`` or ``def`` statement, by an assignment, and the assigned ones with a
    docstring as griffe reads one (a ``#:`` comment on the line above, or a string after)."""
    source = inspect.getsource(module)
    lines = source.splitlines()
    defined: set[str] = set()
    assigned: set[str] = set()
    documented: set[str] = set()

    def visit(body: list[ast.stmt]) -> None:
        for k, node in enumerate(body):
            if isinstance(node, ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
                defined.add(node.name)
            names = _targets(node)
            assigned.update(names)
            if names:
                above = lines[node.lineno - 2].strip() if node.lineno >= 2 else ""
                after = body[k + 1] if k + 1 < len(body) else None
                string_after = (
                    isinstance(after, ast.Expr)
                    and isinstance(after.value, ast.Constant)
                    and isinstance(after.value.value, str)
                )
                if above.startswith("#:") or string_after:
                    documented.update(names)
            for field in ("body", "orelse", "finalbody"):
                if not isinstance(node, ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
                    visit(getattr(node, field, []) or [])
            for handler in getattr(node, "handlers", []) or []:
                visit(handler.body)

    visit(ast.parse(source).body)
    return defined, assigned, documented


def _has_docstrings(obj: Any) -> bool:
    if obj.__doc__:
        return True
    if inspect.isclass(obj):
        return any(
            getattr(v, "__doc__", None) for n, v in vars(obj).items() if not n.startswith("_")
        )
    return False


def rendered_members(module: Any) -> dict[str, Any]:
    """The members mkdocstrings renders of a module directive without a ``members`` option."""
    defined, assigned, documented_attrs = top_level(module)
    exported = set(getattr(module, "__all__", ()))
    out: dict[str, Any] = {}
    for name, obj in vars(module).items():
        if name.startswith("_") or inspect.ismodule(obj):
            continue
        code = inspect.isclass(obj) or inspect.isroutine(obj)
        if name in defined:  # a class or def statement
            shown = _has_docstrings(obj)
        elif name in assigned:  # griffe reads an attribute: its docstring is the source's
            shown = name in documented_attrs
        else:  # imported: shown when listed in __all__ (a class or function with a docstring)
            shown = name in exported and code and _has_docstrings(obj)
        if shown:
            out[name] = obj
    return out


@dataclass(frozen=True)
class Entry:
    path: str
    obj: Any
    where: str


def reference_entries() -> tuple[list[Entry], list[str]]:
    """What the reference documents, and the problems of directives naming nothing."""
    entries: list[Entry] = []
    problems: list[str] = []
    for d in reference_directives():
        try:
            obj = resolve(d.path)
        except LookupError as exc:
            problems.append(f"{d.where}: ::: {d.path} names nothing ({exc})")
            continue
        entries.append(Entry(d.path, obj, d.where))
        if not inspect.ismodule(obj) or d.members is False or d.members == ():
            if isinstance(d.members, tuple):
                for name in d.members:
                    if not hasattr(obj, name):
                        problems.append(f"{d.where}: {d.path} has no member {name!r}")
            continue
        if isinstance(d.members, tuple):
            for name in d.members:
                if hasattr(obj, name):
                    entries.append(Entry(f"{d.path}.{name}", getattr(obj, name), d.where))
                else:
                    problems.append(f"{d.where}: {d.path} has no member {name!r}")
        else:
            for name, member in rendered_members(obj).items():
                entries.append(Entry(f"{d.path}.{name}", member, d.where))
    return entries, problems


def public_modules() -> list[str]:
    """``usvcore`` and every module under it with no component starting with ``_``."""
    names = ["usvcore"]
    for info in pkgutil.walk_packages(usvcore.__path__, "usvcore.", onerror=lambda _: None):
        if not is_private(info.name):
            names.append(info.name)
    return sorted(names)


def public_packages() -> list[str]:
    return [
        name
        for name in public_modules()
        if hasattr(importlib.import_module(name), "__path__")  # a package
    ]


def public_names(package: str) -> list[str]:
    """``usvcore``: its ``__all__`` and the non-module names of ``dir(usvcore)`` (the lazily
    loaded ones included); a subpackage: its ``__all__``, or without one its names not
    starting with ``_`` that are not modules."""
    module = importlib.import_module(package)
    names = set(getattr(module, "__all__", ()))
    if package == "usvcore" or not hasattr(module, "__all__"):
        names |= {
            n
            for n in dir(module)
            if not n.startswith("_")
            and not inspect.ismodule(getattr(module, n))
            and n != "annotations"  # from __future__ import annotations
        }
    return sorted(names)


def undocumented(entries: list[Entry]) -> tuple[list[str], list[str]]:
    """The public names with no entry (same object, same name), and those documented only
    under a private path."""
    missing: list[str] = []
    private: list[str] = []
    for package in public_packages():
        module = importlib.import_module(package)
        for name in public_names(package):
            obj = getattr(module, name)
            same = [e for e in entries if e.path.rsplit(".", 1)[-1] == name and e.obj is obj]
            if not same:
                missing.append(f"{package}.{name}")
            elif all(is_private(e.path) for e in same):
                private.append(f"{package}.{name} (as {', '.join(e.path for e in same)})")
    return missing, private


# --------------------------------------------------------------------------------------------
# the reader itself
# --------------------------------------------------------------------------------------------


def test_directives_are_read_with_their_options() -> None:
    page = textwrap.dedent(
        """\
        # A page

        ::: usvcore.errors
            options:
              members: [UsvcoreError, renamed]

        ```text
        ::: not.a.directive
        ```

        ::: usvcore.envs._tracking
            options:
              show_root_heading: false
              members: false

        ::: usvcore.vessel
            options:
              members:
                - Vessel
                - 'get_vessel'

        ::: usvcore.simulate
        """
    )
    got = parse_directives(page, "p.md")
    assert got == [
        Directive("p.md:3", "usvcore.errors", ("UsvcoreError", "renamed"), None),
        Directive("p.md:11", "usvcore.envs._tracking", False, False),
        Directive("p.md:16", "usvcore.vessel", ("Vessel", "get_vessel"), None),
        Directive("p.md:22", "usvcore.simulate", None, None),
    ]


def test_resolve_finds_modules_and_attributes_and_refuses_what_is_not_there() -> None:
    assert resolve("usvcore.envs") is importlib.import_module("usvcore.envs")
    assert resolve("usvcore.envs.EpisodeError") is usvcore.EpisodeError
    assert resolve("usvcore.laws.CompiledLaw.with_params") is usvcore.CompiledLaw.with_params
    with pytest.raises(LookupError, match=r"^usvcore\.laws\.Nope: usvcore\.laws has no 'Nope'$"):
        resolve("usvcore.laws.Nope")
    with pytest.raises(LookupError, match=r"usvcore has no 'nomodule'"):
        resolve("usvcore.nomodule.thing")


def test_rendered_members_follow_mkdocstrings_selection() -> None:
    laws = importlib.import_module("usvcore.laws")
    shown = rendered_members(laws)
    # defined here with a docstring (classes, functions, #: attributes)
    for name in ("PythonLaw", "CompiledLaw", "is_law", "LAW_SIGNATURE", "MAX_STATES"):
        assert name in shown, name
    # an assignment without a docstring (LawError = _core.LawError, Law = a union) is not
    # rendered, nor an imported name (ConfigurationError) that __all__ does not list
    for name in ("LawError", "Law", "ConfigurationError", "ctypes", "np"):
        assert name not in shown, name
    errors = importlib.import_module("usvcore.errors")
    # imported from the compiled core and listed in __all__: rendered
    assert {"ConfigurationError", "LawError", "UsvcoreError", "ATTRIBUTES"} <= set(
        rendered_members(errors)
    )


def test_the_check_reports_a_name_left_out_and_a_private_path() -> None:
    entries, problems = reference_entries()
    assert problems == []
    without = [e for e in entries if e.obj is not usvcore.CompiledLaw]
    missing, private = undocumented(without)
    assert "usvcore.CompiledLaw" in missing
    as_private = [
        Entry("usvcore.laws._hidden.CompiledLaw", usvcore.CompiledLaw, "p.md:1"),
        *without,
    ]
    missing, private = undocumented(as_private)
    assert "usvcore.CompiledLaw" not in missing
    assert "usvcore.CompiledLaw (as usvcore.laws._hidden.CompiledLaw)" in private


# --------------------------------------------------------------------------------------------
# the reference
# --------------------------------------------------------------------------------------------


def test_every_directive_names_something_that_exists() -> None:
    _, problems = reference_entries()
    assert not problems, "documented names that do not exist:\n" + "\n".join(problems)


def test_every_public_name_has_a_reference_entry_under_a_public_path() -> None:
    entries, _ = reference_entries()
    missing, private = undocumented(entries)
    assert not missing, "public names the API reference does not document:\n" + "\n".join(missing)
    assert not private, "public names documented only under a private path:\n" + "\n".join(private)


def test_the_user_law_api_is_in_the_reference() -> None:
    entries, _ = reference_entries()
    paths = {e.path for e in entries}
    for path in (
        "usvcore.laws.PythonLaw",
        "usvcore.laws.CompiledLaw",
        "usvcore.laws.LAW_SIGNATURE",
        "usvcore.laws.MAX_STATES",
        "usvcore.errors.LawError",
        "usvcore.envs.EpisodeError",
    ):
        assert path in paths, path
    # with_params is a method of CompiledLaw, rendered with it: public, with a docstring
    assert usvcore.CompiledLaw.with_params.__doc__


def test_every_public_module_has_a_directive_or_a_reason() -> None:
    documented = {d.path for d in reference_directives()}
    modules = public_modules()
    missing = [m for m in modules if m not in documented and m not in NOT_IN_REFERENCE]
    assert not missing, "public modules with no ::: directive:\n" + "\n".join(missing)
    stale = sorted(m for m in NOT_IN_REFERENCE if m not in modules or m in documented)
    assert not stale, f"NOT_IN_REFERENCE names modules that are gone or documented: {stale}"


def test_private_paths_show_no_heading_and_no_members() -> None:
    bad = [
        f"{d.where}: ::: {d.path}"
        for d in reference_directives()
        if is_private(d.path) and not (d.show_root_heading is False and d.members is False)
    ]
    assert not bad, (
        "directives on a private path must set show_root_heading: false and members: false:\n"
        + "\n".join(bad)
    )


def _subclasses(cls: type) -> set[type]:
    out: set[type] = set()
    for sub in cls.__subclasses__():
        out |= {sub} | _subclasses(sub)
    return out


def public_exceptions() -> dict[str, type]:
    """Every exception class that is a public name of a public module, and every subclass of
    ``usvcore.UsvcoreError`` once the public modules are imported, by where a user meets it."""
    found: dict[str, type] = {}
    for name in public_modules():
        module = importlib.import_module(name)
        for attr in getattr(module, "__all__", ()):
            obj = getattr(module, attr)
            if inspect.isclass(obj) and issubclass(obj, BaseException):
                found.setdefault(f"{obj.__module__}.{obj.__qualname__}", obj)
    for cls in _subclasses(usvcore.UsvcoreError) | {usvcore.UsvcoreError}:
        found.setdefault(f"{cls.__module__}.{cls.__qualname__}", cls)
    return found


def test_every_public_exception_shows_a_public_path() -> None:
    entries, _ = reference_entries()
    found = public_exceptions()
    assert {"usvcore.envs.EpisodeError", "usvcore.LawError", "usvcore.UsvcoreError"} <= set(found)
    bad = []
    for shown, cls in sorted(found.items()):
        try:
            importable = not is_private(cls.__module__) and resolve(shown) is cls
        except LookupError:
            importable = False
        public_entry = any(e.obj is cls and not is_private(e.path) for e in entries)
        if not (importable or public_entry):
            bad.append(shown)
    assert not bad, (
        "exceptions shown under a private path (or one that does not import them) and not "
        "documented under a public one:\n" + "\n".join(bad)
    )


def test_episode_error_is_importable_from_usvcore_and_usvcore_envs() -> None:
    envs = importlib.import_module("usvcore.envs")
    assert usvcore.EpisodeError is envs.EpisodeError
    assert issubclass(envs.EpisodeError, usvcore.UsvcoreError)
    assert f"{envs.EpisodeError.__module__}.{envs.EpisodeError.__qualname__}" == (
        "usvcore.envs.EpisodeError"
    )
    assert "EpisodeError" in dir(usvcore)
    # usvcore.envs needs the optional gymnasium: `from usvcore import *` must not import it
    assert "EpisodeError" not in usvcore.__all__
    from usvcore.errors import LawError

    assert LawError is usvcore.LawError

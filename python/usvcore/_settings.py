"""The Python face of the core's settings schema (``rust/core/src/schema``).

A setting class (``DobSmc``, ``Pid``, ...) is a frozen dataclass whose fields are the names of the
core's spec type. It declares no checks of its own: :func:`check` hands its fields to the core
once, at construction, and stores back what the core returns (the values normalised: a scalar
gain spread to 3 values, H as 3 rows, every default filled in), so a bad value is refused with the
core's message naming the parameter. :func:`default` gives a field the core's default (the paper's
values live in the core alone), and the class's scenario-file form is :func:`settings`, the same
normalised data.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from typing import Any

import numpy as np

from . import _core
from ._validate import frozen


@functools.cache
def defaults(kind: str) -> dict[str, Any]:
    """The core's default settings of the controller ``kind`` (read once)."""
    out: dict[str, Any] = _core.controller_defaults(kind)
    return out


def _python(value: Any) -> Any:
    """A value of the core's plain data as the dataclass holds it: lists as read-only arrays."""
    if isinstance(value, list):
        return frozen(np.array(value, dtype=np.float64))
    return value


@functools.cache
def _stage_defaults(what: str, required: tuple[tuple[str, Any], ...]) -> dict[str, Any]:
    out: dict[str, Any] = _core.check_setting(what, dict(required))
    return out


def stage_default(what: str, name: str, /, **required: Any) -> Any:
    """A stage setting's dataclass field whose default is the core's: the setting ``what``
    (``"wind"``, ``"waves.hull"``, ...) checked with only its ``required`` fields, its ``name``
    read back (the defaults live in the core alone: ``environment/settings.rs``)."""
    value = _stage_defaults(what, tuple(sorted(required.items())))[name]
    if isinstance(value, list):
        factory: Callable[[], Any] = functools.partial(_python, value)
        return dataclasses.field(default_factory=factory)
    return dataclasses.field(default=value)


def default(kind: str, name: str) -> Any:
    """A dataclass field whose default is the core's (a fresh read-only array, or a scalar)."""
    value = defaults(kind)[name]
    if isinstance(value, list):
        factory: Callable[[], Any] = functools.partial(_python, value)
        return dataclasses.field(default_factory=factory)
    return dataclasses.field(default=value)


def check(
    obj: Any, what: str = "controller", skip: tuple[str, ...] = (), open_: tuple[str, ...] = ()
) -> None:
    """Hand ``obj``'s fields (but ``skip``) to the core's checker of the setting ``what``
    (``"controller"``, ``"actuator"``, ``"sampling"``, ``"current"``, ``"wind"``,
    ``"wind.coefficients"``, ``"waves"``, ``"waves.hull"``) and store what it returns. A field
    holding a setting of its own (a wind's coefficients, a sea's hull) is handed over as that
    setting's checked data and kept as it is.

    A field of ``open_`` left None is not handed over (the core takes its default for the
    check) and stays None (a run fills it in, e.g. a water-jet's ``x_delta`` from the vessel).

    Raises what the core raises: :class:`usvcore.ConfigurationError` for a value outside its
    domain, ``TypeError`` for one of the wrong type, each naming ``<what>.<field>``.
    """
    kind = getattr(type(obj), "kind", None)
    data: dict[str, Any] = {} if kind is None else {"kind": kind}
    nested: set[str] = set()
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if f.name in skip or (f.name in open_ and value is None):
            continue
        if hasattr(value, "_settings"):  # a setting within this one (a wind's coefficients)
            data[f.name] = value._settings
            nested.add(f.name)
        else:
            data[f.name] = value
    checked = _core.check_setting(what, data)
    for name, value in checked.items():
        if name == "kind":  # handed over as it is, and named back unchanged
            continue
        if name in nested or (name in open_ and name not in data):
            continue
        object.__setattr__(obj, name, _python(value))
    object.__setattr__(obj, "_settings", checked)


def settings(obj: Any) -> dict[str, Any]:
    """``obj``'s settings as the core took them: ``kind`` and every field, as plain data."""
    out: dict[str, Any] = dict(obj._settings)
    return out

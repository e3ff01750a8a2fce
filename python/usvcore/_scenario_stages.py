"""Scenario-file tables of the optional stages: ``[actuator]``, ``[sampling]``,
``[environment.current]``, ``[environment.wind]`` (with ``[environment.wind.coefficients]``),
``[environment.waves]`` (with ``[environment.waves.hull]``) and the top-level ``seed``.

Each table holds the fields of its dataclass (:class:`usvcore.ForceLimits` /
:class:`usvcore.WaterJet` with ``kind = "forces"`` / ``"waterjet"``,
:class:`usvcore.SampledControl`,
:class:`usvcore.Current`, :class:`usvcore.Wind`, :class:`usvcore.WindCoefficients`,
:class:`usvcore.Waves`, :class:`usvcore.Hull`); missing optional keys take the defaults, unknown
keys are refused with their name. Absent tables mean the stage is off, so files without them are
the paper's runs.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .actuators import ForceLimits, WaterJet
from .environment import Current, Environment, Hull, Waves, Wind, WindCoefficients
from .errors import ConfigurationError
from .sampling import SampledControl


def _kwargs(t: Any, cls: type, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """Read the fields of dataclass ``cls`` from table ``t`` (a ``scenario._Table``)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.name in skip or f.name == "kind" and not f.init:
            continue
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if not t.has(f.name):
            if required:
                raise ConfigurationError(f"{t.key(f.name)}: missing key")
            t.raw(f.name, None)
            continue
        raw = t.raw(f.name)
        if isinstance(raw, str):
            out[f.name] = t.string(f.name)
        elif isinstance(raw, list):
            out[f.name] = t.array(f.name)
        elif isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise TypeError(f"{t.key(f.name)}: expected a number or an array, got {raw!r}")
        elif f.name == "n_components":
            out[f.name] = t.integer(f.name)
        else:
            out[f.name] = t.number(f.name)
    return out


def stages_from(top: Any, build: Any) -> dict[str, Any]:
    """The optional stages of a scenario document; ``build(key, make)`` prefixes errors."""
    out: dict[str, Any] = {"actuator": None, "sampling": None, "environment": None, "seed": 0}
    if top.has("seed"):
        raw = top.raw("seed")
        if isinstance(raw, str) and raw.isascii() and raw.isdigit():
            out["seed"] = int(raw)
        elif isinstance(raw, int) and not isinstance(raw, bool):
            out["seed"] = raw
        else:
            raise TypeError(f"seed: expected an integer, got {raw!r}")
    else:
        top.raw("seed", None)
    if top.has("actuator"):
        t = top.table("actuator")
        kind = t.string("kind")
        classes: dict[str, type] = {"forces": ForceLimits, "waterjet": WaterJet}
        if kind not in classes:
            raise ConfigurationError(
                f"{t.key('kind')}: expected 'forces' or 'waterjet', got {kind!r}"
            )
        cls = classes[kind]
        kw = _kwargs(t, cls)
        t.done()
        out["actuator"] = build(t.path, lambda: cls(**kw))
    else:
        top.raw("actuator", None)
    if top.has("sampling"):
        t = top.table("sampling")
        kw = _kwargs(t, SampledControl)
        t.done()
        out["sampling"] = build(t.path, lambda: SampledControl(**kw))
    else:
        top.raw("sampling", None)
    if top.has("environment"):
        e = top.table("environment")
        env: dict[str, Any] = {}
        if e.has("current"):
            t = e.table("current")
            kw_c = _kwargs(t, Current)
            t.done()
            env["current"] = build(t.path, lambda: Current(**kw_c))
        if e.has("wind"):
            t = e.table("wind")
            kw_w = _kwargs(t, Wind, skip=("coefficients",))
            if t.has("coefficients"):
                c = t.table("coefficients")
                kw_k = _kwargs(c, WindCoefficients)
                c.done()
                kw_w["coefficients"] = build(c.path, lambda: WindCoefficients(**kw_k))
            else:
                t.raw("coefficients", None)
            t.done()
            env["wind"] = build(t.path, lambda: Wind(**kw_w))
        if e.has("waves"):
            t = e.table("waves")
            kw_v = _kwargs(t, Waves, skip=("hull",))
            if "omega_range" in kw_v:
                kw_v["omega_range"] = tuple(float(x) for x in np.ravel(kw_v["omega_range"]))
            if t.has("hull"):
                h = t.table("hull")
                kw_h = _kwargs(h, Hull)
                h.done()
                kw_v["hull"] = build(h.path, lambda: Hull(**kw_h))
            else:
                t.raw("hull", None)
            t.done()
            env["waves"] = build(t.path, lambda: Waves(**kw_v))
        for name in ("current", "wind", "waves"):
            if name not in env:
                e.raw(name, None)
        e.done()
        out["environment"] = Environment(**env)
    else:
        top.raw("environment", None)
    return out


__all__ = ["stages_from"]

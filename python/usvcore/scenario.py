"""Scenarios: everything one run needs, as one frozen object that saves to and loads from TOML.

A :class:`Scenario` holds the trajectory, controller, vessel, disturbance and the integration and
recording settings of :func:`usvcore.simulate`; :meth:`Scenario.run` runs it. It pickles (for
batches and process pools) and round-trips through a TOML file bit for bit: every float is
written with ``repr``, which reads back to the same double, so a saved and loaded scenario runs
to the identical result.

File format (``usvcore_scenario = 1``)
--------------------------------------
Top-level keys: ``usvcore_scenario`` (format version, 1), ``dt``, ``record_every``,
``divergence_bound``, ``max_record_bytes`` and, optionally, ``t_final`` and ``initial_state``
(6 floats ``[x, y, psi, u, v, r]``; when absent, the trajectory's own) and ``integrator``
(``"rk4"`` when absent, or ``"euler"``). Then one entry each for
``trajectory``, ``controller``, ``vessel`` and ``disturbance``: a preset name (a string) or a
table::

    usvcore_scenario = 1
    dt = 0.001
    record_every = 10
    divergence_bound = 100000000.0
    max_record_bytes = 4294967296
    vessel = "paper"            # or "cybership2", or a [vessel] table of the 24 parameters + name
    disturbance = "paper"       # or "none", or [disturbance] with bias = [3], terms = [[5], ...]
    controller = "dobsmc"       # or "pid", "adsc", or a [controller] table (below)

    [trajectory]                # or trajectory = "SET1" / "SET2"
    kind = "segments"           # "preset" (with preset = "SET1"), "segments" or "arrays"
    start = [0.0, 0.0, 0.0]
    speed = 3.0

    [[trajectory.segments]]
    type = "line"
    length = 30.0

    [[trajectory.segments]]
    type = "arc"
    radius = 12.0
    angle = 1.5707963267948966

Tables: ``[controller]`` with ``kind = "dobsmc"`` takes ``k``, ``epsilon``, ``d_hat0`` (3 floats),
``h`` (3x3), ``delta``, ``form`` and an optional ``model`` (a vessel entry); with
``kind = "pid"``, ``kp``, ``kd``, ``ki`` and, optionally, ``integral_frame`` (``"earth"`` or
``"body"``), ``derivative`` (``"error"`` or ``"measurement"``) and ``xi0`` (3 floats); with
``kind = "adsc"`` (C1), ``a``, ``b``, ``gamma``
(3 floats), ``k_v``, ``k_c1``, ``k_c2``, ``d_w``, ``tau``; with ``kind = "open_loop"``, ``tau``
(3 floats). ``[vessel]`` takes the names of
:class:`usvcore.Vessel` (``m``, ``iz``, ... ``x_delta``), ``name`` and, optionally,
``coriolis_form`` (``"printed"`` when absent, or ``"symmetric"``). ``[disturbance]`` takes
``bias``, ``terms`` (rows ``[channel, kind, amplitude, omega, phase]``, kind 0 sin, 1 cos) and
``name``. ``[trajectory]`` with ``kind = "preset"`` takes ``preset``, ``name``, ``eta0``, ``nu0``;
``"segments"`` takes ``start``, ``speed``, ``t0``, ``name``, ``eta0``, ``nu0`` and
``[[trajectory.segments]]`` (``type = "line"`` with ``length``, ``type = "arc"`` with ``radius``
and ``angle``); ``"arrays"`` takes ``t``, ``eta_d``, ``eta_d_dot``, ``eta_d_ddot``, ``name``,
``eta0``, ``nu0`` (see :class:`usvcore.ArrayTrajectory`).

The optional stages beyond the paper (:func:`usvcore.simulate`'s ``actuator``, ``sampling``,
``environment`` and ``seed``) are the tables ``[actuator]`` (``kind = "forces"`` or
``"waterjet"`` and the fields of :class:`usvcore.ForceLimits` / :class:`usvcore.WaterJet`),
``[sampling]`` (:class:`usvcore.SampledControl`), ``[environment.current]``,
``[environment.wind]`` with ``[environment.wind.coefficients]``, ``[environment.waves]`` with
``[environment.waves.hull]``, and the integer ``seed``; absent, the stage is off (see
``usvcore._scenario_stages``).

Every key is checked: an unknown key, a missing one or a value of the wrong type raises
:class:`ConfigurationError` (``TypeError`` for a wrong type) whose message names the key, e.g.
``controller.delta``.
"""

from __future__ import annotations

import dataclasses
import os
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core
from ._scenario_stages import stages_from
from ._validate import _describe
from .controllers import CONTROLLER_KINDS, CONTROLLER_PRESETS, Controller
from .disturbance import Disturbance
from .errors import ConfigurationError, UsvcoreError
from .path_following import PathFollowing
from .simulation import SimulationResult, run_spec
from .spec import (
    _RUN_SCALARS,
    DIVERGENCE_BOUND,
    FORMAT_VERSION,
    TRAJECTORY_PRESETS,
    VESSEL_PRESETS,
    RunSpec,
)
from .trajectory import (
    Arc,
    ArrayTrajectory,
    Line,
    SegmentTrajectory,
    Trajectory,
)
from .vessel import Vessel

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib


@dataclass(frozen=True, eq=False)
class Scenario(RunSpec):
    """One run of :func:`usvcore.simulate`, as data that runs and saves: a
    :class:`usvcore.spec.RunSpec` (the fields, their defaults and checks are RunSpec's, the
    parameters of :func:`usvcore.simulate`) with file conversion.

    ``t_final`` and ``initial_state`` may stay None (the trajectory's own). Two scenarios are
    equal when they write the same file. :meth:`run` simulates; :meth:`to_toml` /
    :meth:`from_toml` and :meth:`save` / :meth:`load` convert.

    Parameters
    ----------
    trajectory : "SET1", "SET2" or Trajectory
        The reference (45)-(50) or any :class:`usvcore.Trajectory`.
    controller : "dobsmc" (C3), "pid" (C2), "adsc" (C1) or a controller object
    vessel : "paper", "cybership2" or Vessel
        The simulated plant.
    disturbance : "paper" (43), "none", None or Disturbance
    dt : float
        RK4 step (s).
    t_final : float, optional
        End time (s); None: the trajectory's own.
    initial_state : (6,), optional
        ``[x, y, psi, u, v, r]``; None: the trajectory's.
    record_every : int
        Record every k-th step (and always ``t_final``).
    divergence_bound : float
        A state entry beyond this magnitude stops the run with status ``"diverged"``.
    max_record_bytes : int
        Memory budget of the run's records and reference (bytes).
    actuator : ForceLimits or WaterJet, optional
    sampling : SampledControl or float (a period in s), optional
    environment : Environment, Current, Wind, Waves or a tuple of them, optional
    seed : int
        Seed of every random source.
    integrator : {"rk4", "euler"}
        The integration scheme (default ``"rk4"``; ``"euler"``: explicit Euler, first order).

    Raises
    ------
    ConfigurationError
        A bad value (checked by :class:`usvcore.spec.RunSpec`); the message names the parameter.
    TypeError
        A value of the wrong type; the message names the parameter.
    """

    @classmethod
    def of(cls, spec: RunSpec) -> Scenario:
        """The scenario of a :class:`usvcore.spec.RunSpec` (e.g. ``result.spec``).

        Parameters
        ----------
        spec : RunSpec

        Returns
        -------
        Scenario

        Raises
        ------
        TypeError
            ``spec`` is not a RunSpec.
        """
        if isinstance(spec, cls):
            return spec
        if not isinstance(spec, RunSpec):
            raise TypeError(f"spec: expected a usvcore RunSpec, got {type(spec).__name__}")
        return cls(**{name: getattr(spec, name) for name in RunSpec.fields()})

    # -- running --------------------------------------------------------------------------

    def simulate_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of :func:`usvcore.simulate` this scenario stands for.

        Returns
        -------
        dict of str to Any
            ``{field: value}`` for every field of :meth:`usvcore.spec.RunSpec.fields`, resolved
            objects (not preset names).
        """
        return {name: getattr(self, name) for name in RunSpec.fields()}

    def run(self) -> SimulationResult:
        """Simulate this scenario (:func:`usvcore.simulate` of its fields).

        Returns
        -------
        SimulationResult
        """
        return run_spec(self)

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Fields of :class:`usvcore.spec.RunSpec` and their new values.

        Returns
        -------
        Scenario
        """
        return dataclasses.replace(self, **changes)

    # -- conversion -----------------------------------------------------------------------

    @classmethod
    def from_dict(cls, doc: Any, *, source: str = "scenario") -> Scenario:
        """Build from plain data as :meth:`to_dict` writes it; every key is checked.

        Parameters
        ----------
        doc : mapping
            The document (as ``tomllib`` reads a scenario file).
        source : str
            Where it comes from; the errors start with it.

        Returns
        -------
        Scenario

        Raises
        ------
        ConfigurationError
            Unknown, missing or bad keys; the message names the key (prefixed by ``source``).
        TypeError
            A value of the wrong type; the message names the key.
        """
        try:
            return _scenario_from(_Table(doc, ""))
        except (UsvcoreError, TypeError) as exc:
            raise type(exc)(f"{source}: {exc}") from None

    @classmethod
    def from_toml(cls, text: str, *, source: str = "scenario") -> Scenario:
        """Parse TOML text (a leading UTF-8 byte-order mark is skipped).

        Parameters
        ----------
        text : str
        source : str
            Where it comes from; the errors start with it.

        Returns
        -------
        Scenario

        Raises
        ------
        ConfigurationError
            Not valid TOML, nested too deeply, or a bad key (see :meth:`from_dict`).
        TypeError
            ``text`` is not a str, or a value of the wrong type.
        """
        if not isinstance(text, str):
            raise TypeError(f"{source}: expected TOML text (str), got {_describe(text)}")
        text = text.removeprefix("\ufeff")  # a UTF-8 byte-order mark, as some editors write
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigurationError(f"{source}: not valid TOML: {exc}") from None
        except RecursionError:
            raise ConfigurationError(
                f"{source}: not a scenario: arrays or tables nested too deeply for TOML's reader"
            ) from None
        return cls.from_dict(doc, source=source)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`to_toml` to ``path``.

        Parameters
        ----------
        path : str or os.PathLike

        Raises
        ------
        ConfigurationError
            The trajectory cannot be written to a scenario file (a user Trajectory subclass).
        OSError
            The file cannot be written.
        """
        text = self.to_toml()
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Scenario:
        """Read a scenario file (UTF-8, a byte-order mark allowed).

        Parameters
        ----------
        path : str or os.PathLike

        Returns
        -------
        Scenario

        Raises
        ------
        ConfigurationError
            The file cannot be read or is not a valid scenario; the message names the file and
            the key.
        TypeError
            A value of the wrong type (naming the file and the key).
        """
        try:
            with open(path, "rb") as fh:
                raw = fh.read()
        except OSError as exc:
            raise ConfigurationError(f"scenario file {os.fspath(path)!r}: {exc.strerror}") from None
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ConfigurationError(f"{os.fspath(path)}: not UTF-8 text ({exc.reason})") from None
        return cls.from_toml(text, source=os.fspath(path))


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read a scenario file (:meth:`Scenario.load`).

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file (UTF-8, a byte-order mark allowed).

    Returns
    -------
    Scenario

    Raises
    ------
    ConfigurationError
        The file cannot be read or is not a valid scenario; the message names the file and the
        key.
    TypeError
        A value of the wrong type (naming the file and the key).
    """
    return Scenario.load(path)


# -- reading ----------------------------------------------------------------------------------

_MISSING = object()


def _type_name(value: Any) -> str:
    return f"{type(value).__name__} {_describe(value)}"


class _Table:
    """A table being read: typed getters that name the key, and a check for unknown keys."""

    def __init__(self, data: Any, path: str) -> None:
        if not isinstance(data, Mapping):
            raise TypeError(f"{path or 'scenario'}: expected a table, got {_type_name(data)}")
        self.data = data
        self.path = path
        self.used: set[str] = set()

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = _MISSING) -> Any:
        self.used.add(name)
        if name not in self.data:
            if default is _MISSING:
                raise ConfigurationError(f"{self.key(name)}: missing key")
            return default
        return self.data[name]

    def number(self, name: str, default: Any = _MISSING) -> Any:
        value = self.raw(name, default)
        if value is default and default is not _MISSING:
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TypeError(f"{self.key(name)}: expected a number, got {_type_name(value)}")
        _check_float_range(value, self.key(name))
        return float(value)

    def integer(self, name: str, default: Any = _MISSING) -> Any:
        value = self.raw(name, default)
        if value is default and default is not _MISSING:
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"{self.key(name)}: expected an integer, got {_type_name(value)}")
        return value

    def string(self, name: str, default: Any = _MISSING) -> Any:
        value = self.raw(name, default)
        if not isinstance(value, str):
            raise TypeError(f"{self.key(name)}: expected a string, got {_type_name(value)}")
        return value

    def array(self, name: str, default: Any = _MISSING) -> Any:
        """Nested lists of numbers (any shape; the constructor checks the shape)."""
        value = self.raw(name, default)
        if value is default and default is not _MISSING:
            return value
        _check_numbers(value, self.key(name))
        return (
            np.array(value, dtype=np.float64)
            if _rectangular(value)
            else _ragged(value, self.key(name))
        )

    def table(self, name: str) -> _Table:
        return _Table(self.raw(name), self.key(name))

    def done(self) -> None:
        unknown = [k for k in self.data if k not in self.used]
        if unknown:
            where = self.path or "scenario"
            raise ConfigurationError(
                f"{self.key(str(unknown[0]))}: unknown key in {where}; expected one of "
                f"{sorted(self.used)}"
            )


def _check_float_range(value: int | float, key: str) -> None:
    """An integer of the file that no float can hold (TOML integers are unbounded in Python)."""
    if isinstance(value, int) and abs(value) > _FLOAT_MAX:
        raise ConfigurationError(
            f"{key}: an integer of {len(str(abs(value)))} digits is too large for a float "
            "(over 1.8e308)"
        )


_FLOAT_MAX = int(np.finfo(np.float64).max)
#: Nesting of arrays in a scenario file beyond any field's (a (n, 3) array has depth 2).
_MAX_DEPTH = 4


def _check_numbers(value: Any, key: str, depth: int = 0) -> None:
    if isinstance(value, list):
        if depth >= _MAX_DEPTH:
            raise ConfigurationError(
                f"{key}: arrays nested more than {_MAX_DEPTH} deep; no field has that shape"
            )
        for i, v in enumerate(value):
            _check_numbers(v, f"{key}[{i}]", depth + 1)
    elif isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{key}: expected numbers, got {_type_name(value)}")
    else:
        _check_float_range(value, key)


def _rectangular(value: Any) -> bool:
    try:
        np.array(value, dtype=np.float64)
    except (ValueError, OverflowError):
        return False
    return True


def _ragged(value: Any, key: str) -> Any:
    raise ConfigurationError(
        f"{key}: expected a rectangular array of numbers, got {_describe(value)}"
    )


def _build(key: str, make: Callable[[], Any]) -> Any:
    """Run a constructor; its errors get the key in front unless they name it already."""
    try:
        return make()
    except (UsvcoreError, TypeError) as exc:
        msg = str(exc)
        if msg.startswith(key):
            raise
        raise type(exc)(f"{key}: {msg}") from None
    except OverflowError as exc:  # int too large for float
        raise ConfigurationError(f"{key}: {exc}") from None


def _scenario_from(top: _Table) -> Scenario:
    version = top.integer("usvcore_scenario")
    if version != FORMAT_VERSION:
        raise ConfigurationError(
            f"usvcore_scenario: this usvcore reads format {FORMAT_VERSION}, got {version}"
        )
    # The run's own scalars go to the core's run settings as the file has them (RunSpec).
    scalars = {k: top.raw(k) for k in _RUN_SCALARS if k != "seed" and top.has(k)}
    top.used.update(_RUN_SCALARS)
    vessel = _vessel_from(top, "vessel")
    disturbance = _disturbance_from(top)
    controller = _controller_from(top)
    trajectory = _trajectory_from(top)
    stages = stages_from(top, _build)
    top.done()
    return Scenario(
        trajectory=trajectory,  # type: ignore[arg-type]  # None: a path follower's (RunSpec)
        controller=controller,
        vessel=vessel,
        disturbance=disturbance,
        **scalars,
        **stages,
    )


def _preset(parent: _Table, name: str, presets: Mapping[str, Any], default: Any = _MISSING) -> Any:
    value = parent.raw(name, default)
    key = parent.key(name)
    if isinstance(value, str):
        if value not in presets:
            raise ConfigurationError(
                f"{key}: unknown preset {value!r}; expected one of {sorted(presets)} or a table"
            )
        return presets[value]
    if not isinstance(value, Mapping):
        raise TypeError(f"{key}: expected a preset name or a table, got {_type_name(value)}")
    return None


def fields_from(t: _Table, cls: type, **given: Any) -> Any:
    """The dataclass ``cls`` from its table ``t``, derived from its fields (the writer is
    ``spec.fields_doc``): each field its constructor takes is read as the file has it (numbers
    as floats, nested lists of numbers as arrays), a field the table leaves out takes the
    class's default, a required one left out is named, and an unknown key is refused. The
    constructor checks the values (the core's checks, for a vessel or a disturbance) and its
    errors get the table's key. ``given`` are fields already read (a trajectory's segments).
    """
    kwargs: dict[str, Any] = dict(given)
    for f in dataclasses.fields(cls):
        if not f.init or f.name in given:
            continue
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if not t.has(f.name):
            if required:
                t.raw(f.name)  # "missing key"
            continue
        value = t.raw(f.name)
        if isinstance(value, list):
            value = t.array(f.name)
        elif isinstance(value, int | float) and not isinstance(value, bool):
            value = t.number(f.name)
        kwargs[f.name] = value
    t.used.update(f.name for f in dataclasses.fields(cls) if f.init)  # the keys it expects
    t.done()
    return _build(t.path, lambda: cls(**kwargs))


def _vessel_from(parent: _Table, name: str) -> Vessel:
    preset = _preset(parent, name, VESSEL_PRESETS, "paper")
    if preset is not None:
        return preset()
    vessel: Vessel = fields_from(parent.table(name), Vessel)
    return vessel


def _disturbance_from(parent: _Table) -> Disturbance:
    presets = {"paper": Disturbance.paper, "none": Disturbance.none}
    preset = _preset(parent, "disturbance", presets, "paper")
    if preset is not None:
        return preset()
    disturbance: Disturbance = fields_from(parent.table("disturbance"), Disturbance)
    return disturbance


def _controller_from(parent: _Table) -> Controller:
    """A controller from its preset name or its settings table, checked by the core alone."""
    presets = {kind: CONTROLLER_KINDS[kind] for kind in CONTROLLER_PRESETS}
    preset = _preset(parent, "controller", presets)
    if preset is not None:
        return preset()
    t = parent.table("controller")
    fields = dict(t.data)
    t.used.update(fields)
    model = _vessel_from(t, "model") if fields.pop("model", None) is not None else None
    checked = _build(t.path, lambda: _core.check_setting("controller", fields))
    cls = CONTROLLER_KINDS[checked.pop("kind")]
    if cls is PathFollowing:  # nested settings: built from the core's checked data
        return _build(t.path, lambda: PathFollowing.from_settings(checked, model))
    if model is not None:
        checked["model"] = model
    return _build(t.path, lambda: cls(**checked))


def _trajectory_from(parent: _Table) -> Trajectory | None:
    if parent.data.get("trajectory") == "path":  # a path follower's: the path is the reference
        parent.used.add("trajectory")
        return None
    preset = _preset(parent, "trajectory", TRAJECTORY_PRESETS)
    if preset is not None:
        return preset()
    t = parent.table("trajectory")
    kind = t.string("kind")
    if kind == "preset":
        which = t.string("preset")
        if which not in TRAJECTORY_PRESETS:
            raise ConfigurationError(f"{t.key('preset')}: expected 'SET1' or 'SET2', got {which!r}")
        return fields_from(t, TRAJECTORY_PRESETS[which], name=t.string("name", which))
    if kind == "segments":
        return fields_from(t, SegmentTrajectory, segments=_segments_from(t))
    if kind == "arrays":
        return fields_from(t, ArrayTrajectory)
    raise ConfigurationError(
        f"{t.key('kind')}: expected 'preset', 'segments' or 'arrays', got {kind!r}"
    )


#: A segment's ``type`` in a scenario file.
SEGMENT_TYPES: dict[str, type] = {"line": Line, "arc": Arc}


def _segments_from(t: _Table) -> list[Line | Arc]:
    raw = t.raw("segments")
    key = t.key("segments")
    if not isinstance(raw, list):
        raise TypeError(f"{key}: expected an array of tables, got {_type_name(raw)}")
    if not raw:
        raise ConfigurationError(f"{key}: expected at least one segment, got none")
    out: list[Line | Arc] = []
    for i, item in enumerate(raw):
        s = _Table(item, f"{key}[{i}]")
        kind = s.string("type")
        if kind not in SEGMENT_TYPES:
            raise ConfigurationError(f"{s.key('type')}: expected 'line' or 'arc', got {kind!r}")
        out.append(fields_from(s, SEGMENT_TYPES[kind]))
    return out


__all__ = ["DIVERGENCE_BOUND", "FORMAT_VERSION", "Scenario", "load_scenario"]

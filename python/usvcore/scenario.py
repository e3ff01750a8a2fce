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
(6 floats ``[x, y, psi, u, v, r]``); when absent, the trajectory's own. Then one entry each for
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
``kind = "pid"``, ``kp``, ``kd``, ``ki``; with ``kind = "adsc"`` (C1), ``a``, ``b``, ``gamma``
(3 floats), ``k_v``, ``k_c1``, ``k_c2``, ``d_w``, ``tau``; with ``kind = "open_loop"``, ``tau``
(3 floats). ``[vessel]`` takes the names of
:class:`usvcore.Vessel` (``m``, ``iz``, ... ``x_delta``) and ``name``. ``[disturbance]`` takes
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
import functools
import os
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core, _toml
from ._scenario_stages import stages_doc, stages_from
from ._validate import _describe, frozen, positive_int, real, real_array
from .actuators import Actuator, check_actuator
from .controllers import Adsc, Controller, DobSmc, OpenLoop, Pid, get_controller
from .disturbance import Disturbance, get_disturbance
from .environment import Environment, _seed, get_environment
from .errors import ConfigurationError, UsvcoreError
from .laws import CompiledLaw, PythonLaw
from .sampling import SampledControl, check_sampling
from .trajectory import (
    Arc,
    ArrayTrajectory,
    Line,
    PaperSet1,
    PaperSet2,
    SegmentTrajectory,
    Trajectory,
    get_trajectory,
)
from .vessel import Vessel, get_vessel

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

#: Version of the scenario file format written by :meth:`Scenario.to_toml`.
FORMAT_VERSION = 1

#: Default divergence bound (same as :func:`usvcore.simulate`'s).
DIVERGENCE_BOUND = 1e8

_VESSEL_PRESETS = {"paper": Vessel.paper, "cybership2": Vessel.cybership2}
_TRAJ_PRESETS: dict[str, type[PaperSet1] | type[PaperSet2]] = {"SET1": PaperSet1, "SET2": PaperSet2}


@dataclass(frozen=True, eq=False)
class Scenario:
    """One run of :func:`usvcore.simulate`, as data.

    Parameters are those of :func:`usvcore.simulate`; names (``"SET1"``, ``"dobsmc"``,
    ``"paper"``, ...) are resolved to objects at construction, so every attribute is a validated
    object. ``t_final`` and ``initial_state`` may stay None (the trajectory's own).

    Two scenarios are equal when they write the same file. :meth:`run` simulates;
    :meth:`to_toml` / :meth:`from_toml` and :meth:`save` / :meth:`load` convert.
    """

    trajectory: Trajectory
    controller: Controller
    vessel: Vessel = "paper"  # type: ignore[assignment]
    disturbance: Disturbance = "paper"  # type: ignore[assignment]
    dt: float = 1e-3
    t_final: float | None = None
    initial_state: NDArray[np.float64] | None = None
    record_every: int = 1
    divergence_bound: float = DIVERGENCE_BOUND
    max_record_bytes: int = _core.DEFAULT_MAX_RECORD_BYTES
    actuator: Actuator | None = None
    sampling: SampledControl | None = None
    environment: Environment | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "actuator", check_actuator(self.actuator))
        set_(self, "sampling", check_sampling(self.sampling))
        set_(self, "environment", get_environment(self.environment))
        set_(self, "seed", _seed(self.seed))
        set_(self, "trajectory", get_trajectory(self.trajectory))
        set_(self, "controller", get_controller(self.controller))
        set_(self, "vessel", get_vessel(self.vessel))
        set_(self, "disturbance", get_disturbance(self.disturbance))
        set_(self, "dt", real("dt", self.dt, positive=True))
        if self.t_final is not None:
            set_(self, "t_final", real("t_final", self.t_final, positive=True))
        if self.initial_state is not None:
            set_(
                self,
                "initial_state",
                frozen(real_array("initial_state", self.initial_state, shape=(6,))),
            )
        set_(self, "record_every", positive_int("record_every", self.record_every))
        set_(
            self, "divergence_bound", real("divergence_bound", self.divergence_bound, positive=True)
        )
        set_(self, "max_record_bytes", positive_int("max_record_bytes", self.max_record_bytes))

    # -- running --------------------------------------------------------------------------

    def simulate_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of :func:`usvcore.simulate` this scenario stands for."""
        return {
            "trajectory": self.trajectory,
            "controller": self.controller,
            "vessel": self.vessel,
            "disturbance": self.disturbance,
            "dt": self.dt,
            "t_final": self.t_final,
            "initial_state": self.initial_state,
            "record_every": self.record_every,
            "divergence_bound": self.divergence_bound,
            "max_record_bytes": self.max_record_bytes,
            "actuator": self.actuator,
            "sampling": self.sampling,
            "environment": self.environment,
            "seed": self.seed,
        }

    def run(self) -> Any:
        """Simulate: ``usvcore.simulate(**self.simulate_kwargs())``, a SimulationResult."""
        from .simulation import simulate

        return simulate(**self.simulate_kwargs())

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    # -- conversion -----------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The scenario as plain data (the TOML document), floats exact.

        Raises
        ------
        ConfigurationError
            The trajectory is a user subclass that the file format cannot describe.
        """
        doc: dict[str, Any] = {"usvcore_scenario": FORMAT_VERSION, "dt": self.dt}
        if self.t_final is not None:
            doc["t_final"] = self.t_final
        if self.initial_state is not None:
            doc["initial_state"] = _floats(self.initial_state)
        doc["record_every"] = self.record_every
        doc["divergence_bound"] = self.divergence_bound
        doc["max_record_bytes"] = self.max_record_bytes
        doc["vessel"] = _vessel_doc(self.vessel)
        doc["disturbance"] = _disturbance_doc(self.disturbance)
        doc["controller"] = _controller_doc(self.controller)
        doc["trajectory"] = _trajectory_doc(self.trajectory)
        doc.update(stages_doc(self.actuator, self.sampling, self.environment, self.seed))
        return doc

    @classmethod
    def from_dict(cls, doc: Any, *, source: str = "scenario") -> Scenario:
        """Build from plain data as :meth:`to_dict` writes it; every key is checked.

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

    def to_toml(self) -> str:
        """The scenario as TOML text (format :data:`FORMAT_VERSION`)."""
        return _toml.dumps(
            self.to_dict(),
            header="usvcore scenario; load with usvcore.Scenario.load(path), "
            "run with `usvcore simulate --scenario FILE`",
        )

    @classmethod
    def from_toml(cls, text: str, *, source: str = "scenario") -> Scenario:
        """Parse TOML text; see :meth:`from_dict` for the errors."""
        if not isinstance(text, str):
            raise TypeError(f"{source}: expected TOML text (str), got {_describe(text)}")
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigurationError(f"{source}: not valid TOML: {exc}") from None
        return cls.from_dict(doc, source=source)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`to_toml` to ``path``."""
        text = self.to_toml()
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Scenario:
        """Read a scenario file; errors name the file and the key."""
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

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scenario):
            return NotImplemented
        try:
            return _canonical(self.to_dict()) == _canonical(other.to_dict())
        except ConfigurationError:
            return self is other

    __hash__ = None  # type: ignore[assignment]


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read a scenario file (:meth:`Scenario.load`)."""
    return Scenario.load(path)


# -- writing ----------------------------------------------------------------------------------


def _floats(a: ArrayLike) -> Any:
    return np.asarray(a, dtype=np.float64).tolist()


def _canonical(value: Any) -> Any:
    """Floats by their bits, so that equality is exact and NaN-safe."""
    if isinstance(value, float):
        return ("f", np.float64(value).tobytes())
    if isinstance(value, dict):
        return tuple(sorted((k, _canonical(v)) for k, v in value.items()))
    if isinstance(value, list):
        return tuple(_canonical(v) for v in value)
    return value


def _vessel_params(v: Vessel) -> dict[str, Any]:
    return {"name": v.name, **v.to_dict()}


def _vessel_doc(v: Vessel) -> Any:
    preset = _VESSEL_PRESETS.get(v.name)
    if preset is not None and _vessel_params(preset()) == _vessel_params(v):
        return v.name
    return _vessel_params(v)


def _disturbance_doc(d: Disturbance) -> Any:
    for name, make in (("paper", Disturbance.paper), ("none", Disturbance.none)):
        p = make()
        if d.name == name and np.array_equal(d.bias, p.bias) and np.array_equal(d.terms, p.terms):
            return name
    return {"name": d.name, "bias": _floats(d.bias), "terms": _floats(d.terms)}


def _dobsmc_doc(c: DobSmc) -> dict[str, Any]:
    doc: dict[str, Any] = {
        "kind": "dobsmc",
        "k": _floats(c.k),
        "epsilon": _floats(c.epsilon),
        "h": _floats(c.h),
        "delta": c.delta,
        "d_hat0": _floats(c.d_hat0),
        "form": c.form,
    }
    if c.model is not None:
        doc["model"] = _vessel_doc(c.model)
    return doc


def _controller_doc(c: Controller) -> Any:
    """A preset name when ``c`` equals the preset, else a table."""
    if isinstance(c, PythonLaw | CompiledLaw):
        raise ConfigurationError(
            f"controller: a {type(c).__name__} ({c.name!r}) cannot be written to a TOML "
            "scenario: its function is code, not data; keep the Scenario in Python (it "
            "pickles) or use a built-in controller"
        )
    if isinstance(c, DobSmc):
        doc = _dobsmc_doc(c)
        return "dobsmc" if _canonical(doc) == _canonical(_dobsmc_doc(DobSmc())) else doc
    if isinstance(c, Adsc):
        doc = _adsc_doc(c)
        return "adsc" if _canonical(doc) == _canonical(_adsc_doc(Adsc())) else doc
    if isinstance(c, OpenLoop):
        return {"kind": "open_loop", "tau": _floats(c.tau)}
    doc = _pid_doc(c)
    return "pid" if _canonical(doc) == _canonical(_pid_doc(Pid())) else doc


_ADSC_SCALARS = ("k_v", "k_c1", "k_c2", "d_w", "tau")


def _adsc_doc(c: Adsc) -> dict[str, Any]:
    doc: dict[str, Any] = {"kind": "adsc", "a": _floats(c.a), "b": _floats(c.b)}
    doc.update({k: getattr(c, k) for k in _ADSC_SCALARS})
    doc["gamma"] = _floats(c.gamma)
    return doc


def _pid_doc(c: Pid) -> dict[str, Any]:
    return {"kind": "pid", "kp": _floats(c.kp), "kd": _floats(c.kd), "ki": _floats(c.ki)}


def _trajectory_doc(t: Trajectory) -> Any:
    if isinstance(t, (PaperSet1, PaperSet2)):
        preset = "SET1" if isinstance(t, PaperSet1) else "SET2"
        if t == _TRAJ_PRESETS[preset]():
            return preset
        return {
            "kind": "preset",
            "preset": preset,
            "name": t.name,
            "eta0": _floats(t.eta0),
            "nu0": _floats(t.nu0),
        }
    if isinstance(t, SegmentTrajectory):
        segments = [
            {"type": "line", "length": s.length}
            if isinstance(s, Line)
            else {"type": "arc", "radius": s.radius, "angle": s.angle}
            for s in t.segments
        ]
        return {
            "kind": "segments",
            "name": t.name,
            "start": _floats(t.start),
            "speed": t.speed,
            "t0": t.t0,
            "eta0": _floats(t.eta0),
            "nu0": _floats(t.nu0),
            "segments": segments,
        }
    if isinstance(t, ArrayTrajectory):
        doc: dict[str, Any] = {
            "kind": "arrays",
            "name": t.name,
            "t": _floats(t.t),
            "eta_d": _floats(t.eta_d),
        }
        if t.eta_d_dot is not None:
            doc["eta_d_dot"] = _floats(t.eta_d_dot)
        if t.eta_d_ddot is not None:
            doc["eta_d_ddot"] = _floats(t.eta_d_ddot)
        doc["eta0"] = _floats(t.eta0)
        doc["nu0"] = _floats(t.nu0)
        return doc
    raise ConfigurationError(
        f"trajectory: a {type(t).__name__} cannot be written to a scenario file; use SET1, SET2, "
        "a SegmentTrajectory or an ArrayTrajectory"
    )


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


def _check_numbers(value: Any, key: str) -> None:
    if isinstance(value, list):
        for i, v in enumerate(value):
            _check_numbers(v, f"{key}[{i}]")
    elif isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{key}: expected numbers, got {_type_name(value)}")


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
    dt = top.number("dt", 1e-3)
    t_final = top.number("t_final", None)
    initial_state = top.array("initial_state", None)
    record_every = top.integer("record_every", 1)
    divergence_bound = top.number("divergence_bound", DIVERGENCE_BOUND)
    max_record_bytes = top.integer("max_record_bytes", _core.DEFAULT_MAX_RECORD_BYTES)
    vessel = _vessel_from(top, "vessel")
    disturbance = _disturbance_from(top)
    controller = _controller_from(top)
    trajectory = _trajectory_from(top)
    stages = stages_from(top, _build)
    top.done()
    scalar_checks: list[tuple[str, Callable[[], Any]]] = [
        ("dt", lambda: real("dt", dt, positive=True)),
        ("t_final", lambda: None if t_final is None else real("t_final", t_final, positive=True)),
        (
            "initial_state",
            lambda: (
                None
                if initial_state is None
                else real_array("initial_state", initial_state, shape=(6,))
            ),
        ),
        ("record_every", lambda: positive_int("record_every", record_every)),
        ("divergence_bound", lambda: real("divergence_bound", divergence_bound, positive=True)),
        ("max_record_bytes", lambda: positive_int("max_record_bytes", max_record_bytes)),
    ]
    for key, check in scalar_checks:
        _build(key, check)
    return Scenario(
        trajectory=trajectory,
        controller=controller,
        vessel=vessel,
        disturbance=disturbance,
        dt=dt,
        t_final=t_final,
        initial_state=initial_state,
        record_every=record_every,
        divergence_bound=divergence_bound,
        max_record_bytes=max_record_bytes,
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


def _vessel_from(parent: _Table, name: str) -> Vessel:
    preset = _preset(parent, name, _VESSEL_PRESETS, "paper")
    if preset is not None:
        return preset()
    t = parent.table(name)
    fields = {f.name: f for f in dataclasses.fields(Vessel)}
    kwargs: dict[str, Any] = {"name": t.string("name", "custom")}
    for field in fields:
        if field == "name":
            continue
        required = fields[field].default is dataclasses.MISSING
        value = t.number(field) if required else t.number(field, None)
        if value is not None:
            kwargs[field] = value
    t.done()
    return _build(t.path, lambda: Vessel(**kwargs))


def _disturbance_from(parent: _Table) -> Disturbance:
    presets = {"paper": Disturbance.paper, "none": Disturbance.none}
    preset = _preset(parent, "disturbance", presets, "paper")
    if preset is not None:
        return preset()
    t = parent.table("disturbance")
    name = t.string("name", "custom")
    bias = t.array("bias", np.zeros(3))
    terms = t.array("terms", np.zeros((0, 5)))
    t.done()
    return _build(t.path, lambda: Disturbance(bias=bias, terms=terms, name=name))


def _controller_from(parent: _Table) -> Controller:
    presets = {"dobsmc": DobSmc, "pid": Pid, "adsc": Adsc}
    preset = _preset(parent, "controller", presets)
    if preset is not None:
        return preset()
    t = parent.table("controller")
    kind = t.string("kind")
    if kind == "dobsmc":
        d = DobSmc()
        kwargs: dict[str, Any] = {
            "k": t.array("k", d.k),
            "epsilon": t.array("epsilon", d.epsilon),
            "h": t.array("h", d.h),
            "delta": t.number("delta", d.delta),
            "d_hat0": t.array("d_hat0", d.d_hat0),
            "form": t.string("form", d.form),
        }
        if t.has("model"):
            kwargs["model"] = _vessel_from(t, "model")
        else:
            t.raw("model", None)
        t.done()
        return _build(t.path, lambda: DobSmc(**kwargs))
    if kind == "pid":
        p = Pid()
        kwargs = {name: t.array(name, getattr(p, name)) for name in ("kp", "kd", "ki")}
        t.done()
        return _build(t.path, lambda: Pid(**kwargs))
    if kind == "adsc":
        c = Adsc()
        kwargs = {name: t.array(name, getattr(c, name)) for name in ("a", "b", "gamma")}
        kwargs.update({name: t.number(name, getattr(c, name)) for name in _ADSC_SCALARS})
        t.done()
        return _build(t.path, lambda: Adsc(**kwargs))
    if kind == "open_loop":
        tau = t.array("tau", np.zeros(3))
        t.done()
        return _build(t.path, lambda: OpenLoop(tau=tau))
    raise ConfigurationError(
        f"{t.key('kind')}: expected 'dobsmc', 'pid', 'adsc' or 'open_loop', got {kind!r}"
    )


def _trajectory_from(parent: _Table) -> Trajectory:
    preset = _preset(parent, "trajectory", _TRAJ_PRESETS)
    if preset is not None:
        return preset()
    t = parent.table("trajectory")
    kind = t.string("kind")
    if kind == "preset":
        which = t.string("preset")
        if which not in _TRAJ_PRESETS:
            raise ConfigurationError(f"{t.key('preset')}: expected 'SET1' or 'SET2', got {which!r}")
        cls = _TRAJ_PRESETS[which]
        kwargs: dict[str, Any] = {
            "name": t.string("name", which),
            "eta0": t.array("eta0", None),
            "nu0": t.array("nu0", None),
        }
        t.done()
        return _build(t.path, lambda: cls(**kwargs))
    if kind == "segments":
        segments = _segments_from(t)
        kwargs = {
            "start": t.array("start"),
            "speed": t.number("speed"),
            "t0": t.number("t0", 0.0),
            "name": t.string("name", "segments"),
            "eta0": t.array("eta0", None),
            "nu0": t.array("nu0", None),
        }
        t.done()
        return _build(t.path, lambda: SegmentTrajectory(segments=segments, **kwargs))
    if kind == "arrays":
        kwargs = {
            "t": t.array("t"),
            "eta_d": t.array("eta_d"),
            "eta_d_dot": t.array("eta_d_dot", None),
            "eta_d_ddot": t.array("eta_d_ddot", None),
            "name": t.string("name", "arrays"),
            "eta0": t.array("eta0", None),
            "nu0": t.array("nu0", None),
        }
        t.done()
        return _build(t.path, lambda: ArrayTrajectory(**kwargs))
    raise ConfigurationError(
        f"{t.key('kind')}: expected 'preset', 'segments' or 'arrays', got {kind!r}"
    )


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
        if kind == "line":
            length = s.number("length")
            s.done()
            out.append(_build(s.path, functools.partial(Line, length)))
        elif kind == "arc":
            radius, angle = s.number("radius"), s.number("angle")
            s.done()
            out.append(_build(s.path, functools.partial(Arc, radius, angle)))
        else:
            raise ConfigurationError(f"{s.key('type')}: expected 'line' or 'arc', got {kind!r}")
    return out


__all__ = ["FORMAT_VERSION", "Scenario", "load_scenario"]

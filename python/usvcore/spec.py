"""The keyword set of a run, defined once: :class:`RunSpec`.

A :class:`RunSpec` holds everything one closed-loop run needs: the trajectory, controller, vessel
and disturbance, the integration and recording settings, and the optional stages (actuators,
sampled-data control, environment and their seed). :func:`usvcore.simulate` takes its fields as
keyword arguments, :class:`usvcore.Scenario` is a RunSpec that runs and reads and writes TOML
files, and a :class:`usvcore.SimulationResult` keeps the RunSpec of its run (the result files
embed it). Names (``"SET1"``, ``"dobsmc"``, ``"paper"``, ...) are resolved at construction and
every field is checked there, so each attribute is a validated object.

This module also writes a RunSpec as plain data (:meth:`RunSpec.to_dict`, the document of the
scenario file format ``usvcore_scenario = 1`` described in :mod:`usvcore.scenario`, which reads
it back): every float exact, presets by name.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core, _toml
from ._validate import frozen, real, real_array, refuse_lossy
from .actuators import Actuator, check_actuator
from .controllers import CONTROLLER_PRESETS, Controller, get_controller
from .disturbance import Disturbance, get_disturbance
from .environment import Environment, get_environment
from .errors import ConfigurationError
from .laws import CompiledLaw, PythonLaw
from .path_following import PathFollowing, PathReference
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

#: Version of the scenario file format written by :meth:`RunSpec.to_toml`.
FORMAT_VERSION = 1

#: The integration schemes of a run (:attr:`RunSpec.integrator`), the default first.
INTEGRATORS = ("rk4", "euler")

#: Default bound on any state entry beyond which a run is declared diverged.
DIVERGENCE_BOUND: float = _core.DEFAULT_DIVERGENCE_BOUND

VESSEL_PRESETS = {"paper": Vessel.paper, "cybership2": Vessel.cybership2}
TRAJECTORY_PRESETS: dict[str, type[PaperSet1] | type[PaperSet2]] = {
    "SET1": PaperSet1,
    "SET2": PaperSet2,
}


@dataclass(frozen=True, eq=False)
class RunSpec:
    """One run of :func:`usvcore.simulate`, as data: its arguments, resolved and checked.

    Parameters
    ----------
    trajectory : "SET1", "SET2", Trajectory or None
        The reference (45)-(50) or any :class:`usvcore.Trajectory`; None for a
        :class:`usvcore.PathFollowing` controller (the path is the reference:
        :class:`usvcore.path_following.PathReference`).
    controller : "dobsmc" (C3), "pid" (C2), "adsc" (C1) or a controller object
    vessel : "paper", "cybership2" or Vessel
        The simulated plant. The controller's nominal model is ``controller.model`` if set,
        else this vessel.
    disturbance : "paper" (43), "none", None or Disturbance
    dt : float
        RK4 step (s).
    t_final : float, optional
        End time (s); None: the trajectory's own (SET1: 20 + 4 pi, SET2: 20 pi).
    initial_state : (6,), optional
        ``[x, y, psi, u, v, r]``; None: the trajectory's (the paper's initial conditions).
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
        Seed of every random source (noise, gusts, current variation, wave phases).
    integrator : {"rk4", "euler"}
        The integration scheme with step ``dt``: ``"rk4"`` (default, the classic fourth-order
        Runge-Kutta method, four evaluations per step) or ``"euler"`` (explicit Euler,
        ``x_{n+1} = x_n + dt f(t_n, x_n)``, one evaluation per step, first order). Every stage
        (actuators, sampled-data control, environment) works with either.

    Raises
    ------
    ConfigurationError
        A bad value; the message names the parameter.
    TypeError
        A value of the wrong type; the message names the parameter.

    Notes
    -----
    Two specs are equal when they write the same document (:meth:`to_dict`), floats bit for
    bit.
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
    integrator: Literal["rk4", "euler"] = "rk4"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "controller", get_controller(self.controller))
        if isinstance(self.controller, PathFollowing):
            if self.trajectory is None:
                set_(self, "trajectory", self.controller.reference())  # the path is the reference
            elif not isinstance(self.trajectory, PathReference):
                raise ConfigurationError(
                    "trajectory: a PathFollowing controller follows its path, not a trajectory "
                    f"in time (got {_describe_trajectory(self.trajectory)}); pass "
                    "trajectory=None (the vessel starts on the path), and initial_state="
                    "[x, y, psi, u, v, r] to start elsewhere"
                )
        set_(self, "trajectory", _checked_trajectory(get_trajectory(self.trajectory)))
        set_(self, "vessel", get_vessel(self.vessel))
        set_(self, "disturbance", get_disturbance(self.disturbance))
        set_(self, "actuator", check_actuator(self.actuator))
        set_(self, "sampling", check_sampling(self.sampling))
        set_(self, "environment", get_environment(self.environment))
        if self.initial_state is not None:
            refuse_lossy("initial_state", self.initial_state)
        run = _core.check_setting("run", {name: getattr(self, name) for name in _RUN_SCALARS})
        for name in _RUN_SCALARS:
            value = run[name]
            set_(self, name, frozen(np.array(value)) if isinstance(value, list) else value)

    @classmethod
    def fields(cls) -> tuple[str, ...]:
        """The names of the run's keyword set, in order (the parameters of
        :func:`usvcore.simulate`).

        Returns
        -------
        tuple of str
            ``("trajectory", "controller", ..., "seed")``, the dataclass fields.
        """
        return _FIELDS

    @property
    def end_time(self) -> float:
        """``t_final``, or the trajectory's own end when it is None (s)."""
        return self.trajectory.t_final if self.t_final is None else self.t_final

    @property
    def start_state(self) -> NDArray[np.float64]:
        """``initial_state``, or the trajectory's ``[eta0, nu0]`` when it is None (read-only)."""
        if self.initial_state is not None:
            return self.initial_state
        traj = self.trajectory
        return frozen(np.concatenate([traj.eta0, traj.nu0]))

    def to_dict(self) -> dict[str, Any]:
        """The run as plain data: the document of a scenario file, floats exact.

        Returns
        -------
        dict
            The TOML document (see :mod:`usvcore.scenario` for the format).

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
        if self.integrator != "rk4":  # the default is not written (files stay as they were)
            doc["integrator"] = self.integrator
        doc["vessel"] = _vessel_doc(self.vessel)
        doc["disturbance"] = _disturbance_doc(self.disturbance)
        doc["controller"] = _controller_doc(self.controller)
        doc["trajectory"] = _trajectory_doc(self.trajectory)
        doc.update(stages_doc(self.actuator, self.sampling, self.environment, self.seed))
        return doc

    def to_toml(self) -> str:
        """The run as TOML text (scenario format :data:`FORMAT_VERSION`).

        Returns
        -------
        str

        Raises
        ------
        ConfigurationError
            As :meth:`to_dict`, or a value TOML cannot hold (an integer over 64 bits).
        """
        return _toml.dumps(
            self.to_dict(),
            header="usvcore scenario; load with usvcore.Scenario.load(path), "
            "run with `usvcore simulate --scenario FILE`",
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, RunSpec):
            return NotImplemented
        try:
            return _canonical(self.to_dict()) == _canonical(other.to_dict())
        except ConfigurationError:
            return self is other

    __hash__ = None  # type: ignore[assignment]


_FIELDS = tuple(f.name for f in dataclasses.fields(RunSpec))
#: The run's own scalars, checked by the core (``rust/core/src/simulation/run_settings.rs``).
_RUN_SCALARS = (
    "dt",
    "t_final",
    "initial_state",
    "record_every",
    "divergence_bound",
    "max_record_bytes",
    "seed",
    "integrator",
)
#: usvcore's trajectories, which check their attributes when they are made.
_OWN_TRAJECTORIES = (PaperSet1, PaperSet2, SegmentTrajectory, ArrayTrajectory)


def _checked_trajectory(traj: Trajectory) -> Trajectory:
    """A trajectory with the attributes a run reads (a user subclass may lack them)."""
    if type(traj) in _OWN_TRAJECTORIES:
        return traj
    kind = type(traj).__name__
    for attr in ("name", "t_final", "eta0", "nu0"):
        if not hasattr(traj, attr):
            raise TypeError(
                f"trajectory.{attr}: {kind} has no attribute {attr!r}; a Trajectory subclass "
                "must set name (str), t_final (s), eta0 and nu0 (3 values each)"
            )
    real(f"trajectory.t_final ({kind})", traj.t_final, positive=True)
    for attr in ("eta0", "nu0"):
        real_array(f"trajectory.{attr} ({kind})", getattr(traj, attr), shape=(3,))
    return traj


# -- writing ----------------------------------------------------------------------------------


def _describe_trajectory(t: Any) -> str:
    """A trajectory as an error names it: a preset name as given, else its class."""
    return repr(t) if isinstance(t, str) else f"a {type(t).__name__}"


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
    preset = VESSEL_PRESETS.get(v.name)
    if preset is not None and _vessel_params(preset()) == _vessel_params(v):
        return v.name
    return _vessel_params(v)


def _disturbance_doc(d: Disturbance) -> Any:
    for name, make in (("paper", Disturbance.paper), ("none", Disturbance.none)):
        p = make()
        if d.name == name and np.array_equal(d.bias, p.bias) and np.array_equal(d.terms, p.terms):
            return name
    return fields_doc(d)


def _plain(value: Any) -> Any:
    """A dataclass field's value as a scenario file holds it: arrays and tuples of numbers as
    (nested) lists of floats, numpy scalars as Python's, a segment as its table."""
    if isinstance(value, np.ndarray):
        return np.asarray(value, dtype=np.float64).tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, (Line, Arc)):
        return fields_doc(value, type=type(value).__name__.lower())
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    return value


def fields_doc(obj: Any, **head: Any) -> dict[str, Any]:
    """The scenario-file table of the dataclass ``obj``, derived from its fields: ``head`` first
    (a ``kind`` or ``type``), then every field its constructor takes, as plain data (the reader,
    ``scenario.fields_from``, hands them back to the constructor by the same names)."""
    doc = dict(head)
    for f in dataclasses.fields(obj):
        if f.init:
            doc[f.name] = _plain(getattr(obj, f.name))
    return doc


def _controller_doc(c: Controller) -> Any:
    """A preset name when ``c`` equals its kind's default, else the core's settings table."""
    if isinstance(c, PythonLaw | CompiledLaw):
        raise ConfigurationError(
            f"controller: a {type(c).__name__} ({c.name!r}) cannot be written to a TOML "
            "scenario: its function is code, not data; keep the Scenario in Python (it "
            "pickles) or use a built-in controller"
        )
    if isinstance(c, PathFollowing) and isinstance(c.law, PythonLaw | CompiledLaw):
        raise ConfigurationError(
            f"controller.law: a {type(c.law).__name__} ({c.law.name!r}) cannot be written to a "
            "TOML scenario: its function is code, not data; keep the Scenario in Python (it "
            "pickles) or use a built-in law"
        )
    doc: dict[str, Any] = _without_none(c.to_core())
    if c.model is not None:
        doc["model"] = _vessel_doc(c.model)
    elif (
        c.kind in CONTROLLER_PRESETS
        and not isinstance(c, PathFollowing)  # no preset: it needs its path
        and _canonical(doc) == _canonical(type(c)().to_core())
    ):
        return c.kind
    return doc


def _without_none(doc: Any) -> Any:
    """A settings table without its None entries (TOML has no None; the core reads a missing
    optional setting as None)."""
    if isinstance(doc, dict):
        return {k: _without_none(v) for k, v in doc.items() if v is not None}
    if isinstance(doc, list):
        return [_without_none(v) for v in doc]
    return doc


#: The ``kind`` a trajectory class has in a scenario file.
TRAJECTORY_KINDS: dict[str, type] = {"segments": SegmentTrajectory, "arrays": ArrayTrajectory}


def _trajectory_doc(t: Trajectory) -> Any:
    if isinstance(t, PathReference):
        return "path"
    if isinstance(t, (PaperSet1, PaperSet2)):
        preset = "SET1" if isinstance(t, PaperSet1) else "SET2"
        if t == TRAJECTORY_PRESETS[preset]():
            return preset
        return fields_doc(t, kind="preset", preset=preset)
    for kind, cls in TRAJECTORY_KINDS.items():
        if type(t) is cls:
            doc = fields_doc(t, kind=kind)
            # Optional arrays left out are derived again on reading (ArrayTrajectory's
            # derivatives by finite differences): None is not written.
            return {k: v for k, v in doc.items() if v is not None}
    raise ConfigurationError(
        f"trajectory: a {type(t).__name__} cannot be written to a scenario file; use SET1, SET2, "
        "a SegmentTrajectory or an ArrayTrajectory"
    )


#: Seeds at or above this do not fit a TOML integer; they are written as decimal strings.
_I64 = 2**63


def _value(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return np.asarray(v, dtype=np.float64).tolist()
    if isinstance(v, tuple):
        return [float(x) for x in v]
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    return v


def _fields_doc(obj: Any, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    doc: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        if f.name in skip:
            continue
        v = getattr(obj, f.name)
        if v is None:
            continue
        doc[f.name] = _value(v)
    return doc


def stages_doc(
    actuator: Actuator | None,
    sampling: SampledControl | None,
    environment: Environment | None,
    seed: int,
) -> dict[str, Any]:
    """The optional stages as scenario-file data (empty when all are off)."""
    doc: dict[str, Any] = {}
    if seed:
        doc["seed"] = seed if seed < _I64 else str(seed)
    if actuator is not None:
        doc["actuator"] = {"kind": actuator.kind, **_fields_doc(actuator)}
    if sampling is not None:
        doc["sampling"] = _fields_doc(sampling)
    if environment is not None and not environment.is_empty:
        env: dict[str, Any] = {}
        if environment.current is not None:
            env["current"] = _fields_doc(environment.current)
        if environment.wind is not None:
            w = _fields_doc(environment.wind, skip=("coefficients",))
            c = environment.wind.coefficients
            w["coefficients"] = {"kind": c.kind, **_fields_doc(c, skip=("kind",))}
            env["wind"] = w
        if environment.waves is not None:
            waves = _fields_doc(environment.waves, skip=("hull",))
            waves["hull"] = _fields_doc(environment.waves.hull)
            env["waves"] = waves
        doc["environment"] = env
    return doc


__all__ = ["DIVERGENCE_BOUND", "FORMAT_VERSION", "RunSpec"]

"""``simulate``: one closed-loop run in the Rust core (its result, :class:`SimulationResult`, is
defined in :mod:`usvcore.result` and importable from here).

Array convention (kept everywhere in usvcore): ``A[i, j]`` is sample ``i`` (time ``t[i]``) of
channel ``j``; a 3-vector signal is an array of shape ``(samples, 3)``, one row per recorded time,
including ``t = 0`` and ``t_final``.
"""

from __future__ import annotations

import inspect
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _core
from ._validate import _describe
from .controllers import DobSmc
from .errors import ConfigurationError, MemoryLimitError, UsvcoreError
from .laws import CompiledLaw, PythonLaw
from .result import SimulationResult
from .spec import DIVERGENCE_BOUND, RunSpec
from .trajectory import ArrayTrajectory, Trajectory

#: RK4 steps per chunk of reference handed to the core. A run samples its trajectory chunk by
#: chunk, so it never holds more than ``2 * CHUNK_STEPS + 1`` stage samples whatever its length
#: (memory grows with the records kept, not with the steps taken); the result does not depend on
#: the chunk size.
CHUNK_STEPS: int = _core.CHUNK_STEPS


@dataclass(frozen=True, slots=True)
class _Prepared:
    """One run ready for the core: its spec, the resolved end time and initial state, and the
    core's keyword arguments."""

    spec: RunSpec
    t_final: float
    initial_state: NDArray[np.float64]
    core: dict[str, Any]

    @property
    def trajectory(self) -> Trajectory:
        return self.spec.trajectory

    @property
    def dt(self) -> float:
        return self.spec.dt

    @property
    def max_record_bytes(self) -> int:
        return self.spec.max_record_bytes

    def n_steps(self) -> int:
        """RK4 steps of the run."""
        return (_core.n_stages(self.dt, self.t_final) - 1) // 2

    def new_run(self, *, records: bool = True) -> _core.Run:
        """A core run; without ``records`` only ``t = 0`` and the end are recorded."""
        return _core.Run(self.core if records else {**self.core, "record_every": 1 << 63})


def _check_span(traj: Trajectory, t_final: float) -> None:
    """A sampled trajectory must cover ``[0, t_final]``: checked before the run starts."""
    if not isinstance(traj, ArrayTrajectory):
        return
    lo, hi = float(traj.t[0]), float(traj.t[-1])
    tol = 1e-9 * max(1.0, abs(lo), abs(hi))
    if lo > tol:
        raise ConfigurationError(
            f"trajectory: {traj.name!r} starts at t = {lo!r} s, after the run's start t = 0"
        )
    if t_final > hi + tol:
        raise ConfigurationError(
            f"t_final: {t_final!r} s is after the end of trajectory {traj.name!r} "
            f"(t = {hi!r} s); use t_final <= {hi!r} or a longer trajectory"
        )


def prepare(spec: RunSpec) -> _Prepared:
    """Check what only a run can check (the trajectory's span, the memory budget) and build
    the core's arguments.

    Parameters
    ----------
    spec : RunSpec

    Returns
    -------
    _Prepared

    Raises
    ------
    ConfigurationError, MemoryLimitError
        The trajectory does not cover ``[0, t_final]``; the records would not fit.
    """
    tf = spec.end_time
    _check_span(spec.trajectory, tf)
    x0 = spec.start_state
    plant, ctrl, dist = spec.vessel, spec.controller, spec.disturbance
    _core.check_record_budget(spec.dt, tf, spec.record_every, spec.max_record_bytes)
    model = ctrl.model if isinstance(ctrl, DobSmc) else None
    core = {
        "plant": plant.to_dict(),
        "controller": ctrl.to_core(),
        "controller_model": None if model is None else model.to_dict(),
        "disturbance_bias": dist.bias.tolist(),
        "disturbance_terms": np.ascontiguousarray(dist.terms),
        "dt": spec.dt,
        "t_final": tf,
        "initial_state": x0.tolist(),
        "record_every": spec.record_every,
        "max_record_bytes": spec.max_record_bytes,
        "divergence_bound": spec.divergence_bound,
        "integrator": spec.integrator,
        "extras": None,  # both present even when None: a missing key costs the core a KeyError
        "law": None,
    }
    if isinstance(ctrl, PythonLaw | CompiledLaw):  # a user law runs in the controller's place
        core["law"] = ctrl.core_law(x0)  # an initial_state that raises: LawError
    act, smp, env = spec.actuator, spec.sampling, spec.environment
    if act is not None or smp is not None or (env is not None and not env.is_empty):
        core["extras"] = {
            "seed": spec.seed,
            "actuator": None if act is None else act.to_core(plant.x_delta),
            "sampling": None if smp is None else smp.to_core(),
            **(env.to_core() if env is not None else {}),
        }
    return _Prepared(spec, tf, x0, core)


def _spec_of(where: str, trajectory: Any, controller: Any, options: dict[str, Any]) -> RunSpec:
    """The RunSpec of ``simulate``-style arguments; an unknown keyword names ``where``."""
    fields = RunSpec.fields()
    for key in options:
        if key not in fields or key in ("trajectory", "controller"):
            raise TypeError(
                f"{where}: unexpected keyword argument {key!r}; expected one of {list(fields[2:])}"
            )
    return RunSpec(trajectory, controller, **options)


def _prepare(trajectory: Any, controller: Any, **options: Any) -> _Prepared:
    """:func:`prepare` of the arguments of :func:`simulate`."""
    return prepare(_spec_of("simulate", trajectory, controller, options))


def _chunks(n_stages: int, chunk_steps: int = CHUNK_STEPS) -> Iterator[tuple[int, int]]:
    """Stage ranges ``[start, stop)`` of the chunks a run is fed: ``2 m + 1`` samples first, then
    ``2 m`` each (every chunk ends on a step boundary)."""
    start, stop = 0, min(2 * chunk_steps + 1, n_stages)
    while start < n_stages:
        yield start, stop
        start, stop = stop, min(stop + 2 * chunk_steps, n_stages)


def _sample(
    prep: _Prepared, start: int, stop: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``eta_d``, ``eta_d-dot``, ``eta_d-ddot`` at the stage times ``start..stop`` of the grid."""
    trajectory = prep.trajectory
    times = _core.stage_times(prep.dt, prep.t_final, prep.max_record_bytes, start, stop)
    n = times.size
    out: Any = None
    try:
        out = trajectory.evaluate(times)
        parts = [np.asarray(a, dtype=np.float64) for a in out]
    except MemoryError:
        raise MemoryLimitError(
            f"trajectory: evaluating {trajectory.name!r} at {n} RK4 stage times ran out of "
            "memory; use a larger dt or a shorter t_final"
        ) from None
    except (TypeError, ValueError) as exc:
        if isinstance(exc, UsvcoreError):
            raise
        raise ConfigurationError(
            f"trajectory: {type(trajectory).__name__}.evaluate must return three (n, 3) float "
            f"arrays (eta_d, eta_d_dot, eta_d_ddot), got {_describe(out)}: {exc}"
        ) from exc
    except Exception as exc:  # a user evaluate that raised: the run's error, not the batch's
        raise ConfigurationError(
            f"trajectory: {type(trajectory).__name__}.evaluate raised {exc!r} at the stage times "
            f"{times[0]:.9g} to {times[-1]:.9g} s"
        ) from exc
    if len(parts) != 3 or any(p.shape != (n, 3) for p in parts):
        raise ConfigurationError(
            f"trajectory: {type(trajectory).__name__}.evaluate must return three arrays of shape "
            f"({n}, 3), got shapes {[p.shape for p in parts]}"
        )
    for name, part in zip(("eta_d", "eta_d_dot", "eta_d_ddot"), parts, strict=True):
        bad = ~np.isfinite(part)
        if bad.any():
            i, j = (int(k[0]) for k in np.nonzero(bad))
            raise ConfigurationError(
                f"trajectory: {type(trajectory).__name__}.evaluate returned {part[i, j]} in "
                f"{name}[:, {j}] at t = {times[i]:.9g} s"
            )
    return parts[0], parts[1], parts[2]


def simulate(trajectory: Any, controller: Any, **options: Any) -> SimulationResult:
    """Simulate the closed loop: plant (1)-(3) under ``controller`` tracking ``trajectory``.

    RK4 with step ``dt`` (a last, shorter step ends the run exactly at ``t_final``), or explicit
    Euler with ``integrator="euler"``; the controller and observer are evaluated at every stage
    (continuous-time control).

    Parameters
    ----------
    trajectory : "SET1", "SET2" or Trajectory
        The reference (45)-(50) or any :class:`usvcore.Trajectory`.
    controller : "dobsmc" ("c3"), "pid" ("c2"), "adsc" ("c1") or a controller instance
        By name with the paper's gains, or an instance: :class:`usvcore.DobSmc` (C3, the
        paper's DOB-SMC (15)-(21)), :class:`usvcore.Pid` (C2, the PID (42)),
        :class:`usvcore.Adsc` (C1, a reconstruction of the adaptive dynamic-surface controller
        of the paper's [11]) or :class:`usvcore.OpenLoop` (a constant force, no feedback).
    vessel : "paper", "cybership2" or Vessel
        The simulated plant. The controller's nominal model is ``controller.model`` if set,
        else this vessel.
    disturbance : "paper" (43), "none", None or Disturbance
    dt : float
        RK4 step (s).
    t_final : float, optional
        End time (s); default: the trajectory's own (SET1: 20 + 4 pi, SET2: 20 pi).
    initial_state : (6,), optional
        ``[x, y, psi, u, v, r]``; default: the trajectory's (the paper's initial conditions).
    record_every : int
        Record every k-th step (and always ``t_final``). MIAC still uses every step.
    max_record_bytes : int
        Memory budget of the run (bytes): the records (200 bytes per recorded sample) and the
        reference on the RK4 stage grid that a run holds at a time (288 bytes per stage, for at
        most ``2 * CHUNK_STEPS + 1`` stages whatever the run's length). A run over it raises
        :class:`MemoryLimitError` before allocating, naming a ``record_every`` that fits the
        records.
    divergence_bound : float
        A state entry beyond this magnitude (or a non-finite state or derivative) stops the
        run with ``status == "diverged"``, ``status_time`` and ``status_reason``; the arrays
        then end at the last valid step.
    actuator : ForceLimits or WaterJet, optional
        Actuator limits between command and plant (default: ideal, the paper's assumption).
    sampling : SampledControl or float, optional
        Sampled-data control with this period (s), hold, noise and delay (default:
        continuous-time control, the paper's).
    environment : Environment, Current, Wind, Waves or a tuple of them, optional
        Current (relative velocity), wind and waves, on top of ``disturbance``.
    seed : int
        Seed of every random source (noise, gusts, current variation, wave phases).
    integrator : {"rk4", "euler"}
        ``"rk4"`` (default) or ``"euler"``: explicit Euler, ``x_{n+1} = x_n + dt f(t_n, x_n)``
        (one evaluation per step, first order; the reference's midpoint samples go unused).

    Returns
    -------
    SimulationResult

    Raises
    ------
    ConfigurationError
        Bad input; the message names the parameter.
    MemoryLimitError
        The records would not fit (the reference is fed to the core :data:`CHUNK_STEPS` steps
        at a time, so its size does not grow with the run).
    TypeError
        An argument of the wrong type, or an unknown keyword.

    Notes
    -----
    The keywords are the fields of :class:`usvcore.spec.RunSpec` (defined there once, with
    their defaults and checks); ``inspect.signature(simulate)`` shows them.
    """
    return run_spec(_spec_of("simulate", trajectory, controller, options))


def _signature() -> inspect.Signature:
    """simulate's signature, from RunSpec's fields (shown by ``help(usvcore.simulate)``)."""
    params = list(inspect.signature(RunSpec).parameters.values())
    kinds = [inspect.Parameter.POSITIONAL_OR_KEYWORD] * 2 + [inspect.Parameter.KEYWORD_ONLY] * (
        len(params) - 2
    )
    return inspect.Signature(
        [p.replace(kind=k) for p, k in zip(params, kinds, strict=True)],
        return_annotation="SimulationResult",
    )


simulate.__signature__ = _signature()  # type: ignore[attr-defined]


def run_spec(spec: RunSpec) -> SimulationResult:
    """Simulate one :class:`usvcore.spec.RunSpec` (what :func:`simulate` and
    :meth:`usvcore.Scenario.run` do).

    Parameters
    ----------
    spec : RunSpec

    Returns
    -------
    SimulationResult

    Raises
    ------
    ConfigurationError, MemoryLimitError
        As :func:`simulate`.
    TypeError
        ``spec`` is not a RunSpec.
    """
    if not isinstance(spec, RunSpec):
        raise TypeError(f"spec: expected a usvcore RunSpec, got {type(spec).__name__}")
    prep = prepare(spec)
    run = prep.new_run()
    _feed(run, prep)
    return _result(run.finish(), prep)


def _feed(run: _core.Run, prep: _Prepared) -> None:
    """Step ``run`` to its end, chunk by chunk: on SET1/SET2 the core evaluates the reference
    itself (the same code as their ``evaluate``); any other trajectory is sampled here."""
    path = prep.trajectory._core_path
    for start, stop in _chunks(run.n_stages):
        if path is not None:
            run.advance_path(path, stop)
        else:
            run.advance(*_sample(prep, start, stop))


def _result(raw: dict[str, Any], prep: _Prepared) -> SimulationResult:
    """The result of a finished core run (the core checked that records and indices are
    finite, and handed the arrays over read-only).

    Built without ``__init__``: the frozen dataclass's ``__init__`` and ``__post_init__``
    (one ``setflags`` per array) took 8.5 of the 56 us of a 10-step run, and the core already
    made every array read-only. Every field of :class:`SimulationResult` is set here;
    ``tests/test_simulate.py`` checks that, and that ``__init__`` gives the same result.
    """
    result = object.__new__(SimulationResult)
    result.__dict__.update(
        t=raw["t"],
        eta=raw["eta"],
        nu=raw["nu"],
        eta_d=raw["eta_d"],
        eta_d_dot=raw["eta_d_dot"],
        error=raw["error"],
        tau=raw["tau"],
        disturbance=raw["disturbance"],
        disturbance_estimate=raw["disturbance_estimate"],
        spec=prep.spec,
        steps=int(raw["steps"]),
        status=str(raw["status"]),
        status_time=raw["status_time"],
        status_reason=str(raw["status_reason"]),
        last_valid_time=raw["last_valid_time"],
        _miac=raw["miac"],
        _peak_error=raw["peak_error"],
        _control_effort=raw["control_effort"],
        _observer_error=raw["observer_error"],
        tau_command=raw.get("tau_command"),
        environment_load=raw.get("environment_load"),
        wave_elevation=raw.get("wave_elevation"),
        waterjet=raw.get("waterjet"),
        actuator_updates=int(raw.get("actuator_updates", 0)),
        limited_updates=int(raw.get("limited_updates", 0)),
    )
    return result


__all__ = ["DIVERGENCE_BOUND", "RunSpec", "SimulationResult", "run_spec", "simulate"]

"""``simulate``: one closed-loop run in the Rust core.

The run is prepared, fed and its result assembled by :mod:`usvcore._run` (shared with
:func:`usvcore.simulate_batch`); its result, :class:`SimulationResult`, is defined in
:mod:`usvcore.result` and importable from here.

Array convention (kept everywhere in usvcore): ``A[i, j]`` is sample ``i`` (time ``t[i]``) of
channel ``j``; a 3-vector signal is an array of shape ``(samples, 3)``, one row per recorded time,
including ``t = 0`` and ``t_final``.
"""

from __future__ import annotations

import inspect
from typing import Any

from . import _run
from ._run import CHUNK_STEPS as CHUNK_STEPS  # the chunk size, documented here before
from ._run import PreparedRun, prepare
from .result import SimulationResult
from .spec import DIVERGENCE_BOUND, RunSpec


def _spec_of(where: str, trajectory: Any, controller: Any, options: dict[str, Any]) -> RunSpec:
    """The RunSpec of ``simulate``-style arguments; an unknown keyword names ``where``."""
    fields = RunSpec.fields()
    for key in options:
        if key not in fields or key in ("trajectory", "controller"):
            raise TypeError(
                f"{where}: unexpected keyword argument {key!r}; expected one of {list(fields[2:])}"
            )
    return RunSpec(trajectory, controller, **options)


def _prepare(trajectory: Any, controller: Any, **options: Any) -> PreparedRun:
    """:func:`prepare` of the arguments of :func:`simulate`."""
    return prepare(_spec_of("simulate", trajectory, controller, options))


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
    return _run.run(prepare(spec))


__all__ = ["DIVERGENCE_BOUND", "RunSpec", "SimulationResult", "run_spec", "simulate"]

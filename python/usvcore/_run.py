"""A run prepared for the core, fed its reference chunk by chunk, and its result assembled.

What :func:`usvcore.simulate` and :func:`usvcore.simulate_batch` share:

- :func:`prepare` resolves, once per run, what the spec leaves to the run (the end time, the
  initial state, a user law's initial states: the hooks a user may give run here, once) and lays
  out the run's time grid once (:class:`usvcore._core.TimeGrid`: its steps, stage samples and
  stage times, in the core). The :class:`PreparedRun` it returns builds the core run
  (:meth:`PreparedRun.new_run`), which checks the settings as a whole, the record budget
  included, once (``Run::new`` in the core).
- :meth:`PreparedRun.chunks` and :meth:`PreparedRun.sample`: the stage ranges a run is fed, and
  the reference sampled on them (a trajectory the core evaluates itself, SET1/SET2, is not
  sampled here: :func:`feed`).
- :func:`result`: the :class:`usvcore.result.SimulationResult` of a finished core run.
"""

from __future__ import annotations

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
from .path_following import PathFollowing
from .result import SimulationResult
from .spec import RunSpec
from .trajectory import ArrayTrajectory, Trajectory

#: RK4 steps per chunk of reference handed to the core. A run samples its trajectory chunk by
#: chunk, so it never holds more than ``2 * CHUNK_STEPS + 1`` stage samples whatever its length
#: (memory grows with the records kept, not with the steps taken); the result does not depend on
#: the chunk size.
CHUNK_STEPS: int = _core.CHUNK_STEPS


@dataclass(frozen=True, slots=True)
class PreparedRun:
    """One run ready for the core: its spec, what the spec leaves to the run (resolved once),
    and its time grid.

    Parameters
    ----------
    spec : RunSpec
        The run's settings.
    t_final : float
        The resolved end time (the spec's, or the trajectory's own).
    initial_state : (6,)
        The resolved ``[x, y, psi, u, v, r]``.
    grid : usvcore._core.TimeGrid
        The run's steps and stage times, laid out by the core once.
    law : usvcore._core.Law or None
        A user law (its initial states resolved), driving the run in the controller's place.
    """

    spec: RunSpec
    t_final: float
    initial_state: NDArray[np.float64]
    grid: _core.TimeGrid
    law: Any

    @property
    def trajectory(self) -> Trajectory:
        """The reference tracked."""
        return self.spec.trajectory

    @property
    def n_steps(self) -> int:
        """RK4 steps of the run."""
        return self.grid.n_steps

    def settings(self, *, records: bool = True) -> dict[str, Any]:
        """The settings dict of the core's ``Run`` (the fields of ``RunSettings`` in
        ``rust/python/src/run.rs``); without ``records``, only ``t = 0`` and the end are
        recorded (the budget is checked for ``record_every`` all the same)."""
        spec = self.spec
        plant, ctrl, dist = spec.vessel, spec.controller, spec.disturbance
        model = ctrl.model if isinstance(ctrl, DobSmc | PathFollowing) else None
        core: dict[str, Any] = {
            "plant": plant.to_dict(),
            "controller": ctrl.to_core(),
            "controller_model": None if model is None else model.to_dict(),
            "disturbance_bias": dist.bias.tolist(),
            "disturbance_terms": np.ascontiguousarray(dist.terms),
            "grid": self.grid,
            "initial_state": self.initial_state.tolist(),
            "record_every": spec.record_every,
            "records": records,
            "max_record_bytes": spec.max_record_bytes,
            "divergence_bound": spec.divergence_bound,
            "integrator": spec.integrator,
            "extras": None,
            "law": self.law,
        }
        act, smp, env = spec.actuator, spec.sampling, spec.environment
        if act is not None or smp is not None or (env is not None and not env.is_empty):
            core["extras"] = {
                "seed": spec.seed,
                "actuator": None if act is None else act.to_core(plant.x_delta),
                "sampling": None if smp is None else smp.to_core(),
                **(env.to_core() if env is not None else {}),
            }
        return core

    def new_run(self, *, records: bool = True) -> _core.Run:
        """The core run (checked as a whole by the core, its record budget included); without
        ``records`` only ``t = 0`` and the end are recorded.

        Raises
        ------
        ConfigurationError, MemoryLimitError
            Settings the core refuses; records over ``max_record_bytes``.
        """
        return _core.Run(self.settings(records=records))

    def chunks(self, chunk_steps: int = CHUNK_STEPS) -> Iterator[tuple[int, int]]:
        """The stage ranges of the chunks the run is fed (:func:`chunks` of its grid)."""
        return chunks(self.grid.n_stages, chunk_steps)

    def sample(
        self, start: int, stop: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``eta_d``, ``eta_d-dot``, ``eta_d-ddot`` at the stage times ``start..stop`` of the grid.

        Raises
        ------
        ConfigurationError, MemoryLimitError
            The trajectory's ``evaluate`` raised, returned the wrong shapes or a non-finite
            value, or ran out of memory.
        """
        trajectory = self.trajectory
        times = self.grid.stage_times(start, stop, self.spec.max_record_bytes)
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
                f"trajectory: {type(trajectory).__name__}.evaluate must return three (n, 3) "
                f"float arrays (eta_d, eta_d_dot, eta_d_ddot), got {_describe(out)}: {exc}"
            ) from exc
        except Exception as exc:  # a user evaluate that raised: the run's error, not the batch's
            raise ConfigurationError(
                f"trajectory: {type(trajectory).__name__}.evaluate raised {exc!r} at the stage "
                f"times {times[0]:.9g} to {times[-1]:.9g} s"
            ) from exc
        if len(parts) != 3 or any(p.shape != (n, 3) for p in parts):
            raise ConfigurationError(
                f"trajectory: {type(trajectory).__name__}.evaluate must return three arrays of "
                f"shape ({n}, 3), got shapes {[p.shape for p in parts]}"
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


def check_span(traj: Trajectory, t_final: float) -> None:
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


def prepare(spec: RunSpec) -> PreparedRun:
    """Resolve what the spec leaves to the run, once, check what only a run can check before
    the core does (the trajectory's span), and lay out the time grid.

    Parameters
    ----------
    spec : RunSpec

    Returns
    -------
    PreparedRun

    Raises
    ------
    ConfigurationError
        The trajectory does not cover ``[0, t_final]``; ``dt`` and ``t_final`` make no grid.
    LawError
        A user law's ``initial_state`` callable raised.

    Notes
    -----
    The record budget is not checked here but by the core when the run is built
    (:meth:`PreparedRun.new_run`), once.
    """
    tf = spec.end_time
    check_span(spec.trajectory, tf)
    x0 = spec.start_state
    grid = _core.TimeGrid(spec.dt, tf)
    ctrl = spec.controller
    law = None
    if isinstance(ctrl, PythonLaw | CompiledLaw):  # a user law runs in the controller's place
        law = ctrl.core_law(x0)  # an initial_state that raises: LawError
    elif isinstance(ctrl, PathFollowing) and isinstance(ctrl.law, PythonLaw | CompiledLaw):
        law = ctrl.law.core_law(x0)  # the surge/heading law under the guidance
    return PreparedRun(spec, tf, x0, grid, law)


def chunks(n_stages: int, chunk_steps: int = CHUNK_STEPS) -> Iterator[tuple[int, int]]:
    """Stage ranges ``[start, stop)`` of the chunks a run is fed: ``2 m + 1`` samples first, then
    ``2 m`` each (every chunk ends on a step boundary)."""
    start, stop = 0, min(2 * chunk_steps + 1, n_stages)
    while start < n_stages:
        yield start, stop
        start, stop = stop, min(stop + 2 * chunk_steps, n_stages)


def feed(run: _core.Run, prep: PreparedRun) -> None:
    """Step ``run`` to its end, chunk by chunk: on SET1/SET2 the core evaluates the reference
    itself (the same code as their ``evaluate``); any other trajectory is sampled here."""
    path = prep.trajectory._core_path
    for start, stop in prep.chunks():
        if path is not None:
            run.advance_path(path, stop)
        else:
            run.advance(*prep.sample(start, stop))


def run(prep: PreparedRun, core_run: _core.Run | None = None) -> SimulationResult:
    """Run ``prep`` to its end (on ``core_run``, built from it, if given) and assemble its
    result."""
    if core_run is None:
        core_run = prep.new_run()
    feed(core_run, prep)
    return result(core_run.finish(), prep)


def result(raw: dict[str, Any], prep: PreparedRun) -> SimulationResult:
    """The result of a finished core run (the core checked that records and indices are
    finite, and handed the arrays over read-only).

    Built without ``__init__``: the frozen dataclass's ``__init__`` and ``__post_init__``
    (one ``setflags`` per array) took 8.5 of the 56 us of a 10-step run, and the core already
    made every array read-only. Every field of :class:`SimulationResult` is set here;
    ``tests/test_simulate.py`` checks that, and that ``__init__`` gives the same result.
    """
    out = object.__new__(SimulationResult)
    out.__dict__.update(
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
        path=raw.get("path"),
        actuator_updates=int(raw.get("actuator_updates", 0)),
        limited_updates=int(raw.get("limited_updates", 0)),
    )
    return out


__all__ = ["CHUNK_STEPS", "PreparedRun", "chunks", "feed", "prepare", "result", "run"]

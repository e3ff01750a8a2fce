"""Results on disk: one NPZ file per run, with the scenario that produced it embedded.

Format ``usvcore_result = 1`` (a NumPy ``.npz`` archive, readable with ``numpy.load(path)``
without pickle):

=========================  ===========  ========================================================
key                        dtype/shape  content
=========================  ===========  ========================================================
``usvcore_result``         int64 ()     format version, 1
``usvcore_version``        str ()       the usvcore that wrote the file
``scenario``               str ()       the scenario as TOML text (:class:`usvcore.Scenario`)
``t``                      f8 (n,)      recorded times (s)
``eta`` ``nu`` ``eta_d``   f8 (n, 3)    the arrays of :class:`usvcore.SimulationResult`,
``eta_d_dot`` ``error``                 one row per recorded time
``tau`` ``disturbance``
``disturbance_estimate``   f8 (n, 3)    absent for controllers without an observer
``miac``                   f8 (3,)      MIAC (44) of x, y, psi over ``[0, last_valid_time]``
``status``                 str ()       ``"ok"`` or ``"diverged"``
``status_reason``          str ()       why a run stopped early (empty when ok)
``status_time``            f8 (0,)|(1,) when it stopped (empty when ok)
``last_valid_time``        f8 (0,)|(1,) end of the valid part (empty if nothing was valid)
``steps``                  int64 ()     RK4 steps taken
``law_name`` ``law_kind``  str ()       runs of a user law only: its name and ``PythonLaw`` or
                                        ``CompiledLaw`` (the scenario then holds a placeholder
                                        controller; ``load_result(path, law=...)`` restores it)
``tau_command``            f8 (n, 3)    optional stages only (actuators, sampled-data control,
``environment_load``       f8 (n, 3)    environment): the command, the environment's load, the
``wave_elevation``         f8 (n,)      wave elevation, the water-jet's ``[T, delta]``, and the
``waterjet``               f8 (n, 2)    actuator update counts; each present only when the run
``actuator_updates``       int64 ()     recorded it
``limited_updates``        int64 ()
=========================  ===========  ========================================================

:func:`load_result` checks every key and shape and returns a
:class:`usvcore.SimulationResult` equal, array for array, to the one saved.
"""

from __future__ import annotations

import os
import zipfile
from dataclasses import replace
from typing import Any

import numpy as np

from ._validate import frozen
from .errors import ConfigurationError
from .scenario import Scenario

#: Version of the result file format.
FORMAT_VERSION = 1

_ROWS3 = ("eta", "nu", "eta_d", "eta_d_dot", "error", "tau", "disturbance")
#: Arrays of the optional stages and their shapes after the sample axis.
_STAGE_ARRAYS: dict[str, tuple[int, ...]] = {
    "tau_command": (3,),
    "environment_load": (3,),
    "wave_elevation": (),
    "waterjet": (2,),
}


def _optional(x: float | None) -> np.ndarray:
    return np.array([] if x is None else [x], dtype=np.float64)


def save_result(result: Any, path: str | os.PathLike[str]) -> None:
    """Write ``result`` (a :class:`usvcore.SimulationResult`) to ``path`` as NPZ.

    Raises
    ------
    ConfigurationError
        The run's trajectory cannot be written to a scenario (a user Trajectory subclass).
    """
    from . import __version__
    from .controllers import OpenLoop
    from .laws import is_law

    law = result.controller if is_law(result.controller) else None
    # A law's code is not data: the file names it, the scenario holds a placeholder.
    sc = result.scenario if law is None else replace(result.scenario, controller=OpenLoop())
    scenario = sc.to_toml()
    arrays: dict[str, np.ndarray] = {
        "usvcore_result": np.array(FORMAT_VERSION, dtype=np.int64),
        "usvcore_version": np.array(__version__),
        "scenario": np.array(scenario),
        "t": np.asarray(result.t),
    }
    for key in _ROWS3:
        arrays[key] = np.asarray(getattr(result, key))
    if result.disturbance_estimate is not None:
        arrays["disturbance_estimate"] = np.asarray(result.disturbance_estimate)
    arrays["miac"] = np.array(result._miac, dtype=np.float64)
    arrays["status"] = np.array(result.status)
    arrays["status_reason"] = np.array(result.status_reason)
    arrays["status_time"] = _optional(result.status_time)
    arrays["last_valid_time"] = _optional(result.last_valid_time)
    arrays["steps"] = np.array(result.steps, dtype=np.int64)
    if law is not None:
        arrays["law_name"] = np.array(law.name)
        arrays["law_kind"] = np.array(type(law).__name__)
    for key in _STAGE_ARRAYS:
        value = getattr(result, key)
        if value is not None:
            arrays[key] = np.asarray(value)
    if result.actuator_updates:
        arrays["actuator_updates"] = np.array(result.actuator_updates, dtype=np.int64)
        arrays["limited_updates"] = np.array(result.limited_updates, dtype=np.int64)
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)  # type: ignore[arg-type]


def load_result(path: str | os.PathLike[str], *, law: Any = None) -> Any:
    """Read a result written by :func:`save_result`; ``law``: the user law (of the name the
    file records) of a run driven by one.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ConfigurationError
        Not a usvcore result file, a missing key or a wrong shape (the message names the key),
        or an embedded scenario that does not load.
    """
    from .simulation import SimulationResult

    where = os.fspath(path)
    try:
        with np.load(path, allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ConfigurationError(f"{where}: not a readable NPZ file ({exc})") from None

    def get(key: str, shape: tuple[int | None, ...] | None = None, kind: str = "f") -> np.ndarray:
        if key not in data:
            raise ConfigurationError(f"{where}: missing key {key!r}")
        arr = data[key]
        if arr.dtype.kind != kind:
            raise ConfigurationError(
                f"{where}: {key}: expected dtype kind {kind!r}, got {arr.dtype}"
            )
        if shape is not None and (
            arr.ndim != len(shape)
            or any(s is not None and s != a for s, a in zip(shape, arr.shape, strict=True))
        ):
            raise ConfigurationError(f"{where}: {key}: expected shape {shape}, got {arr.shape}")
        return arr

    version = int(get("usvcore_result", (), "i"))
    if version != FORMAT_VERSION:
        raise ConfigurationError(
            f"{where}: usvcore_result: this usvcore reads format {FORMAT_VERSION}, got {version}"
        )
    scenario = Scenario.from_toml(str(get("scenario", (), "U")), source=f"{where}: scenario")
    if "law_name" in data:
        name, kind = str(get("law_name", (), "U")), str(get("law_kind", (), "U"))
        if law is None or getattr(law, "name", None) != name:
            got = "" if law is None else f", got a law named {getattr(law, 'name', law)!r}"
            raise ConfigurationError(
                f"law: {where} holds a run of the user law {name!r} ({kind}), whose code a "
                f"result file cannot hold; pass it: load_result(path, law=...){got}"
            )
        scenario = replace(scenario, controller=law)
    t = get("t", (None,))
    n = t.shape[0]
    rows: dict[str, Any] = {key: frozen(get(key, (n, 3))) for key in _ROWS3}
    d_hat = frozen(get("disturbance_estimate", (n, 3))) if "disturbance_estimate" in data else None
    miac = get("miac", (3,))

    def optional(key: str) -> float | None:
        arr = get(key, (None,))
        if arr.shape[0] > 1:
            raise ConfigurationError(f"{where}: {key}: expected 0 or 1 values, got {arr.shape[0]}")
        return float(arr[0]) if arr.size else None

    stages: dict[str, Any] = {
        key: frozen(get(key, (n, *tail))) if key in data else None
        for key, tail in _STAGE_ARRAYS.items()
    }
    for key in ("actuator_updates", "limited_updates"):
        stages[key] = int(get(key, (), "i")) if key in data else 0
    traj = scenario.trajectory
    x0 = scenario.initial_state
    if x0 is None:
        x0 = frozen(np.concatenate([traj.eta0, traj.nu0]))
    return SimulationResult(
        t=frozen(t),
        **rows,
        disturbance_estimate=d_hat,
        controller=scenario.controller,
        vessel=scenario.vessel,
        disturbance_model=scenario.disturbance,
        trajectory=traj,
        dt=scenario.dt,
        t_final=traj.t_final if scenario.t_final is None else scenario.t_final,
        record_every=scenario.record_every,
        steps=int(get("steps", (), "i")),
        status=str(get("status", (), "U")),
        status_time=optional("status_time"),
        status_reason=str(get("status_reason", (), "U")),
        last_valid_time=optional("last_valid_time"),
        initial_state=x0,
        divergence_bound=scenario.divergence_bound,
        _miac=tuple(float(v) for v in miac),  # type: ignore[arg-type]
        actuator=scenario.actuator,
        sampling=scenario.sampling,
        environment=scenario.environment,
        seed=scenario.seed,
        **stages,
    )


__all__ = ["FORMAT_VERSION", "load_result", "save_result"]

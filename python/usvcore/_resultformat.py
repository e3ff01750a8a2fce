"""The layout of a result file (format ``usvcore_result = 1``) and its writer.

The keys, dtypes and shapes are listed in :mod:`usvcore.resultfile`, which reads the files back
and documents the format; :meth:`usvcore.SimulationResult.save` and
:func:`usvcore.save_result` write them through :func:`write_result`.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any

import numpy as np

from ._version import __version__
from .controllers import OpenLoop
from .errors import ConfigurationError
from .laws import CompiledLaw, is_law

#: Version of the result file format.
FORMAT_VERSION = 1

#: The ``(n, 3)`` records every run has.
ROWS3 = ("eta", "nu", "eta_d", "eta_d_dot", "error", "tau", "disturbance")
#: Arrays of the optional stages and their shapes after the sample axis.
STAGE_ARRAYS: dict[str, tuple[int, ...]] = {
    "tau_command": (3,),
    "environment_load": (3,),
    "wave_elevation": (),
    "waterjet": (2,),
    "path": (4,),
}
#: The run's indices, three values each (``observer_error`` absent without an observer).
METRICS = ("miac", "peak_error", "control_effort")
#: The statuses a result file may hold.
STATUSES = ("ok", "diverged")


def _optional(x: float | None) -> np.ndarray:
    return np.array([] if x is None else [x], dtype=np.float64)


def result_arrays(result: Any) -> dict[str, np.ndarray]:
    """The arrays of the file of ``result`` (a :class:`usvcore.SimulationResult`), by key.

    Raises
    ------
    ConfigurationError
        The run's trajectory cannot be written to a scenario (a user Trajectory subclass).
    """
    law = result.controller if is_law(result.controller) else None
    # A law's code is not data: the file names the law, its scenario holds a placeholder.
    spec = result.spec if law is None else dataclasses.replace(result.spec, controller=OpenLoop())
    arrays: dict[str, np.ndarray] = {
        "usvcore_result": np.array(FORMAT_VERSION, dtype=np.int64),
        "usvcore_version": np.array(__version__),
        "scenario": np.array(spec.to_toml()),
        "t": np.asarray(result.t),
    }
    if law is not None:
        arrays["law_name"] = np.array(law.name)
        arrays["law_kind"] = np.array(type(law).__name__)
        arrays["law_n_states"] = np.array(law.n_states, dtype=np.int64)
        if isinstance(law, CompiledLaw):
            arrays["law_params"] = np.array(law.params, dtype=np.float64)
    for key in ROWS3:
        arrays[key] = np.asarray(getattr(result, key))
    if result.disturbance_estimate is not None:
        arrays["disturbance_estimate"] = np.asarray(result.disturbance_estimate)
    arrays["miac"] = np.array(result._miac, dtype=np.float64)
    arrays["peak_error"] = np.array(result._peak_error, dtype=np.float64)
    arrays["control_effort"] = np.array(result._control_effort, dtype=np.float64)
    if result._observer_error is not None:
        arrays["observer_error"] = np.array(result._observer_error, dtype=np.float64)
    arrays["status"] = np.array(result.status)
    arrays["status_reason"] = np.array(result.status_reason)
    arrays["status_time"] = _optional(result.status_time)
    arrays["last_valid_time"] = _optional(result.last_valid_time)
    arrays["steps"] = np.array(result.steps, dtype=np.int64)
    for key in STAGE_ARRAYS:
        value = getattr(result, key)
        if value is not None:
            arrays[key] = np.asarray(value)
    if result.actuator_updates:
        arrays["actuator_updates"] = np.array(result.actuator_updates, dtype=np.int64)
        arrays["limited_updates"] = np.array(result.limited_updates, dtype=np.int64)
    return arrays


def write_result(result: Any, path: str | os.PathLike[str]) -> None:
    """Write ``result`` to ``path`` as NPZ (see :mod:`usvcore.resultfile` for the format).

    Parameters
    ----------
    result : SimulationResult
    path : str or os.PathLike

    Raises
    ------
    ConfigurationError
        The run's trajectory cannot be written to a scenario (a user Trajectory subclass), or
        ``path`` cannot be written (the message names it and says why).
    TypeError
        ``path`` is not a str or os.PathLike (an int, which ``open`` would take for a file
        descriptor, included).
    """
    if not isinstance(path, (str, os.PathLike)):  # an int would be opened as a file descriptor
        raise TypeError(f"path: expected a str or os.PathLike, got {type(path).__name__}")
    arrays = result_arrays(result)
    try:
        with open(path, "wb") as fh:
            np.savez(fh, **arrays)  # type: ignore[arg-type]
    except OSError as exc:
        raise ConfigurationError(
            f"{os.fspath(path)}: cannot write the result file ({exc.strerror or exc})"
        ) from None


__all__ = ["FORMAT_VERSION", "result_arrays", "write_result"]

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
``peak_error``             f8 (3,)      ``max |e_j|`` over every RK4 step
``control_effort``         f8 (3,)      mean ``|tau_j|`` over every RK4 step
``observer_error``         f8 (3,)      ``d - d-hat`` at the last valid time (absent without an
                                        observer)
``status``                 str ()       ``"ok"`` or ``"diverged"``
``status_reason``          str ()       why a run stopped early (empty when ok)
``status_time``            f8 (0,)|(1,) when it stopped (empty when ok)
``last_valid_time``        f8 (0,)|(1,) end of the valid part (empty if nothing was valid)
``steps``                  int64 ()     RK4 steps taken
``law_name`` ``law_kind``  str ()       runs of a user law only: its name and ``PythonLaw`` or
                                        ``CompiledLaw`` (the scenario then holds a placeholder
                                        controller; ``load_result(path, law=...)`` restores it)
``law_n_states``           int64 ()     runs of a user law only: its number of states
``law_params``             f8 (p,)      runs of a compiled law only: its ``params``
``tau_command``            f8 (n, 3)    optional stages only (actuators, sampled-data control,
``environment_load``       f8 (n, 3)    environment): the command, the environment's load, the
``wave_elevation``         f8 (n,)      wave elevation, the water-jet's ``[T, delta]``, and the
``waterjet``               f8 (n, 2)    actuator update counts; each present only when the run
``actuator_updates``       int64 ()     recorded it
``limited_updates``        int64 ()
=========================  ===========  ========================================================

:func:`load_result` checks the file before it trusts it: every key, dtype and shape; a known
status; finite numbers (every array, and every index of an ``"ok"`` run); a time vector that
starts at 0 and increases; step counts >= 0; and that the embedded scenario matches the arrays
(start time and state, end time, number of steps and samples). It returns a
:class:`usvcore.SimulationResult` equal, array for array and index for index, to the one saved.
"""

from __future__ import annotations

import dataclasses
import os
import zipfile
from typing import Any

import numpy as np

from . import _core
from ._resultformat import (
    FORMAT_VERSION,
    METRICS,
    ROWS3,
    STAGE_ARRAYS,
    STATUSES,
    write_result,
)
from ._validate import frozen
from .errors import ConfigurationError
from .laws import is_law
from .path_following import PathFollowing
from .scenario import Scenario
from .simulation import SimulationResult


def save_result(result: SimulationResult, path: str | os.PathLike[str]) -> None:
    """Write ``result`` to ``path`` as NPZ, with its scenario embedded.

    Parameters
    ----------
    result : SimulationResult
    path : str or os.PathLike

    Raises
    ------
    ConfigurationError
        The run's trajectory cannot be written to a scenario (a user Trajectory subclass), or
        the file cannot be written.
    TypeError
        ``result`` is not a SimulationResult, or ``path`` is not a str or os.PathLike.
    """
    if not isinstance(result, SimulationResult):
        raise TypeError(f"result: expected a usvcore.SimulationResult, got {type(result).__name__}")
    write_result(result, path)


class _File:
    """The arrays of a result file, read with checks whose errors name the file and the key."""

    def __init__(self, where: str, data: dict[str, np.ndarray]) -> None:
        self.where = where
        self.data = data

    def error(self, key: str, what: str) -> ConfigurationError:
        return ConfigurationError(f"{self.where}: {key}: {what}")

    def has(self, key: str) -> bool:
        return key in self.data

    def get(self, key: str, shape: tuple[int | None, ...], kind: str = "f") -> np.ndarray:
        if key not in self.data:
            raise ConfigurationError(f"{self.where}: missing key {key!r}")
        arr = self.data[key]
        if arr.dtype.kind != kind:
            raise self.error(key, f"expected dtype kind {kind!r}, got {arr.dtype}")
        if arr.ndim != len(shape) or any(
            s is not None and s != a for s, a in zip(shape, arr.shape, strict=True)
        ):
            raise self.error(key, f"expected shape {shape}, got {arr.shape}")
        if kind == "f" and not np.all(np.isfinite(arr)):
            raise self.error(key, "holds NaN or inf; a result's records are finite")
        return arr

    def count(self, key: str) -> int:
        value = int(self.get(key, (), "i"))
        if value < 0:
            raise self.error(key, f"must be >= 0, got {value}")
        return value

    def text(self, key: str) -> str:
        return str(self.get(key, (), "U"))

    def optional(self, key: str) -> float | None:
        arr = self.get(key, (None,))
        if arr.shape[0] > 1:
            raise self.error(key, f"expected 0 or 1 values, got {arr.shape[0]}")
        return float(arr[0]) if arr.size else None

    def metric(self, key: str, ok: bool) -> tuple[float, float, float]:
        if key not in self.data:
            raise ConfigurationError(f"{self.where}: missing key {key!r}")
        arr = self.data[key]
        if arr.dtype.kind != "f" or arr.shape != (3,):
            raise self.error(key, f"expected 3 floats, got {arr.dtype} {arr.shape}")
        if ok and not np.all(np.isfinite(arr)):
            raise self.error(key, f"must be finite under status 'ok', got {arr.tolist()}")
        return (float(arr[0]), float(arr[1]), float(arr[2]))


def _read(path: str | os.PathLike[str]) -> _File:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path: expected a str or os.PathLike, got {type(path).__name__}")
    where = os.fspath(path)
    try:
        fh = open(path, "rb")  # closed by the with below, whatever np.load does
    except OSError as exc:
        raise ConfigurationError(f"{where}: cannot read the file ({exc.strerror or exc})") from None
    with fh:
        if fh.read(4) not in (b"PK\x03\x04", b"PK\x05\x06"):
            raise ConfigurationError(
                f"{where}: not a usvcore result file (an NPZ archive written by "
                "SimulationResult.save)"
            )
        fh.seek(0)
        try:
            with np.load(fh, allow_pickle=False) as npz:
                data = {k: npz[k] for k in npz.files}
        except (OSError, ValueError, zipfile.BadZipFile, EOFError, KeyError) as exc:
            raise ConfigurationError(
                f"{where}: not a usvcore result file (a damaged NPZ archive: {exc})"
            ) from None
    if "usvcore_result" not in data:
        raise ConfigurationError(
            f"{where}: not a usvcore result file (an NPZ archive without 'usvcore_result')"
        )
    return _File(where, data)


def _check_against(
    f: _File,
    scenario: Scenario,
    t: np.ndarray,
    status: str,
    steps: int,
    last_valid: float | None,
    rows: dict[str, np.ndarray],
    has_d_hat: bool,
) -> None:
    """The arrays must be those of the embedded scenario's run."""
    n = t.shape[0]
    if n and t[0] != 0.0:
        raise f.error("t", f"must start at 0, got {float(t[0])!r}")
    if np.any(np.diff(t) <= 0.0):
        i = int(np.flatnonzero(np.diff(t) <= 0.0)[0])
        a, b = float(t[i]), float(t[i + 1])
        raise f.error("t", f"must increase, got t[{i}] = {a!r} then t[{i + 1}] = {b!r}")
    tf = scenario.end_time
    x0 = scenario.start_state
    if n and not (np.array_equal(rows["eta"][0], x0[:3]) and np.array_equal(rows["nu"][0], x0[3:])):
        raise f.error(
            "eta", f"the first sample does not match the scenario's initial state {x0.tolist()}"
        )
    ctrl = scenario.controller
    observer = ctrl.kind == "dobsmc" or (
        isinstance(ctrl, PathFollowing) and ctrl.law.kind == "dobsmc"  # the 2-DOF observer
    )
    is_user_law = scenario.controller.kind == "law"  # a law's d-hat is recorded if it gives one
    if (
        not is_user_law and has_d_hat != observer and (n or has_d_hat)
    ):  # a run without samples records no d-hat
        raise f.error(
            "disturbance_estimate",
            f"{'missing' if observer else 'present'} for a {scenario.controller.kind!r} controller",
        )
    if status == "ok":
        want = _core.TimeGrid(scenario.dt, tf).n_steps
        if steps != want:
            raise f.error("steps", f"the scenario's run takes {want} steps, got {steps}")
        k = scenario.record_every
        samples = steps // k + 1 + (1 if steps % k else 0)
        if n != samples:
            raise f.error("t", f"the scenario's run records {samples} samples, got {n}")
        if t[-1] != tf:
            raise f.error("t", f"must end at the scenario's t_final = {tf!r}, got {float(t[-1])!r}")
        if last_valid != tf:
            raise f.error(
                "last_valid_time", f"must be t_final = {tf!r} when ok, got {last_valid!r}"
            )
    elif n and last_valid is not None and t[-1] > last_valid:
        raise f.error("t", f"ends at {float(t[-1])!r}, after last_valid_time = {last_valid!r}")


def _check_law(f: _File, law: Any) -> None:
    """``law`` must be the law the file's run was driven by: its name and kind, and (in files
    that record them) its number of states and a compiled law's ``params``."""
    name, kind = f.text("law_name"), f.text("law_kind")
    held = f"{f.where} holds a run of the user law {name!r} ({kind})"
    if law is None or law.name != name:
        got = "" if law is None else f", got a law named {law.name!r}"
        raise ConfigurationError(
            f"law: {held}, whose code a result file cannot hold; pass it: "
            f"load_result(path, law=...){got}"
        )
    if type(law).__name__ != kind:
        raise ConfigurationError(f"law: {held}, got a {type(law).__name__} of that name")
    if f.has("law_n_states"):
        n = f.count("law_n_states")
        if law.n_states != n:
            raise ConfigurationError(
                f"law: {held} with n_states = {n}, got a law with n_states = {law.n_states}"
            )
    if f.has("law_params"):
        params = f.get("law_params", (None,))
        if kind != "CompiledLaw":
            raise f.error("law_params", f"present for a {kind}")
        if params.shape != law.params.shape:
            raise ConfigurationError(
                f"law: {held} with {params.size} params, got a law with {law.params.size}"
            )
        differ = np.flatnonzero(params != law.params)
        if differ.size:
            i = int(differ[0])
            raise ConfigurationError(
                f"law: {held} with params[{i}] = {float(params[i])!r}, got a law with "
                f"params[{i}] = {float(law.params[i])!r}"
            )


def load_result(path: str | os.PathLike[str], *, law: Any = None) -> SimulationResult:
    """Read a result written by :func:`save_result`, checking it first (module docstring).

    Parameters
    ----------
    path : str or os.PathLike
    law : PythonLaw or CompiledLaw, optional
        The user law of a run driven by one: the file records the law's name, kind (class),
        number of states and (compiled law) ``params``, not its code, so the law must be
        passed back, and must match what the file records. Refused for the run of a built-in
        controller.

    Returns
    -------
    SimulationResult
        Equal, array for array and index for index, to the one saved.

    Raises
    ------
    ConfigurationError
        Not a usvcore result file; a missing key, a wrong dtype or shape, NaN or inf, a time
        vector that does not increase, an unknown status, a negative count, or an embedded
        scenario that does not load or does not match the arrays (the message names the file
        and the key); a file of a user law's run without that law, or with a law whose name,
        kind, number of states or ``params`` differ from the file's (``law``); a ``law`` for the
        run of a built-in controller.
    TypeError
        ``law`` is neither a PythonLaw nor a CompiledLaw, or ``path`` is not a path.
    """
    f = _read(path)
    version = int(f.get("usvcore_result", (), "i"))
    if version != FORMAT_VERSION:
        raise f.error(
            "usvcore_result", f"this usvcore reads format {FORMAT_VERSION}, got {version}"
        )
    scenario = Scenario.from_toml(f.text("scenario"), source=f"{f.where}: scenario")
    if law is not None and not is_law(law):
        raise TypeError(
            f"law: expected a usvcore.PythonLaw or usvcore.CompiledLaw, got {type(law).__name__}"
        )
    if f.has("law_name"):
        _check_law(f, law)
        scenario = dataclasses.replace(scenario, controller=law)
    elif law is not None:
        raise ConfigurationError(
            f"law: {f.where} holds a run of the built-in controller "
            f"{scenario.controller.kind!r}, not of a user law; drop law="
        )
    status = f.text("status")
    if status not in STATUSES:
        raise f.error("status", f"expected one of {list(STATUSES)}, got {status!r}")
    ok = status == "ok"
    t = f.get("t", (None,))
    n = t.shape[0]
    rows: dict[str, Any] = {key: frozen(f.get(key, (n, 3))) for key in ROWS3}
    has_d_hat = f.has("disturbance_estimate")
    d_hat = frozen(f.get("disturbance_estimate", (n, 3))) if has_d_hat else None
    metrics = {key: f.metric(key, ok) for key in METRICS}
    observer = f.metric("observer_error", ok) if f.has("observer_error") else None
    if observer is None and has_d_hat:
        raise ConfigurationError(f"{f.where}: missing key 'observer_error'")
    stages: dict[str, Any] = {
        key: frozen(f.get(key, (n, *tail))) if f.has(key) else None
        for key, tail in STAGE_ARRAYS.items()
    }
    for key in ("actuator_updates", "limited_updates"):
        stages[key] = f.count(key) if f.has(key) else 0
    if stages["limited_updates"] > stages["actuator_updates"]:
        raise f.error(
            "limited_updates",
            f"{stages['limited_updates']} exceeds actuator_updates = {stages['actuator_updates']}",
        )
    steps = f.count("steps")
    status_time = f.optional("status_time")
    last_valid = f.optional("last_valid_time")
    if ok and status_time is not None:
        raise f.error("status_time", f"must be empty when ok, got {status_time!r}")
    _check_against(f, scenario, t, status, steps, last_valid, rows, has_d_hat)
    return SimulationResult(
        t=frozen(t),
        **rows,
        disturbance_estimate=d_hat,
        spec=scenario,
        steps=steps,
        status=status,
        status_time=status_time,
        status_reason=f.text("status_reason"),
        last_valid_time=last_valid,
        _miac=metrics["miac"],
        _peak_error=metrics["peak_error"],
        _control_effort=metrics["control_effort"],
        _observer_error=observer,
        **stages,
    )


__all__ = ["FORMAT_VERSION", "load_result", "save_result"]

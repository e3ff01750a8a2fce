"""Results as tables: columns of :class:`~usvcore.SimulationResult` and
:class:`~usvcore.BatchResult`, as a dict of numpy arrays or a :class:`pandas.DataFrame`.

- :func:`result_columns`: one row per recorded sample of a run (``t``, the pose, the
  velocity, the reference, the errors, the control, the disturbance and, where the run has
  them, the estimate, the command, the environment's load and the water-jet);
- :func:`batch_columns`: one row per run of a batch (its scenario's parameters, flattened to
  dotted column names, and its indices).

``SimulationResult.to_dict`` / ``to_dataframe`` and ``BatchResult.to_dict`` / ``to_dataframe``
call these. pandas is optional (``pip install pandas``); the dicts need only numpy,
and ``pandas.DataFrame(result.to_dict())`` equals ``result.to_dataframe()``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    import pandas as pd

# The result types are named here for the reader only. Importing them, even under
# TYPE_CHECKING, would make this module and the result classes (whose methods call it) import
# each other in a circle; the functions take the results duck-typed.
SimulationResult = Any
BatchResult = Any
Scenario = Any

#: Channel suffixes of the pose-like signals (eta, eta_d, errors) and the force-like ones.
POSE = ("x", "y", "psi")
VELOCITY = ("u", "v", "r")
FORCE = ("X", "Y", "N")


def require_pandas(what: str) -> Any:
    """The :mod:`pandas` module, or an ImportError that says how to get it.

    Parameters
    ----------
    what : str
        The method that needs pandas, for the message.

    Returns
    -------
    module
        :mod:`pandas`.

    Raises
    ------
    ImportError
        pandas is not installed.
    """
    try:
        import pandas
    except ImportError as exc:
        raise ImportError(
            f"{what} needs pandas, an optional dependency of usvcore: "
            "pip install pandas (the pandas extra: pip install '.[pandas]' from a checkout); "
            f"{what.replace('to_dataframe', 'to_dict')} gives the same columns as numpy arrays"
        ) from exc
    return pandas


def _split(out: dict[str, NDArray[Any]], names: Sequence[str], array: NDArray[Any] | None) -> None:
    if array is None:
        return
    for j, name in enumerate(names):
        out[name] = array[:, j]


def result_columns(res: SimulationResult) -> dict[str, NDArray[Any]]:
    """The records of one run as named columns, one entry per recorded sample.

    Parameters
    ----------
    res : SimulationResult

    Returns
    -------
    dict of str to (n,) ndarray
        Read-only views of the result's arrays, in this order: ``t``; ``x, y, psi`` (pose);
        ``u, v, r`` (velocity); ``x_d, y_d, psi_d`` (reference) and ``x_d_dot, y_d_dot,
        psi_d_dot`` (its derivative); ``x_e, y_e, psi_e`` (errors, heading wrapped);
        ``X, Y, N`` (control delivered); ``d_X, d_Y, d_N`` (true disturbance); then, only where
        the run has them: ``d_hat_X, d_hat_Y, d_hat_N`` (observer estimate), ``X_cmd, Y_cmd,
        N_cmd`` (the controller's command, with actuators or sampling), ``load_X, load_Y,
        load_N`` (environment load), ``wave_elevation``, ``jet_thrust, jet_angle``.
    """
    out: dict[str, NDArray[Any]] = {"t": res.t}
    _split(out, POSE, res.eta)
    _split(out, VELOCITY, res.nu)
    _split(out, [f"{c}_d" for c in POSE], res.eta_d)
    _split(out, [f"{c}_d_dot" for c in POSE], res.eta_d_dot)
    _split(out, [f"{c}_e" for c in POSE], res.error)
    _split(out, FORCE, res.tau)
    _split(out, [f"d_{c}" for c in FORCE], res.disturbance)
    _split(out, [f"d_hat_{c}" for c in FORCE], res.disturbance_estimate)
    _split(out, [f"{c}_cmd" for c in FORCE], res.tau_command)
    _split(out, [f"load_{c}" for c in FORCE], res.environment_load)
    if res.wave_elevation is not None:
        out["wave_elevation"] = res.wave_elevation
    _split(out, ("jet_thrust", "jet_angle"), res.waterjet)
    _split(out, ("cross_track_error", "along_track", "leg", "psi_los"), res.path)
    return out


def result_frame(res: SimulationResult) -> pd.DataFrame:
    """:func:`result_columns` as a DataFrame (one row per sample; see there for the columns).

    Parameters
    ----------
    res : SimulationResult

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    ImportError
        pandas is not installed.
    """
    pd = require_pandas("SimulationResult.to_dataframe")
    return pd.DataFrame(result_columns(res))


# -- batches ----------------------------------------------------------------------------------


def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    """``value`` into ``out`` under dotted names: tables as ``a.b``, arrays as ``a[i]`` and
    ``a[i,j]``, lists of tables as ``a[i].b``."""
    if isinstance(value, Mapping):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}" if prefix else str(k), v, out)
        return
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            if isinstance(v, (list, tuple)) and not any(isinstance(w, Mapping) for w in v):
                for j, w in enumerate(v):
                    out[f"{prefix}[{i},{j}]"] = w
            else:
                _flatten(f"{prefix}[{i}]", v, out)
        return
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        value = value.item()
    out[prefix] = value


def _controller_params(scenario: Scenario) -> dict[str, Any]:
    from .controllers import Adsc, DobSmc, OpenLoop, PathFollowing, Pid
    from .laws import CompiledLaw, is_law
    from .spec import _vessel_doc

    c = scenario.controller
    doc: dict[str, Any]
    if isinstance(c, DobSmc | Pid | Adsc | OpenLoop | PathFollowing):
        # every setting, defaults included, so that a batch's columns are complete
        doc = c.to_core()
        if c.model is not None:
            doc["model"] = _vessel_doc(c.model)
        law: Any = getattr(c, "law", None)
        if law is not None and is_law(law):  # a path follower's own law, described as data
            doc["law"] = {"name": law.name, "type": type(law).__name__, "n_states": law.n_states}
    elif is_law(c):
        # a user law: what describes it as data (its code does not go into a table)
        doc = {"name": c.name, "type": type(c).__name__, "n_states": c.n_states}
        if isinstance(c, CompiledLaw):
            doc["params"] = c.params.tolist()
    else:  # pragma: no cover - a Scenario holds one of the controllers above
        doc = {"type": type(c).__name__}
    doc.pop("kind", None)
    return doc


def scenario_row(scenario: Scenario) -> dict[str, Any]:
    """One scenario's parameters as flat, named values.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    dict
        ``trajectory``, ``controller`` (kind), ``vessel``, ``disturbance`` (names); ``dt``,
        ``integrator``, ``t_final`` (the trajectory's when the scenario leaves it open),
        ``record_every``, ``seed``; the controller's gains as ``controller.k[0]``,
        ``controller.h[0,1]``, ... (for C2 also ``controller.integral_frame``,
        ``controller.derivative``, ``controller.xi0[0]``, ...; for a user law, ``controller``
        is ``"law"`` and ``controller.name``, ``controller.type`` (``"PythonLaw"`` or
        ``"CompiledLaw"``), ``controller.n_states`` and, for a compiled law,
        ``controller.params[0]``, ... describe it); the vessel's 24 parameters as
        ``vessel.m``, ... and ``vessel.coriolis_form``; the optional stages as in the scenario
        file (``actuator.max[0]``, ``sampling.period``, ``environment.waves.hs``, ...).
    """
    from .spec import stages_doc

    s = scenario
    row: dict[str, Any] = {
        "trajectory": s.trajectory.name,
        "controller": s.controller.kind,
        "vessel": s.vessel.name,
        "disturbance": s.disturbance.name,
        "dt": s.dt,
        "integrator": s.integrator,
        "t_final": s.trajectory.t_final if s.t_final is None else s.t_final,
        "record_every": s.record_every,
        "seed": s.seed,
    }
    _flatten("controller", _controller_params(s), row)
    _flatten("vessel", s.vessel.to_dict(), row)
    row["vessel.coriolis_form"] = s.vessel.coriolis_form  # the reading of (5), default included
    _flatten("", stages_doc(s.actuator, s.sampling, s.environment, 0), row)
    return row


def _column(values: list[Any]) -> NDArray[Any]:
    """One column as an array: int64 or bool when every row has a value of that type, float64
    (NaN where a row has none) for numbers, else object (None where a row has none)."""
    present = [v for v in values if v is not None]
    full = len(present) == len(values)
    if present and all(isinstance(v, bool) for v in present):
        return np.array(values, dtype=bool) if full else np.array(values, dtype=object)
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present) and full:
        try:
            return np.array(values, dtype=np.int64)
        except OverflowError:
            return np.array(values, dtype=object)
    if present and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        return np.array([np.nan if v is None else float(v) for v in values], dtype=np.float64)
    return np.array(values, dtype=object)


def batch_columns(batch: BatchResult) -> dict[str, NDArray[Any]]:
    """A batch as named columns, one entry per run (row ``i`` is ``batch.scenarios[i]``).

    Parameters
    ----------
    batch : BatchResult

    Returns
    -------
    dict of str to (n,) ndarray
        The parameters of :func:`scenario_row` (a parameter that some runs do not have, such
        as another controller's gain, is NaN or None there), then ``status``, ``message``,
        ``steps``, ``last_valid_time``, ``miac_x, miac_y, miac_psi``, ``peak_error_x, ...``,
        ``control_effort_X, control_effort_Y, control_effort_N``, ``observer_error_X, ...``
        and ``limited_fraction``; for a batch with path followers whose records were kept
        (``metrics_only=False``), also their :func:`usvcore.path_metrics` (transient 20 s):
        ``rms_cross_track``, ``max_cross_track``, ``iae_cross_track`` and ``finish_time``
        (NaN for the other runs, a failed one and an unfinished path's ``finish_time``).
    """
    rows = [scenario_row(s) for s in batch.scenarios]
    names: dict[str, None] = {}
    for row in rows:
        names.update(dict.fromkeys(row))
    out = {name: _column([row.get(name) for row in rows]) for name in names}
    out["status"] = np.asarray(batch.status, dtype=object)
    out["message"] = np.array(batch.messages, dtype=object)
    out["steps"] = np.asarray(batch.steps)
    out["last_valid_time"] = np.asarray(batch.last_valid_time)
    for metric, channels in (
        ("miac", POSE),
        ("peak_error", POSE),
        ("control_effort", FORCE),
        ("observer_error", FORCE),
    ):
        values = getattr(batch, metric)
        for j, c in enumerate(channels):
            out[f"{metric}_{c}"] = values[:, j]
    assert batch.limited_fraction is not None
    out["limited_fraction"] = np.asarray(batch.limited_fraction)
    out.update(_path_columns(batch))
    return out


#: The path-following figures in a batch's columns (:func:`usvcore.path_metrics`).
PATH_METRICS = ("rms_cross_track", "max_cross_track", "iae_cross_track", "finish_time")


def _path_columns(batch: BatchResult) -> dict[str, NDArray[Any]]:
    results = batch.results
    if results is None or not any(r is not None and r.path is not None for r in results):
        return {}
    out = {name: np.full(len(results), np.nan) for name in PATH_METRICS}
    for i, r in enumerate(results):
        if r is None or r.path is None or r.status != "ok" or r.t[-1] <= 20.0:
            continue
        m = r.path_metrics(transient=20.0)
        for name in PATH_METRICS:
            value = getattr(m, name)
            out[name][i] = np.nan if value is None else value
    return out


def batch_frame(batch: BatchResult) -> pd.DataFrame:
    """:func:`batch_columns` as a DataFrame (one row per run; see there for the columns).

    Parameters
    ----------
    batch : BatchResult

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    ImportError
        pandas is not installed.
    """
    pd = require_pandas("BatchResult.to_dataframe")
    return pd.DataFrame(batch_columns(batch))


__all__ = [
    "batch_columns",
    "batch_frame",
    "require_pandas",
    "result_columns",
    "result_frame",
    "scenario_row",
]

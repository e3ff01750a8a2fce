"""Which reading of the paper's open settings reproduces Tables 2 and 3 (``reproduce --fit``).

The paper fixes the vessel (Table 1), the disturbance (43), the gains and the trajectories, but
not everything a simulation needs. This module searches the settings it leaves open *that the
model exposes*, for C2 (:class:`usvcore.Pid`, (42)) and C3 (:class:`usvcore.DobSmc`,
(15)-(21)) separately:

- the vessel's reading of C(nu) in (5): ``m23`` as printed, or the symmetric
  ``(m23 + m32) / 2`` of Skjetne's CyberShip II model (``Vessel.coriolis``), in the plant and in
  C3's model alike;
- the integration scheme and step: RK4 or fixed-step explicit Euler (``integrator``), at
  ``dt`` = 1 ms and coarser;
- sampled-data control with a zero-order hold at a period ``T_c``
  (:class:`usvcore.SampledControl`), or continuous-time control;
- C3's boundary layer ``delta`` of (18), and the observer's start: ``d_hat0`` = 0 (usvcore's
  default, Z(0) = -H^-1 nu(0)), Z(0) = 0 (d-hat(0) = H^-1 nu(0)) or d-hat(0) = d(0) of (43) (an
  exact start);
- C2 (42) with its gains as printed (Kp = Kd = 100, Ki = 20): the frame of its integral
  (earth or body, ``Pid.integral_frame``), its derivative on the error or on the measurement
  (``Pid.derivative``), and the integral's initial value (``Pid.xi0``): 0, or the value whose
  ``Ki xi(0)`` cancels d(0) of (43) at the start.

The objective (:func:`log_residual`) is the largest ``|log(ours / paper)|`` over the six MIAC
entries (44) of a controller (SET1 and SET2, x, y, psi): ``exp`` of it is the factor by which
the worst entry misses the paper's. Each controller is fitted by a coarse grid, run with
:func:`usvcore.simulate_batch`, then a local refinement of the continuous settings around the
best grid point (:func:`scipy.optimize.minimize_scalar` on ``log10`` of ``delta`` or ``T_c``).

What the model has no option for is not searched (:data:`NOT_SEARCHED`).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

from .._validate import _describe
from ..batch import simulate_batch
from ..controllers import DobSmc
from ..errors import ConfigurationError
from ..sampling import boundary_layer_period_limit
from ..scenario import Scenario
from ._miac import CHANNELS, PAPER_MIAC, SETS, jsonable
from .readings import (
    CORIOLIS_READINGS,
    D_HAT0_READINGS,
    INTEGRATORS,
    PID_DERIVATIVES,
    PID_FRAMES,
    XI0_READINGS,
    Reading,
)

#: The controllers the search fits.
FIT_CONTROLLERS = ("C2", "C3")

#: Coarse grid of C3: boundary layer, observer start, (control period, RK4 step).
C3_DELTAS = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0)
C3_TIMING: tuple[tuple[float | None, float], ...] = (
    (None, 1e-3),
    (None, 1e-2),
    (None, 5e-3),
    (0.002, 1e-3),
    (0.01, 1e-3),
    (0.05, 1e-3),
)
#: Coarse grid of C2: (control period, RK4 step).
C2_TIMING: tuple[tuple[float | None, float], ...] = (
    (None, 1e-3),
    (None, 5e-3),
    (None, 1e-2),
    (0.01, 1e-3),
    (0.02, 1e-3),
    (0.05, 1e-3),
    (0.1, 1e-3),
    (0.2, 1e-3),
)
#: Evaluations of the local refinement (per controller).
REFINE_EVALUATIONS = 16

#: What a reader might also try that the search leaves out.
NOT_SEARCHED = (
    "adaptive-step integration such as Matlab's ode45 (the core integrates at fixed steps; "
    "how far the default reading is from a converged one is checked at a 4x finer step)",
    "gains other than the printed ones (the question is which reading of the paper's own "
    "settings fits, not a retune)",
)

#: Where the committed result of the search lives, in the package.
DATA_FILE = "data/fit.json"


def log_residual(
    ours: Mapping[str, Mapping[str, float]], paper: Mapping[str, Sequence[float]]
) -> float:
    """The search's objective: the largest ``|log(ours / paper)|`` over SET1, SET2 and x, y, psi.

    Parameters
    ----------
    ours : mapping
        ``{SET: {"x": ..., "y": ..., "psi": ...}}``: the six MIAC entries of a controller.
    paper : mapping
        ``{SET: (x, y, psi)}``: the paper's six entries.

    Returns
    -------
    float
        The residual (>= 0; 0 is an exact match), finite for any positive finite entries
        (``log(ours) - log(paper)`` where the ratio would overflow or underflow a float);
        ``inf`` when an entry of ``ours`` is missing or None (a diverged run), not finite or
        not positive.

    Raises
    ------
    ConfigurationError
        A paper entry that is not a finite number > 0.
    TypeError
        An entry of ``ours`` that is neither a number nor None.
    """
    worst = 0.0
    for s in SETS:
        for i, ch in enumerate(CHANNELS):
            raw = paper[s][i]
            try:
                p = float(raw)
            except (TypeError, ValueError, OverflowError):
                raise ConfigurationError(
                    f"paper[{s!r}][{i}]: expected a number > 0, got {_number_text(raw)}"
                ) from None
            if not (math.isfinite(p) and p > 0):
                raise ConfigurationError(f"paper[{s!r}][{i}]: expected a number > 0, got {p}")
            v = ours[s][ch]
            if v is None:
                return math.inf
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise TypeError(
                    f"ours[{s!r}][{ch!r}]: expected a number or None, got {_describe(v)}"
                )
            if v <= 0 or (isinstance(v, (float, np.floating)) and not math.isfinite(v)):
                return math.inf
            try:
                ratio = v / p
            except OverflowError:  # an int beyond a float
                ratio = math.inf
            if math.isfinite(ratio) and ratio >= sys.float_info.min:
                worst = max(worst, abs(math.log(ratio)))
            else:  # the ratio over- or underflows a float: the logs do not
                worst = max(worst, abs(math.log(v) - math.log(p)))
    return worst


def _paper(controller: str) -> dict[str, tuple[float, ...]]:
    return {s: PAPER_MIAC[s][controller] for s in SETS}


class _Search:
    """Evaluates readings in batches (each reading: SET1 and SET2), counting the runs."""

    def __init__(self, controller: str, threads: int) -> None:
        self.paper = _paper(controller)
        self.threads = threads
        self.runs = 0
        self.seen: dict[Reading, float] = {}

    def evaluate(self, readings: Sequence[Reading]) -> list[float]:
        todo = [r for r in dict.fromkeys(readings) if r not in self.seen]
        if todo:
            scenarios = [r.scenario(s) for r in todo for s in SETS]
            batch = simulate_batch(scenarios, threads=self.threads, progress=False)
            self.runs += len(scenarios)
            for i, r in enumerate(todo):
                ours = {}
                for j, s in enumerate(SETS):
                    k = 2 * i + j
                    ok = batch.status[k] == "ok"
                    ours[s] = {
                        ch: (float(batch.miac[k, c]) if ok else math.nan)
                        for c, ch in enumerate(CHANNELS)
                    }
                self.seen[r] = log_residual(ours, self.paper)
        return [self.seen[r] for r in readings]

    def refine(self, best: Reading, field: str, bounds: tuple[float, float]) -> Reading:
        """Minimise over ``log10`` of one continuous field (``delta`` or ``period``)."""

        def make(x: float) -> Reading:
            if field == "delta":
                value = float(f"{10.0**x:.4g}")  # a value the report writes exactly
                return replace(best, delta=value)
            # T_c: a whole number of steps of 1 ms
            return replace(best, dt=1e-3, period=max(1, round(10.0**x * 1e3)) / 1e3)

        def f(x: float) -> float:
            v = self.evaluate([make(x)])[0]
            return v if math.isfinite(v) else 1e3

        opt = minimize_scalar(
            f,
            bounds=bounds,
            method="bounded",
            options={"maxiter": REFINE_EVALUATIONS, "xatol": 1e-3},
        )
        cand = make(float(opt.x))
        return min((best, cand), key=lambda r: self.seen.get(r, math.inf))


def _c3_grid() -> list[Reading]:
    return [
        Reading(dt, period, delta, key, integrator=scheme, coriolis=cor)
        for cor in CORIOLIS_READINGS
        for scheme in INTEGRATORS
        for delta in C3_DELTAS
        for key in D_HAT0_READINGS
        for period, dt in C3_TIMING
    ]


def _c2_grid() -> list[Reading]:
    return [
        Reading(
            dt,
            period,
            integrator=scheme,
            coriolis=cor,
            integral_frame=frame,
            derivative=deriv,
            xi0=xi0,
        )
        for cor in CORIOLIS_READINGS
        for scheme in INTEGRATORS
        for frame in PID_FRAMES
        for deriv in PID_DERIVATIVES
        for xi0 in XI0_READINGS
        for period, dt in C2_TIMING
    ]


def default_reading(controller: str) -> Reading:
    """usvcore's default reading, the one ``usvcore reproduce`` runs.

    Parameters
    ----------
    controller : {"C2", "C3"}

    Returns
    -------
    Reading
        RK4 dt = 1 ms, continuous-time control, C(nu) as printed; for C3 Δ = 0.1 and
        d-hat(0) = 0; for C2 the integral in the earth frame, the derivative on the error and
        xi(0) = 0.

    Raises
    ------
    ConfigurationError
        ``controller`` is not "C2" or "C3".
    """
    if controller == "C3":
        return Reading(1e-3, None, 0.1, "0")
    if controller == "C2":
        return Reading(1e-3, None, integral_frame="earth", derivative="error", xi0="0")
    raise ConfigurationError(f"controller: expected 'C2' or 'C3', got {controller!r}")


def fit_controller(controller: str, *, threads: int = 1) -> dict[str, Any]:
    """Search the readings of one controller: coarse grid, then local refinement.

    Parameters
    ----------
    controller : {"C2", "C3"}
    threads : int
        Threads of :func:`usvcore.simulate_batch`.

    Returns
    -------
    dict
        ``scenarios`` ({SET: TOML text} of the best reading), ``miac`` (the six entries those
        scenarios give, run by :meth:`usvcore.Scenario.run`), ``paper``, ``log_residual``,
        ``worst_factor`` (its exp), ``reading``, ``description``, ``period_limit`` (C3
        sampled: the largest stable period of its boundary layer), ``default`` (the default
        reading's ``miac``, ``log_residual``, ``worst_factor`` and ``description``),
        ``grid`` (size of the coarse grid, in readings), ``attribution`` (for each setting of
        the best reading that differs from the default, the worst factor with it put back),
        ``step_check`` and ``best_step_check`` (how far the default and the best reading's
        entries move at a :data:`CHECK_REFINEMENT` times finer step), ``searched`` (readings
        evaluated, how many diverged, and the range of :func:`worst_factor` over them) and
        ``runs`` (simulations run).

    Raises
    ------
    ConfigurationError
        ``controller`` is not "C2" or "C3".
    """
    base = default_reading(controller)
    search = _Search(controller, threads)
    grid = _c3_grid() if controller == "C3" else _c2_grid()
    values = search.evaluate(grid)
    best = grid[int(np.argmin(values))]
    if controller == "C3":
        assert best.delta is not None
        lo = math.log10(best.delta)
        best = search.refine(best, "delta", (lo - 0.5, lo + 0.5))
    if best.period is not None:
        lo = math.log10(best.period)
        best = search.refine(best, "period", (lo - 0.5, lo + 0.5))
    best = _simplify(search, best, base)
    paper = _paper(controller)
    out = _summary(best, paper)
    out["default"] = {k: v for k, v in _summary(base, paper).items() if k != "scenarios"}
    out["grid"] = len(grid)
    out["attribution"] = _attribution(search, best, base)
    out["step_check"] = _step_check(base)
    out["best_step_check"] = _step_check(best)
    finite = [v for v in search.seen.values() if math.isfinite(v)]
    out["searched"] = {
        "readings": len(search.seen),
        "diverged": len(search.seen) - len(finite),
        "factor_range": [math.exp(min(finite)), math.exp(max(finite))] if finite else None,
    }
    out["runs"] = search.runs + 4 + 8  # and the final runs of the summaries and step checks
    return out


#: The step check (:func:`_step_check`) divides a reading's step by this.
CHECK_REFINEMENT = 4


#: A setting of the best reading goes back to its default when that costs less than this
#: relative increase of the worst factor (:func:`_simplify`).
SIMPLIFY_TOLERANCE = 1e-3


def _simplify(search: _Search, best: Reading, base: Reading) -> Reading:
    """The best reading with every setting that does not matter put back to its default: one
    field at a time, kept at the default when the worst factor grows by less than
    :data:`SIMPLIFY_TOLERANCE` (relative). The reading reported is then the one closest to the
    paper with the fewest departures from usvcore's defaults."""
    value = search.evaluate([best])[0]
    for name in Reading.__dataclass_fields__:
        if getattr(best, name) == getattr(base, name):
            continue
        back = replace(best, **{name: getattr(base, name)})
        v = search.evaluate([back])[0]
        if math.isfinite(v) and v - value < math.log1p(SIMPLIFY_TOLERANCE):
            best, value = back, v
    return best


def _attribution(search: _Search, best: Reading, base: Reading) -> list[dict[str, Any]]:
    """What each setting of the best reading contributes: the worst factor of the best reading
    with that one setting put back to its default (every other setting kept), for each field in
    which the best reading differs from the default one."""
    rows = []
    for name in Reading.__dataclass_fields__:
        if getattr(best, name) == getattr(base, name):
            continue
        back = replace(best, **{name: getattr(base, name)})
        value = search.evaluate([back])[0]
        rows.append(
            {
                "field": name,
                "best": getattr(best, name),
                "default": getattr(base, name),
                "factor_without": worst_factor(value),
            }
        )
    return rows


def _step_check(reading: Reading) -> dict[str, Any]:
    """How much a reading's six MIAC entries move when its step is divided by
    :data:`CHECK_REFINEMENT` (same scheme): the integration error the reading carries."""
    fine = replace(reading, dt=reading.dt / CHECK_REFINEMENT)
    batch = simulate_batch(
        [r.scenario(s) for r in (reading, fine) for s in SETS], threads=1, progress=False
    )
    coarse, finer = batch.miac[:2], batch.miac[2:]
    return {
        "dt": reading.dt,
        "fine_dt": fine.dt,
        "max_relative_change": float(np.max(np.abs(coarse - finer) / np.abs(finer))),
    }


def _summary(reading: Reading, paper: dict[str, tuple[float, ...]]) -> dict[str, Any]:
    """A reading's scenarios (TOML), their MIAC as ``Scenario.run`` gives it, and the residual."""
    tomls = {s: reading.scenario(s).to_toml() for s in SETS}
    miac: dict[str, dict[str, float | None]] = {}
    for s in SETS:
        res = Scenario.from_toml(tomls[s]).run()
        m = res.miac() if res.ok else dict.fromkeys(CHANNELS, math.nan)
        miac[s] = {ch: (float(m[ch]) if math.isfinite(m[ch]) else None) for ch in CHANNELS}
    return {
        "scenarios": tomls,
        "miac": miac,
        "paper": {s: dict(zip(CHANNELS, paper[s], strict=True)) for s in SETS},
        "log_residual": log_residual(miac, paper),  # type: ignore[arg-type]
        "worst_factor": worst_factor(log_residual(miac, paper)),  # type: ignore[arg-type]
        "reading": reading.as_dict(),
        "description": reading.describe(),
        # the largest period at which C3's boundary layer stays stable (None: not sampled C3)
        "period_limit": (
            None
            if reading.delta is None or reading.period is None
            else boundary_layer_period_limit(DobSmc(delta=reading.delta))
        ),
    }


def _commit() -> str | None:
    """The git commit of the source tree this module runs from (``+dirty`` with local changes),
    or None outside a git checkout. Local changes count anywhere in the package, whose code
    the fit runs."""
    here = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", "."],
            cwd=here,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return head + ("+dirty" if dirty else "")


def run_fit(*, threads: int = 1) -> dict[str, Any]:
    """The whole search: C2 and C3, each fitted separately.

    Parameters
    ----------
    threads : int
        Threads of :func:`usvcore.simulate_batch`.

    Returns
    -------
    dict
        ``{"C2": ..., "C3": ..., "search": {...}}``: the controllers as :func:`fit_controller`
        returns them; ``search`` holds ``runs`` (simulations in all), ``seconds`` (wall time),
        ``commit`` (the source's git commit, or None), ``not_searched`` and ``source``
        (``"computed"``).
    """
    start = time.perf_counter()
    out: dict[str, Any] = {c: fit_controller(c, threads=threads) for c in FIT_CONTROLLERS}
    out["search"] = {
        "runs": sum(out[c]["runs"] for c in FIT_CONTROLLERS),
        "seconds": round(time.perf_counter() - start, 1),
        "commit": _commit(),
        "threads": threads,
        "not_searched": list(NOT_SEARCHED),
        "source": "computed",
    }
    return out


def write_fit(path: str | Path | None = None, *, threads: int = 1) -> Path:
    """Run the search and write it as the committed result (how ``usvcore/paper/data/fit.json`` is
    made: ``python -c "import usvcore.paper.fit as f; f.write_fit()"`` in a clean checkout, then
    commit the file).

    Parameters
    ----------
    path : path, optional
        Where to write; default: ``data/fit.json`` beside this module.
    threads : int
        Threads of :func:`usvcore.simulate_batch`.

    Returns
    -------
    Path
        The written file.
    """
    target = Path(__file__).resolve().parent / DATA_FILE if path is None else Path(path)
    doc = jsonable(run_fit(threads=threads))
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return target


def committed_fit() -> dict[str, Any]:
    """The search's result as committed in the package (``usvcore/paper/data/fit.json``).

    Returns
    -------
    dict
        As :func:`run_fit` returns it, with ``search.source`` = ``"committed"``.

    Raises
    ------
    ConfigurationError
        The file is missing from the installation.
    """
    try:
        text = resources.files("usvcore.paper").joinpath(DATA_FILE).read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigurationError(
            f"the committed fit usvcore/paper/{DATA_FILE} is missing ({exc})"
        ) from None
    doc = json.loads(text)
    doc["search"]["source"] = "committed"
    return doc


def worst_factor(residual: float | None) -> float | None:
    """The factor by which the worst entry misses the paper's, ``exp(residual)``.

    Parameters
    ----------
    residual : float or None
        A :func:`log_residual` (None or ``inf``: a run diverged).

    Returns
    -------
    float or None
        ``exp(residual)``; None where the residual is None or not finite.

    Raises
    ------
    ConfigurationError
        A negative residual (a :func:`log_residual` is >= 0), or one whose factor overflows a
        float (``residual`` above ``log(1.8e308)`` = 709.78).
    TypeError
        ``residual`` is neither a number nor None.
    """
    if residual is None:
        return None
    if isinstance(residual, bool) or not isinstance(
        residual, (int, float, np.integer, np.floating)
    ):
        raise TypeError(f"residual: expected a number or None, got {_describe(residual)}")
    if isinstance(residual, int) and residual > _LOG_MAX:
        raise _factor_overflow(residual)
    r = float(residual)
    if not math.isfinite(r):
        return None
    if r < 0:
        raise ConfigurationError(f"residual: must be >= 0 (a log_residual), got {r}")
    if r > _LOG_MAX:
        raise _factor_overflow(r)
    return math.exp(r)


#: The largest residual whose factor ``exp(residual)`` is a float.
_LOG_MAX = math.log(sys.float_info.max)


def _factor_overflow(residual: float) -> ConfigurationError:
    return ConfigurationError(
        f"residual: the factor exp(residual) overflows a float (residual > {_LOG_MAX:.5g}), got "
        f"{_number_text(residual)}"
    )


def _number_text(value: Any) -> str:
    """``value`` for a message; an int too large for a float by its number of digits."""
    if isinstance(value, int) and abs(value) > sys.float_info.max:
        return f"an integer of {len(str(abs(value)))} digits (over 1.8e308)"
    return _describe(value)


__all__ = [
    "FIT_CONTROLLERS",
    "NOT_SEARCHED",
    "committed_fit",
    "default_reading",
    "fit_controller",
    "log_residual",
    "run_fit",
    "worst_factor",
    "write_fit",
]

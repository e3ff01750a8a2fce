"""``usvcore reproduce``: the paper's comparison (Tables 2 and 3, Figs. 3-8) in one command.

Runs C1 (the reconstruction of :class:`usvcore.Adsc`, on the model :func:`usvcore.identify`
finds), C2 (:class:`usvcore.Pid`) and C3 (:class:`usvcore.DobSmc`) on SET1 and SET2 with the
paper's settings (vessel of Table 1 as printed, disturbance (43), dt = 1e-3), plus the
sensitivity runs of C3 and the error-source runs, and writes to the output directory:

- ``report.md``: Tables 2 and 3 beside the paper's values, the percentages the paper quotes,
  the open settings, the identification table, and an account of the differences;
- ``results.json``: every number in the report;
- ``fig3_set1_desired.png`` ... ``fig8_set2_observer.png`` and ``identification.png``.

Everything is deterministic: the same inputs give the same files (no time stamps; the run
time is printed by the command line, not written).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core, plots
from .._validate import positive_int
from .._version import __version__
from ..controllers import H_PAPER, Adsc, DobSmc, Pid
from ..disturbance import Disturbance
from ..errors import ConfigurationError
from ..identification import Identification, identify
from ..simulation import SimulationResult, simulate
from ..trajectory import get_trajectory
from ..vessel import Vessel
from ._miac import (
    CHANNELS,
    CONTROLLERS,
    DELTAS,
    DTS,
    PAPER_MIAC,
    SETS,
    fmt,
)
from ._miac import extent as _extent
from ._miac import jsonable as _jsonable
from .fit import committed_fit, run_fit
from .reproduce_report import render_report

#: The percentages the paper's text quotes (C3 as a share of C1 and of C2), per SET and channel.
PAPER_PERCENT_TEXT: dict[str, dict[str, tuple[float, float]]] = {
    "SET1": {"x": (16.50, 24.44), "y": (7.26, 53.33), "psi": (56.86, 11.55)},
    "SET2": {"x": (0.49, 3.27), "y": (7.15, 83.78), "psi": (1.59, 4.40)},
}

#: Real-axis stability limit of classic RK4, |lambda dt| < 2.785.
RK4_LIMIT = 2.785

#: Width of C1's robust term d_w tanh(z2 / width), fixed by the reconstruction (adsc.rs).
ROBUST_WIDTH = 0.1

#: Recorded samples: every 10th step (MIAC always uses every step).
RECORD_EVERY = 10
#: End of SET1's arcs, T3 = 10 + 4 pi s (its last straight leg follows).
_T3 = 10.0 + 4.0 * math.pi


@dataclass(frozen=True)
class Reproduction:
    """What :func:`reproduce` wrote: the results (as in results.json) and the file paths.

    Parameters
    ----------
    results : dict
        The results as written to results.json (MIAC tables (44), settings, statuses, figure
        names; a diverged run's numbers are None).
    report : Path
        The written ``report.md``.
    results_json : Path
        The written ``results.json``.
    figures : tuple of Path
        The written figures, in the order they were drawn.
    fit_seconds : float, optional
        Wall time of the search of :mod:`usvcore.paper.fit` (s): this run's with ``fit=True``, else
        the committed search's (not written to the files, which stay deterministic).
    """

    results: dict[str, Any]
    report: Path
    results_json: Path
    figures: tuple[Path, ...]
    fit_seconds: float | None = None


def _miac(res: SimulationResult) -> dict[str, float]:
    if not res.ok:
        return {k: math.nan for k in CHANNELS}
    return res.miac()


def _observer_variants() -> list[tuple[str, str, np.ndarray]]:
    nu0 = np.array([3.0, 0.0, 0.0])  # both SETs start with nu(0) = (3, 0, 0)
    d0 = Disturbance.paper().evaluate(0.0).ravel()
    return [
        ("0", "d-hat(0) = 0, i.e. Z(0) = -H^-1 nu(0) (usvcore's default)", np.zeros(3)),
        (
            "H^-1 nu(0)",
            "Z(0) = 0, i.e. d-hat(0) = H^-1 nu(0) (an integrator started at 0)",
            nu0 / H_PAPER,
        ),
        ("d(0)", "d-hat(0) = d(0) of (43) (the observer starts exact)", d0),
    ]


def _jobs(c1: Adsc, dt: float) -> dict[tuple[Any, ...], Callable[[], SimulationResult]]:
    """Every run of the reproduction, by key."""
    jobs: dict[tuple[Any, ...], Callable[[], SimulationResult]] = {}
    ctrls = {"C1": c1, "C2": Pid(), "C3": DobSmc()}

    def add(key: tuple[Any, ...], set_name: str, ctrl: Any, **kw: Any) -> None:
        kw.setdefault("dt", dt)
        kw.setdefault("record_every", RECORD_EVERY)
        jobs[key] = lambda: simulate(set_name, ctrl, vessel="paper", **kw)

    for s in SETS:
        for name, ctrl in ctrls.items():
            add(("main", s, name), s, ctrl)
            add(("source", s, name, "none"), s, ctrl, disturbance="none")
            add(
                ("source", s, name, "bias"),
                s,
                ctrl,
                disturbance=Disturbance.constant(Disturbance.paper().bias),
            )
        for d in DELTAS:
            if d != 0.1:
                add(("delta", s, d), s, DobSmc(delta=d))
        for h in DTS:
            if h != dt:
                every = max(1, round(RECORD_EVERY * dt / h))
                add(("dt", s, h), s, DobSmc(), dt=h, record_every=every)
        for key, _, d_hat0 in _observer_variants()[1:]:
            add(("d_hat0", s, key), s, DobSmc(d_hat0=d_hat0))
    return jobs


def _run_all(
    c1: Adsc, dt: float, workers: int, while_running: Callable[[dict], Any] | None = None
) -> dict[tuple[Any, ...], SimulationResult]:
    """Every run, ``workers`` at a time (the core releases the interpreter during a run).
    ``while_running`` gets the main runs as soon as they are done, while the others go on."""
    jobs = _jobs(c1, dt)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = {k: pool.submit(f) for k, f in jobs.items()}  # main runs first (dict order)
        if while_running is not None:
            while_running({k: f.result() for k, f in futures.items() if k[0] == "main"})
        return {k: f.result() for k, f in futures.items()}


def _ident_results(ident: Identification) -> dict[str, Any]:
    rows = [
        {"quantity": q, "unit": u, "identified": i, "exact": e, "paper": p}
        for q, u, i, e, p in ident.table()
    ]
    eig = ident.linear.eigenvalues()
    return {
        "u0": ident.u0,
        "T0": ident.T0,
        "x_delta": ident.x_delta,
        "a": [float(v) for v in ident.a],
        "b": [float(v) for v in ident.b],
        "rows": rows,
        "eigenvalues_real": sorted(float(v) for v in np.real(eig)),
        "max_eigenvalue": float(np.max(np.real(eig))),
        "relative_residuals": {r.name: r.relative_residual for r in ident.responses},
    }


def _percent(a: float, b: float) -> float:
    return 100.0 * a / b if b != 0 else math.nan


def _percentages(
    miac: dict[str, Any], paper: dict[str, Any]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """C3 as a percentage of C1 and C2 (paper's text, paper's table, usvcore), and whether C3
    has the lowest MIAC, per SET and channel."""
    percentages: dict[str, Any] = {}
    lowest: dict[str, Any] = {}
    for s in SETS:
        percentages[s] = {}
        lowest[s] = {}
        for ch in CHANNELS:
            text = PAPER_PERCENT_TEXT[s][ch]
            percentages[s][ch] = {
                "C3_of_C1": {
                    "paper_text": text[0],
                    "paper_table": _percent(paper[s]["C3"][ch], paper[s]["C1"][ch]),
                    "usvcore": _percent(miac[s]["C3"][ch], miac[s]["C1"][ch]),
                },
                "C3_of_C2": {
                    "paper_text": text[1],
                    "paper_table": _percent(paper[s]["C3"][ch], paper[s]["C2"][ch]),
                    "usvcore": _percent(miac[s]["C3"][ch], miac[s]["C2"][ch]),
                },
            }
            others = min(miac[s]["C1"][ch], miac[s]["C2"][ch])
            lowest[s][ch] = bool(miac[s]["C3"][ch] < others)
    return percentages, lowest


def _sensitivity(
    runs: dict[tuple[Any, ...], SimulationResult], miac: dict[str, Any]
) -> dict[str, list[dict[str, Any]]]:
    """C3's MIAC against Delta, dt and the observer's initial state (the base run where a row
    is the paper's setting)."""

    def c3(key: tuple[Any, ...], s: str) -> dict[str, float]:
        return _miac(runs[key]) if key in runs else miac[s]["C3"]

    return {
        "delta": [{"value": d, **{s: c3(("delta", s, d), s) for s in SETS}} for d in DELTAS],
        "dt": [{"value": h, **{s: c3(("dt", s, h), s) for s in SETS}} for h in DTS],
        "d_hat0": [
            {
                "value": key,
                "meaning": meaning,
                "d_hat0": [float(v) for v in d_hat0],
                **{s: c3(("d_hat0", s, key), s) for s in SETS},
            }
            for key, meaning, d_hat0 in _observer_variants()
        ],
    }


def _c1_heading(r1: SimulationResult, c1: Adsc, vessel: Vessel) -> dict[str, float]:
    """C1's heading offset on SET1's last straight leg (t > T3 + 5 s, near steady state): the
    per-axis model's unmodelled term w = nu-dot + a nu - b tau at the leg's mean state, and the
    offset that k_v alone leaves against it, z1_psi = w_3 / (k_v + k_c2 / k_c1) / k_c1."""
    mass = vessel.mass_matrix()
    m_inv = np.linalg.inv(mass)
    leg = r1.t > _T3 + 5.0
    if not r1.ok or not leg.any():  # the run did not reach the leg: no numbers (n/a)
        keys = ("mean_psi_e_last_leg", "mean_v_last_leg", "mean_u_last_leg", "munk_moment")
        return {
            **dict.fromkeys(keys, math.nan),
            "bias_yaw": float(Disturbance.paper().bias[2]),
            "w3": math.nan,
            "predicted_psi_e": math.nan,
        }
    nu_l = r1.nu[leg].mean(axis=0)
    tau_l = r1.tau[leg].mean(axis=0)
    d_l = r1.disturbance[leg].mean(axis=0)
    nu_dot = m_inv @ (tau_l + d_l - (vessel.coriolis(nu_l) + vessel.damping(nu_l)) @ nu_l)
    w = nu_dot + c1.a * nu_l - c1.b * tau_l
    return {
        "mean_psi_e_last_leg": float(np.mean(r1.error[leg, 2])),
        "mean_v_last_leg": float(nu_l[1]),
        "mean_u_last_leg": float(nu_l[0]),
        "munk_moment": float(-(mass[1, 1] - mass[0, 0]) * nu_l[0] * nu_l[1]),
        "bias_yaw": float(Disturbance.paper().bias[2]),
        "w3": float(w[2]),
        "predicted_psi_e": float(w[2] / (c1.k_v + c1.k_c2 / c1.k_c1) / c1.k_c1),
    }


def _legs_arcs(res: SimulationResult) -> dict[str, dict[str, float]]:
    """Mean position-error norm and mean |psi_e| on SET1's first leg, arcs and last leg."""
    parts = {
        "first leg": res.t <= 10.0,
        "arcs": (res.t > 10.0) & (res.t <= _T3),
        "last leg": res.t > _T3,
    }
    pos = np.hypot(res.error[:, 0], res.error[:, 1])
    psi = np.abs(res.error[:, 2])
    if not res.ok:  # a diverged run has no mean over the segments (n/a)
        return {k: {"pos": math.nan, "psi": math.nan} for k in parts}
    return {k: {"pos": float(pos[m].mean()), "psi": float(psi[m].mean())} for k, m in parts.items()}


def _account(
    runs: dict[tuple[Any, ...], SimulationResult],
    miac: dict[str, Any],
    paper: dict[str, Any],
    sens: dict[str, list[dict[str, Any]]],
    sources: dict[str, Any],
    vessel: Vessel,
) -> dict[str, Any]:
    """The numbers of the account of where and why usvcore's MIAC differs from the paper's."""
    m_inv = np.linalg.inv(vessel.mass_matrix())
    eps, delta = 100.0, 0.1
    # Inside the boundary layer M s-dot = -(eps / Delta) s + ...: the fastest rate RK4 must resolve.
    lam_bl = float(np.max(np.abs(np.linalg.eigvals(m_inv * eps / delta))))
    l_obs = np.linalg.eigvals(np.linalg.inv(np.eye(3) * H_PAPER) @ m_inv)
    slowest_obs = float(np.min(np.abs(l_obs)))
    # C2 on SET1: by segment, without d and with the bias only.
    c2_where = {d: _legs_arcs(runs[("source", "SET1", "C2", d)]) for d in ("none", "bias")}
    share = {
        d: [sources[s]["C2"][d][ch] / miac[s]["C2"][ch] for s in SETS for ch in CHANNELS]
        for d in ("none", "bias")
    }
    ratios = {
        s: {c: {ch: paper[s][c][ch] / miac[s][c][ch] for ch in CHANNELS} for c in CONTROLLERS}
        for s in SETS
    }
    base = {s: miac[s]["C3"] for s in SETS}
    sens_delta, sens_dt, sens_obs = sens["delta"], sens["dt"], sens["d_hat0"]
    dt_fine = sens_dt[-1]
    dt_change_xy = max(abs(dt_fine[s][ch] / base[s][ch] - 1.0) for s in SETS for ch in ("x", "y"))
    coarse = sens_dt[0]

    def worst_factor(row: dict[str, Any]) -> float:
        f = [row[s][ch] / paper[s]["C3"][ch] for s in SETS for ch in CHANNELS]
        return float(max(max(v, 1.0 / v) for v in f))

    factors = [worst_factor(row) for row in sens_delta]
    best = int(np.argmin(factors))
    return {
        "paper_over_usvcore": ratios,
        "delta_best": sens_delta[best]["value"],
        "delta_best_worst_factor": factors[best],
        "delta_1_over_0p1": {
            s: {
                ch: next(r[s][ch] for r in sens_delta if r["value"] == 1.0) / base[s][ch]
                for ch in CHANNELS
            }
            for s in SETS
        },
        "dt_fine_rel_change_xy": dt_change_xy,
        "dt_coarse_psi_over_base": {s: coarse[s]["psi"] / base[s]["psi"] for s in SETS},
        "boundary_layer_rate": lam_bl,
        "rk4_dt_limit": RK4_LIMIT / lam_bl,
        "observer_slowest_rate": slowest_obs,
        "observer_slowest_time_constant": 1.0 / slowest_obs,
        "c2_share_none": [None if v is None else 100 * v for v in _extent(share["none"])],
        "c2_share_bias": [None if v is None else 100 * v for v in _extent(share["bias"])],
        "c2_set1_mean_abs_error": c2_where,
        "exact_d_hat0_gain": {
            s: {ch: base[s][ch] / sens_obs[2][s][ch] for ch in CHANNELS} for s in SETS
        },
    }


def _settings(ident: Identification, c1: Adsc, dt: float, vessel: Vessel) -> dict[str, Any]:
    """The settings of the reproduction, as the report states them."""
    return {
        "vessel": "paper (Table 1 as printed)",
        "disturbance": "paper (43)",
        "dt": dt,
        "record_every": RECORD_EVERY,
        "t_final": {s: get_trajectory(s).t_final for s in SETS},
        "C3": {"k": 10.0, "epsilon": 100.0, "h": H_PAPER, "delta": 0.1, "d_hat0": [0.0] * 3},
        "C2": {"kp": 100.0, "kd": 100.0, "ki": 20.0},
        "C1": {
            "k_v": c1.k_v,
            "k_c1": c1.k_c1,
            "k_c2": c1.k_c2,
            "d_w": c1.d_w,
            "tau": c1.tau,
            "gamma": [float(g) for g in c1.gamma],
            "robust_width": ROBUST_WIDTH,
            "a": [float(v) for v in c1.a],
            "b": [float(v) for v in c1.b],
        },
        "x_delta": ident.x_delta,
        "hull_length": 1.255,  # CyberShip II, ../shared/paper/cybership2.md
        "x_g": vessel.xg,
        "u0": ident.u0,
    }


def build_results(
    runs: dict[tuple[Any, ...], SimulationResult], ident: Identification, c1: Adsc, dt: float
) -> dict[str, Any]:
    """Every number of the report, from the runs.

    Parameters
    ----------
    runs : dict
        The runs of the reproduction by key (``("main", SET, controller)``, ...).
    ident : Identification
        The identification C1's model comes from.
    c1 : Adsc
        C1 as run.
    dt : float
        RK4 step of the main runs (s).

    Returns
    -------
    dict
        What results.json holds (before its floats are made JSON-ready).
    """
    miac = {s: {c: _miac(runs[("main", s, c)]) for c in CONTROLLERS} for s in SETS}
    paper = {
        s: {c: dict(zip(CHANNELS, PAPER_MIAC[s][c], strict=True)) for c in CONTROLLERS}
        for s in SETS
    }
    percentages, lowest = _percentages(miac, paper)
    sens = _sensitivity(runs, miac)
    vessel = Vessel.paper()
    sources = {
        s: {c: {d: _miac(runs[("source", s, c, d)]) for d in ("none", "bias")} for c in CONTROLLERS}
        for s in SETS
    }
    return {
        "usvcore_version": __version__,
        "command": "usvcore reproduce",
        "settings": _settings(ident, c1, dt, vessel),
        "miac": miac,
        "paper_miac": paper,
        "percentages": percentages,
        "c3_lowest": lowest,
        "identification": _ident_results(ident),
        "sensitivity": sens,
        "error_sources": sources,
        "c1_heading": _c1_heading(runs[("main", "SET1", "C1")], c1, vessel),
        "account": _account(runs, miac, paper, sens, sources, vessel),
        "status": {f"{k[1]}/{k[2]}": runs[k].status for k in runs if k[0] == "main"},
    }


def _figures(
    runs: dict[tuple[Any, ...], SimulationResult], ident: Identification, out: Path
) -> list[Path]:
    paths = []
    for s, (f_des, f_trk, f_obs) in zip(SETS, ((3, 4, 5), (6, 7, 8)), strict=True):
        low = s.lower()
        traj = runs[("main", s, "C3")].trajectory
        paths.append(plots.desired_trajectory(traj, f_des, out / f"fig{f_des}_{low}_desired.png"))
        paths.append(
            plots.tracking(
                {c: runs[("main", s, c)] for c in CONTROLLERS},
                f_trk,
                out / f"fig{f_trk}_{low}_tracking.png",
            )
        )
        paths.append(
            plots.observer(runs[("main", s, "C3")], f_obs, out / f"fig{f_obs}_{low}_observer.png")
        )
    paths.append(plots.identification(ident, out / "identification.png"))
    return paths


def _out_dir(out: str | Path) -> Path:
    """The output directory, created; an existing file or an unwritable place is refused."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise ConfigurationError(f"out: {str(path)!r} is a file, not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigurationError(
            f"out: cannot create the directory {str(path)!r} ({exc.strerror or exc})"
        ) from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ConfigurationError(f"out: the directory {str(path)!r} is not writable")
    return path


def reproduce(
    out: str | Path = "reproduction", *, dt: float = 1e-3, workers: int = 2, fit: bool = False
) -> Reproduction:
    """Run the comparison and write report.md, results.json and the figures to ``out``.

    Parameters
    ----------
    out : path
        Output directory (created if needed; existing files of the same names are replaced).
    dt : float
        RK4 step of the main runs (s); the paper's setting is 1e-3. A run that diverges at a
        coarse step has no MIAC: the report writes "n/a" for its numbers.
    workers : int
        Threads running simulations at once (the core releases the interpreter).
    fit : bool
        Run the search of :mod:`usvcore.paper.fit` (which reading of the open settings comes closest
        to Tables 2 and 3) with ``workers`` threads; False: reuse the committed result
        (``usvcore/paper/data/fit.json``). Either way the report gets the section "Which reading
        reproduces the paper" and results.json the key ``fit``.

    Returns
    -------
    Reproduction

    Raises
    ------
    ConfigurationError
        ``dt`` is not a finite number > 0, ``workers`` < 1, or ``out`` is an existing file or
        cannot be created (checked before anything runs).
    TypeError
        ``dt`` or ``workers`` of the wrong type.
    """
    dt = _core.check_setting("run", {"dt": dt})["dt"]
    workers = positive_int("workers", workers)
    out = _out_dir(out)
    ident = identify("paper", 3.0)
    c1 = Adsc(a=ident.a, b=ident.b)
    figures: list[Path] = []
    # The figures need only the main runs: draw them while the sensitivity runs go on.
    runs = _run_all(c1, dt, workers, lambda main: figures.extend(_figures(main, ident, out)))
    results = _jsonable(build_results(runs, ident, c1, dt))
    results["figures"] = [p.name for p in figures]
    found = run_fit(threads=workers) if fit else committed_fit()
    # the search's wall time is printed by the command line, not written (determinism)
    results["fit"] = _jsonable(
        {**found, "search": {k: v for k, v in found["search"].items() if k != "seconds"}}
    )
    report = out / "report.md"
    report.write_text(render_report(results, results["figures"]), encoding="utf-8")
    rj = out / "results.json"
    rj.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return Reproduction(
        results=results,
        report=report,
        results_json=rj,
        figures=tuple(figures),
        fit_seconds=found["search"].get("seconds"),
    )


__all__ = ["PAPER_MIAC", "PAPER_PERCENT_TEXT", "Reproduction", "build_results", "fmt", "reproduce"]

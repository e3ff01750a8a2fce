"""The path-following study (``usvcore pathfollow --out DIR``): LOS / ILOS / ALOS guidance x a
PID or DOB-SMC surge/heading law (:mod:`usvcore.path_following`) on CyberShip II at its real-
scale speed, with a water-jet sized for it, under a current across the path, wind and waves.

Paths: (a) a lawn-mower survey pattern of waypoints (three 40 m survey lines 10 m apart, a
switch radius) and (b) the paper's SET1 and SET2 curves followed at the study's speed. Every
case runs in one :func:`usvcore.simulate_batch` (threads); one case runs again at a smaller
``dt`` to show the step does not change the figures. Written to the output directory:

- ``report.md``: what was run and why these settings, the table of
  :func:`usvcore.path_metrics` per case, which combination follows best under the current and
  why (every number computed by the run);
- ``tracks_<path>.png`` (the tracks with the path and its waypoints) and
  ``cross_track_<path>.png`` (``e(t)`` of every case);
- ``results.json``: the settings and every number of the report.

The files are deterministic (no time stamps; the command line prints the run time).

Frames (Fossen's): NED, ``x`` north, ``y`` east, ``psi`` from north, clockwise positive;
``e > 0`` to starboard of the path. In the figures ``x`` is horizontal, ``y`` vertical.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import plots
from ._pathfollow_cases import (  # noqa: F401  (the study's settings, re-exported)
    COLUMNS,
    CS2_LENGTH,
    FROUDE_SCALE,
    GUIDANCE,
    LAWNMOWER,
    LAWS,
    PATHS,
    RECORD_PERIOD,
    SENSITIVITY_LENGTHS,
    Case,
    StudySettings,
    cases,
    environment,
    guidance,
    laws,
    paths,
    sensitivity_cases,
    surge_drag,
    water_jet,
)
from ._run import prepare
from ._version import __version__
from .batch import simulate_batch
from .errors import ConfigurationError
from .path_metrics import path_metrics
from .vessel import get_vessel


def _metrics(res: Any, transient: float) -> dict[str, Any]:
    m = path_metrics(res, transient=transient).to_dict()
    last = res.t >= res.t[-1] - 10.0
    m["end_cross_track"] = float(np.mean(np.abs(res.path[last, 0])))
    return m


def check(settings: StudySettings) -> list[Case]:
    """Check the settings as the runs would (a run's own checks, such as ``dt`` against the
    control period, on the first case), before anything is written; the cases to run.

    Raises
    ------
    ConfigurationError, TypeError
        A bad setting, named.
    """
    _check_settings(settings)
    todo = cases(settings) + sensitivity_cases(settings)
    # The batch would report these as failed runs; raised here instead.
    prepare(todo[0].scenario).new_run()
    return todo


def settings_for(
    quick: bool = False,
    dt: float = 0.01,
    threads: int | None = None,
    settings: StudySettings | None = None,
) -> StudySettings:
    """The settings of :func:`run` for its arguments (``quick`` drops the dt check)."""
    import dataclasses

    base = StudySettings() if settings is None else settings
    changes: dict[str, Any] = {}
    if quick:
        changes.update(quick=True, check_dt=None)
    if dt != 0.01:
        changes["dt"] = dt
    if threads is not None:
        changes["threads"] = threads
    return dataclasses.replace(base, **changes)


def _check_settings(settings: StudySettings) -> None:
    if not isinstance(settings, StudySettings):
        raise TypeError(
            f"pathfollow: settings must be a StudySettings, got {type(settings).__name__}"
        )
    for name in ("speed", "lookahead_lengths", "filter_frequency", "thrust_margin"):
        value = getattr(settings, name)
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ConfigurationError(f"pathfollow: {name} must be > 0, got {value!r}")


def run_cases(settings: StudySettings) -> tuple[list[Case], list[Any], list[dict[str, Any]]]:
    """Run every case and the sensitivity cases in one batch; their results and rows (names,
    lookahead, status, metrics), the study's cases first."""
    todo = check(settings)
    batch = simulate_batch(
        [c.scenario for c in todo], threads=settings.threads, metrics_only=False, progress=False
    )
    assert batch.results is not None  # metrics_only=False keeps them
    results = batch.results
    rows = []
    for case, res, status, message in zip(todo, results, batch.status, batch.messages, strict=True):
        ok = status == "ok" and res is not None
        rows.append(
            {
                "path": case.path,
                "guidance": case.guidance,
                "law": case.law,
                "lookahead_lengths": case.lookahead_lengths,
                "status": str(status),
                "message": str(message or ""),
                "steps": int(res.steps) if res is not None else 0,
                "t_final": float(res.t_final) if res is not None else None,
                "metrics": _metrics(res, settings.transient) if ok else None,
            }
        )
    return todo, list(results), rows


@dataclass
class Study:
    """What :func:`run` did: the settings, the rows (names, status, metrics) of the cases and
    of the lookahead sensitivity, the dt check, the findings, and the files written."""

    settings: StudySettings
    cases: list[dict[str, Any]]
    sensitivity: list[dict[str, Any]]
    dt_check: dict[str, Any] | None
    findings: dict[str, Any]
    seconds: float = 0.0
    files: list[Path] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        """``results.json``'s content."""
        s = self.settings
        vessel = get_vessel("cybership2")
        return {
            "version": __version__,
            "settings": {
                **asdict(s),
                "lookahead": s.lookahead,
                "kappa": s.kappa,
                "gamma": s.gamma,
                "ship_length": CS2_LENGTH,
                "lawnmower": [list(p) for p in LAWNMOWER],
                "switch_radius": 2.5 * CS2_LENGTH,
                "surge_drag_at_speed": surge_drag(vessel, s.speed),
                "jet": _jsonable(water_jet(s, vessel).to_core(vessel.x_delta)),
            },
            "cases": self.cases,
            "lookahead_sensitivity": self.sensitivity,
            "dt_check": self.dt_check,
            "findings": self.findings,
        }


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else str(float(value))
    return value


def fmt(value: float | None) -> str:
    """A number as the report prints it (4 significant digits; ``n/a`` for None)."""
    return "n/a" if value is None else f"{value:.4g}"


def _dt_check(settings: StudySettings, best: tuple[str, str, str], coarse: Any) -> dict[str, Any]:
    """The case ``best`` again at ``check_dt``: its metrics and the largest distance between
    the two tracks at the common record times (not of ``e``, which jumps at a waypoint switch
    and so differs where the switch comes one record apart)."""
    assert settings.check_dt is not None
    fine_case = next(
        c for c in cases(settings, dt=settings.check_dt) if (c.path, c.guidance, c.law) == best
    )
    res = fine_case.scenario.run()
    n = min(len(res.t), len(coarse.t))
    if not np.allclose(res.t[:n], coarse.t[:n], rtol=0, atol=1e-9):
        raise AssertionError("pathfollow: the dt check's records are not at the same times")
    gap = np.hypot(*(res.eta[:n, :2] - coarse.eta[:n, :2]).T)
    return {
        "case": {"path": best[0], "guidance": best[1], "law": best[2]},
        "dt": settings.check_dt,
        "metrics": _metrics(res, settings.transient),
        "max_track_difference": float(np.max(gap)),
    }


def _findings(
    settings: StudySettings, rows: list[dict[str, Any]], sensitivity: list[dict[str, Any]]
) -> dict[str, Any]:
    """Which combination follows best (the least integral of |e| summed over the paths), the
    best per path, the lookahead (of the study's and the sensitivity runs') with the least
    integral of |e| per path and guidance, and the numbers the report's reasoning quotes."""
    done = [r for r in rows if r["metrics"] is not None]
    combos: dict[str, float] = {}
    complete: dict[str, int] = {}
    for r in done:
        key = f"{r['guidance']} + {r['law']}"
        combos[key] = combos.get(key, 0.0) + r["metrics"]["iae_cross_track"]
        complete[key] = complete.get(key, 0) + 1
    n_paths = len({r["path"] for r in rows})
    ranked = sorted((k for k in combos if complete[k] == n_paths), key=lambda k: combos[k])
    per_path = {}
    for p in dict.fromkeys(r["path"] for r in rows):
        here = [r for r in done if r["path"] == p]
        if here:
            b = min(here, key=lambda r: r["metrics"]["iae_cross_track"])
            per_path[p] = f"{b['guidance']} + {b['law']}"

    def mean_of(name: str, key: str, where: str) -> float | None:
        vals = [r["metrics"][key] for r in done if r[where] == name]
        return float(np.mean(vals)) if vals else None

    best_lookahead: dict[str, dict[str, tuple[float, float]]] = {}
    for r in done + [r for r in sensitivity if r["metrics"] is not None]:
        if r["law"] != "PID" or r["guidance"] not in ("LOS", "ALOS"):
            continue
        per_guidance = best_lookahead.setdefault(r["path"], {})
        old = per_guidance.get(r["guidance"])
        iae = r["metrics"]["iae_cross_track"]
        if old is None or iae < old[1]:
            per_guidance[r["guidance"]] = (r["lookahead_lengths"], iae)
    ends = {}
    for p, path in paths(settings).items():
        pts = path.points()
        (x0, y0), (x1, y1) = pts[-2], pts[-1]
        across = settings.current_speed * math.sin(
            settings.current_direction - math.atan2(y1 - y0, x1 - x0)
        )
        beta = math.asin(min(1.0, abs(across) / settings.speed))
        ends[p] = {
            "current_across": across,
            "crab_angle": beta,
            "los_offset_predicted": settings.lookahead * math.tan(beta),
            **{
                g: _mean(
                    r["metrics"]["end_cross_track"]
                    for r in done
                    if (r["path"], r["guidance"]) == (p, g)
                )
                for g in GUIDANCE
            },
        }
    return {
        "best_lookahead_lengths": {
            p: {g: v[0] for g, v in d.items()} for p, d in best_lookahead.items()
        },
        "ranking_iae_sum": [{"combination": k, "iae_sum": combos[k]} for k in ranked],
        "best": ranked[0] if ranked else None,
        "best_per_path": per_path,
        "end_of_run": ends,
        "iae_mean_by_guidance": {g: mean_of(g, "iae_cross_track", "guidance") for g in GUIDANCE},
        "iae_mean_by_law": {law: mean_of(law, "iae_cross_track", "law") for law in LAWS},
        "effort_n_mean_by_law": {law: mean_of(law, "effort_n", "law") for law in LAWS},
    }


def _mean(values: Any) -> float | None:
    vals = list(values)
    return float(np.mean(vals)) if vals else None


def run(
    out: str | Path,
    *,
    quick: bool = False,
    dt: float = 0.01,
    threads: int | None = None,
    settings: StudySettings | None = None,
) -> Study:
    """Run the study and write ``report.md``, ``results.json`` and the figures to ``out``.

    Parameters
    ----------
    out : str or Path
        The output directory (created if needed).
    quick : bool
        The reduced set of :class:`StudySettings` (4 cases on the lawn-mower path, no dt
        check): a few seconds.
    dt : float
        The RK4 step (s); the control period 0.05 s must be a multiple of it.
    threads : int, optional
        Worker threads (default: every core).
    settings : StudySettings, optional
        Every setting; ``quick``, ``dt`` and ``threads`` then replace its own only when given
        differently from their defaults.

    Returns
    -------
    Study

    Raises
    ------
    ConfigurationError
        A bad setting (named), or ``out`` cannot be created.
    """
    import time

    s = settings_for(quick, dt, threads, settings)
    check(s)
    directory = Path(out)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigurationError(
            f"pathfollow: cannot create the directory {str(out)!r} ({exc.strerror or exc})"
        ) from None
    start = time.perf_counter()
    todo, results, all_rows = run_cases(s)
    n = len(cases(s))
    rows, sensitivity = all_rows[:n], all_rows[n:]
    findings = _findings(s, rows, sensitivity)
    dt_result = None
    if s.check_dt is not None and findings["best"] is not None:
        g, law = findings["best"].split(" + ")
        key = ("lawnmower", g, law)
        i = next(i for i, c in enumerate(todo[:n]) if (c.path, c.guidance, c.law) == key)
        dt_result = _dt_check(s, key, results[i])
    study = Study(s, rows, sensitivity, dt_result, findings)
    study.files = _figures(s, todo[:n], results[:n], directory)
    (directory / "results.json").write_text(
        json.dumps(study.to_json(), indent=1, sort_keys=False) + "\n", encoding="utf-8"
    )
    (directory / "report.md").write_text(_report(study), encoding="utf-8")
    study.files += [directory / "results.json", directory / "report.md"]
    study.seconds = time.perf_counter() - start
    return study


def _figures(
    settings: StudySettings, todo: list[Case], results: list[Any], out: Path
) -> list[Path]:
    files = []
    for p in paths(settings):
        runs = {
            (c.guidance, c.law): r
            for c, r in zip(todo, results, strict=True)
            if c.path == p and r is not None
        }
        if not runs:
            continue
        what = (
            f"{p}, U = {settings.speed:g} m/s, current {settings.current_speed:g} m/s towards "
            f"{math.degrees(settings.current_direction):g} deg"
        )
        files.append(plots.path_tracks(runs, f"Tracks on {what}", out / f"tracks_{p}.png"))
        files.append(
            plots.cross_track(
                runs, f"Cross-track error e(t) on {what}", out / f"cross_track_{p}.png"
            )
        )
    return files


def _table(rows: list[dict[str, Any]], lookahead: bool = False) -> list[str]:
    """The metrics as a markdown table (a column of the lookahead, in ship lengths, with
    ``lookahead``)."""
    names = ["path", "guidance", "law"] + (["Delta (L)"] if lookahead else []) + ["status"]
    head = "| " + " | ".join(names + [h for _, h in COLUMNS]) + " |"
    lines = [head, "|" + "---|" * (len(names) + len(COLUMNS))]
    for r in rows:
        m = r["metrics"]
        cells = [r["path"], r["guidance"], r["law"]]
        cells += [fmt(r["lookahead_lengths"])] if lookahead else []
        cells += [r["status"]] + [fmt(None if m is None else m[k]) for k, _ in COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _report(study: Study) -> str:
    s, f = study.settings, study.findings
    vessel = get_vessel("cybership2")
    jet = water_jet(s, vessel)
    drag = surge_drag(vessel, s.speed)
    n = len(study.cases)
    root = math.sqrt(FROUDE_SCALE)
    table_runs = (
        f" and {len(study.sensitivity)} runs of the lookahead table" if study.sensitivity else ""
    )
    L = [
        "# Path following on CyberShip II: LOS / ILOS / ALOS x PID / DOB-SMC",
        "",
        f"usvcore {__version__}, `usvcore pathfollow`"
        + (" (quick: a reduced set)" if s.quick else "")
        + f". {n} cases"
        + table_runs
        + ", run together in one `usvcore.simulate_batch`.",
        "",
        "## What was run",
        "",
        f"- Vessel `cybership2` (L = {CS2_LENGTH} m), started on the path at its start, heading "
        f"along it at the desired speed U = {s.speed:g} m/s (CyberShip II's real scale is 0.5 "
        "to 1 m/s). Frames: NED, x north, y east, psi clockwise from north; e > 0 to starboard.",
        f"- Paths: a lawn-mower survey pattern (waypoints {list(LAWNMOWER)} m: 40 m survey lines "
        f"along x, 10 m apart; switch radius {2.5 * CS2_LENGTH:g} m = 2.5 L)"
        + ("" if s.quick else "; the paper's SET1 and SET2 curves followed at U")
        + ". After the last waypoint the last leg's line is held.",
        f"- Environment, all towards {math.degrees(s.current_direction):g} deg (east, across the "
        f"survey lines): current {s.current_speed:g} m/s; wind {s.wind_speed:g} m/s with gusts of "
        f"std {s.wind_gust_std:g} m/s; JONSWAP waves H_s = {s.wave_hs:g} m, T_p = {s.wave_tp:g} s "
        f"(Froude-scaled at 1:{FROUDE_SCALE:g}: a full-scale {s.wind_speed * root:.3g} m/s "
        f"wind and H_s = {s.wave_hs * FROUDE_SCALE:.3g} m, T_p = {s.wave_tp * root:.3g} s), "
        f"seed {s.seed}.",
        f'- Water-jet, `allocation="surge_yaw"`: thrust_max = {s.thrust_margin:g} x the surge '
        f"damping at U, {s.thrust_margin:g} x {drag:.4g} N = {jet.thrust_max:.4g} N (what holds "
        "U in still water, with room for the current, the turns and the yaw moment "
        "x_delta T sin(delta)); no reversing bucket; |delta| <= 30 deg; rates "
        f"{jet.thrust_rate:.4g} N/s (0 to full in {s.thrust_rise_time:g} s) and "
        f"{s.delta_rate:g} rad/s, which need sampled-data control: control period "
        f"{s.control_period:g} s.",
        f"- Guidance: lookahead Delta = {s.lookahead_lengths:g} L = {s.lookahead:.4g} m, the "
        "short end of the 2.5 to 10 ship lengths that Fossen's Marine Systems Simulator (MSS) "
        "uses: the paths' tightest features (the "
        "10 m lane change, SET1's arcs, SET2's 15 m circles) are a few lookaheads long, a "
        "longer Delta cuts them, and LOS's offset under a current, Delta tan(beta), grows "
        "with it"
        + (" (the lookahead table below)" if study.sensitivity else "")
        + ". Heading filter wn = "
        f"{s.filter_frequency:g} rad/s, zeta = 1. ILOS kappa = U/4 = {s.kappa:.4g} m/s and ALOS "
        f"gamma = U/(4 Delta^2) = {s.gamma:.4g} 1/(m s): both put a critically damped double "
        "pole at U/(2 Delta) on the linearised cross-track loop (e' = -(U/Delta) e - U beta~ "
        "with beta~' = -gamma e, or the same with kappa/Delta^2 for ILOS). MSS's Otter demo "
        "uses kappa = gamma = 0.001 with Delta = 5 L, far slower: its integral would not act "
        "within these paths' legs.",
        "- Laws: `SurgeHeadingPid()` and `SurgeHeadingDobSmc()` with their CyberShip II "
        'defaults (derived in the guide "Surge and heading laws" of the documentation).',
        f"- RK4 step dt = {s.dt:g} s (records every {RECORD_PERIOD:g} s); metrics of "
        f"`path_metrics` after a transient of {s.transient:g} s (RMS and largest |e|; the "
        "integral of |e| is over the whole run), the mean |e| over the last 10 s (on the held "
        "last line), the time to finish the path (n/a: not finished), and the control "
        "effort (the mean |X| and |N| over every step).",
        "",
        "## Metrics per case",
        "",
        *_table(study.cases),
        "",
        "## Which combination follows best under the current",
        "",
    ]
    if f["best"] is None:
        L.append("No combination finished every path; see the table.")
    else:
        ranking = ", ".join(f"{r['combination']} {fmt(r['iae_sum'])}" for r in f["ranking_iae_sum"])
        L.append(
            f"By the integral of |e| summed over the paths: **{f['best']}** ({ranking} m s). "
            "Best per path: " + ", ".join(f"{p}: {c}" for p, c in f["best_per_path"].items()) + "."
        )
        L.append("")
        L += [
            "Why, first the current. It makes the vessel crab: on a line with a current "
            "component V_perp across it, the crab angle is beta = asin(V_perp/U) and LOS, "
            "which steers along the path's angle, settles off the line at Delta tan(beta). "
            "At the end of each run (the held last line; mean |e| over the last 10 s, mean "
            "over the two laws):",
            "",
            "| path | V_perp on the last line (m/s) | beta (rad) | Delta tan(beta) (m) | "
            + " | ".join(f"{g} (m)" for g in GUIDANCE)
            + " |",
            "|" + "---|" * (4 + len(GUIDANCE)),
        ]
        for p, e in f["end_of_run"].items():
            L.append(
                f"| {p} | {fmt(e['current_across'])} | {fmt(e['crab_angle'])} | "
                f"{fmt(e['los_offset_predicted'])} | "
                + " | ".join(fmt(e[g]) for g in GUIDANCE)
                + " |"
            )
        L.append("")
        L.append(
            "LOS's offset is about Delta tan(beta) (the wind and the waves add to the crab); "
            + (
                "ILOS integrates e and ALOS estimates the crab angle, and both remove it. "
                if not s.quick
                else "ALOS estimates the crab angle and removes it. "
            )
            + "The largest |e| is set in the turns and on the curves, where the guidance "
            "laws lag the path by about as much (the max column)."
        )
        los_best = [p for p, c in f["best_per_path"].items() if c.startswith("LOS ")]
        if los_best:
            L.append("")
            L.append(
                "LOS has the least integral of |e| on "
                + ", ".join(los_best)
                + ": there the current is along the path on long stretches (V_perp on the "
                "last line above), and the integral or adaptive state built on one leg or arc "
                "is carried into the next one, where the crab angle differs."
            )
        L.append("")
        g_iae, iae, eff = f["iae_mean_by_guidance"], f["iae_mean_by_law"], f["effort_n_mean_by_law"]
        g_vals = [v for v in g_iae.values() if v is not None]
        spread_g = max(g_vals) - min(g_vals)
        spread_l = abs(iae["PID"] - iae["DOB-SMC"])
        L.append(
            "Then the law. The mean integral of |e| is "
            + ", ".join(f"{fmt(v)} m s with {g}" for g, v in g_iae.items() if v is not None)
            + f" (a spread of {fmt(spread_g)}); {fmt(iae['PID'])} m s with the PID and "
            f"{fmt(iae['DOB-SMC'])} m s with the DOB-SMC (a difference of {fmt(spread_l)}), "
            f"at a mean yaw effort of {fmt(eff['PID'])} and {fmt(eff['DOB-SMC'])} N m. "
            + (
                "The guidance matters more than the law: "
                if spread_g > spread_l
                else "Here the law matters as much as the guidance: "
            )
            + "both laws track the heading the guidance asks for, and the cross-track error "
            'under a current is the guidance\'s business ("Surge and heading laws", section 6): '
            "the DOB-SMC's observer estimates the surge force and yaw moment disturbing the "
            "actuated rows, not the sway drift that makes the crab angle."
        )
    if study.sensitivity:
        L += [
            "",
            "## Lookahead",
            "",
            "LOS and ALOS with the PID at other lookaheads (kappa and gamma as above):",
            "",
            *_table(study.sensitivity, lookahead=True),
            "",
            "The lookahead (ship lengths) with the least integral of |e|, per path: "
            + "; ".join(
                f"{p}: " + ", ".join(f"{g} {fmt(v)} L" for g, v in d.items())
                for p, d in f["best_lookahead_lengths"].items()
            )
            + ".",
        ]
    L += ["", "## The step", ""]
    if study.dt_check is None:
        L.append("No check at a smaller dt in this run.")
    else:
        c = study.dt_check
        case = c["case"]
        coarse = next(
            r
            for r in study.cases
            if (r["path"], r["guidance"], r["law"]) == (case["path"], case["guidance"], case["law"])
        )["metrics"]
        L.append(
            f"{case['path']} with {case['guidance']} + {case['law']} again at dt = {c['dt']:g} s: "
            f"integral of |e| {fmt(c['metrics']['iae_cross_track'])} against "
            f"{fmt(coarse['iae_cross_track'])} m s at dt = {s.dt:g} s, RMS e "
            f"{fmt(c['metrics']['rms_cross_track'])} against {fmt(coarse['rms_cross_track'])} m; "
            f"the two tracks are at most {fmt(c['max_track_difference'])} m apart."
        )
    L += ["", "## Figures", ""]
    for p in dict.fromkeys(r["path"] for r in study.cases):
        L.append(f"![tracks on {p}](tracks_{p}.png)")
        L.append("")
        L.append(f"![e(t) on {p}](cross_track_{p}.png)")
        L.append("")
    return "\n".join(L)


__all__ = [
    "Case",
    "Study",
    "StudySettings",
    "cases",
    "check",
    "run",
    "settings_for",
    "surge_drag",
    "water_jet",
]

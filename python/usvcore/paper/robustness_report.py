"""The robustness study's report: markdown tables, CSV, JSON and the box and violin plots.

Written by :func:`write_report` (``usvcore robustness --out DIR``).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from .robustness import (
    CHANNELS,
    EFFORT_CHANNELS,
    LABELS,
    PERCENTILES,
    StudyResult,
    StudySettings,
)


def _fmt(v: float) -> str:
    return f"{v:.3g}" if math.isfinite(v) else "-"


def report_markdown(study: StudyResult) -> str:
    """The study's report.md: settings, the conditions drawn, percentile tables of MIAC (44)
    and control effort per controller, the share of limited actuator updates, the rank
    correlations of the drawn quantities (when any), and the failed runs.

    Parameters
    ----------
    study : StudyResult
        What :func:`usvcore.paper.robustness.run_study` produced.

    Returns
    -------
    str
        Markdown text; it links ``miac.png`` and ``effort.png``, which :func:`write_report`
        draws next to it.
    """
    s = study.settings
    names = s.controllers or ()
    lines = [
        "# Robustness study",
        "",
        f"{s.n} cases x {len(names)} controllers on {s.trajectory} ({s.vessel} nominal model), "
        f"seed {s.seed}; {len(study.outcomes)} runs in {study.seconds:.1f} s.",
        "Each case draws one plant, sea state and noise level, shared by every controller.",
        "",
    ]
    if "adsc" in study.missing:
        lines += [
            "C1 (`adsc`) is not in this build of usvcore, so the study compares C2 and C3 only.",
            "",
        ]
    spread = ", ".join(f"{k} +-{100 * v:.0f} %" for k, v in s.spread.items())
    limits = ", ".join(f"{v:g}" for v in s.force_limits)
    if s.rate_limits is not None:
        limits += "; rate limits " + ", ".join(f"{v:g}" for v in s.rate_limits) + " (per s)"
    d43 = "added" if s.paper_disturbance else "not added (the environment replaces it)"
    conditions = [
        ("plant parameters (relative, per group)", spread),
        ("current speed (m/s), direction", f"{s.current_speed[0]:g} - {s.current_speed[1]:g}, any"),
        (
            "wind speed (m/s), direction",
            f"{s.wind_speed[0]:g} - {s.wind_speed[1]:g}, any; gusts {100 * s.gust_share:.0f} % "
            "of the mean",
        ),
        (
            "waves H_s (m), T_p (s), direction",
            f"{s.hs[0]:g} - {s.hs[1]:g}, {s.tp[0]:g} - {s.tp[1]:g}, any "
            f"(JONSWAP, gamma 3.3, {s.wave_components} components)",
        ),
        (
            "noise std: position (m), heading (rad)",
            f"0 - {s.noise_position[1]:g}, 0 - {s.noise_heading[1]:g}",
        ),
        (
            "noise std: velocity (m/s), yaw rate (rad/s)",
            f"0 - {s.noise_velocity[1]:g}, 0 - {s.noise_yaw_rate[1]:g}",
        ),
        ("control", f"sampled-data, T_c = {1e3 * s.control_period:g} ms, dt = {1e3 * s.dt:g} ms"),
        ("actuators", f"magnitude limits {limits} (N, N, N m)"),
        ("lumped disturbance (43)", d43),
    ]
    lines += ["## Conditions (uniform draws)", "", "| quantity | range |", "|---|---|"]
    lines += [f"| {q} | {r} |" for q, r in conditions]
    lines += [
        "",
        "A run fails when it diverged or its actuators were saturated throughout (a limit active "
        f"in >= {100 * s.saturated_fraction:.0f} % of the actuator updates). Percentiles are over "
        "the runs that did not fail.",
        "",
    ]
    head = " | ".join(f"p{p}" for p in PERCENTILES)
    for what, title, keys, unit in (
        ("miac", "MIAC (44)", CHANNELS, "m, m, rad"),
        ("effort", "Control effort, mean |tau_j|", EFFORT_CHANNELS, "N, N, N m"),
    ):
        lines += [
            f"## {title} ({unit})",
            "",
            f"| controller | channel | {head} |",
            "|---|---|" + "---|" * len(PERCENTILES),
        ]
        for name in names:
            pct = study.percentiles(name, what)
            for k in keys:
                vals = (
                    " | ".join(_fmt(v) for v in pct[k])
                    if pct[k]
                    else " | ".join("-" * len(PERCENTILES))
                )
                lines.append(f"| {LABELS.get(name, name)} | {k} | {vals} |")
        lines.append("")
    lines += [
        "## Actuators: share of updates with a limit active",
        "",
        f"| controller | {head} |",
        "|---|" + "---|" * len(PERCENTILES),
    ]
    for name in names:
        limited = study.limited_percentiles(name)
        lines.append(f"| {LABELS.get(name, name)} | {' | '.join(_fmt(v) for v in limited)} |")
    lines.append("")
    drivers = {name: study.drivers(name) for name in names}
    quantities = list(study.cases[0].values) if study.cases else []
    if any(drivers.values()):
        crit = 1.96 / math.sqrt(max(s.n - 1, 1))
        # |rho| <= 1: with few cases no value passes the 5 % threshold, and the report says so.
        significance = (
            f"|rho| > {crit:.2f} is significant at 5 % for {s.n} cases"
            if crit < 1
            else f"with {s.n} cases no correlation is significant at 5 %"
        )
        lines += [
            "## What drives the spread",
            "",
            "Spearman rank correlation of each drawn quantity with MIAC x + y, MIAC psi and the "
            f"total effort ({significance}; `*_ratio` "
            "is plant / nominal; directions, being circular, are left out).",
            "",
            "| quantity | "
            + " | ".join(f"{LABELS.get(n, n)}: xy, psi, effort" for n in names)
            + " |",
            "|---|" + "---|" * len(names),
        ]
        for k in quantities:
            if k.endswith("_direction"):
                continue
            cells = []
            for n in names:
                r = drivers[n].get(k)
                cells.append(", ".join(f"{v:+.2f}" for v in r) if r else "-")
            lines.append(f"| {k} | " + " | ".join(cells) + " |")
        lines.append("")
    lines += ["## Failures", "", "| controller | failed | of |", "|---|---|---|"]
    for name in names:
        runs = study.by_controller(name)
        lines.append(f"| {LABELS.get(name, name)} | {sum(o.failed for o in runs)} | {len(runs)} |")
    lines.append("")
    fails = study.failures()
    if fails:
        lines += ["| case | controller | reason |", "|---|---|---|"]
        for o in fails:
            lines.append(f"| {o.case} | {LABELS.get(o.controller, o.controller)} | {o.reason} |")
    else:
        lines.append("No run failed.")
    lines += [
        "",
        "## Figures",
        "",
        "![MIAC per channel](miac.png)",
        "",
        "![Control effort per channel](effort.png)",
        "",
        _reproduce_line(s),
        "",
    ]
    return "\n".join(lines)


#: The settings the command line sets, by option (the others keep their defaults there).
_CLI_OPTIONS = ("n", "seed", "trajectory", "paper_disturbance", "control_period", "rate_limits")


def _exact(v: float) -> str:
    """``v`` short where that is exact (2000, 0.004), else every digit (the command must run
    the same study)."""
    short = f"{v:g}"
    return short if float(short) == v else repr(float(v))


def _reproduce_line(s: StudySettings) -> str:
    """How to run the same study again: the command with every setting that differs from its
    default, or the Python call when a setting has no command-line option."""
    default = StudySettings()
    args = [f"--n {s.n}", f"--seed {s.seed}"]
    if s.trajectory != default.trajectory:
        args.append(f"--trajectory {s.trajectory}")
    if s.paper_disturbance:
        args.append("--paper-disturbance")
    if s.control_period != default.control_period:
        args.append(f"--control-period {_exact(s.control_period)}")
    if s.rate_limits is not None:
        args.append("--rate-limits " + " ".join(_exact(v) for v in s.rate_limits))
    other = [
        f.name
        for f in dataclasses.fields(s)
        if f.name not in (*_CLI_OPTIONS, "threads")
        and getattr(s, f.name) != getattr(default, f.name)
    ]
    line = f"Reproduce: `usvcore robustness {' '.join(args)}`"
    if other:
        return (
            f"Reproduce: `usvcore.paper.robustness.run_study(StudySettings(...))` with the "
            f"settings of results.json (`settings`); {', '.join(other)} "
            f"{'has' if len(other) == 1 else 'have'} no command-line option (cases.csv lists "
            "every draw and every run)."
        )
    return line + " (cases.csv lists every draw and every run)."


def _plots(study: StudyResult, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = study.settings.controllers or ()
    labels = []
    for n in names:
        runs = study.by_controller(n)
        ok = sum(not o.failed for o in runs)
        labels.append(LABELS.get(n, n) + ("" if ok == len(runs) else f"\n{ok} of {len(runs)} ok"))
    colors = ["#4c72b0", "#dd8452", "#55a868"]
    for what, keys, ylabel, fname, log in (
        ("miac", CHANNELS, ("MIAC x (m)", "MIAC y (m)", "MIAC psi (rad)"), "miac.png", True),
        (
            "effort",
            EFFORT_CHANNELS,
            ("mean |X| (N)", "mean |Y| (N)", "mean |N| (N m)"),
            "effort.png",
            False,
        ),
    ):
        fig, axes = plt.subplots(1, 3, figsize=(12, 4.2), constrained_layout=True)
        for j, ax in enumerate(axes):
            data = [
                np.array([getattr(o, what)[j] for o in study.by_controller(n) if not o.failed])
                for n in names
            ]
            for i, d in enumerate(data):
                if not d.size:
                    ax.text(
                        i + 1,
                        0.5,
                        "all runs\nfailed",
                        transform=ax.get_xaxis_transform(),
                        ha="center",
                        va="center",
                        color="0.4",
                    )
            data = [d if d.size else np.array([np.nan]) for d in data]
            if log:
                bp = ax.boxplot(
                    data,
                    tick_labels=labels,
                    showfliers=True,
                    patch_artist=True,
                    whis=(5, 95),
                    medianprops={"color": "black"},
                    flierprops={"markersize": 3},
                )
                for patch, c in zip(bp["boxes"], colors, strict=False):
                    patch.set_facecolor(c)
                    patch.set_alpha(0.6)
                ax.set_yscale("log")
            else:
                vp = ax.violinplot(data, showmedians=True)
                for body, c in zip(vp["bodies"], colors, strict=False):
                    body.set_facecolor(c)
                    body.set_alpha(0.6)
                ax.set_xticks(range(1, len(labels) + 1), labels)
                ax.set_xlim(0.5, len(labels) + 0.5)
            ax.set_ylabel(ylabel[j])
            ax.set_title(f"{keys[j]}")
            ax.grid(True, which="both", alpha=0.3)
        s = study.settings
        title = "MIAC (44) over" if what == "miac" else "Control effort over"
        kind = "boxes: quartiles, whiskers: 5-95 %" if log else "violins, median line"
        fig.suptitle(f"{title} {s.n} Monte Carlo cases on {s.trajectory} ({kind})")
        fig.savefig(out / fname, dpi=110)
        plt.close(fig)


def _json_ready(study: StudyResult) -> dict[str, Any]:
    s = study.settings
    return {
        "settings": dataclasses.asdict(s),
        "seconds": study.seconds,
        "missing_controllers": list(study.missing),
        "percentiles": {
            name: {
                "levels": list(PERCENTILES),
                "miac": study.percentiles(name, "miac"),
                "effort": study.percentiles(name, "effort"),
            }
            for name in (s.controllers or ())
        },
        "limited_fraction": {
            name: dict(
                zip((f"p{p}" for p in PERCENTILES), study.limited_percentiles(name), strict=False)
            )
            for name in (s.controllers or ())
        },
        "drivers": {name: study.drivers(name) for name in (s.controllers or ())},
        "failures": [dataclasses.asdict(o) for o in study.failures()],
        "cases": [{"index": c.index, "core_seed": c.core_seed, **c.values} for c in study.cases],
        "runs": [dataclasses.asdict(o) for o in study.outcomes],
    }


def write_report(study: StudyResult, out: str | os.PathLike[str]) -> Path:
    """Write report.md, cases.csv, results.json, miac.png and effort.png to ``out``.

    Parameters
    ----------
    study : StudyResult
        What :func:`usvcore.paper.robustness.run_study` produced.
    out : str or os.PathLike
        The output directory (created with its parents if needed; files of the same names are
        replaced).

    Returns
    -------
    Path
        ``out``.

    Raises
    ------
    OSError
        ``out`` cannot be created or written (e.g. it is an existing file).
    """
    path = Path(out)
    path.mkdir(parents=True, exist_ok=True)
    (path / "report.md").write_text(report_markdown(study))
    (path / "results.json").write_text(json.dumps(_json_ready(study), indent=1))
    keys = list(study.cases[0].values) if study.cases else []
    with open(path / "cases.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(
            [
                "case",
                "controller",
                "status",
                "failed",
                "reason",
                "miac_x",
                "miac_y",
                "miac_psi",
                "effort_X",
                "effort_Y",
                "effort_N",
                "limited_fraction",
                "core_seed",
                *keys,
            ]
        )
        for o in study.outcomes:
            c = study.cases[o.case]
            w.writerow(
                [
                    o.case,
                    o.controller,
                    o.status,
                    int(o.failed),
                    o.reason,
                    *o.miac,
                    *o.effort,
                    o.limited_fraction,
                    c.core_seed,
                    *(c.values[k] for k in keys),
                ]
            )
    _plots(study, path)
    return path


__all__ = ["report_markdown", "write_report"]

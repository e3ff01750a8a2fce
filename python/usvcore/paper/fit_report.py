"""The section "Which reading reproduces the paper" of the reproduction's report, from the
result of :mod:`usvcore.paper.fit` (computed, or committed in the package).
"""

from __future__ import annotations

from typing import Any

from ._miac import CHANNELS, SETS, fmt
from .fit import CHECK_REFINEMENT, DATA_FILE, FIT_CONTROLLERS, worst_factor


def render_section(fit: dict[str, Any]) -> list[str]:
    """The report's section "Which reading reproduces the paper", from the fit.

    Parameters
    ----------
    fit : dict
        What :func:`run_fit` or :func:`committed_fit` returns.

    Returns
    -------
    list of str
        The section's markdown lines.
    """
    srch = fit["search"]
    commit = srch.get("commit") or "an unknown commit"
    if srch["source"] == "committed":
        origin = (
            f"The search below was computed by `usvcore reproduce --fit` at commit {commit} "
            f"and ships with usvcore (`usvcore/paper/{DATA_FILE}`, {srch['runs']} runs); "
            "`usvcore reproduce --fit` runs it again."
        )
    else:
        origin = f"The search below was run by this command ({srch['runs']} runs, commit {commit})."
    lines = [
        "## Which reading reproduces the paper",
        "",
        origin + " It looks for the reading of the paper's open settings that brings a "
        "controller's six MIAC entries closest to Tables 2 and 3, by the objective "
        "max |log(ours/paper)| over SET1, SET2 and x, y, ψ (its exp is the factor by which the "
        "worst entry misses). Searched: the vessel's C(ν) in (5) with m23 as printed or with "
        "the symmetric (m23 + m32)/2 of Skjetne's model; RK4 or fixed-step Euler at dt = 1, 5 "
        "and 10 ms; continuous-time or zero-order-hold control at a period T_c; for C3 its Δ "
        "and the observer's start d̂(0) (0, H⁻¹ν(0) i.e. Z(0) = 0, or d(0)); for C2, with the "
        "gains as printed, the frame of its integral (earth or body), its derivative on the "
        "error or on the measurement, and the integral's start ξ(0) (0, or the value whose "
        "Ki ξ(0) cancels d(0)). A coarse grid, then a bounded scalar search (scipy) on log Δ "
        "(C3) and log T_c (sampled readings). The scenarios of the best readings are in "
        "results.json (`fit`), runnable as is.",
        "",
        "<!-- fit -->",
        "| controller | reading | SET | MIAC x_e | MIAC y_e | MIAC ψ_e | paper x_e | paper y_e "
        "| paper ψ_e | worst factor |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in FIT_CONTROLLERS:
        f = fit[c]
        for label, part in (("best", f), ("default", f["default"])):
            for i, s in enumerate(SETS):
                ours = " | ".join(fmt(part["miac"][s][ch]) for ch in CHANNELS)
                pap = " | ".join(fmt(f["paper"][s][ch]) for ch in CHANNELS)
                head = f"{c} | {label}: {part['description']}" if i == 0 else " | "
                factor = fmt(worst_factor(part["log_residual"])) if i == 0 else ""
                lines.append(f"| {head} | {s} | {ours} | {pap} | {factor} |")
    lines += ["<!-- /fit -->", ""]
    for c in FIT_CONTROLLERS:
        lines.append("- " + _verdict(c, fit[c]))
    lines += [
        "",
        "Not searched: " + "; ".join(srch["not_searched"]) + ".",
        "",
    ]
    return lines


#: How the report names each field of a :class:`Reading`.
_FIELD_WORDS = {
    "dt": "the step",
    "period": "the zero-order hold",
    "delta": "Δ",
    "d_hat0": "the observer's start",
    "integrator": "the integrator",
    "coriolis": "the C(ν) reading",
    "integral_frame": "the integral's frame",
    "derivative": "the derivative's place",
    "xi0": "the integral's start",
}


def _verdict(c: str, f: dict[str, Any]) -> str:
    """The honest sentence on what a controller's fit suggests."""
    best, base = worst_factor(f["log_residual"]), worst_factor(f["default"]["log_residual"])
    ratios = [
        f["miac"][s][ch] / f["paper"][s][ch]
        for s in SETS
        for ch in CHANNELS
        if f["miac"][s][ch] is not None
    ]
    if best is None:
        return f"{c}: no reading searched gives all six entries (a run diverged)."
    text = (
        f"**{c}**: the closest reading, {f['description']}, comes within a factor "
        f"{fmt(best)} of all six of the paper's entries (the default reading: "
        f"{fmt(base)}); its entries are {fmt(min(ratios))} to {fmt(max(ratios))} times the "
        "paper's."
    )
    srch = f["searched"]
    if srch["factor_range"] is not None:
        lo, hi = srch["factor_range"]
        text += (
            f" Over the {srch['readings']} readings evaluated the worst factor ranges from "
            f"{fmt(lo)} to {fmt(hi)}"
            + (f" ({srch['diverged']} diverged)." if srch["diverged"] else ".")
        )
    parts = [
        f"{_FIELD_WORDS[a['field']]} (factor {fmt(a['factor_without'])} without it)"
        if a["factor_without"] is not None
        else f"{_FIELD_WORDS[a['field']]} (diverges without it)"
        for a in f.get("attribution", [])
    ]
    if parts:
        text += " What it changes from the default, each put back alone: " + "; ".join(parts) + "."
    chk = f.get("step_check")
    if chk is not None:
        text += (
            f" The default reading's entries move by at most "
            f"{fmt(100 * chk['max_relative_change'])} % from dt = {fmt(chk['dt'])} s to "
            f"{fmt(chk['fine_dt'])} s, so integration error does not explain the gap."
        )
    own = f.get("best_step_check")
    if own is not None and own["max_relative_change"] > 0.05:
        text += (
            f" The closest reading's own entries move by up to "
            f"{fmt(100 * own['max_relative_change'])} % at a {CHECK_REFINEMENT}x finer step: "
            "much of its approach to the tables is integration error, not a set-up."
        )
    limit, period = f.get("period_limit"), f["reading"]["period"]
    if limit is not None and period is not None and period > limit:
        text += (
            f" Its control period is {fmt(period / limit)} times the largest one at which C3's "
            f"boundary layer stays stable ({fmt(limit)} s, "
            "`usvcore.sampling.boundary_layer_period_limit`): in this reading the sampled loop "
            "chatters inside the layer."
        )
    if best < 1.1:
        return text + " This reading reproduces the tables to within 10 %."
    if best < 1.5:
        return text + (
            " This reading comes near the tables but not to the printed digits: it is a "
            "plausible account of the paper's set-up, not a proof of it."
        )
    return text + (
        f" No reading within the model comes within a factor {fmt(best)}: the paper's "
        f"{c} numbers need something the searched settings do not give (one of the settings "
        "not searched below, or a set-up the paper does not describe)."
    )


__all__ = ["render_section"]

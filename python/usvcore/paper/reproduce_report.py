"""report.md of ``usvcore reproduce``: Tables 2 and 3 beside the paper's, the percentages, the
sensitivity and identification tables, and the account of the differences, as text.

:func:`render_report` writes it from what results.json holds (:func:`usvcore.paper.reproduce.
build_results`); it runs nothing.
"""

from __future__ import annotations

from typing import Any

from ._miac import CHANNELS, CONTROLLERS, DTS, PAPER_MIAC_PRINTED, SETS, fmt
from ._miac import extent as _extent
from ._miac import times as _times
from .fit_report import render_section

#: The channels as the report writes them.
_CHANNEL_TEX = {"x": "x_e", "y": "y_e", "psi": "ψ_e"}

_NAMES = {
    "C1": "C1: controller proposed in [11] (usvcore's reconstruction)",
    "C2": "C2: PID controller",
    "C3": "C3: proposed control design",
}


def _miac_table(res: dict[str, Any], s: str, number: int) -> list[str]:
    lines = [
        f"<!-- table{number} -->",
        f"**Table {number}.** MIAC of {s} among different controllers.",
        "",
        "| controller | MIAC | usvcore | paper |",
        "|---|---|---|---|",
    ]
    for c in CONTROLLERS:
        for i, ch in enumerate(CHANNELS):
            label = _NAMES[c] if i == 0 else ""
            lines.append(
                f"| {label} | MIAC_{_CHANNEL_TEX[ch]} | {fmt(res['miac'][s][c][ch])} "
                f"| {PAPER_MIAC_PRINTED[s][c][i]} |"
            )
    lines += [f"<!-- /table{number} -->", ""]
    return lines


def _percent_table(res: dict[str, Any]) -> list[str]:
    lines = [
        "<!-- percentages -->",
        "| SET | MIAC | C3 / C1: paper's text | from paper's table | usvcore "
        "| C3 / C2: paper's text | from paper's table | usvcore |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in SETS:
        for ch in CHANNELS:
            p = res["percentages"][s][ch]
            a, b = p["C3_of_C1"], p["C3_of_C2"]
            lines.append(
                f"| {s} | {_CHANNEL_TEX[ch]} | {fmt(a['paper_text'])} % "
                f"| {fmt(a['paper_table'])} % "
                f"| {fmt(a['usvcore'])} % | {fmt(b['paper_text'])} % | {fmt(b['paper_table'])} % "
                f"| {fmt(b['usvcore'])} % |"
            )
    lines += ["<!-- /percentages -->", ""]
    return lines


def _sens_table(rows: list[dict[str, Any]], head: str, tag: str) -> list[str]:
    lines = [
        f"<!-- {tag} -->",
        f"| {head} | SET1 x_e | SET1 y_e | SET1 ψ_e | SET2 x_e | SET2 y_e | SET2 ψ_e |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        v = r["value"]
        label = fmt(v) if isinstance(v, float) else v
        cells = " | ".join(fmt(r[s][ch]) for s in SETS for ch in CHANNELS)
        lines.append(f"| {label} | {cells} |")
    lines += [f"<!-- /{tag} -->", ""]
    return lines


def _ident_table(res: dict[str, Any]) -> list[str]:
    lines = [
        "<!-- identification -->",
        "| quantity | unit | identified (step responses) | exact linearisation (Jacobian) "
        "| paper's closed form (9)-(11) |",
        "|---|---|---|---|---|",
    ]
    for r in res["identification"]["rows"]:
        paper = "" if r["paper"] is None else fmt(r["paper"])
        lines.append(
            f"| {r['quantity']} | {r['unit']} | {fmt(r['identified'])} | {fmt(r['exact'])} "
            f"| {paper} |"
        )
    lines += ["<!-- /identification -->", ""]
    return lines


def _sources_table(res: dict[str, Any]) -> list[str]:
    lines = [
        "<!-- sources -->",
        "| SET | controller | disturbance | MIAC x_e | MIAC y_e | MIAC ψ_e |",
        "|---|---|---|---|---|---|",
    ]
    what = {"none": "none", "bias": "bias (15, 17, 19) only", "full": "(43)"}
    for s in SETS:
        for c in CONTROLLERS:
            for d in ("none", "bias", "full"):
                m = res["miac"][s][c] if d == "full" else res["error_sources"][s][c][d]
                cells = " | ".join(fmt(m[ch]) for ch in CHANNELS)
                lines.append(f"| {s} | {c} | {what[d]} | {cells} |")
    lines += ["<!-- /sources -->", ""]
    return lines


def _claim(res: dict[str, Any]) -> str:
    fails = [
        f"{s} {_CHANNEL_TEX[ch]}" for s in SETS for ch in CHANNELS if not res["c3_lowest"][s][ch]
    ]
    if not fails:
        return (
            "**C3 has the lowest MIAC in x, y and ψ on both SETs**, as the paper claims "
            "(Tables 2 and 3, usvcore column)."
        )
    return (
        "**C3 does not have the lowest MIAC everywhere**: it is not the lowest in "
        + ", ".join(fails)
        + " (usvcore column). Elsewhere it is."
    )


def diverged_runs(res: dict[str, Any]) -> list[str]:
    """The main runs (``"SET1/C1"``, ...) that did not reach t_final.

    Parameters
    ----------
    res : dict
        The results (:attr:`Reproduction.results`, or results.json read back), with their
        ``"status"`` table ``{run: "ok" or "diverged"}``.

    Returns
    -------
    list of str
        The names of the runs whose status is not ``"ok"``, in the table's order.

    Raises
    ------
    KeyError
        ``res`` has no ``"status"`` table.
    """
    return [k for k, status in res["status"].items() if status != "ok"]


def _diverged_note(res: dict[str, Any]) -> list[str]:
    """A paragraph naming the main runs that diverged (none at the paper's settings)."""
    bad = diverged_runs(res)
    if not bad:
        return []
    # RK4's limit for C3's boundary layer explains a diverged C3 run, not another controller's.
    limit = (
        f" (RK4's stability limit for C3's boundary layer is dt ≈ "
        f"{fmt(res['account']['rk4_dt_limit'])} s)"
        if any(k.endswith("/C3") for k in bad)
        else ""
    )
    return [
        "",
        f"**Diverged at dt = {fmt(res['settings']['dt'])} s:** {', '.join(bad)}: these runs did "
        f"not reach t_final, so their MIAC and the numbers derived from it are n/a{limit}.",
    ]


def _report_head(res: dict[str, Any]) -> list[str]:
    """Title, settings, Tables 2 and 3, the claim and the percentages."""
    st = res["settings"]
    return [
        "# The paper's comparison, reproduced by usvcore",
        "",
        f"Written by `usvcore reproduce` (usvcore {res['usvcore_version']}). Paper: "
        '"Disturbance-Observer-Based Sliding Mode Control Design for Nonlinear Unmanned Surface '
        'Vessel With Uncertainties" (IEEE Access). Every number below is in `results.json`.',
        "",
        "Settings: the vessel of Table 1 as printed (M non-symmetric), the disturbance (43) in "
        f"the body frame, RK4 with dt = {fmt(st['dt'])} s, the controllers evaluated at every RK4 "
        "stage (continuous-time control), the paper's initial states (on the reference: zero "
        "initial tracking error), MIAC (44) by the trapezoidal rule over every step, "
        f"t_f = {fmt(st['t_final']['SET1'])} s (SET1) and {fmt(st['t_final']['SET2'])} s (SET2).",
        "",
        "## Tables 2 and 3",
        "",
        *_miac_table(res, "SET1", 2),
        *_miac_table(res, "SET2", 3),
        _claim(res),
        *_diverged_note(res),
        "",
        "## The percentages the paper quotes",
        "",
        "C3's MIAC as a percentage of C1's and of C2's: as the paper's text quotes them, "
        "recomputed from the paper's own tables, and from usvcore's runs.",
        "",
        *_percent_table(res),
    ]


def _report_open_settings(res: dict[str, Any]) -> list[str]:
    """The settings the paper leaves open, and how usvcore sets them."""
    st = res["settings"]
    c1s = st["C1"]
    return [
        "## The settings the paper leaves open",
        "",
        f"- Boundary layer Δ of (18): {fmt(st['C3']['delta'])} (usvcore's default).",
        "- Observer initial state: d̂(0) = 0, i.e. Z(0) = −H⁻¹ν(0).",
        f"- Observer gain H = {fmt(st['C3']['h'])} I (the paper's LMI answer), K = "
        f"{fmt(st['C3']['k'])} I, ε = {fmt(st['C3']['epsilon'])} I; the exact form of (17) "
        "(equal to the printed one for these scalar gains).",
        f"- x_δ (nozzle to centre of gravity): {fmt(st['x_delta'])} m: CyberShip II is "
        f"{fmt(st['hull_length'])} m long, its centre of gravity {fmt(st['x_g'])} m ahead of "
        "midships, the nozzle at the transom.",
        "- C1: the controller of [11] is not public in a form for this problem; usvcore runs a "
        "**reconstruction** (`usvcore.Adsc`): per axis an identified model "
        "ν̇ᵢ = −aᵢνᵢ + bᵢτᵢ + wᵢ, virtual velocity α = Rᵀ(η̇_d − k_c1 z1), dynamic-surface filter, "
        "z2 = ν − α_f, τᵢ = (α̇_f,ᵢ + âᵢνᵢ − k_v z2ᵢ − k_c2 (Rᵀz1)ᵢ − d_w "
        f"tanh(z2ᵢ/{fmt(c1s['robust_width'])}))/bᵢ, "
        f"adaptation âᵢ' = −γᵢνᵢz2ᵢ; the paper's gains k_v = {fmt(c1s['k_v'])}, "
        f"k_c1 = {fmt(c1s['k_c1'])}, k_c2 = {fmt(c1s['k_c2'])}, d_w = {fmt(c1s['d_w'])}, "
        f"τ = {fmt(c1s['tau'])} s, γ = {fmt(c1s['gamma'][0])}; a = ("
        + ", ".join(fmt(v) for v in c1s["a"])
        + ") 1/s, b = ("
        + ", ".join(fmt(v) for v in c1s["b"])
        + ") identified below at u0 = "
        f"{fmt(st['u0'])} m/s.",
        "- The PID integral starts at 0; the simulation is continuous-time (no sampling or "
        "zero-order hold).",
        "",
    ]


def _report_identification(res: dict[str, Any]) -> list[str]:
    """The linear model and the identification, with its table."""
    ident = res["identification"]
    return [
        "## The linear model and the identification",
        "",
        "Open-loop step responses of the nonlinear plant at the equilibrium (8) "
        f"(u0 = {fmt(ident['u0'])} m/s, T0 = {fmt(ident['T0'])} N), fitted by least squares "
        "(`usvcore.identify`), against the exact linearisation and the paper's closed forms "
        "(`usvcore.linearize`). Per-axis values treat the other axes as coupling (C1's wᵢ). The "
        "sway-yaw pair is open-loop unstable at this speed: the exact linearisation has an "
        f"eigenvalue {fmt(ident['max_eigenvalue'])} 1/s, so the decoupled, stable first-order "
        "models (10)-(11) do not describe it; the identified values agree with the Jacobian "
        "(relative fit residuals "
        + ", ".join(f"{k} {fmt(v)}" for k, v in ident["relative_residuals"].items())
        + ") and differ from the closed forms where the paper neglects the mass coupling "
        "m23, m32, the Munk moment (m22 − m11)u0v and the nozzle's side force. (10)'s b_r = "
        "T0 x_δ/(I_z − N_ṙ) is an acceleration per radian (1/s²), not a Nomoto gain; with the "
        "reading note B[3,1] = b_r/τ_r it is off by 1/τ_r.",
        "",
        *_ident_table(res),
    ]


def _report_c3(res: dict[str, Any]) -> list[str]:
    """Why C3's numbers differ: the sensitivity tables and what they show."""
    st = res["settings"]
    acc = res["account"]
    r = acc["paper_over_usvcore"]
    ratio_c3 = [r[s]["C3"][ch] for s in SETS for ch in CHANNELS]
    d1 = acc["delta_1_over_0p1"]
    gain = acc["exact_d_hat0_gain"]
    return [
        "## Where our numbers differ from the paper's, and why",
        "",
        "**C3** comes out far below the paper's values: the paper's MIAC is "
        f"{fmt(_extent(ratio_c3)[0])} to {fmt(_extent(ratio_c3)[1])} times ours across the six "
        "entries. "
        "Sensitivity of C3's MIAC to what the paper leaves open (each row changes one setting; "
        "the others as above):",
        "",
        "Boundary layer Δ of (18):",
        "",
        *_sens_table(res["sensitivity"]["delta"], "Δ", "sens-delta"),
        "Time step dt (RK4, controller at every stage):",
        "",
        *_sens_table(res["sensitivity"]["dt"], "dt (s)", "sens-dt"),
        "Observer initial state:",
        "",
        *_sens_table(res["sensitivity"]["d_hat0"], "d̂(0)", "sens-dhat0"),
        "What these show:",
        "",
        "- Inside the boundary layer the sliding variable obeys M ṡ = −(ε/Δ) s + MRM⁻¹d̃, so "
        "s, and with it e = η − η_d, scales with Δ: Δ = 1 instead of 0.1 multiplies x_e's "
        f"MIAC by {fmt(d1['SET1']['x'])} (SET1) and {fmt(d1['SET2']['x'])} (SET2). A wider "
        "boundary layer moves C3 towards the paper's magnitude, but not all six entries together: "
        f"the closest Δ of the table, {fmt(acc['delta_best'])}, still leaves an entry "
        f"{fmt(acc['delta_best_worst_factor'])} times off the paper's (the search at the end "
        "of this report tunes Δ with the other open settings).",
        "- dt: x_e and y_e are converged (at most "
        f"{fmt(_times(100, acc['dt_fine_rel_change_xy']))} % change from dt = {fmt(st['dt'])} to "
        f"{fmt(DTS[-1])} s). The boundary layer's fastest rate, the largest |λ| of εM⁻¹/Δ, "
        f"is {fmt(acc['boundary_layer_rate'])} 1/s, which puts RK4's stability limit at "
        f"dt ≈ {fmt(acc['rk4_dt_limit'])} s: at dt = {fmt(DTS[0])} s the yaw loop chatters and "
        f"ψ_e's MIAC grows {fmt(acc['dt_coarse_psi_over_base']['SET1'])} times (SET1). A "
        "coarse fixed-step or sampled-data simulation would inflate ψ_e this way; these runs "
        "are continuous-time (the search at the end of this report tries zero-order-hold "
        "control).",
        "- The observer's error decays as d̃' = −Ld̃ with L = H⁻¹M⁻¹ (25); its slowest mode has "
        "time constant "
        f"{fmt(acc['observer_slowest_time_constant'])} s, so its initial error d̃(0) = d(0) "
        "dominates C3's MIAC: starting the observer exact divides x_e's MIAC by "
        f"{fmt(gain['SET1']['x'])} (SET1). Z(0) = 0 instead of d̂(0) = 0 changes little. "
        "Neither brings C3 to the paper's values.",
        "",
    ]


def _report_c2(res: dict[str, Any]) -> list[str]:
    """Why C2's numbers differ: the error by disturbance and by segment."""
    acc = res["account"]
    r = acc["paper_over_usvcore"]
    ratio_c2 = [r[s]["C2"][ch] for s in SETS for ch in CHANNELS]
    sh_none, sh_bias = acc["c2_share_none"], acc["c2_share_bias"]
    where = acc["c2_set1_mean_abs_error"]
    return [
        "**C2** comes out above the paper's values (the paper's MIAC is "
        f"{fmt(_extent(ratio_c2)[0])} to {fmt(_extent(ratio_c2)[1])} times ours). Where the error "
        "comes from, "
        "by disturbance:",
        "",
        *_sources_table(res),
        f"Without any disturbance C2 keeps {fmt(sh_none[0])} to {fmt(sh_none[1])} % of its MIAC "
        "(per SET and channel): (42) has no feedforward of η̈_d, so on the arcs it lags the "
        "centripetal acceleration. With only the constant part of (43), C2 reaches "
        f"{fmt(sh_bias[0])} to {fmt(sh_bias[1])} % of its MIAC under (43): the sinusoidal part "
        "adds little. Where the bias costs, C2 on SET1 by segment (mean of |(x_e, y_e)| in m and "
        "of |ψ_e| in rad):",
        "",
        "<!-- c2-segments -->",
        "| segment | d = 0: position | d = 0: heading | bias only: position | bias only: heading |",
        "|---|---|---|---|---|",
        *[
            f"| {seg} | {fmt(where['none'][seg]['pos'])} | {fmt(where['none'][seg]['psi'])} "
            f"| {fmt(where['bias'][seg]['pos'])} | {fmt(where['bias'][seg]['psi'])} |"
            for seg in ("first leg", "arcs", "last leg")
        ],
        "<!-- /c2-segments -->",
        "",
        "The integral of (42) starts at zero and builds up against the bias only at the rate Ki "
        "(first leg); on the arcs the body-frame bias turns in the earth frame, where the "
        "integral acts, and the last leg starts with the integral off again. The paper's "
        "smaller C2 values would need a different PID or disturbance set-up than its text "
        "describes; we cannot tell which.",
        "",
    ]


def _report_c1(res: dict[str, Any]) -> list[str]:
    """Why C1's numbers differ: its heading offset on SET1's last leg."""
    head = res["c1_heading"]
    return [
        "**C1** is a reconstruction, so its numbers cannot be expected to match the paper's. "
        "Its heading error dominates: on SET1's last straight leg the mean ψ_e is "
        f"{fmt(head['mean_psi_e_last_leg'])} rad. The per-axis model has no integral action, so "
        "its unmodelled term w₃ is opposed only by k_v: in steady state z1_ψ = w₃/(k_v + "
        f"k_c2/k_c1)/k_c1. At the leg's mean state w₃ = {fmt(head['w3'])} rad/s², the yaw bias "
        f"of (43) ({fmt(head['bias_yaw'])} N m) plus the Munk moment −(m22 − m11)uv = "
        f"{fmt(head['munk_moment'])} N m of the sway velocity v = {fmt(head['mean_v_last_leg'])} "
        "m/s the vessel takes to keep to the line with its heading offset, and the formula gives "
        f"{fmt(head['predicted_psi_e'])} rad. Adaptation cannot remove a bias: âᵢνᵢ is zero where "
        "νᵢ is (r on the straight legs).",
        "",
    ]


def _report_fit(res: dict[str, Any]) -> list[str]:
    """The section "Which reading reproduces the paper" (:mod:`usvcore.paper.fit`), if results has
    the ``fit`` key."""
    if "fit" not in res:
        return []
    return render_section(res["fit"])


def render_report(res: dict[str, Any], figures: list[str]) -> str:
    """report.md from the results.

    Parameters
    ----------
    res : dict
        What results.json holds (:func:`build_results`, JSON-ready).
    figures : list of str
        File names of the figures, listed at the end.

    Returns
    -------
    str
        The report's markdown.
    """
    lines = [
        *_report_head(res),
        *_report_open_settings(res),
        *_report_identification(res),
        *_report_c3(res),
        *_report_c2(res),
        *_report_c1(res),
        *_report_fit(res),
        "## Figures",
        "",
    ]
    captions = {
        "fig3_set1_desired.png": "Fig. 3: the desired trajectory of SET1.",
        "fig4_set1_tracking.png": "Fig. 4: tracking of SET1 with C1, C2, C3 and the errors.",
        "fig5_set1_observer.png": "Fig. 5: observer (19) in SET1: d̂ against d, and d̃.",
        "fig6_set2_desired.png": "Fig. 6: the desired trajectory of SET2.",
        "fig7_set2_tracking.png": "Fig. 7: tracking of SET2 with C1, C2, C3 and the errors.",
        "fig8_set2_observer.png": "Fig. 8: observer (19) in SET2: d̂ against d, and d̃.",
        "identification.png": "Identification: step responses and the identified models.",
    }
    for f in figures:
        lines.append(f"- [{f}]({f}): {captions.get(f, '')}")
    lines.append("")
    return "\n".join(lines)


__all__ = ["diverged_runs", "render_report"]

"""usvcore.paper.fit: the objective on known numbers, the committed search (its scenarios give its
MIAC bit for bit, it is what the code computes today), and the report section."""

from __future__ import annotations

import dataclasses
import json
import math
import re
from importlib import resources

import pytest
import usvcore
from usvcore.errors import ConfigurationError
from usvcore.paper import fit, fit_report
from usvcore.paper.reproduce import CHANNELS, PAPER_MIAC, SETS, fmt

PAPER_C3 = {s: PAPER_MIAC[s]["C3"] for s in SETS}


def _scaled(factors: list[float]) -> dict[str, dict[str, float]]:
    """The paper's C3 entries times ``factors`` (SET1 x, y, psi, SET2 x, y, psi)."""
    it = iter(factors)
    return {s: {ch: PAPER_C3[s][i] * next(it) for i, ch in enumerate(CHANNELS)} for s in SETS}


@pytest.fixture(scope="module")
def committed() -> dict:
    return fit.committed_fit()


def test_objective_is_the_worst_log_ratio() -> None:
    assert fit.log_residual(_scaled([1.0] * 6), PAPER_C3) == 0.0
    # 3 above and 1/4 below: the worst is |log(1/4)| = log 4, whichever side it is on
    r = fit.log_residual(_scaled([3.0, 1.0, 1.0, 1.0, 0.25, 1.0]), PAPER_C3)
    assert r == pytest.approx(math.log(4.0), rel=1e-12)
    r = fit.log_residual(_scaled([1.0, 1.0, 5.0, 1.0, 0.25, 1.0]), PAPER_C3)
    assert r == pytest.approx(math.log(5.0), rel=1e-12)
    assert fit.worst_factor(r) == pytest.approx(5.0, rel=1e-12)
    assert fit.worst_factor(math.inf) is None and fit.worst_factor(None) is None


@pytest.mark.parametrize("bad", [None, math.nan, 0.0, -1e-3, math.inf])
def test_objective_of_a_missing_entry_is_infinite(bad) -> None:
    ours = _scaled([1.0] * 6)
    ours["SET2"]["y"] = bad
    assert fit.log_residual(ours, PAPER_C3) == math.inf


def test_objective_refuses_a_bad_paper_entry() -> None:
    paper = {**PAPER_C3, "SET2": (0.1, 0.0, 0.1)}
    with pytest.raises(ConfigurationError, match=r"paper\['SET2'\]\[1\]: expected a number > 0"):
        fit.log_residual(_scaled([1.0] * 6), paper)


def _everywhere(value) -> dict[str, dict[str, object]]:
    return {s: dict.fromkeys(CHANNELS, value) for s in SETS}


ONES = {s: (1.0, 1.0, 1.0) for s in SETS}


@pytest.mark.parametrize(
    ("ours", "paper", "want"),
    [
        # the ratio underflows (5e-324 / 1e308 = 0) or overflows (1e308 / 1e-308): the logs do not
        (5e-324, 1e308, math.log(1e308) - math.log(5e-324)),
        (1e308, 1e-308, math.log(1e308) - math.log(1e-308)),
        (1e-310, 1e10, math.log(1e10) - math.log(1e-310)),  # a subnormal ratio
        (10**400, 1.0, math.log(10**400)),  # an int beyond a float
    ],
)
def test_objective_at_extreme_values_is_the_log_difference(ours, paper, want) -> None:
    r = fit.log_residual(_everywhere(ours), {s: (paper,) * 3 for s in SETS})
    assert math.isfinite(r) and r == pytest.approx(want, rel=1e-15)


def test_objective_keeps_its_value_where_the_ratio_is_a_float() -> None:
    ours = _everywhere(2.5)
    assert fit.log_residual(ours, {s: (0.5,) * 3 for s in SETS}) == math.log(2.5 / 0.5)


@pytest.mark.parametrize(
    ("value", "shown"),
    [("a", "'a'"), (True, "True"), ([1.0], "[1.0]"), (1j, "1j")],
)
def test_objective_refuses_an_entry_that_is_not_a_number(value, shown) -> None:
    message = f"ours['SET1']['x']: expected a number or None, got {shown}"
    with pytest.raises(TypeError, match=f"^{re.escape(message)}$"):
        fit.log_residual(_everywhere(value), ONES)


@pytest.mark.parametrize(
    ("value", "shown"),
    [
        ("x", "'x'"),
        (None, "None"),
        (10**400, "an integer of 401 digits (over 1.8e308)"),
    ],
)
def test_objective_refuses_a_paper_entry_that_is_not_a_number(value, shown) -> None:
    message = f"paper['SET1'][0]: expected a number > 0, got {shown}"
    with pytest.raises(ConfigurationError, match=f"^{re.escape(message)}$"):
        fit.log_residual(_everywhere(1.0), {**ONES, "SET1": (value, 1.0, 1.0)})


def test_worst_factor_at_its_limits() -> None:
    assert fit.worst_factor(0) == 1.0 and fit.worst_factor(0.0) == 1.0
    assert fit.worst_factor(709.0) == math.exp(709.0)
    assert fit.worst_factor(math.nan) is None


@pytest.mark.parametrize(
    ("residual", "message"),
    [
        (
            709.79,
            "residual: the factor exp(residual) overflows a float (residual > 709.78), got 709.79",
        ),
        (
            1418.0,
            "residual: the factor exp(residual) overflows a float (residual > 709.78), got 1418.0",
        ),
        (
            10**400,
            "residual: the factor exp(residual) overflows a float (residual > 709.78), got an "
            "integer of 401 digits (over 1.8e308)",
        ),
        (-1.0, "residual: must be >= 0 (a log_residual), got -1.0"),
    ],
)
def test_worst_factor_refuses_what_it_cannot_represent(residual, message) -> None:
    with pytest.raises(ConfigurationError, match=f"^{re.escape(message)}$"):
        fit.worst_factor(residual)


@pytest.mark.parametrize(("value", "shown"), [("1", "'1'"), (True, "True"), ([0.5], "[0.5]")])
def test_worst_factor_refuses_what_is_not_a_number(value, shown) -> None:
    message = f"residual: expected a number or None, got {shown}"
    with pytest.raises(TypeError, match=f"^{re.escape(message)}$"):
        fit.worst_factor(value)


def test_committed_fit_ships_in_the_package() -> None:
    assert resources.files("usvcore.paper").joinpath("data/fit.json").is_file()


@pytest.mark.parametrize("controller", fit.FIT_CONTROLLERS)
def test_committed_scenarios_give_their_miac_bit_for_bit(committed, controller) -> None:
    f = committed[controller]
    for s in SETS:
        scen = usvcore.Scenario.from_toml(f["scenarios"][s])
        res = scen.run()
        assert res.ok
        m = res.miac()
        for ch in CHANNELS:
            assert m[ch] == f["miac"][s][ch], (s, ch)  # exact, not approximately
        assert f["paper"][s] == dict(zip(CHANNELS, PAPER_MIAC[s][controller], strict=True))
    assert f["log_residual"] == fit.log_residual(
        f["miac"], {s: PAPER_MIAC[s][controller] for s in SETS}
    )
    # the best reading is at least as close as today's default (which the grid holds)
    assert f["log_residual"] <= f["default"]["log_residual"]


@pytest.mark.parametrize("controller", fit.FIT_CONTROLLERS)
def test_committed_default_is_what_reproduce_runs(committed, controller) -> None:
    """The default reading's entries are the plain reproduction's (dt 1e-3, continuous,
    Delta 0.1, d-hat(0) = 0), run here independently of the fit."""
    ctrl = usvcore.Pid() if controller == "C2" else usvcore.DobSmc()
    for s in SETS:
        m = usvcore.simulate(s, ctrl, vessel="paper", dt=1e-3, record_every=10).miac()
        assert m == committed[controller]["default"]["miac"][s]


def test_committed_c2_search_is_current(committed) -> None:
    """Searching C2 again (20 short runs) gives the committed result exactly: the committed
    file is not stale."""
    again = json.loads(json.dumps(fit.jsonable(fit.fit_controller("C2", threads=1))))
    assert again == committed["C2"]


def test_section_states_the_committed_numbers(committed) -> None:
    text = "\n".join(fit_report.render_section(committed))
    assert text.startswith("## Which reading reproduces the paper")
    assert committed["search"]["commit"] in text
    rows = re.search(r"<!-- fit -->\n(.*?)<!-- /fit -->", text, re.S)
    assert rows
    cells = [
        [c.strip() for c in ln.strip("|").split("|")]
        for ln in rows.group(1).splitlines()[2:]
        if ln.startswith("|")
    ]
    assert len(cells) == 8  # (best, default) x (SET1, SET2) x (C2, C3)
    for k, c in enumerate(fit.FIT_CONTROLLERS):
        for j, part in enumerate(("best", "default")):
            src = committed[c] if part == "best" else committed[c]["default"]
            for i, s in enumerate(SETS):
                row = cells[4 * k + 2 * j + i]
                assert row[2] == s
                assert row[3:6] == [fmt(src["miac"][s][ch]) for ch in CHANNELS]
                assert row[6:9] == [fmt(committed[c]["paper"][s][ch]) for ch in CHANNELS]
            assert cells[4 * k + 2 * j][9] == fmt(math.exp(src["log_residual"]))
    assert "Not searched: adaptive-step integration" in text
    for item in fit.NOT_SEARCHED:
        assert item in text
    for c in fit.FIT_CONTROLLERS:
        assert committed[c]["description"] in text


def test_reading_refuses_an_unknown_observer_start() -> None:
    with pytest.raises(ConfigurationError, match="d_hat0: expected one of"):
        fit.Reading(1e-3, None, 0.1, "Z(0)").controller()
    with pytest.raises(ConfigurationError, match=r"xi0: expected one of \('0', '-d\(0\)/Ki'\)"):
        fit.Reading(1e-3, xi0="e(0)").controller()


@pytest.mark.parametrize("frame", fit.PID_FRAMES)
@pytest.mark.parametrize("set_name", SETS)
def test_integral_start_cancels_the_initial_disturbance(frame, set_name) -> None:
    """C2's ``xi0 = "-d(0)/Ki"``: at t = 0 the integral's force is exactly -d(0) of (43), in
    either frame of the integral. The force of xi(0) is what the start adds to the force of the
    same run with xi(0) = 0 (the PID is linear in xi)."""
    taus = {}
    for key in fit.XI0_READINGS:
        r = fit.Reading(1e-3, integral_frame=frame, xi0=key)
        scen = r.scenario(set_name)
        res = usvcore.Scenario.from_toml(scen.to_toml()).replace(t_final=0.01).run()
        taus[key] = (res.tau[0], res.disturbance[0])
    added = taus["-d(0)/Ki"][0] - taus["0"][0]
    assert added == pytest.approx(-taus["0"][1], abs=1e-9)
    assert abs(added).max() > 0.1  # d(0) of (43) is not zero


def test_readings_reach_the_scenario_files() -> None:
    """Each searched option lands in the scenario TOML the fit stores, and back."""
    r = fit.Reading(
        5e-3,
        0.02,
        integrator="euler",
        coriolis="symmetric",
        integral_frame="body",
        derivative="measurement",
        xi0="-d(0)/Ki",
    )
    scen = usvcore.Scenario.from_toml(r.scenario("SET2").to_toml())
    assert scen.integrator == "euler" and scen.dt == 5e-3
    assert scen.vessel.coriolis_form == "symmetric"
    c = scen.controller
    assert isinstance(c, usvcore.Pid)
    assert (c.integral_frame, c.derivative) == ("body", "measurement")
    assert c.xi0.tolist() == r.controller("SET2").xi0.tolist()
    assert scen.sampling is not None and scen.sampling.period == 0.02
    assert "Euler dt = 0.005 s" in r.describe() and "symmetric" in r.describe()
    with pytest.raises(ConfigurationError, match="controller: expected 'C2' or 'C3'"):
        fit.default_reading("C1")


def test_reproduce_fit_runs_the_search_again(tmp_path, committed, capsys) -> None:
    """``usvcore reproduce --fit`` searches again (C2 and C3) and finds exactly the committed
    result; the report's section says the search was run by the command."""
    from usvcore.cli import main

    assert main(["reproduce", "--fit", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert f"fit: {committed['search']['runs']} runs in " in out
    res = json.loads((tmp_path / "results.json").read_text(encoding="utf-8"))
    for c in fit.FIT_CONTROLLERS:
        assert res["fit"][c] == committed[c]
    srch = res["fit"]["search"]
    assert srch["source"] == "computed" and "seconds" not in srch
    assert srch["runs"] == committed["search"]["runs"]
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "The search below was run by this command" in report


@pytest.mark.parametrize("controller", fit.FIT_CONTROLLERS)
def test_attribution_factors_are_what_the_reverted_readings_give(committed, controller) -> None:
    """Each "factor without it" of the report is the worst factor of the best reading with that
    one setting back at its default, recomputed here from scenarios run one by one."""
    f = committed[controller]
    best = fit.Reading(**f["reading"])
    assert f["attribution"], "the best reading differs from the default"
    for row in f["attribution"]:
        assert getattr(best, row["field"]) == row["best"] != row["default"]
        back = dataclasses.replace(best, **{row["field"]: row["default"]})
        ours = {}
        for s in SETS:
            res = back.scenario(s).run()
            m = res.miac() if res.ok else dict.fromkeys(CHANNELS, math.nan)
            ours[s] = {ch: float(m[ch]) for ch in CHANNELS}
        paper = {s: PAPER_MIAC[s][controller] for s in SETS}
        assert fit.worst_factor(fit.log_residual(ours, paper)) == row["factor_without"]
        # every setting kept in the best reading matters (else it would be back at default)
        if row["factor_without"] is not None:
            assert (
                row["factor_without"]
                > math.exp(f["log_residual"]) * (1 + fit.SIMPLIFY_TOLERANCE) - 1e-12
            )


@pytest.mark.parametrize("controller", fit.FIT_CONTROLLERS)
def test_step_checks_measure_the_integration_error(committed, controller) -> None:
    f = committed[controller]
    for key, reading in (
        ("step_check", fit.default_reading(controller)),
        ("best_step_check", fit.Reading(**f["reading"])),
    ):
        chk = f[key]
        assert chk["dt"] == reading.dt and chk["fine_dt"] == reading.dt / fit.CHECK_REFINEMENT
        worst = 0.0
        for s in SETS:
            a = reading.scenario(s).run().miac()
            b = dataclasses.replace(reading, dt=chk["fine_dt"]).scenario(s).run().miac()
            worst = max(worst, *(abs(a[ch] - b[ch]) / abs(b[ch]) for ch in CHANNELS))
        assert chk["max_relative_change"] == pytest.approx(worst, rel=1e-12)

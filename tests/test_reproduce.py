"""``usvcore reproduce``: the files it writes, the tables' numbers, results.json against
report.md, and the numbers against independent runs and the paper's own arithmetic."""

from __future__ import annotations

import json
import re
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest
import usvcore
from usvcore.cli import main
from usvcore.paper._miac import CHANNELS, CONTROLLERS, PAPER_MIAC, PAPER_MIAC_PRINTED, SETS, fmt

FIGURES = (
    "fig3_set1_desired.png",
    "fig4_set1_tracking.png",
    "fig5_set1_observer.png",
    "fig6_set2_desired.png",
    "fig7_set2_tracking.png",
    "fig8_set2_observer.png",
    "identification.png",
)
NUMBER = re.compile(r"^-?\d+(\.\d+)?(e[-+]\d+)?$")
#: The paper's values as the report prints them (as in the paper, e.g. "0.0400").
PAPER_STRINGS = {v for s in SETS for c in CONTROLLERS for v in PAPER_MIAC_PRINTED[s][c]}


@pytest.fixture(scope="module")
def out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("reproduction")
    assert main(["reproduce", "--out", str(d)]) == 0
    return d


@pytest.fixture(scope="module")
def results(out: Path) -> dict:
    return json.loads((out / "results.json").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def report(out: Path) -> str:
    return (out / "report.md").read_text(encoding="utf-8")


def _block(report: str, tag: str) -> list[list[str]]:
    """Rows (lists of cells) of the table between ``<!-- tag -->`` and ``<!-- /tag -->``."""
    m = re.search(rf"<!-- {tag} -->\n(.*?)<!-- /{tag} -->", report, re.S)
    assert m, f"no {tag} block in report.md"
    rows = [ln for ln in m.group(1).splitlines() if ln.startswith("|")]
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in rows[2:]]  # skip head, rule


def test_files(out: Path, results: dict) -> None:
    assert sorted(p.name for p in out.iterdir()) == sorted(("report.md", "results.json", *FIGURES))
    assert results["figures"] == list(FIGURES)
    for name in FIGURES:
        img = mpimg.imread(out / name)
        assert img.ndim == 3 and img.shape[0] >= 350 and img.shape[1] >= 1000, (name, img.shape)
        assert img[..., :3].std() > 0.05, f"{name} looks blank"


@pytest.mark.parametrize(("number", "set_name"), [(2, "SET1"), (3, "SET2")])
def test_tables_hold_nine_numbers_each_beside_the_papers(report, results, number, set_name) -> None:
    rows = _block(report, f"table{number}")
    assert len(rows) == 9
    ours = [float(r[2]) for r in rows]
    paper = [float(r[3]) for r in rows]
    want = [results["miac"][set_name][c][ch] for c in CONTROLLERS for ch in CHANNELS]
    assert [r[2] for r in rows] == [fmt(v) for v in want]
    assert paper == [v for c in CONTROLLERS for v in PAPER_MIAC[set_name][c]]
    assert all(v > 0 for v in ours)
    assert [r[1] for r in rows] == ["MIAC_x_e", "MIAC_y_e", "MIAC_ψ_e"] * 3


def test_every_table_number_is_in_results_json(report, results) -> None:
    """Each numeric cell of every table in report.md is a number of results.json as printed."""
    printed: set[str] = set()

    def walk(x) -> None:
        if isinstance(x, dict):
            for v in x.values():
                walk(v)
        elif isinstance(x, list):
            for v in x:
                walk(v)
        elif isinstance(x, (int, float)) and not isinstance(x, bool):
            printed.add(fmt(float(x)))

    walk(results)
    cells = [
        c.removesuffix(" %")
        for ln in report.splitlines()
        if ln.startswith("|")
        for c in (s.strip() for s in ln.strip("|").split("|"))
    ]
    numbers = [c for c in cells if NUMBER.match(c)]
    assert len(numbers) > 200
    missing = [c for c in numbers if c not in printed and c not in PAPER_STRINGS]
    assert not missing, missing


def test_main_miac_equals_an_independent_run(results) -> None:
    """The report's C3 and C2 MIAC on SET1 are those of plain usvcore.simulate runs."""
    for name, ctrl in (("C3", "dobsmc"), ("C2", "pid")):
        got = usvcore.simulate("SET1", ctrl).miac()
        for ch in CHANNELS:
            assert results["miac"]["SET1"][name][ch] == got[ch]
    c1 = usvcore.Adsc(a=results["settings"]["C1"]["a"], b=results["settings"]["C1"]["b"])
    got = usvcore.simulate("SET2", c1).miac()
    assert results["miac"]["SET2"]["C1"] == got


def test_percentages_recomputed(results) -> None:
    """The paper's quoted percentages follow from its own tables (to its rounding), and
    usvcore's are C3 / C1 and C3 / C2 of the runs."""
    for s in SETS:
        for ch in CHANNELS:
            p = results["percentages"][s][ch]
            for key, other in (("C3_of_C1", "C1"), ("C3_of_C2", "C2")):
                assert p[key]["paper_table"] == pytest.approx(p[key]["paper_text"], abs=0.006)
                want = 100 * results["miac"][s]["C3"][ch] / results["miac"][s][other][ch]
                assert p[key]["usvcore"] == pytest.approx(want, rel=1e-12)


def test_claim_about_c3_is_stated_plainly(report, results) -> None:
    for s in SETS:
        for ch in CHANNELS:
            m = results["miac"][s]
            assert results["c3_lowest"][s][ch] == (m["C3"][ch] < min(m["C1"][ch], m["C2"][ch]))
    if all(results["c3_lowest"][s][ch] for s in SETS for ch in CHANNELS):
        assert "**C3 has the lowest MIAC in x, y and ψ on both SETs**" in report
    else:
        assert "**C3 does not have the lowest MIAC everywhere**" in report


def test_open_settings_and_sensitivity(report, results) -> None:
    for words in (
        "Boundary layer Δ of (18): 0.1",
        "d̂(0) = 0",
        "x_δ (nozzle to centre of gravity): 0.6735 m",
        "**reconstruction**",
    ):
        assert words in report
    sens = results["sensitivity"]
    assert [r["value"] for r in sens["delta"]] == [0.01, 0.05, 0.1, 0.5, 1.0, 2.0]
    base = results["miac"]["SET1"]["C3"]
    row = next(r for r in sens["delta"] if r["value"] == 0.1)
    assert row["SET1"] == base  # the default row is the main run
    assert len(_block(report, "sens-delta")) == 6
    assert len(_block(report, "sens-dt")) == len(sens["dt"]) == 4
    assert len(_block(report, "sens-dhat0")) == 3
    # C3's MIAC in x grows with Delta (the boundary layer of (18)).
    xs = [r["SET1"]["x"] for r in sens["delta"]]
    assert xs == sorted(xs)


def test_identification_in_report(report, results) -> None:
    rows = _block(report, "identification")
    assert len(rows) == len(results["identification"]["rows"]) == 13
    for r, j in zip(rows, results["identification"]["rows"], strict=True):
        assert r[2] == fmt(j["identified"]) and r[3] == fmt(j["exact"])
    assert np.allclose(results["settings"]["C1"]["a"], usvcore.controllers.ADSC_A_PAPER, rtol=5e-5)


def test_report_is_a_function_of_results_json(report, results) -> None:
    """report.md is rendered from exactly what results.json holds: re-rendering it from the
    file gives the same text, so the two cannot disagree."""
    from usvcore.paper.reproduce import render_report

    assert render_report(results, results["figures"]) == report


def test_report_speaks_to_a_user(report) -> None:
    """No development history, unrendered markup or source-tree paths in report.md."""
    from _words import development_words

    assert development_words(report) == []
    # The reconstruction of C1 is named by its public class, not by a source file.
    assert "**reconstruction** (`usvcore.Adsc`)" in report
    assert "ships with usvcore (`usvcore/paper/data/fit.json`, " in report

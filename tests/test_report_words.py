"""The reports of ``usvcore robustness`` and ``usvcore pathfollow``, the docs pages and the
README speak to a user: no development history or unrendered markup, and the command a report
prints to reproduce a study runs that same study."""

from __future__ import annotations

import csv
import re
import shlex
from pathlib import Path

import pytest
from _words import development_words
from usvcore.cli import main
from usvcore.paper.robustness import StudySettings, run_study
from usvcore.paper.robustness_report import report_markdown, write_report


def test_the_word_check_catches_what_it_should() -> None:
    for text in (
        "as the issue asks",
        "a session of work",
        "The ``usvcore`` command line",
        "see :class:`usvcore.Pid`",
        "(`rust/core/src/controller/adsc.rs`)",
        "(`python/usvcore/paper/data/fit.json`)",
        "usvcore._core.vessel_matrices",
        "as before",
    ):
        assert development_words(text), text
    assert development_words("C3 tracks SET1; `usvcore.Adsc`; the paper's Table 2.") == []


def _lines(path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_robustness_report_and_its_reproduce_command(tmp_path) -> None:
    settings = StudySettings(n=3, seed=3, control_period=4e-3, threads=1)
    study = run_study(settings, progress=False)
    out = write_report(study, tmp_path / "study")
    text = (out / "report.md").read_text(encoding="utf-8")
    assert development_words(text) == []
    # |rho| <= 1 cannot pass 1.96 / sqrt(n - 1) = 1.39 with three cases: the report says so.
    assert "(with 3 cases no correlation is significant at 5 %;" in text
    line = next(ln for ln in text.splitlines() if ln.startswith("Reproduce: "))
    assert line == (
        "Reproduce: `usvcore robustness --n 3 --seed 3 --control-period 0.004` "
        "(cases.csv lists every draw and every run)."
    )
    # The printed command runs the same study: every draw and every run's numbers.
    argv = shlex.split(line.split("`")[1])[1:]
    assert main([*argv, "--out", str(tmp_path / "again"), "--no-progress", "-q"]) == 0
    assert _lines(tmp_path / "again" / "cases.csv") == _lines(out / "cases.csv")


def test_robustness_report_names_the_python_call_for_settings_without_an_option() -> None:
    s = StudySettings(n=2, hs=(0.0, 0.1), tp=(0.9, 1.5), t_final=1.0, controllers=("pid",))
    study = run_study(s, progress=False)
    text = report_markdown(study)
    assert (
        "Reproduce: `usvcore.paper.robustness.run_study(StudySettings(...))` with the settings "
        "of results.json (`settings`); t_final, controllers, hs, tp have no command-line option "
        "(cases.csv lists every draw and every run)."
    ) in text
    many = StudySettings(n=16, t_final=1.0, controllers=("pid",))
    text = report_markdown(run_study(many, progress=False))
    assert f"(|rho| > {1.96 / 15**0.5:.2f} is significant at 5 % for 16 cases;" in text
    assert "(|rho| > 0.51 is significant at 5 % for 16 cases;" in text


def test_pathfollow_report_speaks_to_a_user(tmp_path) -> None:
    assert main(["pathfollow", "--quick", "--out", str(tmp_path), "-q"]) == 0
    text = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert development_words(text) == []
    assert "docs/" not in text  # a guide is named by its title, not by a file of the checkout
    head = text.splitlines()[2]
    assert head == (
        "usvcore 0.1.0, `usvcore pathfollow` (quick: a reduced set). 4 cases, run together in "
        "one `usvcore.simulate_batch`."
    )
    # The quick set has no lookahead table, so the report points to none.
    assert "lookahead table" not in text


#: The pages written for users (the API reference is checked by its own tests; architecture.md
#: and user_laws.md are about the source tree and its private layers).
ROOT = Path(__file__).resolve().parents[1]
USER_PAGES = sorted(
    p for p in (ROOT / "docs").glob("*.md") if p.name not in ("architecture.md", "user_laws.md")
)
HISTORY = re.compile(
    r"\bissues? \d|\bthe issue\b|\bsessions?\b(?!=\")|\bas before\b|\bpreviously\b"
    r"|\bno longer\b|\bthis (?:2-core )?machine\b|usvcore\._",
    re.IGNORECASE,
)


@pytest.mark.parametrize("page", USER_PAGES, ids=lambda p: p.name)
def test_docs_pages_have_no_development_history_or_private_modules(page) -> None:
    text = page.read_text(encoding="utf-8")
    assert [m.group(0) for m in HISTORY.finditer(text)] == []


def test_the_history_check_catches_what_it_should() -> None:
    for text in ("as the issue asks", "reconstructed in issue 4", "a session", "on this machine"):
        assert HISTORY.search(text), text
    assert not HISTORY.search('```python exec="on" session="start"')


def test_readme_words_have_no_development_history() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    # The layout table names the binding's module; nothing else in the README is private.
    text = text.replace("| pyo3 bindings (`usvcore._core`) |", "")
    assert [m.group(0) for m in HISTORY.finditer(text)] == []
    assert "reproduces the paper's comparison" not in text


def test_diverged_note_explains_only_what_diverged() -> None:
    """C3's RK4 limit is given when a C3 run diverged, not when only C1's did."""
    from usvcore.paper.reproduce_report import _diverged_note

    res = {
        "status": {"SET1/C1": "diverged", "SET1/C3": "ok", "SET2/C1": "diverged"},
        "settings": {"dt": 0.05},
        "account": {"rk4_dt_limit": 0.005066},
    }
    assert _diverged_note(res) == [
        "",
        "**Diverged at dt = 0.05 s:** SET1/C1, SET2/C1: these runs did not reach t_final, so "
        "their MIAC and the numbers derived from it are n/a.",
    ]
    res["status"]["SET1/C3"] = "diverged"
    assert _diverged_note(res)[1].endswith(
        "are n/a (RK4's stability limit for C3's boundary layer is dt ≈ 0.005066 s)."
    )
    res["status"] = dict.fromkeys(res["status"], "ok")
    assert _diverged_note(res) == []

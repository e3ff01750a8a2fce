"""The robustness study: reproducible draws, failure detection, report files and figures."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
import usvcore
from usvcore.cli import main
from usvcore.paper.robustness import (
    PERCENTILES,
    StudySettings,
    available_controllers,
    draw_case,
    run_study,
)
from usvcore.paper.robustness_report import write_report

SMALL = {"n": 4, "t_final": 4.0, "controllers": ("pid", "dobsmc")}


def test_cases_are_reproducible_and_independent_of_threads() -> None:
    a = run_study(StudySettings(**SMALL, seed=3, threads=1), progress=False)
    b = run_study(StudySettings(**SMALL, seed=3, threads=2), progress=False)
    c = run_study(StudySettings(**SMALL, seed=4, threads=2), progress=False)
    assert a.outcomes == b.outcomes
    assert [x.values for x in a.cases] == [x.values for x in b.cases]
    assert a.outcomes != c.outcomes
    # Every controller sees the same conditions in a case (a paired comparison).
    assert len(a.outcomes) == 8 and {o.controller for o in a.outcomes} == {"pid", "dobsmc"}


def test_draws_stay_in_their_ranges() -> None:
    s = StudySettings(n=50, controllers=("pid",))
    seqs = np.random.SeedSequence(0).spawn(50)
    cases = [draw_case(s, i, q) for i, q in enumerate(seqs)]
    for name in ("current_speed", "wind_speed", "hs", "tp", "noise_position", "noise_velocity"):
        lo, hi = getattr(s, name)
        vals = [c.values[name] for c in cases]
        assert min(vals) >= lo and max(vals) <= hi, name
    for c in cases:
        assert 0.9 <= c.values["m_ratio"] <= 1.1 and 0.7 <= c.values["x_u_ratio"] <= 1.3
        assert c.sampling.period == s.control_period


def test_a_run_matches_simulate_and_the_effort_is_mean_absolute_force() -> None:
    study = run_study(StudySettings(**SMALL, seed=1), progress=False)
    case = study.cases[2]
    res = usvcore.simulate(
        "SET1",
        usvcore.DobSmc(model=usvcore.Vessel.paper()),
        vessel=case.plant,
        disturbance=None,
        t_final=4.0,
        actuator=usvcore.ForceLimits(max=study.settings.force_limits),
        sampling=case.sampling,
        environment=case.environment,
        seed=case.core_seed,
    )
    out = next(o for o in study.outcomes if o.case == 2 and o.controller == "dobsmc")
    assert out.miac == tuple(res.miac().values())
    assert out.limited_fraction == res.limited_fraction
    # Mean |tau| over every RK4 step by the trapezoidal rule, written out on the full records.
    tau, t = np.abs(res.tau), res.t
    manual = ((tau[1:] + tau[:-1]) / 2 * np.diff(t)[:, None]).sum(axis=0) / (t[-1] - t[0])
    np.testing.assert_allclose(out.effort, manual, rtol=1e-12)


def test_saturation_throughout_is_a_failure() -> None:
    # Limits far below what the loads need: the actuators sit at their limits.
    s = StudySettings(**SMALL, force_limits=(0.5, 0.5, 0.2), saturated_fraction=0.9)
    study = run_study(s, progress=False)
    fails = study.failures()
    assert fails, "expected saturated runs"
    for o in fails:
        assert o.limited_fraction >= 0.9 or o.status == "diverged"
        assert o.reason.startswith(("saturated throughout", "diverged"))


def test_report_files(tmp_path) -> None:
    study = run_study(StudySettings(**SMALL, seed=2), progress=False)
    out = write_report(study, tmp_path / "rob")
    text = (out / "report.md").read_text()
    assert "## MIAC (44)" in text and "## Control effort" in text and "## Failures" in text
    # Two controllers x three channels of five percentiles, in each of the two tables.
    rows = [line for line in text.splitlines() if line.startswith("| C")]
    numeric = [r for r in rows if r.count("|") == 3 + len(PERCENTILES)]
    assert len(numeric) >= 12
    data = json.loads((out / "results.json").read_text())
    p50 = data["percentiles"]["dobsmc"]["miac"]["x"][2]
    ok = [o.miac[0] for o in study.by_controller("dobsmc") if not o.failed]
    assert math.isclose(p50, float(np.percentile(ok, 50)))
    assert f"{p50:.3g}" in text
    with open(out / "cases.csv") as f:
        assert len(list(csv.DictReader(f))) == 8
    import matplotlib.image as mpimg

    for name in ("miac.png", "effort.png"):
        img = mpimg.imread(out / name)
        assert img.shape[0] > 300 and img.shape[1] > 800
        assert img[..., :3].std() > 0.05  # not blank


def test_cli(tmp_path, capsys) -> None:
    code = main(
        ["robustness", "--n", "2", "--out", str(tmp_path / "r"), "--no-progress", "--seed", "5"]
    )
    assert code == 0
    assert (tmp_path / "r" / "report.md").exists()
    assert "runs in" in capsys.readouterr().out


def test_available_controllers_and_bad_settings() -> None:
    names = available_controllers()
    assert "pid" in names and "dobsmc" in names
    with pytest.raises(usvcore.ConfigurationError, match=r"^n: expected an integer >= 1"):
        StudySettings(n=0)
    with pytest.raises(usvcore.ConfigurationError, match=r"^hs: expected 0 <= low <= high"):
        StudySettings(hs=(0.1, 0.0))
    with pytest.raises(usvcore.ConfigurationError, match=r"^controller: unknown name"):
        StudySettings(controllers=("lqr",))

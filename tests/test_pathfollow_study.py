"""The path-following study (``usvcore pathfollow``, :mod:`usvcore.pathfollow`) on its quick set,
its settings against hand-computed values, and ``res.plot(kind="path")`` for a path-following
run (the figures hold the run's own arrays)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import usvcore  # noqa: E402
from usvcore import pathfollow, plots  # noqa: E402
from usvcore.cli import main  # noqa: E402
from usvcore.vessel import get_vessel  # noqa: E402

HEADINGS = [
    "path",
    "guidance",
    "law",
    "status",
    "RMS e (m)",
    "max abs(e) (m)",
    "integral abs(e) (m s)",
    "mean abs(e), last 10 s (m)",
    "time to finish (s)",
    "effort X (N)",
    "effort N (N m)",
]


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def quick(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, pathfollow.Study]:
    out = tmp_path_factory.mktemp("pathfollow")
    return out, pathfollow.run(out, quick=True)


def _table(
    report: str, first_heading: str = "| path | guidance | law | status |"
) -> list[list[str]]:
    lines = report.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith(first_heading))
    rows = []
    for ln in lines[start:]:
        if not ln.startswith("|"):
            break
        rows.append([c.strip() for c in ln.strip("|").split("|")])
    return rows


# ---- the settings, by hand -------------------------------------------------------------------


def test_the_jet_is_sized_from_the_surge_damping_at_the_speed() -> None:
    v = get_vessel("cybership2")
    # 0.72253 * 0.75 + 1.32742 * 0.75^2 + 5.86643 * 0.75^3, by hand
    assert pathfollow.surge_drag(v, 0.75) == pytest.approx(3.76347140625, abs=1e-12)
    jet = pathfollow.water_jet(pathfollow.StudySettings(), v)
    assert jet.thrust_max == pytest.approx(11.29041421875, abs=1e-11)
    assert jet.thrust_rate == pytest.approx(11.29041421875, abs=1e-11)  # 0 to full in 1 s
    assert (jet.allocation, jet.delta_rate) == ("surge_yaw", 1.0)
    assert jet.delta_max == pytest.approx(math.pi / 6, abs=1e-15)


def test_lookahead_kappa_and_gamma() -> None:
    s = pathfollow.StudySettings()
    assert s.lookahead == pytest.approx(3.1375, abs=1e-15)  # 2.5 x 1.255 m
    assert s.kappa == pytest.approx(0.1875, abs=1e-15)  # U / 4
    assert s.gamma == pytest.approx(0.75 / (4 * 3.1375**2), rel=1e-15)
    # The double pole U / (2 Delta) of s^2 + (U / Delta) s + U gamma: discriminant zero.
    a, b = s.speed / s.lookahead, s.speed * s.gamma
    assert a * a - 4 * b == pytest.approx(0.0, abs=1e-15)


def test_the_full_study_has_18_cases_and_12_sensitivity_runs() -> None:
    s = pathfollow.StudySettings()
    names = [(c.path, c.guidance, c.law) for c in pathfollow.cases(s)]
    assert len(names) == 18 == len(set(names))
    assert {n[0] for n in names} == {"lawnmower", "SET1", "SET2"}
    extra = pathfollow.sensitivity_cases(s)
    assert len(extra) == 12
    assert {c.lookahead_lengths for c in extra} == {5.0, 10.0}
    assert extra[0].scenario.controller.guidance.lookahead == pytest.approx(5 * 1.255)


# ---- the quick study's files ------------------------------------------------------------------


def test_quick_study_writes_report_results_and_figures(quick) -> None:
    out, study = quick
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "cross_track_lawnmower.png",
        "report.md",
        "results.json",
        "tracks_lawnmower.png",
    ]
    for png in ("cross_track_lawnmower.png", "tracks_lawnmower.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    report = (out / "report.md").read_text(encoding="utf-8")
    table = _table(report)
    assert table[0] == HEADINGS
    assert len(table) == 2 + 4  # heading, rule, 4 cases
    assert [r[:3] for r in table[2:]] == [
        ["lawnmower", g, law] for g in ("LOS", "ALOS") for law in ("PID", "DOB-SMC")
    ]
    assert all(r[3] == "ok" for r in table[2:])
    for png in ("tracks_lawnmower.png", "cross_track_lawnmower.png"):
        assert f"]({png})" in report
    data = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert len(data["cases"]) == 4 and data["lookahead_sensitivity"] == []
    assert data["dt_check"] is None and "No check at a smaller dt" in report
    assert data["settings"]["quick"] is True


def test_the_numbers_in_the_report_are_those_in_results_json(quick) -> None:
    out, _ = quick
    report = (out / "report.md").read_text(encoding="utf-8")
    data = json.loads((out / "results.json").read_text(encoding="utf-8"))
    keys = [k for k, _ in pathfollow.COLUMNS]
    for row, case in zip(_table(report)[2:], data["cases"], strict=True):
        assert row[:4] == [case["path"], case["guidance"], case["law"], case["status"]]
        assert row[4:] == [pathfollow.fmt(case["metrics"][k]) for k in keys]
    f = data["findings"]
    best = f["best"]
    assert f"**{best}**" in report
    assert best == min(f["ranking_iae_sum"], key=lambda r: r["iae_sum"])["combination"]
    end = f["end_of_run"]["lawnmower"]
    row = next(r for r in _table(report, "| path | V_perp") if r[0] == "lawnmower")
    assert row[1:] == [
        pathfollow.fmt(end[k])
        for k in ("current_across", "crab_angle", "los_offset_predicted", "LOS", "ILOS", "ALOS")
    ]
    # the settings' figures quoted in the text
    s = data["settings"]
    assert f"= {pathfollow.fmt(s['jet']['thrust_max'])} N" in report
    assert f"gamma = U/(4 Delta^2) = {pathfollow.fmt(s['gamma'])}" in report


def test_the_metrics_are_those_of_the_run_itself(quick) -> None:
    out, study = quick
    case = pathfollow.cases(study.settings)[2]  # lawnmower, ALOS, PID
    assert (case.path, case.guidance, case.law) == ("lawnmower", "ALOS", "PID")
    res = case.scenario.run()
    m = usvcore.path_metrics(res, transient=20.0)
    got = study.cases[2]["metrics"]
    assert got["iae_cross_track"] == m.iae_cross_track
    assert got["rms_cross_track"] == m.rms_cross_track
    assert got["effort_n"] == m.effort_n
    last = res.t >= res.t[-1] - 10.0
    assert got["end_cross_track"] == pytest.approx(np.mean(np.abs(res.path[last, 0])), rel=1e-15)


def test_los_settles_at_its_predicted_offset_and_alos_removes_it(quick) -> None:
    _, study = quick
    end = study.findings["end_of_run"]["lawnmower"]
    # The last leg runs north; the current (0.15 m/s) runs east: all of it across.
    assert end["current_across"] == pytest.approx(0.15, abs=1e-12)
    beta = math.asin(0.15 / 0.75)
    assert end["los_offset_predicted"] == pytest.approx(3.1375 * math.tan(beta), rel=1e-12)
    # LOS ends off the line by about Delta tan(beta) (wind and waves add a little),
    # ALOS on it.
    assert 0.9 * end["los_offset_predicted"] < end["LOS"] < 1.25 * end["los_offset_predicted"]
    assert end["ALOS"] < 0.1 * end["LOS"]


def test_the_dt_check_compares_the_best_case_at_a_smaller_step(tmp_path: Path) -> None:
    s = pathfollow.StudySettings(quick=True, check_dt=0.005)
    study = pathfollow.run(tmp_path, settings=s)
    c = study.dt_check
    assert c is not None and c["dt"] == 0.005
    best = study.findings["best"]
    assert f"{c['case']['guidance']} + {c['case']['law']}" == best
    assert c["max_track_difference"] < 0.2  # m, on a path of 140 m
    coarse = next(r["metrics"] for r in study.cases if f"{r['guidance']} + {r['law']}" == best)
    assert c["metrics"]["iae_cross_track"] == pytest.approx(coarse["iae_cross_track"], rel=0.02)
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert (
        f"the two tracks are at most {pathfollow.fmt(c['max_track_difference'])} m apart" in report
    )


def test_bad_settings_are_refused_before_anything_is_written(tmp_path: Path) -> None:
    out = tmp_path / "never"
    with pytest.raises(usvcore.ConfigurationError, match=r"^pathfollow: speed must be > 0, got 0$"):
        pathfollow.run(out, settings=pathfollow.StudySettings(speed=0))
    with pytest.raises(
        usvcore.ConfigurationError,
        match=r"^sampling\.period: must be a whole multiple of dt = 0\.03, got 0\.05",
    ):
        pathfollow.run(out, quick=True, dt=0.03)
    with pytest.raises(
        TypeError, match=r"^pathfollow: settings must be a StudySettings, got dict$"
    ):
        pathfollow.check({})  # type: ignore[arg-type]
    assert not out.exists()


def test_cli_pathfollow(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "pf"
    assert main(["pathfollow", "--quick", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| lawnmower | ALOS | DOB-SMC | ok |" in printed
    assert "best under the current: " in printed
    assert (out / "report.md").exists() and (out / "results.json").exists()
    bad = tmp_path / "bad"
    assert main(["pathfollow", "--quick", "--dt", "0.03", "--out", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err == (
        "usvcore: error: --dt: must divide the study's control period of 0.05 s into a whole "
        "number of steps, got 0.03\n"
    )
    assert not bad.exists()
    afile = tmp_path / "file"
    afile.write_text("x")
    assert main(["pathfollow", "--quick", "-q", "--out", str(afile)]) == 2
    assert capsys.readouterr() == (
        "",
        f"usvcore: error: --out: {str(afile)!r} is a file, not a directory\n",
    )


# ---- the figures -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def waypoint_run() -> usvcore.SimulationResult:
    path = usvcore.WaypointPath([[0, 0], [20, 0], [20, 10], [0, 10]], speed=0.75, switch_radius=2.0)
    ctrl = usvcore.PathFollowing(path, usvcore.Alos(3.0, 0.02), usvcore.HeadingFilter(1.0))
    return usvcore.simulate(
        None,
        ctrl,
        vessel="cybership2",
        disturbance="none",
        environment=usvcore.Current(0.1, math.pi / 2),
        actuator=usvcore.WaterJet(thrust_max=12.0, allocation="surge_yaw"),
        dt=0.01,
        record_every=5,
    )


def _line(ax, label: str):
    found = [ln for ln in ax.get_lines() if ln.get_label() == label]
    assert len(found) == 1, (label, [ln.get_label() for ln in ax.get_lines()])
    return found[0]


def test_plot_path_draws_the_waypoints_the_switch_circles_and_the_track(waypoint_run) -> None:
    res = waypoint_run
    fig = res.plot(kind="path")
    (ax,) = fig.axes
    wp = np.array([[0, 0], [20, 0], [20, 10], [0, 10]], dtype=float)
    for label in ("path", "waypoints"):
        line = _line(ax, label)
        np.testing.assert_array_equal(line.get_xdata(), wp[:, 0])
        np.testing.assert_array_equal(line.get_ydata(), wp[:, 1])
    track = _line(ax, "vessel")
    np.testing.assert_array_equal(track.get_xdata(), res.eta[:, 0])
    np.testing.assert_array_equal(track.get_ydata(), res.eta[:, 1])
    start = _line(ax, "start (t = 0)")
    np.testing.assert_array_equal(start.get_xydata(), res.eta[:1, :2])
    # The switch circles: the two inner waypoints, radius 2 m, one NaN-separated line.
    circles = _line(ax, "switch radius").get_xydata()
    pieces = np.split(circles, np.nonzero(np.isnan(circles[:, 0]))[0])
    pieces = [p[~np.isnan(p[:, 0])] for p in pieces if np.isfinite(p).any()]
    assert len(pieces) == 2
    for centre, piece in zip(wp[1:3], pieces, strict=True):
        np.testing.assert_allclose(np.hypot(*(piece - centre).T), 2.0, atol=1e-12)
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x, north (m)", "y, east (m)")
    assert ax.get_title() == "path following: WaypointPath, alos guidance"
    # kind="all" draws the same path panel first.
    first = res.plot().axes[0]
    np.testing.assert_array_equal(_line(first, "vessel").get_xdata(), res.eta[:, 0])
    assert _line(first, "waypoints").get_xdata().tolist() == [0.0, 20.0, 20.0, 0.0]


def test_plot_path_of_a_curve_draws_its_points_and_ends() -> None:
    path = usvcore.SegmentPath.paper("SET1", speed=0.75)
    res = usvcore.simulate(
        None,
        usvcore.PathFollowing(path, usvcore.Los(3.0)),
        vessel="cybership2",
        disturbance="none",
        dt=0.01,
        t_final=5.0,
    )
    _, ax = plt.subplots()
    fig = res.plot(ax=ax, kind="path")
    assert fig is ax.get_figure()
    pts = path.points()
    np.testing.assert_array_equal(_line(ax, "path").get_xydata(), pts)
    np.testing.assert_array_equal(_line(ax, "path start, end").get_xydata(), pts[[0, -1]])
    assert not [ln for ln in ax.get_lines() if ln.get_label() in ("waypoints", "switch radius")]
    assert _line(ax, "vessel").get_xdata().tolist() == res.eta[:, 0].tolist()


def test_plot_path_following_of_another_run_is_refused() -> None:
    res = usvcore.simulate("SET1", "dobsmc", t_final=1.0)
    with pytest.raises(
        ValueError,
        match=r"^plot: the run has no path records; its controller is not a PathFollowing "
        r"\(it is 'dobsmc'\)$",
    ):
        plots.plot_path_following(res)
    # kind="path" of such a run is still the reference against the vessel.
    ax = res.plot(kind="path").axes[0]
    np.testing.assert_array_equal(_line(ax, "reference").get_xdata(), res.eta_d[:, 0])


def test_study_figures_hold_every_case(quick, monkeypatch: pytest.MonkeyPatch) -> None:
    _, study = quick
    todo = pathfollow.cases(study.settings)
    results = [c.scenario.run() for c in todo]
    drawn = []
    from usvcore import path_plots  # where the path figures are drawn and saved

    monkeypatch.setattr(path_plots, "_save", lambda fig, path: drawn.append(fig) or path)
    runs = {(c.guidance, c.law): r for c, r in zip(todo, results, strict=True)}
    plots.path_tracks(runs, "t", Path("x.png"))
    plots.cross_track(runs, "t", Path("y.png"))
    tracks, errors = drawn
    (ax,) = tracks.axes
    for (g, law), r in runs.items():
        np.testing.assert_array_equal(_line(ax, f"{g} + {law}").get_xydata(), r.eta[:, :2])
    assert _line(ax, "waypoints").get_xdata().tolist() == [0, 40, 40, 0, 0, 40]
    assert [a.get_ylabel() for a in errors.axes] == ["e (m), PID", "e (m), DOB-SMC"]
    for a, law in zip(errors.axes, ("PID", "DOB-SMC"), strict=True):
        for g in ("LOS", "ALOS"):
            line = _line(a, g)
            np.testing.assert_array_equal(line.get_xdata(), runs[(g, law)].t)
            np.testing.assert_array_equal(line.get_ydata(), runs[(g, law)].path[:, 0])
    assert errors.axes[-1].get_xlabel() == "t (s)"

"""SET1/SET2 evaluated by the core: against the independent numpy formulas of
``reference_loop``, bit for bit between ``evaluate`` and what a run tracks, and the fallback to
sampling for trajectories the core does not know."""

from __future__ import annotations

import math

import numpy as np
import pytest
import usvcore
from usvcore import _core
from usvcore.errors import ConfigurationError
from usvcore.trajectory import PaperSet1, PaperSet2

try:
    from . import reference_loop as ref
except ImportError:  # tests/ on sys.path
    import reference_loop as ref

INDEPENDENT = {"SET1": ref.set1, "SET2": ref.set2}


def grid_with_joints(traj: usvcore.Trajectory) -> np.ndarray:
    t = np.linspace(-3.0, traj.t_final + 3.0, 40001)
    joints = traj.breakpoints
    near = np.concatenate([joints, np.nextafter(joints, np.inf), np.nextafter(joints, -np.inf)])
    return np.sort(np.concatenate([t, near]))


@pytest.mark.parametrize("name", ["SET1", "SET2"])
def test_core_path_matches_the_independent_numpy_formulas(name: str) -> None:
    traj = usvcore.get_trajectory(name)
    t = grid_with_joints(traj)
    got = traj.evaluate(t)
    want = INDEPENDENT[name](t)
    for g, w, what in zip(got, want, ("eta_d", "eta_d_dot", "eta_d_ddot"), strict=True):
        assert g.shape == (t.size, 3)
        # positions reach 84 m: 1e-13 absolute is a few ulps
        np.testing.assert_allclose(g, w, rtol=0, atol=1e-13, err_msg=f"{name} {what}")


@pytest.mark.parametrize("name", ["SET1", "SET2"])
def test_a_run_tracks_exactly_what_evaluate_returns(name: str) -> None:
    """The core's own evaluation at the stage times equals SET1.evaluate fed as arrays, so a run
    on the built-in path and a run on an ArrayTrajectory-free copy of it agree bit for bit."""
    traj = usvcore.get_trajectory(name)
    assert traj._core_path == name

    class Sampled(type(traj)):  # same formulas, but the core is not told which path it is
        @property
        def _core_path(self) -> None:
            return None

    copy = Sampled()
    assert copy._core_path is None
    a = usvcore.simulate(traj, "dobsmc", t_final=3.0)
    b = usvcore.simulate(copy, "dobsmc", t_final=3.0)
    for field in ("t", "eta", "nu", "eta_d", "eta_d_dot", "tau", "disturbance_estimate"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    assert a.miac() == b.miac()


def test_a_subclass_that_changes_evaluate_is_sampled() -> None:
    class Shifted(PaperSet1):
        def evaluate(self, t):  # type: ignore[no-untyped-def]
            eta, deta, ddeta = super().evaluate(t)
            eta[:, 0] += 1.0
            return eta, deta, ddeta

    s = Shifted()
    assert s._core_path is None
    assert PaperSet2()._core_path == "SET2"
    res = usvcore.simulate(s, "dobsmc", t_final=1.0)
    np.testing.assert_array_equal(res.eta_d[:, 0], 31.0)  # the shifted line x = 31


def test_advance_path_refuses_bad_input() -> None:
    from usvcore.simulation import _prepare

    prep = _prepare("SET1", "dobsmc", t_final=0.01)
    run = prep.new_run()
    with pytest.raises(
        ConfigurationError, match=r"the core evaluates 'SET1' and 'SET2', got \"S3\""
    ):
        run.advance_path("S3", 21)
    with pytest.raises(ConfigurationError, match=r"stop must be in \(0, 21\], got 22"):
        run.advance_path("SET1", 22)
    with pytest.raises(ConfigurationError, match="does not end on a step boundary"):
        run.advance_path("SET1", 20)
    run.advance_path("SET1", 21)
    with pytest.raises(ConfigurationError, match=r"stop must be in \(21, 21\], got 21"):
        run.advance_path("SET1", 21)
    out = run.finish()
    assert out["steps"] == 10
    with pytest.raises(ConfigurationError, match="the core evaluates"):
        _core.paper_path("set1", np.zeros(1))


def test_paper_path_values_at_the_printed_points() -> None:
    eta, deta, ddeta = _core.paper_path("SET1", np.array([0.0, 10.0, 20.0 + 4.0 * math.pi]))
    np.testing.assert_allclose(
        eta, [[30, 0, math.pi / 2], [30, 30, math.pi / 2], [6, 84, math.pi / 2]], atol=1e-12
    )
    np.testing.assert_array_equal(deta[0], [0.0, 3.0, 0.0])
    np.testing.assert_array_equal(ddeta[0], [0.0, 0.0, 0.0])

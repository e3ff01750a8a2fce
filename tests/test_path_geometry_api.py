"""The path geometry as users call it (``path.locate``), and a batch's path columns."""

from __future__ import annotations

import math

import numpy as np
import pytest
import usvcore
from usvcore import Los, PathFollowing, Scenario, WaypointPath


def test_locate_is_fossen_s_geometry_by_hand() -> None:
    path = WaypointPath([[0, 0], [10, 0], [10, 10]], switch_radius=1.0)
    # leg 0 heads north (pi_p = 0): e = y, positive to starboard (east); s = x
    at = path.locate(5.0, 2.0)
    assert (float(at["e"]), float(at["s"]), float(at["pi_p"]), int(at["leg"])) == (2.0, 5.0, 0.0, 0)
    # leg 1 heads east (pi_p = pi/2): e = -(x - 10), s = y; s_total adds leg 0's 10 m
    at = path.locate(5.0, 2.0, leg=1, advance=False)
    assert float(at["e"]) == 5.0 and float(at["s"]) == 2.0 and float(at["s_total"]) == 12.0
    assert float(at["pi_p"]) == pytest.approx(math.pi / 2, abs=1e-15)
    # with the switching rule: 0.5 m left on leg 0 is within the 1 m radius
    at = path.locate(np.array([5.0, 9.5]), np.array([-1.0, 0.5]))
    assert at["leg"].tolist() == [0, 1] and at["e"].shape == (2,)
    assert at["finished"].tolist() == [False, False]
    with pytest.raises(usvcore.ConfigurationError) as info:
        path.locate(float("nan"), 0.0)
    assert str(info.value) == "positions[0, 0] must be finite, got NaN"


def test_a_batch_of_path_followers_has_their_figures_as_columns() -> None:
    pf = PathFollowing(WaypointPath([[0, 0], [40, 0]]), Los(5.0))
    follow = Scenario(None, pf, vessel="cybership2", disturbance="none", t_final=60.0, dt=0.01)
    batch = usvcore.simulate_batch(
        [follow, Scenario("SET1", "pid", t_final=5.0)], metrics_only=False
    )
    cols = batch.to_dict()
    m = batch.results[0].path_metrics(transient=20.0)
    assert cols["rms_cross_track"][0] == m.rms_cross_track
    assert cols["finish_time"][0] == m.finish_time
    assert np.isnan(cols["rms_cross_track"][1])  # not a path follower
    assert cols["controller.guidance.lookahead"][0] == 5.0
    # without the records, no path columns (they are computed from the records)
    assert "rms_cross_track" not in usvcore.simulate_batch([follow]).to_dict()


def test_a_user_law_under_guidance_is_the_built_in_law_when_it_computes_the_same() -> None:
    """The PID of SurgeHeadingPid (no feed-forward) as a PythonLaw, from the reference the
    guidance hands a user's law: the same run as the built-in law, to rounding."""
    g = usvcore.SurgeHeadingPid(feedforward=False)

    def pid(t, eta, nu, ref, z):
        u_d = math.hypot(ref[1][0], ref[1][1])  # the path's speed along its tangent
        e_psi = (eta[2] - ref[0][2] + math.pi) % (2 * math.pi) - math.pi
        e_u, e_r = nu[0] - u_d, nu[2] - ref[1][2]
        x = -g.kp_u * e_u - g.ki_u * z[0]
        n = -(g.kp_psi * e_psi + g.kd_psi * e_r + g.ki_psi * z[1])
        return np.array([x, 0.0, n]), np.array([e_u, e_psi])

    path = WaypointPath([[0, 0], [30, 0], [30, 20]], speed=0.8, switch_radius=2.0)
    kw = dict(
        vessel="cybership2",
        disturbance="none",
        t_final=60.0,
        dt=0.01,
        environment=usvcore.Current(0.1, 1.0),
    )
    mine = usvcore.simulate(
        None, PathFollowing(path, Los(4.0), law=usvcore.PythonLaw(pid, n_states=2)), **kw
    )
    built_in = usvcore.simulate(None, PathFollowing(path, Los(4.0), law=g), **kw)
    assert mine.status == built_in.status == "ok"
    np.testing.assert_allclose(mine.eta, built_in.eta, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(mine.path[:, 2], built_in.path[:, 2])  # the same switches
    assert built_in.path[-1, 2] == 2.0  # the path was finished


def test_a_user_law_under_guidance_has_at_most_two_states() -> None:
    law = usvcore.PythonLaw(lambda t, eta, nu, ref, z: (np.zeros(3), np.zeros(3)), n_states=3)
    pf = PathFollowing(WaypointPath([[0, 0], [10, 0]]), Los(5.0), law=law)
    with pytest.raises(usvcore.ConfigurationError) as info:
        usvcore.simulate(None, pf, vessel="cybership2", t_final=1.0)
    assert str(info.value) == (
        "controller.law: a law under guidance has at most 2 states (the guidance and the leg "
        "take the other 4), got 3"
    )
    with pytest.raises(usvcore.ConfigurationError, match="cannot be written to a TOML"):
        Scenario(None, pf, vessel="cybership2").to_toml()

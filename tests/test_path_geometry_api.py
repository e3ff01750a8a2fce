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

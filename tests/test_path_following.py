"""Path following (issue 24) against independent numpy code: the closed loop of every guidance law
and surge/heading law (``_path_following_reference``, written from the equations), the offsets
a current across a straight leg leaves, and the leg switching.

Bad input and the files and tables are in ``test_path_following_io.py``.
"""

from __future__ import annotations

import math

import _path_following_reference as ref
import numpy as np
import pytest
import reference_loop as rl
import usvcore

VESSEL = usvcore.Vessel.cybership2().to_dict()
PLANT = ref.vessel_params(VESSEL)
X_DELTA = VESSEL["x_delta"]
#: A turn of 90 degrees to starboard with a 3 m switch radius: the switch comes at x = 17.
WAYPOINTS = [[0.0, 0.0], [20.0, 0.0], [20.0, 20.0]]
#: Off the path, heading off it, with some sway: the loop has work to do.
X0 = [12.0, -1.0, 0.3, 0.8, 0.05, 0.0]
#: 0.15 m/s towards the east: across the first leg, along the second.
CURRENT = (0.15, 1.5708)


def _jet(**kw: float) -> usvcore.WaterJet:
    """A jet whose limits are never reached (the exact two-DOF inverse of (7) alone)."""
    big = dict(thrust_max=1e6, thrust_min=-1e6, delta_max=math.pi / 2)
    return usvcore.WaterJet(allocation="surge_yaw", **{**big, **kw})  # type: ignore[arg-type]


GUIDANCE = {
    "los": (usvcore.Los(5.0), ref.Guidance("los", 5.0)),
    # Delta growing with the speed over ground, kappa and gamma nonzero, nonzero initial states.
    "ilos": (
        usvcore.Ilos(5.0, kappa=0.5, lookahead_time=1.0, e_int0=0.2),
        ref.Guidance("ilos", 5.0, 0.5, 1.0, 0.2),
    ),
    "alos": (
        usvcore.Alos(5.0, gamma=0.02, beta_hat0=0.01),
        ref.Guidance("alos", 5.0, 0.02, 0.0, 0.01),
    ),
}
LAWS = {
    "pid": (usvcore.SurgeHeadingPid(), ref.Pid()),
    "pid_no_ff": (
        usvcore.SurgeHeadingPid(kp_u=10.0, ki_u=2.0, kd_psi=8.0, feedforward=False),
        ref.Pid(kp_u=10.0, ki_u=2.0, kd_psi=8.0, feedforward=False),
    ),
    "dobsmc": (usvcore.SurgeHeadingDobSmc(), ref.DobSmc()),
    "dobsmc_d0": (
        usvcore.SurgeHeadingDobSmc(k=0.8, d_hat0_u=0.5, d_hat0_psi=-0.1),
        ref.DobSmc(k=0.8, d_hat0_u=0.5, d_hat0_psi=-0.1),
    ),
}
CASES = [
    (g, f, law, jet)
    for g in GUIDANCE
    for f in (False, True)
    for law in ("pid", "dobsmc")
    for jet in (True, False)
] + [("ilos", True, "pid_no_ff", True), ("alos", False, "dobsmc_d0", True)]


def _core_run(guidance, filt, law, actuator, *, x0=X0, t_final=8.0, dt=0.01, current=CURRENT):
    ctl = usvcore.PathFollowing(
        usvcore.WaypointPath(WAYPOINTS, speed=1.0, switch_radius=3.0),
        guidance,
        None if filt is None else usvcore.HeadingFilter(*filt),
        law,
    )
    return usvcore.simulate(
        None,
        ctl,
        vessel="cybership2",
        disturbance="none",
        dt=dt,
        t_final=t_final,
        initial_state=np.array(x0),
        environment=None if current is None else usvcore.Current(*current),
        actuator=actuator,
    )


# ---- 1. the closed loop, 1e-9 in the states ------------------------------------------------


@pytest.mark.parametrize(("guidance", "filtered", "law", "jet"), CASES)
def test_closed_loop_matches_the_numpy_loop(guidance, filtered, law, jet) -> None:
    filt = (0.8, 0.9) if filtered else None
    (g_core, g_ref), (l_core, l_ref) = GUIDANCE[guidance], LAWS[law]
    res = _core_run(g_core, filt, l_core, _jet() if jet else None)
    want = ref.simulate(
        ref.WaypointPath(WAYPOINTS, 1.0, 3.0),
        g_ref,
        l_ref,
        PLANT,
        X0,
        t_final=8.0,
        dt=0.01,
        heading_filter=filt,
        x_delta=X_DELTA if jet else None,
        current=rl.ReferenceCurrent(*CURRENT),
    )
    # The switch to the second leg happens during the run, at a step start.
    assert res.path[0, 2] == 0.0 and res.path[-1, 2] == 1.0
    np.testing.assert_array_equal(res.path[:, 2], want.path[:, 2])
    # The core's is one RK4 of the same equations; the rest is rounding (about 1e-14).
    np.testing.assert_allclose(res.eta, want.eta, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.nu, want.nu, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.path, want.path, rtol=0, atol=1e-9)
    # The reference recorded is the path's closest point with psi_d.
    np.testing.assert_allclose(res.eta_d, want.eta_d, rtol=0, atol=1e-9)
    # The force the plant got: the jet's (X, -N / x_delta, N), or (X, 0, N).
    np.testing.assert_allclose(res.tau, want.tau, rtol=0, atol=1e-9)


# ---- 2. a current across a straight leg ----------------------------------------------------

#: One 1 km leg north at 1 m/s, a 0.15 m/s current towards the east (across it, to starboard).
STRAIGHT = [[0.0, 0.0], [1000.0, 0.0]]


def _straight(guidance, law, t_final=300.0, current=(0.15, math.pi / 2), x0=None):
    ctl = usvcore.PathFollowing(usvcore.WaypointPath(STRAIGHT, speed=1.0), guidance, law=law)
    return usvcore.simulate(
        None,
        ctl,
        vessel="cybership2",
        disturbance="none",
        dt=0.02,
        t_final=t_final,
        initial_state=None if x0 is None else np.array(x0),
        environment=None if current is None else usvcore.Current(*current),
        actuator=usvcore.WaterJet(thrust_max=20.0, allocation="surge_yaw"),
    )


@pytest.mark.parametrize("law", [usvcore.SurgeHeadingPid(), usvcore.SurgeHeadingDobSmc()])
def test_los_settles_at_the_offset_its_equation_gives_for_the_crab_angle(law) -> None:
    delta = 10.0
    res = _straight(usvcore.Los(delta), law)
    e, psi = res.path[-1, 0], res.eta[-1, 2]
    u, v, _ = res.nu[-1]
    # Settled: e moves by less than 1e-9 m over the last 50 s, psi = psi_d.
    assert np.ptp(res.path[res.t >= 250.0, 0]) < 1e-9
    assert abs(psi - res.path[-1, 3]) < 1e-12
    # The course is the path's (pi_p = 0): the measured crab angle beta = atan2(v, u) (course
    # minus heading) is pi_p - psi.
    beta = math.atan2(v, u)
    assert abs(psi + beta) < 1e-9
    # psi = pi_p - atan(e / Delta) at rest: e = Delta tan(pi_p - psi) = Delta tan(beta).
    assert e == pytest.approx(delta * math.tan(-psi), abs=1e-9)
    assert e == pytest.approx(delta * math.tan(beta), abs=1e-8)
    # And the current makes it: the velocity through the water, nu_r = nu - R(psi)^T (0, V_c),
    # points at asin(V_c / U_w) against the current (the ground velocity has no east part).
    # (The vessel also slips through the water, atan2(v_r, u_r) != 0, so beta itself is not
    # asin(V_c / U_w): 2% apart here.)
    u_r, v_r = u - 0.15 * math.sin(psi), v - 0.15 * math.cos(psi)
    course_w = psi + math.atan2(v_r, u_r)
    assert course_w == pytest.approx(-math.asin(0.15 / math.hypot(u_r, v_r)), abs=1e-9)
    # Nonzero and to starboard (the current pushes the vessel east of the path).
    assert 1.0 < e < 2.0


# Delta = 10 m is 8 of CyberShip II's 1.255 m lengths (MSS: 2.5 to 10). kappa = 0.5 m/s and
# gamma = 0.005 rad/(m s) are half the speed and a slow adaptation, the ranges Borhaug et al.
# and Fossen 2023 use; 300 s is 300 m of leg (240 ship lengths, a survey line): after 200 s the
# integral states have converged and |e| is below 1e-4 m for both laws.
@pytest.mark.parametrize(
    "guidance", [usvcore.Ilos(10.0, kappa=0.5), usvcore.Alos(10.0, gamma=0.005)], ids=repr
)
@pytest.mark.parametrize("law", [usvcore.SurgeHeadingPid(), usvcore.SurgeHeadingDobSmc()], ids=repr)
def test_ilos_and_alos_remove_the_offset(guidance, law) -> None:
    res = _straight(guidance, law)
    late = res.t >= 200.0
    assert np.max(np.abs(res.path[late, 0])) < 1e-3
    # Not because nothing happened: the current did push the vessel off, and the heading crabs.
    assert np.max(np.abs(res.path[:, 0])) > 0.3
    assert res.eta[-1, 2] < -0.1


@pytest.mark.parametrize(
    "guidance", [usvcore.Los(10.0), usvcore.Ilos(10.0, kappa=0.5), usvcore.Alos(10.0, gamma=0.01)]
)
@pytest.mark.parametrize("law", [usvcore.SurgeHeadingPid(), usvcore.SurgeHeadingDobSmc()])
def test_on_the_path_without_current_e_stays_zero(guidance, law) -> None:
    # Started on the path, at its heading and speed: the path's start is the default.
    res = _straight(guidance, law, t_final=60.0, current=None)
    np.testing.assert_array_equal(res.eta[0], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(res.nu[0], [1.0, 0.0, 0.0])
    assert np.max(np.abs(res.path[:, 0])) <= 1e-12
    assert np.max(np.abs(res.eta[:, 2])) <= 1e-12
    np.testing.assert_allclose(res.path[:, 1], res.t, rtol=0, atol=1e-9)  # s = u t


# ---- 3. switching --------------------------------------------------------------------------


def _still(waypoints, x0, *, switch_radius, t_final=0.1, **path_kw):
    ctl = usvcore.PathFollowing(
        usvcore.WaypointPath(waypoints, speed=1.0, switch_radius=switch_radius, **path_kw),
        usvcore.Los(5.0),
    )
    return usvcore.simulate(
        None, ctl, vessel="cybership2", disturbance="none", dt=0.01, t_final=t_final,
        initial_state=np.array(x0),
    )  # fmt: skip


def test_a_switch_exactly_at_the_radius() -> None:
    # Leg 0 is 10 m north; R = 2. At x = 8 the distance left is 10 - 8 = 2 = R: switched.
    wp = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]
    at = _still(wp, [8.0, 0.0, 0.0, 0.0, 0.0, 0.0], switch_radius=2.0)
    assert at.path[0, 2] == 1.0
    # On leg 1 (pi_p = pi/2 from (10, 0)): e = -(x - 10) = 2, s_total = 10 + (y - 0) = 10.
    np.testing.assert_array_equal(at.path[0, :2], [2.0, 10.0])
    # Just short of it: not switched; e = 0 and s_total = x on leg 0.
    short = _still(wp, [8.0 - 1e-9, 0.0, 0.0, 0.0, 0.0, 0.0], switch_radius=2.0)
    assert short.path[0, 2] == 0.0
    np.testing.assert_allclose(short.path[0, :2], [0.0, 8.0 - 1e-9], rtol=0, atol=1e-15)
    # Past both legs' switch points at once: straight to "finished" (leg index 2).
    past = _still(wp, [10.0, 9.0, 0.0, 0.0, 0.0, 0.0], switch_radius=2.0)
    assert past.path[0, 2] == 2.0


def test_the_sign_of_e_on_both_sides_of_a_leg() -> None:
    wp = [[0.0, 0.0], [10.0, 10.0]]  # north-east, pi_p = pi/4
    for y, sign in ((3.0, 1.0), (-3.0, -1.0)):  # east of the leg is to starboard
        res = _still(wp, [2.0, 2.0 + y, 0.0, 0.0, 0.0, 0.0], switch_radius=0.0)
        e, s = res.path[0, :2]
        assert e == pytest.approx(sign * 3.0 / math.sqrt(2.0), abs=1e-12)
        assert s == pytest.approx((4.0 + y) / math.sqrt(2.0), abs=1e-12)
        assert res.path[0, 3] == pytest.approx(math.pi / 4 - math.atan(e / 5.0), abs=1e-12)


@pytest.mark.parametrize(("turn", "radius"), [(1.0, 4.0), (1.0, 6.0), (-1.0, 4.0), (-1.0, 6.0)])
def test_the_geometry_on_an_arc(turn, radius) -> None:
    # 10 m north from the origin, then a quarter circle of R = 5 to starboard (turn = +1, centre
    # (10, 5)) or to port (-1, centre (10, -5)). A point at radius rho, 45 degrees round: e =
    # sigma (R - rho) (inside a starboard turn is to starboard), s = 10 + R pi/4, pi_p = sigma
    # pi/4; the leg is the arc (the line's end is passed at the start).
    path = usvcore.SegmentPath(
        segments=(usvcore.Line(10.0), usvcore.Arc(5.0, turn * math.pi / 2)),
        start=np.zeros(3),
        speed=1.0,
    )
    phi = math.pi / 4
    x, y = 10.0 + radius * math.sin(phi), turn * (5.0 - radius * math.cos(phi))
    res = usvcore.simulate(
        None, usvcore.PathFollowing(path, usvcore.Los(5.0)), vessel="cybership2",
        disturbance="none", dt=0.01, t_final=0.02, initial_state=np.array([x, y, 0, 0, 0, 0.0]),
    )  # fmt: skip
    e, s, leg, psi_d = res.path[0]
    assert leg == 1.0
    assert e == pytest.approx(turn * (5.0 - radius), abs=1e-12)
    assert s == pytest.approx(10.0 + 5.0 * phi, abs=1e-12)
    assert psi_d == pytest.approx(turn * phi - math.atan(e / 5.0), abs=1e-12)
    # The closest point recorded as the reference: on the circle, at 45 degrees.
    np.testing.assert_allclose(
        res.eta_d[0, :2], [10.0 + 5.0 * math.sin(phi), turn * 5.0 * (1 - math.cos(phi))], atol=1e-12
    )


def test_a_path_that_doubles_back_never_returns_to_an_earlier_leg() -> None:
    # A -> B -> A: every point of AB is on two legs; the leg is the loop's state.
    ctl = usvcore.PathFollowing(
        usvcore.WaypointPath([[0.0, 0.0], [20.0, 0.0], [0.0, 0.0]], speed=1.0, switch_radius=4.0),
        usvcore.Los(5.0),
    )
    res = usvcore.simulate(
        None, ctl, vessel="cybership2", disturbance="none", dt=0.02, t_final=80.0,
        environment=usvcore.Current(0.1, math.pi / 2),
    )  # fmt: skip
    leg = res.path[:, 2]
    assert np.all(np.diff(leg) >= 0) and set(np.unique(leg)) == {0.0, 1.0, 2.0}
    x, y, e = res.eta[:, 0], res.eta[:, 1], res.path[:, 0]
    # Leg 0 north (e = y), leg 1 south from B (pi_p = pi, e = -y); switched within R of B, A.
    np.testing.assert_allclose(e[leg == 0], y[leg == 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(e[leg == 1], -y[leg == 1], rtol=0, atol=1e-12)
    first = [int(np.argmax(leg == k)) for k in (1, 2)]
    assert 20.0 - x[first[0]] <= 4.0 < 20.0 - x[first[0] - 1]
    assert x[first[1]] <= 4.0 < x[first[1] - 1]
    # On leg 1 the vessel is back over leg 0's points, heading south.
    assert np.any(x[leg == 1] < 10.0) and abs(abs(res.eta[-1, 2]) - math.pi) < 0.2


def test_after_last_stop_brings_the_surge_speed_to_zero() -> None:
    ctl = usvcore.PathFollowing(
        usvcore.WaypointPath([[0.0, 0.0], [20.0, 0.0]], speed=1.0, switch_radius=1.0,
                             after_last="stop"),
        usvcore.Los(5.0),
    )  # fmt: skip
    res = usvcore.simulate(None, ctl, vessel="cybership2", disturbance="none", dt=0.02, t_final=60)
    leg = res.path[:, 2]
    done = int(np.argmax(leg == 1))
    assert res.eta[done, 0] >= 19.0 > res.eta[done - 1, 0]  # within R = 1 of the end
    assert res.nu[done, 0] == pytest.approx(1.0, abs=1e-6)  # at speed until then
    assert abs(res.nu[-1, 0]) < 1e-4
    assert res.eta[-1, 0] < 25.0  # it stopped, a few metres on
    # "hold" keeps going at the last leg's speed.
    hold = usvcore.simulate(
        None, usvcore.PathFollowing(usvcore.WaypointPath([[0.0, 0.0], [20.0, 0.0]], speed=1.0,
                                                         switch_radius=1.0), usvcore.Los(5.0)),
        vessel="cybership2", disturbance="none", dt=0.02, t_final=60,
    )  # fmt: skip
    assert hold.nu[-1, 0] == pytest.approx(1.0, abs=1e-6) and hold.eta[-1, 0] > 59.0


def test_sampled_control_switches_at_control_instants_and_still_follows() -> None:
    period, dt, R = 0.05, 0.01, 3.0
    ctl = usvcore.PathFollowing(
        usvcore.WaypointPath(WAYPOINTS, speed=1.0, switch_radius=R),
        usvcore.Los(5.0),
        usvcore.HeadingFilter(1.0),
    )
    res = usvcore.simulate(
        None, ctl, vessel="cybership2", disturbance="none", dt=dt, t_final=60.0,
        sampling=usvcore.SampledControl(period), environment=usvcore.Current(0.1, math.pi / 2),
    )  # fmt: skip
    leg = res.path[:, 2]
    changes = np.flatnonzero(np.diff(leg)) + 1
    assert leg[changes].tolist() == [1.0, 2.0]
    per = round(period / dt)
    for j in changes:
        # At a control instant, the first at which the rule holds (the one before: not yet).
        assert j % per == 0
        left = [
            20.0 - res.eta[k, 0] if leg[j - 1] == 0 else 20.0 - res.eta[k, 1] for k in (j - per, j)
        ]
        assert left[1] <= R < left[0]
    # It follows: within 0.1 m of the path from 35 s on, and within 2 cm of the track of the
    # same loop under continuous-time control all along (e itself jumps at the switches, which
    # come up to a period apart).
    assert np.max(np.abs(res.path[res.t >= 35.0, 0])) < 0.1
    cont = usvcore.simulate(
        None, ctl, vessel="cybership2", disturbance="none", dt=dt, t_final=60.0,
        environment=usvcore.Current(0.1, math.pi / 2),
    )  # fmt: skip
    assert np.max(np.hypot(*(res.eta[:, :2] - cont.eta[:, :2]).T)) < 0.02


def test_a_trajectory_in_time_is_refused_and_initial_state_starts_elsewhere() -> None:
    pf = usvcore.PathFollowing(
        usvcore.WaypointPath([[0, 0], [100, 0]], speed=1.0), usvcore.Los(10.0)
    )
    for trajectory, got in (("SET1", "'SET1'"), (usvcore.get_trajectory("SET2"), "a PaperSet2")):
        with pytest.raises(usvcore.ConfigurationError) as info:
            usvcore.simulate(trajectory, pf, t_final=1.0)
        assert str(info.value) == (
            "trajectory: a PathFollowing controller follows its path, not a trajectory in time "
            f"(got {got}); pass trajectory=None (the vessel starts on the path), and "
            "initial_state=[x, y, psi, u, v, r] to start elsewhere"
        )
    # Started 5 m to port of the leg (e = -5), heading along it: the records begin there.
    res = usvcore.simulate(
        None,
        pf,
        vessel="cybership2",
        disturbance="none",
        t_final=1.0,
        initial_state=[0.0, -5.0, 0.0, 1.0, 0.0, 0.0],
    )
    assert res.eta[0].tolist() == [0.0, -5.0, 0.0]
    assert res.path[0, 0] == -5.0  # e = -(x - x_k) sin(pi_p) + (y - y_k) cos(pi_p)

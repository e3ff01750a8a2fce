"""usvcore with an ocean current and wind against the independent numpy loop.

``reference_loop.simulate(..., current=, wind=)`` writes the environment again from Fossen
(2021, Secs. 10.1 and 10.3) as ``docs/beyond_the_paper.md`` ("Environment") states it:

- current: ``nu_c = R(psi)^T V_c``, ``nu_r = nu - nu_c``, and (3) in the relative velocity,
  ``nu_dot = nu_c_dot + M^-1 (tau + d + tau_wind - C(nu_r) nu_r - D(nu_r) nu_r)``, where
  ``nu_c_dot = R_dot(psi, r)^T V_c`` is the rotational term of the current's rate (the body
  frame turning under a current constant in the earth frame);
- wind: ``tau_wind = 1/2 rho_a V_rw^2 [C_X A_Fw, C_Y A_Lw, C_N A_Lw L_oa]`` of the relative
  wind, Fossen's uniform coefficients.

The comparison runs SET1 through both of its circles (yaw rate +0.25 and -0.25 rad/s, so the
rotational term is large) and every joint: recorded states, control, the observer's estimate and
the core's own record of the environment's load. Only the constant current and the steady wind
are written here (the Gauss-Markov variations are random processes of the core's seeded streams,
and the waves have their own tests in ``test_environment.py``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import usvcore

try:  # tests/ as a package
    from . import reference_loop as ref
except ImportError:  # tests/ on sys.path
    import reference_loop as ref

#: Step and horizon: SET1 up to 2 s past its last joint T3 = 10 + 4 pi (line, both circles,
#: line). RK4 at the same dt on both sides, so they agree to round-off.
DT = 4e-3
T_FINAL = ref.SET1_T3 + 2.0
VESSELS = {"paper": ref.PAPER_VESSEL, "cybership2": ref.CYBERSHIP2}
CURRENT = ref.ReferenceCurrent(0.2, direction=1.0)
WIND = ref.ReferenceWind(3.0, direction=-1.0)
#: id -> (controller, vessel, current, wind)
CASES = {
    "current-dobsmc": ("dobsmc", "paper", CURRENT, None),
    "current-pid": ("pid", "paper", CURRENT, None),
    "wind-dobsmc": ("dobsmc", "paper", None, WIND),
    "current-wind-dobsmc-cybership2": (
        "dobsmc",
        "cybership2",
        ref.ReferenceCurrent(0.25, 2.0),
        WIND,
    ),
}
_RUNS: dict[str, tuple[object, ref.ReferenceResult]] = {}


def _usv_environment(current: ref.ReferenceCurrent | None, wind: ref.ReferenceWind | None):
    sources = []
    if current is not None:
        sources.append(usvcore.Current(current.speed, direction=current.direction))
    if wind is not None:
        # usvcore.Wind's defaults are the reference's (rho_a, areas, L_oa, c_x, c_y, c_n): say so
        w = usvcore.Wind(wind.speed, direction=wind.direction)
        coeffs = (float(w.coefficients.cx), float(w.coefficients.cy), float(w.coefficients.cn))
        geometry = (w.air_density, w.frontal_area, w.lateral_area, w.length)
        assert coeffs == (wind.cx, wind.cy, wind.cn)
        assert geometry == (wind.air_density, wind.frontal_area, wind.lateral_area, wind.length)
        sources.append(w)
    return tuple(sources)


def _run(case: str) -> tuple[object, ref.ReferenceResult]:
    if case not in _RUNS:
        ctrl, vessel, current, wind = CASES[case]
        params = VESSELS[vessel]
        controller = ref.ReferenceDobSmc(vessel=params) if ctrl == "dobsmc" else ref.ReferencePid()
        rr = ref.simulate(
            "SET1", controller, t_final=T_FINAL, dt=DT, vessel=params, current=current, wind=wind
        )
        res = usvcore.simulate(
            "SET1",
            ctrl,
            vessel=vessel,
            dt=DT,
            t_final=T_FINAL,
            environment=_usv_environment(current, wind),
        )
        _RUNS[case] = (res, rr)
    return _RUNS[case]


def _close(actual, desired, atol: float, what: str) -> None:
    actual, desired = np.asarray(actual, dtype=float), np.asarray(desired, dtype=float)
    assert actual.shape == desired.shape, f"{what}: shape {actual.shape} != {desired.shape}"
    diff = float(np.max(np.abs(actual - desired)))
    np.testing.assert_allclose(
        actual, desired, rtol=0, atol=atol, err_msg=f"{what}: max |diff| = {diff:.3e}"
    )


@pytest.mark.parametrize("case", list(CASES))
def test_environment_run_matches_the_numpy_loop(case: str) -> None:
    """Every recorded step of the run with current and/or wind equals the numpy loop's.

    Tolerances: both sides take the same RK4 steps; they evaluate the same formulas in another
    order, so they differ by round-off that the stable loop carries along: measured at most
    2.9e-13 (m, rad, m/s) in eta and nu, 2.0e-10 N in tau, 6.6e-12 in the load and 4.9e-13 in
    d_hat. The tolerances (1e-9, and 1e-6 N for tau, as ``test_reference.py``'s full-horizon
    comparison) leave room for round-off; dropping the rotational term of the current's rate
    from the core's plant moves eta by 1.9e-4 (C3) to 1.5e-2 (C2) and tau by 1.6 N, flipping
    the sign of the relative wind angle fails the wind cases.
    """
    res, rr = _run(case)
    ctrl, _, current, wind = CASES[case]
    assert res.status == "ok"
    _close(res.t, rr.t, 1e-12, f"{case} t")
    assert all(res.t[0] < tj < res.t[-1] for tj in (ref.SET1_T1, ref.SET1_T2, ref.SET1_T3))
    _close(res.eta, rr.eta, 1e-9, f"{case} eta")
    _close(res.nu, rr.nu, 1e-9, f"{case} nu")
    _close(res.error, rr.error, 1e-9, f"{case} error")
    _close(res.tau, rr.tau, 1e-6, f"{case} tau")
    _close(res.environment_load, rr.environment_load, 1e-9, f"{case} environment load")
    if ctrl == "dobsmc":
        _close(res.disturbance_estimate, rr.disturbance_estimate, 1e-9, f"{case} d_hat")
    got = res.miac()
    _close([got["x"], got["y"], got["psi"]], rr.miac(), 1e-9, f"{case} MIAC")
    # The comparison is not vacuous: the environment moves the run far beyond the tolerances,
    # and, with a current, its rotational term |nu_c_dot| = r |V_c| is exercised on the circles.
    still = usvcore.simulate("SET1", ctrl, vessel=CASES[case][1], dt=DT, t_final=T_FINAL)
    assert np.abs(res.nu - still.nu).max() > 1e-5
    if current is not None:
        rate = [
            np.linalg.norm(current.body_rate(p, r))
            for p, r in zip(rr.eta[:, 2], rr.nu[:, 2], strict=True)
        ]
        assert max(rate) > 0.9 * 0.25 * current.speed


# ======================================================================================
# The reference's environment against analytic answers
# ======================================================================================
@pytest.mark.parametrize("psi", [0.0, 0.4, -2.0, math.pi / 2, 3.0])
def test_reference_current_seen_from_the_body_and_its_rate(psi: float) -> None:
    """``R(psi) nu_c`` is the earth-frame current; ``nu_c_dot`` is the derivative of ``nu_c``
    along ``psi(t) = psi + r t`` and equals ``[r v_c, -r u_c, 0]``."""
    cur = ref.ReferenceCurrent(0.3, direction=0.7)
    nu_c = cur.body(psi)
    _close(
        ref.rotation(psi) @ nu_c, [0.3 * math.cos(0.7), 0.3 * math.sin(0.7), 0.0], 1e-15, "R nu_c"
    )
    r, h = 0.6, 1e-6
    fd = (cur.body(psi + r * h) - cur.body(psi - r * h)) / (2 * h)
    _close(cur.body_rate(psi, r), fd, 1e-9, "nu_c_dot vs FD")
    _close(cur.body_rate(psi, r), [r * nu_c[1], -r * nu_c[0], 0.0], 1e-15, "nu_c_dot")


def test_reference_wind_head_and_beam() -> None:
    """At 1 m/s into a 2 m/s head wind the load is pure drag ``-1/2 rho 3^2 c_x A_Fw``; a beam
    wind on a vessel at rest pushes sideways with ``1/2 rho 2^2 c_y A_Lw`` and no yaw moment
    (``sin 2 gamma = 0``)."""
    w = ref.ReferenceWind(2.0, direction=math.pi)  # towards -x
    tau = w.load(0.0, np.array([1.0, 0.0, 0.0]))
    _close(tau, [-0.5 * 1.226 * 9.0 * 0.7 * 0.029, 0.0, 0.0], 1e-15, "head wind")
    tau = w.load(math.pi / 2, np.zeros(3))  # towards -x earth is towards +y body
    _close(tau, [0.0, 0.5 * 1.226 * 4.0 * 0.8 * 0.126, 0.0], 1e-15, "beam wind")
    # Heading pi/4: the wind [-2, 0] (earth) is [-sqrt 2, sqrt 2] in the body, so the relative
    # wind is [sqrt 2, -sqrt 2], gamma = -atan2(-sqrt 2, sqrt 2) = pi/4: C_N = c_n sin(2 gamma)
    # at its extreme
    tau = w.load(math.pi / 4, np.zeros(3))
    q = 0.5 * 1.226 * 4.0
    g = math.pi / 4
    expected = q * np.array(
        [
            -0.7 * math.cos(g) * 0.029,
            0.8 * math.sin(g) * 0.126,
            0.1 * math.sin(2 * g) * 0.126 * 1.255,
        ]
    )
    _close(tau, expected, 1e-15, "quartering wind")
    # moving with the wind: no relative wind, no load (sin(pi) leaves a 2e-16 m/s breeze)
    assert np.abs(w.load(0.0, np.array([-2.0, 0.0, 0.0]))).max() < 1e-30

"""usvcore against an independent numpy reference of the paper, and the reference itself.

1. Closed loop: ``usvcore.simulate`` matches ``reference_loop.simulate`` for SET1/SET2 with
   C3 (DOB-SMC, paper defaults) and C2 (PID) over 2 s at dt = 1e-3, and over the whole of
   SET1 and SET2 at dt = 4e-3 (every trajectory joint), also with the initial heading a whole
   turn away (heading wrap), on the CyberShip II vessel (nonlinear damping) and under force
   limits (the observer fed the applied force).
2. The reference is checked where analytic answers exist (rotation, skew symmetry, trajectory
   derivatives and joints, observer error dynamics (25), sliding dynamics (35), MIAC (44)).
3. The trajectory formulas (45)-(50) match ``usvcore.trajectory`` on a dense grid.
"""

from __future__ import annotations

import math
from types import ModuleType

import numpy as np
import pytest
from scipy.linalg import expm

try:  # tests/ as a package
    from . import reference_loop as ref
except ImportError:  # tests/ on sys.path (pytest rootdir-less "prepend" import mode)
    import reference_loop as ref

T_FINAL = 2.0
DT = 1e-3
CASES = [("SET1", "dobsmc"), ("SET1", "pid"), ("SET2", "dobsmc"), ("SET2", "pid")]
RNG_SEED = 20240521
REF_VESSELS = {"paper": ref.PAPER_VESSEL, "cybership2": ref.CYBERSHIP2}


@pytest.fixture(scope="module")
def usv() -> ModuleType:
    """The usvcore package (tests needing it are skipped if it is not installed)."""
    return pytest.importorskip("usvcore")


def _reference_controller(name: str) -> ref.ReferenceDobSmc | ref.ReferencePid:
    return ref.ReferenceDobSmc() if name == "dobsmc" else ref.ReferencePid()


_REF_CACHE: dict[tuple[str, str], ref.ReferenceResult] = {}


def _reference_run(traj: str, ctrl: str) -> ref.ReferenceResult:
    key = (traj, ctrl)
    if key not in _REF_CACHE:
        _REF_CACHE[key] = ref.simulate(traj, _reference_controller(ctrl), t_final=T_FINAL, dt=DT)
    return _REF_CACHE[key]


_USV_CACHE: dict[tuple[str, str], object] = {}


def _usv_run(usv: ModuleType, traj: str, ctrl: str):
    key = (traj, ctrl)
    if key not in _USV_CACHE:
        _USV_CACHE[key] = usv.simulate(traj, ctrl, t_final=T_FINAL)
    return _USV_CACHE[key]


def _close(actual, desired, atol: float, what: str) -> None:
    actual = np.asarray(actual, dtype=float)
    desired = np.asarray(desired, dtype=float)
    assert actual.shape == desired.shape, f"{what}: shape {actual.shape} != {desired.shape}"
    diff = float(np.max(np.abs(actual - desired))) if actual.size else 0.0
    np.testing.assert_allclose(
        actual, desired, rtol=0, atol=atol, err_msg=f"{what}: max |diff| = {diff:.3e}"
    )


# ======================================================================================
# 1. usvcore closed loop against the reference
# ======================================================================================
@pytest.mark.parametrize(("traj", "ctrl"), CASES)
def test_time_grid_and_states_match_reference(usv: ModuleType, traj: str, ctrl: str) -> None:
    res, rr = _usv_run(usv, traj, ctrl), _reference_run(traj, ctrl)
    _close(res.t, rr.t, 1e-12, f"{traj}/{ctrl} t")
    assert res.t[-1] == T_FINAL
    _close(res.eta, rr.eta, 1e-8, f"{traj}/{ctrl} eta")
    _close(res.nu, rr.nu, 1e-8, f"{traj}/{ctrl} nu")
    _close(res.error, rr.error, 1e-8, f"{traj}/{ctrl} error")


@pytest.mark.parametrize(("traj", "ctrl"), CASES)
def test_reference_signals_match(usv: ModuleType, traj: str, ctrl: str) -> None:
    res, rr = _usv_run(usv, traj, ctrl), _reference_run(traj, ctrl)
    _close(res.eta_d, rr.eta_d, 1e-12, f"{traj}/{ctrl} eta_d")
    _close(res.eta_d_dot, rr.eta_d_dot, 1e-12, f"{traj}/{ctrl} eta_d_dot")
    _close(res.disturbance, rr.disturbance, 1e-12, f"{traj}/{ctrl} disturbance")


@pytest.mark.parametrize(("traj", "ctrl"), CASES)
def test_control_force_matches_reference(usv: ModuleType, traj: str, ctrl: str) -> None:
    res, rr = _usv_run(usv, traj, ctrl), _reference_run(traj, ctrl)
    _close(res.tau, rr.tau, 1e-7, f"{traj}/{ctrl} tau")


@pytest.mark.parametrize(("traj", "ctrl"), CASES)
def test_disturbance_estimate_matches_reference(usv: ModuleType, traj: str, ctrl: str) -> None:
    res, rr = _usv_run(usv, traj, ctrl), _reference_run(traj, ctrl)
    if ctrl == "pid":
        assert res.disturbance_estimate is None
    else:
        _close(res.disturbance_estimate, rr.disturbance_estimate, 1e-8, f"{traj} d_hat")


@pytest.mark.parametrize(("traj", "ctrl"), CASES)
def test_miac_matches_reference(usv: ModuleType, traj: str, ctrl: str) -> None:
    res, rr = _usv_run(usv, traj, ctrl), _reference_run(traj, ctrl)
    got = res.miac()
    _close([got["x"], got["y"], got["psi"]], rr.miac(), 1e-9, f"{traj}/{ctrl} MIAC")


def test_paper_model_matches_reference(usv: ModuleType) -> None:
    """M (4), C (5), D (6) and d (43) of usvcore's "paper" presets equal the reference's."""
    vessel = usv.Vessel.paper()
    _close(vessel.mass_matrix(), ref.mass_matrix(), 1e-14, "M")
    rng = np.random.default_rng(RNG_SEED)
    for nu in rng.normal(size=(5, 3)):
        _close(vessel.coriolis(nu), ref.coriolis(nu), 1e-13, "C(V)")
        _close(vessel.damping(nu), ref.damping(), 1e-14, "D")
    t = np.linspace(0.0, 40.0, 401)
    _close(usv.Disturbance.paper().evaluate(t), ref.paper_disturbance(t), 1e-13, "d(t)")


def test_default_gains_are_the_papers(usv: ModuleType) -> None:
    c3 = _usv_run(usv, "SET1", "dobsmc").controller
    _close(c3.k, [10, 10, 10], 0, "K")
    _close(c3.epsilon, [100, 100, 100], 0, "epsilon")
    _close(c3.h, 0.1309 * np.eye(3), 0, "H")
    assert c3.delta == 0.1
    _close(c3.d_hat0, [0, 0, 0], 0, "d_hat0")
    c2 = _usv_run(usv, "SET1", "pid").controller
    _close(c2.kp, [100] * 3, 0, "Kp")
    _close(c2.kd, [100] * 3, 0, "Kd")
    _close(c2.ki, [20] * 3, 0, "Ki")


# ======================================================================================
# 1b. The full horizon: whole SET1 and SET2, the CyberShip II vessel, heading wrap, limits
# ======================================================================================
#: Step of the full-horizon comparison. The reference is plain numpy (about 0.5 ms a step), so a
#: whole SET2 at 1e-3 would take 30 s; at 4e-3 both sides still integrate the same RK4 steps and
#: must agree to round-off (the loop is stable there: the fastest closed-loop mode of C3,
#: eps / (Delta m33) = 540 1/s on the paper vessel, times 4e-3 is 2.2 < 2.78, RK4's limit).
FULL_DT = 4e-3
TURN = 2.0 * math.pi
#: Per-channel force limits that bite (the command exceeds them for about half of SET1).
LIMITS = (60.0, 60.0, 25.0)
#: id -> (trajectory, controller, vessel, heading offset of the initial state, force limits)
FULL_CASES = {
    "SET1-dobsmc": ("SET1", "dobsmc", "paper", 0.0, None),
    "SET1-pid": ("SET1", "pid", "paper", 0.0, None),
    "SET2-dobsmc": ("SET2", "dobsmc", "paper", 0.0, None),
    "SET2-pid": ("SET2", "pid", "paper", 0.0, None),
    # the same physical start, psi(0) a whole turn away from psi_d(0): only a wrapped heading
    # error (15), (42) gives the same run
    "SET1-dobsmc-turned": ("SET1", "dobsmc", "paper", TURN, None),
    "SET1-pid-turned": ("SET1", "pid", "paper", -TURN, None),
    # CyberShip II: nonlinear damping in the plant and in C3's model
    "SET1-dobsmc-cybership2": ("SET1", "dobsmc", "cybership2", 0.0, None),
    # force limits: the observer (19) must be driven by the force the plant received
    "SET1-dobsmc-limits": ("SET1", "dobsmc", "paper", 0.0, LIMITS),
}
_FULL: dict[str, tuple[object, ref.ReferenceResult]] = {}


def _full_run(usv: ModuleType, case: str) -> tuple[object, ref.ReferenceResult]:
    if case not in _FULL:
        traj, ctrl, vessel, turn, limits = FULL_CASES[case]
        rt = ref.TRAJECTORIES[traj]
        eta0 = rt.eta0 + np.array([0.0, 0.0, turn])
        params = REF_VESSELS[vessel]
        controller = ref.ReferenceDobSmc(vessel=params) if ctrl == "dobsmc" else ref.ReferencePid()
        rr = ref.simulate(
            traj,
            controller,
            t_final=rt.t_final,
            dt=FULL_DT,
            eta0=eta0,
            vessel=params,
            force_limit=limits,
        )
        res = usv.simulate(
            traj,
            ctrl,
            vessel=vessel,
            dt=FULL_DT,
            initial_state=np.concatenate([eta0, rt.nu0]),
            actuator=None if limits is None else usv.ForceLimits(max=list(limits)),
        )
        _FULL[case] = (res, rr)
    return _FULL[case]


@pytest.mark.parametrize("case", list(FULL_CASES))
def test_full_horizon_matches_reference(usv: ModuleType, case: str) -> None:
    """The whole run, through every trajectory joint, at every step.

    Tolerances: the two sides evaluate the same formulas in a different order (the core's
    structured products, its own sin/cos within 1 ulp), so they differ by round-off that the
    stable loop carries along: measured at most 3e-12 (m, rad, m/s) in eta and nu and 5e-9 N in
    tau, the largest under force limits. The tolerances are 300 times that (1e-9, 1e-6), and
    far below what a wrong law or plant changes.
    """
    res, rr = _full_run(usv, case)
    traj, ctrl, vessel, turn, limits = FULL_CASES[case]
    assert res.status == "ok"
    _close(res.t, rr.t, 1e-12, f"{case} t")
    assert res.t[-1] == ref.TRAJECTORIES[traj].t_final
    joints = (ref.SET1_T1, ref.SET1_T2, ref.SET1_T3) if traj == "SET1" else (ref.SET2_T1,)
    assert all(res.t[0] < tj < res.t[-1] for tj in joints)
    _close(res.eta, rr.eta, 1e-9, f"{case} eta")
    _close(res.nu, rr.nu, 1e-9, f"{case} nu")
    _close(res.error, rr.error, 1e-9, f"{case} error")
    _close(res.tau, rr.tau, 1e-6, f"{case} tau")
    if ctrl == "dobsmc":
        _close(res.disturbance_estimate, rr.disturbance_estimate, 1e-6, f"{case} d_hat")
    if limits is not None:
        _close(res.tau_command, rr.tau_command, 1e-6, f"{case} tau command")
        bites = np.any(np.abs(rr.tau_command) > np.array(limits), axis=1)
        assert 0.05 < bites.mean() < 0.95, f"{case}: the limits bite {bites.mean():.0%} of steps"
    got = res.miac()
    _close([got["x"], got["y"], got["psi"]], rr.miac(), 1e-9, f"{case} MIAC")


@pytest.mark.parametrize("case", ["SET1-dobsmc-turned", "SET1-pid-turned"])
def test_a_whole_turn_in_the_initial_heading_changes_nothing(usv: ModuleType, case: str) -> None:
    """psi(0) + 2 pi is the same vessel pointing the same way: with the heading error wrapped,
    the run is the untouched one shifted by the turn (a law without the wrap unwinds it)."""
    turned, _ = _full_run(usv, case)
    plain, _ = _full_run(usv, case.removesuffix("-turned"))
    turn = FULL_CASES[case][3]
    _close(turned.eta - [0.0, 0.0, turn], plain.eta, 1e-8, f"{case} eta - turn")
    _close(turned.tau, plain.tau, 1e-6, f"{case} tau")
    _close(turned.error, plain.error, 1e-8, f"{case} error")


# ======================================================================================
# 2. The reference against analytic answers
# ======================================================================================
def test_mass_matrix_is_table1_as_printed() -> None:
    m = ref.mass_matrix()
    expected = np.array([[25.8, 0, 0], [0, 33.8, 23.8 * 0.046 + 0.1], [0, 23.8 * 0.046, 1.86]])
    _close(m, expected, 1e-14, "M")
    assert m[1, 2] != m[2, 1]  # non-symmetric as printed (Y_rdot = -0.1, N_vdot = 0)


@pytest.mark.parametrize("psi", [0.0, 0.3, -1.2, math.pi / 2, math.pi, 2.9, -3.1, 7.0])
def test_rotation_orthogonal_and_derivative(psi: float) -> None:
    rot = ref.rotation(psi)
    _close(rot @ rot.T, np.eye(3), 1e-15, "R R^T")
    assert np.linalg.det(rot) == pytest.approx(1.0, abs=1e-15)
    r, h = 0.7, 1e-6  # psi(t) = psi + r t  ->  R_dot = dR/dpsi * r
    fd = (ref.rotation(psi + r * h) - ref.rotation(psi - r * h)) / (2 * h)
    _close(ref.rotation_dot(psi, r), fd, 1e-9, "R_dot")


def test_coriolis_skew_symmetric() -> None:
    rng = np.random.default_rng(RNG_SEED)
    for nu in rng.normal(scale=3.0, size=(20, 3)):
        c = ref.coriolis(nu)
        _close(c + c.T, np.zeros((3, 3)), 0.0, "C + C^T")
        # Property 1 with constant M: M_dot - 2C = -2C is skew-symmetric, so V^T C V = 0
        assert abs(nu @ c @ nu) < 1e-12


def test_wrap_angle_range() -> None:
    a = np.array([-3 * np.pi, -np.pi, -0.5, 0.0, np.pi, 3 * np.pi, 10.0])
    w = ref.wrap_angle(a)
    assert np.all(w > -np.pi) and np.all(w <= np.pi)
    _close(np.cos(w), np.cos(a), 1e-14, "cos(wrap)")
    _close(np.sin(w), np.sin(a), 1e-14, "sin(wrap)")
    assert ref.wrap_angle(-np.pi) == pytest.approx(np.pi)


TRAJ_JOINTS = {
    "SET1": [ref.SET1_T1, ref.SET1_T2, ref.SET1_T3],
    "SET2": [ref.SET2_T1],
}


@pytest.mark.parametrize("name", ["SET1", "SET2"])
def test_trajectory_derivatives_match_finite_differences(name: str) -> None:
    traj = ref.TRAJECTORIES[name]
    h = 1e-5
    t = np.linspace(0.0, traj.t_final, 3001)
    joints = np.array(TRAJ_JOINTS[name])
    t = t[np.min(np.abs(t[:, None] - joints[None, :]), axis=1) > 10 * h]
    p, v, a = traj.evaluate(t)
    p_plus, v_plus, _ = traj.evaluate(t + h)
    p_minus, v_minus, _ = traj.evaluate(t - h)
    _close(v, (p_plus - p_minus) / (2 * h), 1e-7, f"{name} eta_d_dot vs FD")
    _close(a, (v_plus - v_minus) / (2 * h), 1e-7, f"{name} eta_d_ddot vs FD")


@pytest.mark.parametrize("name", ["SET1", "SET2"])
def test_trajectory_continuity_at_joints(name: str) -> None:
    """eta_d is continuous at every joint, and so are x_d_dot, y_d_dot.

    psi_d_dot is not: (47) switches between 0, +0.25 and -0.25 rad/s, and (50) between
    -0.2 and +0.2 rad/s (the turning direction changes), which the test pins down.
    """
    traj = ref.TRAJECTORIES[name]
    delta = 1e-9
    psi_rate_jumps = {"SET1": [0.25, -0.5, 0.25], "SET2": [0.4]}[name]
    for tj, jump in zip(TRAJ_JOINTS[name], psi_rate_jumps, strict=True):
        p_l, v_l, _ = traj.evaluate(tj - delta)
        p_j, v_j, _ = traj.evaluate(tj)  # the boundary belongs to the left piece
        p_r, v_r, _ = traj.evaluate(tj + delta)
        _close(p_r, p_l, 1e-7, f"{name} eta_d at t={tj}")
        _close(p_j, p_l, 1e-7, f"{name} eta_d at t={tj}")
        _close(v_r[:, :2], v_l[:, :2], 1e-7, f"{name} (x, y)_d_dot at t={tj}")
        _close(v_j, v_l, 1e-7, f"{name} eta_d_dot left limit at t={tj}")
        assert v_r[0, 2] - v_l[0, 2] == pytest.approx(jump, abs=1e-12)


@pytest.mark.parametrize("name", ["SET1", "SET2"])
def test_trajectory_heading_is_tangent_and_start_matches(name: str) -> None:
    """psi_d is the direction of (x_d_dot, y_d_dot); the run starts on the path at 3 m/s."""
    traj = ref.TRAJECTORIES[name]
    t = np.linspace(0.0, traj.t_final, 2001)
    p, v, _ = traj.evaluate(t)
    heading = np.arctan2(v[:, 1], v[:, 0])
    _close(ref.wrap_angle(p[:, 2] - heading), np.zeros_like(t), 1e-12, f"{name} tangent")
    _close(np.hypot(v[:, 0], v[:, 1]), np.full_like(t, 3.0), 1e-12, f"{name} speed")
    p0, _, _ = traj.evaluate(0.0)
    _close(p0[0], traj.eta0, 1e-15, f"{name} eta_d(0) = eta(0)")
    _close(traj.nu0, [3.0, 0.0, 0.0], 0, f"{name} nu(0)")


def _paper_l() -> np.ndarray:
    return np.linalg.inv(0.1309 * np.eye(3)) @ np.linalg.inv(ref.mass_matrix())


@pytest.mark.parametrize(
    ("h", "d_hat0"),
    [
        (0.1309, (0.0, 0.0, 0.0)),
        (np.array([[0.2, 0.05, 0.0], [-0.03, 0.15, 0.02], [0.01, 0.0, 0.1]]), (1.0, -2.0, 3.0)),
    ],
)
def test_observer_error_decays_as_matrix_exponential(h, d_hat0) -> None:
    """Constant d, open-loop tau: (23)-(25) give d_tilde(t) = expm(-L t) d_tilde(0)."""
    d = np.array([15.0, 17.0, 19.0])

    def tau_fn(t: float, eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
        return np.array([20.0 + 5.0 * math.sin(t), -3.0 * math.cos(2 * t), 0.5 * math.sin(3 * t)])

    obs = ref.OpenLoopObserver(tau_fn, h=h, d_hat0=d_hat0)
    res = ref.simulate("SET2", obs, t_final=5.0, dt=1e-3, disturbance=ref.constant_disturbance(d))
    hmat = np.asarray(h) if np.ndim(h) == 2 else h * np.eye(3)
    lmat = np.linalg.inv(hmat) @ np.linalg.inv(ref.mass_matrix())  # (20)
    d_tilde0 = d - np.asarray(d_hat0)
    expected = np.array([expm(-lmat * tk) @ d_tilde0 for tk in res.t[::100]])
    _close(d - res.disturbance_estimate[::100], expected, 1e-6, "d_tilde")
    assert np.ptp(res.nu[:, 0]) > 1.0  # the vessel does move under the open-loop force


def test_observer_estimate_is_independent_of_the_control_force() -> None:
    """d_hat_dot = L (d - d_hat) whatever tau: the same d_hat(t) for SET1 and SET2."""
    a = _reference_run("SET1", "dobsmc").disturbance_estimate
    b = _reference_run("SET2", "dobsmc").disturbance_estimate
    _close(a, b, 1e-10, "d_hat(SET1) vs d_hat(SET2)")
    # and it follows the linear ODE: compare with an RK4-free check at t = 2 s
    lmat = _paper_l()
    rr = _reference_run("SET1", "dobsmc")
    # d_hat(t) = integral_0^t expm(-L (t - s)) L d(s) ds (d_hat(0) = 0); Simpson on a fine grid
    s = np.linspace(0.0, T_FINAL, 4001)
    integrand = np.array(
        [expm(-lmat * (T_FINAL - sk)) @ lmat @ ref.paper_disturbance(sk) for sk in s]
    )
    w = np.ones(s.size)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    d_hat_t = (s[1] - s[0]) / 3.0 * (w[:, None] * integrand).sum(axis=0)
    _close(rr.disturbance_estimate[-1], d_hat_t, 1e-9, "d_hat(2) vs variation of constants")


def _stage_quantities(rng: np.random.Generator):
    eta = np.array([1.0, -2.0, 0.0]) + rng.normal(size=3) * [5, 5, 3]
    nu = rng.normal(size=3) * [2.0, 1.0, 0.5]
    z = rng.normal(size=3) * 10
    t = float(rng.uniform(0, 30))
    eta_d, eta_d_dot, eta_d_ddot = (x[0] for x in ref.set1(t))
    return t, eta, nu, z, eta_d, eta_d_dot, eta_d_ddot


@pytest.mark.parametrize("vessel", ["paper", "cybership2"])
@pytest.mark.parametrize("k", [(10.0, 10.0, 10.0), (3.0, 7.0, 11.0)])
def test_control_law_gives_sliding_dynamics_35(k, vessel) -> None:
    """With (17) in the plant (3): M s_dot = -eps sat(s) - C s + M R M^-1 d_tilde (35)."""
    rng = np.random.default_rng(RNG_SEED)
    params = REF_VESSELS[vessel]
    ctrl = ref.ReferenceDobSmc(k=k, epsilon=(50.0, 50.0, 50.0), delta=0.5, vessel=params)
    m, minv, kmat = ctrl.m, ctrl.minv, np.diag(k)
    for _ in range(20):
        t, eta, nu, z, eta_d, eta_d_dot, eta_d_ddot = _stage_quantities(rng)
        tau, _, d_hat = ctrl.evaluate(t, eta, nu, z, eta_d, eta_d_dot, eta_d_ddot)
        d = ref.paper_disturbance(t)
        cmat = ref.coriolis(nu, params)
        dmat = ref.damping(params, nu)
        rot, rot_dot = ref.rotation(eta[2]), ref.rotation_dot(eta[2], nu[2])
        nu_dot = minv @ (tau + d - cmat @ nu - dmat @ nu)  # (3)
        e = ref.tracking_error(eta, eta_d)
        e_dot = rot @ nu - eta_d_dot
        s = kmat @ e + e_dot  # (15)
        s_dot = kmat @ e_dot + rot_dot @ nu + rot @ nu_dot - eta_d_ddot  # (16)
        rhs = -50.0 * ref.saturation(s, 0.5) - cmat @ s + m @ rot @ minv @ (d - d_hat)  # (35)
        _close(m @ s_dot, rhs, 1e-9, "M s_dot vs (35)")


def test_control_law_equals_printed_17_for_equal_gains() -> None:
    """For k1 = k2, R^T K R = K and the law is (17) as printed, ending - (M K - C - D) V - d_hat."""
    rng = np.random.default_rng(RNG_SEED + 1)
    ctrl = ref.ReferenceDobSmc(k=(4.0, 4.0, 9.0))
    m, minv, dmat, kmat = ctrl.m, ctrl.minv, ref.damping(), np.diag([4.0, 4.0, 9.0])
    for _ in range(20):
        t, eta, nu, z, eta_d, eta_d_dot, eta_d_ddot = _stage_quantities(rng)
        tau, _, d_hat = ctrl.evaluate(t, eta, nu, z, eta_d, eta_d_dot, eta_d_ddot)
        cmat = ref.coriolis(nu)
        rot, rot_dot = ref.rotation(eta[2]), ref.rotation_dot(eta[2], nu[2])
        e = ref.tracking_error(eta, eta_d)
        s = kmat @ e + rot @ nu - eta_d_dot
        sat = ref.saturation(s, 0.1)
        printed = (
            m
            @ np.linalg.inv(rot)
            @ (kmat @ eta_d_dot + eta_d_ddot - rot_dot @ nu - 100.0 * minv @ sat - minv @ cmat @ s)
            - (m @ kmat - cmat - dmat) @ nu
            - d_hat
        )
        _close(tau, printed, 1e-9, "tau vs printed (17)")


def test_saturation_18() -> None:
    s = np.array([-1.0, -0.1, -0.05, 0.0, 0.07, 0.1, 3.0])
    _close(ref.saturation(s, 0.1), [-1.0, -1.0, -0.5, 0.0, 0.7, 1.0, 1.0], 1e-15, "sat")


def test_time_grid_ends_exactly_at_t_final() -> None:
    steps = ref.time_steps(0.0105, 1e-3)
    assert len(steps) == 11
    assert steps[-1][1] == pytest.approx(0.0005, abs=1e-15)
    assert len(ref.time_steps(2.0, 1e-3)) == 2000
    assert len(ref.time_steps(0.3, 0.1)) == 3  # 0.3/0.1 = 2.9999999999999996
    res = ref.simulate("SET1", ref.ReferencePid(), t_final=0.0105, dt=1e-3)
    assert res.t.shape == (12,) and res.t[-1] == 0.0105
    _close(np.diff(res.t)[:-1], np.full(10, 1e-3), 1e-15, "dt")


def test_rk4_is_fourth_order() -> None:
    """Halving dt divides the end-point error by about 16 (smooth closed loop, t <= T1).

    Steps stay well inside RK4's stability region: the DOB-SMC boundary layer alone has
    rates up to eps / (Delta m33) ~ 540 1/s, so the PID loop (rates ~ 50 1/s) is used.
    """
    runs = [
        ref.simulate("SET1", ref.ReferencePid(), t_final=0.2, dt=dt) for dt in (4e-3, 2e-3, 1e-3)
    ]
    x = [np.concatenate([r.eta[-1], r.nu[-1], r.tau[-1] / 100]) for r in runs]
    e1, e2 = np.max(np.abs(x[0] - x[2])), np.max(np.abs(x[1] - x[2]))
    # (e(h) - e(h/4)) / (e(h/2) - e(h/4)) = (1 - 1/256) / (1/16 - 1/256) = 17 for order 4
    assert 14.0 < e1 / e2 < 21.0


def test_miac_44_trapezoid() -> None:
    t = np.linspace(0.0, 2.0, 11)
    err = np.stack([t - 1.0, 2.0 * np.ones_like(t), -3.0 * t], axis=1)
    # |t - 1| on [0, 2] has mean 1/2 (exact: the kink is a grid node); |2| -> 2; |-3t| -> 3
    _close(ref.miac(t, err), [0.5, 2.0, 3.0], 1e-14, "MIAC")


# ======================================================================================
# 3. Trajectory formulas against usvcore.trajectory
# ======================================================================================
@pytest.mark.parametrize("name", ["SET1", "SET2"])
def test_trajectory_matches_usvcore(usv: ModuleType, name: str) -> None:
    mine = ref.TRAJECTORIES[name]
    theirs = usv.trajectory.set1() if name == "SET1" else usv.trajectory.set2()
    assert theirs.t_final == pytest.approx(mine.t_final, abs=1e-12)
    _close(theirs.eta0, mine.eta0, 1e-15, f"{name} eta0")
    _close(theirs.nu0, mine.nu0, 1e-15, f"{name} nu0")
    t = np.linspace(0.0, mine.t_final, 20001)
    joints = np.array(TRAJ_JOINTS[name])
    t = np.sort(np.concatenate([t, joints, np.nextafter(joints, np.inf)]))
    for got, want, what in zip(
        theirs.evaluate(t), mine.evaluate(t), ("eta_d", "eta_d_dot", "eta_d_ddot"), strict=True
    ):
        _close(got, want, 1e-12, f"{name} {what}")
    assert usv.trajectory.get_trajectory(name).name == name

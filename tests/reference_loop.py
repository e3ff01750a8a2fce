"""Independent pure-numpy reference of the paper's closed loop.

This module re-implements, directly from the equations of "Disturbance-Observer-Based
Sliding Mode Control Design for Nonlinear Unmanned Surface Vessel With Uncertainties"
(IEEE Access), the USV model, the paper's two desired trajectories, the disturbance (43),
the DOB-SMC controller C3 ((15)-(21)), the PID controller C2 (42), a classic RK4 closed
loop and the MIAC index (44); also the CyberShip II vessel with its nonlinear damping
(``/work/shared/paper/cybership2.md``, :data:`CYBERSHIP2`) and per-channel force limits, with
the observer (19) driven by the force the plant actually received; and a constant ocean
current and a steady wind (Fossen 2021, *Handbook of Marine Craft Hydrodynamics and Motion
Control*, 2nd ed., Secs. 10.1 and 10.3; the model as ``docs/beyond_the_paper.md``,
"Environment", states it), :class:`ReferenceCurrent` and :class:`ReferenceWind`. It
deliberately shares no code with ``usvcore``: the tests in ``test_reference.py`` and
``test_reference_environment.py`` compare the two.

Equation numbers in comments refer to the paper (``/work/shared/paper/dob_smc_usv.md``).
The loop is written plainly (one Python ``for`` loop over steps, the reference evaluated once
for all stage times, the recorded outputs taken from the first RK4 stage); a full SET1 or SET2
run takes a few seconds at ``dt = 4e-3``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
#: ``(eta_d, eta_d_dot, eta_d_ddot)``, each of shape ``(n, 3)``.
TrajectoryFn = Callable[[ArrayLike], tuple[FloatArray, FloatArray, FloatArray]]
#: ``d(t)`` for a scalar ``t``, shape ``(3,)``.
DisturbanceFn = Callable[[float], FloatArray]


# --------------------------------------------------------------------------------------
# Vessel model, (1)-(6)
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class VesselParams:
    """Rigid-body and hydrodynamic coefficients of (4)-(6), with the nonlinear damping terms.

    The defaults are Table 1 of the paper *as printed* (``Y_rdot = N_rdot = -0.1``,
    ``N_vdot = 0``), which makes the inertia matrix (4) non-symmetric, and no nonlinear
    damping. :data:`CYBERSHIP2` is the published nonlinear model.
    """

    m: float = 23.8
    izz: float = 1.76
    xg: float = 0.046
    x_u: float = -0.72253
    y_v: float = -0.88965
    y_r: float = -7.25
    n_v: float = 0.0313
    n_r: float = -1.9
    x_udot: float = -2.0
    y_vdot: float = -10.0
    y_rdot: float = -0.1
    n_vdot: float = 0.0
    n_rdot: float = -0.1
    # nonlinear damping (cybership2.md), zero in the paper's (6)
    x_absu_u: float = 0.0
    x_uuu: float = 0.0
    y_absv_v: float = 0.0
    y_absr_v: float = 0.0
    y_absv_r: float = 0.0
    y_absr_r: float = 0.0
    n_absv_v: float = 0.0
    n_absr_v: float = 0.0
    n_absv_r: float = 0.0
    n_absr_r: float = 0.0
    #: The reading of C(V) in (5): "printed" (``a = m22 v + m23 r``) or "symmetric"
    #: (``a = m22 v + (m23 + m32)/2 r``, the symmetric part of M as in Skjetne's model).
    coriolis: str = "printed"


PAPER_VESSEL = VesselParams()

#: CyberShip II (Skjetne, Smogeli, Fossen 2004, Tables 1, 2, 4), typed in from cybership2.md.
CYBERSHIP2 = VesselParams(
    m=23.8,
    izz=1.76,
    xg=0.046,
    x_udot=-2.0,
    y_vdot=-10.0,
    y_rdot=0.0,
    n_vdot=0.0,
    n_rdot=-1.0,
    x_u=-0.72253,
    x_absu_u=-1.32742,
    x_uuu=-5.86643,
    y_v=-0.88965,
    y_absv_v=-36.47287,
    y_absr_v=-0.805,
    y_r=-7.250,
    y_absv_r=-0.845,
    y_absr_r=-3.450,
    n_v=0.03130,
    n_absv_v=3.95645,
    n_absr_v=0.130,
    n_r=-1.900,
    n_absv_r=0.080,
    n_absr_r=-0.750,
)


def mass_matrix(p: VesselParams = PAPER_VESSEL) -> FloatArray:
    """Inertia matrix ``M`` of (4).

    Parameters
    ----------
    p : VesselParams
        Vessel coefficients.

    Returns
    -------
    ndarray, shape (3, 3)
        ``[[m - X_udot, 0, 0], [0, m - Y_vdot, m xG - Y_rdot], [0, m xG - N_vdot, Izz - N_rdot]]``.
    """
    return np.array(
        [
            [p.m - p.x_udot, 0.0, 0.0],
            [0.0, p.m - p.y_vdot, p.m * p.xg - p.y_rdot],
            [0.0, p.m * p.xg - p.n_vdot, p.izz - p.n_rdot],
        ]
    )


def coriolis(
    nu: ArrayLike, p: VesselParams = PAPER_VESSEL, mass: FloatArray | None = None
) -> FloatArray:
    """Coriolis-centripetal matrix ``C(V)`` of (5).

    Parameters
    ----------
    nu : array_like, shape (3,)
        Body velocity ``V = [u, v, r]``.
    p : VesselParams
        Vessel coefficients; ``m11``, ``m22``, ``m23`` are entries of ``M`` (4). With
        ``p.coriolis == "symmetric"``, ``(m23 + m32)/2`` stands in the place of ``m23``.
    mass : ndarray, optional
        ``mass_matrix(p)``, if already computed.

    Returns
    -------
    ndarray, shape (3, 3)
        Skew-symmetric ``C(V)``.
    """
    u, v, r = np.asarray(nu, dtype=float)
    mm = mass_matrix(p) if mass is None else mass
    m11, m22, m23 = mm[0, 0], mm[1, 1], mm[1, 2]
    if p.coriolis == "symmetric":
        m23 = 0.5 * (mm[1, 2] + mm[2, 1])
    elif p.coriolis != "printed":
        raise ValueError(f"coriolis: {p.coriolis!r}")
    a = m22 * v + m23 * r
    b = m11 * u
    return np.array([[0.0, 0.0, -a], [0.0, 0.0, b], [a, -b, 0.0]])


def damping(p: VesselParams = PAPER_VESSEL, nu: ArrayLike | None = None) -> FloatArray:
    """Damping matrix ``D(V)``: (6) plus the nonlinear terms of cybership2.md.

    Parameters
    ----------
    p : VesselParams
        Vessel coefficients.
    nu : array_like, shape (3,), optional
        Body velocity ``V = [u, v, r]``; needed when ``p`` has nonlinear terms.

    Returns
    -------
    ndarray, shape (3, 3)
        ``d11 = -X_u - X_|u|u |u| - X_uuu u^2``,
        ``d22 = -Y_v - Y_|v|v |v| - Y_|r|v |r|``, ``d23 = -Y_r - Y_|v|r |v| - Y_|r|r |r|``,
        ``d32 = -N_v - N_|v|v |v| - N_|r|v |r|``, ``d33 = -N_r - N_|v|r |v| - N_|r|r |r|``;
        for the paper's linear model ``-[[X_u, 0, 0], [0, Y_v, Y_r], [0, N_v, N_r]]`` (6).
    """
    if nu is None:
        u = v = r = 0.0
        nonlinear = (p.x_absu_u, p.x_uuu, p.y_absv_v, p.y_absr_v, p.y_absv_r, p.y_absr_r)
        nonlinear += (p.n_absv_v, p.n_absr_v, p.n_absv_r, p.n_absr_r)
        if any(c != 0.0 for c in nonlinear):
            raise ValueError("damping: this vessel has nonlinear damping, D depends on nu")
    else:
        u, v, r = (float(x) for x in np.asarray(nu, dtype=float))
    au, av, ar = abs(u), abs(v), abs(r)
    d11 = -p.x_u - p.x_absu_u * au - p.x_uuu * u * u
    d22 = -p.y_v - p.y_absv_v * av - p.y_absr_v * ar
    d23 = -p.y_r - p.y_absv_r * av - p.y_absr_r * ar
    d32 = -p.n_v - p.n_absv_v * av - p.n_absr_v * ar
    d33 = -p.n_r - p.n_absv_r * av - p.n_absr_r * ar
    return np.array([[d11, 0.0, 0.0], [0.0, d22, d23], [0.0, d32, d33]])


def rotation(psi: float) -> FloatArray:
    """Rotation ``R(psi)`` of (2), body frame to earth frame.

    Parameters
    ----------
    psi : float
        Heading (rad).

    Returns
    -------
    ndarray, shape (3, 3)
    """
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_dot(psi: float, r: float) -> FloatArray:
    """Time derivative ``R_dot = dR/dpsi * psi_dot`` with ``psi_dot = r`` by (1)-(2).

    Parameters
    ----------
    psi : float
        Heading (rad).
    r : float
        Yaw rate (rad/s); the third row of (1) gives ``psi_dot = r``.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    c, s = math.cos(psi), math.sin(psi)
    return r * np.array([[-s, -c, 0.0], [c, -s, 0.0], [0.0, 0.0, 0.0]])


def wrap_angle(a: ArrayLike) -> FloatArray | float:
    """Wrap an angle to ``(-pi, pi]``.

    Parameters
    ----------
    a : array_like or float
        Angle(s) in rad.

    Returns
    -------
    ndarray or float
        ``pi - mod(pi - a, 2 pi)``, which lies in ``(-pi, pi]``.
    """
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2.0 * np.pi)


def tracking_error(eta: ArrayLike, eta_d: ArrayLike) -> FloatArray:
    """Error ``e = eta - eta_d`` of (15) with the heading component wrapped to ``(-pi, pi]``."""
    e = np.asarray(eta, dtype=float) - np.asarray(eta_d, dtype=float)
    e[..., 2] = wrap_angle(e[..., 2])
    return e


# --------------------------------------------------------------------------------------
# Disturbance (43)
# --------------------------------------------------------------------------------------
def paper_disturbance(t: ArrayLike) -> FloatArray:
    """Modelling-uncertainty and external disturbance ``d(t)`` of (43), body frame.

    Parameters
    ----------
    t : float or array_like
        Time(s) (s).

    Returns
    -------
    ndarray, shape (3,) for scalar ``t`` or (n, 3)
    """
    tt = np.asarray(t, dtype=float)
    pi = np.pi
    d = np.stack(
        [
            15.0 + 0.2 * np.sin(0.1 * pi * tt - pi / 3) + 0.3 * np.cos(0.3 * pi * tt + pi / 4),
            17.0 + 0.3 * np.sin(0.2 * pi * tt + pi / 4) + 0.4 * np.cos(0.1 * pi * tt - pi / 6),
            19.0 + 0.5 * np.sin(0.3 * pi * tt + pi / 6) + 0.15 * np.cos(0.2 * pi * tt - pi / 3),
        ],
        axis=-1,
    )
    return d


def constant_disturbance(d: ArrayLike) -> DisturbanceFn:
    """Return ``t -> d`` for a constant disturbance vector ``d`` (shape (3,))."""
    dv = np.asarray(d, dtype=float).copy()

    def fn(t: float) -> FloatArray:
        return dv.copy()

    return fn


# --------------------------------------------------------------------------------------
# Desired trajectories SET1 (45)-(47) and SET2 (48)-(50)
# --------------------------------------------------------------------------------------
SET1_T1 = 10.0
SET1_T2 = 10.0 + 2.0 * np.pi
SET1_T3 = 10.0 + 4.0 * np.pi
SET1_T4 = 20.0 + 4.0 * np.pi
SET1_ETA0 = np.array([30.0, 0.0, np.pi / 2])
SET1_NU0 = np.array([3.0, 0.0, 0.0])

SET2_T1 = 10.0 * np.pi
SET2_T2 = 20.0 * np.pi
SET2_ETA0 = np.array([0.0, 0.0, 0.0])
SET2_NU0 = np.array([3.0, 0.0, 0.0])


def set1(t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """SET1 desired trajectory (45)-(47) with analytic first and second derivatives.

    Pieces: ``t <= T1``, ``T1 < t <= T2``, ``T2 < t <= T3``, ``T3 < t`` (the last piece
    is used beyond ``T4``). ``T1 = 10``, ``T2 = 10 + 2 pi``, ``T3 = 10 + 4 pi``,
    ``T4 = 20 + 4 pi``.

    Parameters
    ----------
    t : float or array_like
        Time(s).

    Returns
    -------
    eta_d, eta_d_dot, eta_d_ddot : ndarray, each shape (n, 3)
    """
    tt = np.atleast_1d(np.asarray(t, dtype=float))
    n = tt.shape[0]
    p = np.zeros((n, 3))
    v = np.zeros((n, 3))
    a = np.zeros((n, 3))
    w = 0.25  # angular rate of both circles

    # piece 1: straight line north along x = 30
    k = tt <= SET1_T1
    p[k, 0] = 30.0  # (45)
    p[k, 1] = 3.0 * tt[k]  # (46)
    v[k, 1] = 3.0
    p[k, 2] = np.pi / 2  # (47)

    # piece 2: counter-clockwise circle about (18, 30)
    k = (tt > SET1_T1) & (tt <= SET1_T2)
    tau = tt[k] - SET1_T1
    c, s = np.cos(w * tau), np.sin(w * tau)
    p[k, 0] = 18.0 + 12.0 * c  # (45)
    v[k, 0] = -12.0 * w * s
    a[k, 0] = -12.0 * w * w * c
    p[k, 1] = 30.0 + 12.0 * s  # (46)
    v[k, 1] = 12.0 * w * c
    a[k, 1] = -12.0 * w * w * s
    p[k, 2] = np.pi / 2 + w * tau  # (47)
    v[k, 2] = w

    # piece 3: clockwise circle about (18, 54)
    k = (tt > SET1_T2) & (tt <= SET1_T3)
    tau = tt[k] - SET1_T2
    c, s = np.cos(w * tau), np.sin(w * tau)
    p[k, 0] = 18.0 - 12.0 * s  # (45)
    v[k, 0] = -12.0 * w * c
    a[k, 0] = 12.0 * w * w * s
    p[k, 1] = 54.0 - 12.0 * c  # (46)
    v[k, 1] = 12.0 * w * s
    a[k, 1] = 12.0 * w * w * c
    p[k, 2] = np.pi - w * tau  # (47)
    v[k, 2] = -w

    # piece 4: straight line north along x = 6
    k = tt > SET1_T3
    p[k, 0] = 6.0  # (45)
    p[k, 1] = 54.0 + 3.0 * (tt[k] - SET1_T3)  # (46)
    v[k, 1] = 3.0
    p[k, 2] = np.pi / 2  # (47)
    return p, v, a


def set2(t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """SET2 desired trajectory (48)-(50) with analytic first and second derivatives.

    Pieces: ``t <= T1`` and ``T1 < t`` (used beyond ``T2``), ``T1 = 10 pi``, ``T2 = 20 pi``.

    Parameters
    ----------
    t : float or array_like
        Time(s).

    Returns
    -------
    eta_d, eta_d_dot, eta_d_ddot : ndarray, each shape (n, 3)
    """
    tt = np.atleast_1d(np.asarray(t, dtype=float))
    n = tt.shape[0]
    p = np.zeros((n, 3))
    v = np.zeros((n, 3))
    a = np.zeros((n, 3))
    w = 0.2

    # piece 1: clockwise circle about (0, -15)
    k = tt <= SET2_T1
    c, s = np.cos(w * tt[k]), np.sin(w * tt[k])
    p[k, 0] = 15.0 * s  # (48)
    v[k, 0] = 15.0 * w * c
    a[k, 0] = -15.0 * w * w * s
    p[k, 1] = -15.0 + 15.0 * c  # (49)
    v[k, 1] = -15.0 * w * s
    a[k, 1] = -15.0 * w * w * c
    p[k, 2] = -w * tt[k]  # (50)
    v[k, 2] = -w

    # piece 2: counter-clockwise circle about (0, 15)
    k = tt > SET2_T1
    tau = tt[k] - SET2_T1
    c, s = np.cos(w * tau), np.sin(w * tau)
    p[k, 0] = 15.0 * s  # (48)
    v[k, 0] = 15.0 * w * c
    a[k, 0] = -15.0 * w * w * s
    p[k, 1] = 15.0 - 15.0 * c  # (49)
    v[k, 1] = 15.0 * w * s
    a[k, 1] = 15.0 * w * w * c
    p[k, 2] = w * tau - 2.0 * np.pi  # (50)
    v[k, 2] = w
    return p, v, a


@dataclass(frozen=True)
class ReferenceTrajectory:
    """A desired trajectory with its initial vessel state and nominal duration."""

    name: str
    fn: TrajectoryFn
    t_final: float
    eta0: FloatArray
    nu0: FloatArray

    def evaluate(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Evaluate ``(eta_d, eta_d_dot, eta_d_ddot)``, each ``(n, 3)``."""
        return self.fn(t)


TRAJECTORIES: dict[str, ReferenceTrajectory] = {
    "SET1": ReferenceTrajectory("SET1", set1, SET1_T4, SET1_ETA0, SET1_NU0),
    "SET2": ReferenceTrajectory("SET2", set2, SET2_T2, SET2_ETA0, SET2_NU0),
}


# --------------------------------------------------------------------------------------
# Environment: a constant ocean current and a steady wind (Fossen 2021, Ch. 10)
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ReferenceCurrent:
    """A constant, irrotational, uniform current (Fossen 2021, Sec. 10.3).

    The current moves at ``speed`` towards ``direction`` (rad from the earth x axis), so its
    earth-frame velocity is ``V_c = speed [cos beta_c, sin beta_c, 0]``. The plant is written in
    the relative velocity ``nu_r = nu - nu_c`` (Fossen's 3-DOF model with current, as
    ``docs/beyond_the_paper.md``, "Environment", states it):

    ``M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r = tau + d + tau_wind``, with ``nu`` the velocity
    over ground, ``eta_dot = R(psi) nu`` (1) unchanged.

    Parameters
    ----------
    speed : float
        ``V_c`` (m/s).
    direction : float
        ``beta_c`` (rad), the direction the current flows towards.
    """

    speed: float
    direction: float = 0.0

    def earth(self) -> FloatArray:
        """``V_c`` in the earth frame, shape (3,) (no rotation: irrotational)."""
        return self.speed * np.array([math.cos(self.direction), math.sin(self.direction), 0.0])

    def body(self, psi: float) -> FloatArray:
        """``nu_c = R(psi)^T V_c``: the current seen from the body frame, by (2)."""
        return rotation(psi).T @ self.earth()

    def body_rate(self, psi: float, r: float) -> FloatArray:
        """``nu_c_dot = d/dt (R(psi)^T V_c) = R_dot^T V_c`` with ``psi_dot = r`` (1).

        ``V_c`` is constant in the earth frame; the body frame turns under it, which is the
        whole of ``nu_c_dot``: its rotational term.
        """
        return rotation_dot(psi, r).T @ self.earth()


@dataclass(frozen=True)
class ReferenceWind:
    """A steady wind on the hull above water, with Fossen's uniform-flow coefficients
    (Fossen 2021, Sec. 10.1).

    Wind of speed ``V_w`` blowing towards ``beta_w`` (earth frame), velocity ``V_w [cos beta_w,
    sin beta_w, 0]``; seen from the hull moving at ``nu`` over ground the relative wind is
    ``[u_rw, v_rw] = [u, v] - (R(psi)^T V_w)[0:2]``, of speed ``V_rw`` and angle
    ``gamma_rw = -atan2(v_rw, u_rw)`` (0 when the wind comes from ahead). The load is

    ``tau_wind = 1/2 rho_a V_rw^2 [C_X(g) A_Fw, C_Y(g) A_Lw, C_N(g) A_Lw L_oa]``,
    ``C_X = -c_x cos g``, ``C_Y = c_y sin g``, ``C_N = c_n sin 2g``.

    The defaults are ``usvcore.Wind``'s documented CyberShip-scale geometry (``docs/
    beyond_the_paper.md``, "Wind").
    """

    speed: float
    direction: float = 0.0
    air_density: float = 1.226
    frontal_area: float = 0.029
    lateral_area: float = 0.126
    length: float = 1.255
    cx: float = 0.7
    cy: float = 0.8
    cn: float = 0.1

    def load(self, psi: float, nu: FloatArray) -> FloatArray:
        """``tau_wind`` at heading ``psi`` and velocity over ground ``nu``, shape (3,)."""
        wind_earth = self.speed * np.array(
            [math.cos(self.direction), math.sin(self.direction), 0.0]
        )
        wind_body = rotation(psi).T @ wind_earth
        u_rw, v_rw = nu[0] - wind_body[0], nu[1] - wind_body[1]
        v2 = u_rw * u_rw + v_rw * v_rw
        if v2 == 0.0:
            return np.zeros(3)
        g = -math.atan2(v_rw, u_rw)
        q = 0.5 * self.air_density * v2
        return q * np.array(
            [
                -self.cx * math.cos(g) * self.frontal_area,
                self.cy * math.sin(g) * self.lateral_area,
                self.cn * math.sin(2.0 * g) * self.lateral_area * self.length,
            ]
        )


# --------------------------------------------------------------------------------------
# Controllers
# --------------------------------------------------------------------------------------
def saturation(s: ArrayLike, delta: float) -> FloatArray:
    """Boundary-layer saturation (18), element-wise ``clip(s_i / Delta, -1, 1)``."""
    return np.clip(np.asarray(s, dtype=float) / delta, -1.0, 1.0)


def observer_z_dot(
    lmat: FloatArray, cv: FloatArray, dv: FloatArray, tau: FloatArray, d_hat: FloatArray
) -> FloatArray:
    """Observer state derivative (19): ``Z_dot = L (C V + D V - tau) - L d_hat``."""
    return lmat @ (cv + dv - tau) - lmat @ d_hat


@dataclass
class ReferenceDobSmc:
    """Controller C3: sliding mode control (15)-(18) with disturbance observer (19)-(21).

    Parameters
    ----------
    k : array_like, shape (3,)
        Diagonal of ``K`` in (15).
    epsilon : array_like, shape (3,)
        Diagonal of ``epsilon`` in (17).
    h : float or array_like
        Observer matrix ``H`` of (20)-(21): a scalar means ``h I``, a 3-vector a diagonal,
        a 3x3 array is used as is.
    delta : float
        Boundary-layer width ``Delta`` of (18).
    d_hat0 : array_like, shape (3,)
        Initial disturbance estimate; ``Z(0) = d_hat0 - H^-1 V(0)``.
    vessel : VesselParams
        Model used by the controller (the nominal model).
    """

    k: ArrayLike = (10.0, 10.0, 10.0)
    epsilon: ArrayLike = (100.0, 100.0, 100.0)
    h: ArrayLike = 0.1309
    delta: float = 0.1
    d_hat0: ArrayLike = (0.0, 0.0, 0.0)
    vessel: VesselParams = field(default_factory=VesselParams)

    n_aux = 3
    has_observer = True

    def __post_init__(self) -> None:
        self.kmat = np.diag(np.asarray(self.k, dtype=float))
        self.epsmat = np.diag(np.asarray(self.epsilon, dtype=float))
        h = np.asarray(self.h, dtype=float)
        if h.ndim == 0:
            h = float(h) * np.eye(3)
        elif h.ndim == 1:
            h = np.diag(h)
        self.hmat = h
        self.m = mass_matrix(self.vessel)
        self.minv = np.linalg.inv(self.m)
        self.hinv = np.linalg.inv(self.hmat)
        self.lmat = self.hinv @ self.minv  # (20) L = H^-1 M^-1

    def initial_aux(self, eta0: FloatArray, nu0: FloatArray) -> FloatArray:
        """Observer initial state ``Z(0) = d_hat(0) - P(0) = d_hat0 - H^-1 V(0)``, by (19), (21)."""
        return np.asarray(self.d_hat0, dtype=float) - self.hinv @ nu0

    def disturbance_estimate(self, nu: FloatArray, z: FloatArray) -> FloatArray:
        """``d_hat = Z + P`` with ``P = H^-1 V``, (19) and (21)."""
        return z + self.hinv @ nu

    def evaluate(
        self,
        t: float,
        eta: FloatArray,
        nu: FloatArray,
        z: FloatArray,
        eta_d: FloatArray,
        eta_d_dot: FloatArray,
        eta_d_ddot: FloatArray,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Control force and observer derivative at one instant.

        Returns
        -------
        tau : ndarray, shape (3,)
            Control law (17), in the form that is exact for any diagonal ``K``:
            ``tau = M R^T (K eta_d_dot + eta_d_ddot - R_dot V - eps M^-1 sat(s) - M^-1 C s)
            - M R^T K R V + (C + D) V - d_hat``.
        z_dot : ndarray, shape (3,)
            Observer derivative (19).
        d_hat : ndarray, shape (3,)
            Disturbance estimate (19).
        """
        psi, r = eta[2], nu[2]
        rot = rotation(psi)
        rot_dot = rotation_dot(psi, r)
        cmat = coriolis(nu, self.vessel, self.m)
        dmat = damping(self.vessel, nu)
        e = tracking_error(eta, eta_d)  # e = eta - eta_d, psi wrapped
        e_dot = rot @ nu - eta_d_dot  # (1): eta_dot = R V
        s = self.kmat @ e + e_dot  # (15)
        d_hat = self.disturbance_estimate(nu, z)  # (19), (21)
        inner = (
            self.kmat @ eta_d_dot
            + eta_d_ddot
            - rot_dot @ nu
            - self.epsmat @ (self.minv @ saturation(s, self.delta))  # (18)
            - self.minv @ (cmat @ s)
        )
        # (17); R^-1 = R^T. "-(M K - C - D) V" of (17) is "-M R^T K R V + (C + D) V"
        # when R^T K R = K (equal surge/sway gains); the latter is exact for any diagonal K.
        tau = (
            self.m @ (rot.T @ inner)
            - self.m @ (rot.T @ (self.kmat @ (rot @ nu)))
            + (cmat + dmat) @ nu
            - d_hat
        )
        z_dot = observer_z_dot(self.lmat, cmat @ nu, dmat @ nu, tau, d_hat)  # (19)
        return tau, z_dot, d_hat

    def observer_z_dot(self, nu: FloatArray, z: FloatArray, applied: FloatArray) -> FloatArray:
        """(19) driven by the force the plant actually received (actuator limits)."""
        cmat = coriolis(nu, self.vessel, self.m)
        d_hat = self.disturbance_estimate(nu, z)
        return observer_z_dot(self.lmat, cmat @ nu, damping(self.vessel, nu) @ nu, applied, d_hat)


@dataclass
class ReferencePid:
    """Controller C2, the PID law (42).

    ``tau = R^T (Kp (eta_d - eta) + Kd (eta_d_dot - R V) + Ki xi)``, ``xi_dot = eta_d - eta``
    (heading difference wrapped to ``(-pi, pi]``), ``xi(0) = xi0`` (zero by default).

    Parameters
    ----------
    kp, kd, ki : array_like, shape (3,)
        Diagonals of ``K_p``, ``K_d``, ``K_i``.
    integral_frame : str
        ``"earth"`` (as above) or ``"body"``: ``xi_dot = R^T (eta_d - eta)`` and
        ``tau = R^T (Kp e + Kd e_dot) + Ki xi``.
    derivative : str
        ``"error"`` (``Kd (eta_d_dot - R V)``) or ``"measurement"`` (``-Kd R V``).
    xi0 : array_like, shape (3,)
        Initial integral.
    """

    kp: ArrayLike = (100.0, 100.0, 100.0)
    kd: ArrayLike = (100.0, 100.0, 100.0)
    ki: ArrayLike = (20.0, 20.0, 20.0)
    integral_frame: str = "earth"
    derivative: str = "error"
    xi0: ArrayLike = (0.0, 0.0, 0.0)

    n_aux = 3
    has_observer = False

    def __post_init__(self) -> None:
        self.kpm = np.diag(np.asarray(self.kp, dtype=float))
        self.kdm = np.diag(np.asarray(self.kd, dtype=float))
        self.kim = np.diag(np.asarray(self.ki, dtype=float))

    def initial_aux(self, eta0: FloatArray, nu0: FloatArray) -> FloatArray:
        """Integral state ``xi(0) = xi0``."""
        return np.array(self.xi0, dtype=float)

    def evaluate(
        self,
        t: float,
        eta: FloatArray,
        nu: FloatArray,
        xi: FloatArray,
        eta_d: FloatArray,
        eta_d_dot: FloatArray,
        eta_d_ddot: FloatArray,
    ) -> tuple[FloatArray, FloatArray, None]:
        """Control force (42) and integral-state derivative; no disturbance estimate."""
        rot = rotation(eta[2])
        err = tracking_error(eta_d, eta)  # eta_d - eta, psi wrapped
        eta_dot = rot @ nu  # (1)
        err_dot = eta_d_dot - eta_dot if self.derivative == "error" else -eta_dot
        if self.integral_frame == "earth":
            tau = rot.T @ (self.kpm @ err + self.kdm @ err_dot + self.kim @ xi)
            return tau, err, None
        tau = rot.T @ (self.kpm @ err + self.kdm @ err_dot) + self.kim @ xi
        return tau, rot.T @ err, None


@dataclass
class OpenLoopObserver:
    """Observer (19)-(21) run alongside an open-loop force ``tau(t, eta, nu)``.

    Used to check the observer alone: for a constant ``d``, (23)-(25) give
    ``d_tilde(t) = expm(-L t) d_tilde(0)`` whatever ``tau`` is.
    """

    tau_fn: Callable[[float, FloatArray, FloatArray], FloatArray]
    h: ArrayLike = 0.1309
    d_hat0: ArrayLike = (0.0, 0.0, 0.0)
    vessel: VesselParams = field(default_factory=VesselParams)

    n_aux = 3
    has_observer = True

    def __post_init__(self) -> None:
        self._smc = ReferenceDobSmc(h=self.h, d_hat0=self.d_hat0, vessel=self.vessel)
        self.lmat = self._smc.lmat

    def initial_aux(self, eta0: FloatArray, nu0: FloatArray) -> FloatArray:
        """``Z(0) = d_hat0 - H^-1 V(0)``."""
        return self._smc.initial_aux(eta0, nu0)

    def evaluate(
        self,
        t: float,
        eta: FloatArray,
        nu: FloatArray,
        z: FloatArray,
        eta_d: FloatArray,
        eta_d_dot: FloatArray,
        eta_d_ddot: FloatArray,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Open-loop ``tau`` and observer derivative (19)."""
        tau = np.asarray(self.tau_fn(t, eta, nu), dtype=float)
        cmat = coriolis(nu, self.vessel)
        d_hat = self._smc.disturbance_estimate(nu, z)
        z_dot = observer_z_dot(self.lmat, cmat @ nu, damping(self.vessel, nu) @ nu, tau, d_hat)
        return tau, z_dot, d_hat


Controller = ReferenceDobSmc | ReferencePid | OpenLoopObserver


# --------------------------------------------------------------------------------------
# Closed loop
# --------------------------------------------------------------------------------------
@dataclass
class ReferenceResult:
    """Recorded closed-loop run; every array has one row per recorded time."""

    t: FloatArray
    eta: FloatArray
    nu: FloatArray
    eta_d: FloatArray
    eta_d_dot: FloatArray
    error: FloatArray
    tau: FloatArray
    disturbance: FloatArray
    disturbance_estimate: FloatArray | None
    tau_command: FloatArray | None = None
    #: With a current or wind: their load relative to the still-water plant,
    #: ``tau_wind + (C(nu) + D(nu)) nu - (C(nu_r) + D(nu_r)) nu_r + M nu_c_dot``.
    environment_load: FloatArray | None = None

    def miac(self) -> FloatArray:
        """MIAC (44) of ``x_e``, ``y_e``, ``psi_e``, shape (3,)."""
        return miac(self.t, self.error)


def time_steps(t_final: float, dt: float) -> list[tuple[float, float]]:
    """Step list ``(t_start, h)``: ``floor(t_final/dt + 1e-9)`` steps of ``dt``, then one
    shorter step if needed so the run ends exactly at ``t_final``."""
    n_full = math.floor(t_final / dt + 1e-9)
    steps = [(k * dt, dt) for k in range(n_full)]
    rest = t_final - n_full * dt
    if rest > 1e-9 * dt:
        steps.append((n_full * dt, rest))
    return steps


def simulate(
    trajectory: str | ReferenceTrajectory,
    controller: Controller,
    *,
    t_final: float,
    dt: float = 1e-3,
    eta0: ArrayLike | None = None,
    nu0: ArrayLike | None = None,
    vessel: VesselParams = PAPER_VESSEL,
    disturbance: DisturbanceFn = paper_disturbance,
    force_limit: ArrayLike | None = None,
    integrator: str = "rk4",
    current: ReferenceCurrent | None = None,
    wind: ReferenceWind | None = None,
) -> ReferenceResult:
    """Integrate the closed loop with classic RK4 (or explicit Euler) and record every step.

    Plant: ``eta_dot = R(psi) V`` (1), ``V_dot = M^-1 (tau + d(t) - C(V) V - D(V) V)`` (3);
    with a current, (3) in the relative velocity ``V_r = V - V_c`` (:class:`ReferenceCurrent`):
    ``V_dot = V_c_dot + M^-1 (tau + d(t) + tau_wind - C(V_r) V_r - D(V_r) V_r)``; the wind
    adds ``tau_wind`` (:class:`ReferenceWind`). The controllers see ``V`` over ground and keep
    their still-water model.
    The augmented state is ``[eta, V, aux]`` with ``aux`` the observer state ``Z`` (C3)
    or the PID integral ``xi`` (C2); the controller is evaluated at every RK4 stage at
    the stage time.

    Parameters
    ----------
    trajectory : str or ReferenceTrajectory
        ``"SET1"``, ``"SET2"`` or a trajectory object.
    controller : ReferenceDobSmc, ReferencePid or OpenLoopObserver
        Controller; its ``evaluate`` returns ``(tau, aux_dot, d_hat or None)``.
    t_final : float
        End time (s); the run ends exactly there.
    dt : float
        Nominal step (s).
    eta0, nu0 : array_like, shape (3,), optional
        Initial pose and velocity; default the trajectory's.
    vessel : VesselParams
        Plant coefficients (:data:`PAPER_VESSEL`, :data:`CYBERSHIP2`, ...).
    disturbance : callable
        ``d(t)`` entering as in (3).
    force_limit : array_like, shape (3,), optional
        Per-channel limits: the plant receives ``clip(tau, -limit, limit)``, and the observer
        (19) of C3 is driven by that applied force (:meth:`ReferenceDobSmc.observer_z_dot`).
        ``tau`` records the applied force, ``tau_command`` the command.
    integrator : str
        ``"rk4"`` (classic RK4) or ``"euler"``: ``x_{k+1} = x_k + h f(t_k, x_k)`` with the
        reference and ``d`` at the step's start only.
    current : ReferenceCurrent, optional
        A constant current, evaluated at every stage's heading.
    wind : ReferenceWind, optional
        A steady wind, evaluated at every stage's heading and velocity.

    Returns
    -------
    ReferenceResult
    """
    traj = TRAJECTORIES[trajectory] if isinstance(trajectory, str) else trajectory
    eta_init = np.asarray(traj.eta0 if eta0 is None else eta0, dtype=float)
    nu_init = np.asarray(traj.nu0 if nu0 is None else nu0, dtype=float)
    mm = mass_matrix(vessel)
    minv = np.linalg.inv(mm)
    limit = None if force_limit is None else np.asarray(force_limit, dtype=float)

    steps = time_steps(t_final, dt)
    times = [0.0] + [ts + h for ts, h in steps]
    times[-1] = t_final if steps else 0.0
    # The reference and d at every stage time, evaluated once: rows 3k, 3k + 1, 3k + 2 are the
    # start, middle and end of step k, and row 3n is t_final (the last recorded sample).
    stage_t = np.array([[ts, ts + 0.5 * h, ts + h] for ts, h in steps]).reshape(-1)
    stage_t = np.append(stage_t, times[-1])
    ref_p, ref_v, ref_a = traj.evaluate(stage_t)
    dist = [np.asarray(disturbance(float(tk)), dtype=float) for tk in stage_t]

    def outputs(
        t: float, x: FloatArray, row: int
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray | None]:
        eta, nu, aux = x[0:3], x[3:6], x[6:]
        tau, aux_dot, d_hat = controller.evaluate(
            t, eta, nu, aux, ref_p[row], ref_v[row], ref_a[row]
        )
        applied = tau
        if limit is not None:
            applied = np.clip(tau, -limit, limit)
            if isinstance(controller, ReferenceDobSmc):
                aux_dot = controller.observer_z_dot(nu, aux, applied)  # (19) with the applied force
        return tau, applied, aux_dot, d_hat

    def hydro(nu: FloatArray) -> FloatArray:
        return coriolis(nu, vessel, mm) @ nu + damping(vessel, nu) @ nu  # (C(V) + D(V)) V

    def environment(eta: FloatArray, nu: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(tau_wind, V_r, V_c_dot)`` at the pose ``eta`` and velocity ``nu``."""
        psi = float(eta[2])
        tau_wind = np.zeros(3) if wind is None else wind.load(psi, nu)
        if current is None:
            return tau_wind, nu, np.zeros(3)
        return tau_wind, nu - current.body(psi), current.body_rate(psi, float(nu[2]))

    def rhs(t: float, x: FloatArray, row: int) -> tuple[FloatArray, tuple]:
        eta, nu = x[0:3], x[3:6]
        tau, applied, aux_dot, d_hat = outputs(t, x, row)
        eta_dot = rotation(eta[2]) @ nu  # (1)
        if current is None and wind is None:
            forces = applied + dist[row] - coriolis(nu, vessel, mm) @ nu - damping(vessel, nu) @ nu
            nu_dot = minv @ forces  # (3)
            load = None
        else:
            tau_wind, nu_r, nu_c_dot = environment(eta, nu)
            # (3) in the relative velocity: M (V_dot - V_c_dot) + (C + D)(V_r) V_r = forces
            nu_dot = nu_c_dot + minv @ (applied + dist[row] + tau_wind - hydro(nu_r))
            load = tau_wind + hydro(nu) - hydro(nu_r) + mm @ nu_c_dot
        return np.concatenate([eta_dot, nu_dot, aux_dot]), (tau, applied, d_hat, load)

    x = np.concatenate([eta_init, nu_init, controller.initial_aux(eta_init, nu_init)])
    states = [x.copy()]
    recorded = []  # (tau, applied, d_hat, load) at each step's start: its first stage's outputs
    if integrator not in ("rk4", "euler"):
        raise ValueError(f"integrator: {integrator!r}")
    for k, (ts, h) in enumerate(steps):  # classic RK4
        k1, out = rhs(ts, x, 3 * k)
        if integrator == "euler":  # one evaluation, at the step's start
            x = x + h * k1
            states.append(x.copy())
            recorded.append(out)
            continue
        k2, _ = rhs(ts + 0.5 * h, x + 0.5 * h * k1, 3 * k + 1)
        k3, _ = rhs(ts + 0.5 * h, x + 0.5 * h * k2, 3 * k + 1)
        k4, _ = rhs(ts + h, x + h * k3, 3 * k + 2)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        states.append(x.copy())
        recorded.append(out)
    _, last = rhs(times[-1], x, 3 * len(steps))
    recorded.append(last)

    t_arr = np.array(times)
    xs = np.array(states)
    eta_d, eta_d_dot, _ = traj.evaluate(t_arr)
    return ReferenceResult(
        t=t_arr,
        eta=xs[:, 0:3],
        nu=xs[:, 3:6],
        eta_d=eta_d,
        eta_d_dot=eta_d_dot,
        error=tracking_error(xs[:, 0:3], eta_d),
        tau=np.array([r[1] for r in recorded]),
        disturbance=np.array([disturbance(tk) for tk in t_arr]),
        disturbance_estimate=(
            np.array([r[2] for r in recorded]) if controller.has_observer else None
        ),
        tau_command=None if limit is None else np.array([r[0] for r in recorded]),
        environment_load=(
            None if current is None and wind is None else np.array([r[3] for r in recorded])
        ),
    )


def miac(t: ArrayLike, error: ArrayLike) -> FloatArray:
    """MIAC index (44): ``1/(t_f - t_0) * integral |e_j| dt`` by the trapezoid rule.

    Parameters
    ----------
    t : array_like, shape (n,)
        Recorded times.
    error : array_like, shape (n, 3)
        Tracking errors ``x_e, y_e, psi_e``.

    Returns
    -------
    ndarray, shape (3,)
    """
    tt = np.asarray(t, dtype=float)
    ae = np.abs(np.asarray(error, dtype=float))
    integral = np.sum(0.5 * (ae[1:] + ae[:-1]) * np.diff(tt)[:, None], axis=0)
    return integral / (tt[-1] - tt[0])

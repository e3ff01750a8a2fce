"""The closed loop (C3 on SET1 under (43), paper settings) the ways a Python user would write it.

Each route integrates plant (1)-(3) with the control law (17) (exact form), saturation (18) and
observer (19)-(21), RK4 with the controller evaluated at every stage, on the grid usvcore uses
(steps of ``dt``, a last shorter step ending at ``t_final``), and returns the MIAC (44) of x, y,
psi. Model numbers (M, D, gains, disturbance terms) are read from usvcore's preset objects; the
loops share no code with usvcore's core.

- :func:`numpy_rk4`: a plain Python loop over steps with small numpy arrays per stage.
- :func:`scipy_solve_ivp`: ``scipy.integrate.solve_ivp`` (adaptive RK45) with a numpy
  right-hand side that evaluates the trajectory at each call.
- :func:`numba_rk4`: the closed loop written as scalar code and compiled with numba
  (the ``bench`` extra), fed the reference sampled beforehand, with small arrays in the
  right-hand side (the route as first written).
- :func:`numba_tight`: the best a numba user would write: scalar code throughout, SET1 and
  ``d(t)`` evaluated inline at each stage, the state in scalars, the model numbers a tuple of
  floats (no arrays in the right-hand side).

The routes that step on the RK4 grid sample the trajectory on it first (vectorised numpy), as
``usvcore.simulate`` did before the core evaluated SET1 itself; that sampling is part of their
timed work. The trajectory of the routes is :class:`NumpySet1`, (45)-(47) in numpy: usvcore's
own ``SET1.evaluate`` now calls the core, and a route using it would no longer be a numpy route.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import usvcore
from numpy.typing import NDArray
from usvcore.trajectory._base import _pieces

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Setup:
    """Everything the routes need, as plain arrays."""

    trajectory: NumpySet1 | usvcore.Trajectory
    dt: float
    t_final: float
    x0: FloatArray  # [eta0, nu0, Z0]
    m: FloatArray
    minv: FloatArray
    d_lin: FloatArray  # linear damping D of (6) (the paper vessel has no nonlinear terms)
    k: FloatArray
    eps: FloatArray
    delta: float
    hinv: FloatArray
    l_obs: FloatArray  # L = H^-1 M^-1 (20)
    bias: FloatArray
    terms: FloatArray  # rows [channel, kind (0 sin, 1 cos), amplitude, omega, phase]


class NumpySet1:
    """SET1 (45)-(47) in numpy, the way a Python user writes it (and the code usvcore's
    ``PaperSet1.evaluate`` ran until SET1 moved into the core, verbatim): analytic
    derivatives per piece."""

    T1 = 10.0
    T2 = 10.0 + 2.0 * math.pi
    T3 = 10.0 + 4.0 * math.pi
    BREAKS = np.array([T1, T2, T3])

    def __init__(self) -> None:
        ref = usvcore.get_trajectory("SET1")
        self.eta0, self.nu0, self.t_final = ref.eta0, ref.nu0, ref.t_final

    def evaluate(self, t: float | FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        # The input handling and piece selection of usvcore's Python trajectories (unchanged
        # helpers), so this costs what SET1.evaluate cost when it was numpy.
        t = usvcore.Trajectory._as_time_array(t)
        eta = np.empty((t.size, 3))
        deta = np.empty((t.size, 3))
        ddeta = np.zeros((t.size, 3))
        w = 0.25
        for piece, m, tm in _pieces(t, self.BREAKS):  # T1 belongs to the first piece
            if piece == 0:  # straight line north along x = 30
                eta[m, 0] = 30.0
                eta[m, 1] = 3.0 * tm
                eta[m, 2] = math.pi / 2.0
                deta[m] = (0.0, 3.0, 0.0)
            elif piece == 1:  # left turn about (18, 30)
                a = w * (tm - self.T1)
                ca, sa = np.cos(a), np.sin(a)
                eta[m, 0] = 18.0 + 12.0 * ca
                eta[m, 1] = 30.0 + 12.0 * sa
                eta[m, 2] = math.pi / 2.0 + a
                deta[m, 0] = -3.0 * sa
                deta[m, 1] = 3.0 * ca
                deta[m, 2] = w
                ddeta[m, 0] = -0.75 * ca
                ddeta[m, 1] = -0.75 * sa
            elif piece == 2:  # right turn about (18, 54)
                a = w * (tm - self.T2)
                ca, sa = np.cos(a), np.sin(a)
                eta[m, 0] = 18.0 - 12.0 * sa
                eta[m, 1] = 54.0 - 12.0 * ca
                eta[m, 2] = math.pi - a
                deta[m, 0] = -3.0 * ca
                deta[m, 1] = 3.0 * sa
                deta[m, 2] = -w
                ddeta[m, 0] = 0.75 * sa
                ddeta[m, 1] = 0.75 * ca
            else:  # straight line north along x = 6
                eta[m, 0] = 6.0
                eta[m, 1] = 54.0 + 3.0 * (tm - self.T3)
                eta[m, 2] = math.pi / 2.0
                deta[m] = (0.0, 3.0, 0.0)
        return eta, deta, ddeta


def paper_set1(dt: float = 1e-3) -> Setup:
    """C3 on SET1 with the paper's vessel, gains and disturbance (43)."""
    traj = NumpySet1()
    vessel = usvcore.get_vessel("paper")
    ctrl = usvcore.DobSmc()
    dist = usvcore.get_disturbance("paper")
    m = vessel.mass_matrix()
    minv = np.linalg.inv(m)
    hinv = np.linalg.inv(ctrl.h)
    nu0 = np.asarray(traj.nu0, dtype=float)
    z0 = np.asarray(ctrl.d_hat0) - hinv @ nu0
    return Setup(
        trajectory=traj,
        dt=dt,
        t_final=float(traj.t_final),
        x0=np.concatenate([traj.eta0, nu0, z0]),
        m=m,
        minv=minv,
        d_lin=vessel.damping(),
        k=np.array(ctrl.k),
        eps=np.array(ctrl.epsilon),
        delta=float(ctrl.delta),
        hinv=hinv,
        l_obs=hinv @ minv,
        bias=np.array(dist.bias),
        terms=np.array(dist.terms),
    )


def grid(dt: float, t_final: float) -> tuple[FloatArray, FloatArray]:
    """Step start times with ``t_final`` appended, and the ``2 N + 1`` RK4 stage times."""
    n_full = math.floor(t_final / dt + 1e-9)
    starts = np.arange(n_full + 1) * dt
    if t_final - n_full * dt > 1e-9 * dt:
        starts = np.append(starts, t_final)
    else:
        starts[-1] = t_final
    stages = np.empty(2 * starts.size - 1)
    stages[0::2] = starts
    stages[1::2] = starts[:-1] + 0.5 * np.diff(starts)
    return starts, stages


def sampled_reference(s: Setup) -> tuple[FloatArray, FloatArray]:
    """Step times and the reference ``[eta_d, eta_d_dot, eta_d_ddot]`` on the stage grid."""
    starts, stages = grid(s.dt, s.t_final)
    eta_d, eta_d_dot, eta_d_ddot = s.trajectory.evaluate(stages)
    return starts, np.ascontiguousarray(np.hstack([eta_d, eta_d_dot, eta_d_ddot]))


def _miac(t: FloatArray, err: FloatArray) -> FloatArray:
    a = np.abs(err)
    return np.sum(0.5 * (a[1:] + a[:-1]) * np.diff(t)[:, None], axis=0) / (t[-1] - t[0])


def _wrap(a: float) -> float:
    return math.pi - (math.pi - a) % (2.0 * math.pi)


# ------------------------------------------------------------------------------------------
# numpy: small arrays per stage
# ------------------------------------------------------------------------------------------


def _np_rhs(s: Setup, t: float, x: FloatArray, ref: FloatArray) -> tuple[FloatArray, FloatArray]:
    eta, nu, z = x[0:3], x[3:6], x[6:9]
    c, sn = math.cos(eta[2]), math.sin(eta[2])
    rot = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])
    rot_dot = nu[2] * np.array([[-sn, -c, 0.0], [c, -sn, 0.0], [0.0, 0.0, 0.0]])
    a = s.m[1, 1] * nu[1] + s.m[1, 2] * nu[2]
    b = s.m[0, 0] * nu[0]
    cmat = np.array([[0.0, 0.0, -a], [0.0, 0.0, b], [a, -b, 0.0]])
    err = eta - ref[0:3]
    err[2] = _wrap(err[2])
    eta_dot = rot @ nu
    sl = s.k * err + eta_dot - ref[3:6]
    sat = np.clip(sl / s.delta, -1.0, 1.0)
    d_hat = z + s.hinv @ nu
    cd_nu = (cmat + s.d_lin) @ nu
    inner = (
        s.k * ref[3:6]
        + ref[6:9]
        - rot_dot @ nu
        - s.minv @ (s.eps * sat)
        - s.minv @ (cmat @ sl)
        - s.k * eta_dot
    )
    tau = s.m @ (rot.T @ inner) + cd_nu - d_hat
    d = s.bias.copy()
    for ch, kind, amp, om, ph in s.terms:
        d[int(ch)] += amp * (math.sin(om * t + ph) if kind == 0.0 else math.cos(om * t + ph))
    dx = np.empty(9)
    dx[0:3] = eta_dot
    dx[3:6] = s.minv @ (tau + d - cd_nu)
    dx[6:9] = s.l_obs @ (cd_nu - tau - d_hat)
    return dx, err


def numpy_rk4(s: Setup) -> FloatArray:
    """RK4 loop in Python with numpy 3-vectors; returns MIAC (44)."""
    starts, ref = sampled_reference(s)
    x = s.x0.copy()
    errs = np.empty((starts.size, 3))
    for i in range(starts.size - 1):
        t, h = starts[i], starts[i + 1] - starts[i]
        k1, errs[i] = _np_rhs(s, t, x, ref[2 * i])
        k2, _ = _np_rhs(s, t + 0.5 * h, x + 0.5 * h * k1, ref[2 * i + 1])
        k3, _ = _np_rhs(s, t + 0.5 * h, x + 0.5 * h * k2, ref[2 * i + 1])
        k4, _ = _np_rhs(s, t + h, x + h * k3, ref[2 * i + 2])
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    _, errs[-1] = _np_rhs(s, starts[-1], x, ref[-1])
    return _miac(starts, errs)


# ------------------------------------------------------------------------------------------
# scipy solve_ivp: adaptive RK45, numpy right-hand side evaluating the trajectory per call
# ------------------------------------------------------------------------------------------

#: Tolerances of :func:`scipy_solve_ivp`: scipy's defaults. They already give the MIAC of the
#: fixed-step RK4 runs to 0.3%: the step size is held down by the closed loop's fast modes
#: (sliding gain and boundary layer), not by the tolerance, so tighter ones cost little more.
IVP_RTOL, IVP_ATOL = 1e-3, 1e-6


def scipy_solve_ivp(
    s: Setup, rtol: float = IVP_RTOL, atol: float = IVP_ATOL, max_step: float = np.inf
) -> FloatArray:
    """``solve_ivp`` (RK45) with a numpy RHS; MIAC from the dense solution on the RK4 grid.

    With scipy's defaults RK45 takes about 6,400 adaptive steps (38,000 right-hand sides) for
    SET1; with ``max_step=dt`` it takes at least the paper's 32,567 steps."""
    from scipy.integrate import solve_ivp

    traj = s.trajectory

    def rhs(t: float, x: FloatArray) -> FloatArray:
        p, v, a = traj.evaluate(t)
        return _np_rhs(s, t, x, np.concatenate([p[0], v[0], a[0]]))[0]

    starts, _ = grid(s.dt, s.t_final)
    sol = solve_ivp(
        rhs,
        (0.0, s.t_final),
        s.x0,
        method="RK45",
        rtol=rtol,
        atol=atol,
        t_eval=starts,
        max_step=max_step,
    )
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    eta = sol.y[0:3].T
    eta_d, _, _ = traj.evaluate(starts)
    err = eta - eta_d
    err[:, 2] = np.pi - np.mod(np.pi - err[:, 2], 2.0 * np.pi)
    return _miac(starts, err)


# ------------------------------------------------------------------------------------------
# numba: scalar closed loop
# ------------------------------------------------------------------------------------------

_numba_kernel = None


def _build_numba():  # one scalar kernel, written out on purpose
    import numba

    @numba.njit(cache=False)
    def wrap(a):
        return math.pi - (math.pi - a) % (2.0 * math.pi)

    @numba.njit(cache=False)
    def mv(a, x0, x1, x2):
        return (
            a[0, 0] * x0 + a[0, 1] * x1 + a[0, 2] * x2,
            a[1, 0] * x0 + a[1, 1] * x1 + a[1, 2] * x2,
            a[2, 0] * x0 + a[2, 1] * x1 + a[2, 2] * x2,
        )

    @numba.njit(cache=False)
    def rhs(t, x, ref, prm_m, minv, dl, k, eps, delta, hinv, lo, bias, terms, dx, out):
        px, py, psi, u, v, r, z0, z1, z2 = x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8]
        c = math.cos(psi)
        sn = math.sin(psi)
        xd = c * u - sn * v
        yd = sn * u + c * v
        e0 = px - ref[0]
        e1 = py - ref[1]
        e2 = wrap(psi - ref[2])
        s0 = k[0] * e0 + xd - ref[3]
        s1 = k[1] * e1 + yd - ref[4]
        s2 = k[2] * e2 + r - ref[5]
        q0 = min(max(s0 / delta, -1.0), 1.0) * eps[0]
        q1 = min(max(s1 / delta, -1.0), 1.0) * eps[1]
        q2 = min(max(s2 / delta, -1.0), 1.0) * eps[2]
        a = prm_m[1, 1] * v + prm_m[1, 2] * r
        b = prm_m[0, 0] * u
        cn0 = -a * r
        cn1 = b * r
        cn2 = a * u - b * v
        dn0, dn1, dn2 = mv(dl, u, v, r)
        f0 = cn0 + dn0
        f1 = cn1 + dn1
        f2 = cn2 + dn2
        cs0 = -a * s2
        cs1 = b * s2
        cs2 = a * s0 - b * s1
        h0, h1, h2 = mv(hinv, u, v, r)
        dh0 = z0 + h0
        dh1 = z1 + h1
        dh2 = z2 + h2
        me0, me1, me2 = mv(minv, q0 + cs0, q1 + cs1, q2 + cs2)
        # R-dot nu = r [-s u - c v, c u - s v, 0]
        i0 = k[0] * ref[3] + ref[6] - r * (-sn * u - c * v) - me0 - k[0] * xd
        i1 = k[1] * ref[4] + ref[7] - r * (c * u - sn * v) - me1 - k[1] * yd
        i2 = k[2] * ref[5] + ref[8] - me2 - k[2] * r
        w0, w1, w2 = mv(prm_m, c * i0 + sn * i1, -sn * i0 + c * i1, i2)
        t0 = w0 + f0 - dh0
        t1 = w1 + f1 - dh1
        t2 = w2 + f2 - dh2
        d0, d1, d2 = bias[0], bias[1], bias[2]
        for j in range(terms.shape[0]):
            arg = terms[j, 3] * t + terms[j, 4]
            val = terms[j, 2] * (math.sin(arg) if terms[j, 1] == 0.0 else math.cos(arg))
            ch = int(terms[j, 0])
            if ch == 0:
                d0 += val
            elif ch == 1:
                d1 += val
            else:
                d2 += val
        a0, a1, a2 = mv(minv, t0 + d0 - f0, t1 + d1 - f1, t2 + d2 - f2)
        o0, o1, o2 = mv(lo, f0 - t0 - dh0, f1 - t1 - dh1, f2 - t2 - dh2)
        dx[0] = xd
        dx[1] = yd
        dx[2] = r
        dx[3] = a0
        dx[4] = a1
        dx[5] = a2
        dx[6] = o0
        dx[7] = o1
        dx[8] = o2
        out[0] = e0
        out[1] = e1
        out[2] = e2
        out[3] = t0
        out[4] = t1
        out[5] = t2
        out[6] = d0
        out[7] = d1
        out[8] = d2
        out[9] = dh0
        out[10] = dh1
        out[11] = dh2

    @numba.njit(cache=False)
    def loop(starts, ref, x0, prm_m, minv, dl, k, eps, delta, hinv, lo, bias, terms, rec):
        """RK4 over the grid; records [x (9), error, tau, d, d_hat] at every step start."""
        n = starts.size - 1
        x = x0.copy()
        xs = np.empty(9)
        k1 = np.empty(9)
        k2 = np.empty(9)
        k3 = np.empty(9)
        k4 = np.empty(9)
        out = np.empty(12)
        for i in range(n):
            t = starts[i]
            h = starts[i + 1] - t
            rhs(t, x, ref[2 * i], prm_m, minv, dl, k, eps, delta, hinv, lo, bias, terms, k1, out)
            for j in range(9):
                rec[i, j] = x[j]
            for j in range(12):
                rec[i, 9 + j] = out[j]
            for j in range(9):
                xs[j] = x[j] + 0.5 * h * k1[j]
            rhs(
                t + 0.5 * h,
                xs,
                ref[2 * i + 1],
                prm_m,
                minv,
                dl,
                k,
                eps,
                delta,
                hinv,
                lo,
                bias,
                terms,
                k2,
                out,
            )
            for j in range(9):
                xs[j] = x[j] + 0.5 * h * k2[j]
            rhs(
                t + 0.5 * h,
                xs,
                ref[2 * i + 1],
                prm_m,
                minv,
                dl,
                k,
                eps,
                delta,
                hinv,
                lo,
                bias,
                terms,
                k3,
                out,
            )
            for j in range(9):
                xs[j] = x[j] + h * k3[j]
            rhs(
                t + h,
                xs,
                ref[2 * i + 2],
                prm_m,
                minv,
                dl,
                k,
                eps,
                delta,
                hinv,
                lo,
                bias,
                terms,
                k4,
                out,
            )
            for j in range(9):
                x[j] = x[j] + (h / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        rhs(
            starts[n], x, ref[2 * n], prm_m, minv, dl, k, eps, delta, hinv, lo, bias, terms, k1, out
        )
        for j in range(9):
            rec[n, j] = x[j]
        for j in range(12):
            rec[n, 9 + j] = out[j]
        # MIAC (44), trapezoid over every step
        acc0 = 0.0
        acc1 = 0.0
        acc2 = 0.0
        for i in range(n):
            w = 0.5 * (starts[i + 1] - starts[i])
            acc0 += w * (abs(rec[i, 9]) + abs(rec[i + 1, 9]))
            acc1 += w * (abs(rec[i, 10]) + abs(rec[i + 1, 10]))
            acc2 += w * (abs(rec[i, 11]) + abs(rec[i + 1, 11]))
        span = starts[n] - starts[0]
        return np.array([acc0 / span, acc1 / span, acc2 / span])

    return loop


# ------------------------------------------------------------------------------------------
# numba, the tight peer: scalar code, the reference and d(t) computed inline
# ------------------------------------------------------------------------------------------

_numba_tight = None


_numba_c3: tuple[Callable[..., Any], Callable[..., Any], Callable[..., Any]] | None = None


def numba_c3_pieces() -> tuple[Callable[..., Any], Callable[..., Any], Callable[..., Any]]:
    """The numba functions the scalar peers share (this file's tight single-run loop and the
    batch loops of ``batch_peers.py``), compiled where they are inlined: ``set1(t)``, SET1
    (45)-(47) as nine scalars; ``disturbance(t, p)``, d(t) of (43) from the params of
    :func:`tight_params`; ``closed_loop(x0, ..., z2, k0, k1, k2, w, p)`` (``w``: SET1's nine values and d's three), the plant
    (1)-(3), C3 (15)-(18) in its exact form and the observer (19)-(21), returning the state's
    derivative (9), the error (3), tau (3), d (3) and d-hat (3)."""
    global _numba_c3
    if _numba_c3 is not None:
        return _numba_c3
    import numba

    @numba.njit(cache=False, inline="always")
    def set1(t):
        """SET1 (45)-(47) at t: eta_d, eta_d-dot, eta_d-ddot as nine scalars."""
        t1 = 10.0
        t2 = 10.0 + 2.0 * math.pi
        t3 = 10.0 + 4.0 * math.pi
        w = 0.25
        if t <= t1:
            return 30.0, 3.0 * t, 0.5 * math.pi, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0
        if t <= t2:
            a = w * (t - t1)
            ca = math.cos(a)
            sa = math.sin(a)
            return (
                18.0 + 12.0 * ca,
                30.0 + 12.0 * sa,
                0.5 * math.pi + a,
                -3.0 * sa,
                3.0 * ca,
                w,
                -0.75 * ca,
                -0.75 * sa,
                0.0,
            )
        if t <= t3:
            a = w * (t - t2)
            ca = math.cos(a)
            sa = math.sin(a)
            return (
                18.0 - 12.0 * sa,
                54.0 - 12.0 * ca,
                math.pi - a,
                -3.0 * ca,
                3.0 * sa,
                -w,
                0.75 * sa,
                0.75 * ca,
                0.0,
            )
        return 6.0, 54.0 + 3.0 * (t - t3), 0.5 * math.pi, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0

    @numba.njit(cache=False, inline="always")
    def disturbance(t, p):
        """d(t) of (43): a bias and a sine and a cosine per channel, from ``p[38:59]``."""
        (b0, b1, b2) = p[38:41]
        (s0a, s0w, s0p, c0a, c0w, c0p) = p[41:47]
        (s1a, s1w, s1p, c1a, c1w, c1p) = p[47:53]
        (s2a, s2w, s2p, c2a, c2w, c2p) = p[53:59]
        dd0 = b0 + s0a * math.sin(s0w * t + s0p) + c0a * math.cos(c0w * t + c0p)
        dd1 = b1 + s1a * math.sin(s1w * t + s1p) + c1a * math.cos(c1w * t + c1p)
        dd2 = b2 + s2a * math.sin(s2w * t + s2p) + c2a * math.cos(c2w * t + c2p)
        return dd0, dd1, dd2

    @numba.njit(cache=False, inline="always")
    def closed_loop(x0, x1, x2, x3, x4, x5, z0, z1, z2, k0, k1, k2, w, p):
        """Plant (1)-(3), C3 (15)-(18) exact form, observer (19)-(21); ``w`` the twelve inputs:
        SET1's nine values, then the disturbance's three."""
        (m00, m11, m12, m21, m22) = p[0:5]
        (a00, a01, a02, a10, a11, a12, a20, a21, a22) = p[5:14]  # M^-1
        (d00, d11, d12, d21, d22) = p[14:19]  # linear damping D
        (e0, e1, e2, idelta, hi0, hi1, hi2) = p[22:29]  # epsilon, 1/Delta, H^-1 diagonal
        (l00, l01, l02, l10, l11, l12, l20, l21, l22) = p[29:38]  # L = H^-1 M^-1
        rx, ry, rpsi, rxd, ryd, rpsid, rxdd, rydd, rpsidd = (
            w[0],
            w[1],
            w[2],
            w[3],
            w[4],
            w[5],
            w[6],
            w[7],
            w[8],
        )
        dd0, dd1, dd2 = w[9], w[10], w[11]
        u, v, r = x3, x4, x5
        c = math.cos(x2)
        sn = math.sin(x2)
        xd = c * u - sn * v
        yd = sn * u + c * v
        er0 = x0 - rx
        er1 = x1 - ry
        er2 = math.pi - (math.pi - (x2 - rpsi)) % (2.0 * math.pi)
        s0 = k0 * er0 + xd - rxd
        s1 = k1 * er1 + yd - ryd
        s2 = k2 * er2 + r - rpsid
        q0 = min(max(s0 * idelta, -1.0), 1.0) * e0
        q1 = min(max(s1 * idelta, -1.0), 1.0) * e1
        q2 = min(max(s2 * idelta, -1.0), 1.0) * e2
        ca = m11 * v + m12 * r
        cb = m00 * u
        f0 = -ca * r + d00 * u
        f1 = cb * r + d11 * v + d12 * r
        f2 = ca * u - cb * v + d21 * v + d22 * r
        g0 = q0 - ca * s2
        g1 = q1 + cb * s2
        g2 = q2 + ca * s0 - cb * s1
        me0 = a00 * g0 + a01 * g1 + a02 * g2
        me1 = a10 * g0 + a11 * g1 + a12 * g2
        me2 = a20 * g0 + a21 * g1 + a22 * g2
        dh0 = z0 + hi0 * u
        dh1 = z1 + hi1 * v
        dh2 = z2 + hi2 * r
        i0 = k0 * rxd + rxdd - r * (-sn * u - c * v) - me0 - k0 * xd
        i1 = k1 * ryd + rydd - r * (c * u - sn * v) - me1 - k1 * yd
        i2 = k2 * rpsid + rpsidd - me2 - k2 * r
        w0 = c * i0 + sn * i1
        w1 = -sn * i0 + c * i1
        tau0 = m00 * w0 + f0 - dh0
        tau1 = m11 * w1 + m12 * i2 + f1 - dh1
        tau2 = m21 * w1 + m22 * i2 + f2 - dh2
        n0 = tau0 + dd0 - f0
        n1 = tau1 + dd1 - f1
        n2 = tau2 + dd2 - f2
        o0 = f0 - tau0 - dh0
        o1 = f1 - tau1 - dh1
        o2 = f2 - tau2 - dh2
        return (
            xd,
            yd,
            r,
            a00 * n0 + a01 * n1 + a02 * n2,
            a10 * n0 + a11 * n1 + a12 * n2,
            a20 * n0 + a21 * n1 + a22 * n2,
            l00 * o0 + l01 * o1 + l02 * o2,
            l10 * o0 + l11 * o1 + l12 * o2,
            l20 * o0 + l21 * o1 + l22 * o2,
            er0,
            er1,
            er2,
            tau0,
            tau1,
            tau2,
            dd0,
            dd1,
            dd2,
            dh0,
            dh1,
            dh2,
        )

    _numba_c3 = (set1, disturbance, closed_loop)
    return _numba_c3


def _build_numba_tight():  # the best a numba user would write: no arrays in the right-hand side
    import numba

    set1, disturbance, closed_loop = numba_c3_pieces()

    @numba.njit(cache=False, inline="always")
    def rhs(t, x0, x1, x2, x3, x4, x5, z0, z1, z2, p):
        """Plant (1)-(3), C3 (15)-(18) exact form, observer (19)-(21), d(t) of (43)."""
        k0, k1, k2 = p[19:22]
        r = set1(t)
        d0, d1, d2 = disturbance(t, p)
        w = (r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], d0, d1, d2)
        return closed_loop(x0, x1, x2, x3, x4, x5, z0, z1, z2, k0, k1, k2, w, p)

    @numba.njit(cache=False)
    def loop(dt, t_final, x, p, rec):
        """RK4 on usvcore's grid; records [x (9), error, tau, d, d_hat] at every step start
        (``rec`` has a row per step start and t_final), returns MIAC (44)."""
        n_full = math.floor(t_final / dt + 1e-9)
        n = n_full + 1 if t_final - n_full * dt > 1e-9 * dt else n_full
        x0, x1, x2, x3, x4, x5, x6, x7, x8 = x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8]
        acc0 = 0.0
        acc1 = 0.0
        acc2 = 0.0
        pe0 = 0.0
        pe1 = 0.0
        pe2 = 0.0
        t = 0.0
        for i in range(n + 1):
            t = t_final if i == n else i * dt
            k = rhs(t, x0, x1, x2, x3, x4, x5, x6, x7, x8, p)
            rec[i, 0] = x0
            rec[i, 1] = x1
            rec[i, 2] = x2
            rec[i, 3] = x3
            rec[i, 4] = x4
            rec[i, 5] = x5
            rec[i, 6] = x6
            rec[i, 7] = x7
            rec[i, 8] = x8
            for j in range(12):
                rec[i, 9 + j] = k[9 + j]
            if i > 0:  # MIAC (44): trapezoid over the step just taken
                w = 0.5 * (t - (i - 1) * dt)
                acc0 += w * (pe0 + abs(k[9]))
                acc1 += w * (pe1 + abs(k[10]))
                acc2 += w * (pe2 + abs(k[11]))
            pe0 = abs(k[9])
            pe1 = abs(k[10])
            pe2 = abs(k[11])
            if i == n:
                break
            h = t_final - t if i == n - 1 and n != n_full else dt
            hh = 0.5 * h
            a = rhs(
                t + hh,
                x0 + hh * k[0],
                x1 + hh * k[1],
                x2 + hh * k[2],
                x3 + hh * k[3],
                x4 + hh * k[4],
                x5 + hh * k[5],
                x6 + hh * k[6],
                x7 + hh * k[7],
                x8 + hh * k[8],
                p,
            )
            b = rhs(
                t + hh,
                x0 + hh * a[0],
                x1 + hh * a[1],
                x2 + hh * a[2],
                x3 + hh * a[3],
                x4 + hh * a[4],
                x5 + hh * a[5],
                x6 + hh * a[6],
                x7 + hh * a[7],
                x8 + hh * a[8],
                p,
            )
            c = rhs(
                t + h,
                x0 + h * b[0],
                x1 + h * b[1],
                x2 + h * b[2],
                x3 + h * b[3],
                x4 + h * b[4],
                x5 + h * b[5],
                x6 + h * b[6],
                x7 + h * b[7],
                x8 + h * b[8],
                p,
            )
            h6 = h / 6.0
            x0 += h6 * (k[0] + 2.0 * a[0] + 2.0 * b[0] + c[0])
            x1 += h6 * (k[1] + 2.0 * a[1] + 2.0 * b[1] + c[1])
            x2 += h6 * (k[2] + 2.0 * a[2] + 2.0 * b[2] + c[2])
            x3 += h6 * (k[3] + 2.0 * a[3] + 2.0 * b[3] + c[3])
            x4 += h6 * (k[4] + 2.0 * a[4] + 2.0 * b[4] + c[4])
            x5 += h6 * (k[5] + 2.0 * a[5] + 2.0 * b[5] + c[5])
            x6 += h6 * (k[6] + 2.0 * a[6] + 2.0 * b[6] + c[6])
            x7 += h6 * (k[7] + 2.0 * a[7] + 2.0 * b[7] + c[7])
            x8 += h6 * (k[8] + 2.0 * a[8] + 2.0 * b[8] + c[8])
        return acc0 / t_final, acc1 / t_final, acc2 / t_final

    return loop


def tight_params(s: Setup) -> tuple[float, ...]:
    """The model numbers of :func:`numba_tight` as one flat tuple of floats (scalars in the
    compiled code). Checks that the setup has the structure the scalar code is written for."""
    m, minv, dl, hinv, lo = s.m, s.minv, s.d_lin, s.hinv, s.l_obs
    assert m[0, 1] == m[0, 2] == m[1, 0] == m[2, 0] == 0.0, "surge decoupled in M"
    assert dl[0, 1] == dl[0, 2] == dl[1, 0] == dl[2, 0] == 0.0, "surge decoupled in D"
    assert np.count_nonzero(hinv - np.diag(np.diag(hinv))) == 0, "H diagonal"
    # C(nu) of (5) from M: -(m22 v + m23 r) r, m11 u r, (m22 v + m23 r) u - m11 u v (the
    # symmetric part of M: the paper's C uses m23 in both places).
    terms: dict[tuple[int, int], tuple[float, float, float]] = {}
    for ch, kind, amp, omega, phase in s.terms:
        key = (int(ch), int(kind))
        assert key not in terms, "one sine and one cosine per channel"
        terms[key] = (float(amp), float(omega), float(phase))
    dist: list[float] = []
    for ch in range(3):
        dist += [*terms[(ch, 0)], *terms[(ch, 1)]]
    return (
        float(m[0, 0]),
        float(m[1, 1]),
        float(m[1, 2]),
        float(m[2, 1]),
        float(m[2, 2]),
        *map(float, minv.reshape(-1)),
        float(dl[0, 0]),
        float(dl[1, 1]),
        float(dl[1, 2]),
        float(dl[2, 1]),
        float(dl[2, 2]),
        *map(float, s.k),
        *map(float, s.eps),
        1.0 / s.delta,
        *map(float, np.diag(hinv)),
        *map(float, lo.reshape(-1)),
        *map(float, s.bias),
        *dist,
    )


def numba_tight_kernel():
    """The tight kernel (compiled on first use; call once before timing)."""
    global _numba_tight
    if _numba_tight is None:
        _numba_tight = _build_numba_tight()
    return _numba_tight


def numba_tight(s: Setup) -> FloatArray:
    """The closed loop as a numba user writes it at best: scalar code, SET1 and d(t) evaluated
    inline at each stage, the state in scalars, every step recorded (21 signals)."""
    kernel = numba_tight_kernel()
    n_full = math.floor(s.t_final / s.dt + 1e-9)
    extra = 1 if s.t_final - n_full * s.dt > 1e-9 * s.dt else 0
    rec = np.empty((n_full + extra + 1, 21))
    return np.array(kernel(s.dt, s.t_final, s.x0, tight_params(s), rec))


def scipy_solve_ivp_paper_step(s: Setup) -> FloatArray:
    """``solve_ivp`` (RK45) with its step bounded by the paper's ``dt``."""
    return scipy_solve_ivp(s, max_step=s.dt)


def scipy_solve_ivp_core_set1(s: Setup) -> FloatArray:
    """:func:`scipy_solve_ivp` with usvcore's ``SET1.evaluate`` (the core's code) in the
    right-hand side instead of :class:`NumpySet1`: how much of that route is the trajectory."""
    import dataclasses

    return scipy_solve_ivp(dataclasses.replace(s, trajectory=usvcore.get_trajectory("SET1")))


def numba_kernel():
    """The compiled kernel (compiled on first use; call once before timing)."""
    global _numba_kernel
    if _numba_kernel is None:
        _numba_kernel = _build_numba()
    return _numba_kernel


def numba_rk4(s: Setup) -> FloatArray:
    """Scalar closed loop compiled by numba; records 21 signals per step like usvcore does."""
    kernel = numba_kernel()
    starts, ref = sampled_reference(s)
    rec = np.empty((starts.size, 21))
    return kernel(
        starts,
        ref,
        s.x0,
        s.m,
        s.minv,
        s.d_lin,
        s.k,
        s.eps,
        s.delta,
        s.hinv,
        s.l_obs,
        s.bias,
        s.terms,
        rec,
    )


def usvcore_route(s: Setup) -> FloatArray:
    """``usvcore.simulate`` with the paper's settings."""
    res = usvcore.simulate("SET1", "dobsmc", dt=s.dt, t_final=s.t_final)
    m = res.miac()
    return np.array([m["x"], m["y"], m["psi"]])

"""The closed loop of a recorded C3 run, as :func:`usvcore.certify` reads it: V_s, V_d and V_m
of (27), (33) and the terms of (35)-(40) along the records (:class:`_Loop`), and the numerical
tools the checks use (finite differences of the records, the reference's discontinuities, the
drift of an integrated derivative). :mod:`usvcore.stability`'s docstring says how the paper's
quantities are read.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ._design_certificates import _gamma_matrix
from .controllers import DobSmc
from .errors import ConfigurationError
from .simulation import SimulationResult
from .vessel import Vessel

FloatArray = NDArray[np.float64]


def _readonly(a: ArrayLike) -> NDArray[Any]:
    out = np.array(a)
    out.setflags(write=False)
    return out


def _rotate(psi: FloatArray, v: FloatArray) -> FloatArray:
    """``R(psi) v`` row by row, R of (2)."""
    c, s = np.cos(psi), np.sin(psi)
    return np.column_stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1], v[:, 2]])


def _coriolis_times(vessel: Vessel, nu: FloatArray, x: FloatArray) -> FloatArray:
    """``C(nu) x`` row by row. C of (5) is linear in nu, ``C(nu) = sum_k nu_k C(e_k)``, so the
    three matrices :meth:`usvcore.Vessel.coriolis` (the core's C) gives for the unit
    velocities are all that is needed."""
    basis = np.array([vessel.coriolis(e) for e in np.eye(3)])  # (k, i, j) = C(e_k)[i, j]
    return np.einsum("nk,kij,nj->ni", nu, basis, x)


def _quad(x: FloatArray, a: FloatArray, y: FloatArray) -> FloatArray:
    return np.einsum("ni,ij,nj->n", x, a, y)


def _disturbance_rate(result: Any) -> FloatArray:
    """``d'(t)`` at the recorded times: analytic for a usvcore Disturbance, else differenced."""
    t = np.asarray(result.t, dtype=np.float64)
    terms = getattr(getattr(result, "disturbance_model", None), "terms", None)
    if terms is None:
        return np.gradient(np.asarray(result.disturbance, dtype=np.float64), t, axis=0)
    out = np.zeros((t.size, 3))
    for ch, kind, amp, omega, phase in np.asarray(terms, dtype=np.float64):
        arg = omega * t + phase
        out[:, int(ch)] += amp * omega * (np.cos(arg) if kind == 0.0 else -np.sin(arg))
    return out


def _finite_difference(t: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(D_h, |D_2h - D_h|)``: central differences and their error indicator."""
    n = t.size
    if n < 5:
        raise ConfigurationError(f"result: certify needs at least 5 recorded samples, got {n}")
    d_h = np.gradient(v, t, edge_order=2)
    d_2h = np.empty(n)
    d_2h[2:-2] = (v[4:] - v[:-4]) / (t[4:] - t[:-4])
    d_2h[:2] = d_2h[2]
    d_2h[-2:] = d_2h[-3]
    err = np.abs(d_2h - d_h)
    err[:2] = np.maximum(err[:2], err[2])
    err[-2:] = np.maximum(err[-2:], err[-3])
    return d_h, err


def _discontinuities(result: Any) -> list[tuple[float, float, int]]:
    """``(time, jump, j)`` of the jumps of ``eta_d'`` (and of heading-error wraps) in the run.

    The jump lies between samples ``j`` and ``j + 1``. Reference jumps are found at the
    trajectory's ``breakpoints``; the sample pair is the one with the largest change of
    ``eta_d'`` next to the breakpoint.
    """
    traj = getattr(result, "trajectory", None)
    breaks = getattr(traj, "breakpoints", None)
    t = np.asarray(result.t, dtype=np.float64)
    dot = np.asarray(result.eta_d_dot, dtype=np.float64)
    rows: list[tuple[float, float, int]] = []
    if traj is not None and breaks is not None:
        for tb in np.atleast_1d(np.asarray(breaks, dtype=np.float64)):
            if not t[0] < tb < t[-1]:
                continue
            h = 1e-7 * max(1.0, abs(tb))
            _, ref_dot, _ = traj.evaluate(np.array([tb - h, tb + h]))
            jump = float(np.linalg.norm(ref_dot[1] - ref_dot[0]))
            if jump <= 1e-5:
                continue
            i = int(np.searchsorted(t, tb))
            lo, hi = max(0, i - 2), min(t.size - 1, i + 2)
            steps = np.linalg.norm(np.diff(dot[lo : hi + 1], axis=0), axis=1)
            rows.append((float(tb), jump, lo + int(np.argmax(steps))))
    # A wrap of the heading error by 2 pi makes K e jump as well.
    de = np.abs(np.diff(np.asarray(result.error, dtype=np.float64)[:, 2]))
    for j in np.flatnonzero(de > np.pi):
        rows.append((float(t[j + 1]), float(de[j]), int(j)))
    return sorted(rows)


def _integrated_drift(
    t: FloatArray, v: FloatArray, v_dot: FloatArray, cuts: NDArray[np.bool_]
) -> float:
    """``max |v(t) - v(t_a) - int_{t_a}^t v_dot|`` (trapezoidal) over the pieces between cuts."""
    inc = 0.5 * (v_dot[1:] + v_dot[:-1]) * np.diff(t) - np.diff(v)
    inc[cuts] = 0.0
    drift = np.concatenate([[0.0], np.cumsum(inc)])
    # Restart the accumulation after every cut.
    starts = np.concatenate([[0], np.flatnonzero(cuts) + 1])
    base = np.repeat(drift[starts], np.diff(np.concatenate([starts, [t.size]])))
    return float(np.abs(drift - base).max())


def _stretches(in_layer: NDArray[np.bool_], cuts: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Maximal index ranges ``[a, b]`` in the layer with no cut between consecutive samples.

    ``cuts[i]`` is True when a discontinuity lies between samples ``i`` and ``i + 1``.
    """
    out: list[tuple[int, int]] = []
    a: int | None = None
    for i, inside in enumerate(in_layer):
        if not inside:
            if a is not None:
                out.append((a, i - 1))
                a = None
        elif a is None:
            a = i
        elif cuts[i - 1]:
            out.append((a, i - 1))
            a = i
    if a is not None:
        out.append((a, in_layer.size - 1))
    return out


def _gen_min_eig(a: FloatArray, b: FloatArray) -> float:
    return float(scipy.linalg.eigh((a + a.T) / 2.0, b, eigvals_only=True).min())


def _fmt_times(times: FloatArray) -> str:
    if times.size == 0:
        return "none"
    return f"{times.size} samples in [{times.min():.4g}, {times.max():.4g}] s"


@dataclass(frozen=True)
class _Loop:
    """The matrices of the run's C3 and the series of (33)-(40) along its records."""

    t: FloatArray
    psi: FloatArray
    m: FloatArray
    ms: FloatArray
    m_inv: FloatArray
    h: FloatArray
    p: FloatArray
    eps: FloatArray
    delta: float
    gam: FloatArray
    s: FloatArray
    d_tilde: FloatArray
    d_dot: FloatArray
    v_s: FloatArray
    v_d: FloatArray
    v_m: FloatArray
    s_norm: FloatArray
    in_layer: NDArray[np.bool_]
    vm_dot: FloatArray
    fd_err: FloatArray
    mrm_d: FloatArray
    c_s: FloatArray
    b_res: FloatArray
    a_mat: FloatArray
    vm_dot_derived: FloatArray
    vm_dot_paper: FloatArray


def _loop(result: SimulationResult, ctrl: DobSmc, gamma: ArrayLike | None) -> _Loop:
    """V_s, V_d, V_m of (27), (33) and the terms of (35)-(40) along the run."""
    m = np.asarray(result.vessel.mass_matrix(), dtype=np.float64)
    ms = (m + m.T) / 2.0
    m_inv = np.asarray(np.linalg.inv(m), dtype=np.float64)
    h = np.asarray(ctrl.h, dtype=np.float64)
    p = h.T @ ms @ h
    k = np.asarray(ctrl.k, dtype=np.float64)
    eps = np.asarray(ctrl.epsilon, dtype=np.float64)
    delta = float(ctrl.delta)
    gam = h + h.T if gamma is None else _gamma_matrix(gamma)

    t = np.asarray(result.t, dtype=np.float64)
    psi = np.asarray(result.eta, dtype=np.float64)[:, 2]
    nu = np.asarray(result.nu, dtype=np.float64)
    r_nu = _rotate(psi, nu)
    s = k * np.asarray(result.error, dtype=np.float64) + r_nu - np.asarray(result.eta_d_dot)
    d_hat = np.asarray(result.disturbance_estimate)
    d_tilde = np.asarray(result.disturbance, dtype=np.float64) - d_hat
    d_dot = _disturbance_rate(result)

    v_s = 0.5 * _quad(s, ms, s)
    v_d = _quad(d_tilde, p, d_tilde)
    v_m = v_s + v_d
    s_norm = np.linalg.norm(s, axis=1)
    vm_dot, fd_err = _finite_difference(t, v_m)

    # Terms of (35)-(40).
    r_minv_d = _rotate(psi, d_tilde @ m_inv.T)  # R M^-1 d~
    mrm_d = r_minv_d @ m.T  # M R M^-1 d~
    c_s = _coriolis_times(result.vessel, nu, s)
    sat = np.clip(s / delta, -1.0, 1.0)
    if ctrl.form == "printed":
        a_sat = eps * (sat @ m_inv.T)  # eps M^-1 sat(s)
        b_res = k * r_nu - _rotate(psi, k * nu)  # (K R - R K) nu
        a_mat = np.diag(eps) @ m_inv
    else:
        a_sat = (eps * sat) @ m_inv.T  # M^-1 eps sat(s)
        b_res = np.zeros_like(s)
        a_mat = m_inv @ np.diag(eps)
    s_dot = -a_sat - c_s @ m_inv.T + r_minv_d + b_res
    g_mat = m_inv.T @ ms
    vd_dot_derived = -_quad(d_tilde, g_mat @ h + h.T @ g_mat.T, d_tilde) + 2.0 * _quad(
        d_tilde, p, d_dot
    )
    vm_dot_paper = np.einsum("ni,ni->n", s, -eps * sat - c_s + mrm_d) - _quad(
        d_tilde, h + h.T, d_tilde
    )
    return _Loop(
        t=t,
        psi=psi,
        m=m,
        ms=ms,
        m_inv=m_inv,
        h=h,
        p=p,
        eps=eps,
        delta=delta,
        gam=gam,
        s=s,
        d_tilde=d_tilde,
        d_dot=d_dot,
        v_s=v_s,
        v_d=v_d,
        v_m=v_m,
        s_norm=s_norm,
        in_layer=s_norm <= delta,
        vm_dot=vm_dot,
        fd_err=fd_err,
        mrm_d=mrm_d,
        c_s=c_s,
        b_res=b_res,
        a_mat=a_mat,
        vm_dot_derived=_quad(s, ms, s_dot) + vd_dot_derived,
        vm_dot_paper=vm_dot_paper,
    )

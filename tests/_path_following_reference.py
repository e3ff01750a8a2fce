"""Independent numpy reference of a path-following closed loop (issue 24), for
``test_path_following*.py``.

Written from the equations of the issue and the module docs (``rust/core/src/guidance/``,
``controller/surge_heading/``, ``docs/surge_heading.md``), sharing no code with ``usvcore``; the
vessel model (4)-(6) with the CyberShip II damping and the current's relative-velocity plant are
``reference_loop``'s (themselves independent of the core).

Conventions: NED, ``x`` north, ``y`` east, ``psi`` from north, clockwise positive.

- Waypoint path, leg ``k`` from ``p_k`` at the path angle ``pi_p = atan2(dy, dx)``:
  ``s = (x - x_k) cos pi_p + (y - y_k) sin pi_p``, ``e = -(x - x_k) sin pi_p + (y - y_k) cos pi_p``;
  leg ``k`` is left when ``L_k - s <= R`` (applied as often as it holds, once per step at the
  step's start); past the last leg the last leg's line from the last waypoint, at the last
  speed (``"hold"``) or 0 (``"stop"``).
- ``Delta = Delta_0 + T_Delta hypot(u, v)``. LOS ``psi_d = pi_p - atan(e / Delta)``; ILOS
  ``psi_d = pi_p - atan((e + kappa e_int) / Delta)``, ``e_int' = Delta e / (Delta^2 + (e + kappa
  e_int)^2)``; ALOS ``psi_d = pi_p - beta_hat - atan(e / Delta)``, ``beta_hat' = gamma Delta e /
  sqrt(Delta^2 + e^2)``.
- Heading filter ``psi_f' = r_f``, ``r_f' = wn^2 wrap(psi_d - psi_f) - 2 zeta wn r_f``, starting
  at ``(psi0, 0)``; the law tracks ``(psi_f, r_f, r_f')``, without a filter ``(psi_d, 0, 0)``.
- PID: ``X = m11 u_d' + d11(nu_d) u_d - kp_u e_u - ki_u z_u``, ``N = m33 r_d' + d33(nu_d) r_d -
  (kp_psi e_psi + kd_psi e_r + ki_psi z_psi)``, ``nu_d = (u_d, 0, r_d)``, ``z' = (e_u, e_psi)``.
- DOB-SMC on surge and yaw: ``m_r = 1 / (M^-1)_33``, ``mu = m32 / m22``, ``k_N = 1 - mu y``
  (``y = Y / N``), ``f = (C(nu) + D(nu)) nu``, ``f_a = (f_1, f_3 - mu f_2)``, ``d_hat = Z + (u /
  h_u, r / h_psi)``, ``s_u = u - u_d``, ``s_psi = e_r + k e_psi``, ``X = m11 u_d' + f_u - d_hat_X -
  eps_u sat(s_u / delta_u)``, ``N_e = m_r (r_d' - k e_r) + f_N - d_hat_N - eps_psi sat(s_psi /
  delta_psi)``, ``N = N_e / k_N``, ``Z' = L (f_a - tau_a - d_hat)`` with ``L = diag(1 / (h_u m11),
  1 / (h_psi m_r))`` and ``tau_a = (X, N - mu Y)`` of the force the plant got.
- The command ``(X, -N / x_delta, N)`` with a water-jet, ``(X, 0, N)`` without; the plant
  ``eta' = R(psi) nu``, ``nu' = nu_c' + M^-1 (tau - (C + D)(nu_r) nu_r)``, ``nu_r = nu - nu_c``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import reference_loop as rl


def wrap(a: float) -> float:
    """``a`` wrapped to ``(-pi, pi]``."""
    return float(rl.wrap_angle(a))


def vessel_params(d: dict[str, float]) -> rl.VesselParams:
    """``reference_loop``'s vessel from ``usvcore.Vessel.to_dict()``'s numbers."""
    names = {f for f in rl.VesselParams.__dataclass_fields__ if f != "coriolis"}
    kw = {k: float(v) for k, v in d.items() if k in names}
    kw["izz"] = float(d["iz"])
    return rl.VesselParams(**kw)


class Model:
    """``M``, ``M^-1`` and ``(C(nu) + D(nu)) nu`` of a vessel."""

    def __init__(self, p: rl.VesselParams) -> None:
        self.p = p
        self.M = rl.mass_matrix(p)
        self.Minv = np.linalg.inv(self.M)

    def forces(self, nu: np.ndarray) -> np.ndarray:
        return rl.coriolis(nu, self.p, self.M) @ nu + rl.damping(self.p, nu) @ nu

    def damping_forces(self, nu: np.ndarray) -> np.ndarray:
        return rl.damping(self.p, nu) @ nu


class WaypointPath:
    """Straight legs between waypoints with a switch radius (module doc)."""

    def __init__(
        self, waypoints: Any, speed: Any = 1.0, switch_radius: float = 0.0, after_last="hold"
    ) -> None:
        w = np.asarray(waypoints, dtype=float)
        n = len(w) - 1
        self.speed = np.broadcast_to(np.asarray(speed, dtype=float), (n,))
        self.legs: list[tuple[float, float, float, float, float]] = []  # x0, y0, pi_p, L, s0
        s0 = 0.0
        for k in range(n):
            dx, dy = w[k + 1] - w[k]
            length = math.hypot(dx, dy)
            self.legs.append((w[k, 0], w[k, 1], math.atan2(dy, dx), length, s0))
            s0 += length
        self.end = w[-1]
        self.R = switch_radius
        self.after_last = after_last

    @staticmethod
    def _project(x0: float, y0: float, pi_p: float, x: float, y: float) -> tuple[float, float]:
        c, s = math.cos(pi_p), math.sin(pi_p)
        return (x - x0) * c + (y - y0) * s, -(x - x0) * s + (y - y0) * c

    def locate(self, leg: int, x: float, y: float) -> tuple[float, float, float, float]:
        """``(pi_p, s_total, e, speed)`` of ``(x, y)`` on leg ``leg`` (or past the last)."""
        n = len(self.legs)
        if leg < n:
            x0, y0, pi_p, _, s0 = self.legs[leg]
            s, e = self._project(x0, y0, pi_p, x, y)
            return pi_p, s0 + s, e, float(self.speed[leg])
        _, _, pi_p, length, s0 = self.legs[-1]
        s, e = self._project(self.end[0], self.end[1], pi_p, x, y)
        v = float(self.speed[-1]) if self.after_last == "hold" else 0.0
        return pi_p, s0 + length + s, e, v

    def advance(self, leg: int, x: float, y: float) -> int:
        """The switching rule ``L_k - s <= R``, as often as it holds."""
        while leg < len(self.legs):
            x0, y0, pi_p, length, _ = self.legs[leg]
            s, _ = self._project(x0, y0, pi_p, x, y)
            if length - s <= self.R:
                leg += 1
            else:
                break
        return leg


@dataclass(frozen=True)
class Guidance:
    """``kind`` in ``"los"``, ``"ilos"`` (``gain`` kappa), ``"alos"`` (``gain`` gamma)."""

    kind: str
    lookahead: float
    gain: float = 0.0
    lookahead_time: float = 0.0
    state0: float = 0.0

    def heading(self, pi_p: float, e: float, sog: float, z: float) -> tuple[float, float]:
        d = self.lookahead + self.lookahead_time * sog
        if self.kind == "los":
            return wrap(pi_p - math.atan(e / d)), 0.0
        if self.kind == "ilos":
            q = e + self.gain * z
            return wrap(pi_p - math.atan(q / d)), d * e / (d * d + q * q)
        return wrap(pi_p - z - math.atan(e / d)), self.gain * d * e / math.sqrt(d * d + e * e)


@dataclass(frozen=True)
class Pid:
    kp_u: float = 13.2
    ki_u: float = 6.45
    kp_psi: float = 10.0
    kd_psi: float = 12.0
    ki_psi: float = 1.0
    feedforward: bool = True

    def z0(self, nu: np.ndarray) -> np.ndarray:
        return np.zeros(2)

    def control(self, model: Model, y: float, nu, psi, ref, z):
        u_d, psi_d, r_d, r_d_dot = ref
        e_u, e_psi, e_r = nu[0] - u_d, wrap(psi - psi_d), nu[2] - r_d
        x_ff = n_ff = 0.0
        if self.feedforward:
            dn = model.damping_forces(np.array([u_d, 0.0, r_d]))
            x_ff, n_ff = dn[0], model.M[2, 2] * r_d_dot + dn[2]
        x = x_ff - self.kp_u * e_u - self.ki_u * z[0]
        n = n_ff - (self.kp_psi * e_psi + self.kd_psi * e_r + self.ki_psi * z[1])
        return x, n, lambda applied: np.array([e_u, e_psi])


@dataclass(frozen=True)
class DobSmc:
    k: float = 1.0
    epsilon_u: float = 5.0
    epsilon_psi: float = 2.0
    delta_u: float = 0.2
    delta_psi: float = 0.4
    h_u: float = 0.04
    h_psi: float = 0.2
    d_hat0_u: float = 0.0
    d_hat0_psi: float = 0.0

    def z0(self, nu: np.ndarray) -> np.ndarray:
        return np.array([self.d_hat0_u - nu[0] / self.h_u, self.d_hat0_psi - nu[2] / self.h_psi])

    def control(self, model: Model, y: float, nu, psi, ref, z):
        u_d, psi_d, r_d, r_d_dot = ref
        M = model.M
        m11, m_r, mu = M[0, 0], 1.0 / model.Minv[2, 2], M[2, 1] / M[1, 1]
        k_n = 1.0 - mu * y
        f = model.forces(nu)
        f_a = np.array([f[0], f[2] - mu * f[1]])
        d_hat = np.array([z[0] + nu[0] / self.h_u, z[1] + nu[2] / self.h_psi])
        e_psi, e_r = wrap(psi - psi_d), nu[2] - r_d
        s_u, s_psi = nu[0] - u_d, e_r + self.k * e_psi
        sat_u = min(max(s_u / self.delta_u, -1.0), 1.0)
        sat_psi = min(max(s_psi / self.delta_psi, -1.0), 1.0)
        x = f_a[0] - d_hat[0] - self.epsilon_u * sat_u
        n_e = m_r * (r_d_dot - self.k * e_r) + f_a[1] - d_hat[1] - self.epsilon_psi * sat_psi
        gain = np.array([1.0 / (self.h_u * m11), 1.0 / (self.h_psi * m_r)])

        def z_dot(applied: np.ndarray) -> np.ndarray:
            tau_a = np.array([applied[0], applied[2] - mu * applied[1]])
            return gain * (f_a - tau_a - d_hat)

        return x, n_e / k_n, z_dot


@dataclass
class Run:
    t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray
    path: np.ndarray  # [e, s_total, leg, psi_d]
    eta_d: np.ndarray
    tau: np.ndarray
    z: np.ndarray


def simulate(
    path: WaypointPath,
    guidance: Guidance,
    law: Any,
    vessel: rl.VesselParams,
    x0: Any,
    *,
    t_final: float,
    dt: float,
    heading_filter: tuple[float, float] | None = None,
    x_delta: float | None = None,
    current: rl.ReferenceCurrent | None = None,
) -> Run:
    """The closed loop by classic RK4; records at each step's start (after the leg switch)
    and at ``t_final`` (module doc)."""
    model = Model(vessel)
    y = 0.0 if x_delta is None else -1.0 / x_delta
    x0 = np.asarray(x0, dtype=float)
    eta0, nu0 = x0[:3], x0[3:]
    f0 = [eta0[2], 0.0] if heading_filter else [0.0, 0.0]
    state = np.concatenate([eta0, nu0, [guidance.state0], f0, law.z0(nu0)])
    leg = path.advance(0, eta0[0], eta0[1])

    def rhs(x: np.ndarray, leg: int):
        eta, nu = x[:3], x[3:6]
        pi_p, s_tot, e, speed = path.locate(leg, eta[0], eta[1])
        psi_d, g_dot = guidance.heading(pi_p, e, math.hypot(nu[0], nu[1]), x[6])
        if heading_filter:
            wn, zeta = heading_filter
            r_dot = wn * wn * wrap(psi_d - x[7]) - 2.0 * zeta * wn * x[8]
            ref, f_dot = (speed, x[7], x[8], r_dot), [x[8], r_dot]
        else:
            ref, f_dot = (speed, psi_d, 0.0, 0.0), [0.0, 0.0]
        X, N, z_dot = law.control(model, y, nu, eta[2], ref, x[9:11])
        tau = np.array([X, y * N, N])
        psi = eta[2]
        if current is None:
            nu_r, nu_c_dot = nu, np.zeros(3)
        else:
            nu_r, nu_c_dot = nu - current.body(psi), current.body_rate(psi, nu[2])
        nu_dot = nu_c_dot + model.Minv @ (tau - model.forces(nu_r))
        dx = np.concatenate([rl.rotation(psi) @ nu, nu_dot, [g_dot], f_dot, z_dot(tau)])
        c, s = math.cos(pi_p), math.sin(pi_p)
        eta_d = [eta[0] + e * s, eta[1] - e * c, psi_d]
        return dx, ([e, s_tot, leg, psi_d], eta_d, tau)

    steps = rl.time_steps(t_final, dt)
    ts, rows = [0.0], []
    states = []
    for _, h in steps:
        leg = path.advance(leg, state[0], state[1])
        k1, rec = rhs(state, leg)
        states.append(state.copy())
        rows.append(rec)
        k2, _ = rhs(state + 0.5 * h * k1, leg)
        k3, _ = rhs(state + 0.5 * h * k2, leg)
        k4, _ = rhs(state + h * k3, leg)
        state = state + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        ts.append(ts[-1] + h)
    _, rec = rhs(state, leg)
    states.append(state.copy())
    rows.append(rec)
    xs = np.array(states)
    return Run(
        t=np.array(ts),
        eta=xs[:, :3],
        nu=xs[:, 3:6],
        path=np.array([r[0] for r in rows]),
        eta_d=np.array([r[1] for r in rows]),
        tau=np.array([r[2] for r in rows]),
        z=xs[:, 6:],
    )

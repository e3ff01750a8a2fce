"""An LQR designed with python-control on the linear model, closing the loop on ``usvcore.Plant``,
against the paper's C3 (``"dobsmc"``) on the same path (SET1) under the same disturbance (43).

The design model is ``usvcore.linearize("paper", 3.0).to_statespace("body_with_pose")``: the
vessel linearised at the straight run at 3 m/s, states ``[x_e, y_e, psi, u, v, r]`` (the pose
relative to a straight line, and the body velocity, as deviations) and inputs ``[X, Y, N]``,
the body force the plant takes. ``control.lqr`` adds integral action on the three pose errors
(the disturbance (43) has a bias of 15 N, 17 N, 19 N m, which a pure state feedback would leave
as an offset).

The law, every control period ``T_c``, with the reference ``eta_d(t)`` of SET1:

- the pose error in the reference's frame: ``[x_e, y_e] = R(psi_d)^T ([x, y] - [x_d, y_d])``,
  ``psi_e = wrap(psi - psi_d)``, and the velocity error ``nu - nu_d`` with
  ``nu_d = R(psi_d)^T eta_d-dot``: the straight-line design applied along the curved path, the
  frame turning with the reference;
- ``tau = tau_ff - K [x_e, y_e, psi_e, nu - nu_d, z]``, ``z-dot = [x_e, y_e, psi_e]``, with the
  feedforward ``tau_ff = M nu_d-dot + C(nu_d) nu_d + D(nu_d) nu_d`` of the vessel's model (the
  force that holds the reference without disturbance; ``[T0, 0, 0]`` on a straight leg).

The force is held over each period (zero-order hold) and the plant stepped by RK4 at
``dt = 1 ms``, recording every step, so MIAC (44) is taken over every RK4 step as
``SimulationResult.miac`` takes it. C3 runs through ``usvcore.simulate`` twice: sampled at the
same period (``SampledControl``) and continuous (the paper's setting). Run it:

    python examples/lqr_on_plant.py

It prints the LQR's gains, closed-loop poles and a table of MIAC (44) and RMS errors of the
three runs (``eta - eta_d`` in the earth frame, heading wrapped). It needs python-control
(``pip install control``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import usvcore
from usvcore.tables import Table

try:
    import control
except ImportError as exc:  # an optional dependency of usvcore
    raise SystemExit(f"this example needs python-control: pip install control ({exc})") from None

U0 = 3.0  # design speed (m/s): SET1's
PERIOD = 0.002  # control period T_c (s)
DT = 1e-3  # RK4 step (s)

#: Bryson's rule: the largest deviation of each state, integral and input one accepts.
STATE_SCALE = (0.05, 0.05, 0.02, 0.2, 0.2, 0.2)  # x_e, y_e (m), psi (rad), u, v (m/s), r (rad/s)
INTEGRAL_SCALE = (0.02, 0.02, 0.01)  # z of x_e, y_e (m s), psi (rad s)
INPUT_SCALE = (40.0, 60.0, 40.0)  # X, Y (N), N (N m)


@dataclass(frozen=True)
class Design:
    """The LQR: gain ``K`` (3, 9) on ``[x_e, y_e, psi, u, v, r, z_x, z_y, z_psi]`` and the
    closed-loop poles of the design model (1/s)."""

    K: np.ndarray
    poles: np.ndarray
    plant: control.StateSpace


def design(u0: float = U0) -> Design:
    """``control.lqr`` on the body-force model with the pose, with integral action on the pose."""
    lin = usvcore.linearize("paper", u0)
    sys_ = lin.to_statespace("body_with_pose")
    assert sys_.input_labels == ["X", "Y", "N"]  # the force Plant.step takes
    pose = sys_.C[:3]  # x_e, y_e, psi: the outputs to integrate
    q = np.diag(1.0 / np.square([*STATE_SCALE, *INTEGRAL_SCALE]))
    r = np.diag(1.0 / np.square(INPUT_SCALE))
    k, _, poles = control.lqr(sys_, q, r, integral_action=pose)
    return Design(K=np.asarray(k), poles=np.asarray(poles), plant=sys_)


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def reference(traj: usvcore.Trajectory, times: np.ndarray, vessel: usvcore.Vessel):
    """``eta_d`` (n, 3), ``nu_d`` (n, 3) and the feedforward ``tau_ff`` (n, 3) at ``times``."""
    eta_d, eta_d_dot, eta_d_ddot = traj.evaluate(times)
    c, s = np.cos(eta_d[:, 2]), np.sin(eta_d[:, 2])
    r_d = eta_d_dot[:, 2]
    nu_d = np.column_stack(
        [c * eta_d_dot[:, 0] + s * eta_d_dot[:, 1], -s * eta_d_dot[:, 0] + c * eta_d_dot[:, 1], r_d]
    )
    # d/dt (R(psi_d)^T eta_d-dot): the rotated acceleration plus the frame's turn.
    nu_d_dot = np.column_stack(
        [
            c * eta_d_ddot[:, 0] + s * eta_d_ddot[:, 1] + r_d * nu_d[:, 1],
            -s * eta_d_ddot[:, 0] + c * eta_d_ddot[:, 1] - r_d * nu_d[:, 0],
            eta_d_ddot[:, 2],
        ]
    )
    m = vessel.mass_matrix()
    tau_ff = np.array(
        [
            m @ a + (vessel.coriolis(n) + vessel.damping(n)) @ n
            for n, a in zip(nu_d, nu_d_dot, strict=True)
        ]
    )
    return eta_d, nu_d, tau_ff


def lqr_run(gains: Design, t_final: float | None = None, trajectory: str = "SET1") -> dict:
    """The LQR on ``usvcore.Plant`` (paper vessel, disturbance (43)): ``t`` (every RK4 step),
    ``eta``, ``error`` (``eta - eta_d``, heading wrapped) and the held ``tau`` per step."""
    traj = usvcore.get_trajectory(trajectory)
    tf = traj.t_final if t_final is None else t_final
    m = round(PERIOD / DT)  # RK4 steps per control period
    k_final = math.floor(tf / PERIOD + 1e-9)
    times = np.arange(k_final * m + 1) * DT  # every RK4 step's time, as the plant counts it
    plant = usvcore.Plant("paper", "paper", dt=DT, seed=0)
    eta_d, nu_d, tau_ff = reference(traj, times, plant.vessel)
    state = plant.reset(traj.eta0, traj.nu0)
    z = np.zeros(3)
    eta = [state[:3]]
    forces = []
    for k in range(k_final):
        i = k * m
        c, s = math.cos(eta_d[i, 2]), math.sin(eta_d[i, 2])
        dx, dy = state[0] - eta_d[i, 0], state[1] - eta_d[i, 1]
        pose = np.array([c * dx + s * dy, -s * dx + c * dy, _wrap(state[2] - eta_d[i, 2])])
        tau = tau_ff[i] - gains.K @ np.concatenate([pose, state[3:] - nu_d[i], z])
        z += PERIOD * pose  # the integrators, Euler over the period
        for _ in range(m):
            state = plant.step(tau)
            eta.append(state[:3])
            forces.append(tau)
        if plant.status != "ok":
            raise RuntimeError(f"the LQR loop diverged: {plant.status_reason}")
    eta_arr = np.array(eta)
    error = eta_arr - eta_d
    error[:, 2] = _wrap(error[:, 2])
    return {"t": times, "eta": eta_arr, "error": error, "tau": np.array(forces)}


def metrics(t: np.ndarray, error: np.ndarray) -> dict[str, float]:
    """MIAC (44), ``1/(t_f - t_0) integral |e| dt``, and the RMS error,
    ``sqrt(1/(t_f - t_0) integral e^2 dt)``, of x (m), y (m), psi (rad), by the trapezoidal
    rule over the samples ``t``."""
    span = t[-1] - t[0]
    out = {}
    for j, name in enumerate(("x", "y", "psi")):
        e = error[:, j]
        out[f"miac_{name}"] = float(np.trapezoid(np.abs(e), t) / span)
        out[f"rms_{name}"] = float(math.sqrt(np.trapezoid(e * e, t) / span))
    return out


def compare(t_final: float | None = None) -> tuple[Design, Table]:
    """The three runs on SET1 over the same span; a table of their metrics."""
    gains = design()
    ours = lqr_run(gains, t_final)
    t_end = float(ours["t"][-1])
    rows = [("LQR on Plant, T_c = 2 ms", metrics(ours["t"], ours["error"]))]
    for label, sampling in (("C3, T_c = 2 ms", usvcore.SampledControl(PERIOD)), ("C3", None)):
        res = usvcore.simulate("SET1", "dobsmc", t_final=t_end, dt=DT, sampling=sampling)
        got = metrics(res.t, res.error)
        got.update({f"miac_{k}": v for k, v in res.miac().items()})  # every RK4 step
        rows.append((label, got))
    keys = ("miac_x", "miac_y", "miac_psi", "rms_x", "rms_y", "rms_psi")
    table = Table(
        columns=(
            "controller",
            "MIAC x (m)",
            "MIAC y (m)",
            "MIAC psi (rad)",
            "RMS x (m)",
            "RMS y (m)",
            "RMS psi (rad)",
        ),
        rows=tuple((label, *(got[k] for k in keys)) for label, got in rows),
        title=f"SET1 under the disturbance (43), 0 to {t_end:.3f} s, RK4 dt = 1 ms",
        digits=3,
    )
    return gains, table


def main(t_final: float | None = None) -> Table:
    start = time.perf_counter()
    gains, table = compare(t_final)
    took = time.perf_counter() - start
    print("LQR gain K on [x_e, y_e, psi, u, v, r, z_x, z_y, z_psi] (rows X, Y, N):")
    print(np.array2string(gains.K, precision=3, suppress_small=True, max_line_width=100))
    slowest = gains.poles[np.argmax(gains.poles.real)]
    print(f"closed-loop poles of the design model: slowest {slowest:.3g} 1/s")
    print()
    print(table)
    print(f"\n({took:.1f} s for the three runs)")
    return table


if __name__ == "__main__":
    main()

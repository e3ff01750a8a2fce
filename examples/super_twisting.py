"""A law none of the built-ins is: super-twisting sliding-mode control (a second-order sliding
mode, continuous control without C3's boundary layer or observer), written as a numba
``cfunc`` and run as a ``usvcore.CompiledLaw``; compared with C3 on SET1 and SET2 under the
paper's disturbance (43), by MIAC (44) and control effort.

    python examples/super_twisting.py

With the sliding variable of (15), ``s = K e + e-dot``, the nominal-model part

    tau = (C + D) nu + M R^T (eta_d-ddot - R-dot nu - K e-dot + v)

gives ``s-dot = v + R M^-1 d``; the super-twisting algorithm (Levant) sets, per channel,

    v = -k1 |s|^(1/2) sign(s) + w,   w-dot = -k2 sign(s)

(the law's three states are ``w``), which drives ``s`` to zero in finite time against a
disturbance whose rate is bounded, without estimating it.
"""

from __future__ import annotations

import math

import numpy as np
import usvcore
from numba import carray, cfunc

# params: M (9), D (9, linear damping), K (3), k1 (3), k2 (3)
N_PARAMS = 27


@cfunc(usvcore.LAW_SIGNATURE, nopython=True)
def sta_cfunc(t, eta_, nu_, ref_, z_, p_, tau_, z_dot_, d_hat_):  # noqa: ARG001
    eta = carray(eta_, 3)
    nu = carray(nu_, 3)
    ref = carray(ref_, 9)
    w = carray(z_, 3)
    p = carray(p_, N_PARAMS)
    tau = carray(tau_, 3)
    w_dot = carray(z_dot_, 3)
    m = p[0:9]
    dm = p[9:18]
    k = p[18:21]
    k1 = p[21:24]
    k2 = p[24:27]
    c, sn = math.cos(eta[2]), math.sin(eta[2])
    u, v, r = nu[0], nu[1], nu[2]
    rn = (c * u - sn * v, sn * u + c * v, r)
    e = [eta[0] - ref[0], eta[1] - ref[1], eta[2] - ref[2]]
    if not (e[2] > -math.pi and e[2] <= math.pi):
        e[2] = math.pi - (math.pi - e[2]) % (2.0 * math.pi)
    rdot_nu = (-r * rn[1], r * rn[0], 0.0)
    inner = [0.0, 0.0, 0.0]
    for i in range(3):
        e_dot = rn[i] - ref[3 + i]
        s = k[i] * e[i] + e_dot
        sign = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
        vi = -k1[i] * math.sqrt(abs(s)) * sign + w[i]
        w_dot[i] = -k2[i] * sign
        inner[i] = ref[6 + i] - rdot_nu[i] - k[i] * e_dot + vi
    b0 = c * inner[0] + sn * inner[1]
    b1 = -sn * inner[0] + c * inner[1]
    b2 = inner[2]
    a = m[4] * v + m[5] * r
    bb = m[0] * u
    cnu = (-a * r, bb * r, a * u - bb * v)
    for i in range(3):
        dnu = dm[3 * i] * u + dm[3 * i + 1] * v + dm[3 * i + 2] * r
        tau[i] = m[3 * i] * b0 + m[3 * i + 1] * b1 + m[3 * i + 2] * b2 + cnu[i] + dnu


def sta_law(
    vessel: str | usvcore.Vessel = "paper",
    k: float = 10.0,
    k1: float = 20.0,
    k2: float = 100.0,
) -> usvcore.CompiledLaw:
    """Super-twisting SMC on ``vessel``'s model: surface gain ``k`` (as C3's K), twisting
    gains ``k1``, ``k2`` (the same on every channel; ``k1^2 >= 2 k2`` is the usual rule for
    a perturbation of bounded rate)."""
    v = usvcore.get_vessel(vessel)
    mass, _, damping = usvcore._core.vessel_matrices(v.to_dict(), [0.0, 0.0, 0.0])
    params = np.concatenate(
        [mass.ravel(), damping.ravel(), np.full(3, k), np.full(3, k1), np.full(3, k2)]
    )
    return usvcore.CompiledLaw(sta_cfunc, n_states=3, params=params, name="super_twisting")


def comparison_table() -> str:
    """MIAC (44) and mean |tau| of C3 and the super-twisting law on SET1 and SET2 under (43)."""
    lines = [
        "| path | law | MIAC x (m) | MIAC y (m) | MIAC psi (rad) "
        "| effort X (N) | effort Y (N) | effort N (N m) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for path in ("SET1", "SET2"):
        for label, law in (("C3 (dobsmc)", "dobsmc"), ("super-twisting", sta_law())):
            res = usvcore.simulate(path, law)
            m, e = res.miac(), res.control_effort()
            lines.append(
                f"| {path} | {label} | {m['x']:.3e} | {m['y']:.3e} | {m['psi']:.3e} "
                f"| {e['X']:.2f} | {e['Y']:.2f} | {e['N']:.2f} |"
            )
    return "\n".join(lines)


if __name__ == "__main__":
    print(comparison_table())

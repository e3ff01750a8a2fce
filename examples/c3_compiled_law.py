"""The paper's C3, the sliding-mode controller (15)-(18) with the disturbance observer
(19)-(21), written from the paper's equations as a numba ``cfunc`` and run as a
``usvcore.CompiledLaw``; compared with the built-in ``dobsmc``.

    python examples/c3_compiled_law.py

Equations (exact form of (17), as the built-in law; ``e`` with the heading wrapped):

    e = eta - eta_d,  e-dot = R(psi) nu - eta_d-dot,  s = K e + e-dot                    (15)
    tau = M R^T (K eta_d-dot + eta_d-ddot - R-dot nu - M^-1 (eps sat(s) + C s) - K R nu)
          + (C + D) nu - d-hat                                                             (17)
    sat(s)_i = clamp(s_i / Delta, -1, 1)                                                   (18)
    d-hat = Z + H^-1 nu,  Z-dot = H^-1 M^-1 ((C + D) nu - tau - d-hat)                  (19)-(21)

The law's three states are the observer's ``Z``; all model numbers and gains travel in
``params`` (one compiled function serves any vessel with linear damping and any gains).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import usvcore
from numba import carray, cfunc

# Layout of params: M (9, row-major), M^-1 (9), D (9, linear damping), K (3), eps (3),
# Delta (1), H^-1 (9).
N_PARAMS = 43


@cfunc(usvcore.LAW_SIGNATURE, nopython=True, error_model="numpy")
def c3_cfunc(t, eta_, nu_, ref_, z_, p_, tau_, z_dot_, d_hat_):  # noqa: ARG001
    eta = carray(eta_, 5)  # x, y, psi, then cos psi and sin psi from the core
    nu = carray(nu_, 3)
    ref = carray(ref_, 9)
    z = carray(z_, 3)
    p = carray(p_, N_PARAMS)
    tau = carray(tau_, 3)
    z_dot = carray(z_dot_, 3)
    d_hat = carray(d_hat_, 3)
    c, s_ = eta[3], eta[4]  # R(psi) of (2), as the core computed it for the plant
    u, v, r = nu[0], nu[1], nu[2]
    # eta-dot = R(psi) nu (1)
    rn0 = c * u - s_ * v
    rn1 = s_ * u + c * v
    rn2 = r
    # e, heading wrapped to (-pi, pi]
    e0 = eta[0] - ref[0]
    e1 = eta[1] - ref[1]
    e2 = eta[2] - ref[2]
    if not (e2 > -math.pi and e2 <= math.pi):
        e2 = math.pi - (math.pi - e2) % (2.0 * math.pi)
    # s = K e + e-dot (15); sat (18)
    s0 = p[27] * e0 + (rn0 - ref[3])
    s1 = p[28] * e1 + (rn1 - ref[4])
    s2 = p[29] * e2 + (rn2 - ref[5])
    inv_delta = 1.0 / p[33]  # one division (off the chain: it needs only params), three products
    q0 = min(max(s0 * inv_delta, -1.0), 1.0)
    q1 = min(max(s1 * inv_delta, -1.0), 1.0)
    q2 = min(max(s2 * inv_delta, -1.0), 1.0)
    # C(nu) (5): with a = m22 v + m23 r, b = m11 u, C x = [-a x3, b x3, a x1 - b x2]
    a = p[4] * v + p[5] * r
    b = p[0] * u
    # (C + D) nu
    f0 = -a * r + (p[18] * u + p[19] * v + p[20] * r)
    f1 = b * r + (p[21] * u + p[22] * v + p[23] * r)
    f2 = (a * u - b * v) + (p[24] * u + p[25] * v + p[26] * r)
    # M^-1 (eps sat(s) + C s)
    w0 = p[30] * q0 + (-a * s2)
    w1 = p[31] * q1 + b * s2
    w2 = p[32] * q2 + (a * s0 - b * s1)
    mw0 = p[9] * w0 + p[10] * w1 + p[11] * w2
    mw1 = p[12] * w0 + p[13] * w1 + p[14] * w2
    mw2 = p[15] * w0 + p[16] * w1 + p[17] * w2
    # d-hat = Z + H^-1 nu (20)
    dh0 = z[0] + (p[34] * u + p[35] * v + p[36] * r)
    dh1 = z[1] + (p[37] * u + p[38] * v + p[39] * r)
    dh2 = z[2] + (p[40] * u + p[41] * v + p[42] * r)
    # inner = K eta_d-dot + eta_d-ddot - R-dot nu - M^-1(...) - K R nu, R-dot nu = r [-rn1, rn0, 0]
    i0 = p[27] * ref[3] + ref[6] - (-r * rn1) - mw0 - p[27] * rn0
    i1 = p[28] * ref[4] + ref[7] - (r * rn0) - mw1 - p[28] * rn1
    i2 = p[29] * ref[5] + ref[8] - 0.0 - mw2 - p[29] * rn2
    # R^T inner, then tau = M (.) + (C + D) nu - d-hat (17)
    b0 = c * i0 + s_ * i1
    b1 = -s_ * i0 + c * i1
    b2 = i2
    t0 = (p[0] * b0 + p[1] * b1 + p[2] * b2) + f0 - dh0
    t1 = (p[3] * b0 + p[4] * b1 + p[5] * b2) + f1 - dh1
    t2 = (p[6] * b0 + p[7] * b1 + p[8] * b2) + f2 - dh2
    tau[0], tau[1], tau[2] = t0, t1, t2
    # Z-dot = L ((C + D) nu - tau - d-hat), L = H^-1 M^-1 (21)
    g0 = f0 - t0 - dh0
    g1 = f1 - t1 - dh1
    g2 = f2 - t2 - dh2
    h0 = p[9] * g0 + p[10] * g1 + p[11] * g2
    h1 = p[12] * g0 + p[13] * g1 + p[14] * g2
    h2 = p[15] * g0 + p[16] * g1 + p[17] * g2
    z_dot[0] = p[34] * h0 + p[35] * h1 + p[36] * h2
    z_dot[1] = p[37] * h0 + p[38] * h1 + p[39] * h2
    z_dot[2] = p[40] * h0 + p[41] * h1 + p[42] * h2
    d_hat[0], d_hat[1], d_hat[2] = dh0, dh1, dh2


def c3_params(
    vessel: str | usvcore.Vessel = "paper", c3: usvcore.DobSmc | None = None
) -> np.ndarray:
    """The params of :func:`c3_cfunc` for ``c3`` (default: the paper's gains) on ``vessel``
    (linear damping: its D at nu = 0)."""
    c3 = usvcore.DobSmc() if c3 is None else c3
    v = usvcore.get_vessel(vessel) if c3.model is None else c3.model
    mass, _, damping = usvcore._core.vessel_matrices(v.to_dict(), [0.0, 0.0, 0.0])
    h_inv = np.linalg.inv(c3.h)
    return np.concatenate(
        [
            mass.ravel(),
            np.linalg.inv(mass).ravel(),
            damping.ravel(),
            c3.k,
            c3.epsilon,
            [c3.delta],
            h_inv.ravel(),
        ]
    )


def c3_law(
    vessel: str | usvcore.Vessel = "paper", c3: usvcore.DobSmc | None = None
) -> usvcore.CompiledLaw:
    """C3 as a CompiledLaw: Z(0) = d-hat(0) - H^-1 nu(0) (the built-in's default)."""
    c3 = usvcore.DobSmc() if c3 is None else c3
    start = ObserverStart(tuple(c3.d_hat0), tuple(np.linalg.inv(c3.h).ravel()))
    return usvcore.CompiledLaw(
        c3_cfunc, n_states=3, params=c3_params(vessel, c3), initial_state=start, name="c3_compiled"
    )


@dataclass(frozen=True)
class ObserverStart:
    """Z(0) = d-hat(0) - H^-1 nu(0) (a class, not a lambda, so that the law pickles)."""

    d_hat0: tuple[float, ...]
    h_inv: tuple[float, ...]

    def __call__(self, eta0: np.ndarray, nu0: np.ndarray) -> np.ndarray:
        return np.array(self.d_hat0) - np.reshape(self.h_inv, (3, 3)) @ nu0


def main() -> None:
    for path in ("SET1", "SET2"):
        builtin = usvcore.simulate(path, "dobsmc")
        mine = usvcore.simulate(path, c3_law())
        rel = max(abs(mine.miac()[k] / builtin.miac()[k] - 1.0) for k in ("x", "y", "psi"))
        diff = max(
            float(np.max(np.abs(getattr(mine, a) - getattr(builtin, a))))
            for a in ("eta", "nu", "tau", "disturbance_estimate")
        )
        print(
            f"{path}: MIAC built-in {builtin.miac()}, CompiledLaw {mine.miac()}; "
            f"largest relative MIAC difference {rel:.1e}, largest record difference {diff:.1e}"
        )


if __name__ == "__main__":
    main()

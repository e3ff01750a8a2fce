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


@cfunc(usvcore.LAW_SIGNATURE, nopython=True, cache=False)
def c3_cfunc(t, eta_, nu_, ref_, z_, p_, tau_, z_dot_, d_hat_):  # noqa: ARG001
    eta = carray(eta_, 3)
    nu = carray(nu_, 3)
    ref = carray(ref_, 9)
    z = carray(z_, 3)
    p = carray(p_, N_PARAMS)
    tau = carray(tau_, 3)
    z_dot = carray(z_dot_, 3)
    d_hat = carray(d_hat_, 3)
    m = p[0:9]
    mi = p[9:18]
    dm = p[18:27]
    k = p[27:30]
    eps = p[30:33]
    delta = p[33]
    hi = p[34:43]
    c, s_ = math.cos(eta[2]), math.sin(eta[2])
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
    s0 = k[0] * e0 + (rn0 - ref[3])
    s1 = k[1] * e1 + (rn1 - ref[4])
    s2 = k[2] * e2 + (rn2 - ref[5])
    q0 = min(max(s0 / delta, -1.0), 1.0)
    q1 = min(max(s1 / delta, -1.0), 1.0)
    q2 = min(max(s2 / delta, -1.0), 1.0)
    # C(nu) (5): with a = m22 v + m23 r, b = m11 u, C x = [-a x3, b x3, a x1 - b x2]
    a = m[4] * v + m[5] * r
    b = m[0] * u
    # (C + D) nu
    f0 = -a * r + (dm[0] * u + dm[1] * v + dm[2] * r)
    f1 = b * r + (dm[3] * u + dm[4] * v + dm[5] * r)
    f2 = (a * u - b * v) + (dm[6] * u + dm[7] * v + dm[8] * r)
    # M^-1 (eps sat(s) + C s)
    w0 = eps[0] * q0 + (-a * s2)
    w1 = eps[1] * q1 + b * s2
    w2 = eps[2] * q2 + (a * s0 - b * s1)
    mw0 = mi[0] * w0 + mi[1] * w1 + mi[2] * w2
    mw1 = mi[3] * w0 + mi[4] * w1 + mi[5] * w2
    mw2 = mi[6] * w0 + mi[7] * w1 + mi[8] * w2
    # d-hat = Z + H^-1 nu (20)
    dh0 = z[0] + (hi[0] * u + hi[1] * v + hi[2] * r)
    dh1 = z[1] + (hi[3] * u + hi[4] * v + hi[5] * r)
    dh2 = z[2] + (hi[6] * u + hi[7] * v + hi[8] * r)
    # inner = K eta_d-dot + eta_d-ddot - R-dot nu - M^-1(...) - K R nu, R-dot nu = r [-rn1, rn0, 0]
    i0 = k[0] * ref[3] + ref[6] - (-r * rn1) - mw0 - k[0] * rn0
    i1 = k[1] * ref[4] + ref[7] - (r * rn0) - mw1 - k[1] * rn1
    i2 = k[2] * ref[5] + ref[8] - 0.0 - mw2 - k[2] * rn2
    # R^T inner, then tau = M (.) + (C + D) nu - d-hat (17)
    b0 = c * i0 + s_ * i1
    b1 = -s_ * i0 + c * i1
    b2 = i2
    t0 = (m[0] * b0 + m[1] * b1 + m[2] * b2) + f0 - dh0
    t1 = (m[3] * b0 + m[4] * b1 + m[5] * b2) + f1 - dh1
    t2 = (m[6] * b0 + m[7] * b1 + m[8] * b2) + f2 - dh2
    tau[0], tau[1], tau[2] = t0, t1, t2
    # Z-dot = L ((C + D) nu - tau - d-hat), L = H^-1 M^-1 (21)
    g0 = f0 - t0 - dh0
    g1 = f1 - t1 - dh1
    g2 = f2 - t2 - dh2
    h0 = mi[0] * g0 + mi[1] * g1 + mi[2] * g2
    h1 = mi[3] * g0 + mi[4] * g1 + mi[5] * g2
    h2 = mi[6] * g0 + mi[7] * g1 + mi[8] * g2
    z_dot[0] = hi[0] * h0 + hi[1] * h1 + hi[2] * h2
    z_dot[1] = hi[3] * h0 + hi[4] * h1 + hi[5] * h2
    z_dot[2] = hi[6] * h0 + hi[7] * h1 + hi[8] * h2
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

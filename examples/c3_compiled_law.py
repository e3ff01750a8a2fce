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
``params`` (one compiled function serves any vessel with linear damping and any gains). The
params are built by name with ``usvcore.LawParams`` from the vessel's public matrices
(``Vessel.mass_matrix``, ``inverse_mass_matrix``, ``damping``, ``coriolis_coefficients``) and
the gains of a ``usvcore.DobSmc``; the law reads them at the offsets the builder gives, which
numba compiles in as constants.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import usvcore
from numba import carray, cfunc


def c3_params(
    vessel: str | usvcore.Vessel = "paper", c3: usvcore.DobSmc | None = None
) -> usvcore.LawParams:
    """The params of :func:`c3_cfunc` for ``c3`` (default: the paper's gains) on ``vessel``
    (its nominal model ``c3.model`` if it has one; linear damping: its D at nu = 0)."""
    c3 = usvcore.DobSmc() if c3 is None else c3
    v = usvcore.get_vessel(vessel) if c3.model is None else c3.model
    return usvcore.LawParams(
        M=v.mass_matrix(),  # (3, 3), row-major
        M_inv=v.inverse_mass_matrix(),
        D=v.damping(),
        K=c3.k,
        eps=c3.epsilon,
        Delta=c3.delta,
        H_inv=np.linalg.inv(c3.h),
        C=v.coriolis_coefficients(),  # m11, m22, c23 of C(nu) (5), in the vessel's reading
    )


# The offsets of the blocks: the same for every vessel and gains (3 x 3 matrices, 3-vectors
# and a scalar). Module-level ints, so numba compiles them in as constants.
_LAYOUT = c3_params()
M, M_INV, D = _LAYOUT.offset("M"), _LAYOUT.offset("M_inv"), _LAYOUT.offset("D")
K, EPS, DELTA = _LAYOUT.offset("K"), _LAYOUT.offset("eps"), _LAYOUT.offset("Delta")
H_INV, C = _LAYOUT.offset("H_inv"), _LAYOUT.offset("C")
N_PARAMS = _LAYOUT.size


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
    s0 = p[K] * e0 + (rn0 - ref[3])
    s1 = p[K + 1] * e1 + (rn1 - ref[4])
    s2 = p[K + 2] * e2 + (rn2 - ref[5])
    inv_delta = 1.0 / p[DELTA]  # one division (off the chain: it needs only params), three products
    q0 = min(max(s0 * inv_delta, -1.0), 1.0)
    q1 = min(max(s1 * inv_delta, -1.0), 1.0)
    q2 = min(max(s2 * inv_delta, -1.0), 1.0)
    # C(nu) (5): with a = m22 v + c23 r, b = m11 u, C x = [-a x3, b x3, a x1 - b x2]
    a = p[C + 1] * v + p[C + 2] * r
    b = p[C] * u
    # (C + D) nu
    f0 = -a * r + (p[D] * u + p[D + 1] * v + p[D + 2] * r)
    f1 = b * r + (p[D + 3] * u + p[D + 4] * v + p[D + 5] * r)
    f2 = (a * u - b * v) + (p[D + 6] * u + p[D + 7] * v + p[D + 8] * r)
    # M^-1 (eps sat(s) + C s)
    w0 = p[EPS] * q0 + (-a * s2)
    w1 = p[EPS + 1] * q1 + b * s2
    w2 = p[EPS + 2] * q2 + (a * s0 - b * s1)
    mw0 = p[M_INV] * w0 + p[M_INV + 1] * w1 + p[M_INV + 2] * w2
    mw1 = p[M_INV + 3] * w0 + p[M_INV + 4] * w1 + p[M_INV + 5] * w2
    mw2 = p[M_INV + 6] * w0 + p[M_INV + 7] * w1 + p[M_INV + 8] * w2
    # d-hat = Z + H^-1 nu (20)
    dh0 = z[0] + (p[H_INV] * u + p[H_INV + 1] * v + p[H_INV + 2] * r)
    dh1 = z[1] + (p[H_INV + 3] * u + p[H_INV + 4] * v + p[H_INV + 5] * r)
    dh2 = z[2] + (p[H_INV + 6] * u + p[H_INV + 7] * v + p[H_INV + 8] * r)
    # inner = K eta_d-dot + eta_d-ddot - R-dot nu - M^-1(...) - K R nu, R-dot nu = r [-rn1, rn0, 0]
    i0 = p[K] * ref[3] + ref[6] - (-r * rn1) - mw0 - p[K] * rn0
    i1 = p[K + 1] * ref[4] + ref[7] - (r * rn0) - mw1 - p[K + 1] * rn1
    i2 = p[K + 2] * ref[5] + ref[8] - 0.0 - mw2 - p[K + 2] * rn2
    # R^T inner, then tau = M (.) + (C + D) nu - d-hat (17)
    b0 = c * i0 + s_ * i1
    b1 = -s_ * i0 + c * i1
    b2 = i2
    t0 = (p[M] * b0 + p[M + 1] * b1 + p[M + 2] * b2) + f0 - dh0
    t1 = (p[M + 3] * b0 + p[M + 4] * b1 + p[M + 5] * b2) + f1 - dh1
    t2 = (p[M + 6] * b0 + p[M + 7] * b1 + p[M + 8] * b2) + f2 - dh2
    tau[0], tau[1], tau[2] = t0, t1, t2
    # Z-dot = L ((C + D) nu - tau - d-hat), L = H^-1 M^-1 (21)
    g0 = f0 - t0 - dh0
    g1 = f1 - t1 - dh1
    g2 = f2 - t2 - dh2
    h0 = p[M_INV] * g0 + p[M_INV + 1] * g1 + p[M_INV + 2] * g2
    h1 = p[M_INV + 3] * g0 + p[M_INV + 4] * g1 + p[M_INV + 5] * g2
    h2 = p[M_INV + 6] * g0 + p[M_INV + 7] * g1 + p[M_INV + 8] * g2
    z_dot[0] = p[H_INV] * h0 + p[H_INV + 1] * h1 + p[H_INV + 2] * h2
    z_dot[1] = p[H_INV + 3] * h0 + p[H_INV + 4] * h1 + p[H_INV + 5] * h2
    z_dot[2] = p[H_INV + 6] * h0 + p[H_INV + 7] * h1 + p[H_INV + 8] * h2
    d_hat[0], d_hat[1], d_hat[2] = dh0, dh1, dh2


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

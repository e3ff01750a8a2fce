"""A batch of closed-loop runs: ``usvcore.simulate_batch`` against the batch loops a Python user
would write, each vectorised over runs.

What it measures
----------------
The closed loop of usvcore's batches: C3 (the DOB-SMC (15)-(21), exact form) on SET1 under the
disturbance (43), the paper vessel, RK4 at ``dt = 1e-3`` with the controller evaluated at every
stage, on usvcore's grid (steps of ``dt``, a last shorter step ending at ``t_final``), MIAC (44)
of x, y, psi per run. The runs of a batch differ: each has its own initial pose offset
(x, y within +-1 m, psi within +-0.1 rad of SET1's start) and its own gains K (each diagonal
entry in [8, 12]), drawn from a seeded rng; all share SET1, ``dt`` and ``t_final``.

The figure of merit is run-steps per core-second: ``n_runs * n_steps / cpu_seconds``, with
``time.process_time()`` (all threads of this process) around each call and ``SETTLE`` (50 ms)
after it, so a route that keeps two cores busy is charged for both, and threads that spin after
their work are charged to their route. The wall-time figure, ``n_runs * n_steps / wall_seconds /
cores``, divides by the cores the route is given (``--threads`` for usvcore, numba and JAX, 1
for numpy). Every route is timed in several interleaved rounds (usvcore, a peer, usvcore, the
next peer, ...: the machine is shared and its load drifts); the table gives medians, and the
ratio usvcore / peer is the median of the ratios of each peer call to the usvcore call just
before it.

The routes
----------
- ``usvcore``: ``usvcore.simulate_batch(scenarios, threads=T, metrics_only=True)``.
- ``numpy``: the state as a structure of arrays (shape ``(9, n_runs)``), one Python loop over
  steps, numpy operations across all runs at every RK4 stage; one core.
- ``numba prange``: each run's loop as scalar code inside ``numba.njit(parallel=True)`` with
  ``prange`` over runs (float64, no fastmath), ``numba.set_num_threads(T)``, two ways: reading
  the reference and d(t) sampled once for the batch, and evaluating SET1 and d(t) itself at each
  stage of each run (as the single-run tight peer of ``routes.py`` does; usvcore's batch shares
  one sampled reference among its runs, and each of its runs evaluates d(t), by angle addition
  on the grid); the difference is what sharing them across runs is worth to a numba loop.
- ``JAX``: ``jax.jit`` of ``jax.vmap`` (over runs) of a ``jax.lax.scan`` over steps, float64
  (``jax_enable_x64``), XLA's default CPU threading. Optional: skipped, with a line saying how
  to install it (``pip install 'jax[cpu]'``), when ``import jax`` fails.

The peers share no code with usvcore's core: the model numbers come from usvcore's preset
objects through ``benches/routes.py`` (``paper_set1``, ``tight_params``), SET1 is its numpy
:class:`routes.NumpySet1` (or, in the second numba loop, (45)-(47) written out in scalars).
Where a peer shares the reference and d(t) across runs, they are sampled once per call on the
stage grid (vectorised numpy), inside the timed work.

Checked before timed
--------------------
Each peer's MIAC (every run, x, y, psi) is compared with ``simulate_batch``'s of the same runs;
a peer whose largest relative difference exceeds ``RTOL`` (1e-9) is reported as failing and is
not timed. Measured: every peer agrees to 2e-13 or better over 5 s and to 1e-12 over the
whole of SET1 (numpy, both numba loops and JAX alike), at N = 64 to 1,024.

How to run
----------
From the repository root, with the ``bench`` extra (numba) installed::

    python benches/batch_peers.py                    # N = 256, the whole of SET1: about 3 min
    python benches/batch_peers.py --runs 64 256 1024 # three sizes: about 13 min on 2 cores
    python benches/batch_peers.py --t-final 5        # 5,000 steps: about 1 min
    python benches/batch_peers.py --quick            # N = 64, t_final = 2 s, 2 rounds: 30 s
    python benches/batch_peers.py --json peers.json  # the numbers, also as JSON

``t_final`` defaults to SET1's whole 32.57 s (32,567 steps, its lines and both turns: on the
straight lines SET1 costs no sine or cosine, so a shorter horizon flatters the loops that
evaluate it per run); the default run takes about 3 minutes on 2 cores, mostly the numpy peer
(about 20 s a call at N = 256), hence 3 rounds. The first call of each peer (numba and JAX
compile there; it is also the agreement check) is not timed; its time is printed.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import routes  # noqa: E402
import usvcore  # noqa: E402
from routes import FloatArray, Setup  # noqa: E402

#: Largest relative MIAC difference (any run, any channel) of a peer against usvcore.
RTOL = 1e-9
SEED = 2024
JAX_INSTALL = "pip install 'jax[cpu]'"


@dataclass(frozen=True)
class Batch:
    """The runs of one batch: the shared setup, and each run's initial state and gains."""

    s: Setup  # shared: model numbers, dt, t_final (its x0 and k are SET1's defaults)
    x0: FloatArray  # (n_runs, 9): [eta0, nu0, Z0] per run
    k: FloatArray  # (n_runs, 3): the diagonal of K per run

    @property
    def n_runs(self) -> int:
        return int(self.x0.shape[0])

    @property
    def n_steps(self) -> int:
        return int(routes.grid(self.s.dt, self.s.t_final)[0].size - 1)


def make_batch(n_runs: int, t_final: float | None = None, seed: int = SEED) -> Batch:
    """``n_runs`` runs of C3 on SET1 with pose offsets and gains from ``default_rng(seed)``, to
    ``t_final`` (None: the whole of SET1)."""
    s = routes.paper_set1()
    if t_final is not None:
        s = dataclasses.replace(s, t_final=float(t_final))
    rng = np.random.default_rng(seed)
    offset = rng.uniform(-1.0, 1.0, (n_runs, 3)) * np.array([1.0, 1.0, 0.1])
    k = rng.uniform(8.0, 12.0, (n_runs, 3))
    x0 = np.tile(s.x0, (n_runs, 1))
    x0[:, 0:3] += offset  # nu0 and so Z0 = d_hat0 - H^-1 nu0 are SET1's for every run
    return Batch(s=s, x0=x0, k=k)


def scenarios(b: Batch) -> list[usvcore.Scenario]:
    """The batch as usvcore scenarios (the same runs)."""
    base = usvcore.Scenario("SET1", "dobsmc", t_final=b.s.t_final, dt=b.s.dt)
    return [
        base.replace(controller=usvcore.DobSmc(k=b.k[i]), initial_state=b.x0[i, 0:6])
        for i in range(b.n_runs)
    ]


def usvcore_batch(scen: list[usvcore.Scenario], threads: int) -> FloatArray:
    res = usvcore.simulate_batch(scen, threads=threads, metrics_only=True)
    if not res.ok.all():
        raise RuntimeError(f"usvcore: runs not ok: {set(res.messages) - {''}}")
    return np.asarray(res.miac)


def shared_inputs(s: Setup) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Step times (with ``t_final``), the reference ``[eta_d, eta_d-dot, eta_d-ddot]`` and d(t) of
    (43) on the ``2 n + 1`` stage times: the same for every run, sampled once."""
    starts, stages = routes.grid(s.dt, s.t_final)
    eta_d, eta_d_dot, eta_d_ddot = s.trajectory.evaluate(stages)
    ref = np.ascontiguousarray(np.hstack([eta_d, eta_d_dot, eta_d_ddot]))
    dist = np.tile(s.bias, (stages.size, 1))
    for ch, kind, amp, omega, phase in s.terms:
        arg = omega * stages + phase
        dist[:, int(ch)] += amp * (np.sin(arg) if kind == 0.0 else np.cos(arg))
    return starts, ref, dist


# ------------------------------------------------------------------------------------------
# numpy: structure of arrays, numpy operations across runs at every stage
# ------------------------------------------------------------------------------------------


def _np_rhs(
    s: Setup, x: FloatArray, k: FloatArray, ref: FloatArray, d: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """(1)-(3) with (15)-(21) for all runs: ``x`` is (9, n), ``k`` (3, n), ``ref`` (9,), ``d`` (3,).
    Returns dx (9, n) and the error e (3, n)."""
    eta, nu, z = x[0:3], x[3:6], x[6:9]
    u, v, r = nu
    c, sn = np.cos(eta[2]), np.sin(eta[2])
    eta_dot = np.stack([c * u - sn * v, sn * u + c * v, r])  # (1)
    err = eta - ref[0:3, None]
    err[2] = np.pi - np.mod(np.pi - err[2], 2.0 * np.pi)
    sl = k * err + eta_dot - ref[3:6, None]  # (15)
    sat = np.clip(sl / s.delta, -1.0, 1.0)  # (18)
    a = s.m[1, 1] * v + s.m[1, 2] * r  # C(nu) of (5)
    b = s.m[0, 0] * u
    cd_nu = np.stack([-a * r, b * r, a * u - b * v]) + s.d_lin @ nu  # (C + D) nu
    cs = np.stack([-a * sl[2], b * sl[2], a * sl[0] - b * sl[1]])  # C s
    d_hat = z + s.hinv @ nu  # (19), (21)
    rdot_nu = np.stack([r * (-sn * u - c * v), r * (c * u - sn * v), np.zeros_like(r)])
    inner = (
        k * ref[3:6, None]
        + ref[6:9, None]
        - rdot_nu
        - s.minv @ (s.eps[:, None] * sat)
        - s.minv @ cs
        - k * eta_dot
    )
    rt_inner = np.stack([c * inner[0] + sn * inner[1], -sn * inner[0] + c * inner[1], inner[2]])
    tau = s.m @ rt_inner + cd_nu - d_hat  # (17), exact form
    dx = np.concatenate(
        [eta_dot, s.minv @ (tau + d[:, None] - cd_nu), s.l_obs @ (cd_nu - tau - d_hat)]
    )
    return dx, err


def numpy_batch(b: Batch) -> FloatArray:
    """RK4 over the grid in a Python loop, each stage numpy across runs; MIAC (n_runs, 3)."""
    s = b.s
    starts, ref, dist = shared_inputs(s)
    x = np.ascontiguousarray(b.x0.T)
    k = np.ascontiguousarray(b.k.T)
    n = starts.size - 1
    acc = np.zeros((3, b.n_runs))
    e_prev = None
    for i in range(n):
        t, h = starts[i], starts[i + 1] - starts[i]
        k1, e = _np_rhs(s, x, k, ref[2 * i], dist[2 * i])
        e = np.abs(e)
        if e_prev is not None:
            acc += (0.5 * (t - starts[i - 1])) * (e_prev + e)
        e_prev = e
        k2, _ = _np_rhs(s, x + (0.5 * h) * k1, k, ref[2 * i + 1], dist[2 * i + 1])
        k3, _ = _np_rhs(s, x + (0.5 * h) * k2, k, ref[2 * i + 1], dist[2 * i + 1])
        k4, _ = _np_rhs(s, x + h * k3, k, ref[2 * i + 2], dist[2 * i + 2])
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    _, e = _np_rhs(s, x, k, ref[2 * n], dist[2 * n])
    acc += (0.5 * (starts[n] - starts[n - 1])) * (e_prev + np.abs(e))
    return (acc / (starts[n] - starts[0])).T


# ------------------------------------------------------------------------------------------
# numba: each run's scalar loop, prange over runs
# ------------------------------------------------------------------------------------------

_numba_kernels: dict[bool, Callable[..., None]] = {}


def _build_numba(inline: bool) -> Callable[..., None]:
    """The prange kernel. ``inline``: each run evaluates SET1 (45)-(47) and d(t) of (43) at each
    of its stages (as the single-run tight peer of ``routes.py`` does); otherwise it reads them
    from the arrays sampled once for the batch."""
    import numba

    set1, disturbance, closed_loop = routes.numba_c3_pieces()

    @numba.njit(inline="always")
    def inputs_inline(i, t, ref, dist, p):
        """The reference and d(t) of stage ``i`` (time ``t``), computed here."""
        r = set1(t)
        d0, d1, d2 = disturbance(t, p)
        return r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], d0, d1, d2

    @numba.njit(inline="always")
    def inputs_shared(i, t, ref, dist, p):
        """The reference and d(t) of stage ``i``, read from the batch's sampled arrays."""
        return (
            ref[i, 0],
            ref[i, 1],
            ref[i, 2],
            ref[i, 3],
            ref[i, 4],
            ref[i, 5],
            ref[i, 6],
            ref[i, 7],
            ref[i, 8],
            dist[i, 0],
            dist[i, 1],
            dist[i, 2],
        )

    inputs = inputs_inline if inline else inputs_shared

    @numba.njit(inline="always")
    def rhs(i, t, ref, dist, x0, x1, x2, x3, x4, x5, z0, z1, z2, k0, k1, k2, p):
        """Plant (1)-(3), C3 (15)-(18) exact form, observer (19)-(21), at stage ``i``: the
        state's derivative and the absolute errors."""
        w = inputs(i, t, ref, dist, p)
        o = closed_loop(x0, x1, x2, x3, x4, x5, z0, z1, z2, k0, k1, k2, w, p)
        e0, e1, e2 = abs(o[9]), abs(o[10]), abs(o[11])
        return o[0], o[1], o[2], o[3], o[4], o[5], o[6], o[7], o[8], e0, e1, e2

    @numba.njit(parallel=True)
    def batch(starts, ref, dist, x_init, kk, p, miac):
        n = starts.size - 1
        span = starts[n] - starts[0]
        for j in numba.prange(x_init.shape[0]):
            k0, k1, k2 = kk[j, 0], kk[j, 1], kk[j, 2]
            x0, x1, x2 = x_init[j, 0], x_init[j, 1], x_init[j, 2]
            x3, x4, x5 = x_init[j, 3], x_init[j, 4], x_init[j, 5]
            x6, x7, x8 = x_init[j, 6], x_init[j, 7], x_init[j, 8]
            acc0 = 0.0
            acc1 = 0.0
            acc2 = 0.0
            pe0 = 0.0
            pe1 = 0.0
            pe2 = 0.0
            for i in range(n + 1):
                t = starts[i]
                a = rhs(2 * i, t, ref, dist, x0, x1, x2, x3, x4, x5, x6, x7, x8, k0, k1, k2, p)
                if i > 0:  # MIAC (44): trapezoid over the step just taken
                    w = 0.5 * (t - starts[i - 1])
                    acc0 += w * (pe0 + a[9])
                    acc1 += w * (pe1 + a[10])
                    acc2 += w * (pe2 + a[11])
                pe0 = a[9]
                pe1 = a[10]
                pe2 = a[11]
                if i == n:
                    break
                h = starts[i + 1] - t
                hh = 0.5 * h
                bb = rhs(
                    2 * i + 1,
                    t + hh,
                    ref,
                    dist,
                    x0 + hh * a[0],
                    x1 + hh * a[1],
                    x2 + hh * a[2],
                    x3 + hh * a[3],
                    x4 + hh * a[4],
                    x5 + hh * a[5],
                    x6 + hh * a[6],
                    x7 + hh * a[7],
                    x8 + hh * a[8],
                    k0,
                    k1,
                    k2,
                    p,
                )
                cc = rhs(
                    2 * i + 1,
                    t + hh,
                    ref,
                    dist,
                    x0 + hh * bb[0],
                    x1 + hh * bb[1],
                    x2 + hh * bb[2],
                    x3 + hh * bb[3],
                    x4 + hh * bb[4],
                    x5 + hh * bb[5],
                    x6 + hh * bb[6],
                    x7 + hh * bb[7],
                    x8 + hh * bb[8],
                    k0,
                    k1,
                    k2,
                    p,
                )
                dd = rhs(
                    2 * i + 2,
                    t + h,
                    ref,
                    dist,
                    x0 + h * cc[0],
                    x1 + h * cc[1],
                    x2 + h * cc[2],
                    x3 + h * cc[3],
                    x4 + h * cc[4],
                    x5 + h * cc[5],
                    x6 + h * cc[6],
                    x7 + h * cc[7],
                    x8 + h * cc[8],
                    k0,
                    k1,
                    k2,
                    p,
                )
                h6 = h / 6.0
                x0 += h6 * (a[0] + 2.0 * bb[0] + 2.0 * cc[0] + dd[0])
                x1 += h6 * (a[1] + 2.0 * bb[1] + 2.0 * cc[1] + dd[1])
                x2 += h6 * (a[2] + 2.0 * bb[2] + 2.0 * cc[2] + dd[2])
                x3 += h6 * (a[3] + 2.0 * bb[3] + 2.0 * cc[3] + dd[3])
                x4 += h6 * (a[4] + 2.0 * bb[4] + 2.0 * cc[4] + dd[4])
                x5 += h6 * (a[5] + 2.0 * bb[5] + 2.0 * cc[5] + dd[5])
                x6 += h6 * (a[6] + 2.0 * bb[6] + 2.0 * cc[6] + dd[6])
                x7 += h6 * (a[7] + 2.0 * bb[7] + 2.0 * cc[7] + dd[7])
                x8 += h6 * (a[8] + 2.0 * bb[8] + 2.0 * cc[8] + dd[8])
            miac[j, 0] = acc0 / span
            miac[j, 1] = acc1 / span
            miac[j, 2] = acc2 / span

    return batch


def numba_kernel(inline: bool = False) -> Callable[..., None]:
    """The compiled prange kernel (compiled on first use; call once before timing)."""
    if inline not in _numba_kernels:
        _numba_kernels[inline] = _build_numba(inline)
    return _numba_kernels[inline]


def numba_batch(b: Batch, threads: int | None = None, inline: bool = False) -> FloatArray:
    """Each run's scalar RK4 loop, ``prange`` over runs on ``threads`` numba threads. With
    ``inline``, each run evaluates SET1 and d(t) itself at every stage; otherwise they are
    sampled once for the batch (:func:`shared_inputs`) and read."""
    import numba

    kernel = numba_kernel(inline)
    if threads is not None:
        numba.set_num_threads(threads)
    if inline:
        starts = routes.grid(b.s.dt, b.s.t_final)[0]
        ref = dist = np.empty((0, 0))
    else:
        starts, ref, dist = shared_inputs(b.s)
    miac = np.empty((b.n_runs, 3))
    kernel(starts, ref, dist, b.x0, b.k, routes.tight_params(b.s), miac)
    return miac


# ------------------------------------------------------------------------------------------
# JAX: jit of vmap over runs of a scan over steps, float64
# ------------------------------------------------------------------------------------------

_jax_kernels: dict[tuple[int, ...], Callable[..., object]] = {}


def jax_available() -> bool:
    try:
        import jax  # noqa: F401
    except ImportError:
        return False
    return True


def _build_jax(p: tuple[float, ...]) -> Callable[..., object]:
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    (m00, m11, m12, m21, m22) = p[0:5]
    (a00, a01, a02, a10, a11, a12, a20, a21, a22) = p[5:14]
    (d00, d11, d12, d21, d22) = p[14:19]
    (e0, e1, e2, idelta, hi0, hi1, hi2) = p[22:29]
    (l00, l01, l02, l10, l11, l12, l20, l21, l22) = p[29:38]
    minv = jnp.array([[a00, a01, a02], [a10, a11, a12], [a20, a21, a22]])
    lobs = jnp.array([[l00, l01, l02], [l10, l11, l12], [l20, l21, l22]])

    def rhs(x, k, ref, d):
        """One run at one stage: x (9,), k (3,), ref (9,), d (3,) -> dx (9,), |e| (3,)."""
        px, py, psi, u, v, r, z0, z1, z2 = (x[j] for j in range(9))
        c = jnp.cos(psi)
        sn = jnp.sin(psi)
        xd = c * u - sn * v
        yd = sn * u + c * v
        er = jnp.stack(
            [
                px - ref[0],
                py - ref[1],
                jnp.pi - jnp.mod(jnp.pi - (psi - ref[2]), 2.0 * jnp.pi),
            ]
        )
        sl = k * er + jnp.stack([xd, yd, r]) - ref[3:6]
        q = jnp.clip(sl * idelta, -1.0, 1.0) * jnp.array([e0, e1, e2])
        ca = m11 * v + m12 * r
        cb = m00 * u
        f = jnp.stack(
            [-ca * r + d00 * u, cb * r + d11 * v + d12 * r, ca * u - cb * v + d21 * v + d22 * r]
        )
        g = q + jnp.stack([-ca * sl[2], cb * sl[2], ca * sl[0] - cb * sl[1]])
        me = minv @ g
        dh = jnp.stack([z0 + hi0 * u, z1 + hi1 * v, z2 + hi2 * r])
        i0 = k[0] * ref[3] + ref[6] - r * (-sn * u - c * v) - me[0] - k[0] * xd
        i1 = k[1] * ref[4] + ref[7] - r * (c * u - sn * v) - me[1] - k[1] * yd
        i2 = k[2] * ref[5] + ref[8] - me[2] - k[2] * r
        w0 = c * i0 + sn * i1
        w1 = -sn * i0 + c * i1
        tau = jnp.stack([m00 * w0, m11 * w1 + m12 * i2, m21 * w1 + m22 * i2]) + f - dh
        dx = jnp.concatenate([jnp.stack([xd, yd, r]), minv @ (tau + d - f), lobs @ (f - tau - dh)])
        return dx, jnp.abs(er)

    def run(x_init, k, ref0, refm, ref1, d0, dm, d1, h, h_prev, ref_end, d_end, span):
        def step(carry, xs):
            x, acc, e_prev = carry
            r0, rm, r1, dd0, ddm, dd1, hi, hp = xs
            k1, e = rhs(x, k, r0, dd0)
            acc = acc + (0.5 * hp) * (e_prev + e)  # hp = 0 at the first step
            k2, _ = rhs(x + (0.5 * hi) * k1, k, rm, ddm)
            k3, _ = rhs(x + (0.5 * hi) * k2, k, rm, ddm)
            k4, _ = rhs(x + hi * k3, k, r1, dd1)
            x = x + (hi / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            return (x, acc, e), None

        zero = jnp.zeros(3)
        xs = (ref0, refm, ref1, d0, dm, d1, h, h_prev)
        (x, acc, e_prev), _ = jax.lax.scan(step, (x_init, zero, zero), xs)
        _, e = rhs(x, k, ref_end, d_end)
        acc = acc + (0.5 * h[-1]) * (e_prev + e)
        return acc / span

    return jax.jit(jax.vmap(run, in_axes=(0, 0) + (None,) * 11))


def jax_batch(b: Batch) -> FloatArray:
    """The JAX peer (compiled on first use for each number of runs and steps)."""
    p = routes.tight_params(b.s)
    if p not in _jax_kernels:
        _jax_kernels[p] = _build_jax(p)
    kernel = _jax_kernels[p]
    starts, ref, dist = shared_inputs(b.s)
    h = np.diff(starts)
    h_prev = np.concatenate([[0.0], h[:-1]])
    out = kernel(
        b.x0,
        b.k,
        ref[0:-1:2],
        ref[1::2],
        ref[2::2],
        dist[0:-1:2],
        dist[1::2],
        dist[2::2],
        h,
        h_prev,
        ref[-1],
        dist[-1],
        starts[-1] - starts[0],
    )
    return np.asarray(out)


# ------------------------------------------------------------------------------------------
# the bench
# ------------------------------------------------------------------------------------------


def rel_diff(miac: FloatArray, ref: FloatArray) -> float:
    """Largest relative difference over runs and channels."""
    return float(np.max(np.abs(miac / ref - 1.0)))


#: Seconds of sleep after each timed call, inside its CPU-time window: worker threads that spin
#: after their work (numba's OpenMP layer spins for several ms) are charged to the route that
#: ran them, not to the next one. Not part of the wall time.
SETTLE = 0.05


def measured(fn: Callable[[], object]) -> tuple[float, float]:
    """CPU seconds (this process, every thread, until ``SETTLE`` after the call returns) and
    wall seconds of one call."""
    c0, w0 = time.process_time(), time.perf_counter()
    fn()
    wall = time.perf_counter() - w0
    time.sleep(SETTLE)
    return time.process_time() - c0, wall


@dataclass
class Route:
    name: str
    call: Callable[[], FloatArray]
    cores: int  # the cores it is given (for the wall-time figure)
    miac_diff: float = 0.0
    status: str = "ok"  # "ok", "failing" (MIAC disagrees: not timed), or a skip reason
    cpu: list[float] = dataclasses.field(default_factory=list)
    wall: list[float] = dataclasses.field(default_factory=list)
    # its CPU time / that of the usvcore call just before it (= usvcore's rate / its rate)
    ratios: list[float] = dataclasses.field(default_factory=list)
    first_call_s: float = 0.0


def bench_size(n_runs: int, t_final: float | None, threads: int, rounds: int, seed: int) -> dict:
    b = make_batch(n_runs, t_final, seed)
    scen = scenarios(b)
    run_steps = b.n_runs * b.n_steps
    usv = Route("usvcore.simulate_batch", lambda: usvcore_batch(scen, threads), threads)
    ref = usv.call()  # warm-up and the reference MIAC
    peers = [Route("numpy, runs vectorised (1 core)", lambda: numpy_batch(b), 1)]
    try:
        import numba

        if threads > numba.config.NUMBA_NUM_THREADS:
            raise ImportError(f"numba has {numba.config.NUMBA_NUM_THREADS} threads")
        peers.append(
            Route(
                f"numba prange ({threads} threads), SET1 and d(t) sampled once",
                lambda: numba_batch(b, threads),
                threads,
            )
        )
        peers.append(
            Route(
                f"numba prange ({threads} threads), SET1 and d(t) per run and stage",
                lambda: numba_batch(b, threads, inline=True),
                threads,
            )
        )
    except ImportError as exc:
        peers.append(Route("numba prange", lambda: ref, threads, status=f"skipped: {exc}"))
    if jax_available():
        peers.append(Route("JAX jit + vmap + scan (float64)", lambda: jax_batch(b), threads))
    else:
        peers.append(
            Route("JAX", lambda: ref, threads, status=f"skipped: jax not installed ({JAX_INSTALL})")
        )
    for p in peers:
        if p.status != "ok":
            print(f"- {p.name}: {p.status}")
            continue
        t0 = time.perf_counter()
        miac = p.call()  # compiles numba / JAX; the agreement check
        p.first_call_s = time.perf_counter() - t0
        p.miac_diff = rel_diff(miac, ref)
        if not p.miac_diff <= RTOL:
            p.status = "failing"
            print(f"- {p.name}: MIAC differs from usvcore's by {p.miac_diff:.1e} > {RTOL:.0e}")
    timed = [p for p in peers if p.status == "ok"]
    for _ in range(rounds):
        for p in timed:
            cu, wu = measured(usv.call)
            cp, wp = measured(p.call)
            usv.cpu.append(cu)
            usv.wall.append(wu)
            p.cpu.append(cp)
            p.wall.append(wp)
            p.ratios.append(cp / cu)

    def rates(r: Route) -> dict:
        if not r.cpu:
            return {"name": r.name, "status": r.status, "miac_rel_diff": r.miac_diff}
        return {
            "name": r.name,
            "status": r.status,
            "miac_rel_diff": r.miac_diff,
            "cores": r.cores,
            "cpu_s_median": float(np.median(r.cpu)),
            "wall_s_median": float(np.median(r.wall)),
            "run_steps_per_cpu_s": run_steps / float(np.median(r.cpu)),
            "run_steps_per_wall_s_per_core": run_steps / float(np.median(r.wall)) / r.cores,
            "usvcore_ratio": float(np.median(r.ratios)) if r.ratios else 1.0,
            "first_call_s": r.first_call_s,
            "samples": len(r.cpu),
        }

    out = {
        "n_runs": b.n_runs,
        "n_steps": b.n_steps,
        "t_final": b.s.t_final,
        "threads": threads,
        "rounds": rounds,
        "routes": [rates(usv)] + [rates(p) for p in peers],
    }
    print_table(out)
    return out


def print_table(out: dict) -> None:
    print(
        f"\n### Batch of {out['n_runs']} runs x {out['n_steps']} steps "
        f"(t_final = {out['t_final']:.6g} s, threads = {out['threads']}, {out['rounds']} rounds)\n"
    )
    print(
        "| route | run-steps / core-s (CPU) | run-steps / s / core (wall) | "
        "usvcore / route | MIAC rel. diff. to usvcore |"
    )
    print("|---|---|---|---|---|")
    for r in out["routes"]:
        if "run_steps_per_cpu_s" not in r:
            diff = f"{r['miac_rel_diff']:.1e}" if r["status"] == "failing" else ""
            print(f"| {r['name']} | {r['status']} | | | {diff} |")
            continue
        diff = "(reference)" if r["name"].startswith("usvcore") else f"{r['miac_rel_diff']:.1e}"
        ratio = "1" if r["name"].startswith("usvcore") else f"{r['usvcore_ratio']:.2f}"
        print(
            f"| {r['name']} | {r['run_steps_per_cpu_s'] / 1e6:.3g} M | "
            f"{r['run_steps_per_wall_s_per_core'] / 1e6:.3g} M | {ratio} | {diff} |"
        )
    compiles = [
        f"{r['name']} {r['first_call_s']:.1f} s" for r in out["routes"] if r.get("first_call_s")
    ]
    if compiles:
        print(
            f"\nFirst call (compiles where not compiled yet, and the agreement check; not timed): {'; '.join(compiles)}"
        )


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(
        description="simulate_batch against batch loops vectorised over runs (numpy, numba "
        "prange, JAX), each checked against its MIAC before it is timed"
    )
    p.add_argument("--runs", type=int, nargs="+", default=[256], help="batch sizes (256)")
    p.add_argument("--t-final", type=float, default=None, help="end time, s (SET1's, 32.566)")
    p.add_argument("--threads", type=int, default=None, help="threads (the process's cores)")
    p.add_argument("--rounds", type=int, default=None, help="interleaved rounds (3)")
    p.add_argument("--seed", type=int, default=SEED)
    p.add_argument("--quick", action="store_true", help="N = 64, t_final = 2 s, 2 rounds")
    p.add_argument("--json", type=Path, default=None, help="write the numbers here")
    args = p.parse_args(argv)
    threads = args.threads or usvcore.batch.default_threads()
    t_final = args.t_final if args.t_final is not None else (2.0 if args.quick else None)
    rounds = args.rounds or (2 if args.quick else 3)
    sizes = [64] if args.quick and args.runs == [256] else args.runs
    versions = {}
    for mod in ("numpy", "numba", "jax"):
        try:
            versions[mod] = __import__(mod).__version__
        except ImportError:
            versions[mod] = "not installed"
    load = os.getloadavg()
    print("### Batch peers\n")
    print(f"- usvcore {usvcore.__version__}, " + ", ".join(f"{k} {v}" for k, v in versions.items()))
    print(f"- threads {threads}, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at start")
    print(f"- MIAC agreement required before timing: relative difference <= {RTOL:.0e}")
    results = [bench_size(n, t_final, threads, rounds, args.seed) for n in sizes]
    end_load = os.getloadavg()[0]
    if "numba" in sys.modules:
        try:
            versions["numba threading layer"] = sys.modules["numba"].threading_layer()
        except ValueError:  # no parallel kernel ran
            pass
        else:
            print(f"\nnumba threading layer: {versions['numba threading layer']}")
    print(f"\nload average (1 min) at the end: {end_load:.2f}")
    if args.json is not None:
        doc = {
            "versions": versions,
            "threads": threads,
            "load_start": load,
            "load_end": end_load,
            "rtol": RTOL,
            "sizes": results,
        }
        args.json.write_text(json.dumps(doc, indent=2) + "\n")


if __name__ == "__main__":
    main()

"""Speed of user laws (issue 13), three ratios, each against its peer measured in the same run,
interleaved, by medians (and minima) of repeated timings, in wall time and in the process's CPU time:

1. a CompiledLaw C3 (examples/c3_compiled_law.py) on SET1 vs the built-in ``dobsmc``;
2. a PythonLaw run (C2, examples/c2_python_law.py) vs the same number of plain Python calls of
   its ``fn`` (a loop over prepared inputs: what the law costs without the core);
3. a batch of CompiledLaw runs on 2 threads vs 1 thread (``simulate_batch``), beside the same
   batch of the built-in law (what 2 threads give on the machine at that moment);
4. a law that writes zeros, as a numba ``cfunc`` vs as a C function of the same signature
   compiled here by the system's C compiler (``$CC`` or ``cc``; skipped without one), each run on
   SET1: what numba's entry point costs over a plain C call inside a run;
5. the C3 of ratio 1 written in C (``benches/c3_law.c``, the same operations in the same order,
   ``cc -O2``; skipped without a C compiler) against the built-in ``dobsmc``, and the numba
   cfunc against it: what the call of a law written with full 3 x 3 matrices costs whatever
   compiles it, and what numba's code costs over a C compiler's. Both runs must give the
   built-in's trajectory bit for bit before they are timed.

    python benches/laws.py [--repeats N]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import usvcore

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))

from c2_python_law import c2_law  # noqa: E402
from c3_compiled_law import c3_law  # noqa: E402

ZERO_C = """
void zero_law(double t, const double *eta, const double *nu, const double *ref,
              const double *z, const double *p, double *tau, double *z_dot, double *d_hat) {
    tau[0] = 0.0; tau[1] = 0.0; tau[2] = 0.0;
}
"""


def zero_laws() -> tuple[usvcore.CompiledLaw, usvcore.CompiledLaw] | None:
    """The zero law as a numba cfunc and as a C function (None without a C compiler)."""
    import ctypes
    import os
    import shutil
    import subprocess
    import tempfile

    from numba import cfunc

    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        return None
    lib_dir = Path(tempfile.mkdtemp(prefix="usvcore-zero-law-"))
    (lib_dir / "zero.c").write_text(ZERO_C)
    lib_path = lib_dir / "libzero.so"
    subprocess.run(
        [cc, "-O2", "-shared", "-fPIC", "-o", str(lib_path), str(lib_dir / "zero.c")], check=True
    )
    c_fn = ctypes.CDLL(str(lib_path)).zero_law

    @cfunc(usvcore.LAW_SIGNATURE, nopython=True, error_model="numpy")
    def zero_nb(t, eta, nu, ref, z, p, tau, z_dot, d_hat):  # noqa: ARG001
        tau[0] = 0.0
        tau[1] = 0.0
        tau[2] = 0.0

    c_law = usvcore.CompiledLaw(c_fn, n_states=0, name="zero (C)")
    return usvcore.CompiledLaw(zero_nb, n_states=0, name="zero (numba)"), c_law


def c3_in_c() -> usvcore.CompiledLaw | None:
    """``benches/c3_law.c`` compiled here as a CompiledLaw with the params of ``c3_law()``
    (None without a C compiler)."""
    import ctypes
    import os
    import shutil
    import subprocess
    import tempfile

    from c3_compiled_law import _LAYOUT, ObserverStart, c3_params

    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        return None
    offsets = [
        f"-D{macro}={_LAYOUT.offset(name)}"
        for macro, name in (("M", "M"), ("M_INV", "M_inv"), ("D", "D"), ("K", "K"))
        + (("EPS", "eps"), ("DELTA", "Delta"), ("H_INV", "H_inv"), ("C", "C"))
    ]
    lib_path = Path(tempfile.mkdtemp(prefix="usvcore-c3-law-")) / "libc3.so"
    source = Path(__file__).resolve().parent / "c3_law.c"
    flags = ["-O2", "-ffp-contract=off", "-shared", "-fPIC", *offsets]
    subprocess.run([cc, *flags, "-o", str(lib_path), str(source), "-lm"], check=True)
    c3 = usvcore.DobSmc()
    start = ObserverStart(tuple(c3.d_hat0), tuple(np.linalg.inv(c3.h).ravel()))
    fn = ctypes.CDLL(str(lib_path)).c3_law
    return usvcore.CompiledLaw(
        fn, n_states=3, params=c3_params(), initial_state=start, name="c3 (C)"
    )


def timed(f) -> tuple[float, float]:
    """Wall time and CPU time of the process (the CPU time is less disturbed by other jobs on a
    shared machine; for one thread it is the work done)."""
    w0, c0 = time.perf_counter(), time.process_time()
    f()
    return time.perf_counter() - w0, time.process_time() - c0


def ratio(name: str, a, b, repeats: int, label_a: str, label_b: str) -> None:
    ta, tb = [], []
    for _ in range(repeats):
        ta.append(timed(a))
        tb.append(timed(b))
    for kind, i in (("wall", 0), ("cpu", 1)):
        xa, xb = [x[i] for x in ta], [x[i] for x in tb]
        ma, mb = statistics.median(xa), statistics.median(xb)
        print(
            f"{name} [{kind}]: {label_a} median {ma * 1e3:.1f} ms (min {min(xa) * 1e3:.1f}), "
            f"{label_b} median {mb * 1e3:.1f} ms (min {min(xb) * 1e3:.1f}); "
            f"ratio {ma / mb:.2f} by medians, {min(xa) / min(xb):.2f} by minima"
        )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    n = args.repeats

    law = c3_law()
    usvcore.simulate("SET1", law, t_final=1.0)  # warm up (pool, pages)
    ratio(
        "1. C3 on SET1",
        lambda: usvcore.simulate("SET1", law),
        lambda: usvcore.simulate("SET1", "dobsmc"),
        n,
        "CompiledLaw",
        "built-in dobsmc",
    )

    c2 = c2_law()
    calls = []
    fn = c2.fn

    def counting(t, eta, nu, ref, z):
        calls.append(t)
        return fn(t, eta, nu, ref, z)

    t_final = 5.0
    usvcore.simulate("SET1", usvcore.PythonLaw(counting, 3), t_final=t_final)
    n_calls = len(calls)
    rng = np.random.default_rng(0)
    inputs = [
        (
            0.1 * i,
            rng.normal(size=3),
            rng.normal(size=3),
            rng.normal(size=(3, 3)),
            rng.normal(size=3),
        )
        for i in range(64)
    ]

    def plain() -> None:
        for i in range(n_calls):
            fn(*inputs[i & 63])

    print(f"2. PythonLaw C2 on SET1, t_final = {t_final}: {n_calls} calls of fn per run")
    ratio(
        "2. PythonLaw run vs plain calls",
        lambda: usvcore.simulate("SET1", c2, t_final=t_final),
        plain,
        max(3, n // 2),
        "PythonLaw run",
        f"{n_calls} plain calls",
    )

    base = usvcore.Scenario("SET1", law)
    scenarios = [base.replace(controller=c3_law(c3=usvcore.DobSmc(k=8.0 + i))) for i in range(8)]
    ratio(
        "3. batch of 8 CompiledLaw runs",
        lambda: usvcore.simulate_batch(scenarios, threads=1, progress=False),
        lambda: usvcore.simulate_batch(scenarios, threads=2, progress=False),
        max(3, n // 2),
        "1 thread",
        "2 threads",
    )
    zeros = zero_laws()
    if zeros is None:
        print("4. zero law: skipped (no C compiler: set CC)")
    else:
        nb, c = zeros
        usvcore.simulate("SET1", nb, t_final=1.0)
        usvcore.simulate("SET1", c, t_final=1.0)
        ratio(
            "4. zero law on SET1",
            lambda: usvcore.simulate("SET1", nb),
            lambda: usvcore.simulate("SET1", c),
            n,
            "numba cfunc",
            "C function",
        )
    c_law = c3_in_c()
    if c_law is None:
        print("5. C3 in C: skipped (no C compiler: set CC)")
    else:
        builtin_eta = usvcore.simulate("SET1", "dobsmc").eta
        for who in (c_law, law):
            eta = usvcore.simulate("SET1", who).eta
            if not np.array_equal(eta, builtin_eta):
                raise SystemExit(f"5. {who.name}: not the built-in's trajectory")
        ratio(
            "5. C3 on SET1, written in C",
            lambda: usvcore.simulate("SET1", c_law),
            lambda: usvcore.simulate("SET1", "dobsmc"),
            n,
            "C function",
            "built-in dobsmc",
        )
        ratio(
            "5. C3 on SET1, numba against C",
            lambda: usvcore.simulate("SET1", law),
            lambda: usvcore.simulate("SET1", c_law),
            n,
            "numba cfunc",
            "C function",
        )
    # The same batch with the built-in law: what 2 threads give on the machine right now.
    builtin = [s.replace(controller=usvcore.DobSmc(k=8.0 + i)) for i, s in enumerate(scenarios)]
    ratio(
        "3'. the same batch, built-in dobsmc (control)",
        lambda: usvcore.simulate_batch(builtin, threads=1, progress=False),
        lambda: usvcore.simulate_batch(builtin, threads=2, progress=False),
        max(3, n // 2),
        "1 thread",
        "2 threads",
    )


if __name__ == "__main__":
    main()

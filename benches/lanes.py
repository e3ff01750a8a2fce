"""Several runs per core: batches and vector envs with SIMD lanes against the same work without.

Run from the repository root (after ``pip install '.[bench,gym]'``)::

    python benches/lanes.py                      # about three minutes on 2 cores
    python benches/lanes.py --quick              # fewer rounds, shorter runs
    python benches/lanes.py --baseline DIR       # also against another build (a directory
                                                 # holding a ``usvcore`` package: an unpacked
                                                 # wheel of an earlier commit)
    python benches/lanes.py --count              # instructions per run-step (needs valgrind)
    python benches/lanes.py --mix                # their mix in the AVX2 group loop (valgrind,
                                                 # objdump)

What it times, in interleaved rounds (lanes off, lanes on, baseline; again), medians of CPU time:

1. ``simulate_batch`` of ``--runs`` (256) SET1 C3 runs, paper settings (dt = 1 ms, 32,567 RK4
   steps each), ``metrics_only=True``, on one thread: run-steps per second per core, with
   ``lanes=False`` (every run stepped alone: the loop as it was) and ``lanes=True``. Two
   workloads: the same run 256 times, and 256 different runs (gains ``K``, ``eps``,
   ``Delta``, the observer gain and the initial pose drawn from a seeded generator), whose
   lanes share nothing but the reference. Before timing, both ways must give the same MIAC,
   peak error, control effort and observer error, bit for bit.
2. The vector env ``usvcore/PathTracking-v0`` at ``--envs`` (256) environments, the seeded
   random actions of ``benches/bench_envs.py``, env-steps per second of CPU time, its plants
   stepped with lanes off and on (the same observations and rewards, bit for bit, checked
   first).

``--baseline DIR`` runs the same two workloads in a subprocess on the build in ``DIR`` (its
``simulate_batch`` has no ``lanes`` argument when it predates them), alternating with this
build's rounds, and gives the ratios of this build with lanes against it.

``--count`` runs a short batch (16 SET1 runs of 5 s) under callgrind with lanes off and on and
prints the instructions per run-step of the core's batch call (``advance_batch``, inclusive).

``--mix`` runs the same batch with lanes under callgrind with ``--dump-instr=yes``, weighs each
instruction of the AVX2 group loop (``advance_group_avx2``, its own instructions, not those of
the functions it calls) by the times it ran, and classes them by their ``objdump`` mnemonic and
operands: packed arithmetic, vector instructions with a stack operand (spills and reloads),
other vector moves, integer work and branches, scalar arithmetic. Per run-step.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import usvcore

BENCHES = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCHES))

TARGET_BATCH = 2.0  # run-steps/s per core with lanes over without, at least
TARGET_ENV = 1.7  # env-steps/s with lanes over without, at least


def scenarios(n: int, t_final: float | None, varied: bool) -> list[usvcore.Scenario]:
    """``n`` SET1 C3 runs: the paper's run ``n`` times, or ``n`` different ones."""
    base = usvcore.Scenario("SET1", "dobsmc", t_final=t_final)
    if not varied:
        return [base] * n
    rng = np.random.default_rng(27)
    out = []
    start = np.array(usvcore.get_trajectory("SET1").eta0)
    for _ in range(n):
        c = usvcore.DobSmc(
            k=rng.uniform(6.0, 14.0, 3),
            epsilon=rng.uniform(60.0, 140.0, 3),
            delta=float(rng.uniform(0.05, 0.2)),
            h=np.diag(rng.uniform(0.1, 0.2, 3)),
        )
        eta0 = start + rng.uniform(-0.5, 0.5, 3) * np.array([1.0, 1.0, 0.2])
        out.append(base.replace(controller=c, initial_state=np.concatenate([eta0, np.zeros(3)])))
    return out


def batch_once(scs: list[usvcore.Scenario], lanes: bool | None) -> tuple[float, object]:
    """CPU seconds of one ``simulate_batch`` on one thread (``lanes=None``: the argument is not
    passed, for a build without it)."""
    kw = {} if lanes is None else {"lanes": lanes}
    t0 = time.process_time()
    out = usvcore.simulate_batch(scs, threads=1, **kw)
    return time.process_time() - t0, out


def indices(b: object) -> np.ndarray:
    """Every index of a batch, as one array (compared bit for bit)."""
    return np.concatenate(
        [
            np.asarray(getattr(b, name), dtype=np.float64).ravel()
            for name in ("miac", "peak_error", "control_effort", "observer_error")
        ]
    )


def env_once(n_envs: int, n_steps: int, lanes: bool | None) -> tuple[float, np.ndarray]:
    """CPU seconds of ``n_steps`` steps of the vector env, and a digest of what it returned."""
    import gymnasium as gym
    import usvcore.envs  # noqa: F401  (registers the envs)
    from bench_envs import actions

    env = gym.make_vec(
        "usvcore/PathTracking-v0", num_envs=n_envs, vectorization_mode="vector_entry_point"
    )
    if lanes is False:
        env.unwrapped._task.lanes = False  # type: ignore[attr-defined]
    acts = actions(n_steps, n_envs, seed=7)
    env.reset(seed=3)
    digest = np.zeros(2)
    t0 = time.process_time()
    for a in acts:
        obs, reward, *_ = env.step(a)
        digest += [float(np.sum(obs, dtype=np.float64)), float(np.sum(reward))]
    cpu = time.process_time() - t0
    env.close()
    return cpu, digest


_CHILD = """
import json, sys
sys.path.insert(0, {benches!r})
import lanes as bench
what, n, steps, t_final = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
if what == "env":
    cpu, digest = bench.env_once(n, steps, None)
    print(json.dumps({{"cpu": cpu, "digest": list(digest)}}))
else:
    scs = bench.scenarios(n, t_final or None, what == "varied")
    cpu, out = bench.batch_once(scs, None)
    print(json.dumps({{"cpu": cpu, "indices": bench.indices(out).tolist()}}))
"""


def baseline_once(directory: str, what: str, n: int, steps: int, t_final: float) -> dict:
    """One round of ``what`` on the build in ``directory``, in its own process."""
    env = dict(os.environ, PYTHONPATH=directory)
    code = _CHILD.format(benches=str(BENCHES))
    args = [sys.executable, "-c", code, what, str(n), str(steps), str(t_final)]
    done = subprocess.run(args, env=env, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def count_instructions() -> None:
    """Instructions per run-step of the core's batch call, lanes off and on (callgrind)."""
    code = (
        "import sys; sys.path.insert(0, {b!r}); import lanes as bench; "
        "bench.batch_once(bench.scenarios(16, 5.0, False), {lanes})"
    )
    steps = 16 * 5000
    for lanes in (False, True):
        out = f"/tmp/usvcore-lanes-{os.getpid()}-{int(lanes)}.cg"
        cmd = [
            "valgrind",
            "--tool=callgrind",
            f"--callgrind-out-file={out}",
            sys.executable,
            "-c",
            code.format(b=str(BENCHES), lanes=lanes),
        ]
        subprocess.run(cmd, capture_output=True, check=True)
        ann = subprocess.run(
            ["callgrind_annotate", "--inclusive=yes", out], capture_output=True, text=True
        ).stdout
        line = next(x for x in ann.splitlines() if "usvcore_core::batch::advance_batch " in x)
        count = int(re.match(r"\s*([\d,]+)", line).group(1).replace(",", ""))  # type: ignore[union-attr]
        print(f"| lanes={lanes} | {count / steps:,.0f} instructions per run-step |")
        os.remove(out)


def _callgrind_costs(path: str, function: str) -> dict[int, int]:
    """Instructions executed at each address of ``function``'s own code, from a callgrind file
    written with ``--dump-instr=yes`` (positions ``instr line``)."""
    lines = Path(path).read_text().splitlines()
    ids = {
        m.group(1)
        for x in lines
        if (m := re.match(r"c?fn=\((\d+)\) (.*)", x)) and function in m.group(2)
    }
    costs: dict[int, int] = {}
    addr, mine, after_call = 0, False, False
    for x in lines:
        if x.startswith("fn="):
            m = re.match(r"fn=\((\d+)\)", x)
            mine = m is not None and m.group(1) in ids
            continue
        if x.startswith("calls="):
            after_call = True
            continue
        if not x or x[0] not in "+-*0123456789":
            continue
        parts = x.split()
        a = parts[0]
        if a.startswith("0x"):
            addr = int(a, 16)
        elif a[0] in "+-":
            addr += int(a)
        cost = int(parts[2]) if len(parts) > 2 else 0
        if after_call:  # the cost of the call it follows, inclusive: not this function's own
            after_call = False
            continue
        if mine:
            costs[addr] = costs.get(addr, 0) + cost
    return costs


def _disassembly(library: str, function: str) -> dict[int, tuple[str, str]]:
    """``address: (mnemonic, operands)`` of ``function`` in ``library``, by ``objdump -d``."""
    out = subprocess.run(
        ["objdump", "-d", "--no-show-raw-insn", library], capture_output=True, text=True, check=True
    ).stdout
    code: dict[int, tuple[str, str]] = {}
    inside = False
    for x in out.splitlines():
        if x.endswith(">:"):
            inside = function in x
            continue
        m = re.match(r"\s+([0-9a-f]+):\s+(\S+)\s*(.*)", x)
        if inside and m:
            code[int(m.group(1), 16)] = (m.group(2), m.group(3))
    return code


def _kind(op: str, args: str) -> str:
    vector = "%ymm" in args or "%xmm" in args
    if vector and "(%rsp)" in args:
        return "vector, with a stack operand (spills, reloads, lane values staged)"
    moves = ("vmov", "vbroadcast", "vblend", "vinsert", "vextract", "vunpck", "vperm", "vshuf")
    if vector and op.startswith(moves):
        return "vector moves, broadcasts, blends, inserts, extracts"
    if "%ymm" in args:
        return "4-wide (ymm) arithmetic and logic"
    if vector and op.endswith("sd"):
        return "scalar double arithmetic"
    if vector:
        return "other xmm (2-wide, compares, conversions)"
    if op.startswith("j") or op in ("call", "ret"):
        return "branches and calls"
    return "integer work (moves, lea, arithmetic, compares)"


def instruction_mix() -> None:
    """The mix of the AVX2 group loop's own instructions per run-step (callgrind, objdump)."""
    from usvcore import _core

    function = "advance_group_avx2"
    runs, steps = 16, 16 * 5000
    out = f"/tmp/usvcore-mix-{os.getpid()}.cg"
    code = (
        f"import sys; sys.path.insert(0, {str(BENCHES)!r}); import lanes as bench; "
        f"bench.batch_once(bench.scenarios({runs}, 5.0, False), True)"
    )
    cmd = ["valgrind", "--tool=callgrind", "--dump-instr=yes", f"--callgrind-out-file={out}"]
    subprocess.run([*cmd, sys.executable, "-c", code], capture_output=True, check=True)
    costs = _callgrind_costs(out, function)
    os.remove(out)
    disassembly = _disassembly(str(_core.__file__), function)
    if not costs or not disassembly:
        raise SystemExit(f"{function} not found (a build without AVX2 lanes?)")
    kinds: dict[str, int] = {}
    for addr, cost in costs.items():
        kind = _kind(*disassembly.get(addr, ("?", "")))
        kinds[kind] = kinds.get(kind, 0) + cost
    total = sum(kinds.values())
    print(f"{function}: {total / steps:,.0f} instructions of its own per run-step\n")
    print("| kind | per run-step | share |")
    print("|---|---|---|")
    for kind, cost in sorted(kinds.items(), key=lambda kv: -kv[1]):
        print(f"| {kind} | {cost / steps:,.0f} | {100 * cost / total:.0f}% |")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--runs", type=int, default=256)
    p.add_argument("--envs", type=int, default=256)
    p.add_argument("--env-steps", type=int, default=300)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--quick", action="store_true")
    p.add_argument("--baseline", metavar="DIR")
    p.add_argument("--count", action="store_true")
    p.add_argument("--mix", action="store_true")
    a = p.parse_args()
    if a.count:
        count_instructions()
        return
    if a.mix:
        instruction_mix()
        return
    rounds, t_final = (3, 8.0) if a.quick else (a.rounds, 0.0)
    print(f"load {os.getloadavg()[0]:.2f}; {a.runs} runs; {rounds} rounds")

    for what in ("same", "varied"):
        scs = scenarios(a.runs, t_final or None, what == "varied")
        first = batch_once(scs, False)[1]
        run_steps = int(np.sum(first.steps))  # type: ignore[attr-defined]
        off = indices(first)
        on = indices(batch_once(scs, True)[1])
        if not np.array_equal(off.view(np.uint64), on.view(np.uint64)):
            raise SystemExit(f"{what}: the indices with lanes differ from those without")
        times: dict[str, list[float]] = {"off": [], "on": [], "base": []}
        for _ in range(rounds):
            times["off"].append(batch_once(scs, False)[0])
            times["on"].append(batch_once(scs, True)[0])
            if a.baseline:
                r = baseline_once(a.baseline, what, a.runs, 0, t_final)
                if not np.array_equal(np.asarray(r["indices"]), on):
                    raise SystemExit(f"{what}: the baseline's indices differ")
                times["base"].append(r["cpu"])
        rate = {k: run_steps / statistics.median(v) for k, v in times.items() if v}
        print(f"\n### simulate_batch, {what} runs, {run_steps:,} run-steps, 1 thread\n")
        print("| build | run-steps/s per core | CPU s (median) | ratio to lanes off |")
        print("|---|---|---|---|")
        for k, name in (("base", "baseline"), ("off", "lanes off"), ("on", "lanes on")):
            if k in rate:
                print(
                    f"| {name} | {rate[k]:,.0f} | {statistics.median(times[k]):.3f} | "
                    f"{rate[k] / rate['off']:.2f} |"
                )
        if "base" in rate:
            print(f"\nlanes on / baseline: **{rate['on'] / rate['base']:.2f}**")
        print(f"target: at least {TARGET_BATCH} against the build before lanes (on / baseline)")

    env_off = env_once(a.envs, a.env_steps, False)
    env_on = env_once(a.envs, a.env_steps, True)
    if not np.array_equal(env_off[1], env_on[1]):
        raise SystemExit("env: observations or rewards with lanes differ from those without")
    etimes: dict[str, list[float]] = {"off": [], "on": [], "base": []}
    for _ in range(rounds):
        etimes["off"].append(env_once(a.envs, a.env_steps, False)[0])
        etimes["on"].append(env_once(a.envs, a.env_steps, True)[0])
        if a.baseline:
            etimes["base"].append(baseline_once(a.baseline, "env", a.envs, a.env_steps, 0.0)["cpu"])
    erate = {k: a.envs * a.env_steps / statistics.median(v) for k, v in etimes.items() if v}
    print(f"\n### PathTracking-v0 vector env, {a.envs} envs, {a.env_steps} steps\n")
    print("| build | env-steps/s (CPU) | ratio to lanes off |")
    print("|---|---|---|")
    for k, name in (("base", "baseline"), ("off", "lanes off"), ("on", "lanes on")):
        if k in erate:
            print(f"| {name} | {erate[k]:,.0f} | {erate[k] / erate['off']:.2f} |")
    if "base" in erate:
        print(f"\nlanes on / baseline: **{erate['on'] / erate['base']:.2f}**")
    print(f"target: at least {TARGET_ENV} against the build before lanes")


if __name__ == "__main__":
    main()

"""Memory grows with the records kept, not the steps taken.

One simulated hour at 1 kHz (3.6e6 RK4 steps, 7.2e6 stage times) with ``record_every=100``
keeps 36001 samples (7.2 MB); sampled whole, its reference alone would take 518 MB. The run is
measured in a fresh interpreter by its peak resident set size (which counts the core's Rust
allocations too, unlike tracemalloc): the kernel's high-water mark is reset just before the run
(``/proc/self/clear_refs``), so the peak is the run's own.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

SCRIPT = r"""
import json
import numpy as np
import usvcore

def kib(key):
    with open("/proc/self/status") as fh:
        return next(int(line.split()[1]) for line in fh if line.startswith(key))

def reset_peak():
    with open("/proc/self/clear_refs", "w") as fh:
        fh.write("5")  # VmHWM := VmRSS

usvcore.simulate("SET1", "dobsmc", t_final=1.0, record_every=100)  # imports, caches
reset_peak()
before = kib("VmRSS")
res = usvcore.simulate("SET1", "dobsmc", t_final=3600.0, record_every=100)
peak = kib("VmHWM")
# The same measure sees a new allocation of 100 MB (so a small growth is not blindness).
reset_peak()
rss = kib("VmRSS")
probe = np.ones(100 * 2**20 // 8)
probe_peak = kib("VmHWM")
print(json.dumps({
    "grown_kib": peak - before, "probe_kib": probe_peak - rss, "samples": int(res.t.size),
    "status": res.status, "t_end": float(res.t[-1]), "steps": res.steps,
    "probe": float(probe.sum()),
    "record_bytes": sum(
        a.nbytes for a in (res.t, res.eta, res.nu, res.eta_d, res.eta_d_dot, res.error, res.tau,
                           res.disturbance, res.disturbance_estimate)
    ),
}))
"""


@pytest.mark.skipif(sys.platform != "linux", reason="reads the peak RSS from /proc (Linux)")
def test_an_hour_at_1khz_adds_under_50_mb_to_the_peak() -> None:
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True, timeout=600
    )
    m = json.loads(out.stdout)
    assert m["status"] == "ok" and m["steps"] == 3_600_000 and m["t_end"] == 3600.0
    assert m["samples"] == 36001
    grown_mb = m["grown_kib"] * 1024 / 1e6
    assert grown_mb < 50.0, f"peak RSS grew by {grown_mb:.1f} MB"
    # The measure is not blind: it sees a fresh 100 MB array as at least 100 MB ...
    assert m["probe_kib"] * 1024 / 1e6 > 100.0
    # ... and the run's own 7.2 MB of records. Not all of them: pages the interpreter had
    # already touched and freed before the run (malloc's free lists) are reused without raising
    # the resident set, which measured 6.9 MB in 2 of 7 runs. Half the records is far above the
    # noise of that reuse (a few hundred kB) and far above the 0 MB of a blind measure.
    records_mb = m["record_bytes"] / 1e6
    assert records_mb == pytest.approx(7.2, rel=0.01)
    assert grown_mb > 0.5 * records_mb, (
        f"peak RSS grew by only {grown_mb:.1f} MB for {records_mb:.1f} MB of records"
    )


RECYCLE_SCRIPT = r"""
import json, resource
import numpy as np
import usvcore

def faults():
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt

def run():
    return usvcore.simulate("SET1", "dobsmc")  # 6.5 MB of records

keep = run()                                   # imports, first allocation
run(); run()
f0 = faults()
for _ in range(5):
    res = run()
    del res
recycled = (faults() - f0) / 5
# A result that is kept holds its buffers: the next run needs new memory and pays for it.
f0 = faults()
held = [run() for _ in range(3)]
fresh = (faults() - f0) / 3
a, b = held[0], held[1]
print(json.dumps({
    "recycled": recycled,
    "fresh": fresh,
    "distinct": not np.shares_memory(a.eta, b.eta),
    "same_values": bool(np.array_equal(a.eta, b.eta) and np.array_equal(a.tau, keep.tau)),
}))
"""


def test_repeated_runs_reuse_their_record_buffers() -> None:
    """Dropped results give their record buffers back (usvcore_core::pool): a SET1 run whose
    predecessor's result is gone takes no page faults for its 6.5 MB of records, while kept
    results keep theirs (not shared, values intact)."""
    out = subprocess.run(
        [sys.executable, "-c", RECYCLE_SCRIPT], capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    m = json.loads(out.stdout)
    # 6.5 MB in 4 kB pages is about 1,600 faults; recycled buffers take (almost) none.
    assert m["recycled"] < 100, m
    try:
        with open("/sys/kernel/mm/transparent_hugepage/enabled") as fh:
            huge_always = "[always]" in fh.read()
    except OSError:
        huge_always = False
    if not huge_always:  # with 2 MB pages everywhere fresh memory faults too rarely to see
        assert m["fresh"] > 800, m  # the measure sees new memory (here about 1,060 a run)
    assert m["distinct"] and m["same_values"], m

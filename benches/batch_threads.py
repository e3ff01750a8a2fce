"""simulate_batch throughput, 1 thread against 2: 100 SET1 runs of C3 (metrics only), after a
4-run warm-up. Run it once per thread count, each in a fresh process, with /usr/bin/time so
the user CPU time shows whether the second core took part:

    /usr/bin/time -f "%e s real %U user" python benches/batch_threads.py 1
    /usr/bin/time -f "%e s real %U user" python benches/batch_threads.py 2
"""

import sys
import time

import usvcore

threads = int(sys.argv[1])
scenarios = [usvcore.Scenario("SET1", "dobsmc")] * 100
usvcore.simulate_batch(scenarios[:4], threads=threads, metrics_only=True)
start = time.perf_counter()
usvcore.simulate_batch(scenarios, threads=threads, metrics_only=True)
print(f"threads={threads}: {time.perf_counter() - start:.3f} s for {len(scenarios)} runs")

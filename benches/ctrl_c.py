"""How fast Ctrl-C stops a batch: ``python benches/ctrl_c.py [--repeat N]``.

A real SIGINT is sent to this process 0.5 s into ``simulate_batch`` (300 SET1 runs of C3 on 2
threads, several seconds of work) and into ``sweep`` on its default threads; the time from the
signal to the KeyboardInterrupt reaching the caller is printed (the target of issue 16: within
0.3 s). Each measurement also checks that the batch had not finished by itself.
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import threading
import time

import usvcore


def latency(run: object) -> float:
    sent: list[float] = []

    def fire() -> None:
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(0.5, fire)
    timer.start()
    try:
        run()  # type: ignore[operator]
    except KeyboardInterrupt:
        return time.perf_counter() - sent[0]
    finally:
        timer.cancel()
    raise RuntimeError("the batch finished before Ctrl-C; make it longer")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    sc = [usvcore.Scenario("SET1", "dobsmc", record_every=1000)] * 300
    routes = {
        "simulate_batch, 2 threads": lambda: usvcore.simulate_batch(sc, threads=2),
        "sweep, default threads": lambda: usvcore.sweep(sc, chunk_size=10),
    }
    print("| route | median | max | of |")
    print("|---|---|---|---|")
    for name, run in routes.items():
        times = [latency(run) for _ in range(args.repeat)]
        print(
            f"| {name} | {statistics.median(times) * 1e3:.0f} ms | {max(times) * 1e3:.0f} ms "
            f"| {len(times)} |"
        )


if __name__ == "__main__":
    main()

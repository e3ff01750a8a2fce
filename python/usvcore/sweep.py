"""``sweep``: scenarios in chunks, on threads of this process or on any
:class:`concurrent.futures.Executor`.

Each chunk is one :func:`usvcore.simulate_batch` call; the chunks' results are joined in the
order of the scenarios. Where the chunks run:

- no executor (the default): on a pool of threads in this process, one per core. The core
  releases the interpreter while it steps, so the threads run in parallel, and a plain script
  needs no ``if __name__ == "__main__":`` guard; Ctrl-C stops the sweep.
- a process pool, ``executor=concurrent.futures.ProcessPoolExecutor()``: scenarios and results
  pickle, so this works too. Process pools start their workers by ``spawn`` or ``forkserver``
  (the default on macOS and Windows, and on Linux from Python 3.14), which re-imports the
  script in every worker: a script that makes a process pool must then create it under
  ``if __name__ == "__main__":``, or each worker makes a pool of its own and the pool breaks
  (``BrokenProcessPool``). Notebooks and ``python -c`` need no guard.
- a Dask cluster, unchanged::

      from dask.distributed import Client
      with Client("tcp://scheduler:8786") as client:      # or Client(LocalCluster(...))
          res = usvcore.sweep(scenarios, executor=client.get_executor(), chunk_size=200)

  (each worker needs usvcore installed), or any other ``Executor``.

Since each run is computed by the same code whatever the chunk, worker or thread count, the
result equals :func:`usvcore.simulate_batch` (and :func:`usvcore.simulate` one by one) bit for
bit.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterable
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ThreadPoolExecutor, wait
from typing import Any

from ._validate import positive_int
from .batch import BatchResult, _batch, default_threads, simulate_batch
from .scenario import Scenario

#: Largest default chunk (scenarios per task).
MAX_DEFAULT_CHUNK = 1000


def _run_chunk(
    scenarios: list[Scenario],
    metrics_only: bool,
    threads: int,
    first_index: int,
    cancel: threading.Event | None = None,
) -> BatchResult:
    """One task: a chunk as a batch (module level, so that it pickles by name); errors name
    scenarios by their index in the whole sweep. ``cancel`` (threads of this process only)
    stops it."""
    return _batch(
        tuple(scenarios), threads, metrics_only, False, first_index=first_index, cancel=cancel
    )


def _default_chunk(n: int, workers: int) -> int:
    """About four chunks per worker, so that uneven chunks balance."""
    return max(1, min(MAX_DEFAULT_CHUNK, math.ceil(n / (4 * workers))))


def sweep(
    scenarios: Iterable[Scenario],
    *,
    executor: Executor | None = None,
    chunk_size: int | None = None,
    metrics_only: bool = True,
    threads: int = 1,
    progress: bool | None = None,
) -> BatchResult:
    """Run scenarios in chunks; the result of :func:`usvcore.simulate_batch`.

    Parameters
    ----------
    scenarios : iterable of Scenario
    executor : concurrent.futures.Executor, optional
        Where the chunks run: default a pool of threads in this process, one per core (created
        and shut down here; no ``__main__`` guard needed); or e.g. a
        :class:`~concurrent.futures.ProcessPoolExecutor` (in a script, create it under
        ``if __name__ == "__main__":``) or ``dask.distributed.Client(...).get_executor()``.
    chunk_size : int, optional
        Scenarios per task; default about four tasks per worker, at most
        :data:`MAX_DEFAULT_CHUNK`.
    metrics_only : bool
        As in :func:`usvcore.simulate_batch` (full records travel back from the workers only
        when asked).
    threads : int
        Core threads per task (1 suits a pool of one worker per core).
    progress : bool, optional
        A tqdm bar over scenarios as chunks complete; default when stderr is a terminal.

    Returns
    -------
    BatchResult
        In the order of ``scenarios``. A run that cannot be made or fed gets status
        ``"failed"`` and a message starting ``scenarios[i]:`` (its place in the whole sweep),
        as in :func:`usvcore.simulate_batch`; the others keep their results.

    Raises
    ------
    ConfigurationError, TypeError
        Bad arguments, or an item that is not a :class:`usvcore.Scenario` (naming its index).
    KeyboardInterrupt
        Ctrl-C: tasks not started are cancelled; on the default threads, the running chunks
        stop within a tick of the core too (a pool made here is shut down).
    """
    items = list(scenarios)
    for i, s in enumerate(items):
        if not isinstance(s, Scenario):
            raise TypeError(f"scenarios[{i}]: expected a usvcore.Scenario, got {type(s).__name__}")
    threads = positive_int("threads", threads)
    if executor is not None and not isinstance(executor, Executor):
        raise TypeError(
            f"executor: expected a concurrent.futures.Executor, got {type(executor).__name__}"
        )
    if not items:
        return simulate_batch([])
    workers = default_threads()
    if executor is not None:
        workers = int(getattr(executor, "_max_workers", None) or workers)
    size = (
        _default_chunk(len(items), workers)
        if chunk_size is None
        else positive_int("chunk_size", chunk_size)
    )
    starts = range(0, len(items), size)
    chunks = [items[i : i + size] for i in starts]

    own = executor is None
    # Threads of this process can be told to stop; tasks on other executors cannot.
    cancel = threading.Event() if own else None
    if own:
        executor = ThreadPoolExecutor(
            max_workers=min(workers, len(chunks)), thread_name_prefix="usvcore-sweep"
        )
    assert executor is not None
    futures: list[Future[BatchResult]] = []
    bar = _bar(progress, len(items))
    try:
        futures = [
            executor.submit(_run_chunk, c, metrics_only, threads, i, *([cancel] if own else []))
            for c, i in zip(chunks, starts, strict=True)
        ]
        sizes = {id(f): len(c) for f, c in zip(futures, chunks, strict=True)}
        pending = set(futures)
        while pending:
            # A short timeout, so that Ctrl-C is seen here even while no chunk completes.
            done, pending = wait(pending, timeout=0.05, return_when=FIRST_COMPLETED)
            for f in done:
                f.result()  # raise the first failure as soon as it is known
                if bar is not None:
                    bar.update(sizes[id(f)])
        return BatchResult.concatenate([f.result() for f in futures])
    except BaseException:
        if cancel is not None:
            cancel.set()
        for f in futures:
            f.cancel()
        raise
    finally:
        if bar is not None:
            bar.close()
        if own:
            executor.shutdown(wait=True, cancel_futures=True)


def _bar(progress: bool | None, total: int) -> Any:
    """A tqdm bar: when asked, or by default when stderr is a terminal."""
    import sys

    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc="sweep")


__all__ = ["MAX_DEFAULT_CHUNK", "sweep"]

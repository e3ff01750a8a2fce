"""``sweep``: scenarios in chunks on any :class:`concurrent.futures.Executor`.

Each chunk is one :func:`usvcore.simulate_batch` call, submitted to the executor; the chunks'
results are joined in the order of the scenarios. Scenarios and results pickle, so the
executor can be

- a local process pool (the default: one process per core, ``spawn`` start method), or
- a Dask cluster, unchanged::

      from dask.distributed import Client
      with Client("tcp://scheduler:8786") as client:      # or Client(LocalCluster(...))
          res = usvcore.sweep(scenarios, executor=client.get_executor(), chunk_size=200)

  (each worker needs usvcore installed), or any other ``Executor`` (threads work too: the core
  releases the interpreter).

Since each run is computed by the same code whatever the chunk, worker or thread count, the
result equals :func:`usvcore.simulate_batch` (and :func:`usvcore.simulate` one by one) bit for
bit.
"""

from __future__ import annotations

import math
import multiprocessing
from collections.abc import Iterable
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from typing import Any

from ._validate import positive_int
from .batch import BatchResult, _batch, default_threads, simulate_batch
from .scenario import Scenario

#: Largest default chunk (scenarios per task).
MAX_DEFAULT_CHUNK = 1000


def _run_chunk(
    scenarios: list[Scenario], metrics_only: bool, threads: int, first_index: int
) -> BatchResult:
    """One task: a chunk as a batch (module level, so that it pickles by name); errors name
    scenarios by their index in the whole sweep."""
    return _batch(tuple(scenarios), threads, metrics_only, False, first_index=first_index)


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
    """Run scenarios in chunks on an executor; the result of :func:`usvcore.simulate_batch`.

    Parameters
    ----------
    scenarios : iterable of Scenario
    executor : concurrent.futures.Executor, optional
        Where the chunks run: default a :class:`ProcessPoolExecutor` with one process per core
        (created and shut down here); or e.g. ``dask.distributed.Client(...).get_executor()``.
    chunk_size : int, optional
        Scenarios per task; default about four tasks per worker, at most
        :data:`MAX_DEFAULT_CHUNK`.
    metrics_only : bool
        As in :func:`usvcore.simulate_batch` (full records travel back from the workers only
        when asked).
    threads : int
        Core threads per task (1 suits a pool of one process per core).
    progress : bool, optional
        A tqdm bar over scenarios as chunks complete; default on a terminal.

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
        Ctrl-C: tasks not started are cancelled (a pool made here is shut down).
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
    if own:
        executor = ProcessPoolExecutor(
            max_workers=min(workers, len(chunks)),
            mp_context=multiprocessing.get_context("spawn"),
        )
    assert executor is not None
    futures: list[Future[BatchResult]] = []
    bar = _bar(progress, len(items))
    try:
        futures = [
            executor.submit(_run_chunk, c, metrics_only, threads, i)
            for c, i in zip(chunks, starts, strict=True)
        ]
        sizes = {id(f): len(c) for f, c in zip(futures, chunks, strict=True)}
        for f in as_completed(futures):
            f.result()  # raise the first failure as soon as it is known
            if bar is not None:
                bar.update(sizes[id(f)])
        return BatchResult.concatenate([f.result() for f in futures])
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    finally:
        if bar is not None:
            bar.close()
        if own:
            executor.shutdown(wait=True, cancel_futures=True)


def _bar(progress: bool | None, total: int) -> Any:
    import sys

    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc="sweep")


__all__ = ["MAX_DEFAULT_CHUNK", "sweep"]

"""``sweep``: scenarios in chunks, on threads of this process or on any
:class:`concurrent.futures.Executor`.

Each chunk is one :func:`usvcore.simulate_batch` call; the chunks' results are joined in the
order of the scenarios. Where the chunks run:

- no executor (the default): on a pool of threads in this process, one per core. The core
  releases the interpreter while it steps, so the threads run in parallel, and a plain script
  needs no ``if __name__ == "__main__":`` guard; Ctrl-C stops the sweep. Python laws are the
  exception (below).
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

Runs of a :class:`usvcore.PythonLaw` are the exception: the law is called with the interpreter
held, so on threads of one process such runs take turns (one at a time in effect). Without an
executor, a sweep with two or more Python-law runs of at least :data:`PROCESS_MIN_LAW_STEPS`
RK4 steps in all (shorter ones are over before worker processes have started), on a machine of
more than one core, runs its chunks on a process pool instead
(:class:`~concurrent.futures.ProcessPoolExecutor`, started by ``spawn``, one worker per core).
Each law must then pickle: a function (or a callable object's class) defined at module level in
a file does; a lambda, a function defined inside another and a function typed at the
interpreter's prompt or in a notebook do not, and are refused with a :class:`TypeError` saying
what to do. A script must call such a sweep under ``if __name__ == "__main__":``; one that does
not gets its chunks on one thread, with a :class:`usvcore.PythonLawSerialWarning` saying so.
Asking for threads for Python laws (``threads`` > 1, or a thread pool of more than one worker)
warns the same. ``executor=concurrent.futures.ThreadPoolExecutor(1)`` keeps them in this
process, one run at a time, without a warning.

Since each run is computed by the same code whatever the chunk, worker or thread count, the
result equals :func:`usvcore.simulate_batch` (and :func:`usvcore.simulate` one by one) bit for
bit.
"""

from __future__ import annotations

import ast
import io
import math
import multiprocessing
import pickle
import sys
import threading
import types
import warnings
from collections.abc import Iterable
from concurrent.futures import (
    FIRST_COMPLETED,
    Executor,
    Future,
    ProcessPoolExecutor,
    ThreadPoolExecutor,
    wait,
)
from typing import Any

from ._validate import positive_int
from .batch import (
    BatchResult,
    _batch,
    _is_python_law_run,
    _python_law_of,
    _serial_warning,
    default_threads,
    simulate_batch,
)
from .errors import PythonLawSerialWarning
from .scenario import Scenario

#: Largest default chunk (scenarios per task).
MAX_DEFAULT_CHUNK = 1000

#: Without an executor, a sweep whose Python-law runs take at least this many RK4 steps in all
#: runs them on worker processes (a few seconds of work at the tens of microseconds a Python
#: law's step takes; each spawned worker takes a few tenths of a second to start and import
#: numpy and usvcore, more on a busy machine).
PROCESS_MIN_LAW_STEPS = 100_000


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


class _MainPickler(pickle.Pickler):
    """A pickler that notes whether what it pickles refers to a function or class of
    ``__main__`` by name (which a spawned worker finds only if ``__main__`` is a file)."""

    uses_main = False

    def persistent_id(self, obj: Any) -> None:
        if isinstance(obj, types.FunctionType | type) and obj.__module__ == "__main__":
            self.uses_main = True
        return None


def _check_pickles(items: list[Scenario]) -> None:
    """Refuse a Python law that cannot reach a worker process (naming its scenario and what to
    do): one that does not pickle, or whose function lives in an interactive ``__main__``."""
    main_file = getattr(sys.modules.get("__main__"), "__file__", None)
    seen: set[int] = set()
    for i, s in enumerate(items):
        law = _python_law_of(s)
        if law is None or id(law) in seen:
            continue
        seen.add(id(law))
        pickler = _MainPickler(io.BytesIO())
        try:
            pickler.dump(s.controller)
        except Exception as exc:
            why = f"it does not pickle ({type(exc).__name__}: {exc})"
        else:
            if not pickler.uses_main or main_file:
                continue
            why = (
                "its function is defined in an interactive session (__main__), where worker "
                "processes cannot import it"
            )
        raise TypeError(
            f"scenarios[{i}]: the PythonLaw {law.name!r} cannot be sent to the worker processes "
            f"on which sweep runs Python laws: {why}. Define its function (and a callable "
            "initial_state) at module level in a file (a lambda or a function defined inside "
            "another does not pickle), or run it in this process, one run at a time, with "
            "executor=concurrent.futures.ThreadPoolExecutor(1)"
        )


def _is_main_guard(node: ast.stmt) -> bool:
    """Whether ``node`` is ``if __name__ == "__main__":`` (either side of the ``==``)."""
    if not isinstance(node, ast.If) or not isinstance(node.test, ast.Compare):
        return False
    test = node.test
    if len(test.ops) != 1 or not isinstance(test.ops[0], ast.Eq):
        return False
    sides = [test.left, test.comparators[0]]
    names = [x for x in sides if isinstance(x, ast.Name) and x.id == "__name__"]
    texts = [x for x in sides if isinstance(x, ast.Constant) and x.value == "__main__"]
    return len(names) == 1 and len(texts) == 1


def _unguarded_script() -> str | None:
    """The path of the script that calls this outside ``if __name__ == "__main__":`` (a spawned
    worker would run that call again), or None: the call is guarded, or made from no script (a
    notebook, ``python -c``, the interpreter's prompt), or where it is cannot be told."""
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if main is None or not path:
        return None
    top = None
    frame = sys._getframe(1)
    while frame is not None:
        if frame.f_globals is vars(main) and frame.f_code.co_name == "<module>":
            top = frame
        frame = frame.f_back  # type: ignore[assignment]
    if top is None:
        return None
    try:
        with open(path, encoding="utf-8") as f:
            tree = ast.parse(f.read())
    except (OSError, SyntaxError, ValueError, UnicodeDecodeError):
        return None
    line = top.f_lineno
    for node in tree.body:
        if node.lineno <= line <= (node.end_lineno or node.lineno):
            return None if _is_main_guard(node) else str(path)
    return None


def _steps(s: Scenario) -> int:
    """About how many RK4 steps the run of ``s`` takes (0 where that cannot be told here: its
    batch reports the scenario's error)."""
    try:
        return int(s.end_time / s.dt)
    except Exception:
        return 0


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
        and shut down here; no ``__main__`` guard needed), or for a sweep of Python laws a pool
        of processes (see Notes); or e.g. a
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
        A tqdm bar over scenarios as chunks complete; default when stderr is a terminal. Its
        text says when Python laws run on processes.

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
    TypeError
        A Python law that cannot be sent to the worker processes of a sweep of Python laws
        (naming its scenario, and what to do).
    KeyboardInterrupt
        Ctrl-C: tasks not started are cancelled; on the default threads, the running chunks
        stop within a tick of the core too (a pool made here is shut down; on its processes,
        the running chunks stop with their workers).

    Warns
    -----
    PythonLawSerialWarning
        Two or more runs of Python laws asked to run on threads (``threads`` > 1, or a
        :class:`~concurrent.futures.ThreadPoolExecutor` of more than one worker), or a script
        that calls a sweep of Python laws outside ``if __name__ == "__main__":`` (they then run
        on one thread of this process).

    Notes
    -----
    A :class:`usvcore.PythonLaw` is called with the Python interpreter held, so runs of Python
    laws on threads of one process take turns, one at a time. Without an executor, a sweep of
    two or more such runs, of at least :data:`PROCESS_MIN_LAW_STEPS` RK4 steps in all, on more
    than one core, runs on a :class:`~concurrent.futures.ProcessPoolExecutor` (``spawn``, one
    worker per core, each starting in a few tenths of a second: it imports numpy and usvcore);
    the results are the same bit for bit. Each law must pickle (its function defined at module
    level in a file), and a script must call the sweep under ``if __name__ == "__main__":``. A
    :class:`usvcore.CompiledLaw` runs on threads like the built-in controllers.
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
    pool = min(workers, len(chunks))
    # Runs of Python laws take turns on threads: without an executor, on processes.
    laws = [s for s in items if _is_python_law_run(s)]
    n_laws = len(laws)
    law_steps = sum(_steps(s) for s in laws)
    processes = own and n_laws > 1 and pool > 1 and law_steps >= PROCESS_MIN_LAW_STEPS
    if n_laws > 1:
        _warn_threads(executor, workers, threads, n_laws)
    if processes:
        script = _unguarded_script()
        if script is not None:
            warnings.warn(
                _serial_warning(
                    "sweep",
                    n_laws,
                    "threads of this process",
                    f"worker processes cannot run them here: the script {script} calls sweep "
                    'outside an if __name__ == "__main__": block (each worker would run the '
                    "script again), so they run on one thread of this process. Put the script's "
                    f"work under that guard to run them on {pool} processes",
                ),
                PythonLawSerialWarning,
                stacklevel=2,
            )
            processes, pool = False, 1
        else:
            _check_pickles(items)
    # Threads of this process can be told to stop; tasks on other executors cannot.
    cancel = threading.Event() if own and not processes else None
    if processes:
        executor = ProcessPoolExecutor(
            max_workers=pool, mp_context=multiprocessing.get_context("spawn")
        )
    elif own:
        executor = ThreadPoolExecutor(max_workers=pool, thread_name_prefix="usvcore-sweep")
    assert executor is not None
    futures: list[Future[BatchResult]] = []
    bar = _bar(
        progress, len(items), f"sweep (Python laws on {pool} processes)" if processes else "sweep"
    )
    try:
        futures = [
            executor.submit(
                _run_chunk, c, metrics_only, threads, i, *([cancel] if cancel is not None else [])
            )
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


def _warn_threads(executor: Executor | None, workers: int, threads: int, n_laws: int) -> None:
    """The PythonLawSerialWarning of a sweep that asks for threads for ``n_laws`` > 1 runs of
    Python laws: ``threads`` > 1, or a thread pool of more than one worker."""
    asked = []
    if threads > 1:
        asked.append(f"threads={threads}")
    if isinstance(executor, ThreadPoolExecutor) and workers > 1:
        asked.append(f"a thread pool of {workers} workers")
    if asked:
        warnings.warn(
            _serial_warning(
                "sweep",
                n_laws,
                " and ".join(asked),
                "leave threads at 1 and the executor at its default to run them on processes, "
                "or write the law as a CompiledLaw",
            ),
            PythonLawSerialWarning,
            stacklevel=3,
        )


def _bar(progress: bool | None, total: int, desc: str = "sweep") -> Any:
    """A tqdm bar: when asked, or by default when stderr is a terminal."""
    import sys

    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc=desc)


__all__ = ["MAX_DEFAULT_CHUNK", "PROCESS_MIN_LAW_STEPS", "sweep"]

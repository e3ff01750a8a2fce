"""``simulate_batch``: many runs in the Rust core across threads, and their result.

Each scenario (a :class:`usvcore.Scenario`, the arguments of one :func:`usvcore.simulate` call)
becomes a core run. Runs that share a trajectory, ``dt`` and ``t_final`` share one sampled
reference; the reference is sampled here in Python, chunk by chunk (``CHUNK_STEPS`` steps),
and every chunk is stepped for all its runs by the core's threads with the interpreter released
(``_core.advance_many``). Each run is worked on by one thread with the code of a serial run, so
the results equal :func:`usvcore.simulate` run one by one, bit for bit, for any number of
threads.

Runs of a :class:`usvcore.PythonLaw` are the exception to the parallelism: the law is called with
the interpreter held, so such runs on several threads take turns at it (one at a time in effect,
and slower than on one thread: the threads wait on each other at every call). By default
(``threads=None``) a batch steps its Python-law runs on one thread, apart from its other runs,
which use every core; ``threads`` > 1 asked for two or more Python-law runs steps them on that
many threads as asked, with a :class:`usvcore.PythonLawSerialWarning`. A
:class:`usvcore.CompiledLaw` releases the interpreter and runs on every thread;
:func:`usvcore.sweep` runs Python laws on worker processes.

Array convention: ``A[i, j]`` is scenario ``i``, channel ``j`` (x, y, psi for errors; X, Y, N
for the control).
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import threading
import warnings
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from . import _core
from ._run import PreparedRun, prepare, result
from .errors import ConfigurationError, PythonLawSerialWarning, UsvcoreError
from .laws import PythonLaw
from .path_following import PathFollowing
from .result import SimulationResult
from .scenario import Scenario

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

#: Reference bytes sampled per call into the core (three ``(m, 3)`` float arrays per chunk): runs
#: of different trajectories are stepped together up to this much.
REFERENCE_BUDGET = 64 << 20

#: Batches of at least this many RK4 steps show a progress bar by default (on a terminal).
PROGRESS_MIN_STEPS = 5_000_000

#: ... and so do batches of at least this many steps of :class:`usvcore.PythonLaw` runs (a few
#: seconds at the tens of microseconds a Python law's step takes).
PROGRESS_MIN_LAW_STEPS = 100_000

#: Runs built and stepped together: a batch holds at most this many core runs (about 10 kB each
#: without records) at once, however many scenarios it has.
WAVE = 4096

_ARRAYS = (
    "status",
    "steps",
    "last_valid_time",
    "miac",
    "peak_error",
    "control_effort",
    "observer_error",
)


#: The most histogram bins ``BatchResult.plot`` draws (numpy would try to allocate the edges of
#: any number, and fail with its own error for a huge one).
MAX_BINS = 100_000

#: The bin estimators of :func:`numpy.histogram_bin_edges` (``BatchResult.plot(bins=...)``).
_BIN_ESTIMATORS = ("auto", "fd", "doane", "scott", "stone", "rice", "sturges", "sqrt")


@dataclass(frozen=True)
class BatchResult:
    """The indices of many runs (arrays are read-only; row ``i`` is ``scenarios[i]``).

    Built by :func:`simulate_batch` (and :meth:`concatenate`), not by hand; the constructor's
    parameters are its attributes.

    Parameters
    ----------
    scenarios : tuple of Scenario
        The runs, in order.
    status : (n,) str
        ``"ok"``, ``"diverged"`` (stopped at the divergence bound or a non-finite state; the
        indices cover the valid part) or ``"failed"`` (the run could not be made or fed: a bad
        scenario, a reference that cannot be sampled; indices NaN). ``messages[i]`` says why a
        run is not ok; a failed run's message starts ``scenarios[i]:``.
    messages : tuple of str
        ``""`` for an ok run.
    steps : (n,) int
        RK4 steps taken.
    last_valid_time : (n,) float
        ``t_final`` for an ok run, the end of the valid part of a diverged one, NaN if none.
    miac : (n, 3)
        MIAC (44) of x, y, psi (of the valid part ``[0, last_valid_time]`` for a diverged run).
        NaN for a failed run and for a run with no valid part (one that diverged at its first
        step, ``last_valid_time`` NaN or 0, for which :meth:`SimulationResult.miac` raises
        :class:`usvcore.DivergenceError`): ``numpy.nanmin`` over the batch skips them.
    peak_error : (n, 3)
        ``max |e_j|`` over every step; NaN where ``miac`` is.
    control_effort : (n, 3)
        ``1/(t_f - t_0) * integral |tau_j| dt``; NaN where ``miac`` is.
    observer_error : (n, 3)
        ``d - d-hat`` at the last valid time; NaN for controllers without an observer, for a
        failed run and for a run whose initial state was not valid.
    limited_fraction : (n,)
        Share of actuator updates with a magnitude or rate limit active (0 without actuator
        limits; NaN for a failed run). None (the default) gives zeros.
    results : tuple of SimulationResult (None for a failed run), or None
        The full records, when asked for (``metrics_only=False``).
    """

    scenarios: tuple[Scenario, ...]
    status: NDArray[np.str_]
    messages: tuple[str, ...]
    steps: NDArray[np.int64]
    last_valid_time: NDArray[np.float64]
    miac: NDArray[np.float64]
    peak_error: NDArray[np.float64]
    control_effort: NDArray[np.float64]
    observer_error: NDArray[np.float64]
    results: tuple[SimulationResult | None, ...] | None = None
    limited_fraction: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        if self.limited_fraction is None:
            object.__setattr__(self, "limited_fraction", np.zeros(len(self.scenarios)))
        for name in (*_ARRAYS, "limited_fraction"):
            getattr(self, name).setflags(write=False)

    def __reduce__(self) -> tuple[Any, ...]:
        # Rebuild through __init__, so that unpickled arrays are read-only again.
        return (type(self), tuple(getattr(self, f.name) for f in dataclasses.fields(self)))

    def __len__(self) -> int:
        return len(self.scenarios)

    @property
    def ok(self) -> NDArray[np.bool_]:
        """Which runs reached ``t_final``."""
        return self.status == "ok"

    @classmethod
    def concatenate(cls, parts: Sequence[BatchResult]) -> BatchResult:
        """The batches one after another (all with results, or none).

        Parameters
        ----------
        parts : sequence of BatchResult
            The batches, in order; all with ``results`` or all without.

        Returns
        -------
        BatchResult
            Their rows one after another (an empty batch for no parts).

        Raises
        ------
        ValueError
            Some parts have ``results`` and some do not.
        TypeError
            A part that is not a BatchResult (naming its index).
        """
        for i, p in enumerate(parts):
            if not isinstance(p, BatchResult):
                raise TypeError(
                    f"parts[{i}]: expected a usvcore.BatchResult, got {type(p).__name__}"
                )
        if not parts:
            return _empty()
        with_results = [p.results is not None for p in parts]
        if any(with_results) and not all(with_results):
            raise ValueError("concatenate: some batches have results and some do not")
        results = None
        if all(with_results):
            results = tuple(r for p in parts for r in (p.results or ()))
        return cls(
            scenarios=tuple(s for p in parts for s in p.scenarios),
            messages=tuple(m for p in parts for m in p.messages),
            results=results,
            **{name: np.concatenate([getattr(p, name) for p in parts]) for name in _ARRAYS},
            limited_fraction=np.concatenate([p.limited_fraction for p in parts]),
        )

    def plot(self, *, bins: int | str = "auto") -> Figure:
        """Histograms of MIAC and control effort over the ok runs
        (:func:`usvcore.plots.plot_batch`).

        Parameters
        ----------
        bins : int or str
            As :func:`numpy.histogram_bin_edges` takes them: a number of bins >= 1, or the name
            of an estimator (``"auto"``, ``"fd"``, ``"doane"``, ``"scott"``, ``"stone"``,
            ``"rice"``, ``"sturges"``, ``"sqrt"``).

        Returns
        -------
        matplotlib.figure.Figure

        Raises
        ------
        ValueError
            No run reached ``t_final``.
        ConfigurationError
            A number of bins outside ``[1, MAX_BINS]`` or an unknown estimator.
        TypeError
            ``bins`` is neither an int nor a str.
        """
        from .plots import plot_batch

        if isinstance(bins, str):
            if bins not in _BIN_ESTIMATORS:
                raise ConfigurationError(
                    f"bins: unknown estimator {bins!r}; expected an int >= 1 or one of "
                    f"{list(_BIN_ESTIMATORS)}"
                )
        elif isinstance(bins, bool) or not isinstance(bins, (int, np.integer)):
            raise TypeError(f"bins: expected an int or a str, got {type(bins).__name__}")
        elif not 1 <= bins <= MAX_BINS:
            raise ConfigurationError(f"bins: must be between 1 and {MAX_BINS}, got {bins}")

        return plot_batch(self, bins=bins)

    def to_dict(self) -> dict[str, NDArray[Any]]:
        """One entry per run: the scenario's parameters and the indices, as named columns
        (:func:`usvcore.frames.batch_columns`).

        Returns
        -------
        dict of str to (n,) ndarray
            ``trajectory``, ``controller``, ``dt``, ..., ``controller.k[0]``, ...,
            ``status``, ``miac_x``, ..., ``control_effort_X``, ..., ``limited_fraction``.
        """
        from .frames import batch_columns

        return batch_columns(self)

    def to_dataframe(self) -> pd.DataFrame:
        """A :class:`pandas.DataFrame`, one row per run (columns of :meth:`to_dict`).

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            pandas is not installed (``pip install pandas``).
        """
        from .frames import batch_frame

        return batch_frame(self)

    def __repr__(self) -> str:
        counts = {s: int(np.count_nonzero(self.status == s)) for s in ("ok", "diverged", "failed")}
        text = ", ".join(f"{k} {v}" for k, v in counts.items() if v)
        return f"BatchResult({len(self)} runs: {text or 'none'})"

    def animate(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        fps: float = 10.0,
        speed: float | None = None,
        every: int | None = None,
        frames: int | None = None,
        dpi: float = 80.0,
        figsize: tuple[float, float] = (6.0, 5.0),
        hull_length: float | None = None,
        cmap: str | None = None,
    ) -> Any:
        """An animation of the batch's runs together, one hull, track and force arrow per run
        in its own colour (:func:`usvcore.animation.animate_batch`); failed runs are left out.

        Parameters
        ----------
        path : str or os.PathLike, optional
            The file to write: ``.gif`` (Pillow) or ``.mp4`` (ffmpeg). None: the
            :class:`matplotlib.animation.FuncAnimation` is returned instead.
        fps : float
            Frames per second of the file.
        speed : float, optional
            Simulated seconds per second of the file.
        every : int, optional
            A frame every ``every`` recorded samples (of the longest run).
        frames : int, optional
            The number of frames; at most one of ``speed``, ``every`` and ``frames`` (default
            60 frames).
        dpi : float
            Pixels per inch of the frames.
        figsize : (float, float)
            Width and height (inches).
        hull_length : float, optional
            The drawn hull length (m); default 4 % of the plane shown (plus 2 m).
        cmap : str, optional
            A matplotlib colormap for the runs' colours; default ``"tab10"`` for up to ten
            runs, ``"viridis"`` beyond.

        Returns
        -------
        pathlib.Path or matplotlib.animation.FuncAnimation
            The file written, or the animation when ``path`` is None.

        Raises
        ------
        ConfigurationError
            The batch kept no records (``simulate_batch(..., metrics_only=True)``) or every
            run failed, an unknown suffix or colormap, a writer that is not available, or an
            option out of range.
        TypeError
            An option of the wrong type.
        """
        from .animation import animate_batch

        return animate_batch(
            self,
            path,
            fps=fps,
            speed=speed,
            every=every,
            frames=frames,
            dpi=dpi,
            figsize=figsize,
            hull_length=hull_length,
            cmap=cmap,
        )


def _empty() -> BatchResult:
    nan3 = np.zeros((0, 3))
    return BatchResult(
        scenarios=(),
        status=np.array([], dtype="<U8"),
        messages=(),
        steps=np.zeros(0, dtype=np.int64),
        last_valid_time=np.zeros(0),
        miac=nan3,
        peak_error=nan3.copy(),
        control_effort=nan3.copy(),
        observer_error=nan3.copy(),
    )


def default_threads() -> int:
    """The cores this process may run on.

    Returns
    -------
    int
        The size of the process's CPU affinity set (``os.cpu_count()`` where that is not
        available), at least 1.
    """
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _threads(threads: int | None) -> int:
    if threads is None:
        return default_threads()
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)):
        raise TypeError(f"threads: expected an integer or None, got {threads!r}")
    if threads < 1:
        raise ConfigurationError(f"threads: must be >= 1, got {threads}")
    return int(threads)


def _check_scenario(s: Any, i: int) -> Scenario:
    if not isinstance(s, Scenario):
        raise TypeError(f"scenarios[{i}]: expected a usvcore.Scenario, got {type(s).__name__}")
    return s


def _prepare_at(s: Scenario, i: int) -> PreparedRun | str:
    """Scenario ``i`` prepared (once: its hooks run here), or the message of its failure
    (naming it)."""
    try:
        return prepare(s)
    except UsvcoreError as exc:
        return f"scenarios[{i}]: {exc}"


def _start_at(
    prep: PreparedRun | str, i: int, metrics_only: bool
) -> tuple[PreparedRun, _core.Run] | str:
    """A prepared scenario ``i`` made into a core run, or the message of its failure."""
    if isinstance(prep, str):
        return prep
    try:
        return prep, prep.new_run(records=not metrics_only)
    except UsvcoreError as exc:
        return f"scenarios[{i}]: {exc}"


class _Group:
    """Runs that share a trajectory and time grid, and so each chunk of reference."""

    def __init__(self, prep: PreparedRun, members: list[int]) -> None:
        self.prep = prep
        self.members = members
        self.chunks: Iterator[tuple[int, int]] = prep.chunks()
        self.pending = next(self.chunks, None)


def _progress_to(bar: Any, base: int) -> Callable[[int], object]:
    """The core's progress callback: move ``bar`` to ``base`` plus the steps of this call."""
    return lambda s: bar.update(base + s - bar.n)


def _monitor(bar: Any, base: int, cancel: threading.Event | None) -> Callable[[int], object] | None:
    """The core's callback, called every tick: the progress bar, and a stop (KeyboardInterrupt)
    once ``cancel`` is set (a batch on a worker thread cannot see Ctrl-C itself)."""
    if cancel is None:
        return None if bar is None else _progress_to(bar, base)

    def monitor(steps: int) -> None:
        if cancel.is_set():
            raise KeyboardInterrupt("cancelled")
        if bar is not None:
            bar.update(base + steps - bar.n)

    return monitor


def _progress_bar(
    show: bool | None, total: int, n_runs: int, law_steps: int = 0, n_laws: int = 0
) -> Any:
    if show is None:
        long = total >= PROGRESS_MIN_STEPS or law_steps >= PROGRESS_MIN_LAW_STEPS
        show = long and sys.stderr.isatty()
    if not show:
        return None
    from tqdm import tqdm

    desc = f"simulate_batch ({n_runs} runs)"
    if n_laws:
        desc = f"simulate_batch ({n_runs} runs; {n_laws} of Python laws, one at a time)"
    return tqdm(total=total, unit="step", unit_scale=True, desc=desc)


def _python_law_of(scenario: Scenario) -> PythonLaw | None:
    """The :class:`usvcore.PythonLaw` that ``scenario`` runs, as its controller or as the law
    under a :class:`usvcore.PathFollowing` guidance, or None."""
    controller = scenario.controller
    law = controller.law if isinstance(controller, PathFollowing) else controller
    return law if isinstance(law, PythonLaw) else None


def _is_python_law_run(scenario: Scenario) -> bool:
    """Whether ``scenario`` runs a :class:`usvcore.PythonLaw` (called with the interpreter held:
    such runs take turns on the threads of one process)."""
    return _python_law_of(scenario) is not None


def _serial_warning(where: str, n_laws: int, asked: str, advice: str) -> str:
    """The text of the :class:`usvcore.PythonLawSerialWarning` of ``where`` (``"simulate_batch"``,
    ``"sweep"``) for ``n_laws`` runs of Python laws on ``asked`` (``"threads=2"``, ...)."""
    return (
        f"{where}: {n_laws} runs use a PythonLaw, which is called with the Python interpreter "
        f"held, so on {asked} they run one at a time, and slower than on one thread; {advice}"
    )


def simulate_batch(
    scenarios: Iterable[Scenario],
    *,
    threads: int | None = None,
    metrics_only: bool = True,
    progress: bool | None = None,
    lanes: bool = True,
) -> BatchResult:
    """Run many scenarios in the core across threads, with the interpreter released.

    Parameters
    ----------
    scenarios : iterable of Scenario
        Each the arguments of one :func:`usvcore.simulate` call (``Scenario.replace`` makes
        variations of one).
    threads : int, optional
        Worker threads; default: the cores this process may use, and one thread for the runs of
        :class:`usvcore.PythonLaw` (see Notes). The results do not depend on it.
    metrics_only : bool
        Keep only the indices (the runs record nothing but their end points). With False,
        ``results`` holds each run's :class:`SimulationResult`, as :func:`usvcore.simulate`
        returns it.
    progress : bool, optional
        Show a tqdm bar (in RK4 steps); default: for batches of at least
        :data:`PROGRESS_MIN_STEPS` steps, or :data:`PROGRESS_MIN_LAW_STEPS` steps of Python-law
        runs, on a terminal. Its text says how many runs are of Python laws.
    lanes : bool
        Step runs of the paper's configuration (:class:`usvcore.DobSmc` in its exact form with a
        diagonal observer gain, on the plant alone: no actuator, sampling or environment stage,
        RK4) several per core at once, one per SIMD lane: 4 where the processor has AVX2, else
        2. The results are the same bits either way; False steps every run alone (to compare).
        See the guide's page on batches.

    Returns
    -------
    BatchResult
        Diverged and failed runs are reported in ``status`` and ``messages``, not raised: a
        run that :func:`usvcore.simulate` would refuse (a trajectory that ends before
        ``t_final``, records over the memory budget) or whose reference cannot be sampled
        part-way (a NaN from a user trajectory) gets status ``"failed"`` and a message that
        starts ``scenarios[i]:``; every other run keeps its result.

    Raises
    ------
    ConfigurationError
        Bad ``threads``.
    TypeError
        An item that is not a :class:`usvcore.Scenario` (naming its index), or bad
        ``threads``.
    KeyboardInterrupt
        Ctrl-C: the runs being stepped finish their chunk, the rest stop, nothing is returned.

    Warns
    -----
    PythonLawSerialWarning
        ``threads`` > 1 is asked for a batch with two or more runs of Python laws.

    Notes
    -----
    A :class:`usvcore.PythonLaw` is called with the Python interpreter held, so runs of Python
    laws do not run in parallel on threads: they take turns, one at a time, and on several
    threads they are slower than on one (the threads wait on each other at every call; on 2
    cores, 4 runs of the C2 law of ``examples/c2_python_law.py`` take 2.5 to 3.5 times as long on
    2 threads as on 1). The default ``threads=None`` therefore steps them on one thread, apart
    from the batch's other runs; an explicit ``threads`` > 1 steps them on that many threads
    as asked, with a :class:`usvcore.PythonLawSerialWarning`. To run Python laws in parallel,
    use :func:`usvcore.sweep` (it runs them on worker processes) or write the law as a
    :class:`usvcore.CompiledLaw`, which releases the interpreter and runs on every thread.
    """
    if not isinstance(lanes, bool):
        raise TypeError(f"lanes: expected True or False, got {type(lanes).__name__}")
    return _batch(
        tuple(scenarios),
        threads,
        metrics_only,
        progress,
        first_index=0,
        stacklevel=3,
        lanes=lanes,
    )


def _batch(
    scenarios: tuple[Scenario, ...],
    threads: int | None,
    metrics_only: bool,
    progress: bool | None,
    *,
    first_index: int,
    cancel: threading.Event | None = None,
    stacklevel: int | None = None,
    lanes: bool = True,
) -> BatchResult:
    """:func:`simulate_batch`; error messages number scenarios from ``first_index`` (a chunk of
    a sweep names its scenarios by their place in the whole sweep); setting ``cancel`` stops it
    with KeyboardInterrupt within a tick of the core. ``stacklevel``: where the
    PythonLawSerialWarning points (None: it is not given, the caller said it); ``lanes`` as for
    :func:`simulate_batch`."""
    n_threads = _threads(threads)
    n = len(scenarios)
    if not n:
        return _empty()
    for i, s in enumerate(scenarios):
        _check_scenario(s, first_index + i)
    is_law = [_is_python_law_run(s) for s in scenarios]
    n_laws = sum(is_law)
    if stacklevel is not None and threads is not None and n_threads > 1 and n_laws > 1:
        warnings.warn(
            _serial_warning(
                "simulate_batch",
                n_laws,
                f"threads={n_threads}",
                "leave threads at its default to step them on one thread (the other runs on "
                "every core), run them on processes with usvcore.sweep, or write the law as a "
                "CompiledLaw",
            ),
            PythonLawSerialWarning,
            stacklevel=stacklevel,
        )
    # By default, the runs of Python laws are stepped on one thread, apart from the others.
    law_threads = 1 if threads is None else n_threads
    # Every scenario is prepared once, before anything runs (a scenario that cannot run fails
    # alone, with its message); the core runs are built and stepped WAVE at a time, so a large
    # batch holds a bounded number of them.
    prepared = [_prepare_at(s, first_index + i) for i, s in enumerate(scenarios)]
    total = sum(p.n_steps for p in prepared if not isinstance(p, str))
    law_steps = sum(
        p.n_steps for p, law in zip(prepared, is_law, strict=True) if law and not isinstance(p, str)
    )
    out = _Outcome(n, metrics_only)
    bar = _progress_bar(progress, total, n, law_steps, n_laws)
    try:
        for w0 in range(0, n, WAVE):
            wave = range(w0, min(n, w0 + WAVE))
            made = [_start_at(prepared[i], first_index + i, metrics_only) for i in wave]
            live = [(i, m) for i, m in zip(wave, made, strict=True) if not isinstance(m, str)]
            for i, m in zip(wave, made, strict=True):
                if isinstance(m, str):
                    out.fail(i, m)
            # The other runs on every thread, then the Python laws' on law_threads.
            for part, part_threads in (
                ([(i, m) for i, m in live if not is_law[i]], n_threads),
                ([(i, m) for i, m in live if is_law[i]], law_threads),
            ):
                if not part:
                    continue
                preps = [m[0] for _, m in part]
                runs = [m[1] for _, m in part]
                names = [first_index + i for i, _ in part]
                failures = _step(preps, runs, names, part_threads, bar, cancel, lanes)
                for k, (i, _) in enumerate(part):
                    out.set(i, preps[k], runs[k], failures[k], metrics_only)
                del preps, runs, part
            del made, live
    finally:
        if bar is not None:
            bar.close()
    return out.result(scenarios)


def _step(
    preps: list[PreparedRun],
    runs: list[_core.Run],
    names: list[int],
    n_threads: int,
    bar: Any,
    cancel: threading.Event | None = None,
    lanes: bool = True,
) -> list[str | None]:
    """Step every run to its end; the failure message of each run (naming it as
    ``scenarios[names[i]]``), or None. A reference that cannot be sampled fails the runs that
    share it, and only them."""
    failures: list[str | None] = [None] * len(runs)
    groups: dict[tuple[Any, float, float], _Group] = {}
    for i, p in enumerate(preps):
        key = (p.trajectory, p.spec.dt, p.t_final)
        if key in groups:
            groups[key].members.append(i)
        else:
            groups[key] = _Group(p, [i])
    queue = deque(groups.values())
    while queue:
        # One call into the core: the next chunk of as many groups as the budget allows.
        refs: list[
            tuple[int, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
            | tuple[int, int, str]
        ] = []
        which: list[int] = []
        members: list[int] = []
        taken: list[_Group] = []
        size = 0
        while queue and (not refs or size < REFERENCE_BUDGET):
            group = queue.popleft()
            taken.append(group)
            assert group.pending is not None
            start, stop = group.pending
            path = group.prep.trajectory._core_path
            live = [i for i in group.members if failures[i] is None]
            if not live:  # every run of the group failed: its reference is not needed
                group.pending = None
                continue
            if path is not None:  # SET1/SET2: the core evaluates it, no arrays
                refs.append((start, stop, path))
            else:
                try:
                    refs.append((start, *group.prep.sample(start, stop)))
                except UsvcoreError as exc:
                    for i in live:
                        failures[i] = f"scenarios[{names[i]}]: {exc}"
                    group.pending = None
                    continue
                size += (stop - start) * 72
            members += live
            which += [len(refs) - 1] * len(live)
            group.pending = next(group.chunks, None)
        if not members:
            queue.extend(g for g in taken if g.pending is not None)
            continue
        base = 0 if bar is None else bar.n
        before = [runs[i].steps_taken for i in members]
        outcome = _core.advance_many(
            [runs[i] for i in members],
            refs,
            which,
            threads=n_threads,
            progress=_monitor(bar, base, cancel),
            lanes=lanes,
        )
        for i, failure in zip(members, outcome, strict=True):
            if failure is not None:
                failures[i] = f"scenarios[{names[i]}]: {failure}"
        # A group's next chunk goes into a later call, after the other groups' chunks.
        queue.extend(g for g in taken if g.pending is not None)
        if bar is not None:
            done = sum(
                runs[i].steps_taken - b
                for i, b in zip(members, before, strict=True)
                if failures[i] is None
            )
            bar.update(base + done - bar.n)
    return failures


class _Outcome:
    """The batch's arrays, filled run by run."""

    def __init__(self, n: int, metrics_only: bool) -> None:
        self.status = np.empty(n, dtype="<U8")
        self.steps = np.zeros(n, dtype=np.int64)
        self.last_valid = np.full(n, math.nan)
        self.metrics = {name: np.full((n, 3), math.nan) for name in _ARRAYS[3:]}
        self.limited = np.full(n, math.nan)
        self.messages = [""] * n
        self.results: list[SimulationResult | None] | None = None if metrics_only else [None] * n

    def fail(self, i: int, message: str) -> None:
        self.status[i] = "failed"
        self.messages[i] = message

    def set(
        self, i: int, prep: PreparedRun, run: _core.Run, failure: str | None, metrics_only: bool
    ) -> None:
        if failure is not None:
            self.fail(i, failure)
            return
        raw = run.finish(records=not metrics_only)
        self.status[i] = raw["status"]
        self.messages[i] = raw["status_reason"]
        self.steps[i] = raw["steps"]
        if raw["last_valid_time"] is not None:
            self.last_valid[i] = raw["last_valid_time"]
        # A run that diverged before its first valid step has no valid part: its MIAC, peak
        # error and control effort (which the core reports as 0) stay NaN, so that a minimum
        # over the batch cannot pick it (SimulationResult.miac raises DivergenceError for it).
        no_valid_part = raw["status"] != "ok" and not raw["last_valid_time"]
        for name, values in self.metrics.items():
            if no_valid_part and name != "observer_error":
                continue
            if raw[name] is not None:  # observer_error is None without an observer
                values[i] = raw[name]
        updates = raw.get("actuator_updates", 0)
        self.limited[i] = raw.get("limited_updates", 0) / updates if updates else 0.0
        if self.results is not None:
            self.results[i] = result(raw, prep)

    def result(self, scenarios: tuple[Scenario, ...]) -> BatchResult:
        return BatchResult(
            scenarios=scenarios,
            status=self.status,
            messages=tuple(self.messages),
            steps=self.steps,
            last_valid_time=self.last_valid,
            results=None if self.results is None else tuple(self.results),
            limited_fraction=self.limited,
            **self.metrics,
        )


__all__ = ["BatchResult", "default_threads", "simulate_batch"]

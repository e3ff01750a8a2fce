"""The robustness study: Monte Carlo over model uncertainty, sea state and measurement noise.

``usvcore robustness --n 1000 [--out DIR]`` (or :func:`run_study`) draws ``n`` cases; in each,
every controller (C1 ``"adsc"`` when the core has it, C2 ``"pid"``, C3 ``"dobsmc"``) tracks the
same trajectory under the *same* conditions (a paired comparison):

- **plant**: the nominal vessel perturbed by :func:`usvcore.random_plant` (each parameter
  uniform within its group's spread); the controllers keep the nominal model;
- **sea state**: a current, a gusty wind and a JONSWAP sea with random directions, and speeds,
  heights and periods drawn from the ranges of :class:`StudySettings` (CyberShip scale);
- **digital control**: sampled-data control at ``control_period`` with Gaussian measurement
  noise of random level, and actuator magnitude limits.

A case *fails* for a controller when the run diverged or its actuators were saturated
throughout (a limit active in at least ``saturated_fraction`` of the actuator updates).

Every draw comes from ``numpy.random.SeedSequence(seed)`` spawned per case, and each run's core
seed from the same case sequence, so the study is reproducible bit for bit whatever the thread
count. The runs go through :func:`usvcore.simulate_batch` (the core's threads, the interpreter
released, a progress bar in RK4 steps); its indices are computed over every RK4 step.

Outputs in ``DIR``: ``report.md`` (settings, percentile tables of MIAC and control effort per
controller, the failed cases), ``cases.csv`` (one row per case and controller), ``results.json``
(everything), ``miac.png`` (box plots) and ``effort.png`` (violin plots).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..actuators import ForceLimits
from ..batch import simulate_batch
from ..controllers import DobSmc, get_controller
from ..environment import Current, Environment, Waves, Wind
from ..errors import ConfigurationError
from ..sampling import SampledControl
from ..scenario import Scenario
from ..uncertainty import random_plant
from ..vessel import Vessel, get_vessel

CHANNELS = ("x", "y", "psi")
EFFORT_CHANNELS = ("X", "Y", "N")
PERCENTILES = (5, 25, 50, 75, 95)

#: Controller labels of the paper.
LABELS = {"adsc": "C1 (adsc)", "pid": "C2 (pid)", "dobsmc": "C3 (dobsmc)"}


def available_controllers() -> tuple[str, ...]:
    """The paper's controllers the installed core has, in the paper's order C1, C2, C3.

    Returns
    -------
    tuple of str
        Among ``("adsc", "pid", "dobsmc")``, those :func:`usvcore.get_controller` builds.
    """
    out = []
    for name in ("adsc", "pid", "dobsmc"):
        try:
            get_controller(name)
        except ConfigurationError:
            continue
        out.append(name)
    return tuple(out)


@dataclass(frozen=True)
class StudySettings:
    """What the study draws and how it runs (ranges are uniform; angles in rad).

    Each ``(low, high)`` range is drawn uniformly per case; the directions of the current, the
    wind and the waves are drawn uniformly in ``[0, 2 pi)``.

    Parameters
    ----------
    n : int
        Number of cases, >= 1.
    seed : int
        Seed of the study's ``numpy.random.SeedSequence``, >= 0.
    trajectory : str
        The reference, ``"SET1"`` or ``"SET2"`` (45)-(50).
    t_final : float, optional
        End time (s); default the trajectory's own.
    vessel : str
        The nominal vessel preset (the controllers' model; the plant is a perturbed copy).
    controllers : tuple of str, optional
        The controllers compared; default :func:`available_controllers`.
    paper_disturbance : bool
        Add the paper's lumped disturbance (43) on top of the environment.
    dt : float
        RK4 step (s).
    control_period : float
        Sampled-data control period (s), a whole multiple of ``dt``.
    spread : dict of str to float
        Relative half-widths of the plant's parameter groups (:func:`usvcore.random_plant`).
    current_speed : (float, float)
        Range of the current speed (m/s).
    wind_speed : (float, float)
        Range of the mean wind speed (m/s).
    gust_share : float
        Gust standard deviation as a share of the mean wind speed.
    hs : (float, float)
        Range of the JONSWAP significant wave height (m).
    tp : (float, float)
        Range of the JONSWAP peak period (s), low > 0.
    wave_components : int
        Number of wave components.
    noise_position, noise_heading : (float, float)
        Ranges of the standard deviations of the noise on x, y (m) and psi (rad).
    noise_velocity, noise_yaw_rate : (float, float)
        Ranges of the standard deviations of the noise on u, v (m/s) and r (rad/s).
    force_limits : (float, float, float)
        Actuator magnitude limits on X (N), Y (N), N (N m).
    rate_limits : (float, float, float), optional
        Rate limits (N/s, N/s, N m/s) on top of the force limits; None: none.
    saturated_fraction : float
        In (0, 1]: a run with at least this share of actuator updates limited counts as failed
        (saturated throughout).
    record_every : int
        Record every k-th RK4 step.
    threads : int, optional
        Threads of :func:`usvcore.simulate_batch`; default all the process's cores.

    Raises
    ------
    ConfigurationError
        ``n`` < 1 or ``seed`` < 0 (or not integers); a range that is not finite with
        ``0 <= low <= high``; ``tp`` with a period <= 0; ``saturated_fraction`` outside (0, 1];
        an unknown controller name. (The other fields are checked when the runs are built, by
        :func:`run_study`.)
    TypeError
        A controller that is neither a name nor a controller object, or a range that holds
        something other than numbers.
    ValueError
        A range that is not a pair.
    """

    n: int = 1000
    seed: int = 0
    trajectory: str = "SET1"
    #: End time (s); default the trajectory's own.
    t_final: float | None = None
    vessel: str = "paper"
    controllers: tuple[str, ...] | None = None
    #: Add the paper's lumped disturbance (43) on top of the environment.
    paper_disturbance: bool = False
    dt: float = 1e-3
    control_period: float = 2e-3
    #: Relative half-widths of the plant's parameter groups (see usvcore.uncertainty).
    spread: dict[str, float] = field(
        default_factory=lambda: {
            "mass": 0.1,
            "inertia": 0.2,
            "added_mass": 0.3,
            "damping": 0.3,
            "nonlinear_damping": 0.3,
        }
    )
    current_speed: tuple[float, float] = (0.0, 0.2)
    wind_speed: tuple[float, float] = (0.0, 3.0)
    #: Gust standard deviation as a share of the mean wind speed.
    gust_share: float = 0.15
    hs: tuple[float, float] = (0.0, 0.05)
    tp: tuple[float, float] = (0.8, 1.6)
    wave_components: int = 32
    noise_position: tuple[float, float] = (0.0, 0.02)
    noise_heading: tuple[float, float] = (0.0, 0.01)
    noise_velocity: tuple[float, float] = (0.0, 0.02)
    noise_yaw_rate: tuple[float, float] = (0.0, 0.01)
    force_limits: tuple[float, float, float] = (150.0, 150.0, 100.0)
    #: Rate limits (N/s, N/s, N m/s) on top of the force limits; None: none.
    rate_limits: tuple[float, float, float] | None = None
    saturated_fraction: float = 0.95
    record_every: int = 10
    threads: int | None = None

    def __post_init__(self) -> None:
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 1:
            raise ConfigurationError(f"n: expected an integer >= 1, got {self.n!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigurationError(f"seed: expected an integer >= 0, got {self.seed!r}")
        for name in (
            "current_speed",
            "wind_speed",
            "hs",
            "tp",
            "noise_position",
            "noise_heading",
            "noise_velocity",
            "noise_yaw_rate",
        ):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
                raise ConfigurationError(f"{name}: expected 0 <= low <= high, got ({lo}, {hi})")
        if self.tp[0] <= 0:
            raise ConfigurationError(f"tp: periods must be > 0, got {self.tp}")
        if not 0 < self.saturated_fraction <= 1:
            raise ConfigurationError(
                f"saturated_fraction: must be in (0, 1], got {self.saturated_fraction}"
            )
        names = available_controllers() if self.controllers is None else tuple(self.controllers)
        for c in names:
            get_controller(c)
        object.__setattr__(self, "controllers", names)


@dataclass(frozen=True)
class Case:
    """The conditions of one case (shared by every controller).

    Built by :func:`draw_case`; the constructor's parameters are its attributes.

    Parameters
    ----------
    index : int
        The case's number, ``0 .. n - 1``.
    core_seed : int
        Seed of the core's random sources in the case's runs (noise, gusts, wave phases).
    plant : Vessel
        The perturbed vessel simulated.
    environment : Environment
        Current, gusty wind and JONSWAP waves.
    sampling : SampledControl
        Sampled-data control with the case's measurement noise.
    values : dict of str to float
        Every drawn quantity by name (speeds, directions, ``hs``, ``tp``, noise levels) and the
        plant's parameter ratios to the nominal (``m_ratio``, ``iz_ratio``, ...).
    """

    index: int
    core_seed: int
    plant: Vessel
    environment: Environment
    sampling: SampledControl
    values: dict[str, float]


def draw_case(settings: StudySettings, index: int, seq: np.random.SeedSequence) -> Case:
    """The conditions of case ``index`` from its seed sequence.

    Parameters
    ----------
    settings : StudySettings
        The ranges drawn from.
    index : int
        The case's number (names the plant ``f"case{index}"``).
    seq : numpy.random.SeedSequence
        The case's seed sequence (spawned from ``settings.seed``): the same sequence draws the
        same case.

    Returns
    -------
    Case

    Raises
    ------
    ConfigurationError
        A setting the vessel, environment or sampling stage refuses (an unknown vessel preset,
        a ``control_period`` <= 0, a bad ``spread``...); the message names it.
    TypeError
        A setting of the wrong type.
    """
    rng = np.random.default_rng(seq)
    u = rng.uniform
    nominal = get_vessel(settings.vessel)
    plant = random_plant(nominal, rng, spread=settings.spread, name=f"case{index}")
    v = {
        "current_speed": u(*settings.current_speed),
        "current_direction": u(0, 2 * math.pi),
        "wind_speed": u(*settings.wind_speed),
        "wind_direction": u(0, 2 * math.pi),
        "hs": u(*settings.hs),
        "tp": u(*settings.tp),
        "wave_direction": u(0, 2 * math.pi),
        "noise_position": u(*settings.noise_position),
        "noise_heading": u(*settings.noise_heading),
        "noise_velocity": u(*settings.noise_velocity),
        "noise_yaw_rate": u(*settings.noise_yaw_rate),
    }
    for k in ("m", "iz", "x_udot", "y_vdot", "x_u", "y_v", "n_r"):
        base = getattr(nominal, k)
        v[f"{k}_ratio"] = getattr(plant, k) / base if base else 1.0
    env = Environment(
        current=Current(v["current_speed"], v["current_direction"]),
        wind=Wind(
            v["wind_speed"], v["wind_direction"], gust_std=settings.gust_share * v["wind_speed"]
        ),
        waves=Waves(v["hs"], v["tp"], v["wave_direction"], n_components=settings.wave_components),
    )
    sampling = SampledControl(
        settings.control_period,
        noise_eta=np.array([v["noise_position"], v["noise_position"], v["noise_heading"]]),
        noise_nu=np.array([v["noise_velocity"], v["noise_velocity"], v["noise_yaw_rate"]]),
    )
    core_seed = int(rng.integers(0, 2**63))
    return Case(index, core_seed, plant, env, sampling, v)


def _controller(name: str, nominal: Vessel) -> Any:
    if name == "dobsmc":
        return DobSmc(model=nominal)
    return get_controller(name)


def _scenario(settings: StudySettings, case: Case, controller: str) -> dict[str, Any]:
    nominal = get_vessel(settings.vessel)
    return {
        "trajectory": settings.trajectory,
        "t_final": settings.t_final,
        "controller": _controller(controller, nominal),
        "vessel": case.plant,
        "disturbance": "paper" if settings.paper_disturbance else None,
        "dt": settings.dt,
        "record_every": settings.record_every,
        "actuator": ForceLimits(
            max=np.asarray(settings.force_limits, dtype=np.float64),
            rate=np.asarray(
                math.inf if settings.rate_limits is None else settings.rate_limits,
                dtype=np.float64,
            ),
        ),
        "sampling": case.sampling,
        "environment": case.environment,
        "seed": case.core_seed,
    }


@dataclass(frozen=True)
class Outcome:
    """One controller's run of one case.

    Built by :func:`run_study`; the constructor's parameters are its attributes.

    Parameters
    ----------
    case : int
        The case's index in :attr:`StudyResult.cases`.
    controller : str
        The controller's name.
    status : str
        ``"ok"``, ``"diverged"`` or ``"failed"`` (:class:`usvcore.BatchResult`).
    miac : (float, float, float)
        MIAC (44) of x, y, psi (NaN unless ok).
    effort : (float, float, float)
        Mean absolute control of X, Y, N.
    limited_fraction : float
        Share of actuator updates with a limit active.
    failed : bool
        Whether the case failed for this controller (diverged, could not run, saturated
        throughout, or a non-finite MIAC).
    reason : str
        Why it failed, ``""`` if it did not.
    """

    case: int
    controller: str
    status: str
    miac: tuple[float, float, float]
    effort: tuple[float, float, float]
    limited_fraction: float
    failed: bool
    reason: str


def _outcome(settings: StudySettings, case: int, controller: str, batch: Any, i: int) -> Outcome:
    """Row ``i`` of a :class:`usvcore.BatchResult` as an outcome."""
    status = str(batch.status[i])
    miac = tuple(float(v) for v in batch.miac[i])
    effort = tuple(float(v) for v in batch.control_effort[i])
    limited = float(batch.limited_fraction[i])
    reason = ""
    if status == "failed":
        reason = f"failed: {batch.messages[i]}"
    elif status != "ok":
        reason = f"diverged at t = {batch.last_valid_time[i]:.3f} s: {batch.messages[i]}"
    elif limited >= settings.saturated_fraction:
        reason = f"saturated throughout ({100 * limited:.1f} % of actuator updates limited)"
    elif not all(math.isfinite(m) for m in miac):
        reason = "non-finite MIAC"
    return Outcome(
        case=case,
        controller=controller,
        status=status,
        miac=miac,  # type: ignore[arg-type]
        effort=effort,  # type: ignore[arg-type]
        limited_fraction=limited,
        failed=bool(reason),
        reason=reason,
    )


@dataclass(frozen=True)
class StudyResult:
    """Everything the study produced.

    Built by :func:`run_study`; the constructor's parameters are its attributes.

    Parameters
    ----------
    settings : StudySettings
        The settings of the study.
    cases : tuple of Case
        The cases drawn, in order.
    outcomes : tuple of Outcome
        One per case and controller, case-major.
    seconds : float
        Wall-clock time of the batch of runs (s).
    missing : tuple of str
        The paper's controllers not in the study (not in the core, or not asked for).
    """

    settings: StudySettings
    cases: tuple[Case, ...]
    outcomes: tuple[Outcome, ...]
    seconds: float
    missing: tuple[str, ...]

    def by_controller(self, name: str) -> list[Outcome]:
        """The outcomes of one controller, in case order.

        Parameters
        ----------
        name : str
            The controller's name.

        Returns
        -------
        list of Outcome
            Empty for a controller not in the study.
        """
        return [o for o in self.outcomes if o.controller == name]

    def percentiles(self, name: str, what: str) -> dict[str, list[float]]:
        """Percentiles (``PERCENTILES``) of MIAC or effort per channel over the non-failed runs.

        Parameters
        ----------
        name : str
            The controller's name.
        what : {"miac", "effort"}
            MIAC (44) of x, y, psi, or the control effort of X, Y, N.

        Returns
        -------
        dict of str to list of float
            ``{channel: [5th, 25th, 50th, 75th, 95th percentile]}``; empty lists when every
            run of ``name`` failed.

        Raises
        ------
        AttributeError
            ``what`` is neither ``"miac"`` nor ``"effort"`` (and the controller has runs that
            did not fail).
        """
        rows = [o for o in self.by_controller(name) if not o.failed]
        keys = CHANNELS if what == "miac" else EFFORT_CHANNELS
        out = {}
        for j, k in enumerate(keys):
            vals = np.array([getattr(o, what)[j] for o in rows])
            out[k] = [float(np.percentile(vals, p)) for p in PERCENTILES] if vals.size else []
        return out

    def failures(self) -> list[Outcome]:
        """The outcomes that failed, of every controller.

        Returns
        -------
        list of Outcome
        """
        return [o for o in self.outcomes if o.failed]

    def limited_percentiles(self, name: str) -> list[float]:
        """Percentiles of the share of actuator updates at a limit (all runs).

        Parameters
        ----------
        name : str
            The controller's name.

        Returns
        -------
        list of float
            The ``PERCENTILES`` (5, 25, 50, 75, 95) of ``limited_fraction``; empty for a
            controller not in the study.
        """
        vals = np.array([o.limited_fraction for o in self.by_controller(name)])
        return [float(np.percentile(vals, p)) for p in PERCENTILES] if vals.size else []

    def drivers(self, name: str) -> dict[str, tuple[float, float, float]]:
        """Spearman rank correlation of each drawn quantity with MIAC x + y, MIAC psi and the
        total effort, over the runs of ``name`` that did not fail.

        Parameters
        ----------
        name : str
            The controller's name.

        Returns
        -------
        dict of str to (float, float, float)
            ``{drawn quantity: (rho with MIAC x + y, rho with MIAC psi, rho with the total
            effort)}``; directions (circular) and quantities that did not vary are left out, a
            target that did not vary gives NaN. Empty with fewer than 3 runs that did not fail.
        """
        from scipy.stats import spearmanr

        rows = [o for o in self.by_controller(name) if not o.failed]
        if len(rows) < 3:
            return {}
        targets = [
            np.array([o.miac[0] + o.miac[1] for o in rows]),
            np.array([o.miac[2] for o in rows]),
            np.array([sum(o.effort) for o in rows]),
        ]
        out = {}
        for key in self.cases[0].values:
            if key.endswith("_direction"):  # circular: a rank correlation means nothing
                continue
            v = np.array([self.cases[o.case].values[key] for o in rows])
            if np.ptp(v) == 0:
                continue
            rho = []
            for tgt in targets:
                r = float(spearmanr(v, tgt)[0]) if np.ptp(tgt) > 0 else math.nan
                rho.append(r)
            out[key] = (rho[0], rho[1], rho[2])
        return out


def run_study(settings: StudySettings, *, progress: bool = True) -> StudyResult:
    """Draw the cases, run every controller on each through :func:`usvcore.simulate_batch`
    (metrics only: MIAC, control effort and the share of limited actuator updates are computed
    by the core over every RK4 step), and collect the outcomes.

    Parameters
    ----------
    settings : StudySettings
        What to draw and how to run.
    progress : bool
        Show the batch's progress bar (RK4 steps) on stderr.

    Returns
    -------
    StudyResult

    Raises
    ------
    ConfigurationError
        A setting a case or a scenario refuses (as :func:`draw_case`; a ``dt`` <= 0, a
        ``threads`` < 1...); the message names it. A setting only the core checks (a
        ``control_period`` that is not a multiple of ``dt``) does not raise: the runs fail, with
        the core's message as their ``reason``.
    TypeError
        A setting of the wrong type.
    """
    seqs = np.random.SeedSequence(settings.seed).spawn(settings.n)
    cases = tuple(draw_case(settings, i, s) for i, s in enumerate(seqs))
    names = settings.controllers or ()
    jobs = [(c.index, name) for c in cases for name in names]
    scenarios = [Scenario(**_scenario(settings, cases[i], name)) for i, name in jobs]
    start = time.perf_counter()
    batch = simulate_batch(scenarios, threads=settings.threads, progress=progress)
    seconds = time.perf_counter() - start
    outcomes = tuple(
        _outcome(settings, case, name, batch, i) for i, (case, name) in enumerate(jobs)
    )
    missing = tuple(c for c in ("adsc", "pid", "dobsmc") if c not in names)
    return StudyResult(settings, cases, outcomes, seconds, missing)


__all__ = [
    "Case",
    "Outcome",
    "StudyResult",
    "StudySettings",
    "available_controllers",
    "draw_case",
    "run_study",
]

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

from .actuators import ForceLimits
from .batch import simulate_batch
from .controllers import DobSmc, get_controller
from .environment import Current, Environment, Waves, Wind
from .errors import ConfigurationError
from .sampling import SampledControl
from .scenario import Scenario
from .uncertainty import random_plant
from .vessel import Vessel, get_vessel

CHANNELS = ("x", "y", "psi")
EFFORT_CHANNELS = ("X", "Y", "N")
PERCENTILES = (5, 25, 50, 75, 95)

#: Controller labels of the paper.
LABELS = {"adsc": "C1 (adsc)", "pid": "C2 (pid)", "dobsmc": "C3 (dobsmc)"}


def available_controllers() -> tuple[str, ...]:
    """The paper's controllers the installed core has, in the paper's order C1, C2, C3."""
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
    """What the study draws and how it runs (ranges are uniform; angles in rad)."""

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
    """The conditions of one case (shared by every controller)."""

    index: int
    core_seed: int
    plant: Vessel
    environment: Environment
    sampling: SampledControl
    values: dict[str, float]


def draw_case(settings: StudySettings, index: int, seq: np.random.SeedSequence) -> Case:
    """The conditions of case ``index`` from its seed sequence."""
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
    """One controller's run of one case."""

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
    """Everything the study produced."""

    settings: StudySettings
    cases: tuple[Case, ...]
    outcomes: tuple[Outcome, ...]
    seconds: float
    missing: tuple[str, ...]

    def by_controller(self, name: str) -> list[Outcome]:
        return [o for o in self.outcomes if o.controller == name]

    def percentiles(self, name: str, what: str) -> dict[str, list[float]]:
        """Percentiles (``PERCENTILES``) of MIAC or effort per channel over the non-failed runs."""
        rows = [o for o in self.by_controller(name) if not o.failed]
        keys = CHANNELS if what == "miac" else EFFORT_CHANNELS
        out = {}
        for j, k in enumerate(keys):
            vals = np.array([getattr(o, what)[j] for o in rows])
            out[k] = [float(np.percentile(vals, p)) for p in PERCENTILES] if vals.size else []
        return out

    def failures(self) -> list[Outcome]:
        return [o for o in self.outcomes if o.failed]

    def limited_percentiles(self, name: str) -> list[float]:
        """Percentiles of the share of actuator updates at a limit (all runs)."""
        vals = np.array([o.limited_fraction for o in self.by_controller(name)])
        return [float(np.percentile(vals, p)) for p in PERCENTILES] if vals.size else []

    def drivers(self, name: str) -> dict[str, tuple[float, float, float]]:
        """Spearman rank correlation of each drawn quantity with MIAC x + y, MIAC psi and the
        total effort, over the runs of ``name`` that did not fail."""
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
    by the core over every RK4 step), and collect the outcomes."""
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

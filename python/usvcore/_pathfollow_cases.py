"""The settings and cases of the path-following study (:mod:`usvcore.pathfollow`): the vessel's
jet, the environment, the paths, the guidance laws and their gains, and the cases to run; the
study module runs them and writes the report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .actuators import WaterJet
from .environment import Current, Environment, Hull, Waves, Wind
from .path_following import (
    Alos,
    HeadingFilter,
    Ilos,
    Los,
    PathFollowing,
    SegmentPath,
    SurgeHeadingDobSmc,
    SurgeHeadingPid,
    WaypointPath,
)
from .sampling import SampledControl
from .scenario import Scenario
from .vessel import Vessel, get_vessel

#: CyberShip II's length overall (m): the core's default hull length.
CS2_LENGTH: float = Hull().length

#: The lawn-mower survey pattern (m): three 40 m survey lines along x (north), 10 m apart.
LAWNMOWER = ((0.0, 0.0), (40.0, 0.0), (40.0, 10.0), (0.0, 10.0), (0.0, 20.0), (40.0, 20.0))
PATHS = ("lawnmower", "SET1", "SET2")
GUIDANCE = ("LOS", "ILOS", "ALOS")
LAWS = ("PID", "DOB-SMC")
#: The table's columns: (results.json key, heading).
COLUMNS = (
    ("rms_cross_track", "RMS e (m)"),
    ("max_cross_track", "max abs(e) (m)"),
    ("iae_cross_track", "integral abs(e) (m s)"),
    ("end_cross_track", "mean abs(e), last 10 s (m)"),
    ("finish_time", "time to finish (s)"),
    ("effort_x", "effort X (N)"),
    ("effort_n", "effort N (N m)"),
)
#: The model scale of CyberShip II (about 1:70), for the full-scale sea state in the report.
FROUDE_SCALE = 70.0
#: Records every ``RECORD_PERIOD`` s (the control period): enough for the metrics and figures.
RECORD_PERIOD = 0.05


@dataclass(frozen=True)
class StudySettings:
    """The study's settings (defaults: the full study; the report says why each value).

    Parameters
    ----------
    speed : float
        Desired speed ``U`` (m/s), CyberShip II's real scale is 0.5 to 1.
    current_speed, current_direction : float
        The current (m/s, rad towards, from north): across the survey lines by default.
    wind_speed, wind_gust_std : float
        Mean wind and its gusts (m/s), blowing towards ``current_direction``.
    wave_hs, wave_tp : float
        JONSWAP sea (m, s) travelling towards ``current_direction``.
    lookahead_lengths : float
        ``Delta`` in ship lengths (1.255 m).
    filter_frequency : float
        The heading filter's ``wn`` (rad/s), critically damped.
    thrust_margin : float
        ``thrust_max`` = this times the surge damping force at ``speed``.
    thrust_rise_time, delta_rate : float
        The jet's rates: ``thrust_rate = thrust_max / thrust_rise_time`` (s), ``delta_rate``
        (rad/s).
    dt, control_period : float
        The RK4 step and the sampled-data control period (s); ``control_period`` a multiple
        of ``dt``.
    check_dt : float or None
        One case run again at this step (None: not run).
    transient : float
        ``t_T`` of :func:`usvcore.path_metrics` (s).
    quick : bool
        A reduced set: the lawn-mower path, LOS and ALOS, both laws (4 cases).
    threads : int or None
        Worker threads of the batch (None: every core).
    seed : int
        The run's seed (the wind's gusts, the waves' phases).
    """

    speed: float = 0.75
    current_speed: float = 0.15
    current_direction: float = math.pi / 2
    wind_speed: float = 1.5
    wind_gust_std: float = 0.3
    wave_hs: float = 0.03
    wave_tp: float = 1.1
    lookahead_lengths: float = 2.5
    filter_frequency: float = 1.0
    thrust_margin: float = 3.0
    thrust_rise_time: float = 1.0
    delta_rate: float = 1.0
    dt: float = 0.01
    control_period: float = 0.05
    check_dt: float | None = 0.001
    transient: float = 20.0
    quick: bool = False
    threads: int | None = None
    seed: int = 1

    @property
    def lookahead(self) -> float:
        """``Delta`` (m)."""
        return self.lookahead_lengths * CS2_LENGTH

    @property
    def gamma(self) -> float:
        """ALOS's ``gamma`` (1/(m s)): the linearised cross-track loop
        ``e' = -(U / Delta) e - U beta~``, ``beta~' = -gamma e`` critically damped,
        ``gamma = U / (4 Delta^2)``."""
        return self.speed / (4.0 * self.lookahead**2)

    @property
    def kappa(self) -> float:
        """ILOS's ``kappa`` (m/s): the same double pole, ``kappa = gamma Delta^2 = U / 4``."""
        return self.gamma * self.lookahead**2


def surge_drag(vessel: Vessel, u: float) -> float:
    """The surge damping force ``d11(u) u = -(X_u u + X_|u|u |u| u + X_uuu u^3)`` (N) at the
    speed ``u`` (m/s): the thrust that holds ``u`` in still water."""
    return -(vessel.x_u * u + vessel.x_absu_u * abs(u) * u + vessel.x_uuu * u**3)


def water_jet(settings: StudySettings, vessel: Vessel) -> WaterJet:
    """The jet sized from the surge damping at the study's speed (:class:`StudySettings`)."""
    thrust_max = settings.thrust_margin * surge_drag(vessel, settings.speed)
    return WaterJet(
        thrust_max=thrust_max,
        allocation="surge_yaw",
        delta_max=math.radians(30.0),
        thrust_rate=thrust_max / settings.thrust_rise_time,
        delta_rate=settings.delta_rate,
    )


def environment(settings: StudySettings) -> Environment:
    """The current, wind and waves, all towards ``current_direction``."""
    towards = settings.current_direction
    return Environment(
        current=Current(settings.current_speed, towards),
        wind=Wind(settings.wind_speed, towards, gust_std=settings.wind_gust_std),
        waves=Waves(hs=settings.wave_hs, tp=settings.wave_tp, direction=towards),
    )


def paths(settings: StudySettings) -> dict[str, WaypointPath | SegmentPath]:
    """The study's paths by name (the lawn-mower pattern's switch radius: 2.5 ship lengths)."""
    out: dict[str, WaypointPath | SegmentPath] = {
        "lawnmower": WaypointPath(
            np.array(LAWNMOWER), speed=settings.speed, switch_radius=2.5 * CS2_LENGTH
        )
    }
    if not settings.quick:
        out["SET1"] = SegmentPath.paper("SET1", speed=settings.speed)
        out["SET2"] = SegmentPath.paper("SET2", speed=settings.speed)
    return out


def guidance(
    settings: StudySettings, lookahead: float | None = None
) -> dict[str, Los | Ilos | Alos]:
    """The guidance laws by name, on the study's lookahead (or ``lookahead``, m); ILOS's
    ``kappa`` and ALOS's ``gamma`` stay the study's."""
    delta = settings.lookahead if lookahead is None else lookahead
    out: dict[str, Los | Ilos | Alos] = {"LOS": Los(delta)}
    if not settings.quick:
        out["ILOS"] = Ilos(delta, settings.kappa)
    out["ALOS"] = Alos(delta, settings.gamma)
    return out


def laws() -> dict[str, SurgeHeadingPid | SurgeHeadingDobSmc]:
    """The surge/heading laws by name, with their CyberShip II defaults."""
    return {"PID": SurgeHeadingPid(), "DOB-SMC": SurgeHeadingDobSmc()}


#: The lookaheads of the sensitivity runs (ship lengths), with LOS and ALOS and the PID.
SENSITIVITY_LENGTHS = (5.0, 10.0)


@dataclass(frozen=True)
class Case:
    """One case of the study: names, the lookahead (ship lengths) and its scenario."""

    path: str
    guidance: str
    law: str
    lookahead_lengths: float
    scenario: Scenario


def cases(
    settings: StudySettings, dt: float | None = None, lookahead_lengths: float | None = None
) -> list[Case]:
    """Every case, paths x guidance x laws, at ``dt`` (default the settings') and the
    lookahead ``lookahead_lengths`` ship lengths (default the settings')."""
    step = settings.dt if dt is None else dt
    lengths = settings.lookahead_lengths if lookahead_lengths is None else lookahead_lengths
    vessel = get_vessel("cybership2")
    common: dict[str, Any] = {
        "vessel": vessel,
        "disturbance": "none",
        "environment": environment(settings),
        "actuator": water_jet(settings, vessel),
        "sampling": SampledControl(settings.control_period),
        "dt": step,
        "record_every": max(1, round(RECORD_PERIOD / step)),
        "seed": settings.seed,
    }
    hf = HeadingFilter(settings.filter_frequency)
    out = []
    for pn, path in paths(settings).items():
        for gn, g in guidance(settings, lengths * CS2_LENGTH).items():
            for ln, law in laws().items():
                controller = PathFollowing(path, g, hf, law)
                scenario = Scenario(None, controller, **common)  # type: ignore[arg-type]
                out.append(Case(pn, gn, ln, lengths, scenario))
    return out


def sensitivity_cases(settings: StudySettings) -> list[Case]:
    """LOS and ALOS with the PID at the lookaheads :data:`SENSITIVITY_LENGTHS` (none in the
    quick set)."""
    if settings.quick:
        return []
    return [
        c
        for lengths in SENSITIVITY_LENGTHS
        for c in cases(settings, lookahead_lengths=lengths)
        if c.guidance in ("LOS", "ALOS") and c.law == "PID"
    ]

"""usvcore: simulation and control of unmanned surface vessels, with a Rust core.

Implements "Disturbance-Observer-Based Sliding Mode Control Design for Nonlinear Unmanned Surface
Vessel With Uncertainties" (IEEE Access): the 3-DOF model (1)-(7), the DOB-SMC controller
(15)-(21) and the PID (42), on the paper's trajectories (45)-(50) under the disturbance (43),
scored by MIAC (44); the linear model (8)-(14) (:func:`linearize`), its identification from
step responses (:func:`identify`) and C1, a reconstruction of the adaptive dynamic-surface
controller of the paper's [11] (:class:`Adsc`). ``usvcore reproduce`` writes the comparison (the
paper's studies are in :mod:`usvcore.paper`).

>>> import usvcore
>>> res = usvcore.simulate("SET1", "dobsmc")
>>> res.miac()  # doctest: +SKIP

``import usvcore`` loads numpy and the core only: scipy, matplotlib and cvxpy load on first use
(:mod:`usvcore.plots`, :mod:`usvcore.design`, :func:`observer_gain`, :func:`certify`, and the
spline of :class:`ArrayTrajectory` are imported when first touched). ``dir(usvcore)`` lists
those lazily loaded names too.
"""

from ._version import __version__ as __version__
from .actuators import ForceLimits, WaterJet
from .batch import BatchResult, simulate_batch
from .controllers import Adsc, DobSmc, OpenLoop, Pid, get_controller
from .disturbance import Disturbance, get_disturbance
from .environment import Current, Environment, Hull, Waves, Wind, WindCoefficients
from .errors import (
    ConfigurationError,
    DesignError,
    DivergenceError,
    MemoryLimitError,
    PythonLawSerialWarning,
    UsvcoreError,
)
from .identification import Identification, identify
from .law_params import LawParams
from .laws import LAW_SIGNATURE, CompiledLaw, LawError, PythonLaw
from .linear import LinearModel, linearize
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
from .path_metrics import PathMetrics, path_metrics
from .plant import ControlStepper, Plant, PlantBatch
from .resultfile import load_result, save_result
from .sampling import SampledControl
from .scenario import Scenario, load_scenario
from .simulation import SimulationResult, simulate
from .sweep import sweep
from .trajectory import Arc, ArrayTrajectory, Line, SegmentTrajectory, Trajectory, get_trajectory
from .uncertainty import perturb, random_plant
from .vessel import Vessel, get_vessel, waterjet_tau

# Names loaded on first use, so that `import usvcore` does not import scipy, matplotlib or cvxpy
# (BENCHMARKS.md, "import time"): name -> (module, attribute or None for the module itself).
_LAZY = {
    "design": ("usvcore.design", None),
    "frames": ("usvcore.frames", None),
    "paper": ("usvcore.paper", None),
    "pathfollow": ("usvcore.pathfollow", None),
    "plots": ("usvcore.plots", None),
    "stability": ("usvcore.stability", None),
    "tables": ("usvcore.tables", None),
    "certify": ("usvcore.stability", "certify"),
    "Certificate": ("usvcore.stability", "Certificate"),
    "observer_gain": ("usvcore.design", "observer_gain"),
    # The environments' error; usvcore.envs needs gymnasium (the gym extra), so it is not in
    # __all__ (`from usvcore import *` must work without it).
    "EpisodeError": ("usvcore.envs", "EpisodeError"),
}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        import importlib

        module_name, attr = _LAZY[name]
        module = importlib.import_module(module_name)
        return module if attr is None else getattr(module, attr)
    raise AttributeError(f"module 'usvcore' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})


__all__ = [
    "LAW_SIGNATURE",
    "CompiledLaw",
    "LawError",
    "PythonLaw",
    "Adsc",
    "Alos",
    "Arc",
    "BatchResult",
    "Certificate",
    "ArrayTrajectory",
    "ConfigurationError",
    "ControlStepper",
    "Current",
    "DesignError",
    "Disturbance",
    "DivergenceError",
    "DobSmc",
    "Environment",
    "ForceLimits",
    "HeadingFilter",
    "Hull",
    "Identification",
    "Ilos",
    "Line",
    "LinearModel",
    "Los",
    "MemoryLimitError",
    "OpenLoop",
    "PathFollowing",
    "PathMetrics",
    "Pid",
    "Plant",
    "PlantBatch",
    "SampledControl",
    "Scenario",
    "SegmentPath",
    "SegmentTrajectory",
    "SimulationResult",
    "SurgeHeadingDobSmc",
    "SurgeHeadingPid",
    "Trajectory",
    "UsvcoreError",
    "Vessel",
    "WaterJet",
    "WaypointPath",
    "Waves",
    "Wind",
    "WindCoefficients",
    "certify",
    "design",
    "get_controller",
    "get_disturbance",
    "get_trajectory",
    "get_vessel",
    "identify",
    "linearize",
    "load_result",
    "load_scenario",
    "save_result",
    "observer_gain",
    "path_metrics",
    "perturb",
    "random_plant",
    "simulate",
    "simulate_batch",
    "sweep",
    "waterjet_tau",
    "LawParams",
    "PythonLawSerialWarning",
]

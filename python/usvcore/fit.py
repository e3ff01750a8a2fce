"""Kept for one release: the search of the paper's open settings (``usvcore reproduce --fit``), now
:mod:`usvcore.paper.fit`.

Every public name of the old module is importable from here (the same objects); import
them from :mod:`usvcore.paper` instead. This module goes in the next release.
"""

from __future__ import annotations

from .paper._miac import (
    CHANNELS,
    PAPER_MIAC,
    SETS,
    fmt,
    jsonable,
)
from .paper.fit import (
    C2_TIMING,
    C3_DELTAS,
    C3_TIMING,
    CHECK_REFINEMENT,
    DATA_FILE,
    FIT_CONTROLLERS,
    NOT_SEARCHED,
    REFINE_EVALUATIONS,
    SIMPLIFY_TOLERANCE,
    committed_fit,
    default_reading,
    fit_controller,
    log_residual,
    run_fit,
    worst_factor,
    write_fit,
)
from .paper.fit_report import (
    render_section,
)
from .paper.readings import (
    CORIOLIS_READINGS,
    D_HAT0_READINGS,
    INTEGRATORS,
    PID_DERIVATIVES,
    PID_FRAMES,
    RECORD_EVERY,
    XI0_READINGS,
    Reading,
)

__all__ = [
    "C2_TIMING",
    "C3_DELTAS",
    "C3_TIMING",
    "CHANNELS",
    "CHECK_REFINEMENT",
    "CORIOLIS_READINGS",
    "DATA_FILE",
    "D_HAT0_READINGS",
    "FIT_CONTROLLERS",
    "INTEGRATORS",
    "NOT_SEARCHED",
    "PAPER_MIAC",
    "PID_DERIVATIVES",
    "PID_FRAMES",
    "RECORD_EVERY",
    "REFINE_EVALUATIONS",
    "Reading",
    "SETS",
    "SIMPLIFY_TOLERANCE",
    "XI0_READINGS",
    "committed_fit",
    "default_reading",
    "fit_controller",
    "fmt",
    "jsonable",
    "log_residual",
    "render_section",
    "run_fit",
    "worst_factor",
    "write_fit",
]

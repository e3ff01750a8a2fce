"""Kept for one release: the paper's comparison (``usvcore reproduce``), now
:mod:`usvcore.paper.reproduce`.

Every public name of the old module is importable from here (the same objects); import
them from :mod:`usvcore.paper` instead. This module goes in the next release.
"""

from __future__ import annotations

from .paper._miac import (
    CHANNELS,
    CONTROLLERS,
    PAPER_MIAC,
    PAPER_MIAC_PRINTED,
    SETS,
    fmt,
)
from .paper.fit import (
    committed_fit,
    run_fit,
)
from .paper.fit_report import (
    render_section,
)
from .paper.reproduce import (
    DELTAS,
    DTS,
    PAPER_PERCENT_TEXT,
    RECORD_EVERY,
    RK4_LIMIT,
    ROBUST_WIDTH,
    Reproduction,
    build_results,
    reproduce,
)
from .paper.reproduce_report import (
    diverged_runs,
    render_report,
)

__all__ = [
    "CHANNELS",
    "CONTROLLERS",
    "DELTAS",
    "DTS",
    "PAPER_MIAC",
    "PAPER_MIAC_PRINTED",
    "PAPER_PERCENT_TEXT",
    "RECORD_EVERY",
    "RK4_LIMIT",
    "ROBUST_WIDTH",
    "Reproduction",
    "SETS",
    "build_results",
    "committed_fit",
    "diverged_runs",
    "fmt",
    "render_report",
    "render_section",
    "reproduce",
    "run_fit",
]

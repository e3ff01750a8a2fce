"""Kept for one release: the robustness study's report, now
:mod:`usvcore.paper.robustness_report`.

Every public name of the old module is importable from here (the same objects); import
them from :mod:`usvcore.paper` instead. This module goes in the next release.
"""

from __future__ import annotations

from .paper.robustness import (
    CHANNELS,
    EFFORT_CHANNELS,
    LABELS,
    PERCENTILES,
    StudyResult,
)
from .paper.robustness_report import (
    report_markdown,
    write_report,
)

__all__ = [
    "CHANNELS",
    "EFFORT_CHANNELS",
    "LABELS",
    "PERCENTILES",
    "StudyResult",
    "report_markdown",
    "write_report",
]

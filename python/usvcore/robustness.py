"""Kept for one release: the robustness study (``usvcore robustness``), now
:mod:`usvcore.paper.robustness`.

Every public name of the old module is importable from here (the same objects); import
them from :mod:`usvcore.paper` instead. This module goes in the next release.
"""

from __future__ import annotations

from .paper.robustness import (
    CHANNELS,
    EFFORT_CHANNELS,
    LABELS,
    PERCENTILES,
    Case,
    Outcome,
    StudyResult,
    StudySettings,
    available_controllers,
    draw_case,
    run_study,
)

__all__ = [
    "CHANNELS",
    "Case",
    "EFFORT_CHANNELS",
    "LABELS",
    "Outcome",
    "PERCENTILES",
    "StudyResult",
    "StudySettings",
    "available_controllers",
    "draw_case",
    "run_study",
]

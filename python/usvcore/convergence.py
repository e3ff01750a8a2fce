"""Kept for one release: the convergence of sampled-data control, now
:mod:`usvcore.paper.convergence`.

Every public name of the old module is importable from here (the same objects); import
them from :mod:`usvcore.paper` instead. This module goes in the next release.
"""

from __future__ import annotations

from .paper.convergence import (
    convergence_table,
)

__all__ = [
    "convergence_table",
]

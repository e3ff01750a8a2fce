"""The paper's Tables 2 and 3 (MIAC (44) of C1, C2, C3 on SET1 and SET2), C3's sensitivity
grid and how the reproduction writes numbers (a diverged run's do not exist); shared by
:mod:`usvcore.paper.reproduce`, :mod:`usvcore.paper.reproduce_report` and
:mod:`usvcore.paper.fit`."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

CHANNELS = ("x", "y", "psi")
CONTROLLERS = ("C1", "C2", "C3")
SETS = ("SET1", "SET2")

#: Sensitivity grid of C3 (everything else at the paper's settings).
DELTAS = (0.01, 0.05, 0.1, 0.5, 1.0, 2.0)
DTS = (1e-2, 5e-3, 1e-3, 2.5e-4)

#: Tables 2 and 3 of the paper as printed: MIAC of x_e, y_e, psi_e.
PAPER_MIAC_PRINTED: dict[str, dict[str, tuple[str, str, str]]] = {
    "SET1": {
        "C1": ("0.0400", "0.1323", "0.0051"),
        "C2": ("0.0270", "0.0180", "0.0251"),
        "C3": ("0.0066", "0.0096", "0.0029"),
    },
    "SET2": {
        "C1": ("0.0667", "0.1301", "0.0753"),
        "C2": ("0.0101", "0.0111", "0.0273"),
        "C3": ("0.00033", "0.0093", "0.0012"),
    },
}
PAPER_MIAC: dict[str, dict[str, tuple[float, ...]]] = {
    s: {c: tuple(float(v) for v in vals) for c, vals in row.items()}
    for s, row in PAPER_MIAC_PRINTED.items()
}


def fmt(x: float | None) -> str:
    """How the report writes a number (4 significant digits); results.json keeps full
    precision, and ``float(fmt(v))`` is what the report shows for ``v``. A value that does not
    exist (a run that diverged: ``null`` in results.json) is written "n/a".

    Parameters
    ----------
    x : float or None
        The number.

    Returns
    -------
    str
        ``"n/a"`` for None, NaN or an infinity; ``"0"`` for zero; else ``f"{x:.4g}"``.
    """
    if x is None or not math.isfinite(x):
        return "n/a"
    if x == 0:
        return "0"
    return f"{x:.4g}"


def jsonable(x: Any) -> Any:
    """``x`` as JSON data: dict keys as str, tuples as lists, numpy scalars as Python ones,
    a NaN or an infinity as None (a number that does not exist).

    Parameters
    ----------
    x : Any
        Nested dicts, lists, tuples and numbers.

    Returns
    -------
    Any
        The same structure, JSON-ready.
    """
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, (np.integer, np.bool_)):
        return x.item()
    return x


def extent(values: list[Any]) -> tuple[float | None, float | None]:
    """``(min, max)`` of the values that exist (a diverged run's are NaN, or None in
    results.json); ``(None, None)`` when none does."""
    known = [v for v in values if v is not None and math.isfinite(v)]
    return (min(known), max(known)) if known else (None, None)


def times(a: float, b: float | None) -> float | None:
    """``a * b``, or None where ``b`` does not exist (a diverged run's number)."""
    return None if b is None else a * b

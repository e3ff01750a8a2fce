"""What the figures of :mod:`usvcore.plots` and :mod:`usvcore.path_plots` share: colours,
margins, saving, and the axes a plot draws into."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

#: Line colours of the three controllers (and the reference).
COLORS = {"C1": "tab:green", "C2": "tab:orange", "C3": "tab:blue", "desired": "black"}
_FORCE = (("X", "surge force", "N"), ("Y", "sway force", "N"), ("N", "yaw moment", "N m"))
_DPI = 100
# Fixed margins (a constrained layout would cost about 0.2 s per figure).
_MARGINS = {"left": 0.07, "right": 0.99, "bottom": 0.09, "top": 0.9}


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=_DPI, metadata={"Software": None})
    return path


def _new_figure(figsize: tuple[float, float]) -> Figure:
    """A pyplot figure (shown by ``plt.show()`` and in notebooks)."""
    import matplotlib.pyplot as plt

    return plt.figure(figsize=figsize)


def _axes_for(
    kind: str, ax: Any, panels: int, figsize: tuple[float, float]
) -> tuple[Figure, list[Axes]]:
    """The axes to draw ``kind`` into: ``panels`` new stacked axes on a new figure (``ax`` None),
    the one given (every channel in it), or a sequence of ``panels`` given axes."""
    if ax is None:
        fig = _new_figure(figsize)
        axes = list(np.atleast_1d(fig.subplots(panels, 1, sharex=panels > 1, squeeze=False)[:, 0]))
        return fig, axes
    if isinstance(ax, Axes):
        return _figure_of(ax), [ax] * panels
    if isinstance(ax, (Sequence, np.ndarray)) and not isinstance(ax, str):
        given = list(np.ravel(np.asarray(ax, dtype=object)))
        if len(given) == panels and all(isinstance(a, Axes) for a in given):
            return _figure_of(given[0]), given
    raise TypeError(
        f"plot: ax must be None, a matplotlib Axes or a sequence of {panels} Axes for "
        f"kind={kind!r}, got {type(ax).__name__}"
    )


def _figure_of(ax: Axes) -> Figure:
    fig = ax.get_figure()
    assert isinstance(fig, Figure)
    return fig

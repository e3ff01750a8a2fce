"""The figures of a path-following run, :func:`path_metrics`: the companion of
:meth:`usvcore.SimulationResult.miac` for a :class:`usvcore.PathFollowing` controller.

They are computed from the recorded ``path`` column ``[e, s, leg, psi_d]`` (the core records
it with every sample; with ``record_every > 1`` the integrals are over the recorded samples),
by the trapezoidal rule:

- ``rms_cross_track``: ``sqrt(1/(t_f - t_T) integral_{t_T}^{t_f} e^2 dt`` (m), after the
  transient ``t_T``;
- ``max_cross_track``: ``max |e|`` over ``[t_T, t_f]`` (m);
- ``iae_cross_track``: ``integral_0^{t_f} |e| dt`` over the whole run (m s);
- ``finish_time``: the first time the leg index reaches the number of legs (the vessel passed
  the path's end, or the last switch), or None;
- ``control_effort``: the core's mean ``|X|`` and ``|N|`` over every step
  (:meth:`usvcore.SimulationResult.control_effort`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import ConfigurationError


@dataclass(frozen=True)
class PathMetrics:
    """The figures of one path-following run (module doc for their definitions)."""

    transient: float
    rms_cross_track: float
    max_cross_track: float
    iae_cross_track: float
    finish_time: float | None
    effort_x: float
    effort_n: float

    def to_dict(self) -> dict[str, Any]:
        """The figures as a dict (``finish_time`` None when the path was not finished)."""
        return dict(self.__dict__)


def _trapezoid(y: np.ndarray, t: np.ndarray) -> float:
    if len(t) < 2:
        return 0.0
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def path_metrics(res: Any, *, transient: float = 20.0, allow_diverged: bool = False) -> PathMetrics:
    """The cross-track figures of a path-following run.

    Parameters
    ----------
    res : SimulationResult
        A run of a :class:`usvcore.PathFollowing` controller.
    transient : float
        ``t_T`` (s), >= 0: the RMS and largest cross-track errors are taken over ``[t_T, t_f]``
        (the approach to the path from the initial state is left out). Default 20 s.
    allow_diverged : bool
        For a diverged run, the figures of its valid part (as :meth:`~SimulationResult.miac`).

    Returns
    -------
    PathMetrics

    Raises
    ------
    ConfigurationError
        The run has no path records (its controller does not follow a path), or ``transient``
        is negative, not finite or not shorter than the run.
    usvcore.DivergenceError
        The run diverged and ``allow_diverged`` is False.
    """
    if res.path is None:
        raise ConfigurationError(
            "path_metrics: the run has no path records; its controller is not a PathFollowing"
        )
    effort = res.control_effort(allow_diverged=allow_diverged)
    t = res.t
    if not (np.isfinite(transient) and 0.0 <= transient < t[-1]):
        raise ConfigurationError(
            f"transient: must be >= 0 and less than the run's end ({t[-1]:g} s), got {transient!r}"
        )
    e = res.path[:, 0]
    after = t >= transient
    te, ee = t[after], e[after]
    span = te[-1] - te[0]
    rms = float(np.sqrt(_trapezoid(ee * ee, te) / span)) if span > 0 else float(abs(ee[-1]))
    legs = res.spec.controller.path.legs
    done = np.nonzero(res.path[:, 2] >= legs)[0]
    return PathMetrics(
        transient=float(transient),
        rms_cross_track=rms,
        max_cross_track=float(np.max(np.abs(ee))),
        iae_cross_track=_trapezoid(np.abs(e), t),
        finish_time=float(t[done[0]]) if done.size else None,
        effort_x=effort["X"],
        effort_n=effort["N"],
    )


__all__ = ["PathMetrics", "path_metrics"]

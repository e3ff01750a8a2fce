"""Sampled-data control: a digital controller with a zero-order hold, measurement noise and delay.

Passed to :func:`usvcore.simulate` as ``sampling=``. The loop runs in the Rust core
(``rust/core/src/sampling.rs``, ``extended.rs``): at ``t_k = k * period`` the controller and its
observer see ``[eta, nu](t_k - delay)`` plus Gaussian noise, their internal states advance by
forward Euler, and the (actuator-limited) force is held while the plant is integrated by RK4
sub-steps of ``dt``. ``period`` must be a whole multiple of ``dt`` and ``delay`` of ``period``.
As ``period -> 0`` the results converge, at first order, to continuous-time control.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._settings import check, settings
from ._validate import ArrayFieldsEq
from .controllers import DobSmc
from .vessel import get_vessel


@dataclass(frozen=True, eq=False)
class SampledControl(ArrayFieldsEq):
    """A digital controller.

    Parameters
    ----------
    period : float
        Control period ``T_c`` (s), a whole multiple of the simulation's ``dt``.
    delay : float
        Measurement delay (s), a whole multiple of ``period``; default 0.
    noise_eta : scalar or (3,)
        Standard deviation of the Gaussian noise on ``[x, y, psi]`` (m, m, rad); default 0.
    noise_nu : scalar or (3,)
        Standard deviation of the noise on ``[u, v, r]`` (m/s, m/s, rad/s); default 0.

    Raises
    ------
    TypeError
        If a value is not numeric.
    ConfigurationError
        If ``period`` is not > 0, ``delay`` or a standard deviation is negative, or a noise is
        not a scalar or 3 values. (That ``period`` is a multiple of ``dt`` and ``delay`` of
        ``period`` is checked by :func:`usvcore.simulate`, which knows ``dt``.)

    Notes
    -----
    The noise is seeded by ``simulate(..., seed=...)``: the same seed gives the same run.
    """

    period: float
    delay: float = 0.0
    noise_eta: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    noise_nu: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        check(self, "sampling")

    def to_core(self) -> dict[str, Any]:
        """The settings as the core takes them.

        Returns
        -------
        dict
            ``period``, ``delay``, ``noise_eta`` and ``noise_nu``.
        """
        return settings(self)


def boundary_layer_period_limit(controller: Any = None, vessel: Any = "paper") -> float:
    """The largest control period at which C3's boundary layer stays stable, in seconds.

    Inside the layer, (35) reads ``M s-dot = -(eps / Delta) s`` (the sliding variable of (15),
    with an exact observer). Forward Euler with a hold, ``s_{k+1} = (I - T_c M^-1 eps / Delta)
    s_k``, is stable for ``T_c < 2 Delta / max|eig(M^-1 eps)|``; beyond it the sampled loop
    chatters inside the layer. Paper: 3.64 ms (M of Table 1, eps = 100 I, Delta = 0.1).

    Parameters
    ----------
    controller : DobSmc, optional
        The controller (its ``epsilon``, ``delta`` and ``model``); default ``DobSmc()``.
    vessel : str or Vessel
        The vessel whose M is used when the controller has no ``model``; default ``"paper"``.

    Returns
    -------
    float
        ``2 Delta / max|eig(M^-1 eps)|`` (s).

    Raises
    ------
    TypeError
        If ``controller`` is not a :class:`usvcore.DobSmc`.
    ConfigurationError
        If ``vessel`` is an unknown preset.
    """
    c = DobSmc() if controller is None else controller
    if not isinstance(c, DobSmc):
        raise TypeError(f"controller: expected a usvcore.DobSmc, got {type(c).__name__}")
    m = (c.model if c.model is not None else get_vessel(vessel)).mass_matrix()
    lam = np.max(np.abs(np.linalg.eigvals(np.linalg.solve(m, np.diag(c.epsilon)))))
    return float(2.0 * c.delta / lam)


def check_sampling(value: Any) -> SampledControl | None:
    """Check the ``sampling`` argument of :func:`usvcore.simulate`.

    Parameters
    ----------
    value : SampledControl, float or None
        None (continuous-time control), a :class:`SampledControl`, or a bare number taken as
        the control period (s).

    Returns
    -------
    SampledControl or None
        The sampled-data settings.

    Raises
    ------
    TypeError
        If ``value`` is anything else.
    ConfigurationError
        If a bare period is not > 0.
    """
    if value is None or isinstance(value, SampledControl):
        return value
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return SampledControl(period=float(value))
    raise TypeError(
        f"sampling: expected None, a period in seconds or usvcore.SampledControl, "
        f"got {type(value).__name__}"
    )


__all__ = ["SampledControl", "boundary_layer_period_limit", "check_sampling"]

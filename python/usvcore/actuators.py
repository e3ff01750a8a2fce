"""Actuators: what force the vessel actually gets from the controller's command.

The models run in the Rust core (``rust/core/src/actuator.rs``); these frozen dataclasses hold
their settings and are passed to :func:`usvcore.simulate` as ``actuator=``.

- :class:`ForceLimits`: a fully actuated vessel with per-channel magnitude and rate limits.
- :class:`WaterJet`: the water-jet of the paper's (7), ``tau = T [cos d, -sin d, x_delta sin d]``,
  with thrust and nozzle-angle limits and rates; the command is allocated to ``(T, delta)`` by
  weighted least squares and the part a water-jet cannot produce is left as a residual
  (``result.allocation_residual``), or (``allocation="surge_yaw"``) by the exact inverse of (7)
  on surge and yaw; an optional first-order lag (``time_constant``) follows.

Rate limits act in sampled-data control (``sampling=usvcore.SampledControl(period)``): the
actuator updates once per control period, so consecutive outputs differ by at most
``rate * period``; so does a water-jet's lag, discretised exactly over the period. With
continuous-time control only magnitude limits apply, and a finite rate or a lag raises
:class:`usvcore.ConfigurationError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._settings import check, settings
from ._validate import ArrayFieldsEq
from .errors import ConfigurationError


@dataclass(frozen=True, eq=False)
class ForceLimits(ArrayFieldsEq):
    """Per-channel limits of a fully actuated vessel.

    Parameters
    ----------
    max : scalar or (3,)
        ``|tau_i| <= max_i`` (N, N, N m); ``inf`` for no limit.
    rate : scalar or (3,)
        ``|d tau_i / dt| <= rate_i`` (N/s, N/s, N m/s); default no limit. Needs sampled-data
        control.
    initial : scalar or (3,)
        The delivered force before the first command (default 0).

    Raises
    ------
    TypeError
        If a value is not numeric.
    ConfigurationError
        If a limit is not > 0 (``inf`` for none), or a value is not a scalar or 3 values.
    """

    max: NDArray[np.float64]
    rate: NDArray[np.float64] = field(default_factory=lambda: np.full(3, np.inf))
    initial: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))

    kind = "forces"

    def __post_init__(self) -> None:
        check(self, "actuator")

    @property
    def has_rate_limit(self) -> bool:
        """Whether a finite rate limit is set."""
        return bool(np.any(np.isfinite(self.rate)))

    def to_core(self, x_delta: float) -> dict[str, Any]:
        """The settings as the core takes them.

        Parameters
        ----------
        x_delta : float
            The simulated vessel's nozzle distance; unused by force limits (the signature is
            shared with :meth:`WaterJet.to_core`).

        Returns
        -------
        dict
            ``kind``, ``max``, ``rate`` and ``initial``.
        """
        del x_delta
        return settings(self)


@dataclass(frozen=True, eq=False)
class WaterJet(ArrayFieldsEq):
    """The water-jet of (7) with limits, allocated by weighted least squares or by the exact
    two-DOF inverse of (7) on surge and yaw.

    Parameters
    ----------
    thrust_max : float
        Largest thrust T (N).
    thrust_min : float
        Smallest thrust (N); default 0 (no reversing bucket). Negative values allow reverse
        thrust.
    delta_max : float
        ``|delta| <= delta_max`` (rad), in (0, pi/2]; default 30 degrees.
    thrust_rate, delta_rate : float
        ``|T-dot|`` (N/s) and ``|delta-dot|`` (rad/s) limits; default none. Need sampled-data
        control.
    x_delta : float, optional
        Nozzle-to-CG distance of (7) (m); default the simulated vessel's ``x_delta``.
    weights : scalar or (3,)
        Weights ``w`` of the allocation ``min sum w_i (tau_i(T, delta) - tau_c,i)^2``; default 1.
    initial_thrust, initial_delta : float
        The water-jet's state before the first command (default 0, 0).
    allocation : {"least_squares", "surge_yaw"}
        How the command becomes ``(T, delta)``. ``"least_squares"`` (default): the weighted
        least-squares fit above, on all three components. ``"surge_yaw"``: the exact inverse of
        (7) on surge ``X`` and yaw ``N``, ``T = hypot(X, N / x_delta)``,
        ``delta = atan2(N / x_delta, X)`` (``T < 0`` with a reversing bucket), ignoring the
        commanded sway; the sway force ``-T sin(delta)`` the jet then makes acts on the vessel.
        At the limits the delivered ``(T, delta)`` is the admissible pair nearest the command in
        ``(X_err)^2 + (N_err / x_delta)^2``.
    time_constant : float
        Time constant ``tau_T`` (s) of a first-order lag of ``T`` and ``delta``, ``>= 0``;
        default 0 (none). Needs sampled-data control: discretised exactly over the control
        period ``T_c``, ``a_k = a_{k-1} + (1 - exp(-T_c / tau_T)) (a_cmd - a_{k-1})``, after the
        rate and magnitude limits.

    Raises
    ------
    TypeError
        If a value is not numeric.
    ConfigurationError
        If ``thrust_max <= thrust_min``, ``delta_max`` is not in (0, pi/2], a rate limit is
        not > 0, a weight is not finite and > 0, ``allocation`` is not one of its names or
        ``time_constant`` is not finite and >= 0.
    """

    thrust_max: float
    thrust_min: float = 0.0
    delta_max: float = math.radians(30.0)
    thrust_rate: float = math.inf
    delta_rate: float = math.inf
    x_delta: float | None = None
    weights: NDArray[np.float64] = field(default_factory=lambda: np.ones(3))
    initial_thrust: float = 0.0
    initial_delta: float = 0.0
    allocation: str = "least_squares"
    time_constant: float = 0.0

    kind = "waterjet"

    def __post_init__(self) -> None:
        check(self, "actuator", open_=("x_delta",))

    @property
    def has_rate_limit(self) -> bool:
        """Whether a finite rate limit is set."""
        return math.isfinite(self.thrust_rate) or math.isfinite(self.delta_rate)

    def to_core(self, x_delta: float) -> dict[str, Any]:
        """The settings as the core takes them.

        Parameters
        ----------
        x_delta : float
            The simulated vessel's nozzle-to-CG distance, used unless ``self.x_delta`` is set.

        Returns
        -------
        dict
            The limits, rates, weights, initial state and the ``x_delta`` of (7) in use.

        Raises
        ------
        ConfigurationError
            The largest yaw moment of (7), ``x_delta`` times the largest ``|T|``, overflows a
            float (the message names ``actuator.x_delta``, or ``vessel.x_delta`` in use).
        """
        xd = float(self.x_delta if self.x_delta is not None else x_delta)
        t_big = max(abs(self.thrust_max), abs(self.thrust_min))
        if not math.isfinite(xd * t_big):
            name = "actuator.x_delta" if self.x_delta is not None else "vessel.x_delta"
            raise ConfigurationError(
                f"{name}: the water-jet's largest yaw moment x_delta |T| = {xd!r} m * "
                f"{t_big!r} N overflows a float; use limits and a nozzle distance it can hold"
            )
        return {**settings(self), "x_delta": xd}


Actuator = ForceLimits | WaterJet


def check_actuator(value: Any) -> Actuator | None:
    """Check the ``actuator`` argument of :func:`usvcore.simulate`.

    Parameters
    ----------
    value : ForceLimits, WaterJet or None
        The actuator (None: ideal actuators, the paper's assumption).

    Returns
    -------
    ForceLimits, WaterJet or None
        ``value`` unchanged.

    Raises
    ------
    TypeError
        If ``value`` is anything else.
    """
    if value is None or isinstance(value, (ForceLimits, WaterJet)):
        return value
    raise TypeError(
        "actuator: expected None, usvcore.ForceLimits or usvcore.WaterJet, "
        f"got {type(value).__name__}"
    )


__all__ = ["Actuator", "ForceLimits", "WaterJet", "check_actuator"]

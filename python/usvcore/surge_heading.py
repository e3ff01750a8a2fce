"""The surge/heading laws of a path follower, on the two actuated degrees of freedom (the core's
``rust/core/src/controller/surge_heading/``; derivation in ``docs/surge_heading.md``):
:class:`SurgeHeadingPid` and :class:`SurgeHeadingDobSmc`. Their defaults are the core's; each
hands its fields to the core's checker at construction.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from . import _core
from ._settings import check


def _law_default(kind: str, name: str) -> Any:
    value = _core.check_setting("law", {"kind": kind})[name]
    return dataclasses.field(default=value)


@dataclass(frozen=True)
class SurgeHeadingPid:
    """A PID heading autopilot with a PI surge-speed loop (``controller/surge_heading/pid.rs``):
    ``X = X_ff - kp_u e_u - ki_u int e_u``, ``N = N_ff - (kp_psi e_psi + kd_psi e_r + ki_psi int
    e_psi)`` with ``e_psi = wrap(psi - psi_d)``, ``e_r = r - r_d``, ``e_u = u - u_d`` and the
    model feed-forward ``X_ff = m11 u_d' + d11 u_d``, ``N_ff = m33 r_d' + d33 r_d``. Defaults
    placed on CyberShip II's linearised sway-yaw model with the jet's sway force
    (``docs/surge_heading.md``).

    Parameters
    ----------
    kp_u : float
        Surge proportional gain (N s/m), > 0.
    ki_u : float
        Surge integral gain (N/m), >= 0.
    kp_psi : float
        Heading proportional gain (N m/rad), > 0.
    kd_psi : float
        Yaw-rate gain (N m s/rad), >= 0.
    ki_psi : float
        Heading integral gain (N m/(rad s)), >= 0.
    feedforward : bool
        Whether to add the model feed-forward.
    """

    kp_u: float = _law_default("pid", "kp_u")
    ki_u: float = _law_default("pid", "ki_u")
    kp_psi: float = _law_default("pid", "kp_psi")
    kd_psi: float = _law_default("pid", "kd_psi")
    ki_psi: float = _law_default("pid", "ki_psi")
    feedforward: bool = _law_default("pid", "feedforward")

    kind = "pid"

    def __post_init__(self) -> None:
        check(self, "law")


@dataclass(frozen=True)
class SurgeHeadingDobSmc:
    """The paper's DOB-SMC (15)-(21) on the surge and yaw rows
    (``controller/surge_heading/dobsmc.rs``; derivation in ``docs/surge_heading.md``): the
    surfaces ``s_u = u - u_d`` and ``s_psi = e_r + k e_psi``, the saturation (18) and the
    nonlinear disturbance observer on the two actuated rows (the sway acceleration eliminated
    through the rows of ``M^-1``).

    Parameters
    ----------
    k : float
        ``K`` of (15) on the heading (1/s), > 0.
    epsilon_u, epsilon_psi : float
        Switching gains of (17) (N, N m), > 0.
    delta_u, delta_psi : float
        Boundary layers of (18) (m/s, rad/s), > 0.
    h_u, h_psi : float
        The observer gain ``H = diag(h_u, h_psi)`` of (20)-(21), > 0.
    d_hat0_u, d_hat0_psi : float
        The initial estimates (N, N m).
    """

    k: float = _law_default("dobsmc", "k")
    epsilon_u: float = _law_default("dobsmc", "epsilon_u")
    epsilon_psi: float = _law_default("dobsmc", "epsilon_psi")
    delta_u: float = _law_default("dobsmc", "delta_u")
    delta_psi: float = _law_default("dobsmc", "delta_psi")
    h_u: float = _law_default("dobsmc", "h_u")
    h_psi: float = _law_default("dobsmc", "h_psi")
    d_hat0_u: float = _law_default("dobsmc", "d_hat0_u")
    d_hat0_psi: float = _law_default("dobsmc", "d_hat0_psi")

    kind = "dobsmc"

    def __post_init__(self) -> None:
        check(self, "law")


SurgeHeadingLaw = SurgeHeadingPid | SurgeHeadingDobSmc


__all__ = ["SurgeHeadingDobSmc", "SurgeHeadingLaw", "SurgeHeadingPid"]

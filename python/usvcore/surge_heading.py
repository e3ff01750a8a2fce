"""The surge/heading laws of a path follower, on the two actuated degrees of freedom (the core's
``rust/core/src/controller/surge_heading/``; derivation in ``docs/surge_heading.md``):
:class:`SurgeHeadingPid` and :class:`SurgeHeadingDobSmc`. Their defaults are the core's; each
hands its fields to the core's checker at construction.
"""

from __future__ import annotations

from dataclasses import dataclass

from ._settings import check, stage_default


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

    kp_u: float = stage_default("law", "kp_u", kind="pid")
    ki_u: float = stage_default("law", "ki_u", kind="pid")
    kp_psi: float = stage_default("law", "kp_psi", kind="pid")
    kd_psi: float = stage_default("law", "kd_psi", kind="pid")
    ki_psi: float = stage_default("law", "ki_psi", kind="pid")
    feedforward: bool = stage_default("law", "feedforward", kind="pid")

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

    k: float = stage_default("law", "k", kind="dobsmc")
    epsilon_u: float = stage_default("law", "epsilon_u", kind="dobsmc")
    epsilon_psi: float = stage_default("law", "epsilon_psi", kind="dobsmc")
    delta_u: float = stage_default("law", "delta_u", kind="dobsmc")
    delta_psi: float = stage_default("law", "delta_psi", kind="dobsmc")
    h_u: float = stage_default("law", "h_u", kind="dobsmc")
    h_psi: float = stage_default("law", "h_psi", kind="dobsmc")
    d_hat0_u: float = stage_default("law", "d_hat0_u", kind="dobsmc")
    d_hat0_psi: float = stage_default("law", "d_hat0_psi", kind="dobsmc")

    kind = "dobsmc"

    def __post_init__(self) -> None:
        check(self, "law")


SurgeHeadingLaw = SurgeHeadingPid | SurgeHeadingDobSmc


__all__ = ["SurgeHeadingDobSmc", "SurgeHeadingLaw", "SurgeHeadingPid"]

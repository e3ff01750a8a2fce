"""The readings of the paper's open settings that :mod:`usvcore.paper.fit` searches: one
:class:`Reading` is a choice of each (the vessel's C(nu) in (5), the integration scheme and step,
the control period, C3's boundary layer and observer start, C2's integral and derivative), and
builds the scenario that runs it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from ..controllers import H_PAPER, DobSmc, Pid
from ..disturbance import Disturbance
from ..errors import ConfigurationError
from ..sampling import SampledControl
from ..scenario import Scenario
from ..trajectory import get_trajectory
from ..vessel import Vessel
from ._miac import fmt

#: Recorded samples of the scenarios (every 10th step, as ``usvcore reproduce``; MIAC uses every
#: step whatever it is).
RECORD_EVERY = 10

#: The observer's starts searched, by key: what d-hat(0) is.
D_HAT0_READINGS = ("0", "H^-1 nu(0)", "d(0)")

#: C2's integral starts searched, by key: xi(0) = 0, or the xi(0) whose Ki xi(0) cancels d(0).
XI0_READINGS = ("0", "-d(0)/Ki")

#: The vessel readings of C(nu) in (5) (``Vessel.coriolis``).
CORIOLIS_READINGS = ("printed", "symmetric")

#: The integration schemes (``simulate(integrator=...)``).
INTEGRATORS = ("rk4", "euler")

#: C2's frames of the integral and places of the derivative (``Pid.integral_frame``,
#: ``Pid.derivative``).
PID_FRAMES = ("earth", "body")
PID_DERIVATIVES = ("error", "measurement")


@dataclass(frozen=True)
class Reading:
    """One reading of the open settings.

    Parameters
    ----------
    dt : float
        Integration step (s).
    period : float, optional
        Control period ``T_c`` of a zero-order hold (s); None: continuous-time control.
    delta : float, optional
        C3's boundary layer (18) (None for C2).
    d_hat0 : str, optional
        C3's observer start, a key of :data:`D_HAT0_READINGS` (None for C2).
    integrator : str
        ``"rk4"`` or ``"euler"`` (:data:`INTEGRATORS`).
    coriolis : str
        The vessel's reading of C(nu) in (5), ``"printed"`` or ``"symmetric"``.
    integral_frame, derivative, xi0 : str, optional
        C2's frame of the integral (:data:`PID_FRAMES`), place of the derivative
        (:data:`PID_DERIVATIVES`) and integral start (a key of :data:`XI0_READINGS`); None for
        C3. None for C2 reads as ``"earth"``, ``"error"``, ``"0"`` (usvcore's defaults).
    """

    dt: float
    period: float | None = None
    delta: float | None = None
    d_hat0: str | None = None
    integrator: str = "rk4"
    coriolis: str = "printed"
    integral_frame: str | None = None
    derivative: str | None = None
    xi0: str | None = None

    def controller(self, set_name: str = "SET1") -> DobSmc | Pid:
        """The controller of this reading: C3 when ``delta`` is set, else C2 as printed.

        Parameters
        ----------
        set_name : {"SET1", "SET2"}
            The trajectory (C2's ``xi0 = "-d(0)/Ki"`` depends on its start heading).

        Returns
        -------
        DobSmc or Pid
            C3 with this ``delta`` and ``d_hat0``, or C2 with the gains of the paper and this
            reading's integral and derivative.

        Raises
        ------
        ConfigurationError
            ``d_hat0`` or ``xi0`` is not one of its keys.
        """
        if self.delta is None:
            frame = self.integral_frame or "earth"
            return Pid(
                integral_frame=frame,  # type: ignore[arg-type]
                derivative=self.derivative or "error",  # type: ignore[arg-type]
                xi0=_xi0(self.xi0 or "0", frame, set_name),
            )
        return DobSmc(delta=self.delta, d_hat0=_d_hat0(self.d_hat0 or "0"))

    def vessel(self) -> Vessel:
        """The paper's vessel (Table 1) with this reading of C(nu) in (5).

        Returns
        -------
        Vessel
            :meth:`usvcore.Vessel.paper` with ``coriolis_form`` set to :attr:`coriolis`.
        """
        return replace(Vessel.paper(), coriolis_form=self.coriolis)

    def scenario(self, set_name: str) -> Scenario:
        """The run of this reading on ``set_name`` (vessel and disturbance of the paper).

        Parameters
        ----------
        set_name : {"SET1", "SET2"}
            The trajectory.

        Returns
        -------
        Scenario
            Runnable as is; its TOML is what results.json's ``fit`` holds.

        Raises
        ------
        ConfigurationError
            An unknown trajectory, or a bad setting (checked by :class:`usvcore.Scenario`).
        """
        return Scenario(
            trajectory=get_trajectory(set_name),
            controller=self.controller(set_name),
            vessel=self.vessel(),
            disturbance=Disturbance.paper(),
            dt=self.dt,
            integrator=self.integrator,  # type: ignore[arg-type]
            record_every=RECORD_EVERY,
            sampling=None if self.period is None else SampledControl(self.period),
        )

    def describe(self) -> str:
        """The reading in words, as the report writes it.

        Returns
        -------
        str
            E.g. ``"C(ν) as printed, Δ = 0.1, d̂(0) = 0, continuous-time control, RK4 dt =
            0.001 s"``.
        """
        parts = [
            "C(ν) with m23 as printed"
            if self.coriolis == "printed"
            else "C(ν) with the symmetric (m23 + m32)/2"
        ]
        if self.delta is not None:
            parts.append(f"Δ = {fmt(self.delta)}")
            parts.append(f"d̂(0) = {self.d_hat0}")
        else:
            parts.append(f"integral in the {self.integral_frame or 'earth'} frame")
            parts.append(f"derivative on the {self.derivative or 'error'}")
            parts.append(f"ξ(0) = {self.xi0 or '0'}")
        parts.append(
            "continuous-time control"
            if self.period is None
            else f"zero-order hold at T_c = {fmt(self.period)} s"
        )
        scheme = "RK4" if self.integrator == "rk4" else "Euler"
        parts.append(f"{scheme} dt = {fmt(self.dt)} s")
        return ", ".join(parts)

    def as_dict(self) -> dict[str, Any]:
        """The reading as plain data (results.json).

        Returns
        -------
        dict
            Every field (None where not set).
        """
        return asdict(self)


def _d_hat0(key: str) -> np.ndarray:
    if key == "0":
        return np.zeros(3)
    if key == "H^-1 nu(0)":
        return np.array([3.0, 0.0, 0.0]) / H_PAPER  # both SETs start with nu(0) = (3, 0, 0)
    if key == "d(0)":
        return Disturbance.paper().evaluate(0.0).ravel()
    raise ConfigurationError(f"d_hat0: expected one of {D_HAT0_READINGS}, got {key!r}")


def _xi0(key: str, frame: str, set_name: str) -> np.ndarray:
    """C2's integral start: 0, or the xi(0) with ``Ki xi(0) = -d(0)`` in the body frame (the
    force ``Ki xi`` adds at t = 0 then cancels (43)'s d(0); in the earth frame ``R(psi0)`` turns
    it there)."""
    if key == "0":
        return np.zeros(3)
    if key == "-d(0)/Ki":
        cancel = -Disturbance.paper().evaluate(0.0).ravel()  # the force Ki xi(0) should be
        if frame == "earth":  # Ki xi enters (42) as R(psi)^T Ki xi: turn it by R(psi0)
            psi0 = float(get_trajectory(set_name).eta0[2])
            c, s = math.cos(psi0), math.sin(psi0)
            cancel = np.array(
                [c * cancel[0] - s * cancel[1], s * cancel[0] + c * cancel[1], cancel[2]]
            )
        return cancel / Pid().ki
    raise ConfigurationError(f"xi0: expected one of {XI0_READINGS}, got {key!r}")


__all__ = [
    "CORIOLIS_READINGS",
    "D_HAT0_READINGS",
    "INTEGRATORS",
    "PID_DERIVATIVES",
    "PID_FRAMES",
    "RECORD_EVERY",
    "XI0_READINGS",
    "Reading",
]

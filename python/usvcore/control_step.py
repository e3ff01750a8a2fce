"""A controller run one control instant at a time: :class:`ControlStepper`, the control half of
stepping the loop yourself (:class:`usvcore.Plant` is the plant half).

It runs a built-in controller, or a user's :class:`usvcore.PythonLaw` or
:class:`usvcore.CompiledLaw`, through the core's stepper (``control_step.rs``), with the
controller's states held between instants as :class:`usvcore.SampledControl` holds them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._validate import real, real_array
from .actuators import Actuator, check_actuator
from .controllers import Controller, DobSmc, get_controller
from .laws import CompiledLaw, PythonLaw
from .laws import LawError as LawError  # named under ControlStepper.update's Raises
from .vessel import Vessel, get_vessel


class ControlStepper:
    """A controller (built-in or a user's law) run one control instant at a time, its states
    held between instants exactly as :class:`usvcore.SampledControl` holds them (without noise
    or delay).

    At each instant: the law gives the command from the measurement and the reference, the
    actuator delivers it over the period, and the controller's states take the Euler step
    ``z += period * z-dot``. Holding each returned force for ``period`` with
    :meth:`Plant.step` reproduces ``simulate(..., sampling=SampledControl(period))``, bit for
    bit, for the built-in laws and for a :class:`usvcore.PythonLaw` or
    :class:`usvcore.CompiledLaw` alike (a law's initial state is taken at the first
    :meth:`update`, from its measurement, as ``simulate`` takes it from ``eta0, nu0``).

    Parameters
    ----------
    controller : "dobsmc", "pid", "adsc", a controller instance, PythonLaw or CompiledLaw
    period : float
        Control period (s).
    vessel : "paper", "cybership2" or Vessel
        The nominal model of a DobSmc without its own ``model``.
    actuator : ForceLimits or WaterJet, optional

    Raises
    ------
    ConfigurationError
        An unknown controller or vessel name, ``period`` not finite and > 0, or an actuator
        that refuses its values.
    TypeError
        A value of the wrong type.
    """

    def __init__(
        self,
        controller: str | Controller,
        period: float,
        *,
        vessel: str | Vessel = "paper",
        actuator: Actuator | None = None,
    ) -> None:
        self.controller = get_controller(controller)
        ctrl = self.controller
        self._law = ctrl if isinstance(ctrl, PythonLaw | CompiledLaw) else None
        self._law_set = False
        plant = get_vessel(vessel)
        model = self.controller.model if isinstance(self.controller, DobSmc) else None
        act = check_actuator(actuator)
        self._core = _core.ControlStepperCore(
            controller=self.controller.to_core(),
            model=(plant if model is None else model).to_dict(),
            period=real("period", period, positive=True),
            actuator=None if act is None else act.to_core(plant.x_delta),
        )
        self.d_hat = np.zeros(3)
        self.tau_command = np.zeros(3)

    @property
    def period(self) -> float:
        """Control period (s)."""
        return float(self._core.period)

    @property
    def states(self) -> NDArray[np.float64]:
        """The controller's internal states (observer, integrals; a copy)."""
        return np.array(self._core.states(), dtype=np.float64)

    def reset(self) -> None:
        """Forget the states: the next :meth:`update` starts the controller afresh (a user's
        law from its initial state, a law that failed included)."""
        self._core.reset()
        self._law_set = False

    def update(self, t: float, state: ArrayLike, reference: ArrayLike) -> NDArray[np.float64]:
        """The force to hold from the control instant ``t`` for one period.

        Parameters
        ----------
        t : float
            The control instant (s).
        state : (6,)
            The measured ``[eta, nu]``.
        reference : (3, 3)
            Rows ``eta_d``, ``eta_d-dot``, ``eta_d-ddot`` at ``t``.

        Returns
        -------
        ndarray, shape (3,)
            The force the actuator delivers over the period, ``[X, Y, N]`` (the law's command
            is kept in ``tau_command``, C3's estimate ``d-hat`` in ``d_hat``).

        Raises
        ------
        ConfigurationError
            ``t``, ``state`` or ``reference`` not finite or of the wrong shape, or the loop
            diverged: the command, the delivered force, ``d_hat`` or the controller's next
            state would not be finite (a finite but huge measurement, say). Never a
            non-finite force; the stepper is left as before the call.
        LawError
            A user's law raised, or returned the wrong shape or a non-finite value (as in
            ``simulate``; the user's exception is the ``__cause__``). The law stays failed
            until :meth:`reset`.
        TypeError
            Values that are not numbers.
        """
        x = real_array("state", state, shape=(6,))
        r = real_array("reference", reference, shape=(3, 3))
        if self._law is not None and not self._law_set:
            self._core.set_law(self._law.core_law(x))
            self._law_set = True
        tau, cmd, d_hat = self._core.update(
            real("t", t), x[:3].tolist(), x[3:].tolist(), r.reshape(-1).tolist()
        )
        self.tau_command = np.array(cmd)
        self.d_hat = np.array(d_hat)
        return np.array(tau, dtype=np.float64)


__all__ = ["ControlStepper"]

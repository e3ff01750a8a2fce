"""Controller settings. The control laws themselves run in the Rust core
(``rust/core/src/controller/``); these frozen dataclasses hold their parameters.

- :class:`DobSmc`: C3, sliding surface (15), control law (17), saturation (18), observer (19)-(21).
- :class:`Pid`: C2, the PID law (42).
- :class:`Adsc`: C1, an adaptive dynamic-surface controller on an identified per-axis linear
  model; a reconstruction of the paper's reference [11] (``rust/core/src/controller/adsc.rs``).
- :class:`OpenLoop`: a constant force, for open-loop experiments (``usvcore.identify``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ._settings import check, default, defaults, settings
from ._validate import resolve
from .laws import CompiledLaw, PythonLaw
from .path_following import PathFollowing
from .vessel import Vessel

#: The paper's observer gain: H = H_PAPER I (Matlab's feasp answer to the LMI (31), gamma = 0.1 I;
#: defined in the core, ``rust/core/src/controller/dobsmc.rs``).
H_PAPER: float = defaults("dobsmc")["h"][0][0]


@dataclass(frozen=True)
class DobSmc:
    """C3: disturbance-observer-based sliding-mode control, (15)-(21).

    Parameters
    ----------
    k : scalar or (3,)
        Diagonal of K in the sliding surface (15). Paper: 10.
    epsilon : scalar or (3,)
        Diagonal of epsilon in (17). Paper: 100.
    h : scalar, (3,) or (3, 3)
        Observer matrix H of (20)-(21) (scalar -> h I, vector -> diag). Paper: 0.1309 I.
        ``usvcore.design.observer_gain`` designs one from the LMI (29)-(31).
    delta : float
        Boundary layer Delta of (18). Not given by the paper; default 0.1.
    d_hat0 : scalar or (3,)
        Initial disturbance estimate d-hat(0), i.e. Z(0) = d_hat0 - H^-1 nu(0). Not given by the
        paper; default 0.
    form : {"exact", "printed"}
        "exact" writes (17) with M R^T K R nu and M^-1 eps sat(s), so that (35) holds exactly for
        any diagonal K and eps; "printed" uses M K nu and eps M^-1 sat(s) as printed. The two are
        equal for K = k I and eps = e I (the paper's gains).
    model : Vessel, optional
        The nominal model the controller and observer use; default: the simulated vessel.

    Raises
    ------
    TypeError
        If a gain is not numeric or ``model`` is not a :class:`usvcore.Vessel`.
    ConfigurationError
        If a gain has the wrong shape or is not finite, ``delta`` is not > 0, ``form`` is
        unknown, or H is singular.
    """

    k: NDArray[np.float64] = default("dobsmc", "k")
    epsilon: NDArray[np.float64] = default("dobsmc", "epsilon")
    h: NDArray[np.float64] = default("dobsmc", "h")
    delta: float = default("dobsmc", "delta")
    d_hat0: NDArray[np.float64] = default("dobsmc", "d_hat0")
    form: Literal["exact", "printed"] = default("dobsmc", "form")
    model: Vessel | None = None

    kind = "dobsmc"

    def __post_init__(self) -> None:
        h = getattr(self.h, "h", self.h)  # accept a design result with an .h attribute
        object.__setattr__(self, "h", h)
        if self.model is not None and not isinstance(self.model, Vessel):
            raise TypeError(
                f"controller.model: expected a usvcore.Vessel, got {type(self.model).__name__}"
            )
        check(self, skip=("model",))

    def to_core(self) -> dict[str, Any]:
        """The settings as the core takes them.

        Returns
        -------
        dict
            ``kind`` and every gain, as plain data (H as 3 rows); a fresh copy.
        """
        return settings(self)


@dataclass(frozen=True)
class Pid:
    """C2: the PID law (42), ``tau = R^T (Kp (eta_d - eta) + Kd (eta_d-dot - eta-dot) + Ki xi)``.

    ``xi`` is the integral of the pose error ``eta_d - eta`` (``xi-dot = eta_d - eta``), with
    ``eta-dot = R(psi) nu`` (1) and the heading error wrapped to (-pi, pi]. The defaults are (42)
    as printed; ``integral_frame`` and ``derivative`` select the readings (42) leaves open:

    - ``integral_frame="body"``: ``xi-dot = R(psi)^T (eta_d - eta)`` and
      ``tau = R^T (Kp e + Kd e-dot) + Ki xi`` (the integral kept in the body frame);
    - ``derivative="measurement"``: ``-Kd eta-dot`` in place of ``Kd (eta_d-dot - eta-dot)``
      (derivative on the measurement: no derivative kick from the reference).

    Parameters
    ----------
    kp, kd, ki : scalar or (3,)
        Diagonals of the proportional, derivative and integral gains. Paper: Kp = Kd = 100,
        Ki = 20.
    integral_frame : {"earth", "body"}
        The frame of the integral ``xi``; default ``"earth"`` ((42) as printed).
    derivative : {"error", "measurement"}
        What the derivative term acts on; default ``"error"`` ((42) as printed).
    xi0 : scalar or (3,)
        The integral's initial value ``xi(0)`` (the controller's initial state); default 0.

    Raises
    ------
    TypeError
        If a gain or ``xi0`` is not numeric.
    ConfigurationError
        If a gain or ``xi0`` is not a scalar or 3 finite values, or ``integral_frame`` or
        ``derivative`` is not one of its choices.
    """

    kp: NDArray[np.float64] = default("pid", "kp")
    kd: NDArray[np.float64] = default("pid", "kd")
    ki: NDArray[np.float64] = default("pid", "ki")
    integral_frame: Literal["earth", "body"] = default("pid", "integral_frame")
    derivative: Literal["error", "measurement"] = default("pid", "derivative")
    xi0: NDArray[np.float64] = default("pid", "xi0")

    kind = "pid"
    model = None

    def __post_init__(self) -> None:
        check(self)

    def to_core(self) -> dict[str, Any]:
        """The settings as the core takes them.

        Returns
        -------
        dict
            ``kind``, ``kp``, ``kd``, ``ki``, ``integral_frame``, ``derivative`` and ``xi0``; a
            fresh copy.
        """
        return settings(self)


#: C1's default identified model, ``nu_i-dot = -a_i nu_i + b_i tau_i``: what
#: ``usvcore.identify("paper", u0=3.0)`` returns for the paper's vessel at its equilibrium (8)
#: (5 significant digits; ``tests/test_identification.py`` checks they agree).
#: (Defined in the core, ``rust/core/src/controller/adsc.rs``.)
ADSC_A_PAPER: tuple[float, ...] = tuple(defaults("adsc")["a"])
ADSC_B_PAPER: tuple[float, ...] = tuple(defaults("adsc")["b"])


@dataclass(frozen=True)
class Adsc:
    """C1: adaptive dynamic-surface control on an identified per-axis linear model.

    **A reconstruction** of the controller of Shin, Kwak and Lee (2017), the paper's [11], whose
    exact law is not public; the law and its Lyapunov argument are in
    ``rust/core/src/controller/adsc.rs``::

        z1 = eta - eta_d,  alpha = R^T (eta_d-dot - k_c1 z1),  tau alpha_f-dot + alpha_f = alpha
        z2 = nu - alpha_f
        tau_i = (alpha_f,i-dot + a-hat_i nu_i - k_v z2_i - k_c2 (R^T z1)_i
                 - d_w tanh(z2_i / 0.1)) / b_i,        a-hat_i-dot = -gamma_i nu_i z2_i

    Parameters
    ----------
    a, b : (3,)
        The identified model ``nu_i-dot = -a_i nu_i + b_i tau_i + w_i`` per axis (surge, sway,
        yaw): decay rates ``a_i`` (1/s, also ``a-hat(0)``) and input gains ``b_i`` (nonzero).
        Default: :data:`ADSC_A_PAPER`, :data:`ADSC_B_PAPER`, identified on the paper's vessel
        at u0 = 3 m/s. For another vessel or speed,
        ``usvcore.identify(vessel, u0).adsc()`` (:meth:`usvcore.Identification.adsc`).
    k_v, k_c1, k_c2, d_w : float
        Gains. Paper: 100, 1, 1, 0.1.
    tau : float
        Dynamic-surface filter time constant (s). Paper: 0.1.
    gamma : scalar or (3,)
        Adaptation rates gamma_u, gamma_beta, gamma_r. Paper: 0.01.

    Raises
    ------
    TypeError
        If a value is not numeric.
    ConfigurationError
        If an input gain ``b_i`` is 0, ``k_v``, ``k_c1``, ``k_c2`` or ``tau`` is not > 0, or
        ``d_w`` or ``gamma`` is negative.
    """

    a: NDArray[np.float64] = default("adsc", "a")
    b: NDArray[np.float64] = default("adsc", "b")
    k_v: float = default("adsc", "k_v")
    k_c1: float = default("adsc", "k_c1")
    k_c2: float = default("adsc", "k_c2")
    d_w: float = default("adsc", "d_w")
    tau: float = default("adsc", "tau")
    gamma: NDArray[np.float64] = default("adsc", "gamma")

    kind = "adsc"
    model = None

    def __post_init__(self) -> None:
        check(self)

    def to_core(self) -> dict[str, Any]:
        """The settings as the core takes them.

        Returns
        -------
        dict
            ``kind``, the model ``a``, ``b`` and the gains.
        """
        return settings(self)


@dataclass(frozen=True)
class OpenLoop:
    """No feedback: the constant body-frame force ``tau = [X (N), Y (N), N (N m)]`` at all times.

    For open-loop experiments, e.g. step responses from an equilibrium (``usvcore.identify``).
    ``usvcore.waterjet_tau(T, delta)`` gives the force of the water-jet inputs (7).

    Parameters
    ----------
    tau : scalar or (3,)
        The force; default 0.

    Raises
    ------
    TypeError
        If ``tau`` is not numeric.
    ConfigurationError
        If ``tau`` is not a scalar or 3 finite values.
    """

    tau: NDArray[np.float64] = default("open_loop", "tau")

    kind = "open_loop"
    model = None

    def __post_init__(self) -> None:
        check(self)

    def to_core(self) -> dict[str, Any]:
        """The settings as the core takes them.

        Returns
        -------
        dict
            ``kind`` and ``tau``.
        """
        return settings(self)


Controller = DobSmc | Pid | Adsc | OpenLoop | PathFollowing | PythonLaw | CompiledLaw

#: The built-in controllers by the ``kind`` of their settings (the core's
#: ``controller::KINDS``; ``tests/test_settings_schema.py`` checks the two agree).
CONTROLLER_KINDS: dict[str, type[DobSmc | Pid | Adsc | OpenLoop | PathFollowing]] = {
    "dobsmc": DobSmc,
    "pid": Pid,
    "adsc": Adsc,
    "open_loop": OpenLoop,
    "path_following": PathFollowing,
}
#: The kinds a scenario file may name alone (their default gains are the paper's).
CONTROLLER_PRESETS = ("dobsmc", "pid", "adsc")

_NAMES: dict[str, type] = {
    "dobsmc": DobSmc,
    "c3": DobSmc,
    "pid": Pid,
    "c2": Pid,
    "adsc": Adsc,
    "c1": Adsc,
}


@functools.cache
def _named(name: str) -> Controller:
    """The default controller of a name, built once (controllers are immutable)."""
    return _NAMES[name]()


def get_controller(spec: str | Controller) -> Controller:
    """Resolve the ``controller`` argument of :func:`usvcore.simulate`.

    Parameters
    ----------
    spec : str or controller
        A name, ``"dobsmc"``/``"c3"``, ``"pid"``/``"c2"``, ``"adsc"``/``"c1"``
        (case-insensitive; the paper's gains), an instance of :class:`DobSmc`,
        :class:`Pid`, :class:`Adsc` or :class:`OpenLoop`, or a user law
        (:class:`usvcore.PythonLaw`, :class:`usvcore.CompiledLaw`), returned unchanged.

    Returns
    -------
    DobSmc, Pid, Adsc, OpenLoop, PythonLaw or CompiledLaw
        The controller; named ones are built once and shared (controllers are immutable).

    Raises
    ------
    ConfigurationError
        For an unknown name (the message lists the names).
    TypeError
        For anything that is neither a str nor a controller (a bare function gets a hint to
        wrap it in :class:`usvcore.PythonLaw`).
    """
    if callable(spec) and not isinstance(spec, type):
        raise TypeError(
            f"controller: expected a name or a usvcore controller object, got "
            f"{type(spec).__name__}; wrap a function fn(t, eta, nu, ref, z) in "
            "usvcore.PythonLaw(fn) (or usvcore.CompiledLaw for a compiled one)"
        )
    controller: Controller = resolve(
        spec,
        param="controller",
        kinds=(DobSmc, Pid, Adsc, OpenLoop, PathFollowing, PythonLaw, CompiledLaw),
        lookup=_named,
        names=_NAMES,
        noun="name",
        instance="a DobSmc, Pid, Adsc, OpenLoop, PathFollowing, PythonLaw or CompiledLaw instance",
        type_hint="a name or a usvcore controller object",
    )
    return controller

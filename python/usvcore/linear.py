"""The linear model (8)-(14): the vessel linearised at the straight-run equilibrium.

The paper linearises (3) with the water-jet (7) at the equilibrium (8),
``u = u0, v = r = 0, delta = 0, T = T0``, and writes three decoupled first-order models:

- surge (9): ``du-dot = a_u du + b_u dT`` with ``a_u = X_u / (m - X_u-dot)``,
  ``b_u = 1 / (m - X_u-dot)``;
- yaw, Nomoto (10): ``tau_r dr-dot + dr = b_r d-delta`` with ``b_r = T0 x_delta / (I_z - N_r-dot)``;
- sideslip (11): ``tau_beta dbeta-dot + dbeta = -K_beta dr``, ``beta = atan2(v, u)``;

collected in (12) ``x-dot = A x + B delta`` with ``x = [u, beta, psi, r]`` (deviations from
(8)) and ``delta = [T, delta_r]``. The reading notes (``/work/shared/paper/README.md``) fix the
printed (13)-(14): ``A[3, 3] = -1/tau_r`` and ``B[3, 1] = b_r / tau_r``.

The paper gives no formulas for ``tau_r``, ``tau_beta`` and ``K_beta``. :func:`linearize` takes
them from the same decoupling the printed ``b_r`` uses: each row of (3) linearised at (8) and
divided by its own diagonal mass, the other axis's acceleration dropped:

- ``tau_r = m33 / (m23 u0 - N_r)`` (yaw row; ``m23 u0`` is the Coriolis term of (5));
- ``tau_beta = m22 / (-Y_v)``, ``K_beta = (m11 u0 - Y_r) / (-Y_v u0)`` (sway row with
  ``beta ~ v / u0``, the yaw acceleration and the jet's side force ``-T0 delta`` dropped, as
  (11) has no input).

``X_u``, ``Y_v``, ... are the local slopes of the damping force ``D(nu) nu`` at (8): for the
``"paper"`` preset (linear damping) they are Table 1's values; for ``"cybership2"`` the surge
slope is ``X_u + 2 X_|u|u |u0| + 3 X_uuu u0^2`` (the other nonlinear terms vanish at v = r = 0).

Alongside, :class:`LinearModel` holds the *exact* linearisation (``A_exact``, ``B_exact``: the
Jacobian of (1), (3), (7) at (8) in the same coordinates; ``tests/test_linear.py`` checks it
against finite differences). Where the paper's simplifications hold they agree: the surge row
and column, and ``psi-dot = r``; also the sideslip's yaw-rate entry ``-K_beta / tau_beta``
(within 2 % for the paper's vessel at 3 m/s). Where they do not (numbers for that case, from
``usvcore.linearize().A`` and ``.A_exact``):

- the mass coupling ``m23``, ``m32`` of (4) mixes the sway and yaw accelerations, which with
  the large sway-yaw terms flips the sign of the sideslip's diagonal (``-1/tau_beta = -0.026``,
  Jacobian ``+0.44`` 1/s) and halves the yaw damping (``-1/tau_r = -2.95``, Jacobian ``-1.51``);
- the Coriolis (Munk) moment ``(m22 - m11) u0 v`` of (5) couples sideslip into yaw:
  ``A[3, 1] = 0`` in (13), -39.4 1/s^2 in the Jacobian;
- the nozzle's side force ``-T0 sin delta`` of (7): ``B[1, 1] = 0`` in (14);
- (10) is not dimensionally consistent: ``T0 x_delta / (I_z - N_r-dot)`` is an angular
  acceleration per radian (1/s^2), the yaw-only ``B[3, 1]`` itself, not a Nomoto gain (1/s);
  with the reading note ``B[3, 1] = b_r / tau_r`` it is off by the factor ``1 / tau_r``.

For the paper's vessel and CyberShip II at 3 m/s the exact sway-yaw pair is unstable (an
eigenvalue of ``A_exact`` near +5 s^-1): the straight run is directionally unstable, which the
decoupled first-order models (9)-(11), stable by construction, do not show.

The paper's model takes the water-jet's ``[T, delta_r]``; :class:`usvcore.Plant` takes the body
force ``[X, Y, N]``. A controller for the plant is designed on one of the body-force models,
named in :data:`MODELS` and given by :meth:`LinearModel.matrices` and
:meth:`LinearModel.to_statespace`: ``"body"`` (``A_nu``, ``B_nu``, states ``u, v, r``),
``"body_with_heading"`` (``psi`` added) and ``"body_with_pose"`` (states
``x_e, y_e, psi, u, v, r``: the pose relative to the straight line (8) is run along, in the
plant's order, for path tracking). ``examples/lqr_on_plant.py`` designs an LQR on the last.

``x_delta`` (nozzle to centre of gravity, not given by the paper) defaults to the vessel's,
0.6735 m for both presets: CyberShip II is 1.255 m long with its centre of gravity 0.046 m
ahead of midships, and a water-jet nozzle sits at the transom, 1.255 / 2 + 0.046 m behind it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from decimal import Decimal
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._validate import frozen, real
from .errors import ConfigurationError
from .vessel import Vessel, get_vessel

FloatArray = NDArray[np.float64]

#: Relative tolerance on a given T0 against the equilibrium thrust of (8).
T0_RTOL = 1e-6

#: State and input names of (12), in order.
STATES = ("u", "beta", "psi", "r")
INPUTS = ("T", "delta_r")

#: The inputs of the body-force models: the force ``tau = [X, Y, N]`` :class:`usvcore.Plant`
#: takes (deviations from the equilibrium force ``[T0, 0, 0]``).
BODY_INPUTS = ("X", "Y", "N")

#: The models :meth:`LinearModel.to_statespace` and :meth:`LinearModel.matrices` give, by
#: name: ``(state names, input names)``, in order. ``"paper"`` and ``"exact"`` take the
#: water-jet's ``[T, delta_r]``; the three ``"body..."`` models take :class:`usvcore.Plant`'s
#: ``[X, Y, N]``.
MODELS: Mapping[str, tuple[tuple[str, ...], tuple[str, ...]]] = MappingProxyType(
    {
        "paper": (STATES, INPUTS),
        "exact": (STATES, INPUTS),
        "body": (("u", "v", "r"), BODY_INPUTS),
        "body_with_heading": (("psi", "u", "v", "r"), BODY_INPUTS),
        "body_with_pose": (("x_e", "y_e", "psi", "u", "v", "r"), BODY_INPUTS),
    }
)


@dataclass(frozen=True)
class LinearModel:
    """The linearisation of the vessel at the equilibrium (8), ``u = u0, v = r = 0``.

    Coordinates: ``x = [u, beta, psi, r]`` (deviations from (8); ``beta = atan2(v, u)`` in rad)
    and ``delta = [T (N), delta_r (rad)]``.

    Parameters
    ----------
    u0, T0, x_delta : float
        Equilibrium speed (m/s), its thrust (N) and the nozzle-to-CG distance (m).
    a_u, b_u : float
        Surge (9): ``a_u`` (1/s, negative), ``b_u`` (1/kg).
    tau_r, b_r : float
        Nomoto (10): time constant (s) and ``b_r = T0 x_delta / (I_z - N_r-dot)`` as printed.
    tau_beta, K_beta : float
        Sideslip (11): time constant (s) and gain (s).
    A, B : (4, 4), (4, 2)
        (13)-(14) with the reading notes.
    A_exact, B_exact : (4, 4), (4, 2)
        The Jacobian of (1), (3), (7) at (8), same coordinates.
    A_nu, B_nu : (3, 3)
        The body-frame Jacobian: ``d nu-dot = A_nu d nu + B_nu d tau`` (``B_nu = M^-1``).

    Notes
    -----
    :meth:`matrices` and :meth:`to_statespace` give these and the body-force models with the
    heading or the pose by name (:data:`MODELS`).
    """

    u0: float
    T0: float
    x_delta: float
    a_u: float
    b_u: float
    tau_r: float
    b_r: float
    tau_beta: float
    K_beta: float
    A: FloatArray
    B: FloatArray
    A_exact: FloatArray
    B_exact: FloatArray
    A_nu: FloatArray
    B_nu: FloatArray

    def coefficients(self) -> dict[str, float]:
        """The six coefficients of (9)-(11) by name.

        Returns
        -------
        dict of str to float
            ``a_u``, ``b_u`` (9), ``tau_r``, ``b_r`` (10), ``tau_beta``, ``K_beta`` (11).
        """
        return {
            "a_u": self.a_u,
            "b_u": self.b_u,
            "tau_r": self.tau_r,
            "b_r": self.b_r,
            "tau_beta": self.tau_beta,
            "K_beta": self.K_beta,
        }

    def matrices(self, which: str = "paper") -> tuple[FloatArray, FloatArray]:
        """The state and input matrices ``(A, B)`` of one of the linear models, by name.

        All are deviations from the equilibrium (8), ``x-dot = A x + B delta``; the names of
        their states and inputs are :data:`MODELS` ``[which]``.

        Parameters
        ----------
        which : {"paper", "exact", "body", "body_with_heading", "body_with_pose"}
            Water-jet inputs ``[T, delta_r]``, states ``[u, beta, psi, r]``:

            - ``"paper"``: (12) with (13)-(14), :attr:`A`, :attr:`B` (the default);
            - ``"exact"``: the Jacobian :attr:`A_exact`, :attr:`B_exact`.

            Body-force inputs ``[X, Y, N]``, the force :class:`usvcore.Plant` takes
            (deviations from ``[T0, 0, 0]``):

            - ``"body"``: :attr:`A_nu`, :attr:`B_nu`, states ``[u, v, r]``;
            - ``"body_with_heading"``: states ``[psi, u, v, r]``, ``"body"`` with
              ``psi-dot = r`` added (for a heading or yaw-rate design);
            - ``"body_with_pose"``: states ``[x_e, y_e, psi, u, v, r]``, the pose relative to
              the straight run (8) along a line at heading ``psi0``: ``x_e`` along the line
              (minus ``u0 t``), ``y_e`` across it (positive on the side the body's ``y`` axis
              points to at ``psi = psi0``), ``psi`` the heading minus ``psi0``. The kinematics
              (1) linearised at (8) add ``x_e-dot = u``, ``y_e-dot = u0 psi + v`` and
              ``psi-dot = r``. In :class:`usvcore.Plant`'s order ``[x, y, psi, u, v, r]``, so
              a state feedback on it is a tracking law in the line's frame.

        Returns
        -------
        A, B : ndarray
            ``(n, n)`` and ``(n, m)``, read-only; ``n`` states, ``m`` inputs as named in
            :data:`MODELS`.

        Raises
        ------
        ConfigurationError
            ``which`` is not one of the names above.
        """
        return self._model("matrices", which)

    def _model(self, caller: str, which: Any) -> tuple[FloatArray, FloatArray]:
        if not isinstance(which, str) or which not in MODELS:
            *first, last = (repr(name) for name in MODELS)
            raise ConfigurationError(
                f"{caller}: which must be {', '.join(first)} or {last}, got {which!r}"
            )
        if which == "paper":
            return self.A, self.B
        if which == "exact":
            return self.A_exact, self.B_exact
        if which == "body":
            return self.A_nu, self.B_nu
        k = 1 if which == "body_with_heading" else 3  # pose states ahead of nu
        a = np.zeros((k + 3, k + 3))
        b = np.zeros((k + 3, 3))
        a[k:, k:] = self.A_nu
        b[k:] = self.B_nu
        a[k - 1, k + 2] = 1.0  # psi-dot = r
        if which == "body_with_pose":
            a[0, 3] = 1.0  # x_e-dot = u
            a[1, 2] = self.u0  # y_e-dot = u0 psi + v
            a[1, 4] = 1.0
        return frozen(a), frozen(b)

    def to_statespace(self, which: str = "paper") -> Any:
        """The model as a python-control system, for Bode plots, step responses, margins, LQR.

        The default is the paper's (12), whose inputs are the water-jet's ``[T, delta_r]``; a
        controller for :class:`usvcore.Plant`, which takes the body force ``[X, Y, N]``, is
        designed on one of the ``"body..."`` models (``"body_with_pose"`` for path tracking).
        The system's ``state_labels``, ``input_labels`` and ``output_labels`` name the
        variables.

        Parameters
        ----------
        which : {"paper", "exact", "body", "body_with_heading", "body_with_pose"}
            The model, as in :meth:`matrices`: ``"paper"`` (12)-(14) and ``"exact"`` (its
            Jacobian) have states ``u, beta, psi, r`` and inputs ``T, delta_r``; ``"body"``
            (states ``u, v, r``), ``"body_with_heading"`` (``psi, u, v, r``) and
            ``"body_with_pose"`` (``x_e, y_e, psi, u, v, r``) have inputs ``X, Y, N``. The
            outputs are the states (``C = I``, ``D = 0``), named as they are.

        Returns
        -------
        control.StateSpace
            Continuous time; deviations from the equilibrium (8). Named
            ``usvcore linear model (paper, u0 = 3 m/s)``; python-control refuses a ``.`` in a
            name, so a ``u0`` whose ``format(u0, "g")`` has one is written as an integer
            mantissa and exponent (``u0 = 25e-1 m/s`` for 2.5 m/s).

        Raises
        ------
        ConfigurationError
            An unknown ``which`` (a ValueError).
        ImportError
            python-control is not installed (``pip install control``).
        """
        a, b = self._model("to_statespace", which)
        try:
            import control
        except ImportError as exc:
            raise ImportError(
                "to_statespace needs python-control, an optional dependency of usvcore: "
                "pip install control"
            ) from exc
        states, inputs = MODELS[which]
        n = a.shape[0]
        return control.ss(
            np.array(a),
            np.array(b),
            np.eye(n),
            np.zeros((n, b.shape[1])),
            states=list(states),
            inputs=list(inputs),
            outputs=list(states),
            name=f"usvcore linear model ({which}, u0 = {_dotless(self.u0)} m/s)",
        )

    def eigenvalues(self) -> NDArray[np.inexact[Any]]:
        """Eigenvalues of ``A_exact`` (1/s); one with a positive real part means (8) is unstable.

        Real (float64) when all eigenvalues are real, complex128 otherwise (as
        :func:`numpy.linalg.eigvals`).

        Returns
        -------
        ndarray, shape (4,)
            The eigenvalues of ``A_exact``, float64 or complex128.
        """
        return np.linalg.eigvals(self.A_exact)


def _dotless(x: float) -> str:
    """``x`` to 6 significant digits (``format(x, "g")``), a decimal point written as an integer
    mantissa and exponent instead: ``3``, ``25e-1``, ``15e19`` (a python-control system name may
    not hold a ``.``)."""
    text = f"{x:g}"
    if "." not in text:
        return text
    sign, digits, exponent = Decimal(text).normalize().as_tuple()
    mantissa = ("-" if sign else "") + "".join(map(str, digits))
    assert isinstance(exponent, int)  # x is finite
    return mantissa if exponent == 0 else f"{mantissa}e{exponent}"


def damping_slopes(vessel: Vessel, u0: float) -> FloatArray:
    """``d (D(nu) nu) / d nu`` at ``nu = (u0, 0, 0)``, from the vessel's parameters.

    The CyberShip II terms of ``D(nu)`` are ``|.|`` products: at ``v = r = 0`` only the surge
    ones have a slope, ``-X_u - 2 X_|u|u |u0| - 3 X_uuu u0^2``.
    """
    p = vessel
    d11 = -p.x_u - 2.0 * p.x_absu_u * abs(u0) - 3.0 * p.x_uuu * u0 * u0
    return np.array([[d11, 0.0, 0.0], [0.0, -p.y_v, -p.y_r], [0.0, -p.n_v, -p.n_r]])


def coriolis_slopes(mass: FloatArray, u0: float, coriolis_form: str = "printed") -> FloatArray:
    """``d (C(nu) nu) / d nu`` at ``nu = (u0, 0, 0)`` for the C of (5).

    With ``a = m22 v + c23 r`` and ``b = m11 u``, ``C(nu) nu = [-a r, b r, a u - b v]``; its
    Jacobian at ``v = r = 0`` has ``m11 u0`` (sway row, ``r``), ``(m22 - m11) u0`` and
    ``c23 u0`` (yaw row, ``v`` and ``r``). ``c23`` is ``m23`` for ``coriolis_form="printed"``
    ((5) as printed) and ``(m23 + m32)/2`` for ``"symmetric"``
    (:attr:`usvcore.Vessel.coriolis_form`).
    """
    m11, m22 = mass[0, 0], mass[1, 1]
    if coriolis_form == "printed":
        c23 = mass[1, 2]
    elif coriolis_form == "symmetric":
        c23 = 0.5 * (mass[1, 2] + mass[2, 1])
    else:
        raise ConfigurationError(
            f"coriolis_form: expected 'printed' or 'symmetric', got {coriolis_form!r}"
        )
    return np.array([[0.0, 0.0, 0.0], [0.0, 0.0, m11 * u0], [0.0, (m22 - m11) * u0, c23 * u0]])


def equilibrium_thrust(vessel: Vessel, u0: float) -> float:
    """The thrust that holds ``u = u0, v = r = 0`` with ``delta = 0`` and no disturbance:
    ``T0 = d11(u0) u0`` (``-X_u u0`` for linear damping).

    Parameters
    ----------
    vessel : Vessel
        The plant (an object, not a preset name).
    u0 : float
        Equilibrium surge speed (m/s).

    Returns
    -------
    float
        ``T0`` (N), the first entry of ``D(nu) nu`` at ``nu = (u0, 0, 0)``.

    Raises
    ------
    ConfigurationError
        ``u0`` is not finite (from :meth:`usvcore.Vessel.damping`).
    """
    return float((vessel.damping([u0, 0.0, 0.0]) @ np.array([u0, 0.0, 0.0]))[0])


def linearize(
    vessel: str | Vessel = "paper",
    u0: float = 3.0,
    T0: float | None = None,
    x_delta: float | None = None,
) -> LinearModel:
    """Linearise the vessel at the equilibrium (8) and build (9)-(14).

    Parameters
    ----------
    vessel : "paper", "cybership2" or Vessel
    u0 : float
        Equilibrium surge speed (m/s), > 0 (``beta = atan2(v, u)`` needs ``u0 != 0``). The
        paper's trajectories run at 3 m/s.
    T0 : float, optional
        Equilibrium thrust (N). (8) is an equilibrium only for ``T0 = d11(u0) u0``; default that
        value. A given value must agree with it (relative tolerance :data:`T0_RTOL`).
    x_delta : float, optional
        Nozzle-to-CG distance of (7) (m); default ``vessel.x_delta`` (0.6735 m for the presets).

    Returns
    -------
    LinearModel

    Raises
    ------
    ConfigurationError
        ``u0 <= 0``, a ``T0`` that is not the equilibrium thrust, a non-finite value, a
        decoupled row without damping (``tau_r`` or ``tau_beta`` undefined), or a model that
        overflows a float (the message names ``u0``, or ``x_delta`` when the water-jet's
        ``x_delta T0`` or ``b_r / tau_r`` does).
    """
    v = get_vessel(vessel)
    u0 = real("u0", u0, positive=True)
    xd = v.x_delta if x_delta is None else real("x_delta", x_delta)
    with np.errstate(over="ignore", invalid="ignore"):
        t_eq = equilibrium_thrust(v, u0)
        slopes = damping_slopes(v, u0)
    if not (math.isfinite(t_eq) and np.all(np.isfinite(slopes))):
        raise ConfigurationError(
            f"u0: the equilibrium (8) at u0 = {u0:.6g} m/s is not finite (T0 = d11(u0) u0 = "
            f"{t_eq:.6g} N overflows); use a speed the vessel can hold"
        )
    if T0 is None:
        t0 = t_eq
    else:
        t0 = real("T0", T0)
        if abs(t0 - t_eq) > T0_RTOL * max(abs(t_eq), 1e-12):
            raise ConfigurationError(
                f"T0: (8) is an equilibrium only for T0 = d11(u0) u0 = {t_eq:.6g} N at "
                f"u0 = {u0:g} m/s, got {t0:g}"
            )
    if not math.isfinite(xd * t0):
        raise ConfigurationError(
            f"x_delta: the water-jet's yaw moment per radian of (7), x_delta T0 = {xd!r} m * "
            f"{t0!r} N, overflows; use a nozzle-to-CG distance of the vessel's size"
        )
    with np.errstate(over="ignore", invalid="ignore"):
        mass = v.mass_matrix()
        m_inv = np.asarray(np.linalg.inv(mass), dtype=np.float64)
        n_mat = damping_slopes(v, u0) + coriolis_slopes(
            mass, u0, v.coriolis_form
        )  # d((C + D) nu)/d nu
        a_nu = -m_inv @ n_mat
        b_nu = m_inv

        # Exact Jacobian in x = [u, beta, psi, r] (v = u0 beta), delta = [T, delta_r].
        jet = np.array([[1.0, 0.0], [0.0, -t0], [0.0, xd * t0]])  # d tau / d (T, delta) at (8)
        s = np.diag([1.0, u0, 1.0])
        s_inv = np.diag([1.0, 1.0 / u0, 1.0])
        a_sub = s_inv @ a_nu @ s
        b_sub = s_inv @ m_inv @ jet
        idx = [0, 1, 3]  # rows/columns of u, beta, r in x
        a_exact = np.zeros((4, 4))
        b_exact = np.zeros((4, 2))
        for i, ii in enumerate(idx):
            b_exact[ii] = b_sub[i]
            for j, jj in enumerate(idx):
                a_exact[ii, jj] = a_sub[i, j]
    if not (np.all(np.isfinite(a_exact)) and np.all(np.isfinite(b_exact))):
        raise ConfigurationError(
            f"u0: the Jacobian of (3) at the equilibrium (8), u0 = {u0:.6g} m/s, overflows; use "
            "a speed the vessel can hold"
        )
    a_exact[2, 3] = 1.0  # psi-dot = r

    m11, m22, m33 = mass[0, 0], mass[1, 1], mass[2, 2]
    a_u = -n_mat[0, 0] / m11
    b_u = 1.0 / m11
    if not n_mat[2, 2] != 0.0 or not n_mat[1, 1] != 0.0:
        raise ConfigurationError(
            "vessel: the decoupled yaw or sway row has no damping at (8) "
            f"(m23 u0 - N_r = {n_mat[2, 2]:g}, -Y_v = {n_mat[1, 1]:g}); tau_r, tau_beta undefined"
        )
    with np.errstate(over="ignore", invalid="ignore"):  # overflows are refused below
        tau_r = m33 / n_mat[2, 2]
        b_r = t0 * xd / m33
        tau_beta = m22 / n_mat[1, 1]
        k_beta = n_mat[1, 2] / (n_mat[1, 1] * u0)
        a_paper = np.array(
            [
                [a_u, 0.0, 0.0, 0.0],
                [0.0, -1.0 / tau_beta, 0.0, -k_beta / tau_beta],
                [0.0, 0.0, 0.0, 1.0],
                [0.0, 0.0, 0.0, -1.0 / tau_r],
            ]
        )
        b_paper = np.array([[b_u, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, b_r / tau_r]])
    if not np.all(np.isfinite(b_paper)):
        raise ConfigurationError(
            f"x_delta: B[3, 1] = b_r / tau_r of (14) overflows (b_r = T0 x_delta / m33 = "
            f"{float(b_r)!r}, tau_r = {float(tau_r)!r} s); use a nozzle-to-CG distance of the "
            "vessel's size"
        )
    if not (np.all(np.isfinite(a_paper)) and math.isfinite(k_beta)):
        raise ConfigurationError(
            f"u0: the coefficients of (9)-(11) at u0 = {u0!r} m/s overflow (K_beta = "
            f"{float(k_beta)!r} s); use a speed the vessel can hold"
        )
    return LinearModel(
        u0=u0,
        T0=t0,
        x_delta=xd,
        a_u=float(a_u),
        b_u=float(b_u),
        tau_r=float(tau_r),
        b_r=float(b_r),
        tau_beta=float(tau_beta),
        K_beta=float(k_beta),
        A=frozen(a_paper),
        B=frozen(b_paper),
        A_exact=frozen(a_exact),
        B_exact=frozen(b_exact),
        A_nu=frozen(a_nu),
        B_nu=frozen(b_nu),
    )


def first_order(a_nu: Any, b_nu: Any, u0: float, T0: float, x_delta: float) -> dict[str, float]:
    """The first-order models (9)-(11) and C1's per-axis models read off a body-frame linear
    model ``d nu-dot = a_nu d nu + b_nu d tau`` (exact or identified), each axis with the others
    treated as coupling (held at their equilibrium values):

    - per axis ``i``: ``a_i = -a_nu[i, i]``, ``b_i = b_nu[i, i]`` (C1's ``-a_i nu_i + b_i tau_i``);
    - surge (9): ``a_u = a_nu[0, 0]``, ``b_u = b_nu[0, 0]``;
    - Nomoto (10): ``tau_r = -1 / a_nu[2, 2]``, gain ``b_r = tau_r (b_nu[2] . d tau/d delta)``;
    - sideslip (11): ``tau_beta = -1 / a_nu[1, 1]``, ``K_beta = a_nu[1, 2] / (a_nu[1, 1] u0)``.

    Parameters
    ----------
    a_nu, b_nu : array_like, shape (3, 3)
        The body-frame model's state and input matrices.
    u0 : float
        Equilibrium surge speed (m/s).
    T0 : float
        Equilibrium thrust (N).
    x_delta : float
        Nozzle-to-CG distance of (7) (m).

    Returns
    -------
    dict of str to float
        ``a_u``, ``b_u``, ``tau_r``, ``b_r``, ``tau_beta``, ``K_beta`` and C1's ``a_1``, ``a_2``,
        ``a_3``, ``b_1``, ``b_2``, ``b_3``. The inputs are not checked: a zero diagonal entry of
        ``a_nu`` gives infinite or NaN coefficients (with numpy's ``RuntimeWarning``).
    """
    a = np.asarray(a_nu, dtype=float)
    b = np.asarray(b_nu, dtype=float)
    jet_delta = np.array([0.0, -T0, x_delta * T0])
    tau_r = -1.0 / a[2, 2]
    return {
        "a_u": float(a[0, 0]),
        "b_u": float(b[0, 0]),
        "tau_r": float(tau_r),
        "b_r": float(tau_r * (b[2] @ jet_delta)),
        "tau_beta": float(-1.0 / a[1, 1]),
        "K_beta": float(a[1, 2] / (a[1, 1] * u0)),
        "a_1": float(-a[0, 0]),
        "a_2": float(-a[1, 1]),
        "a_3": float(-a[2, 2]),
        "b_1": float(b[0, 0]),
        "b_2": float(b[1, 1]),
        "b_3": float(b[2, 2]),
    }


__all__ = [
    "BODY_INPUTS",
    "INPUTS",
    "MODELS",
    "STATES",
    "LinearModel",
    "equilibrium_thrust",
    "first_order",
    "linearize",
]

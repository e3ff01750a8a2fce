"""Vessel parameters: the paper's Table 1 and the published CyberShip II model.

The matrices are computed by the Rust core (one implementation): mass matrix (4), Coriolis and
centripetal matrix (5), damping (6) with CyberShip II's nonlinear terms.

Table 1 as printed makes M non-symmetric (``m23 = m xg - Y_rdot = 1.1948``,
``m32 = m xg - N_vdot = 1.0948``), so (5) has two readings: as printed, with ``m23`` in
``a = m22 v + m23 r`` (``Vessel(coriolis_form="printed")``, the default), or with the
symmetric part of M, ``(m23 + m32)/2``, as in Skjetne's CyberShip II model
(``coriolis_form="symmetric"``).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._settings import check
from ._validate import real, resolve, vec3

#: The readings of C(nu) in (5) (:attr:`Vessel.coriolis_form`), the default first.
CORIOLIS_FORMS = ("printed", "symmetric")

#: Nozzle-to-CG distance of both presets (m): CyberShip II is 1.255 m long, CG 0.046 m ahead of
#: midships, nozzle at the transom: 1.255 / 2 + 0.046.
X_DELTA_CYBERSHIP2: float = dict(_core.vessel_preset("cybership2"))["x_delta"]


def _preset_params(name: str) -> dict[str, Any]:
    """The preset's 24 parameters, as the core defines them (``rust/core/src/vessel.rs``)."""
    return dict(_core.vessel_preset(name))


@dataclass(frozen=True)
class Vessel:
    """Rigid-body and hydrodynamic parameters of a 3-DOF surface vessel (SI units, SNAME names).

    The parameters enter the mass matrix M (4), the Coriolis and centripetal matrix C(nu) (5)
    and the damping D(nu) (6) of the model (3), all computed by the Rust core. The presets are
    :meth:`paper` (Table 1) and :meth:`cybership2`.

    M of (4) need not be symmetric (Table 1 as printed has ``m23 = m xg - Y_rdot`` different
    from ``m32 = m xg - N_vdot``); then C(nu) of (5),
    ``C = [[0, 0, -a], [0, 0, b], [a, -b, 0]]`` with ``b = m11 u``, has two readings, chosen by
    ``coriolis_form``: ``a = m22 v + m23 r`` as (5) prints it, or ``a = m22 v + (m23 + m32)/2 r``,
    the symmetric part of M, as Skjetne's CyberShip II model has it. Either way C is
    skew-symmetric. The reading applies wherever this vessel's C is used: the plant, a
    controller's nominal model (C3's ``DobSmc(model=...)``), :meth:`coriolis` and the
    linearisation (:func:`usvcore.linear.coriolis_slopes`).

    Parameters
    ----------
    m : float
        Mass (kg).
    iz : float
        Moment of inertia about the z axis (kg m^2).
    xg : float
        Longitudinal position of the centre of gravity (m).
    x_udot, y_vdot, y_rdot, n_vdot, n_rdot : float
        Added-mass derivatives X_u-dot, Y_v-dot, Y_r-dot, N_v-dot, N_r-dot of (4).
    x_u, y_v, y_r, n_v, n_r : float
        Linear damping derivatives X_u, Y_v, Y_r, N_v, N_r of (6).
    x_absu_u, x_uuu, y_absv_v, y_absr_v, y_absv_r, y_absr_r : float
        Nonlinear damping X_{|u|u}, X_{uuu}, Y_{|v|v}, Y_{|r|v}, Y_{|v|r}, Y_{|r|r}; default 0
        (the paper's linear damping (6)).
    n_absv_v, n_absr_v, n_absv_r, n_absr_r : float
        Nonlinear damping N_{|v|v}, N_{|r|v}, N_{|v|r}, N_{|r|r}; default 0.
    x_delta : float
        Distance of the water-jet nozzle to the centre of gravity in (7) (m); default
        :data:`X_DELTA_CYBERSHIP2` = 0.6735 m.
    name : str
        A label (``"paper"``, ``"cybership2"``, ``"custom"``...).
    coriolis_form : {"printed", "symmetric"}
        The reading of (5): ``"printed"`` (default, and the presets') uses ``m23``,
        ``"symmetric"`` uses ``(m23 + m32)/2``. The two agree when M is symmetric.

    Raises
    ------
    TypeError
        If ``name`` is not a str or a parameter is not a number.
    ConfigurationError
        If a parameter is not finite, M is singular or its symmetric part is not positive
        definite, or ``coriolis_form`` is not ``"printed"`` or ``"symmetric"``.
    """

    m: float
    iz: float
    xg: float
    x_udot: float
    y_vdot: float
    y_rdot: float
    n_vdot: float
    n_rdot: float
    x_u: float
    y_v: float
    y_r: float
    n_v: float
    n_r: float
    x_absu_u: float = 0.0
    x_uuu: float = 0.0
    y_absv_v: float = 0.0
    y_absr_v: float = 0.0
    y_absv_r: float = 0.0
    y_absr_r: float = 0.0
    n_absv_v: float = 0.0
    n_absr_v: float = 0.0
    n_absv_r: float = 0.0
    n_absr_r: float = 0.0
    x_delta: float = X_DELTA_CYBERSHIP2
    name: str = "custom"
    coriolis_form: str = "printed"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise TypeError(f"vessel.name: expected a str, got {type(self.name).__name__}")
        # The core checks every parameter and M (invertible, positive-definite symmetric part).
        check(self, "vessel", skip=("name",))

    @classmethod
    def paper(cls) -> Vessel:
        """Table 1 of the paper exactly as printed.

        ``Y_rdot = N_rdot = -0.1`` as printed makes M non-symmetric; the damping is linear (6).

        Returns
        -------
        Vessel
            The paper's vessel, named ``"paper"``.
        """
        return cls(**_preset_params("paper"), name="paper")

    @classmethod
    def cybership2(cls) -> Vessel:
        """The published nonlinear CyberShip II model (Skjetne, Smogeli, Fossen 2004).

        Returns
        -------
        Vessel
            CyberShip II with its nonlinear damping terms, named ``"cybership2"``.
        """
        return cls(**_preset_params("cybership2"), name="cybership2")

    def replace(self, **changes: Any) -> Vessel:
        """A copy with some parameters changed, validated again.

        Parameters
        ----------
        **changes : float or str
            New values of fields, e.g. ``m=25.0`` or ``name="heavier"``.

        Returns
        -------
        Vessel
            The new vessel.

        Raises
        ------
        TypeError
            If a name is not a field or a value has the wrong type.
        ConfigurationError
            If a value is not finite or the new M is not admissible.
        """
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The 24 numeric parameters and the reading of (5), as the core takes them.

        Returns
        -------
        dict of str to float (and str)
            Parameter name to value (every field but ``name`` and ``coriolis``), and
            ``"coriolis"`` when it is not the default ``"printed"`` (so the document of a
            vessel with the printed (5) is what it always was).
        """
        return dict(self._core_params)

    @functools.cached_property
    def _core_params(self) -> dict[str, Any]:
        # Built once per (immutable) vessel: simulate calls to_dict on every run.
        params: dict[str, Any] = {k: float(getattr(self, k)) for k in _core.VESSEL_PARAMS}
        if self.coriolis_form != "printed":
            params["coriolis_form"] = self.coriolis_form
        return params

    def _matrices(self, nu: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        return tuple(_core.vessel_matrices(self.to_dict(), list(vec3("nu", nu))))

    def mass_matrix(self) -> NDArray[np.float64]:
        """The mass matrix M of (4), rigid body plus added mass.

        Returns
        -------
        ndarray, shape (3, 3)
            M, in the order surge, sway, yaw.
        """
        return _core.vessel_matrices(self.to_dict(), [0.0, 0.0, 0.0])[0]

    def inverse_mass_matrix(self) -> NDArray[np.float64]:
        """The inverse ``M^-1`` of the mass matrix (4) (M is invertible: the vessel checks it).

        Returns
        -------
        ndarray, shape (3, 3)
            ``numpy.linalg.inv(self.mass_matrix())``.
        """
        return np.asarray(np.linalg.inv(self.mass_matrix()), dtype=np.float64)

    def coriolis_coefficients(self) -> NDArray[np.float64]:
        """The three numbers of C(nu) in (5), in the reading :attr:`coriolis_form`.

        ``C(nu) = [[0, 0, -a], [0, 0, b], [a, -b, 0]]`` with ``b = m11 u`` and
        ``a = m22 v + c23 r``; ``c23`` is ``m23`` (``"printed"``) or ``(m23 + m32)/2``
        (``"symmetric"``). A compiled law that takes these three (in its ``params``, e.g.
        through :class:`usvcore.LawParams`) computes C as the plant does, in either reading.

        Returns
        -------
        ndarray, shape (3,)
            ``[m11, m22, c23]``, read off :meth:`coriolis` at unit velocities.
        """
        m11 = self.coriolis([1.0, 0.0, 0.0])[1, 2]
        m22 = self.coriolis([0.0, 1.0, 0.0])[2, 0]
        c23 = self.coriolis([0.0, 0.0, 1.0])[2, 0]
        return np.array([m11, m22, c23])

    def coriolis(self, nu: ArrayLike) -> NDArray[np.float64]:
        """The Coriolis and centripetal matrix C(nu) of (5), in the reading :attr:`coriolis_form`.

        Parameters
        ----------
        nu : array_like, shape (3,)
            Body-frame velocity ``[u, v, r]`` (m/s, m/s, rad/s).

        Returns
        -------
        ndarray, shape (3, 3)
            C(nu).

        Raises
        ------
        TypeError
            If ``nu`` is not numeric.
        ConfigurationError
            If ``nu`` does not have 3 finite values.
        """
        return self._matrices(nu)[1]

    def damping(self, nu: ArrayLike = (0.0, 0.0, 0.0)) -> NDArray[np.float64]:
        """The damping matrix D(nu): (6) plus the nonlinear terms.

        Parameters
        ----------
        nu : array_like, shape (3,)
            Body-frame velocity ``[u, v, r]``; default 0 (the linear damping alone).

        Returns
        -------
        ndarray, shape (3, 3)
            D(nu), positive for a dissipative vessel (the model is ``... + D(nu) nu = tau``).

        Raises
        ------
        TypeError
            If ``nu`` is not numeric.
        ConfigurationError
            If ``nu`` does not have 3 finite values.
        """
        return self._matrices(nu)[2]


_PRESETS = {"paper": Vessel.paper, "cybership2": Vessel.cybership2}


@functools.cache
def _preset(name: str) -> Vessel:
    """A preset, built once (vessels are immutable)."""
    return _PRESETS[name]()


def get_vessel(spec: str | Vessel) -> Vessel:
    """Resolve the ``vessel`` argument of :func:`usvcore.simulate`.

    Parameters
    ----------
    spec : str or Vessel
        A preset name, ``"paper"`` (Table 1) or ``"cybership2"``, case-insensitive, or a
        :class:`Vessel` (returned unchanged).

    Returns
    -------
    Vessel
        The vessel; presets are built once and shared (vessels are immutable).

    Raises
    ------
    ConfigurationError
        For an unknown preset name (the message lists the presets).
    TypeError
        For anything that is neither a str nor a Vessel.
    """
    vessel: Vessel = resolve(
        spec,
        param="vessel",
        kinds=(Vessel,),
        lookup=_preset,
        names=_PRESETS,
        noun="preset",
        instance="a Vessel",
        type_hint="a preset name or a usvcore.Vessel",
    )
    return vessel


def waterjet_tau(
    thrust: float, delta: float, x_delta: float = X_DELTA_CYBERSHIP2
) -> NDArray[np.float64]:
    """The force of the water-jet inputs, mapping (7).

    ``tau = [T cos(delta), -T sin(delta), x_delta T sin(delta)]``.

    Parameters
    ----------
    thrust : float
        Thrust T (N).
    delta : float
        Nozzle angle (rad).
    x_delta : float
        Nozzle-to-CG distance (m); default :data:`X_DELTA_CYBERSHIP2`.

    Returns
    -------
    ndarray, shape (3,)
        Body-frame force ``[X (N), Y (N), N (N m)]``.

    Raises
    ------
    TypeError
        If an argument is not a number.
    ConfigurationError
        If an argument is not finite, or ``x_delta T`` (in the yaw moment) overflows a float:
        a force the mapping cannot represent is an error, not ``inf``.
    """
    return np.array(
        _core.waterjet_tau(real("thrust", thrust), real("delta", delta), real("x_delta", x_delta))
    )

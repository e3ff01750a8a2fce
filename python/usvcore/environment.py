"""The environment: ocean current, wind and waves (Fossen 2021, Ch. 10), in the Rust core.

Passed to :func:`usvcore.simulate` as ``environment=`` (an :class:`Environment`, or one source, or
a tuple of sources); the sources combine with each other and with the lumped disturbance (43):

    M nu_r-dot + C(nu_r) nu_r + D(nu_r) nu_r = tau + d(t) + tau_wind + tau_wave,   nu_r = nu - nu_c

- :class:`Current`: constant or slowly varying (Gauss-Markov) current, through the relative
  velocity in damping and Coriolis (``rust/core/src/environment/current.rs``);
- :class:`Wind`: mean wind plus Gauss-Markov gusts, loads from :class:`WindCoefficients`
  (``wind.rs``);
- :class:`Waves`: first-order loads of a JONSWAP sea, a sum of components with seeded random
  phases, Froude-Krylov on a box :class:`Hull` (``waves.rs``).

Directions are the direction the current, wind or waves move *towards*, in the earth frame, as
angles from the x axis (rad). Defaults are CyberShip II scale (L = 1.255 m, about 1:70): a full-
scale sea state of H_s = 3 m, T_p = 10 s is H_s = 0.043 m, T_p = 1.2 s here (Froude scaling).
All randomness comes from ``simulate(..., seed=...)``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._settings import check, settings, stage_default
from ._validate import ArrayFieldsEq, _describe, real, real_array
from .errors import ConfigurationError


@dataclass(frozen=True)
class Current:
    """Ocean current of ``speed`` (m/s) towards ``direction`` (rad, earth frame).

    The current enters through the relative velocity ``nu_r = nu - nu_c`` in the damping and
    Coriolis terms of (3). ``speed_std`` / ``direction_std`` > 0 make it slowly varying:
    first-order Gauss-Markov deviations about the mean with these stationary standard
    deviations and correlation times, updated once per RK4 step (Fossen 2021, Sec. 10.3). The
    speed is kept >= 0.

    Parameters
    ----------
    speed : float
        Mean speed (m/s), >= 0.
    direction : float
        Direction the current flows towards (rad, from the earth x axis); default 0.
    speed_std : float
        Stationary standard deviation of the speed (m/s), >= 0; default 0 (constant).
    speed_time_constant : float
        Correlation time of the speed's variation (s), > 0; default 60.
    direction_std : float
        Stationary standard deviation of the direction (rad), >= 0; default 0.
    direction_time_constant : float
        Correlation time of the direction's variation (s), > 0; default 60.

    Raises
    ------
    TypeError
        If a value is not a number.
    ConfigurationError
        If a value is not finite, a speed or standard deviation is negative, or a time
        constant is not positive.
    """

    speed: float
    direction: float = stage_default("current", "direction", speed=0.0)
    speed_std: float = stage_default("current", "speed_std", speed=0.0)
    speed_time_constant: float = stage_default("current", "speed_time_constant", speed=0.0)
    direction_std: float = stage_default("current", "direction_std", speed=0.0)
    direction_time_constant: float = stage_default("current", "direction_time_constant", speed=0.0)

    def __post_init__(self) -> None:
        check(self, "current")

    def to_core(self) -> dict[str, Any]:
        """The settings as the core takes them.

        Returns
        -------
        dict
            Field name to value.
        """
        return settings(self)


@dataclass(frozen=True, eq=False)
class WindCoefficients(ArrayFieldsEq):
    """Wind coefficients ``C_X, C_Y, C_N`` as functions of the relative wind angle ``gamma``.

    Use :meth:`uniform` (Fossen's ``C_X = -c_x cos g``, ``C_Y = c_y sin g``, ``C_N = c_n sin 2g``)
    or :meth:`table` (linear interpolation of measured or published coefficients over
    ``gamma`` in [-pi, pi]; ``gamma = 0`` is wind from ahead).

    Parameters
    ----------
    kind : {"uniform", "table"}
        Which model.
    cx, cy, cn : float or array_like
        ``"uniform"``: the numbers ``c_x``, ``c_y``, ``c_n``; ``"table"``: the coefficients at
        the angles ``gamma``.
    gamma : array_like, optional
        ``"table"`` only: strictly increasing angles (rad) covering [-pi, pi].

    Raises
    ------
    TypeError
        If a value is not numeric.
    ConfigurationError
        If ``kind`` is unknown, a uniform coefficient is not a number, or a table's ``gamma``
        is missing, not increasing, does not cover [-pi, pi] or does not match the
        coefficients' length.
    """

    kind: str = "uniform"
    cx: Any = stage_default("wind.coefficients", "cx", kind="uniform")
    cy: Any = stage_default("wind.coefficients", "cy", kind="uniform")
    cn: Any = stage_default("wind.coefficients", "cn", kind="uniform")
    gamma: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        check(self, "wind.coefficients", open_=("gamma",))

    @classmethod
    def uniform(
        cls, cx: float | None = None, cy: float | None = None, cn: float | None = None
    ) -> WindCoefficients:
        """Fossen's uniform-flow coefficients.

        Fossen gives ``c_x`` 0.50-0.90, ``c_y`` 0.70-0.95, ``c_n`` 0.05-0.20; the defaults are
        mid-range.

        Parameters
        ----------
        cx, cy, cn : float, optional
            ``C_X = -cx cos(gamma)``, ``C_Y = cy sin(gamma)``, ``C_N = cn sin(2 gamma)``;
            default (None) the core's mid-range values, 0.7, 0.8 and 0.1.

        Returns
        -------
        WindCoefficients
            The uniform model.

        Raises
        ------
        TypeError
            If a value is not a number.
        ConfigurationError
            If a value is not finite.
        """
        given = {k: np.array(v) for k, v in (("cx", cx), ("cy", cy), ("cn", cn)) if v is not None}
        return cls("uniform", **given)

    @classmethod
    def table(
        cls, gamma: ArrayLike, cx: ArrayLike, cy: ArrayLike, cn: ArrayLike
    ) -> WindCoefficients:
        """Tabulated coefficients, linearly interpolated.

        Parameters
        ----------
        gamma : array_like, shape (n,)
            Relative wind angles (rad), strictly increasing, covering [-pi, pi], n >= 2.
        cx, cy, cn : array_like, shape (n,)
            ``C_X``, ``C_Y``, ``C_N`` at those angles.

        Returns
        -------
        WindCoefficients
            The table.

        Raises
        ------
        TypeError
            If a value is not numeric.
        ConfigurationError
            If the angles are not increasing or do not cover [-pi, pi], or the lengths differ.
        """
        return cls("table", np.asarray(cx), np.asarray(cy), np.asarray(cn), np.asarray(gamma))

    def evaluate(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """The coefficients at given relative wind angles.

        Parameters
        ----------
        gamma : float or array_like, shape (n,)
            Relative wind angles (rad); 0 is wind from ahead.

        Returns
        -------
        ndarray, shape (n, 3)
            ``(C_X, C_Y, C_N)`` per angle.

        Raises
        ------
        TypeError
            If ``gamma`` is not numeric.
        ConfigurationError
            If ``gamma`` is not finite.
        """
        g = np.atleast_1d(real_array("gamma", gamma))
        if self.kind == "uniform":
            return np.stack(
                [-self.cx * np.cos(g), self.cy * np.sin(g), self.cn * np.sin(2 * g)], axis=1
            )
        assert self.gamma is not None
        return np.stack([np.interp(g, self.gamma, c) for c in (self.cx, self.cy, self.cn)], axis=1)

    def to_core(self) -> dict[str, Any]:
        """The settings as the core takes them.

        Returns
        -------
        dict
            ``kind`` and the coefficients (and ``gamma`` for a table).
        """
        return settings(self)


@dataclass(frozen=True)
class Wind:
    """Wind of mean ``speed`` (m/s) blowing towards ``direction`` (rad), with gusts.

    Loads ``1/2 rho_a V_rw^2 [C_X A_Fw, C_Y A_Lw, C_N A_Lw L_oa]`` from the relative wind
    (Fossen 2021, Sec. 10.1). Gusts: a first-order Gauss-Markov deviation of the speed with
    stationary standard deviation ``gust_std`` and correlation time ``gust_time_constant``.
    Geometry defaults are CyberShip II scale: ``L_oa = 1.255 m``; the above-water projections are
    not published and are assumed, ``A_Fw = 0.029 m^2`` (0.29 m x 0.10 m), ``A_Lw = 0.126 m^2``
    (1.255 m x 0.10 m).

    Parameters
    ----------
    speed : float
        Mean wind speed (m/s), >= 0.
    direction : float
        Direction the wind blows towards (rad, earth frame); default 0.
    gust_std : float
        Stationary standard deviation of the gusts (m/s), >= 0; default 0.
    gust_time_constant : float
        Correlation time of the gusts (s), > 0; default 2.
    coefficients : WindCoefficients
        ``C_X, C_Y, C_N``; default :meth:`WindCoefficients.uniform`.
    air_density : float
        ``rho_a`` (kg/m^3); default 1.226.
    frontal_area, lateral_area : float
        Projected areas above water ``A_Fw``, ``A_Lw`` (m^2).
    length : float
        Length overall ``L_oa`` (m).

    Raises
    ------
    TypeError
        If a value is not a number or ``coefficients`` is not a :class:`WindCoefficients`.
    ConfigurationError
        If a value is not finite, the speed or ``gust_std`` is negative, or a time constant,
        density, area or length is not positive.
    """

    speed: float
    direction: float = stage_default("wind", "direction", speed=0.0)
    gust_std: float = stage_default("wind", "gust_std", speed=0.0)
    gust_time_constant: float = stage_default("wind", "gust_time_constant", speed=0.0)
    coefficients: WindCoefficients = field(default_factory=WindCoefficients.uniform)
    air_density: float = stage_default("wind", "air_density", speed=0.0)
    frontal_area: float = stage_default("wind", "frontal_area", speed=0.0)
    lateral_area: float = stage_default("wind", "lateral_area", speed=0.0)
    length: float = stage_default("wind", "length", speed=0.0)

    def __post_init__(self) -> None:
        if not isinstance(self.coefficients, WindCoefficients):
            raise TypeError(
                "wind.coefficients: expected usvcore.WindCoefficients, "
                f"got {type(self.coefficients).__name__}"
            )
        check(self, "wind")

    def to_core(self) -> dict[str, Any]:
        """The settings as the core takes them.

        Returns
        -------
        dict
            Field name to value, the coefficients as :meth:`WindCoefficients.to_core`.
        """
        return settings(self)


@dataclass(frozen=True)
class Hull:
    """The underwater box the Froude-Krylov wave loads act on (m).

    Default: CyberShip II's length and beam, and the draft of a box with the paper's mass,
    ``23.8 / (1025 * 1.255 * 0.29) = 0.0638 m``.

    Parameters
    ----------
    length : float
        Length (m), > 0; default 1.255.
    beam : float
        Beam (m), > 0; default 0.29.
    draft : float
        Draft (m), > 0; default 0.0638.

    Raises
    ------
    TypeError
        If a value is not a number.
    ConfigurationError
        If a value is not finite and positive.
    """

    length: float = stage_default("waves.hull", "length")
    beam: float = stage_default("waves.hull", "beam")
    draft: float = stage_default("waves.hull", "draft")

    def __post_init__(self) -> None:
        check(self, "waves.hull")


@dataclass(frozen=True)
class Waves:
    """A long-crested JONSWAP sea travelling towards ``direction`` (rad, earth frame).

    Parameters
    ----------
    hs : float
        Significant wave height (m); 0 is a calm sea.
    tp : float
        Peak period (s).
    direction : float
        Propagation direction (rad).
    gamma : float
        Peak enhancement (3.3: mean JONSWAP; 1: Pierson-Moskowitz).
    n_components : int
        Number of regular components (default 32).
    omega_range : (float, float), optional
        Frequency band (rad/s); default ``[0.5, 3] * 2 pi / tp``.
    hull : Hull
        The box the Froude-Krylov loads act on.

    Raises
    ------
    TypeError
        If a value has the wrong type (``n_components`` must be an integer, ``hull`` a
        :class:`Hull`).
    ConfigurationError
        If ``hs`` is negative, ``tp`` or ``gamma`` is not positive, ``n_components`` is not in
        1..=100000, or ``omega_range`` is not ``0 < omega_min < omega_max``.

    Notes
    -----
    The realisation (random frequencies within bins, random phases) is fixed by the run's seed;
    :meth:`components`, :meth:`elevation` and :meth:`loads` give the same realisation for the
    same seed. Amplitudes are scaled so that ``4 sqrt(m0) = hs`` exactly.
    """

    hs: float
    tp: float
    direction: float = stage_default("waves", "direction", hs=1.0, tp=1.0)
    gamma: float = stage_default("waves", "gamma", hs=1.0, tp=1.0)
    n_components: int = stage_default("waves", "n_components", hs=1.0, tp=1.0)
    omega_range: tuple[float, float] | None = None
    hull: Hull = field(default_factory=Hull)

    def __post_init__(self) -> None:
        if not isinstance(self.hull, Hull):
            raise TypeError(f"waves.hull: expected usvcore.Hull, got {type(self.hull).__name__}")
        check(self, "waves")
        assert self.omega_range is not None  # the core fills in the band
        object.__setattr__(self, "omega_range", tuple(float(x) for x in self.omega_range))

    def to_core(self) -> dict[str, Any]:
        """The settings as the core takes them.

        Returns
        -------
        dict
            The sea state, the band and the hull's dimensions.
        """
        return settings(self)

    def spectrum(self, omega: ArrayLike) -> NDArray[np.float64]:
        """The JONSWAP spectral density before the exact-``hs`` scaling.

        Parameters
        ----------
        omega : float or array_like, shape (n,)
            Frequencies (rad/s).

        Returns
        -------
        ndarray, shape (n,)
            ``S(omega)`` (m^2 s/rad).

        Raises
        ------
        TypeError
            If ``omega`` is not numeric.
        ConfigurationError
            If ``omega`` is not finite.
        """
        w = np.ascontiguousarray(np.atleast_1d(real_array("omega", omega)), dtype=np.float64)
        return np.asarray(_core.jonswap_density(self.hs, self.tp, self.gamma, w))

    def components(self, seed: int = 0) -> dict[str, NDArray[np.float64]]:
        """The realised regular components of the sea for a seed.

        Parameters
        ----------
        seed : int
            The run's seed, in [0, 2^64).

        Returns
        -------
        dict of str to ndarray
            ``"omega"`` (rad/s), ``"amplitude"`` (m), ``"phase"`` (rad) and the wave number
            ``"k"`` (rad/m), each of shape ``(n_components,)``.

        Raises
        ------
        TypeError
            If ``seed`` is not an integer.
        ConfigurationError
            If ``seed`` is out of range.
        """
        w, a, p, k = _core.wave_components(self.to_core(), _seed(seed))
        return {"omega": w, "amplitude": a, "phase": p, "k": k}

    def elevation(
        self, t: ArrayLike, seed: int = 0, x: float = 0.0, y: float = 0.0
    ) -> NDArray[np.float64]:
        """The wave elevation at a point of the realisation of a seed.

        Parameters
        ----------
        t : float or array_like, shape (n,)
            Times (s).
        seed : int
            The run's seed.
        x, y : float
            Earth-frame position (m); default the origin.

        Returns
        -------
        ndarray, shape (n,)
            ``zeta(x, y, t)`` (m).

        Raises
        ------
        TypeError
            If an argument has the wrong type.
        ConfigurationError
            If a value is not finite or ``seed`` is out of range.
        """
        tt = np.ascontiguousarray(np.atleast_1d(real_array("t", t)), dtype=np.float64)
        return np.asarray(
            _core.wave_elevation(self.to_core(), _seed(seed), tt, real("x", x), real("y", y))
        )

    def loads(self, t: ArrayLike, eta: ArrayLike, seed: int = 0) -> NDArray[np.float64]:
        """The first-order wave loads on the hull held at a fixed pose.

        Parameters
        ----------
        t : float or array_like, shape (n,)
            Times (s).
        eta : array_like, shape (3,)
            Pose ``[x, y, psi]`` of the hull (m, m, rad).
        seed : int
            The run's seed.

        Returns
        -------
        ndarray, shape (n, 3)
            Body-frame loads ``[X (N), Y (N), N (N m)]``.

        Raises
        ------
        TypeError
            If an argument has the wrong type.
        ConfigurationError
            If a value is not finite, ``eta`` does not have 3 values or ``seed`` is out of range.
        """
        tt = np.ascontiguousarray(np.atleast_1d(real_array("t", t)), dtype=np.float64)
        e = real_array("eta", eta, shape=(3,))
        return np.asarray(_core.wave_loads(self.to_core(), _seed(seed), tt, list(e)))


def _seed(seed: Any, name: str = "seed") -> int:
    """A seed: an integer (not a bool) in ``[0, 2^64)``; the messages name ``name``."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"{name}: expected an integer, got {_describe(seed)}")
    if not 0 <= int(seed) < 2**64:
        raise ConfigurationError(f"{name}: must be in [0, 2^64), got {seed}")
    return int(seed)


@dataclass(frozen=True)
class Environment:
    """Any combination of a current, a wind and a wave field (each optional).

    Parameters
    ----------
    current : Current, optional
    wind : Wind, optional
    waves : Waves, optional

    Raises
    ------
    TypeError
        If a source has the wrong type.
    """

    current: Current | None = None
    wind: Wind | None = None
    waves: Waves | None = None

    def __post_init__(self) -> None:
        for name, cls in (("current", Current), ("wind", Wind), ("waves", Waves)):
            v = getattr(self, name)
            if v is not None and not isinstance(v, cls):
                raise TypeError(
                    f"environment.{name}: expected usvcore.{cls.__name__} or None, "
                    f"got {type(v).__name__}"
                )

    @property
    def is_empty(self) -> bool:
        """Whether there is no source at all."""
        return self.current is None and self.wind is None and self.waves is None

    def to_core(self) -> dict[str, Any]:
        """The settings as the core takes them.

        Returns
        -------
        dict
            ``"current"``, ``"wind"``, ``"waves"``: each source's :meth:`to_core`, or None.
        """
        return {
            "current": None if self.current is None else self.current.to_core(),
            "wind": None if self.wind is None else self.wind.to_core(),
            "waves": None if self.waves is None else self.waves.to_core(),
        }


Source = Current | Wind | Waves


def get_environment(spec: Environment | Source | Iterable[Source] | None) -> Environment | None:
    """Resolve the ``environment`` argument of :func:`usvcore.simulate`.

    Parameters
    ----------
    spec : Environment, Current, Wind, Waves, iterable of them, or None
        None (no environment), an :class:`Environment` (returned unchanged), one source, or
        several sources of different kinds.

    Returns
    -------
    Environment or None
        The environment (None for None).

    Raises
    ------
    TypeError
        If ``spec`` or one of its items is not an environment source.
    ConfigurationError
        If two sources of the same kind are given.
    """
    if spec is None or isinstance(spec, Environment):
        return spec
    sources = [spec] if isinstance(spec, (Current, Wind, Waves)) else None
    if sources is None:
        if isinstance(spec, (str, bytes)) or not isinstance(spec, Iterable):
            raise TypeError(
                "environment: expected None, usvcore.Environment, a Current/Wind/Waves or a tuple "
                f"of them, got {type(spec).__name__}"
            )
        sources = list(spec)
    kw: dict[str, Any] = {}
    for s in sources:
        name = {Current: "current", Wind: "wind", Waves: "waves"}.get(type(s))
        if name is None:
            raise TypeError(f"environment: expected Current, Wind or Waves, got {type(s).__name__}")
        if name in kw:
            raise ConfigurationError(f"environment: more than one {name} given")
        kw[name] = s
    return Environment(**kw)


__all__ = [
    "Current",
    "Environment",
    "Hull",
    "Waves",
    "Wind",
    "WindCoefficients",
    "get_environment",
]

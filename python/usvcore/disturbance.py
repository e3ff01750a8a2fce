"""Disturbances d(t): model uncertainty plus external loads, in the body frame as in (3).

A :class:`Disturbance` is a per-channel bias plus sums of ``a sin(w t + p)`` and
``a cos(w t + p)`` terms. :meth:`Disturbance.paper` is the paper's (43).
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._validate import frozen, real_array, resolve, vec3
from .errors import ConfigurationError

_PI = np.pi


@dataclass(frozen=True)
class Disturbance:
    """Bias plus harmonic terms per channel (0 surge force, 1 sway force, 2 yaw moment).

    ``d_i(t) = bias_i + sum a sin(omega t + phase) + sum a cos(omega t + phase)`` over the terms
    of channel ``i``, in the body frame (N, N, N m), as ``d(t)`` enters (3). Disturbances add:
    ``Disturbance.paper() + Disturbance.constant([1, 0, 0])``.

    Parameters
    ----------
    bias : array_like, shape (3,)
        Constant part per channel; default 0.
    terms : array_like, shape (n, 5)
        Rows ``[channel, kind, amplitude, omega, phase]``, ``kind`` 0 for sine, 1 for cosine,
        ``omega`` in rad/s; default none. :meth:`sinusoids` builds them from tuples.
    name : str
        A label; default ``"custom"``.

    Raises
    ------
    TypeError
        If ``name`` is not a str or the arrays are not numeric.
    ConfigurationError
        If ``bias`` does not have 3 finite values, ``terms`` is not ``(n, 5)`` and finite, or a
        row has a channel other than 0, 1, 2 or a kind other than 0, 1.
    """

    bias: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    terms: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 5)))
    name: str = "custom"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise TypeError(f"disturbance.name: expected a str, got {type(self.name).__name__}")
        # The core holds the checks (finite values, channel 0/1/2, kind 0/1, 5 values a row):
        # rust/core/src/disturbance.rs, DisturbanceSettings.
        checked = _core.check_setting("disturbance", {"bias": self.bias, "terms": self.terms})
        object.__setattr__(self, "bias", frozen(np.array(checked["bias"], dtype=np.float64)))
        terms = np.array(checked["terms"], dtype=np.float64).reshape(-1, 5)
        object.__setattr__(self, "terms", frozen(terms))

    @classmethod
    def none(cls) -> Disturbance:
        """No disturbance: ``d(t) = 0``.

        Returns
        -------
        Disturbance
            The zero disturbance, named ``"none"``.
        """
        return cls(name="none")

    @classmethod
    def constant(cls, d: ArrayLike) -> Disturbance:
        """A constant body-frame load.

        Parameters
        ----------
        d : float or array_like, shape (3,)
            The load ``[X (N), Y (N), N (N m)]``; a scalar applies to every channel.

        Returns
        -------
        Disturbance
            ``d(t) = d``, named ``"constant"``.

        Raises
        ------
        TypeError
            If ``d`` is not numeric.
        ConfigurationError
            If ``d`` is not a scalar or 3 finite values.
        """
        return cls(bias=vec3("d", d), name="constant")

    @classmethod
    def sinusoids(
        cls,
        bias: ArrayLike = 0.0,
        sin: Iterable[Sequence[float]] = (),
        cos: Iterable[Sequence[float]] = (),
        name: str = "sinusoids",
    ) -> Disturbance:
        """Bias plus sine and cosine terms, each given as a tuple.

        Parameters
        ----------
        bias : float or array_like, shape (3,)
            Constant part; a scalar applies to every channel. Default 0.
        sin : iterable of (channel, amplitude, omega, phase)
            Terms ``amplitude sin(omega t + phase)`` added to ``channel`` (0, 1 or 2).
        cos : iterable of (channel, amplitude, omega, phase)
            Terms ``amplitude cos(omega t + phase)``.
        name : str
            A label; default ``"sinusoids"``.

        Returns
        -------
        Disturbance
            The disturbance.

        Raises
        ------
        TypeError
            If ``sin`` or ``cos`` is not an iterable of tuples, or a value is not numeric.
        ConfigurationError
            If a term does not have 4 finite values or names a channel other than 0, 1, 2.

        Examples
        --------
        >>> d = Disturbance.sinusoids(bias=[1.0, 0.0, 0.0], sin=[(2, 0.5, 0.3, 0.0)])
        >>> d.evaluate([0.0]).round(3).tolist()
        [[1.0, 0.0, 0.0]]
        """
        rows = []
        for kind, terms in ((0.0, sin), (1.0, cos)):
            label = "sin" if kind == 0.0 else "cos"
            if isinstance(terms, (str, bytes)) or not isinstance(terms, Iterable):
                raise TypeError(
                    f"disturbance.{label}: expected (channel, amplitude, omega, phase) tuples, "
                    f"got {type(terms).__name__}"
                )
            for term in terms:
                t = real_array("disturbance term", term)
                if t.shape != (4,):
                    raise ConfigurationError(
                        "disturbance term: expected (channel, amplitude, omega, phase), "
                        f"got {term!r}"
                    )
                rows.append([t[0], kind, t[1], t[2], t[3]])
        return cls(bias=vec3("bias", bias), terms=np.array(rows).reshape(-1, 5), name=name)

    @classmethod
    def paper(cls) -> Disturbance:
        """The paper's disturbance (43).

        ``d = [15 + 0.2 sin(0.1 pi t - pi/3) + 0.3 cos(0.3 pi t + pi/4), 17 + ..., 19 + ...]``.

        Returns
        -------
        Disturbance
            (43), named ``"paper"``.
        """
        return cls.sinusoids(
            bias=[15.0, 17.0, 19.0],
            sin=[
                (0, 0.2, 0.1 * _PI, -_PI / 3),
                (1, 0.3, 0.2 * _PI, _PI / 4),
                (2, 0.5, 0.3 * _PI, _PI / 6),
            ],
            cos=[
                (0, 0.3, 0.3 * _PI, _PI / 4),
                (1, 0.4, 0.1 * _PI, -_PI / 6),
                (2, 0.15, 0.2 * _PI, -_PI / 3),
            ],
            name="paper",
        )

    def evaluate(self, t: ArrayLike) -> NDArray[np.float64]:
        """The disturbance at given times.

        Parameters
        ----------
        t : float or array_like, shape (n,)
            Times (s).

        Returns
        -------
        ndarray, shape (n, 3)
            ``d(t)``, one row per time (a scalar ``t`` gives one row).

        Raises
        ------
        TypeError
            If ``t`` is not numeric.
        ConfigurationError
            If ``t`` is not finite.
        """
        tt = np.atleast_1d(real_array("t", t))
        out = np.tile(self.bias, (tt.size, 1))
        for ch, kind, amp, omega, phase in self.terms:
            f = np.sin if kind == 0.0 else np.cos
            out[:, int(ch)] += amp * f(omega * tt + phase)
        return out

    def __add__(self, other: Disturbance) -> Disturbance:
        if not isinstance(other, Disturbance):
            return NotImplemented
        return Disturbance(
            bias=self.bias + other.bias,
            terms=np.vstack([self.terms, other.terms]),
            name=f"{self.name}+{other.name}",
        )


_PRESETS = {"paper": Disturbance.paper, "none": Disturbance.none}


@functools.cache
def _preset(name: str) -> Disturbance:
    """A preset, built once (disturbances are immutable)."""
    return _PRESETS[name]()


def get_disturbance(spec: str | Disturbance | None) -> Disturbance:
    """Resolve the ``disturbance`` argument of :func:`usvcore.simulate`.

    Parameters
    ----------
    spec : str, Disturbance or None
        ``"paper"`` (43) or ``"none"`` (case-insensitive), ``None`` (no disturbance) or a
        :class:`Disturbance` (returned unchanged).

    Returns
    -------
    Disturbance
        The disturbance.

    Raises
    ------
    ConfigurationError
        For an unknown preset name.
    TypeError
        For anything else.
    """
    if spec is None:
        return Disturbance.none()
    disturbance: Disturbance = resolve(
        spec,
        param="disturbance",
        kinds=(Disturbance,),
        lookup=_preset,
        names=_PRESETS,
        noun="preset",
        instance="a Disturbance",
        type_hint="a preset name or a usvcore.Disturbance",
    )
    return disturbance


__all__ = ["Disturbance", "get_disturbance"]

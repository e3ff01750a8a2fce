"""Model uncertainty: a plant whose parameters differ from the model the controller is given.

The controller's nominal model is ``DobSmc(model=...)`` (default: the simulated vessel itself,
i.e. a perfect model). To simulate a mismatch, simulate a perturbed plant and give the
controller the nominal one::

    nominal = usvcore.Vessel.paper()
    plant = usvcore.perturb(nominal, mass=0.1, damping=-0.2)         # +10 % mass, -20 % damping
    usvcore.simulate("SET1", usvcore.DobSmc(model=nominal), vessel=plant)

    rng = numpy.random.default_rng(1)
    plant = usvcore.random_plant(nominal, rng, spread=0.2)            # each factor in [0.8, 1.2]

Relative perturbations scale groups of parameters by ``1 + p``:

| group | parameters | enters |
|---|---|---|
| ``mass`` | m (rigid-body mass, and with it m x_G) | M (4), C (5) |
| ``inertia`` | I_z | M |
| ``added_mass`` | X_u-dot, Y_v-dot, Y_r-dot, N_v-dot, N_r-dot | M, C |
| ``damping`` | X_u, Y_v, Y_r, N_v, N_r | D (6) |
| ``nonlinear_damping`` | the CyberShip II terms X_|u|u ... N_|r|r | D(nu) |
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ._validate import _describe, real
from .errors import ConfigurationError
from .vessel import Vessel

#: Parameter groups of :func:`perturb`.
GROUPS: dict[str, tuple[str, ...]] = {
    "mass": ("m",),
    "inertia": ("iz",),
    "added_mass": ("x_udot", "y_vdot", "y_rdot", "n_vdot", "n_rdot"),
    "damping": ("x_u", "y_v", "y_r", "n_v", "n_r"),
    "nonlinear_damping": (
        "x_absu_u",
        "x_uuu",
        "y_absv_v",
        "y_absr_v",
        "y_absv_r",
        "y_absr_r",
        "n_absv_v",
        "n_absr_v",
        "n_absv_r",
        "n_absr_r",
    ),
}


def _factor(name: str, p: float) -> float:
    p = real(name, p)
    if p <= -1.0:
        raise ConfigurationError(f"{name}: a relative perturbation must be > -1, got {p}")
    return 1.0 + p


def perturb(
    vessel: Vessel,
    *,
    mass: float = 0.0,
    inertia: float = 0.0,
    added_mass: float = 0.0,
    damping: float = 0.0,
    nonlinear_damping: float = 0.0,
    parameters: Mapping[str, float] | None = None,
    name: str | None = None,
) -> Vessel:
    """A copy of ``vessel`` with relative perturbations (``0.1`` is +10 %).

    Parameters
    ----------
    vessel : Vessel
        The nominal vessel.
    mass, inertia, added_mass, damping, nonlinear_damping : float
        Relative perturbation of each group (see the module docstring), each > -1.
    parameters : mapping, optional
        Further relative perturbations of single parameters, e.g. ``{"n_r": -0.3}``, applied on
        top of the groups.
    name : str, optional
        Name of the result (default ``"<vessel.name>-perturbed"``).

    Returns
    -------
    Vessel
        The perturbed plant.

    Raises
    ------
    TypeError
        If ``vessel`` is not a :class:`usvcore.Vessel`, a perturbation is not a number, or
        ``parameters`` is not a mapping.
    ConfigurationError
        A perturbation <= -1, an unknown parameter, a perturbed parameter beyond a float (the
        message names the perturbations), or a perturbed M that is not invertible with a
        positive-definite symmetric part.
    """
    if not isinstance(vessel, Vessel):
        raise TypeError(f"vessel: expected a usvcore.Vessel, got {type(vessel).__name__}")
    scale = {k: 1.0 for k in vessel.to_dict() if k != "coriolis_form"}  # numbers only
    by: dict[str, list[str]] = {k: [] for k in scale}  # the perturbations of each parameter
    for group, p in (
        ("mass", mass),
        ("inertia", inertia),
        ("added_mass", added_mass),
        ("damping", damping),
        ("nonlinear_damping", nonlinear_damping),
    ):
        f = _factor(group, p)
        for k in GROUPS[group]:
            scale[k] *= f
            if f != 1.0:
                by[k].append(group)
    if parameters is not None and not isinstance(parameters, Mapping):
        raise TypeError(
            "parameters: expected a mapping of vessel parameter names to numbers, got "
            f"{type(parameters).__name__}"
        )
    for k, p in (parameters or {}).items():
        if k not in scale:
            raise ConfigurationError(
                f"parameters: unknown vessel parameter {k!r}; expected one of {sorted(scale)}"
            )
        scale[k] *= _factor(f"parameters[{k!r}]", p)
        by[k].append(f"parameters[{k!r}]")
    values = {k: getattr(vessel, k) * s for k, s in scale.items()}
    for k, value in values.items():
        if not math.isfinite(value):  # a finite parameter times a huge factor
            raise ConfigurationError(
                f"{', '.join(by[k])}: vessel.{k} = {getattr(vessel, k)!r} scaled by "
                f"{scale[k]!r} overflows a float; use a perturbation that keeps it finite"
            )
    return vessel.replace(**values, name=name or f"{vessel.name}-perturbed")


def _generator(rng: object) -> np.random.Generator:
    """``rng`` itself, or the generator of an integer seed in ``[0, 2^64)``."""
    if isinstance(rng, np.random.Generator):
        return rng
    if isinstance(rng, bool) or not isinstance(rng, (int, np.integer)):
        raise TypeError(
            f"rng: expected a numpy.random.Generator or an integer seed, got {_describe(rng)}"
        )
    if not 0 <= int(rng) < 2**64:
        raise ConfigurationError(f"rng: a seed must be in [0, 2^64), got {rng}")
    return np.random.default_rng(int(rng))


def random_plant(
    vessel: Vessel,
    rng: np.random.Generator | int,
    *,
    spread: float | Mapping[str, float] = 0.2,
    per_parameter: bool = True,
    name: str | None = None,
) -> Vessel:
    """A plant drawn around ``vessel``: every factor uniform in ``[1 - spread, 1 + spread]``.

    Parameters
    ----------
    vessel : Vessel
        The nominal vessel.
    rng : numpy.random.Generator or int
        The random generator, or a seed for ``numpy.random.default_rng``. Draws are made in
        a fixed order, so the same seed gives the same plant.
    spread : float or mapping of str to float
        Half-width of the relative perturbation, per group of :data:`GROUPS` if a mapping
        (groups missing from it are not perturbed). Each in [0, 1).
    per_parameter : bool
        Draw each parameter of a group independently (default) or one factor per group.
    name : str, optional
        Name of the result (default ``"<vessel.name>-random"``).

    Returns
    -------
    Vessel
        The drawn plant.

    Raises
    ------
    TypeError
        If ``vessel`` is not a :class:`usvcore.Vessel`, a spread is not a number, or ``rng``
        is neither a Generator nor an integer (None, which would draw a different plant on
        every call, included).
    ConfigurationError
        If a seed is not in ``[0, 2^64)`` (as ``seed`` of :func:`usvcore.simulate`), a group is
        unknown, a spread is not in [0, 1), or the drawn M is not admissible.
    """
    gen = _generator(rng)
    spreads = dict.fromkeys(GROUPS, spread) if not isinstance(spread, Mapping) else dict(spread)
    for g, s in spreads.items():
        if g not in GROUPS:
            raise ConfigurationError(
                f"spread: unknown group {g!r}; expected one of {sorted(GROUPS)}"
            )
        s = real(f"spread[{g!r}]", s)
        if not 0.0 <= s < 1.0:
            raise ConfigurationError(f"spread[{g!r}]: must be in [0, 1), got {s}")
        spreads[g] = s
    params: dict[str, float] = {}
    for group in GROUPS:  # fixed order: reproducible draws
        s = spreads.get(group, 0.0)
        if per_parameter:
            draws = gen.uniform(-s, s, size=len(GROUPS[group]))
        else:
            draws = np.full(len(GROUPS[group]), gen.uniform(-s, s))
        for k, p in zip(GROUPS[group], draws, strict=True):
            params[k] = float(p)
    return perturb(vessel, parameters=params, name=name or f"{vessel.name}-random")


__all__ = ["GROUPS", "perturb", "random_plant"]

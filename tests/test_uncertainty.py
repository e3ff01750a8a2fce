"""Model uncertainty: perturbed plants against the controller's nominal model."""

from __future__ import annotations

import re

import numpy as np
import pytest
import usvcore
from usvcore import ConfigurationError, DobSmc, Vessel, perturb, random_plant
from usvcore.trajectory import Line, SegmentTrajectory
from usvcore.uncertainty import GROUPS


def test_group_perturbations_scale_the_matrices() -> None:
    v = Vessel.cybership2()
    p = perturb(v, mass=0.1, inertia=-0.2, added_mass=0.3, damping=-0.25, nonlinear_damping=0.5)
    m, iz, xg = 23.8 * 1.1, 1.76 * 0.8, 0.046
    xud, yvd, yrd, nvd, nrd = -2.0 * 1.3, -10.0 * 1.3, 0.0, 0.0, -1.0 * 1.3
    expect_m = np.array(
        [
            [m - xud, 0, 0],
            [0, m - yvd, m * xg - yrd],
            [0, m * xg - nvd, iz - nrd],
        ]
    )
    np.testing.assert_allclose(p.mass_matrix(), expect_m, rtol=1e-14)
    np.testing.assert_allclose(p.damping(), 0.75 * v.damping(), rtol=1e-14)
    nu = np.array([0.8, -0.3, 0.2])
    nonlinear = v.damping(nu) - v.damping()
    np.testing.assert_allclose(p.damping(nu), 0.75 * v.damping() + 1.5 * nonlinear, rtol=1e-12)
    assert p.name == "cybership2-perturbed" and p.x_delta == v.x_delta


def test_single_parameters_and_random_plants() -> None:
    v = Vessel.paper()
    p = perturb(v, damping=0.1, parameters={"n_r": -0.5})
    assert p.n_r == pytest.approx(-1.9 * 1.1 * 0.5)
    a = random_plant(v, 7, spread=0.2)
    b = random_plant(v, np.random.default_rng(7), spread=0.2)
    assert a == b and a != random_plant(v, 8, spread=0.2)
    for group, keys in GROUPS.items():
        for k in keys:
            base = getattr(v, k)
            if base != 0:
                assert 0.8 <= getattr(a, k) / base <= 1.2, (group, k)
    only_mass = random_plant(v, 1, spread={"mass": 0.3})
    assert only_mass.x_u == v.x_u and only_mass.m != v.m


def test_observer_estimates_the_model_error_at_steady_state() -> None:
    """With a perturbed plant and the nominal model in the controller, the observer estimates the
    modelling error: at steady state on a line, nu = (1, 0, 0) and
    d-hat = (C_m + D_m)(nu) nu - (C_p + D_p)(nu) nu (written out for CyberShip II's surge)."""
    nominal = Vessel.cybership2()
    plant = perturb(nominal, mass=0.15, added_mass=-0.2, damping=0.3, nonlinear_damping=-0.4)
    line = SegmentTrajectory(start=(0.0, 0.0, 0.0), speed=1.0, segments=[Line(90.0)])
    res = usvcore.simulate(line, DobSmc(model=nominal), vessel=plant, disturbance=None)
    np.testing.assert_allclose(res.nu[-1], [1.0, 0.0, 0.0], atol=1e-6)

    def d11(scale_lin: float, scale_nl: float) -> float:  # cybership2.md at u = 1
        return 0.72253 * scale_lin + (1.32742 + 5.86643) * scale_nl

    expect = np.array([d11(1.0, 1.0) - d11(1.3, 0.6), 0.0, 0.0])
    np.testing.assert_allclose(res.disturbance_estimate[-1], expect, rtol=1e-6, atol=1e-9)


def test_controller_model_mismatch_costs_tracking_but_observer_compensates() -> None:
    nominal = Vessel.paper()
    plant = perturb(nominal, mass=0.3, damping=0.5)
    exact = usvcore.simulate("SET1", DobSmc(), vessel=plant)
    mismatched = usvcore.simulate("SET1", DobSmc(model=nominal), vessel=plant)
    no_observer_benefit = usvcore.simulate("SET1", "pid", vessel=plant)
    assert exact.ok and mismatched.ok
    total = {
        k: sum(r.miac().values())
        for k, r in (("exact", exact), ("mismatched", mismatched), ("pid", no_observer_benefit))
    }
    assert total["exact"] < total["mismatched"] < total["pid"], total


@pytest.mark.parametrize(
    ("call", "exc", "pattern"),
    [
        (
            lambda: perturb(Vessel.paper(), mass=-1.0),
            ConfigurationError,
            r"^mass: a relative perturbation must be > -1",
        ),
        (
            lambda: perturb(Vessel.paper(), parameters={"mass": 0.1}),
            ConfigurationError,
            r"^parameters: unknown vessel parameter 'mass'",
        ),
        (lambda: perturb("paper"), TypeError, r"^vessel: expected a usvcore.Vessel"),
        (
            lambda: random_plant(Vessel.paper(), 0, spread=1.0),
            ConfigurationError,
            r"^spread\['mass'\]: must be in \[0, 1\)",
        ),
        (
            lambda: random_plant(Vessel.paper(), 0, spread={"hull": 0.1}),
            ConfigurationError,
            r"^spread: unknown group 'hull'",
        ),
        (
            lambda: perturb(Vessel.paper(), inertia=-0.99, added_mass=-0.99),
            ConfigurationError,
            r"mass matrix",
        ),
    ],
)
def test_bad_perturbations(call, exc, pattern) -> None:
    with pytest.raises(exc, match=pattern):
        call()


@pytest.mark.parametrize(
    ("seed", "exc", "message"),
    [
        (-1, ConfigurationError, "rng: a seed must be in [0, 2^64), got -1"),
        (2**64, ConfigurationError, "rng: a seed must be in [0, 2^64), got 18446744073709551616"),
        (np.int64(-5), ConfigurationError, "rng: a seed must be in [0, 2^64), got -5"),
        (1.5, TypeError, "rng: expected a numpy.random.Generator or an integer seed, got 1.5"),
        (True, TypeError, "rng: expected a numpy.random.Generator or an integer seed, got True"),
        ("a", TypeError, "rng: expected a numpy.random.Generator or an integer seed, got 'a'"),
        (None, TypeError, "rng: expected a numpy.random.Generator or an integer seed, got None"),
        (
            [1, 2],
            TypeError,
            "rng: expected a numpy.random.Generator or an integer seed, got [1, 2]",
        ),
    ],
)
def test_random_plant_names_a_bad_seed(seed, exc, message) -> None:
    with pytest.raises(exc, match=f"^{re.escape(message)}$"):
        random_plant(Vessel.paper(), seed)


def test_random_plant_takes_every_seed_in_range() -> None:
    v = Vessel.paper()
    for seed in (0, 2**64 - 1, np.uint64(2**64 - 1), np.int32(7)):
        assert random_plant(v, seed) == random_plant(v, np.random.default_rng(int(seed)))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"mass": 1e308},
            "mass: vessel.m = 23.8 scaled by 1e+308 overflows a float; use a perturbation "
            "that keeps it finite",
        ),
        (
            {"damping": 1e308},
            "damping: vessel.y_r = -7.25 scaled by 1e+308 overflows a float; use a "
            "perturbation that keeps it finite",
        ),
        (
            {"parameters": {"iz": 1.1e308}},
            "parameters['iz']: vessel.iz = 1.76 scaled by 1.1e+308 overflows a float; use a "
            "perturbation that keeps it finite",
        ),
        (
            {"mass": 1e200, "parameters": {"m": 1e200}},
            "mass, parameters['m']: vessel.m = 23.8 scaled by inf overflows a float; use a "
            "perturbation that keeps it finite",
        ),
    ],
)
def test_a_perturbation_that_overflows_names_itself(kwargs, message) -> None:
    with pytest.raises(ConfigurationError, match=f"^{re.escape(message)}$"):
        perturb(Vessel.paper(), **kwargs)


def test_perturb_parameters_must_be_a_mapping() -> None:
    message = "parameters: expected a mapping of vessel parameter names to numbers, got list"
    with pytest.raises(TypeError, match=f"^{re.escape(message)}$"):
        perturb(Vessel.paper(), parameters=[("m", 0.1)])  # type: ignore[arg-type]

"""The reading of C(nu) in (5) (issue 17): ``Vessel(coriolis_form="printed")`` or ``"symmetric"``.

Table 1 as printed makes M non-symmetric (m23 = 1.1948, m32 = 1.0948). ``"printed"`` puts m23 in
``a = m22 v + m23 r`` of (5), ``"symmetric"`` (m23 + m32)/2 (Skjetne's CyberShip II model).

- C(nu) of either reading equals the matrix written out here from (5);
- the reading reaches the plant and a controller's model (C3): closed-loop runs equal the
  independent numpy loop (``reference_loop``) with the same reading, for the plant alone, the
  model alone and both;
- the linearisation's slopes equal a finite-difference Jacobian of the core's C(nu) nu;
- the presets and the default keep "printed", bit for bit; the setting round-trips through
  Scenario TOML, result files, ``dataclasses.replace`` and pickle;
- bad values are refused with exact messages, by the Python layer and by the core.
"""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest
import usvcore
from usvcore import _core
from usvcore.linear import coriolis_slopes

try:  # tests/ as a package
    from . import reference_loop as ref
except ImportError:  # tests/ on sys.path
    import reference_loop as ref

PAPER = usvcore.get_vessel("paper")
SYMMETRIC = dataclasses.replace(PAPER, coriolis_form="symmetric")
REF_SYMMETRIC = dataclasses.replace(ref.PAPER_VESSEL, coriolis="symmetric")


def _c_of_5(c23: float, nu) -> np.ndarray:
    """(5) with Table 1's m11 = 25.8, m22 = 33.8 and ``c23`` in the place of m23."""
    u, v, r = nu
    a, b = 33.8 * v + c23 * r, 25.8 * u
    return np.array([[0.0, 0.0, -a], [0.0, 0.0, b], [a, -b, 0.0]])


def test_both_readings_of_5() -> None:
    nu = [1.3, -0.4, 0.25]
    np.testing.assert_allclose(PAPER.coriolis(nu), _c_of_5(1.1948, nu), rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(
        SYMMETRIC.coriolis(nu), _c_of_5(0.5 * (1.1948 + 1.0948), nu), rtol=1e-14, atol=1e-14
    )
    np.testing.assert_allclose(
        SYMMETRIC.coriolis(nu), ref.coriolis(nu, REF_SYMMETRIC), rtol=1e-14, atol=1e-14
    )
    c = SYMMETRIC.coriolis(nu)
    assert np.array_equal(c, -c.T)  # skew-symmetric either way
    # M itself is the same, and CyberShip II's M is symmetric: there the readings agree.
    assert np.array_equal(SYMMETRIC.mass_matrix(), PAPER.mass_matrix())
    cs2 = usvcore.get_vessel("cybership2")
    assert np.array_equal(
        cs2.coriolis(nu), dataclasses.replace(cs2, coriolis_form="symmetric").coriolis(nu)
    )


def test_setting_is_a_str_and_the_presets_keep_printed() -> None:
    for v in (PAPER, usvcore.get_vessel("cybership2"), usvcore.Vessel.paper()):
        assert v.coriolis_form == "printed"
        assert "coriolis_form" not in v.to_dict()
    assert SYMMETRIC.coriolis_form == "symmetric"
    assert SYMMETRIC.to_dict()["coriolis_form"] == "symmetric"
    assert SYMMETRIC != PAPER and SYMMETRIC.replace(coriolis_form="printed") == PAPER
    assert pickle.loads(pickle.dumps(SYMMETRIC)) == SYMMETRIC
    assert pickle.loads(pickle.dumps(SYMMETRIC)).coriolis([0.0, 0.0, 1.0])[2, 0] == pytest.approx(
        1.1448, abs=1e-12
    )
    assert "coriolis_form='symmetric'" in repr(SYMMETRIC)
    assert hash(SYMMETRIC) != hash(PAPER)


@pytest.mark.parametrize(
    ("plant", "model"),
    [("symmetric", "symmetric"), ("symmetric", "printed"), ("printed", "symmetric")],
)
def test_closed_loop_equals_numpy_reference(plant, model) -> None:
    """The reading reaches the plant and C3's nominal model (its C in (17) and (19))."""
    usv = {"printed": PAPER, "symmetric": SYMMETRIC}
    refv = {"printed": ref.PAPER_VESSEL, "symmetric": REF_SYMMETRIC}
    res = usvcore.simulate("SET1", usvcore.DobSmc(model=usv[model]), vessel=usv[plant], t_final=2.0)
    rr = ref.simulate(
        "SET1", ref.ReferenceDobSmc(vessel=refv[model]), vessel=refv[plant], t_final=2.0, dt=1e-3
    )
    np.testing.assert_allclose(res.eta, rr.eta, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.nu, rr.nu, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.tau, rr.tau, rtol=0, atol=1e-7)
    np.testing.assert_allclose(res.disturbance_estimate, rr.disturbance_estimate, rtol=0, atol=1e-8)
    printed = usvcore.simulate("SET1", "dobsmc", t_final=2.0)
    assert np.abs(printed.tau - res.tau).max() > 1e-9  # the reading was really switched


def test_pid_plant_with_the_symmetric_reading() -> None:
    res = usvcore.simulate("SET2", "pid", vessel=SYMMETRIC, t_final=2.0)
    rr = ref.simulate("SET2", ref.ReferencePid(), vessel=REF_SYMMETRIC, t_final=2.0, dt=1e-3)
    np.testing.assert_allclose(res.eta, rr.eta, rtol=0, atol=1e-8)


def test_defaults_bit_for_bit() -> None:
    explicit = PAPER.replace(coriolis_form="printed")
    a = usvcore.simulate("SET1", "dobsmc", t_final=1.0)
    b = usvcore.simulate("SET1", usvcore.DobSmc(model=explicit), vessel=explicit, t_final=1.0)
    assert np.array_equal(a.eta, b.eta) and np.array_equal(a.tau, b.tau)


@pytest.mark.parametrize("vessel", [PAPER, SYMMETRIC])
def test_linearisation_slopes_equal_a_finite_difference_jacobian(vessel) -> None:
    u0, h = 3.0, 1e-6
    jac = np.empty((3, 3))
    for j in range(3):
        dp, dm = np.array([u0, 0.0, 0.0]), np.array([u0, 0.0, 0.0])
        dp[j] += h
        dm[j] -= h
        jac[:, j] = (vessel.coriolis(dp) @ dp - vessel.coriolis(dm) @ dm) / (2 * h)
    got = coriolis_slopes(vessel.mass_matrix(), u0, vessel.coriolis_form)
    np.testing.assert_allclose(got, jac, rtol=0, atol=1e-7)
    # linearize uses the vessel's reading: the yaw row's r slope is c23 u0 of the reading.
    lp, ls = usvcore.linearize(PAPER, u0=u0), usvcore.linearize(SYMMETRIC, u0=u0)
    assert not np.array_equal(lp.A, ls.A)
    assert coriolis_slopes(PAPER.mass_matrix(), u0)[2, 2] == pytest.approx(1.1948 * u0, rel=1e-14)


def test_scenario_toml_and_result_file_round_trip(tmp_path) -> None:
    s = usvcore.Scenario("SET1", usvcore.DobSmc(model=SYMMETRIC), vessel=SYMMETRIC, t_final=1.0)
    text = s.to_toml()
    assert text.count('coriolis_form = "symmetric"') == 2  # the plant and the controller's model
    back = usvcore.Scenario.from_toml(text)
    assert back == s
    assert (
        back.vessel.coriolis_form == "symmetric"
        and back.controller.model.coriolis_form == "symmetric"
    )
    res = s.run()
    assert np.array_equal(back.run().eta, res.eta)
    res.save(tmp_path / "sym.npz")
    loaded = usvcore.load_result(tmp_path / "sym.npz")
    assert loaded.spec == s and loaded.spec.vessel.coriolis_form == "symmetric"
    assert np.array_equal(loaded.tau, res.tau)
    # The presets and a custom printed vessel write what they always did.
    assert 'vessel = "paper"' in usvcore.Scenario("SET1", "pid").to_toml()
    assert (
        "coriolis_form"
        not in usvcore.Scenario("SET1", "pid", vessel=PAPER.replace(m=25.0)).to_toml()
    )


@pytest.mark.parametrize(
    ("value", "shown"), [("skew", "'skew'"), ("Printed", "'Printed'"), (None, "None"), (1, "1")]
)
def test_bad_reading_is_refused(value, shown) -> None:
    msg = f"vessel.coriolis_form: expected 'printed' or 'symmetric', got {shown}"
    with pytest.raises(usvcore.ConfigurationError) as info:
        dataclasses.replace(PAPER, coriolis_form=value)
    assert str(info.value) == msg
    with pytest.raises(usvcore.ConfigurationError) as info:
        usvcore.Vessel(**{**PAPER.to_dict(), "coriolis_form": value})
    assert str(info.value) == msg


def test_core_refuses_a_bad_reading_and_the_toml_loader_names_the_key() -> None:
    with pytest.raises(usvcore.ConfigurationError) as info:
        _core.vessel_matrices({**PAPER.to_dict(), "coriolis_form": "skew"}, [0.0, 0.0, 0.0])
    assert str(info.value) == "vessel.coriolis_form: expected 'printed' or 'symmetric', got 'skew'"
    with pytest.raises(usvcore.ConfigurationError) as info:
        _core.vessel_matrices({**PAPER.to_dict(), "coriolis_form": 2.0}, [0.0, 0.0, 0.0])
    assert str(info.value) == "vessel.coriolis_form: expected 'printed' or 'symmetric', got 2.0"
    text = usvcore.Scenario("SET1", "pid", vessel=SYMMETRIC).to_toml()
    with pytest.raises(usvcore.ConfigurationError) as info:
        usvcore.Scenario.from_toml(text.replace('"symmetric"', '"skew"'))
    assert "vessel.coriolis_form: expected 'printed' or 'symmetric', got 'skew'" in str(info.value)


def test_perturb_keeps_the_reading() -> None:
    p = usvcore.perturb(SYMMETRIC, mass=0.1)
    assert p.coriolis_form == "symmetric" and p.m == pytest.approx(23.8 * 1.1)

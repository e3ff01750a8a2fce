"""usvcore.LawParams, the params of a compiled law by name: offsets, shapes and packing against
hand-computed layouts, the vessel's public matrices, C3 written on it (examples/) against the
built-in dobsmc, and the exact messages of bad input."""

from __future__ import annotations

import math
import pickle
import sys
from pathlib import Path

import numpy as np
import pytest
import usvcore
from usvcore import ConfigurationError, LawParams

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))

numba = pytest.importorskip("numba")

from c3_compiled_law import c3_cfunc, c3_law, c3_params  # noqa: E402

# --- layout and packing ----------------------------------------------------------------------

A = np.arange(1.0, 10.0).reshape(3, 3)  # [[1, 2, 3], [4, 5, 6], [7, 8, 9]]


def test_blocks_are_packed_in_declaration_order_row_major() -> None:
    p = LawParams(M=A, k=[10.0, 11.0, 12.0], delta=0.5, H=[[13.0, 14.0], [15.0, 16.0]])
    assert p.names == ("M", "k", "delta", "H")
    assert p.offsets == {"M": 0, "k": 9, "delta": 12, "H": 13}
    assert p.shapes == {"M": (3, 3), "k": (3,), "delta": (), "H": (2, 2)}
    assert p.layout == (("M", 0, (3, 3)), ("k", 9, (3,)), ("delta", 12, ()), ("H", 13, (2, 2)))
    assert p.size == 17
    assert p.array.tolist() == [*range(1, 13), 0.5, 13.0, 14.0, 15.0, 16.0]
    assert p.array.dtype == np.float64
    # M[1, 2] is at offset("M") + 1 * 3 + 2: row-major
    assert p.array[p.offset("M") + 1 * 3 + 2] == A[1, 2] == 6.0
    assert p.shape("delta") == () and p.shape("H") == (2, 2)
    assert type(p.offset("k")) is int and all(type(n) is int for n in p.shape("H"))
    np.testing.assert_array_equal(p["H"], [[13.0, 14.0], [15.0, 16.0]])
    assert p["delta"].shape == () and float(p["delta"]) == 0.5
    assert list(p) == ["M", "k", "delta", "H"] and "k" in p and "K" not in p
    np.testing.assert_array_equal(np.asarray(p), p.array)


def test_a_mapping_or_pairs_then_keywords_any_name() -> None:
    p = LawParams({"M^-1": A, "k": [1.0, 2.0]}, delta=3)
    assert p.offsets == {"M^-1": 0, "k": 9, "delta": 11}
    q = LawParams([("b", [1, 2]), ("a", 3.0)])
    assert q.layout == (("b", 0, (2,)), ("a", 2, ()))
    assert q.array.tolist() == [1.0, 2.0, 3.0]
    assert LawParams().size == 0 and LawParams().array.shape == (0,)


def test_the_values_are_copied_and_read_only() -> None:
    k = np.array([1.0, 2.0, 3.0])
    p = LawParams(k=k)
    k[0] = 99.0
    assert p.array[0] == 1.0
    with pytest.raises(ValueError, match="read-only"):
        p.array[0] = 5.0
    with pytest.raises(ValueError, match="read-only"):
        p["k"][0] = 5.0
    p.offsets["k"] = 7  # a new dict each time
    assert p.offset("k") == 0


def test_replace_keeps_the_layout() -> None:
    p = LawParams(M=A, k=[1.0, 2.0, 3.0], delta=0.5)
    q = p.replace(k=[4.0, 5.0, 6.0], delta=0.25)
    assert q.layout == p.layout
    assert q.array.tolist() == [*range(1, 10), 4.0, 5.0, 6.0, 0.25]
    assert p.array.tolist() == [*range(1, 10), 1.0, 2.0, 3.0, 0.5]  # unchanged
    assert p.replace({"delta": 0.5}) == p and q != p


def test_with_array_reads_packed_values_in_the_layout() -> None:
    p = LawParams(M=A, k=[1.0, 2.0, 3.0])
    q = p.with_array(np.arange(12.0))
    assert q.layout == p.layout
    np.testing.assert_array_equal(q["M"], np.arange(9.0).reshape(3, 3))
    np.testing.assert_array_equal(q["k"], [9.0, 10.0, 11.0])


def test_repr_and_table() -> None:
    p = LawParams(M=A, k=[1.0, 2.0, 3.0], delta=0.5)
    assert repr(p) == "LawParams(M@0(3,3), k@9(3,), delta@12; 13 floats)"
    assert repr(LawParams(d=1.0)) == "LawParams(d@0; 1 float)"
    assert p.table() == (
        "block  offset  shape   entries\n"
        "M      0       (3, 3)  9\n"
        "k      9       (3,)    3\n"
        "delta  12      scalar  1\n"
        "13 floats"
    )


def test_pickles_with_its_layout() -> None:
    p = LawParams({"M^-1": A}, delta=0.5)
    q = pickle.loads(pickle.dumps(p))
    assert q == p and q.layout == p.layout
    assert not q.array.flags.writeable


# --- bad input: exact messages ---------------------------------------------------------------


def _refused(exc: type[Exception], message: str, fn, *args, **kwargs) -> None:
    with pytest.raises(exc) as info:
        fn(*args, **kwargs)
    assert str(info.value) == message


def test_bad_blocks_are_refused_naming_them() -> None:
    cases = [
        ({"k": [1.0, math.nan, 2.0]}, "LawParams: block 'k' is not finite at index [1]: nan"),
        (
            {"M": [[1.0, 2.0], [3.0, math.inf]]},
            "LawParams: block 'M' is not finite at index [1, 1]: inf",
        ),
        ({"delta": -math.inf}, "LawParams: block 'delta' is not finite: -inf"),
        ({"k": []}, "LawParams: block 'k' is empty (shape (0,))"),
        (
            {"k": [1.0, 2j]},
            "LawParams: block 'k' is not floats: a complex array (dtype complex128), refused, "
            "not converted",
        ),
        (
            {"k": [1.0, True]},
            "LawParams: block 'k' is not floats: entry 1 is of type bool, refused, not converted",
        ),
        (
            {"k": "1.0"},
            "LawParams: block 'k' is not floats: a text array (dtype <U3), refused, not converted",
        ),
        (
            {"k": [[1.0, 2.0], [3.0]]},
            "LawParams: block 'k' is not floats: setting an array element with a sequence. The "
            "requested array has an inhomogeneous shape after 1 dimensions. The detected shape "
            "was (2,) + inhomogeneous part.",
        ),
    ]
    for kwargs, message in cases:
        _refused(ConfigurationError, message, LawParams, **kwargs)


def test_bad_names_are_refused() -> None:
    _refused(
        ConfigurationError, "LawParams: block 'k' is given twice", LawParams, {"k": 1.0}, k=2.0
    )
    _refused(
        ConfigurationError,
        "LawParams: block 'a' is given twice",
        LawParams,
        [("a", 1.0), ("b", 2.0), ("a", 3.0)],
    )
    _refused(ConfigurationError, "LawParams: a block name must not be empty", LawParams, {"": 1.0})
    _refused(TypeError, "LawParams: a block name must be a str, got 3", LawParams, {3: 1.0})
    _refused(
        TypeError,
        "LawParams: expected a mapping of block names to values or (name, value) pairs, got float",
        LawParams,
        1.0,
    )
    _refused(TypeError, "LawParams: expected (name, value) pairs, got 'ab'", LawParams, ["ab"])


def test_unknown_names_and_wrong_shapes_are_refused() -> None:
    p = LawParams(M=A, k=[1.0, 2.0, 3.0])
    unknown = "no block named 'K' (the blocks: M, k)"
    _refused(ConfigurationError, f"LawParams.offset: {unknown}", p.offset, "K")
    _refused(ConfigurationError, f"LawParams.shape: {unknown}", p.shape, "K")
    _refused(ConfigurationError, f"LawParams: {unknown}", p.__getitem__, "K")
    _refused(ConfigurationError, f"LawParams.replace: {unknown}", p.replace, K=[1.0, 2.0, 3.0])
    _refused(
        ConfigurationError,
        "LawParams.offset: no block named 'M' (the blocks: none)",
        LawParams().offset,
        "M",
    )
    _refused(
        ConfigurationError,
        "LawParams.replace: block 'k' has shape (2,), expected (3,) (the layout a law was "
        "compiled against does not change)",
        p.replace,
        k=[1.0, 2.0],
    )
    _refused(
        ConfigurationError,
        "LawParams.replace: block 'M' has shape (9,), expected (3, 3) (the layout a law was "
        "compiled against does not change)",
        p.replace,
        M=A.ravel(),
    )
    _refused(
        ConfigurationError,
        "LawParams.replace: block 'k' is not finite at index [2]: nan",
        p.replace,
        k=[1.0, 2.0, math.nan],
    )
    _refused(
        ConfigurationError, "LawParams.replace: block 'k' is given twice", p.replace, {"k": 1}, k=2
    )
    _refused(
        ConfigurationError,
        "LawParams.with_array: expected 12 floats (shape (12,)), got shape (11,)",
        p.with_array,
        np.zeros(11),
    )
    _refused(
        ConfigurationError,
        "LawParams.with_array: entry 10 (block 'k') is not finite: nan",
        p.with_array,
        [*range(10), math.nan, 0],
    )


# --- the vessel's public matrices ------------------------------------------------------------


@pytest.mark.parametrize("form", ["printed", "symmetric"])
def test_the_vessel_gives_m_inverse_and_the_coefficients_of_c(form: str) -> None:
    v = usvcore.Vessel.paper().replace(coriolis_form=form)
    m = v.mass_matrix()
    np.testing.assert_array_equal(v.inverse_mass_matrix(), np.linalg.inv(m))
    np.testing.assert_allclose(v.inverse_mass_matrix() @ m, np.eye(3), rtol=0, atol=1e-15)
    m11, m22, c23 = v.coriolis_coefficients()
    # Table 1 as printed: m23 = m xg - Y_rdot = 1.1948, m32 = m xg - N_vdot = 1.0948
    assert (m11, m22) == (m[0, 0], m[1, 1]) == (25.8, 33.8)
    assert c23 == (m[1, 2] if form == "printed" else 0.5 * (m[1, 2] + m[2, 1]))
    assert c23 == pytest.approx(1.1948 if form == "printed" else 1.1448, rel=1e-15)
    u, vv, r = nu = np.array([0.7, -0.2, 0.3])
    a, b = m22 * vv + c23 * r, m11 * u
    np.testing.assert_allclose(
        v.coriolis(nu), [[0, 0, -a], [0, 0, b], [a, -b, 0]], rtol=1e-15, atol=0
    )


# --- C3 through the builder (examples/c3_compiled_law.py) against the built-in ---------------


def test_the_example_layout_is_the_hand_counted_one_plus_c() -> None:
    """The 43 floats the example used to pack by hand (p[27] = K, p[33] = Delta, ...), then
    the three coefficients of C(nu)."""
    p = c3_params()
    assert p.layout == (
        ("M", 0, (3, 3)),
        ("M_inv", 9, (3, 3)),
        ("D", 18, (3, 3)),
        ("K", 27, (3,)),
        ("eps", 30, (3,)),
        ("Delta", 33, ()),
        ("H_inv", 34, (3, 3)),
        ("C", 43, (3,)),
    )
    c3 = usvcore.DobSmc()
    mass, _, damping = usvcore._core.vessel_matrices(usvcore.Vessel.paper().to_dict(), [0.0] * 3)
    by_hand = np.concatenate(
        [
            mass.ravel(),
            np.linalg.inv(mass).ravel(),
            damping.ravel(),
            c3.k,
            c3.epsilon,
            [c3.delta],
            np.linalg.inv(c3.h).ravel(),
            [mass[0, 0], mass[1, 1], mass[1, 2]],
        ]
    )
    np.testing.assert_array_equal(p.array, by_hand)
    assert p.array[27] == 10.0 and p.array[33] == 0.1
    law = c3_law()
    assert law.layout == p and law.params is law.layout.array


def _match(mine: usvcore.SimulationResult, ref: usvcore.SimulationResult) -> None:
    """The tolerance of tests/test_laws.py: MIAC to 1e-9 relative, records to 1e-8."""
    assert mine.status == ref.status == "ok"
    for k, v in ref.miac().items():
        assert mine.miac()[k] == pytest.approx(v, rel=1e-9, abs=0)
    for a in ("eta", "nu", "tau", "error", "disturbance_estimate"):
        np.testing.assert_allclose(getattr(mine, a), getattr(ref, a), rtol=0, atol=1e-8)


def test_c3_on_the_builder_matches_the_built_in_with_other_gains_without_compiling() -> None:
    law = c3_law()
    c3 = usvcore.DobSmc(k=[6.0, 8.0, 12.0], epsilon=[80.0, 90.0, 120.0], delta=0.2)
    other = law.with_params(
        law.layout.replace(
            K=c3.k, eps=c3.epsilon, Delta=c3.delta
        )  # the same offsets: no new compilation
    )
    assert other.address == law.address and other.layout.layout == law.layout.layout
    np.testing.assert_array_equal(other.params, c3_params("paper", c3).array)
    _match(usvcore.simulate("SET1", other), usvcore.simulate("SET1", c3))


def test_c3_on_the_builder_matches_the_built_in_in_the_symmetric_reading_of_c() -> None:
    """With the coefficients of C(nu) in params, the law follows the vessel's reading of (5)
    (it used to hold M's m23, right for the printed reading only)."""
    sym = usvcore.Vessel.paper().replace(coriolis_form="symmetric")
    ref = usvcore.simulate("SET2", "dobsmc", vessel=sym, t_final=10.0)
    mine = usvcore.simulate("SET2", c3_law(sym), vessel=sym, t_final=10.0)
    _match(mine, ref)
    printed = usvcore.simulate("SET2", c3_law("paper"), vessel=sym, t_final=10.0)
    assert np.max(np.abs(printed.tau - ref.tau)) > 1e-6  # the reading matters


def test_a_numba_law_reads_its_blocks_at_the_builder_offsets() -> None:
    """A PD law, tau = Kp (eta_d - eta) + Kd (eta_d-dot - R nu)... kept simple: tau =
    Kp * (eta_d - eta) - Kd @ nu with a vector Kp and a full matrix Kd, compiled against the
    offsets, against the same law in Python."""
    p = LawParams(
        Kp=[40.0, 50.0, 60.0], bias=0.25, Kd=[[20.0, 1.0, 0.0], [0.0, 25.0, 2.0], [0.0, 3.0, 30.0]]
    )
    kp, bias, kd, n = p.offset("Kp"), p.offset("bias"), p.offset("Kd"), p.size
    assert (kp, bias, kd, n) == (0, 3, 4, 13)

    def pd(t, eta_, nu_, ref_, z_, p_, tau_, z_dot_, d_hat_):
        eta = numba.carray(eta_, 3)
        nu = numba.carray(nu_, 3)
        ref = numba.carray(ref_, 9)
        q = numba.carray(p_, n)
        tau = numba.carray(tau_, 3)
        for i in range(3):
            acc = q[kp + i] * (ref[i] - eta[i]) + q[bias]
            for j in range(3):
                acc -= q[kd + 3 * i + j] * nu[j]
            tau[i] = acc

    def pd_python(t, eta, nu, ref, z):
        return p["Kp"] * (ref[0] - eta) + p["bias"] - p["Kd"] @ nu

    law = usvcore.CompiledLaw(pd, params=p)
    a = usvcore.simulate("SET1", law, t_final=5.0)
    b = usvcore.simulate("SET1", usvcore.PythonLaw(pd_python), t_final=5.0)
    np.testing.assert_allclose(a.tau, b.tau, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(a.eta, b.eta, rtol=0, atol=1e-10)
    assert a.tau[0].tolist() == pytest.approx(
        (p["Kp"] * (a.eta_d[0] - a.eta[0]) + 0.25 - p["Kd"] @ a.nu[0]).tolist(),
        rel=1e-14,
    )


# --- CompiledLaw with a LawParams ------------------------------------------------------------


def test_with_params_keeps_the_layout_or_says_what_differs() -> None:
    law = c3_law()
    assert law.with_params(law.params * 2.0).layout == law.layout.with_array(law.params * 2.0)
    moved = LawParams(K=[1.0, 2.0, 3.0], M=np.eye(3))
    _refused(
        ConfigurationError,
        "params: law 'c3_compiled' was made with params of another layout: expected block 'M' "
        "at 0 of shape (3, 3), got block 'K' at 0 of shape (3,) (LawParams.replace keeps the "
        "layout)",
        law.with_params,
        moved,
    )
    fewer = LawParams([(n, law.layout[n]) for n in law.layout.names[:-1]])
    _refused(
        ConfigurationError,
        "params: law 'c3_compiled' was made with params of another layout: expected 8 blocks, "
        "got 7 (LawParams.replace keeps the layout)",
        law.with_params,
        fewer,
    )
    _refused(
        ConfigurationError,
        "params: law 'c3_compiled' was made with a LawParams of 46 floats, got 43",
        law.with_params,
        law.params[:43],
    )
    # a law made from a plain array takes any params, as it always did; a LawParams sets it
    plain = usvcore.CompiledLaw(c3_cfunc, n_states=3, params=law.params)
    assert plain.layout is None and plain.with_params([1.0]).layout is None
    assert plain.with_params(law.layout).layout == law.layout


def test_a_law_with_a_layout_pickles_with_it() -> None:
    law = c3_law()
    back = pickle.loads(pickle.dumps(law))
    assert back.layout == law.layout
    np.testing.assert_array_equal(back.params, law.params)

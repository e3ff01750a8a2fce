"""LinearModel.to_statespace against python-control's own computations, and the
Identification table object."""

from __future__ import annotations

import sys

import numpy as np
import pytest
import usvcore
from usvcore.tables import Table

control = pytest.importorskip("control")


@pytest.fixture(scope="module")
def lin() -> usvcore.LinearModel:
    return usvcore.linearize("paper", u0=3.0)


@pytest.mark.parametrize("which", ["paper", "exact", "body"])
def test_statespace_holds_the_model_and_its_poles(lin, which) -> None:
    sys_ = lin.to_statespace(which)
    assert isinstance(sys_, control.StateSpace) and sys_.isctime()
    a, b = {"paper": (lin.A, lin.B), "exact": (lin.A_exact, lin.B_exact)}.get(
        which, (lin.A_nu, lin.B_nu)
    )
    np.testing.assert_array_equal(sys_.A, a)
    np.testing.assert_array_equal(sys_.B, b)
    np.testing.assert_array_equal(sys_.C, np.eye(a.shape[0]))
    np.testing.assert_array_equal(sys_.D, np.zeros(b.shape))
    poles = np.sort_complex(control.poles(sys_))
    np.testing.assert_allclose(poles, np.sort_complex(np.linalg.eigvals(a)), atol=1e-12)
    names = {"body": (["u", "v", "r"], ["X", "Y", "N"])}.get(
        which, (["u", "beta", "psi", "r"], ["T", "delta_r"])
    )
    assert sys_.state_labels == names[0] and sys_.output_labels == names[0]
    assert sys_.input_labels == names[1]


def test_dc_gain_equals_minus_a_inverse_b(lin) -> None:
    # The body-frame model has no integrator: its DC gain is -A^-1 B (C = I, D = 0).
    sys_ = lin.to_statespace("body")
    expect = -np.linalg.solve(lin.A_nu, lin.B_nu)
    np.testing.assert_allclose(control.dcgain(sys_), expect, rtol=1e-12)
    # Surge (9): the steady du per dT is -b_u / a_u (1 / -X_u).
    assert expect[0, 0] == pytest.approx(-lin.b_u / lin.a_u, rel=1e-12)


def test_step_response_is_the_first_order_solution(lin) -> None:
    # (9): du(t) = (b_u / -a_u) (1 - exp(a_u t)) for a unit thrust step.
    t = np.linspace(0.0, 20.0, 201)
    resp = control.step_response(lin.to_statespace("paper")[0, 0], T=t)
    expect = lin.b_u / -lin.a_u * (1.0 - np.exp(lin.a_u * t))
    np.testing.assert_allclose(np.squeeze(resp.outputs), expect, rtol=1e-6, atol=1e-12)


def test_lqr_on_the_surge_model_stabilises(lin) -> None:
    k, _, poles = control.lqr(lin.to_statespace("body"), np.eye(3), np.eye(3))
    assert np.all(np.real(poles) < 0)  # the open-loop sway-yaw pair has a pole near +5 1/s
    np.testing.assert_allclose(
        np.sort_complex(np.linalg.eigvals(lin.A_nu - lin.B_nu @ k)), np.sort_complex(poles)
    )


def test_bad_which_and_missing_control(lin, monkeypatch) -> None:
    with pytest.raises(
        ValueError,
        match=r"^to_statespace: which must be 'paper', 'exact', 'body', 'body_with_heading' or "
        r"'body_with_pose', got 'nu'$",
    ):
        lin.to_statespace("nu")
    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(ImportError, match=r"pip install control$"):
        lin.to_statespace()


@pytest.fixture(scope="module")
def table() -> Table:
    return usvcore.identify("paper", u0=3.0).table()


def test_identification_table_is_an_object_that_prints_and_renders(table) -> None:
    assert isinstance(table, Table)
    assert table.columns == ("quantity", "unit", "identified", "exact", "paper")
    assert len(table) == 13
    q, unit, ident, exact, paper = table[0]  # still a sequence of row tuples
    assert q.startswith("a_u ") and unit == "1/s"
    assert ident == pytest.approx(exact, rel=1e-4)
    text = str(table)
    lines = text.splitlines()
    assert lines[0].startswith("Identified vs linearised at u0 = 3 m/s")
    assert lines[1].split() == list(table.columns)
    assert len(lines) == 3 + 13
    assert f"{ident:.6g}" in lines[3]
    # Columns line up: every row's "unit" starts where the header's does.
    col = lines[1].index("unit")
    assert all(line[col - 2 : col] == "  " for line in lines[3:])
    md = table._repr_markdown_()
    assert md.startswith("**Identified vs linearised")
    rows = [ln for ln in md.splitlines() if ln.startswith("|")]
    assert rows[0] == "| quantity | unit | identified | exact | paper |"
    assert rows[1] == "|---|---|---|---|---|"
    assert len(rows) == 2 + 13 and all(r.count("|") == 6 for r in rows)
    # A missing value shows as n/a, and a "|" in a cell is escaped in markdown.
    small = Table(columns=("name", "value"), rows=(("a|b", None), ("c", 0.5)), digits=3)
    assert str(small).splitlines() == ["name  value", "----  -----", "a|b   n/a", "c     0.5"]
    assert small.to_markdown().splitlines()[2] == "| a\\|b | n/a |"
    assert table.column("unit")[0] == "1/s"
    with pytest.raises(KeyError, match="no column 'units'"):
        table.column("units")


def test_table_to_dataframe_and_checks(table) -> None:
    pd = pytest.importorskip("pandas")
    df = table.to_dataframe()
    assert list(df.columns) == list(table.columns) and len(df) == 13
    assert df["identified"].tolist() == table.column("identified")
    with pytest.raises(ValueError, match=r"^Table: row 0 has 1 values for 2 columns$"):
        Table(columns=("a", "b"), rows=((1,),))
    assert pd is not None

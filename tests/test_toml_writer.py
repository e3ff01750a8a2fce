"""Scenario files written by tomli-w (usvcore._toml): they load back bit for bit, and values
that TOML cannot hold are refused with their key."""

from __future__ import annotations

import math
import struct
import sys

import numpy as np
import pytest
import usvcore
from usvcore import _toml
from usvcore.errors import ConfigurationError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

AWKWARD = [0.1, 1 / 3, math.pi, 1e-300, -0.0, 5e-324, 1.7976931348623157e308, -math.inf]


def _bits(values: list[float]) -> list[bytes]:
    return [struct.pack("<d", v) for v in values]


def test_floats_and_strings_load_back_bit_for_bit() -> None:
    doc = {"x": AWKWARD, "nan": math.nan, "s": 'tab\tquote" back\\ nl\n ctl\x01 é', "n": -(2**63)}
    text = _toml.dumps(doc, header="first line\nsecond")
    assert text.startswith("# first line\n# second\n")
    back = tomllib.loads(text)
    assert _bits(back["x"]) == _bits(AWKWARD) and math.isnan(back["nan"])
    assert back["s"] == doc["s"] and back["n"] == -(2**63)


def test_a_saved_scenario_reloads_and_reruns_identically(tmp_path) -> None:
    t = np.linspace(0.0, 5.0, 41)
    traj = usvcore.ArrayTrajectory.from_arrays(t, np.column_stack([t, np.sin(t) / 3, 0.1 * t]))
    s = usvcore.Scenario(traj, usvcore.DobSmc(k=[9.0, 1 / 3, 11.0]), t_final=2.0, seed=2**64 - 1)
    s.save(tmp_path / "s.toml")
    back = usvcore.Scenario.load(tmp_path / "s.toml")
    assert back == s and back.to_toml() == s.to_toml()
    assert np.array_equal(back.run().eta, s.run().eta)


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ({"a": {"b": "x\ud800"}}, r"^a\.b: a lone surrogate cannot be written to TOML"),
        ({"x": [[1.0, "\udc00"]]}, r"^x\[0\]\[1\]: a lone surrogate"),
        ({"a": [1, 2**70]}, r"^a\[1\]: 1180591620717411303424 does not fit in a TOML integer"),
        ({"a": {"b": object()}}, r"^a\.b: cannot write a object to TOML$"),
        ({"a": [{"c": None}]}, r"^a\[0\]\.c: cannot write a NoneType to TOML$"),
        ({1: 2}, r"^<top>: TOML keys must be str, got 1$"),
    ],
)
def test_unwritable_values_are_refused_with_their_key(doc, message) -> None:
    with pytest.raises(ConfigurationError, match=message):
        _toml.dumps(doc)

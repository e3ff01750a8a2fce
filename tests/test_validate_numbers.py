"""usvcore._validate.real / real_array on numpy scalars of every int and float dtype: accepted
and converted; a long double beyond a float is named as such (never a silent inf, nor numpy's
overflow warning)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from usvcore._validate import real, real_array
from usvcore.errors import ConfigurationError

SCALARS = [
    (np.float16(0.5), 0.5),
    (np.float32(0.1), float(np.float32(0.1))),
    (np.float64(0.1), 0.1),
    (np.longdouble(0.25), 0.25),
    (np.int8(-3), -3.0),
    (np.int64(2**62), float(2**62)),
    (np.uint8(255), 255.0),
    (np.uint64(2**64 - 1), float(2**64 - 1)),
]


@pytest.mark.parametrize(("value", "want"), SCALARS)
def test_numpy_scalars_are_accepted_and_converted(value, want) -> None:
    x = real("p", value)
    assert type(x) is float and x == want
    if want > 0:
        assert real("p", value, positive=True) == want
    arr = real_array("p", value)
    assert arr.dtype == np.float64 and arr.shape == () and float(arr) == want
    np.testing.assert_array_equal(real_array("p", [value, value]), [want, want])


BIG = np.longdouble("1e400")


@pytest.mark.parametrize("value", [BIG, -BIG])
def test_real_names_a_long_double_beyond_a_float(value) -> None:
    message = f"p: must be finite, got {value!r} (over 1.8e308 as a float)"
    with pytest.raises(ConfigurationError, match=f"^{re.escape(message)}$"):
        real("p", value)


@pytest.mark.parametrize(
    "value", [BIG, -BIG, [BIG, 1.0], [[1.0], [BIG]], np.array([1.0, BIG]), [np.array([BIG])]]
)
def test_real_array_names_a_long_double_beyond_a_float(value) -> None:
    message = "p: a value is too large for a float (over 1.8e308)"
    with pytest.raises(ConfigurationError, match=f"^{re.escape(message)}$"):
        real_array("p", value)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (np.float32("nan"), "p: must be finite, got nan"),
        (np.longdouble("inf"), "p: must be finite, got inf"),
        (np.float16("-inf"), "p: must be finite, got -inf"),
    ],
)
def test_non_finite_numpy_scalars_are_still_refused(value, message) -> None:
    with pytest.raises(ConfigurationError, match=f"^{re.escape(message)}$"):
        real("p", value)
    with pytest.raises(ConfigurationError, match=r"^p: all values must be finite, got "):
        real_array("p", value)


@pytest.mark.parametrize("value", [np.bool_(True), True, np.array(1.0), np.complex64(1)])
def test_what_real_does_not_take(value) -> None:
    with pytest.raises(TypeError, match=r"^p: expected a number, got "):
        real("p", value)


@pytest.mark.parametrize(
    ("value", "error", "message"),
    [
        ((None, 1.0), ConfigurationError, "p: all values must be finite, got (None, 1.0)"),
        (
            [None, None, 1.0],
            ConfigurationError,
            "p: all values must be finite, got [None, None, 1.0]",
        ),
        ([[1.0], 2.0], TypeError, "p: expected numbers, got [[1.0], 2.0]"),
        ([[1.0, 2.0], [3.0]], TypeError, "p: expected numbers, got [[1.0, 2.0], [3.0]]"),
    ],
)
def test_none_in_a_sequence_is_not_finite(value: object, error: type, message: str) -> None:
    """None converts to NaN in a float array: the message says a value is not finite (not
    numpy's TypeError from the long-double check looking at the object array)."""
    with pytest.raises(error, match="^" + re.escape(message) + "$"):
        real_array("p", value)

"""Small input checks shared by the Python layer. Messages name the argument and the value."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ConfigurationError


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def resolve(
    spec: Any,
    *,
    param: str,
    kinds: tuple[type, ...],
    lookup: Callable[[str], Any],
    names: Iterable[str],
    noun: str,
    instance: str,
    type_hint: str,
) -> Any:
    """Resolve a ``param`` given as an instance of ``kinds`` or a case-insensitive name.

    Unknown names raise :class:`ConfigurationError` listing ``names``; other types raise
    :class:`TypeError`. ``noun`` ("preset" or "name") and ``instance`` / ``type_hint`` word the
    messages.
    """
    if isinstance(spec, kinds):
        return spec
    if isinstance(spec, str):
        try:
            return lookup(spec.lower())
        except KeyError:
            raise ConfigurationError(
                f"{param}: unknown {noun} {spec!r}; expected one of {sorted(names)} or {instance}"
            ) from None
    raise TypeError(f"{param}: expected {type_hint}, got {type(spec).__name__}")


def refuse_lossy(name: str, value: Any) -> None:
    """Complex and masked arrays would lose their imaginary part or mask in a float array."""
    if isinstance(value, np.ma.MaskedArray):
        raise TypeError(
            f"{name}: expected a plain array of real numbers, got a masked array (its mask "
            "would be dropped); pass value.filled(...) or the unmasked part"
        )
    try:
        lossy = isinstance(value, complex) or np.iscomplexobj(value)
    except ValueError:  # a ragged sequence: not an array of numbers at all
        raise TypeError(f"{name}: expected numbers, got {_describe(value)}") from None
    if lossy:
        raise TypeError(
            f"{name}: expected real numbers, got complex values (the imaginary part would be "
            "dropped)"
        )


def real_array(
    name: str, value: ArrayLike, shape: tuple[int, ...] | None = None
) -> NDArray[np.float64]:
    """`value` as a finite float array (of `shape` if given); raises naming `name`.

    Complex and masked arrays are refused (TypeError), not converted; so are booleans (a bare
    ``True``/``False`` or an array of them would become 1.0/0.0), as :func:`real` refuses them.
    """
    if isinstance(value, (str, bytes, bool, np.bool_)) or value is None:
        raise TypeError(f"{name}: expected numbers, got {_describe(value)}")
    if isinstance(value, np.ndarray) and value.dtype == np.bool_:
        raise TypeError(f"{name}: expected numbers, got a boolean array")
    if isinstance(value, (list, tuple)) and any(isinstance(v, (bool, np.bool_)) for v in value):
        raise TypeError(f"{name}: expected numbers, got {_describe(value)} (a boolean in it)")
    refuse_lossy(name, value)
    try:
        if _long_double(value):  # beyond a float it is an error, not inf (errstate costs 4 us)
            with np.errstate(over="raise"):
                arr = np.array(value, dtype=np.float64)
        else:
            arr = np.array(value, dtype=np.float64)
    except (OverflowError, FloatingPointError, RuntimeWarning):  # (warnings as errors)
        raise ConfigurationError(
            f"{name}: a value is too large for a float (over 1.8e308)"
        ) from None
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected numbers, got {_describe(value)}") from exc
    if shape is not None and arr.shape != shape:
        raise ConfigurationError(f"{name}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raw = np.asarray(value)  # a list of long doubles beyond a float (not None, objects)
        if raw.dtype.kind == "f" and np.all(np.isfinite(raw)):
            raise ConfigurationError(f"{name}: a value is too large for a float (over 1.8e308)")
        raise ConfigurationError(f"{name}: all values must be finite, got {_describe(value)}")
    return arr


def _long_double(value: Any) -> bool:
    """Whether ``value`` is a numpy float (or array of them) wider than float64 (a list of
    them is caught when its conversion overflows)."""
    if isinstance(value, (np.ndarray, np.floating)):
        return value.dtype.kind == "f" and value.dtype.itemsize > 8
    return False


def vec3(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """A length-3 vector; a scalar is broadcast to all three channels."""
    arr = real_array(name, value)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise ConfigurationError(f"{name}: expected a scalar or 3 values, got shape {arr.shape}")
    return arr


def real(name: str, value: Any, *, positive: bool = False) -> float:
    """A finite float (strictly positive if asked): a Python or numpy int or float of any
    dtype (``np.float32``, ``np.int64``, ``np.uint64``, ...), converted; a bool is refused, and
    a value beyond a float (a huge int, a long double over 1.8e308) is named as such."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name}: expected a number, got {_describe(value)}")
    try:
        x = float(value)
    except OverflowError:
        raise ConfigurationError(
            f"{name}: must be finite, got an integer of {len(str(abs(value)))} digits (over "
            "1.8e308)"
        ) from None
    if not math.isfinite(x):  # not np.isfinite: a ufunc on one float costs 20x more
        if isinstance(value, np.floating) and np.isfinite(value):  # a long double beyond
            raise ConfigurationError(
                f"{name}: must be finite, got {value!r} (over 1.8e308 as a float)"
            )
        raise ConfigurationError(f"{name}: must be finite, got {x}")
    if positive and not x > 0:
        raise ConfigurationError(f"{name}: must be > 0, got {x}")
    return x


#: The largest integer a count may take: 64-bit signed, what scenario files can hold.
INT_MAX = 2**63 - 1


def positive_int(name: str, value: Any) -> int:
    """An integer in ``1 ..= 2**63 - 1`` (a 64-bit count that TOML files can hold)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}: expected an integer, got {_describe(value)}")
    if value < 1:
        raise ConfigurationError(f"{name}: must be >= 1, got {value}")
    if value > INT_MAX:
        raise ConfigurationError(f"{name}: must be <= 2**63 - 1, got {value}")
    return int(value)


def frozen(arr: NDArray[np.float64]) -> NDArray[np.float64]:
    """A read-only copy."""
    out = np.array(arr, dtype=np.float64)
    out.setflags(write=False)
    return out


class ArrayFieldsEq:
    """``==`` for frozen dataclasses with array fields (declare them ``eq=False``): equal when
    of the same type and every field is equal, arrays element for element."""

    def __eq__(self, other: object) -> bool:
        import dataclasses

        if type(other) is not type(self):
            return NotImplemented
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
                if not np.array_equal(a, b):
                    return False
            elif a != b:
                return False
        return True

    __hash__ = None  # type: ignore[assignment]

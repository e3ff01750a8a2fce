"""The ``params`` of a compiled law by name: :class:`LawParams` packs named blocks of floats
(scalars, vectors, matrices) into the one float64 array a :class:`usvcore.CompiledLaw` passes
to its C function, and gives each block's offset and shape as plain ints.

A numba ``cfunc`` reads module-level ints as compile-time constants, so a law indexes its
params by the offsets the builder computed instead of counting them by hand::

    P = usvcore.LawParams(M=vessel.mass_matrix(), K=c3.k, Delta=c3.delta)
    M, K, DELTA, N = P.offset("M"), P.offset("K"), P.offset("Delta"), P.size   # 0, 9, 12, 13

    @numba.cfunc(usvcore.LAW_SIGNATURE)
    def law(t, eta_, nu_, ref_, z_, p_, tau_, z_dot_, d_hat_):
        p = numba.carray(p_, N)
        m12 = p[M + 1 * 3 + 2]          # M[1, 2]: matrices are packed row-major
        ...

    c = usvcore.CompiledLaw(law, params=P)
    c.with_params(P.replace(K=[8.0, 8.0, 8.0]))     # other values, the same offsets

Blocks are packed in the order they are declared, each in row-major (C) order; a scalar takes
one entry. The values are checked as a law's ``params`` are: real finite numbers (complex,
boolean and text values are refused, not converted).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ConfigurationError

_KIND_NAMES = {"b": "boolean", "c": "complex", "U": "text", "S": "text", "M": "date/time"}


def _unreal(value: Any) -> str | None:
    """What makes ``value`` not real numbers that numpy would convert with a loss (a complex,
    boolean or text value, a masked array), or ``None``: the check of a Python law's outputs,
    for the law's parameters."""
    if isinstance(value, np.ma.MaskedArray):
        return "a masked array (its mask would be lost)"
    items = value if isinstance(value, list | tuple) else ()
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        return None  # not an array at all: said by the conversion
    if arr.dtype.kind == "O":
        items = arr.ravel().tolist()
    elif arr.dtype.kind not in "fiu":
        kind = _KIND_NAMES.get(arr.dtype.kind, "non-numeric")
        return f"a {kind} array (dtype {arr.dtype}), refused, not converted"
    for i, x in enumerate(items):
        if isinstance(x, bool | np.bool_ | complex | np.complexfloating | str | bytes):
            return f"entry {i} is of type {type(x).__name__}, refused, not converted"
    return None


def _pairs(blocks: Any, named: Mapping[str, Any], what: str) -> list[tuple[str, Any]]:
    """The (name, value) pairs of a mapping or an iterable of pairs, then of ``named``; a
    name given twice is refused."""
    if isinstance(blocks, Mapping):
        items = list(blocks.items())
    elif isinstance(blocks, str | bytes) or not isinstance(blocks, Iterable):
        raise TypeError(
            f"{what}: expected a mapping of block names to values or (name, value) pairs, "
            f"got {type(blocks).__name__}"
        )
    else:
        items = []
        for item in blocks:
            if not isinstance(item, tuple) or len(item) != 2:
                raise TypeError(f"{what}: expected (name, value) pairs, got {item!r}")
            items.append(item)
    items.extend(named.items())
    seen: set[str] = set()
    for name, _ in items:
        if not isinstance(name, str):
            raise TypeError(f"{what}: a block name must be a str, got {name!r}")
        if not name:
            raise ConfigurationError(f"{what}: a block name must not be empty")
        if name in seen:
            raise ConfigurationError(f"{what}: block {name!r} is given twice")
        seen.add(name)
    return items


def real_floats(value: Any, prefix: str) -> NDArray[np.float64]:
    """``value`` as a new float64 array, or a ConfigurationError ``"<prefix> not floats: ..."``
    when it is not real numbers (the one conversion of a law's params and of a block)."""
    unreal = _unreal(value)
    if unreal is not None:
        raise ConfigurationError(f"{prefix} not floats: {unreal}")
    try:
        return np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ConfigurationError(f"{prefix} not floats: {exc}") from None


def _block(name: str, value: Any, what: str, empty: bool = False) -> NDArray[np.float64]:
    """One block's values as a read-only float64 array of its own shape (refused if empty,
    unless ``empty``)."""
    arr = real_floats(value, f"{what}: block {name!r} is")
    if arr.size == 0 and not empty:
        raise ConfigurationError(f"{what}: block {name!r} is empty (shape {arr.shape})")
    if not np.all(np.isfinite(arr)):
        at = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0]) if arr.ndim else ()
        where = f" at index {list(at)}" if at else ""
        raise ConfigurationError(f"{what}: block {name!r} is not finite{where}: {float(arr[at])!r}")
    arr.setflags(write=False)
    return arr


def _floats(n: int) -> str:
    return "1 float" if n == 1 else f"{n} floats"


class LawParams:
    """Named blocks of floats packed into the ``params`` of a :class:`usvcore.CompiledLaw`.

    Parameters
    ----------
    blocks : mapping of str to array_like, or iterable of (str, array_like), optional
        Blocks in the order they are packed (positional only: any name may be a keyword).
    **named : array_like
        More blocks, packed after those of ``blocks``: a scalar (one entry), a vector, a
        matrix (row-major) or any array (C order), of real finite numbers, not empty.

    Attributes
    ----------
    names : tuple of str
        The block names, in packing order.
    array : ndarray of float64, read-only
        The packed values (what the law's ``params`` pointer points to).
    size : int
        Number of packed floats (the ``n`` of ``numba.carray(params, n)``).

    Raises
    ------
    TypeError
        If a name is not a str, or ``blocks`` is neither a mapping nor (name, value) pairs.
    ConfigurationError
        If a name is empty or given twice, or a value is empty, not real numbers or not
        finite (the message names the block, and the index of the first non-finite entry).

    Examples
    --------
    >>> p = LawParams(M=[[1.0, 2.0], [3.0, 4.0]], k=[5.0, 6.0], delta=0.1)
    >>> p.offsets
    {'M': 0, 'k': 4, 'delta': 6}
    >>> p.shapes
    {'M': (2, 2), 'k': (2,), 'delta': ()}
    >>> p.array.tolist()
    [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.1]
    """

    names: tuple[str, ...]
    array: NDArray[np.float64]
    size: int

    def __init__(
        self,
        blocks: Mapping[str, ArrayLike] | Iterable[tuple[str, ArrayLike]] = (),
        /,
        **named: ArrayLike,
    ) -> None:
        what = "LawParams"
        items = _pairs(blocks, named, what)
        values = {name: _block(name, value, what) for name, value in items}
        self._set(values)

    def _set(self, values: dict[str, NDArray[np.float64]]) -> None:
        self._values = values
        self.names = tuple(values)
        self._offsets: dict[str, int] = {}
        at = 0
        for name, arr in values.items():
            self._offsets[name] = at
            at += int(arr.size)
        self.size = at
        packed = (
            np.concatenate([arr.ravel() for arr in values.values()])
            if values
            else np.zeros(0, dtype=np.float64)
        )
        packed.setflags(write=False)
        self.array = packed

    @property
    def offsets(self) -> dict[str, int]:
        """Each block's first index in :attr:`array` (a new dict, in packing order)."""
        return dict(self._offsets)

    @property
    def shapes(self) -> dict[str, tuple[int, ...]]:
        """Each block's shape (``()`` for a scalar; a new dict, in packing order)."""
        return {name: arr.shape for name, arr in self._values.items()}

    @property
    def layout(self) -> tuple[tuple[str, int, tuple[int, ...]], ...]:
        """``(name, offset, shape)`` of every block: what a law compiled against these
        offsets relies on (two params with the same layout serve the same compiled law)."""
        return tuple((name, self._offsets[name], arr.shape) for name, arr in self._values.items())

    def _known(self, name: Any, what: str) -> str:
        if not isinstance(name, str):
            raise TypeError(f"{what}: a block name must be a str, got {name!r}")
        if name not in self._values:
            known = ", ".join(self.names) if self.names else "none"
            raise ConfigurationError(f"{what}: no block named {name!r} (the blocks: {known})")
        return name

    def offset(self, name: str) -> int:
        """The first index of block ``name`` in :attr:`array`.

        Parameters
        ----------
        name : str
            A block name.

        Returns
        -------
        int
            A plain int, which a numba law reads as a compile-time constant when it is a
            module-level (global) name.

        Raises
        ------
        ConfigurationError
            If there is no block ``name`` (the message lists the blocks).
        """
        return self._offsets[self._known(name, "LawParams.offset")]

    def shape(self, name: str) -> tuple[int, ...]:
        """The shape of block ``name``.

        Parameters
        ----------
        name : str
            A block name.

        Returns
        -------
        tuple of int
            ``()`` for a scalar, ``(n,)`` for a vector, ``(rows, columns)`` for a matrix.

        Raises
        ------
        ConfigurationError
            If there is no block ``name`` (the message lists the blocks).
        """
        return self._values[self._known(name, "LawParams.shape")].shape

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        """The values of block ``name`` in its shape (read-only)."""
        return self._values[self._known(name, "LawParams")]

    def __contains__(self, name: object) -> bool:
        return name in self._values

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def replace(
        self,
        changes: Mapping[str, ArrayLike] | Iterable[tuple[str, ArrayLike]] = (),
        /,
        **named: ArrayLike,
    ) -> LawParams:
        """A copy with new values for some blocks, in the same layout (names, offsets and
        shapes): the params of the same compiled law with, e.g., other gains.

        Parameters
        ----------
        changes : mapping or iterable of (str, array_like), optional
            New values by block name (positional only).
        **named : array_like
            More new values by block name.

        Returns
        -------
        LawParams
            The new params; :attr:`layout` is this one's.

        Raises
        ------
        ConfigurationError
            If a name is not a block (the message lists the blocks), is given twice, or a
            value does not have its block's shape or is not real finite numbers.
        """
        what = "LawParams.replace"
        values = dict(self._values)
        for name, value in _pairs(changes, named, what):
            old = values[self._known(name, what)]
            new = _block(name, value, what)
            if new.shape != old.shape:
                raise ConfigurationError(
                    f"{what}: block {name!r} has shape {new.shape}, expected {old.shape} "
                    "(the layout a law was compiled against does not change)"
                )
            values[name] = new
        out = object.__new__(LawParams)
        out._set(values)
        return out

    def with_array(self, array: ArrayLike) -> LawParams:
        """The params of this layout holding other packed values.

        Parameters
        ----------
        array : array_like, shape (size,)
            Packed values, e.g. a row of a sweep over packed params.

        Returns
        -------
        LawParams
            The blocks of :attr:`layout`, read from ``array``.

        Raises
        ------
        ConfigurationError
            If ``array`` is not :attr:`size` real finite floats.
        """
        what = "LawParams.with_array"
        flat = real_floats(array, f"{what}:")
        if flat.shape != (self.size,):
            raise ConfigurationError(
                f"{what}: expected {self.size} floats (shape ({self.size},)), got shape "
                f"{flat.shape}"
            )
        bad = np.flatnonzero(~np.isfinite(flat))
        if bad.size:
            i = int(bad[0])
            name = next(n for n, at, _ in reversed(self.layout) if at <= i)
            raise ConfigurationError(
                f"{what}: entry {i} (block {name!r}) is not finite: {float(flat[i])!r}"
            )
        values = {
            name: flat[at : at + arr.size].reshape(arr.shape)
            for (name, at, _), arr in zip(self.layout, self._values.values(), strict=True)
        }
        for arr in values.values():
            arr.setflags(write=False)
        out = object.__new__(LawParams)
        out._set(values)
        return out

    def __array__(self, dtype: Any = None, copy: bool | None = None) -> NDArray[Any]:
        if copy is False and dtype not in (None, np.float64):
            raise ValueError("LawParams: a copy is needed to change the dtype")
        arr = self.array if dtype is None else self.array.astype(dtype)
        return arr.copy() if copy else arr

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, LawParams):
            return NotImplemented
        return self.layout == other.layout and bool(np.array_equal(self.array, other.array))

    __hash__ = None  # type: ignore[assignment]

    def __reduce__(self) -> Any:
        return (LawParams, ([(name, np.array(arr)) for name, arr in self._values.items()],))

    def table(self) -> str:
        """The layout as aligned text.

        Returns
        -------
        str
            One line per block (its name, offset, shape and number of entries), then the
            number of floats.
        """
        rows = [("block", "offset", "shape", "entries")]
        for name, at, shape in self.layout:
            rows.append(
                (name, str(at), "scalar" if not shape else str(shape), str(int(np.prod(shape))))
            )
        widths = [max(len(r[i]) for r in rows) for i in range(4)]
        lines = [
            "  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)).rstrip()
            for r in rows
        ]
        lines.append(_floats(self.size))
        return "\n".join(lines)

    def __repr__(self) -> str:
        blocks = ", ".join(
            f"{name}@{at}" + ("" if not shape else str(shape).replace(" ", ""))
            for name, at, shape in self.layout
        )
        return f"LawParams({blocks}; {_floats(self.size)})"


__all__ = ["LawParams"]

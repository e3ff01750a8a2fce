"""Writing scenario files: TOML by tomli-w (reading is :mod:`tomllib`'s job).

tomli-w replaced a hand-written writer here. Measured against it on four scenario documents
(``benches/toml_writer.py``; BENCHMARKS.md, "TOML writer"), the two take the same time within
the noise of the machine (0.83x to 1.19x, key check included; tomli-w alone 0.7x to 0.8x),
and every file loads back bit for bit equal to what was written (floats as shortest round-trip
``repr``, ``inf``/``nan`` as TOML spells them). So the maintained library, which follows the
TOML spec's escaping, is kept. It writes each array one element per line, so files are longer
(the 200-sample ArrayTrajectory's 1.5x). Kept here: the check that names the key of a value
TOML cannot hold (a 64-bit overflow, a lone surrogate, another type), which tomli-w would
report without the key or, for a surrogate, not at all (writing the file would then fail).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from .errors import ConfigurationError


def _where(path: tuple[str | int, ...]) -> str:
    """``a.b[2].c`` from ``("a", "b", 2, "c")`` (only built for an error message)."""
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out or "<top>"


def _check_string(text: str, path: tuple[str | int, ...]) -> None:
    if text.isascii():
        return
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise ConfigurationError(
            f"{_where(path)}: a lone surrogate cannot be written to TOML, got {text!r}"
        ) from None


def _check(value: Any, path: tuple[str | int, ...] = ()) -> None:
    """Raise ConfigurationError naming the key of anything in ``value`` that the scenario
    format does not write: str, bool, int (64-bit), float, arrays and tables of those."""
    kind = type(value)  # exact types first: the abstract-class checks are slower
    if kind is float or kind is bool:
        return
    if kind is int or (isinstance(value, int) and not isinstance(value, bool)):
        if not -(2**63) <= value < 2**63:
            raise ConfigurationError(
                f"{_where(path)}: {value} does not fit in a TOML integer (64 bits)"
            )
        return
    if isinstance(value, (bool, float)):
        return
    if isinstance(value, str):
        _check_string(value, path)
        return
    if kind is dict or isinstance(value, Mapping):
        for k, v in value.items():
            if not isinstance(k, str):
                raise ConfigurationError(f"{_where(path)}: TOML keys must be str, got {k!r}")
            _check_string(k, path)
            _check(v, (*path, k))
        return
    if kind is list or kind is tuple or isinstance(value, Sequence):
        if all(type(v) is float for v in value):  # the common case, checked at C speed
            return
        for i, v in enumerate(value):
            _check(v, (*path, i))
        return
    raise ConfigurationError(f"{_where(path)}: cannot write a {kind.__name__} to TOML")


def dumps(doc: Mapping[str, Any], header: str = "") -> str:
    """``doc`` as TOML text, preceded by ``header`` as comment lines.

    Parameters
    ----------
    doc : mapping
        Tables (mappings with str keys) of str, bool, int (64-bit), float and arrays of those.
    header : str
        Written first, each line as a ``#`` comment.

    Returns
    -------
    str

    Raises
    ------
    ConfigurationError
        A value that cannot be written; the message names its key.
    """
    import tomli_w  # on first use: `import usvcore` does not need it

    _check(doc)
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    text = tomli_w.dumps(doc)
    return "\n".join(lines) + ("\n" if lines else "") + text

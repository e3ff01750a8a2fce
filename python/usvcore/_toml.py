"""Writing scenario files: TOML by tomli-w (reading is :mod:`tomllib`'s job).

tomli-w replaced a hand-written writer here. Measured on four scenario documents (preset, all
stages, a 200-sample ArrayTrajectory, segments; BENCHMARKS.md, "TOML writer"): it writes them
in 0.69x to 0.91x the time, and every file loads back bit for bit equal to what was written
(floats as shortest round-trip ``repr``, ``inf``/``nan`` as TOML spells them). It writes each
array one element per line, so files are longer (the ArrayTrajectory one 1.5x), which reads
no worse. Kept here: the check that names the key of a value TOML cannot hold (a 64-bit
overflow, a lone surrogate, another type), which tomli-w would report without the key or, for
a surrogate, not at all (the file would then fail to encode as UTF-8 on writing).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from .errors import ConfigurationError


def _check_string(text: str, where: str) -> None:
    if any(0xD800 <= ord(ch) <= 0xDFFF for ch in text):
        raise ConfigurationError(
            f"{where}: a lone surrogate cannot be written to TOML, got {text!r}"
        )


def _check(value: Any, where: str) -> None:
    """Raise ConfigurationError naming ``where`` if ``value`` holds anything the scenario
    format does not write: str, bool, int (64-bit), float, arrays and tables of those."""
    if isinstance(value, (bool, float)):
        return
    if isinstance(value, int):
        if not -(2**63) <= value < 2**63:
            raise ConfigurationError(f"{where}: {value} does not fit in a TOML integer (64 bits)")
        return
    if isinstance(value, str):
        _check_string(value, where)
        return
    if isinstance(value, Mapping):
        for k, v in value.items():
            if not isinstance(k, str):
                raise ConfigurationError(f"{where}: TOML keys must be str, got {k!r}")
            _check_string(k, where)
            _check(v, f"{where}.{k}" if where != "<top>" else k)
        return
    if isinstance(value, Sequence):
        if all(type(v) is float for v in value):  # the common case, checked at C speed
            return
        for i, v in enumerate(value):
            _check(v, f"{where}[{i}]")
        return
    raise ConfigurationError(f"{where}: cannot write a {type(value).__name__} to TOML")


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

    _check(doc, "<top>")
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    text = tomli_w.dumps(doc)
    return "\n".join(lines) + ("\n" if lines else "") + text

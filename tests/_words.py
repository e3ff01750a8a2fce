"""What a text written for a user of the library must not contain: development history,
markup a reader does not see rendered, and paths into the source tree or private modules."""

from __future__ import annotations

import re

DEVELOPMENT_WORDS = re.compile(
    r"\bissues?\b|\bsessions?\b|\bas before\b|\bpreviously\b|\bno longer\b|\bWIP\b|\bTODO\b"
    r"|``|:(?:class|func|meth|mod|data|attr|exc):"
    r"|rust/|python/usvcore|usvcore\._|\bwe did not\b",
    re.IGNORECASE,
)


def development_words(text: str) -> list[str]:
    """The offending words of ``text``, each with a little context (empty when clean)."""
    return [text[max(m.start() - 30, 0) : m.end() + 30] for m in DEVELOPMENT_WORDS.finditer(text)]

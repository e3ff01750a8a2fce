"""Griffe extension for the docs build: the package's numpydoc docstrings as the site shows them.

- Sphinx roles (``:class:`Vessel```, ``:meth:`~Waves.loads```, ``:data:`GROUPS```), which the
  docstrings use for ``help()`` and IDEs, are shown as code (``Vessel``) instead of as raw text.
- ``Attributes`` entries that name several attributes (``a, b : (3,) ...``), as numpydoc allows,
  become one entry per name, and unindented prose after an Attributes list (which griffe's
  numpy parser reads as more entries) becomes a text section. Without it the API pages show
  ``a, b`` as one unresolvable name, and an entry whose name comes out empty stops the build.
- A function that takes ``**kwargs`` may document the keywords it accepts by name
  (``simulate(trajectory, controller, **options)`` documents the fields of ``RunSpec``, its
  real signature at run time, ``simulate.__signature__``, which griffe's static reading does not
  see): griffe's "does not appear in the function signature" warning is off for those only.
  tests/test_docstrings.py checks every documented parameter against the run-time signature.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|data|attr|mod|exc|obj|const):`~?\.?([^`]+)`")


class NumpydocForMkdocs(griffe.Extension):
    """Rewrite every object's docstring once the tree is loaded."""

    def on_object(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        doc = obj.docstring
        if doc is None or doc.parser is None:
            return
        doc.value = _ROLE.sub(r"`\1`", doc.value)
        if isinstance(obj, griffe.Function) and any(
            p.kind is griffe.ParameterKind.var_keyword for p in obj.parameters
        ):
            doc.parser_options = {**doc.parser_options, "warn_unknown_params": False}
        sections: list[griffe.DocstringSection] = []
        changed = False
        for section in doc.parsed:
            if not isinstance(section, griffe.DocstringSectionAttributes):
                sections.append(section)
                continue
            items: list[griffe.DocstringAttribute] = []
            prose: list[str] = []
            for item in section.value:
                names = [n.strip() for n in item.name.split(",")]
                if names and all(n.isidentifier() for n in names):
                    changed |= len(names) > 1
                    for n in names:
                        items.append(
                            griffe.DocstringAttribute(
                                n, description=item.description, annotation=item.annotation
                            )
                        )
                else:
                    changed = True
                    head = item.name + (f" : {item.annotation}" if item.annotation else "")
                    prose.append(" ".join(p for p in (head, item.description) if p))
            sections.append(griffe.DocstringSectionAttributes(items, title=section.title))
            if prose:
                sections.append(griffe.DocstringSectionText("\n".join(prose)))
        if changed:
            doc.__dict__["parsed"] = sections  # the cached value of Docstring.parsed

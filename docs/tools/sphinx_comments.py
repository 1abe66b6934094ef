"""griffe extension: an attribute's ``#:`` comment (Sphinx's autodoc convention, which the package
uses for its constants) is its docstring, so the API reference renders the constant and a
cross-reference to it resolves.

::

    #: Smaller batches go as single runs.
    MIN_BATCH = 8

mkdocs.yml loads it for mkdocstrings; ``convert_xrefs.py`` loads it to know what the site renders.
"""

from __future__ import annotations

import griffe


def comment_above(lines: list[str], lineno: int) -> str | None:
    """The ``#:`` lines right above 1-based line ``lineno`` (or trailing it), joined; None without."""
    found = []
    i = lineno - 2
    while i >= 0 and lines[i].lstrip().startswith("#:"):
        found.append(lines[i].lstrip()[2:].strip())
        i -= 1
    if not found and "#: " in lines[lineno - 1]:
        found.append(lines[lineno - 1].split("#: ", 1)[1].strip())
    return "\n".join(reversed(found)) or None


class SphinxComments(griffe.Extension):
    """Sets the docstring of each attribute that has none from its ``#:`` comment."""

    def on_attribute_instance(self, *, node, attr: griffe.Attribute, agent, **kwargs) -> None:
        if attr.docstring is not None or attr.lineno is None or attr.filepath is None:
            return
        try:
            lines = attr.lines_collection[attr.filepath]
        except KeyError:
            return
        text = comment_above(lines, attr.lineno)
        if text:
            attr.docstring = griffe.Docstring(text, lineno=attr.lineno, parent=attr)

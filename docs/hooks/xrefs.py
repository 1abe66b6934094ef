"""MkDocs hook: every cross-reference in the site resolves, or the build fails.

autorefs warns on a ``[text][identifier]`` whose identifier the API reference does not render
(``strict: true`` makes that a failure); this hook counts those warnings and adds one warning
per Sphinx-style role (``:func:`name` ``) left in a rendered page, which mkdocstrings would show
as raw text. ``python docs/tools/convert_xrefs.py`` rewrites such roles.
"""

from __future__ import annotations

import logging
import re

log = logging.getLogger("mkdocs.hooks.xrefs")
#: A Sphinx role as it reaches the HTML: ``:func:`` followed by a code span.
SPHINX_ROLE = re.compile(r":(?:py:)?(?:func|class|mod|meth|data|attr|exc|obj|const):(?:<code>|`)([^<`]*)")


class _Counter(logging.Handler):
    """Counts autorefs' unresolved-reference warnings."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.count = 0

    def emit(self, record):
        if "cross-reference" in record.getMessage() or "Could not find" in record.getMessage():
            self.count += 1


_state = {"roles": 0, "counter": _Counter()}


def on_config(config):
    _state["roles"] = 0
    _state["counter"].count = 0
    autorefs = logging.getLogger("mkdocs.plugins.mkdocs_autorefs")
    if _state["counter"] not in autorefs.handlers:
        autorefs.addHandler(_state["counter"])
    return config


def on_page_content(html, page, **kwargs):
    for match in SPHINX_ROLE.finditer(html):
        _state["roles"] += 1
        log.warning(f"{page.file.src_uri}: Sphinx cross-reference '{match.group(0)}' rendered as text "
                    f"(run docs/tools/convert_xrefs.py)")
    return html


def on_post_build(config):
    unresolved = _state["counter"].count + _state["roles"]
    if unresolved:
        log.warning(f"{unresolved} unresolved cross-references ({_state['roles']} Sphinx roles, "
                    f"{_state['counter'].count} autorefs targets)")
    else:
        log.info("every cross-reference resolved (0 unresolved)")

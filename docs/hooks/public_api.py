"""MkDocs hook: a page line ``<!-- PUBLIC API -->`` becomes the table of what ``import inertial_dr``
exports (its ``__all__``), read at build time: each name links to its full entry in the API
reference, with its kind and the first sentence of its docstring, grouped by the package that
defines it. A name added to or removed from ``__all__`` changes the page with it.
"""

from __future__ import annotations

import importlib
import inspect
import re

MARKER = re.compile(r"^<!-- PUBLIC API -->$", re.M)
#: Section titles by defining subpackage, in the order a user meets them.
GROUPS = {
    "sim": "Scenarios and runs",
    "robots": "Robots",
    "bases": "Bases and disturbances",
    "control": "Laws and servo gains",
    "kinematics": "Kinematics and dynamics",
    "inverses": "Inverses (J⁻¹, J†, J‡)",
    "core": "Errors and warnings",
}


def _kind(obj) -> str:
    if inspect.isclass(obj):
        if issubclass(obj, Warning):
            return "warning"
        return "exception" if issubclass(obj, BaseException) else "class"
    return "function" if callable(obj) else "data"


def _summary(obj) -> str:
    doc = inspect.getdoc(obj) or ""
    first = doc.split("\n\n", 1)[0].replace("\n", " ").strip()
    return first.replace("|", "\\|")


def public_api_markdown(package_name: str = "inertial_dr") -> str:
    """The page body: one table per defining subpackage."""
    package = importlib.import_module(package_name)
    groups: dict[str, list[str]] = {}
    for name in package.__all__:
        obj = getattr(package, name)
        path = f"{obj.__module__}.{obj.__qualname__}"
        group = obj.__module__.split(".")[1]
        row = f"| [`idr.{name}`][{path}] | {_kind(obj)} | {_summary(obj)} |"
        groups.setdefault(group, []).append(row)
    order = list(GROUPS) + sorted(set(groups) - set(GROUPS))
    lines = []
    for group in order:
        if group in groups:
            lines += [f"## {GROUPS.get(group, group)}", "", "| name | kind | what it is |", "|---|---|---|",
                      *groups[group], ""]
    return "\n".join(lines)


def on_page_markdown(markdown, page, **kwargs):
    return MARKER.sub(lambda m: public_api_markdown(), markdown) if MARKER.search(markdown) else markdown

"""Rewrite Sphinx-style cross-references in the package's docstrings to mkdocstrings' form.

``:func:`load_robot` `` becomes ``[`load_robot`][inertial_dr.robots.loading.load_robot]``: the
name is resolved the way Sphinx resolves it (the enclosing class, the module and what it
imports, its parent packages, then a unique match anywhere in the package) to the full path of
the object where it is defined, which is where the API reference renders it. A leading ``~``
keeps only the last component as the text (Sphinx's rule); ``.name`` is relative to the module's
package. A name that is not the package's (``numpy.ndarray``) or that the site does not render
(a private object) becomes a plain code span.

Re-runnable: a file without Sphinx roles is left alone, so run it after any merge that adds
docstrings::

    python docs/tools/convert_xrefs.py            # rewrite src/inertial_dr in place
    python docs/tools/convert_xrefs.py --check    # rewrite nothing; exit 1 if a role is left

Needs griffe (the docs extra), which reads the package statically (nothing is imported).
"""

from __future__ import annotations

import argparse
import ast
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import griffe

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sphinx_comments import SphinxComments  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "src"
PACKAGE = "inertial_dr"

#: ``:role:`target` `` with an optional ``py:`` domain and ``~``; ``title <target>`` too.
ROLE = re.compile(r":(?:py:)?(func|class|mod|meth|data|attr|exc|obj|const):`(~?)([^`<]+?)(?:\s*<([^>]+)>)?`")


@dataclass(frozen=True)
class Scope:
    """Where a role is written: its module's dotted path and the enclosing classes' names."""

    module: str
    is_package: bool
    classes: tuple[str, ...]


class Resolver:
    """Full, canonical paths of the package's objects from the names docstrings use."""

    def __init__(self, package: griffe.Module):
        self.package = package
        self.by_last: dict[str, set[str]] = {}
        self._index(package)

    def _index(self, obj) -> None:
        for member in obj.members.values():
            if member.is_alias:
                continue
            self.by_last.setdefault(member.name, set()).add(member.path)
            if member.is_module or member.is_class:
                self._index(member)

    def lookup(self, path: str):
        """The object at a dotted path (imports followed), or None (not found, or not ours)."""
        parts = path.split(".")
        if parts[0] != self.package.name:
            return None
        obj = self.package
        for part in parts[1:]:
            try:
                obj = obj.members[part]
                if obj.is_alias:
                    obj = obj.final_target
            except (KeyError, griffe.AliasResolutionError, griffe.CyclicAliasError):
                return None
            if not obj.path.startswith(self.package.name + "."):
                return None
        return obj

    def resolve(self, name: str, scope: Scope) -> str | None:
        """The canonical path ``name`` refers to from ``scope``, or None."""
        if name.startswith("."):
            level = len(name) - len(name.lstrip("."))
            base = scope.module.split(".")
            base = base if scope.is_package else base[:-1]
            base = base[: len(base) - (level - 1)]
            candidates = [".".join(base + [name.lstrip(".")])]
        else:
            module = scope.module.split(".")
            classes = [".".join([scope.module, *scope.classes[:i]]) for i in range(len(scope.classes), 0, -1)]
            packages = [".".join(module[:i]) for i in range(len(module), 0, -1)]
            candidates = [name] + [f"{c}.{name}" for c in classes + packages]
        for path in candidates:
            obj = self.lookup(path)
            if obj is not None:
                return obj.path
        *owner, last = name.lstrip(".").split(".")
        matches = {p for p in self.by_last.get(last, ()) if p.endswith("." + name.lstrip("."))}
        return matches.pop() if len(matches) == 1 else None

    def rendered(self, path: str) -> bool:
        """Whether the API reference renders the object: mkdocs.yml filters out ``_`` names, and
        mkdocstrings shows no object without a docstring (a module always has its page)."""
        obj = self.lookup(path)
        if obj is None or any(part.startswith("_") for part in path.split(".")[1:]):
            return False
        return obj.is_module or obj.docstring is not None


def scopes(source: str, module: str, is_package: bool) -> list[tuple[int, int, Scope]]:
    """(first line, last line, scope) of each class body, innermost last."""
    found = []

    def walk(node, classes):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef):
                inner = classes + (child.name,)
                found.append((child.lineno, child.end_lineno, Scope(module, is_package, inner)))
                walk(child, inner)
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                walk(child, classes)

    walk(ast.parse(source), ())
    return found


def convert_text(source: str, module: str, is_package: bool, resolver: Resolver, problems: list[str],
                 label: str = "") -> tuple[str, int]:
    """``source`` (the text of module ``module``) with its roles rewritten, and how many there were;
    each role that becomes plain text adds a line to ``problems``."""
    if not ROLE.search(source):
        return source, 0
    classes = scopes(source, module, is_package)
    line_starts = [0] + [m.end() for m in re.finditer("\n", source)]
    count = 0

    def replace(match: re.Match) -> str:
        nonlocal count
        role, tilde, text, target = match.groups()
        name = (target or text).strip()
        line = sum(1 for s in line_starts if s <= match.start())
        scope = Scope(module, is_package, ())
        for first, last, candidate in classes:
            if first <= line <= last:
                scope = candidate
        shown = text.strip() if target else name.lstrip(".")
        if tilde:
            shown = shown.rsplit(".", 1)[-1]
        count += 1
        full = resolver.resolve(name, scope)
        if full is None or not resolver.rendered(full):
            why = f"not rendered: {full}" if full else "not the package's, or not found"
            problems.append(f"{label}:{line}: :{role}:`{name}` -> plain text ({why})")
            return f"`{shown}`"
        return f"[`{shown}`][{full}]"

    return ROLE.sub(replace, source), count


def convert_file(path: Path, resolver: Resolver, problems: list[str]) -> tuple[str, int]:
    """The file's text with its roles rewritten, and how many were rewritten."""
    parts = (path.relative_to(SRC).with_suffix("")).parts
    is_package = parts[-1] == "__init__"
    module = ".".join(parts[:-1] if is_package else parts)
    return convert_text(path.read_text(encoding="utf-8"), module, is_package, resolver, problems,
                        str(path.relative_to(ROOT)))


def load_resolver() -> Resolver:
    """A resolver over the package in ``src/``, read statically."""
    package = griffe.load(PACKAGE, search_paths=[str(SRC)], resolve_aliases=True, resolve_external=False,
                          extensions=griffe.load_extensions(SphinxComments))
    return Resolver(package)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="rewrite nothing; exit 1 if any role is left")
    parser.add_argument("paths", nargs="*", type=Path, help="files to convert (default: every file of the package)")
    args = parser.parse_args(argv)
    resolver = load_resolver()
    files = [p.resolve() for p in args.paths] or sorted((SRC / PACKAGE).rglob("*.py"))
    problems: list[str] = []
    total = 0
    for path in files:
        text, count = convert_file(path, resolver, problems)
        total += count
        if count and not args.check:
            path.write_text(text, encoding="utf-8")
    for problem in problems:
        print(problem, file=sys.stderr)
    verb = "left" if args.check else "converted"
    print(f"{total} Sphinx cross-references {verb}; {len(problems)} of them to plain text")
    return 1 if args.check and total else 0


if __name__ == "__main__":
    sys.exit(main())

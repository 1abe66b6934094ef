"""MkDocs hook: a page line ``<!-- README: Heading -->`` becomes that ``## Heading`` section of
the repository's README.md, so the site and the README say the same thing from one source.

Links are rewritten for the site: README anchors point at the page that includes their section,
``docs/…`` paths lose their prefix, and links to other files of the repository (outside the
site) become plain code spans.
"""

from __future__ import annotations

import posixpath
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MARKER = re.compile(r"^<!-- README: (.+?) -->$", re.M)
LINK = re.compile(r"(!?)\[([^\]]*)\]\(([^)\s]+)\)")


def readme_sections(text: str) -> dict[str, str]:
    """``## `` heading → its section (heading line included), skipping fenced code."""
    sections: dict[str, list[str]] = {}
    current, fenced = None, False
    for line in text.splitlines():
        if line.startswith("```"):
            fenced = not fenced
        if not fenced and line.startswith("## "):
            current = line[3:].strip()
            sections[current] = []
        if current is not None:
            sections[current].append(line)
    return {k: "\n".join(v).rstrip() + "\n" for k, v in sections.items()}


def slug(heading: str) -> str:
    """The anchor Python-Markdown's toc gives a heading (and GitHub, for these headings)."""
    s = re.sub(r"[^\w\s-]", "", heading.lower()).strip()
    return re.sub(r"[\s]+", "-", s)


def markers(docs_dir: Path) -> dict[str, str]:
    """README heading → the page (relative to docs/) that includes it."""
    found = {}
    for page in sorted(docs_dir.rglob("*.md")):
        for heading in MARKER.findall(page.read_text(encoding="utf-8")):
            found[heading] = page.relative_to(docs_dir).as_posix()
    return found


_state: dict = {}


def on_config(config):
    docs_dir = Path(config["docs_dir"])
    _state["sections"] = readme_sections((ROOT / "README.md").read_text(encoding="utf-8"))
    _state["pages"] = {slug(h): p for h, p in markers(docs_dir).items()}
    return config


def _link(match, page: str) -> str:
    bang, text, target = match.groups()
    if target.startswith("#"):
        where = _state["pages"].get(target[1:])
        if where is None:
            return text
        if where == page:
            return f"[{text}]({target})"
        return f"[{text}]({posixpath.relpath(where, posixpath.dirname(page) or '.')}{target})"
    if re.match(r"^[a-z]+://", target):
        return match.group(0)
    if target.startswith("docs/"):
        rel = posixpath.relpath(target[len("docs/"):], posixpath.dirname(page) or ".")
        return f"{bang}[{text}]({rel})"
    return f"{text} (`{target}` in the repository)" if text != target else f"`{target}` (in the repository)"


def on_page_markdown(markdown, page, **kwargs):
    title = markdown.split("\n", 1)[0]

    def include(match):
        heading = match.group(1)
        section = _state["sections"].get(heading)
        if section is None:
            raise KeyError(f"{page.file.src_uri}: README.md has no section '## {heading}'")
        if title == f"# {heading}":  # the page is this one section: its title is the heading
            section = section.split("\n", 1)[1]
        return LINK.sub(lambda m: _link(m, page.file.src_uri), section)

    return MARKER.sub(include, markdown)

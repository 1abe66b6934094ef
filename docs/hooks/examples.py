"""MkDocs hook: a page line ``<!-- EXAMPLE: 01_name.py -->`` becomes that notebook of
``examples/`` (jupytext percent format) as page text: its markdown cells as Markdown, two
heading levels down (under the page's ``## `` heading for it), its code cells as Python blocks. The site shows the files CI runs
(tests/test_examples.py), so the two cannot drift apart."""

from __future__ import annotations

import re
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
MARKER = re.compile(r"^<!-- EXAMPLE: (\S+\.py) -->$", re.M)
CELL = re.compile(r"^# %%(?: \[(markdown)\])?[^\n]*$", re.M)


def cells(source: str) -> list[tuple[str, str]]:
    """(kind, text) of each cell, kind "markdown" or "code"; the jupytext header is dropped."""
    parts = CELL.split(source)
    out = []
    for kind, body in zip(parts[1::2], parts[2::2]):
        body = body.strip("\n")
        if kind == "markdown":
            body = "\n".join(line[2:] if line.startswith("# ") else line.lstrip("#") for line in body.splitlines())
        if body.strip():
            out.append((kind or "code", body))
    return out


def render(name: str) -> str:
    """The notebook ``examples/name`` as Markdown."""
    path = EXAMPLES / name
    if not path.is_file():
        raise FileNotFoundError(f"docs: <!-- EXAMPLE: {name} --> names no file in examples/")
    blocks = []
    for kind, body in cells(path.read_text(encoding="utf-8")):
        if kind == "markdown":
            blocks.append(re.sub(r"^(#+) ", r"##\1 ", body, flags=re.M))
        else:
            blocks.append(f"```python\n{body}\n```")
    source = f"`examples/{name}` ([how to run it](#running-them))"
    return "\n\n".join(blocks[:1] + [source] + blocks[1:]) + "\n"


def on_page_markdown(markdown, page, **kwargs):
    return MARKER.sub(lambda m: render(m.group(1)), markdown)

"""The README's Python examples run as written, and those of the docs pages that tell the
README's studies in full."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The README and the guide pages its studies moved to (each Python block runs on its own).
SOURCES = ["README.md"] + [f"docs/{p}.md" for p in ("arms", "scenarios", "viewer", "stability", "laws", "space",
                                                      "performance", "sweeps", "seastate", "model", "reproduction",
                                                      "layout")]
BLOCKS = [(source, block) for source in SOURCES
          for block in re.findall(r"```python\n(.*?)```", (ROOT / source).read_text(), flags=re.S)]


def test_the_readme_has_examples():
    assert len([b for s, b in BLOCKS if s == "README.md"]) >= 2 and len(BLOCKS) >= 8


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_example_runs(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # examples may write under out/
    source, block = BLOCKS[index]
    exec(compile(block, f"{source}[python block {index}]", "exec"), {"__name__": "__main__"})

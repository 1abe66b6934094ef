"""The docs site's sources: every page in mkdocs.yml's nav exists, every module an API page
renders (``::: module``) exists, and every README section a page includes is in README.md —
so a renamed module or heading fails here, before the site build."""

from __future__ import annotations

import importlib
import importlib.util
import re
from pathlib import Path

import pytest

yaml = pytest.importorskip("yaml")

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _nav_pages(nav) -> list[str]:
    pages = []
    for entry in nav:
        for value in (entry.values() if isinstance(entry, dict) else [entry]):
            pages += _nav_pages(value) if isinstance(value, list) else [value]
    return pages


PAGES = _nav_pages(yaml.safe_load((ROOT / "mkdocs.yml").read_text())["nav"])
IDENTIFIERS = sorted({m for p in PAGES if (DOCS / p).is_file()
                      for m in re.findall(r"^::: ([\w.]+)", (DOCS / p).read_text(), re.M)})
INCLUDED = sorted({h for p in DOCS.rglob("*.md") for h in re.findall(r"^<!-- README: (.+?) -->$", p.read_text(), re.M)})


def test_nav_lists_pages_that_exist_and_every_page_is_in_the_nav():
    assert PAGES and [p for p in PAGES if not (DOCS / p).is_file()] == []
    on_disk = {p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md") if "hooks" not in p.parts}
    assert on_disk == set(PAGES)


def _exists(identifier: str) -> bool:
    if importlib.util.find_spec(identifier) is not None:
        return True
    module, _, name = identifier.rpartition(".")
    return bool(module) and hasattr(importlib.import_module(module), name)


@pytest.mark.parametrize("identifier", IDENTIFIERS)
def test_api_reference_renders_an_existing_module(identifier):
    assert _exists(identifier), f"{identifier} is in the API reference but not in the package"


def test_the_api_reference_covers_the_core_packages():
    assert {"inertial_dr.core.provenance", "inertial_dr.kinematics.jacobians", "inertial_dr.viz.plots"} <= set(IDENTIFIERS)


@pytest.mark.parametrize("heading", INCLUDED)
def test_included_readme_section_exists(heading):
    assert f"## {heading}" in (ROOT / "README.md").read_text().splitlines()

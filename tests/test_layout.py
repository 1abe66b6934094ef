"""The import graph flows one way: each package imports only packages below it in the layout
(docs/layout.md); the report's study is the only place that knows the report."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "inertial_dr"
#: The layers, bottom first (docs/layout.md). A module may import its own layer and those below.
LAYERS = ["core", "robots", "kinematics", "inverses", "control", "bases", "sim", "stability", "viz", "studies",
          "sweep", "bench", "cli"]


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "inertial_dr" else ""


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {m for m in out if m.startswith("inertial_dr.")}


MODULES = sorted(p for p in SRC.rglob("*.py") if p.relative_to(SRC).parts[0] in LAYERS
                 or p.relative_to(SRC).parts[0].removesuffix(".py") in LAYERS)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(SRC)))
def test_a_module_imports_only_its_own_layer_and_those_below(path):
    own = path.relative_to(SRC).parts[0].removesuffix(".py")
    upward = sorted(m for m in _imports(path) if _layer(m) in LAYERS and LAYERS.index(_layer(m)) > LAYERS.index(own))
    assert not upward, f"{path.relative_to(SRC)} ({own}) imports from above it: {upward}"


def test_generic_modules_do_not_import_the_report_study():
    generic = [p for p in MODULES if p.relative_to(SRC).parts[0] not in ("studies", "sweep", "bench", "cli")]
    offenders = {str(p.relative_to(SRC)): sorted(m for m in _imports(p) if m.startswith("inertial_dr.studies"))
                 for p in generic}
    assert not {k: v for k, v in offenders.items() if v}

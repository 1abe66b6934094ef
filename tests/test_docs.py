"""The docs site's sources: every page in mkdocs.yml's nav exists, every module an API page
renders (``::: module``) exists, and every README section a page includes is in README.md —
so a renamed module or heading fails here, before the site build."""

from __future__ import annotations

import argparse
import ast
import importlib
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

import inertial_dr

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
PACKAGE = Path(inertial_dr.__file__).parent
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


def _public_names(source: str) -> list[str]:
    """Names a module defines at top level (functions, classes, assignments) without a leading
    underscore; re-exports (imports) do not count, they are documented where they are defined."""
    names = []
    for node in ast.parse(source).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.append(node.name)
        elif isinstance(node, ast.Assign):
            names += [t.id for t in node.targets if isinstance(t, ast.Name)]
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.append(node.target.id)
    return [n for n in names if not n.startswith("_")]


def _public_modules() -> dict[str, list[str]]:
    """Every importable module of the package outside private ones (``_kernels``, ``__main__``)
    that defines a public name → those names."""
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = ("inertial_dr",) + path.relative_to(PACKAGE).with_suffix("").parts
        parts = parts[:-1] if parts[-1] == "__init__" else parts
        if any(p.startswith("_") for p in parts):
            continue
        names = _public_names(path.read_text(encoding="utf-8"))
        if names:
            found[".".join(parts)] = names
    return found


def test_the_public_module_finder_sees_modules_and_skips_private_ones():
    modules = _public_modules()
    assert {"inertial_dr.sweep", "inertial_dr.control.laws", "inertial_dr.sim.batch"} <= set(modules)
    assert "default_law" in modules["inertial_dr.control.laws"]
    assert not [m for m in modules if "._" in m]
    assert _public_names("from x import y\n_a = 1\nB = 2\nclass C: pass\ndef _d(): pass\n") == ["B", "C"]


def test_every_module_with_a_public_name_has_an_api_page():
    missing = sorted(set(_public_modules()) - set(IDENTIFIERS))
    assert missing == [], f"modules with public names but no '::: module' line in docs/api/*.md: {missing}"


def _exported_aliases(source: str) -> set[str]:
    """Names a module's ``__all__`` lists but that it does not define itself (re-exports)."""
    exported = set()
    for node in ast.parse(source).body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "__all__" for t in node.targets):
            exported = set(ast.literal_eval(node.value))
    return exported - set(_public_names(source))


def test_package_pages_render_their_own_members_only():
    """griffe renders a package's ``__all__`` re-exports as members: a package page that does
    not list its ``members`` would document each re-exported class a second time."""
    text = "".join((DOCS / p).read_text() for p in PAGES if p.startswith("api/"))
    unrestricted = [m for m in IDENTIFIERS
                    if (PACKAGE.parent / m.replace(".", "/") / "__init__.py").is_file()
                    and _exported_aliases((PACKAGE.parent / m.replace(".", "/") / "__init__.py").read_text())
                    and not re.search(rf"^::: {re.escape(m)}\n    options:\n      members:", text, re.M)]
    assert unrestricted == []


def test_every_example_notebook_is_shown_on_the_examples_page():
    shown = re.findall(r"^<!-- EXAMPLE: (\S+) -->$", (DOCS / "examples.md").read_text(), re.M)
    on_disk = sorted(p.name for p in (ROOT / "examples").glob("[0-9][0-9]_*.py"))
    assert on_disk and shown == on_disk and "examples.md" in PAGES


def test_the_examples_hook_splits_percent_cells():
    hook = _hook("examples")
    source = "# ---\n# jupyter: {}\n# ---\n\n# %% [markdown]\n# # Title\n#\n# Text.\n\n# %%\nx = 1  # %% not a cell\n\n# %%\n"
    assert hook.cells(source) == [("markdown", "# Title\n\nText."), ("code", "x = 1  # %% not a cell")]


@pytest.mark.parametrize("heading", INCLUDED)
def test_included_readme_section_exists(heading):
    assert f"## {heading}" in (ROOT / "README.md").read_text().splitlines()


def _tool(name: str):
    spec = importlib.util.spec_from_file_location(name, DOCS / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


pytest.importorskip("griffe")
XREFS = _tool("convert_xrefs")


def test_no_sphinx_cross_reference_is_left_in_the_package():
    """mkdocstrings shows ``:func:`x` `` as raw text: after a merge that brings new docstrings,
    ``python docs/tools/convert_xrefs.py`` rewrites them."""
    left = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in sorted(PACKAGE.rglob("*.py"))
            for m in XREFS.ROLE.finditer(p.read_text(encoding="utf-8"))]
    assert left == []


@pytest.fixture(scope="module")
def resolver():
    return XREFS.load_resolver()


@pytest.mark.parametrize("role, expected", [
    (":func:`load_robot`", "[`load_robot`][inertial_dr.robots.loading.load_robot]"),  # imported by the module
    (":class:`~inertial_dr.sim.plant.RigidBodyPlant`", "[`RigidBodyPlant`][inertial_dr.sim.plant.RigidBodyPlant]"),
    (":class:`inertial_dr.robots.Robot`", "[`inertial_dr.robots.Robot`][inertial_dr.robots.robot.Robot]"),  # re-export
    (":mod:`.mount`", "[`mount`][inertial_dr.robots.mount]"),  # relative to the module's package
    (":func:`~.mount.mount_on_cart`", "[`mount_on_cart`][inertial_dr.robots.mount.mount_on_cart]"),
    (":meth:`Schedule.walk`", "[`Schedule.walk`][inertial_dr.sim.schedule.Schedule.walk]"),  # unique in the package
    (":class:`numpy.ndarray`", "`numpy.ndarray`"),  # not the package's: plain text
    (":func:`_no_such_thing`", "`_no_such_thing`"),
])
def test_convert_xrefs_resolves_names_as_sphinx_does(resolver, role, expected):
    source = f'"""{role}"""\nfrom inertial_dr.robots.loading import load_robot\n'
    problems = []
    text, count = XREFS.convert_text(source, "inertial_dr.robots.arms", False, resolver, problems)
    assert count == 1 and text.split('"""')[1] == expected
    assert bool(problems) == (not expected.startswith("[")), problems


def test_convert_xrefs_uses_the_enclosing_class_for_a_method(resolver):
    source = "class SimResult:\n    def f(self):\n        \"\"\"See :meth:`save`.\"\"\"\n"
    text, _ = XREFS.convert_text(source, "inertial_dr.sim.result", False, resolver, [])
    assert "[`save`][inertial_dr.sim.result.SimResult.save]" in text


def test_a_constants_sphinx_comment_is_its_docstring():
    comments = _tool("sphinx_comments")
    lines = ["x = 1", "#: The first line,", "#: the second.", "LIMIT = 3", "y = 2  #: trailing", "z = 3"]
    assert comments.comment_above(lines, 4) == "The first line,\nthe second."
    assert comments.comment_above(lines, 5) == "trailing" and comments.comment_above(lines, 6) is None


def _hook(name: str):
    spec = importlib.util.spec_from_file_location(f"{name}_hook", DOCS / "hooks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_the_gallery_shows_each_cells_output_and_files(tmp_path):
    """The executed gallery runs a notebook as a script and tells its cells' outputs apart."""
    hook = _hook("examples")
    source = ("# ---\n# jupyter: {}\n# ---\n\n# %% [markdown]\n# # Title\n\n# %%\nprint('one')\n"
              "open('a.png', 'wb').close()\n\n# %%\nif __name__ == '__main__':\n    print('two')\n")
    script = tmp_path / "nb.py"
    script.write_text(hook.instrumented(source))
    (tmp_path / "run").mkdir()
    out = subprocess.run([sys.executable, str(script)], cwd=tmp_path / "run", capture_output=True, text=True,
                         check=True).stdout
    assert hook.split_output(out) == [hook.CellOutput("one", ["a.png"]), hook.CellOutput("two", [])]
    page = hook.render("01_simulate_plot_view.py", [hook.CellOutput("printed", ["step_10deg.png"])])
    assert "```text\nprinted\n```" in page and "(gallery/01_simulate_plot_view/step_10deg.png)" in page


def test_the_cli_reference_is_generated_from_the_parser_with_the_real_version():
    from inertial_dr.cli import build_parser

    hook = _hook("cli_reference")
    parser = build_parser()
    text = hook.commands_markdown(parser)
    subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    for name, sub in subs.items():
        assert f"\n### inertial-dr {name}\n" in text and f"](#inertial-dr-{name})" in text
        for option in (o for a in sub._actions for o in a.option_strings if o not in ("-h", "--help")):
            assert f"`{option}" in text, (name, option)
    assert f"inertial-dr {inertial_dr.__version__}" in hook.version_markdown()
    page = (DOCS / "cli.md").read_text()
    assert "<!-- CLI: version -->" in page and "<!-- CLI: commands -->" in page and "0.1.0" not in page


def test_the_public_api_page_lists_every_exported_name():
    hook = _hook("public_api")
    text = hook.public_api_markdown()
    for name in inertial_dr.__all__:
        obj = getattr(inertial_dr, name)
        assert f"[`idr.{name}`][{obj.__module__}.{obj.__qualname__}]" in text
    assert "<!-- PUBLIC API -->" in (DOCS / "api" / "public.md").read_text() and "api/public.md" in PAGES

"""numpydoc docstrings on the public API: a Parameters section naming every parameter, and a
Returns section where a function returns something (parsed with griffe, the docs site's parser).

The checked packages are listed explicitly: a package joins the list once its docstrings are
written (others are being rewritten)."""

from __future__ import annotations

import ast
import importlib
import inspect
import logging
import pkgutil
import textwrap
import types

import pytest

griffe = pytest.importorskip("griffe")

CHECKED = [
    "inertial_dr.core",
    "inertial_dr.robots",
    "inertial_dr.kinematics",
    "inertial_dr.inverses",
    "inertial_dr.bases",
    "inertial_dr.control",
    "inertial_dr.sim",
    "inertial_dr.stability",
    "inertial_dr.metrics",
    "inertial_dr.viz.plots",
]


def _sections(doc: str) -> dict[str, list[str]]:
    """Section kind ("parameters", "returns", ...) → the names it lists (griffe's numpy parser)."""
    logging.getLogger("griffe").setLevel(logging.ERROR)  # its own style hints are not this test's job
    out: dict[str, list[str]] = {}
    for section in griffe.Docstring(inspect.cleandoc(doc), parser="numpy").parse():
        values = section.value if isinstance(section.value, list) else [section.value]
        out.setdefault(section.kind.value, []).extend(getattr(v, "name", "") or "" for v in values)
    return out


def _returns_a_value(func) -> bool:
    """From the annotation if there is one, else from the source: a ``return <value>``."""
    annotation = inspect.signature(func).return_annotation
    if annotation is not inspect.Signature.empty:
        return annotation not in (None, "None")
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(func)))
    except (OSError, TypeError, SyntaxError):
        return False
    body = tree.body[0]

    def walk(node):  # nested functions and classes return for themselves
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
                continue
            yield child
            yield from walk(child)

    return any(isinstance(n, ast.Return) and n.value is not None for n in walk(body))


def _parameters(obj) -> list[str]:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [p.name for p in sig.parameters.values()
            if p.name not in ("self", "cls") and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]


def docstring_problems(obj, name: str) -> list[str]:
    """What ``obj``'s docstring lacks; empty when it is complete."""
    doc = obj.__doc__ if isinstance(obj, type) else inspect.getdoc(obj)
    if not doc or not doc.strip():
        return [f"{name}: no docstring"]
    sections = _sections(doc)
    problems = []
    params = _parameters(obj)
    if params:
        listed = {n.lstrip("*") for n in sections.get("parameters", []) + sections.get("attributes", [])}
        if "parameters" not in sections and "attributes" not in sections:
            problems.append(f"{name}: no Parameters section (parameters {', '.join(params)})")
        else:
            missing = [p for p in params if p not in listed]
            if missing:
                problems.append(f"{name}: Parameters lacks {', '.join(missing)}")
    if not isinstance(obj, type) and _returns_a_value(obj) and "returns" not in sections and "yields" not in sections:
        problems.append(f"{name}: returns a value but has no Returns section")
    return problems


def _public_modules(package: str):
    module = importlib.import_module(package)
    yield module
    for info in pkgutil.walk_packages(getattr(module, "__path__", []), prefix=f"{package}."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            yield importlib.import_module(info.name)


def _public_objects(module: types.ModuleType):
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n, v in vars(module).items() if not n.startswith("_")
                 and (inspect.isfunction(v) or inspect.isclass(v)) and v.__module__ == module.__name__]
    for n in names:
        obj = getattr(module, n)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            yield f"{obj.__module__}.{obj.__qualname__}", obj


def _methods(cls):
    for n, v in vars(cls).items():
        if n.startswith("_"):
            continue
        if isinstance(v, (staticmethod, classmethod)):
            v = v.__func__
        if inspect.isfunction(v):
            yield f"{cls.__module__}.{cls.__qualname__}.{n}", v
        elif isinstance(v, property) and not (v.fget.__doc__ or "").strip():
            yield f"{cls.__module__}.{cls.__qualname__}.{n}", v.fget


def public_api(packages):
    seen = {}
    for package in packages:
        for module in _public_modules(package):
            for name, obj in _public_objects(module):
                seen.setdefault(name, obj)
                if inspect.isclass(obj):
                    for mname, m in _methods(obj):
                        seen.setdefault(mname, m)
    return seen


API = public_api(CHECKED)


@pytest.mark.parametrize("name", sorted(API))
def test_public_docstring_is_complete(name):
    assert docstring_problems(API[name], name) == []


def test_the_walk_finds_the_checked_packages_functions():
    assert {"inertial_dr.core.checks.check_vector", "inertial_dr.metrics.mse",
            "inertial_dr.viz.plots.chapter5.error_figure", "inertial_dr.core.provenance.Provenance"} <= set(API)


# --------------------------------------------------------------------- the checker itself

def _good(x, y=1.0):
    """Add.

    Parameters
    ----------
    x : float
        First (m).
    y : float, optional
        Second (m).

    Returns
    -------
    float
        The sum (m).
    """
    return x + y


def _no_parameters_section(x):
    """Add one.

    Returns
    -------
    float
        x + 1.
    """
    return x + 1


def _missing_one(x, y):
    """Add.

    Parameters
    ----------
    x : float
        First.
    """
    print(x + y)


def _no_returns(x):
    """Double.

    Parameters
    ----------
    x : float
        The value.
    """
    return 2 * x


def _returns_none_only(x):
    """Print.

    Parameters
    ----------
    x : float
        The value.
    """
    if x:
        return
    print(x)


class _Config:
    """A config.

    Parameters
    ----------
    rate_hz : float
        Rate (Hz).
    """

    def __init__(self, rate_hz, gain):
        self.rate_hz, self.gain = rate_hz, gain


@pytest.mark.parametrize("func, expected", [
    (_good, []),
    (_returns_none_only, []),
    (_no_parameters_section, ["f: no Parameters section (parameters x)"]),
    (_missing_one, ["f: Parameters lacks y"]),
    (_no_returns, ["f: returns a value but has no Returns section"]),
    (_Config, ["f: Parameters lacks gain"]),
    (lambda: None, ["f: no docstring"]),
])
def test_checker_flags_each_missing_part(func, expected):
    assert docstring_problems(func, "f") == expected

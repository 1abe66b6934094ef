"""A scenario changed by its fields' dotted paths (``base.sea.hs_m=2``), as ``inertial-dr simulate
--set`` does, each value read and checked as a scenario file's own value is
([`inertial_dr.sim.scenario_file`][inertial_dr.sim.scenario_file]); and a scenario reseeded.
"""

from __future__ import annotations

import dataclasses
import sys
from numbers import Real

from inertial_dr.bases import disturbances as D
from inertial_dr.bases.ship import ShipBase
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.sim.scenario import Scenario
from inertial_dr.sim.scenario_file import (KINDS, _field_types, _no_such_fields, _radian_field, scenario_from_dict,
                                           scenario_to_dict)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


def parse_override(text: str) -> tuple[str, object]:
    """``"path.to.field=value"`` as (path, value): the value read as a TOML value (``2``,
    ``[1, 2, 3]``, ``true``, ``{kind = "Step", ...}``), or as a string where it is not one
    (``law=none``, ``robot=ur5``).

    Parameters
    ----------
    text : str

    Returns
    -------
    path : str
    value : object
        Plain data, as a file holds it.

    Raises
    ------
    ConfigurationError
        No ``=``, no path, or a value nested too deeply to read.
    """
    path, sep, raw = text.partition("=")
    path = path.strip()
    if not sep or not path:
        raise ConfigurationError(f"expected path.to.field=value (e.g. duration_s=2), got {text!r}")
    try:
        parsed = tomllib.loads(f"value = {raw.strip()}")
    except tomllib.TOMLDecodeError:
        return path, raw.strip()
    except RecursionError:
        raise ConfigurationError(f"{path}: the value is nested too deeply to read") from None
    return path, parsed["value"] if list(parsed) == ["value"] else raw.strip()


def _label(value) -> str:
    """An override's value as a scenario's name shows it."""
    if isinstance(value, dict):
        return str(value.get("kind", "{...}"))
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, Real):
        return f"{value:g}"
    if isinstance(value, list):
        return "[" + ", ".join(_label(v) for v in value) + "]"
    return str(value)


def renamed(name: str, changes: list[str]) -> str:
    """A scenario's name with the changes made to it (``"step_10deg_with [duration_s=2]"``).

    Parameters
    ----------
    name : str
    changes : list of str
        ``"path=value"`` each.

    Returns
    -------
    str
    """
    return f"{name} [{', '.join(changes)}]" if changes else name


def _fields_of(node: dict, top: bool) -> tuple[type | None, dict | None]:
    """(the class, its fields) of a table of plain scenario data: the Scenario's at the top, a
    part's by its kind; (None, None) for a table of no known kind (refused later, when read)."""
    if top:
        return Scenario, _field_types(Scenario)
    cls = KINDS.get(node.get("kind")) if isinstance(node.get("kind"), str) else None
    return (cls, _field_types(cls)) if cls is not None else (None, None)


def _set_path(data: dict, path: str, value) -> None:
    """Set ``path`` (keys joined by dots; list items by index) to ``value`` in the plain data
    ``data``, refusing a key its table does not have."""
    keys = path.split(".")
    if not all(k.strip() for k in keys):
        raise ConfigurationError(f"{path!r}: a path is field names joined by dots, e.g. base.sea.hs_m")
    node, where = data, ""
    for i, key in enumerate(k.strip() for k in keys):
        here = f"{where}.{key}" if where else key
        if isinstance(node, list):
            if not (key.isdigit() and int(key) < len(node)):
                items = f"items 0 to {len(node) - 1}" if node else "no items"
                raise ConfigurationError(f"{where} has {items}, not {key!r}")
            key = int(key)
            twin = None
        else:
            cls, fields = _fields_of(node, node is data)
            twin = None if cls is None else (_radian_field(cls, key, node, where or "scenario")
                                             or getattr(cls, "renamed_fields", {}).get(key))
            if fields is not None and key not in fields and twin is None:
                raise _no_such_fields(f"{where}: {node['kind']}" if where else "a scenario", [key], fields)
        if i == len(keys) - 1:
            node[key] = value
            if twin is not None:
                node.pop(twin, None)  # the degrees replace the radians the table held (an old name, the new)
            return
        child = node.get(key) if isinstance(node, dict) else node[key]
        if not isinstance(child, (dict, list)):  # a table where there was none: read (and refused) as given
            child = node[key] = {}
        node, where = child, here


def with_overrides(scenario: Scenario, overrides, rename: bool = True) -> Scenario:
    """``scenario`` with fields changed by their paths, checked as a file is (the same reading
    as [`load_scenario`][inertial_dr.sim.scenario_file.load_scenario]).

    Parameters
    ----------
    scenario : Scenario
        One that can be written to a file.
    overrides : sequence of (str, object)
        (path, value) pairs: ``("duration_s", 2.0)``, ``("base.sea.heading_deg", 90)``,
        ``("law", {"kind": "DlsLaw"})``, ``("disturbance.terms.0.amplitude", 0.1)``; values
        as a file holds them ([`parse_override`][inertial_dr.sim.scenario_overrides.parse_override]).
    rename : bool
        Add the changes to the scenario's name (unless one sets ``name``), so that a changed
        scenario does not keep the name of the one it came from.

    Returns
    -------
    Scenario

    Raises
    ------
    ConfigurationError
        A path set twice, a key its table does not have (the message names the fields it
        has), or a value the file would be refused for.
    """
    data = scenario_to_dict(scenario)
    seen = set()
    for path, value in overrides:
        key = ".".join(k.strip() for k in path.split("."))
        if key in seen:
            raise ConfigurationError(f"{key} is set twice: give it once")
        seen.add(key)
        _set_path(data, path, value)
    if rename and "name" not in seen:
        data["name"] = renamed(scenario.name, [f"{path.strip()}={_label(value)}" for path, value in overrides])
    return scenario_from_dict(data)


def with_seed(scenario: Scenario, seed: int) -> Scenario:
    """The scenario with every seed in it (random disturbances, also inside sums, a ship's
    sea and sensor noise) set to ``seed``.

    Parameters
    ----------
    scenario : Scenario
    seed : int
        Seed ≥ 0.

    Returns
    -------
    Scenario
    """

    def reseed(d):
        if isinstance(d, D.RandomSteps):
            return dataclasses.replace(d, seed=seed)
        if isinstance(d, D.Sum):
            return D.Sum(tuple(reseed(t) for t in d.terms))
        return d

    base = scenario.base
    if isinstance(base, ShipBase):
        base = dataclasses.replace(base, sea=dataclasses.replace(base.sea, seed=seed))
    return scenario.with_(disturbance=reseed(scenario.disturbance), base=base,
                          sensor=dataclasses.replace(scenario.sensor, seed=seed))


__all__ = ["parse_override", "renamed", "with_overrides", "with_seed"]

"""Scenario files: a [`Scenario`][inertial_dr.sim.scenario.Scenario] (its robot, base, disturbance,
law, servo gains, sensor and schedule) as plain data, and as TOML.

Every part is a frozen dataclass; it is written as a table with its class under ``kind`` and its
fields, arrays as (nested) lists of floats, so a file read back gives the same scenario bit for
bit. ``law = "none"`` is a run without a law. Only the kinds registered here can be read back
(a disturbance wrapping a Python callable cannot be written).

Reading checks every value against its field's annotated type before a part sees it (a number,
an integer, a string, a bool, a vector or matrix of finite numbers, a table of a part of the
right kind, a list of such tables), so a hostile file gives one line naming the field, never
an error from numpy or a part's internals. Files are read through [`inertial_dr.core.inputs`][inertial_dr.core.inputs]
(size, UTF-8); parts nest at most [`MAX_PART_DEPTH`][inertial_dr.sim.scenario_file.MAX_PART_DEPTH] deep and arrays are at most matrices.

An angle may be written in degrees where its key says so: ``X_deg`` for a field ``X_rad``
(``heading_deg = 90`` for ``heading_rad``), and ``amplitude_deg`` or ``scale_deg`` for a
disturbance of a platform rotation (pan, tilt), whose ``amplitude`` or ``scale`` is in radians.
Giving both spellings is refused. Files are written in radians.

[`with_overrides`][inertial_dr.sim.scenario_overrides.with_overrides] changes fields by their
dotted paths (``base.sea.hs_m``), as ``inertial-dr simulate --set`` does, and checks the result as
the loader checks a file.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import sys
import types
import typing
from numbers import Integral, Real
from pathlib import Path

import numpy as np

from inertial_dr.bases import disturbances as D
from inertial_dr.bases.cart import CartBase
from inertial_dr.bases.hexapod import HexapodBase
from inertial_dr.bases.recorded import RecordedMotionBase
from inertial_dr.bases.ship import ShipBase
from inertial_dr.bases.waves import SeaState
from inertial_dr.bases.spacecraft import FreeFloatingBase, ThrusterPulse, WheelTorque
from inertial_dr.control.laws import LAWS
from inertial_dr.control.servo import PIDGains
from inertial_dr.control.velocity import BackwardDifference, KalmanVelocity, Tachometer
from inertial_dr.core.errors import ConfigurationError, ShapeError
from inertial_dr.core.files import atomic_write_text
from inertial_dr.core.inputs import read_input_text
from inertial_dr.core.toml_writer import dumps
from inertial_dr.sim.friction import JointFriction
from inertial_dr.sim.reference import ToolPath
from inertial_dr.sim.scenario import Scenario
from inertial_dr.sim.schedule import Schedule
from inertial_dr.sim.sensor import SensorModel
from inertial_dr.sim.testbed import TestbedEffects

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

#: The part kinds a file may name.
KINDS: dict[str, type] = {
    **{cls.__name__: cls for cls in (D.Zero, D.Step, D.Sine, D.RandomSteps, D.Sampled, D.Sum)},
    **{cls.__name__: cls for cls in LAWS.values()},
    **{cls.__name__: cls for cls in (BackwardDifference, KalmanVelocity, Tachometer)},
    "CartBase": CartBase, "ShipBase": ShipBase, "SeaState": SeaState, "PIDGains": PIDGains, "Schedule": Schedule,
    "SensorModel": SensorModel, "TestbedEffects": TestbedEffects, "JointFriction": JointFriction,
    "ToolPath": ToolPath,
    **{cls.__name__: cls for cls in (FreeFloatingBase, ThrusterPulse, WheelTorque, RecordedMotionBase,
                                         HexapodBase)},
}

#: Parts nest at most this deep in a file (a Sum's terms, a law's feedback law, a base's sea).
MAX_PART_DEPTH = 16
#: An array in a file is a list of numbers or a list of such lists (a vector or a matrix).
MAX_ARRAY_NDIM = 2
#: A table header with more dotted keys than this is refused before TOML parsing (a parser
#: takes time quadratic in them).
MAX_HEADER_KEYS = 4 * MAX_PART_DEPTH

_HEADER = re.compile(r"^[ \t]*\[\[?([^\]\[,\n]*)\]", re.MULTILINE)  # a table header's keys


def _plain(value, strict: bool = True):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [_plain(v, strict) for v in value]
    if dataclasses.is_dataclass(value):
        return part_to_dict(value, strict)
    return value


def part_to_dict(part, strict: bool = True) -> dict:
    """A registered part as ``{"kind": class name, field: value, ...}`` (None fields left out).

    Parameters
    ----------
    part : dataclass instance
        A disturbance, law, estimator, base, gains, schedule or sensor model ([`KINDS`][inertial_dr.sim.scenario_file.KINDS]).
    strict : bool
        False: describe an unregistered part as ``{"kind": ..., "repr": ...}`` (for the record
        of a run; it cannot be read back).

    Returns
    -------
    dict
        Plain data: arrays as (nested) lists, nested parts as dicts.

    Raises
    ------
    ConfigurationError
        ``strict`` and a part (or a nested one) whose kind is not registered.
    """
    kind = type(part).__name__
    if kind not in KINDS or KINDS[kind] is not type(part):
        if not strict:
            return {"kind": kind, "repr": repr(part)}
        raise ConfigurationError(f"a {kind} cannot be written to a scenario file; parts: {', '.join(KINDS)}")
    out = {"kind": kind}
    for f in dataclasses.fields(part):
        if f.init and getattr(part, f.name) is not None:
            out[f.name] = _plain(getattr(part, f.name), strict)
    return out


def part_from_dict(data: dict, where: str = "part", depth: int = 0):
    """The part a dict of [`part_to_dict`][inertial_dr.sim.scenario_file.part_to_dict] describes.

    Parameters
    ----------
    data : dict
        ``{"kind": ..., field: value, ...}``; each value is checked against the field's type
        (lists of numbers become float arrays, nested tables parts).
    where : str
        Where ``data`` sits in the file, for error messages.
    depth : int
        How deep ``data`` sits among parts (at most [`MAX_PART_DEPTH`][inertial_dr.sim.scenario_file.MAX_PART_DEPTH]).

    Returns
    -------
    object
        An instance of ``KINDS[data["kind"]]``.

    Raises
    ------
    ConfigurationError
        No ``kind``, an unknown kind or field, a value of the wrong type or shape, parts
        nested too deeply, or values the part refuses (the message starts with ``where``).
    """
    if depth > MAX_PART_DEPTH:
        raise ConfigurationError(f"{where}: parts nested deeper than {MAX_PART_DEPTH}")
    if not isinstance(data, dict) or "kind" not in data:
        raise ConfigurationError(f"{where} must be a table with a 'kind'; got {_shown(data)}")
    kind = data["kind"]
    if not isinstance(kind, str):
        raise ConfigurationError(f"{where}: kind must be the name of a part, got {_shown(kind)}")
    if kind not in KINDS:
        raise ConfigurationError(f"{where}: unknown kind {kind!r}; kinds: {', '.join(KINDS)}")
    cls = KINDS[kind]
    hints = _field_types(cls)
    data = _in_radians(cls, data, where, depth)
    old_names = getattr(cls, "renamed_fields", {})
    unknown = set(data) - set(hints) - set(old_names) - {"kind"}
    if unknown:
        raise _no_such_fields(f"{where}: {kind}", unknown, hints)
    # an old key is read as its new one (the constructor warns)
    hints = {**hints, **{old: hints[new] for old, new in old_names.items()}}
    fields = {k: _typed(v, hints[k], f"{where}.{k}", depth) for k, v in data.items() if k != "kind"}
    try:
        return cls(**fields)
    except (TypeError, ConfigurationError, ShapeError) as exc:
        raise ConfigurationError(f"{where}: {_one_line(exc)}") from None


def _no_such_fields(owner: str, unknown, fields) -> ConfigurationError:
    """The error for keys a table does not have, naming the ones it has."""
    return ConfigurationError(f"{owner} has no field(s) {sorted(map(str, unknown))}; fields: {sorted(fields)}")


#: The suffix of a key that gives an angle in degrees (module note).
DEGREES = "_deg"


def _radian_field(cls, key, data: dict, where: str) -> str | None:
    """The radian field that ``key`` of a ``cls`` table gives in degrees, or None when ``key``
    is not such a key (module note)."""
    if not isinstance(key, str) or not key.endswith(DEGREES):
        return None
    stem = key[: -len(DEGREES)]
    if f"{stem}_rad" in _field_types(cls):
        return f"{stem}_rad"
    if isinstance(cls, type) and issubclass(cls, D.Disturbance) and stem in cls.joint_unit_fields:
        joint = data.get("joint")
        try:
            rotation = D.is_rotation(joint)
        except ConfigurationError:  # no joint, or a bad one: the part itself says so
            return stem
        if not rotation:
            raise ConfigurationError(f"{where}: {key} is an angle, but joint {joint!r} slides (m): give {stem}")
        return stem
    return None


def _in_radians(cls, data: dict, where: str, depth: int) -> dict:
    """``data`` with every angle given in degrees given in radians instead."""
    out = dict(data)
    for key in data:
        field = _radian_field(cls, key, data, where)
        if field is None:
            continue
        if field in data:
            raise ConfigurationError(f"{where}: give {field} or {key}, not both")
        value = _typed(out.pop(key), _field_types(cls)[field], f"{where}.{key}", depth)
        out[field] = np.radians(value).tolist() if isinstance(value, np.ndarray) else math.radians(value)
    return out


def _one_line(exc: Exception) -> str:
    """An error's message on one line (a part may print an array, which numpy wraps)."""
    return " ".join(str(exc).split())


@functools.cache
def _field_types(cls) -> dict:
    """Field name → annotated type, of the fields a constructor takes."""
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if f.init}


def _shown(value) -> str:
    """``value`` for a message: its repr, cut at 80 characters."""
    try:
        text = repr(value)
    except RecursionError:  # lists nested thousands deep (from Python or JSON; TOML refuses them first)
        return f"a {type(value).__name__} nested too deeply to show"
    return text if len(text) <= 80 else text[:77] + "..."


def _options(hint) -> list:
    """The alternatives of a type hint (a union's members), None left out."""
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        return [h for h in typing.get_args(hint) if h is not type(None)]
    return [hint]


def _is_part_type(hint) -> bool:
    return isinstance(hint, type) and any(issubclass(k, hint) for k in KINDS.values())


def _is_parts_tuple(hint) -> bool:
    return hint is tuple or typing.get_origin(hint) is tuple


def _describe(options: list) -> str:
    names = []
    for h in options:
        if h is bool:
            names.append("true or false")
        elif h is int:
            names.append("an integer")
        elif h is float:
            names.append("a number")
        elif h is str:
            names.append("a string")
        elif h is np.ndarray:
            names.append("an array of numbers")
        elif _is_parts_tuple(h):
            args = [a for a in typing.get_args(h) if a is not Ellipsis]
            names.append(f"a list of {args[0].__name__ if args else 'part'} tables")
        elif isinstance(h, type):
            names.append(f"a {h.__name__} table")
        else:
            names.append(str(h))
    return " or ".join(names)


def _typed(value, hint, where: str, depth: int):
    """``value`` (plain data read from a file) as the field's type ``hint`` wants it."""
    options = _options(hint)
    expected = f"{where}: expected {_describe(options)}, got {_shown(value)}"
    if isinstance(value, dict):
        parts = [h for h in options if _is_part_type(h)]
        if not parts:
            raise ConfigurationError(expected)
        part = part_from_dict(value, where, depth + 1)
        if not isinstance(part, tuple(parts)):
            raise ConfigurationError(f"{where}: expected {_describe(parts)}, got a {type(part).__name__}")
        return part
    if isinstance(value, list):
        tuples = [h for h in options if _is_parts_tuple(h)]
        if tuples and all(isinstance(x, dict) for x in value):
            args = [a for a in typing.get_args(tuples[0]) if a is not Ellipsis]
            term = args[0] if args else object
            out = tuple(part_from_dict(x, f"{where}[{i}]", depth + 1) for i, x in enumerate(value))
            wrong = [type(p).__name__ for p in out if not isinstance(p, term)]
            if wrong:
                raise ConfigurationError(f"{where}: expected {_describe(tuples)}, got a {wrong[0]}")
            return out
        if np.ndarray in options:
            return _numeric_array(value, where, expected)
        raise ConfigurationError(expected)
    if isinstance(value, bool):
        if bool in options:
            return value
        raise ConfigurationError(expected)
    if isinstance(value, Integral) and int in options:
        return int(value)
    if isinstance(value, Real) and float in options:
        try:
            v = float(value)
        except OverflowError:
            v = math.inf
        if not math.isfinite(v):
            raise ConfigurationError(f"{where}: expected a finite number, got {_shown(value)}")
        return v
    if isinstance(value, str) and str in options:
        return value
    raise ConfigurationError(expected)


def _numeric_array(value: list, where: str, expected: str) -> np.ndarray:
    """A list of numbers, or of equally long lists of numbers, as a finite float array."""
    ndim, probe = 0, value
    while isinstance(probe, list):
        ndim += 1
        if ndim > MAX_ARRAY_NDIM:
            raise ConfigurationError(f"{where}: at most {MAX_ARRAY_NDIM} nested lists (a matrix), got {_shown(value)}")
        if not probe:
            break
        probe = probe[0]
    rows = value if ndim == 2 else [value]
    if ndim == 2:
        if not all(isinstance(r, list) for r in rows):
            raise ConfigurationError(expected)
        if len({len(r) for r in rows}) > 1:
            raise ConfigurationError(f"{where}: rows of unequal lengths, got {_shown(value)}")
    flat = [x for r in rows for x in r]
    if not all(isinstance(x, Real) and not isinstance(x, bool) for x in flat):
        raise ConfigurationError(expected)
    try:
        arr = np.array(value, dtype=float)
    except OverflowError:  # an integer beyond float range
        arr = np.array([math.inf])
    if not np.all(np.isfinite(arr)):
        raise ConfigurationError(f"{where}: values must be finite, got {_shown(value)}")
    return arr


def scenario_to_dict(scenario: Scenario, strict: bool = True) -> dict:
    """The scenario as plain data (JSON- and TOML-safe); a run without a law has ``law = "none"``.

    Parameters
    ----------
    scenario : Scenario
    strict : bool
        False: describe parts that cannot be read back (a callable disturbance) by their repr
        instead of refusing them.

    Returns
    -------
    dict

    Raises
    ------
    ConfigurationError
        ``strict`` and a part that cannot be written.
    """
    out = {}
    for f in dataclasses.fields(Scenario):
        if not f.init:
            continue
        value = getattr(scenario, f.name)
        if f.name == "law" and value is None:
            out["law"] = "none"
        elif f.name == "robot":
            if strict and not isinstance(value, str):
                _check_loads_by_name(value)
            out["robot"] = scenario.robot_name  # a loaded Robot is written by the name it loads by
        elif value is not None:
            out[f.name] = _plain(value, strict)
    return out


def _check_loads_by_name(robot) -> None:
    """Refuse a Robot that its name does not load again (one changed in Python, e.g. a payload
    added): a file naming it would silently run another robot."""
    from inertial_dr.sim.loop import robot_for

    try:
        loaded = robot_for(Scenario(duration_s=1.0, robot=robot.name))
    except ConfigurationError:
        loaded = None
    same = loaded is not None and loaded.model.nq == robot.model.nq and all(
        np.isclose(a.mass, b.mass) and np.allclose(a.lever, b.lever)
        for a, b in zip(loaded.model.inertias, robot.model.inertias))
    if not same:
        raise ConfigurationError(f"the scenario's robot {robot.name!r} was changed after loading (its name loads "
                                 "another model): a scenario file can name only robots that load by name")


def scenario_from_dict(data: dict) -> Scenario:
    """The Scenario a dict of [`scenario_to_dict`][inertial_dr.sim.scenario_file.scenario_to_dict] describes (validated as any Scenario).

    Parameters
    ----------
    data : dict

    Returns
    -------
    Scenario

    Raises
    ------
    ConfigurationError
        Not a dict, unknown fields, no ``duration_s``, a value of the wrong type, or an
        invalid part or field.
    """
    if not isinstance(data, dict):
        raise ConfigurationError(f"a scenario must be a table, got {type(data).__name__}")
    names = {f.name for f in dataclasses.fields(Scenario) if f.init}
    unknown = set(data) - names
    if unknown:
        raise _no_such_fields("a scenario", unknown, names)
    if "duration_s" not in data:
        raise ConfigurationError("a scenario needs duration_s")
    hints = _field_types(Scenario)
    fields = {}
    for k, v in data.items():
        if k == "law" and v == "none":
            fields[k] = None
        elif k == "law" and v == "auto":  # the law the robot takes
            fields[k] = v
        elif k == "law" and not isinstance(v, dict):
            raise ConfigurationError(f"law: expected a KinematicLaw table, \"auto\" or \"none\", got {_shown(v)}")
        else:
            fields[k] = _typed(v, hints[k], k, 0)
    try:
        return Scenario(**fields)
    except (ConfigurationError, ShapeError) as exc:
        raise ConfigurationError(_one_line(exc)) from None


def save_scenario(scenario: Scenario, path: str | Path) -> Path:
    """Write ``scenario`` as a TOML file (atomically).

    Parameters
    ----------
    scenario : Scenario
    path : str or pathlib.Path

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ConfigurationError
        A part that cannot be written (e.g. a callable disturbance).
    """
    return atomic_write_text(path, "# inertial_dr scenario (SI units, radians)\n" + dumps(scenario_to_dict(scenario)))


def load_scenario(path: str | Path) -> Scenario:
    """Read a TOML scenario file.

    Parameters
    ----------
    path : str or pathlib.Path

    Returns
    -------
    Scenario

    Raises
    ------
    ResultFileNotFoundError
        No such file.
    ConfigurationError
        Not a file, too large or not UTF-8 ([`inertial_dr.core.inputs`][inertial_dr.core.inputs]), not TOML, nested
        too deeply, or not a valid scenario (the message names the field).
    """
    return scenario_from_dict(read_toml_file(path, "scenario file"))


def read_toml_file(path: str | Path, what: str) -> dict:
    """The tables of a TOML file the user named, read within the input limits.

    Parameters
    ----------
    path : str or pathlib.Path
    what : str
        What the file is, for the messages.

    Returns
    -------
    dict

    Raises
    ------
    ResultFileNotFoundError
        No such file.
    ConfigurationError
        Not a file, too large or not UTF-8, not TOML, or nested too deeply.
    """
    path = Path(path)
    text = read_input_text(path, what)
    deepest = max((m.group(1).count(".") for m in _HEADER.finditer(text)), default=0)
    if deepest > MAX_HEADER_KEYS:
        raise ConfigurationError(f"{path} is nested too deeply: a table header of {deepest + 1} keys "
                                 f"(at most {MAX_HEADER_KEYS + 1})")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigurationError(f"{path} is not a TOML file: {exc}") from None
    except RecursionError:  # the parser recurses once per nested array or inline table
        raise ConfigurationError(f"{path} is nested too deeply to read (arrays or inline tables)") from None


__all__ = ["DEGREES", "KINDS", "MAX_ARRAY_NDIM", "MAX_PART_DEPTH", "load_scenario", "part_from_dict",
           "part_to_dict", "save_scenario", "scenario_from_dict", "scenario_to_dict"]

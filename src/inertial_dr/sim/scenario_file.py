"""Scenario files: a [`Scenario`][inertial_dr.sim.scenario.Scenario] (its robot, base, disturbance,
law, servo gains, sensor and schedule) as plain data, and as TOML.

Every part is a frozen dataclass; it is written as a table with its class under ``kind`` and its
fields, arrays as (nested) lists of floats, so a file read back gives the same scenario bit for
bit. ``law = "none"`` is a run without a law. Only the kinds registered here can be read back
(a disturbance wrapping a Python callable cannot be written).
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

from inertial_dr.bases import disturbances as D
from inertial_dr.bases.cart import CartBase
from inertial_dr.bases.recorded import RecordedMotionBase
from inertial_dr.bases.ship import ShipBase
from inertial_dr.bases.waves import SeaState
from inertial_dr.bases.spacecraft import FreeFloatingBase, ThrusterPulse, WheelTorque
from inertial_dr.control.laws import LAWS
from inertial_dr.control.servo import PIDGains
from inertial_dr.control.velocity import BackwardDifference, KalmanVelocity, Tachometer
from inertial_dr.core.errors import ConfigurationError, ResultFileNotFoundError
from inertial_dr.core.files import atomic_write_text
from inertial_dr.core.toml_writer import dumps
from inertial_dr.sim.friction import JointFriction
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
    **{cls.__name__: cls for cls in (FreeFloatingBase, ThrusterPulse, WheelTorque, RecordedMotionBase)},
}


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


def part_from_dict(data: dict, where: str = "part"):
    """The part a dict of [`part_to_dict`][inertial_dr.sim.scenario_file.part_to_dict] describes.

    Parameters
    ----------
    data : dict
        ``{"kind": ..., field: value, ...}``; lists of numbers become float arrays, nested
        tables parts.
    where : str
        Where ``data`` sits in the file, for error messages.

    Returns
    -------
    object
        An instance of ``KINDS[data["kind"]]``.

    Raises
    ------
    ConfigurationError
        No ``kind``, an unknown kind or field, or values the part refuses.
    """
    if not isinstance(data, dict) or "kind" not in data:
        raise ConfigurationError(f"{where} must be a table with a 'kind'; got {data!r}")
    kind = data["kind"]
    if kind not in KINDS:
        raise ConfigurationError(f"{where}: unknown kind {kind!r}; kinds: {', '.join(KINDS)}")
    cls = KINDS[kind]
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = set(data) - names - {"kind"}
    if unknown:
        raise ConfigurationError(f"{where}: {kind} has no field(s) {sorted(unknown)}; fields: {sorted(names)}")
    fields = {}
    for k, v in data.items():
        if k == "kind":
            continue
        if isinstance(v, dict):
            v = part_from_dict(v, f"{where}.{k}")
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            v = tuple(part_from_dict(x, f"{where}.{k}") for x in v)
        elif isinstance(v, list):
            v = np.array(v, dtype=float)
        fields[k] = v
    try:
        return cls(**fields)
    except TypeError as exc:
        raise ConfigurationError(f"{where}: {exc}") from None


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
        Not a dict, unknown fields, no ``duration_s``, or an invalid part or field.
    """
    if not isinstance(data, dict):
        raise ConfigurationError(f"a scenario must be a table, got {type(data).__name__}")
    names = {f.name for f in dataclasses.fields(Scenario)}
    unknown = set(data) - names
    if unknown:
        raise ConfigurationError(f"a scenario has no field(s) {sorted(unknown)}; fields: {sorted(names)}")
    if "duration_s" not in data:
        raise ConfigurationError("a scenario needs duration_s")
    fields = {}
    for k, v in data.items():
        if k == "law" and v == "none":
            v = None
        elif isinstance(v, dict):
            v = part_from_dict(v, k)
        elif k == "theta0":
            v = np.array(v, dtype=float)
        fields[k] = v
    return Scenario(**fields)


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
        Not TOML, or not a valid scenario (the message names the field).
    """
    path = Path(path)
    if not path.is_file():
        raise ResultFileNotFoundError(f"no scenario file at {path}")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigurationError(f"{path} is not a TOML file: {exc}") from None
    return scenario_from_dict(data)


def with_seed(scenario: Scenario, seed: int) -> Scenario:
    """The scenario with every seed in it (random disturbances, also inside sums, and sensor
    noise) set to ``seed``.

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

    return scenario.with_(disturbance=reseed(scenario.disturbance),
                          sensor=dataclasses.replace(scenario.sensor, seed=seed))


__all__ = ["KINDS", "load_scenario", "part_from_dict", "part_to_dict", "save_scenario",
           "scenario_from_dict", "scenario_to_dict", "with_seed"]

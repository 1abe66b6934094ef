"""The scenario the options of ``simulate`` and ``view`` name, and those options given beside a
scenario file.

``--base`` puts the arm on the report's cart (a Chapter 5 ``--case``), a ship's deck in a sea
state (``--hs``, ``--tp``, ``--heading``, ..., and ``--sensor``, what the law measures the tool with,
as in ``seastate``), a free-floating microsat or spacecraft bus (an orbit
``--case``, in zero gravity) or a recorded motion (``--motion-log``). ``--robot`` names the arm (or
a URDF file); on another base it is that arm on that base (``ur5`` on the ship is ``ship_ur5``).
The law ``auto`` (the default) is chosen by the wrist of the robot on its base.

Beside ``--scenario``, an option given that sets a field of the scenario becomes the change
``--set`` would make (``--duration 2`` is ``duration_s=2``, ``--integrator rk4`` is
``integrator=rk4``, ``--heading 90`` is ``base.sea.heading_deg=90``),
read and checked as the file is; an option that chooses how a scenario is built (``--base``,
``--case``, ``--motion-log``, ``--strength``) is refused, as is one for another base.
"""

from __future__ import annotations

from pathlib import Path

from inertial_dr.cli.options import BASE_KINDS, CART_CASE, SHIP_DURATION_S, given, law_from_args
from inertial_dr.core.errors import ConfigurationError

#: The options that choose how a scenario is built (refused beside a scenario file).
BUILD_OPTIONS = ("base", "case", "motion_log", "strength")
#: The options that set one field of a ship's or a motion log's base: option → (path, base kinds).
BASE_FIELD_OPTIONS = {
    "hs": ("base.sea.hs_m", ("ship",)),
    "tp": ("base.sea.tp_s", ("ship",)),
    "heading": ("base.sea.heading_deg", ("ship",)),
    "gamma": ("base.sea.gamma", ("ship",)),
    "spreading": ("base.sea.spreading_s", ("ship",)),
    "directions": ("base.sea.n_directions", ("ship",)),
    "frequencies": ("base.sea.n_frequencies", ("ship",)),
    "vessel": ("base.vessel", ("ship",)),
    "deck_position": ("base.deck_position_m", ("ship", "recorded")),
    "ramp": ("base.ramp_s", ("ship",)),
}


def _flag(dest: str) -> str:
    return "--" + dest.replace("_", "-")


def _other_base(dest: str, kinds: tuple, kind: str) -> ConfigurationError:
    """The refusal of an option of the bases ``kinds`` given for a run on a ``kind`` base."""
    names = " or ".join(b for b, (k, _) in BASE_KINDS.items() if k in kinds)
    return ConfigurationError(f"{_flag(dest)} is an option of --base {names}; this run's base is {_base_named(kind)}")


def _base_named(kind: str) -> str:
    """A base kind as --base names it (a spacecraft kind is either bus)."""
    return {"recorded": "log"}.get(kind, kind)


def mount_of(name: str) -> str:
    """The base a robot name stands on: ``"ship_ur5"`` → ``"ship"``; ``"ur5"``, ``"cart_ur5"``,
    ``"cart_puma"`` and a URDF file (which describes its own) → ``"cart"``.

    Parameters
    ----------
    name : str

    Returns
    -------
    str
    """
    from inertial_dr.robots.loading import arm_name, registered_name

    full, arm = registered_name(name), arm_name(name)
    return full[: -len(arm) - 1] if full != arm else "cart"


def robot_on(name: str, mount: str) -> str:
    """The name of the robot ``name``'s arm on the mount ``mount`` (a base of ``arms.MOUNTS``).

    Parameters
    ----------
    name : str
        ``cart_puma``, an example-robot-data arm, such a robot on a base (``microsat_ur5``), or a
        URDF path.
    mount : str
        ``"cart"``, ``"ship"``, ``"microsat"`` or ``"spacecraft"``.

    Returns
    -------
    str
        The registered name: ``"cart_ur5"`` on the cart, ``"<mount>_<arm>"`` on another base (a
        URDF file stands on the cart as its file says, on another base as ``"<mount>_<path>"``).
    """
    from inertial_dr.robots.loading import arm_name, registered_name

    arm = arm_name(name)
    return registered_name(arm if mount == "cart" else f"{mount}_{arm}")


def base_field_overrides(args, scenario) -> list[tuple[str, object]]:
    """The changes the base options given (not None) make to ``scenario``'s base, as
    (path, value) for [`with_overrides`][inertial_dr.sim.scenario_overrides.with_overrides].

    Parameters
    ----------
    args : argparse.Namespace
    scenario : Scenario

    Returns
    -------
    list of (str, object)

    Raises
    ------
    ConfigurationError
        An option given for a base the scenario does not have.
    """
    kind, out = scenario.base.kind, []
    for dest, (path, kinds) in BASE_FIELD_OPTIONS.items():
        value = getattr(args, dest)
        if value is None:
            continue
        if kind not in kinds:
            raise _other_base(dest, kinds, kind)
        out.append((path, value))
    if args.spreading is not None and args.directions is None:  # a spread sea needs its directions, a long-crested one
        directions = scenario.base.sea.n_directions
        if args.spreading == 0 or directions == 1:
            from inertial_dr.bases.waves import WIND_SEA_DIRECTIONS

            out.append(("base.sea.n_directions", 1 if args.spreading == 0 else WIND_SEA_DIRECTIONS))
    return out


def sensor_overrides(args, scenario) -> list[tuple[str, object]]:
    """The change ``--sensor`` makes to a ship run's sensor (none when not given), as
    (path, value) for [`with_overrides`][inertial_dr.sim.scenario_overrides.with_overrides]: the sensor
    ``seastate --sensor`` names ([`sensor_named`][inertial_dr.studies.seastate.cells.sensor_named]).

    Parameters
    ----------
    args : argparse.Namespace
    scenario : Scenario

    Returns
    -------
    list of (str, object)

    Raises
    ------
    ConfigurationError
        ``--sensor`` on a base that is not a ship.
    """
    if args.sensor is None:
        return []
    if scenario.base.kind != "ship":
        raise _other_base("sensor", ("ship",), scenario.base.kind)
    from inertial_dr.sim.scenario_file import part_to_dict
    from inertial_dr.studies.seastate.cells import sensor_named

    return [("sensor", part_to_dict(sensor_named(args.sensor, scenario.sensor.seed)))]


def _field_overrides(args, scenario) -> list[tuple[str, object]]:
    """The changes the options given that set a field (robot, law, servo, integrator, duration,
    the base's fields) make to ``scenario``."""
    from inertial_dr.sim import load_cached
    from inertial_dr.sim.scenario_file import part_to_dict

    out = []
    robot = scenario.robot_name
    if given(args, "robot"):
        robot = robot_on(args.robot, mount_of(robot))
        out.append(("robot", robot))
    if given(args, "law") or args.no_rejection:
        law = law_from_args(args, "none" if args.no_rejection else None, robot=load_cached(robot))
        out.append(("law", "none" if law is None else part_to_dict(law)))
    else:
        out += [(f"law.{name}", value) for name, value in (("Kc", args.kc), ("sigma_min", args.sigma_min))
                if value is not None]
    if given(args, "servo_inertia"):
        out.append(("servo_inertia", args.servo_inertia))
    for dest, path in (("integrator", "integrator"), ("duration", "duration_s")):
        if getattr(args, dest) is not None:
            out.append((path, getattr(args, dest)))
    return out + base_field_overrides(args, scenario) + sensor_overrides(args, scenario)


def overrides_from_args(args, scenario) -> list[tuple[str, object]]:
    """The options given beside a scenario file, as the changes they make to it.

    Parameters
    ----------
    args : argparse.Namespace
        The ``simulate`` options.
    scenario : Scenario
        The file's scenario.

    Returns
    -------
    list of (str, object)
        (path, value) pairs for [`with_overrides`][inertial_dr.sim.scenario_overrides.with_overrides].

    Raises
    ------
    ConfigurationError
        An option that chooses how a scenario is built (the file has), or one for another base.
    """
    for dest in BUILD_OPTIONS:
        if getattr(args, dest) is not None:
            raise ConfigurationError(f"{_flag(dest)} does not apply beside --scenario, whose file has chosen it; "
                                     "change the file's fields with --set path.to.field=value")
    return _field_overrides(args, scenario)


def scenario_from_args(args):
    """The Scenario the options name (see the module note), without a scenario file.

    Parameters
    ----------
    args : argparse.Namespace
        The options of [`add_scenario_arguments`][inertial_dr.cli.options.add_scenario_arguments].

    Returns
    -------
    Scenario

    Raises
    ------
    ConfigurationError
        A case of another base, a log base without its log, a robot or law the base refuses, or
        a value its part refuses.
    """
    import math

    from inertial_dr.sim import Scenario, load_cached
    from inertial_dr.sim.scenario_overrides import with_overrides
    from inertial_dr.studies.cirsse130 import cases as X
    from inertial_dr.studies.orbit import cases as orbit

    base = args.base or "cart"
    kind, mount = BASE_KINDS[base]
    if args.strength is not None and kind != "spacecraft":
        raise ConfigurationError(f"--strength is an option of --base microsat or spacecraft; this run's base is {base}")
    if args.motion_log is not None and kind != "recorded":
        raise ConfigurationError(f"--motion-log is an option of --base log; this run's base is {base}")
    cases = {"cart": X.chapter5_cases(), "spacecraft": orbit.CASES}.get(kind, {})
    if args.case is not None and args.case not in cases:
        takes = f"takes {', '.join(cases)}" if cases else "takes no --case (its motion is its case)"
        raise ConfigurationError(f"--case {args.case} is not a case of the {base} base, which {takes}")
    name = robot_on(args.robot, mount)
    robot = load_cached(name)
    law = law_from_args(args, "none" if args.no_rejection else None, robot=robot)
    loop = {"servo_inertia": args.servo_inertia, **({} if args.integrator is None else {"integrator": args.integrator})}
    common = dict(robot=name, **loop)
    if kind == "cart":
        duration = {} if args.duration is None else {"duration_s": args.duration}
        scenario = X.scenario(args.case or CART_CASE, rejection=law is not None, law=law, **common, **duration)
    elif kind == "spacecraft":  # the orbit case's actuators are sized to the robot on its bus
        scenario = orbit.orbit_scenario(robot, args.case or orbit.DEFAULT_CASE, law,
                                        orbit.DEFAULT_DURATION_S if args.duration is None else args.duration,
                                        strength=1.0 if args.strength is None else args.strength, **loop)
    elif kind == "ship":
        from inertial_dr.bases.ship import ShipBase

        scenario = Scenario(duration_s=SHIP_DURATION_S if args.duration is None else args.duration, base=ShipBase(),
                            law=law, **common)
    else:
        from inertial_dr.bases.recorded import RecordedMotionBase

        if args.motion_log is None:
            raise ConfigurationError("--base log needs --motion-log FILE.csv (columns t,x,y,z,roll,pitch,yaw)")
        log = RecordedMotionBase(args.motion_log)
        scenario = Scenario(duration_s=log.max_duration_s if args.duration is None else args.duration, base=log,
                            law=law, name=f"log {Path(args.motion_log).name}", **common)
    changes = base_field_overrides(args, scenario) + sensor_overrides(args, scenario)
    if changes:
        scenario = with_overrides(scenario, changes, rename=False)
    if kind == "ship":
        sea = scenario.base.sea
        scenario = scenario.with_(name=f"ship Hs {sea.hs_m:g} m Tp {sea.tp_s:g} s heading "
                                       f"{math.degrees(sea.heading_rad):g} deg")
    return scenario


def scenario_for_simulate(args):
    """The scenario ``simulate`` runs: its file changed by the options beside it, or the one the
    options name, then changed by each ``--set`` and given the ``--seed``; its name says what
    changed.

    Parameters
    ----------
    args : argparse.Namespace
        The ``simulate`` options.

    Returns
    -------
    Scenario

    Raises
    ------
    ConfigurationError
        An option refused beside the file, a field set twice (by an option and by ``--set``), a
        bad ``--set`` key or value (read as the file is), or a bad scenario.
    """
    from inertial_dr.sim.scenario_file import load_scenario
    from inertial_dr.sim.scenario_overrides import parse_override, renamed, with_overrides, with_seed

    sets = [parse_override(text) for text in args.set or ()]
    if args.scenario:
        scenario = load_scenario(args.scenario)
        scenario = with_overrides(scenario, overrides_from_args(args, scenario) + sets)
    else:
        scenario = scenario_from_args(args)
        by_options = {path for path, _ in _field_overrides(args, scenario)}
        twice = [path for path, _ in sets if path.strip() in by_options]
        if twice:
            raise ConfigurationError(f"{twice[0].strip()} is set twice, by an option and by --set: give it once")
        if sets:
            scenario = with_overrides(scenario, sets)
    if args.seed is not None:
        scenario = with_seed(scenario, args.seed)
        scenario = scenario.with_(name=renamed(scenario.name, [f"seed={args.seed}"]))
    return scenario

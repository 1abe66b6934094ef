"""The option vocabulary of the ``inertial-dr`` commands, each option defined once: ``--out DIR``
(every command's output folder, ``out/<command>`` by default), ``--robot`` (a registered name or a
URDF path), ``--law`` and ``--case`` (one name, or several where a command takes several: comma-
separated or repeated), ``--servo-inertia auto|diagonal|full``, ``--integrator``, the base and
sea-state options of a run; the old spellings still read for one deprecation period, with a
warning; whether an option was given ([`given`][inertial_dr.cli.options.given]); the types of
path, positive-number and frame-rate options; the version line. tests/test_cli_vocabulary.py holds
every command to it. [`scenarios`][inertial_dr.cli.scenarios] reads the scenario options."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from inertial_dr.control.laws import DEFAULT_SIGMA_MIN

#: ``--servo-inertia``'s choices; ``auto`` is the scenario's own choice.
SERVO_INERTIA_CHOICES = ("auto", "diagonal", "full")


def positive_float(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def file_path(text: str) -> str:
    """The type of every option naming a file or folder: an empty (or blank) path is refused,
    rather than read as the current folder, or as no file at all."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"expected a file path, got {text!r}")
    return text


def robot_spec(text: str) -> str:
    """The type of ``--robot``: a registered robot name, kept as its registered name (``ur5`` is
    ``cart_ur5``, as every output names it), or a URDF path."""
    from inertial_dr.robots.loading import registered_name

    return registered_name(file_path(text))


def frame_rate(text: str) -> float:
    """A playback frame rate within the viewer's bounds (frames per second)."""
    from inertial_dr.viz.viewer.playback import FPS_RANGE

    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not FPS_RANGE[0] <= value <= FPS_RANGE[1]:
        raise argparse.ArgumentTypeError(
            f"must be between {FPS_RANGE[0]:g} and {FPS_RANGE[1]:g} frames per second, got {text}")
    return value


def warn_deprecated(old: str, new: str) -> None:
    """The one line an old spelling prints on stderr (it still works for one deprecation period)."""
    print(f"inertial-dr: warning: {old} is deprecated: {new}", file=sys.stderr)


def given(args, dest: str) -> bool:
    """Whether the option that stores into ``dest`` was given on the command line, rather than
    left at its default (beside a scenario file, a given option changes the file's scenario).

    Parameters
    ----------
    args : argparse.Namespace
    dest : str
        The option's place in ``args`` (``"servo_inertia"`` for ``--servo-inertia``).

    Returns
    -------
    bool
    """
    return hasattr(args, _given_key(dest))


def _given_key(dest: str) -> str:
    return f"_given_{dest}"


class Given(argparse.Action):
    """Stores an option's one value and records that it was given ([`given`][inertial_dr.cli.options.given])."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, values)
        setattr(namespace, _given_key(self.dest), True)


class GivenFlag(Given):
    """A flag (``store_true``) that records that it was given ([`given`][inertial_dr.cli.options.given])."""

    def __init__(self, option_strings, dest, default=False, **kwargs):
        super().__init__(option_strings, dest, nargs=0, default=default, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        super().__call__(parser, namespace, True, option_string)


class _NameChoices(list):
    """Choices that hold a comma-separated list of theirs too (argparse checks a value with ``in``;
    completion scripts list the names)."""

    def __contains__(self, value) -> bool:
        return all(list.__contains__(self, n) for n in str(value).split(",") if n)


class Names(argparse.Action):
    """One name, or (``many``) several: comma-separated, space-separated or repeated; each is
    checked against ``choices``. Where one makes sense, several are refused in one line."""

    def __init__(self, option_strings, dest, many: bool = False, choices=None, noun: str = "name",
                 deprecated_for: str | None = None, **kwargs):
        self.many, self.noun, self.deprecated_for = many, noun, deprecated_for
        choices = None if choices is None else _NameChoices(choices)
        super().__init__(option_strings, dest, nargs="+" if many else None, choices=choices, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        if self.deprecated_for:
            warn_deprecated(option_string, f"use {self.deprecated_for}")
        new = [n for v in (values if self.many else [values]) for n in v.split(",") if n]
        names = getattr(namespace, _given_key(self.dest), []) + new
        if not self.many and len(names) != 1:
            raise argparse.ArgumentError(self, f"takes one {self.noun} here, got {', '.join(names) or 'none'}")
        setattr(namespace, _given_key(self.dest), names)
        setattr(namespace, self.dest, names if self.many else names[0])


class _Deprecated(argparse.Action):
    """An old option's spelling: stores into the new option's place, with a warning."""

    def __init__(self, option_strings, dest, new: str = "", **kwargs):
        self.new = new
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        warn_deprecated(option_string, f"use {self.new}")
        setattr(namespace, self.dest, values)
        setattr(namespace, _given_key(self.dest), True)


def add_deprecated_option(p: argparse.ArgumentParser, old: str, new: str, **kwargs) -> None:
    """``old``, hidden from --help, read as ``new`` (whose place it stores into) with a warning."""
    p.add_argument(old, dest=new.lstrip("-").replace("-", "_"), action=_Deprecated, new=new, help=argparse.SUPPRESS,
                   default=argparse.SUPPRESS, **kwargs)


def add_names_argument(p: argparse.ArgumentParser, option: str, choices, *, many: bool, default, help: str,
                       noun: str, deprecated: str | None = None) -> None:
    """An option taking names from ``choices`` (``--law``, ``--case``), and its deprecated
    spelling ``deprecated`` (hidden from --help)."""
    metavar = noun.upper()
    p.add_argument(option, action=Names, many=many, choices=choices, noun=noun, default=default, metavar=metavar,
                   help=help + ("; several: comma-separated or repeated" if many else ""))
    if deprecated:
        p.add_argument(deprecated, dest=option.lstrip("-").replace("-", "_"), action=Names, many=many,
                       choices=choices, noun=noun, default=argparse.SUPPRESS, deprecated_for=option,
                       help=argparse.SUPPRESS)


def add_law_argument(p: argparse.ArgumentParser, *, many: bool = False, with_none: bool = True,
                     with_auto: bool = True, default="auto", help: str | None = None,
                     deprecated: str | None = None) -> None:
    """``--law``: a law name (``auto``: the robot's own, [`law_named`][inertial_dr.control.laws.law_named]), or several."""
    from inertial_dr.control.laws import LAWS

    choices = (["auto"] if with_auto else []) + list(LAWS) + (["none"] if with_none else [])
    text = help or ("kinematic law" + ("s" if many else "") + " (default auto: jddag for a spherical wrist, "
                    "jdagger otherwise" + ("; none: off)" if with_none else ")"))
    add_names_argument(p, "--law", choices, many=many, default=default, help=text, noun="law", deprecated=deprecated)


def add_case_argument(p: argparse.ArgumentParser, cases, *, many: bool = False, default=None, help: str,
                      deprecated: str | None = None) -> None:
    """``--case``: one of the study's cases, or several."""
    add_names_argument(p, "--case", list(cases), many=many, default=default, help=help, noun="case",
                       deprecated=deprecated)


def add_robot_argument(p: argparse.ArgumentParser, default: str = "cart_puma", carried: str = "on the cart") -> None:
    """``--robot``: a registered name or a URDF path."""
    p.add_argument("--robot", action=Given, type=robot_spec, default=default, metavar="NAME_OR_URDF",
                   help=f"the robot {carried}: cart_puma (the bundled PUMA 560), an example-robot-data arm (ur5, "
                        f"panda, ...) or a URDF file (default {default})")


def add_servo_inertia_argument(p: argparse.ArgumentParser) -> None:
    """``--servo-inertia``, on every command that runs the closed loop."""
    p.add_argument("--servo-inertia", action=Given, default="auto", choices=SERVO_INERTIA_CHOICES,
                   help="the arm servo scales by diag M (Eq. 4.1) or the full arm inertia; auto (default): diag M "
                        "where its sampled loop is stable, otherwise full (the choice is printed)")


def add_out_argument(p: argparse.ArgumentParser, command: str, *, file_name: str | None = None,
                     default: str | None = None) -> None:
    """``--out DIR``: the command's output folder (default ``out/<command>``); a command that
    writes one file writes ``DIR/<file_name>`` ([`out_file`][inertial_dr.cli.options.out_file])."""
    default = default or f"out/{command}"
    p.add_argument("--out", type=file_path, default=default, metavar="DIR",
                   help=f"output folder (default {default})" + (f"; writes DIR/{file_name}" if file_name else ""))


def out_file(out: str, file_name: str) -> Path:
    """The file a one-file command writes: ``out/file_name``; an ``--out`` that names a file of
    that kind (the old spelling, not a folder) is that file, with a deprecation warning."""
    path = Path(out)
    if path.suffix.lower() == Path(file_name).suffix.lower() and not path.is_dir():
        warn_deprecated(f"--out {out}", f"--out takes a folder (--out {path.parent} writes "
                                        f"{path.parent / file_name})")
        return path
    return path / file_name


def add_robot_law_arguments(p: argparse.ArgumentParser, with_none: bool = True, with_kc: bool = True,
                            carried: str = "on the cart") -> None:
    """The options that pick a robot and a law with its gains (simulate, view, stability, sweep)."""
    add_robot_argument(p, carried=carried)
    add_law_argument(p, with_none=with_none)
    if with_kc:
        p.add_argument("--kc", type=float, default=None, help="scalar gain k_c (K_c = k_c I; default 1)")
    p.add_argument("--sigma-min", type=float, default=None,
                   help=f"singular-value threshold (default {DEFAULT_SIGMA_MIN:g})")


def law_from_args(args, law_name: str | None = None, with_kc: bool = True, robot=None):
    """The law the options name (None for "none"); "auto" is the own law of ``robot`` (default:
    the one --robot names)."""
    from inertial_dr.control.laws import law_named
    from inertial_dr.sim import load_cached

    gains = {k: v for k, v in (("Kc", args.kc if with_kc else None), ("sigma_min", args.sigma_min)) if v is not None}
    name = law_name or args.law
    if name != "auto":
        robot = None
    elif robot is None:
        robot = load_cached(args.robot)
    return law_named(name, robot, **gains)


def add_integrator_argument(p: argparse.ArgumentParser, own: str | None = None) -> None:
    """``--integrator``: the runs' integration scheme.

    Parameters
    ----------
    p : argparse.ArgumentParser
    own : str, optional
        What the default (None) means where the runs have their own scheme (e.g. a calibrated
        testbed's); without it the default is ``DEFAULT_INTEGRATOR``.
    """
    from inertial_dr.sim.integrators import DEFAULT_INTEGRATOR, INTEGRATORS

    default = f"default: {own}" if own else f"default {DEFAULT_INTEGRATOR}: one RK4 step from event to event"
    p.add_argument("--integrator", default=None if own else DEFAULT_INTEGRATOR, choices=INTEGRATORS,
                   help=f"integration scheme ({default}; semi_implicit_euler: the report's, a step per 0.3 ms tick)")


#: The bases `simulate` and `view` put the arm on (--base; see [`scenarios`][inertial_dr.cli.scenarios]):
#: each one's kind ([`Base.kind`][inertial_dr.bases.base.Base]) and the mount its robot stands on
#: (``load_robot``'s ``base``).
BASE_KINDS = {"cart": ("cart", "cart"), "ship": ("ship", "ship"), "microsat": ("spacecraft", "microsat"),
              "spacecraft": ("spacecraft", "spacecraft"), "log": ("recorded", "ship")}
#: A run's defaults where its options give none: the cart's Chapter 5 case, a ship run's length (s).
CART_CASE = "sine_10deg_16s"
SHIP_DURATION_S = 60.0


def add_ship_arguments(p: argparse.ArgumentParser, several: bool) -> None:
    """The sea state, the vessel and where the arm stands on it: several Hs, Tp and headings for
    a map (`seastate`), one of each for a run (`simulate --base ship`, where an option not given
    leaves the ship's default, as its help says)."""
    from inertial_dr.bases.ship import DEFAULT_DECK_POSITION_M
    from inertial_dr.bases.waves import WIND_SEA_COS_N, WIND_SEA_DIRECTIONS, WIND_SEA_SPREADING_S

    def default(value):  # a run's None: not given (read by cli.scenarios)
        return value if several else None

    many = {"nargs": "+"} if several else {}
    p.add_argument("--hs", action=Given, type=positive_float, default=default([1.0, 2.0, 3.0]), **many,
                   help="significant wave heights (m)" if several else "significant wave height (m, default 2)")
    p.add_argument("--tp", action=Given, type=positive_float, default=default([6.0, 8.0, 10.0]), **many,
                   help="peak periods (s)" if several else "peak period (s, default 8)")
    p.add_argument("--heading", action=Given, type=float, default=default([180.0]), **many,
                   help=("wave directions" if several else "the waves' direction") + " of travel relative to the bow "
                        "(deg, taken modulo 360; 180 head seas" + ("" if several else ", the default") + ", 90 beam "
                        "seas to port)")
    p.add_argument("--gamma", action=Given, type=float, default=default(3.3),
                   help="JONSWAP peak enhancement (default 3.3; 1: Pierson-Moskowitz)")
    if several:
        p.add_argument("--spreading", action=Given, type=float, default=None, metavar="S",
                       help=f"cos-2s directional spreading exponent (default {WIND_SEA_SPREADING_S:.3g}: short-crested, "
                            f"the directional spread of a cos^{WIND_SEA_COS_N:g} wind sea; 0: long-crested)")
        p.add_argument("--long-crested", action=GivenFlag,
                       help="long-crested seas, one direction (the same as --spreading 0)")
    else:
        p.add_argument("--spreading", action=Given, type=float, default=None, metavar="S",
                       help="cos-2s directional spreading exponent (default 0: long-crested)")
    p.add_argument("--directions", action=Given, type=int, default=None,
                   help=f"directions of a spread sea (odd, default {WIND_SEA_DIRECTIONS})")
    p.add_argument("--frequencies", action=Given, type=int, default=default(200), help="frequency components (default 200)")
    p.add_argument("--vessel", action=Given, type=file_path, default=default("supply"), metavar="NAME_OR_CSV",
                   help="RAO table (default supply: MSS supply vessel)")
    deck = " ".join(f"{x:g}" for x in DEFAULT_DECK_POSITION_M)
    p.add_argument("--deck-position", action=Given, type=float, nargs=3, default=default(list(DEFAULT_DECK_POSITION_M)),
                   metavar=("X", "Y", "Z"),
                   help="the arm's mount from the motion centre, ship axes x fwd, y port, z up (m; default "
                        + (deck if several else f"{deck} on a ship, 0 0 0 on a motion log's reference point") + ")")
    p.add_argument("--ramp", action=Given, type=positive_float, default=default(20.0),
                   help="the sea's smooth start" + (", not scored" if several else "") + " (s, default 20)")


def add_sensor_argument(p: argparse.ArgumentParser, default: str | None, where: str = "") -> None:
    """--sensor: what the law measures the tool with, by the names of
    [`SEASTATE_SENSORS`][inertial_dr.studies.seastate.cells.SEASTATE_SENSORS] (`seastate`'s map,
    `simulate --base ship`'s run; None: the scenario's own, the perfect sensor)."""
    from inertial_dr.studies.seastate.cells import PERFECT, SEASTATE_SENSORS

    p.add_argument("--sensor", action=Given, default=default, choices=SEASTATE_SENSORS,
                   help=f"{where}what the law measures the tool with (default {default or PERFECT}): a motion "
                        "reference unit on the deck with the arm encoders (mru5, mru5plus, mru3: Kongsberg Seatex "
                        "datasheets), or perfect (the tool's true pose)")


def add_strength_argument(p: argparse.ArgumentParser, default: float | None = 1.0) -> None:
    """--strength: the scale of an orbit case's bus actuators (`space`, `simulate` on a bus)."""
    p.add_argument("--strength", type=float, default=default,
                   help="scale the bus actuators' torque or force (default 1)")


def add_scenario_arguments(p: argparse.ArgumentParser) -> None:
    """The options that pick a robot, a law, a base and its case (shared by `simulate` and `view`).
    An option given is told apart from its default ([`given`][inertial_dr.cli.options.given], or
    None where the default depends on the base or the scenario), so that one given beside a
    scenario file changes it ([`scenarios`][inertial_dr.cli.scenarios] applies the defaults the
    help states)."""
    from inertial_dr.sim.integrators import DEFAULT_INTEGRATOR
    from inertial_dr.studies.cirsse130.cases import chapter5_cases
    from inertial_dr.studies.orbit.cases import CASES, DEFAULT_CASE

    add_robot_law_arguments(p, carried="on --base (the cart by default)")
    add_case_argument(p, [*chapter5_cases(), *CASES],
                      help=f"on the cart a Chapter 5 experiment (default {CART_CASE}); on a bus an orbit case "
                           f"(default {DEFAULT_CASE})")
    p.add_argument("--base", default=None, choices=list(BASE_KINDS),
                   help="what the arm stands on: the report's cart (default), a ship's deck in a sea state (--hs, "
                        "--tp, --heading, ...), a free-floating microsat or spacecraft bus (an orbit --case), or a "
                        "recorded motion (log, from --motion-log)")
    p.add_argument("--no-rejection", action="store_true", help="the same as --law none")
    add_servo_inertia_argument(p)
    add_integrator_argument(p, own=f"the scenario's own, {DEFAULT_INTEGRATOR} unless its file says otherwise")
    p.add_argument("--duration", type=float, default=None,
                   help=f"the run length (s; default: the case's, {SHIP_DURATION_S:g} on a ship, the motion log's "
                        "length)")
    p.add_argument("--motion-log", type=file_path, default=None, metavar="FILE.csv",
                   help="--base log: the 6-DOF motion log, CSV with columns t,x,y,z,roll,pitch,yaw (s, m, rad; or "
                        "roll_deg, pitch_deg, yaw_deg)")
    add_ship_arguments(p, several=False)
    add_sensor_argument(p, None, where="--base ship: ")
    add_strength_argument(p, default=None)


def servo_inertia_line(scenario) -> str | None:
    """The line that says what ``servo_inertia="auto"`` chose for ``scenario`` (None where it was
    given, or for no scenario)."""
    from inertial_dr.sim import robot_for
    from inertial_dr.sim.servo_setup import choose_servo_inertia

    if scenario is None or scenario.servo_inertia != "auto":
        return None
    choice, reason = choose_servo_inertia(robot_for(scenario), scenario)
    return f"servo inertia: {choice} (auto: {reason})"


def say_servo_inertia(scenario) -> None:
    """Print [`servo_inertia_line`][inertial_dr.cli.options.servo_inertia_line], where there is one."""
    line = servo_inertia_line(scenario)
    if line:
        print(line, flush=True)


def version_text() -> str:
    """The version, and whether J‡ runs compiled (numba) or falls back to numpy."""
    from inertial_dr import __version__
    from inertial_dr.core.provenance import package_version
    from inertial_dr.inverses.fast import numba_available

    kernels = f"yes (numba {package_version('numba')})" if numba_available() else "no (numba missing; J‡ runs in numpy)"
    return f"inertial-dr {__version__}; compiled J‡ kernels: {kernels}"

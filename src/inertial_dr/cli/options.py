"""What the ``inertial-dr`` commands share: the robot, law, base, sea-state and scenario options
and the law's reading, the types of path, positive-number and frame-rate options, the version
line. [`scenarios`][inertial_dr.cli.scenarios] reads the scenario options."""

from __future__ import annotations

import argparse
import math

from inertial_dr.control.laws import DEFAULT_SIGMA_MIN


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


def add_robot_law_arguments(p: argparse.ArgumentParser, with_none: bool = True, with_kc: bool = True) -> None:
    """The options that pick a robot and a law with its gains (simulate, view, stability, sweep)."""
    from inertial_dr.control.laws import LAWS

    p.add_argument("--robot", default="cart_puma", metavar="NAME_OR_URDF",
                   help="the bundled cart_puma (default), an example-robot-data arm on the cart, or a URDF file")
    p.add_argument("--law", default="auto", choices=["auto", *LAWS] + (["none"] if with_none else []),
                   help="kinematic law (default auto: jddag for a spherical wrist, jdagger otherwise"
                   + ("; none: off)" if with_none else ")"))
    if with_kc:
        p.add_argument("--kc", type=float, default=None, help="scalar gain k_c (K_c = k_c I; default 1)")
    p.add_argument("--sigma-min", type=float, default=None,
                   help=f"singular-value threshold (default {DEFAULT_SIGMA_MIN:g})")


def law_from_args(args, law_name: str | None = None, with_kc: bool = True, robot=None):
    """The law the options name (None for "none"); "auto" (or no --law) picks by the wrist of
    ``robot`` (default: the one --robot names)."""
    from inertial_dr.control.laws import default_law, law_by_name
    from inertial_dr.sim import robot_for
    from inertial_dr.sim.scenario import Scenario

    gains = {k: v for k, v in (("Kc", args.kc if with_kc else None), ("sigma_min", args.sigma_min)) if v is not None}
    name = law_name or args.law or "auto"
    if name == "auto":
        return default_law(robot or robot_for(Scenario(duration_s=1.0, robot=args.robot)), **gains)
    return law_by_name(name, **gains)


#: The bases `simulate` and `view` put the arm on (--base; see [`scenarios`][inertial_dr.cli.scenarios]):
#: each one's kind ([`Base.kind`][inertial_dr.bases.base.Base]) and the mount its robot stands on
#: (``load_robot``'s ``base``).
BASE_KINDS = {"cart": ("cart", "cart"), "ship": ("ship", "ship"), "microsat": ("spacecraft", "microsat"),
              "spacecraft": ("spacecraft", "spacecraft"), "log": ("recorded", "ship")}
#: The directions of a spread sea when none are given.
SPREAD_DIRECTIONS = 15
#: A run's defaults where its options give none: the cart's Chapter 5 case, a ship run's length (s).
CART_CASE = "sine_10deg_16s"
SHIP_DURATION_S = 60.0


def add_ship_arguments(p: argparse.ArgumentParser, several: bool) -> None:
    """The sea state, the vessel and where the arm stands on it: several Hs, Tp and headings for
    a map (`seastate`), one of each for a run (`simulate --base ship`, where an option not given
    leaves the ship's default, as its help says)."""
    from inertial_dr.bases.ship import DEFAULT_DECK_POSITION_M

    def default(value):  # a run's None: not given (read by cli.scenarios)
        return value if several else None

    many = {"nargs": "+"} if several else {}
    p.add_argument("--hs", type=positive_float, default=default([1.0, 2.0, 3.0]), **many,
                   help="significant wave heights (m)" if several else "significant wave height (m, default 2)")
    p.add_argument("--tp", type=positive_float, default=default([6.0, 8.0, 10.0]), **many,
                   help="peak periods (s)" if several else "peak period (s, default 8)")
    p.add_argument("--heading", type=float, default=default([180.0]), **many,
                   help=("wave directions" if several else "the waves' direction") + " of travel relative to the bow "
                        "(deg, taken modulo 360; 180 head seas" + ("" if several else ", the default") + ", 90 beam "
                        "seas to port)")
    p.add_argument("--gamma", type=float, default=default(3.3),
                   help="JONSWAP peak enhancement (default 3.3; 1: Pierson-Moskowitz)")
    p.add_argument("--spreading", type=float, default=default(0.0), metavar="S",
                   help="cos-2s directional spreading exponent (default 0: long-crested)")
    p.add_argument("--directions", type=int, default=default(SPREAD_DIRECTIONS),
                   help=f"directions of a spread sea (odd, default {SPREAD_DIRECTIONS})")
    p.add_argument("--frequencies", type=int, default=default(200), help="frequency components (default 200)")
    p.add_argument("--vessel", type=file_path, default=default("supply"), metavar="NAME_OR_CSV",
                   help="RAO table (default supply: MSS supply vessel)")
    deck = " ".join(f"{x:g}" for x in DEFAULT_DECK_POSITION_M)
    p.add_argument("--deck-position", type=float, nargs=3, default=default(list(DEFAULT_DECK_POSITION_M)),
                   metavar=("X", "Y", "Z"),
                   help="the arm's mount from the motion centre, ship axes x fwd, y port, z up (m; default "
                        + (deck if several else f"{deck} on a ship, 0 0 0 on a motion log's reference point") + ")")
    p.add_argument("--ramp", type=positive_float, default=default(20.0),
                   help="the sea's smooth start" + (", not scored" if several else "") + " (s, default 20)")


def add_strength_argument(p: argparse.ArgumentParser, default: float | None = 1.0) -> None:
    """--strength: the scale of an orbit case's bus actuators (`space`, `simulate` on a bus)."""
    p.add_argument("--strength", type=float, default=default,
                   help="scale the bus actuators' torque or force (default 1)")


def add_scenario_arguments(p: argparse.ArgumentParser) -> None:
    """The options that pick a robot, a law, a base and its case (shared by `simulate` and `view`).
    An option not given is None, so that one given beside a scenario file is told apart from a
    default ([`scenarios`][inertial_dr.cli.scenarios] applies the defaults its help states)."""
    from inertial_dr.studies.cirsse130.cases import chapter5_cases
    from inertial_dr.studies.orbit.cases import CASES, DEFAULT_CASE

    add_robot_law_arguments(p)
    p.add_argument("--base", default=None, choices=list(BASE_KINDS),
                   help="what the arm stands on: the report's cart (default), a ship's deck in a sea state (--hs, "
                        "--tp, --heading, ...), a free-floating microsat or spacecraft bus (an orbit --case), or a "
                        "recorded motion (log, from --motion-log)")
    p.add_argument("--case", default=None, choices=[*chapter5_cases(), *CASES],
                   help=f"on the cart a Chapter 5 experiment (default {CART_CASE}); on a bus an orbit case "
                        f"(default {DEFAULT_CASE})")
    p.add_argument("--no-rejection", action="store_true", help="the same as --law none")
    p.add_argument("--servo-inertia", default=None, choices=["diagonal", "full"],
                   help="the arm servo scales by diag M (Eq. 4.1, default) or the full arm inertia")
    p.add_argument("--duration", type=float, default=None,
                   help=f"the run length (s; default: the case's, {SHIP_DURATION_S:g} on a ship, the motion log's "
                        "length)")
    p.add_argument("--motion-log", type=file_path, default=None, metavar="FILE.csv",
                   help="--base log: the 6-DOF motion log, CSV with columns t,x,y,z,roll,pitch,yaw (s, m, rad; or "
                        "roll_deg, pitch_deg, yaw_deg)")
    add_ship_arguments(p, several=False)
    add_strength_argument(p, default=None)
    p.set_defaults(robot=None, law=None)


def version_text() -> str:
    """The version, and whether J‡ runs compiled (numba) or falls back to numpy."""
    from inertial_dr import __version__
    from inertial_dr.core.provenance import package_version
    from inertial_dr.inverses.fast import numba_available

    kernels = f"yes (numba {package_version('numba')})" if numba_available() else "no (numba missing; J‡ runs in numpy)"
    return f"inertial-dr {__version__}; compiled J‡ kernels: {kernels}"

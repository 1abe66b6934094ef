"""What the ``inertial-dr`` commands share: the robot, law and scenario options and their
reading, the types of path, positive-number and frame-rate options, the version line."""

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


def law_from_args(args, law_name: str | None = None, with_kc: bool = True):
    """The law the options name (None for "none"); "auto" picks by the robot's wrist."""
    from inertial_dr.control.laws import default_law, law_by_name
    from inertial_dr.sim import robot_for
    from inertial_dr.sim.scenario import Scenario

    gains = {k: v for k, v in (("Kc", args.kc if with_kc else None), ("sigma_min", args.sigma_min)) if v is not None}
    name = law_name or args.law
    if name == "auto":
        return default_law(robot_for(Scenario(duration_s=1.0, robot=args.robot)), **gains)
    return law_by_name(name, **gains)


def add_integrator_argument(p: argparse.ArgumentParser) -> None:
    """``--integrator``: the runs' integration scheme.

    Parameters
    ----------
    p : argparse.ArgumentParser
    """
    from inertial_dr.sim.integrators import DEFAULT_INTEGRATOR, INTEGRATORS

    p.add_argument("--integrator", default=DEFAULT_INTEGRATOR, choices=INTEGRATORS,
                   help=f"integration scheme (default {DEFAULT_INTEGRATOR}: one RK4 step from event to event; "
                        "semi_implicit_euler: the report's, a step per 0.3 ms tick)")


def add_scenario_arguments(p: argparse.ArgumentParser) -> None:
    """The options that pick a robot, a law and a Chapter 5 case (shared by `simulate` and `view`)."""
    from inertial_dr.studies.cirsse130.cases import chapter5_cases

    add_robot_law_arguments(p)
    p.add_argument("--case", default="sine_10deg_16s", choices=list(chapter5_cases()),
                   help="a Chapter 5 experiment (default: sine_10deg_16s)")
    p.add_argument("--no-rejection", action="store_true", help="the same as --law none")
    p.add_argument("--servo-inertia", default="diagonal", choices=["diagonal", "full"],
                   help="the arm servo scales by diag M (Eq. 4.1, default) or the full arm inertia")
    p.add_argument("--duration", type=float, default=None, help="override the run length (s)")


def scenario_from_args(args):
    """The Scenario the shared options name: a case on a robot with a law (see add_scenario_arguments)."""
    from inertial_dr.studies.cirsse130 import cases as X

    law = law_from_args(args, "none" if args.no_rejection else None)
    overrides = {"robot": args.robot, "servo_inertia": args.servo_inertia}
    if args.duration is not None:
        overrides["duration_s"] = args.duration
    return X.scenario(args.case, rejection=law is not None, law=law, **overrides)


def version_text() -> str:
    """The version, and whether J‡ runs compiled (numba) or falls back to numpy."""
    from inertial_dr import __version__
    from inertial_dr.core.provenance import package_version
    from inertial_dr.inverses.fast import numba_available

    kernels = f"yes (numba {package_version('numba')})" if numba_available() else "no (numba missing; J‡ runs in numpy)"
    return f"inertial-dr {__version__}; compiled J‡ kernels: {kernels}"

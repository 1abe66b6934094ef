"""The ``inertial-dr`` commands of the moving bases beyond the cart: a ship at sea and a spacecraft in orbit."""

from __future__ import annotations

import argparse
from pathlib import Path

from inertial_dr.control.laws import DEFAULT_SIGMA_MIN
from inertial_dr.cli.options import (add_case_argument, add_integrator_argument, add_law_argument, add_out_argument,
                                     add_robot_argument, add_sensor_argument, add_servo_inertia_argument,
                                     add_ship_arguments, add_strength_argument, file_path, positive_float,
                                     say_servo_inertia, Given)
from inertial_dr.cli.seastate_map import CELL_ERROR_EXIT, plan_map, run_map


def add_commands(sub) -> None:
    """Add the ``seastate`` and ``space`` subcommands to ``sub`` (the parser's subparsers)."""
    from inertial_dr.studies.seastate.cells import PLATFORMS

    p = sub.add_parser("seastate", help="an arm on a ship's deck in sea states: operability maps and yearly operability",
                       description="Run the arm on the deck of a vessel (RAOs: the MSS supply vessel by default) in "
                                   "JONSWAP seas over a grid of Hs x Tp x heading: per cell and law, --records "
                                   "independent records of --record s (nine of 20 min: 3 h of sea state), run as one "
                                   "batch, locally or on Dask; write DIR/operability.csv, DIR/metrics.csv, "
                                   "DIR/operability.png, DIR/convergence.png and DIR/SEASTATE.md (90 % intervals, "
                                   "what decided each cell, the yearly operability over a wave scatter diagram). "
                                   f"Exit code 0 when the maps are written, whatever the cells' outcomes; 2 on bad "
                                   f"input; {CELL_ERROR_EXIT} when a cell's record could not run (error or lost).",
                       epilog="example: inertial-dr seastate --robot cart_puma --law jddag,none --hs 1 2 3 --tp 6 8 10 "
                              "--heading 180 --out out/seastate")
    add_robot_argument(p, carried="on the deck (cart_puma: the PUMA on its locked cart)")
    add_law_argument(p, many=True, default=["auto"],
                     help="kinematic laws, one map each (default auto: jddag for a spherical wrist, jdagger otherwise; "
                          "none: off)")
    add_servo_inertia_argument(p)
    add_ship_arguments(p, several=True)
    from inertial_dr.studies.seastate.cells import DEFAULT_SENSOR

    add_sensor_argument(p, DEFAULT_SENSOR)
    p.add_argument("--record", action=Given, type=positive_float, default=1200.0, metavar="S",
                   help="each record's scored length (s, default 1200; each run is the ramp longer)")
    p.add_argument("--records", action=Given, type=int, default=9, metavar="N",
                   help="independent records per cell, seeds --seed to --seed + N - 1 (default 9)")
    p.add_argument("--duration", type=positive_float, default=None, help=argparse.SUPPRESS)  # the old spelling
    add_out_argument(p, "seastate")
    p.add_argument("--platform", action=Given, default="none", choices=list(PLATFORMS),
                   help="what the arm stands on: none (the deck, the default) or hexapod (a motion-compensated "
                        "Stewart platform on the deck, which the arm then corrects)")
    p.add_argument("--seed", action=Given, type=int, default=0, help="the first record's seed (default 0)")
    p.add_argument("--pose", action=Given, default="nominal", choices=("nominal", "sea"),
                   help="the arm's start pose: nominal (the robot's, as on the cart) or sea (searched for the largest "
                        "deck-motion envelope over this map's --tp and --heading at this vessel and deck point; a few "
                        "minutes)")
    p.add_argument("--tolerance-cm", action=Given, type=positive_float, default=5.0, help="position tolerance (cm, default 5)")
    p.add_argument("--tolerance-deg", action=Given, type=positive_float, default=2.0, help="angle tolerance (deg, default 2)")
    p.add_argument("--limit-share-pct", action=Given, type=float, default=0.0, metavar="PCT",
                   help="the share of a record's samples that may sit at a joint position, speed or torque limit and "
                        "still count as within tolerance (%%, default 0: every such sample is out; 100: limits ignored)")
    p.add_argument("--required-pct", action=Given, type=float, default=90.0,
                   help="a cell is operable when the lower bound of the 90 %% interval on its time within tolerance is "
                        "at least this (%%, at most 100; default 90)")
    p.add_argument("--scatter", action=Given, type=file_path, default="north_atlantic", metavar="NAME_OR_CSV",
                   help="wave scatter diagram for the yearly operability (default north_atlantic: DNV-RP-C205 Table C-2)")
    p.add_argument("--posture-gain", action=Given, type=float, default=0.0, metavar="K",
                   help="the J† law's null-space posture gain k (default 0: none), which holds a 7-DOF arm's "
                        "self-motion at its start pose (0.1 for a 7-DOF arm at its sea pose)")
    p.add_argument("--configurations", type=file_path, default=None, metavar="FILE.toml",
                   help="run each configuration of FILE.toml (robot, law, pose, deck position, platform, sensor, ...) "
                        "as its own map into DIR/<name>/, and rank them by yearly operability in "
                        "DIR/CONFIGURATIONS.md; the options given here override the file's")
    p.add_argument("--save", type=file_path, default=None, metavar="DIR",
                   help="also save each cell's first record into DIR as .npz, for `inertial-dr view --load`")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: CPU count)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="run on this Dask scheduler")
    p.add_argument("--stall-timeout", type=positive_float, default=600.0, metavar="S",
                   help="stop when no record has finished or moved for S seconds (default 600)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_seastate)

    from inertial_dr.robots.spacecraft import BODIES
    from inertial_dr.studies.orbit.cases import CASES, DEFAULT_CASE, DEFAULT_DURATION_S

    p = sub.add_parser("space", help="an arm on a free-floating spacecraft: the law on J* against the fixed-base one; SPACE.md",
                       description="Hold the tool in inertial space while the bus's attitude actuators disturb it "
                                   "(free-floating, zero gravity), with the law on the generalized Jacobian J* and on "
                                   "the fixed-base Jacobian; check momentum, J* and the dynamic singularities; write "
                                   "DIR/space.json, DIR/SPACE.md and figures.",
                       epilog="example: inertial-dr space --robot ur5 --bus-mass 15 --strength 0.53 --case slew "
                              "--duration 8 --out out/space")
    add_robot_argument(p, default="ur5", carried="on the bus (cart_puma: the PUMA on its locked cart)")
    add_law_argument(p, with_none=False)
    add_case_argument(p, CASES, default=DEFAULT_CASE, help=f"the disturbance (default {DEFAULT_CASE})")
    p.add_argument("--duration", type=float, default=DEFAULT_DURATION_S, metavar="S",
                   help=f"run length, s (default {DEFAULT_DURATION_S:g})")
    add_out_argument(p, "space")
    p.add_argument("--bus", default="microsat", choices=list(BODIES), help="the bus (default microsat; spacecraft: ETS-VII)")
    p.add_argument("--bus-mass", type=float, default=None, metavar="KG", help="another bus mass (a uniform box of its size; at most 1e6 kg)")
    add_integrator_argument(p)
    add_strength_argument(p)
    add_servo_inertia_argument(p)
    p.add_argument("--kc", type=float, default=None, help="scalar gain k_c (default 1)")
    p.add_argument("--sigma-min", type=float, default=None, help=f"singular-value threshold (default {DEFAULT_SIGMA_MIN:g})")
    p.add_argument("--save", type=file_path, default=None, metavar="FILE.npz", help="also save the J* run (q and v included)")
    p.add_argument("--quick", action="store_true", help="a 2 s momentum check and a coarse singularity map")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=_cmd_space)



def _cmd_seastate(args) -> int:
    import time

    from inertial_dr.core.files import exclusive_lock

    started = time.time()
    if args.configurations is not None:
        from inertial_dr.cli.configurations import run_configurations

        return run_configurations(args, started)
    plan = plan_map(args, Path(args.out))
    with exclusive_lock(plan.out / "seastate.lock", "inertial-dr seastate"):  # one command per --out at a time
        return run_map(plan, started).code


def _cmd_space(args) -> int:
    from inertial_dr.studies.orbit.cases import CASES
    from inertial_dr.studies.orbit.report import space_study

    from inertial_dr.studies.orbit.cases import orbit_scenario
    from inertial_dr.studies.orbit.report import space_robot

    say = None if args.quiet else (lambda msg: print(f"  {msg}", flush=True))
    robot = space_robot(args.robot, args.bus, args.bus_mass)  # every run starts alike: the first says what the servo is
    say_servo_inertia(orbit_scenario(robot, args.case, None, max(args.duration, CASES[args.case]),
                                     servo_inertia=args.servo_inertia))
    r = space_study(args.robot, args.law, args.case, args.duration, args.out, bus=args.bus, bus_mass_kg=args.bus_mass,
                    integrator=args.integrator, kc=args.kc, sigma_min=args.sigma_min, strength=args.strength,
                    servo_inertia=args.servo_inertia, save=args.save, quick=args.quick, progress=say)
    for jacobian, run in r["runs"].items():
        print(f"{r['law']['name']} on the {jacobian} Jacobian: {run['outcome']}; max position error "
              f"{run['max_position_error_m'] * 1e3:.3g} mm, final {run['final_position_error_m'] * 1e3:.3g} mm")
    print(f"momentum drift {r['momentum_drift_rel']:.3g} (relative), J* residual {r['jstar_residual']:.3g}")
    print(f"wrote {Path(args.out) / 'space.json'} and SPACE.md" + (f"; saved {r['saved']}" if "saved" in r else ""))
    return 0

"""One ``seastate`` map from its options: checked whole before any run
([`plan_map`][inertial_dr.cli.seastate_map.plan_map]), then run or resumed, written and told
([`run_map`][inertial_dr.cli.seastate_map.run_map]). The plain command runs one; ``--configurations``
runs one per configuration through the same two steps."""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass
from pathlib import Path

from inertial_dr.cli.options import say_servo_inertia, warn_deprecated

#: ``seastate``'s exit code when a cell's record could not run (an error, or lost): the maps are
#: written, but a cell has no estimate. A cell that diverged is a result (exit code 0).
CELL_ERROR_EXIT = 3
#: Where a map keeps its finished records; a rerun of the same map resumes from them.
JOURNAL = "seastate.partial.jsonl"


@dataclass(frozen=True)
class MapPlan:
    """A map's options, checked: what [`run_map`][inertial_dr.cli.seastate_map.run_map] runs.

    Parameters
    ----------
    args : argparse.Namespace
        The ``seastate`` options.
    out : pathlib.Path
        Its output folder.
    setup : SeaStateSetup
        What its cells share (the start pose not yet searched when ``args.pose`` is ``"sea"``).
    scatter : ScatterDiagram
    """

    args: object
    out: Path
    setup: object
    scatter: object


@dataclass(frozen=True)
class MapRun:
    """A map that ran and was written.

    Parameters
    ----------
    code : int
        The command's exit code for it (0, or ``CELL_ERROR_EXIT``; 128 + signal when interrupted).
    cells : list of Cell
        Its cells (empty when interrupted).
    setup : SeaStateSetup
        As it ran (with the start pose).
    """

    code: int
    cells: list
    setup: object


def plan_map(args, out: Path) -> MapPlan:
    """Check every option of a map before any run: the numbers, the output folders, the scatter
    diagram, the sea and vessel, the robot, its laws and the grid.

    Parameters
    ----------
    args : argparse.Namespace
        The ``seastate`` options (``--record`` takes the place of the old ``--duration``).
    out : pathlib.Path

    Returns
    -------
    MapPlan

    Raises
    ------
    ConfigurationError, ModelFileNotFoundError, ResultFileNotFoundError
        Any bad input, in one line.
    """
    from inertial_dr.core.checks import check_choice, check_int, check_number
    from inertial_dr.core.errors import ConfigurationError
    from inertial_dr.core.files import check_writable
    from inertial_dr.studies.seastate.cells import SeaStateSetup, cell_scenario, ship_robot
    from inertial_dr.studies.seastate.metrics import Tolerance
    from inertial_dr.studies.seastate.scatter import load_scatter
    from inertial_dr.studies.seastate.yearly import check_required_pct
    from inertial_dr.sweep import check_scheduler_address
    from inertial_dr.sweep.seastate import grid_cells

    if args.workers is not None:
        check_int(args.workers, "--workers", minimum=1)
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler, "--scheduler")
    check_required_pct(args.required_pct, "--required-pct")
    check_number(args.limit_share_pct, "--limit-share-pct", minimum=0.0, maximum=100.0)
    check_int(args.records, "--records", minimum=1)
    check_choice(args.pose, ("nominal", "sea"), "--pose")
    if args.duration is not None:  # the old spelling: each run's length, the ramp included
        warn_deprecated("--duration", "use --record (the scored length: --record = --duration - --ramp)")
        if args.duration <= args.ramp:
            raise ConfigurationError(f"--duration ({args.duration:g} s) must be longer than the sea's ramp "
                                     f"({args.ramp:g} s)")
        args.record, args.duration = args.duration - args.ramp, None
    check_writable(out / "SEASTATE.md")  # before the runs, not after them
    if args.save:
        check_writable(Path(args.save) / "x.npz")
    scatter = load_scatter(args.scatter)
    tolerance = Tolerance(args.tolerance_cm / 100.0, math.radians(args.tolerance_deg), args.limit_share_pct / 100.0)
    setup = SeaStateSetup(record_s=args.record, records=args.records, gamma=args.gamma, **_spreading(args),
                          n_frequencies=args.frequencies, seed=args.seed, vessel=args.vessel,
                          deck_position_m=tuple(args.deck_position), ramp_s=args.ramp, tolerance=tolerance,
                          servo_inertia=args.servo_inertia, sensor=args.sensor, platform=args.platform,
                          posture_gain=args.posture_gain)
    robot = ship_robot(args.robot)
    for law, heading, hs, tp in grid_cells(args.law, args.hs, args.tp, args.heading, robot):  # a bad grid, now
        cell_scenario(robot, law, hs, tp, heading, setup)  # a bad law, sea or deck position, now
    return MapPlan(args, out, setup, scatter)


def run_map(plan: MapPlan, started: float, *, keep_journal: bool = False, sea_poses: dict | None = None) -> MapRun:
    """Run (or resume) a planned map, write its outputs, and say what they hold; the caller holds
    its output folder's lock.

    Parameters
    ----------
    plan : MapPlan
    started : float
        When the command started (``time.time()``), for the provenance.
    keep_journal : bool
        Keep the finished records' journal after the outputs are written (a rerun then
        resumes from it at once).
    sea_poses : dict, optional
        Sea poses already searched, by [`sea_pose`][inertial_dr.cli.seastate_map.sea_pose]'s
        arguments: maps that share a robot, vessel, deck point and band share its search (and a
        new one is added).

    Returns
    -------
    MapRun
    """
    from inertial_dr.core.provenance import provenance
    from inertial_dr.studies.seastate.cells import cell_scenario, ship_robot
    from inertial_dr.studies.seastate.report import write_outputs
    from inertial_dr.studies.seastate.yearly import yearly_table
    from inertial_dr.sweep import SweepInterrupted
    from inertial_dr.sweep.seastate import operability_map

    args, out, scatter = plan.args, plan.out, plan.scatter
    setup = plan.setup
    if args.pose == "sea":
        key = (args.robot, args.vessel, tuple(args.deck_position), tuple(args.tp), tuple(args.heading), args.gamma)
        known = {} if sea_poses is None else sea_poses
        if key not in known:
            known[key] = sea_pose(*key)
        setup = dataclasses.replace(setup, theta0=known[key])
    # every cell starts alike: the first one says what the servo is
    say_servo_inertia(cell_scenario(ship_robot(args.robot), "none", args.hs[0], args.tp[0], args.heading[0], setup))
    print(f"sensor: {setup.sensor_summary()}")
    journal = out / JOURNAL
    try:
        cells = operability_map(args.robot, args.law, args.hs, args.tp, args.heading, setup, executor=args.scheduler,
                                workers=args.workers, progress=not args.quiet, journal=journal,
                                stall_timeout_s=args.stall_timeout, resume=True, save_dir=args.save)
    except SweepInterrupted as exc:
        print(f"inertial-dr: {exc}; the finished rows are in {journal}: rerun the same command to resume",
              file=sys.stderr)
        return MapRun(128 + exc.signum, [], setup)
    for path in write_outputs(cells, out, scatter, setup, args.required_pct, provenance(started)):
        print(f"wrote {path}")
    if not keep_journal:
        journal.unlink(missing_ok=True)
    if args.save:
        print(f"saved each cell's first record (seed {args.seed}) into {args.save}: inertial-dr view --load FILE.npz")
    for r in yearly_table(cells, scatter, setup.gamma, args.required_pct):
        head = f"{cells[0].robot} {r['law']} heading {r['heading_deg']:g} deg"
        if r["missing"]:
            print(f"{head}: no yearly operability: {r['missing']}")
        else:
            print(f"{head}: yearly operability {100 * r['operability']:.1f} % (on the estimates "
                  f"{100 * r['estimate']:.1f} %, at most {100 * r['high']:.1f} %), Hs limit {r['hs_limit_m']:g} m")
    diverged = [c for c in cells if c.diverged]
    if diverged:
        print(f"{sum(c.diverged for c in diverged)} records of {len(diverged)} cells diverged (a result: their missing "
              "time counts as out of tolerance; SEASTATE.md says what decided each cell)")
    failed = [c for c in cells if c.status in ("error", "lost")]
    for c in failed:
        print(f"inertial-dr: cell {c.law} Hs {c.hs_m:g} Tp {c.tp_s:g} heading {c.heading_deg:g}: {c.status}: "
              f"{c.message.splitlines()[0][:300] if c.message else 'no message'}", file=sys.stderr)
    return MapRun(CELL_ERROR_EXIT if failed else 0, cells, setup)


def _spreading(args) -> dict:
    """The sea's spreading from --spreading, --long-crested and --directions, as SeaStateSetup's
    fields (those not given keep the setup's defaults: the short-crested wind sea)."""
    from inertial_dr.core.errors import ConfigurationError

    fields = {} if args.directions is None else {"n_directions": args.directions}
    if args.long_crested:
        if args.spreading not in (None, 0):
            raise ConfigurationError(f"--long-crested is --spreading 0; give one of them, not --spreading "
                                     f"{args.spreading:g} beside it")
        return {**fields, "spreading_s": 0.0}
    return fields if args.spreading is None else {**fields, "spreading_s": args.spreading}


def sea_pose(robot_name: str, vessel: str, deck_position_m: tuple, periods_s: tuple, headings_deg: tuple,
             gamma: float) -> tuple:
    """The arm coordinates of the robot's sea pose for a map's periods, headings, vessel and deck
    point, and a line on what it gains.

    Parameters
    ----------
    robot_name : str
    vessel : str
    deck_position_m : tuple of float
    periods_s, headings_deg : tuple of float
    gamma : float

    Returns
    -------
    tuple of float
    """
    from inertial_dr.studies.seastate.cells import ship_robot
    from inertial_dr.studies.seastate.envelope import Band
    from inertial_dr.studies.seastate.sea_pose import find_sea_pose

    robot = ship_robot(robot_name)
    band = Band(vessel=vessel, deck_position_m=deck_position_m, periods_s=periods_s,
                headings_deg=tuple(h % 360.0 for h in headings_deg), gamma=gamma)
    found = find_sea_pose(robot, band)
    e, n = found.envelope, found.nominal
    print(f"sea pose: deck-motion envelope {e.amplitude_m:.3f} m of regular-wave amplitude (nominal pose "
          f"{n.amplitude_m:.3f} m), then {e.joint} {e.kind} at {e.period_s:g} s", flush=True)
    return tuple(float(x) for x in found.arm_q(robot))

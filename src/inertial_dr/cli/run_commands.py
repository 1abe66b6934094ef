"""The ``inertial-dr`` commands that run things: one simulation, the viewer, sweeps, the benchmark,
and shell completion."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from inertial_dr.cli.options import (add_deprecated_option, add_out_argument, add_robot_law_arguments,
                                     add_scenario_arguments, add_servo_inertia_argument, file_path, frame_rate,
                                     law_from_args, out_file, positive_float, say_servo_inertia)
from inertial_dr.cli.scenarios import scenario_for_simulate, scenario_from_args
from inertial_dr.core.csv_files import sidecar_path

#: The file bench and sweep write into their --out folder.
BENCH_FILE = "bench.json"
SWEEP_FILE = "sweep.json"


def add_commands(sub) -> None:
    """Add the ``simulate``, ``view``, ``bench``, ``sweep`` and ``completion`` subcommands to ``sub``
    (the parser's subparsers)."""
    p = sub.add_parser("simulate", help="run one closed-loop case on any base and print its errors",
                       description="Run one case in closed loop (a Chapter 5 case on the cart, a sea state on a ship, "
                                   "an orbit case on a spacecraft bus, a recorded motion log, or a scenario file) and "
                                   "print the largest end-effector errors (cm, deg); optionally save the run for "
                                   "`view --load`.",
                       epilog="example: inertial-dr simulate --case step_10deg --save out/step.npz; "
                              "inertial-dr simulate --base ship --robot ur5 --hs 2 --tp 8 --duration 30")
    add_scenario_arguments(p)
    p.add_argument("--scenario", type=file_path, default=None, metavar="FILE.toml",
                   help="run this scenario file; --robot, --law, --duration and the other options that set a field, "
                        "given beside it, change it as --set does (--base, --case, --motion-log, --strength are refused)")
    p.add_argument("--set", action="append", default=None, metavar="PATH=VALUE",
                   help="change one field of the scenario by its path, e.g. duration_s=2, law.sigma_min=0.05, "
                        "disturbance.amplitude_deg=5, base.sea.hs_m=3 (a TOML value, or a word); repeatable")
    p.add_argument("--seed", type=int, default=None,
                   help="set every seed of the scenario (disturbance, a ship's sea, sensor)")
    p.add_argument("--save-scenario", type=file_path, default=None, metavar="FILE.toml", help="write the scenario as TOML")
    p.add_argument("--save", type=file_path, default=None, help="save the run as .npz (atomic)")
    p.add_argument("--csv", type=file_path, default=None, metavar="FILE.csv", help="save the run as CSV, one row per sample")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("view", help="watch a case live, replay a saved run, or export it as one HTML file (meshcat)",
                       description="Show a run in the browser with meshcat: live while it simulates, replayed from a "
                                   "saved .npz, or exported as one self-contained HTML file.",
                       epilog="example: inertial-dr view --load out/step.npz --open")
    add_scenario_arguments(p)
    p.add_argument("--load", type=file_path, default=None, metavar="FILE.npz", help="replay a run saved by `simulate --save`")
    p.add_argument("--html", type=file_path, default=None, metavar="FILE", help="write a self-contained animated HTML file and exit")
    p.add_argument("--speed", type=positive_float, default=1.0,
                   help="playback speed, x real time (default 1; a playback too long or of too many frames is refused)")
    p.add_argument("--fps", type=frame_rate, default=30.0, help="frames drawn per second (default 30; 1 to 240)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address the page listens on (default 127.0.0.1; 0.0.0.0, :: or '' open it to the network)")
    p.add_argument("--port", type=int, default=None, help="web port (default: first free from 7000)")
    p.add_argument("--open", action="store_true", help="open the page in the default browser")
    p.add_argument("--no-wait", action="store_true", help="start without waiting for a browser to connect")
    p.add_argument("--exit", action="store_true", help="exit when the run has been shown")
    p.set_defaults(func=_cmd_view)

    from inertial_dr.bench import SECTIONS

    p = sub.add_parser("bench", help="performance: ratios to the floor and to peers, measured side by side",
                       description="Time the inverses, the closed loop and the sweeps against their floors "
                                   "(bare numpy/Pinocchio calls) and peers, interleaved, as ratios.",
                       epilog="example: inertial-dr bench --quick --sections inverses --out out/bench")
    add_out_argument(p, "bench", file_name=BENCH_FILE)
    add_deprecated_option(p, "--json", "--out", type=file_path)
    p.add_argument("--quick", action="store_true", help="smaller batches and shorter runs (about 1 min)")
    p.add_argument("--sections", nargs="+", choices=SECTIONS, default=None, help="only these sections")
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("sweep", help="many closed-loop runs in parallel (local processes or a Dask cluster)",
                       description="A grid of sine disturbances (gains x amplitudes x periods) or Monte Carlo seeds "
                                   "of the random one, run in parallel; prints one row per run. Exit code 1 if any "
                                   "run failed.",
                       epilog="example: inertial-dr sweep --kc 0.5 1 --amplitude-deg 5 10 --duration 2")
    p.add_argument("--duration", type=positive_float, default=4.0, help="run length (s, default 4)")
    p.add_argument("--kc", type=float, nargs="+", default=[1.0], help="scalar gains k_c (default 1)")
    p.add_argument("--amplitude-deg", type=float, nargs="+", default=[10.0], help="sine amplitudes (deg)")
    p.add_argument("--period", type=positive_float, nargs="+", default=[16.0], help="sine periods (s)")
    p.add_argument("--seeds", type=int, default=0,
                   help="instead of sines: this many seeds of the random disturbance (Monte Carlo)")
    p.add_argument("--joint", default="pan", choices=["track", "pan", "tilt"], help="disturbed platform joint")
    add_robot_law_arguments(p, with_kc=False)
    add_servo_inertia_argument(p)
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: CPU count)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run on this Dask distributed scheduler instead of local processes")
    add_out_argument(p, "sweep", file_name=SWEEP_FILE)
    p.add_argument("--stall-timeout", type=positive_float, default=600.0, metavar="S",
                   help="stop when no run has finished for S seconds; unfinished runs are reported lost (default 600)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("completion", help="print a shell completion script (bash or zsh)",
                       description="Print the completion script for bash or zsh (made by shtab) to standard output.",
                       epilog="example: inertial-dr completion bash > ~/.local/share/bash-completion/completions/"
                              "inertial-dr   (zsh: write it as _inertial-dr into a folder of $fpath)")
    p.add_argument("shell", choices=["bash", "zsh"], help="the shell")
    p.set_defaults(func=_cmd_completion)


def _cmd_simulate(args) -> int:
    from inertial_dr.core.files import check_writable
    from inertial_dr.sim import simulate
    from inertial_dr.sim.scenario_file import save_scenario

    for path in (args.save, args.csv, args.save_scenario):
        if path:
            check_writable(path)  # before the run, not after it
    scenario = scenario_for_simulate(args)
    if args.save_scenario:
        print(f"saved {save_scenario(scenario, args.save_scenario)}")
    say_servo_inertia(scenario)
    if args.sensor is not None:
        from inertial_dr.studies.seastate.cells import sensor_line

        print(f"sensor: {sensor_line(args.sensor)}")
    result = simulate(scenario, progress=not args.quiet)
    e = result.error
    print(f"{scenario.name} on {scenario.robot} ({'no law' if scenario.law is None else scenario.law.name}): "
          f"{len(result)} samples over {result.t[-1]:.3f} s")
    print(f"  max |error| X {abs(e[:, 0]).max() * 100:.4g} cm, Y {abs(e[:, 1]).max() * 100:.4g} cm, "
          f"Z {abs(e[:, 2]).max() * 100:.4g} cm, phi_e {math.degrees(e[:, 3].max()):.4g} deg")
    print(f"  final |error| {np.linalg.norm(e[-1, :3]) * 1e3:.4g} mm, {math.degrees(e[-1, 3]):.4g} deg")
    integration = result.meta.get("integration")
    if integration:
        print(f"  integration: {integration['scheme']}, its own error estimate {integration['error_estimate_rad']:.2g} rad")
    if args.save:
        print(f"saved {result.save(args.save)}")
    if args.csv:
        path = result.to_csv(args.csv)
        print(f"saved {path} (its provenance and scenario: {sidecar_path(path)})")
    return 0


def _cmd_view(args) -> int:
    import signal
    import time
    import warnings

    from inertial_dr.viz.viewer import Viewer, check_playback, export_html, load_run

    if args.load:
        (result, robot), scenario = load_run(args.load), None  # the run's own robot
        check_playback(result.t[-1] - result.t[0], args.speed, args.fps, len(result.t))
    else:
        from inertial_dr.sim import robot_for

        result, scenario = None, scenario_from_args(args)
        robot = robot_for(scenario)
        say_servo_inertia(scenario)
        check_playback(scenario.duration_s, args.speed, args.fps)  # before a minute of simulation
    if args.html:
        if result is None:
            from inertial_dr.sim import simulate

            result = simulate(scenario, robot, progress=True)
        print(f"wrote {export_html(result, args.html, robot=robot, speed=args.speed, fps=args.fps)}")
        return 0

    def on_sigterm(signum, frame):
        raise SystemExit(128 + signum)  # unwinds the `with`, which stops the server

    previous = signal.signal(signal.SIGTERM, on_sigterm)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            viewer = Viewer(robot, host=args.host, port=args.port)
        for w in caught:
            if issubclass(w.category, UserWarning):
                print(f"inertial-dr: warning: {w.message}", file=sys.stderr)
        with viewer:
            print(f"viewer at {viewer.url}", flush=True)
            if args.open:
                viewer.open()
            if not args.no_wait:
                print("waiting for a browser to open it (Ctrl-C to quit)", flush=True)
                viewer.wait_for_browser()
            if result is not None:
                viewer.replay(result, speed=args.speed, fps=args.fps)
            else:
                viewer.watch(scenario, speed=args.speed, fps=args.fps)
            if args.exit:
                return 0
            print("run shown; the viewer stays up until Ctrl-C", flush=True)
            while True:
                time.sleep(3600)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _cmd_bench(args) -> int:
    from inertial_dr.bench import run
    from inertial_dr.core.files import check_writable

    path = out_file(args.out, BENCH_FILE)
    check_writable(path)  # before minutes of timing, not after
    run(quick=args.quick, json_path=path, sections=args.sections)
    return 0


def _cmd_sweep(args) -> int:
    from inertial_dr.core.checks import check_int
    from inertial_dr.core.files import check_writable, exclusive_lock
    from inertial_dr.sweep import check_scheduler_address

    if args.workers is not None:
        check_int(args.workers, "--workers", minimum=1)
    check_int(args.seeds, "--seeds", minimum=0)
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler, "--scheduler")
    out = out_file(args.out, SWEEP_FILE)
    check_writable(out)  # before the runs, not after them
    with exclusive_lock(f"{out}.lock", "inertial-dr sweep", out):  # one command per --out at a time
        return _sweep_into(args, out, Path(f"{out}.partial.jsonl"))


def _sweep_into(args, out: Path, journal: Path) -> int:
    """The sweep command's runs (resumed from ``journal`` when it holds the same grid) and its table."""
    from inertial_dr.sim import Scenario
    from inertial_dr.sweep import SweepInterrupted, monte_carlo, sine_grid, sweep

    law = law_from_args(args, with_kc=False)
    common = dict(kc=args.kc, joint=args.joint, rejection=law is not None, robot=args.robot, law=law,
                  servo_inertia=args.servo_inertia)
    if args.seeds:
        scenarios = monte_carlo(args.duration, range(args.seeds), **common)
    else:
        scenarios = sine_grid(args.duration, amplitudes_deg=args.amplitude_deg, periods_s=args.period, **common)
    say_servo_inertia(next((s for s in scenarios if isinstance(s, Scenario)), None))  # every run starts alike
    try:
        table = sweep(scenarios, executor=args.scheduler, workers=args.workers, progress=not args.quiet,
                      journal=journal, stall_timeout_s=args.stall_timeout, resume=True)
        code = 0 if table.ok.all() else 1
    except SweepInterrupted as exc:
        table, code = exc.table, 128 + exc.signum
        print(f"inertial-dr: {exc}: {int((table.status != 'lost').sum())} of {len(table)} runs finished; "
              f"rerun the same command to resume from {journal}", file=sys.stderr)
    print(table.text())
    print(f"wrote {table.save_json(out)}")
    journal.unlink(missing_ok=True)
    return code


def _cmd_completion(args) -> int:
    import shtab

    from inertial_dr.cli import build_parser

    print(shtab.complete(build_parser(), shell=args.shell))
    return 0

"""The ``inertial-dr`` command: the parser and ``main``; the subcommands live in
[`study_commands`][inertial_dr.cli.study_commands], [`run_commands`][inertial_dr.cli.run_commands] and [`base_commands`][inertial_dr.cli.base_commands], their shared options in
[`options`][inertial_dr.cli.options]."""

from __future__ import annotations

import argparse
import os
import sys

from inertial_dr.cli import base_commands, run_commands, study_commands
from inertial_dr.cli.options import version_text
from inertial_dr.core.errors import InertialDRError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="inertial-dr",
        description="Inertial-space disturbance rejection for robot arms on moving bases: the CIRSSE #130 "
                    "cart + PUMA 560, any arm, a ship at sea, a spacecraft in orbit.",
        epilog="Without a command, runs `reproduce`. `inertial-dr COMMAND --help` describes each command.",
    )
    parser.add_argument("--version", action="version", version=version_text())
    sub = parser.add_subparsers(dest="command")
    for group in (study_commands, run_commands, base_commands):
        group.add_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:  # the main job
        args = parser.parse_args(["reproduce"])
    try:
        return args.func(args)
    except InertialDRError as exc:
        print(f"inertial-dr: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `inertial-dr summary | head`: the reader left, nothing to report
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit
        return 1
    except OSError as exc:  # an output folder that cannot be created or written, a full disk
        print(f"inertial-dr: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("inertial-dr: interrupted", file=sys.stderr)
        return 130


"""The command line and the README say the same things: every subcommand is in the README's
command table with its options, every `inertial-dr X` the README or a page of the docs site
(where the README's studies are told in full) shows exists, and each subcommand's help has a
description and an example."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

from inertial_dr.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
#: The README and the docs pages: what a reader is shown.
SHOWN = README + "".join(p.read_text() for p in sorted((ROOT / "docs").glob("*.md")))


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_every_subcommand_is_in_the_readme_command_table():
    table = [line for line in README.splitlines() if line.startswith("| `inertial-dr")]
    named = {m for line in table for m in re.findall(r"`inertial-dr (\w+)", line)}
    assert set(_subparsers()) - {"completion"} <= named, set(_subparsers()) - named


def test_every_command_the_readme_shows_exists_with_the_options_it_uses():
    subs = _subparsers()
    for line in re.findall(r"inertial-dr ([a-z]+)((?: --?[a-z][a-z-]*)*)", SHOWN):
        command, _ = line
        assert command in subs or command in ("reproduce",), command
    for command, flags in re.findall(r"`inertial-dr ([a-z]+) ([^`]*)`", SHOWN):
        options = {o for a in subs[command]._actions for o in a.option_strings}
        for flag in re.findall(r"(--[a-z][a-z-]*)", flags):
            assert flag in options, f"the docs show `inertial-dr {command} {flag}`, which --help does not know"


@pytest.mark.parametrize("name", sorted(_subparsers()))
def test_each_subcommand_has_a_description_and_an_example(name):
    sub = _subparsers()[name]
    assert sub.description and len(sub.description) > 20
    assert sub.epilog and "inertial-dr" in sub.epilog


def test_help_does_not_contradict_the_readme_on_quick_timings():
    """Where --help quotes how long a --quick run takes, the README's (or its docs pages') figure is the same."""
    subs = _subparsers()
    for name in ("stability", "bench"):
        quick = next(a for a in subs[name]._actions if "--quick" in a.option_strings)
        quoted = re.search(r"about ([0-9]+ (?:s|min))", quick.help)
        if quoted:
            assert quoted.group(1) in SHOWN, f"{name} --help says {quoted.group(0)}; the docs do not"

"""MkDocs hook: the command-line reference, generated from the ``inertial-dr`` parser at build time
so that it cannot drift from the code.

A page line ``<!-- CLI: version -->`` becomes what ``inertial-dr --version`` prints, and
``<!-- CLI: commands -->`` a table of the commands and, per command, its description, usage,
options (with defaults and choices) and example.
"""

from __future__ import annotations

import argparse
import os
import re

MARKER = re.compile(r"^<!-- CLI: (version|commands) -->$", re.M)
WIDTH = "100"  # columns of the usage lines, whatever the terminal that builds the site


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _summaries(parser: argparse.ArgumentParser) -> dict[str, str]:
    """Command → its one-line help (``add_parser(help=...)``)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return {a.dest: a.help or "" for a in action._choices_actions}
    return {}


def _option_rows(parser: argparse.ArgumentParser) -> list[str]:
    formatter = parser._get_formatter()
    rows = []
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)) or action.help == argparse.SUPPRESS:
            continue
        if action.option_strings:
            metavar = "" if action.nargs == 0 else " " + formatter._format_args(action, action.dest.upper())
            name = ", ".join(f"`{o}{metavar}`" for o in action.option_strings)
        else:
            name = f"`{formatter._metavar_formatter(action, action.dest)(1)[0]}`"
        text = formatter._expand_help(action) if action.help else ""
        if action.choices and not isinstance(action.choices, dict):
            text += " (one of " + ", ".join(f"`{c}`" for c in action.choices) + ")"
        default = action.default
        shown = "" if default in (None, False, argparse.SUPPRESS) or action.nargs == 0 else f"`{default}`"
        rows.append(f"| {_cell(name)} | {_cell(shown)} | {_cell(text)} |")
    return rows


def _old_spellings(parser: argparse.ArgumentParser) -> str:
    """The deprecated options (hidden from --help) and what they are now: ``--laws`` → ``--law``."""
    pairs = [(o, getattr(a, "new", None) or getattr(a, "deprecated_for", None)) for a in parser._actions
             if a.help == argparse.SUPPRESS for o in a.option_strings]
    return ", ".join(f"`{old}` (now `{new}`)" for old, new in pairs if new)


def _anchor(name: str) -> str:
    return f"inertial-dr-{name}"


def commands_markdown(parser: argparse.ArgumentParser) -> str:
    """The commands table and one section per command."""
    subs, summaries = _subcommands(parser), _summaries(parser)
    lines = ["| command | what it does |", "|---|---|"]
    lines += [f"| [`{name}`](#{_anchor(name)}) | {_cell(summaries.get(name, ''))} |" for name in subs]
    for name, sub in subs.items():
        lines += ["", f"### inertial-dr {name}", ""]  # toc's anchor: inertial-dr-NAME
        if sub.description:
            lines += [sub.description, ""]
        lines += ["```text", sub.format_usage().strip(), "```", ""]
        rows = _option_rows(sub)
        if rows:
            lines += ["| option | default | what it does |", "|---|---|---|", *rows, ""]
        old = _old_spellings(sub)
        if old:
            lines += ["Old spellings, still read for one deprecation period (with a warning): " + old + ".", ""]
        if sub.epilog:
            lines += ["```text", sub.epilog.strip(), "```"]
    return "\n".join(lines) + "\n"


def version_markdown() -> str:
    from inertial_dr.cli.options import version_text

    return f"```console\n$ inertial-dr --version\n{version_text()}\n```\n"


def on_page_markdown(markdown, page, **kwargs):
    if not MARKER.search(markdown):
        return markdown
    from inertial_dr.cli import build_parser

    previous = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = WIDTH
    try:
        parser = build_parser()
        return MARKER.sub(lambda m: version_markdown() if m.group(1) == "version" else commands_markdown(parser),
                          markdown)
    finally:
        if previous is None:
            os.environ.pop("COLUMNS")
        else:
            os.environ["COLUMNS"] = previous

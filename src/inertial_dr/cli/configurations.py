"""``inertial-dr seastate --configurations FILE.toml``: a map per configuration, each through the
plain command's two steps ([`plan_map`][inertial_dr.cli.seastate_map.plan_map] and
[`run_map`][inertial_dr.cli.seastate_map.run_map]) into ``DIR/<name>/``, and their ranking
([`ranking`][inertial_dr.studies.seastate.ranking]) in ``DIR/CONFIGURATIONS.md``.

The file speaks the command's options, without their dashes: its top-level keys hold what every
configuration shares, each ``[[configuration]]`` table a ``name`` (letters, digits, ``.``,
``-``, ``_``), a ``robot`` and any other option of a map, which it overrides. An option given on
the command line overrides both. Each value is read through the command's own parser (its types,
choices and defaults); the whole file, and every configuration's map, is checked before the
first run.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from inertial_dr.cli.options import GivenFlag, Names, given, positive_float
from inertial_dr.core.errors import ConfigurationError, InertialDRError

#: The command's options that are not a map's: where and how it runs.
RUN_OPTIONS = ("out", "save", "workers", "scheduler", "stall_timeout", "quiet", "configurations", "duration")
#: The array of tables that lists the configurations.
TABLE = "configuration"
#: A configuration's name: its folder's name.
NAME = re.compile(r"[A-Za-z0-9._-]+")
#: The ranking's own scatter table, beside any other the configurations name.
RANKING_SCATTER = "north_atlantic"


def _seastate_parser() -> argparse.ArgumentParser:
    from inertial_dr.cli import build_parser

    action = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices["seastate"]


def _map_options(parser: argparse.ArgumentParser) -> dict:
    """{file key: the parser's action} for every option of a map."""
    return {a.option_strings[-1].removeprefix("--"): a for a in parser._actions
            if a.dest not in (*RUN_OPTIONS, "help") and a.option_strings and a.help != argparse.SUPPRESS}


def _check_value(key: str, value, action: argparse.Action, where: str) -> list[str]:
    """The command-line tokens of one file value, after checking its TOML type."""
    numeric = action.type in (int, float, positive_float)

    def scalar(x) -> str:
        if numeric and (isinstance(x, bool) or not isinstance(x, (int, float))
                        or (action.type is int and not isinstance(x, int))):
            raise ConfigurationError(f"{where}: {key} takes {'an integer' if action.type is int else 'a number'}, "
                                     f"got {x!r}")
        if not numeric and not isinstance(x, str):
            raise ConfigurationError(f"{where}: {key} takes a string, got {x!r}")
        return repr(float(x)) if isinstance(x, float) else str(x)

    option = f"--{key}"
    if isinstance(action, GivenFlag) or action.nargs == 0:
        if not isinstance(value, bool):
            raise ConfigurationError(f"{where}: {key} takes true or false, got {value!r}")
        return [option] if value else []
    if isinstance(action, Names):  # one law per configuration: the ranking ranks configurations
        if not isinstance(value, str) or "," in value:
            raise ConfigurationError(f"{where}: {key} takes one name (a string), got {value!r}")
        return [option, value]
    if action.nargs in ("+", 3):
        if not isinstance(value, list) or not value:
            raise ConfigurationError(f"{where}: {key} takes a non-empty list, got {value!r}")
        if action.nargs == 3 and len(value) != 3:
            raise ConfigurationError(f"{where}: {key} takes a list of 3 numbers, got {value!r}")
        return [option, *(scalar(x) for x in value)]
    return [option, scalar(value)]


def _parse(parser: argparse.ArgumentParser, tokens: list[str], where: str) -> argparse.Namespace:
    """The options of ``tokens`` through the command's parser; its refusal as one line."""
    def refuse(message):
        raise ConfigurationError(f"{where}: {message.replace('argument --', '').replace('/--', '/')}")

    parser.error = refuse
    return parser.parse_args(tokens)


def read_configurations(path: str | Path, args: argparse.Namespace) -> list[argparse.Namespace]:
    """Each configuration of ``path`` as the ``seastate`` options of its map, the command line's
    given options over the file's (the module note).

    Parameters
    ----------
    path : str or pathlib.Path
    args : argparse.Namespace
        The command's options.

    Returns
    -------
    list of argparse.Namespace
        In the file's order; each with ``name``, and ``out`` its folder in ``args.out``.

    Raises
    ------
    ConfigurationError
        Not TOML, no configurations, an unknown key, a value of the wrong type, a name missing,
        malformed or given twice, or a value the command refuses.
    ResultFileNotFoundError
        No such file.
    """
    from inertial_dr.sim.scenario_file import read_toml_file

    data = read_toml_file(path, "configurations file")
    parser = _seastate_parser()
    known = _map_options(parser)
    if args.law != parser.get_default("law"):
        raise ConfigurationError("--law beside --configurations: each configuration names its law in the file")
    tables = data.pop(TABLE, None)
    if not isinstance(tables, list) or not tables or not all(isinstance(t, dict) for t in tables):
        raise ConfigurationError(f"{path}: give the configurations as a non-empty list of [[{TABLE}]] tables")

    def tokens(table: dict, where: str, allowed: dict) -> list[str]:
        out = []
        for key, value in table.items():
            if key not in allowed:
                raise ConfigurationError(f"{where}: unknown key {key!r}; keys: name, {', '.join(sorted(known))}")
            out += _check_value(key, value, allowed[key], where)
        return out

    shared = tokens(data, f"{path}", known)
    names: list[str] = []
    out = []
    for i, table in enumerate(tables, 1):
        name = table.get("name")
        where = f"{path}: configuration {i}" + (f" ({name})" if isinstance(name, str) else "")
        if not isinstance(name, str) or not NAME.fullmatch(name):
            raise ConfigurationError(f"{where}: give it a name of letters, digits, '.', '-' and '_', got {name!r}")
        if name in names:
            raise ConfigurationError(f"{path}: two configurations are named {name!r}; give each its own name")
        if "robot" not in table and "robot" not in data:
            raise ConfigurationError(f"{where}: give its robot")
        names.append(name)
        own = tokens({k: v for k, v in table.items() if k != "name"}, where, known)
        ns = _parse(parser, [*shared, *own], where)
        for action in parser._actions:  # the command line's, over the file's
            if action.dest in RUN_OPTIONS:
                setattr(ns, action.dest, getattr(args, action.dest))
            elif given(args, action.dest):
                setattr(ns, action.dest, getattr(args, action.dest))
        ns.name, ns.out = name, str(Path(args.out) / name)
        ns.save = None if args.save is None else str(Path(args.save) / name)
        ns.configurations = None
        out.append(ns)
    return out


def _describe(ns: argparse.Namespace) -> dict:
    from inertial_dr.robots.loading import arm_name

    return {"robot": arm_name(ns.robot), "pose": ns.pose, "platform": ns.platform, "sensor": ns.sensor,
            "deck": " ".join(f"{x:g}" for x in ns.deck_position)}


def _shared(plans: list) -> str:
    """The settings every configuration shares, in one line (the others: per configuration)."""
    def one(values, text):
        return text(values[0]) if all(v == values[0] for v in values) else None

    def nums(xs) -> str:
        return " ".join(f"{x:g}" for x in xs)

    a = [p.args for p in plans]
    parts = [one([x.vessel for x in a], lambda v: f"vessel {v}"),
             one([tuple(x.deck_position) for x in a], lambda v: f"deck point ({nums(v)}) m"),
             one([tuple(x.hs) for x in a], lambda v: f"Hs {nums(v)} m"),
             one([tuple(x.tp) for x in a], lambda v: f"Tp {nums(v)} s"),
             one([tuple(x.heading) for x in a], lambda v: f"heading {nums(v)} deg"),
             one([p.setup.spreading_s for p in plans],
                 lambda v: "long-crested" if v == 0 else f"short-crested (cos-2s, s = {v:.3g})"),
             one([x.sensor for x in a], lambda v: f"sensor {v}"),
             one([x.seed for x in a], lambda v: f"seed {v}")]
    shared = [p for p in parts if p]
    return ("Shared: " + ", ".join(shared) + (". " if shared else "") + (
        "" if len(shared) == len(parts) else "The others are per configuration (each folder's SEASTATE.md).")).strip()


def run_configurations(args: argparse.Namespace, started: float) -> int:
    """The ``--configurations`` command: read and check every configuration, run each map into
    ``DIR/<name>/`` (resuming from its journal, which is kept), and write the ranking.

    Parameters
    ----------
    args : argparse.Namespace
    started : float

    Returns
    -------
    int
        The command's exit code: 0, the largest of the maps' (``CELL_ERROR_EXIT`` when a cell
        could not run), or an interrupted map's.
    """
    from inertial_dr.cli.seastate_map import plan_map, run_map
    from inertial_dr.core.files import check_writable, exclusive_lock
    from inertial_dr.studies.seastate.ranking import rank_rows, write_ranking
    from inertial_dr.studies.seastate.scatter import load_scatter

    out = Path(args.out)
    check_writable(out / "CONFIGURATIONS.md")
    plans = []
    for ns in read_configurations(args.configurations, args):
        try:
            plans.append(plan_map(ns, Path(ns.out)))
        except InertialDRError as exc:
            raise type(exc)(f"{args.configurations}: configuration {ns.name}: {exc}") from None
    names = [RANKING_SCATTER] + [p.args.scatter for p in plans if p.args.scatter != RANKING_SCATTER]
    scatters = {n: load_scatter(n) for n in dict.fromkeys(names)}
    maps, code, sea_poses = [], 0, {}
    with exclusive_lock(out / "configurations.lock", "inertial-dr seastate --configurations"):
        for i, plan in enumerate(plans, 1):
            print(f"configuration {i} of {len(plans)}: {plan.args.name}", flush=True)
            with exclusive_lock(plan.out / "seastate.lock", "inertial-dr seastate"):
                run = run_map(plan, started, keep_journal=True, sea_poses=sea_poses)
            if run.code >= 128:  # interrupted: the finished maps and records are kept
                return run.code
            code = max(code, run.code)
            maps.append((plan.args.name, _describe(plan.args), run.cells, run.setup.gamma, plan.args.required_pct))
        tables = {n: rank_rows(maps, s, n) for n, s in scatters.items()}
        titles = {n: s.meta.get("table", n) for n, s in scatters.items()}
        # the statistic CONFIGURATIONS.md states: the configurations' least sea state per cell
        n_records, record_s = min(((p.args.records, p.args.record) for p in plans), key=lambda r: r[0] * r[1])
        required = {p.args.required_pct for p in plans}
        for path in write_ranking(tables, titles, out, _shared(plans), n_records, record_s,
                                  required.pop() if len(required) == 1 else None):
            print(f"wrote {path}")
    for r in tables[RANKING_SCATTER]:
        figure = (f"no yearly figure: {r.missing}" if r.missing else
                  f"{100 * r.operability:.1f} % ({100 * r.estimate:.1f} / {100 * r.high:.1f} %)")
        print(f"{r.name} heading {r.heading_deg:g}: {figure}, map Hs limit {r.hs_limit_m:g} m, {r.limiting}")
    if code:
        print("inertial-dr: a cell of a configuration could not run (its SEASTATE.md says which)", file=sys.stderr)
    return code

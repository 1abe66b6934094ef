"""Configurations ranked by yearly operability: each configuration's map (its own
[`operability_map`][inertial_dr.sweep.seastate.operability_map], scored by
[`yearly_table`][inertial_dr.studies.seastate.yearly.yearly_table], the one place of the
operability rule) read off as one line per (configuration, heading) and scatter table.

**Map Hs limit**: ``yearly_table``'s ``hs_limit_m``, the largest map Hs at which, and at every
map Hs below which, every Tp of the map is operable (0 when the smallest Hs already fails).
**Limiting factor**: what decided the cells that are not operable at the first Hs past the map
Hs limit ([`Cell.decided_by`][inertial_dr.studies.seastate.estimates.Cell.decided_by]: reach,
joint speed, torque or the law), each with its count of cells; "none" when every cell of the
map is operable.

The ranking's order: the yearly operability with every cell judged on the lower bound of its
interval (the headline figure), then on the estimates, then on the upper bounds, then the map Hs
limit, all descending; a map too small for a yearly figure ranks last.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

from inertial_dr.core.files import atomic_write_text
from inertial_dr.studies.seastate.estimates import Cell
from inertial_dr.studies.seastate.scatter import ScatterDiagram
from inertial_dr.studies.seastate.yearly import panels, yearly_table

#: The line CONFIGURATIONS.md gives the world-wide table.
WORLD_WIDE_LINE = ("The world-wide scatter table of DNV-RP-C205 is not bundled (no source at hand gives its numbers; "
                   "see docs/seastate.md): its column is not given; `--scatter FILE.csv` ranks on your own table.")
#: The 3-hour short-term sea state of offshore practice, as the command's options.
THREE_HOUR = "--records 9 --record 1200"


@dataclass(frozen=True)
class Ranked:
    """One (configuration, heading) on one scatter table.

    Parameters
    ----------
    name : str
        The configuration's name.
    describe : dict
        What it is: ``robot``, ``law`` (as it ran), ``pose``, ``platform``, ``sensor``,
        ``deck`` (text).
    heading_deg : float
    scatter : str
        The scatter table's name.
    operability, estimate, high : float or None
        Yearly operability, 0..1, the cells judged on the lower bound of their interval, on their
        estimate and on their upper bound (None when ``missing``).
    missing : str
        What the map lacks to give a yearly figure ("" when nothing).
    hs_limit_m : float
        The map Hs limit (module note), m.
    limiting : str
        The limiting factor (module note).
    """

    name: str
    describe: dict
    heading_deg: float
    scatter: str
    operability: float | None
    estimate: float | None
    high: float | None
    missing: str
    hs_limit_m: float
    limiting: str


def limiting_factor(by: dict, hs: list, tp: list, hs_limit_m: float, required_pct: float) -> str:
    """What decided the non-operable cells at the first Hs past the map Hs limit (module note).

    Parameters
    ----------
    by : dict
        A panel's cells by (hs, tp) ([`panels`][inertial_dr.studies.seastate.yearly.panels]).
    hs, tp : list of float
        Its Hs and Tp values, ascending.
    hs_limit_m : float
        Its map Hs limit.
    required_pct : float

    Returns
    -------
    str
        E.g. ``"torque (3), reach (1) at Hs 2 m"``; ``"none"``.
    """
    past = [h for h in hs if h > hs_limit_m]
    if not past:
        return "none"
    counts: dict = {}
    for t in tp:
        cell = by.get((past[0], t))
        what = "no cell" if cell is None else cell.decided_by(required_pct)
        if what:
            counts[what] = counts.get(what, 0) + 1
    text = ", ".join(f"{k} ({n})" for k, n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))
    return f"{text} at Hs {past[0]:g} m"


def rank_rows(maps: list[tuple], scatter: ScatterDiagram, scatter_name: str) -> list[Ranked]:
    """Every (configuration, heading) of ``maps`` on ``scatter``, in the ranking's order.

    Parameters
    ----------
    maps : list of (str, dict, list of Cell, float, float)
        Each configuration's name, description (``Ranked.describe``), its map's cells, its
        JONSWAP γ and the time within tolerance its operable cells need, %.
    scatter : ScatterDiagram
    scatter_name : str
        Its name in the outputs.

    Returns
    -------
    list of Ranked
    """
    rows = []
    for name, describe, cells, gamma, required_pct in maps:
        by_panel = panels(cells)
        for r in yearly_table(cells, scatter, gamma, required_pct):
            hs, tp, by = by_panel[(r["law"], r["heading_deg"])]
            rows.append(Ranked(name, {**describe, "law": r["law"]}, r["heading_deg"], scatter_name,
                               r["operability"], r["estimate"], r["high"], r["missing"], r["hs_limit_m"],
                               limiting_factor(by, hs, tp, r["hs_limit_m"], required_pct)))

    def order(r: Ranked):
        figures = (r.operability, r.estimate, r.high)
        return (r.missing != "", *(-(x or 0.0) for x in figures), -r.hs_limit_m, r.name, r.heading_deg)

    return sorted(rows, key=order)


#: CONFIGURATIONS.csv's columns.
COLUMNS = ("scatter", "rank", "configuration", "robot", "law", "pose", "platform", "sensor", "deck_position_m",
           "heading_deg", "operability_pct", "estimate_pct", "high_pct", "hs_limit_m", "limiting", "missing")


def _pct(x) -> str:
    return "" if x is None else f"{100 * x:.2f}"


def ranking_csv(tables: dict) -> str:
    """CONFIGURATIONS.csv: one row per (scatter table, rank).

    Parameters
    ----------
    tables : dict
        {scatter name: list of Ranked, in order}.

    Returns
    -------
    str
    """
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for rows in tables.values():
        for i, r in enumerate(rows, 1):
            d = r.describe
            w.writerow([r.scatter, i, r.name, d["robot"], d["law"], d["pose"], d["platform"], d["sensor"], d["deck"],
                        f"{r.heading_deg:g}", _pct(r.operability), _pct(r.estimate), _pct(r.high),
                        f"{r.hs_limit_m:g}", r.limiting, r.missing])
    return buf.getvalue()


def ranking_markdown(tables: dict, titles: dict, settings: str, records: int, record_s: float,
                     required_pct: float) -> str:
    """CONFIGURATIONS.md: the ranking on each scatter table, with the yearly operability's
    interval beside it.

    Parameters
    ----------
    tables : dict
        {scatter name: list of Ranked, in order}.
    titles : dict
        {scatter name: the table's title}.
    settings : str
        The shared settings in one line (vessel, grid, sea, sensor).
    records : int
    record_s : float
        The maps' records per cell and scored length, s.
    required_pct : float or None
        The configurations' requirement, % (None: they differ).

    Returns
    -------
    str
    """
    need = ("as its SEASTATE.md states" if required_pct is None else f"at least {required_pct:g} %")
    hours = records * record_s / 3600.0
    lines = ["# Configurations ranked by yearly operability", "", settings, "",
             f"Each cell: {records} records of {record_s:g} s ({hours:.2g} h of sea state); a cell is operable when "
             f"the lower bound of the 90 % interval on its time within tolerance (actuator limits counted) is "
             f"{need}. "
             + ("" if records * record_s >= 3 * 3600 else
                f"Short records give wide intervals: the 3-hour statistic of offshore practice is `{THREE_HOUR}`. "),
             "", WORLD_WIDE_LINE, ""]
    for name, rows in tables.items():
        lines += [f"## {titles[name]}", "",
                  "| rank | configuration | robot | law | pose | platform | heading (deg) | yearly operability (%) "
                  "| interval: on the estimates / upper bounds (%) | map Hs limit (m) | limiting factor |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for i, r in enumerate(rows, 1):
            d = r.describe
            if r.missing:
                figure, interval = "—", r.missing
            else:
                figure, interval = f"{100 * r.operability:.1f}", f"{100 * r.estimate:.1f} / {100 * r.high:.1f}"
            lines.append(f"| {i} | {r.name} | {d['robot']} | {d['law']} | {d['pose']} | {d['platform']} | "
                         f"{r.heading_deg:g} | {figure} | {interval} | {r.hs_limit_m:g} | {r.limiting} |")
        lines.append("")
    lines += ["Yearly operability: every cell judged on the lower bound of its interval (the figure a cell is "
              "signed off on); beside it, judged on the estimates and on the upper bounds (the most the records do "
              "not rule out). Map Hs limit: the largest map Hs at which, and at every map Hs below which, every Tp of "
              "the map is operable (0: none). Limiting factor: what decided the cells that are not operable at the "
              "first Hs past that limit (reach: a joint past its range or the tool lost; joint speed; torque; the law: "
              "the tracking error itself), with their count. Each configuration's map, cells and intervals are in "
              "its folder's SEASTATE.md.", ""]
    return "\n".join(lines)


def write_ranking(tables: dict, titles: dict, out: str | Path, settings: str, records: int, record_s: float,
                  required_pct: float) -> list[Path]:
    """Write ``out/CONFIGURATIONS.md`` and ``out/configurations.csv`` (atomically).

    Parameters
    ----------
    tables, titles, settings, records, record_s, required_pct
        As [`ranking_markdown`][inertial_dr.studies.seastate.ranking.ranking_markdown].
    out : str or pathlib.Path

    Returns
    -------
    list of pathlib.Path
    """
    out = Path(out)
    return [atomic_write_text(out / "configurations.csv", ranking_csv(tables)),
            atomic_write_text(out / "CONFIGURATIONS.md",
                              ranking_markdown(tables, titles, settings, records, record_s, required_pct))]

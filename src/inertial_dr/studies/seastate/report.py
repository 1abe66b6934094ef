"""The outputs of an operability study: ``operability.csv`` (one row per cell, the columns of
[`COLUMNS`][inertial_dr.studies.seastate.report.COLUMNS]), ``metrics.csv`` (every score of every cell), ``operability.png`` (heat maps of
the time within tolerance) and ``SEASTATE.md`` (the vessel, the RAO source, the maps, the scatter
table, the yearly operability per law and what limited the arm). Every file is written atomically.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from inertial_dr.bases.rao import load_rao
from inertial_dr.core.checks import check_number
from inertial_dr.core.csv_files import write_csv_text
from inertial_dr.core.files import atomic_write_text
from inertial_dr.core.provenance import provenance_markdown
from inertial_dr.sim.engine import integration_line
from inertial_dr.studies.seastate.cells import SeaStateSetup
from inertial_dr.studies.seastate.scatter import ScatterDiagram, tz_over_tp, yearly_operability
from inertial_dr.viz.plots.operability import operability_heatmaps

#: operability.csv's columns, in order.
COLUMNS = ("robot", "law", "hs_m", "tp_s", "heading_deg", "hs_realised_m", "efficiency_pct", "p95_position_cm",
           "p95_angle_deg", "within_tolerance_pct", "limit_hits", "status")
#: The Hs limits whose share of the scatter diagram the report gives (the issue's North Sea anchors).
HS_LIMITS_M = (1.5, 2.0, 2.5)


def check_required_pct(value, name: str = "required_pct") -> float:
    """A share of the time, in percent: 0 < value <= 100.

    Parameters
    ----------
    value : object
        The input.
    name : str
        Its name, for the error message.

    Returns
    -------
    float

    Raises
    ------
    ConfigurationError
        Not a number in (0, 100].
    """
    return check_number(value, name, positive=True, maximum=100.0)


@dataclass(frozen=True)
class Cell:
    """One map cell's coordinates and its run's row.

    Parameters
    ----------
    robot, law : str
    hs_m, tp_s, heading_deg : float
    row : dict
        [`run_cell`][inertial_dr.sweep.seastate.run_cell]'s row (or a sweep's failure row).
    """

    robot: str
    law: str
    hs_m: float
    tp_s: float
    heading_deg: float
    row: dict

    @property
    def scores(self) -> dict:
        """The row's sea-state scores ({} when the run could not start)."""
        return self.row.get("seastate") or {}

    @property
    def integration_error_rad(self) -> float | None:
        """The run's estimate of its own integration error (None when it did not finish)."""
        return self.row.get("integration_error_rad")

    @property
    def status(self) -> str:
        """The run's status (ok, diverged, error, lost)."""
        return str(self.row.get("status", "lost"))

    def operable(self, required_pct: float) -> bool:
        """The run finished and held the tool within tolerance at least ``required_pct`` of the time.

        Parameters
        ----------
        required_pct : float

        Returns
        -------
        bool
        """
        return self.status == "ok" and self.scores.get("within_tolerance_pct", math.nan) >= required_pct


def _num(value, scale: float = 1.0, digits: int = 4) -> str:
    return "nan" if value is None or not np.isfinite(value) else f"{value * scale:.{digits}g}"


def operability_csv(cells: list[Cell]) -> str:
    """operability.csv's text (header [`COLUMNS`][inertial_dr.studies.seastate.report.COLUMNS]).

    Parameters
    ----------
    cells : list of Cell

    Returns
    -------
    str
    """
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(COLUMNS)
    for c in cells:
        s = c.scores
        w.writerow([c.robot, c.law, f"{c.hs_m:g}", f"{c.tp_s:g}", f"{c.heading_deg:g}", _num(s.get("hs_realised_m")),
                    _num(s.get("efficiency_pct")), _num(s.get("p95_position_m"), 100.0),
                    _num(s.get("p95_angle_rad"), 180.0 / math.pi), _num(s.get("within_tolerance_pct")),
                    s.get("limit_hits", ""), c.status])
    return out.getvalue()


def metrics_csv(cells: list[Cell]) -> str:
    """metrics.csv's text: every score of every cell, the header first (the provenance goes in
    metrics.csv.json and SEASTATE.md).

    Parameters
    ----------
    cells : list of Cell

    Returns
    -------
    str
    """
    axes = ("x", "y", "z", "angle")
    header = ["robot", "law", "hs_m", "tp_s", "heading_deg", "status", "hs_realised_m", "efficiency_pct",
              "heave_efficiency_pct", "rms_with_m", "rms_without_m",
              *(f"a_mse_report_db_{a}" for a in axes), *(f"a_mse_db_{a}" for a in axes),
              "p95_position_m", "p95_angle_rad", "within_tolerance_pct", "joint_limit_hits", "speed_limit_hits",
              "torque_limit_hits", "limit_hits", "samples", "wall_s", "message"]
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(header)
    for c in cells:
        s = c.scores
        values = [s.get(k) for k in ("hs_realised_m", "efficiency_pct", "heave_efficiency_pct", "rms_with_m",
                                     "rms_without_m")]
        values += list(s.get("a_mse_report_db", [math.nan] * 4)) + list(s.get("a_mse_db", [math.nan] * 4))
        values += [s.get(k) for k in ("p95_position_m", "p95_angle_rad", "within_tolerance_pct")]
        w.writerow([c.robot, c.law, f"{c.hs_m:g}", f"{c.tp_s:g}", f"{c.heading_deg:g}", c.status,
                    *(_num(v, digits=6) for v in values),
                    *(s.get(k, "") for k in ("joint_limit_hits", "speed_limit_hits", "torque_limit_hits",
                                             "limit_hits", "samples")),
                    f"{c.row.get('wall_s', math.nan):.3g}", c.row.get("message", "").splitlines()[0][:200]
                    if c.row.get("message") else ""])
    return out.getvalue()


def _grids(cells: list[Cell]):
    """{(law, heading): (hs values, tp values, {(hs, tp): cell})}."""
    out: dict = {}
    for c in cells:
        out.setdefault((c.law, c.heading_deg), {})[(c.hs_m, c.tp_s)] = c
    grids = {}
    for key, by in out.items():
        hs = sorted({h for h, _ in by})
        tp = sorted({t for _, t in by})
        grids[key] = (hs, tp, by)
    return grids


def _panels(cells: list[Cell]):
    panels = []
    for (law, heading), (hs, tp, by) in _grids(cells).items():
        pct = np.full((len(hs), len(tp)), np.nan)
        status = [["lost"] * len(tp) for _ in hs]
        for i, h in enumerate(hs):
            for j, t in enumerate(tp):
                if (h, t) in by:
                    pct[i, j] = by[(h, t)].scores.get("within_tolerance_pct", 0.0)
                    status[i][j] = by[(h, t)].status
        panels.append((f"{cells[0].robot}, {law}, heading {heading:g}°", hs, tp, np.nan_to_num(pct), status))
    return panels


def limits_hit(cell: Cell) -> list[str]:
    """What a cell ran into: ``"reach"`` (the law drove a joint past its position limit, or the run
    diverged past it: the motion leaves the arm's joint range), ``"joint speed"``, ``"torque"``, or,
    when none of these, ``"the law"`` (the tracking error itself).

    Parameters
    ----------
    cell : Cell

    Returns
    -------
    list of str
        Every limit the run hit, in that order.
    """
    s = cell.scores
    hit = [name for name, yes in (("reach", cell.status == "diverged" or s.get("joint_limit_hits", 0) > 0),
                                  ("joint speed", s.get("speed_limit_hits", 0) > 0),
                                  ("torque", s.get("torque_limit_hits", 0) > 0)) if yes]
    return hit or ["the law"]


def yearly_table(cells: list[Cell], scatter: ScatterDiagram, setup: SeaStateSetup, required_pct: float) -> list[dict]:
    """Yearly operability per (law, heading) over ``scatter``.

    Parameters
    ----------
    cells : list of Cell
    scatter : ScatterDiagram
    setup : SeaStateSetup
    required_pct : float
        A cell is operable with at least this much time within tolerance.

    Returns
    -------
    list of dict
        ``law``, ``heading_deg``, ``operability`` (0..1), ``outside_tp`` (0..1), ``hs_limit_m`` (the
        largest map Hs whose every Tp is operable, 0 if none), ``limits`` ({limit: non-operable cells
        that hit it}; a cell may hit several).

    Raises
    ------
    ConfigurationError
        ``required_pct`` not in (0, 100].
    """
    check_required_pct(required_pct)
    out = []
    for (law, heading), (hs, tp, by) in _grids(cells).items():
        ok = np.array([[(h, t) in by and by[(h, t)].operable(required_pct) for t in tp] for h in hs])
        share, outside = yearly_operability(scatter, hs, tp, ok, setup.gamma)
        limit = 0.0
        for i, h in enumerate(hs):
            if not ok[i].all():
                break
            limit = h
        limits: dict = {}
        for c in by.values():
            if not c.operable(required_pct):
                for factor in limits_hit(c):
                    limits[factor] = limits.get(factor, 0) + 1
        out.append({"law": law, "heading_deg": heading, "operability": share, "outside_tp": outside,
                    "hs_limit_m": limit, "limits": limits})
    return out


def seastate_markdown(cells: list[Cell], scatter: ScatterDiagram, setup: SeaStateSetup, required_pct: float,
                      prov: dict) -> str:
    """SEASTATE.md's text.

    Parameters
    ----------
    cells : list of Cell
    scatter : ScatterDiagram
    setup : SeaStateSetup
    required_pct : float
    prov : dict
        Provenance.

    Returns
    -------
    str
    """
    rao = load_rao(setup.vessel)
    tol = setup.tolerance
    lines = [f"# Sea-state operability: {cells[0].robot} on a ship's deck", "",
             "## Vessel and sea", "",
             f"* **Vessel**: {rao.name}."]
    lines += [f"  {k}: {v}" for k, v in rao.meta.items() if k not in ("vessel",)]
    x, y, z = setup.deck_position_m
    lines += [
        f"* **Deck position** of the arm's mount: x = {x:g} m, y = {y:g} m, z = {z:g} m from the motion centre "
        "(ship axes: x forward, y port, z up); the ship's reaction to the arm is neglected.",
        f"* **Sea**: JONSWAP, γ = {setup.gamma:g} (wavespectra), "
        + ("long-crested" if setup.spreading_s == 0 else f"cos-2s spreading s = {setup.spreading_s:g} over "
           f"{setup.n_directions} directions") + f", {setup.n_frequencies} frequency components, seed {setup.seed}; "
        f"a {setup.ramp_s:g} s smooth start, scored after it.",
        f"* **Runs**: {setup.duration_s:g} s each, the report's schedule and servo; tolerance "
        f"{tol.position_m * 100:g} cm and {math.degrees(tol.angle_rad):g}°; a cell is operable when its run finished "
        f"with the tool within tolerance at least {required_pct:g} % of the time.",
        integration_line([c.integration_error_rad for c in cells], "cell"), "",
        "## Time within tolerance (%)", ""]
    for (law, heading), (hs, tp, by) in _grids(cells).items():
        lines += [f"**{law}**, heading {heading:g}° (status other than ok in brackets):", "",
                  "| Hs (m) \\ Tp (s) | " + " | ".join(f"{t:g}" for t in tp) + " |",
                  "|---|" + "---|" * len(tp)]
        for h in hs:
            cells_txt = []
            for t in tp:
                c = by.get((h, t))
                if c is None:
                    cells_txt.append("")
                    continue
                txt = _num(c.scores.get("within_tolerance_pct"), digits=3)
                cells_txt.append(txt if c.status == "ok" else f"{txt} ({c.status})")
            lines.append(f"| {h:g} | " + " | ".join(cells_txt) + " |")
        lines.append("")
    lines += ["## Every cell", "",
              "| law | Hs | Tp | heading | Hs realised (m) | efficiency (%) | heave eff. (%) | p95 pos (cm) | "
              "p95 angle (deg) | A_MSE Z, report / 10 log (dB) | joint / speed / torque hits | wall (s) | status |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in cells:
        s = c.scores
        amse = (f"{_num(s['a_mse_report_db'][2], digits=3)} / {_num(s['a_mse_db'][2], digits=3)}"
                if s.get("a_mse_db") else "")
        hits = "/".join(str(s.get(k, "")) for k in ("joint_limit_hits", "speed_limit_hits", "torque_limit_hits"))
        lines.append(f"| {c.law} | {c.hs_m:g} | {c.tp_s:g} | {c.heading_deg:g} | {_num(s.get('hs_realised_m'), digits=3)} | "
                     f"{_num(s.get('efficiency_pct'), digits=3)} | {_num(s.get('heave_efficiency_pct'), digits=3)} | "
                     f"{_num(s.get('p95_position_m'), 100, 3)} | {_num(s.get('p95_angle_rad'), 180 / math.pi, 3)} | "
                     f"{amse} | {hits} | {c.row.get('wall_s', math.nan):.3g} | {c.status} |")
    lines += ["", "## Scatter diagram", "",
              f"{scatter.meta.get('table', 'scatter diagram')}; source: {scatter.meta.get('source', 'unknown')}. "
              f"Occurrences per 100 000; Tp = Tz / {tz_over_tp(setup.gamma):.4f} (DNV-RP-C205, γ = {setup.gamma:g}).",
              "", "| Hs (m) \\ Tz (s) | " + " | ".join(f"{t:g}" for t in scatter.tz_s) + " |",
              "|---|" + "---|" * scatter.tz_s.size]
    for i, h in enumerate(scatter.hs_m):
        lines.append(f"| {h:g} | " + " | ".join(f"{v * 1e5:.1f}" for v in scatter.probability[i]) + " |")
    lines += ["", "Share of sea states below an Hs limit on this diagram: "
              + ", ".join(f"Hs < {lim:g} m: {100 * scatter.hs_below(lim):.1f} %" for lim in HS_LIMITS_M) + ".",
              "", "## Yearly operability", "",
              "| law | heading (deg) | yearly operability (%) | sea states outside the map's Tp range (%) | "
              "map Hs limit (m) | non-operable cells that hit each limit |", "|---|---|---|---|---|---|"]
    for r in yearly_table(cells, scatter, setup, required_pct):
        limits = ", ".join(f"{k}: {v}" for k, v in sorted(r["limits"].items())) or "none"
        lines.append(f"| {r['law']} | {r['heading_deg']:g} | {100 * r['operability']:.1f} | "
                     f"{100 * r['outside_tp']:.1f} | {r['hs_limit_m']:g} | {limits} |")
    lines += ["", "A class counts at the smallest map Hs at or above its upper edge and the nearest map Tp; classes "
              "above the map's largest Hs count as not operable. Limits: reach (a joint past its position limit, or "
              "a run that diverged past it), joint speed, torque, or the law (no limit hit: the tracking error); "
              "a cell may hit several.",
              "", "## Provenance", "", provenance_markdown(prov), ""]
    return "\n".join(lines)


def write_outputs(cells: list[Cell], out_dir: str | Path, scatter: ScatterDiagram, setup: SeaStateSetup,
                  required_pct: float, prov: dict) -> list[Path]:
    """Write operability.csv, metrics.csv, operability.png and SEASTATE.md into ``out_dir``.

    Parameters
    ----------
    cells : list of Cell
    out_dir : str or pathlib.Path
    scatter : ScatterDiagram
    setup : SeaStateSetup
    required_pct : float
    prov : dict

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    out = Path(out_dir)
    return [write_csv_text(out / "operability.csv", operability_csv(cells), provenance=prov),
            write_csv_text(out / "metrics.csv", metrics_csv(cells), provenance=prov),
            _png(cells, out / "operability.png"),
            atomic_write_text(out / "SEASTATE.md", seastate_markdown(cells, scatter, setup, required_pct, prov))]


def _png(cells: list[Cell], path: Path) -> Path:
    operability_heatmaps(_panels(cells), path)
    return path

"""The outputs of an operability study: ``operability.csv`` (one row per cell, the columns of
[`COLUMNS`][inertial_dr.studies.seastate.report.COLUMNS], with the 90 % intervals), ``metrics.csv`` (every score of every record),
``operability.png`` (heat maps of the time within tolerance), ``convergence.png`` (each cell's
estimate against the simulated duration) and ``SEASTATE.md`` (the vessel, the RAO source, the
maps with their intervals, what decided each cell, the scatter table and the yearly operability
per law). Every file is written atomically.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from inertial_dr.bases.rao import load_rao
from inertial_dr.bases.waves import spreading_text
from inertial_dr.core.csv_files import write_csv_text
from inertial_dr.core.files import atomic_write_text
from inertial_dr.core.provenance import provenance_markdown
from inertial_dr.sim.integration_error import integration_line
from inertial_dr.studies.seastate.cells import SeaStateSetup
from inertial_dr.studies.seastate.estimates import Cell
from inertial_dr.studies.seastate.intervals import LEVEL, Interval
from inertial_dr.studies.seastate.scatter import ScatterDiagram, tz_over_tp
from inertial_dr.studies.seastate.yearly import check_required_pct, panels, yearly_table
from inertial_dr.viz.plots.operability import convergence_plot, operability_heatmaps

__all__ = ["COLUMNS", "HS_LIMITS_M", "Cell", "check_required_pct", "metrics_csv", "operability_csv",
           "seastate_markdown", "write_outputs"]

#: operability.csv's columns, in order.
COLUMNS = ("robot", "law", "sensor", "platform", "pose", "hs_m", "tp_s", "heading_deg", "records", "hs_realised_m",
           "efficiency_pct",
           "p95_position_cm", "p95_position_cm_low", "p95_position_cm_high",
           "p95_angle_deg", "p95_angle_deg_low", "p95_angle_deg_high",
           "within_tolerance_pct", "within_tolerance_pct_low", "within_tolerance_pct_high", "error_within_pct",
           "operable", "decided_by", "limit_hits", "status")
#: metrics.csv's per-record scores (after the cell's coordinates, record, seed and status).
RECORD_SCORES = ("hs_realised_m", "efficiency_pct", "heave_efficiency_pct", "rms_with_m", "rms_without_m")
RECORD_SHARES = ("p95_position_m", "p95_angle_rad", "within_tolerance_pct", "error_within_pct", "lost_to_joint_pct",
                 "lost_to_speed_pct", "lost_to_torque_pct")
RECORD_COUNTS = ("joint_limit_hits", "speed_limit_hits", "torque_limit_hits", "limit_hits", "samples")
#: The Hs limits whose share of the scatter diagram the report gives (the issue's North Sea anchors).
HS_LIMITS_M = (1.5, 2.0, 2.5)
#: Scales from SI to the units the outputs show.
CM, DEG = 100.0, 180.0 / math.pi


def _num(value, scale: float = 1.0, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "nan"
    return "inf" if math.isinf(value) else f"{value * scale:.{digits}g}"


def _interval_text(iv: Interval, scale: float = 1.0, digits: int = 3) -> str:
    """``estimate [low, high]``; one record gives no interval."""
    if iv.n == 0:
        return "nan"
    if math.isinf(iv.estimate):
        return "inf (diverged)"
    bounds = f" [{_num(iv.low, scale, digits)}, {_num(iv.high, scale, digits)}]" if iv.n > 1 else " (1 record)"
    return _num(iv.estimate, scale, digits) + bounds


def _coordinates(c: Cell) -> list[str]:
    return [c.robot, c.law, f"{c.hs_m:g}", f"{c.tp_s:g}", f"{c.heading_deg:g}"]


def operability_csv(cells: list[Cell], setup: SeaStateSetup, required_pct: float = 90.0) -> str:
    """operability.csv's text (header [`COLUMNS`][inertial_dr.studies.seastate.report.COLUMNS]): per cell, what
    ran it (the sensor, the platform and the start pose of ``setup``), its estimates and 90 % bounds.

    Parameters
    ----------
    cells : list of Cell
    setup : SeaStateSetup
        The map's setup.
    required_pct : float
        For the ``operable`` and ``decided_by`` columns.

    Returns
    -------
    str
    """
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(COLUMNS)
    for c in cells:
        values = [len(c.records), _num(c.mean("hs_realised_m")), _num(c.mean("efficiency_pct"))]
        for key, scale in (("p95_position_m", CM), ("p95_angle_rad", DEG), ("within_tolerance_pct", 1.0)):
            iv = c.interval(key)
            values += [_num(iv.estimate, scale), _num(iv.low, scale), _num(iv.high, scale)]
        values += [_num(c.interval("error_within_pct").estimate), str(c.operable(required_pct)).lower(),
                   c.decided_by(required_pct), c.total("limit_hits"), c.status]
        coordinates = _coordinates(c)
        w.writerow(coordinates[:2] + [setup.sensor, setup.platform, setup.start_pose] + coordinates[2:] + values)
    return out.getvalue()


def metrics_csv(cells: list[Cell]) -> str:
    """metrics.csv's text: every score of every record, the header first (the provenance goes in
    metrics.csv.json and SEASTATE.md).

    Parameters
    ----------
    cells : list of Cell

    Returns
    -------
    str
    """
    axes = ("x", "y", "z", "angle")
    header = ["robot", "law", "hs_m", "tp_s", "heading_deg", "record", "seed", "status", *RECORD_SCORES,
              *(f"a_mse_report_db_{a}" for a in axes), *(f"a_mse_db_{a}" for a in axes), *RECORD_SHARES,
              *RECORD_COUNTS, "integration_error_rad", "wall_s", "message"]
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(header)
    for c in cells:
        for k, row in enumerate(c.records):
            s = row.get("seastate") or {}
            values = [s.get(key) for key in RECORD_SCORES]
            values += list(s.get("a_mse_report_db", [math.nan] * 4)) + list(s.get("a_mse_db", [math.nan] * 4))
            values += [s.get(key) for key in RECORD_SHARES]
            message = str(row.get("message") or "").splitlines()
            w.writerow(_coordinates(c) + [k, row.get("seed", ""), row.get("status", "lost"),
                                          *(_num(v, digits=6) for v in values), *(s.get(key, "") for key in RECORD_COUNTS),
                                          _num(row.get("integration_error_rad"), digits=3),
                                          f"{row.get('wall_s', math.nan):.3g}", message[0][:200] if message else ""])
    return out.getvalue()


def _heatmap_panels(cells: list[Cell]):
    out = []
    for (law, heading), (hs, tp, by) in panels(cells).items():
        low = np.zeros((len(hs), len(tp)))
        text = [[""] * len(tp) for _ in hs]
        for i, h in enumerate(hs):
            for j, t in enumerate(tp):
                c = by.get((h, t))
                if c is None:
                    continue
                iv = c.within
                low[i, j] = iv.low if np.isfinite(iv.low) else 0.0
                text[i][j] = (f"{_num(iv.estimate, digits=3)}\n[{_num(iv.low, digits=3)}, {_num(iv.high, digits=3)}]"
                              + ("" if c.status == "ok" else f"\n{c.status}"))
        out.append((f"{cells[0].robot}, {law}, heading {heading:g}°", hs, tp, low, text))
    return out


def _convergence_panels(cells: list[Cell], setup: SeaStateSetup):
    out = []
    for (law, heading), (hs, tp, by) in panels(cells).items():
        lines = []
        for (h, t), c in sorted(by.items()):
            if c.status in ("error", "lost"):
                continue
            ks = range(1, len(c.records) + 1)
            ivs = [c.interval("within_tolerance_pct", k) for k in ks]
            bounds = [(iv.low, iv.high) if iv.n > 1 else (math.nan, math.nan) for iv in ivs]  # one record: none
            lines.append((f"Hs {h:g} Tp {t:g}", [k * setup.record_s / 3600 for k in ks], [iv.estimate for iv in ivs],
                          [b[0] for b in bounds], [b[1] for b in bounds]))
        out.append((f"{cells[0].robot}, {law}, heading {heading:g}°", lines))
    return out


def _convergence_lines(cells: list[Cell], setup: SeaStateSetup, required_pct: float) -> list[str]:
    """SEASTATE.md's table: operable cells by the simulated duration behind them."""
    n = setup.records
    counts = sorted({k for k in (1, 3, n) if k <= n})
    lines = ["| law | heading (deg) | "
             + " | ".join(f"{k} record{'s' if k > 1 else ''} ({k * setup.record_s / 3600:.2g} h): on the estimate / "
                          f"on the lower bound" for k in counts) + " |", "|---|---|" + "---|" * len(counts)]
    for (law, heading), (_, _, by) in panels(cells).items():
        ran = [c for c in by.values() if c.status not in ("error", "lost")]
        row = []
        for k in counts:
            ivs = [c.interval("within_tolerance_pct", k) for c in ran]
            row.append(f"{sum(iv.estimate >= required_pct for iv in ivs)} / {sum(iv.low >= required_pct for iv in ivs)}")
        lines.append(f"| {law} | {heading:g} | " + " | ".join(row) + " |")
    return lines


def _failure_lines(cells: list[Cell]) -> list[str]:
    failed = [c for c in cells if c.status in ("error", "lost")]
    if not failed:
        return []
    lines = ["## Cells that did not run", ""]
    lines += [f"* {c.law}, Hs {c.hs_m:g} m, Tp {c.tp_s:g} s, heading {c.heading_deg:g}°: {c.status}: "
              f"{c.message.splitlines()[0][:300] if c.message else 'no message'}" for c in failed]
    return lines + [""]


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
    n, level = setup.records, round(100 * LEVEL)
    lines = [f"# Sea-state operability: {cells[0].robot} on a ship's deck", "",
             "## Vessel and sea", "",
             f"* **Vessel**: {rao.name}."]
    lines += [f"  {k}: {v}" for k, v in rao.meta.items() if k not in ("vessel",)]
    x, y, z = setup.deck_position_m
    seeds = f"seed {setup.seed}" if n == 1 else f"seeds {setup.seed}–{setup.seed + n - 1} (record k of every cell: seed {setup.seed} + k)"
    limit_rule = ("every sample at a joint position, speed or torque limit counts as out of tolerance"
                  if tol.limit_share == 0 else f"samples at a joint position, speed or torque limit count as out of "
                  f"tolerance beyond {100 * tol.limit_share:g} % of the record")
    lines += [
        f"* **Deck position** of the arm's mount: x = {x:g} m, y = {y:g} m, z = {z:g} m from the motion centre "
        "(ship axes: x forward, y port, z up); the ship's reaction to the arm is neglected."
        + ("" if setup.platform == "none" else f" The arm stands on a motion-compensated {setup.platform} there "
           "(its stated design: docs/seastate.md, 'A two-stage system')."),
        "* **Start pose**: " + ("the robot's nominal pose." if setup.start_pose == "nominal" else
                                "the sea pose (arm coordinates " + ", ".join(f"{v:.4g}" for v in setup.theta0)
                                + "; `inertial-dr seastate --pose sea`)."),
        *([] if setup.posture_gain == 0 else
          [f"* **Posture term** of the law: k = {setup.posture_gain:g}, k (I − J†J)(θ0 − θ) added to each step "
           "(it holds a 7-DOF arm's self-motion at its start pose; `--posture-gain`)."]),
        f"* **Sea**: JONSWAP, γ = {setup.gamma:g} (wavespectra), "
        + spreading_text(setup.spreading_s, setup.n_directions) + f", {setup.n_frequencies} frequency components, {seeds}; "
        f"each record starts with a {setup.ramp_s:g} s smooth ramp, scored after it.",
        f"* **Sensor**: {setup.sensor_summary()}.",
        f"* **Records**: {n} independent record{'s' if n > 1 else ''} of {setup.record_s:g} s per cell "
        f"({n * setup.record_s / 3600:.3g} h of sea state), run as one batch on the report's schedule and servo.",
        f"* **Criterion**: tolerance {tol.position_m * 100:g} cm and {math.degrees(tol.angle_rad):g}°; {limit_rule}. "
        f"A cell is operable when the lower bound of its {level} % interval on the time within tolerance is at "
        f"least {required_pct:g} %.",
        f"* **Statistics**: a cell's figure is the mean of its records' figures; its {level} % interval is Student's "
        "t over the records (mean ± t·s/√n; bootstrapping so few records gives too narrow an interval), clipped to "
        "the figure's range. A record that diverged counts its missing time as out of tolerance and its p95 as "
        "unbounded once more than 5 % is missing.",
        integration_line([e for c in cells for e in c.integration_errors], "record"), "",
        f"## Time within tolerance (%): estimate [{level} % interval]", ""]
    for (law, heading), (hs, tp, by) in panels(cells).items():
        lines += [f"**{law}**, heading {heading:g}° (operable cells in bold; status other than ok in brackets):", "",
                  "| Hs (m) \\ Tp (s) | " + " | ".join(f"{t:g}" for t in tp) + " |",
                  "|---|" + "---|" * len(tp)]
        for h in hs:
            row = []
            for t in tp:
                c = by.get((h, t))
                if c is None:
                    row.append("")
                    continue
                txt = _interval_text(c.within)
                txt = f"**{txt}**" if c.operable(required_pct) else txt
                row.append(txt if c.status == "ok" else f"{txt} ({c.status}" + (
                    f" {c.diverged}/{len(c.records)})" if c.status == "diverged" else ")"))
            lines.append(f"| {h:g} | " + " | ".join(row) + " |")
        lines.append("")
    lines += ["## Every cell", "",
              f"Means over the records; p95 errors and the time within the error tolerance alone with their {level} % "
              "intervals; limit hits summed over the records.", "",
              "| law | Hs | Tp | heading | Hs realised (m) | efficiency (%) | heave eff. (%) | p95 pos (cm) | "
              "p95 angle (deg) | within errors alone (%) | joint / speed / torque hits | decided by | wall (s) | status |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in cells:
        hits = " / ".join(str(c.total(k)) for k in ("joint_limit_hits", "speed_limit_hits", "torque_limit_hits"))
        status = c.status + (f" ({c.diverged}/{len(c.records)})" if c.diverged else "")
        lines.append(f"| {c.law} | {c.hs_m:g} | {c.tp_s:g} | {c.heading_deg:g} | {_num(c.mean('hs_realised_m'), digits=3)} | "
                     f"{_num(c.mean('efficiency_pct'), digits=3)} | {_num(c.mean('heave_efficiency_pct'), digits=3)} | "
                     f"{_interval_text(c.interval('p95_position_m'), CM)} | {_interval_text(c.interval('p95_angle_rad'), DEG)} | "
                     f"{_interval_text(c.interval('error_within_pct'))} | {hits} | {c.decided_by(required_pct) or 'operable'} | "
                     f"{c.wall_s:.3g} | {status} |")
    lines += ["", "Decided by: what kept a cell from operability: reach (a record diverged, or a joint sat past its "
              "position limit), joint speed or torque (the errors alone would have met the requirement; the limit "
              "that took the most time), the law (the tracking errors alone miss it).", ""]
    lines += _failure_lines(cells)
    lines += ["## Convergence", "",
              f"Each cell's estimate and {level} % interval against the simulated sea state behind it (the first k "
              "records): `convergence.png`. Operable cells after the first records:", ""]
    lines += _convergence_lines(cells, setup, required_pct)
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
              f"| law | heading (deg) | yearly operability (%) | on the estimates / upper bounds (%) | sea states "
              "outside the map's Tp range (%) | map Hs limit (m) | non-operable cells by what decided them |",
              "|---|---|---|---|---|---|---|"]
    for r in yearly_table(cells, scatter, setup.gamma, required_pct):
        decided = ", ".join(f"{k}: {v}" for k, v in sorted(r["decided"].items())) or "none"
        if r["missing"]:
            lines.append(f"| {r['law']} | {r['heading_deg']:g} | none: {r['missing']} | | "
                         f"{100 * r['outside_tp']:.1f} | {r['hs_limit_m']:g} | {decided} |")
            continue
        lines.append(f"| {r['law']} | {r['heading_deg']:g} | {100 * r['operability']:.1f} | "
                     f"{100 * r['estimate']:.1f} / {100 * r['high']:.1f} | {100 * r['outside_tp']:.1f} | "
                     f"{r['hs_limit_m']:g} | {decided} |")
    lines += ["", "A class counts at the smallest map Hs at or above its upper edge and the nearest map Tp; classes "
              "above the map's largest Hs count as not operable. The yearly operability judges every cell on the "
              f"lower bound of its {level} % interval; judged on the estimates, or on the upper bounds (the most the "
              "records do not rule out), it is the second column's.",
              "", "## Provenance", "", provenance_markdown(prov), ""]
    return "\n".join(lines)


def write_outputs(cells: list[Cell], out_dir: str | Path, scatter: ScatterDiagram, setup: SeaStateSetup,
                  required_pct: float, prov: dict) -> list[Path]:
    """Write operability.csv, metrics.csv, operability.png, convergence.png and SEASTATE.md into
    ``out_dir``.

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
    operability_heatmaps(_heatmap_panels(cells), out / "operability.png",
                         label=f"time within tolerance, lower bound of the {round(100 * LEVEL)} % interval (%)")
    convergence_plot(_convergence_panels(cells, setup), required_pct, out / "convergence.png")
    return [write_csv_text(out / "operability.csv", operability_csv(cells, setup, required_pct), provenance=prov),
            write_csv_text(out / "metrics.csv", metrics_csv(cells), provenance=prov),
            out / "operability.png", out / "convergence.png",
            atomic_write_text(out / "SEASTATE.md", seastate_markdown(cells, scatter, setup, required_pct, prov))]

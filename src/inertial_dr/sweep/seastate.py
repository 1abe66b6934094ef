"""Operability maps run as a sweep: one sea-state cell per (law, Hs, Tp, heading), locally or on a
Dask cluster, with the sweep's progress bar, retries and journal ([`inertial_dr.sweep.sweep`][inertial_dr.sweep.sweep]).

The cells' scores travel in their rows (``"seastate"``), which the sweep's journal keeps whole;
[`operability_map`][inertial_dr.sweep.seastate.operability_map] reads them back from it in the input order.
"""

from __future__ import annotations

import functools
import tempfile
from collections.abc import Sequence
from pathlib import Path

from inertial_dr.core.errors import ConfigurationError
from inertial_dr.studies.seastate.cells import SeaStateSetup, cell_scenario, run_cell, ship_robot
from inertial_dr.studies.seastate.report import Cell
from inertial_dr.sweep import STALL_TIMEOUT_S, sweep
from inertial_dr.sweep.progress import read_journal


def _values(values: Sequence[float], name: str, positive: bool = True) -> list[float]:
    values = [float(v) for v in values]
    if not values or any(v != v or (positive and v <= 0) for v in values) or len(set(values)) != len(values):
        raise ConfigurationError(f"{name} needs distinct{' positive' if positive else ''} numbers, got {values}")
    return values


def operability_map(robot: str, laws: Sequence[str], hs_m: Sequence[float], tp_s: Sequence[float],
                    headings_deg: Sequence[float], setup: SeaStateSetup = SeaStateSetup(), *, executor=None,
                    workers: int | None = None, progress: bool = True, journal: str | Path | None = None,
                    stall_timeout_s: float = STALL_TIMEOUT_S) -> list[Cell]:
    """Run every (law, Hs, Tp, heading) cell.

    Parameters
    ----------
    robot : str
        ``"cart_puma"`` or an example-robot-data arm, on the ship's deck.
    laws : sequence of str
        Law names (``"auto"``: by the wrist; ``"none"``: no rejection).
    hs_m, tp_s, headings_deg : sequence of float
        The grid: Hs (m), Tp (s), wave directions of travel relative to the bow (deg; 180 head seas).
    setup : SeaStateSetup
        What every cell shares (duration, sea model, vessel, deck position, tolerance).
    executor : None, Executor, dask.distributed.Client or str
        As [`inertial_dr.sweep.sweep`][inertial_dr.sweep.sweep] (None: local processes).
    workers : int, optional
        Local worker processes.
    progress : bool
        Show the sweep's progress bar.
    journal : str or pathlib.Path, optional
        Keep the rows here as they finish (default: a temporary file, removed after).
    stall_timeout_s : float
        As [`inertial_dr.sweep.sweep`][inertial_dr.sweep.sweep].

    Returns
    -------
    list of Cell
        In the order law, heading, Hs, Tp.

    Raises
    ------
    ConfigurationError
        An unknown robot or law, or a bad grid.
    SweepInterrupted
        SIGINT or SIGTERM (its table holds the finished rows).
    """
    if not laws:
        raise ConfigurationError("give at least one law")
    ship = ship_robot(robot)
    grid = [(law, h, s, t) for law in laws for h in _values(headings_deg, "heading", positive=False)
            for s in _values(hs_m, "Hs") for t in _values(tp_s, "Tp")]
    scenarios = [cell_scenario(ship, law, s, t, h, setup) for law, h, s, t in grid]  # refuses bad laws now
    run = functools.partial(run_cell, tolerance=setup.tolerance)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(journal) if journal is not None else Path(tmp) / "seastate.jsonl"
        sweep(scenarios, executor, workers=workers, progress=progress, run=run, journal=path,
              stall_timeout_s=stall_timeout_s)
        rows = {r["index"]: r for r in read_journal(path)}
    name = robot.removeprefix("ship_")
    return [Cell(name, law, s, t, h, rows.get(i, {"status": "lost", "message": "no row"}))
            for i, (law, h, s, t) in enumerate(grid)]

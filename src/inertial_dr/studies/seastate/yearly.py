"""The yearly operability of a map's (law, heading) panels over a scatter diagram, with its
interval, and what a map lacks to give one.

Each cell's verdict is uncertain within its 90 % interval, so the yearly figure is given three
ways over [`yearly_operability`][inertial_dr.studies.seastate.scatter.yearly_operability]: with every cell judged on the lower bound
of its interval (the operability a cell is signed off on, and the headline figure), on its
estimate, and on its upper bound (the most the records do not rule out). A map gives no figure
with fewer than two Hs or two Tp values (every class would be read off one row or column), or
with a cell whose records did not all run.
"""

from __future__ import annotations

import numpy as np

from inertial_dr.core.checks import check_number
from inertial_dr.studies.seastate.estimates import Cell
from inertial_dr.studies.seastate.scatter import ScatterDiagram, yearly_operability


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


def panels(cells: list[Cell]) -> dict:
    """The map's panels: {(law, heading): (hs values, tp values, {(hs, tp): cell})}, in the
    cells' order.

    Parameters
    ----------
    cells : list of Cell

    Returns
    -------
    dict
    """
    out: dict = {}
    for c in cells:
        out.setdefault((c.law, c.heading_deg), {})[(c.hs_m, c.tp_s)] = c
    return {key: (sorted({h for h, _ in by}), sorted({t for _, t in by}), by) for key, by in out.items()}


def missing(hs: list, tp: list, by: dict) -> str:
    """What a panel lacks to give a yearly figure ("" when nothing).

    Parameters
    ----------
    hs, tp : list of float
        The panel's Hs and Tp values.
    by : dict
        Its cells by (hs, tp).

    Returns
    -------
    str
    """
    if len(hs) < 2 or len(tp) < 2:
        return (f"a yearly figure needs at least two Hs and two Tp values; this map has {len(hs)} Hs and "
                f"{len(tp)} Tp")
    absent = [f"Hs {h:g} Tp {t:g}" for h in hs for t in tp if (h, t) not in by]
    failed = [f"Hs {c.hs_m:g} Tp {c.tp_s:g} ({c.status})" for c in by.values() if c.status in ("error", "lost")]
    if absent or failed:
        return "no yearly figure while cells have no estimate: " + ", ".join(absent + failed)
    return ""


def yearly_table(cells: list[Cell], scatter: ScatterDiagram, gamma: float, required_pct: float) -> list[dict]:
    """Yearly operability per (law, heading) over ``scatter`` (see the module note).

    Parameters
    ----------
    cells : list of Cell
    scatter : ScatterDiagram
    gamma : float
        The map's JONSWAP γ (for Tz → Tp).
    required_pct : float
        The time within tolerance an operable cell needs, %.

    Returns
    -------
    list of dict
        ``law``, ``heading_deg``, ``missing`` (what the map lacks, "" if nothing),
        ``operability``, ``estimate``, ``high`` (0..1, the cells judged on their lower bound,
        estimate and upper bound; None when ``missing``), ``outside_tp`` (0..1), ``hs_limit_m``
        (the largest map Hs whose every Tp is operable, 0 if none), ``decided`` ({what decided:
        non-operable cells}).

    Raises
    ------
    ConfigurationError
        ``required_pct`` not in (0, 100].
    """
    check_required_pct(required_pct)
    out = []
    for (law, heading), (hs, tp, by) in panels(cells).items():
        lack = missing(hs, tp, by)

        def share(bound: str):
            ok = np.array([[(h, t) in by and getattr(by[(h, t)].within, bound) >= required_pct for t in tp]
                           for h in hs])
            return yearly_operability(scatter, hs, tp, ok, gamma)

        (low, outside), (est, _), (high, _) = share("low"), share("estimate"), share("high")
        limit = 0.0
        for h in hs:
            if not all((h, t) in by and by[(h, t)].operable(required_pct) for t in tp):
                break
            limit = h
        decided: dict = {}
        for c in by.values():
            if not c.operable(required_pct):
                decided[c.decided_by(required_pct)] = decided.get(c.decided_by(required_pct), 0) + 1
        out.append({"law": law, "heading_deg": heading, "missing": lack,
                    "operability": None if lack else low, "estimate": None if lack else est,
                    "high": None if lack else high, "outside_tp": outside, "hs_limit_m": limit, "decided": decided})
    return out

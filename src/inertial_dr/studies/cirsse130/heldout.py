"""How close a reproduction's Chapter 5 rows come to the report's, counted on a declared split.

The calibration's training set is Tables 5.1 (10° step) and 5.4 (16 s sine), and with them the
16 s column of Table 5.7 (its A_MSE rows are functions of Table 5.4's MSE rows). Every other
Chapter 5 row is held out. Z rows are left out of every count: the report's Z errors point to
effects (a tilted pan axis, compliance) whose size no table pins down.

Three statistics per group of rows: the share within ±30 % of the report, and the share within
a factor 2 (for A_MSE rows, of the dB values).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from inertial_dr.core.errors import ConfigurationError

#: The tables the calibration may see.
TRAINING_TABLES = ("5.1", "5.4")
#: A_MSE columns that are functions of training rows: (table, case).
TRAINING_DERIVED = (("5.7", "sine_10deg_16s"),)
#: The row groups of the held-out statistics (name, predicate on a reference row).
GROUPS = {
    "all Chapter 5 rows": lambda r: True,
    "with rejection": lambda r: r["condition"] == "with_rejection",
    "A_MSE": lambda r: r["quantity"] == "a_mse",
    "sines": lambda r: r["case"].startswith("sine_"),
    "steps with rejection": lambda r: r["case"].startswith("step_") and r["condition"] == "with_rejection",
    "random cases": lambda r: r["case"].startswith("random_"),
}
KEY = ("table", "case", "axis", "quantity", "condition")


def is_training(row: dict) -> bool:
    """Whether ``row`` (a metrics or reference row) is in the calibration's training set.

    Parameters
    ----------
    row : dict
        A row with ``table`` and ``case``.

    Returns
    -------
    bool
    """
    return row["table"] in TRAINING_TABLES or (row["table"], row["case"]) in TRAINING_DERIVED


def _key(row: dict) -> tuple:
    return tuple(row[c] for c in KEY)


def within(ours: float, report: float, relative: float) -> bool:
    """Whether ``ours`` is within ``relative`` (0.3: ±30 %) of ``report``; a non-finite value never is.

    Parameters
    ----------
    ours, report : float
    relative : float
        Allowed relative deviation.

    Returns
    -------
    bool
    """
    if not (math.isfinite(ours) and math.isfinite(report)):
        return False
    return abs(ours - report) <= relative * abs(report)


def within_factor(ours: float, report: float, factor: float = 2.0) -> bool:
    """Whether ``ours / report`` lies in [1/factor, factor] (A_MSE rows too: the ratio of the dB
    values); values of opposite sign or non-finite never are.

    Parameters
    ----------
    ours, report : float
    factor : float
        Allowed ratio (> 1).

    Returns
    -------
    bool
    """
    if not (math.isfinite(ours) and math.isfinite(report)) or report == 0:
        return False
    return 1.0 / factor <= ours / report <= factor


@dataclass(frozen=True)
class GroupScore:
    """One group's counts: rows, within ±30 %, within 2×."""

    rows: int
    within_30: int
    within_2x: int

    def share(self, name: str) -> float:
        """``within_30`` or ``within_2x`` as a fraction of the rows (NaN for no rows).

        Parameters
        ----------
        name : {"within_30", "within_2x"}

        Returns
        -------
        float
        """
        return getattr(self, name) / self.rows if self.rows else math.nan


def joined(ours: list[dict], reference: list[dict]) -> list[tuple[dict, float, float]]:
    """The Chapter 5 non-Z rows of ``reference`` with our value beside the report's.

    Parameters
    ----------
    ours : list of dict
        Metrics rows (``table, case, axis, quantity, condition, value``).
    reference : list of dict
        The report's rows, same layout.

    Returns
    -------
    list of (reference row, ours, report)

    Raises
    ------
    ConfigurationError
        A reference row has no counterpart in ``ours``.
    """
    by_key = {_key(r): float(r["value"]) for r in ours}
    out = []
    for r in reference:
        if not r["table"].startswith("5.") or r["axis"] == "Z":
            continue
        if _key(r) not in by_key:
            raise ConfigurationError(f"no row of ours for {_key(r)}: run every Chapter 5 case")
        out.append((r, by_key[_key(r)], float(r["value"])))
    return out


def scores(ours: list[dict], reference: list[dict]) -> dict[tuple[str, str], GroupScore]:
    """Counts per (group, split), split ∈ {"training", "held-out"}.

    Parameters
    ----------
    ours : list of dict
        Metrics rows of a full reproduction.
    reference : list of dict
        The report's rows.

    Returns
    -------
    dict
        (group name, split) → GroupScore.
    """
    rows = joined(ours, reference)
    out = {}
    for name, pick in GROUPS.items():
        for split in ("training", "held-out"):
            chosen = [(r, o, p) for r, o, p in rows if pick(r) and is_training(r) == (split == "training")]
            out[name, split] = GroupScore(
                len(chosen),
                sum(within(o, p, 0.3) for r, o, p in chosen),
                sum(within_factor(o, p) for r, o, p in chosen))
    return out


def scores_markdown(table: dict[tuple[str, str], GroupScore]) -> list[str]:
    """The statistics as a markdown table, one line per group and split.

    Parameters
    ----------
    table : dict
        [`scores`][inertial_dr.studies.cirsse130.heldout.scores]' result.

    Returns
    -------
    list of str
    """
    lines = ["| group | split | rows | within ±30 % | within 2× |", "|---|---|---|---|---|"]
    for (name, split), s in table.items():
        if not s.rows:  # a group with no row in this split (the random cases train nothing)
            continue
        lines.append(f"| {name} | {split} | {s.rows} | {s.within_30} ({100 * s.share('within_30'):.0f} %) | "
                     f"{s.within_2x} ({100 * s.share('within_2x'):.0f} %) |")
    return lines

"""Wave scatter diagrams and the yearly operability an operability map gives over one.

A scatter diagram is the long-term share of sea states per (Hs, Tz) class. The bundled one is
the North Atlantic's (``data/scatter_north_atlantic.csv``: DNV-RP-C205 (2010) Table C-2, the same
as IACS Recommendation No. 34; 1 m × 1 s classes, per 100 000 sea states). A CSV of your own
has the columns ``hs_m,tz_s,occurrences`` (class centres, any units of occurrence), ``#`` lines
above the header for its source (``# table:``, ``# source:``; ``# total: N`` has the occurrences
checked to add up to N within 0.1 %). It must be a grid: one row per (Hs, Tz) class of equally
spaced Hs centres and equally spaced Tz centres, every class given once (zeros included), the
lowest classes starting at or above 0.

Yearly operability over a map: each scatter class (Hs, Tz) gets the peak period
Tp = Tz / (Tz/Tp)(γ) of DNV-RP-C205 Sec. 3.5.5 (Tz/Tp = 0.6673 + 0.05037γ − 0.006230γ² +
0.0003341γ³), and is operable when the map's cell at the smallest map Hs ≥ the class's upper edge
(conservative) and the nearest map Tp is operable; a class above the map's largest Hs is not. The
share of classes whose Tp lies outside the map's Tp range is reported beside the figure.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from inertial_dr.core.errors import ConfigurationError, ResultFileNotFoundError
from inertial_dr.core.inputs import read_input_text

#: Bundled scatter diagrams: name → file.
BUNDLED = {"north_atlantic": "scatter_north_atlantic.csv"}


@dataclass(frozen=True, eq=False)
class ScatterDiagram:
    """Sea-state shares on an (Hs × Tz) grid of class centres.

    Parameters
    ----------
    hs_m : numpy.ndarray, shape (H,)
        Hs class centres, m (equally spaced).
    tz_s : numpy.ndarray, shape (T,)
        Tz class centres, s.
    probability : numpy.ndarray, shape (H, T)
        Shares, summing to 1.
    meta : dict
        The file's ``# key: value`` lines.
    """

    hs_m: np.ndarray
    tz_s: np.ndarray
    probability: np.ndarray
    meta: dict

    @property
    def hs_width_m(self) -> float:
        """The Hs class width, m."""
        return float(self.hs_m[1] - self.hs_m[0]) if self.hs_m.size > 1 else 1.0

    def hs_below(self, limit_m: float) -> float:
        """P(Hs < limit), sea states spread evenly within their Hs class.

        Parameters
        ----------
        limit_m : float

        Returns
        -------
        float
            In [0, 1].
        """
        lower = self.hs_m - self.hs_width_m / 2
        share = np.clip((limit_m - lower) / self.hs_width_m, 0.0, 1.0)
        return float(share @ self.probability.sum(axis=1))


def load_scatter(name: str | Path = "north_atlantic") -> ScatterDiagram:
    """Read a scatter diagram (bundled name or CSV path; see the module note).

    Parameters
    ----------
    name : str or pathlib.Path

    Returns
    -------
    ScatterDiagram

    Raises
    ------
    ResultFileNotFoundError
        No such diagram.
    ConfigurationError
        Too large, not UTF-8 text ([`inertial_dr.core.inputs`][inertial_dr.core.inputs]), not in the format, a value
        no sea has (a non-finite, zero or negative Hs or Tz, or a negative or non-finite count of
        occurrences), occurrences that do not add up (to nothing, to inf, or not to the ``# total:``
        line's), or classes that are not a grid (see the module note).
    """
    if isinstance(name, str) and name in BUNDLED:
        text = resources.files("inertial_dr.data").joinpath(BUNDLED[name]).read_text(encoding="utf-8")
    else:
        try:
            text = read_input_text(name, "scatter table")
        except ResultFileNotFoundError:
            raise ResultFileNotFoundError(f"scatter must be one of {sorted(BUNDLED)} or a CSV file; "
                                          f"no file {Path(name)}") from None
    meta, lines = {}, []
    for line in text.splitlines():
        if line.startswith("#"):
            key, sep, value = line[1:].partition(":")
            if sep:
                meta.setdefault(key.strip(), value.strip())
        elif line.strip():
            lines.append(line)
    rows = list(csv.reader(lines))
    if not rows or [c.strip() for c in rows[0]] != ["hs_m", "tz_s", "occurrences"]:
        raise ConfigurationError(f"{name}: the header must be hs_m,tz_s,occurrences")
    try:
        data = np.array([[float(x) for x in r] for r in rows[1:]])
    except ValueError as exc:
        raise ConfigurationError(f"{name}: a value is not a number ({exc})") from None
    if data.ndim != 2 or data.shape[1] != 3:
        raise ConfigurationError(f"{name}: rows need hs_m, tz_s and occurrences")
    for column, (label, minimum) in enumerate((("hs_m", "> 0"), ("tz_s", "> 0"), ("occurrences", ">= 0"))):
        values = data[:, column]
        bad = ~np.isfinite(values) | ((values <= 0) if minimum == "> 0" else (values < 0))
        if bad.any():  # no sea has a NaN, negative or zero height or period; no count is negative
            k = int(np.flatnonzero(bad)[0])
            raise ConfigurationError(f"{name}: row {k + 1}: {label} must be a finite number {minimum}, got {values[k]:g}")
    with np.errstate(over="ignore"):  # an overflow is the error below
        total = data[:, 2].sum()
    if not np.isfinite(total):
        raise ConfigurationError(f"{name}: the occurrences add up to inf; scale them down (any unit will do)")
    if total <= 0:
        raise ConfigurationError(f"{name}: the occurrences are all 0; some must be positive")
    if "total" in meta:
        try:
            stated = float(meta["total"])
        except ValueError:
            raise ConfigurationError(f"{name}: its '# total:' line must be a number, got {meta['total']!r}") from None
        if not abs(total - stated) <= 1e-3 * abs(stated):
            raise ConfigurationError(f"{name}: the occurrences add up to {total:.10g}, not the {stated:g} its "
                                     "'# total:' line says")
    hs, tz = _class_centres(name, data[:, 0], "hs_m", "m"), _class_centres(name, data[:, 1], "tz_s", "s")
    i, j = np.searchsorted(hs, data[:, 0]), np.searchsorted(tz, data[:, 1])
    seen = np.full((hs.size, tz.size), -1)
    for k, (a, b) in enumerate(zip(i, j)):
        if seen[a, b] >= 0:
            raise ConfigurationError(f"{name}: row {k + 1} gives the class hs_m {hs[a]:g}, tz_s {tz[b]:g} again "
                                     f"(row {seen[a, b] + 1} gave it); give each class once")
        seen[a, b] = k
    if (seen < 0).any():
        a, b = np.argwhere(seen < 0)[0]
        raise ConfigurationError(f"{name}: the classes are not a grid: no row for hs_m {hs[a]:g}, tz_s {tz[b]:g} "
                                 f"({int((seen < 0).sum())} of the {hs.size} x {tz.size} classes missing); give "
                                 "every class, zeros included")
    grid = np.zeros((hs.size, tz.size))
    grid[i, j] = data[:, 2]
    return ScatterDiagram(hs, tz, grid / grid.sum(), meta)


def _class_centres(name, values: np.ndarray, label: str, unit: str) -> np.ndarray:
    """The distinct class centres of one column, refused unless equally spaced with the lowest
    class starting at or above 0."""
    centres = np.unique(values)
    if centres.size > 1:
        steps = np.diff(centres)
        if not np.allclose(steps, steps[0], rtol=1e-6, atol=0.0):
            k = int(np.flatnonzero(~np.isclose(steps, steps[0], rtol=1e-6, atol=0.0))[0])
            raise ConfigurationError(f"{name}: the classes are not a grid: {label} centres must be equally spaced; "
                                     f"{centres[k]:g} to {centres[k + 1]:g} {unit} is not the {steps[0]:g} {unit} "
                                     f"of {centres[0]:g} to {centres[1]:g}")
        if centres[0] < steps[0] / 2 * (1 - 1e-9):
            raise ConfigurationError(f"{name}: the lowest {label} class (centre {centres[0]:g} {unit}, "
                                     f"{steps[0]:g} {unit} wide) reaches below 0")
    return centres


def tz_over_tp(gamma: float) -> float:
    """DNV-RP-C205's Tz/Tp of a JONSWAP spectrum (see the module note).

    Parameters
    ----------
    gamma : float
        Peak enhancement γ (1 ≤ γ ≤ 7).

    Returns
    -------
    float
    """
    return 0.6673 + 0.05037 * gamma - 0.006230 * gamma**2 + 0.0003341 * gamma**3


def yearly_operability(scatter: ScatterDiagram, map_hs_m, map_tp_s, operable, gamma: float) -> tuple[float, float]:
    """The share of sea states a map says the arm can work in (see the module note).

    Parameters
    ----------
    scatter : ScatterDiagram
    map_hs_m : array_like, shape (A,)
        The map's Hs values, m.
    map_tp_s : array_like, shape (B,)
        The map's Tp values, s.
    operable : array_like of bool, shape (A, B)
        Whether each map cell is operable.
    gamma : float
        The map's JONSWAP γ (for Tz → Tp).

    Returns
    -------
    operability : float
        In [0, 1].
    outside_tp : float
        The share of sea states whose Tp lies outside the map's Tp range (taken at the nearest).
    """
    hs, tp = np.asarray(map_hs_m, dtype=float), np.asarray(map_tp_s, dtype=float)
    ok = np.asarray(operable, dtype=bool).reshape(hs.size, tp.size)
    order_h, order_t = np.argsort(hs), np.argsort(tp)
    hs, tp, ok = hs[order_h], tp[order_t], ok[order_h][:, order_t]
    class_tp = scatter.tz_s / tz_over_tp(gamma)
    j = np.abs(class_tp[:, None] - tp[None, :]).argmin(axis=1)
    upper = scatter.hs_m + scatter.hs_width_m / 2
    i = np.searchsorted(hs, upper - 1e-9)  # the smallest map Hs >= the class's upper edge
    total = 0.0
    for a, row_i in enumerate(i):
        if row_i < hs.size:
            total += float(scatter.probability[a] @ ok[row_i, j])
    outside = (class_tp < tp[0] - 1e-9) | (class_tp > tp[-1] + 1e-9)
    return total, float(scatter.probability[:, outside].sum())

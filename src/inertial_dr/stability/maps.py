"""Stability maps: one row per grid point (axis, k_c, δ, servo gain, spectral radius, stable),
their CSV form, and the search for the first loss of stability along a grid."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import bisect

from inertial_dr.core.errors import ConfigurationError
from inertial_dr.core.files import atomic_write_text

#: A spectral radius within this of 1 is marginal (a J‡ singular direction, or k_c = 0):
#: radius 1 to rounding, not asymptotically stable.
MARGINAL_TOL = 1e-9

#: A loop is called stable when its spectral radius is below this.
STABLE_BELOW = 1.0 - MARGINAL_TOL


@dataclass(frozen=True)
class StabilityMap:
    """One row per grid point (the CSV columns), flat arrays of equal length N; stable ⇔
    radius < 1.

    Parameters
    ----------
    axis : numpy.ndarray of str, shape (N,)
        Platform axis ("pan"/"tilt").
    kc : numpy.ndarray, shape (N,)
        Scalar gain k_c (K_c = k_c I).
    delta_deg : numpy.ndarray, shape (N,)
        Platform offset δ, degrees.
    servo_gain : numpy.ndarray, shape (N,)
        Servo gain scale.
    spectral_radius : numpy.ndarray, shape (N,)
        Per J‡ period (for the dynamic loop: the per-period equivalent of the lifted
        monodromy matrix, see [`inertial_dr.stability.dynamic.dynamic_map`][inertial_dr.stability.dynamic.dynamic_map]); NaN where
        there is no equilibrium.
    stable : numpy.ndarray of bool, shape (N,)
    """

    axis: np.ndarray
    kc: np.ndarray
    delta_deg: np.ndarray
    servo_gain: np.ndarray
    spectral_radius: np.ndarray
    stable: np.ndarray

    #: The CSV's columns, in order.
    COLUMNS = ("axis", "kc", "delta_deg", "servo_gain", "spectral_radius", "stable")

    def __len__(self) -> int:
        return len(self.kc)

    def select(self, axis: str, servo_gain: float = 1.0):
        """One axis and servo gain of the map as a grid.

        Parameters
        ----------
        axis : str
        servo_gain : float

        Returns
        -------
        kc : numpy.ndarray, shape (n_kc,)
            Sorted gains.
        delta_deg : numpy.ndarray, shape (n_delta,)
            Sorted offsets, degrees.
        radius : numpy.ndarray, shape (n_delta, n_kc)
            NaN where the map has no point.

        Raises
        ------
        ConfigurationError
            No points for that axis and servo gain.
        """
        m = (self.axis == axis) & np.isclose(self.servo_gain, servo_gain)
        if not np.any(m):
            raise ConfigurationError(f"no grid points for axis {axis!r} and servo gain {servo_gain}")
        kc, dd = np.unique(self.kc[m]), np.unique(self.delta_deg[m])
        radius = np.full((dd.size, kc.size), np.nan)
        radius[np.searchsorted(dd, self.delta_deg[m]), np.searchsorted(kc, self.kc[m])] = self.spectral_radius[m]
        return kc, dd, radius

    def csv_text(self) -> str:
        """The map as CSV, a header of [`COLUMNS`][inertial_dr.stability.maps.StabilityMap.COLUMNS] and one line per row.

        Returns
        -------
        str
        """
        lines = [",".join(self.COLUMNS)]
        for a, k, d, g, r, s in zip(self.axis, self.kc, self.delta_deg, self.servo_gain, self.spectral_radius, self.stable):
            lines.append(f"{a},{k:.6g},{d:.6g},{g:.6g},{r:.9g},{int(bool(s))}")
        return "\n".join(lines) + "\n"

    def save_csv(self, path):
        """Write [`csv_text`][inertial_dr.stability.maps.StabilityMap.csv_text] to ``path`` atomically.

        Parameters
        ----------
        path : str or pathlib.Path

        Returns
        -------
        pathlib.Path
        """
        return atomic_write_text(path, self.csv_text())

    @staticmethod
    def concatenate(maps) -> "StabilityMap":
        """The rows of several maps, in order, as one map.

        Parameters
        ----------
        maps : iterable of StabilityMap

        Returns
        -------
        StabilityMap
        """
        maps = list(maps)
        return StabilityMap(*(np.concatenate([getattr(m, c) for m in maps]) for c in StabilityMap.COLUMNS))


def rows(axis, kc, delta_rad, servo_gain, radius) -> StabilityMap:
    """Flatten a radius grid into map rows.

    Parameters
    ----------
    axis : str
        Platform axis of every row ("pan"/"tilt").
    kc : array_like, shape (n_kc,)
        Scalar gains k_c (K_c = k_c I).
    delta_rad : array_like, shape (n_delta,)
        Platform offsets δ, rad (stored in degrees).
    servo_gain : float
        Servo gain scale of every row.
    radius : array_like, shape (n_delta, n_kc)
        Spectral radius per J‡ period; NaN (no equilibrium) is not stable.

    Returns
    -------
    StabilityMap
        n_delta · n_kc rows, δ-major.
    """
    D, K = np.meshgrid(np.degrees(delta_rad), kc, indexing="ij")
    r = np.asarray(radius, dtype=float).ravel()
    n = r.size
    return StabilityMap(
        axis=np.full(n, axis, dtype=object),
        kc=K.ravel(),
        delta_deg=D.ravel(),
        servo_gain=np.full(n, float(servo_gain)),
        spectral_radius=r,
        stable=r < STABLE_BELOW,
    )


def stable_kc_range(smap: StabilityMap, axis: str, delta_deg: float) -> list[float]:
    """[smallest, largest] stable k_c of ``smap`` on ``axis`` at ``delta_deg`` with servo gain 1.

    Parameters
    ----------
    smap : StabilityMap
    axis : str
        "pan" or "tilt".
    delta_deg : float
        Platform offset, degrees (matched with ``np.isclose``).

    Returns
    -------
    list of float
        ``[kc_min, kc_max]``, or ``[]`` if no grid point there is stable.
    """
    m = (smap.axis == axis) & np.isclose(smap.delta_deg, delta_deg) & (smap.servo_gain == 1.0) & smap.stable
    return [float(smap.kc[m].min()), float(smap.kc[m].max())] if np.any(m) else []


def first_crossing(radius_of, grid, *, xtol: float = 1e-6) -> float:
    """The smallest x on ``grid`` where ``radius_of(x)`` stops being stable (reaches
    [`STABLE_BELOW`][inertial_dr.stability.maps.STABLE_BELOW]), refined by bisection in the bracketing cell.

    Parameters
    ----------
    radius_of : callable
        x → spectral radius (float); NaN (no equilibrium) counts as a crossing.
    grid : array_like, shape (n,)
        Increasing sample points of x.
    xtol : float, optional
        Absolute tolerance of the bisection, in the units of x.

    Returns
    -------
    float
        The crossing, ``grid[0]`` if already unstable there, NaN if it never crosses.
    """
    grid = np.asarray(grid, dtype=float)

    def f(x):
        r = radius_of(x)
        return 1.0 if not np.isfinite(r) else r - STABLE_BELOW

    prev = grid[0]
    if f(prev) >= 0:
        return float(prev)
    for x in grid[1:]:
        if f(x) >= 0:
            return float(bisect(f, prev, x, xtol=xtol))
        prev = x
    return math.nan

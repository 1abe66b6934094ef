"""Vessel motion RAOs (response amplitude operators): amplitude and phase per degree of freedom,
wave frequency and heading, read from a CSV file and interpolated.

The CSV format (one file per vessel, zero forward speed)::

    # key: value lines (vessel, source, licence, axes, ...), kept as the table's ``meta``
    frequency_rad_s,heading_deg,surge_amp,surge_phase_rad,sway_amp,sway_phase_rad,heave_amp,...,yaw_phase_rad
    0.1047198,0,0.9936,0.0123,...

* one row per (frequency, heading) pair, every pair of the grid present: frequencies increasing
  (rad/s), headings in [0, 360) degrees, increasing within each frequency;
* ``heading_deg`` is the waves' direction of travel relative to the bow, counter-clockwise seen
  from above (0 following seas, 90 waves travelling to port, 180 head seas);
* axes x forward, y port, z up; amplitudes in m/m for surge, sway, heave and rad/m for roll,
  pitch, yaw (the Z-Y-X Euler angles of the ship); phases in rad;
* the response of degree of freedom k to the wave ``ζ = a cos(ωt + ε)`` at the motion centre is
  ``x_k = amp_k · a · cos(ωt + phase_k + ε)``.

Between grid points the real and imaginary parts of ``amp · e^{i phase}`` are interpolated
bilinearly (as MSS does; interpolating phase itself would wrap), periodically in heading; below
the lowest and above the highest frequency the edge values hold.

Headings the table does not hold: a table whose headings all lie in [0, 180] degrees (one side,
as strip-theory codes give a hull symmetric about its centreline) is completed by the mirror
about the centreline: heading 360° − β gives the motions of heading β with sway, roll and yaw
of the other sign (the bundled table, tabulated all round, obeys this to 1e-8). The table then
covers the whole circle when the gap from its last heading round to its first is no wider than
its widest gap between neighbours; otherwise it spans its first to its last heading only, and a
heading outside that span is refused ([`ConfigurationError`][inertial_dr.core.errors.ConfigurationError]),
never taken from the nearest or the wrapped-around values. The bundled ``supply`` table is
the Marine Systems Simulator's supply vessel (``data/rao_supply.csv``; see its header).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from inertial_dr.core.errors import ConfigurationError, ResultFileNotFoundError
from inertial_dr.core.files import atomic_write_text
from inertial_dr.core.inputs import input_path, read_input_text

#: The degrees of freedom, in the CSV's and the motion's order.
DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
#: The vessels shipped as package data: name → file.
BUNDLED = {"supply": "rao_supply.csv"}
COLUMNS = ("frequency_rad_s", "heading_deg") + tuple(f"{d}_{c}" for d in DOFS for c in ("amp", "phase_rad"))
#: Each degree of freedom's sign in the mirror image about the centreline (y → −y: sway, and the
#: rotations about x and z, roll and yaw, change sign).
MIRROR_SIGN = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])


@dataclass(frozen=True, eq=False)
class RAOTable:
    """A vessel's motion RAOs on a (frequency × heading) grid.

    Parameters
    ----------
    omega : numpy.ndarray, shape (F,)
        Increasing frequencies, rad/s.
    heading : numpy.ndarray, shape (H,)
        Increasing headings in [0, 2π), rad.
    values : numpy.ndarray, shape (F, H, 6), complex
        amp · e^{i phase} per degree of freedom ([`DOFS`][inertial_dr.bases.rao.DOFS]).
    meta : dict
        The file's ``# key: value`` lines (``headings`` says which were made by the mirror).
    source : str
        Where the table came from (its file), for messages.
    """

    omega: np.ndarray
    heading: np.ndarray
    values: np.ndarray
    meta: dict
    source: str = "RAO table"

    def check_headings(self, heading) -> None:
        """Refuse headings outside the table's span (see the module note).

        Parameters
        ----------
        heading : array_like
            rad (any value; taken modulo 2π).

        Raises
        ------
        ConfigurationError
            A heading the table does not span.
        """
        h = self.heading
        if h.size > 1 and h[0] + 2.0 * math.pi - h[-1] <= np.diff(h).max() + 1e-9:
            return  # all round
        b = np.mod(np.atleast_1d(np.asarray(heading, dtype=float)), 2.0 * math.pi)
        d = np.mod(b - h[0], 2.0 * math.pi)
        outside = (d > h[-1] - h[0] + 1e-9) & (d < 2.0 * math.pi - 1e-9)
        if outside.any():
            span = " to ".join(dict.fromkeys(f"{math.degrees(v):g}" for v in (h[0], h[-1])))
            raise ConfigurationError(f"{self.source}: heading {math.degrees(b[outside][0]):g} deg is outside the RAO "
                                     f"table's headings ({span} deg, with their mirror images 360 - heading about "
                                     "the centreline); give RAOs for it")

    def __call__(self, omega, heading) -> np.ndarray:
        """The complex RAOs at frequencies and headings (bilinear, see the module note).

        Parameters
        ----------
        omega : array_like, shape (K,)
            rad/s.
        heading : array_like, shape (K,)
            rad (any value; taken modulo 2π).

        Returns
        -------
        numpy.ndarray, shape (K, 6), complex

        Raises
        ------
        ConfigurationError
            A heading outside the table's span ([`check_headings`][inertial_dr.bases.rao.RAOTable.check_headings]).
        """
        self.check_headings(heading)
        w = np.clip(np.asarray(omega, dtype=float), self.omega[0], self.omega[-1])
        b = np.mod(np.asarray(heading, dtype=float), 2.0 * math.pi)
        i = np.clip(np.searchsorted(self.omega, w, side="right") - 1, 0, self.omega.size - 2)
        fw = ((w - self.omega[i]) / (self.omega[i + 1] - self.omega[i]))[:, None]
        heads = np.append(self.heading, self.heading[0] + 2.0 * math.pi)  # wrap: the last cell closes the circle
        vals = np.concatenate([self.values, self.values[:, :1]], axis=1)
        j = np.clip(np.searchsorted(heads, b, side="right") - 1, 0, heads.size - 2)
        fb = ((b - heads[j]) / (heads[j + 1] - heads[j]))[:, None]
        return ((1 - fw) * ((1 - fb) * vals[i, j] + fb * vals[i, j + 1])
                + fw * ((1 - fb) * vals[i + 1, j] + fb * vals[i + 1, j + 1]))

    @property
    def name(self) -> str:
        """The vessel line of the header (or "vessel")."""
        return self.meta.get("vessel", "vessel")


def rao_path(vessel: str | Path) -> Path:
    """The CSV file of a bundled vessel name ([`BUNDLED`][inertial_dr.bases.rao.BUNDLED]) or a path.

    Parameters
    ----------
    vessel : str or pathlib.Path

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ResultFileNotFoundError
        Neither a bundled name nor an existing file.
    ConfigurationError
        A path that is empty, not a regular file or unreadable.
    """
    if isinstance(vessel, str) and vessel in BUNDLED:
        return Path(str(resources.files("inertial_dr.data").joinpath(BUNDLED[vessel])))
    try:
        return input_path(vessel, "RAO table")
    except ResultFileNotFoundError:
        raise ResultFileNotFoundError(f"vessel must be one of {sorted(BUNDLED)} or an RAO CSV file; "
                                      f"no file {Path(vessel)}") from None


def _parse(text: str, where: str) -> RAOTable:
    meta, lines = {}, []
    for line in text.splitlines():
        if line.startswith("#"):
            key, sep, value = line[1:].partition(":")
            if sep:
                meta.setdefault(key.strip(), value.strip())
        elif line.strip():
            lines.append(line)
    rows = list(csv.reader(lines))
    if not rows or tuple(c.strip() for c in rows[0]) != COLUMNS:
        raise ConfigurationError(f"{where}: the header must be {','.join(COLUMNS)}")
    try:
        data = np.array([[float(x) for x in r] for r in rows[1:]])
    except ValueError as exc:
        raise ConfigurationError(f"{where}: a value is not a number ({exc})") from None
    if data.ndim != 2 or data.shape[1] != len(COLUMNS) or not np.all(np.isfinite(data)):
        raise ConfigurationError(f"{where}: every row needs {len(COLUMNS)} finite numbers")
    omega, heading_deg = np.unique(data[:, 0]), np.unique(data[:, 1])
    if data.shape[0] != omega.size * heading_deg.size or omega.size < 2 or heading_deg.size < 1:
        raise ConfigurationError(f"{where}: {data.shape[0]} rows do not fill a grid of {omega.size} frequencies x "
                                 f"{heading_deg.size} headings (every pair once, at least 2 frequencies)")
    if heading_deg[0] < 0 or heading_deg[-1] >= 360 or omega[0] <= 0:
        raise ConfigurationError(f"{where}: headings must lie in [0, 360) deg and frequencies be > 0")
    order = np.lexsort((data[:, 1], data[:, 0]))
    data = data[order].reshape(omega.size, heading_deg.size, len(COLUMNS))
    if not (np.all(data[:, :, 0] == omega[:, None]) and np.all(data[:, :, 1] == heading_deg[None, :])):
        raise ConfigurationError(f"{where}: a (frequency, heading) pair is repeated or missing")
    amp, phase = data[:, :, 2::2], data[:, :, 3::2]
    if np.any(amp < 0):
        raise ConfigurationError(f"{where}: amplitudes must be >= 0")
    values = amp * np.exp(1j * phase)
    if heading_deg[-1] <= 180.0:  # one side of a symmetric hull: the other is its mirror image
        inside = (heading_deg > 0.0) & (heading_deg < 180.0)
        if inside.any():
            meta = {**meta, "headings": f"{heading_deg[0]:g}-{heading_deg[-1]:g} deg as tabulated; their mirror images "
                                        "360 - heading about the centreline (sway, roll and yaw of the other sign)"}
        heading_deg = np.r_[heading_deg, 360.0 - heading_deg[inside][::-1]]
        values = np.concatenate([values, values[:, inside][:, ::-1] * MIRROR_SIGN], axis=1)
    return RAOTable(omega, np.radians(heading_deg), values, meta, where)


def load_rao(vessel: str | Path = "supply") -> RAOTable:
    """Read a vessel's RAO CSV (the format of the module note).

    Parameters
    ----------
    vessel : str or pathlib.Path
        A bundled name (``"supply"``) or a CSV path.

    Returns
    -------
    RAOTable

    Raises
    ------
    ResultFileNotFoundError
        No such vessel or file.
    ConfigurationError
        The file is too large, not UTF-8 text ([`inertial_dr.core.inputs`][inertial_dr.core.inputs]) or not in the format.
    """
    path = rao_path(vessel)
    return _parse(read_input_text(path, "RAO table"), str(path))


def format_rao_csv(omega, heading_rad, values, header: list[str]) -> str:
    """An RAO table as CSV text in the module's format.

    Parameters
    ----------
    omega : array_like, shape (F,)
        rad/s.
    heading_rad : array_like, shape (H,)
        rad, in [0, 2π).
    values : array_like, shape (F, H, 6), complex
        amp · e^{i phase}.
    header : list of str
        ``key: value`` comment lines.

    Returns
    -------
    str
    """
    out = io.StringIO()
    for line in header:
        out.write(f"# {line}\n")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    values = np.asarray(values)
    for i, w in enumerate(np.asarray(omega, dtype=float)):
        for j, h in enumerate(np.asarray(heading_rad, dtype=float)):
            z = values[i, j]
            row = [f"{w:.9g}", f"{math.degrees(h):.6g}"]
            for k in range(6):
                row += [f"{abs(z[k]):.9g}", f"{math.atan2(z[k].imag, z[k].real):.9g}"]
            writer.writerow(row)
    return out.getvalue()


def write_rao_csv(path: str | Path, omega, heading_rad, values, header: list[str]) -> Path:
    """Write an RAO table (atomically) in the module's format.

    Parameters
    ----------
    path : str or pathlib.Path
    omega, heading_rad, values, header
        As [`format_rao_csv`][inertial_dr.bases.rao.format_rao_csv].

    Returns
    -------
    pathlib.Path
    """
    return atomic_write_text(path, format_rao_csv(omega, heading_rad, values, header))

"""Plain CSV files and their provenance sidecars.

Every CSV the toolkit writes starts with its header line, so ``pandas.read_csv(path)``,
``csv.DictReader``, Excel and ``numpy.genfromtxt(..., names=True)`` read it with no options. What
a file records about how it was made (the provenance, the scenario) goes beside it, in a JSON
file named after it: ``metrics.csv`` → ``metrics.csv.json`` ([`sidecar_path`][inertial_dr.core.csv_files.sidecar_path]).

Files written by inertial_dr 0.3.0 and earlier carried that record as ``#`` lines above the header;
[`csv_body`][inertial_dr.core.csv_files.csv_body] drops such lines, for readers of either form.
"""

from __future__ import annotations

import json
from pathlib import Path

from inertial_dr.core.files import atomic_write_text

__all__ = ["SIDECAR_SUFFIX", "csv_body", "read_sidecar", "sidecar_path", "write_csv_text", "write_sidecar"]

#: Appended to a CSV file's full name for its sidecar: ``metrics.csv`` → ``metrics.csv.json``.
SIDECAR_SUFFIX = ".json"


def sidecar_path(path: str | Path) -> Path:
    """The sidecar JSON of a CSV file: its full name with ``.json`` appended.

    Parameters
    ----------
    path : str or pathlib.Path
        The CSV file.

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    return path.with_name(path.name + SIDECAR_SUFFIX)


def write_sidecar(path: str | Path, **record) -> Path:
    """Write the sidecar of the CSV file ``path`` (atomically): ``{"csv": its name, **record}``.

    Parameters
    ----------
    path : str or pathlib.Path
        The CSV file the record describes.
    **record
        JSON-serialisable values, e.g. ``provenance=...``, ``scenario=...``.

    Returns
    -------
    pathlib.Path
        The sidecar written.
    """
    text = json.dumps({"csv": Path(path).name, **record}, indent=1, default=str) + "\n"
    return atomic_write_text(sidecar_path(path), text)


def write_csv_text(path: str | Path, text: str, **record) -> Path:
    """Write a CSV file's ``text`` (header first, no comment lines) and its sidecar, atomically each.

    Parameters
    ----------
    path : str or pathlib.Path
    text : str
        The CSV, its first line the header.
    **record
        The sidecar's content (see [`write_sidecar`][inertial_dr.core.csv_files.write_sidecar]).

    Returns
    -------
    pathlib.Path
        The CSV file written.
    """
    write_sidecar(path, **record)
    return atomic_write_text(path, text)


def read_sidecar(path: str | Path) -> dict:
    """The record beside a CSV file, or ``{}`` when it has no sidecar.

    Parameters
    ----------
    path : str or pathlib.Path
        The CSV file.

    Returns
    -------
    dict
    """
    side = sidecar_path(path)
    return json.loads(side.read_text(encoding="utf-8")) if side.is_file() else {}


def csv_body(text: str) -> list[str]:
    """The lines of a CSV text from its header on: the ``#`` lines that files of inertial_dr 0.3.0 and earlier
    carried above the header are dropped, blank lines too.

    Parameters
    ----------
    text : str

    Returns
    -------
    list of str
    """
    return [line for line in text.splitlines() if line.strip() and not line.startswith("#")]

"""Append-only journals: one JSON object a line, flushed as each record is known, under a first
line (the header) that says what the records belong to, so a rerun can resume from them.

A kill can cut the last line short: reading skips it, and [`append_to`][inertial_dr.core.journal.append_to] drops it before
appending, so the next record starts a line of its own. The sweeps ([`inertial_dr.sweep.journal`][inertial_dr.sweep.journal])
and the calibration keep their finished work in such files.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TextIO


def read_records(path: str | Path) -> tuple[dict | None, list[dict]]:
    """A journal's header (its first line, if a JSON object) and the records after it.

    Parameters
    ----------
    path : str or pathlib.Path
        The journal.

    Returns
    -------
    header : dict or None
        None when the first line is not a JSON object (not a journal, or an empty file).
    records : list of dict
        The later lines that are JSON objects, in order (a line cut short is skipped).
    """
    lines = Path(path).read_bytes().decode("utf-8", errors="replace").splitlines()
    parsed = [_parse(line) for line in lines]
    records = [r for r in parsed[1:] if r is not None]
    return (parsed[0] if parsed else None), records


def _parse(line: str):
    try:
        value = json.loads(line)
    except ValueError:
        return None
    return value if isinstance(value, dict) else None


def start(path: str | Path, header: dict) -> TextIO:
    """A new journal at ``path`` (replacing any file there) holding ``header``, open for appending.

    Parameters
    ----------
    path : str or pathlib.Path
        The journal; its folder is created.
    header : dict
        JSON-safe: what the records will belong to.

    Returns
    -------
    text file
        Open for writing (the caller closes it).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    f = open(path, "w", encoding="utf-8")
    f.write(json.dumps(header) + "\n")
    f.flush()
    return f


def append_to(path: str | Path) -> TextIO:
    """An existing journal open for appending, a last line cut short by a kill dropped first.

    Parameters
    ----------
    path : str or pathlib.Path
        The journal.

    Returns
    -------
    text file
        Open for appending (the caller closes it).
    """
    path = Path(path)
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with open(path, "r+b") as raw:
            raw.truncate(data.rfind(b"\n") + 1)
    return open(path, "a", encoding="utf-8")


def write_record(f: TextIO, record: dict) -> None:
    """Append one record and flush it to the file (NaN written as ``NaN``).

    Parameters
    ----------
    f : text file
        From [`start`][inertial_dr.core.journal.start] or [`append_to`][inertial_dr.core.journal.append_to].
    record : dict
        JSON-safe.
    """
    f.write(json.dumps(record, allow_nan=True) + "\n")
    f.flush()

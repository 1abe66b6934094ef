"""A sweep's journal (a [`inertial_dr.core.journal`][inertial_dr.core.journal]): its rows appended as they finish, under a
first line that names the grid they belong to, so a rerun of the same grid can resume from them.

The first line is ``{"journal": "inertial_dr sweep", "format": 1, "grid_sha256": ..., "runs": N}``;
the grid's digest covers the package version, the run function (its name and bound arguments) and
every scenario's description. Resuming keeps the rows of a journal with the same digest (all but
``lost`` ones, which are run again) and appends to it; a journal of another grid is refused, never
overwritten, and a last line cut short by a kill is dropped before appending.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import TextIO

from inertial_dr.core import journal
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.core.files import inputs_digest

JOURNAL = "inertial_dr sweep"
FORMAT = 1


def grid_digest(scenarios, run) -> str:
    """What a journal's rows depend on, as a SHA-256 (see the module note).

    Parameters
    ----------
    scenarios : sequence of Scenario or InvalidScenario
        The sweep's runs, in order.
    run : callable
        The run function (a top-level function or a ``functools.partial`` of one).

    Returns
    -------
    str
        The digest, as hex.
    """
    import inertial_dr

    return inputs_digest({"version": inertial_dr.__version__, "run": _identity(run),
                          "scenarios": [sc.describe() for sc in scenarios]})


def _identity(run) -> dict:
    if isinstance(run, functools.partial):
        return {**_identity(run.func), "args": [repr(a) for a in run.args],
                "keywords": {k: repr(v) for k, v in sorted(run.keywords.items())}}
    return {"function": f"{getattr(run, '__module__', '')}.{getattr(run, '__qualname__', repr(run))}"}


def open_journal(path: str | Path, digest: str, runs: int, resume: bool) -> tuple[TextIO, dict[int, dict]]:
    """Open a journal for appending rows, and the rows it already holds for this grid.

    Parameters
    ----------
    path : str or pathlib.Path
        The journal file (its folder is created).
    digest : str
        [`grid_digest`][inertial_dr.sweep.journal.grid_digest] of the sweep.
    runs : int
        The sweep's number of runs.
    resume : bool
        Keep the finished rows of an existing journal of this grid; False starts afresh.

    Returns
    -------
    file : text file
        Open for appending (the caller closes it; rows go in with [`write_record`][inertial_dr.core.journal.write_record]).
    finished : dict of int to dict
        Index → row of the runs already finished (empty unless resuming).

    Raises
    ------
    ConfigurationError
        Resuming from a file that is not a sweep journal, or the journal of another grid.
    """
    path = Path(path)
    if not (resume and path.is_file()):
        return journal.start(path, {"journal": JOURNAL, "format": FORMAT, "grid_sha256": digest, "runs": runs}), {}
    header, records = journal.read_records(path)
    if not header or header.get("journal") != JOURNAL or header.get("format") != FORMAT:
        raise ConfigurationError(f"{path} is not a sweep journal of this version; remove it to start afresh")
    rows = [r for r in records if isinstance(r.get("index"), int)]
    if header.get("grid_sha256") != digest:
        done = len({r["index"] for r in rows if r.get("status") != "lost"})
        raise ConfigurationError(f"{path} is the journal of another grid ({done} of its {header.get('runs')} runs "
                                 "finished); rerun that grid to finish it, or remove the file to start this one")
    finished = {r["index"]: r for r in rows if r.get("status") != "lost" and 0 <= r["index"] < runs}
    return journal.append_to(path), finished


def read_journal(path: str | Path) -> list[dict]:
    """The rows a sweep appended to its journal, each with its ``index`` in the input order.

    The journal has one JSON object per line: a first line naming the grid (see the module note),
    then rows (``name``, ``status``, ``message``, ``max_error``, ``mse``, ``samples``, ``wall_s``,
    ``params``) plus ``index``; NaN is written as ``NaN``. A last line cut short by a kill is
    skipped. A resumed sweep may append a finished row after a ``lost`` one of the same index:
    the later row is the one that counts.

    Parameters
    ----------
    path : str or pathlib.Path
        The journal.

    Returns
    -------
    list of dict
        The rows, in the order they were written.
    """
    return [r for r in journal.read_records(path)[1] if "index" in r]

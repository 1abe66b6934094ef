"""Where a result came from: package versions, the git commit of a checkout, the compiled
kernels, the host, and when and how long it ran. One flat JSON-safe dict, for saved runs,
JSON files, the sidecars of CSV files ([`csv_files`][inertial_dr.core.csv_files]) and REPORT.md
([`provenance_markdown`][inertial_dr.core.provenance.provenance_markdown]).
"""

from __future__ import annotations

import datetime as _dt
import functools
import os
import platform
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

from inertial_dr.core.checks import check_number

__all__ = ["PACKAGES", "Provenance", "package_version", "provenance", "provenance_markdown"]

#: Distributions whose versions are recorded (None when one is not installed).
PACKAGES = ("inertial_dr", "pin", "numpy", "control", "numba", "scipy")
#: The compiled J‡ kernels' module: loaded in this process once a J‡ ran on numba.
_KERNELS_MODULE = "inertial_dr.inverses._kernels"
#: `git` may not hang a run: a slow disk or a lock gets this long, then the commit is None.
_GIT_TIMEOUT_S = 2.0
_PACKAGE_DIR = Path(__file__).resolve().parents[1]


@functools.lru_cache(maxsize=None)  # reading package metadata costs ms; a run records it every time
def package_version(name: str) -> str | None:
    """The installed version of a distribution.

    Parameters
    ----------
    name : str
        Distribution name as pip knows it (e.g. "pin", "numba").

    Returns
    -------
    str or None
        Its version, or None when it is not installed.
    """
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def _git_commit() -> str | None:
    """HEAD of the checkout this package runs from, or None (installed copy, no git, a timeout)."""
    return _git_commit_of(str(_PACKAGE_DIR))


@functools.lru_cache(maxsize=4)
def _git_commit_of(package_dir: str) -> str | None:
    """``_git_commit`` for one package folder, asked once per process (runs record it often)."""
    _PACKAGE = Path(package_dir)
    try:
        out = subprocess.run(["git", "-C", package_dir, "rev-parse", "--show-toplevel", "HEAD"],
                             capture_output=True, text=True, timeout=_GIT_TIMEOUT_S, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    lines = out.stdout.split()
    # the package's own repository (src layout), not a project whose folder holds a venv
    if out.returncode != 0 or len(lines) != 2 or Path(lines[0]).resolve() / "src" / "inertial_dr" != _PACKAGE:
        return None
    return lines[1]


def _utc_iso(epoch_s: float) -> str:
    return _dt.datetime.fromtimestamp(epoch_s, _dt.timezone.utc).isoformat(timespec="seconds")


def provenance(started: float | None = None) -> dict:
    """The facts that identify how a result was made, as a flat JSON-safe dict.

    Parameters
    ----------
    started : float, optional
        When the work began, in seconds since the epoch (``time.time()``). Adds
        ``started_at`` and ``wall_time_s`` (the seconds since then).

    Returns
    -------
    dict
        ``inertial_dr``: the running package's version; ``pin``, ``numpy``, ``control``,
        ``numba``, ``scipy``: installed versions (str, None when absent); ``python``: its
        version; ``git_commit``: the 40-hex HEAD when the package runs from its own git
        checkout, else None; ``numba_kernels_in_use``: whether this process has loaded the
        compiled J‡ kernels (False before any J‡ ran, or when numba is missing);
        ``cpu_count``: the host's logical cores (``os.cpu_count()``); ``platform``: OS,
        release and machine; with ``started``, ``started_at`` (ISO 8601, UTC) and
        ``wall_time_s`` (s).

    Raises
    ------
    ConfigurationError
        ``started`` is not a finite number.
    """
    record: dict = {name: package_version(name) for name in PACKAGES}
    # the running code's own version (an editable install's metadata can lag behind it)
    record["inertial_dr"] = getattr(sys.modules.get("inertial_dr"), "__version__", record["inertial_dr"])
    record.update(
        python=platform.python_version(),
        git_commit=_git_commit(),
        numba_kernels_in_use=_KERNELS_MODULE in sys.modules,
        cpu_count=os.cpu_count(),
        platform=platform.platform(),
    )
    if started is not None:
        started = check_number(started, "started")
        record.update(started_at=_utc_iso(started), wall_time_s=round(time.time() - started, 3))
    return record


class Provenance:
    """Context manager that times a block and records [`provenance`][inertial_dr.core.provenance.provenance] when it ends.

    Attributes
    ----------
    started_at : float
        ``time.time()`` on entry (s since the epoch).
    record : dict or None
        [`provenance`][inertial_dr.core.provenance.provenance] taken on exit, its ``wall_time_s`` from a monotonic clock; None
        inside the block.

    Examples
    --------
    >>> with Provenance() as run:
    ...     result = simulate(scenario)
    >>> result.meta["provenance"] = run.record
    """

    def __init__(self) -> None:
        self.started_at = time.time()
        self._t0 = time.perf_counter()
        self.record: dict | None = None

    def __enter__(self) -> Provenance:
        self.started_at, self._t0 = time.time(), time.perf_counter()
        return self

    def __exit__(self, *exc) -> None:
        wall = time.perf_counter() - self._t0
        self.record = provenance(started=self.started_at)
        self.record["wall_time_s"] = round(wall, 3)


def _text(value) -> str:
    """One line of text for a value: None reads "none" (the record's JSON keeps null)."""
    return "none" if value is None else " ".join(str(value).split())


def provenance_markdown(p: dict) -> str:
    """A two-column Markdown table of a provenance record, for REPORT.md.

    Parameters
    ----------
    p : dict
        A record from [`provenance`][inertial_dr.core.provenance.provenance] (any flat dict of str keys works).

    Returns
    -------
    str
        The table, one row per key in order, each value on one line; None reads "none".
        Ends with a newline.
    """
    rows = ["| provenance | value |", "|---|---|"]
    rows += [f"| {key} | {_text(value).replace('|', '∣')} |" for key, value in p.items()]
    return "\n".join(rows) + "\n"

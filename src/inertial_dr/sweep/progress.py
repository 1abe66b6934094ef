"""A running sweep's rows as they finish: the journal (and [`read_journal`][inertial_dr.sweep.progress.read_journal] to read it
back), the progress bar and the no-progress clock that every backend polls."""

from __future__ import annotations

import json
import time
from pathlib import Path

from inertial_dr.sweep.runs import _failure_row
from inertial_dr.sweep.table import SweepTable

#: How often (s) a backend wakes from waiting on its workers to check the no-progress clock.
_POLL_S = 0.5


class _Rows:
    """The rows as they finish: journal, progress bar and the no-progress clock."""

    def __init__(self, scenarios, journal, bar, stall_timeout_s: float):
        self.scenarios = scenarios
        self.rows: list[dict | None] = [None] * len(scenarios)
        self.bar = bar
        self.stall_timeout_s = stall_timeout_s
        self.last_progress = time.monotonic()
        self.journal = None
        if journal is not None:
            path = Path(journal)
            path.parent.mkdir(parents=True, exist_ok=True)
            self.journal = open(path, "w", encoding="utf-8")

    def done(self, i: int, row: dict) -> None:
        if self.rows[i] is not None:
            return
        self.rows[i] = row
        self.last_progress = time.monotonic()
        if self.journal is not None:
            self.journal.write(json.dumps({"index": i, **row}, allow_nan=True) + "\n")
            self.journal.flush()  # one row per line, on disk as soon as it is known
        if self.bar is not None:
            self.bar.update(1)

    def fail(self, i: int, status: str, message: str) -> None:
        self.done(i, _failure_row(self.scenarios[i], status, message))

    def pending(self) -> list[int]:
        return [i for i, r in enumerate(self.rows) if r is None]

    def lose_pending(self, message: str) -> None:
        for i in self.pending():
            self.fail(i, "lost", message)

    def stalled(self) -> bool:
        return time.monotonic() - self.last_progress > self.stall_timeout_s

    def stall_message(self) -> str:
        return f"not finished: no run finished for {self.stall_timeout_s:g} s (stall_timeout_s), the sweep stopped"

    def table(self) -> SweepTable:
        return SweepTable.from_rows(self.rows)

    def close(self) -> None:
        if self.journal is not None:
            self.journal.close()
        if self.bar is not None:
            self.bar.close()


def read_journal(path: str | Path) -> list[dict]:
    """The rows a sweep appended to its journal, each with its ``index`` in the input order.

    The journal has one JSON object per line: a row (``name``, ``status``, ``message``,
    ``max_error``, ``mse``, ``samples``, ``wall_s``, ``params``) plus ``index``; NaN is
    written as ``NaN``. A last line cut short by a kill is skipped.
    """
    rows = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        try:
            rows.append(json.loads(line))
        except ValueError:
            continue
    return rows


def _bar(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc="sweep", unit="run")

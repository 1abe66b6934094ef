"""A running sweep's rows as they finish: the journal ([`journal`][inertial_dr.sweep.journal]), the progress bar and the
no-progress clock that every backend polls, and the units of work still to run."""

from __future__ import annotations

import time

from inertial_dr.core.journal import write_record
from inertial_dr.sweep.journal import grid_digest, open_journal
from inertial_dr.sweep.runs import _failure_row, jobs, run_one
from inertial_dr.sweep.table import SweepTable

#: How often (s) a backend wakes from waiting on its workers to check the no-progress clock.
_POLL_S = 0.5


class _Rows:
    """The rows as they finish: journal, progress bar and the no-progress clock. With ``resume``,
    the rows a journal of the same grid already holds count as finished (and are not run)."""

    def __init__(self, scenarios, journal, bar, stall_timeout_s: float, run=run_one, resume: bool = False,
                 groups=None):
        self.scenarios, self.groups = scenarios, groups
        self.rows: list[dict | None] = [None] * len(scenarios)
        self.shown = [0.0] * len(scenarios)  # each run's share of the bar shown so far
        self.bar = bar
        self.stall_timeout_s = stall_timeout_s
        self.last_progress = time.monotonic()
        self.journal = None
        if journal is not None:
            self.journal, finished = open_journal(journal, grid_digest(scenarios, run), len(scenarios), resume)
            for i, row in finished.items():
                self.rows[i] = {k: v for k, v in row.items() if k != "index"}
            if self.bar is not None and finished:
                self.bar.update(len(finished))

    def done(self, i: int, row: dict) -> None:
        if self.rows[i] is not None:
            return
        self.rows[i] = row
        self.last_progress = time.monotonic()
        if self.journal is not None:
            write_record(self.journal, {"index": i, **row})  # on disk as soon as it is known
        if self.bar is not None:
            self.bar.update(1.0 - self.shown[i])
        self.shown[i] = 1.0

    def progress(self, unit: tuple, fraction: float) -> None:
        """A unit of work still running has done ``fraction`` of its simulated time: the bar moves,
        and the no-progress clock starts again (a long run is not a stalled one)."""
        self.last_progress = time.monotonic()
        fraction = min(max(float(fraction), 0.0), 1.0)
        for i in unit:
            if self.rows[i] is None and fraction > self.shown[i]:
                if self.bar is not None:
                    self.bar.update(fraction - self.shown[i])
                self.shown[i] = fraction

    def fail(self, i: int, status: str, message: str) -> None:
        self.done(i, _failure_row(self.scenarios[i], status, message))

    def pending(self) -> list[int]:
        return [i for i, r in enumerate(self.rows) if r is None]

    def units(self, n_workers: int, batch_size: int, units_per_worker: int = 4) -> list[tuple[int, ...]]:
        """The pending runs cut into units of work ([`jobs`][inertial_dr.sweep.runs.jobs])."""
        todo = self.pending()
        groups = None if self.groups is None else [self.groups[i] for i in todo]
        return [tuple(todo[k] for k in u)
                for u in jobs([self.scenarios[i] for i in todo], n_workers, batch_size, units_per_worker, groups)]

    def lose_pending(self, message: str) -> None:
        for i in self.pending():
            self.fail(i, "lost", message)

    def stalled(self) -> bool:
        return time.monotonic() - self.last_progress > self.stall_timeout_s

    def stall_message(self) -> str:
        return (f"not finished: no run finished or moved for {self.stall_timeout_s:g} s (stall_timeout_s), "
                "the sweep stopped")

    def table(self) -> SweepTable:
        return SweepTable.from_rows(self.rows)

    def close(self) -> None:
        if self.journal is not None:
            self.journal.close()
        if self.bar is not None:
            self.bar.close()


def _bar(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    # runs in a worker process move it as they go: it counts tenths of a run
    return tqdm(total=total, desc="sweep", unit="run",
                bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total} runs [{elapsed}<{remaining}]")

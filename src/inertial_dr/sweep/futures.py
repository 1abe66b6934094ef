"""Sweeps on your own ``concurrent.futures.Executor``, and the rows of a finished future
(shared with the Dask backend): a transport failure becomes a failure row per scenario."""

from __future__ import annotations

from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Executor
from concurrent.futures import wait as futures_wait

from inertial_dr.sweep.progress import _POLL_S, _Rows
from inertial_dr.sweep.runs import _failure_row


def _run_executor(rows: _Rows, pool: Executor, run) -> None:
    futures = {pool.submit(run, rows.scenarios[i]): i for i in rows.pending()}
    pending = set(futures)
    while pending:
        done, pending = futures_wait(pending, timeout=_POLL_S, return_when=FIRST_COMPLETED)
        for fut in done:
            i = futures[fut]
            rows.done(i, _rows_or_failure(fut, [rows.scenarios[i]], unit=False)[0])
        if pending and rows.stalled():
            for fut in pending:
                fut.cancel()
            rows.lose_pending(rows.stall_message())
            return


def _rows_or_failure(fut, scenarios: list, unit: bool = True) -> list[dict]:
    """The rows of a finished future (a unit of work's list of rows, or with ``unit=False`` one
    run's row), or a failure row per scenario if the transport failed (a scenario that cannot
    be pickled: ``error``; a worker that died: ``lost``)."""
    try:
        result = fut.result()
        return result if unit else [result]
    except Exception as exc:  # the run's own errors are already rows; this is transport
        lost = isinstance(exc, BrokenExecutor) or type(exc).__name__ == "KilledWorker"
        return [_failure_row(sc, "lost" if lost else "error", f"{type(exc).__name__}: {exc}") for sc in scenarios]

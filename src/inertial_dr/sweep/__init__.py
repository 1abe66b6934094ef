"""Parameter sweeps: many closed-loop runs in parallel, gathered into one table of metrics.

``sweep(scenarios)`` runs on a local process pool by default; given a Dask distributed
``Client`` (or a scheduler address, ``inertial-dr sweep --scheduler tcp://HOST:PORT``) it
runs on that cluster through ``dask.distributed`` (optional: ``pip install
'inertial_dr[cluster]'``). A run that fails (a diverged simulation, a bad parameter) becomes
a row with its status, message and parameters; the other runs are not lost.

Reliability: every sweep ends in bounded time. A run whose worker process dies is retried
on a fresh worker (``max_retries``) and otherwise reported as ``lost``; when no run finishes
(or, on local processes, moves: a worker reports its runs' simulated time, which also moves the
progress bar) for ``stall_timeout_s`` (default 600 s), or a Dask cluster has no worker for
``connect_timeout_s`` (default 30 s), the unfinished runs are reported as ``lost``. Local
workers die with the sweep's process (even on SIGKILL); SIGTERM and Ctrl-C stop them and
raise [`SweepInterrupted`][inertial_dr.sweep.interrupt.SweepInterrupted] with the table so far. Between sweeps the local workers stay warm for the
next sweep of the same process ([`stop_workers`][inertial_dr.sweep.workers.stop_workers] ends them), so only the first pays their start. With ``journal=PATH`` each row is
appended to PATH as it finishes (JSON lines, [`read_journal`][inertial_dr.sweep.journal.read_journal]), and with ``resume=True`` a
rerun of the same grid keeps the rows its journal holds and runs only the others.

Build grids with [`grid`][inertial_dr.sweep.grids.grid] (a Cartesian product over Scenario fields) and
[`sine_disturbances`][inertial_dr.sweep.grids.sine_disturbances] / [`seeded`][inertial_dr.sweep.grids.seeded] for the disturbance and random-seed axes.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from pathlib import Path

from inertial_dr.core.checks import check_int, check_number
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.sim import Scenario
from inertial_dr.sweep.cluster import _run_dask, check_scheduler_address
from inertial_dr.sweep.futures import _run_executor
from inertial_dr.sweep.grids import InvalidScenario, grid, monte_carlo, seeded, sine_disturbances, sine_grid
from inertial_dr.core.processes import signals_interrupt
from inertial_dr.sweep.interrupt import SweepInterrupted
from inertial_dr.sweep.journal import read_journal
from inertial_dr.sweep.pool import _run_local, exit_if_importing_main
from inertial_dr.sweep.progress import _bar, _Rows
from inertial_dr.sweep.runs import BATCH_SIZE, MIN_BATCH, Runner, jobs, run_batch, run_job, run_one
from inertial_dr.sweep.table import AXES, STATUSES, SweepTable
from inertial_dr.sweep.workers import stop_workers

__all__ = [
    "AXES", "BATCH_SIZE", "MAX_RETRIES", "MIN_BATCH", "STALL_TIMEOUT_S", "STATUSES", "WORKER_TIMEOUT_S",
    "InvalidScenario", "SweepInterrupted", "SweepTable", "check_scheduler_address", "grid", "jobs", "monte_carlo",
    "Runner", "read_journal", "run_batch", "run_job", "run_one", "seeded", "sine_disturbances", "sine_grid", "stop_workers", "sweep",
]

STALL_TIMEOUT_S = 600.0
WORKER_TIMEOUT_S = 30.0
MAX_RETRIES = 2


def sweep(
    scenarios: Sequence[Scenario],
    executor: Executor | object | str | None = None,
    *,
    workers: int | None = None,
    progress: bool = True,
    run: Callable[[Scenario], dict] = run_one,
    connect_timeout_s: float = WORKER_TIMEOUT_S,
    stall_timeout_s: float = STALL_TIMEOUT_S,
    max_retries: int = MAX_RETRIES,
    journal: str | Path | None = None,
    batch_size: int = BATCH_SIZE,
    units_per_worker: int = 4,
    resume: bool = False,
    groups: Sequence | None = None,
) -> SweepTable:
    """Run every scenario and gather one [`SweepTable`][inertial_dr.sweep.table.SweepTable] (rows in the input order).

    Parameters
    ----------
    scenarios : sequence of Scenario
        The runs (e.g. from [`grid`][inertial_dr.sweep.grids.grid]).
    executor : None, Executor, dask.distributed.Client or str
        None: a local process pool of ``workers`` processes (default: the CPU count) that
        die with the sweep's process and are kept warm for its next sweep; a ``concurrent.futures.Executor`` (yours; it is not
        shut down); a ``dask.distributed.Client``, or a scheduler address such as
        ``"tcp://HOST:8786"``, to run on that cluster.
    workers : int, optional
        Local worker processes (>= 1).
    progress : bool
        Show a progress bar.
    run : Runner or callable
        A [`Runner`][inertial_dr.sweep.runs.Runner] (default [`run_one`][inertial_dr.sweep.runs.run_one]: a row of metrics per
        run), which also runs batches, or a picklable top-level function returning a row.
    connect_timeout_s : float
        Bounds the wait for a scheduler given by address, for its first worker, and how long
        a Dask sweep goes on with no worker at all before its unfinished runs are ``lost``.
    stall_timeout_s : float
        No-progress deadline: when no run has finished (or, on local processes, moved) for this
        long (s), the sweep stops and reports its unfinished runs as ``lost``.
    max_retries : int
        A run whose local worker process dies is run again on a fresh worker up to this many
        times, then reported as ``lost``. Runs on the other workers are not affected.
        A batch (see ``batch_size``) is retried, or lost, as a whole.
    journal : str or Path, optional
        Append every row here as it finishes (JSON lines, see [`read_journal`][inertial_dr.sweep.journal.read_journal]), so an
        interrupted or killed sweep keeps its finished work.
    batch_size : int
        The local pool and Dask send scenarios that share a robot, schedule and duration
        ([`batch_key`][inertial_dr.sim.batch.batch_key]) as batches of up to this many, each run by
        [`simulate_batch`][inertial_dr.sim.batch.simulate_batch] (rows as [`run_one`][inertial_dr.sweep.runs.run_one]'s, metrics
        equal to rounding); see [`jobs`][inertial_dr.sweep.runs.jobs]. 1, or a ``run`` that is not a Runner, sends single runs.
    units_per_worker : int
        The fewest units of work each local worker gets ([`jobs`][inertial_dr.sweep.runs.jobs]; 1: its share of the runs
        in lockstep).
    resume : bool
        With a ``journal`` of the same grid (same scenarios, run function and package version)
        already on disk, keep its finished rows (``lost`` ones aside), run only the others and
        append to it; False (default) starts the journal afresh.
    groups : sequence of hashable, optional
        One label per scenario: scenarios of one label (sharing a batch key) run as one unit of
        work, a batch cut only at ``batch_size`` ([`jobs`][inertial_dr.sweep.runs.jobs]; e.g. a sea-state cell's records).

    Returns
    -------
    SweepTable
        One row per scenario, failed and lost runs included.

    Raises
    ------
    SweepInterrupted
        SIGINT or SIGTERM arrived (the workers are stopped; the exception holds the table).
    ConfigurationError
        A bad option, a Dask scheduler that cannot be reached, or (resuming) a journal of
        another grid.
    MainGuardError
        The script calls ``sweep`` outside ``if __name__ == "__main__":``, so each local worker
        would start the sweep again as it imports the script; a script stops with one line.
    """
    exit_if_importing_main()
    scenarios = list(scenarios)
    if workers is not None:
        workers = check_int(workers, "workers", minimum=1)
    connect_timeout_s = check_number(connect_timeout_s, "connect_timeout_s", positive=True)
    stall_timeout_s = check_number(stall_timeout_s, "stall_timeout_s", positive=True)
    max_retries = check_int(max_retries, "max_retries", minimum=0)
    batch_size = check_int(batch_size, "batch_size", minimum=1) if isinstance(run, Runner) else 1
    units_per_worker = check_int(units_per_worker, "units_per_worker", minimum=1)
    if not scenarios:
        return SweepTable.from_rows([])
    if groups is not None and len(groups) != len(scenarios):
        raise ConfigurationError(f"groups needs one label per scenario: {len(groups)} for {len(scenarios)}")
    rows = _Rows(scenarios, journal, _bar(len(scenarios), progress), stall_timeout_s, run, resume,
                 None if groups is None else list(groups))
    try:
        with signals_interrupt() as caught:
            try:
                if not rows.pending():
                    pass  # all finished before (a resumed journal)
                elif executor is None:
                    n = min(workers or os.cpu_count() or 1, len(rows.pending()))
                    _run_local(rows, run, n, max_retries, rows.units(n, batch_size, units_per_worker))
                elif isinstance(executor, Executor):
                    _run_executor(rows, executor, run)
                else:
                    _run_dask(rows, executor, run, connect_timeout_s, batch_size)
            except KeyboardInterrupt:
                signum = caught[0] if caught else signal.SIGINT
                rows.lose_pending(f"not finished: the sweep was interrupted by {signal.Signals(signum).name}")
                raise SweepInterrupted(rows.table(), signum) from None
    finally:
        rows.close()
    return rows.table()

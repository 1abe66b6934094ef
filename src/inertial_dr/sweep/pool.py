"""The local process pool: one unit of work at a time per worker process
([`workers`][inertial_dr.sweep.workers]: spawned, warm, kept between sweeps), retries of a unit whose worker died,
and a fast end when workers cannot start."""

from __future__ import annotations

import collections
import multiprocessing
import multiprocessing.connection
import os
import signal
import sys

from inertial_dr.core.errors import MainGuardError
from inertial_dr.sweep.progress import _POLL_S, _Rows
from inertial_dr.sweep.workers import (_READY, _STALE, Progress, _LocalWorker, _PipeBar, park_workers,  # noqa: F401
                                       pickled_run, take_workers)


def _run_local(rows: _Rows, run, n_workers: int, max_retries: int, units: list[tuple[int, ...]]) -> None:
    """One unit of work (a run, or a batch of runs: ``units``) at a time per worker process, so
    a dead worker costs only its own unit: that unit goes back to the queue for a fresh worker
    (``max_retries`` times, then its runs are ``lost``). A worker gets work only once it is
    ready (started, warmed up and holding this sweep's run), so a death during start-up costs no
    run. The free workers are kept for the next sweep unless this one is interrupted."""
    ctx = multiprocessing.get_context("spawn")  # no fork of a threaded parent; workers start clean
    run_bytes = pickled_run(run)
    pool = take_workers(ctx, n_workers, run_bytes)
    try:
        _drive(rows, pool, ctx, run_bytes, max_retries, units)
    except BaseException:
        for w in pool:
            w.stop()
        raise
    park_workers(pool)


def _drive(rows: _Rows, pool: list[_LocalWorker], ctx, run_bytes: bytes, max_retries: int,
           units: list[tuple[int, ...]]) -> None:
    """`_run_local`'s loop: hand out units, gather rows, replace dead workers."""
    n_workers = len(pool)
    queue = collections.deque(units)
    attempts = {u: 0 for u in units}
    startup_deaths = 0  # in a row, on their own (not killed): a broken environment fails fast
    while queue or any(w.index is not None for w in pool):
        for w in pool:
            while w.ready and w.index is None and queue:
                u = queue.popleft()
                problem = w.assign(u, [rows.scenarios[i] for i in u])
                if problem and len(u) > 1:  # a member that cannot be shipped: send them one by one
                    queue.extendleft((i,) for i in reversed(u))
                    attempts.update({(i,): 0 for i in u})
                elif problem:
                    rows.fail(u[0], "error", problem)
        ready = multiprocessing.connection.wait([w.conn for w in pool] + [w.process.sentinel for w in pool],
                                                timeout=_POLL_S)
        for k, w in enumerate(pool):
            if w.conn not in ready and w.process.sentinel not in ready:
                continue
            message = w.receive()
            if message == _READY:
                startup_deaths = 0
            elif isinstance(message, Progress):
                rows.progress(message.unit, message.fraction)
            elif isinstance(message, tuple):
                u, unit_rows = message
                for i, row in zip(u, unit_rows):
                    rows.done(i, row)
            elif message == _STALE:
                pass  # a warm worker's answer to an earlier sweep's run
            elif w.index is None:  # died idle or starting: nothing of ours was on it
                w.stop(grace_s=1.0)  # its pipe is closed; let it exit with its own code
                if not w.ready and w.process.exitcode == _UNGUARDED_EXIT:
                    raise MainGuardError(UNGUARDED_MESSAGE)
                if not w.ready and w.process.exitcode not in _KILLED:
                    startup_deaths, startup_exit = startup_deaths + 1, w.process.exitcode
                pool[k] = _LocalWorker(ctx, run_bytes)
            else:
                u = w.index
                w.stop(grace_s=1.0)
                attempts[u] += 1
                if attempts[u] > max_retries:
                    for i in u:
                        rows.fail(i, "lost", f"its worker process died (exit code {w.process.exitcode}) on each "
                                             f"of {attempts[u]} attempts")
                else:
                    queue.appendleft(u)
                pool[k] = _LocalWorker(ctx, run_bytes)
        if startup_deaths > 3 * n_workers:
            rows.lose_pending(f"not run: {startup_deaths} worker processes in a row exited while starting "
                              f"(last exit code {startup_exit})")
            return
        if rows.stalled():
            rows.lose_pending(rows.stall_message())
            return


#: The exit code of a worker that found, while importing the script, that the script starts a
#: sweep (``exit_if_importing_main``): the sweep stops with ``UNGUARDED_MESSAGE``.
_UNGUARDED_EXIT = 86
UNGUARDED_MESSAGE = ('inertial_dr: this script starts a sweep when it is imported; put the code that calls sweep() '
                     'under `if __name__ == "__main__":` (each worker process imports the script, and without '
                     'the guard would start the sweep again)')


def exit_if_importing_main() -> None:
    """In a worker process that is importing the user's script (spawn runs the script's top
    level again, as ``__mp_main__``), exit at once, silently, with ``_UNGUARDED_EXIT``: the
    script calls sweep() outside ``if __name__ == "__main__":``, and the sweep's own process
    reports it in one line. Anywhere else, do nothing."""
    # multiprocessing's own test (its "bootstrapping phase" RuntimeError): a spawned process is
    # "inheriting" until it has imported the parent's __main__ as __mp_main__.
    if "__mp_main__" in sys.modules and getattr(multiprocessing.current_process(), "_inheriting", False):
        os._exit(_UNGUARDED_EXIT)


#: Exit codes of a worker killed from outside, or parked and idle past its timeout: not a failed start.
_KILLED = (-signal.SIGKILL, -signal.SIGTERM, 0)

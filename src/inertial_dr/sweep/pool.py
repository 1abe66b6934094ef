"""The local process pool: one unit of work at a time per spawned worker process, workers
that die with the sweep's process (even on SIGKILL), retries of a unit whose worker died,
and a fast end when workers cannot start."""

from __future__ import annotations

import collections
import contextlib
import multiprocessing
import multiprocessing.connection
import os
import pickle
import signal
import sys
import time
from typing import NamedTuple

from inertial_dr.core.errors import InertialDRError, MainGuardError
from inertial_dr.core.processes import ignoring_sigint, worker_init
from inertial_dr.sweep.grids import sine_grid
from inertial_dr.sweep.progress import _POLL_S, _Rows
from inertial_dr.sweep.runs import Runner, _failure_row, run_batch, run_job


def _run_local(rows: _Rows, run, n_workers: int, max_retries: int, units: list[tuple[int, ...]]) -> None:
    """One unit of work (a run, or a batch of runs: ``units``) at a time per worker process, so
    a dead worker costs only its own unit: that unit goes back to the queue for a fresh worker
    (``max_retries`` times, then its runs are ``lost``). A worker gets work only once it is
    ready (started and warmed up), so a death during start-up costs no run."""
    ctx = multiprocessing.get_context("spawn")  # no fork of a threaded parent; workers start clean
    queue = collections.deque(units)
    attempts = {u: 0 for u in units}
    pool = [_LocalWorker(ctx, run) for _ in range(n_workers)]
    startup_deaths = 0  # in a row, on their own (not killed): a broken environment fails fast
    try:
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
                    w.ready, startup_deaths = True, 0
                elif isinstance(message, Progress):
                    rows.progress(message.unit, message.fraction)
                elif message is not None:
                    u, unit_rows = message
                    for i, row in zip(u, unit_rows):
                        rows.done(i, row)
                elif w.index is None:  # died idle or starting: nothing of ours was on it
                    w.stop(grace_s=1.0)  # its pipe is closed; let it exit with its own code
                    if not w.ready and w.process.exitcode == _UNGUARDED_EXIT:
                        raise MainGuardError(UNGUARDED_MESSAGE)
                    if not w.ready and w.process.exitcode not in _KILLED:
                        startup_deaths, startup_exit = startup_deaths + 1, w.process.exitcode
                    pool[k] = _LocalWorker(ctx, run)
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
                    pool[k] = _LocalWorker(ctx, run)
            if startup_deaths > 3 * n_workers:
                rows.lose_pending(f"not run: {startup_deaths} worker processes in a row exited while starting "
                                  f"(last exit code {startup_exit})")
                return
            if rows.stalled():
                rows.lose_pending(rows.stall_message())
                return
    finally:
        for w in pool:
            w.stop()


_READY = "ready"


class Progress(NamedTuple):
    """A worker's word on how far its unit of work has run (the share of its simulated time)."""

    unit: tuple
    fraction: float


class _PipeBar:
    """The progress bar a worker's run moves (``n``, ``update``, ``close``, as tqdm's): its
    simulated time goes to the sweep's process as [`Progress`][inertial_dr.sweep.pool.Progress], at most every ``_POLL_S``."""

    def __init__(self, conn, unit: tuple, duration_s: float):
        self.conn, self.unit, self.duration_s = conn, unit, max(float(duration_s), 1e-300)
        self.n, self._sent = 0.0, time.monotonic()

    def update(self, seconds: float) -> None:
        self.n += seconds
        if time.monotonic() - self._sent >= _POLL_S and self.n < self.duration_s:
            self._sent = time.monotonic()
            with contextlib.suppress(OSError):  # the parent reads it, or has gone
                self.conn.send_bytes(pickle.dumps(Progress(self.unit, self.n / self.duration_s)))

    def close(self) -> None:
        """Nothing to close: the unit's rows follow."""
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


_KILLED = (-signal.SIGKILL, -signal.SIGTERM)  # exit codes of a process killed from outside


class _LocalWorker:
    """A worker process, the parent's end of its pipe, whether it has started (``ready``) and
    the unit of work it holds (``index``: a tuple of scenario indices)."""

    def __init__(self, ctx, run):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_worker_main, args=(child, run, os.getpid()), daemon=True,
                                   name="inertial_dr sweep worker")
        with ignoring_sigint():
            self.process.start()
        child.close()
        self.ready = False
        self.index: tuple[int, ...] | None = None

    def assign(self, unit: tuple[int, ...], scenarios: list) -> str:
        """Send a unit of work; returns why it cannot be sent ("" when sent). A worker that died
        meanwhile shows up as dead in `receive`, and the unit goes back to the queue."""
        try:
            data = pickle.dumps((unit, scenarios), protocol=pickle.HIGHEST_PROTOCOL)
        except (pickle.PicklingError, TypeError, AttributeError) as exc:
            return f"cannot send the scenario to a worker process: {type(exc).__name__}: {exc}"
        with contextlib.suppress(OSError):
            self.conn.send_bytes(data)
        self.index = unit
        return ""

    def receive(self):
        """``_READY``, a [`Progress`][inertial_dr.sweep.pool.Progress], ``(unit, rows)``, or None if the worker died."""
        try:
            if self.conn.poll():
                message = pickle.loads(self.conn.recv_bytes())
                if message != _READY and not isinstance(message, Progress):
                    self.index = None
                return message
        except (EOFError, OSError):
            pass
        return None

    def stop(self, grace_s: float = 0.0) -> None:
        """Kill the process if it has not exited within ``grace_s``."""
        self.process.join(grace_s)
        if self.process.is_alive():
            self.process.kill()
        self.process.join(5.0)
        self.conn.close()
        self.index = None


def _worker_main(conn, run, parent_pid: int) -> None:
    """A local worker: take (unit, scenarios) from the pipe, send back (unit, rows), until the
    pipe closes. It dies with the parent; Ctrl-C is the parent's to handle."""
    worker_init(parent_pid)
    if isinstance(run, Runner):
        _warm_up()
    conn.send_bytes(pickle.dumps(_READY))
    while True:
        try:
            unit, scenarios = pickle.loads(conn.recv_bytes())
        except (EOFError, OSError):
            return
        bar = _PipeBar(conn, unit, getattr(scenarios[0], "duration_s", 0.0)) if isinstance(run, Runner) else None
        try:
            rows = run_job(scenarios, run, progress=bar)
        except Exception as exc:  # a user's run function that raises still gives a row
            rows = [_failure_row(sc, "error", f"{type(exc).__name__}: {exc}") for sc in scenarios]
        try:
            data = pickle.dumps((unit, rows), protocol=pickle.HIGHEST_PROTOCOL)
        except (pickle.PicklingError, TypeError, AttributeError) as exc:
            data = pickle.dumps((unit, [_failure_row(sc, "error", f"the row cannot be sent back: {exc}")
                                        for sc in scenarios]))
        try:
            conn.send_bytes(data)
        except OSError:
            return


def _warm_up() -> None:
    """Load what a first run loads (the robot, the compiled kernels, the batch's too) before
    taking real runs: a tenth of a second per run otherwise spent, with a run on board, in the
    first one."""
    with contextlib.suppress(InertialDRError):
        run_batch(sine_grid(0.01, kc=[1.0, 2.0]))

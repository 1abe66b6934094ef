"""The local pool's worker processes, kept warm between sweeps.

A worker is spawned once, dies with the process that started it (even on SIGKILL), and once it
has loaded what a run loads (the package, the compiled kernels, a robot: about a second) it takes
units of work from any number of sweeps in turn. A sweep sends each worker its run function
first; a worker that cannot load it exits with code 1, as one that cannot start. When a sweep
ends, its idle workers wait for the next sweep of the same process (up to [`IDLE_TIMEOUT_S`][inertial_dr.sweep.workers.IDLE_TIMEOUT_S]);
the workers of an interrupted sweep, and a worker still busy with a unit nobody waits for, are
killed. A module a run imports is loaded once per worker: after editing one, call
[`stop_workers`][inertial_dr.sweep.workers.stop_workers] so the next sweep starts fresh workers.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import threading
import time
from typing import NamedTuple
from multiprocessing.reduction import ForkingPickler

from inertial_dr.core.errors import InertialDRError
from inertial_dr.core.processes import ignoring_sigint, worker_init
from inertial_dr.sweep.grids import sine_grid
from inertial_dr.sweep.progress import _POLL_S
from inertial_dr.sweep.runs import Runner, _failure_row, run_batch, run_job

#: How long (s) an idle worker waits for another sweep before it exits on its own.
IDLE_TIMEOUT_S = 300.0

_RUN, _UNIT, _IDLE = "run", "unit", "idle"  # what a worker is sent
_READY, _ROWS = "ready", "rows"  # what it sends back
#: What `_LocalWorker.receive` returns for a worker's answer to an earlier sweep's run.
_STALE = "stale"


class Progress(NamedTuple):
    """A worker's word on how far its unit of work has run (the share of its simulated time)."""

    unit: tuple
    fraction: float


class _PipeBar:
    """The progress bar a worker's run moves (``n``, ``update``, ``close``, as tqdm's): its
    simulated time goes to the sweep's process as [`Progress`][inertial_dr.sweep.workers.Progress], at most every ``_POLL_S``."""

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


class _LocalWorker:
    """A worker process (started, and sent ``run_bytes`` to load), the parent's end of its pipe,
    whether it has loaded this sweep's run (``ready``) and the unit of work it holds (``index``:
    a tuple of scenario indices)."""

    def __init__(self, ctx, run_bytes: bytes):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_worker_main, args=(child, os.getpid()), daemon=True,
                                   name="inertial_dr sweep worker")
        with ignoring_sigint():
            self.process.start()
        child.close()
        self.ready = False
        self.index: tuple[int, ...] | None = None
        self.loads = 0  # run functions sent: a "ready" names the one it answers
        self.load(run_bytes)

    def load(self, run_bytes: bytes) -> None:
        """Send this sweep's run function (pickled); the worker answers ``_READY`` once loaded.
        A worker that died meanwhile shows up as dead in `receive`."""
        self.ready, self.loads = False, self.loads + 1
        self._send(pickle.dumps((_RUN, self.loads, run_bytes), protocol=pickle.HIGHEST_PROTOCOL))

    def assign(self, unit: tuple[int, ...], scenarios: list) -> str:
        """Send a unit of work; returns why it cannot be sent ("" when sent). A worker that died
        meanwhile shows up as dead in `receive`, and the unit goes back to the queue."""
        try:
            data = pickle.dumps((_UNIT, unit, scenarios), protocol=pickle.HIGHEST_PROTOCOL)
        except (pickle.PicklingError, TypeError, AttributeError) as exc:
            return f"cannot send the scenario to a worker process: {type(exc).__name__}: {exc}"
        self._send(data)
        self.index = unit
        return ""

    def receive(self):
        """``_READY`` (this sweep's run is loaded), a [`Progress`][inertial_dr.sweep.workers.Progress],
        ``(unit, rows)``, ``_STALE`` (the answer to an earlier sweep's run), or None if the worker died."""
        try:
            if self.conn.poll():
                message = pickle.loads(self.conn.recv_bytes())
                if isinstance(message, Progress):
                    return message
                if message[0] == _READY:
                    if message[1] != self.loads:
                        return _STALE
                    self.ready = True
                    return _READY
                self.index = None
                return message[1], message[2]
        except (EOFError, OSError):
            pass
        return None

    def free(self) -> bool:
        """Alive and holding no unit (ready, or still loading): fit for the next sweep."""
        return self.index is None and self.process.is_alive()

    def park(self) -> None:
        """Between sweeps: the worker exits by itself after `IDLE_TIMEOUT_S` without work."""
        self.ready = False
        self._send(pickle.dumps((_IDLE, IDLE_TIMEOUT_S)))

    def stop(self, grace_s: float = 0.0) -> None:
        """Kill the process if it has not exited within ``grace_s``."""
        self.process.join(grace_s)
        if self.process.is_alive():
            self.process.kill()
        self.process.join(5.0)
        self.conn.close()
        self.index = None

    def _send(self, data: bytes) -> None:
        with contextlib.suppress(OSError):
            self.conn.send_bytes(data)


def pickled_run(run) -> bytes:
    """``run`` as a worker loads it (multiprocessing's pickler, as for a process's arguments).

    Parameters
    ----------
    run : Runner or callable
        The sweep's run function.

    Returns
    -------
    bytes
    """
    return bytes(ForkingPickler.dumps(run))


# ------------------------------------------------------------------ warm workers between sweeps

_parked: list[_LocalWorker] = []
_lock = threading.Lock()


def _forget_parked() -> None:
    """In a forked child: the parked workers are its parent's, not its to use or stop."""
    global _lock
    _parked.clear()
    _lock = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_parked)


def take_workers(ctx, n: int, run_bytes: bytes) -> list[_LocalWorker]:
    """``n`` workers for a sweep: parked ones first, then new ones; each is sent the run.

    Parameters
    ----------
    ctx : multiprocessing context
        The spawn context new workers start in.
    n : int
        How many.
    run_bytes : bytes
        [`pickled_run`][inertial_dr.sweep.workers.pickled_run] of the sweep's run function.

    Returns
    -------
    list of _LocalWorker
    """
    with _lock:
        alive = [w for w in _parked if w.process.is_alive()]
        for w in _parked:
            if w not in alive:
                w.stop()
        taken, _parked[:] = alive[:n], alive[n:]
    for w in taken:
        w.load(run_bytes)
    return taken + [_LocalWorker(ctx, run_bytes) for _ in range(n - len(taken))]


def park_workers(workers: list[_LocalWorker]) -> None:
    """After a sweep: keep its free workers for the next one (at most the CPU count, or this
    sweep's pool if larger), kill the others (busy with a unit nobody waits for, or dead).

    Parameters
    ----------
    workers : list of _LocalWorker
        The sweep's pool.
    """
    with _lock:
        for w in workers:
            if w.free() and len(_parked) < max(os.cpu_count() or 1, len(workers)):
                w.park()
                _parked.append(w)
            else:
                w.stop()


def stop_workers() -> int:
    """Stop the local workers kept warm between sweeps (they also exit with this process, and
    by themselves after [`IDLE_TIMEOUT_S`][inertial_dr.sweep.workers.IDLE_TIMEOUT_S] idle). The next sweep starts new ones: call
    this after editing a module that a run imports, or to free their memory.

    Returns
    -------
    int
        How many were stopped.
    """
    with _lock:
        workers, _parked[:] = list(_parked), []
    for w in workers:
        w.stop()
    return len(workers)


# ---------------------------------------------------------------------------- the worker


def _worker_main(conn, parent_pid: int) -> None:
    """A local worker: load a run function, then take units of work and send back their rows,
    for as many sweeps as come, until the pipe closes or, parked, it idles past the timeout it
    was given (`IDLE_TIMEOUT_S`). It dies with the parent; Ctrl-C is the parent's to handle."""
    worker_init(parent_pid)
    run, warm, timeout = None, False, None
    while True:
        try:
            if timeout is not None and not conn.poll(timeout):
                return
            message = pickle.loads(conn.recv_bytes())
        except (EOFError, OSError):
            return
        timeout = None
        if message[0] == _IDLE:
            timeout = message[1]
            continue
        if message[0] == _RUN:
            run = pickle.loads(message[2])  # an import error here exits with code 1, as at start
            if isinstance(run, Runner) and not warm:
                _warm_up()
                warm = True
            reply = pickle.dumps((_READY, message[1]))
        else:
            reply = _unit_rows(message[1], message[2], run, conn)
        try:
            conn.send_bytes(reply)
        except OSError:
            return


def _unit_rows(unit: tuple[int, ...], scenarios: list, run, conn) -> bytes:
    """``(_ROWS, unit, rows)`` pickled: a user's run that raises, or a row that cannot be pickled,
    still gives a row per scenario. A toolkit run moves the sweep's bar as it goes (`Progress`)."""
    bar = _PipeBar(conn, unit, getattr(scenarios[0], "duration_s", 0.0)) if isinstance(run, Runner) else None
    try:
        rows = run_job(scenarios, run, progress=bar)
    except Exception as exc:
        rows = [_failure_row(sc, "error", f"{type(exc).__name__}: {exc}") for sc in scenarios]
    try:
        return pickle.dumps((_ROWS, unit, rows), protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError) as exc:
        return pickle.dumps((_ROWS, unit, [_failure_row(sc, "error", f"the row cannot be sent back: {exc}")
                                    for sc in scenarios]))


def _warm_up() -> None:
    """Load what a first run loads (the robot, the compiled kernels, the batch's too) before
    taking real runs: a tenth of a second per run otherwise spent, with a run on board, in the
    first one."""
    with contextlib.suppress(InertialDRError):
        run_batch(sine_grid(0.01, kc=[1.0, 2.0]))

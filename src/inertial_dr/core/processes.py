"""Worker processes that go with their parent, and signals that stop the main thread's work
cleanly: what the sweep's local pool and the calibration's pool share.

A worker calls [`worker_init`][inertial_dr.core.processes.worker_init] first (or is a ``multiprocessing`` pool's ``initializer``):
it then dies with its parent, even on the parent's SIGKILL, and leaves Ctrl-C to the parent.
Workers started inside [`ignoring_sigint`][inertial_dr.core.processes.ignoring_sigint] are also safe from a Ctrl-C while they import.
The parent runs its work inside [`signals_interrupt`][inertial_dr.core.processes.signals_interrupt], where SIGTERM raises
KeyboardInterrupt as SIGINT does, so its ``finally`` blocks stop the workers and keep what
was done.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time


@contextlib.contextmanager
def ignoring_sigint():
    """Start worker processes inside this block: they start with Ctrl-C ignored (an ignored
    signal stays ignored across exec, and Python then installs no KeyboardInterrupt handler), so
    a Ctrl-C while one is still importing does not print its traceback. In the main thread only."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def worker_init(parent_pid: int) -> None:
    """What a local worker process does first: die with its parent (even on the parent's
    SIGKILL) and leave Ctrl-C to the parent, which stops the workers itself. Also the
    ``initializer`` of a ``multiprocessing`` pool (``initargs=(os.getpid(),)``).

    Parameters
    ----------
    parent_pid : int
        The pid of the process that started the worker.
    """
    die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def signals_interrupt():
    """While the block runs in the main thread, SIGTERM raises KeyboardInterrupt as SIGINT does
    (where neither has a handler of its own), so ``finally`` blocks stop the workers and keep the
    work done; the list yielded receives the signal's number.

    Yields
    ------
    list of int
        The signals caught, in order.
    """
    caught: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return

    def handler(signum, frame):
        caught.append(signum)
        raise KeyboardInterrupt

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)
                if signal.getsignal(s) in (signal.SIG_DFL, signal.default_int_handler)}
    try:
        yield caught
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def die_with_parent(parent_pid: int, poll_s: float = 1.0) -> None:
    """Exit when the parent process goes, even by SIGKILL: the kernel's parent-death signal
    on Linux (prctl PR_SET_PDEATHSIG), and everywhere a thread that watches the parent pid.

    Parameters
    ----------
    parent_pid : int
        The pid of the process that started this one.
    poll_s : float
        How often the watching thread looks, s.
    """
    if sys.platform.startswith("linux"):
        import ctypes

        PR_SET_PDEATHSIG = 1
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(1)

    def watch():
        while os.getppid() == parent_pid:
            time.sleep(poll_s)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="parent watchdog").start()

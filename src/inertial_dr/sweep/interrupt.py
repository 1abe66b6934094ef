"""Stopping a sweep on SIGINT or SIGTERM: the signals raise KeyboardInterrupt while it runs,
and [`SweepInterrupted`][inertial_dr.sweep.interrupt.SweepInterrupted] carries the table so far."""

from __future__ import annotations

import contextlib
import signal
import threading

from inertial_dr.sweep.table import SweepTable


class SweepInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped a sweep: ``table`` holds every row (runs that had not
    finished are ``lost``), ``signum`` the signal."""

    def __init__(self, table: "SweepTable", signum: int):
        super().__init__(f"sweep interrupted by {signal.Signals(signum).name}")
        self.table = table
        self.signum = signum


@contextlib.contextmanager
def _signals_interrupt():
    """SIGTERM raises KeyboardInterrupt (as SIGINT does) while a sweep runs in the main thread;
    the list yielded receives the signal number."""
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

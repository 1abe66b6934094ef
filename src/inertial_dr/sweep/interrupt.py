"""Stopping a sweep on SIGINT or SIGTERM: the signals raise KeyboardInterrupt while it runs
([`inertial_dr.core.processes.signals_interrupt`][inertial_dr.core.processes.signals_interrupt]), and [`SweepInterrupted`][inertial_dr.sweep.interrupt.SweepInterrupted] carries
the table so far."""

from __future__ import annotations

import signal

from inertial_dr.sweep.table import SweepTable


class SweepInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped a sweep: ``table`` holds every row (runs that had not
    finished are ``lost``), ``signum`` the signal."""

    def __init__(self, table: "SweepTable", signum: int):
        super().__init__(f"sweep interrupted by {signal.Signals(signum).name}")
        self.table = table
        self.signum = signum

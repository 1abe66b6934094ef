"""The benchmark's results: rows of a printed table, the targets they are judged by, and the JSON."""

from __future__ import annotations

from inertial_dr.core.provenance import provenance

import math
import os
import platform
import sys
import time
from dataclasses import asdict, dataclass, field

import numpy as np
import pinocchio as pin

#: JSON key → (comparison, bound): every target is a ratio measured side by side, or a peak memory.
TARGETS = {
    "jpinv_over_jddag_single": (">=", 4.0),
    "jpinv_over_jddag_batch": (">=", 4.0),
    "jddag_over_jinv_single": ("<=", 2.0),
    "jddag_over_jinv_batch": ("<=", 2.0),
    "tick_over_floor": ("<=", 1.5),
    "mujoco_over_ours_closed_loop": ("<=", 1.0),
    "sweep_scaling_2_over_1": (">=", 1.7),
    "peak_rss_mb_1h": ("<=", 500.0),
    "public_jpinv_over_jddag_single": (">=", 4.0),
    "public_jpinv_over_jddag_batch": (">=", 4.0),
    "public_jddag_over_jinv_single": ("<=", 2.0),
    "batch_over_single_throughput": (">=", 2.2),
    "batch_over_single_throughput_ship": (">=", 2.0),
    "batch_over_single_throughput_space": (">=", 2.0),
    "seastate_map_speedup": (">=", 2.0),
    "calibrate_speedup": (">=", 2.0),
    "batch_over_floor": ("<=", 1.3),
    "batch_threads_2_over_1": (">=", 1.7),
    "ours_batch_over_mujoco_rollout": (">=", 1.0),
    "sim_speed_single": (">=", 100.0),
    "sim_speed_batch": (">=", 300.0),
    "sim_speed_ship_single": (">=", 40.0),
    "new_over_euler_single": (">=", 3.0),
    "ours_over_mujoco_equal_accuracy": (">=", 2.0),
    "seastate_cell_speedup": (">=", 3.0),
}


@dataclass
class Row:
    """One printed line: a figure with its unit, and its JSON ``key`` if it has one."""

    section: str
    label: str
    value: float | None
    unit: str = ""
    key: str | None = None
    note: str = ""

    @property
    def status(self) -> str:
        """``"met"``/``"MISSED"`` against [`TARGETS`][inertial_dr.bench.report.TARGETS], ``"n/a"`` without a value, else ``""``."""
        if self.key not in TARGETS:
            return ""
        if self.value is None or not math.isfinite(self.value):
            return "n/a"
        op, bound = TARGETS[self.key]
        met = self.value >= bound if op == ">=" else self.value <= bound
        return "met" if met else "MISSED"


@dataclass
class Report:
    """The rows of one run, printed as they are added, and free-form ``details`` for the JSON."""

    quick: bool
    rows: list[Row] = field(default_factory=list)
    details: dict = field(default_factory=dict)
    started: float = field(default_factory=time.time)
    load_at_start: tuple | None = field(default_factory=lambda: load_average())

    def add(self, section: str, label: str, value, unit: str = "", key: str | None = None, note: str = "") -> Row:
        """Append a row (``value`` None when it could not be measured) and print it."""
        v = None if value is None else float(value)
        row = Row(section, label, v, unit, key, note)
        self.rows.append(row)
        print(format_row(row), flush=True)
        return row

    def keys(self) -> dict:
        """JSON key → value of every keyed row."""
        return {r.key: r.value for r in self.rows if r.key}

    def to_json(self) -> dict:
        """The keyed values plus the targets, their status, the whole table, details and the machine."""
        out = dict(self.keys())
        out["targets"] = {k: f"{op} {b:g}" for k, (op, b) in TARGETS.items()}
        out["status"] = {r.key: r.status for r in self.rows if r.key in TARGETS}
        out["table"] = [asdict(r) | {"status": r.status} for r in self.rows]
        out["details"] = self.details
        out["provenance"] = provenance()
        out["meta"] = {
            "quick": self.quick,
            "started_unix_s": self.started,
            "bench_wall_s": time.time() - self.started,
            "python": sys.version.split()[0],
            "numpy": np.__version__,
            "pinocchio": pin.__version__,
            "numba": _version("numba"),
            "machine": platform.machine(),
            "cpus": os.cpu_count(),
            "load_average": load_average(),
            "load_average_at_start": self.load_at_start,
            # a target counts as met only from a run that started on a quiet machine
            "quiet_start": None if self.load_at_start is None else self.load_at_start[0] < QUIET_LOAD,
        }
        return out


#: The 1 min load average below which a run's start counts as quiet (on this 2-core machine).
QUIET_LOAD = 1.2


def load_average() -> tuple[float, float, float] | None:
    """The 1, 5 and 15 min load averages, or None where the platform has none."""
    try:
        return os.getloadavg()
    except (AttributeError, OSError):
        return None


def load_text() -> str:
    """The 1 min load average for a note, ``"n/a"`` where the platform has none."""
    load = load_average()
    return "n/a" if load is None else f"{load[0]:.2f}"


def _version(module: str) -> str | None:
    try:
        return __import__(module).__version__
    except ImportError:
        return None


def format_row(row: Row) -> str:
    """A row as one table line (and its note on a second line)."""
    if row.value is None:
        value = "not installed" if "not installed" in row.note else "n/a"
    elif abs(row.value) >= 1e4 or (abs(row.value) < 1e-2 and row.value != 0):
        value = f"{row.value:.3g}"
    else:
        value = f"{row.value:.3f}"
    target = ""
    if row.key in TARGETS:
        op, bound = TARGETS[row.key]
        target = f"target {'≥' if op == '>=' else '≤'} {bound:g}: {row.status}"
    text = f"  {row.label:58s} {value:>13s} {row.unit:8s} {target}"
    if row.note:
        text += f"\n  {'':58s}   {row.note}"
    return text

"""Parameter sweeps: many closed-loop runs in parallel, gathered into one table of metrics.

``sweep(scenarios)`` runs on a local process pool by default; given a Dask distributed
``Client`` (or a scheduler address, ``inertial-dr sweep --scheduler tcp://HOST:PORT``) it
runs on that cluster through ``dask.distributed`` (optional: ``pip install
'inertial_dr[cluster]'``). A run that fails (a diverged simulation, a bad parameter) becomes
a row with its status, message and parameters; the other runs are not lost.

Reliability: every sweep ends in bounded time. A run whose worker process dies is retried
on a fresh worker (``max_retries``) and otherwise reported as ``lost``; when no run finishes
for ``stall_timeout_s`` (default 600 s), or a Dask cluster has no worker for
``connect_timeout_s`` (default 30 s), the unfinished runs are reported as ``lost``. Local
workers die with the sweep's process (even on SIGKILL); SIGTERM and Ctrl-C stop them and
raise :class:`SweepInterrupted` with the table so far. With ``journal=PATH`` each row is
appended to PATH as it finishes (JSON lines, :func:`read_journal`).

Build grids with :func:`grid` (a Cartesian product over Scenario fields) and
:func:`sine_disturbances` / :func:`seeded` for the disturbance and random-seed axes.
"""

from __future__ import annotations

import collections
import contextlib
import csv
import io
import itertools
import json
import math
import multiprocessing
import multiprocessing.connection
import os
import pickle
import re
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Executor
from concurrent.futures import wait as futures_wait
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np

from inertial_dr.bases.disturbances import Disturbance, RandomSteps, Sine, platform_index
from inertial_dr.core.checks import check_int, check_number
from inertial_dr.core.errors import ConfigurationError, InertialDRError, MissingDependencyError, SimulationDivergedError
from inertial_dr.core.provenance import provenance, provenance_comment_lines
from inertial_dr.core.files import atomic_write_text
from inertial_dr.metrics import max_error, mse
from inertial_dr.control.laws import JddagLaw, KinematicLaw
from inertial_dr.sim import Scenario, robot_for, simulate
from inertial_dr.sim.batch import batch_key, simulate_batch

AXES = ("X", "Y", "Z", "phi")
STATUSES = ("ok", "diverged", "error", "lost")


# ---------------------------------------------------------------------------- grids


@dataclass(frozen=True)
class InvalidScenario:
    """A grid point whose parameters Scenario refused; a sweep reports it as a failed row."""

    name: str
    params: dict
    message: str

    def describe(self) -> dict:
        return dict(self.params)


def grid(base: Scenario, **axes: Sequence) -> list[Scenario | InvalidScenario]:
    """Every combination of the given Scenario fields and law gains, e.g.
    ``grid(base, Kc=[0.5, 1, 2], disturbance=sine_disturbances("pan", amps, periods))``.

    An axis named after a field of the base's law (``Kc``, ``sigma_min``) varies the law's gain.
    Each scenario is named after its grid point (``base.name[Kc=0.5,disturbance=2]``). A
    combination that Scenario or the law rejects becomes an :class:`InvalidScenario`, so one bad
    value shows up as a failed row of the sweep instead of stopping it.
    """
    names = {f.name for f in fields(Scenario)}
    law_names = {f.name for f in fields(base.law) if f.init} if base.law is not None else set()
    unknown = sorted(set(axes) - names - law_names)
    if unknown:
        raise ConfigurationError(f"unknown Scenario fields or law gains {unknown}; valid: {sorted(names | law_names)}")
    for key, values in axes.items():
        if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
            raise ConfigurationError(f"grid axis {key!r} must be a sequence of values, got {values!r}")
    keys = list(axes)
    values = [list(axes[k]) for k in keys]
    out = []
    for combo in itertools.product(*(range(len(v)) for v in values)):
        changes = {k: values[i][j] for i, (k, j) in enumerate(zip(keys, combo))}
        label = ",".join(f"{k}={_label(values[i][j], j)}" for i, (k, j) in enumerate(zip(keys, combo)))
        name = f"{base.name}[{label}]"
        gains = {k: changes.pop(k) for k in list(changes) if k in law_names and k not in names}
        try:
            law = base.law.with_(**gains) if gains else changes.pop("law", base.law)
            out.append(replace(base, name=name, law=law, **changes))
        except (ConfigurationError, ValueError, TypeError) as exc:
            changes.update(gains)
            params = {**base.describe(), **{k: repr(v) for k, v in changes.items()}, "name": name}
            out.append(InvalidScenario(name, params, f"{type(exc).__name__}: {exc}"))
    return out


def _label(value, index: int) -> str:
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (int, float, np.number)):
        return f"{float(value):g}"
    if isinstance(value, Sine):
        linear = platform_index(value.joint) == 0  # the track, in m; pan and tilt in degrees
        amp = f"{value.amplitude:.4g}m" if linear else f"{math.degrees(value.amplitude):.4g}deg"
        return f"sine {amp}/{value.period_s:g}s"
    if isinstance(value, RandomSteps):
        return f"seed {value.seed}"
    if isinstance(value, KinematicLaw):
        return value.name
    return f"#{index}"


def sine_disturbances(joint, amplitudes: Sequence[float], periods_s: Sequence[float]) -> list[Disturbance]:
    """Sines on one platform joint for every (amplitude, period) pair (amplitude in m or rad)."""
    return [Sine(joint, a, p) for a in amplitudes for p in periods_s]


def seeded(disturbance: RandomSteps, seeds: Iterable[int]) -> list[Disturbance]:
    """The same random disturbance with each seed (Monte-Carlo axis)."""
    if not isinstance(disturbance, RandomSteps):
        raise ConfigurationError(f"seeded() needs a RandomSteps disturbance, got {type(disturbance).__name__}")
    return [replace(disturbance, seed=int(s)) for s in seeds]


# ------------------------------------------------------------------------ one run


def run_one(scenario: Scenario) -> dict:
    """Run one scenario; never raises for a failed run: returns a row with a status.

    Rows hold the scenario's parameters (``Scenario.describe()``), the max error and the
    MSE per axis (X, Y, Z in m, φ_e in rad, over the whole run) and the wall time.
    """
    t0 = time.perf_counter()
    row = {"status": "ok", "message": "", "max_error": [math.nan] * 4, "mse": [math.nan] * 4, "samples": 0}
    if isinstance(scenario, InvalidScenario):
        row.update(status="error", message=scenario.message, params=scenario.describe(), name=scenario.name,
                   wall_s=0.0)
        return row
    try:
        row["params"] = scenario.describe()
        _fill_metrics(row, simulate(scenario, robot=robot_for(scenario)))
    except SimulationDivergedError as exc:
        row.update(status="diverged", message=str(exc))
    except (InertialDRError, ValueError, TypeError, ArithmeticError, AttributeError) as exc:
        row.update(status="error", message=f"{type(exc).__name__}: {exc}")
    row.setdefault("params", _safe_params(scenario))
    row["name"] = getattr(scenario, "name", repr(scenario))
    row["wall_s"] = time.perf_counter() - t0
    return row


def _fill_metrics(row: dict, result) -> None:
    """A finished run's metrics into its row."""
    row["max_error"] = max_error(result.error).tolist()
    row["mse"] = mse(result.error).tolist()
    row["samples"] = len(result)


def run_batch(scenarios: Sequence[Scenario]) -> list[dict]:
    """Run scenarios that share a :func:`~inertial_dr.sim.batch.batch_key` in one
    :func:`~inertial_dr.sim.batch.simulate_batch`; never raises for a failed run: one row per
    scenario, as :func:`run_one` gives it (a diverged member is a ``diverged`` row; the wall
    time is the batch's shared out). A batch that cannot be set up (a member the robot refuses)
    runs its members one by one, so each gets its own row and error.
    """
    t0 = time.perf_counter()
    try:
        results = simulate_batch(scenarios, robot=robot_for(scenarios[0]))
    except (InertialDRError, ValueError, TypeError, ArithmeticError, AttributeError):
        return [run_one(sc) for sc in scenarios]
    wall = (time.perf_counter() - t0) / len(scenarios)
    rows = []
    for sc, result in zip(scenarios, results):
        row = {"status": "ok", "message": "", "max_error": [math.nan] * 4, "mse": [math.nan] * 4, "samples": 0,
               "params": sc.describe()}
        if isinstance(result, SimulationDivergedError):
            row.update(status="diverged", message=str(result))
        else:
            _fill_metrics(row, result)
        row["name"], row["wall_s"] = sc.name, wall
        rows.append(row)
    return rows


def run_job(scenarios: Sequence[Scenario], run: Callable[[Scenario], dict] = run_one) -> list[dict]:
    """The rows of one unit of a sweep's work: a batch (:func:`run_batch`) or one run."""
    return run_batch(scenarios) if len(scenarios) > 1 else [run(scenarios[0])]


#: The most scenarios a sweep sends to a worker as one batch.
BATCH_SIZE = 64
#: Smaller batches go as single runs: below this a batch's setup and per-event work do not pay,
#: and a lost worker should cost few rows.
MIN_BATCH = 8


def jobs(scenarios: Sequence, n_workers: int, batch_size: int = BATCH_SIZE) -> list[tuple[int, ...]]:
    """How a sweep splits its scenarios into units of work (indices into ``scenarios``).

    Scenarios with one batch key are cut into batches of up to ``batch_size``, at least four per
    worker so the workers stay busy to the end and a lost worker costs a small share; batches
    that would be smaller than :data:`MIN_BATCH`, and invalid grid points, go one by one.

    Parameters
    ----------
    scenarios : sequence of Scenario or InvalidScenario
    n_workers : int
        Workers that will take the units.
    batch_size : int
        The most scenarios per batch (1: every run on its own).

    Returns
    -------
    list of tuple of int
        Units of work, in the order of their first scenario.
    """
    groups: dict[tuple, list[int]] = {}
    out = []
    for i, sc in enumerate(scenarios):
        if isinstance(sc, Scenario):
            groups.setdefault(batch_key(sc), []).append(i)
        else:
            out.append((i,))
    for members in groups.values():
        size = min(batch_size, math.ceil(len(members) / (4 * n_workers)))
        if size < MIN_BATCH:
            out += [(i,) for i in members]
        else:
            out += [tuple(members[k:k + size]) for k in range(0, len(members), size)]
    return sorted(out)


def _safe_params(scenario) -> dict:
    try:
        return scenario.describe()
    except Exception:  # a broken object still gets a row
        return {"repr": repr(scenario)}


# --------------------------------------------------------------------------- table


@dataclass(frozen=True, eq=False)
class SweepTable:
    """One row per scenario, in the order given. Failed runs have NaN metrics."""

    name: tuple[str, ...]
    params: tuple[dict, ...]
    status: np.ndarray  # "ok" | "diverged" | "error" | "lost" (its worker died, or the sweep stopped)
    message: tuple[str, ...]
    max_error: np.ndarray  # (n, 4): X, Y, Z (m), φ_e (rad)
    mse: np.ndarray  # (n, 4): m², rad²
    samples: np.ndarray  # logged samples per run
    wall_s: np.ndarray

    def __len__(self) -> int:
        return len(self.name)

    @property
    def ok(self) -> np.ndarray:
        return self.status == "ok"

    def failures(self) -> list[dict]:
        """The failed runs: name, status, message and parameters."""
        return [
            {"name": self.name[i], "status": str(self.status[i]), "message": self.message[i], "params": self.params[i]}
            for i in np.flatnonzero(~self.ok)
        ]

    def same_results(self, other: "SweepTable") -> bool:
        """Same scenarios, statuses and metrics (exactly; wall times aside)."""
        return (
            self.name == other.name
            and np.array_equal(self.status, other.status)
            and np.array_equal(self.max_error, other.max_error, equal_nan=True)
            and np.array_equal(self.mse, other.mse, equal_nan=True)
            and np.array_equal(self.samples, other.samples)
        )

    def rows(self) -> list[dict]:
        out = []
        for i in range(len(self)):
            out.append({
                "name": self.name[i], "status": str(self.status[i]), "message": self.message[i],
                "max_error": self.max_error[i].tolist(), "mse": self.mse[i].tolist(),
                "samples": int(self.samples[i]), "wall_s": float(self.wall_s[i]), "params": self.params[i],
            })
        return out

    def text(self) -> str:
        """A plain-text table in report units (cm, deg)."""
        head = f"{'run':46s} {'status':8s} " + " ".join(f"{'max ' + a:>9s}" for a in AXES) + " " + \
            " ".join(f"{'mse ' + a:>10s}" for a in AXES)
        units = f"{'':46s} {'':8s} " + " ".join(f"{u:>9s}" for u in ("cm", "cm", "cm", "deg")) + " " + \
            " ".join(f"{u:>10s}" for u in ("cm2", "cm2", "cm2", "deg2"))
        lines = [head, units]
        scale = np.array([100.0, 100.0, 100.0, 180.0 / math.pi])
        for i in range(len(self)):
            mx = self.max_error[i] * scale
            ms = self.mse[i] * scale**2
            lines.append(f"{self.name[i][:46]:46s} {self.status[i]:8s} " + " ".join(f"{x:9.4g}" for x in mx) + " " +
                         " ".join(f"{x:10.4g}" for x in ms))
        for f in self.failures():
            lines.append(f"  {f['status']}: {f['name']}: {f['message']}")
        return "\n".join(lines)

    def columns(self) -> dict[str, list]:
        """One column per field, one entry per run: name, status, message, the max error and
        the MSE per axis (SI units in the names), samples and wall time."""
        cols: dict[str, list] = {"name": list(self.name), "status": [str(s) for s in self.status],
                                 "message": list(self.message)}
        for what, arr, units in (("max_error", self.max_error, ("m", "m", "m", "rad")),
                                 ("mse", self.mse, ("m2", "m2", "m2", "rad2"))):
            for i, (axis, unit) in enumerate(zip(AXES, units)):
                cols[f"{what}_{axis}_{unit}"] = arr[:, i].tolist()
        cols["samples"] = self.samples.tolist()
        cols["wall_s"] = self.wall_s.tolist()
        return cols

    def to_dataframe(self):
        """The table as a pandas DataFrame (:meth:`columns`).

        Raises
        ------
        MissingDependencyError
            pandas is not installed (``pip install "inertial_dr[data]"``).
        """
        try:
            import pandas as pd
        except ImportError:
            raise MissingDependencyError('to_dataframe needs pandas: pip install "inertial_dr[data]"') from None
        return pd.DataFrame(self.columns())

    def to_csv(self, path: str | Path) -> Path:
        """Write :meth:`columns` as CSV (atomically), the provenance as '#' lines above the header."""
        cols = self.columns()
        buf = io.StringIO()
        for line in provenance_comment_lines(provenance()):
            buf.write(line + "\n")
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(cols)
        writer.writerows(zip(*cols.values()))
        return atomic_write_text(path, buf.getvalue())

    def save_json(self, path: str | Path) -> Path:
        return atomic_write_text(path, json.dumps({"provenance": provenance(), "rows": self.rows()}, indent=1,
                                                  allow_nan=True) + "\n")

    @classmethod
    def from_rows(cls, rows: Sequence[dict]) -> "SweepTable":
        rows = list(rows)
        return cls(
            name=tuple(r["name"] for r in rows),
            params=tuple(r["params"] for r in rows),
            status=np.array([r["status"] for r in rows], dtype=object),
            message=tuple(r["message"] for r in rows),
            max_error=np.array([r["max_error"] for r in rows], dtype=float).reshape(len(rows), 4),
            mse=np.array([r["mse"] for r in rows], dtype=float).reshape(len(rows), 4),
            samples=np.array([r["samples"] for r in rows], dtype=int),
            wall_s=np.array([r["wall_s"] for r in rows], dtype=float),
        )


# ---------------------------------------------------------------------------- sweep


STALL_TIMEOUT_S = 600.0
WORKER_TIMEOUT_S = 30.0
MAX_RETRIES = 2
_POLL_S = 0.5


class SweepInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped a sweep: ``table`` holds every row (runs that had not
    finished are ``lost``), ``signum`` the signal."""

    def __init__(self, table: "SweepTable", signum: int):
        super().__init__(f"sweep interrupted by {signal.Signals(signum).name}")
        self.table = table
        self.signum = signum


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
) -> SweepTable:
    """Run every scenario and gather one :class:`SweepTable` (rows in the input order).

    Parameters
    ----------
    scenarios : sequence of Scenario
        The runs (e.g. from :func:`grid`).
    executor : None, Executor, dask.distributed.Client or str
        None: a local process pool of ``workers`` processes (default: the CPU count) that
        die with the sweep's process; a ``concurrent.futures.Executor`` (yours; it is not
        shut down); a ``dask.distributed.Client``, or a scheduler address such as
        ``"tcp://HOST:8786"``, to run on that cluster.
    workers : int, optional
        Local worker processes (>= 1).
    progress : bool
        Show a progress bar.
    run : callable
        A picklable top-level function returning a row (default :func:`run_one`).
    connect_timeout_s : float
        Bounds the wait for a scheduler given by address, for its first worker, and how long
        a Dask sweep goes on with no worker at all before its unfinished runs are ``lost``.
    stall_timeout_s : float
        No-progress deadline: when no run has finished for this long (s), the sweep stops
        and reports its unfinished runs as ``lost``.
    max_retries : int
        A run whose local worker process dies is run again on a fresh worker up to this many
        times, then reported as ``lost``. Runs on the other workers are not affected.
        A batch (see ``batch_size``) is retried, or lost, as a whole.
    journal : str or Path, optional
        Append every row here as it finishes (JSON lines, see :func:`read_journal`; the file
        is started afresh), so an interrupted or killed sweep keeps its finished work.
    batch_size : int
        The local pool and Dask send scenarios that share a robot, schedule and duration
        (:func:`~inertial_dr.sim.batch.batch_key`) as batches of up to this many, each run by
        :func:`~inertial_dr.sim.batch.simulate_batch` (rows as :func:`run_one`'s, metrics
        equal to rounding); see :func:`jobs`. 1, or a ``run`` of your own, sends single runs.

    Returns
    -------
    SweepTable
        One row per scenario, failed and lost runs included.

    Raises
    ------
    SweepInterrupted
        SIGINT or SIGTERM arrived (the workers are stopped; the exception holds the table).
    ConfigurationError
        A bad option, or a Dask scheduler that cannot be reached.
    """
    scenarios = list(scenarios)
    if workers is not None:
        workers = check_int(workers, "workers", minimum=1)
    connect_timeout_s = check_number(connect_timeout_s, "connect_timeout_s", positive=True)
    stall_timeout_s = check_number(stall_timeout_s, "stall_timeout_s", positive=True)
    max_retries = check_int(max_retries, "max_retries", minimum=0)
    batch_size = check_int(batch_size, "batch_size", minimum=1) if run is run_one else 1
    if not scenarios:
        return SweepTable.from_rows([])
    rows = _Rows(scenarios, journal, _bar(len(scenarios), progress), stall_timeout_s)
    try:
        with _signals_interrupt() as caught:
            try:
                if executor is None:
                    n = min(workers or os.cpu_count() or 1, len(scenarios))
                    _run_local(rows, run, n, max_retries, jobs(scenarios, n, batch_size))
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


class _Rows:
    """The rows as they finish: journal, progress bar and the no-progress clock."""

    def __init__(self, scenarios, journal, bar, stall_timeout_s: float):
        self.scenarios = scenarios
        self.rows: list[dict | None] = [None] * len(scenarios)
        self.bar = bar
        self.stall_timeout_s = stall_timeout_s
        self.last_progress = time.monotonic()
        self.journal = None
        if journal is not None:
            path = Path(journal)
            path.parent.mkdir(parents=True, exist_ok=True)
            self.journal = open(path, "w", encoding="utf-8")

    def done(self, i: int, row: dict) -> None:
        if self.rows[i] is not None:
            return
        self.rows[i] = row
        self.last_progress = time.monotonic()
        if self.journal is not None:
            self.journal.write(json.dumps({"index": i, **row}, allow_nan=True) + "\n")
            self.journal.flush()  # one row per line, on disk as soon as it is known
        if self.bar is not None:
            self.bar.update(1)

    def fail(self, i: int, status: str, message: str) -> None:
        self.done(i, _failure_row(self.scenarios[i], status, message))

    def pending(self) -> list[int]:
        return [i for i, r in enumerate(self.rows) if r is None]

    def lose_pending(self, message: str) -> None:
        for i in self.pending():
            self.fail(i, "lost", message)

    def stalled(self) -> bool:
        return time.monotonic() - self.last_progress > self.stall_timeout_s

    def stall_message(self) -> str:
        return f"not finished: no run finished for {self.stall_timeout_s:g} s (stall_timeout_s), the sweep stopped"

    def table(self) -> SweepTable:
        return SweepTable.from_rows(self.rows)

    def close(self) -> None:
        if self.journal is not None:
            self.journal.close()
        if self.bar is not None:
            self.bar.close()


def read_journal(path: str | Path) -> list[dict]:
    """The rows a sweep appended to its journal, each with its ``index`` in the input order.

    The journal has one JSON object per line: a row (``name``, ``status``, ``message``,
    ``max_error``, ``mse``, ``samples``, ``wall_s``, ``params``) plus ``index``; NaN is
    written as ``NaN``. A last line cut short by a kill is skipped.
    """
    rows = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        try:
            rows.append(json.loads(line))
        except ValueError:
            continue
    return rows


def _failure_row(scenario, status: str, message: str) -> dict:
    return {
        "status": status, "message": message, "max_error": [math.nan] * 4, "mse": [math.nan] * 4,
        "samples": 0, "wall_s": math.nan, "params": _safe_params(scenario),
        "name": getattr(scenario, "name", repr(scenario)),
    }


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


# ---------------------------------------------------------------- the local pool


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
                elif message is not None:
                    u, unit_rows = message
                    for i, row in zip(u, unit_rows):
                        rows.done(i, row)
                elif w.index is None:  # died idle or starting: nothing of ours was on it
                    w.stop(grace_s=1.0)  # its pipe is closed; let it exit with its own code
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
_KILLED = (-signal.SIGKILL, -signal.SIGTERM)  # exit codes of a process killed from outside


class _LocalWorker:
    """A worker process, the parent's end of its pipe, whether it has started (``ready``) and
    the unit of work it holds (``index``: a tuple of scenario indices)."""

    def __init__(self, ctx, run):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_worker_main, args=(child, run, os.getpid()), daemon=True,
                                   name="inertial_dr sweep worker")
        self.process.start()
        child.close()
        self.ready = False
        self.index: tuple[int, ...] | None = None

    def assign(self, unit: tuple[int, ...], scenarios: list) -> str:
        """Send a unit of work; returns why it cannot be sent ("" when sent). A worker that died
        meanwhile shows up as dead in :meth:`receive`, and the unit goes back to the queue."""
        try:
            data = pickle.dumps((unit, scenarios), protocol=pickle.HIGHEST_PROTOCOL)
        except (pickle.PicklingError, TypeError, AttributeError) as exc:
            return f"cannot send the scenario to a worker process: {type(exc).__name__}: {exc}"
        with contextlib.suppress(OSError):
            self.conn.send_bytes(data)
        self.index = unit
        return ""

    def receive(self):
        """``_READY``, ``(unit, rows)``, or None if the worker died."""
        try:
            if self.conn.poll():
                message = pickle.loads(self.conn.recv_bytes())
                if message != _READY:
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
    _die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if run is run_one:
        _warm_up()
    conn.send_bytes(pickle.dumps(_READY))
    while True:
        try:
            unit, scenarios = pickle.loads(conn.recv_bytes())
        except (EOFError, OSError):
            return
        try:
            rows = run_job(scenarios, run)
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


def _die_with_parent(parent_pid: int, poll_s: float = 1.0) -> None:
    """Exit when the sweep's process goes, even by SIGKILL: the kernel's parent-death signal
    on Linux (prctl PR_SET_PDEATHSIG), and everywhere a thread that watches the parent pid."""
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


# ------------------------------------------------------------- your executor, Dask


def _run_executor(rows: _Rows, pool: Executor, run) -> None:
    futures = {pool.submit(run, sc): i for i, sc in enumerate(rows.scenarios)}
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


_ADDRESS = re.compile(r"^([a-z][a-z0-9+.-]*://)?(\[[0-9a-fA-F:.]+\]|[^\s:/\[\]]+):([0-9]{1,5})$")


def check_scheduler_address(address, name: str = "scheduler address") -> str:
    """``address`` if it reads as a Dask scheduler address ``[PROTOCOL://]HOST:PORT``.

    Parameters
    ----------
    address : str
        e.g. ``"tcp://10.0.0.5:8786"`` or ``"tcp://[::1]:8786"``.
    name : str
        What to call it in the error.

    Returns
    -------
    str
        ``address``.

    Raises
    ------
    ConfigurationError
        Not a string of that form, or a port outside 1–65535.
    """
    m = _ADDRESS.match(address) if isinstance(address, str) else None
    if m is None or not 1 <= int(m.group(3)) <= 65535:
        raise ConfigurationError(f"{name} must look like tcp://HOST:PORT, got {address!r}")
    return address


def _run_dask(rows: _Rows, executor, run, timeout_s: float, batch_size: int) -> None:
    try:
        from dask.distributed import Client
        from dask.distributed import wait as dask_wait
    except ImportError:
        raise ConfigurationError(
            "running on a Dask cluster needs dask.distributed: pip install 'inertial_dr[cluster]'"
        ) from None
    own = isinstance(executor, str)
    if own:
        check_scheduler_address(executor)
        try:
            client = Client(executor, timeout=timeout_s)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigurationError(f"cannot reach the Dask scheduler at {executor!r}: {exc}") from None
    elif isinstance(executor, Client):
        client = executor
    else:
        raise ConfigurationError(
            f"executor must be None, a concurrent.futures.Executor, a dask.distributed.Client or a "
            f"scheduler address, got {type(executor).__name__}"
        )
    futures = []
    try:
        try:
            client.wait_for_workers(1, timeout=timeout_s)
        except TimeoutError:
            rows.lose_pending(f"not run: no Dask worker joined the scheduler {client.scheduler.address} "
                              f"within {timeout_s:g} s")
            return
        units = jobs(rows.scenarios, max(1, sum(client.nthreads().values())), batch_size)
        futures = client.map(run_job, [[rows.scenarios[i] for i in u] for u in units], run=run, pure=False)
        index = {f.key: u for u, f in zip(units, futures)}
        pending = set(futures)
        no_workers_since = None
        while pending:
            try:
                done, pending = dask_wait(list(pending), timeout=_POLL_S, return_when="FIRST_COMPLETED")
            except TimeoutError:
                done = ()
            for fut in done:
                u = index[fut.key]
                for i, row in zip(u, _rows_or_failure(fut, [rows.scenarios[i] for i in u])):
                    rows.done(i, row)
            if not pending:
                break
            if client.nthreads():
                no_workers_since = None
            elif no_workers_since is None:
                no_workers_since = time.monotonic()
            elif time.monotonic() - no_workers_since > timeout_s:
                rows.lose_pending(f"not finished: the Dask cluster had no worker for {timeout_s:g} s "
                                  "(every worker lost)")
                return
            if rows.stalled():
                rows.lose_pending(rows.stall_message())
                return
    finally:
        if futures:
            with contextlib.suppress(Exception):  # best effort: the scheduler may be gone too
                client.cancel(futures)
        if own:
            client.close()


def _bar(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc="sweep", unit="run")


# ------------------------------------------------------------------ ready-made grids


def sine_grid(duration_s: float, kc: Sequence[float] = (1.0,), amplitudes_deg: Sequence[float] = (10.0,),
              periods_s: Sequence[float] = (16.0,), joint: str = "pan", rejection: bool = True,
              robot: str = "cart_puma", law: KinematicLaw | None = None) -> list:
    """Gains × sine amplitude × period on one platform joint (angles in degrees at this edge)."""
    base = Scenario(duration_s=duration_s, robot=robot, law=(law or JddagLaw()) if rejection else None, name="sine")
    amps = [math.radians(a) for a in amplitudes_deg]
    kc_axis = {"Kc": [float(k) for k in kc]} if rejection else {}
    return grid(base, **kc_axis, disturbance=sine_disturbances(joint, amps, periods_s))


def monte_carlo(duration_s: float, seeds: Iterable[int], kc: Sequence[float] = (1.0,), joint: str = "pan",
                step_deg: float = 0.5, sample_period_s: float = 0.1, rejection: bool = True,
                robot: str = "cart_puma", law: KinematicLaw | None = None) -> list:
    """Gains × seeds of the report's random disturbance: a random walk of Unif(±step_deg)
    increments every ``sample_period_s`` on one platform joint."""
    base = Scenario(duration_s=duration_s, robot=robot, law=(law or JddagLaw()) if rejection else None,
                    name="random")
    dist = RandomSteps(joint, "uniform", math.radians(step_deg), sample_period_s, duration_s)
    kc_axis = {"Kc": [float(k) for k in kc]} if rejection else {}
    return grid(base, **kc_axis, disturbance=seeded(dist, seeds))

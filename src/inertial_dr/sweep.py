"""Parameter sweeps: many closed-loop runs in parallel, gathered into one table of metrics.

``sweep(scenarios)`` runs on a local process pool by default; given a Dask distributed
``Client`` (or a scheduler address, ``inertial-dr sweep --scheduler tcp://HOST:PORT``) it
runs on that cluster through ``dask.distributed`` (optional: ``pip install
'inertial_dr[cluster]'``). A run that fails (a diverged simulation, a bad parameter) becomes
a row with its status, message and parameters; the other runs are not lost.

Build grids with :func:`grid` (a Cartesian product over Scenario fields) and
:func:`sine_disturbances` / :func:`seeded` for the disturbance and random-seed axes.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np

from inertial_dr.bases.disturbances import Disturbance, RandomSteps, Sine, platform_index
from inertial_dr.core.errors import ConfigurationError, InertialDRError, SimulationDivergedError
from inertial_dr.core.files import atomic_write_text
from inertial_dr.metrics import max_error, mse
from inertial_dr.sim.loop import Scenario, simulate

AXES = ("X", "Y", "Z", "phi")
STATUSES = ("ok", "diverged", "error")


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
    """Every combination of the given Scenario fields, e.g.
    ``grid(base, Kc=[0.5, 1, 2], disturbance=sine_disturbances("pan", amps, periods))``.

    Each scenario is named after its grid point (``base.name[Kc=0.5,disturbance=2]``). A
    combination that Scenario rejects becomes an :class:`InvalidScenario`, so one bad value
    shows up as a failed row of the sweep instead of stopping it.
    """
    names = {f.name for f in fields(Scenario)}
    unknown = sorted(set(axes) - names)
    if unknown:
        raise ConfigurationError(f"unknown Scenario fields {unknown}; valid: {sorted(names)}")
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
        try:
            out.append(replace(base, name=name, **changes))
        except (ConfigurationError, ValueError, TypeError) as exc:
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
        result = simulate(scenario, robot=_robot())
        row["max_error"] = max_error(result.error).tolist()
        row["mse"] = mse(result.error).tolist()
        row["samples"] = len(result)
    except SimulationDivergedError as exc:
        row.update(status="diverged", message=str(exc))
    except (InertialDRError, ValueError, TypeError, ArithmeticError, AttributeError) as exc:
        row.update(status="error", message=f"{type(exc).__name__}: {exc}")
    row.setdefault("params", _safe_params(scenario))
    row["name"] = getattr(scenario, "name", repr(scenario))
    row["wall_s"] = time.perf_counter() - t0
    return row


def _safe_params(scenario) -> dict:
    try:
        return scenario.describe()
    except Exception:  # a broken object still gets a row
        return {"repr": repr(scenario)}


_ROBOT = None


def _robot():
    """The bundled robot, loaded once per worker process."""
    global _ROBOT
    if _ROBOT is None:
        from inertial_dr.robots import load_robot

        _ROBOT = load_robot()
    return _ROBOT


# --------------------------------------------------------------------------- table


@dataclass(frozen=True, eq=False)
class SweepTable:
    """One row per scenario, in the order given. Failed runs have NaN metrics."""

    name: tuple[str, ...]
    params: tuple[dict, ...]
    status: np.ndarray  # "ok" | "diverged" | "error"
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

    def save_json(self, path: str | Path) -> Path:
        return atomic_write_text(path, json.dumps({"rows": self.rows()}, indent=1, allow_nan=True) + "\n")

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


def sweep(
    scenarios: Sequence[Scenario],
    executor: Executor | object | str | None = None,
    *,
    workers: int | None = None,
    progress: bool = True,
    run: Callable[[Scenario], dict] = run_one,
    connect_timeout_s: float = 30.0,
) -> SweepTable:
    """Run every scenario and gather one :class:`SweepTable` (rows in the input order).

    ``executor``:

    * None: a local process pool of ``workers`` processes (default: the CPU count);
    * a ``concurrent.futures.Executor`` (yours; it is not shut down);
    * a ``dask.distributed.Client``, or a scheduler address such as ``"tcp://HOST:8786"``,
      to run on that cluster.

    ``run`` must be a picklable top-level function returning a row (default :func:`run_one`).
    ``connect_timeout_s`` bounds the wait for a scheduler given by address.
    """
    scenarios = list(scenarios)
    if not scenarios:
        return SweepTable.from_rows([])
    bar = _bar(len(scenarios), progress)
    try:
        if executor is None:
            n = workers or os.cpu_count() or 1
            with ProcessPoolExecutor(max_workers=min(n, len(scenarios))) as pool:
                rows = _gather_futures(pool, scenarios, run, bar)
        elif isinstance(executor, Executor):
            rows = _gather_futures(executor, scenarios, run, bar)
        else:
            rows = _gather_dask(executor, scenarios, run, bar, connect_timeout_s)
    finally:
        if bar is not None:
            bar.close()
    return SweepTable.from_rows(rows)


def _gather_futures(pool: Executor, scenarios, run, bar) -> list[dict]:
    futures = {pool.submit(run, sc): i for i, sc in enumerate(scenarios)}
    rows: list[dict | None] = [None] * len(scenarios)
    for fut in as_completed(futures):
        i = futures[fut]
        rows[i] = _row_or_failure(fut, scenarios[i])
        if bar is not None:
            bar.update(1)
    return rows


def _row_or_failure(fut, scenario) -> dict:
    """The run's row, or an error row if the worker itself failed (e.g. a scenario that
    cannot be pickled, or a crashed process)."""
    try:
        return fut.result()
    except Exception as exc:  # the run's own errors are already rows; this is transport
        return {
            "status": "error", "message": f"{type(exc).__name__}: {exc}", "max_error": [math.nan] * 4,
            "mse": [math.nan] * 4, "samples": 0, "wall_s": math.nan,
            "params": _safe_params(scenario), "name": getattr(scenario, "name", repr(scenario)),
        }


def _gather_dask(executor, scenarios, run, bar, timeout_s: float) -> list[dict]:
    try:
        from dask.distributed import Client, as_completed as dask_as_completed
    except ImportError:
        raise ConfigurationError(
            "running on a Dask cluster needs dask.distributed: pip install 'inertial_dr[cluster]'"
        ) from None
    own = isinstance(executor, str)
    if own:
        try:
            client = Client(executor, timeout=timeout_s)
        except OSError as exc:
            raise ConfigurationError(f"cannot reach the Dask scheduler at {executor!r}: {exc}") from None
    elif isinstance(executor, Client):
        client = executor
    else:
        raise ConfigurationError(
            f"executor must be None, a concurrent.futures.Executor, a dask.distributed.Client or a "
            f"scheduler address, got {type(executor).__name__}"
        )
    try:
        futures = client.map(run, scenarios, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        rows: list[dict | None] = [None] * len(scenarios)
        for fut in dask_as_completed(futures):
            i = index[fut.key]
            rows[i] = _row_or_failure(fut, scenarios[i])
            if bar is not None:
                bar.update(1)
        return rows
    finally:
        if own:
            client.close()


def _bar(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc="sweep", unit="run")


# ------------------------------------------------------------------ ready-made grids


def sine_grid(duration_s: float, kc: Sequence[float] = (1.0,), amplitudes_deg: Sequence[float] = (10.0,),
              periods_s: Sequence[float] = (16.0,), joint: str = "pan", rejection: bool = True) -> list:
    """Gains × sine amplitude × period on one platform joint (angles in degrees at this edge)."""
    base = Scenario(duration_s=duration_s, rejection=rejection, name="sine")
    amps = [math.radians(a) for a in amplitudes_deg]
    return grid(base, Kc=[float(k) for k in kc], disturbance=sine_disturbances(joint, amps, periods_s))


def monte_carlo(duration_s: float, seeds: Iterable[int], kc: Sequence[float] = (1.0,), joint: str = "pan",
                step_deg: float = 0.5, sample_period_s: float = 0.1, rejection: bool = True) -> list:
    """Gains × seeds of the report's random disturbance: a random walk of Unif(±step_deg)
    increments every ``sample_period_s`` on one platform joint."""
    base = Scenario(duration_s=duration_s, rejection=rejection, name="random")
    dist = RandomSteps(joint, "uniform", math.radians(step_deg), sample_period_s, duration_s)
    return grid(base, Kc=[float(k) for k in kc], disturbance=seeded(dist, seeds))

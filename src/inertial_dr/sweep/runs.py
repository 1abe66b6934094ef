"""A sweep's units of work: one run or one batch of runs, each giving rows of metrics.

[`run_one`][inertial_dr.sweep.runs.run_one] and [`run_batch`][inertial_dr.sweep.runs.run_batch] never raise for a failed run: a failure is a row with
its status and message. [`jobs`][inertial_dr.sweep.runs.jobs] splits a sweep's scenarios into units (batches of
scenarios that share a [`batch_key`][inertial_dr.sim.batch.batch_key], or single runs).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

from inertial_dr.core.errors import InertialDRError, SimulationDivergedError
from inertial_dr.metrics import max_error, mse
from inertial_dr.sim import Scenario, robot_for, simulate
from inertial_dr.sim.batch import batch_key, simulate_batch
from inertial_dr.sweep.grids import InvalidScenario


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
    """Run scenarios that share a [`batch_key`][inertial_dr.sim.batch.batch_key] in one
    [`simulate_batch`][inertial_dr.sim.batch.simulate_batch]; never raises for a failed run: one row per
    scenario, as [`run_one`][inertial_dr.sweep.runs.run_one] gives it (a diverged member is a ``diverged`` row; the wall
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
    """The rows of one unit of a sweep's work: a batch ([`run_batch`][inertial_dr.sweep.runs.run_batch]) or one run."""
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
    that would be smaller than [`MIN_BATCH`][inertial_dr.sweep.runs.MIN_BATCH], and invalid grid points, go one by one.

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


def _failure_row(scenario, status: str, message: str) -> dict:
    return {
        "status": status, "message": message, "max_error": [math.nan] * 4, "mse": [math.nan] * 4,
        "samples": 0, "wall_s": math.nan, "params": _safe_params(scenario),
        "name": getattr(scenario, "name", repr(scenario)),
    }


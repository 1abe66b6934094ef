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


class Runner:
    """How a sweep turns scenarios into rows: one run (``runner(scenario)``) or a batch of runs
    in lockstep ([`batch`][inertial_dr.sweep.runs.Runner.batch]), each scored by [`score`][inertial_dr.sweep.runs.Runner.score]. Neither raises for a failed run:
    a failure is a row with its status and message.

    The rows hold the scenario's parameters (``Scenario.describe()``), the max error and the MSE
    per axis (X, Y, Z in m, φ_e in rad, over the whole run) and the wall time; a subclass adds
    to them in [`score`][inertial_dr.sweep.runs.Runner.score] (the sea-state cells' operability scores). Instances must pickle
    (they travel to worker processes).
    """

    def __repr__(self) -> str:
        # Stable across processes: a sweep's journal names its runner by it (resume matches it).
        fields = ", ".join(f"{k}={v!r}" for k, v in sorted(vars(self).items()))
        return f"{type(self).__module__}.{type(self).__qualname__}({fields})"

    def score(self, scenario: Scenario, result) -> dict:
        """The row of a finished or diverged run.

        Parameters
        ----------
        scenario : Scenario
        result : SimResult or SimulationDivergedError
            The run, or its divergence (the partial run in ``.partial``).

        Returns
        -------
        dict
        """
        row = {"status": "ok", "message": "", "max_error": [math.nan] * 4, "mse": [math.nan] * 4, "samples": 0,
               "params": scenario.describe()}
        if isinstance(result, SimulationDivergedError):
            row.update(status="diverged", message=str(result))
        else:
            _fill_metrics(row, result)
        return row

    def __call__(self, scenario: Scenario, progress=False) -> dict:
        """Run one scenario and score it.

        Parameters
        ----------
        scenario : Scenario
        progress : bool or object
            As [`simulate`][inertial_dr.sim.loop.simulate]'s.

        Returns
        -------
        dict
        """
        t0 = time.perf_counter()
        if isinstance(scenario, InvalidScenario):
            row = _failure_row(scenario, "error", scenario.message)
            row["wall_s"] = 0.0
            return row
        try:
            try:
                result = simulate(scenario, robot=robot_for(scenario), progress=progress)
            except SimulationDivergedError as exc:
                result = exc
            row = self.score(scenario, result)
        except (InertialDRError, ValueError, TypeError, ArithmeticError, AttributeError) as exc:
            row = _failure_row(scenario, "error", f"{type(exc).__name__}: {exc}")
        row["name"] = getattr(scenario, "name", repr(scenario))
        row["wall_s"] = time.perf_counter() - t0
        return row

    def batch(self, scenarios: Sequence[Scenario], progress=False) -> list[dict]:
        """Run scenarios that share a [`batch_key`][inertial_dr.sim.batch.batch_key] in one
        [`simulate_batch`][inertial_dr.sim.batch.simulate_batch], one row each as `__call__` gives it
        (the wall time is the batch's shared out). A batch that cannot be set up (a member the
        robot refuses) runs its members one by one, so each gets its own row and error.

        Parameters
        ----------
        scenarios : sequence of Scenario
        progress : bool or object
            As [`simulate_batch`][inertial_dr.sim.batch.simulate_batch]'s.

        Returns
        -------
        list of dict
        """
        t0 = time.perf_counter()
        try:
            results = simulate_batch(scenarios, robot=robot_for(scenarios[0]), progress=progress)
        except (InertialDRError, ValueError, TypeError, ArithmeticError, AttributeError):
            return [self(sc) for sc in scenarios]
        rows = []
        for sc, result in zip(scenarios, results):
            try:
                row = self.score(sc, result)
            except (InertialDRError, ValueError, TypeError, ArithmeticError, AttributeError) as exc:
                row = _failure_row(sc, "error", f"{type(exc).__name__}: {exc}")
            row["name"] = sc.name
            rows.append(row)
        wall = (time.perf_counter() - t0) / len(scenarios)
        for row in rows:
            row["wall_s"] = wall
        return rows


#: The default runner: a row of metrics per run (``run_one(scenario)``).
run_one = Runner()


def _fill_metrics(row: dict, result) -> None:
    """A finished run's metrics into its row."""
    row["max_error"] = max_error(result.error).tolist()
    row["mse"] = mse(result.error).tolist()
    row["samples"] = len(result)
    row["integration_error_rad"] = result.meta.get("integration", {}).get("error_estimate_rad")


def run_batch(scenarios: Sequence[Scenario]) -> list[dict]:
    """[`Runner.batch`][inertial_dr.sweep.runs.Runner.batch] of the default runner.

    Parameters
    ----------
    scenarios : sequence of Scenario
        Scenarios that share a [`batch_key`][inertial_dr.sim.batch.batch_key].

    Returns
    -------
    list of dict
    """
    return run_one.batch(scenarios)


def run_job(scenarios: Sequence[Scenario], run: Callable[[Scenario], dict] = run_one, progress=None) -> list[dict]:
    """The rows of one unit of a sweep's work: a batch ([`Runner.batch`][inertial_dr.sweep.runs.Runner.batch]) or one run.

    Parameters
    ----------
    scenarios : sequence of Scenario
    run : Runner or callable
        A [`Runner`][inertial_dr.sweep.runs.Runner] batches; a plain function runs one scenario.
    progress : object, optional
        A [`Runner`][inertial_dr.sweep.runs.Runner]'s run or batch moves this bar (``n``,
        ``update``, ``close``, as tqdm's) through its simulated time.

    Returns
    -------
    list of dict
    """
    if not isinstance(run, Runner):
        return [run(sc) for sc in scenarios]
    if len(scenarios) > 1:
        return run.batch(scenarios, progress=progress or False)
    return [run(scenarios[0], progress=progress or False)] if scenarios else []


#: The most scenarios a sweep sends to a worker as one batch.
BATCH_SIZE = 64
#: Smaller batches go as single runs: below this a batch's setup and per-event work do not pay,
#: and a lost worker should cost few rows.
MIN_BATCH = 8


def jobs(scenarios: Sequence, n_workers: int, batch_size: int = BATCH_SIZE,
         units_per_worker: int = 4, groups: Sequence | None = None) -> list[tuple[int, ...]]:
    """How a sweep splits its scenarios into units of work (indices into ``scenarios``).

    Scenarios with one batch key are cut into batches of up to ``batch_size``, at least four per
    worker so the workers stay busy to the end and a lost worker costs a small share; batches
    that would be smaller than [`MIN_BATCH`][inertial_dr.sweep.runs.MIN_BATCH], and invalid grid points, go one by one.
    With ``groups``, the scenarios of one group (and one batch key) are one unit whatever its
    size (cut only at ``batch_size``): a group's runs finish together, and a lost worker costs
    whole groups.

    Parameters
    ----------
    scenarios : sequence of Scenario or InvalidScenario
    n_workers : int
        Workers that will take the units.
    batch_size : int
        The most scenarios per batch (1: every run on its own).
    units_per_worker : int
        Batches are cut small enough that each worker gets at least this many (4 by default;
        1: each worker runs its share of one batch key in lockstep).
    groups : sequence of hashable, optional
        One label per scenario (e.g. the cell of a sea-state map whose records they are).

    Returns
    -------
    list of tuple of int
        Units of work, in the order of their first scenario.
    """
    members_of: dict[tuple, list[int]] = {}
    out = []
    for i, sc in enumerate(scenarios):
        if isinstance(sc, Scenario):
            members_of.setdefault((batch_key(sc),) + (() if groups is None else (groups[i],)), []).append(i)
        else:
            out.append((i,))
    for members in members_of.values():
        if groups is not None:
            size = batch_size
        else:
            size = min(batch_size, math.ceil(len(members) / (units_per_worker * n_workers)))
            if size < MIN_BATCH:
                size = 1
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


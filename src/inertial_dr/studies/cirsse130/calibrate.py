"""``inertial-dr calibrate``: fit the testbed's calibrated parameters (at most 8, each inside its
physical range) on the declared training set, Tables 5.1 (10° step) and 5.4 (16 s sine) and
the 16 s column of Table 5.7 that follows from 5.4; every other table stays held out.

The fit is scipy's differential evolution over the parameters' ranges: seeded, deferred
updating (so a parallel map gives the same result), the current values as one member of the
first population, a small budget. A generation's points are evaluated together: each training
run of all of them in one lockstep batch (each point's robot with its own payload), the same
losses as one run at a time to rounding. The loss is the sum of squared residuals over the training
rows, Z rows left out: log(ours / report) for the magnitudes (a factor 2 costs the same up or
down), (ours − report) / |report| for A_MSE (dB); a non-finite value (a run that never settles)
costs ``RESIDUAL_CAP``. The result, with its residuals and the ranges, is stored as JSON.

Interrupts (the sweep's guarantees): the worker processes die with the calibration's process,
even on SIGKILL, and leave Ctrl-C to it; SIGINT or SIGTERM stop the fit at once (the workers are
terminated) with [`CalibrationInterrupted`][inertial_dr.studies.cirsse130.calibrate.CalibrationInterrupted]. With ``journal=PATH`` each evaluation is appended
to PATH as its share of the generation (a worker's) finishes (a [`inertial_dr.core.journal`][inertial_dr.core.journal]: the point and its loss), and with
``resume=True`` a rerun takes the loss of every point the journal holds instead of running it
again: the fit is seeded and deferred, so it asks for the same points and ends where an
uninterrupted one would.
"""

from __future__ import annotations

import json
import math
import os
import signal
import time
from pathlib import Path

import numpy as np
import scipy.optimize

from inertial_dr.core import journal as J
from inertial_dr.core.checks import check_int
from inertial_dr.core.errors import ConfigurationError, InertialDRError, SimulationDivergedError
from inertial_dr.core.files import atomic_write_text, inputs_digest
from inertial_dr.core.processes import ignoring_sigint, signals_interrupt, worker_init
from inertial_dr.sim.batch import BATCH_SIZE, simulate_many
from inertial_dr.studies.cirsse130 import cases as X
from inertial_dr.studies.cirsse130 import testbed as T
from inertial_dr.studies.cirsse130.heldout import KEY, is_training

#: The training runs: the cases of Tables 5.1 and 5.4.
TRAINING_CASES = ("step_10deg", "sine_10deg_16s")
#: The most parameters a calibration may fit.
MAX_PARAMETERS = 8
#: What a non-finite residual costs.
RESIDUAL_CAP = 3.0
#: The budget of the stored calibration: generations and population size per parameter.
DEFAULT_MAXITER = 8
DEFAULT_POPSIZE = 3


def calibrated_names() -> tuple[str, ...]:
    """The parameters the calibration fits.

    Returns
    -------
    tuple of str
    """
    names = tuple(n for n, p in T.PARAMETERS.items() if p.calibrated)
    if len(names) > MAX_PARAMETERS:  # a fit, not a lookup table
        raise ConfigurationError(f"{len(names)} calibrated parameters; at most {MAX_PARAMETERS}")
    return names


def case_rows(config: T.TestbedConfig, cases=TRAINING_CASES, *, batch_size: int = BATCH_SIZE,
              **overrides) -> list[dict]:
    """Metrics rows of ``cases`` on the testbed configuration.

    Parameters
    ----------
    config : TestbedConfig
    cases : sequence of str
    batch_size : int
        The most runs per batch ([`population_rows`][inertial_dr.studies.cirsse130.calibrate.population_rows]).
    **overrides
        Scenario fields for every run (e.g. a shorter ``duration_s`` in tests).

    Returns
    -------
    list of dict

    Raises
    ------
    SimulationDivergedError
        A run diverged.
    """
    (rows,) = population_rows([config], cases, batch_size=batch_size, **overrides)
    if isinstance(rows, SimulationDivergedError):
        raise rows
    return rows


def population_rows(configs, cases=TRAINING_CASES, *, batch_size: int = BATCH_SIZE,
                    **overrides) -> list[list[dict] | SimulationDivergedError]:
    """[`case_rows`][inertial_dr.studies.cirsse130.calibrate.case_rows] of many configurations, their runs in lockstep batches: each case and
    condition of every configuration in one ([`simulate_many`][inertial_dr.sim.batch.simulate_many]; each configuration's robot
    carries its own payload, which a batch's members may differ in).

    Parameters
    ----------
    configs : sequence of TestbedConfig
    cases : sequence of str
    batch_size : int
        The most runs per batch (1: each on its own).
    **overrides
        Scenario fields for every run.

    Returns
    -------
    list
        Per configuration, in order: its rows, or the divergence of its first run that diverged.

    Raises
    ------
    ConfigurationError
        A configuration whose runs cannot start (e.g. servo gains outside their stable range).
    """
    cases = [X.get_case(name) for name in cases]
    plan, scenarios = [], []
    for k, config in enumerate(configs):
        robot = T.testbed_robot(config)
        for case in cases:
            for condition in case.conditions:
                plan.append((k, case, condition))
                scenarios.append(T.testbed_scenario(case, condition, config, robot, **overrides))
    by_case: list[dict] = [{} for _ in configs]  # per configuration: case → its rows
    pending: dict[tuple, dict] = {}  # (configuration, case) → the results of its conditions so far
    failed: dict[int, SimulationDivergedError] = {}
    for i, outcome in simulate_many(scenarios, batch_size=batch_size, exact=True):
        k, case, condition = plan[i]
        if isinstance(outcome, SimulationDivergedError):
            failed.setdefault(k, outcome)
        elif isinstance(outcome, InertialDRError):
            raise outcome
        elif k not in failed:
            done = pending.setdefault((k, case.name), {})
            done[condition] = outcome
            if len(done) == len(case.conditions):  # the case's rows, and its logs let go
                by_case[k][case.name] = X.case_metrics(case, pending.pop((k, case.name)))
    return [failed[k] if k in failed else [row for case in cases for row in by_case[k][case.name]]
            for k in range(len(configs))]


def residuals(rows: list[dict], reference: list[dict]) -> dict[str, float]:
    """The training rows' residuals, keyed ``table/case/axis/quantity/condition``.

    Parameters
    ----------
    rows : list of dict
        Our metrics rows.
    reference : list of dict
        The report's rows.

    Returns
    -------
    dict of str to float
    """
    ours = {tuple(r[c] for c in KEY): float(r["value"]) for r in rows}
    out = {}
    for r in reference:
        key = tuple(r[c] for c in KEY)
        if r["axis"] == "Z" or not is_training(r) or key not in ours:
            continue
        o, p = ours[key], float(r["value"])
        if r["quantity"] == "a_mse":
            res = (o - p) / abs(p)
        else:
            res = math.log(o / p) if o > 0 and math.isfinite(o) else math.inf
        out["/".join(key)] = res if math.isfinite(res) else RESIDUAL_CAP
    return out


def loss(values: np.ndarray, names: tuple, cases: tuple, reference: list[dict], overrides: dict) -> float:
    """Sum of squared residuals at parameter ``values`` (the objective).

    Parameters
    ----------
    values : numpy.ndarray, shape (len(names),)
    names : tuple of str
    cases : tuple of str
    reference : list of dict
    overrides : dict
        Scenario fields for every run.

    Returns
    -------
    float
    """
    return losses([values], names, cases, reference, overrides)[0]


def losses(points, names: tuple, cases: tuple, reference: list[dict], overrides: dict, *,
           batch_size: int = BATCH_SIZE) -> list[float]:
    """[`loss`][inertial_dr.studies.cirsse130.calibrate.loss] at each of ``points``, their runs batched ([`population_rows`][inertial_dr.studies.cirsse130.calibrate.population_rows]); a
    point whose run diverged costs ``RESIDUAL_CAP² · 30`` (a bad point, not the end of the fit).

    Parameters
    ----------
    points : sequence of numpy.ndarray, shape (len(names),)
    names : tuple of str
    cases : tuple of str
    reference : list of dict
    overrides : dict
        Scenario fields for every run.
    batch_size : int
        The most runs per batch (1: each on its own).

    Returns
    -------
    list of float
    """
    configs = [T.TestbedConfig(values=dict(zip(names, map(float, x)))) for x in points]
    out = []
    for rows in population_rows(configs, cases, batch_size=batch_size, **overrides):
        if isinstance(rows, SimulationDivergedError):
            out.append(RESIDUAL_CAP**2 * 30)
        else:
            out.append(float(sum(r * r for r in residuals(rows, reference).values())))
    return out


class _Objective:
    """The loss at one point (what differential evolution minimises) and at many at once (a
    generation's points, their runs batched); module-level so that worker processes take it."""

    def __init__(self, names: tuple, cases: tuple, reference: list[dict], overrides: dict, batch_size: int):
        self.names, self.cases, self.reference, self.overrides = names, cases, reference, overrides
        self.batch_size = batch_size

    def __call__(self, x) -> float:
        return self.many([x])[0]

    def many(self, points) -> list[float]:
        return losses(points, self.names, self.cases, self.reference, self.overrides, batch_size=self.batch_size)


#: The first line of a calibration's journal names it so.
JOURNAL = "inertial_dr calibration"


class CalibrationInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped a calibration: ``signum`` the signal, ``kept`` the evaluations
    its journal holds (``journal``: the file, or None)."""

    def __init__(self, signum: int, kept: int, journal):
        where = f"kept in {journal}" if journal is not None else "not kept (no journal)"
        super().__init__(f"calibration interrupted by {signal.Signals(signum).name}; {kept} evaluations {where}")
        self.signum, self.kept, self.journal = signum, kept, journal


def _evaluate(job):
    """(keys, objective, points) → (keys, their losses): a share of a generation, in a worker process."""
    keys, objective, points = job
    return keys, objective.many(points)


class _Evaluations:
    """The map differential evolution evaluates a generation with: the loss of each point, taken
    from the journal when it holds the point, otherwise computed by ``objective`` and journaled at
    once; the points to compute go in ``shares`` parts (one per worker of ``pool``), each part's
    runs in lockstep batches."""

    def __init__(self, pool, journal, inputs: dict, resume: bool, objective: _Objective, shares: int = 1):
        self.pool, self.path, self.values, self.resumed, self.file = pool, journal, {}, 0, None
        self.objective, self.shares = objective, shares
        if journal is None:
            return
        digest = inputs_digest(inputs)
        path = Path(journal)
        if resume and path.is_file():
            header, records = J.read_records(path)
            if not header or header.get("journal") != JOURNAL or header.get("inputs_sha256") != digest:
                raise ConfigurationError(f"{path} holds {len(records)} evaluations of another calibration (other "
                                         "parameters, cases, overrides or version); remove it to start this one")
            self.values = {_key(r["x"]): float(r["loss"]) for r in records if "x" in r and "loss" in r}
            self.file = J.append_to(path)
        else:
            self.file = J.start(path, {"journal": JOURNAL, "inputs": inputs, "inputs_sha256": digest})

    def __call__(self, _wrapped, points) -> list[float]:  # scipy's wrapper of the objective: its many() is ours
        points = [np.asarray(x, dtype=float) for x in points]
        keys = [_key(x) for x in points]
        todo = {k: x for k, x in zip(keys, points) if k not in self.values}
        self.resumed += sum(k in self.values for k in keys)
        shares = self.shares
        items = list(todo.items())
        size = max(1, math.ceil(len(items) / shares))  # a share per worker, its runs in lockstep batches
        jobs = [([k for k, _ in items[i:i + size]], self.objective, [x for _, x in items[i:i + size]])
                for i in range(0, len(items), size)]
        results = self.pool.imap_unordered(_evaluate, jobs) if self.pool is not None else map(_evaluate, jobs)
        for share, values in results:
            for k, value in zip(share, values):
                self.values[k] = float(value)
                if self.file is not None:
                    J.write_record(self.file, {"x": list(k), "loss": float(value)})
        return [self.values[k] for k in keys]

    def close(self) -> None:
        if self.file is not None:
            self.file.close()


def _key(x) -> tuple[float, ...]:
    return tuple(float(v) for v in x)


def calibrate(seed: int = 130, maxiter: int = DEFAULT_MAXITER, popsize: int = DEFAULT_POPSIZE, workers: int = 1,
              names: tuple | None = None, cases: tuple = TRAINING_CASES, overrides: dict | None = None,
              journal: str | Path | None = None, resume: bool = False, batch_size: int = BATCH_SIZE) -> dict:
    """Fit ``names`` (default [`calibrated_names`][inertial_dr.studies.cirsse130.calibrate.calibrated_names]) on ``cases``.

    Parameters
    ----------
    seed : int
        Seed of the differential evolution.
    maxiter : int
        Generations (≥ 0).
    popsize : int
        Population members per parameter (≥ 1).
    workers : int
        Processes evaluating a generation (the result does not depend on it).
    names : tuple of str, optional
    cases : tuple of str
    overrides : dict, optional
        Scenario fields for every run (tests use a short ``duration_s``).
    journal : str or pathlib.Path, optional
        Append every evaluation here as it finishes (see the module note).
    resume : bool
        Take the evaluations an existing ``journal`` of the same calibration holds (same
        parameters, cases, overrides and package version) instead of running them again;
        False starts the journal afresh.
    batch_size : int
        The most runs in one lockstep batch: a generation's points run each training case
        together ([`population_rows`][inertial_dr.studies.cirsse130.calibrate.population_rows]); 1 runs each on its own (the fit is the same).

    Returns
    -------
    dict
        ``parameters``, ``ranges``, ``residuals``, ``loss``, ``seed``, ``budget``, ``training``,
        ``evaluations``, ``evaluations_resumed`` (taken from the journal) and ``wall_time_s``.

    Raises
    ------
    ConfigurationError
        An unknown or uncalibrated parameter name, or (resuming) the journal of another calibration.
    CalibrationInterrupted
        SIGINT or SIGTERM (the workers are stopped; the journal keeps the finished evaluations).
    """
    from inertial_dr.studies.cirsse130.report import reference_rows

    check_int(seed, "seed", minimum=0)
    check_int(maxiter, "maxiter", minimum=0)
    check_int(popsize, "popsize", minimum=1)
    check_int(workers, "workers", minimum=1)
    check_int(batch_size, "batch_size", minimum=1)
    names = calibrated_names() if names is None else tuple(names)
    bad = [n for n in names if n not in T.PARAMETERS or not T.PARAMETERS[n].calibrated]
    if bad:
        raise ConfigurationError(f"not calibrated parameters: {bad}; calibrated: {', '.join(calibrated_names())}")
    overrides = dict(overrides or {})
    reference = reference_rows()
    bounds = [(T.PARAMETERS[n].low, T.PARAMETERS[n].high) for n in names]
    x0 = [T.PARAMETERS[n].default for n in names]
    objective = _Objective(names, tuple(cases), reference, overrides, batch_size)
    started = time.time()
    inputs = {"version": _version(), "names": list(names), "cases": list(cases), "overrides": overrides}
    evaluations = _Evaluations(None, journal, inputs, resume, objective, workers)  # another fit's journal: refused now
    try:
        with signals_interrupt() as caught:  # SIGTERM stops the fit as SIGINT does
            try:
                if workers > 1:
                    import multiprocessing

                    # spawned workers that die with this process and leave Ctrl-C to it
                    with ignoring_sigint():
                        evaluations.pool = multiprocessing.get_context("spawn").Pool(
                            workers, initializer=worker_init, initargs=(os.getpid(),))
                fit = scipy.optimize.differential_evolution(
                    objective, bounds, seed=seed, maxiter=maxiter, popsize=popsize, x0=x0, polish=False, tol=0.0,
                    init="latinhypercube", updating="deferred", workers=evaluations)
                values = {n: float(np.clip(v, *b)) for n, v, b in zip(names, fit.x, bounds)}
                config = T.TestbedConfig(values=values)
                res = residuals(case_rows(config, cases, batch_size=batch_size, **overrides), reference)
            except KeyboardInterrupt:
                signum = caught[0] if caught else signal.SIGINT
                raise CalibrationInterrupted(signum, len(evaluations.values), journal) from None
            finally:
                if evaluations.pool is not None:
                    evaluations.pool.terminate()  # at once: nothing is left to wait for on success either
                    evaluations.pool.join()
    finally:
        evaluations.close()
    return {
        "parameters": values,
        "ranges": {n: {"low": T.PARAMETERS[n].low, "high": T.PARAMETERS[n].high, "unit": T.PARAMETERS[n].unit,
                       "source": T.PARAMETERS[n].source} for n in names},
        "residuals": res, "loss": float(sum(r * r for r in res.values())), "seed": seed,
        "budget": {"maxiter": maxiter, "popsize": popsize, "method": "scipy.optimize.differential_evolution"},
        "training": {"cases": list(cases), "tables": ["5.1", "5.4", "5.7 (16 s column)"], "overrides": overrides},
        "evaluations": int(fit.nfev), "evaluations_resumed": evaluations.resumed,
        "wall_time_s": round(time.time() - started, 1),
    }


def _version() -> str:
    import inertial_dr

    return inertial_dr.__version__


def save_calibration(result: dict, path: str | Path) -> Path:
    """Write ``result`` as JSON (atomically).

    Parameters
    ----------
    result : dict
        [`calibrate`][inertial_dr.studies.cirsse130.calibrate.calibrate]'s result.
    path : str or Path

    Returns
    -------
    Path
    """
    path = Path(path)
    atomic_write_text(path, json.dumps(result, indent=2, sort_keys=True) + "\n")
    return path


def default_path() -> Path:
    """Where the stored calibration lives in the source tree (``inertial_dr/data``).

    Returns
    -------
    Path
    """
    return Path(__file__).resolve().parents[2] / "data" / T.CALIBRATION_FILE

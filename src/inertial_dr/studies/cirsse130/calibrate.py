"""``inertial-dr calibrate``: fit the testbed's calibrated parameters (at most 8, each inside its
physical range) on the declared training set, Tables 5.1 (10° step) and 5.4 (16 s sine) and
the 16 s column of Table 5.7 that follows from 5.4; every other table stays held out.

The fit is scipy's differential evolution over the parameters' ranges: seeded, deferred
updating (so a parallel map gives the same result), the current values as one member of the
first population, a small budget. The loss is the sum of squared residuals over the training
rows, Z rows left out: log(ours / report) for the magnitudes (a factor 2 costs the same up or
down), (ours − report) / |report| for A_MSE (dB); a non-finite value (a run that never settles)
costs ``RESIDUAL_CAP``. The result, with its residuals and the ranges, is stored as JSON.
"""

from __future__ import annotations

import functools
import json
import math
import time
from pathlib import Path

import numpy as np
import scipy.optimize

from inertial_dr.core.checks import check_int
from inertial_dr.core.errors import ConfigurationError, SimulationDivergedError
from inertial_dr.core.files import atomic_write_text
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


def case_rows(config: T.TestbedConfig, cases=TRAINING_CASES, **overrides) -> list[dict]:
    """Metrics rows of ``cases`` on the testbed configuration.

    Parameters
    ----------
    config : TestbedConfig
    cases : sequence of str
    **overrides
        Scenario fields for every run (e.g. a shorter ``duration_s`` in tests).

    Returns
    -------
    list of dict
    """
    robot = T.testbed_robot(config)
    rows = []
    for name in cases:
        case = X.get_case(name)
        results = {c: T.run_case(case, c, config, robot, **overrides) for c in case.conditions}
        rows += X.case_metrics(case, results)
    return rows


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
    """Sum of squared residuals at parameter ``values`` (the objective; module-level so a
    process pool can run it).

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
    config = T.TestbedConfig(values=dict(zip(names, map(float, values))))
    try:
        res = residuals(case_rows(config, cases, **overrides), reference)
    except SimulationDivergedError:  # a diverged run is a bad point, not the end of the fit
        return RESIDUAL_CAP**2 * 30
    return float(sum(r * r for r in res.values()))


def calibrate(seed: int = 130, maxiter: int = DEFAULT_MAXITER, popsize: int = DEFAULT_POPSIZE, workers: int = 1,
              names: tuple | None = None, cases: tuple = TRAINING_CASES, overrides: dict | None = None) -> dict:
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

    Returns
    -------
    dict
        ``parameters``, ``ranges``, ``residuals``, ``loss``, ``seed``, ``budget``, ``training``,
        ``evaluations`` and ``wall_time_s``.

    Raises
    ------
    ConfigurationError
        An unknown or uncalibrated parameter name.
    """
    from inertial_dr.studies.cirsse130.report import reference_rows

    check_int(seed, "seed", minimum=0)
    check_int(maxiter, "maxiter", minimum=0)
    check_int(popsize, "popsize", minimum=1)
    check_int(workers, "workers", minimum=1)
    names = calibrated_names() if names is None else tuple(names)
    bad = [n for n in names if n not in T.PARAMETERS or not T.PARAMETERS[n].calibrated]
    if bad:
        raise ConfigurationError(f"not calibrated parameters: {bad}; calibrated: {', '.join(calibrated_names())}")
    overrides = dict(overrides or {})
    reference = reference_rows()
    bounds = [(T.PARAMETERS[n].low, T.PARAMETERS[n].high) for n in names]
    x0 = [T.PARAMETERS[n].default for n in names]
    objective = functools.partial(loss, names=names, cases=tuple(cases), reference=reference, overrides=overrides)
    started = time.time()
    pool = None
    if workers > 1:
        import multiprocessing

        pool = multiprocessing.get_context("spawn").Pool(workers)
    try:
        fit = scipy.optimize.differential_evolution(
            objective, bounds, seed=seed, maxiter=maxiter, popsize=popsize, x0=x0, polish=False, tol=0.0,
            init="latinhypercube", updating="deferred", workers=pool.map if pool else 1)
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    values = {n: float(np.clip(v, *b)) for n, v, b in zip(names, fit.x, bounds)}
    config = T.TestbedConfig(values=values)
    res = residuals(case_rows(config, cases, **overrides), reference)
    return {
        "parameters": values,
        "ranges": {n: {"low": T.PARAMETERS[n].low, "high": T.PARAMETERS[n].high, "unit": T.PARAMETERS[n].unit,
                       "source": T.PARAMETERS[n].source} for n in names},
        "residuals": res, "loss": float(sum(r * r for r in res.values())), "seed": seed,
        "budget": {"maxiter": maxiter, "popsize": popsize, "method": "scipy.optimize.differential_evolution"},
        "training": {"cases": list(cases), "tables": ["5.1", "5.4", "5.7 (16 s column)"], "overrides": overrides},
        "evaluations": int(fit.nfev), "wall_time_s": round(time.time() - started, 1),
    }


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

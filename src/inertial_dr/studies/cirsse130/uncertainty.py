"""The calibrated parameters' uncertainty, linearised at the stored optimum, and the held-out
rows' 90 % prediction intervals that follow from it.

Method (Gauss–Newton / Laplace): the training residuals r(θ) of
[`residuals`][inertial_dr.studies.cirsse130.calibrate.residuals] are differentiated by central
differences in each calibrated parameter (steps ``STEP_FRACTION`` of its range, shrunk to stay
inside it), all the points' runs batched. With m residuals and p parameters the residual
variance is s² = Σ r² / (m − p) and the parameters' covariance C = s² (JᵀJ)⁻¹ ("linearised").
Where the training rows pin a parameter down less than its range does, that C reaches past the
range; the second covariance ("ranges as prior", a Laplace posterior) takes each range as a
Gaussian prior of the uniform's variance, (high − low)² / 12: C = (JᵀJ / s² + diag(12 / range²))⁻¹.

Each held-out row's value y is read on the scale its residual uses — log y for magnitudes, y (dB)
for A_MSE rows — and differentiated at the same points (its sensitivity g). Its prediction
variance is gᵀCg (the parameters) plus, for the random cases, the variance of the row over
``SEEDS`` of the disturbance (the seed spread) plus s² (the scatter of the report's rows about the
fitted model, relative for A_MSE rows as their residual is). The interval is ± t₀.₉₅,m−p of its
root; each term is reported so that its part in the count shows.

Linearised: it holds where y(θ) is near linear over C's extent; the encoders' quantisation makes
y step by whole counts, which the steps (a percent of each range) average over.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from inertial_dr.core.errors import ConfigurationError, InertialDRError, SimulationDivergedError
from inertial_dr.core.files import atomic_write_text
from inertial_dr.studies.cirsse130 import calibrate as C
from inertial_dr.studies.cirsse130 import cases as X
from inertial_dr.studies.cirsse130 import testbed as T
from inertial_dr.studies.cirsse130.heldout import KEY, is_training
from inertial_dr.studies.cirsse130.least_squares import central_jacobian, gauss_newton_covariance, prediction_interval

#: Central-difference step of each parameter, as a fraction of its range.
STEP_FRACTION = 0.01
#: The held-out cases: every Chapter 5 case outside the training set.
HELDOUT_CASES = tuple(name for name in X.chapter5_cases() if name not in C.TRAINING_CASES)
#: Seeds of the random disturbance for its spread (the reproduction's own first).
SEEDS = (X.RANDOM_SEED, 131, 132, 133, 134)
#: The two covariances: the fit's alone, and with each range as a prior of its uniform's variance.
LINEARISED, WITH_RANGES = "linearised", "ranges as prior"
#: The variance terms an interval adds up, in turn.
TERMS = ("parameters", "parameters + seeds", "parameters + seeds + scatter")
#: The interval REPORT.md shows and counts first: the ranges as prior, every term.
HEADLINE = f"{WITH_RANGES}: {TERMS[2]}"
#: The groups the held-out rows are counted in.
GROUPS = ("steps", "sines", "sine A_MSE", "random magnitudes", "random A_MSE")


def scale_of(row: dict) -> str:
    """The scale a row's residual uses: ``"linear"`` for A_MSE (dB), ``"log"`` otherwise.

    Parameters
    ----------
    row : dict

    Returns
    -------
    str
    """
    return "linear" if row["quantity"] == "a_mse" else "log"


def _on_scale(row: dict, value: float) -> float:
    if scale_of(row) == "linear":
        return value
    return math.log(value) if value > 0 and math.isfinite(value) else math.nan


def group_of(row: dict) -> str:
    """The group of ``GROUPS`` a Chapter 5 row belongs to: its case's kind, A_MSE rows apart.

    Parameters
    ----------
    row : dict
        With ``case`` and ``quantity``.

    Returns
    -------
    str
    """
    kind = X.get_case(row["case"]).kind
    if kind == "step":
        return GROUPS[0]
    a_mse = row["quantity"] == "a_mse"
    return {"sine": GROUPS[2] if a_mse else GROUPS[1], "random": GROUPS[4] if a_mse else GROUPS[3]}[kind]


def contains(interval: dict, value: float) -> bool:
    """Whether ``value`` lies in the closed interval ``[low, high]`` (never for a NaN bound).

    Parameters
    ----------
    interval : dict
        With ``low`` and ``high``.
    value : float

    Returns
    -------
    bool
    """
    return bool(interval["low"] <= value <= interval["high"])


def count_inside(rows, key: str = HEADLINE, group: str | None = None) -> tuple[int, int]:
    """How many of ``rows`` hold the report's value inside their interval ``key``.

    Parameters
    ----------
    rows : sequence of dict
        [`intervals`][inertial_dr.studies.cirsse130.uncertainty.intervals]' rows.
    key : str
        ``"COVARIANCE: TERMS"``.
    group : str, optional
        Only this group's rows (``GROUPS``).

    Returns
    -------
    (inside, rows) : tuple of int
    """
    chosen = [r for r in rows if group is None or group_of(r) == group]
    return sum(contains(r[key], r["report"]) for r in chosen), len(chosen)


def steps_of(names, center: dict) -> np.ndarray:
    """Each parameter's step: ``STEP_FRACTION`` of its range, shrunk to stay inside it.

    Parameters
    ----------
    names : sequence of str
    center : dict
        Parameter → value.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ConfigurationError
        A parameter at a bound (no central difference fits).
    """
    out = []
    for n in names:
        p = T.PARAMETERS[n]
        h = min(STEP_FRACTION * (p.high - p.low), center[n] - p.low, p.high - center[n])
        if not h > 0:
            raise ConfigurationError(f"{n} = {center[n]} is at a bound of [{p.low}, {p.high}]: no central difference")
        out.append(h)
    return np.array(out)


def _rows_of(configs, cases, **overrides) -> list[list[dict]]:
    out = C.population_rows(configs, cases, **overrides)
    for rows in out:
        if isinstance(rows, SimulationDivergedError):
            raise rows
    return out


def _seed_case(name: str, seed: int) -> X.Case:
    case = X.get_case(name)
    return replace(case, disturbance=replace(case.disturbance, seed=seed))


def seed_spread(config: T.TestbedConfig, seeds=SEEDS, cases=HELDOUT_CASES, known=None,
                **overrides) -> dict[tuple, float]:
    """Each random-case row's variance over ``seeds`` of its disturbance, on its scale.

    Parameters
    ----------
    config : TestbedConfig
    seeds : sequence of int
        At least two.
    cases : sequence of str
        Its random ones are run.
    known : dict, optional
        Seed → metrics rows of the random cases already run at ``config`` with that seed and these
        overrides: those seeds are not run again.
    **overrides
        Scenario fields of every run.

    Returns
    -------
    dict
        Row key (``heldout.KEY``) → sample variance (ddof 1).
    """
    seeds = tuple(seeds)
    if len(seeds) < 2 or len(set(seeds)) != len(seeds):
        raise ConfigurationError(f"a seed spread needs two or more distinct seeds, got {list(seeds)}")
    known = known or {}
    names = [n for n in cases if X.get_case(n).kind == "random"]
    robot = T.testbed_robot(config)
    runs = [(_seed_case(n, s), c) for s in seeds if s not in known for n in names for c in X.get_case(n).conditions]
    results = iter(T.run_cases([(case, c, config, robot) for case, c in runs], **overrides) if runs else [])
    samples: dict[tuple, list[float]] = {}
    for s in seeds:
        if s in known:
            rows = [r for r in known[s] if r["case"] in names]
        else:
            rows = [row for n in names for case in [_seed_case(n, s)]
                    for row in X.case_metrics(case, {c: next(results) for c in case.conditions})]
        for row in rows:
            samples.setdefault(tuple(row[k] for k in KEY), []).append(_on_scale(row, row["value"]))
    return {k: float(np.var(v, ddof=1)) for k, v in samples.items()}


def intervals(config: T.TestbedConfig | None = None, names=None, seeds=SEEDS, cases=HELDOUT_CASES,
              center_rows=None, **overrides) -> dict:
    """The parameters' covariance at ``config`` and every held-out row's 90 % interval.

    Parameters
    ----------
    config : TestbedConfig, optional
        Default: the stored calibration ([`testbed_config`][inertial_dr.studies.cirsse130.testbed.testbed_config]).
    names : sequence of str, optional
        Parameters (default: the calibrated ones).
    seeds : sequence of int or None
        Seeds of the random disturbance for its spread (None: no seed term).
    cases : sequence of str
        Held-out cases to give intervals for (a subset runs faster).
    center_rows : list of dict, optional
        Metrics rows already run at ``config`` with these overrides and the disturbance's own seed
        (``cases.RANDOM_SEED``), e.g. a reproduction's: the centre point is not run again, nor that
        seed of the spread. They must hold every training and held-out row.
    **overrides
        Scenario fields of every run.

    Returns
    -------
    dict
        ``parameters``, ``steps``, ``covariance``, ``standard_errors``, ``residual_variance``,
        ``gradient`` (of the loss, per parameter), ``rows`` (each with its terms and interval),
        ``counts`` (rows inside their interval, per set of terms), ``wall_time_s`` and ``cpu_time_s``.

    Raises
    ------
    ConfigurationError
        A case that is not held out, or ``center_rows`` without some row the intervals need.
    """
    from inertial_dr.studies.cirsse130.report import reference_rows

    started, cpu = time.perf_counter(), time.process_time()
    config = T.testbed_config() if config is None else config
    names = C.calibrated_names() if names is None else tuple(names)
    bad = [n for n in cases if n not in HELDOUT_CASES]
    if bad:
        raise ConfigurationError(f"not held-out cases: {bad}; held-out: {', '.join(HELDOUT_CASES)}")
    reference = reference_rows()
    center = {n: config[n] for n in names}
    x0 = np.array([center[n] for n in names])
    steps = steps_of(names, center)
    held = [r for r in reference if r["table"].startswith("5.") and r["axis"] != "Z" and not is_training(r)
            and r["case"] in cases]
    all_cases = tuple(C.TRAINING_CASES) + tuple(cases)
    train_keys: list[str] = []

    def vector(rows):
        res = C.residuals(rows, reference)
        train_keys[:] = sorted(res)
        ours = {tuple(r[k] for k in KEY): r for r in rows}
        held_values = [_on_scale(r, ours[tuple(r[k] for k in KEY)]["value"]) for r in held]
        return [res[k] for k in train_keys] + held_values

    def f(points):
        configs = [config.with_values(**dict(zip(names, map(float, x)))) for x in points]
        return [vector(rows) for rows in _rows_of(configs, all_cases, **overrides)]

    known, at_center = {}, None
    if center_rows is not None:
        have = {tuple(r[k] for k in KEY) for r in center_rows}
        missing = [k for r in reference if r["case"] in all_cases and r["table"].startswith("5.") and r["axis"] != "Z"
                   for k in [tuple(r[c] for c in KEY)] if k not in have]
        if missing:
            raise ConfigurationError(f"the centre rows lack {len(missing)} rows the intervals need, e.g. {missing[0]}")
        at_center = vector(center_rows)
        known = {X.RANDOM_SEED: center_rows}
    value, jac = central_jacobian(f, x0, steps, at_center)
    m = len(train_keys)
    r0, Jr = value[:m], jac[:m]
    prior = np.array([(T.PARAMETERS[n].high - T.PARAMETERS[n].low) ** 2 / 12.0 for n in names])
    covariances = {}
    covariances[LINEARISED], s2 = gauss_newton_covariance(Jr, r0)
    covariances[WITH_RANGES], _ = gauss_newton_covariance(Jr, r0, prior)
    dof = m - len(names)
    spread = seed_spread(config, seeds, cases, known, **overrides) if seeds is not None else {}
    rows = []
    for i, r in enumerate(held):
        u, g = value[m + i], jac[m + i]
        ours = math.exp(u) if scale_of(r) == "log" else u
        report = float(r["value"])
        key = tuple(r[k] for k in KEY)
        scatter = s2 * (ours**2 if scale_of(r) == "linear" else 1.0)
        row = {**{k: r[k] for k in KEY}, "ours": ours, "report": report,
               "variance": {"seeds": spread.get(key, 0.0), "scatter": scatter}}
        for c, cov in covariances.items():
            row["variance"][c] = float(g @ cov @ g)
            for t in TERMS:
                total = row["variance"][c] + (t != TERMS[0]) * row["variance"]["seeds"] + (t == TERMS[2]) * scatter
                lo, hi = (prediction_interval(ours, scale_of(r), total, dof=dof) if math.isfinite(total)
                          else (math.nan, math.nan))  # no interval: a non-finite value at some point
                row[f"{c}: {t}"] = {"low": lo, "high": hi}
                row[f"{c}: {t}"]["inside"] = contains(row[f"{c}: {t}"], report)
        rows.append(row)
    counts = {f"{c}: {t}": count_inside(rows, f"{c}: {t}")[0] for c in covariances for t in TERMS}
    return {
        "parameters": center, "steps": dict(zip(names, steps.tolist())),
        "covariance": {c: v.tolist() for c, v in covariances.items()},
        "standard_errors": {c: dict(zip(names, np.sqrt(np.diag(v)).tolist())) for c, v in covariances.items()},
        "prior_standard_deviations": dict(zip(names, np.sqrt(prior).tolist())),
        "residual_variance": s2, "dof": dof, "training_residuals": m,
        "gradient": dict(zip(names, (2.0 * Jr.T @ r0).tolist())),
        "seeds": list(seeds) if seeds is not None else None, "cases": list(cases),
        "rows": rows, "counts": {**counts, "rows": len(rows)},
        "jacobian": jac.tolist(), "values": value.tolist(),
        "center_reused": center_rows is not None, "wall_time_s": time.perf_counter() - started,
        "cpu_time_s": time.process_time() - cpu,
    }


def interval_cells(row: dict, key: str = HEADLINE) -> str:
    """A row's interval ``key`` and whether the report's value lies in it, as two markdown cells.

    Parameters
    ----------
    row : dict
        One of [`intervals`][inertial_dr.studies.cirsse130.uncertainty.intervals]' rows.
    key : str
        ``"COVARIANCE: TERMS"``.

    Returns
    -------
    str
        ``[low, high] | yes`` (or ``**no**``; ``none`` for an interval with a non-finite bound).
    """
    iv = row[key]
    span = f"[{iv['low']:.3g}, {iv['high']:.3g}]" if math.isfinite(iv["low"]) and math.isfinite(iv["high"]) else "none"
    return f"{span} | {'yes' if contains(iv, row['report']) else '**no**'}"


def _share(inside: int, rows: int) -> str:
    return f"{inside} of {rows} ({100 * inside / rows:.0f} %)" if rows else "0 of 0"


def headline(result: dict) -> str:
    """One sentence: the held-out rows whose report value lies inside their ``HEADLINE`` interval.

    Parameters
    ----------
    result : dict
        [`intervals`][inertial_dr.studies.cirsse130.uncertainty.intervals]' result.

    Returns
    -------
    str
    """
    return (f"{_share(*count_inside(result['rows']))} non-Z held-out rows have the report's value inside their "
            f"90 % interval ({WITH_RANGES}, {TERMS[2]}).")


def counts_markdown(result: dict) -> list[str]:
    """Rows inside their interval per set of terms and covariance, then per group, as markdown.

    Parameters
    ----------
    result : dict
        [`intervals`][inertial_dr.studies.cirsse130.uncertainty.intervals]' result.

    Returns
    -------
    list of str
    """
    rows, covs = result["rows"], (LINEARISED, WITH_RANGES)
    lines = [f"| terms in the interval | {' | '.join(covs)} |", "|---|---|---|"]
    lines += [f"| {t} | " + " | ".join(_share(*count_inside(rows, f"{c}: {t}")) for c in covs) + " |" for t in TERMS]
    lines += ["", f"| group | {' | '.join(f'{c}, {TERMS[2]}' for c in covs)} |", "|---|---|---|"]
    for group in GROUPS + (None,):
        lines.append(f"| {group or 'all held-out'} | "
                     + " | ".join(_share(*count_inside(rows, f"{c}: {TERMS[2]}", group)) for c in covs) + " |")
    return lines


def parameters_markdown(result: dict) -> list[str]:
    """The parameters' values, standard errors under both covariances, the loss's gradient and ranges.

    Parameters
    ----------
    result : dict
        [`intervals`][inertial_dr.studies.cirsse130.uncertainty.intervals]' result.

    Returns
    -------
    list of str
    """
    lines = [f"| parameter | value | standard error, {LINEARISED} | standard error, {WITH_RANGES} | ∂loss/∂θ | range |",
             "|---|---|---|---|---|---|"]
    se = result["standard_errors"]
    for n, v in result["parameters"].items():
        p = T.PARAMETERS[n]
        lines.append(f"| {n} | {v:.4g} | {se[LINEARISED][n]:.3g} | {se[WITH_RANGES][n]:.3g} | "
                     f"{result['gradient'][n]:.3g} | [{p.low:g}, {p.high:g}] |")
    return lines


def markdown(result: dict) -> list[str]:
    """The parameters' standard errors, each held-out row's intervals and the counts, as markdown.

    Parameters
    ----------
    result : dict
        [`intervals`][inertial_dr.studies.cirsse130.uncertainty.intervals]' result.

    Returns
    -------
    list of str
    """
    lines = parameters_markdown(result)
    full = [f"{c}: {TERMS[2]}" for c in (LINEARISED, WITH_RANGES)]
    lines += ["", f"| table | case | axis | quantity | condition | report | ours | 90 % interval, {LINEARISED} | inside | "
              f"90 % interval, {WITH_RANGES} | inside |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        lines.append(f"| {r['table']} | {r['case']} | {r['axis']} | {r['quantity']} | {r['condition']} | "
                     f"{r['report']:.3g} | {r['ours']:.3g} | {interval_cells(r, full[0])} | {interval_cells(r, full[1])} |")
    lines += ["", f"Inside their 90 % interval, of {len(result['rows'])} held-out rows ({', '.join(result['cases'])}):", ""]
    return lines + counts_markdown(result) + ["", headline(result)]


def report_section(result: dict) -> list[str]:
    """REPORT.md's section on the intervals: the headline count, how they were made, the
    parameters' standard errors and the counts (each row's interval stands in the tables).

    Parameters
    ----------
    result : dict
        [`intervals`][inertial_dr.studies.cirsse130.uncertainty.intervals]' result.

    Returns
    -------
    list of str
    """
    seeds = result["seeds"]
    spread = f", the random rows' spread over the disturbance's seeds {', '.join(map(str, seeds))}" if seeds else ""
    return ["## Prediction intervals of the held-out rows", "", f"**{headline(result)}**", "",
            f"Module `uncertainty` (docs/reproduction.md): the calibrated parameters' covariance, linearised on the "
            f"{result['training_residuals']} training residuals (s² = {result['residual_variance']:.3g}, "
            f"{result['dof']} degrees of freedom), once as the fit's own ({LINEARISED}) and once with each range as a "
            f"prior ({WITH_RANGES}); each held-out row's 90 % interval adds, in turn, the parameters{spread} and the "
            f"scatter s². Computed in this run from this configuration ({result['wall_time_s']:.0f} s, "
            f"{result['cpu_time_s']:.0f} s of CPU; every row's "
            "terms in `intervals.json`); each row's interval stands beside it in the tables above.", ""] \
        + parameters_markdown(result) + [""] + counts_markdown(result) + [""]


def main(argv=None) -> int:
    """``python -m inertial_dr.studies.cirsse130.uncertainty --out DIR``: write ``DIR/intervals.json``
    and ``DIR/intervals.md``.

    Parameters
    ----------
    argv : list of str, optional

    Returns
    -------
    int
        Exit status.
    """
    ap = argparse.ArgumentParser(prog="python -m inertial_dr.studies.cirsse130.uncertainty",
                                 description="Linearised covariance of the stored calibration and 90 % prediction "
                                             "intervals of the held-out Chapter 5 rows.")
    ap.add_argument("--out", required=True, help="folder for intervals.json and intervals.md")
    ap.add_argument("--cases", nargs="+", default=list(HELDOUT_CASES), help="held-out cases (default: all)")
    ap.add_argument("--seeds", nargs="+", type=int, default=list(SEEDS), help="random-disturbance seeds")
    ap.add_argument("--duration-s", type=float, default=None, help="shorter runs (a smoke test; not the rows)")
    args = ap.parse_args(argv)
    overrides = {} if args.duration_s is None else {"duration_s": args.duration_s}
    try:
        result = intervals(cases=tuple(args.cases), seeds=tuple(args.seeds), **overrides)
    except InertialDRError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "intervals.json", json.dumps(result, indent=2) + "\n")
    atomic_write_text(out / "intervals.md", "\n".join(markdown(result)) + "\n")
    print(headline(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""``inertial-dr reproduce``: run the report's Chapter 5 experiments, write the figures,
``metrics.csv`` (the reference table's exact columns and keys) and ``REPORT.md`` with the
report's numbers beside ours. Like the cli package it sits at the top: it imports plots, and only
the cli imports it.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from inertial_dr.studies.cirsse130 import cases as X
from inertial_dr.studies.cirsse130.chapter2 import FIGURES as CHAPTER2_FIGURES
from inertial_dr.studies.cirsse130.chapter2 import REPORT_HALF_WIDTH_DEG, chapter2_sweeps
from inertial_dr.core.csv_files import write_csv_text
from inertial_dr.core.provenance import provenance, provenance_markdown
from inertial_dr.core.errors import ConfigurationError, SimulationDivergedError
from inertial_dr.core.files import atomic_write_text
from inertial_dr.studies.cirsse130.closed_forms import SINGULARITIES
from inertial_dr.studies.cirsse130.table_2_2 import ratios_markdown as table_2_2_ratios, table_2_2_rows
from inertial_dr.studies.cirsse130 import large_signal as LS
from inertial_dr.studies.cirsse130 import random_readings as RR
from inertial_dr.robots import Robot, load_robot
from inertial_dr.viz.plots import chapter5 as P
from inertial_dr.viz.plots import save_figure
from inertial_dr.viz.plots.chapter2 import norm_sweep_figure
from inertial_dr.sim import simulate
from inertial_dr.sim.integration_error import integration_line
from inertial_dr.sim.integrators import DEFAULT_INTEGRATOR

COLUMNS = ("table", "case", "axis", "quantity", "condition", "value", "unit")
REPORT_STABILITY_LIMIT_DEG = 60.0
SINGULARITY_FIGURE = {"arm_fully_stretched": "5.18", "hand_over_head": "5.19", "wrist": "5.20"}


def reference_rows() -> list[dict]:
    """The report's Tables 2.2 and 5.1–5.10 (shipped as package data)."""
    text = resources.files("inertial_dr.data").joinpath("paper_tables.csv").read_text()
    rows = list(csv.DictReader(io.StringIO(text)))
    for r in rows:
        r["value"] = float(r["value"])
    return rows


def _key(row) -> tuple:
    return tuple(row[c] for c in COLUMNS[:5])


def rows_to_csv(rows: list[dict]) -> str:
    """The rows as a plain CSV, the header first (the provenance goes in metrics.csv.json and
    REPORT.md)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({**r, "value": f"{r['value']:.6g}"})
    return buf.getvalue()


def write_metrics(path: str | Path, rows: list[dict], record: dict) -> Path:
    """Write metrics.csv (plain, the header first) and its sidecar metrics.csv.json (``record``).

    Parameters
    ----------
    path : str or pathlib.Path
    rows : list of dict
        Rows in the reference table's layout.
    record : dict
        [`provenance`][inertial_dr.core.provenance.provenance].

    Returns
    -------
    pathlib.Path
    """
    return write_csv_text(path, rows_to_csv(rows), provenance=record)


@dataclass
class Reproduction:
    out_dir: Path
    rows: list[dict] = field(default_factory=list)
    figures: dict[str, Path] = field(default_factory=dict)
    step_probe: dict[float, str] = field(default_factory=dict)  # amplitude_deg -> "converged"/"diverged"
    stability_limit_deg: tuple[float, float] | None = None  # (last converged, first diverged)
    half_widths_deg: dict[str, float] = field(default_factory=dict)
    extra_sections: list[str] = field(default_factory=list)
    provenance: dict = field(default_factory=dict)
    plant: str = "ideal"
    ideal_rows: list[dict] = field(default_factory=list)  # the testbed run's ideal column
    other_reading_rows: list[dict] = field(default_factory=list)  # the metrics' other reading (testbed)
    ablation: dict[str, list[dict]] = field(default_factory=dict)  # effect switched off -> rows
    large_signal: dict[str, list[dict]] = field(default_factory=dict)  # configuration -> held-out step rows
    random_readings: dict = field(default_factory=dict)  # (kind, period) -> random-case rows
    intervals: dict = field(default_factory=dict)  # the held-out rows' 90 % intervals (uncertainty.intervals)
    config: object = None  # the TestbedConfig of a testbed run
    integrator: str = DEFAULT_INTEGRATOR
    integration_errors: list = field(default_factory=list)  # each Chapter 5 run's own estimate, rad


PROBE_DURATION_S = 8.0
PROBE_TOLERANCE_M = 1e-3


def _probe_step(robot: Robot, amplitude_deg: float):
    """Converged (position error below 1 mm over the last 2 s) or diverged, with the run."""
    try:
        r = simulate(X.step_scenario(amplitude_deg, duration_s=PROBE_DURATION_S), robot)
    except SimulationDivergedError as exc:
        return "diverged", exc.partial
    tail = np.abs(r.error[r.t > PROBE_DURATION_S - 2.0, :3]).max()
    return ("converged" if tail < PROBE_TOLERANCE_M else "diverged"), r


PLANTS = ("testbed", "ideal")


def _runner(plant: str, robot: Robot, config=None, fields: dict | None = None):
    """``run(case, with_rejection) -> SimResult`` on the ideal plant or a testbed configuration,
    with the scenario ``fields`` (integrator, schedule) given."""
    fields = fields or {}
    if plant == "ideal":
        return lambda case, with_rejection: simulate(X.scenario(case, with_rejection, **fields), robot)
    from inertial_dr.studies.cirsse130 import testbed as T

    tb_robot = T.testbed_robot(config, robot)
    return lambda case, with_rejection: T.run_case(case, with_rejection, config, tb_robot, **fields)


def _run_cases(run, runs, bar, label: str = "") -> dict:
    results: dict[str, dict[bool, object]] = {}
    for case, with_rejection in runs:
        bar.set_description(f"{label}{case.name} {'with' if with_rejection else 'without'}")
        results.setdefault(case.name, {})[with_rejection] = run(case, with_rejection)
        bar.update(1)
    return results


def _metrics(all_cases, names, results, reading: str = "chosen") -> list[dict]:
    return [row for n in names for row in X.case_metrics(all_cases[n], results[n], reading)]


def reproduce(out_dir: str | Path, robot: Robot | None = None, cases: list[str] | None = None,
              progress: bool = True, probe_limit: bool = True, singularities: bool = True,
              timings: bool = True, extra_sections=(), plant: str = "ideal", ablation: bool = True,
              integrator: str | None = None, schedule=None) -> Reproduction:
    """Run the experiments and write everything into ``out_dir``. ``cases`` limits the run to some
    Chapter 5 cases (default: all); ``extra_sections`` are callables ``(out_dir) -> markdown``.

    ``plant="testbed"`` runs the cases on the calibrated testbed configuration
    ([`testbed`][inertial_dr.studies.cirsse130.testbed]; metrics.csv holds its rows), and also on the
    ideal plant for REPORT.md's third column, under the metrics' other reading, and, with
    ``ablation``, once per effect switched off. ``integrator`` is every run's scheme
    ([`INTEGRATORS`][inertial_dr.sim.integrators.INTEGRATORS]; None: each plant's own, the default
    scheme on the ideal plant and the calibration's on the testbed) and ``schedule`` its base tick
    and rates (default the report's)."""
    from inertial_dr.core.checks import check_choice

    check_choice(plant, PLANTS, "plant")
    started = time.time()
    robot = load_robot() if robot is None else robot
    all_cases = X.chapter5_cases()
    names = list(all_cases) if cases is None else list(cases)
    unknown = [n for n in names if n not in all_cases]
    if unknown:
        raise ConfigurationError(f"unknown cases {unknown}; cases: {', '.join(all_cases)}")
    out = Path(out_dir)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)  # fail now, not after the runs, if it cannot be written
    rep = Reproduction(out, plant=plant)

    runs = [(all_cases[n], c) for n in names for c in all_cases[n].conditions]
    n_probe = 4 if probe_limit else 0
    config, effects = None, ()
    if plant == "testbed":
        from inertial_dr.studies.cirsse130 import testbed as T

        rep.config = config = T.testbed_config()
        effects = tuple(e for e in config.effects if e not in T.LARGE_SIGNAL_EFFECTS) if ablation else ()
    large_steps = [n for n in LS.HELD_OUT_STEPS if n in names] if effects else []
    readings = set(RR.RANDOM_CASES) <= set(names) and bool(effects)
    intervals = set(all_cases) <= set(names) and bool(effects)  # every training and held-out case
    n_runs = len(runs) * (1 + (plant == "testbed") + len(effects)) + len(large_steps) * (len(LS.BREAKAWAY_RATIOS) + 1) \
        + readings * (len(RR.readings()) - 1) * 4 + intervals * _interval_runs(len(runs))
    bar = _bar(n_runs + n_probe + (3 if singularities else 0), progress)
    fields = ({} if integrator is None else {"integrator": integrator}) | ({} if schedule is None else {"schedule": schedule})
    results = _run_cases(_runner(plant, robot, config, fields), runs, bar)
    rep.integrator = integrator or (config.integrator if config is not None else DEFAULT_INTEGRATOR)
    rep.integration_errors = [r.meta.get("integration", {}).get("error_estimate_rad") for by in results.values()
                              for r in by.values() if hasattr(r, "meta")]
    rep.rows += _metrics(all_cases, names, results)
    if plant == "testbed":
        rep.other_reading_rows = _metrics(all_cases, names, results, "other")
        rep.ideal_rows = _metrics(all_cases, names, _run_cases(_runner("ideal", robot, fields=fields), runs, bar, "ideal: "))
        for effect in effects:
            off = _run_cases(_runner(plant, robot, config.without(effect), fields), runs, bar, f"no {effect}: ")
            rep.ablation[effect] = _metrics(all_cases, names, off)
        if large_steps:
            bar.set_description("large-signal effects: steps")
            rep.large_signal = LS.step_rows(dict(LS.configurations(config)[1:]), robot, large_steps, **fields)
            bar.update(len(large_steps) * (len(LS.configurations(config)) - 1))
        if readings:
            bar.set_description("random readings")
            rep.random_readings = RR.reading_rows(config, robot, rep.rows, **fields)
            bar.update((len(RR.readings()) - 1) * 4)
        if intervals:
            from inertial_dr.studies.cirsse130 import uncertainty as U

            bar.set_description("held-out intervals")  # the centre point and seed are this run's own
            rep.intervals = U.intervals(config, center_rows=rep.rows, **fields)
            atomic_write_text(out / "intervals.json", json.dumps(rep.intervals, indent=2) + "\n")
            bar.update(_interval_runs(len(runs)))
    _case_figures(all_cases, results, names, fig_dir, rep)

    if probe_limit:
        bar.set_description("stability limit")
        _probe_limit(robot, fig_dir, rep, bar)
    if singularities:
        for kind, sweep in chapter2_sweeps(robot).items():
            fig = CHAPTER2_FIGURES[kind]
            rep.figures[fig] = save_figure(norm_sweep_figure(sweep, fig), fig_dir / f"fig_{fig.replace('.', '_')}_{kind}.png")
        for kind in SINGULARITIES:
            bar.set_description(kind)
            sweep = X.singularity_sweep(robot, kind)
            rep.half_widths_deg[kind] = sweep.half_width_deg
            fig = SINGULARITY_FIGURE[kind]
            rep.figures[fig] = save_figure(P.singularity_figure(
                sweep, f"Fig. {fig}: 1/det J and open-loop Δθd near the {kind.replace('_', ' ')} singularity"),
                fig_dir / f"fig_{fig.replace('.', '_')}_{kind}.png")
            bar.update(1)
    if timings:
        bar.set_description("Table 2.2 timings")
        rep.rows += table_2_2_rows(robot)
    bar.close()
    for section in extra_sections:
        rep.extra_sections.append(section(out))

    rep.provenance = provenance(started)
    write_metrics(out / "metrics.csv", rep.rows, rep.provenance)
    atomic_write_text(out / "REPORT.md", render_markdown(rep))
    return rep


def _interval_runs(n_runs: int) -> int:
    """The runs ``uncertainty.intervals`` adds to a reproduction's ``n_runs``: two per parameter, and the
    other seeds of the random cases."""
    from inertial_dr.studies.cirsse130 import uncertainty as U
    from inertial_dr.studies.cirsse130.calibrate import calibrated_names

    random_runs = sum(len(X.get_case(n).conditions) for n in U.HELDOUT_CASES if X.get_case(n).kind == "random")
    return 2 * len(calibrated_names()) * n_runs + (len(U.SEEDS) - 1) * random_runs


def _bar(total: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, unit="run")


def _case_figures(all_cases, results, names, fig_dir: Path, rep: Reproduction) -> None:
    step_figs = {"step_10deg": ("5.1", "5.2"), "step_20deg": ("5.3", "5.4"), "step_30deg": ("5.5", "5.6")}
    sine_figs = {"sine_10deg_16s": ("5.8", "5.9"), "sine_10deg_8s": ("5.10", "5.11"),
                 "sine_10deg_4s": ("5.12", "5.13"), "random_uniform_0.5deg": ("5.14", "5.15"),
                 "random_normal_0.25deg": ("5.16", "5.17")}
    for name in names:
        case, res = all_cases[name], results[name]
        if name in step_figs:
            fe, fc = step_figs[name]
            rep.figures[fe] = save_figure(P.error_figure({"with rejection": res[True]}, f"Fig. {fe}: errors, {case.title}"),
                                          fig_dir / f"fig_{fe.replace('.', '_')}_{name}_errors.png")
            rep.figures[fc] = save_figure(P.control_figure(res[True], f"Fig. {fc}: control signals, {case.title}"),
                                          fig_dir / f"fig_{fc.replace('.', '_')}_{name}_control.png")
        elif name in sine_figs:
            fp, fo = sine_figs[name]
            both = {"without rejection": res[False], "with rejection": res[True]}
            rep.figures[fp] = save_figure(P.error_figure(both, f"Fig. {fp}: errors, {case.title}"),
                                          fig_dir / f"fig_{fp.replace('.', '_')}_{name}_errors.png")
            rep.figures[fo] = save_figure(P.orientation_figure(res[False], res[True],
                                                               f"Fig. {fo}: orientation errors, {case.title}"),
                                          fig_dir / f"fig_{fo.replace('.', '_')}_{name}_orientation.png")
    steps = [n for n in ("step_10deg", "step_20deg", "step_30deg") if n in names]
    if steps:
        rep.figures["5.7"] = save_figure(P.xy_figure({n.replace("step_", "").replace("deg", "°"): results[n][True]
                                                      for n in steps}, "Fig. 5.7: X–Y position error for step disturbances"),
                                         fig_dir / "fig_5_7_xy_steps.png")


def _probe_limit(robot: Robot, fig_dir: Path, rep: Reproduction, bar) -> None:
    """Steps on both sides of the report's 60°, then bisection for our own limit."""
    runs = {}
    for amp in (REPORT_STABILITY_LIMIT_DEG - 10, REPORT_STABILITY_LIMIT_DEG + 10):
        rep.step_probe[amp], runs[f"{amp:g}° step"] = _probe_step(robot, amp)
        bar.update(1)
    lo, hi = 30.0, REPORT_STABILITY_LIMIT_DEG - 10
    if rep.step_probe[hi] == "converged":
        lo, hi = hi, REPORT_STABILITY_LIMIT_DEG + 10
    if _probe_step(robot, lo)[0] == "converged" and _probe_step(robot, hi)[0] == "diverged":
        while hi - lo > 1.0:  # bisection to 1°
            mid = 0.5 * (lo + hi)
            outcome, r = _probe_step(robot, mid)
            if outcome == "converged":
                lo = mid
                runs[f"{mid:.1f}° step"] = r
            else:
                hi = mid
        rep.stability_limit_deg = (lo, hi)
    bar.update(2)
    rep.figures["limit"] = save_figure(P.step_limit_figure(runs, "Steps in platform rotation around the stability limit (K_c = I)"),
                                       fig_dir / "fig_stability_limit_steps.png")


# ------------------------------------------------------------------------------ markdown


def _fmt(v: float) -> str:
    if isinstance(v, float) and math.isinf(v):
        return "not settled"
    return f"{v:.4g}"


def _mean_attenuation(rows, case: str) -> float:
    vals = [r["value"] for r in rows if r["case"] == case and r["quantity"] == "a_mse" and r["axis"] in ("X", "Y", "phi")]
    return float(np.mean(vals)) if vals else math.nan


def _interval_cells(rep: Reproduction) -> dict:
    """Row key → its interval's two table cells (empty without intervals)."""
    from inertial_dr.studies.cirsse130.uncertainty import interval_cells

    return {_key(r): interval_cells(r) for r in rep.intervals.get("rows", ())}


def render_markdown(rep: Reproduction) -> str:
    ref = reference_rows()
    ref_by_key = {_key(r): r for r in ref}
    ours_by_key = {_key(r): r for r in rep.rows}
    rel = lambda p: p.relative_to(rep.out_dir).as_posix()  # noqa: E731
    lines = [
        "# CIRSSE report #130, reproduced",
        "",
        "Generated by `inertial-dr reproduce`. Every number below marked *ours* comes from the",
        "nonlinear 9-DOF simulation of this run (Pinocchio forward dynamics, the report's multi-rate",
        "timing, the J‡ law over the diagonal-M PID servo with gravity compensation, K_c = I,",
        "σ_min = 0.1); *report* is CIRSSE #130 (1992). Our simulation is not the 1992 testbed: what",
        "must hold are the report's conclusions (Section 5.5) and the magnitude of the errors",
        "without rejection, which depend only on geometry and the disturbance.",
        "",
        "Platform rotation = the pan joint (joint 2, about the vertical). Nominal pose: platform at",
        "η0 = 0, arm θ = (4, −20, 160, 0, 40, 0)°. Random disturbances: random walks with one",
        f"increment every {X.RANDOM_SAMPLE_PERIOD_S} s (seed {X.RANDOM_SEED}).",
        "",
    ]
    if rep.plant == "testbed":
        lines += ["*Ours* is this run's plant, the testbed configuration (below): the same model with the testbed's",
                  "encoders, sensor, J‡ latency and overrun, messaging, PUMA friction, payload and servos, its free",
                  "parameters calibrated on Tables 5.1 and 5.4 only; the ideal plant's numbers stand beside it.", ""]
    lines += [
        "## The conclusions of Section 5.5, with our numbers",
        "",
    ]
    lines += _conclusions(rep, ref_by_key, ours_by_key)
    ideal_by_key = {_key(r): r for r in rep.ideal_rows}
    testbed = rep.plant == "testbed"
    lines += ["", "## Tables: the report beside ours", ""]
    if testbed:
        lines += ["*testbed* is this run's plant (metrics.csv); *ideal* the rigid-body plant with exact sensing "
                  "(`inertial-dr reproduce --plant ideal`). Rows of Tables 5.1, 5.4 and the 16 s column of 5.7 are "
                  "the calibration's training set.", ""]
    intervals = _interval_cells(rep)
    if intervals:
        from inertial_dr.studies.cirsse130.uncertainty import HEADLINE

        lines += [f"*90 % interval*: the testbed's, covariance and terms \"{HEADLINE}\" (section \"Prediction intervals of the held-out "
                  "rows\"); *inside*: whether the report's value lies in it. Training and Z rows have none.", ""]
    tables = sorted({r["table"] for r in rep.rows}, key=lambda s: [int(x) for x in s.split(".")])
    for table in tables:
        head = "| case | axis | quantity | condition | report | testbed | ideal | unit |" if testbed and \
            table != "2.2" else "| case | axis | quantity | condition | report | ours | unit |"
        head += " 90 % interval | inside |" if intervals and table != "2.2" else ""
        lines += [f"### Table {table}", "", head, "|---" * (head.count("|") - 1) + "|"]
        for r in (r for r in rep.rows if r["table"] == table):
            paper = ref_by_key.get(_key(r))
            cells = f"{_fmt(paper['value']) if paper else '—'} | {_fmt(r['value'])}"
            if testbed and table != "2.2":
                ideal = ideal_by_key.get(_key(r))
                cells += f" | {_fmt(ideal['value']) if ideal else '—'}"
            tail = f" {intervals.get(_key(r), '— | —')} |" if intervals and table != "2.2" else ""
            lines.append(f"| {r['case']} | {r['axis']} | {r['quantity']} | {r['condition']} | {cells} | {r['unit']} |{tail}")
        lines.append("")
        if table == "2.2":
            lines += table_2_2_ratios(ref_by_key, ours_by_key)
    if testbed:
        lines += _testbed_sections(rep, ref)
    if rep.intervals:
        from inertial_dr.studies.cirsse130.uncertainty import report_section

        lines += report_section(rep.intervals)
    lines += ["## Figures", ""]
    for name, path in rep.figures.items():
        lines += [f"![Figure {name}]({rel(path)})", ""]
    for section in rep.extra_sections:
        lines += [section, ""]
    lines += _testbed_notes(rep) if testbed else [
        "## Notes on the differences",
        "",
        "* Z errors: the pan axis of our model is exactly vertical, so a pure platform rotation moves",
        "  the end-effector only in X and Y; what Z error we show comes from the dynamic coupling of",
        "  the accelerating platform into the arm. The testbed's Z errors (≈ 0.5 cm without rejection)",
        "  suggest a slightly tilted axis or cart compliance, so Z attenuations are not comparable.",
        "* With rejection our errors are smaller than the testbed's: the simulation has no encoder",
        "  quantisation, friction or velocity noise, which the report names as its limiting factor",
        "  (Section 6.2, item 3).",
        "* The random cases depend on our reading of the disturbance (see above); only their",
        "  without-rejection magnitudes are meant to compare.",
        "",
    ]
    if rep.provenance:
        plant = ("testbed (the calibrated configuration above; ideal columns from the rigid-body plant)" if testbed
                 else "ideal (rigid bodies, exact end-point sensor)")
        lines += ["## How this report was made", "",
                  f"Plant: {plant}. The step-limit probes and the stability analysis use the ideal plant. Random disturbances seeded with "
                  f"{X.RANDOM_SEED}. Table 2.2's times depend on this machine and on "
                  f"whether the compiled kernels were used (below).", "",
                  f"* **Scheme**: {rep.integrator} (docs/integration.md).",
                  integration_line(rep.integration_errors), "", provenance_markdown(rep.provenance), ""]
    return "\n".join(lines)


#: Section 5.3.3 holds when every random case's mean A_MSE is this many dB above the least attenuated sine's.
MUCH_WORSE_DB = 10.0
SINE_CASES = ("sine_10deg_16s", "sine_10deg_8s", "sine_10deg_4s")
RANDOM_CASES = RR.RANDOM_CASES


def section_5_3_3(rows: list[dict]) -> tuple[float, float, bool]:
    """Section 5.3.3 on ``rows``: (least attenuated sine's mean A_MSE, best attenuated random case's, holds).

    Parameters
    ----------
    rows : list of dict
        Metrics rows of every sine and random case.

    Returns
    -------
    (float, float, bool)
        dB, dB, and whether the random cases are ``MUCH_WORSE_DB`` or more above every sine.
    """
    worst_sine = max(_mean_attenuation(rows, c) for c in SINE_CASES)
    best_random = min(_mean_attenuation(rows, c) for c in RANDOM_CASES)
    return worst_sine, best_random, bool(best_random - worst_sine >= MUCH_WORSE_DB)


def _conclusions_hold(rows: list[dict]) -> str:
    """Whether Conclusions 1 (X overshoot grows with the step) and 2 (attenuation falls with frequency) hold."""
    ours = {_key(r): r["value"] for r in rows}
    over = [ours[(t, c, "X", "max_overshoot", "with_rejection")] for t, c in
            (("5.1", "step_10deg"), ("5.2", "step_20deg"), ("5.3", "step_30deg"))]
    att = [_mean_attenuation(rows, c) for c in SINE_CASES]
    one, two = over[0] < over[1] < over[2], att[0] < att[1] < att[2]
    return "hold" if one and two else f"1 {'holds' if one else 'fails'}, 2 {'holds' if two else 'fails'}"


def _testbed_notes(rep: Reproduction) -> list[str]:
    lines = ["## Notes on the differences", ""]
    names = {r["case"] for r in rep.rows}
    if set(SINE_CASES + RANDOM_CASES) <= names:
        ref = reference_rows()
        out = []
        for label, rows in (("report", ref), ("testbed", rep.rows), ("ideal", rep.ideal_rows)):
            sine, rand, holds = section_5_3_3(rows)
            out.append(f"{label}: least attenuated sine {sine:.1f} dB, best attenuated random case {rand:.1f} dB "
                       f"({'holds' if holds else 'does not hold'})")
        lines += [f"* **Section 5.3.3** (random disturbances rejected much worse than sines: every random case's mean "
                  f"A_MSE over X, Y, φe at least {MUCH_WORSE_DB:g} dB above every sine's): " + "; ".join(out) + ".", ""]
    ref_by_key = {_key(r): r["value"] for r in reference_rows()}
    ours = {_key(r): r["value"] for r in rep.rows}
    ratios = [ours.get(k, math.nan) / ref_by_key[k] for k in
              (("5.2", "step_20deg", "X", "max_overshoot", "with_rejection"),
               ("5.3", "step_30deg", "X", "max_overshoot", "with_rejection"))]
    lines += [
        "* **The random cases are the remaining misfit.** Read as random walks (an increment every "
        f"{X.RANDOM_SAMPLE_PERIOD_S} s), the without-rejection magnitudes are of the report's order, but a walk's",
        "  power sits at low frequencies, which the loop rejects as it rejects the slow sines: for a loop that",
        "  follows with time constant τ, a walk over T seconds leaves an MSE ratio of about 2τ/T, ≈ −35 dB for",
        "  the τ ≈ 0.1 s the sine rows imply. The report's −7 to −13 dB need most of the disturbance's power",
        "  above ≈ 1 Hz with platform swings of ±4°, which no reading of Unif(−0.5°, +0.5°) samples gives",
        "  (section \"The random disturbance, read both ways\"). One realisation of a 100-step walk also varies several-fold with the seed (the two cases'",
        "  without-rejection MSEs differ 10× here, the report's by 2 %). What would settle it: the platform's",
        "  recorded trajectory (Figures 5.14–5.17 digitised) or the generator's sample period and whether its",
        "  samples were positions or increments.",
        f"* **Large steps.** The X overshoot of the 20° and 30° steps is {ratios[0]:.2f}× and {ratios[1]:.2f}× the",
        "  report's, and their settling times are longer (Tables 5.2–5.3): the spiral of Figure 5.7 grows with",
        "  the J‡ error at the nominal platform, which our geometry reproduces, so the misfit points to the",
        "  servo's large-signal behaviour; the motor currents or the joint trajectories of those runs would",
        "  settle it." + _large_signal_note(rep),
        "* **Z rows** stay out of every count: the report's Z errors without rejection (0.51, 0.019, 0.46 cm for",
        "  the 16, 8, 4 s sines) fit no single tilt of the pan axis, and our axis is vertical.",
        "",
    ]
    return lines


def _large_signal_note(rep: Reproduction) -> str:
    """The 30° step's X overshoot over the report's under each large-signal configuration."""
    key = ("5.3", "step_30deg", "X", "max_overshoot", "with_rejection")
    report = {_key(r): r["value"] for r in reference_rows()}[key]
    ratios = [v / report for rows in rep.large_signal.values() for r in rows if _key(r) == key for v in [r["value"]]]
    if not ratios:
        return ""
    verdict = "one of them brings it within ±30 %" if any(abs(r - 1) <= 0.3 for r in ratios) else "neither closes the gap"
    return (f" Switching torque saturation off or stiction on (\"Large-signal effects on the held-out steps\") gives the 30° step an X overshoot of "
            f"{min(ratios):.2f}–{max(ratios):.2f}× the report's: {verdict}.")


def _chapter5(rows: list[dict]) -> list[dict]:
    return [r for r in rows if r["table"].startswith("5.")]


def _testbed_sections(rep: Reproduction, ref: list[dict]) -> list[str]:
    """The testbed's configuration, the held-out statistics, the ablation and the metric readings."""
    from inertial_dr.studies.cirsse130 import heldout as H
    from inertial_dr.studies.cirsse130 import testbed as T

    complete = {_key(r) for r in _chapter5(ref)} <= {_key(r) for r in rep.rows}
    stored = T.stored_calibration()
    lines = ["## The testbed configuration", "",
             "Each effect is a part of the loop (docs/reproduction.md, its testbed section); calibrated values from "
             f"`{T.CALIBRATION_FILE}` ({'seed ' + str(stored.get('seed')) + ', loss ' + format(stored.get('loss', math.nan), '.4g') if stored else 'none stored: defaults'}).",
             "", "| parameter | value | range | unit | calibrated | source |", "|---|---|---|---|---|---|"]
    for name, p in T.PARAMETERS.items():
        lines.append(f"| {name} | {rep.config[name]:.4g} | [{p.low:g}, {p.high:g}] | {p.unit} | "
                     f"{'yes' if p.calibrated else 'no'} | {p.source} |")
    lines += ["", f"Effects on: {', '.join(rep.config.effects)}.", ""]
    if not complete:
        return lines + ["(Held-out statistics and the ablation need every Chapter 5 case.)", ""]
    lines += ["## Held-out statistics", "",
              "Rows joined to the report's; Z rows left out (module `heldout`). Training: Tables 5.1, 5.4 and the "
              "16 s column of 5.7; every other row is held out. Within 2× for A_MSE: the ratio of the dB values.", "",
              "### Testbed", ""] + H.scores_markdown(H.scores(rep.rows, ref))
    lines += ["", "### Ideal plant", ""] + H.scores_markdown(H.scores(rep.ideal_rows, ref))
    lines += ["", "### Targets (held-out, non-Z rows)", "", "| target | testbed | ideal | met by the testbed |",
              "|---|---|---|---|"]
    tb, ideal = H.scores(rep.rows, ref), H.scores(rep.ideal_rows, ref)
    for label, group, stat, goal in (("≥ 70 % of Chapter 5 rows within ±30 %", "all Chapter 5 rows", "within_30", 0.70),
                                     ("≥ 85 % of with-rejection rows within 2×", "with rejection", "within_2x", 0.85),
                                     ("≥ 70 % of A_MSE rows within ±30 %", "A_MSE", "within_30", 0.70)):
        a, b = tb[group, "held-out"].share(stat), ideal[group, "held-out"].share(stat)
        lines.append(f"| {label} | {100 * a:.0f} % | {100 * b:.0f} % | {'yes' if a >= goal else 'no'} |")
    worst_sine, best_random, holds = section_5_3_3(rep.rows)
    lines.append(f"| Section 5.3.3: random rejected ≥ {MUCH_WORSE_DB:g} dB worse than every sine | "
                 f"{best_random - worst_sine:+.1f} dB | {section_5_3_3(rep.ideal_rows)[1] - section_5_3_3(rep.ideal_rows)[0]:+.1f} dB | "
                 f"{'yes' if holds else 'no'} |")
    c1, c2 = _conclusions_hold(rep.rows), _conclusions_hold(rep.ideal_rows)
    lines.append(f"| Conclusions 1–2 of Section 5.5 (3 is the geometry's, above) | {c1} | {c2} | "
                 f"{'yes' if c1 == 'hold' else 'no'} |")
    if rep.ablation:
        lines += ["", "## Ablation: each effect alone switched off", "",
                  "Held-out rows only: the share within ±30 % (all rows, A_MSE) and within 2× (with rejection).", "",
                  "| configuration | all rows ±30 % | with rejection 2× | A_MSE ±30 % | mean A_MSE 16/8/4 s (dB) | "
                  "mean A_MSE random (dB) |", "|---|---|---|---|---|---|"]
        for label, rows in [("testbed (all effects)", rep.rows)] + [(f"without {e}", r) for e, r in rep.ablation.items()] \
                + [("ideal plant", rep.ideal_rows)]:
            sc = H.scores(rows, ref)
            sines = " / ".join(f"{_mean_attenuation(rows, c):.1f}" for c in ("sine_10deg_16s", "sine_10deg_8s", "sine_10deg_4s"))
            rand = " / ".join(f"{_mean_attenuation(rows, c):.1f}" for c in ("random_uniform_0.5deg", "random_normal_0.25deg"))
            lines.append(f"| {label} | {100 * sc['all Chapter 5 rows', 'held-out'].share('within_30'):.0f} % | "
                         f"{100 * sc['with rejection', 'held-out'].share('within_2x'):.0f} % | "
                         f"{100 * sc['A_MSE', 'held-out'].share('within_30'):.0f} % | {sines} | {rand} |")
    if rep.large_signal:
        lines += ["", "### Large-signal effects on the held-out steps", "",
                  "Torque saturation (on in the testbed, at the peak torques the ideal plant clips at too) switched off, "
                  "and stiction switched on with breakaway S = k·C; no published PUMA breakaway torque was found, so k is "
                  "a sensitivity, not data (docs/reproduction.md). Rerun: "
                  "`python -m inertial_dr.studies.cirsse130.large_signal` (the 10° step too).", ""]
        steps = {"testbed": [r for r in rep.rows if r["case"] in LS.HELD_OUT_STEPS]} | rep.large_signal
        lines += LS.markdown(steps, ref)
    if rep.random_readings:
        worst_sine = section_5_3_3(rep.rows)[0]
        lines += ["", "## The random disturbance, read both ways", "",
                  "Section 5.3 gives the samples' distribution only: not whether a sample is the platform position or an "
                  "increment of it, nor how often one is drawn (module `random_readings`). Each reading on the testbed, "
                  "seed as above; the reproduction keeps its own, chosen before any comparison, and no held-out row "
                  f"chooses among them. Section 5.3.3 holds for a reading when both cases' mean A_MSE is at least "
                  f"{MUCH_WORSE_DB:g} dB above the least attenuated sine's ({worst_sine:.1f} dB on the testbed).", ""]
        lines += RR.markdown(rep.random_readings, ref, worst_sine, MUCH_WORSE_DB)
    lines += ["", "## Metric readings", "",
              "Where the report is silent the chosen reading is: maximum overshoot = the peak |e| after the onset; "
              "the MSE averages the whole run, start-up transient included. The other reading: overshoot = the "
              "swing past zero opposite the peak; the MSE from t = 2 s. The testbed under the other reading:", ""]
    lines += H.scores_markdown(H.scores(rep.other_reading_rows, ref))
    other = {_key(r): r["value"] for r in rep.other_reading_rows}
    lines += ["", "| table | case | axis | quantity | condition | report | chosen | other |", "|---|---|---|---|---|---|---|---|"]
    ref_by_key = {_key(r): r for r in ref}
    for r in rep.rows:
        if r["quantity"] in ("max_overshoot", "mse", "a_mse") and _key(r) in other and r["axis"] != "Z":
            paper = ref_by_key.get(_key(r))
            lines.append(f"| {r['table']} | {r['case']} | {r['axis']} | {r['quantity']} | {r['condition']} | "
                         f"{_fmt(paper['value']) if paper else '—'} | {_fmt(r['value'])} | {_fmt(other[_key(r)])} |")
    return lines + [""]


def _conclusions(rep: Reproduction, ref, ours) -> list[str]:
    out = []

    def val(src, table, case, axis, quantity, condition):
        r = src.get((table, case, axis, quantity, condition))
        return r["value"] if r else math.nan

    steps = [("5.1", "step_10deg", 10), ("5.2", "step_20deg", 20), ("5.3", "step_30deg", 30)]
    if all((t, c, "X", "max_overshoot", "with_rejection") in ours for t, c, _ in steps):
        ov = [val(ours, t, c, "X", "max_overshoot", "with_rejection") for t, c, _ in steps]
        ovr = [val(ref, t, c, "X", "max_overshoot", "with_rejection") for t, c, _ in steps]
        st = [max(val(ours, t, c, a, "settling_time_4pct", "with_rejection") for a in ("X", "Y", "phi"))
              for t, c, _ in steps]
        holds = ov[0] < ov[1] < ov[2]
        out += [
            "1. **Relative stability falls as the step amplitude grows.** Maximum X overshoot for 10°, 20°, 30°"
            f" steps: ours {ov[0]:.2f} / {ov[1]:.2f} / {ov[2]:.2f} cm (report {ovr[0]:.2f} / {ovr[1]:.2f} / {ovr[2]:.2f} cm);"
            f" slowest 4 % settling time (X, Y, φe) ours {st[0]:.2f} / {st[1]:.2f} / {st[2]:.2f} s. "
            f"{'Holds.' if holds else 'Does not hold in our run.'}",
        ]
    sines = [("sine_10deg_16s", 16), ("sine_10deg_8s", 8), ("sine_10deg_4s", 4)]
    if all((("5.7", c, "X", "a_mse", "ratio") in ours) for c, _ in sines):
        ao = [_mean_attenuation(rep.rows, c) for c, _ in sines]
        ar = [np.mean([val(ref, "5.7", c, a, "a_mse", "ratio") for a in ("X", "Y", "phi")]) for c, _ in sines]
        holds = ao[0] < ao[1] < ao[2]
        out += [
            "2. **Attenuation falls as the disturbance frequency rises (a high-pass filter).** Mean A_MSE over"
            f" X, Y, φe for 16, 8, 4 s periods: ours {ao[0]:.1f} / {ao[1]:.1f} / {ao[2]:.1f} dB"
            f" (report {ar[0]:.1f} / {ar[1]:.1f} / {ar[2]:.1f} dB). {'Holds.' if holds else 'Does not hold in our run.'}",
        ]
    if rep.half_widths_deg:
        parts = [f"{k.replace('_', ' ')} {rep.half_widths_deg[k]:.1f}° (report ≈ {REPORT_HALF_WIDTH_DEG[k]:.0f}°)"
                 for k in SINGULARITIES if k in rep.half_widths_deg]
        out += [
            "3. **Control in certain directions becomes weak near singularities.** With σ_min = 0.1, the"
            " distance from the singular point at which a block of J‡ is truncated (σ < σ_min) and the"
            f" control in the forbidden directions shuts off: {'; '.join(parts)}.",
        ]
    if rep.step_probe:
        probe = ", ".join(f"{a:g}° step {o}" for a, o in rep.step_probe.items())
        limit = (f" Bisection on the step amplitude puts our limit between {rep.stability_limit_deg[0]:.1f}°"
                 f" and {rep.stability_limit_deg[1]:.1f}°." if rep.stability_limit_deg else "")
        out += [
            f"4. **The stability limit for platform rotation with K_c = I** (report: {REPORT_STABILITY_LIMIT_DEG:.0f}°,"
            f" from the perfect-servo analysis of Section 3.3). Probed by steps on both sides: {probe}"
            f" (converged: no divergence and a position error below {PROBE_TOLERANCE_M * 1000:g} mm over the"
            f" last 2 s of the {PROBE_DURATION_S:g} s run).{limit}"
            " The 60° bound assumes the servo reaches each setpoint within one J‡ period (Eq. 3.7); our"
            " servo is far slower than 5.1 ms, and its integral action and velocity filter add phase lag"
            " to the loop the rotated K_c closes, so the loop loses stability earlier: the linearised"
            " full loop (see Stability) loses it near 50° of pan, and a sudden step, whose large"
            " transient swings the arm far from the linearisation point, diverges sooner still.",
        ]
    return out

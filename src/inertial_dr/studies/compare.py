"""``inertial-dr compare``: every kinematic law (and the servo and sensor variants on the default
law) on the same cases, in one table (the report's future-research items 1–4).

Rows ``law,servo,sensor,case,metric,axis,value,unit,status,message`` (``compare.csv``, its
provenance in ``compare.csv.json``), and ``COMPARE.md`` with the tables and the answers they
give. A measured row has status ``ok``; a law that refuses the arm (J‡ without a spherical
wrist) gets one row per case, metric ``run``, status ``refused``, no value and the reason as its
message, and one line on screen. Metrics:

* ``a_mse_db`` — the report's A_MSE, 20·log10(MSE with / MSE without) (Eq. 5.2, as the report
  computes it); ``a_mse_db_10log`` the conventional 10·log10 of the same ratio;
* ``efficiency_pct`` — 100·(1 − RMS with / RMS without);
* ``peak_dtheta`` — the largest |Δθ_d| of any joint over the run or sweep, rad;
* ``dtheta_jump`` — singular sweeps: the largest change of Δθ_d (∞-norm) between consecutive
  law periods, rad;
* ``limit_violations`` — logged samples with an arm joint past its position limit;
* ``us_per_call`` — median wall time of one law call, µs, measured in this run on the run's own
  logged states (a benchmark figure of this machine: timings are noisy);
* ``converged`` — 1 if the run ended without diverging and, for a step disturbance, the tool
  held its pose over the last second within ``HOLD_POSITION_M`` and ``HOLD_ANGLE_RAD``; else 0.

The velocity estimators are also measured on their own (``noise_and_lag``: noise RMS and lag at
5 Hz on quantised encoder readings), as rows with case ``encoder_5hz``.

The closed-loop runs go in lockstep batches of the runs that share a
[`batch_key`][inertial_dr.sim.batch.batch_key], whatever their law
([`simulate_many`][inertial_dr.sim.batch.simulate_many]), each member bit for bit its own run (``exact``: the
unstable runs, such as the large steps, would grow a batch's rounding into their rows).
"""

from __future__ import annotations

import csv
import io
import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from inertial_dr.bases.disturbances import Step
from inertial_dr.control.laws import LAWS, default_law, law_by_name
from inertial_dr.control.velocity import BackwardDifference, KalmanVelocity, Tachometer, noise_and_lag
from inertial_dr.core.checks import check_distinct
from inertial_dr.core.errors import ConfigurationError, InertialDRError, SimulationDivergedError
from inertial_dr.core.csv_files import write_csv_text
from inertial_dr.core.files import atomic_write_text
from inertial_dr.core.provenance import provenance
from inertial_dr.metrics import a_mse_db, mse
from inertial_dr.robots import Robot
from inertial_dr.sim import Scenario, SimResult
from inertial_dr.sim.batch import BATCH_SIZE, simulate_many
from inertial_dr.sim.loop import robot_for
from inertial_dr.sim.sensor import SensorModel
from inertial_dr.studies.cirsse130.cases import OPEN_LOOP_ERROR
from inertial_dr.studies.cirsse130.chapter2 import norm_sweep
from inertial_dr.studies.compare_cases import (QUICK_DURATION_S, QUICK_SWEEP_POINTS, SWEEP_HALF_WIDTH_DEG,
                                               SWEEP_RATE_DEG_S, CompareCase, select_cases, start_angles)

COLUMNS = ("law", "servo", "sensor", "case", "metric", "axis", "value", "unit", "status", "message")
AXES = ("X", "Y", "Z", "phi")
#: "converged": the tool within this of its pose over the last second of a run.
HOLD_POSITION_M = 0.01
HOLD_ANGLE_RAD = math.radians(1.0)
#: Law calls timed per run for ``us_per_call`` (states taken evenly from the run's log).
TIMED_CALLS = 200
#: Laws compared by default: all, but feedforward, which needs the base rate from the loop and
#: without it is its feedback law (J‡) exactly.
DEFAULT_LAWS = tuple(n for n in LAWS if n != "feedforward")
#: Servo variants (run on the robot's default law).
SERVOS = {"report": None, "kalman": KalmanVelocity(), "tachometer": Tachometer()}
#: Sensor variants (run on the robot's default law).
SENSORS = {"standin": SensorModel(), "laser_tracker": SensorModel.laser_tracker(), "camera": SensorModel.camera(),
           "base_imu": SensorModel.base_imu_tactical()}


@dataclass(frozen=True)
class Variant:
    """One column set of the comparison: a law with a servo and a sensor variant."""

    law: str
    servo: str = "report"
    sensor: str = "standin"

    @property
    def label(self) -> str:
        return self.law + ("" if self.servo == "report" else f"+{self.servo}") + \
            ("" if self.sensor == "standin" else f"+{self.sensor}")


@dataclass
class Comparison:
    """The rows of a comparison and the variants it could not run (``skipped``: label → reason)."""

    rows: list[dict] = field(default_factory=list)
    skipped: dict[str, str] = field(default_factory=dict)
    robot: str = "cart_puma"
    quick: bool = False

    def value(self, law: str, case: str, metric: str, axis: str = "all", servo: str = "report",
              sensor: str = "standin") -> float | None:
        """One value (None if not run)."""
        for r in self.rows:
            if (r["law"], r["servo"], r["sensor"], r["case"], r["metric"], r["axis"]) == \
                    (law, servo, sensor, case, metric, axis):
                return r["value"]
        return None


def variants(laws, robot: Robot, with_variants: bool = True) -> list[Variant]:
    """Each law with the report's servo and sensor, then the servo and sensor variants on the
    robot's default law."""
    out = [Variant(name) for name in laws]
    if with_variants:
        base = default_law(robot).name
        out += [Variant(base, servo=s) for s in SERVOS if s != "report"]
        out += [Variant(base, sensor=s) for s in SENSORS if s != "standin"]
    return out


def _row(v: Variant, case: str, metric: str, axis: str, value: float, unit: str, status: str = "ok",
         message: str = "") -> dict:
    return dict(law=v.law, servo=v.servo, sensor=v.sensor, case=case, metric=metric, axis=axis,
                value=float(value), unit=unit, status=status, message=message)


def _scenario(case: CompareCase, v: Variant, robot: Robot, robot_name: str, quick: bool, rejection: bool) -> Scenario:
    duration = min(case.duration_s, QUICK_DURATION_S) if quick else case.duration_s
    return Scenario(duration_s=duration, disturbance=case.disturbance, robot=robot_name,
                    law=law_by_name(v.law) if rejection else None, theta0=start_angles(case, robot),
                    sensor=SENSORS[v.sensor], velocity_estimator=SERVOS[v.servo], name=f"{case.name}_{v.label}")


def _completed(outcome) -> tuple[SimResult, bool]:
    """A run's result and whether it completed (a diverged run gives its partial result; a
    refused one raises its error)."""
    if _refused(outcome):
        raise outcome
    if isinstance(outcome, SimulationDivergedError):
        return outcome.partial, False
    return outcome, True


def _time_law(law_name: str, robot: Robot, result: SimResult) -> float:
    """Median µs of one law call on states of ``result``'s log."""
    if len(result) == 0:
        return math.nan
    bound = law_by_name(law_name).bind(robot, result.q[0], result.T_0_E_desired)
    idx = np.unique(np.linspace(0, len(result) - 1, min(TIMED_CALLS, len(result))).astype(int))
    times = np.empty(idx.size)
    for i, k in enumerate(idx):
        theta, T = result.q[k, robot.arm_q], result.T_0_E[k]
        t0 = time.perf_counter()
        bound.delta_theta(theta, T)
        times[i] = time.perf_counter() - t0
    return float(np.median(times) * 1e6)


def closed_loop_rows(case: CompareCase, v: Variant, robot: Robot, result: SimResult, completed: bool,
                     baseline: SimResult | None) -> list[dict]:
    """The metrics of one closed-loop case for one variant: its run's ``result`` (``completed``:
    it did not diverge) against ``baseline``, the run without rejection."""
    rows = []
    if completed and baseline is not None:
        ms_with, ms_without = mse(result.error), mse(baseline.error)
        rms_ratio = np.sqrt(ms_with / ms_without)
        for i, axis in enumerate(AXES):
            rows.append(_row(v, case.name, "a_mse_db", axis, a_mse_db(ms_with, ms_without)[i], "dB"))
            rows.append(_row(v, case.name, "a_mse_db_10log", axis, 10 * math.log10(ms_with[i] / ms_without[i]), "dB"))
            rows.append(_row(v, case.name, "efficiency_pct", axis, 100 * (1 - rms_ratio[i]), "%"))
    dth = result.delta_theta_d
    rows.append(_row(v, case.name, "peak_dtheta", "all", np.abs(dth).max() if dth.size else 0.0, "rad"))
    arm = result.q[:, robot.arm_q]
    lo, hi = robot.lower_limits[robot.arm_q], robot.upper_limits[robot.arm_q]
    rows.append(_row(v, case.name, "limit_violations", "all", int(np.any((arm < lo) | (arm > hi), axis=1).sum()),
                     "samples"))
    rows.append(_row(v, case.name, "us_per_call", "all", _time_law(v.law, robot, result), "us"))
    settles = isinstance(case.disturbance, Step)  # a sine or random disturbance never lets the error settle
    rows.append(_row(v, case.name, "converged", "all", float(completed and (not settles or _held(result))), "bool"))
    return rows


def _held(result: SimResult) -> bool:
    last = result.t >= result.t[-1] - 1.0
    e = result.error[last]
    return bool(np.abs(e[:, :3]).max() < HOLD_POSITION_M and np.abs(e[:, 3]).max() < HOLD_ANGLE_RAD)


def sweep_error_pose() -> np.ndarray:
    """The measured pose whose inertial error from the identity (Eq. 3.37–3.40) is exactly the
    sweeps' fixed error ``OPEN_LOOP_ERROR``: p = −e_p, and R = exp(w)ᵀ with w solved so that
    [ΔR₃₂, ΔR₁₃, ΔR₂₁] of ΔR = Rᵀ = exp(w) is e_R (fixed-point iterations; the map is I + O(|w|²))."""
    e_R = OPEN_LOOP_ERROR[3:]
    w = e_R.copy()
    for _ in range(50):
        R = pin.exp3(w)
        w = w + (e_R - np.array([R[2, 1], R[0, 2], R[1, 0]]))
    T = np.eye(4)
    T[:3, 3] = -OPEN_LOOP_ERROR[:3]
    T[:3, :3] = pin.exp3(w).T
    return T


def sweep_rows(case: CompareCase, v: Variant, robot: Robot, quick: bool, law_period_s: float) -> list[dict]:
    """Open-loop Δθ_d of one law as the singular joint sweeps through ``case.singularity``."""
    step_deg = SWEEP_RATE_DEG_S * law_period_s
    n = QUICK_SWEEP_POINTS if quick else int(round(2 * SWEEP_HALF_WIDTH_DEG / step_deg)) + 1
    norms = norm_sweep(robot, case.singularity, half_width_deg=SWEEP_HALF_WIDTH_DEG, n=n)
    theta = robot.nominal_q[robot.arm_q].copy()
    j = norms.joint - 4
    bound = law_by_name(v.law).bind(robot, robot.configuration(arm=theta), np.eye(4))
    T_meas = sweep_error_pose()
    dtheta = np.empty((n, robot.n_arm))
    times = np.empty(n)
    for i, a in enumerate(np.radians(norms.angle_deg)):
        theta[j] = a
        t0 = time.perf_counter()
        dtheta[i] = bound.delta_theta(theta, T_meas)
        times[i] = time.perf_counter() - t0
    jump = np.abs(np.diff(dtheta, axis=0)).max()
    return [_row(v, case.name, "peak_dtheta", "all", np.abs(dtheta).max(), "rad"),
            _row(v, case.name, "dtheta_jump", "all", jump, "rad"),
            _row(v, case.name, "us_per_call", "all", np.median(times) * 1e6, "us")]


#: The direct sensor's latencies swept (s), and the cases they are swept on.
LATENCIES_S = (0.0, 0.005, 0.01, 0.02, 0.03, 0.04, 0.05)
LATENCY_CASES = ("sine_10deg_16s", "sine_10deg_4s")


def latency_rows(robot: Robot, robot_name: str, quick: bool, batch_size: int = BATCH_SIZE) -> list[dict]:
    """A_MSE against the latency of a direct (base-blind, noise-free) end-point sensor, on the
    16 s and 4 s sines, with the robot's default law; the stand-in (forward kinematics, no delay)
    is the reference row. Sensor labels ``direct_<ms>ms``. The runs go in batches of up to
    ``batch_size`` ([`simulate_many`][inertial_dr.sim.batch.simulate_many])."""
    law = default_law(robot).name
    base = Variant(law)
    cases = select_cases(list(LATENCY_CASES))
    runs = []  # per case: its run without rejection, then one per latency
    for case in cases:
        runs.append(_scenario(case, base, robot, robot_name, quick, False))
        with_law = _scenario(case, base, robot, robot_name, quick, True)
        runs += [with_law.with_(sensor=SensorModel(source="direct", delay_s=delay)) for delay in LATENCIES_S]
    outcomes = dict(simulate_many(runs, robot, batch_size=batch_size, exact=True))
    rows, per_case = [], 1 + len(LATENCIES_S)
    for c, case in enumerate(cases):
        baseline = _completed(outcomes[c * per_case])[0]
        for k, delay in enumerate(LATENCIES_S, 1):
            result, completed = _completed(outcomes[c * per_case + k])
            if not completed:
                continue
            v = Variant(law, sensor=f"direct_{delay * 1e3:g}ms")
            att = a_mse_db(mse(result.error), mse(baseline.error))
            rows += [_row(v, case.name, "a_mse_db", axis, att[i], "dB") for i, axis in enumerate(AXES)]
    return rows


def estimator_rows() -> list[dict]:
    """Noise RMS and 5 Hz lag of each servo velocity estimator on quantised encoders."""
    rows = []
    for name, est in (("report", BackwardDifference()), ("kalman", KalmanVelocity()),
                      ("kalman_cv", KalmanVelocity(model="constant_velocity")), ("tachometer", Tachometer())):
        r = noise_and_lag(est)
        v = Variant("none", servo=name, sensor="-")
        rows += [_row(v, "encoder_5hz", "velocity_noise_rms", "all", r.noise_rms, "rad/s"),
                 _row(v, "encoder_5hz", "phase_lag_5hz", "all", r.lag_deg, "deg"),
                 _row(v, "encoder_5hz", "gain_5hz", "all", r.gain, "ratio")]
    return rows


def compare(robot: str = "cart_puma", laws=None, cases=None, *, quick: bool = False, with_variants: bool = True,
            progress: Callable[[str], None] | None = None, batch_size: int = BATCH_SIZE) -> Comparison:
    """Run the comparison.

    Parameters
    ----------
    robot : str
        What [`load_robot`][inertial_dr.robots.loading.load_robot] loads (the sweeps need the cart + PUMA).
    laws : sequence of str, optional
        Law names (default ``DEFAULT_LAWS``).
    cases : sequence of str, optional
        Case names of [`compare_cases`][inertial_dr.studies.compare_cases.compare_cases] (default all).
    quick : bool
        Short runs and coarse sweeps.
    with_variants : bool
        Also run the servo and sensor variants on the default law.
    progress : callable, optional
        Called with a line of text as each case finishes.
    batch_size : int
        The most closed-loop runs in one lockstep batch (runs that share a
        [`batch_key`][inertial_dr.sim.batch.batch_key], whatever their law;
        [`simulate_many`][inertial_dr.sim.batch.simulate_many]); 1 runs each on its own.

    Returns
    -------
    Comparison

    Raises
    ------
    ConfigurationError
        An unknown law or case, or a law given twice.
    """
    laws = check_distinct(DEFAULT_LAWS if laws is None else laws, "laws", "law")
    unknown = [n for n in laws if n not in LAWS]
    if unknown:
        raise ConfigurationError(f"unknown law(s) {unknown}; laws: {', '.join(LAWS)}")
    selected = select_cases(cases)
    rob = robot_for(Scenario(duration_s=1.0, robot=robot))
    out = Comparison(robot=robot, quick=quick)
    law_period = Scenario(duration_s=1.0).schedule.law_period_s
    say = progress or (lambda _line: None)
    # the tables' order: per case, per variant, a slot (its rows, or why it was refused) or a skip
    slots, measured, runs, baselines = [], {}, [], {}
    for case in selected:
        for v in variants(laws, rob, with_variants):
            if case.kind != "sweep":
                key = (case.name, v.servo)
                if case.baseline and key not in baselines:
                    baselines[key] = len(runs)
                    runs.append(_scenario(case, v, rob, robot, quick, False))
                slots.append(_Slot(case, v, len(runs), baselines.get(key)))
                runs.append(_scenario(case, v, rob, robot, quick, True))
            elif v.servo != "report" or v.sensor != "standin":
                continue  # open loop: no servo, no sensor
            elif rob.name != "cart_puma":
                slots.append((f"sweeps on {rob.name}", "the singular sweeps use the PUMA's closed forms"))
            else:
                slots.append(_Slot(case, v))
                try:
                    measured[len(slots) - 1] = sweep_rows(case, v, rob, quick, law_period)
                except InertialDRError as exc:
                    measured[len(slots) - 1] = exc
        if case.kind == "sweep":
            say(f"{case.name} done")
    measured.update(_closed_loop(slots, runs, rob, batch_size, say))
    for k, slot in enumerate(slots):
        if isinstance(slot, tuple):
            out.skipped.setdefault(*slot)
        elif isinstance(measured[k], InertialDRError):  # e.g. J‡ on an arm without a spherical wrist
            reason = str(measured[k]).split("\n")[0]
            out.skipped[f"{slot.v.label} on {slot.case.name}"] = reason
            out.rows.append(_row(slot.v, slot.case.name, "run", "all", math.nan, "", status="refused", message=reason))
        else:
            out.rows += measured[k]
    if with_variants:
        out.rows += latency_rows(rob, robot, quick, batch_size)
        say("latency sweep done")
    out.rows += estimator_rows()
    return out


@dataclass(frozen=True, eq=False)
class _Slot:
    """A variant on a case in the tables; for a closed-loop case, its run and its run without
    rejection (indices into the comparison's runs)."""

    case: CompareCase
    v: Variant
    run: int | None = None
    baseline: int | None = None


def _closed_loop(slots: list, runs: list[Scenario], robot: Robot, batch_size: int, say) -> dict:
    """Each closed-loop slot's rows, or the error that refused its run (or its baseline), by slot
    index. The runs go batched, those without rejection first, so that each run's rows are taken
    as it ends and its log let go."""
    closed = {slot.run: k for k, slot in enumerate(slots) if isinstance(slot, _Slot) and slot.run is not None}
    baselines = dict(_outcomes(runs, sorted({slots[k].baseline for k in closed.values()} - {None}), robot, batch_size))
    left = Counter(slots[k].case.name for k in closed.values())
    measured = {}
    for i, outcome in _outcomes(runs, sorted(closed), robot, batch_size):
        k = closed[i]
        slot = slots[k]
        baseline = None if slot.baseline is None else baselines[slot.baseline]
        refused = [o for o in (baseline, outcome) if _refused(o)]
        measured[k] = refused[0] if refused else closed_loop_rows(
            slot.case, slot.v, robot, *_completed(outcome), None if baseline is None else _completed(baseline)[0])
        left[slot.case.name] -= 1
        if not left[slot.case.name]:
            say(f"{slot.case.name} done")
    return measured


def _outcomes(runs: list[Scenario], indices: list[int], robot: Robot, batch_size: int):
    """(index, outcome) of the runs at ``indices``, batched ([`simulate_many`][inertial_dr.sim.batch.simulate_many])."""
    for k, outcome in simulate_many([runs[i] for i in indices], robot, batch_size=batch_size, exact=True):
        yield indices[k], outcome


def _refused(outcome) -> bool:
    """The run was refused at its start (not a run that diverged)."""
    return isinstance(outcome, InertialDRError) and not isinstance(outcome, SimulationDivergedError)


# ------------------------------------------------------------------------------ output


def write_csv(comparison: Comparison, path) -> Path:
    """compare.csv (a refused run's value is empty) and its sidecar compare.csv.json."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in comparison.rows:
        w.writerow({**r, "value": "" if r["status"] != "ok" else repr(r["value"])})
    return write_csv_text(path, buf.getvalue(), provenance=provenance(), robot=comparison.robot,
                          quick=comparison.quick)


def refusals(comparison: Comparison) -> dict[str, tuple[str, list[str]]]:
    """Variant label → (the reason it was refused, the cases it was refused on)."""
    out: dict[str, tuple[str, list[str]]] = {}
    for r in comparison.rows:
        if r["status"] == "refused":
            label = Variant(r["law"], r["servo"], r["sensor"]).label
            out.setdefault(label, (r["message"], []))[1].append(r["case"])
    return out


def _fmt(x, digits: int = 3) -> str:
    if x is None:
        return "—"
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return f"{x:.{digits}g}" if abs(x) < 1e4 else f"{x:.3e}"


def _table(comparison: Comparison, labels, cases, metric: str, axis: str, title: str, digits: int = 3) -> str:
    lines = [f"### {title}", "", "| variant | " + " | ".join(cases) + " |", "|---" * (len(cases) + 1) + "|"]
    for lab in labels:
        v = lab
        vals = [_fmt(comparison.value(v.law, c, metric, axis, v.servo, v.sensor), digits) for c in cases]
        lines.append(f"| {v.label} | " + " | ".join(vals) + " |")
    return "\n".join(lines) + "\n"


def _cases_with(comparison: Comparison, metric: str, prefix: str = "") -> list[str]:
    seen = []
    for r in comparison.rows:
        if r["metric"] == metric and r["case"].startswith(prefix) and r["case"] not in seen and r["law"] != "none":
            seen.append(r["case"])
    return seen


def _labels(comparison: Comparison) -> list[Variant]:
    seen = []
    for r in comparison.rows:
        v = Variant(r["law"], r["servo"], r["sensor"])
        if r["law"] != "none" and v not in seen:
            seen.append(v)
    return seen


def answers(comparison: Comparison) -> list[str]:
    """The comparison's main answers, as sentences computed from its rows."""
    c = comparison
    out = [f"{label}: not run on {c.robot} ({len(cases)} case{'s' if len(cases) > 1 else ''}): {reason}"
           for label, (reason, cases) in refusals(c).items()]
    laws = [v for v in _labels(c) if v.servo == "report" and v.sensor == "standin"]
    mean_db = lambda law, case: (np.mean([c.value(law.law, case, "a_mse_db", a) for a in AXES])  # noqa: E731
                                 if c.value(law.law, case, "a_mse_db", "X") is not None else None)
    for case in _cases_with(c, "a_mse_db", "sine") + _cases_with(c, "a_mse_db", "random"):
        scores = {v.law: mean_db(v, case) for v in laws if mean_db(v, case) is not None}
        if scores:
            best = min(scores, key=scores.get)
            reference = f"; jddag {scores['jddag']:.1f} dB" if "jddag" in scores and best != "jddag" else ""
            out.append(f"{case}: best rejection {best} ({scores[best]:.1f} dB mean A_MSE over X, Y, Z, φ{reference})")
    for dls in ("dls", "dls_variable"):
        within = [case for case in _cases_with(c, "a_mse_db")
                  if c.value(dls, case, "a_mse_db", "X") is not None and c.value("jddag", case, "a_mse_db", "X") is not None
                  and all(abs(c.value(dls, case, "a_mse_db", a) - c.value("jddag", case, "a_mse_db", a)) <= 1.0 for a in AXES)]
        total = [case for case in _cases_with(c, "a_mse_db") if c.value(dls, case, "a_mse_db", "X") is not None]
        if total:
            out.append(f"{dls} within 1 dB of jddag on every axis in {len(within)}/{len(total)} cases"
                       + (f": {', '.join(within)}" if within else ""))
    for case in _cases_with(c, "dtheta_jump"):
        j = c.value("jddag", case, "dtheta_jump")
        for dls in ("dls", "dls_variable", "sdls"):
            d = c.value(dls, case, "dtheta_jump")
            if j is not None and d is not None and d > 0:
                out.append(f"{case}: {dls}'s largest Δθ_d jump is {d:.3g} rad vs jddag's {j:.3g} rad ({j / d:.3g}× smaller)")
    for case in _cases_with(c, "limit_violations", "joint_limit"):
        parts = [f"{v.law} {int(c.value(v.law, case, 'limit_violations'))}" for v in laws
                 if c.value(v.law, case, "limit_violations") is not None]
        out.append(f"{case}: samples past a joint limit — " + ", ".join(parts))
    for case in _cases_with(c, "converged", "pan_step"):
        alive = [v.law for v in laws if c.value(v.law, case, "converged") == 1.0]
        out.append(f"{case}: converged — {', '.join(alive) if alive else 'none'}")
    rep = [c.value("none", "encoder_5hz", m, servo="report", sensor="-") for m in ("velocity_noise_rms", "phase_lag_5hz")]
    kal = [c.value("none", "encoder_5hz", m, servo="kalman", sensor="-") for m in ("velocity_noise_rms", "phase_lag_5hz")]
    if rep[0] is not None and kal[0] is not None:
        out.append(f"velocity estimate on 1e-4 rad encoders at 4.5 ms: report filter noise {rep[0]:.3g} rad/s, "
                   f"lag {rep[1]:.1f}° at 5 Hz; Kalman {kal[0]:.3g} rad/s ({rep[0] / kal[0]:.2g}× lower), lag {kal[1]:.1f}°")
    return out


def write_markdown(comparison: Comparison, path) -> Path:
    c = comparison
    labels = _labels(c)
    parts = [f"# Law comparison on {c.robot}" + (" (quick: shortened runs, coarse sweeps)" if c.quick else ""), "",
             "Generated by `inertial-dr compare`. Metrics: see `inertial_dr.studies.compare`. "
             "us_per_call is this machine's median wall time (noisy, shared cores).", "", "## Answers", ""]
    parts += [f"* {a}" for a in answers(c)] + [""]
    att = _cases_with(c, "a_mse_db")
    if att:
        for axis in AXES:
            parts.append(_table(c, labels, att, "a_mse_db", axis, f"A_MSE (20·log10, the report's), axis {axis}, dB", 4))
        parts.append(_table(c, labels, att, "efficiency_pct", "X", "Efficiency 1 − RMS_with/RMS_without, axis X, %", 4))
    closed = _cases_with(c, "converged")
    if closed:
        parts.append(_table(c, labels, closed, "converged", "all",
                            "Converged (1: no divergence, and after a step the pose held over the last second)"))
        parts.append(_table(c, labels, closed, "limit_violations", "all", "Samples past a joint limit"))
        parts.append(_table(c, labels, closed, "peak_dtheta", "all", "Peak |Δθ_d|, rad"))
    sweeps = _cases_with(c, "dtheta_jump")
    if sweeps:
        parts.append(_table(c, labels, sweeps, "dtheta_jump", "all", "Singular sweeps: largest Δθ_d change per law period, rad"))
        parts.append(_table(c, labels, sweeps, "peak_dtheta", "all", "Singular sweeps: peak |Δθ_d|, rad"))
    timed = _cases_with(c, "us_per_call")
    if timed:
        parts.append(_table(c, labels, timed, "us_per_call", "all", "Median law call, µs"))
    lat = [r for r in c.rows if r["sensor"].startswith("direct_") and r["metric"] == "a_mse_db"]
    if lat:
        parts += ["### A_MSE against the direct sensor's latency (20·log10, dB; base-blind, noise-free)", "",
                  "| case | axis | " + " | ".join(f"{d * 1e3:g} ms" for d in LATENCIES_S) + " |",
                  "|---|---|" + "---|" * len(LATENCIES_S)]
        for case in dict.fromkeys(r["case"] for r in lat):
            for axis in AXES:
                vals = {r["sensor"]: r["value"] for r in lat if r["case"] == case and r["axis"] == axis}
                parts.append(f"| {case} | {axis} | " + " | ".join(
                    _fmt(vals.get(f"direct_{d * 1e3:g}ms"), 4) for d in LATENCIES_S) + " |")
        parts.append("")
    est = [r for r in c.rows if r["case"] == "encoder_5hz"]
    if est:
        parts += ["### Servo velocity estimators (1e-4 rad encoders, 4.5 ms servo, 5 Hz 0.05 rad test motion)", "",
                  "| estimator | noise RMS, rad/s | lag at 5 Hz, deg | gain at 5 Hz |", "|---|---|---|---|"]
        for name in dict.fromkeys(r["servo"] for r in est):
            g = {r["metric"]: r["value"] for r in est if r["servo"] == name}
            parts.append(f"| {name} | {_fmt(g['velocity_noise_rms'])} | {_fmt(g['phase_lag_5hz'])} | {_fmt(g['gain_5hz'])} |")
        parts.append("")
    if c.skipped:
        parts += ["## Not run", ""] + [f"* {k}: {why}" for k, why in c.skipped.items()] + [""]
    return atomic_write_text(path, "\n".join(parts))


def outputs(out_dir) -> tuple[Path, Path]:
    """The files [`write`][inertial_dr.studies.compare.write] writes: DIR/COMPARE.md and DIR/compare.csv."""
    return Path(out_dir) / "COMPARE.md", Path(out_dir) / "compare.csv"


def write(comparison: Comparison, out_dir) -> tuple[Path, Path]:
    """DIR/COMPARE.md and DIR/compare.csv."""
    md, table = outputs(out_dir)
    return write_markdown(comparison, md), write_csv(comparison, table)

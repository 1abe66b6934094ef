"""The report's Chapter 5 experiments as data, and their metrics in the reference-table layout.

Choices the report leaves open (documented in docs/reproduction.md):

* the platform rotation is the pan joint (joint 2, about the vertical Z0);
* the nominal pose is ``mdh.NOMINAL_THETA_DEG`` with the platform at η0 = 0;
* random disturbances are random walks: every ``RANDOM_SAMPLE_PERIOD_S`` the platform
  setpoint takes an increment drawn from Unif(−0.5°, +0.5°) or N(0, 0.25°). Applied to the
  position itself such noise could not move the end-effector the ≈ 6 cm of Tables 5.8–5.9;
  accumulated over the run it does;
* run lengths: steps 5 s (onset at 0.5 s), sinusoids 32 s (whole periods for 16, 8, 4 s),
  random 10 s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from inertial_dr.control.laws import DEFAULT_SIGMA_MIN, JddagLaw
from inertial_dr.bases.disturbances import Disturbance, RandomSteps, Sine, Step
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.studies.cirsse130.chapter2 import norm_sweep, well_edges
from inertial_dr.studies.cirsse130.closed_forms import det_closed_form
from inertial_dr.studies.cirsse130.cart_puma import NOMINAL_THETA_DEG
from inertial_dr.metrics import a_mse_db, max_error, max_overshoot, mse, overshoot_past_zero, settling_time
from inertial_dr.robots import Robot
from inertial_dr.sim import Scenario, SimResult

DEG = math.pi / 180.0
AXES = ("X", "Y", "Z", "phi")
STEP_ONSET_S = 0.5
RANDOM_SAMPLE_PERIOD_S = 0.1
RANDOM_SEED = 130
#: The report's arm servo scales by diag M (Eq. 4.1).
REPORT_SERVO_INERTIA = "diagonal"


@dataclass(frozen=True, eq=False)
class Case:
    """One Chapter 5 experiment: a disturbance on the platform rotation, run with and without
    rejection (steps only with, as in the report)."""

    name: str  # the case key of paper_tables.csv
    kind: str  # "step" | "sine" | "random"
    table: str  # the report's table of max/MSE or overshoot/settling
    attenuation_table: str | None  # the report's A_MSE table
    disturbance: Disturbance
    duration_s: float
    title: str

    @property
    def conditions(self) -> tuple[bool, ...]:
        return (True,) if self.kind == "step" else (True, False)


def chapter5_cases() -> dict[str, Case]:
    """The report's Chapter 5 experiments by name: the 10°, 20° and 30° steps, the 16, 8 and 4 s
    sinusoids and the two random disturbances, each with its table and run length."""
    cases = [
        Case(f"step_{a}deg", "step", t, None, Step("pan", a * DEG, STEP_ONSET_S), 5.0,
             f"{a}° step in platform rotation")
        for a, t in ((10, "5.1"), (20, "5.2"), (30, "5.3"))
    ]
    cases += [
        Case(f"sine_10deg_{p}s", "sine", t, "5.7", Sine("pan", 10 * DEG, float(p)), 32.0,
             f"10° amplitude, {p} s period sinusoid in platform rotation")
        for p, t in ((16, "5.4"), (8, "5.5"), (4, "5.6"))
    ]
    cases += [
        Case("random_uniform_0.5deg", "random", "5.8", "5.10",
             RandomSteps("pan", "uniform", 0.5 * DEG, RANDOM_SAMPLE_PERIOD_S, 10.0, seed=RANDOM_SEED), 10.0,
             "Unif(−0.5°, +0.5°) random disturbance in platform rotation"),
        Case("random_normal_0.25deg", "random", "5.9", "5.10",
             RandomSteps("pan", "normal", 0.25 * DEG, RANDOM_SAMPLE_PERIOD_S, 10.0, seed=RANDOM_SEED), 10.0,
             "N(0, 0.25°) random disturbance in platform rotation"),
    ]
    return {c.name: c for c in cases}


def get_case(name: str) -> Case:
    cases = chapter5_cases()
    if name not in cases:
        raise ConfigurationError(f"unknown case {name!r}; cases: {', '.join(cases)}")
    return cases[name]


def report_law() -> JddagLaw:
    """The report's law: J‡ with K_c = I and σ_min = 0.1 (Section 5)."""
    return JddagLaw(Kc=1.0, sigma_min=DEFAULT_SIGMA_MIN)


def scenario(case: Case | str, rejection: bool = True, *, law=None, **overrides) -> Scenario:
    """The Scenario of a case on the robot's nominal pose, with the report's law (or ``law``)
    when ``rejection`` and the report's servo (diag M, Eq. 4.1), and any other field overridden
    (e.g. ``robot="ur5"``, ``servo_inertia="auto"``)."""
    case = get_case(case) if isinstance(case, str) else case
    fields = dict(duration_s=case.duration_s, disturbance=case.disturbance,
                  law=(law or report_law()) if rejection else None, servo_inertia=REPORT_SERVO_INERTIA,
                  name=f"{case.name}_{'with' if rejection else 'without'}")
    fields.update(overrides)
    return Scenario(**fields)


def case_files() -> dict[str, str]:
    """The report's Chapter 5 cases as scenario files (file name → TOML text), with and without
    rejection: the files shipped in ``examples/scenarios/``."""
    from inertial_dr.core.toml_writer import dumps
    from inertial_dr.sim.scenario_file import scenario_to_dict

    out = {}
    for case in chapter5_cases().values():
        for rejection in case.conditions:
            sc = scenario(case, rejection)
            out[f"{sc.name}.toml"] = f"# CIRSSE #130, {case.title} (Table {case.table}); SI units, radians\n" + \
                dumps(scenario_to_dict(sc))
    return out


def step_scenario(amplitude_deg: float, duration_s: float = 8.0, **overrides) -> Scenario:
    """A pan step of any size (for probing the stability limit)."""
    fields = dict(law=report_law(), servo_inertia=REPORT_SERVO_INERTIA, name=f"step_{amplitude_deg:g}deg")
    fields.update(overrides)
    return Scenario(duration_s=duration_s, disturbance=Step("pan", amplitude_deg * DEG, STEP_ONSET_S), **fields)


# ------------------------------------------------------------------------------ metrics


def _in_report_units(error: np.ndarray) -> np.ndarray:
    """(N, 4) errors in cm (X, Y, Z) and degrees (φ_e)."""
    return np.column_stack([error[:, :3] * 100.0, np.degrees(error[:, 3])])


def metric_row(table, case, axis, quantity, condition, value, unit) -> dict:
    """One row in the layout of the reference table (paper_tables.csv)."""
    return dict(table=table, case=case, axis=axis, quantity=quantity, condition=condition,
                value=float(value), unit=unit)


#: Where the report is silent, the readings: ("peak" | "past_zero") overshoot and the MSE window start (s).
READINGS = {"chosen": ("peak", 0.0), "other": ("past_zero", 2.0)}


def case_metrics(case: Case, results: dict[bool, SimResult], reading: str = "chosen") -> list[dict]:
    """Rows ``table,case,axis,quantity,condition,value,unit`` exactly as paper_tables.csv names them.

    ``reading`` picks the overshoot and the MSE window where the report is silent (``READINGS``):
    "chosen" (peak |e|; MSE over the whole run) or "other" (the swing past zero; MSE from 2 s,
    after the start-up transient)."""
    overshoot, mse_start = READINGS[reading]
    rows = []
    lin, sq = ("cm", "deg"), ("cm2", "deg2")
    if case.kind == "step":
        r = results[True]
        e = _in_report_units(r.error)
        over = (max_overshoot if overshoot == "peak" else overshoot_past_zero)(r.t, e, STEP_ONSET_S)
        settle = settling_time(r.t, e, STEP_ONSET_S)
        for i, axis in enumerate(AXES):
            rows.append(metric_row(case.table, case.name, axis, "max_overshoot", "with_rejection", over[i], lin[i == 3]))
            rows.append(metric_row(case.table, case.name, axis, "settling_time_4pct", "with_rejection", settle[i], "s"))
        return rows
    ms = {}
    for with_rejection in (False, True):
        r = results[with_rejection]
        e = _in_report_units(r.error)
        condition = "with_rejection" if with_rejection else "without_rejection"
        mx, ms[with_rejection] = max_error(e), mse(e[r.t >= mse_start])
        for i, axis in enumerate(AXES):
            rows.append(metric_row(case.table, case.name, axis, "max_error", condition, mx[i], lin[i == 3]))
            rows.append(metric_row(case.table, case.name, axis, "mse", condition, ms[with_rejection][i], sq[i == 3]))
    att = a_mse_db(ms[True], ms[False])
    for i, axis in enumerate(AXES):
        rows.append(metric_row(case.attenuation_table, case.name, axis, "a_mse", "ratio", att[i], "dB"))
    return rows


# ------------------------------------------------------------------ Section 5.4 sweeps


@dataclass(frozen=True, eq=False)
class SingularitySweep:
    """Open-loop J‡ control signals as one joint sweeps through a singularity (Figs. 5.18–5.20)."""

    kind: str
    joint: int  # 4..9, the report's joint number
    angle_deg: np.ndarray  # the swept joint's angle
    singular_angle_deg: float
    delta_theta_d: np.ndarray  # (n, 6) rad
    inv_det: np.ndarray  # 1/det J (inf at the singular point)
    well_width_deg: float  # width of the interval around it where a J‡ block is truncated (σ < σ_min)
    well_start_deg: float
    well_end_deg: float

    @property
    def half_width_deg(self) -> float:
        """Distance from the singular point at which control becomes weak (the report's figure)."""
        return self.well_width_deg / 2.0


#: The fixed inertial error the open-loop sweeps map: 1 cm and 1° along every axis.
OPEN_LOOP_ERROR = np.array([0.01, 0.01, 0.01, DEG, DEG, DEG])


def singularity_sweep(robot: Robot, kind: str, half_width_deg: float = 40.0, n: int = 801,
                      sigma_min: float = DEFAULT_SIGMA_MIN, theta0=None, eta0=(0.0, 0.0, 0.0)) -> SingularitySweep:
    """Sweep the joint of singularity ``kind`` over ±``half_width_deg`` around its singular angle
    (the branch within the joint's limits nearest the nominal pose), the other joints at ``theta0``;
    the open-loop Δθ_d maps the fixed error ``OPEN_LOOP_ERROR`` with K_c = I."""
    norms = norm_sweep(robot, kind, theta=theta0, half_width_deg=half_width_deg, n=n, sigma_min=sigma_min, eta=eta0)
    theta = np.radians(NOMINAL_THETA_DEG) if theta0 is None else np.array(theta0, dtype=float)
    j = norms.joint - 4
    law = JddagLaw(Kc=1.0, sigma_min=sigma_min).bind(robot, robot.configuration(base=eta0), np.eye(4))
    error = law.R_m_0_Kc @ OPEN_LOOP_ERROR  # ³₀R(η0)·K_c·e
    dtheta = np.empty((n, 6))
    inv_det = np.empty(n)
    for i, a in enumerate(np.radians(norms.angle_deg)):
        th = theta.copy()
        th[j] = a
        dtheta[i] = law.jacobian_inverse(th) @ error
        det = det_closed_form(th)
        inv_det[i] = 1.0 / det if det != 0.0 else math.inf
    start, end = well_edges(norms.angle_deg, norms.sigma_blocks, sigma_min, norms.singular_angle_deg)
    return SingularitySweep(kind, norms.joint, norms.angle_deg, norms.singular_angle_deg, dtheta, inv_det,
                            end - start, start, end)

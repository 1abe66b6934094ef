"""The cases ``inertial-dr compare`` runs every law on.

* the report's Chapter 5 cases ([`chapter5_cases`][inertial_dr.studies.cirsse130.cases.chapter5_cases]),
  each also run without rejection as the baseline of A_MSE and efficiency;
* a joint-limit case: the arm's first joint starts 10° inside its lower limit (−150° on the
  PUMA, limit −160°) and a +20° pan step asks it to turn −20°, past the limit;
* pan steps of 40°, 50° and 60° (the report's largest is 30°), 5 s with the onset at 0.5 s;
* the three singular sweeps of Section 5.4 (open loop, cart + PUMA only): the singular joint
  moves through its singular angle at ``SWEEP_RATE_DEG_S`` over ±``SWEEP_HALF_WIDTH_DEG`` with
  the law called once per law period on the fixed error of Figs. 5.18–5.20.

``quick`` shortens every closed-loop case to ``QUICK_DURATION_S`` and coarsens the sweeps
(CI and trying things out; the numbers are then not the report's cases).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from inertial_dr.bases.disturbances import Disturbance, Step
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.studies.cirsse130.cases import STEP_ONSET_S, chapter5_cases

DEG = math.pi / 180.0
#: The pan steps past the report's range (deg).
LARGE_STEPS_DEG = (40.0, 50.0, 60.0)
LARGE_STEP_DURATION_S = 5.0
#: Joint-limit case: distance of the first arm joint from its lower limit at the start, and the pan step.
LIMIT_START_INSIDE_DEG = 10.0
LIMIT_STEP_DEG = 20.0
LIMIT_DURATION_S = 5.0
#: Singular sweeps: the swept joint's rate and half range.
SWEEP_RATE_DEG_S = 20.0
SWEEP_HALF_WIDTH_DEG = 40.0
SWEEP_KINDS = ("hand_over_head", "arm_fully_stretched", "wrist")
QUICK_DURATION_S = 1.5
QUICK_SWEEP_POINTS = 81


@dataclass(frozen=True, eq=False)
class CompareCase:
    """One case of the comparison.

    ``kind``: "closed_loop" (a Scenario run) or "sweep" (open loop through a singularity).
    ``baseline``: also run without rejection (A_MSE and efficiency need it).
    ``theta0_rule``: None, or "near_lower_limit" (the joint-limit case's start).
    """

    name: str
    kind: str
    disturbance: Disturbance | None = None
    duration_s: float = 0.0
    baseline: bool = True
    theta0_rule: str | None = None
    singularity: str | None = None


def compare_cases() -> dict[str, CompareCase]:
    """Every case, by name, in the order the tables list them."""
    out = [CompareCase(c.name, "closed_loop", c.disturbance, c.duration_s) for c in chapter5_cases().values()]
    out.append(CompareCase("joint_limit_pan_20deg", "closed_loop", Step("pan", LIMIT_STEP_DEG * DEG, STEP_ONSET_S),
                           LIMIT_DURATION_S, baseline=False, theta0_rule="near_lower_limit"))
    out += [CompareCase(f"pan_step_{a:g}deg", "closed_loop", Step("pan", a * DEG, STEP_ONSET_S), LARGE_STEP_DURATION_S,
                        baseline=False) for a in LARGE_STEPS_DEG]
    out += [CompareCase(f"sweep_{k}", "sweep", singularity=k) for k in SWEEP_KINDS]
    return {c.name: c for c in out}


def select_cases(names=None) -> list[CompareCase]:
    """The cases called ``names`` (None: all), or a one-line error naming the known ones."""
    cases = compare_cases()
    if names is None:
        return list(cases.values())
    unknown = [n for n in names if n not in cases]
    if unknown:
        raise ConfigurationError(f"unknown compare case(s) {unknown}; cases: {', '.join(cases)}")
    return [cases[n] for n in names]


def start_angles(case: CompareCase, robot) -> np.ndarray | None:
    """The case's initial arm angles (None: the robot's nominal)."""
    if case.theta0_rule is None:
        return None
    theta = robot.nominal_q[robot.arm_q].copy()
    theta[0] = robot.lower_limits[robot.arm_q][0] + LIMIT_START_INSIDE_DEG * DEG
    return theta

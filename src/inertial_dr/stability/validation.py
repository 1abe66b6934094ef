"""Validation of the stability predictions by nonlinear simulation: ramp the platform to an
offset, hold it, and classify the run as converged or not."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from inertial_dr.bases.disturbances import Sampled
from inertial_dr.core.errors import ConfigurationError, SimulationDivergedError
from inertial_dr.robots import Robot
from inertial_dr.sim.batch import simulate_batch
from inertial_dr.sim.loop import initial_configuration
from inertial_dr.stability.kinematic import axis_offset, kinematic_radius
from inertial_dr.stability.linear_loop import linearize_loop
from inertial_dr.stability.maps import STABLE_BELOW

#: Length of a validation run and of the ramp that brings the platform to its offset, s.
VALIDATION_DURATION_S = 10.0
VALIDATION_RAMP_S = 2.0

#: Classification of a nonlinear run (see [`classify_run`][inertial_dr.stability.validation.classify_run]).
CLASSIFICATION_RULE = (
    "a run converged if simulate() raised no SimulationDivergedError and the end-effector error "
    "E(t) = |p − p_d| + 0.1 m·φ_e has max over the last 20 % of the run at most 0.9 × its max over "
    "40–60 % of the run (decaying), or below 1e-6 m (settled); otherwise it diverged or did not converge"
)


def classify_run(result=None, error: Exception | None = None) -> tuple[bool, str]:
    """Classify a run by [`CLASSIFICATION_RULE`][inertial_dr.stability.validation.CLASSIFICATION_RULE].

    Parameters
    ----------
    result : SimResult, optional
        The run ([`SimResult`][inertial_dr.sim.result.SimResult]).
    error : Exception, optional
        Its divergence, if it diverged.

    Returns
    -------
    converged : bool
    reason : str
        Why, with the numbers.
    """
    if error is not None or result is None:
        when = getattr(error, "time_s", None)
        return False, f"diverged at t = {when:.2f} s" if when is not None else "diverged"
    t = result.t
    E = np.linalg.norm(result.error[:, :3], axis=1) + 0.1 * result.error[:, 3]
    T = t[-1]
    mid = E[(t >= 0.4 * T) & (t < 0.6 * T)].max()
    late = E[t >= 0.8 * T].max()
    if late < 1e-6:
        return True, f"settled (final error {late:.1e})"
    if late <= 0.9 * mid:
        return True, f"decaying ({late / mid:.2g}× over the last 40 %)"
    return False, f"not decaying ({late / mid:.2g}× over the last 40 %, final error {late:.1e})"


def ramped_offset(axis: str, delta: float, ramp_s: float):
    """A disturbance that brings ``axis`` to ``delta`` along a raised cosine over ``ramp_s`` and holds it.

    Parameters
    ----------
    axis : str
        The cart joint ("pan", "tilt").
    delta : float
        Final offset, rad.
    ramp_s : float
        Ramp duration, s.

    Returns
    -------
    Sampled
    """
    t = np.linspace(0.0, ramp_s, 41)
    return Sampled(t, delta * (0.5 - 0.5 * np.cos(np.pi * t / ramp_s)), joint=axis)


@dataclass(frozen=True)
class ValidationRuns:
    """Nonlinear runs at grid points, with both predictions (flat arrays, one entry per run).

    Parameters
    ----------
    axis : numpy.ndarray of str
        Platform axis.
    kc : numpy.ndarray
        Scalar gain.
    delta_deg : numpy.ndarray
        Platform offset, degrees.
    servo_gain : numpy.ndarray
        Servo gain scale.
    kinematic_stable, dynamic_stable : numpy.ndarray of bool
        The predictions.
    dynamic_radius : numpy.ndarray
        The full loop's spectral radius per law period (NaN: no equilibrium).
    converged : numpy.ndarray of bool
        The outcome ([`classify_run`][inertial_dr.stability.validation.classify_run]).
    reason : numpy.ndarray of str
        Why.
    """

    axis: np.ndarray
    kc: np.ndarray
    delta_deg: np.ndarray
    servo_gain: np.ndarray
    kinematic_stable: np.ndarray
    dynamic_stable: np.ndarray
    dynamic_radius: np.ndarray
    converged: np.ndarray
    reason: np.ndarray

    #: The CSV's columns, in order.
    COLUMNS = ("axis", "kc", "delta_deg", "servo_gain", "kinematic_stable", "dynamic_stable", "dynamic_radius",
               "converged", "reason")

    def agreement(self, which: str, axis: str | None = None) -> float:
        """Percentage of runs whose outcome matches a prediction.

        Parameters
        ----------
        which : {"kinematic", "dynamic"}
        axis : str, optional
            Only this axis's runs.

        Returns
        -------
        float
            NaN when there are no runs on ``axis``.
        """
        pred = self.kinematic_stable if which == "kinematic" else self.dynamic_stable
        m = np.ones(self.kc.size, bool) if axis is None else self.axis == axis
        return float(100.0 * np.mean(pred[m] == self.converged[m])) if np.any(m) else math.nan

    def csv_text(self) -> str:
        """The runs as CSV, a header of [`COLUMNS`][inertial_dr.stability.validation.ValidationRuns.COLUMNS] and one line per run.

        Returns
        -------
        str
        """
        lines = [",".join(self.COLUMNS)]
        for row in zip(*(getattr(self, c) for c in self.COLUMNS)):
            a, k, d, g, ks, ds, r, c, why = row
            lines.append(f"{a},{k:.6g},{d:.6g},{g:.6g},{int(ks)},{int(ds)},{r:.9g},{int(c)},\"{why}\"")
        return "\n".join(lines) + "\n"


#: Runs simulated together in one lockstep batch.
BATCH = 10


def validate_by_simulation(robot: Robot, scenario, points, *, duration_s: float = VALIDATION_DURATION_S,
                           ramp_s: float = VALIDATION_RAMP_S, progress=None) -> ValidationRuns:
    """Simulate each (axis, δ, k_c) of ``points`` (in lockstep batches of [`BATCH`][inertial_dr.stability.validation.BATCH],
    ``simulate_batch``) and classify it.

    The platform offset is ramped in smoothly over ``ramp_s`` (a raised cosine) and then held,
    so the run tests the stability of the equilibrium at η0 + δ rather than the response to
    an impulsive step. Both predictions are evaluated at the same points.

    Parameters
    ----------
    robot : Robot
    scenario : Scenario
        The scenario to vary (its law's K_c is replaced per point).
    points : sequence of (str, float, float)
        (axis, δ in rad, k_c).
    duration_s : float
        Length of each run, s.
    ramp_s : float
        Ramp duration, s.
    progress : callable, optional
        ``progress(done, total)`` after each batch.

    Returns
    -------
    ValidationRuns
    """
    predictions, runs = [], []
    for axis, d, kc in points:
        try:
            loop = linearize_loop(robot, scenario, axis_offset(axis, d))
            dyn, theta_eq = float(loop.radius([kc])[0]), loop.q_eq[robot.arm_q]
        except ConfigurationError:
            dyn, theta_eq = math.nan, initial_configuration(robot, scenario)[robot.arm_q]
        # the kinematic prediction at the pose the arm holds when disturbed (M_k at θ_k = θ*)
        kin = float(kinematic_radius(robot, theta_eq, scenario.base.eta0, axis, [kc], [d], law=scenario.law)[0, 0])
        predictions.append((kin, dyn))
        runs.append(scenario.with_(duration_s=duration_s, disturbance=ramped_offset(axis, d, ramp_s),
                                   law=scenario.law.with_(Kc=kc), name=f"stability {axis} {math.degrees(d):g} deg kc={kc:g}"))
    outcomes = []
    for start in range(0, len(runs), BATCH):  # in lockstep, a batch at a time (progress between)
        for out in simulate_batch(runs[start:start + BATCH], robot):
            outcomes.append(classify_run(error=out) if isinstance(out, SimulationDivergedError) else classify_run(out))
        if progress is not None:
            progress(len(outcomes), len(points))
    rows = [(axis, kc, math.degrees(d), 1.0, kin < STABLE_BELOW, bool(np.isfinite(dyn) and dyn < STABLE_BELOW), dyn,
             converged, why) for (axis, d, kc), (kin, dyn), (converged, why) in zip(points, predictions, outcomes)]
    cols = list(zip(*rows))
    return ValidationRuns(
        axis=np.array(cols[0], dtype=object), kc=np.array(cols[1], float), delta_deg=np.array(cols[2], float),
        servo_gain=np.array(cols[3], float), kinematic_stable=np.array(cols[4], bool),
        dynamic_stable=np.array(cols[5], bool), dynamic_radius=np.array(cols[6], float),
        converged=np.array(cols[7], bool), reason=np.array(cols[8], dtype=object))

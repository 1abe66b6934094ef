"""The whole stability analysis on one nominal configuration: kinematic and full-loop maps,
their boundaries, the single-rate approximation's cost, the Figure 3.2 example and the
validation by simulation; and the files the ``stability`` command writes."""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from inertial_dr.bases.cart import CART_ROTATION_AXES
from inertial_dr.control.servo import PIDGains
from inertial_dr.core.files import atomic_write_text
from inertial_dr.core.provenance import provenance
from inertial_dr.robots import Robot
from inertial_dr.control.joint_servo import default_arm_gains
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.sim.loop import initial_configuration, robot_for
from inertial_dr.sim.scenario import Scenario
from inertial_dr.stability.dynamic import boundary_cause, dynamic_boundary, dynamic_map
from inertial_dr.stability.kinematic import (axis_offset, closed_loop_matrix, eigen_rotation, kinematic_boundary,
                                             kinematic_map, rho)
from inertial_dr.stability.maps import STABLE_BELOW, StabilityMap, stable_kc_range
from inertial_dr.stability.validation import (CLASSIFICATION_RULE, VALIDATION_DURATION_S, VALIDATION_RAMP_S,
                                              ValidationRuns, validate_by_simulation)


@dataclass(frozen=True)
class StabilityResults:
    """Everything the ``stability`` command writes (maps as rows, key numbers in ``summary``).

    Parameters
    ----------
    kinematic : StabilityMap
        The kinematic map over (axis, k_c, δ).
    dynamic : StabilityMap
        The lifted multi-rate loop: the servo_gain 1 grid and the servo-gain grid.
    single_rate : StabilityMap
        The single-rate approximation on the servo_gain 1 grid.
    validation : ValidationRuns or None
        The nonlinear runs, if validated.
    example_eigenvalues : numpy.ndarray of complex, shape (6,)
        Eigenvalues of M_k at the Figure 3.2 example (pan 30°, K_c = I).
    example_alpha_rad : float
        Their largest rotation α, rad.
    summary : dict
        JSON-safe key numbers (boundaries, ranges, grids, agreement, runtime).
    """

    kinematic: StabilityMap
    dynamic: StabilityMap  # lifted multi-rate loop, servo_gain 1 grid + servo-gain grid
    single_rate: StabilityMap  # the single-rate approximation on the servo_gain 1 grid
    validation: ValidationRuns | None
    example_eigenvalues: np.ndarray  # M_k at the Figure 3.2 example
    example_alpha_rad: float
    summary: dict


def analyse(robot: Robot | None = None, scenario=None, *, quick: bool = False, validate: bool = True,
            progress=None) -> StabilityResults:
    """The whole stability analysis on the nominal configuration of ``scenario``.

    Parameters
    ----------
    robot : Robot, optional
        Default: the scenario's robot.
    scenario : Scenario, optional
        Default: ``Scenario(duration_s=1.0)``.
    quick : bool
        Coarse grids and fewer validation runs (for tests and reports).
    validate : bool
        Run the validation by simulation.
    progress : callable, optional
        ``progress(message)`` at each stage; also shows a progress bar over the validation runs.

    Returns
    -------
    StabilityResults

    Raises
    ------
    ConfigurationError
        The scenario has no law.
    """
    scenario = scenario or Scenario(duration_s=1.0)
    robot = robot or robot_for(scenario)
    if scenario.law is None:
        raise ConfigurationError("the stability analysis needs a law: give the scenario one")
    say = progress or (lambda msg: None)
    t_start = time.perf_counter()
    theta, eta0, law = initial_configuration(robot, scenario)[robot.arm_q], scenario.base.eta0, scenario.law

    # kinematic maps and the 60° claim
    kin_kc = np.round(np.linspace(0.0, 4.0, 41 if quick else 81), 6)
    kin_d = np.radians(np.arange(-90.0, 90.1, 5.0 if quick else 2.0))
    kinematic = kinematic_map(robot, theta, eta0, kin_kc, kin_d, law=law)
    kin_boundary = {a: math.degrees(kinematic_boundary(robot, theta, eta0, a, 1.0, law=law))
                    for a in CART_ROTATION_AXES}
    say("kinematic boundary at K_c = I: " + ", ".join(f"{a} {v:.3f}°" for a, v in kin_boundary.items()))

    # the full loop
    dyn_kc = np.round(np.geomspace(0.02, 20.0, 25 if quick else 61), 6)
    dyn_d = np.radians(np.arange(-80.0 if quick else -85.0, 86.0, 20.0 if quick else 5.0))
    say("dynamic map (lifted multi-rate loop)")
    dynamic = dynamic_map(robot, scenario, dyn_kc, dyn_d)
    gains = np.round(np.geomspace(0.25, 4.0, 3) if quick else np.geomspace(0.125, 16.0, 15), 6)
    gain_deltas = np.radians([15.0, 45.0])
    say("servo gain map")
    by_gain = dynamic_map(robot, scenario, dyn_kc, gain_deltas, servo_gains=[g for g in gains if g != 1.0])
    say("single-rate approximation")
    single = dynamic_map(robot, scenario, dyn_kc, dyn_d, method="single_rate")
    step = 10.0 if quick else 2.5
    dyn_boundary, dyn_cause = {}, {}
    for a in CART_ROTATION_AXES:
        for sign, tag in ((1.0, "+"), (-1.0, "-")):
            d = dynamic_boundary(robot, scenario, a, 1.0, sign=sign, step_deg=step)
            dyn_boundary[f"{a}{tag}"] = math.degrees(d)
            dyn_cause[f"{a}{tag}"] = boundary_cause(robot, scenario, axis_offset(a, sign * (d + math.radians(0.5))))
    say("full-loop boundary at K_c = I: " + ", ".join(f"{k} {v:.2f}° ({dyn_cause[k]})" for k, v in dyn_boundary.items()))
    by_gain_boundary, pd_boundary = {"1": dyn_boundary["pan+"]}, None
    if not quick:
        for g in (0.5, 2.0, 4.0, 8.0):
            by_gain_boundary[f"{g:g}"] = math.degrees(dynamic_boundary(robot, scenario, "pan", 1.0, servo_gain=g,
                                                                       step_deg=step))

        ga = scenario.arm_gains or default_arm_gains(robot.n_arm)
        pd = scenario.with_(arm_gains=PIDGains(ga.kp, 0.0 * ga.ki, ga.kd, ga.velocity_filter_hz))
        pd_boundary = math.degrees(dynamic_boundary(robot, pd, "pan", 1.0, step_deg=step))
        by_gain_boundary = dict(sorted(by_gain_boundary.items(), key=lambda kv: float(kv[0])))
        say("pan boundary at K_c = I by servo gain scale: " + ", ".join(f"×{g} {v:.1f}°" for g, v in by_gain_boundary.items())
            + f"; without integral action {pd_boundary:.1f}°")

    lr, sr = dynamic.spectral_radius, single.spectral_radius  # same grid, same row order
    ok = np.isfinite(lr) & np.isfinite(sr)
    single_cost = {
        "pan_boundary_deg_at_Kc_I": math.degrees(dynamic_boundary(robot, scenario, "pan", 1.0, step_deg=step,
                                                                  method="single_rate")),
        "stable_kc_range_at_delta0": stable_kc_range(single, "pan", 0.0),
        "max_abs_radius_difference": float(np.max(np.abs(lr[ok] - sr[ok]))),
        "classification_disagreement_percent": float(100.0 * np.mean((lr[ok] < STABLE_BELOW) != (sr[ok] < STABLE_BELOW))),
    }

    # Figure 3.2 example: pan 30°, K_c = I
    M = closed_loop_matrix(robot, theta, eta0, axis_offset("pan", math.radians(30.0)), 1.0, law=law)
    lam = np.linalg.eigvals(M)

    validation = None
    if validate:
        deltas = (30.0, 60.0) if quick else (10.0, 30.0, 40.0, 50.0, 60.0)
        kcs = (0.05, 1.0, 3.0, 14.0) if quick else (0.05, 0.3, 1.0, 1.8, 3.0, 6.0, 14.0)
        points = [(a, math.radians(d), k) for a in CART_ROTATION_AXES for d in deltas for k in kcs]
        say(f"validation: {len(points)} nonlinear runs")
        bar = None
        if progress is not None:  # a bar where the caller asked for progress
            from tqdm import tqdm

            bar = tqdm(total=len(points), unit="run", desc="  stability validation", leave=False)
        try:
            validation = validate_by_simulation(robot, scenario, points,
                                                progress=None if bar is None else lambda i, n: bar.update(i - bar.n))
        finally:
            if bar is not None:
                bar.close()

    summary = {
        "nominal_theta_deg": np.degrees(theta).round(6).tolist(),
        "eta0": eta0.tolist(),
        "robot": robot.name,
        "law": law.name,
        "sigma_min": float(law.sigma_min),
        "kinematic_boundary_deg_at_Kc_I": kin_boundary,
        "dynamic_boundary_deg_at_Kc_I": dyn_boundary,
        "dynamic_boundary_cause": dyn_cause,
        "dynamic_pan_boundary_deg_at_Kc_I_by_servo_gain": by_gain_boundary,
        "dynamic_pan_boundary_deg_at_Kc_I_without_integral": pd_boundary,
        "dynamic_stable_kc_range_at_delta0": stable_kc_range(dynamic, "pan", 0.0),
        "single_rate_cost": single_cost,
        "schedule": scenario.schedule.describe(),
        "hyperperiod_s": scenario.schedule.hyperperiod_s,
        "grids": {"kinematic_kc": [float(kin_kc[0]), float(kin_kc[-1]), int(kin_kc.size)],
                  "kinematic_delta_deg": [float(np.degrees(kin_d[0])), float(np.degrees(kin_d[-1])), int(kin_d.size)],
                  "dynamic_kc_geometric": [float(dyn_kc[0]), float(dyn_kc[-1]), int(dyn_kc.size)],
                  "dynamic_delta_deg": [float(np.degrees(dyn_d[0])), float(np.degrees(dyn_d[-1])), int(dyn_d.size)],
                  "servo_gains": gains.tolist(), "servo_gain_deltas_deg": np.degrees(gain_deltas).tolist()},
        "example": {"axis": "pan", "delta_deg": 30.0, "kc": 1.0, "alpha_deg": math.degrees(eigen_rotation(lam)),
                    "rho": float(rho(eigen_rotation(lam)))},
        "quick": bool(quick),
    }
    if validation is not None:
        summary["validation"] = {
            "runs": int(validation.kc.size),
            "rule": CLASSIFICATION_RULE,
            "duration_s": VALIDATION_DURATION_S, "ramp_s": VALIDATION_RAMP_S,
            "agreement_percent": {
                "kinematic": validation.agreement("kinematic"), "dynamic": validation.agreement("dynamic"),
                **{f"kinematic_{a}": validation.agreement("kinematic", a) for a in CART_ROTATION_AXES},
                **{f"dynamic_{a}": validation.agreement("dynamic", a) for a in CART_ROTATION_AXES},
            },
            "converged": int(validation.converged.sum()),
            "dynamic_mismatches": [
                {"axis": str(a), "delta_deg": float(d), "kc": float(k), "predicted_stable": bool(p), "outcome": str(w)}
                for a, d, k, p, c, w in zip(validation.axis, validation.delta_deg, validation.kc,
                                            validation.dynamic_stable, validation.converged, validation.reason)
                if p != c
            ],
        }
    summary["runtime_s"] = round(time.perf_counter() - t_start, 1)
    return StabilityResults(kinematic=kinematic, dynamic=StabilityMap.concatenate([dynamic, by_gain]),
                            single_rate=single, validation=validation, example_eigenvalues=lam,
                            example_alpha_rad=eigen_rotation(lam), summary=summary)




def save_results(results: StabilityResults, out_dir) -> list:
    """Write the CSVs (atomically) and ``stability_summary.json`` (with provenance).

    Parameters
    ----------
    results : StabilityResults
    out_dir : str or pathlib.Path

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    out = Path(out_dir)
    paths = [results.kinematic.save_csv(out / "stability_kinematic.csv"),
             results.dynamic.save_csv(out / "stability_dynamic.csv"),
             results.single_rate.save_csv(out / "stability_single_rate.csv")]
    if results.validation is not None:
        paths.append(atomic_write_text(out / "stability_validation.csv", results.validation.csv_text()))
    summary = {**results.summary, "provenance": provenance()}
    paths.append(atomic_write_text(out / "stability_summary.json", json.dumps(summary, indent=2) + "\n"))
    return paths

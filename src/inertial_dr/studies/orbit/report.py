"""``inertial-dr space``: one orbit case run with the law on J* and, for comparison, on the
fixed-base Jacobian; the momentum check of both integrators; the dynamic-singularity map and the
planar closed form; written as ``space.json``, ``SPACE.md`` and figures.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin

from inertial_dr.bases.spacecraft import FreeFloatingBase
from inertial_dr.control.laws import law_named
from inertial_dr.core.checks import check_bool, check_choice, check_number
from inertial_dr.core.errors import ConfigurationError, InertialDRError, SimulationDivergedError
from inertial_dr.core.files import atomic_write_text, check_writable
from inertial_dr.kinematics.generalized_jacobian import centroidal_momentum, generalized_jacobian
from inertial_dr.robots import Robot, load_robot
from inertial_dr.robots.loading import arm_name
from inertial_dr.robots.spacecraft import BODIES, SpacecraftBody, bus_inertia, check_bus_mass, with_inertia
from inertial_dr.sim.batch import BATCH_SIZE, simulate_many
from inertial_dr.sim.free_floating_plant import FreeFloatingPlant
from inertial_dr.sim.integrators import DEFAULT_INTEGRATOR, INTEGRATORS, SCHEMES
from inertial_dr.studies.orbit.cases import (CASES, base_attitude_change, kinematic_loop_eigenvalues, orbit_scenario,
                                             run_measures)
from inertial_dr.studies.orbit.planar import (PlanarFreeFloater, planar_configuration, planar_dynamic_singularity,
                                              planar_jacobian_closed_form, planar_robot)
from inertial_dr.studies.orbit.singularities import singularity_map

#: A run holds the tool when its final error is within these (m, rad); otherwise it lost it.
HOLD_POSITION_M = 0.01
HOLD_ANGLE_RAD = np.radians(1.0)
#: The keys every ``space.json`` has at its top level.
SPACE_KEYS = ("momentum_drift_rel", "jstar_residual", "final_position_error_m", "final_angle_error_rad",
              "base_attitude_change_rad")


def space_robot(name: str, bus: str = "microsat", bus_mass_kg: float | None = None) -> Robot:
    """An arm on a spacecraft bus, optionally of another mass (a uniform box of the bus's size).

    Parameters
    ----------
    name : str
        ``"cart_puma"`` (the bundled PUMA on its locked cart), a catalog arm or a URDF path; a
        registered name on another base (``"cart_ur5"``) is its arm
        ([`arm_name`][inertial_dr.robots.loading.arm_name]).
    bus : str
        A key of [`BODIES`][inertial_dr.robots.spacecraft.BODIES].
    bus_mass_kg : float, optional
        The bus's mass, kg; its inertia that of a uniform box of the bus's size.

    Returns
    -------
    Robot

    Raises
    ------
    ConfigurationError
        An unknown bus or robot, or a non-positive mass.
    """
    bus = check_choice(bus, tuple(BODIES), "bus")
    robot = load_robot(arm_name(name), base=bus)
    if bus_mass_kg is None:
        return robot
    body = SpacecraftBody(check_bus_mass(bus_mass_kg, "bus_mass_kg"), BODIES[bus].size_m)
    return with_inertia(robot, body.mass_kg, body.inertia().inertia)


def free_drift(robot: Robot, integrator: str, seconds: float = 10.0, h: float = 3e-4, ticks: int = 15) -> dict:
    """The momentum drift of an actuator-free run: the arm driven from rest by PD torques towards
    a moving target (ω = 8 rad/s on each joint's inertia), held over ``ticks`` plant ticks as a
    servo holds them; drift relative to the largest momentum the arm's joint motion carries,
    max ‖A_m q̇_m‖ (linear and angular apart, the larger ratio reported).

    Parameters
    ----------
    robot : Robot
        An arm on a free-flyer bus.
    integrator : str
        A scheme ([`SCHEMES`][inertial_dr.sim.integrators.SCHEMES]); ``event_rk4`` steps once per
        servo period.
    seconds : float
        Run length, s.
    h : float
        Plant tick, s.
    ticks : int
        Plant ticks per servo period.

    Returns
    -------
    dict
        ``drift_rel``, ``drift`` [linear kg·m/s, angular kg·m²/s], ``scale`` (the same units).
    """
    plant = FreeFloatingPlant(robot, FreeFloatingBase(), integrator)
    per_event = SCHEMES[integrator][1] == "event"  # one step per servo period, torques held
    model, data = robot.model, robot.model.createData()
    q, v, tau = robot.nominal_q.copy(), np.zeros(robot.nv), np.zeros(robot.nv)
    arm_v = robot.arm_v
    inertia = np.diag(pin.crba(model, data, q))[arm_v]
    q0, phase, offset = q.copy(), np.arange(robot.n_arm, dtype=float), np.zeros(robot.nv)
    scale = np.zeros(2)
    for k in range(int(round(seconds / (h * ticks)))):
        offset[arm_v] = 0.4 * np.sin(1.5 * k * h * ticks + phase)  # the target, a tangent offset from the start
        target = pin.integrate(model, q0, offset)
        tau[arm_v] = inertia * (64.0 * pin.difference(model, q, target)[arm_v] - 11.2 * v[arm_v])
        plant.step(q, v, tau, *((h * ticks, 1) if per_event else (h, ticks)))
        hm = pin.computeCentroidalMap(model, data, q)[:, arm_v] @ v[arm_v]
        scale = np.maximum(scale, [np.linalg.norm(hm[:3]), np.linalg.norm(hm[3:])])
    h_G = centroidal_momentum(model, data, q, v)
    drift = np.array([np.linalg.norm(h_G[:3]), np.linalg.norm(h_G[3:])])
    return {"drift_rel": float((drift / scale).max()), "drift": drift.tolist(), "scale": scale.tolist()}


def planar_closed_form_error(samples: int = 20, seed: int = 0) -> dict:
    """J* of the planar two-link free-floater from Pinocchio against the closed form, and where
    its dynamic singularity lies at q_1 = 1 rad.

    Parameters
    ----------
    samples : int
        Random configurations compared.
    seed : int

    Returns
    -------
    dict
        ``max_abs_error`` (m/rad), ``q2_singular_rad`` (the folded-side dynamic singularity at
        q_1 = 1 rad; the fixed arm's is at ±π), ``sigma_min_there`` (of Pinocchio's J*).
    """
    p = PlanarFreeFloater()
    robot = planar_robot(p)
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(samples):
        q1, q2, phi0 = rng.uniform(-np.pi, np.pi, 3)
        J = generalized_jacobian(robot, planar_configuration(robot, q1, q2, phi0))[:2]
        worst = max(worst, float(np.abs(J - planar_jacobian_closed_form(p, q1, q2, phi0)).max()))
    grid = np.linspace(-np.pi + 1e-3, -1e-3, 2000)
    det = planar_dynamic_singularity(p, 1.0, grid)
    k = int(np.flatnonzero(np.sign(det[:-1]) != np.sign(det[1:]))[0])
    lo, hi = grid[k], grid[k + 1]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        same = np.sign(planar_dynamic_singularity(p, 1.0, mid)) == np.sign(planar_dynamic_singularity(p, 1.0, lo))
        lo, hi = (mid, hi) if same else (lo, mid)
    q2 = 0.5 * (lo + hi)
    s = np.linalg.svd(generalized_jacobian(robot, planar_configuration(robot, 1.0, q2))[:2], compute_uv=False)
    return {"max_abs_error": worst, "q2_singular_rad": float(q2), "sigma_min_there": float(s[-1])}


#: The Jacobians the study's law inverts, one run each: J* and the fixed-base arm's.
JACOBIANS = ("generalized", "fixed")


def jacobian_runs(robot: Robot, case: str, law, duration_s: float, integrator: str = DEFAULT_INTEGRATOR, *,
                  strength: float = 1.0, servo_inertia: str = "auto",
                  batch_size: int = BATCH_SIZE) -> dict[str, tuple]:
    """The study's closed-loop runs: ``case`` with ``law`` on each of [`JACOBIANS`][inertial_dr.studies.orbit.report.JACOBIANS], in one
    lockstep batch ([`simulate_many`][inertial_dr.sim.batch.simulate_many]).

    Parameters
    ----------
    robot : Robot
        An arm on a spacecraft bus.
    case : str
    law : KinematicLaw
    duration_s : float
    integrator : str
    strength : float
    servo_inertia : {"auto", "diagonal", "full"}
        As [`orbit_scenario`][inertial_dr.studies.orbit.cases.orbit_scenario].
    batch_size : int
        The most runs per batch (1: each on its own).

    Returns
    -------
    dict
        Jacobian → (scenario, result, diverged_at_s or None); a diverged run keeps its partial result.

    Raises
    ------
    ConfigurationError
        A run refused at its start (e.g. a law with no J* form).
    """
    scenarios = [orbit_scenario(robot, case, law, duration_s, jacobian, integrator, strength=strength,
                                servo_inertia=servo_inertia) for jacobian in JACOBIANS]
    outcomes = dict(simulate_many(scenarios, robot, batch_size=batch_size, exact=True))
    runs = {}
    for i, (jacobian, scenario) in enumerate(zip(JACOBIANS, scenarios)):
        outcome = outcomes[i]
        if isinstance(outcome, SimulationDivergedError):
            runs[jacobian] = (scenario, outcome.partial, outcome.time_s)
        elif isinstance(outcome, InertialDRError):
            raise outcome
        else:
            runs[jacobian] = (scenario, outcome, None)
    return runs


def space_study(robot_name: str, law_name: str, case: str, duration_s: float, out: str | Path, *,
                bus: str = "microsat", bus_mass_kg: float | None = None, integrator: str = DEFAULT_INTEGRATOR,
                kc: float | None = None, sigma_min: float | None = None, strength: float = 1.0,
                servo_inertia: str = "auto", save: str | Path | None = None, quick: bool = False,
                progress=None, batch_size: int = BATCH_SIZE) -> dict:
    """Run the study and write ``out/space.json``, ``out/SPACE.md`` and the figures.

    Parameters
    ----------
    robot_name : str
        ``"cart_puma"``, a catalog arm or a URDF path (as [`space_robot`][inertial_dr.studies.orbit.report.space_robot]).
    law_name : str
        A law name, or ``"auto"`` (J‡ for a spherical wrist, J† otherwise).
    case : str
        A key of [`CASES`][inertial_dr.studies.orbit.cases.CASES].
    duration_s : float
        s.
    out : str or pathlib.Path
        Output folder.
    bus : str
        The bus ([`BODIES`][inertial_dr.robots.spacecraft.BODIES]).
    bus_mass_kg : float, optional
        Another bus mass ([`space_robot`][inertial_dr.studies.orbit.report.space_robot]).
    integrator : str
        The runs' scheme ([`INTEGRATORS`][inertial_dr.sim.integrators.INTEGRATORS]).
    kc, sigma_min : float, optional
        The law's gain and threshold (defaults: the law's).
    strength : float
        Scales the actuators ([`orbit_scenario`][inertial_dr.studies.orbit.cases.orbit_scenario]).
    servo_inertia : {"auto", "diagonal", "full"}
        The arm servo's inertia scaling (``Scenario.servo_inertia``; ``"auto"``: the diagonal M
        where its loop is stable, the full one for arms such as the Panda).
    save : str or pathlib.Path, optional
        Also save the J* run (q and v included) as ``.npz``.
    quick : bool
        A 2 s momentum check and a 15×15 map instead of 10 s and 41×41 (a smoke run).
    progress : callable, optional
        ``progress(message)`` between steps.
    batch_size : int
        The most runs in one lockstep batch (the two laws' runs share one;
        [`simulate_many`][inertial_dr.sim.batch.simulate_many]); 1 runs each on its own.

    Returns
    -------
    dict
        What ``space.json`` holds.

    Raises
    ------
    ConfigurationError
        Bad input (unknown robot, law, case, bus or integrator; a run too short; a law with no
        J* form).
    """
    say = progress or (lambda _msg: None)
    integrator = check_choice(integrator, INTEGRATORS, "integrator")
    check_choice(case, tuple(CASES), "case")
    quick = check_bool(quick, "quick")
    strength = check_number(strength, "strength", positive=True)
    out = Path(out)
    check_writable(out / "space.json")
    robot = space_robot(robot_name, bus, bus_mass_kg)
    gains = {k: v for k, v in (("Kc", kc), ("sigma_min", sigma_min)) if v is not None}
    law = law_named(law_name, robot, **gains)
    if law is None:
        raise ConfigurationError("the space study compares laws: --law none has nothing to compare")
    summary = {}
    say(f"running {case} with {law.name} on the {' and the '.join(JACOBIANS)} Jacobians")
    runs = jacobian_runs(robot, case, law, duration_s, integrator, strength=strength, servo_inertia=servo_inertia,
                         batch_size=batch_size)
    for jacobian, (scenario, result, diverged) in runs.items():
        measures = _measures(robot, scenario, result)
        lam = kinematic_loop_eigenvalues(robot, law, jacobian)
        summary[jacobian] = {"outcome": _outcome(measures, diverged), "diverged_at_s": diverged, **measures,
                             "loop_eigenvalues_real": [float(lam.real.min()), float(lam.real.max())]}
    seconds = 2.0 if quick else 10.0
    say(f"momentum check ({seconds:g} s, both integrators)")
    momentum = {name: free_drift(robot, name, seconds) for name in INTEGRATORS}
    say("dynamic-singularity map")
    smap = singularity_map(robot, n=15 if quick else 41)
    planar = planar_closed_form_error()
    main = summary["generalized"]
    report = {**{k: main[k] for k in SPACE_KEYS},
              "robot": robot.name, "bus": bus, "bus_mass_kg": float(bus_inertia(robot).mass),
              "system_mass_kg": float(pin.computeTotalMass(robot.model)), "law": law.describe(), "case": case,
              "duration_s": float(duration_s), "integrator": integrator, "strength": float(strength), "runs": summary,
              "momentum_free": {"seconds": seconds, **momentum}, "planar_closed_form": planar,
              "dynamic_singularities": {"joints": list(smap.joints), "cells": int(smap.dynamic_singular().sum()),
                                        "grid": [smap.angles_a.size, smap.angles_b.size],
                                        "sigma_min_fixed": float(smap.sigma_fixed.min()),
                                        "sigma_min_star": float(smap.sigma_star.min()),
                                        "inverse": smap.inverse,
                                        "max_inverse_norm_fixed": float(smap.inverse_fixed.max()),
                                        "max_inverse_norm_star": float(smap.inverse_star.max())}}
    out.mkdir(parents=True, exist_ok=True)
    from inertial_dr.viz.plots import space as plots

    curves = {}
    for jacobian, (scenario, result, diverged) in runs.items():
        label = f"{law.name} on {'J*' if jacobian == 'generalized' else 'fixed-base J'}"
        if diverged is not None:
            label += f" (diverged at {diverged:.2f} s)"
        err = result.error
        curves[label] = (result.t, np.linalg.norm(err[:, :3], axis=1), err[:, 3], base_attitude_change(robot, result))
    plots.orbit_runs(curves, f"{robot.name}, {case}", out / "space_runs.png")
    plots.singularity_map(smap, path=out / "space_singularities.png")
    if save is not None:
        report["saved"] = str(runs["generalized"][1].save(save))
    atomic_write_text(out / "space.json", json.dumps(report, indent=2, default=float) + "\n")
    atomic_write_text(out / "SPACE.md", _markdown(report))
    return report


def _outcome(measures: dict, diverged) -> str:
    if diverged is not None:
        return f"diverged at {diverged:.2f} s"
    held = measures["final_position_error_m"] <= HOLD_POSITION_M and measures["final_angle_error_rad"] <= HOLD_ANGLE_RAD
    return "held" if held else "lost"


def _measures(robot, scenario, result) -> dict:
    if len(result) < 2:
        return {k: float("nan") for k in SPACE_KEYS}
    return run_measures(robot, scenario, result)


def _fmt(x, unit="", scale=1.0, digits=3) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "—"
    return f"{x * scale:.{digits}g}{unit}"


def _markdown(r: dict) -> str:
    g, f = r["runs"]["generalized"], r["runs"]["fixed"]
    law = r["law"]["name"]

    def row(name, run):
        return (f"| {law} on {name} | {run['outcome']} | {_fmt(run['max_position_error_m'], ' mm', 1e3)} | "
                f"{_fmt(run['final_position_error_m'], ' mm', 1e3)} | {_fmt(run['max_angle_error_rad'], '°', 57.2958)} | "
                f"{_fmt(run['final_angle_error_rad'], '°', 57.2958)} | {_fmt(run['base_attitude_change_rad'], '°', 57.2958)} | "
                f"{_fmt(run['momentum_drift_rel'])} | {_fmt(run['jstar_residual'])} | "
                f"{run['loop_eigenvalues_real'][0]:.3g} … {run['loop_eigenvalues_real'][1]:.3g} |")

    m, p, s = dict(r["momentum_free"]), r["planar_closed_form"], r["dynamic_singularities"]
    seconds = m.pop("seconds")
    lines = [
        f"# {r['robot']} in orbit: {r['case']}, {r['duration_s']:g} s",
        "",
        f"The arm on a free-floating bus ({r['bus_mass_kg']:.4g} kg of bus, {r['system_mass_kg']:.4g} kg in all), zero "
        f"gravity, integrator {r['integrator']}, actuators at {r['strength']:g}× the case's size. The law ({law}, K_c and σ_min as in `space.json`) holds the tool's "
        "start pose in inertial space while the bus's attitude actuators disturb it; it is run twice, inverting the "
        "generalized Jacobian J* (Umetani & Yoshida 1989) and the fixed-base Jacobian a law designed on the ground "
        "would use.",
        "",
        "| law | outcome | max position error | final | max angle error | final | bus attitude change | "
        "momentum drift (rel.) | J* residual | Re λ(J* G) at the start |",
        "|---|---|---|---|---|---|---|---|---|---|",
        row("J*", g), row("fixed-base J", f),
        "",
        f"A run holds the tool when its final error is within {HOLD_POSITION_M * 1e3:g} mm and "
        f"{np.degrees(HOLD_ANGLE_RAD):g}°; it lost it otherwise. "
        "Momentum drift is measured on the run's actuator-free tail, relative to the largest momentum the arm's joint "
        "motion carries (max ‖A_m q̇_m‖); the J* residual is max ‖V_tool − (J* q̇_m + J_b A_b⁻¹ h_G)‖ / max ‖V_tool‖ "
        "over the logged samples. λ(J* G): the kinematic loop's gain on orbit (G the law's linearisation): 1 for "
        "the law on J*, J* J⁻¹'s for the fixed-base law.",
        "",
        f"## Momentum without actuators ({seconds:g} s, the arm driven by PD torques)",
        "",
        "| integrator | drift / reference | linear drift (kg·m/s) | angular drift (kg·m²/s) | reference scale |",
        "|---|---|---|---|---|",
        *(f"| {name} | {_fmt(d['drift_rel'])} | {_fmt(d['drift'][0])} | {_fmt(d['drift'][1])} | "
          f"{d['scale'][0]:.3g} kg·m/s, {d['scale'][1]:.3g} kg·m²/s |" for name, d in m.items()),
        "",
        "## Dynamic singularities",
        "",
        f"Over {s['joints'][0]} × {s['joints'][1]} ({s['grid'][0]}×{s['grid'][1]} grid, the rest at the nominal pose): "
        f"{s['cells']} cells where σ_min(J*) < 0.02 while σ_min(J) is not; smallest σ_min(J) {s['sigma_min_fixed']:.3g}, "
        f"σ_min(J*) {s['sigma_min_star']:.3g}; largest ‖{s['inverse']}‖ {s['max_inverse_norm_fixed']:.3g} on J and "
        f"{s['max_inverse_norm_star']:.3g} on J* (`space_singularities.png`).",
        "",
        f"The planar two-link free-floater (Papadopoulos & Dubowsky 1991): Pinocchio's J* against the virtual-manipulator "
        f"closed form, max error {p['max_abs_error']:.2g}; at q_1 = 1 rad the dynamic singularity is at "
        f"q_2 = {p['q2_singular_rad']:.4f} rad (the fixed arm's at −π), where Pinocchio's σ_min(J*) = "
        f"{p['sigma_min_there']:.2g}.",
        "",
        "Figures: `space_runs.png` (errors and bus attitude), `space_singularities.png`.",
        "",
    ]
    return "\n".join(lines)

"""The joint servo's settings for a run, checked before it starts: the start pose, the gains,
the stability of the sampled arm and base loops, and the base integrator's start."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.control.joint_servo import arm_inertia, check_servo_stable, default_arm_gains
from inertial_dr.control.servo import servo_loop_radius
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import Robot
from inertial_dr.sim.scenario import Scenario


def initial_configuration(robot: Robot, scenario: Scenario) -> np.ndarray:
    """The run's start, at rest: the base at η0 and the arm at θ0 (default: the robot's nominal).

    Parameters
    ----------
    robot : Robot
    scenario : Scenario

    Returns
    -------
    numpy.ndarray, shape (robot.nq,)
        The full configuration q.

    Raises
    ------
    ConfigurationError
        The scenario's base does not fit the robot.
    ShapeError
        θ0 is not the size of the robot's arm configuration.
    """
    scenario.base.check_robot(robot)
    theta0 = robot.nominal_q[robot.arm_q] if scenario.theta0 is None else scenario.theta0
    return robot.configuration(base=scenario.base.eta0, arm=theta0)


def check_servo_decoupled(robot: Robot, model: pin.Model, data: pin.Data, gains, period_s: float, q0,
                          inertia: str) -> None:
    """Refuse an arm servo whose coupled loop is unstable at the start: each mode of the arm sees the
    servo's gain times an eigenvalue λ of M⁻¹ S (S the servo's scaling, diag M or M), so the
    sampled single-joint loop must be stable on inertia 1/λ for every λ.

    Parameters
    ----------
    robot : Robot
    model : pinocchio.Model
        The model the servo evaluates (gravity as the scenario has it).
    data : pinocchio.Data
        Workspace for ``model``.
    gains : PIDGains
        The arm servo's gains.
    period_s : float
        Servo period, s.
    q0 : numpy.ndarray, shape (robot.nq,)
        The start configuration.
    inertia : {"diagonal", "full"}
        The servo's inertia scaling S.

    Raises
    ------
    ConfigurationError
        The sampled loop's spectral radius is ≥ 1 for the smallest or largest λ.
    """
    qn = q0.copy()
    M = arm_inertia(robot, model, data, qn, "full")
    lam = np.linalg.eigvals(np.linalg.solve(M, arm_inertia(robot, model, data, qn, inertia))).real
    for value in (lam.min(), lam.max()):
        radius = servo_loop_radius(gains, period_s, np.full(gains.n, 1.0 / value)).max()
        if radius >= 1.0:
            hint = " (servo_inertia=\"full\", --servo-inertia full, scales by the whole M)" if inertia == "diagonal" else ""
            raise ConfigurationError(
                f"the arm servo is unstable on {robot.name} at its start pose: a mode of M⁻¹·{inertia} M has "
                f"gain {value:.3g}, and the sampled loop's spectral radius is {radius:.4f} >= 1{hint}")


def servo_setup(robot: Robot, scenario: Scenario, model: pin.Model, data: pin.Data, q0: np.ndarray):
    """The joint servo's settings for ``scenario`` on ``robot`` at rest at ``q0``, checked: the arm
    and base gains, and the base integrator's start, already holding gravity (the base law has
    g = 0).

    Parameters
    ----------
    robot : Robot
    scenario : Scenario
    model : pinocchio.Model
        The model the servo evaluates (gravity as the scenario has it).
    data : pinocchio.Data
        Workspace for ``model``.
    q0 : numpy.ndarray, shape (robot.nq,)
        The start configuration, at rest.

    Returns
    -------
    arm_gains, base_gains : PIDGains
    base_integral0 : numpy.ndarray, shape (n_base,)

    Raises
    ------
    ConfigurationError
        Arm gains for the wrong number of joints, or an arm or base servo loop that is unstable.
    """
    period = scenario.schedule.servo_period_s
    arm_gains = scenario.arm_gains or default_arm_gains(robot.n_arm)
    if arm_gains.n != robot.n_arm:
        raise ConfigurationError(f"arm_gains are for {arm_gains.n} joints; {robot.name}'s arm has {robot.n_arm}")
    # With u scaled by M_ii each arm joint is a unit double integrator (Eq. 4.1).
    check_servo_stable(arm_gains, period, 1.0, "arm_gains")
    check_servo_decoupled(robot, model, data, arm_gains, period, q0, scenario.servo_inertia)
    base_gains = scenario.base.servo_gains(robot, q0)
    base_inertia = np.diag(pin.crba(model, data, q0))[robot.base_v]
    if np.any(base_gains.kp) or np.any(base_gains.kd):  # M = I: the loop's plant is the joint's own inertia
        check_servo_stable(base_gains, period, base_inertia, "base gains")
    g0 = pin.computeGeneralizedGravity(model, data, q0)[robot.base_v]
    integral0 = np.divide(g0, base_gains.ki, out=np.zeros(g0.size), where=base_gains.ki > 0)
    return arm_gains, base_gains, integral0

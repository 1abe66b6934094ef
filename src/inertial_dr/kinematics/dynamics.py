"""Dynamics terms on the robot's Pinocchio model: M, g, potential energy, ABA, RNEA."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.core.checks import check_vector
from inertial_dr.robots import Robot


def mass_matrix(robot: Robot, q) -> np.ndarray:
    """M(q), symmetric (CRBA fills the upper triangle only), armature on the diagonal."""
    q = robot.check_q(q)
    M = pin.crba(robot.model, robot.data, q)
    return np.triu(M) + np.triu(M, 1).T


def gravity(robot: Robot, q) -> np.ndarray:
    """g(q): the joint torques that hold q against gravity."""
    return pin.computeGeneralizedGravity(robot.model, robot.data, robot.check_q(q)).copy()


def potential_energy(robot: Robot, q) -> float:
    return float(pin.computePotentialEnergy(robot.model, robot.data, robot.check_q(q)))


def forward_dynamics(robot: Robot, q, v, tau) -> np.ndarray:
    """Joint accelerations (ABA) for torques ``tau``."""
    q, v = robot.check_q(q), robot.check_v(v)
    tau = check_vector(tau, robot.nv, "tau")
    return pin.aba(robot.model, robot.data, q, v, tau).copy()


def inverse_dynamics(robot: Robot, q, v, a) -> np.ndarray:
    """Joint torques (RNEA) that produce accelerations ``a``."""
    q, v = robot.check_q(q), robot.check_v(v)
    a = check_vector(a, robot.nv, "a")
    return pin.rnea(robot.model, robot.data, q, v, a).copy()

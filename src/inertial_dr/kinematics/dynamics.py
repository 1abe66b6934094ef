"""Dynamics terms on the robot's Pinocchio model: M, g, potential energy, ABA, RNEA."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.core.checks import check_vector
from inertial_dr.robots import Robot


def mass_matrix(robot: Robot, q) -> np.ndarray:
    """M(q), symmetric (CRBA fills the upper triangle only), armature on the diagonal.

    Parameters
    ----------
    robot : inertial_dr.robots.Robot
        The robot (its Pinocchio model and data).
    q : array_like, shape (nq,)
        Configuration (rad for revolute joints, m for prismatic ones).

    Returns
    -------
    numpy.ndarray, shape (nv, nv)
        The joint-space mass matrix (kg·m², kg), including reflected rotor inertia.

    Raises
    ------
    ShapeError
        An input has the wrong length or contains NaN/inf.
    """
    q = robot.check_q(q)
    M = pin.crba(robot.model, robot.data, q)
    return np.triu(M) + np.triu(M, 1).T


def gravity(robot: Robot, q) -> np.ndarray:
    """g(q): the joint torques that hold q against gravity.

    Parameters
    ----------
    robot : inertial_dr.robots.Robot
        The robot (its Pinocchio model and data).
    q : array_like, shape (nq,)
        Configuration (rad for revolute joints, m for prismatic ones).

    Returns
    -------
    numpy.ndarray, shape (nv,)
        Generalised gravity torques (N·m, N for prismatic joints).

    Raises
    ------
    ShapeError
        An input has the wrong length or contains NaN/inf.
    """
    return pin.computeGeneralizedGravity(robot.model, robot.data, robot.check_q(q)).copy()


def potential_energy(robot: Robot, q) -> float:
    """Gravitational potential energy of the whole model at ``q``.

    Parameters
    ----------
    robot : inertial_dr.robots.Robot
        The robot (its Pinocchio model and data).
    q : array_like, shape (nq,)
        Configuration (rad for revolute joints, m for prismatic ones).

    Returns
    -------
    float
        Potential energy (J), zero at the world origin's height.

    Raises
    ------
    ShapeError
        An input has the wrong length or contains NaN/inf.
    """
    return float(pin.computePotentialEnergy(robot.model, robot.data, robot.check_q(q)))


def forward_dynamics(robot: Robot, q, v, tau) -> np.ndarray:
    """Joint accelerations (ABA) for torques ``tau``.

    Parameters
    ----------
    robot : inertial_dr.robots.Robot
        The robot (its Pinocchio model and data).
    q : array_like, shape (nq,)
        Configuration (rad for revolute joints, m for prismatic ones).
    v : array_like, shape (nv,)
        Joint velocities (rad/s, m/s).
    tau : array_like, shape (nv,)
        Joint torques (N·m, N).

    Returns
    -------
    numpy.ndarray, shape (nv,)
        Joint accelerations (rad/s², m/s²).

    Raises
    ------
    ShapeError
        An input has the wrong length or contains NaN/inf.
    """
    q, v = robot.check_q(q), robot.check_v(v)
    tau = check_vector(tau, robot.nv, "tau")
    return pin.aba(robot.model, robot.data, q, v, tau).copy()


def inverse_dynamics(robot: Robot, q, v, a) -> np.ndarray:
    """Joint torques (RNEA) that produce accelerations ``a``.

    Parameters
    ----------
    robot : inertial_dr.robots.Robot
        The robot (its Pinocchio model and data).
    q : array_like, shape (nq,)
        Configuration (rad for revolute joints, m for prismatic ones).
    v : array_like, shape (nv,)
        Joint velocities (rad/s, m/s).
    a : array_like, shape (nv,)
        Joint accelerations (rad/s², m/s²).

    Returns
    -------
    numpy.ndarray, shape (nv,)
        Joint torques (N·m, N), gravity included.

    Raises
    ------
    ShapeError
        An input has the wrong length or contains NaN/inf.
    """
    q, v = robot.check_q(q), robot.check_v(v)
    a = check_vector(a, robot.nv, "a")
    return pin.rnea(robot.model, robot.data, q, v, a).copy()

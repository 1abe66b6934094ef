"""The generalized Jacobian J* of a free-floating arm (Umetani & Yoshida 1989) and the system's
momentum, from Pinocchio's centroidal momentum matrix.

With the bus's twist v_b (its free-flyer velocity) and the arm's joint rates q̇_m, the momentum
about the system's centre of mass, in world-aligned axes, is h_G = A(q) v = A_b v_b + A_m q̇_m
(``pin.computeCentroidalMap``; A_b, 6×6, is the locked system's inertia seen from the bus and is
invertible). With no external force h_G is conserved; at h_G = 0 the bus moves as
v_b = −A_b⁻¹ A_m q̇_m, so any frame's twist J_b v_b + J_m q̇_m is J* q̇_m with

    J* = J_m − J_b A_b⁻¹ A_m.

J* depends on the masses and inertias, not only on the kinematics (the report's Section 6.2,
item 5). Where it loses rank while J_m does not is a dynamic singularity (Papadopoulos &
Dubowsky 1991).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.robots import Robot


def centroidal_momentum(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """h_G: the system's linear and angular momentum about its centre of mass, world-aligned axes.

    Parameters
    ----------
    model : pinocchio.Model
    data : pinocchio.Data
        Workspace for ``model``.
    q : numpy.ndarray, shape (nq,)
    v : numpy.ndarray, shape (nv,)

    Returns
    -------
    numpy.ndarray, shape (6,)
        [linear kg·m/s; angular kg·m²/s].
    """
    return pin.computeCentroidalMomentum(model, data, q, v).vector.copy()


def zero_momentum_base_map(model: pin.Model, data: pin.Data, q: np.ndarray, base_v, arm_v) -> np.ndarray:
    """−A_b⁻¹ A_m: the bus's twist per arm joint rate when the momentum is zero.

    Parameters
    ----------
    model : pinocchio.Model
    data : pinocchio.Data
        Workspace for ``model``; its kinematics are left at ``q``.
    q : numpy.ndarray, shape (nq,)
    base_v, arm_v : array_like of int
        Velocity indices of the bus's free-flyer joint (6) and of the arm joints.

    Returns
    -------
    numpy.ndarray, shape (6, n_arm)
        Maps q̇_m to the bus's free-flyer velocity (its twist in bus coordinates).
    """
    A = pin.computeCentroidalMap(model, data, q)
    return -np.linalg.solve(A[:, base_v], A[:, arm_v])


def generalized_jacobian_from(J: np.ndarray, base_map: np.ndarray, base_v, arm_v) -> np.ndarray:
    """J* = J_m + J_b (−A_b⁻¹ A_m) from a frame's Jacobian over all velocities.

    Parameters
    ----------
    J : numpy.ndarray, shape (6, nv)
        The frame's Jacobian (any reference frame; J* comes out in the same one).
    base_map : numpy.ndarray, shape (6, n_arm)
        [`zero_momentum_base_map`][inertial_dr.kinematics.generalized_jacobian.zero_momentum_base_map] at the same configuration.
    base_v, arm_v : array_like of int
        Velocity indices of the bus and of the arm.

    Returns
    -------
    numpy.ndarray, shape (6, n_arm)
    """
    return J[:, arm_v] + J[:, base_v] @ base_map


def generalized_jacobian(robot: Robot, q: np.ndarray, frame: str | int | None = None,
                         reference: pin.ReferenceFrame = pin.LOCAL_WORLD_ALIGNED) -> np.ndarray:
    """J*: the twist of ``frame`` per arm joint rate at zero momentum, the bus free.

    Parameters
    ----------
    robot : Robot
        An arm on a free-flyer base (``load_robot(..., base="spacecraft")``).
    q : array_like, shape (nq,)
        Configuration (bus pose and arm).
    frame : str or int, optional
        A frame name or Pinocchio frame id; default the tool.
    reference : pinocchio.ReferenceFrame
        The twist's coordinates (default ``LOCAL_WORLD_ALIGNED``: at the frame's origin, in
        inertial axes).

    Returns
    -------
    numpy.ndarray, shape (6, n_arm)
        [linear m/s; angular rad/s] per joint rate.

    Raises
    ------
    ShapeError
        ``q`` is not a finite vector of shape (nq,).
    UnknownFrameError
        No such frame.
    """
    q = robot.check_q(q)
    if isinstance(frame, (int, np.integer)) and not isinstance(frame, bool):
        fid = int(frame)  # a Pinocchio frame id
    else:
        fid = robot.frame_id(robot.roles.tool if frame is None else frame)
    model, data = robot.model, robot.data
    base_map = zero_momentum_base_map(model, data, q, robot.base_v, robot.arm_v)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, fid, reference)
    return generalized_jacobian_from(J, base_map, robot.base_v, robot.arm_v)

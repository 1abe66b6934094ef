"""Jacobians in any frame and the report's transforms (Eq. 2.4–2.6).

``J_i_j_in_k`` is the report's ᵏJ_{i,j}: the differential displacement [dp; dφ] of frame j
relative to frame i, in frame-k coordinates, for the joints after frame i (one column each).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.core.errors import ShapeError
from inertial_dr.core.checks import check_vector
from inertial_dr.robots import Robot


def joints_after(robot: Robot, frame) -> np.ndarray:
    """Velocity indices of the joints after ``frame``: those that move it relative to nothing
    before it. These are the columns of ``J_i_j_in_k`` for reference frame i = ``frame``.

    Parameters
    ----------
    robot : inertial_dr.robots.Robot
        The robot.
    frame : str or int
        Frame name (``"3"``, ``"E"``, a URDF link) or report frame number.

    Returns
    -------
    numpy.ndarray of int, shape (m,)
        Sorted indices into v of the joints downstream of ``frame`` (a copy; cached per robot).

    Raises
    ------
    UnknownFrameError
        ``frame`` is not a frame of the model.
    """
    parent = robot.model.frames[robot.frame_id(frame)].parentJoint
    key = ("joints_after", parent)
    if key not in robot.cache:  # a Python loop over the tree: done once per reference frame
        cols = []
        for jid in range(1, robot.model.njoints):
            if jid != parent and parent in robot.model.supports[jid].tolist():
                joint = robot.model.joints[jid]
                cols.extend(range(joint.idx_v, joint.idx_v + joint.nv))
        robot.cache[key] = np.array(sorted(cols), dtype=int)
    return robot.cache[key].copy()


def jacobian(robot: Robot, q, i, j, k) -> np.ndarray:
    """ᵏJ_{i,j} (``J_i_j_in_k``), shape (6, number of joints after frame i).

    Built on Pinocchio's frame Jacobian at j in base-aligned axes: with the joints up to
    frame i held still, frame i is fixed, so base-frame velocities are velocities relative
    to frame i; rotating them by ``R_k_0`` changes the coordinate frame (Eq. 2.5).

    Parameters
    ----------
    robot : inertial_dr.robots.Robot
        The robot.
    q : array_like, shape (nq,)
        Configuration (rad, m for prismatic joints).
    i : str or int
        Reference frame: the Jacobian is of motion relative to it; its columns are the joints
        after it ([`joints_after`][inertial_dr.kinematics.jacobians.joints_after]).
    j : str or int
        The moving frame.
    k : str or int
        The frame whose coordinates the result is in.

    Returns
    -------
    numpy.ndarray, shape (6, m)
        ᵏJ_{i,j}: rows [dp; dφ] (m and rad per unit joint motion), one column per joint after i.

    Raises
    ------
    ShapeError
        ``q`` has the wrong length or contains NaN/inf.
    UnknownFrameError
        A frame is not in the model.
    """
    q = robot.check_q(q)
    fj, fk = robot.frame_id(j), robot.frame_id(k)
    cols = joints_after(robot, i)
    pin.computeJointJacobians(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)
    J0 = pin.getFrameJacobian(robot.model, robot.data, fj, pin.LOCAL_WORLD_ALIGNED)[:, cols]
    R_k_0 = robot.data.oMf[fk].rotation.T
    return coordinate_frame_transform(R_k_0) @ J0


def skew(p) -> np.ndarray:
    """Cross-product matrix p̃ with p̃ w = p × w.

    Parameters
    ----------
    p : array_like, shape (3,)
        The vector.

    Returns
    -------
    numpy.ndarray, shape (3, 3)
        The antisymmetric matrix p̃.

    Raises
    ------
    ShapeError
        ``p`` is not a finite 3-vector.
    """
    x, y, z = check_vector(p, 3, "p")
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def velocity_frame_transform(p_j_l_in_k) -> np.ndarray:
    """ᵏΦ_{j,l} of Eq. 2.4: maps ᵏJ_{i,j} to ᵏJ_{i,l}, given ᵏp_{j,l}.

    Parameters
    ----------
    p_j_l_in_k : array_like, shape (3,)
        Position of frame l's origin relative to frame j's, in frame-k coordinates (m).

    Returns
    -------
    numpy.ndarray, shape (6, 6)
        [[I, −p̃], [0, I]], with ᵏJ_{i,l} = ᵏΦ_{j,l} ᵏJ_{i,j}.

    Raises
    ------
    ShapeError
        ``p_j_l_in_k`` is not a finite 3-vector.
    """
    Phi = np.eye(6)
    Phi[:3, 3:] = -skew(p_j_l_in_k)
    return Phi


def coordinate_frame_transform(R_m_k) -> np.ndarray:
    """ₖᵐ**R** of Eq. 2.5: block-diag(R_m_k, R_m_k), maps ᵏJ to ᵐJ.

    Parameters
    ----------
    R_m_k : array_like, shape (3, 3)
        Rotation of frame k in frame m (maps k coordinates to m coordinates).

    Returns
    -------
    numpy.ndarray, shape (6, 6)
        The block-diagonal rotation, with ᵐJ = ₖᵐR ᵏJ.

    Raises
    ------
    ShapeError
        ``R_m_k`` is not 3×3.
    """
    R = np.asarray(R_m_k, dtype=float)
    if R.shape != (3, 3):
        raise ShapeError(f"rotation must have shape (3, 3), got {R.shape}")
    out = np.zeros((6, 6))
    out[:3, :3] = R
    out[3:, 3:] = R
    return out

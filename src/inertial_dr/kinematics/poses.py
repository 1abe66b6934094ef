"""Poses of named frames: ``T_i_j`` maps frame-j coordinates to frame-i coordinates."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.robots import Robot


def _update(robot: Robot, q: np.ndarray) -> None:
    pin.forwardKinematics(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)


def frame_pose(robot: Robot, q, frame) -> np.ndarray:
    """``T_0_j``: pose of ``frame`` in the world frame 0.

    Parameters
    ----------
    robot : inertial_dr.robots.Robot
        The robot.
    q : array_like, shape (nq,)
        Configuration (rad, m for prismatic joints).
    frame : str or int
        Frame name or report frame number.

    Returns
    -------
    numpy.ndarray, shape (4, 4)
        Homogeneous transform (translation in m) mapping ``frame`` coordinates to frame 0.

    Raises
    ------
    ShapeError
        ``q`` has the wrong length or contains NaN/inf.
    UnknownFrameError
        ``frame`` is not in the model.
    """
    q = robot.check_q(q)
    fid = robot.frame_id(frame)
    _update(robot, q)
    return robot.data.oMf[fid].homogeneous.copy()


def relative_pose(robot: Robot, q, i, j) -> np.ndarray:
    """``T_i_j``: pose of frame j in frame i.

    Parameters
    ----------
    robot : inertial_dr.robots.Robot
        The robot.
    q : array_like, shape (nq,)
        Configuration (rad, m for prismatic joints).
    i : str or int
        The frame the pose is expressed in.
    j : str or int
        The frame whose pose it is.

    Returns
    -------
    numpy.ndarray, shape (4, 4)
        Homogeneous transform (translation in m) mapping frame-j coordinates to frame-i ones.

    Raises
    ------
    ShapeError
        ``q`` has the wrong length or contains NaN/inf.
    UnknownFrameError
        A frame is not in the model.
    """
    q = robot.check_q(q)
    fi, fj = robot.frame_id(i), robot.frame_id(j)
    _update(robot, q)
    return (robot.data.oMf[fi].actInv(robot.data.oMf[fj])).homogeneous.copy()

"""Poses of named frames: ``T_i_j`` maps frame-j coordinates to frame-i coordinates."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.robots import Robot


def _update(robot: Robot, q: np.ndarray) -> None:
    pin.forwardKinematics(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)


def frame_pose(robot: Robot, q, frame) -> np.ndarray:
    """``T_0_j``: pose of ``frame`` in the base frame, 4×4."""
    q = robot.check_q(q)
    fid = robot.frame_id(frame)
    _update(robot, q)
    return robot.data.oMf[fid].homogeneous.copy()


def relative_pose(robot: Robot, q, i, j) -> np.ndarray:
    """``T_i_j`` (maps frame-j coordinates to frame-i coordinates)."""
    q = robot.check_q(q)
    fi, fj = robot.frame_id(i), robot.frame_id(j)
    _update(robot, q)
    return (robot.data.oMf[fi].actInv(robot.data.oMf[fj])).homogeneous.copy()

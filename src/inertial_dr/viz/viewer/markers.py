"""What the scene draws beside the robot, and where the camera looks: marker colours and sizes
(fractions of the robot's size), the base marker's frame, the robot's extent and the default
camera, and the triad the tool markers are made of."""

from __future__ import annotations

import meshcat.geometry as mg
import numpy as np
import pinocchio as pin

from inertial_dr.kinematics.poses import frame_pose
from inertial_dr.robots import Robot

# Marker colours (0xRRGGBB); sizes are fractions of the robot's size (see robot_size).
AXIS_COLORS = (0xE0302B, 0x2DB84B, 0x2B6FE0)
TRAIL_COLOR = 0xFF8C00
HELD_COLOR = 0xD23CD2
BASE_COLOR = 0xF2C200
TRIAD_LENGTH = 0.1  # × robot size
TRIAD_WIDTH = 0.008
BASE_BAR_LENGTH = 0.45
BASE_BAR_WIDTH = 0.02
BALL_RADIUS = 0.017

# The default camera looks at the robot from this direction (world frame, z up), from this
# many robot sizes away: front right, above.
VIEW_DIRECTION = np.array([1.3, -1.05, 1.3]) / np.linalg.norm([1.3, -1.05, 1.3])
VIEW_DISTANCE = 1.15


def base_marker_frame(robot: Robot) -> str | None:
    """The frame the base marker sits on: the link moved by the last base joint.

    Parameters
    ----------
    robot : Robot

    Returns
    -------
    str or None
        The link's frame name; None for a fixed arm (no base joints).
    """
    if not robot.base_joints:
        return None
    joint = robot.model.getJointId(robot.base_joints[-1])
    return next((f.name for f in robot.model.frames if f.parentJoint == joint and f.type == pin.FrameType.BODY), None)


def robot_size(robot: Robot) -> tuple[np.ndarray, float]:
    """Where the robot is and how big, at its nominal configuration.

    Parameters
    ----------
    robot : Robot

    Returns
    -------
    centre : ndarray, shape (3,)
        Centre of the box around the robot's frame origins (frame 0, m).
    size : float
        The box diagonal, at least the distance from the mount to the tool (m).
    """
    pin.framesForwardKinematics(robot.model, robot.data, robot.nominal_q)
    points = np.array([f.translation for f in robot.data.oMf])
    lo, hi = points.min(axis=0), points.max(axis=0)
    fm, ft = robot.frame_id(robot.roles.mount), robot.frame_id(robot.roles.tool)
    reach = np.linalg.norm(robot.data.oMf[ft].translation - robot.data.oMf[fm].translation)
    return (lo + hi) / 2, max(float(np.linalg.norm(hi - lo)), float(reach), 0.1)


def default_camera(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """A camera that frames the robot at its nominal configuration.

    The target is the centre of the box around the frame origins (the nominal tool among
    them); the eye is ``VIEW_DISTANCE`` robot sizes away, front right and above in the world frame.

    Parameters
    ----------
    robot : Robot

    Returns
    -------
    target, position : ndarray, shape (3,)
        Orbit target and eye (frame 0, m), for [`Viewer.set_camera`][inertial_dr.viz.viewer.scene.Viewer.set_camera].
    """
    centre, size = robot_size(robot)
    R_0_w = frame_pose(robot, robot.nominal_q, robot.roles.world)[:3, :3]
    return centre, centre + R_0_w @ VIEW_DIRECTION * (VIEW_DISTANCE * size)


def add_triad(node, length: float, width: float, opacity: float) -> None:
    """Three bars along x, y, z under ``node`` (lines are 1 px wide in WebGL, too thin to read)."""
    for axis, color in enumerate(AXIS_COLORS):
        size = [width] * 3
        size[axis] = length
        offset = np.eye(4)
        offset[axis, 3] = length / 2
        material = mg.MeshLambertMaterial(color=color, opacity=opacity, transparent=opacity < 1.0)
        node[f"axis_{axis}"].set_object(mg.Box(size), material)
        node[f"axis_{axis}"].set_transform(offset)

"""Kinematics on any Pinocchio model: poses, Jacobians in any frame, the report's transforms,
attitude errors, Jacobian measures and the dynamics terms."""

from inertial_dr.kinematics.attitude import (
    attitude_error_matrix,
    equivalent_axis_angle,
    inertial_error,
    pose_residual,
    rotation_angles,
    small_angle_vector,
)
from inertial_dr.kinematics.dynamics import forward_dynamics, gravity, inverse_dynamics, mass_matrix, potential_energy
from inertial_dr.kinematics.jacobians import (
    coordinate_frame_transform,
    jacobian,
    joints_after,
    skew,
    velocity_frame_transform,
)
from inertial_dr.kinematics.measures import condition_number, manipulability
from inertial_dr.kinematics.poses import frame_pose, relative_pose

__all__ = [
    "attitude_error_matrix", "condition_number", "coordinate_frame_transform", "equivalent_axis_angle",
    "forward_dynamics", "frame_pose", "gravity", "inertial_error", "inverse_dynamics", "jacobian", "joints_after",
    "manipulability", "mass_matrix", "pose_residual", "potential_energy", "relative_pose", "rotation_angles", "skew",
    "small_angle_vector", "velocity_frame_transform",
]

"""Robots: a Pinocchio model with frame roles and joint groups, loaded from URDF files."""

from inertial_dr.robots.loading import build_robot, default_urdf_path, load_robot, with_roles
from inertial_dr.robots.robot import FrameRoles, Robot, WristGeometry

__all__ = ["FrameRoles", "Robot", "WristGeometry", "build_robot", "default_urdf_path", "load_robot", "with_roles"]

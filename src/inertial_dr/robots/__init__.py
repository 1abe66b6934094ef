"""Robots: a Pinocchio model with frame roles and joint groups, loaded from URDF files: the
bundled cart + PUMA, or an example-robot-data arm by name, mounted on the report's cart."""

from inertial_dr.robots.catalog import available_arms
from inertial_dr.robots.loading import build_robot, default_urdf_path, load_robot, with_roles
from inertial_dr.robots.robot import Assembly, FrameRoles, Robot, WristGeometry

__all__ = ["Assembly", "FrameRoles", "Robot", "WristGeometry", "available_arms", "build_robot", "default_urdf_path",
           "load_robot", "with_roles"]

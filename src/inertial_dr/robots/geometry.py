"""Visual geometry of a robot for the viewer: Pinocchio's geometry model of its URDF."""

from __future__ import annotations

import pinocchio as pin

from inertial_dr.core.errors import URDFError
from inertial_dr.robots.robot import Robot
from inertial_dr.robots.urdf import check_mesh_paths


def load_visual_model(robot: Robot) -> pin.GeometryModel:
    """The robot's visual geometry for ``robot.model``.

    A catalog arm's is composed like its model (fingers locked, on the cart with its pedestal),
    meshes resolved in example-robot-data; any other robot's is read from its URDF, meshes
    resolved beside it.

    Parameters
    ----------
    robot : Robot

    Returns
    -------
    pinocchio.GeometryModel

    Raises
    ------
    URDFError
        The robot has no URDF source, a mesh outside the URDF's folder
        ([`check_mesh_paths`][inertial_dr.robots.urdf.check_mesh_paths]), or its visual geometry cannot be read.
    """
    if robot.assembly is not None:
        from inertial_dr.robots.arms import assembled_visual_model

        return assembled_visual_model(robot)
    if robot.source is None:
        raise URDFError(f"robot {robot.name!r} has no URDF file to read visual geometry from")
    package_dirs = [str(robot.source.parent)]
    check_mesh_paths(robot.source, package_dirs)  # no mesh is opened outside the URDF's folder
    try:
        return pin.buildGeomFromUrdf(robot.model, str(robot.source), pin.GeometryType.VISUAL, package_dirs=package_dirs)
    except (RuntimeError, ValueError) as exc:  # coal's message spans several lines
        raise URDFError(f"cannot read the visual geometry of {robot.source}: {' '.join(str(exc).split())}") from None

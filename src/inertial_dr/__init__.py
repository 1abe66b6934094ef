"""inertial_dr: inertial-space disturbance rejection for manipulators on moving platforms.

A reproduction and extension of CIRSSE report #130 (1992): a PUMA 560 on a 3-DOF
platform cart holds its end-effector fixed in inertial space while the platform moves.
"""

from inertial_dr.kinematics.attitude import attitude_error_matrix, equivalent_axis_angle, small_angle_vector
from inertial_dr.core.errors import (
    ConfigurationError,
    InertialDRError,
    ModelFileNotFoundError,
    ResultFileNotFoundError,
    NotSphericalWristError,
    ShapeError,
    SimulationDivergedError,
    SingularMatrixError,
    UnknownFrameError,
    UnstableGainWarning,
    URDFError,
    ViewerError,
)
from inertial_dr.inverses.reference import approx_pseudo_inverse, approximation_error_bound, generalized_inverse_error, inverse, pseudo_inverse
from inertial_dr.inverses.fast import approx_pseudo_inverse_3_E, approx_pseudo_inverse_fast
from inertial_dr.studies.cirsse130.inverse_maps import inverse_jacobian_3_E
from inertial_dr.kinematics.measures import condition_number, manipulability
from inertial_dr.kinematics.jacobians import coordinate_frame_transform, jacobian, velocity_frame_transform
from inertial_dr.studies.cirsse130.closed_forms import det_closed_form, jacobian_3_9_in_6_closed_form, singular_angle, singular_configuration, singularities_at, singularity_factors
from inertial_dr.kinematics.dynamics import forward_dynamics, gravity, inverse_dynamics, mass_matrix
from inertial_dr.kinematics.poses import frame_pose, relative_pose
from inertial_dr.robots import Robot, default_urdf_path, load_robot

__version__ = "0.1.0"

__all__ = [
    "ConfigurationError",
    "InertialDRError",
    "ModelFileNotFoundError",
    "ResultFileNotFoundError",
    "NotSphericalWristError",
    "Robot",
    "ShapeError",
    "SimulationDivergedError",
    "SingularMatrixError",
    "URDFError",
    "UnknownFrameError",
    "UnstableGainWarning",
    "ViewerError",
    "approx_pseudo_inverse",
    "approx_pseudo_inverse_3_E",
    "approx_pseudo_inverse_fast",
    "approximation_error_bound",
    "attitude_error_matrix",
    "condition_number",
    "coordinate_frame_transform",
    "default_urdf_path",
    "det_closed_form",
    "equivalent_axis_angle",
    "forward_dynamics",
    "frame_pose",
    "generalized_inverse_error",
    "gravity",
    "inverse",
    "inverse_dynamics",
    "inverse_jacobian_3_E",
    "jacobian",
    "jacobian_3_9_in_6_closed_form",
    "load_robot",
    "manipulability",
    "mass_matrix",
    "pseudo_inverse",
    "relative_pose",
    "singular_angle",
    "singular_configuration",
    "singularities_at",
    "singularity_factors",
    "small_angle_vector",
    "velocity_frame_transform",
]

"""inertial_dr: inertial-space disturbance rejection for robot arms on moving bases.

One closed loop built from parts (robot, base, sensor, law, servo, plant, schedule), for the
report's cart + PUMA and for arms from example-robot-data; CIRSSE report #130 (1992) is one
study on it ([`inertial_dr.studies.cirsse130`][inertial_dr.studies.cirsse130]).

>>> import inertial_dr as idr
>>> result = idr.simulate(idr.Scenario(duration_s=0.5))   # the cart + PUMA, J‡, no disturbance
"""

from inertial_dr.bases.cart import CartBase
from inertial_dr.bases.disturbances import RandomSteps, Sampled, Sine, Step
from inertial_dr.control import JdaggerLaw, JddagLaw, KinematicLaw, PIDGains, law_by_name, step_function
from inertial_dr.core.errors import (
    ConfigurationError,
    InertialDRError,
    ModelFileNotFoundError,
    NotSphericalWristError,
    ResultFileNotFoundError,
    ShapeError,
    SimulationDivergedError,
    SingularMatrixError,
    UnknownFrameError,
    UnstableGainWarning,
    URDFError,
    ViewerError,
)
from inertial_dr.inverses import (
    approx_pseudo_inverse,
    approx_pseudo_inverse_3_E,
    approximation_error_bound,
    generalized_inverse_error,
    inverse,
    pseudo_inverse,
)
from inertial_dr.kinematics import (
    attitude_error_matrix,
    condition_number,
    coordinate_frame_transform,
    equivalent_axis_angle,
    forward_dynamics,
    frame_pose,
    gravity,
    inertial_error,
    inverse_dynamics,
    jacobian,
    manipulability,
    mass_matrix,
    relative_pose,
    small_angle_vector,
    velocity_frame_transform,
)
from inertial_dr.robots import FrameRoles, Robot, default_urdf_path, load_robot
from inertial_dr.sim import Scenario, Schedule, SensorModel, SimResult, simulate

__version__ = "0.3.0"

__all__ = [
    "CartBase", "ConfigurationError", "FrameRoles", "InertialDRError", "JdaggerLaw", "JddagLaw", "KinematicLaw",
    "ModelFileNotFoundError", "NotSphericalWristError", "PIDGains", "RandomSteps", "ResultFileNotFoundError",
    "Robot", "Sampled", "Scenario", "Schedule", "SensorModel", "ShapeError", "SimResult",
    "SimulationDivergedError", "Sine", "SingularMatrixError", "Step", "URDFError", "UnknownFrameError",
    "UnstableGainWarning", "ViewerError", "approx_pseudo_inverse", "approx_pseudo_inverse_3_E",
    "approximation_error_bound", "attitude_error_matrix", "condition_number", "coordinate_frame_transform",
    "default_urdf_path", "equivalent_axis_angle", "forward_dynamics", "frame_pose", "generalized_inverse_error",
    "gravity", "inertial_error", "inverse", "inverse_dynamics", "jacobian", "law_by_name", "load_robot",
    "manipulability", "mass_matrix", "pseudo_inverse", "relative_pose", "simulate", "small_angle_vector",
    "step_function", "velocity_frame_transform",
]

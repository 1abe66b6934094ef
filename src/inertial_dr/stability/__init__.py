"""Stability of the J‡ closed loop: the kinematic loop's closed forms ([`kinematic`][inertial_dr.stability.kinematic]), the
map table ([`maps`][inertial_dr.stability.maps]), the linearised multi-rate loop ([`linear_loop`][inertial_dr.stability.linear_loop]) and its
single-rate approximation ([`single_rate`][inertial_dr.stability.single_rate]), full-loop maps and boundaries
([`dynamic`][inertial_dr.stability.dynamic]), validation by simulation ([`validation`][inertial_dr.stability.validation]) and the whole analysis
([`analysis`][inertial_dr.stability.analysis])."""

from inertial_dr.stability.analysis import StabilityResults, analyse, save_results
from inertial_dr.stability.dynamic import boundary_cause, dynamic_boundary, dynamic_map
from inertial_dr.stability.kinematic import (
    T_LAW_S,
    GainChoice,
    analytic_boundary_kc,
    axis_offset,
    check_gain,
    choose_gain,
    closed_loop_matrix,
    closed_loop_system,
    disturbance_rotation,
    eigen_rotation,
    kinematic_boundary,
    kinematic_map,
    kinematic_radius,
    platform_rotation,
    rho,
    rho_eq_3_19,
    spectral_radius,
    unit_gain_matrices,
)
from inertial_dr.stability.linear_loop import LinearLoop, equilibrium_arm_pose, linearize_loop, linearize_plant
from inertial_dr.stability.maps import MARGINAL_TOL, STABLE_BELOW, StabilityMap, first_crossing, rows, stable_kc_range
from inertial_dr.stability.single_rate import single_rate_loop, single_rate_radius
from inertial_dr.stability.validation import (
    CLASSIFICATION_RULE,
    VALIDATION_DURATION_S,
    VALIDATION_RAMP_S,
    ValidationRuns,
    classify_run,
    ramped_offset,
    validate_by_simulation,
)

__all__ = [
    "CLASSIFICATION_RULE", "MARGINAL_TOL", "STABLE_BELOW", "T_LAW_S", "VALIDATION_DURATION_S", "VALIDATION_RAMP_S",
    "GainChoice", "LinearLoop", "StabilityMap", "StabilityResults", "ValidationRuns",
    "analyse", "analytic_boundary_kc", "axis_offset", "boundary_cause", "check_gain", "choose_gain",
    "classify_run", "closed_loop_matrix", "closed_loop_system", "disturbance_rotation", "dynamic_boundary",
    "dynamic_map", "eigen_rotation", "equilibrium_arm_pose", "first_crossing", "kinematic_boundary",
    "kinematic_map", "kinematic_radius", "linearize_loop", "linearize_plant", "platform_rotation", "ramped_offset",
    "rho", "rho_eq_3_19", "rows", "save_results", "single_rate_loop", "single_rate_radius", "spectral_radius",
    "stable_kc_range", "unit_gain_matrices", "validate_by_simulation",
]

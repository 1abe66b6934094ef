"""Table 2.2's maps for the cart + PUMA: ᵏJ⁻¹_{3,E}, ᵏJ†_{3,E} and ᵏJ‡_{3,E} at a configuration."""

from __future__ import annotations

from inertial_dr.control.laws import DEFAULT_SIGMA_MIN
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.inverses import approx_pseudo_inverse, inverse, pseudo_inverse
from inertial_dr.kinematics.jacobians import coordinate_frame_transform, jacobian, velocity_frame_transform
from inertial_dr.kinematics.poses import relative_pose

METHODS = ("inverse", "pseudo_inverse", "approx_pseudo_inverse")


def inverse_jacobian_3_E(robot, q, k="0", method: str = "approx_pseudo_inverse", sigma_min: float = DEFAULT_SIGMA_MIN):
    """ᵏJ⁻¹_{3,E}, ᵏJ†_{3,E} or ᵏJ‡_{3,E} at configuration ``q`` (the maps of Table 2.2).

    J‡ is computed where J is block-triangular, in frame 6 about the wrist centre, then
    moved to the end-effector and frame k as the report does (Section 2.4.3):
    ᵏJ‡_{3,E} = ⁶J‡_{3,9} (⁶Φ_{9,E})⁻¹ ⁶ₖ**R**. J⁻¹ and J† act on ᵏJ_{3,E} directly.
    """
    if method not in METHODS:
        raise ConfigurationError(f"unknown method {method!r}; expected one of {METHODS}")
    if method != "approx_pseudo_inverse":
        J = jacobian(robot, q, "3", "E", k)
        return inverse(J) if method == "inverse" else pseudo_inverse(J, sigma_min)
    J_3_9_in_6 = jacobian(robot, q, "3", "9", "6")
    T_6_E = relative_pose(robot, q, "6", "E")
    T_6_9 = relative_pose(robot, q, "6", "9")
    p_9_E_in_6 = T_6_E[:3, 3] - T_6_9[:3, 3]
    R_6_k = relative_pose(robot, q, "6", k)[:3, :3]
    Phi_inv = velocity_frame_transform(-p_9_E_in_6)
    return approx_pseudo_inverse(J_3_9_in_6, sigma_min) @ Phi_inv @ coordinate_frame_transform(R_6_k)

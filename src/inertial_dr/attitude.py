"""Attitude error (Section 3.4.1) and the equivalent axis/angle of Eq. 5.1."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .errors import ShapeError


def _rotation(R, name: str) -> np.ndarray:
    arr = np.asarray(R, dtype=float)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        raise ShapeError(f"{name} must be a finite 3×3 rotation matrix, got shape {arr.shape}")
    return arr


def attitude_error_matrix(R_0_E_desired, R_0_E) -> np.ndarray:
    """ΔR = ⁰_E R_d · ⁰_E R_kᵀ (Eq. 3.38): the rotation, in frame 0, from actual to desired."""
    return _rotation(R_0_E_desired, "R_0_E_desired") @ _rotation(R_0_E, "R_0_E").T


def small_angle_vector(dR) -> np.ndarray:
    """[ΔR(3,2), ΔR(1,3), ΔR(2,1)] (Eq. 3.40): the report's angular error, ≈ dφ for small angles."""
    dR = _rotation(dR, "dR")
    return np.array([dR[2, 1], dR[0, 2], dR[1, 0]])


def equivalent_axis_angle(dR) -> tuple[np.ndarray, float]:
    """(k, φ_e) with ΔR = exp(k̃ φ_e), 0 ≤ φ_e ≤ π (Eq. 5.1).

    Pinocchio's log3 is accurate near 0 and near π, where acos((tr − 1)/2) is not.
    At φ_e = 0 the axis is undefined and returned as [0, 0, 1].
    """
    w = pin.log3(_rotation(dR, "dR"))
    angle = float(np.linalg.norm(w))
    axis = w / angle if angle > 0.0 else np.array([0.0, 0.0, 1.0])
    return axis, angle

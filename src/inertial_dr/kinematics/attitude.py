"""Attitude error (Section 3.4.1) and the equivalent axis/angle of Eq. 5.1."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.core.errors import ShapeError


def _rotation(R, name: str) -> np.ndarray:
    arr = np.asarray(R, dtype=float)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        raise ShapeError(f"{name} must be a finite 3×3 rotation matrix, got shape {arr.shape}")
    return arr


def attitude_error_matrix(R_0_E_desired, R_0_E) -> np.ndarray:
    """ΔR = ⁰_E R_d · ⁰_E R_kᵀ (Eq. 3.38): the rotation, in frame 0, from actual to desired.

    Parameters
    ----------
    R_0_E_desired : array_like, shape (3, 3)
        Desired orientation of the end-effector E in frame 0.
    R_0_E : array_like, shape (3, 3)
        Actual orientation of E in frame 0.

    Returns
    -------
    numpy.ndarray, shape (3, 3)
        ΔR, with ΔR · R_0_E = R_0_E_desired.

    Raises
    ------
    ShapeError
        Either input is not a finite 3×3 matrix.
    """
    return _rotation(R_0_E_desired, "R_0_E_desired") @ _rotation(R_0_E, "R_0_E").T


def small_angle_vector(dR) -> np.ndarray:
    """[ΔR(3,2), ΔR(1,3), ΔR(2,1)] (Eq. 3.40): the report's angular error, ≈ dφ for small angles.

    Parameters
    ----------
    dR : array_like, shape (3, 3)
        An attitude error ΔR (see [`attitude_error_matrix`][inertial_dr.kinematics.attitude.attitude_error_matrix]).

    Returns
    -------
    numpy.ndarray, shape (3,)
        The small-angle rotation vector (rad; sin φ times the axis for a rotation by φ).

    Raises
    ------
    ShapeError
        ``dR`` is not a finite 3×3 matrix.
    """
    dR = _rotation(dR, "dR")
    return np.array([dR[2, 1], dR[0, 2], dR[1, 0]])


def equivalent_axis_angle(dR) -> tuple[np.ndarray, float]:
    """(k, φ_e) with ΔR = exp(k̃ φ_e), 0 ≤ φ_e ≤ π (Eq. 5.1).

    The angle is atan2(sin φ_e, cos φ_e) from the antisymmetric part and the trace: accurate to
    rounding for every angle (acos((tr − 1)/2) loses half the digits near 0 and π, and the norm
    of Pinocchio's log3 is off by up to ~1e-10 rad around φ_e ≈ π − 0.01). The axis, including
    its sign near π, comes from log3. At φ_e = 0 the axis is undefined and returned as [0, 0, 1].

    Parameters
    ----------
    dR : array_like, shape (3, 3)
        A rotation matrix (an attitude error ΔR).

    Returns
    -------
    axis : numpy.ndarray, shape (3,)
        Unit rotation axis k.
    angle : float
        Equivalent angle φ_e in rad, 0 ≤ φ_e ≤ π.

    Raises
    ------
    ShapeError
        ``dR`` is not a finite 3×3 matrix.
    """
    R = _rotation(dR, "dR")
    sin_phi = 0.5 * float(np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]))
    cos_phi = 0.5 * (float(np.trace(R)) - 1.0)
    angle = float(np.arctan2(sin_phi, cos_phi))
    w = pin.log3(R)
    norm_w = float(np.linalg.norm(w))
    axis = w / norm_w if angle > 0.0 and norm_w > 0.0 else np.array([0.0, 0.0, 1.0])
    return axis, angle


def rotation_angles(dR) -> np.ndarray:
    """Equivalent angles φ_e of a batch of rotations (..., 3, 3), vectorised.

    φ = atan2(|vee(R − Rᵀ)|/2, (tr R − 1)/2) is accurate near 0 and near π alike.

    Parameters
    ----------
    dR : array_like, shape (..., 3, 3)
        Rotation matrices.

    Returns
    -------
    numpy.ndarray, shape (...)
        Their equivalent angles φ_e in rad, in [0, π].

    Raises
    ------
    ShapeError
        The last two axes are not (3, 3).
    """
    dR = np.asarray(dR, dtype=float)
    if dR.shape[-2:] != (3, 3):
        raise ShapeError(f"dR must have shape (..., 3, 3), got {dR.shape}")
    vee = np.stack([dR[..., 2, 1] - dR[..., 1, 2], dR[..., 0, 2] - dR[..., 2, 0], dR[..., 1, 0] - dR[..., 0, 1]], -1)
    cos = (np.trace(dR, axis1=-2, axis2=-1) - 1.0) / 2.0
    return np.arctan2(np.linalg.norm(vee, axis=-1) / 2.0, cos)


def inertial_error(T_0_E_desired, T_0_E) -> np.ndarray:
    """⁰u_d − ⁰u_k of Eq. 3.37 with the angular part from ΔR (Eq. 3.40): [p_d − p; dφ].

    Parameters
    ----------
    T_0_E_desired : array_like, shape (4, 4)
        Desired pose of the end-effector E in frame 0 (homogeneous, metres).
    T_0_E : array_like, shape (4, 4)
        Actual (measured) pose of E in frame 0.

    Returns
    -------
    numpy.ndarray, shape (6,)
        Position error p_d − p (m, frame 0) followed by the small-angle vector of
        ΔR = R_d Rᵀ (rad, see [`small_angle_vector`][inertial_dr.kinematics.attitude.small_angle_vector]).

    Raises
    ------
    ShapeError
        Either pose is not 4×4.
    """
    Td = np.asarray(T_0_E_desired, dtype=float)
    T = np.asarray(T_0_E, dtype=float)
    if Td.shape != (4, 4) or T.shape != (4, 4):
        raise ShapeError(f"poses must be 4×4 homogeneous matrices, got {Td.shape} and {T.shape}")
    return inertial_error_unchecked(Td, T)


def inertial_error_unchecked(T_0_E_desired: np.ndarray, T_0_E: np.ndarray) -> np.ndarray:
    """[`inertial_error`][inertial_dr.kinematics.attitude.inertial_error] for float 4×4 arrays known to be valid (the laws call it every period).

    Parameters
    ----------
    T_0_E_desired : numpy.ndarray, shape (4, 4)
        Desired pose of E in frame 0 (float64, not checked).
    T_0_E : numpy.ndarray, shape (4, 4)
        Actual pose of E in frame 0 (float64, not checked).

    Returns
    -------
    numpy.ndarray, shape (6,)
        [p_d − p (m); small-angle vector of ΔR (rad)], as [`inertial_error`][inertial_dr.kinematics.attitude.inertial_error].
    """
    Td, T = T_0_E_desired, T_0_E
    dR = Td[:3, :3] @ T[:3, :3].T
    return np.array([Td[0, 3] - T[0, 3], Td[1, 3] - T[1, 3], Td[2, 3] - T[2, 3], dR[2, 1], dR[0, 2], dR[1, 0]])


def pose_residual(T_target: np.ndarray, T: np.ndarray) -> np.ndarray:
    """[p_t − p; log(R_t Rᵀ)]: the world-frame twist from T to T_target.

    Parameters
    ----------
    T_target, T : numpy.ndarray, shape (4, 4)
        Poses in frame 0.

    Returns
    -------
    numpy.ndarray, shape (6,)
        Position difference (m) and rotation vector (rad).
    """
    return np.concatenate([T_target[:3, 3] - T[:3, 3], pin.log3(T_target[:3, :3] @ T[:3, :3].T)])

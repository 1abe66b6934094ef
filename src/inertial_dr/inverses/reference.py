"""The three task-to-joint maps of Chapter 2: J⁻¹, the SVD pseudoinverse J† and the
approximate pseudoinverse J‡ (Section 2.3), for one matrix or a batch (..., 6, 6),
plus the approximation-error bounds of Section 2.4.2.
"""

from __future__ import annotations

import math

import numpy as np

from inertial_dr.core.errors import ConfigurationError, NotSphericalWristError, ShapeError, SingularMatrixError

#: Relative size of the upper-right block of J above which J‡ is refused.
WRIST_BLOCK_TOL = 1e-9


def _as_matrices(J, name: str = "J", square: int | None = None) -> np.ndarray:
    try:
        arr = np.asarray(J, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name} must be a numeric matrix: {exc}") from None
    if arr.ndim < 2:
        raise ShapeError(f"{name} must be a matrix or a batch of matrices, got shape {arr.shape}")
    if square is not None and arr.shape[-2:] != (square, square):
        raise ShapeError(f"{name} must have shape (..., {square}, {square}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError(f"{name} contains NaN or inf")
    return arr


def _check_sigma_min(sigma_min: float) -> float:
    try:
        s = float(sigma_min)
    except (TypeError, ValueError):
        s = math.nan
    if not np.isfinite(s) or s < 0.0:
        raise ConfigurationError(f"sigma_min must be a finite number >= 0, got {sigma_min!r}")
    return s


def inverse(J) -> np.ndarray:
    """J⁻¹ for a square matrix or batch; :class:`SingularMatrixError` at a singularity."""
    J = _as_matrices(J)
    if J.shape[-1] != J.shape[-2]:
        raise ShapeError(f"J must be square, got shape {J.shape}")
    s = np.linalg.svd(J, compute_uv=False)
    bad = s[..., -1] <= np.finfo(float).eps * J.shape[-1] * s[..., 0]
    if np.any(bad):
        raise SingularMatrixError(
            f"J is singular (smallest singular value {s[..., -1].min():.3g}); "
            "use pseudo_inverse or approx_pseudo_inverse"
        )
    return np.linalg.inv(J)


def pseudo_inverse(J, sigma_min: float = 0.0) -> np.ndarray:
    """J† = V Σ† Uᵀ (Eq. 2.22): singular values below ``sigma_min`` are treated as zero.

    With ``sigma_min = 0`` only exact zeros (to machine precision) are dropped.
    Works on any (m, n) matrix and on batches (..., m, n).
    """
    J = _as_matrices(J)
    sigma_min = _check_sigma_min(sigma_min)
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    cutoff = max(sigma_min, 0.0)
    floor = np.finfo(float).eps * max(J.shape[-2:]) * s[..., :1]
    keep = (s >= cutoff) & (s > floor)
    s_inv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
    return np.swapaxes(Vt, -1, -2) @ (s_inv[..., :, None] * np.swapaxes(U, -1, -2))


def wrist_blocks(J) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """B, D, E of Eq. 2.8 for ``J = [[B, 0], [D, E]]``; refuses a non-zero upper-right block."""
    J = _as_matrices(J, square=6)
    upper_right = np.abs(J[..., :3, 3:]).max(axis=(-2, -1))
    scale = np.maximum(np.abs(J).max(axis=(-2, -1)), 1.0)
    if np.any(upper_right > WRIST_BLOCK_TOL * scale):
        raise NotSphericalWristError(
            "J‡ needs a block lower-triangular Jacobian [[B, 0], [D, E]] (a spherical wrist, "
            f"velocity frame at the wrist centre, e.g. J_3_9); upper-right block has max |entry| "
            f"{upper_right.max():.3g}"
        )
    return J[..., :3, :3], J[..., 3:, :3], J[..., 3:, 3:]


def approx_pseudo_inverse(J, sigma_min: float = 0.0) -> np.ndarray:
    """J‡ = [[B†, 0], [-E† D B†, E†]] (Eq. 2.27): two 3×3 SVDs instead of one 6×6."""
    sigma_min = _check_sigma_min(sigma_min)
    B, D, E = wrist_blocks(J)
    B_pinv = pseudo_inverse(B, sigma_min)
    E_pinv = pseudo_inverse(E, sigma_min)
    out = np.zeros(np.broadcast_shapes(B.shape[:-2]) + (6, 6))
    out[..., :3, :3] = B_pinv
    out[..., 3:, :3] = -E_pinv @ D @ B_pinv
    out[..., 3:, 3:] = E_pinv
    return out


def generalized_inverse_error(J, J_inv) -> np.ndarray:
    """‖J J⁻ J − J‖₂ (Section 2.4.2): zero for any true generalized inverse."""
    J = _as_matrices(J)
    return np.linalg.norm(J @ np.asarray(J_inv) @ J - J, ord=2, axis=(-2, -1))


def approximation_error_bound(J, sigma_min: float = 0.0) -> np.ndarray:
    """The bound on ‖J J‡ J − J‖₂ that applies (Eq. 2.31–2.34).

    B and E are "nonsingular" when their smallest singular value is at least ``sigma_min``:

    * both nonsingular: 0 (Eq. 2.34)
    * B nonsingular, E singular: the largest singular value of E dropped by the threshold,
      which is at most ‖E‖₂ (Eq. 2.32)
    * E nonsingular, B singular: likewise for B, at most ‖B‖₂ (Eq. 2.33)
    * both singular: ‖J‖₂ (Eq. 2.31)

    For the one-sided cases we return the report's ‖E‖₂ and ‖B‖₂.
    """
    sigma_min = _check_sigma_min(sigma_min)
    B, D, E = wrist_blocks(J)
    sB = np.linalg.svd(B, compute_uv=False)
    sE = np.linalg.svd(E, compute_uv=False)
    # Exactly pseudo_inverse's keep rule for the smallest singular value, per matrix: "ok"
    # means B† B = I (resp. E E† = I), which is what Eq. 2.32–2.34 assume.
    eps3 = np.finfo(float).eps * 3
    B_ok = (sB[..., -1] >= sigma_min) & (sB[..., -1] > eps3 * sB[..., 0])
    E_ok = (sE[..., -1] >= sigma_min) & (sE[..., -1] > eps3 * sE[..., 0])
    normJ = np.linalg.norm(np.asarray(J, dtype=float), ord=2, axis=(-2, -1))
    return np.where(B_ok & E_ok, 0.0, np.where(B_ok, sE[..., 0], np.where(E_ok, sB[..., 0], normJ)))

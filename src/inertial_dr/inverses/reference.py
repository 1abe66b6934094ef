"""The three task-to-joint maps of Chapter 2 by their definitions: J⁻¹, the SVD pseudoinverse
J† and the approximate pseudoinverse J‡ (Section 2.3), for one matrix or a batch, plus the
approximation-error bounds of Section 2.4.2.

These are the oracles: plain numpy, written as the report writes them. The functions users
call (``inertial_dr.inverses.inverse``, ``pseudo_inverse``, ``approx_pseudo_inverse``) are
the fast ones in [`inertial_dr.inverses.dispatch`][inertial_dr.inverses.dispatch], which return these values and raise
these errors.
"""

from __future__ import annotations

import numpy as np

from inertial_dr.core.checks import check_number
from inertial_dr.core.errors import NotSphericalWristError, ShapeError, SingularMatrixError
from inertial_dr.core.linalg import keep_singular_values

#: Relative size of the upper-right block of J above which J‡ is refused.
WRIST_BLOCK_TOL = 1e-9


def _as_matrices(J, name: str = "J") -> np.ndarray:
    if np.iscomplexobj(J):
        raise ShapeError(f"{name} must be real, got complex values")
    try:
        arr = np.asarray(J, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name} must be a numeric matrix: {exc}") from None
    if arr.ndim < 2 or 0 in arr.shape[-2:]:
        raise ShapeError(f"{name} must be a matrix or a batch of matrices, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError(f"{name} contains NaN or inf")
    return arr


def check_sigma_min(sigma_min) -> float:
    """σ_min as a float.

    Parameters
    ----------
    sigma_min : float
        The threshold: a finite number ≥ 0, not a string.

    Returns
    -------
    float

    Raises
    ------
    ConfigurationError
        ``sigma_min`` is not a finite number ≥ 0.
    """
    return check_number(sigma_min, "sigma_min", minimum=0.0)


def inverse(J) -> np.ndarray:
    """J⁻¹ of a square matrix or a batch.

    Parameters
    ----------
    J : array_like, shape (..., n, n)

    Returns
    -------
    numpy.ndarray, shape (..., n, n)

    Raises
    ------
    ShapeError
        J is not a finite real (batch of) square matrix, or is out of scale: ‖J‖_F² is not a
        finite non-zero float (entries beyond about 1e±154), so no digit of J⁻¹ would survive.
    SingularMatrixError
        Some J is singular (zero, or its smallest singular value fails the keep rule of
        [`inertial_dr.core.linalg.keep_singular_values`][inertial_dr.core.linalg.keep_singular_values] (σ_min = 0), which is relative to
        its largest, so scale and conditioning are judged apart).
    """
    J = _as_matrices(J)
    if J.shape[-1] != J.shape[-2]:
        raise ShapeError(f"J must be square, got shape {J.shape}")
    _check_scale(J)
    s = np.linalg.svd(J, compute_uv=False)
    kept = keep_singular_values(s, 0.0, *J.shape[-2:])[..., -1]
    if not np.all(kept):
        worst = np.unravel_index(np.argmin(np.where(kept, np.inf, s[..., -1] / s[..., 0])), kept.shape)
        smallest, largest = s[worst][-1], s[worst][0]
        raise SingularMatrixError(
            f"J is singular (smallest singular value {smallest:.3g}, {smallest / largest:.3g} of the largest); "
            "use pseudo_inverse or approx_pseudo_inverse"
        )
    return np.linalg.inv(J)


def _check_scale(J: np.ndarray) -> None:
    """Refuse a J whose size ‖J‖_F² is not a finite, non-zero float (the compiled kernels' rule):
    beyond it the SVD and the inverse lose every digit, or overflow, whatever J's conditioning."""
    with np.errstate(over="ignore", under="ignore"):
        size2 = np.einsum("...ij,...ij->...", J, J)
    zero = ~np.any(J != 0, axis=(-2, -1))
    if np.any(zero):
        raise SingularMatrixError("J is singular (it is zero); use pseudo_inverse or approx_pseudo_inverse")
    bad = ~((size2 > 0) & np.isfinite(size2))
    if np.any(bad):
        largest = np.abs(J[np.unravel_index(np.argmax(bad), bad.shape)]).max()
        raise ShapeError(f"J is out of scale for an inverse: its largest |entry| is {largest:.3g}, and ||J||_F^2 "
                         "must be a finite non-zero float (entries within about 1e-154 to 1e+154); rescale J's units")


def pseudo_inverse(J, sigma_min: float = 0.0) -> np.ndarray:
    """J† = V Σ† Uᵀ (Eq. 2.22) with singular values below ``sigma_min`` treated as zero.

    With ``sigma_min = 0`` only values at machine-precision zero are dropped (the keep rule of
    [`inertial_dr.core.linalg.keep_singular_values`][inertial_dr.core.linalg.keep_singular_values]).

    Parameters
    ----------
    J : array_like, shape (..., m, n)
    sigma_min : float
        Threshold σ_min ≥ 0, in J's units.

    Returns
    -------
    numpy.ndarray, shape (..., n, m)

    Raises
    ------
    ShapeError
        J is not a finite real (batch of) matrix.
    ConfigurationError
        ``sigma_min`` is not a finite number ≥ 0.
    """
    J = _as_matrices(J)
    sigma_min = check_sigma_min(sigma_min)
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    keep = keep_singular_values(s, sigma_min, *J.shape[-2:])
    s_inv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
    return np.swapaxes(Vt, -1, -2) @ (s_inv[..., :, None] * np.swapaxes(U, -1, -2))


def wrist_blocks(J) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """B, D, E of Eq. 2.8 for ``J = [[B, 0], [D, E]]``, the last three columns being the wrist.

    Parameters
    ----------
    J : array_like, shape (..., 6, n), n ≥ 6
        A Jacobian whose velocity frame is at the centre of a spherical wrist (e.g. ⁶J_{3,9});
        n − 3 arm joints before the wrist (n = 7 for a 7-DOF arm).

    Returns
    -------
    B : numpy.ndarray, shape (..., 3, n - 3)
    D : numpy.ndarray, shape (..., 3, n - 3)
    E : numpy.ndarray, shape (..., 3, 3)

    Raises
    ------
    ShapeError
        J is not a finite real (batch of) 6×n matrix with n ≥ 6.
    NotSphericalWristError
        The upper-right 3×3 block is not zero (relative to ``WRIST_BLOCK_TOL`` · max(1, max|J|)).
    """
    J = _as_matrices(J)
    if J.shape[-2] != 6 or J.shape[-1] < 6:
        raise ShapeError(f"J must have shape (..., 6, n) with n >= 6, got {J.shape}")
    a = J.shape[-1] - 3  # arm columns before the wrist
    upper_right = np.abs(J[..., :3, a:]).max(axis=(-2, -1), initial=0.0)
    scale = np.maximum(np.abs(J).max(axis=(-2, -1), initial=0.0), 1.0)
    if np.any(upper_right > WRIST_BLOCK_TOL * scale):
        raise NotSphericalWristError(
            "J‡ needs a block lower-triangular Jacobian [[B, 0], [D, E]] (a spherical wrist, "
            f"velocity frame at the wrist centre, e.g. J_3_9); upper-right block has max |entry| "
            f"{upper_right.max():.3g}"
        )
    return J[..., :3, :a], J[..., 3:, :a], J[..., 3:, a:]


def approx_pseudo_inverse(J, sigma_min: float = 0.0) -> np.ndarray:
    """J‡ = [[B†, 0], [−E† D B†, E†]] (Eq. 2.27): the SVDs of the two blocks instead of one of J.

    Parameters
    ----------
    J : array_like, shape (..., 6, n), n ≥ 6
        Block lower-triangular ``[[B, 0], [D, E]]`` (see [`wrist_blocks`][inertial_dr.inverses.reference.wrist_blocks]).
    sigma_min : float
        Threshold σ_min ≥ 0 applied to B and E separately.

    Returns
    -------
    numpy.ndarray, shape (..., n, 6)

    Raises
    ------
    ShapeError, NotSphericalWristError
        As [`wrist_blocks`][inertial_dr.inverses.reference.wrist_blocks].
    ConfigurationError
        ``sigma_min`` is not a finite number ≥ 0.
    """
    sigma_min = check_sigma_min(sigma_min)
    B, D, E = wrist_blocks(J)
    a = B.shape[-1]
    B_pinv = pseudo_inverse(B, sigma_min)
    E_pinv = pseudo_inverse(E, sigma_min)
    out = np.zeros(B.shape[:-2] + (a + 3, 6))
    out[..., :a, :3] = B_pinv
    out[..., a:, :3] = -E_pinv @ D @ B_pinv
    out[..., a:, 3:] = E_pinv
    return out


def generalized_inverse_error(J, J_inv) -> np.ndarray:
    """‖J J⁻ J − J‖₂ (Section 2.4.2): zero for any true generalized inverse.

    Parameters
    ----------
    J : array_like, shape (..., m, n)
    J_inv : array_like, shape (..., n, m)

    Returns
    -------
    numpy.ndarray, shape (...)
    """
    J = _as_matrices(J)
    return np.linalg.norm(J @ np.asarray(J_inv) @ J - J, ord=2, axis=(-2, -1))


def approximation_error_bound(J, sigma_min: float = 0.0) -> np.ndarray:
    """The bound on ‖J J‡ J − J‖₂ that applies (Eq. 2.31–2.34), for a 6×6 J.

    B and E are "nonsingular" when the keep rule keeps all three of their singular values:

    * both nonsingular: 0 (Eq. 2.34)
    * B nonsingular, E singular: ‖E‖₂ (Eq. 2.32)
    * E nonsingular, B singular: ‖B‖₂ (Eq. 2.33)
    * both singular: ‖J‖₂ (Eq. 2.31)

    Parameters
    ----------
    J : array_like, shape (..., 6, 6)
    sigma_min : float
        Threshold σ_min ≥ 0.

    Returns
    -------
    numpy.ndarray, shape (...)

    Raises
    ------
    ShapeError
        J is not a finite (batch of) 6×6 matrix: for n > 6, B†B ≠ I and Eq. 2.32 does not hold.
    NotSphericalWristError, ConfigurationError
        As [`approx_pseudo_inverse`][inertial_dr.inverses.reference.approx_pseudo_inverse].
    """
    sigma_min = check_sigma_min(sigma_min)
    B, D, E = wrist_blocks(J)
    if B.shape[-1] != 3:
        raise ShapeError(f"the bounds of Eq. 2.31-2.34 are for a 6x6 J, got shape {np.shape(J)}")
    sB = np.linalg.svd(B, compute_uv=False)
    sE = np.linalg.svd(E, compute_uv=False)
    # "ok" means B† B = I (resp. E E† = I), which is what Eq. 2.32–2.34 assume.
    B_ok = keep_singular_values(sB, sigma_min, 3, 3).all(axis=-1)
    E_ok = keep_singular_values(sE, sigma_min, 3, 3).all(axis=-1)
    normJ = np.linalg.norm(np.asarray(J, dtype=float), ord=2, axis=(-2, -1))
    return np.where(B_ok & E_ok, 0.0, np.where(B_ok, sE[..., 0], np.where(E_ok, sB[..., 0], normJ)))


def pseudo_inverse_unchecked(J: np.ndarray, sigma_min: float) -> np.ndarray:
    """[`pseudo_inverse`][inertial_dr.inverses.reference.pseudo_inverse] without its input checks, for valid float input: the lean form
    that Table 2.2 and the benchmark time (the checks' cost is not the algorithm's).

    Parameters
    ----------
    J : numpy.ndarray, shape (..., m, n)
        Finite float matrices.
    sigma_min : float
        Threshold σ_min ≥ 0, already validated.

    Returns
    -------
    numpy.ndarray, shape (..., n, m)
    """
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    keep = keep_singular_values(s, sigma_min, *J.shape[-2:])
    s_inv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
    return np.swapaxes(Vt, -1, -2) @ (s_inv[..., :, None] * np.swapaxes(U, -1, -2))

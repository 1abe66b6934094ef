"""Compiled competitors for the J⁻¹ / J† / J‡ benchmark (numba): each method gets the same
compiler, so the ratios measure the algorithms, not the Python call overhead."""

from __future__ import annotations

import numpy as np
from numba import njit

from inertial_dr.inverses._kernels import _adjugate_inverse, compose_3_E, valid_wrist_jacobian

_jit = njit(cache=True, nogil=True)


@_jit
def lapack_inv(J):
    """J⁻¹ by LAPACK (LU), compiled."""
    return np.linalg.inv(J)


@_jit
def lapack_inv_batch(J):
    out = np.empty_like(J)
    for n in range(J.shape[0]):
        out[n] = np.linalg.inv(J[n])
    return out


@_jit
def svd_pinv(J, sigma_min):
    """J† = V Σ† Uᵀ, compiled. A deliberately lean competitor: the keep rule of
    ``inertial_dr.inverses.reference.pseudo_inverse`` (σ ≥ σ_min and σ above its machine-precision
    floor) is written out here because numba cannot call that numpy function."""
    U, s, Vt = np.linalg.svd(J)
    floor = 2.220446049250313e-16 * max(J.shape[0], J.shape[1]) * s[0]
    out = np.zeros((J.shape[1], J.shape[0]))
    for i in range(s.size):
        if s[i] >= sigma_min and s[i] > floor:
            inv = 1.0 / s[i]
            for r in range(J.shape[1]):
                vr = Vt[i, r] * inv
                for c in range(J.shape[0]):
                    out[r, c] += vr * U[c, i]
    return out


@_jit
def svd_pinv_batch(J, sigma_min):
    out = np.empty_like(J)
    for n in range(J.shape[0]):
        out[n] = svd_pinv(J[n], sigma_min)
    return out


@_jit
def _block_into(J, p, R, wrist_tol, X, Z, out):
    """ᵏJ⁻¹_{3,E} = ⁶J_{3,9}⁻¹ (⁶Φ_{9,E})⁻¹ ⁶ₖR by the block inverse; 1 if singular, 2 if invalid."""
    if not valid_wrist_jacobian(J, wrist_tol):
        return 2
    detB = J[0, 0] * (J[1, 1] * J[2, 2] - J[1, 2] * J[2, 1]) - J[0, 1] * (J[1, 0] * J[2, 2] - J[1, 2] * J[2, 0]) \
        + J[0, 2] * (J[1, 0] * J[2, 1] - J[1, 1] * J[2, 0])
    detE = J[3, 3] * (J[4, 4] * J[5, 5] - J[4, 5] * J[5, 4]) - J[3, 4] * (J[4, 3] * J[5, 5] - J[4, 5] * J[5, 3]) \
        + J[3, 5] * (J[4, 3] * J[5, 4] - J[4, 4] * J[5, 3])
    if detB == 0.0 or detE == 0.0:
        return 1
    _adjugate_inverse(J[0, 0], J[0, 1], J[0, 2], J[1, 0], J[1, 1], J[1, 2], J[2, 0], J[2, 1], J[2, 2], X)
    _adjugate_inverse(J[3, 3], J[3, 4], J[3, 5], J[4, 3], J[4, 4], J[4, 5], J[5, 3], J[5, 4], J[5, 5], Z)
    compose_3_E(J, p, R, X, Z, out)
    return 0


@_jit
def block_inv_3_E(J, p, R, wrist_tol, out):
    return _block_into(J, p, R, wrist_tol, np.empty((3, 3)), np.empty((3, 3)), out)


@_jit
def block_inv_3_E_batch(J, p, R, wrist_tol, out, codes):
    X = np.empty((3, 3))
    Z = np.empty((3, 3))
    for n in range(J.shape[0]):
        codes[n] = _block_into(J[n], p[n], R[n], wrist_tol, X, Z, out[n])

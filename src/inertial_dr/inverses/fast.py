"""Fast J‡ with the reference's values and errors: the closed form of both 3×3 blocks,
vectorised in numpy or compiled with numba (``_kernels``), and ᵏJ‡_{3,E} in one call."""

from __future__ import annotations

import math

import numpy as np

from inertial_dr.core.errors import ShapeError
from inertial_dr.inverses._compiled import (
    FAST_EIG_TOL,
    FAST_MARGIN,
    KERNELS,
    PARAMS,
    load_kernels,
    numba_available,
    resolve_backend,
)
from inertial_dr.inverses._compiled import kernel_params as _kernel_params
from inertial_dr.inverses.reference import approx_pseudo_inverse, check_sigma_min, wrist_blocks

# ------------------------------------------------------------------ fast J‡ (same values)
#
# J‡ in closed form: where both 3×3 blocks are certified well above the threshold, B† = B⁻¹
# and E† = E⁻¹ exactly, so J‡ is the block inverse, computed from adjugates. Every other
# matrix (a block at, near or below σ_min, or ill-conditioned) takes the reference SVD path,
# so the threshold decision is always the reference's.


def _certified_inv3(A: np.ndarray, s2: float) -> tuple[np.ndarray, np.ndarray]:
    """Adjugate inverses of a stack (n, 3, 3), and which are certified (see FAST_MARGIN).

    Certificate: G − cI is positive definite (all LDLᵀ pivots > 0) for G = AᵀA, which is
    λ_min(G) > c; Cholesky-type pivots are backward stable, so a pass is trustworthy.
    """
    a = [[A[:, i, j] for j in range(3)] for i in range(3)]
    g00 = a[0][0] * a[0][0] + a[1][0] * a[1][0] + a[2][0] * a[2][0]
    g01 = a[0][0] * a[0][1] + a[1][0] * a[1][1] + a[2][0] * a[2][1]
    g02 = a[0][0] * a[0][2] + a[1][0] * a[1][2] + a[2][0] * a[2][2]
    g11 = a[0][1] * a[0][1] + a[1][1] * a[1][1] + a[2][1] * a[2][1]
    g12 = a[0][1] * a[0][2] + a[1][1] * a[1][2] + a[2][1] * a[2][2]
    g22 = a[0][2] * a[0][2] + a[1][2] * a[1][2] + a[2][2] * a[2][2]
    c = s2 * (1.0 + FAST_MARGIN) + FAST_EIG_TOL * (g00 + g11 + g22)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        d1 = g00 - c
        l10, l20 = g01 / d1, g02 / d1
        d2 = g11 - c - l10 * g01
        e12 = g12 - l10 * g02
        d3 = g22 - c - l20 * g02 - e12 * e12 / d2
        ok = (d1 > 0.0) & (d2 > 0.0) & (d3 > 0.0)
        inv = np.empty(A.shape)
        # adj(A)[i, j] = cofactor C[j, i]
        for i in range(3):
            i1, i2 = (i + 1) % 3, (i + 2) % 3
            for j in range(3):
                j1, j2 = (j + 1) % 3, (j + 2) % 3
                inv[:, j, i] = a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1]
        det = a[0][0] * inv[:, 0, 0] + a[0][1] * inv[:, 1, 0] + a[0][2] * inv[:, 2, 0]
        inv /= det[:, None, None]
    return inv, ok


def approx_pseudo_inverse_fast(J, sigma_min: float = 0.0) -> np.ndarray:
    """The reference [`approx_pseudo_inverse`][inertial_dr.inverses.reference.approx_pseudo_inverse], vectorised
    in closed form in numpy: same values (to ~1e-15 at σ_min = 0.1) and the same errors.
    Matrices near the threshold, and 6×n ones with n > 6, use the reference.

    Parameters
    ----------
    J : array_like, shape (..., 6, n), n ≥ 6
    sigma_min : float
        Threshold σ_min ≥ 0.

    Returns
    -------
    numpy.ndarray, shape (..., n, 6)
    """
    sigma_min = check_sigma_min(sigma_min)
    B, D, E = wrist_blocks(J)
    if B.shape[-1] != 3:  # a 6×n J, n > 6: the closed form is for 3×3 blocks
        return approx_pseudo_inverse(J, sigma_min)
    batch = B.shape[:-2]
    B, D, E = (x.reshape(-1, 3, 3) for x in (B, D, E))
    B_inv, B_ok = _certified_inv3(B, sigma_min**2)
    E_inv, E_ok = _certified_inv3(E, sigma_min**2)
    out = np.zeros((B.shape[0], 6, 6))
    out[:, :3, :3] = B_inv
    out[:, 3:, 3:] = E_inv
    with np.errstate(invalid="ignore", over="ignore"):  # uncertified rows are replaced below
        out[:, 3:, :3] = -E_inv @ (D @ B_inv)
    slow = ~(B_ok & E_ok)
    if slow.any():
        J_flat = np.asarray(J, dtype=float).reshape(-1, 6, 6)
        out[slow] = approx_pseudo_inverse(J_flat[slow], sigma_min)
    return out.reshape(batch + (6, 6))


def frame_map_9_E(p_9_E_in_6, R_6_k=None) -> np.ndarray:
    """(⁶Φ_{9,E})⁻¹ ⁶ₖR = [[R, p̃R], [0, R]]: right-multiplying ⁶J‡_{3,9} by it gives ᵏJ‡_{3,E}
    (Section 2.4.3).

    Parameters
    ----------
    p_9_E_in_6 : array_like, shape (..., 3)
        Tool origin E relative to the wrist centre 9, in frame-6 coordinates (m).
    R_6_k : array_like, shape (..., 3, 3), optional
        Rotation of frame k in frame 6; None for k = 6 (identity).

    Returns
    -------
    numpy.ndarray, shape (..., 6, 6)
        The broadcast stack of maps.

    Raises
    ------
    ShapeError
        An input is not a finite real array of the stated shape.
    """
    p = _as_float_array(p_9_E_in_6, (3,), "p_9_E_in_6")
    R = np.broadcast_to(np.eye(3), p.shape[:-1] + (3, 3)) if R_6_k is None else _as_float_array(R_6_k, (3, 3), "R_6_k")
    batch = np.broadcast_shapes(p.shape[:-1], R.shape[:-2])
    p = np.broadcast_to(p, batch + (3,))
    R = np.broadcast_to(R, batch + (3, 3))
    x, y, z = (p[..., i, None] for i in range(3))
    out = np.zeros(batch + (6, 6))
    out[..., :3, :3] = R
    out[..., 3:, 3:] = R
    # rows of p̃ R
    out[..., 0, 3:] = y * R[..., 2, :] - z * R[..., 1, :]
    out[..., 1, 3:] = z * R[..., 0, :] - x * R[..., 2, :]
    out[..., 2, 3:] = x * R[..., 1, :] - y * R[..., 0, :]
    return out


def jddag_law_kernel(sigma_min: float):
    """The compiled J‡-law step and its parameters, for ``control.JddagLaw``.

    Parameters
    ----------
    sigma_min : float
        Threshold σ_min ≥ 0.

    Returns
    -------
    tuple or None
        (compiled step, its parameter array), or None when numba is not installed.

    Raises
    ------
    ConfigurationError
        ``sigma_min`` is not a finite number ≥ 0.
    """
    if not numba_available():
        return None
    return load_kernels()["law"], _kernel_params(check_sigma_min(sigma_min))


def _as_float_array(x, shape_tail: tuple, name: str) -> np.ndarray:
    """x as a C-contiguous finite float64 array of shape (..., *shape_tail), or ShapeError."""
    if type(x) is not np.ndarray or x.dtype != np.float64 or not x.flags.c_contiguous:
        if np.iscomplexobj(x):
            raise ShapeError(f"{name} must be real, got complex values")
        try:
            x = np.ascontiguousarray(x, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ShapeError(f"{name} must be numeric: {exc}") from None
    if x.shape[x.ndim - len(shape_tail) :] != shape_tail:
        raise ShapeError(f"{name} must have shape (..., {', '.join(map(str, shape_tail))}), got {x.shape}")
    if not np.isfinite(x).all():
        raise ShapeError(f"{name} contains NaN or inf")
    return x


_F64 = np.dtype(np.float64)
# R_6_k for k = 6. Only ever read, but left writable: numba compiles a second version of a
# kernel for read-only arrays.
_EYE3 = np.eye(3)


def approx_pseudo_inverse_3_E(J_3_9_in_6, p_9_E_in_6, R_6_k=None, sigma_min: float = 0.0, backend: str = "auto"):
    """ᵏJ‡_{3,E} = ⁶J‡_{3,9} (⁶Φ_{9,E})⁻¹ ⁶ₖR (Section 2.4.3), fast, for one configuration
    or a batch.

    Same values as ``approx_pseudo_inverse(J) @ velocity_frame_transform(-p) @
    coordinate_frame_transform(R)`` (to ~1e-13 relative) and the same errors. A singular value
    tied with σ_min to within rounding is left to the reference path, so the keep/drop decision
    is always its own.

    Parameters
    ----------
    J_3_9_in_6 : array_like, shape (..., 6, 6)
        Jacobian of the wrist centre 9 relative to the mount 3, in frame-6 coordinates.
    p_9_E_in_6 : array_like, shape (..., 3)
        Tool origin E relative to 9, in frame-6 coordinates (m).
    R_6_k : array_like, shape (..., 3, 3), optional
        Rotation of frame k in frame 6; None for k = 6.
    sigma_min : float
        Threshold σ_min ≥ 0.
    backend : {"auto", "numba", "numpy"}
        "numba": compiled closed form, including the singular region (one call costs about one
        ``np.linalg.inv``; blocks the closed form declines use LAPACK's SVD inside the kernel).
        "numpy": vectorised closed form where both blocks are above the threshold, SVD
        elsewhere. "auto": numba if installed.

    Returns
    -------
    numpy.ndarray, shape (..., 6, 6)
        ᵏJ‡_{3,E}, broadcast over the inputs' batch shapes.

    Raises
    ------
    ShapeError
        An array is not finite, real, or of the stated shape.
    ConfigurationError
        ``sigma_min`` is not a finite number ≥ 0, or ``backend`` is unknown.
    ImportError
        ``backend="numba"`` without numba installed.
    """
    # One configuration as float64 arrays, kernels loaded: nothing else to check (the
    # kernel itself checks finiteness and the block structure).
    if ((backend == "auto" or backend == "numba") and KERNELS and type(sigma_min) is float
            and type(J_3_9_in_6) is np.ndarray and type(p_9_E_in_6) is np.ndarray):
        params = PARAMS.get(sigma_min)
        R = _EYE3 if R_6_k is None else R_6_k
        if (
            params is not None
            and J_3_9_in_6.shape == (6, 6) and J_3_9_in_6.dtype is _F64
            and p_9_E_in_6.shape == (3,) and p_9_E_in_6.dtype is _F64
            and type(R) is np.ndarray and R.shape == (3, 3) and R.dtype is _F64
        ):
            out = np.empty((6, 6))
            if KERNELS["jddag_3_E"](J_3_9_in_6, p_9_E_in_6, R, params, out) < 2:
                return out
            # invalid input (the checked path raises its error) or a tie (the reference decides)
    return _approx_pseudo_inverse_3_E(J_3_9_in_6, p_9_E_in_6, R_6_k, sigma_min, backend)


def _approx_pseudo_inverse_3_E(J_3_9_in_6, p_9_E_in_6, R_6_k, sigma_min, backend):
    backend = resolve_backend(backend)
    J = _as_float_array(J_3_9_in_6, (6, 6), "J_3_9_in_6")
    p = _as_float_array(p_9_E_in_6, (3,), "p_9_E_in_6")
    R = _EYE3 if R_6_k is None else _as_float_array(R_6_k, (3, 3), "R_6_k")
    if type(sigma_min) is not float or not 0.0 <= sigma_min < math.inf:
        sigma_min = check_sigma_min(sigma_min)
    if backend == "numpy":
        if J.ndim == 2 and p.ndim == 1 and R.ndim == 2:
            # One matrix: numpy's per-call overhead makes the reference SVDs the cheaper route.
            return approx_pseudo_inverse(J, sigma_min) @ frame_map_9_E(p, R)
        return approx_pseudo_inverse_fast(J, sigma_min) @ frame_map_9_E(p, R)
    kernels = load_kernels()
    params = _kernel_params(sigma_min)
    if J.ndim == 2 and p.ndim == 1 and R.ndim == 2:
        out = np.empty((6, 6))
        if kernels["jddag_3_E"](J, p, R, params, out) >= 2:  # undecidable in the kernel, or invalid input
            return approx_pseudo_inverse(J, sigma_min) @ frame_map_9_E(p, R)
        return out
    shape = np.broadcast_shapes(J.shape[:-2], p.shape[:-1], R.shape[:-2])
    Jn = np.ascontiguousarray(np.broadcast_to(J, shape + (6, 6))).reshape(-1, 6, 6)
    pn = np.ascontiguousarray(np.broadcast_to(p, shape + (3,))).reshape(-1, 3)
    Rn = np.ascontiguousarray(np.broadcast_to(R, shape + (3, 3))).reshape(-1, 3, 3)
    out = np.empty(Jn.shape)
    codes = np.empty(Jn.shape[0], dtype=np.int64)
    kernels["jddag_3_E_batch"](Jn, pn, Rn, params, out, codes)
    slow = codes >= 2
    if slow.any():
        out[slow] = approx_pseudo_inverse(Jn[slow], sigma_min) @ frame_map_9_E(pn[slow], Rn[slow])
    return out.reshape(shape + (6, 6))


def jddag_law_batch(J0, R_0_6, p_9, p_E, R_0_3, T_meas, T_des, A, sigma_min: float):
    """Δθ_d of the J‡ law (Eq. 3.6) for N configurations at once: the batched form of the
    compiled law step behind ``control.JddagLaw`` (numba), from Pinocchio's outputs at (η0, θ).

    Parameters
    ----------
    J0 : ndarray, shape (N, 6, 6)
        Arm columns of the base-aligned Jacobian of the wrist centre (frame 9).
    R_0_6, R_0_3 : ndarray, shape (N, 3, 3)
        Rotations of the forearm (6) and mount (3) frames in frame 0.
    p_9, p_E : ndarray, shape (N, 3)
        Origins of the wrist centre and the tool in frame 0, m.
    T_meas, T_des : ndarray, shape (N, 4, 4)
        Measured and desired tool poses.
    A : ndarray, shape (N, 6, 6)
        ³₀R(η0) K_c of each member.
    sigma_min : float
        The threshold σ_min (validated).

    Returns
    -------
    out : ndarray, shape (N, 6)
        Δθ_d, valid where ``codes < 2``.
    codes : ndarray of int, shape (N,)
        The kernel's code per member (≥ 2: that member must take the reference path).
    """
    R_6_0 = np.swapaxes(R_0_6, -1, -2)
    J6 = np.empty(J0.shape)
    J6[:, :3] = R_6_0 @ J0[:, :3]
    J6[:, 3:] = R_6_0 @ J0[:, 3:]
    p = (R_6_0 @ (p_E - p_9)[..., None])[..., 0]
    R = np.ascontiguousarray(R_6_0 @ R_0_3)
    JD = np.empty(J0.shape)
    codes = np.empty(J0.shape[0], dtype=np.int64)
    load_kernels()["jddag_3_E_batch"](J6, np.ascontiguousarray(p), R, _kernel_params(check_sigma_min(sigma_min)),
                                      JD, codes)
    # e = [p_d − p; ΔR(3,2), ΔR(1,3), ΔR(2,1)] with ΔR = R_d Rᵀ (Eq. 3.37–3.40)
    dR = T_des[:, :3, :3] @ np.swapaxes(T_meas[:, :3, :3], -1, -2)
    e = np.concatenate([T_des[:, :3, 3] - T_meas[:, :3, 3], dR[:, [2, 0, 1], [1, 2, 0]]], axis=1)
    return (JD @ (A @ e[..., None]))[..., 0], codes

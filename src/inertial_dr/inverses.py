"""The three task-to-joint maps of Chapter 2: J⁻¹, the SVD pseudoinverse J† and the
approximate pseudoinverse J‡ (Section 2.3), for one matrix or a batch (..., 6, 6),
plus the approximation-error bounds of Section 2.4.2.
"""

from __future__ import annotations

import functools
import importlib.util
import math

import numpy as np

from .errors import ConfigurationError, NotSphericalWristError, ShapeError, SingularMatrixError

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


# ------------------------------------------------------------- the robot's J_{3,E}

METHODS = ("inverse", "pseudo_inverse", "approx_pseudo_inverse")


def inverse_jacobian_3_E(robot, q, k="0", method: str = "approx_pseudo_inverse", sigma_min: float = 0.1):
    """ᵏJ⁻¹_{3,E}, ᵏJ†_{3,E} or ᵏJ‡_{3,E} at configuration ``q`` (the maps of Table 2.2).

    J‡ is computed where J is block-triangular, in frame 6 about the wrist centre, then
    moved to the end-effector and frame k as the report does (Section 2.4.3):
    ᵏJ‡_{3,E} = ⁶J‡_{3,9} (⁶Φ_{9,E})⁻¹ ⁶ₖ**R**. J⁻¹ and J† act on ᵏJ_{3,E} directly.
    """
    from .kinematics import coordinate_frame_transform, jacobian, relative_pose, velocity_frame_transform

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


# ------------------------------------------------------------------ fast J‡ (same values)
#
# J‡ in closed form: where both 3×3 blocks are certified well above the threshold, B† = B⁻¹
# and E† = E⁻¹ exactly, so J‡ is the block inverse, computed from adjugates. Every other
# matrix (a block at, near or below σ_min, or ill-conditioned) takes the reference SVD path,
# so the threshold decision is always the reference's.

#: A block takes the closed form only if λ_min(BᵀB) > σ_min² (1 + FAST_MARGIN): far enough
#: above the threshold that rounding cannot flip the reference's keep/drop decision.
FAST_MARGIN = 1e-6
#: ... and every eigenvalue of BᵀB farther than FAST_EIG_TOL ‖B‖_F² from σ_min²: this covers
#: the closed-form eigenvalues' rounding error, and keeps the adjugate inverse's condition
#: number below ~3e3, so it agrees with the SVD to ~1e-12 relative.
FAST_EIG_TOL = 1e-7
#: A dropped (or kept) singular direction is used in closed form only if its estimated
#: error, eps ‖B‖_F³ / (λ (λ − λ_next)), is below FAST_VECTOR_TOL.
FAST_VECTOR_TOL = 1e-12

BACKENDS = ("auto", "numba", "numpy")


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
    """:func:`approx_pseudo_inverse`, vectorised in closed form; same values (to ~1e-15 at
    σ_min = 0.1) and the same errors. Matrices near the threshold use the reference."""
    sigma_min = _check_sigma_min(sigma_min)
    B, D, E = wrist_blocks(J)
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
    """(⁶Φ_{9,E})⁻¹ ⁶ₖR = [[R, p̃R], [0, R]] for stacks of p (..., 3) and R (..., 3, 3):
    right-multiplying ⁶J‡_{3,9} by it gives ᵏJ‡_{3,E} (Section 2.4.3)."""
    p = np.asarray(p_9_E_in_6, dtype=float)
    if p.shape[-1:] != (3,):
        raise ShapeError(f"p_9_E_in_6 must have shape (..., 3), got {p.shape}")
    R = np.broadcast_to(np.eye(3), p.shape[:-1] + (3, 3)) if R_6_k is None else np.asarray(R_6_k, dtype=float)
    if R.shape[-2:] != (3, 3):
        raise ShapeError(f"R_6_k must have shape (..., 3, 3), got {R.shape}")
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


_KERNELS: dict = {}


@functools.cache
def numba_available() -> bool:
    """True when the compiled J‡ kernels can be used (numba is an optional dependency)."""
    try:
        return importlib.util.find_spec("numba") is not None
    except (ImportError, ValueError):  # e.g. a module entry blocked in sys.modules
        return False


def _numba_kernels():
    """(single, batch) compiled kernels; imported (and compiled or loaded from numba's disk
    cache) on first use, so ``import inertial_dr`` does not pay for numba."""
    if not _KERNELS:
        try:
            from . import _jddag_kernels as k
        except ImportError:
            raise ImportError(
                "backend='numba' needs numba: pip install 'inertial_dr[fast]' (or use backend='numpy')"
            ) from None
        _KERNELS.update(single=k.jddag_3_E, batch=k.jddag_3_E_batch, law=k.jddag_law_step)
    return _KERNELS["single"], _KERNELS["batch"]


def jddag_law_kernel(sigma_min: float):
    """(compiled J‡-law step, its parameters) for ``control.JddagLaw``, or None without numba."""
    if not numba_available():
        return None
    _numba_kernels()
    return _KERNELS["law"], _kernel_params(_check_sigma_min(sigma_min))


def _as_float_array(x, shape_tail: tuple, name: str) -> np.ndarray:
    if type(x) is not np.ndarray or x.dtype != np.float64 or not x.flags.c_contiguous:
        try:
            x = np.ascontiguousarray(x, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ShapeError(f"{name} must be numeric: {exc}") from None
    if x.shape[x.ndim - len(shape_tail) :] != shape_tail:
        raise ShapeError(f"{name} must have shape (..., {', '.join(map(str, shape_tail))}), got {x.shape}")
    return x


_PARAMS: dict = {}  # σ_min → kernel parameter array, for validated σ_min only
_F64 = np.dtype(np.float64)
# R_6_k for k = 6. Only ever read, but left writable: numba compiles a second version of a
# kernel for read-only arrays.
_EYE3 = np.eye(3)


def _kernel_params(sigma_min: float) -> np.ndarray:
    params = _PARAMS.get(sigma_min)
    if params is None:
        if len(_PARAMS) > 256:
            _PARAMS.clear()
        params = _PARAMS[sigma_min] = np.array(
            [sigma_min * sigma_min, FAST_MARGIN, FAST_EIG_TOL, FAST_VECTOR_TOL, WRIST_BLOCK_TOL])
    return params


def approx_pseudo_inverse_3_E(J_3_9_in_6, p_9_E_in_6, R_6_k=None, sigma_min: float = 0.0, backend: str = "auto"):
    """ᵏJ‡_{3,E} = ⁶J‡_{3,9} (⁶Φ_{9,E})⁻¹ ⁶ₖR (Section 2.4.3), fast, for one configuration
    or a batch: ``J_3_9_in_6`` (..., 6, 6), ``p_9_E_in_6`` (..., 3), ``R_6_k`` (..., 3, 3) or
    None for k = 6.

    Same values as ``approx_pseudo_inverse(J) @ velocity_frame_transform(-p) @
    coordinate_frame_transform(R)`` (to ~1e-13 relative) and the same errors. ``backend``:
    "numba" (compiled closed form, including the singular region; one call costs about one
    ``np.linalg.inv``; blocks the closed form declines use LAPACK's SVD inside the kernel),
    "numpy" (vectorised closed form where both blocks are above the threshold, SVD
    elsewhere) or "auto" (numba if installed). A singular value tied with σ_min to within
    rounding is left to the reference path, so the keep/drop decision is always its own.
    """
    # One configuration as float64 arrays, kernels loaded: nothing else to check (the
    # kernel itself checks finiteness and the block structure).
    if ((backend == "auto" or backend == "numba") and _KERNELS and type(sigma_min) is float and type(J_3_9_in_6) is np.ndarray
            and type(p_9_E_in_6) is np.ndarray):
        params = _PARAMS.get(sigma_min)
        R = _EYE3 if R_6_k is None else R_6_k
        if (
            params is not None
            and J_3_9_in_6.shape == (6, 6) and J_3_9_in_6.dtype is _F64
            and p_9_E_in_6.shape == (3,) and p_9_E_in_6.dtype is _F64
            and type(R) is np.ndarray and R.shape == (3, 3) and R.dtype is _F64
        ):
            out = np.empty((6, 6))
            if _KERNELS["single"](J_3_9_in_6, p_9_E_in_6, R, params, out) >= 2:
                return approx_pseudo_inverse(J_3_9_in_6, sigma_min) @ frame_map_9_E(p_9_E_in_6, R)
            return out
    return _approx_pseudo_inverse_3_E(J_3_9_in_6, p_9_E_in_6, R_6_k, sigma_min, backend)


def _approx_pseudo_inverse_3_E(J_3_9_in_6, p_9_E_in_6, R_6_k, sigma_min, backend):
    if backend == "auto":
        backend = "numba" if numba_available() else "numpy"
    elif backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; expected one of {BACKENDS}")
    J = _as_float_array(J_3_9_in_6, (6, 6), "J_3_9_in_6")
    p = _as_float_array(p_9_E_in_6, (3,), "p_9_E_in_6")
    R = _EYE3 if R_6_k is None else _as_float_array(R_6_k, (3, 3), "R_6_k")
    if type(sigma_min) is not float or not 0.0 <= sigma_min < math.inf:
        sigma_min = _check_sigma_min(sigma_min)
    if backend == "numpy":
        if J.ndim == 2 and p.ndim == 1 and R.ndim == 2:
            # One matrix: numpy's per-call overhead makes the reference SVDs the cheaper route.
            return approx_pseudo_inverse(J, sigma_min) @ frame_map_9_E(p, R)
        return approx_pseudo_inverse_fast(J, sigma_min) @ frame_map_9_E(p, R)
    single, batch = _numba_kernels()
    params = _kernel_params(sigma_min)
    if J.ndim == 2 and p.ndim == 1 and R.ndim == 2:
        out = np.empty((6, 6))
        if single(J, p, R, params, out) >= 2:  # undecidable in the kernel, or invalid input
            return approx_pseudo_inverse(J, sigma_min) @ frame_map_9_E(p, R)
        return out
    shape = np.broadcast_shapes(J.shape[:-2], p.shape[:-1], R.shape[:-2])
    Jn = np.ascontiguousarray(np.broadcast_to(J, shape + (6, 6))).reshape(-1, 6, 6)
    pn = np.ascontiguousarray(np.broadcast_to(p, shape + (3,))).reshape(-1, 3)
    Rn = np.ascontiguousarray(np.broadcast_to(R, shape + (3, 3))).reshape(-1, 3, 3)
    out = np.empty(Jn.shape)
    codes = np.empty(Jn.shape[0], dtype=np.int64)
    batch(Jn, pn, Rn, params, out, codes)
    slow = codes >= 2
    if slow.any():
        out[slow] = approx_pseudo_inverse(Jn[slow], sigma_min) @ frame_map_9_E(pn[slow], Rn[slow])
    return out.reshape(shape + (6, 6))

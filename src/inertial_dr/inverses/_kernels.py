"""Compiled kernels behind [`inertial_dr.inverses.approx_pseudo_inverse_3_E`][inertial_dr.inverses.fast.approx_pseudo_inverse_3_E] (numba).

Plain scalar code: numba turns it into one machine-code routine, so a single J‡ costs a
few hundred floating-point operations instead of dozens of numpy calls. Imported lazily.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# The tolerances come in as arguments (``params``, built by ``fast._kernel_params``), not
# globals: numba freezes globals into its disk cache, which is not invalidated when the
# modules defining them (fast.py, core/linalg.py) change.
# params = [σ_min², margin, eig_tol, vec_tol, wrist_tol, rank_eps, svd_gap]
S2, MARGIN, EIG_TOL, VEC_TOL, WRIST_TOL, RANK_EPS, SVD_GAP = range(7)
_jit = njit(cache=True, nogil=True)


@_jit
def _adjugate_inverse(a00, a01, a02, a10, a11, a12, a20, a21, a22, out):
    c00 = a11 * a22 - a12 * a21
    c01 = a02 * a21 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c10 = a12 * a20 - a10 * a22
    c11 = a00 * a22 - a02 * a20
    c12 = a02 * a10 - a00 * a12
    c20 = a10 * a21 - a11 * a20
    c21 = a01 * a20 - a00 * a21
    c22 = a00 * a11 - a01 * a10
    inv_det = 1.0 / (a00 * c00 + a01 * c10 + a02 * c20)
    out[0, 0] = c00 * inv_det
    out[0, 1] = c01 * inv_det
    out[0, 2] = c02 * inv_det
    out[1, 0] = c10 * inv_det
    out[1, 1] = c11 * inv_det
    out[1, 2] = c12 * inv_det
    out[2, 0] = c20 * inv_det
    out[2, 1] = c21 * inv_det
    out[2, 2] = c22 * inv_det


@_jit
def _null_vector(m00, m01, m02, m11, m12, m22, v):
    """Unit vector spanning the null space of the rank-2 symmetric matrix M (the largest
    cross product of two of its rows); False if M has rank < 2."""
    x0, x1, x2 = m01 * m12 - m02 * m11, m02 * m01 - m00 * m12, m00 * m11 - m01 * m01
    y0, y1, y2 = m01 * m22 - m02 * m12, m02 * m02 - m00 * m22, m00 * m12 - m01 * m02
    z0, z1, z2 = m11 * m22 - m12 * m12, m12 * m02 - m01 * m22, m01 * m12 - m11 * m02
    nx, ny, nz = x0 * x0 + x1 * x1 + x2 * x2, y0 * y0 + y1 * y1 + y2 * y2, z0 * z0 + z1 * z1 + z2 * z2
    if nx >= ny and nx >= nz:
        n, v[0], v[1], v[2] = nx, x0, x1, x2
    elif ny >= nz:
        n, v[0], v[1], v[2] = ny, y0, y1, y2
    else:
        n, v[0], v[1], v[2] = nz, z0, z1, z2
    if not n > 0.0:
        return False
    n = 1.0 / math.sqrt(n)
    v[0] *= n
    v[1] *= n
    v[2] *= n
    return True


@_jit
def pinv3(J, r, s2, margin, eig_tol, vec_tol, out):
    """Thresholded pseudoinverse of the 3×3 block A = J[r:r+3, r:r+3] into ``out``, in
    closed form; False when the reference SVD must decide (see inverses.FAST_MARGIN).

    σ² are the eigenvalues of G = AᵀA. All kept: the adjugate inverse. Some dropped: from
    the isolated eigenvector (a cross product of rows of G − λI), A† is the inverse of a
    full-rank completion of the kept part minus that completion (no SVD iteration).
    """
    a00, a01, a02 = J[r, r], J[r, r + 1], J[r, r + 2]
    a10, a11, a12 = J[r + 1, r], J[r + 1, r + 1], J[r + 1, r + 2]
    a20, a21, a22 = J[r + 2, r], J[r + 2, r + 1], J[r + 2, r + 2]
    g00 = a00 * a00 + a10 * a10 + a20 * a20
    g01 = a00 * a01 + a10 * a11 + a20 * a21
    g02 = a00 * a02 + a10 * a12 + a20 * a22
    g11 = a01 * a01 + a11 * a11 + a21 * a21
    g12 = a01 * a02 + a11 * a12 + a21 * a22
    g22 = a02 * a02 + a12 * a12 + a22 * a22
    t = g00 + g11 + g22
    if t == 0.0:
        out[:, :] = 0.0
        return True
    c_hi = s2 * (1.0 + margin) + eig_tol * t
    c_lo = s2 * (1.0 - margin) - eig_tol * t
    # Common case first: G − c_hi I positive definite (LDLᵀ pivots, backward stable).
    d1 = g00 - c_hi
    if d1 > 0.0:
        l10 = g01 / d1
        l20 = g02 / d1
        d2 = g11 - c_hi - l10 * g01
        if d2 > 0.0:
            e12 = g12 - l10 * g02
            if (g22 - c_hi - l20 * g02 - e12 * e12 / d2) > 0.0:
                _adjugate_inverse(a00, a01, a02, a10, a11, a12, a20, a21, a22, out)
                return True
    # Eigenvalues of G (trigonometric closed form): isolated ones are accurate to ~eps·t.
    q = t / 3.0
    p1 = g01 * g01 + g02 * g02 + g12 * g12
    p = math.sqrt(((g00 - q) ** 2 + (g11 - q) ** 2 + (g22 - q) ** 2 + 2.0 * p1) / 6.0)
    if p == 0.0:
        lam1 = lam2 = lam3 = q
    else:
        b00, b11, b22 = (g00 - q) / p, (g11 - q) / p, (g22 - q) / p
        b01, b02, b12 = g01 / p, g02 / p, g12 / p
        det_b = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02)
        phi = math.acos(min(1.0, max(-1.0, 0.5 * det_b))) / 3.0
        lam1 = q + 2.0 * p * math.cos(phi)
        lam3 = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
        lam2 = 3.0 * q - lam1 - lam3
    n_keep = (lam1 > c_hi) + (lam2 > c_hi) + (lam3 > c_hi)
    n_drop = (lam1 < c_lo) + (lam2 < c_lo) + (lam3 < c_lo)
    if n_keep + n_drop != 3 or n_keep == 3:
        return False
    if n_keep == 0:
        out[:, :] = 0.0
        return True
    v = np.empty(3)
    sqrt_t = math.sqrt(t)
    if n_keep == 1:
        # A† = v1 (A v1)ᵀ / λ1; v1 must be well separated from the dropped pair.
        if vec_tol * lam1 * (lam1 - lam2) < 2.2e-16 * t * sqrt_t:
            return False
        if not _null_vector(g00 - lam1, g01, g02, g11 - lam1, g12, g22 - lam1, v):
            return False
        w0 = a00 * v[0] + a01 * v[1] + a02 * v[2]
        w1 = a10 * v[0] + a11 * v[1] + a12 * v[2]
        w2 = a20 * v[0] + a21 * v[1] + a22 * v[2]
        for i in range(3):
            out[i, 0] = v[i] * w0 / lam1
            out[i, 1] = v[i] * w1 / lam1
            out[i, 2] = v[i] * w2 / lam1
        return True
    # n_keep == 2: drop v3. Ã = A (I − v3 v3ᵀ) has range ⟂ u3; K = Ã + τ u3 v3ᵀ is
    # invertible with K⁻¹ = Ã† + v3 u3ᵀ / τ, so A† = Ã† = K⁻¹ − v3 u3ᵀ / τ.
    if vec_tol * lam2 * (lam2 - lam3) < 2.2e-16 * t * sqrt_t:
        return False
    if not _null_vector(g00 - lam3, g01, g02, g11 - lam3, g12, g22 - lam3, v):
        return False
    w0 = a00 * v[0] + a01 * v[1] + a02 * v[2]
    w1 = a10 * v[0] + a11 * v[1] + a12 * v[2]
    w2 = a20 * v[0] + a21 * v[1] + a22 * v[2]
    k00, k01, k02 = a00 - w0 * v[0], a01 - w0 * v[1], a02 - w0 * v[2]
    k10, k11, k12 = a10 - w1 * v[0], a11 - w1 * v[1], a12 - w1 * v[2]
    k20, k21, k22 = a20 - w2 * v[0], a21 - w2 * v[1], a22 - w2 * v[2]
    # u3: unit normal of the column space of Ã (largest cross product of two columns).
    x0, x1, x2 = k10 * k21 - k20 * k11, k20 * k01 - k00 * k21, k00 * k11 - k10 * k01
    y0, y1, y2 = k10 * k22 - k20 * k12, k20 * k02 - k00 * k22, k00 * k12 - k10 * k02
    z0, z1, z2 = k11 * k22 - k21 * k12, k21 * k02 - k01 * k22, k01 * k12 - k11 * k02
    nx, ny, nz = x0 * x0 + x1 * x1 + x2 * x2, y0 * y0 + y1 * y1 + y2 * y2, z0 * z0 + z1 * z1 + z2 * z2
    if nx >= ny and nx >= nz:
        n, u0, u1, u2 = nx, x0, x1, x2
    elif ny >= nz:
        n, u0, u1, u2 = ny, y0, y1, y2
    else:
        n, u0, u1, u2 = nz, z0, z1, z2
    if not n > 0.0:
        return False
    n = 1.0 / math.sqrt(n)
    u0, u1, u2 = u0 * n, u1 * n, u2 * n
    _adjugate_inverse(
        k00 + sqrt_t * u0 * v[0], k01 + sqrt_t * u0 * v[1], k02 + sqrt_t * u0 * v[2],
        k10 + sqrt_t * u1 * v[0], k11 + sqrt_t * u1 * v[1], k12 + sqrt_t * u1 * v[2],
        k20 + sqrt_t * u2 * v[0], k21 + sqrt_t * u2 * v[1], k22 + sqrt_t * u2 * v[2],
        out,
    )
    for i in range(3):
        out[i, 0] -= v[i] * u0 / sqrt_t
        out[i, 1] -= v[i] * u1 / sqrt_t
        out[i, 2] -= v[i] * u2 / sqrt_t
    return True


@_jit
def kept_count(S, sigma_min, dim, rank_eps):
    """How many of the decreasing singular values S of a matrix with max(m, n) = dim the keep
    rule of core.linalg.keep_singular_values keeps (s ≥ σ_min and s > rank_eps·dim·s_max;
    ``rank_eps`` is its RANK_EPS); −1 if one lies within rounding of σ_min or of that floor,
    where two SVD builds could decide apart (then the reference decides)."""
    floor = rank_eps * dim * S[0]
    tie = 64.0 * rank_eps * max(S[0], sigma_min)
    r = 0
    for k in range(S.size):
        if abs(S[k] - sigma_min) <= tie or (abs(S[k] - floor) <= tie and sigma_min <= S[k] + tie):
            return -1
        if S[k] >= sigma_min and S[k] > floor:
            r = k + 1
    return r


@_jit
def _svd_sum_into(U, S, Vt, r, out):
    """out = Σ_{k<r} v_k u_kᵀ / s_k."""
    out[:, :] = 0.0
    for k in range(r):
        inv = 1.0 / S[k]
        for i in range(out.shape[0]):
            vi = Vt[k, i] * inv
            for j in range(out.shape[1]):
                out[i, j] += vi * U[j, k]


@_jit
def pinv3_svd(J, r, s2, rank_eps, out):
    """The same thresholded pseudoinverse from LAPACK's SVD, for the blocks the closed form
    declines; False (reference path) at a tie (see `kept_count`)."""
    A = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            A[i, j] = J[r + i, r + j]
    U, S, Vt = np.linalg.svd(A)
    n_kept = kept_count(S, math.sqrt(s2), 3, rank_eps)
    if n_kept < 0:
        return False
    _svd_sum_into(U, S, Vt, n_kept, out)
    return True


@_jit
def valid_wrist_jacobian(J, wrist_tol):
    """Finite, and block lower-triangular as inverses.wrist_blocks requires."""
    scale = 1.0
    for i in range(6):
        for j in range(6):
            a = abs(J[i, j])
            if not math.isfinite(a):
                return False
            scale = max(scale, a)
    for i in range(3):
        for j in range(3, 6):
            if abs(J[i, j]) > wrist_tol * scale:
                return False
    return True


@_jit
def compose_3_E(J, p, R, X, Z, out):
    """``out`` = [[X, 0], [Y, Z]] [[R, P], [0, R]] with Y = −Z D X and P = p̃ R: the block
    generalised inverse of ⁶J_{3,9} moved to E and into frame k (Section 2.4.3)."""
    T = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            T[i, j] = J[3 + i, 0] * X[0, j] + J[3 + i, 1] * X[1, j] + J[3 + i, 2] * X[2, j]
    P = np.empty((3, 3))
    for j in range(3):
        P[0, j] = -p[2] * R[1, j] + p[1] * R[2, j]
        P[1, j] = p[2] * R[0, j] - p[0] * R[2, j]
        P[2, j] = -p[1] * R[0, j] + p[0] * R[1, j]
    for i in range(3):
        y0 = -(Z[i, 0] * T[0, 0] + Z[i, 1] * T[1, 0] + Z[i, 2] * T[2, 0])
        y1 = -(Z[i, 0] * T[0, 1] + Z[i, 1] * T[1, 1] + Z[i, 2] * T[2, 1])
        y2 = -(Z[i, 0] * T[0, 2] + Z[i, 1] * T[1, 2] + Z[i, 2] * T[2, 2])
        x0, x1, x2 = X[i, 0], X[i, 1], X[i, 2]
        for j in range(3):
            out[i, j] = x0 * R[0, j] + x1 * R[1, j] + x2 * R[2, j]
            out[i, 3 + j] = x0 * P[0, j] + x1 * P[1, j] + x2 * P[2, j]
            out[3 + i, j] = y0 * R[0, j] + y1 * R[1, j] + y2 * R[2, j]
            out[3 + i, 3 + j] = (
                y0 * P[0, j] + y1 * P[1, j] + y2 * P[2, j] + Z[i, 0] * R[0, j] + Z[i, 1] * R[1, j] + Z[i, 2] * R[2, j]
            )


@_jit
def _all_finite(A):
    for x in A.flat:
        if not math.isfinite(x):
            return False
    return True


@_jit
def block_pinvs(J, params, X, Z):
    """B† into X and E† into Z for a 6×6 ``J = [[B, 0], [D, E]]``. Returns 0 (closed form),
    1 (a block needed LAPACK's SVD), 2 (undecidable here: use the reference) or 3 (invalid
    input: the reference path raises its error)."""
    if not valid_wrist_jacobian(J, params[WRIST_TOL]):
        return 3
    s2, margin, eig_tol, vec_tol = params[S2], params[MARGIN], params[EIG_TOL], params[VEC_TOL]
    code = 0
    if not pinv3(J, 0, s2, margin, eig_tol, vec_tol, X):
        if not pinv3_svd(J, 0, s2, params[RANK_EPS], X):
            return 2
        code = 1
    if not pinv3(J, 3, s2, margin, eig_tol, vec_tol, Z):
        if not pinv3_svd(J, 3, s2, params[RANK_EPS], Z):
            return 2
        code = 1
    return code


@_jit
def _jddag_3_E_into(J, p, R, params, X, Z, out):
    """ᵏJ‡_{3,E} into ``out``; the code of `block_pinvs` (3 also for non-finite p, R).
    X, Z: 3×3 scratch."""
    if not (_all_finite(p) and _all_finite(R)):
        return 3
    code = block_pinvs(J, params, X, Z)
    if code < 2:
        compose_3_E(J, p, R, X, Z, out)
    return code


@_jit
def jddag_3_E(J, p, R, params, out):
    """One ᵏJ‡_{3,E}; ``params`` as built by ``fast._kernel_params``."""
    return _jddag_3_E_into(J, p, R, params, np.empty((3, 3)), np.empty((3, 3)), out)


@_jit
def jddag_3_E_batch(J, p, R, params, out, codes):
    X = np.empty((3, 3))
    Z = np.empty((3, 3))
    for n in range(J.shape[0]):
        codes[n] = _jddag_3_E_into(J[n], p[n], R[n], params, X, Z, out[n])


@_jit
def _jddag_into(J, params, X, Z, out):
    """J‡ = [[X, 0], [−Z D X, Z]] (Eq. 2.27) into ``out``; the code of `block_pinvs`."""
    code = block_pinvs(J, params, X, Z)
    if code >= 2:
        return code
    for i in range(3):
        for j in range(3):
            out[i, j] = X[i, j]
            out[i, 3 + j] = 0.0
            out[3 + i, 3 + j] = Z[i, j]
    for i in range(3):  # (−E† D) B†, in the reference's order
        zd0 = Z[i, 0] * J[3, 0] + Z[i, 1] * J[4, 0] + Z[i, 2] * J[5, 0]
        zd1 = Z[i, 0] * J[3, 1] + Z[i, 1] * J[4, 1] + Z[i, 2] * J[5, 1]
        zd2 = Z[i, 0] * J[3, 2] + Z[i, 1] * J[4, 2] + Z[i, 2] * J[5, 2]
        for j in range(3):
            out[3 + i, j] = -(zd0 * X[0, j] + zd1 * X[1, j] + zd2 * X[2, j])
    return code


@_jit
def jddag(J, params, out):
    """One J‡ of a 6×6 J into ``out``; the code of `block_pinvs`."""
    return _jddag_into(J, params, np.empty((3, 3)), np.empty((3, 3)), out)


@_jit
def jddag_batch(J, params, out, codes):
    X = np.empty((3, 3))
    Z = np.empty((3, 3))
    for n in range(J.shape[0]):
        codes[n] = _jddag_into(J[n], params, X, Z, out[n])


@_jit
def _certified_inverse_into(J, s2, margin, eig_tol, G, A, piv, out):
    """J⁻¹ (n×n) into ``out`` if every singular value of J is certified above the threshold:
    G − cI positive definite (Cholesky pivots of G = JᵀJ, backward stable) with
    c = σ_min² (1 + margin) + eig_tol ‖J‖_F², so J† = J⁻¹ and cond(J) < eig_tol^−½.
    Returns 0 (done) or 2 (not certified, or not finite: use the reference).
    G, A: n×n scratch; piv: n integers."""
    n = J.shape[0]
    t = 0.0
    for i in range(n):
        for j in range(i, n):
            acc = 0.0
            for k in range(n):
                acc += J[k, i] * J[k, j]
            G[i, j] = acc
        t += G[i, i]
    if not (t > 0.0 and math.isfinite(t)):
        return 2
    c = s2 * (1.0 + margin) + eig_tol * t
    for j in range(n):  # Cholesky of G − cI in the upper triangle: G = RᵀR
        d = G[j, j] - c
        for k in range(j):
            d -= G[k, j] * G[k, j]
        if not d > 0.0:
            return 2
        d = math.sqrt(d)
        G[j, j] = d
        for i in range(j + 1, n):
            acc = G[j, i]
            for k in range(j):
                acc -= G[k, j] * G[k, i]
            G[j, i] = acc / d
    # LU with partial pivoting (as LAPACK's getrf), then J⁻¹ = U⁻¹ L⁻¹ P column by column
    for i in range(n):
        for j in range(n):
            A[i, j] = J[i, j]
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[p, k]):
                p = i
        piv[k] = p
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            A[i, k] *= inv
            f = A[i, k]
            for j in range(k + 1, n):
                A[i, j] -= f * A[k, j]
    for i in range(n):
        for j in range(n):
            out[i, j] = 1.0 if i == j else 0.0
    for k in range(n):  # out = P I
        p = piv[k]
        if p != k:
            for j in range(n):
                out[k, j], out[p, j] = out[p, j], out[k, j]
    for j in range(n):
        for i in range(n):  # L y = b (unit lower)
            acc = out[i, j]
            for k in range(i):
                acc -= A[i, k] * out[k, j]
            out[i, j] = acc
        for i in range(n - 1, -1, -1):  # U x = y
            acc = out[i, j]
            for k in range(i + 1, n):
                acc -= A[i, k] * out[k, j]
            out[i, j] = acc / A[i, i]
    return 0


@_jit
def certified_inverse(J, params, out):
    """One J⁻¹ = J† of a square J into ``out``; 0 or 2 as `_certified_inverse_into`."""
    n = J.shape[0]
    return _certified_inverse_into(J, params[S2], params[MARGIN], params[EIG_TOL], np.empty((n, n)),
                                   np.empty((n, n)), np.empty(n, dtype=np.int64), out)


@_jit
def certified_inverse_batch(J, params, out, codes):
    n = J.shape[1]
    G, A, piv = np.empty((n, n)), np.empty((n, n)), np.empty(n, dtype=np.int64)
    for m in range(J.shape[0]):
        codes[m] = _certified_inverse_into(J[m], params[S2], params[MARGIN], params[EIG_TOL], G, A, piv, out[m])


@_jit
def _svd_pinv_into(J, s2, rank_eps, gap_tol, out):
    """J† from LAPACK's SVD, in the kernel. False (use the reference) at a tie (see
    `kept_count`), or where the smallest kept singular value, or its gap to the largest
    dropped one, is below gap_tol · s_max: there two SVD builds could give different J†."""
    U, S, Vt = np.linalg.svd(J)
    r = kept_count(S, math.sqrt(s2), max(J.shape[0], J.shape[1]), rank_eps)
    gap = gap_tol * S[0]
    if r < 0 or (r > 0 and (S[r - 1] < gap or (r < S.size and S[r - 1] - S[r] < gap))):
        return False
    _svd_sum_into(U, S, Vt, r, out)
    return True


@_jit
def _pinv_into(J, params, G, A, piv, out):
    """J† of a square J: 0 (certified J⁻¹), 1 (SVD in the kernel) or 2 (use the reference)."""
    if _certified_inverse_into(J, params[S2], params[MARGIN], params[EIG_TOL], G, A, piv, out) == 0:
        return 0
    if not _all_finite(J):
        return 2
    return 1 if _svd_pinv_into(J, params[S2], params[RANK_EPS], params[SVD_GAP], out) else 2


@_jit
def pseudo_inverse(J, params, out):
    """One thresholded J† of a square J into ``out``; the code of `_pinv_into`."""
    n = J.shape[0]
    return _pinv_into(J, params, np.empty((n, n)), np.empty((n, n)), np.empty(n, dtype=np.int64), out)


@_jit
def pseudo_inverse_batch(J, params, out, codes):
    n = J.shape[1]
    G, A, piv = np.empty((n, n)), np.empty((n, n)), np.empty(n, dtype=np.int64)
    for m in range(J.shape[0]):
        codes[m] = _pinv_into(J[m], params, G, A, piv, out[m])


@_jit
def jddag_law_step(J0, R_0_6, p_9, p_E, R_0_3, T_meas, T_des, A, params, J6, JD, out):
    """Δθ_d of the J‡ law (Eq. 3.6) in one compiled call, from Pinocchio's outputs at (η0, θ):
    J0 the arm columns of the base-aligned Jacobian of frame 9, the rotations R_0_6, R_0_3 and
    the origins of frames 9 and E; A = ³₀R(η0) K_c. J6, JD: 6×6 scratch. Returns the code of
    ``_jddag_3_E_into`` (≥ 2: the caller takes the reference path)."""
    # ⁶J_{3,9} = blockdiag(R_6_0) J0, ⁶p_{9,E} and ⁶₃R
    p = np.empty(3)
    R = np.empty((3, 3))
    for i in range(3):
        p[i] = R_0_6[0, i] * (p_E[0] - p_9[0]) + R_0_6[1, i] * (p_E[1] - p_9[1]) + R_0_6[2, i] * (p_E[2] - p_9[2])
        for j in range(3):
            R[i, j] = R_0_6[0, i] * R_0_3[0, j] + R_0_6[1, i] * R_0_3[1, j] + R_0_6[2, i] * R_0_3[2, j]
        for j in range(6):
            J6[i, j] = R_0_6[0, i] * J0[0, j] + R_0_6[1, i] * J0[1, j] + R_0_6[2, i] * J0[2, j]
            J6[3 + i, j] = R_0_6[0, i] * J0[3, j] + R_0_6[1, i] * J0[4, j] + R_0_6[2, i] * J0[5, j]
    code = _jddag_3_E_into(J6, p, R, params, np.empty((3, 3)), np.empty((3, 3)), JD)
    if code >= 2:
        return code
    # e = [p_d − p; ΔR(3,2), ΔR(1,3), ΔR(2,1)] with ΔR = R_d Rᵀ (Eq. 3.37–3.40)
    e = np.empty(6)
    for i in range(3):
        e[i] = T_des[i, 3] - T_meas[i, 3]
    e[3] = T_des[2, 0] * T_meas[1, 0] + T_des[2, 1] * T_meas[1, 1] + T_des[2, 2] * T_meas[1, 2]
    e[4] = T_des[0, 0] * T_meas[2, 0] + T_des[0, 1] * T_meas[2, 1] + T_des[0, 2] * T_meas[2, 2]
    e[5] = T_des[1, 0] * T_meas[0, 0] + T_des[1, 1] * T_meas[0, 1] + T_des[1, 2] * T_meas[0, 2]
    v = np.empty(6)
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += A[i, j] * e[j]
        v[i] = acc
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += JD[i, j] * v[j]
        out[i] = acc
    return code

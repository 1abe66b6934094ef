"""The J⁻¹, J†, J‡ that users call: the reference's values and errors
([`inertial_dr.inverses.reference`][inertial_dr.inverses.reference]), computed by compiled kernels (numba) or numpy's
vectorised closed form where those can decide, and by the reference everywhere else.

Agreement with the reference: at most 1e-12 · max(1, max|reference|) per entry (tested). A
kernel answers only where it can vouch for that: J⁻¹ (= J†) by LU where every singular value
is certified above σ_min and cond(J) < ~3e3; J† and J‡'s blocks by LAPACK's SVD inside the
kernel where no singular value ties with σ_min and kept and dropped ones are well apart; J‡'s
blocks in closed form where its error estimate is below 1e-12. Threshold ties,
ill-conditioned cases and every invalid input go to the reference itself, which therefore
also raises the errors.

The fast path for one matrix is a C-contiguous float64 numpy array of shape (6, 6) with a
Python float σ_min seen before; anything else (lists, other dtypes, batches, other shapes)
is converted and checked first, costing a few microseconds more.
"""

from __future__ import annotations

import numpy as np

from inertial_dr.core.errors import ConfigurationError, ShapeError
from inertial_dr.inverses import reference
from inertial_dr.inverses._compiled import KERNELS, PARAMS, kernel_params, load_kernels, resolve_backend
from inertial_dr.inverses.fast import approx_pseudo_inverse_fast

_F64 = np.dtype(np.float64)


def _fast_single(J, sigma_min) -> np.ndarray | None:
    """The kernels' parameters if J and σ_min can skip all conversion, else None."""
    if type(J) is np.ndarray and J.dtype is _F64 and J.shape == (6, 6) and type(sigma_min) is float:
        flags = J.flags  # read-only arrays would make numba compile another version
        if flags.c_contiguous and flags.writeable:
            return PARAMS.get(sigma_min)
    return None


def _as_6x6_stack(J) -> np.ndarray | None:
    """J as a C-contiguous float64 array (..., 6, 6), or None if J is anything else (then the
    reference handles it: other shapes, or raises its error)."""
    if type(J) is not np.ndarray or J.dtype != _F64:
        try:
            J = reference._as_matrices(J)
        except ShapeError:
            return None
    if J.ndim < 2 or J.shape[-2:] != (6, 6):
        return None
    return np.ascontiguousarray(J) if J.flags.writeable else np.array(J)


def _run(J: np.ndarray, single_kernel, batch_kernel, params: np.ndarray, fallback, ok_below: int) -> np.ndarray:
    """Kernel over a (..., 6, 6) stack; entries whose code is ≥ ``ok_below`` by ``fallback``."""
    if J.ndim == 2:
        out = np.empty((6, 6))
        return out if single_kernel(J, params, out) < ok_below else fallback(J)
    flat = J.reshape(-1, 6, 6)
    out = np.empty(flat.shape)
    codes = np.empty(flat.shape[0], dtype=np.int64)
    batch_kernel(flat, params, out, codes)
    slow = codes >= ok_below
    if slow.any():
        out[slow] = fallback(flat[slow])
    return out.reshape(J.shape)


def approx_pseudo_inverse(J, sigma_min: float = 0.0, backend: str = "auto") -> np.ndarray:
    """J‡ = [[B†, 0], [−E† D B†, E†]] (Eq. 2.27) for ``J = [[B, 0], [D, E]]``, fast.

    The values and errors of
    [`inertial_dr.inverses.reference.approx_pseudo_inverse`][inertial_dr.inverses.reference.approx_pseudo_inverse] (see the module docstring
    for the tolerance). 6×6 matrices use the compiled kernel (backend "numba": closed form,
    LAPACK's 3×3 SVD inside the kernel where the closed form declines) or numpy's vectorised
    closed form for batches (backend "numpy"); 6×n with n > 6 use the reference.

    Parameters
    ----------
    J : array_like, shape (..., 6, n), n ≥ 6
        Block lower-triangular, the last three columns being a spherical wrist's (e.g. ⁶J_{3,9}).
    sigma_min : float
        Threshold σ_min ≥ 0 applied to B and E separately.
    backend : {"auto", "numba", "numpy"}
        "auto": numba if installed.

    Returns
    -------
    numpy.ndarray, shape (..., n, 6)

    Raises
    ------
    ShapeError
        J is not a finite real (batch of) 6×n matrix, n ≥ 6.
    NotSphericalWristError
        J's upper-right block is not zero.
    ConfigurationError
        ``sigma_min`` is not a finite number ≥ 0, or ``backend`` is unknown.
    """
    if KERNELS and (backend == "auto" or backend == "numba"):
        params = _fast_single(J, sigma_min)
        if params is not None:
            out = np.empty((6, 6))
            return out if KERNELS["jddag"](J, params, out) < 2 else reference.approx_pseudo_inverse(J, sigma_min)
    backend = resolve_backend(backend)
    sigma_min = reference.check_sigma_min(sigma_min)
    stack = _as_6x6_stack(J)
    if stack is None or (backend == "numpy" and stack.ndim == 2):
        return reference.approx_pseudo_inverse(J, sigma_min)  # one matrix: the SVDs are cheaper in numpy
    if backend == "numpy":
        return approx_pseudo_inverse_fast(stack, sigma_min)
    k = load_kernels()
    return _run(stack, k["jddag"], k["jddag_batch"], kernel_params(sigma_min),
                lambda A: reference.approx_pseudo_inverse(A, sigma_min), 2)


def pseudo_inverse(J, sigma_min: float = 0.0, backend: str = "auto") -> np.ndarray:
    """J† = V Σ† Uᵀ (Eq. 2.22) with singular values below ``sigma_min`` treated as zero, fast.

    The values and errors of [`inertial_dr.inverses.reference.pseudo_inverse`][inertial_dr.inverses.reference.pseudo_inverse] (see the
    module docstring for the tolerance). With backend "numba", a 6×6 J whose singular values
    are all certified above the threshold (so J† = J⁻¹) is inverted by a compiled LU, and
    any other 6×6 J takes LAPACK's SVD inside the kernel unless a singular value ties with
    the threshold or kept and dropped values are closer than ``FAST_SVD_GAP`` · s_max; those,
    other shapes, and every J with backend "numpy" take the reference SVD.

    Parameters
    ----------
    J : array_like, shape (..., m, n)
    sigma_min : float
        Threshold σ_min ≥ 0, in J's units.
    backend : {"auto", "numba", "numpy"}
        "auto": numba if installed.

    Returns
    -------
    numpy.ndarray, shape (..., n, m)

    Raises
    ------
    ShapeError
        J is not a finite real (batch of) matrix.
    ConfigurationError
        ``sigma_min`` is not a finite number ≥ 0, or ``backend`` is unknown.
    """
    if KERNELS and (backend == "auto" or backend == "numba"):
        params = _fast_single(J, sigma_min)
        if params is not None:
            out = np.empty((6, 6))
            return out if KERNELS["pinv"](J, params, out) < 2 else reference.pseudo_inverse(J, sigma_min)
    backend = resolve_backend(backend)
    stack = _as_6x6_stack(J)
    if stack is None or backend == "numpy":
        return reference.pseudo_inverse(J, sigma_min)
    try:
        sigma_min = reference.check_sigma_min(sigma_min)
    except ConfigurationError:
        return reference.pseudo_inverse(J, sigma_min)  # raises J's error first, as the reference does
    k = load_kernels()
    return _run(stack, k["pinv"], k["pinv_batch"], kernel_params(sigma_min),
                lambda A: reference.pseudo_inverse(A, sigma_min), 2)


def inverse(J, backend: str = "auto") -> np.ndarray:
    """J⁻¹ of a square matrix or a batch, fast.

    The values and errors of [`inertial_dr.inverses.reference.inverse`][inertial_dr.inverses.reference.inverse] (see the module
    docstring for the tolerance). With backend "numba", a 6×6 J certified well-conditioned
    (cond(J) below ~3e3, hence not singular by the reference's rule) is inverted by a
    compiled LU; every other J, and every J with backend "numpy", takes the reference (SVD
    singularity test, then ``np.linalg.inv``).

    Parameters
    ----------
    J : array_like, shape (..., n, n)
    backend : {"auto", "numba", "numpy"}
        "auto": numba if installed.

    Returns
    -------
    numpy.ndarray, shape (..., n, n)

    Raises
    ------
    ShapeError
        J is not a finite real (batch of) square matrix.
    SingularMatrixError
        Some J is singular (see [`inertial_dr.inverses.reference.inverse`][inertial_dr.inverses.reference.inverse]).
    ConfigurationError
        ``backend`` is unknown.
    """
    if KERNELS and (backend == "auto" or backend == "numba"):
        params = _fast_single(J, 0.0)
        if params is not None:
            out = np.empty((6, 6))
            return out if KERNELS["inverse"](J, params, out) == 0 else reference.inverse(J)
    backend = resolve_backend(backend)
    stack = _as_6x6_stack(J)
    if stack is None or backend == "numpy":
        return reference.inverse(J)
    k = load_kernels()
    return _run(stack, k["inverse"], k["inverse_batch"], kernel_params(0.0), reference.inverse, 1)

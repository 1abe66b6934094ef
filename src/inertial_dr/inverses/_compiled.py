"""Plumbing of the compiled kernels (``_kernels``, numba): whether numba is there, the backend
choice, loading the kernels on first use, and the parameter arrays that carry the
tolerances into them."""

from __future__ import annotations

import functools
import importlib.util
import sys
from pathlib import Path

import numpy as np

from inertial_dr.core.checks import check_choice
from inertial_dr.core.linalg import RANK_EPS
from inertial_dr.inverses.reference import WRIST_BLOCK_TOL

#: A block takes the closed form only if λ_min(BᵀB) > σ_min² (1 + FAST_MARGIN): far enough
#: above the threshold that rounding cannot flip the reference's keep/drop decision.
FAST_MARGIN = 1e-6
#: ... and every eigenvalue of BᵀB farther than FAST_EIG_TOL ‖B‖_F² from σ_min²: this covers
#: the closed-form eigenvalues' rounding error, and keeps the inverse's condition number
#: below FAST_EIG_TOL^−½ ≈ 3e3, so it agrees with the SVD to ~1e-12 relative.
FAST_EIG_TOL = 1e-7
#: A dropped (or kept) singular direction is used in closed form only if its estimated
#: error, eps ‖B‖_F³ / (λ (λ − λ_next)), is below FAST_VECTOR_TOL.
FAST_VECTOR_TOL = 1e-12

#: J† by the kernel's own SVD only if the smallest kept singular value, and its gap to the
#: largest dropped one, are at least FAST_SVD_GAP · s_max: J† then agrees with the
#: reference's SVD to ~1e-12 relative whichever LAPACK build computed either.
FAST_SVD_GAP = 1e-3

BACKENDS = ("auto", "numba", "numpy")

#: name → compiled kernel, filled on first use (empty: not loaded yet).
KERNELS: dict = {}
#: σ_min → kernel parameter array, for validated σ_min only.
PARAMS: dict = {}


@functools.cache
def numba_available() -> bool:
    """True when the compiled kernels can be used (numba is an optional dependency).

    Returns
    -------
    bool
    """
    try:
        return importlib.util.find_spec("numba") is not None
    except (ImportError, ValueError):  # e.g. a module entry blocked in sys.modules
        return False


def load_kernels() -> dict:
    """`KERNELS`, imported (compiled, or loaded from numba's disk cache) on first use, so
    ``import inertial_dr`` does not pay for numba."""
    if not KERNELS:
        try:
            from inertial_dr.inverses import _kernels as k
        except ImportError:
            raise ImportError(
                "backend='numba' needs numba, a dependency of inertial_dr: pip install numba "
                "(or use backend='numpy')"
            ) from None
        # numba compiles on the first call and writes an index per kernel into its cache
        # folder; with none there for this Python the build takes seconds, so say why.
        cache = Path(k.jddag_3_E.stats.cache_path)
        if not any(cache.glob(f"_kernels.*.py{sys.version_info[0]}{sys.version_info[1]}.nbi")):
            print("inertial_dr: compiling J‡ kernels (first run only, ~20 s)", file=sys.stderr, flush=True)
        KERNELS.update(
            jddag_3_E=k.jddag_3_E, jddag_3_E_batch=k.jddag_3_E_batch, law=k.jddag_law_step,
            jddag=k.jddag, jddag_batch=k.jddag_batch,
            inverse=k.certified_inverse, inverse_batch=k.certified_inverse_batch,
            pinv=k.pseudo_inverse, pinv_batch=k.pseudo_inverse_batch,
        )
    return KERNELS


def resolve_backend(backend: str) -> str:
    """"numba" or "numpy" for a backend name ("auto": numba if installed).

    Raises
    ------
    ConfigurationError
        ``backend`` is not one of `BACKENDS`.
    """
    check_choice(backend, BACKENDS, "backend")
    if backend == "auto":
        return "numba" if numba_available() else "numpy"
    return backend


def kernel_params(sigma_min: float) -> np.ndarray:
    """The kernels' ``params`` for a validated σ_min: [σ_min², margin, eig_tol, vec_tol,
    wrist_tol, rank_eps, svd_gap] (indices named in ``_kernels``)."""
    params = PARAMS.get(sigma_min)
    if params is None:
        if len(PARAMS) > 256:
            PARAMS.clear()
        params = PARAMS[sigma_min] = np.array(
            [sigma_min * sigma_min, FAST_MARGIN, FAST_EIG_TOL, FAST_VECTOR_TOL, WRIST_BLOCK_TOL, RANK_EPS, FAST_SVD_GAP])
    return params

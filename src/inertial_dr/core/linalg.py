"""Small linear algebra shared across the toolkit: the one rule that decides which singular
values a thresholded SVD keeps (J†, J⁻¹'s singularity test, the J‡ error bounds, kernels)."""

from __future__ import annotations

import numpy as np

#: Machine-precision floor of the keep rule: s counts as zero when s ≤ RANK_EPS·max(m, n)·s_max
#: (numpy's ``matrix_rank`` default). Compiled kernels get it as a parameter, not a global, so
#: their disk cache cannot hold a stale copy.
RANK_EPS = float(np.finfo(np.float64).eps)


def keep_singular_values(s, sigma_min: float, m: int, n: int) -> np.ndarray:
    """Which singular values of an (m, n) matrix a thresholded pseudoinverse keeps.

    s is kept if ``s >= sigma_min`` and ``s > RANK_EPS * max(m, n) * s_max``.

    Parameters
    ----------
    s : array_like, shape (..., k)
        Singular values of one matrix or a batch, in decreasing order along the last axis (as
        ``np.linalg.svd`` returns them), so ``s[..., 0]`` is s_max.
    sigma_min : float
        Threshold σ_min ≥ 0 (same units as s); already validated by the caller.
    m, n : int
        Shape of the matrix the values came from.

    Returns
    -------
    numpy.ndarray of bool, shape (..., k)
    """
    s = np.asarray(s, dtype=float)
    return (s >= sigma_min) & (s > RANK_EPS * max(m, n) * s[..., :1])

"""Scalar measures of a Jacobian: manipulability and condition number (Section 2.2)."""

from __future__ import annotations

import math

import numpy as np


def manipulability(J) -> float:
    """Yoshikawa's measure: the product of the singular values, sqrt(det(J Jᵀ)) for a wide J
    (sqrt(det(Jᵀ J)) for a tall one). For square J it is |det J|: Eq. 2.18 omits the absolute value.

    Parameters
    ----------
    J : array_like, shape (m, n)
        A Jacobian.

    Returns
    -------
    float
        The product of J's singular values (≥ 0; 0 at a singularity).
    """
    J = np.asarray(J, dtype=float)
    return float(np.prod(np.linalg.svd(J, compute_uv=False)))


def condition_number(J) -> float:
    """σ1/σm (Eq. 2.17); inf at a singularity.

    Parameters
    ----------
    J : array_like, shape (m, n)
        A Jacobian.

    Returns
    -------
    float
        Largest over smallest singular value (≥ 1), or inf when the smallest is 0.
    """
    s = np.linalg.svd(np.asarray(J, dtype=float), compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else math.inf

"""J⁻¹, J† and J‡ (Chapter 2) for one matrix or a batch, their error bounds, and the fast J‡."""

from inertial_dr.inverses.fast import approx_pseudo_inverse_3_E, approx_pseudo_inverse_fast, numba_available
from inertial_dr.inverses.reference import (
    approx_pseudo_inverse,
    approximation_error_bound,
    generalized_inverse_error,
    inverse,
    pseudo_inverse,
    wrist_blocks,
)

__all__ = [
    "approx_pseudo_inverse", "approx_pseudo_inverse_3_E", "approx_pseudo_inverse_fast", "approximation_error_bound",
    "generalized_inverse_error", "inverse", "numba_available", "pseudo_inverse", "wrist_blocks",
]

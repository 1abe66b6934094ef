"""J⁻¹, J† and J‡ (Chapter 2) for one matrix or a batch, their error bounds, and ᵏJ‡_{3,E}.

``inverse``, ``pseudo_inverse`` and ``approx_pseudo_inverse`` here are the fast ones
([`dispatch`][inertial_dr.inverses.dispatch]); the definitions they are tested against keep the
same names in [`inertial_dr.inverses.reference`][inertial_dr.inverses.reference].
"""

from inertial_dr.inverses import reference
from inertial_dr.inverses._compiled import numba_available
from inertial_dr.inverses.dispatch import approx_pseudo_inverse, inverse, pseudo_inverse
from inertial_dr.inverses.fast import approx_pseudo_inverse_3_E, approx_pseudo_inverse_fast
from inertial_dr.inverses.reference import approximation_error_bound, generalized_inverse_error, wrist_blocks

__all__ = [
    "approx_pseudo_inverse", "approx_pseudo_inverse_3_E", "approx_pseudo_inverse_fast", "approximation_error_bound",
    "generalized_inverse_error", "inverse", "numba_available", "pseudo_inverse", "reference", "wrist_blocks",
]

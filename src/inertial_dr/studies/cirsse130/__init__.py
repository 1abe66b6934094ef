"""CIRSSE report #130 (1992) as one study on the toolkit: the cart + PUMA model (Table 2.1, the
AKB inertials, the nominal pose), the closed forms of Chapter 2, the Chapter 5 cases, the
Chapter 2 sweeps and the REPORT.md writer."""

from inertial_dr.studies.cirsse130.closed_forms import (
    SINGULAR_JOINT,
    SINGULARITIES,
    det_closed_form,
    jacobian_3_9_in_6_closed_form,
    singular_angle,
    singular_configuration,
    singularities_at,
    singularity_factors,
)
from inertial_dr.studies.cirsse130.inverse_maps import inverse_jacobian_3_E

__all__ = ["SINGULARITIES", "SINGULAR_JOINT", "det_closed_form", "inverse_jacobian_3_E",
           "jacobian_3_9_in_6_closed_form", "singular_angle", "singular_configuration", "singularities_at",
           "singularity_factors"]

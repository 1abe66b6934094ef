"""Eq. 3.6 with a damped least-squares inverse whose damping is scheduled from the smallest
singular value σₙ of J (Chiaverini, Siciliano & Egeland 1994, Eq. 14; after Maciejewski &
Klein 1988):

    λ² = 0                          if σₙ ≥ ε
    λ² = (1 − (σₙ/ε)²) λ_max²       otherwise

so the law is the exact inverse away from singularities and damps only inside a region of
width ε around them; λ² is continuous in σₙ, so Δθ_d is continuous through the region's edge.
Chiaverini et al. estimate σₙ recursively; here it is the SVD's exact value. ε defaults to the
report's σ_min, so the damped region is where J‡/J† would truncate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from inertial_dr.control.laws.base import DEFAULT_SIGMA_MIN, KinematicLaw
from inertial_dr.control.laws.dls import damped_inverse
from inertial_dr.control.laws.mount import MountJacobianLaw
from inertial_dr.core.checks import check_number
from inertial_dr.robots import Robot


def scheduled_damping(sigma_n: float, epsilon: float, damping_max: float) -> float:
    """λ for the smallest singular value σₙ: λ_max √(1 − (σₙ/ε)²) inside σₙ < ε, else 0.

    Parameters
    ----------
    sigma_n : float
        Smallest singular value of J.
    epsilon : float
        Width ε > 0 of the damped region.
    damping_max : float
        λ_max, the damping at σₙ = 0.

    Returns
    -------
    float
    """
    if sigma_n >= epsilon:
        return 0.0
    return damping_max * float(np.sqrt(1.0 - (sigma_n / epsilon) ** 2))


@dataclass(frozen=True, eq=False)
class VariableDlsLaw(KinematicLaw):
    """Eq. 3.6 with DLS whose λ grows as σₙ falls below ε.

    Parameters
    ----------
    Kc, sigma_min
        As [`KinematicLaw`][inertial_dr.control.laws.base.KinematicLaw] (σ_min is not used).
    epsilon : float
        Width of the damped region ε > 0 (σₙ below it is damped).
    damping_max : float
        λ_max ≥ 0, the damping at σₙ = 0.
    """

    epsilon: float = DEFAULT_SIGMA_MIN
    damping_max: float = 0.1
    name: ClassVar[str] = "dls_variable"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "epsilon", check_number(self.epsilon, "epsilon", positive=True))
        object.__setattr__(self, "damping_max", check_number(self.damping_max, "damping_max", minimum=0.0))

    def bind(self, robot: Robot, q_nominal, T_0_E_desired) -> "BoundVariableDls":
        return BoundVariableDls(self, robot, q_nominal, T_0_E_desired)

    def describe(self) -> dict:
        return {**super().describe(), "epsilon": self.epsilon, "damping_max": self.damping_max}


class BoundVariableDls(MountJacobianLaw):
    """[`VariableDlsLaw`][inertial_dr.control.laws.dls_variable.VariableDlsLaw] bound to a robot (made by its ``bind``).

    Parameters
    ----------
    law : VariableDlsLaw
    robot, q_nominal, T_0_E_desired
        As [`BoundLaw`][inertial_dr.control.laws.base.BoundLaw].
    """

    def jacobian_inverse(self, theta):
        """DLS of ᵐJ_{m,E}(η0, θ) with λ from its smallest singular value (σₙ = 0 for
        fewer joints than rows).

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates.

        Returns
        -------
        numpy.ndarray, shape (n_arm, 6)
        """
        J = self.mount_jacobian(theta)
        sigma = np.linalg.svd(J, compute_uv=False)
        sigma_n = float(sigma[-1]) if J.shape[1] >= J.shape[0] else 0.0  # fewer joints than rows: rank-deficient
        return damped_inverse(J, scheduled_damping(sigma_n, self.law.epsilon, self.law.damping_max))

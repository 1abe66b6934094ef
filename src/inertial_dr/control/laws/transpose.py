"""Eq. 3.6 with the Jacobian transpose (the report's future-research item 4; Wolovich & Elliott
1984): the inertial error, scaled by K_c, is read as a "force-like" wrench on the tool and mapped
to the joints through Jᵀ,

    Δθ_d = α ᵐJᵀ ᵐ₀R K_c (⁰u_d − ⁰u_k).

As a *kinematic* law Jᵀ's output is taken as a joint displacement (not a torque), so it slots
into the same servo: this is the choice the report's item leaves open. Along the i-th singular
direction the loop gain is α σᵢ²; the default α = 1/σ_max² at the nominal pose makes the
stiffest direction behave like J⁻¹ (unit gain) and the others slower, never above it. Jᵀ is
defined everywhere, so the law has no singularity of its own: a singular direction simply
gets no correction.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from inertial_dr.control.laws.base import KinematicLaw
from inertial_dr.control.laws.mount import MountJacobianLaw
from inertial_dr.core.checks import check_number
from inertial_dr.robots import Robot


@dataclass(frozen=True, eq=False)
class TransposeLaw(KinematicLaw):
    """Δθ_d = α Jᵀ K_c e.

    Parameters
    ----------
    Kc, sigma_min
        As [`KinematicLaw`][inertial_dr.control.laws.base.KinematicLaw] (σ_min is not used).
    alpha : float, optional
        Gain α > 0 (rad per unit of Jᵀe); None: 1/σ_max(ᵐJ)² at the pose the law is bound at.
    """

    alpha: float | None = None
    name: ClassVar[str] = "transpose"

    def __post_init__(self):
        super().__post_init__()
        if self.alpha is not None:
            object.__setattr__(self, "alpha", check_number(self.alpha, "alpha", positive=True))

    def bind(self, robot: Robot, q_nominal, T_0_E_desired) -> "BoundTranspose":
        return BoundTranspose(self, robot, q_nominal, T_0_E_desired)

    def describe(self) -> dict:
        return {**super().describe(), "alpha": self.alpha}


class BoundTranspose(MountJacobianLaw):
    """[`TransposeLaw`][inertial_dr.control.laws.transpose.TransposeLaw] bound to a robot (made by its ``bind``). α is fixed
    at binding: ``law.alpha``, or 1/σ_max² of ᵐJ at the nominal pose.

    Parameters
    ----------
    law : TransposeLaw
    robot, q_nominal, T_0_E_desired
        As [`BoundLaw`][inertial_dr.control.laws.base.BoundLaw].
    """

    def __init__(self, law, robot, q_nominal, T_0_E_desired):
        super().__init__(law, robot, q_nominal, T_0_E_desired)
        if law.alpha is None:
            s_max = np.linalg.svd(self.mount_jacobian(self._q[self._arm_q].copy()), compute_uv=False)[0]
            self.alpha = 1.0 / s_max**2
        else:
            self.alpha = law.alpha

    def jacobian_inverse(self, theta):
        """α ᵐJ_{m,E}(η0, θ)ᵀ.

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates.

        Returns
        -------
        numpy.ndarray, shape (n_arm, 6)
        """
        return self.alpha * self.mount_jacobian(theta).T

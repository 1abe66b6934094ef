"""Eq. 3.6 with J†, the thresholded SVD pseudoinverse of the whole arm Jacobian, for any arm.

For a 7-DOF arm J† is the minimum-norm inverse: Δθ_d stays in the row space of J, so the law
never commands self-motion (no null-space term); the servo holds the rest of the configuration.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar


from inertial_dr.control.laws.base import KinematicLaw
from inertial_dr.control.laws.mount import MountJacobianLaw
from inertial_dr.inverses import pseudo_inverse
from inertial_dr.robots import Robot


@dataclass(frozen=True, eq=False)
class JdaggerLaw(KinematicLaw):
    """Eq. 3.6 with the SVD pseudoinverse J† (singular values below σ_min dropped).

    Parameters
    ----------
    Kc, sigma_min
        As [`KinematicLaw`][inertial_dr.control.laws.base.KinematicLaw].
    """

    name: ClassVar[str] = "jdagger"

    def bind(self, robot: Robot, q_nominal, T_0_E_desired) -> "BoundJdagger":
        return BoundJdagger(self, robot, q_nominal, T_0_E_desired)


class BoundJdagger(MountJacobianLaw):
    """[`JdaggerLaw`][inertial_dr.control.laws.jdagger.JdaggerLaw] bound to a robot (made by its ``bind``).

    Parameters
    ----------
    law : JdaggerLaw
    robot, q_nominal, T_0_E_desired
        As [`BoundLaw`][inertial_dr.control.laws.base.BoundLaw].
    """

    def jacobian_inverse(self, theta):
        """ᵐJ†_{m,E}(η0, θ), the σ_min-thresholded pseudoinverse.

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates.

        Returns
        -------
        numpy.ndarray, shape (n_arm, 6)
        """
        return pseudo_inverse(self.mount_jacobian(theta), self.sigma_min)

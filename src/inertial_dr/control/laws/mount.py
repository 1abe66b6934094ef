"""The arm Jacobian in mount coordinates, ᵐJ_{m,tool}(η0, θ), shared by the laws that invert it
their own way (damped, clamped, transposed, by a QP, or iterated to a pose)."""

from __future__ import annotations

import numpy as np

from inertial_dr.control.laws.base import BoundLaw
from inertial_dr.kinematics.attitude import inertial_error_unchecked


class MountJacobianLaw(BoundLaw):
    """A bound law whose inverse is computed from ᵐJ_{m,tool}(η0, θ) (6, n_arm): the fixed-base
    Jacobian, or J* on a free-floating base ([`BoundLaw.use_jacobian`][inertial_dr.control.laws.base.BoundLaw.use_jacobian]).

    Parameters
    ----------
    law, robot, q_nominal, T_0_E_desired
        As [`BoundLaw`][inertial_dr.control.laws.base.BoundLaw].
    """

    takes_generalized_jacobian = True

    def mount_jacobian(self, theta: np.ndarray) -> np.ndarray:
        """ᵐJ_{m,tool}(η0, θ): tool twist in mount coordinates per arm joint rate (J* when the law
        uses the generalized Jacobian).

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates.

        Returns
        -------
        numpy.ndarray, shape (6, n_arm)
        """
        self._kinematics_at(theta)
        return self.R_m_0 @ self.frame_jacobian(self._f_tool)

    def mount_error(self, T_0_E: np.ndarray) -> np.ndarray:
        """ᵐ₀R(η0) K_c (⁰u_d − ⁰u_k): the error the law's inverse acts on.

        Parameters
        ----------
        T_0_E : numpy.ndarray, shape (4, 4)
            Measured tool pose in frame 0.

        Returns
        -------
        numpy.ndarray, shape (6,)
            Position rows (m) and rotation rows (rad), scaled by K_c.
        """
        return self.R_m_0_Kc @ inertial_error_unchecked(self.T_0_E_desired, T_0_E)

"""The arm Jacobian in mount coordinates, ᵐJ_{m,tool}(η0, θ), shared by the laws that invert it
their own way (damped, clamped, transposed, by a QP, or iterated to a pose)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.control.laws.base import BoundLaw
from inertial_dr.kinematics.attitude import inertial_error_unchecked


class MountJacobianLaw(BoundLaw):
    """A bound law whose inverse is computed from ᵐJ_{m,tool}(η0, θ) (6, n_arm)."""

    def mount_jacobian(self, theta: np.ndarray) -> np.ndarray:
        """ᵐJ_{m,tool}(η0, θ), shape (6, n_arm): tool twist in mount coordinates per arm joint rate."""
        m, d = self.robot.model, self._kinematics_at(theta)
        J = pin.getFrameJacobian(m, d, self._f_tool, pin.LOCAL_WORLD_ALIGNED)[:, self._arm_v]
        return self.R_m_0 @ J

    def mount_error(self, T_0_E: np.ndarray) -> np.ndarray:
        """ᵐ₀R(η0) K_c (⁰u_d − ⁰u_k), shape (6,): the error the law's inverse acts on."""
        return self.R_m_0_Kc @ inertial_error_unchecked(self.T_0_E_desired, T_0_E)

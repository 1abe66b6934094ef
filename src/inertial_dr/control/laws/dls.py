"""Eq. 3.6 with the damped least-squares inverse of constant damping (Nakamura & Hanafusa 1986;
Wampler 1986):

    J* = (Jᵀ J + λ² I)⁻¹ Jᵀ        (J = ᵐJ_{m,tool}, 6 × n_arm)

which minimises ‖J Δθ − e‖² + λ²‖Δθ‖². It is smooth through a singularity (no σ_min
threshold, so no jump when a singular value crosses it) at the price of a tracking error of
relative size λ²/(σ² + λ²) in every direction. J mixes metres and radians, so λ weighs a metre
of tool motion like a radian of tool rotation (both rows of e are in the report's units, m
and rad). ``sigma_min`` is unused by this law.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from inertial_dr.control.laws.base import KinematicLaw
from inertial_dr.control.laws.mount import MountJacobianLaw
from inertial_dr.core.checks import check_number
from inertial_dr.robots import Robot


def damped_inverse(J: np.ndarray, damping: float) -> np.ndarray:
    """(JᵀJ + λ²I)⁻¹Jᵀ for a (6, n) matrix J, through its SVD: Σ σᵢ/(σᵢ² + λ²) vᵢ uᵢᵀ.

    Parameters
    ----------
    J : ndarray, shape (m, n)
    damping : float
        λ ≥ 0 (λ = 0 gives the pseudoinverse with exact zeros dropped).

    Returns
    -------
    ndarray, shape (n, m)
    """
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    denom = s * s + damping * damping
    gain = np.divide(s, denom, out=np.zeros_like(s), where=denom > np.finfo(float).tiny)
    return Vt.T @ (gain[:, None] * U.T)


@dataclass(frozen=True, eq=False)
class DlsLaw(KinematicLaw):
    """Eq. 3.6 with J* = (JᵀJ + λ²I)⁻¹Jᵀ, constant λ.

    Parameters
    ----------
    Kc, sigma_min
        As [`KinematicLaw`][inertial_dr.control.laws.base.KinematicLaw] (σ_min is not used).
    damping : float
        λ ≥ 0 (units of J's singular values: m/rad for the position rows, 1 for rotation).
    """

    damping: float = 0.05
    name: ClassVar[str] = "dls"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "damping", check_number(self.damping, "damping", minimum=0.0))

    def bind(self, robot: Robot, q_nominal, T_0_E_desired) -> "BoundDls":
        return BoundDls(self, robot, q_nominal, T_0_E_desired)

    def describe(self) -> dict:
        return {**super().describe(), "damping": self.damping}


class BoundDls(MountJacobianLaw):
    """[`DlsLaw`][inertial_dr.control.laws.dls.DlsLaw] bound to a robot (made by its ``bind``).

    Parameters
    ----------
    law : DlsLaw
    robot, q_nominal, T_0_E_desired
        As [`BoundLaw`][inertial_dr.control.laws.base.BoundLaw].
    """

    def jacobian_inverse(self, theta):
        """(JᵀJ + λ²I)⁻¹Jᵀ of ᵐJ_{m,E}(η0, θ).

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates.

        Returns
        -------
        numpy.ndarray, shape (n_arm, 6)
        """
        return damped_inverse(self.mount_jacobian(theta), self.law.damping)

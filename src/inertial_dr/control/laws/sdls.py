"""Eq. 3.6 with selectively damped least squares (SDLS; Buss & Kim 2005, Section 4).

Each singular direction i of J = U Σ Vᵀ gets its own clamp. With the task rows in k blocks of
three (here two "end effectors": the position rows and the rotation rows of e),

    αᵢ = uᵢᵀ e,    Nᵢ = Σ_ℓ ‖uᵢ,ℓ‖,    Mᵢ = σᵢ⁻¹ Σⱼ |vⱼᵢ| Σ_ℓ ‖J_ℓ,j‖,
    γᵢ = min(1, Nᵢ/Mᵢ) γ_max,    φᵢ = ClampMaxAbs(σᵢ⁻¹ αᵢ vᵢ, γᵢ),
    Δθ = ClampMaxAbs(Σᵢ φᵢ, γ_max),

where ClampMaxAbs(w, d) scales w down to ‖w‖∞ = d when it is larger. Mᵢ/Nᵢ estimates how far
the tool moves per unit of the i-th joint motion relative to how far the target asks; near a
singularity σᵢ → 0 makes Mᵢ large and γᵢ small, so that direction's joint motion is capped.
Buss & Kim use γ_max = π/4 (rad per law call). The law is nonlinear in e; for small e no clamp
is active and Δθ = J⁺ e, so its linearisation is the plain pseudoinverse (only exact zeros
dropped, ``sigma_min`` unused).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from inertial_dr.control.laws.base import KinematicLaw
from inertial_dr.control.laws.mount import MountJacobianLaw
from inertial_dr.core.checks import check_number
from inertial_dr.inverses.reference import pseudo_inverse
from inertial_dr.robots import Robot


def clamp_max_abs(w: np.ndarray, d: float) -> np.ndarray:
    """w scaled down so that max |wⱼ| ≤ d (Buss & Kim's ClampMaxAbs).

    Parameters
    ----------
    w : numpy.ndarray, shape (n,)
    d : float
        The bound, ≥ 0.

    Returns
    -------
    numpy.ndarray, shape (n,)
        ``w`` itself when already within ``d``.
    """
    peak = float(np.abs(w).max(initial=0.0))
    return w if peak <= d else w * (d / peak)


def sdls_step(J: np.ndarray, e: np.ndarray, gamma_max: float, block: int = 3) -> np.ndarray:
    """Buss & Kim's SDLS joint step for task error ``e``.

    Parameters
    ----------
    J : ndarray, shape (m, n)
        Task Jacobian; its m rows form m/``block`` end-effector blocks.
    e : ndarray, shape (m,)
        Task error.
    gamma_max : float
        Largest joint change per call, rad.
    block : int
        Rows per end-effector block.

    Returns
    -------
    ndarray, shape (n,)
    """
    m, n = J.shape
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    keep = s > np.finfo(float).eps * max(m, n) * (s[0] if s.size else 0.0)
    rho = np.linalg.norm(J.reshape(m // block, block, n), axis=1).sum(axis=0)  # Σ_ℓ ‖J_ℓ,j‖ per joint j
    out = np.zeros(n)
    for i in np.flatnonzero(keep):
        u, v, sigma = U[:, i], Vt[i], s[i]
        N = np.linalg.norm(u.reshape(m // block, block), axis=1).sum()
        M = (np.abs(v) * rho).sum() / sigma
        gamma = min(1.0, N / M) * gamma_max
        out += clamp_max_abs((u @ e / sigma) * v, gamma)
    return clamp_max_abs(out, gamma_max)


@dataclass(frozen=True, eq=False)
class SdlsLaw(KinematicLaw):
    """Eq. 3.6 with Buss & Kim's selectively damped least squares.

    Parameters
    ----------
    Kc, sigma_min
        As [`KinematicLaw`][inertial_dr.control.laws.base.KinematicLaw] (σ_min is not used).
    gamma_max : float
        Largest joint change per law call, rad (Buss & Kim: π/4).
    """

    gamma_max: float = math.pi / 4
    name: ClassVar[str] = "sdls"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "gamma_max", check_number(self.gamma_max, "gamma_max", positive=True))

    def bind(self, robot: Robot, q_nominal, T_0_E_desired) -> "BoundSdls":
        return BoundSdls(self, robot, q_nominal, T_0_E_desired)

    def describe(self) -> dict:
        return {**super().describe(), "gamma_max": self.gamma_max}


class BoundSdls(MountJacobianLaw):
    """[`SdlsLaw`][inertial_dr.control.laws.sdls.SdlsLaw] bound to a robot (made by its ``bind``).

    Parameters
    ----------
    law : SdlsLaw
    robot, q_nominal, T_0_E_desired
        As [`BoundLaw`][inertial_dr.control.laws.base.BoundLaw].
    """

    def jacobian_inverse(self, theta):
        """J⁺ of ᵐJ_{m,E}(η0, θ) (exact zeros dropped): SDLS for vanishing error.

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates.

        Returns
        -------
        numpy.ndarray, shape (n_arm, 6)
        """
        return pseudo_inverse(self.mount_jacobian(theta))

    def delta_theta(self, theta, T_0_E):
        """The SDLS step ([`sdls_step`][inertial_dr.control.laws.sdls.sdls_step]) on ᵐJ_{m,E} and the mount-frame error.

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates from the encoders.
        T_0_E : numpy.ndarray, shape (4, 4)
            Measured tool pose in frame 0.

        Returns
        -------
        numpy.ndarray, shape (n_arm,)
        """
        return sdls_step(self.mount_jacobian(theta), self.mount_error(T_0_E), self.law.gamma_max)

"""A position-level law (the report's future-research item 4: "the inverse kinematics could be
used to map the inertial-space position and attitude to joint positions").

Each law period the measured error, scaled by K_c, is turned into a target pose for the tool of
the *nominal-base* model, and the arm configuration that puts it there is solved for by
closed-loop inverse kinematics (CLIK: damped Newton iterations on Pinocchio's Jacobian, as in
Pinocchio's own inverse-kinematics example):

    u = K_c [p_d − p; log(R_d Rᵀ)],   T_t = (p(η0, θ) + u_p,  exp(u_R) R(η0, θ)),
    θ_d = argmin ‖T_t ⊖ T(η0, θ_d)‖ (iterated from θ),   Δθ_d = θ_d ⊖ θ.

Unlike Eq. 3.6 the law lands on the pose rather than stepping along the Jacobian, so a large
error is corrected in one period; the rotation part uses the rotation vector log(ΔR) (not the
skew part of Eq. 3.40) so that with K_c = I it lands exactly. To first order in e it equals
J⁺ e: its linearisation is the plain pseudoinverse (``sigma_min`` unused). Plain CLIK needs no
extra dependency; pink's QP differential IK is the pink law
([`inertial_dr.control.laws.pink`][inertial_dr.control.laws.pink]), and joint limits are the QP
law's job ([`inertial_dr.control.laws.qp`][inertial_dr.control.laws.qp]).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pinocchio as pin

from inertial_dr.control.laws.base import KinematicLaw
from inertial_dr.control.laws.dls import damped_inverse
from inertial_dr.control.laws.mount import MountJacobianLaw
from inertial_dr.core.checks import check_int, check_number
from inertial_dr.inverses.reference import pseudo_inverse
from inertial_dr.kinematics.attitude import pose_residual
from inertial_dr.robots import Robot


@dataclass(frozen=True, eq=False)
class IkLaw(KinematicLaw):
    """Position-level law: CLIK to the pose the measured error asks for.

    Parameters
    ----------
    Kc, sigma_min
        As [`KinematicLaw`][inertial_dr.control.laws.base.KinematicLaw] (σ_min is not used).
    damping : float
        λ of the damped Newton steps (keeps the iterations bounded near singularities).
    max_iterations : int
        Newton iterations per law call (>= 1).
    tolerance : float
        Stop when the pose residual ‖[Δp; Δφ]‖ is below this (m and rad).
    """

    damping: float = 1e-3
    max_iterations: int = 20
    tolerance: float = 1e-12
    name: ClassVar[str] = "ik"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "damping", check_number(self.damping, "damping", minimum=0.0))
        object.__setattr__(self, "max_iterations", check_int(self.max_iterations, "max_iterations", minimum=1))
        object.__setattr__(self, "tolerance", check_number(self.tolerance, "tolerance", positive=True))

    def bind(self, robot: Robot, q_nominal, T_0_E_desired) -> "BoundIk":
        return BoundIk(self, robot, q_nominal, T_0_E_desired)

    def describe(self) -> dict:
        return {**super().describe(), "damping": self.damping, "max_iterations": self.max_iterations,
                "tolerance": self.tolerance}


class BoundIk(MountJacobianLaw):
    """[`IkLaw`][inertial_dr.control.laws.ik.IkLaw] bound to a robot (made by its ``bind``). ``converged``
    says whether the last call met the tolerance; ``failures`` counts the calls that did not.

    Parameters
    ----------
    law : IkLaw
    robot, q_nominal, T_0_E_desired
        As [`BoundLaw`][inertial_dr.control.laws.base.BoundLaw].
    """

    # Its Newton iterations solve the pose on the nominal base's kinematics, which a free bus does
    # not keep: no J* form.
    takes_generalized_jacobian = False

    def __init__(self, law, robot, q_nominal, T_0_E_desired):
        super().__init__(law, robot, q_nominal, T_0_E_desired)
        #: whether the last call's iterations met the tolerance, and how many calls did not
        self.converged = True
        self.failures = 0

    def jacobian_inverse(self, theta):
        """J⁺ of ᵐJ_{m,E}(η0, θ): the law's first-order map.

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates.

        Returns
        -------
        numpy.ndarray, shape (n_arm, 6)
        """
        return pseudo_inverse(self.mount_jacobian(theta))

    def target_pose(self, theta: np.ndarray, T_0_E: np.ndarray) -> np.ndarray:
        """T_t: the nominal-base model's tool pose at θ moved by K_c times the measured error.

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates.
        T_0_E : numpy.ndarray, shape (4, 4)
            Measured tool pose in frame 0.

        Returns
        -------
        numpy.ndarray, shape (4, 4)
        """
        u = self.law.Kc @ pose_residual(self.T_0_E_desired, T_0_E)
        T = self._kinematics_at(theta).oMf[self._f_tool].homogeneous
        out = np.eye(4)
        out[:3, 3] = T[:3, 3] + u[:3]
        out[:3, :3] = pin.exp3(u[3:]) @ T[:3, :3]
        return out

    def delta_theta(self, theta, T_0_E):
        """θ_d ⊖ θ, θ_d from damped Newton iterations (CLIK) from θ to [`target_pose`][inertial_dr.control.laws.ik.BoundIk.target_pose]; sets
        ``converged`` and counts a miss of the tolerance in ``failures``.

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates from the encoders.
        T_0_E : numpy.ndarray, shape (4, 4)
            Measured tool pose in frame 0.

        Returns
        -------
        numpy.ndarray, shape (n_arm,)
            The last iterate's step, also when the iterations did not converge.
        """
        m = self.robot.model
        T_t = self.target_pose(theta, T_0_E)
        q_start = self._q.copy()  # (η0, θ), set by target_pose
        q = q_start.copy()
        dv = np.zeros(m.nv)
        self.converged = False
        for k in range(self.law.max_iterations + 1):
            d = self._kinematics_at(q[self._arm_q])
            r = pose_residual(T_t, d.oMf[self._f_tool].homogeneous)
            if np.linalg.norm(r) < self.law.tolerance:
                self.converged = True
                break
            if k == self.law.max_iterations:
                break
            J = pin.getFrameJacobian(m, d, self._f_tool, pin.LOCAL_WORLD_ALIGNED)[:, self._arm_v]
            dv[self._arm_v] = damped_inverse(J, self.law.damping) @ r
            q = pin.integrate(m, q, dv)
        self.failures += not self.converged
        return pin.difference(m, q_start, q)[self._arm_v]

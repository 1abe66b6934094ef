"""The report's law (Eq. 3.6) with J‡, the approximate pseudoinverse of Section 2.3, for arms
with a spherical wrist.

J‡ is computed where the arm Jacobian is block lower-triangular, about the wrist centre, in the
coordinates of the forearm (the report's ⁶J_{3,9}), then moved to the tool and to mount
coordinates (Section 2.4.3): ᵐJ‡_{m,E} = ᶠJ‡_{m,w} (ᶠΦ_{w,E})⁻¹ ᶠₘR. On a wrist whose axes do
not meet, the upper-right block is not zero and J‡ does not apply: binding the law raises
[`NotSphericalWristError`][inertial_dr.core.errors.NotSphericalWristError] naming J† (``JdaggerLaw``) instead.

On a free-floating base (the generalized Jacobian J*, [`BoundLaw.use_jacobian`][inertial_dr.control.laws.base.BoundLaw.use_jacobian]) the wrist
joints move the wrist centre through the bus's reaction, so J*'s upper-right block C* is not zero
even for a spherical wrist. J‡ there is the report's block formula on J*'s blocks B*, D*, E* with
C* dropped: an approximation of J*'s inverse that is exact as the bus's mass grows (C* → 0), in
the spirit of J‡ itself, which trades exactness for two 3×3 SVDs. ``inertial-dr space`` reports
‖C*‖ beside the runs; J† on J* (``jdagger``) inverts J* exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from inertial_dr.control.laws.base import BoundLaw, KinematicLaw
from inertial_dr.core.errors import NotSphericalWristError
from inertial_dr.inverses.fast import approx_pseudo_inverse_3_E, jddag_law_batch, jddag_law_kernel
from inertial_dr.inverses import approx_pseudo_inverse
from inertial_dr.kinematics.jacobians import coordinate_frame_transform, velocity_frame_transform
from inertial_dr.robots import Robot


@dataclass(frozen=True, eq=False)
class JddagLaw(KinematicLaw):
    """Eq. 3.6 with the approximate pseudoinverse J‡ (spherical wrists).

    Parameters
    ----------
    Kc, sigma_min
        As [`KinematicLaw`][inertial_dr.control.laws.base.KinematicLaw].
    """

    name: ClassVar[str] = "jddag"

    def bind(self, robot: Robot, q_nominal, T_0_E_desired) -> "BoundJddag":
        return BoundJddag(self, robot, q_nominal, T_0_E_desired)


class BoundJddag(BoundLaw):
    """[`JddagLaw`][inertial_dr.control.laws.jddag.JddagLaw] bound to a robot (made by its ``bind``). With numba
    and a 6-joint arm each step is one compiled call.

    Parameters
    ----------
    law : JddagLaw
    robot, q_nominal, T_0_E_desired
        As [`BoundLaw`][inertial_dr.control.laws.base.BoundLaw].

    Raises
    ------
    NotSphericalWristError
        The robot has no wrist, or its last three axes do not meet.
    """

    takes_generalized_jacobian = True  # J‡ of J* with C* dropped (the module note)

    def __init__(self, law, robot, q_nominal, T_0_E_desired):
        wrist = robot.wrist
        if wrist is None or not wrist.spherical:
            miss = "no wrist" if wrist is None else f"its last three axes miss by {wrist.miss_distance_m * 1e3:.1f} mm"
            raise NotSphericalWristError(
                f"the J‡ law needs a spherical wrist; {robot.name} has {miss}. Use J† instead "
                "(JdaggerLaw, --law jdagger), which works on any arm")
        super().__init__(law, robot, q_nominal, T_0_E_desired)
        self._f_forearm = robot.frame_id(wrist.forearm_frame)
        self._f_wrist = robot.frame_id(robot.roles.wrist_centre)
        kernel = jddag_law_kernel(self.sigma_min) if robot.n_arm == 6 else None
        self._kernel, self._params = kernel if kernel is not None else (None, None)
        self._J6, self._JD = np.empty((6, 6)), np.empty((6, 6))

    def _wrist_jacobian(self) -> np.ndarray:
        """The wrist centre's arm Jacobian, world-aligned, at the last kinematics; for J* its
        upper-right block C* is dropped (the module note). Zeroing a block of the linear rows is
        the same in any coordinates, so it is done here, before the forearm rotation."""
        J = self.frame_jacobian(self._f_wrist)
        if self.jacobian == "generalized":
            J[:3, J.shape[1] - 3:] = 0.0
        return J

    def jacobian_inverse(self, theta):
        """ᵐJ‡_{m,E}(η0, θ).

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates.

        Returns
        -------
        numpy.ndarray, shape (n_arm, 6)
        """
        oMf = self._kinematics_at(theta).oMf
        R_f_0 = oMf[self._f_forearm].rotation.T
        J = self._wrist_jacobian()
        n = J.shape[1]
        J_m_w_in_f = (R_f_0 @ J.reshape(2, 3, n)).reshape(6, n)  # both halves into forearm coordinates at once
        p_w_E_in_f = R_f_0 @ (oMf[self._f_tool].translation - oMf[self._f_wrist].translation)
        R_f_m = R_f_0 @ oMf[self._f_mount].rotation
        if n == 6:
            return approx_pseudo_inverse_3_E(J_m_w_in_f, p_w_E_in_f, R_f_m, self.sigma_min)
        return (approx_pseudo_inverse(J_m_w_in_f, self.sigma_min) @ velocity_frame_transform(-p_w_E_in_f)
                @ coordinate_frame_transform(R_f_m))

    def _kernel_inputs(self, theta):
        """What the compiled law step reads at (η0, θ): the arm columns of the base-aligned
        wrist-centre Jacobian, R_0_6, the origins of frames 9 and E, and R_0_3."""
        oMf = self._kinematics_at(theta).oMf
        J = self._wrist_jacobian()
        return (J, oMf[self._f_forearm].rotation, oMf[self._f_wrist].translation, oMf[self._f_tool].translation,
                oMf[self._f_mount].rotation)

    def delta_theta(self, theta, T_0_E):
        """Δθ_d of Eq. 3.6 with J‡: one compiled call when the kernel is loaded (a tie at σ_min or an
        input the kernel declines takes the reference path).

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
        if self._kernel is not None:  # the same law in one compiled call (numba installed)
            out = np.empty(6)
            code = self._kernel(*self._kernel_inputs(theta), T_0_E, self.T_0_E_desired, self.R_m_0_Kc, self._params,
                                self._J6, self._JD, out)
            if code < 2:
                return out
        return super().delta_theta(theta, T_0_E)

    @classmethod
    def delta_theta_batch(cls, laws, theta, T_0_E, **inputs):
        """As [`BoundLaw.delta_theta_batch`][inertial_dr.control.laws.base.BoundLaw.delta_theta_batch], the law's algebra vectorised over the members
        ([`jddag_law_batch`][inertial_dr.inverses.fast.jddag_law_batch]) when all run the compiled kernel;
        a member the kernel declines takes its own [`delta_theta`][inertial_dr.control.laws.jddag.BoundJddag.delta_theta].

        Parameters
        ----------
        laws : list of BoundJddag
            N bound laws (their gains, thresholds and nominal bases may differ).
        theta : numpy.ndarray, shape (N, n_arm)
            Arm angles per member.
        T_0_E : numpy.ndarray, shape (N, 4, 4)
            Measured tool pose per member.

        Returns
        -------
        numpy.ndarray, shape (N, n_arm)
        """
        if len(laws) == 1 or any(law._kernel is None for law in laws):  # one member: the compiled law step
            return super().delta_theta_batch(laws, theta, T_0_E, **inputs)
        n = len(laws)
        J0, R_0_6, R_0_3 = np.empty((n, 6, 6)), np.empty((n, 3, 3)), np.empty((n, 3, 3))
        p_9, p_E = np.empty((n, 3)), np.empty((n, 3))
        for j, (law, t) in enumerate(zip(laws, theta)):
            J0[j], R_0_6[j], p_9[j], p_E[j], R_0_3[j] = law._kernel_inputs(t)
        T_des = np.stack([law.T_0_E_desired for law in laws])
        A = np.stack([law.R_m_0_Kc for law in laws])
        out = np.empty((n, 6))
        sigma = np.array([law.sigma_min for law in laws])
        for s in np.unique(sigma):  # one kernel call per threshold (usually one)
            rows = np.flatnonzero(sigma == s)
            out[rows], codes = jddag_law_batch(J0[rows], R_0_6[rows], p_9[rows], p_E[rows], R_0_3[rows],
                                               T_0_E[rows], T_des[rows], A[rows], float(s))
            for i in rows[codes >= 2]:
                out[i] = laws[i].delta_theta(theta[i], T_0_E[i])
        return out

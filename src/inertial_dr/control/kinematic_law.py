"""The J‡ control law (Eq. 3.6):  Δθ_d = ³J‡_{3,E}(θ_k) · ³₀R(η0) · K_c · (⁰u_d − ⁰u_k).

It uses only the arm angles θ, the *nominal* platform position η0 and the measured
end-effector pose: never the true platform state. The Jacobian is evaluated at (η0, θ);
since ³J_{3,E} depends on θ alone, only the rotation ³₀R carries the platform mismatch.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.core.errors import ConfigurationError
from inertial_dr.inverses.fast import approx_pseudo_inverse_3_E, jddag_law_kernel
from inertial_dr.kinematics.jacobians import coordinate_frame_transform
from inertial_dr.robots import Robot
from inertial_dr.core.checks import check_vector


def check_gain_matrix(Kc) -> np.ndarray:
    """K_c as a 6×6 matrix: a scalar k_c means k_c·I. Refuses NaN, wrong shapes and gains with
    an eigenvalue of negative real part (which would push the error the wrong way)."""
    try:
        arr = np.asarray(Kc, dtype=float)
    except (TypeError, ValueError):
        raise ConfigurationError(f"Kc must be a number or a 6×6 matrix, got {Kc!r}") from None
    if arr.ndim == 0:
        arr = float(arr) * np.eye(6)
    if arr.shape != (6, 6):
        raise ConfigurationError(f"Kc must be a scalar or have shape (6, 6), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigurationError("Kc contains NaN or inf")
    eig = np.linalg.eigvals(arr)
    if np.any(eig.real < -1e-12):
        raise ConfigurationError(f"Kc must have no eigenvalue with negative real part, got {np.round(eig, 6)}")
    return arr


class JddagLaw:
    """Eq. 3.6 for the cart + PUMA; ``delta_theta(theta, T_0_E)`` returns Δθ_d (6,)."""

    def __init__(self, robot: Robot, eta0, Kc, sigma_min: float, T_0_E_desired):
        if not all(f in robot.frames for f in ("3", "6", "9", "E")):
            raise ConfigurationError("the J‡ law needs the report's frames 3, 6, 9 and E (the cart + PUMA model)")
        self.robot = robot
        self.eta0 = check_vector(eta0, robot.base_v.size, "eta0")
        self.Kc = check_gain_matrix(Kc)
        sigma_min = float(sigma_min)
        if not np.isfinite(sigma_min) or sigma_min < 0:
            raise ConfigurationError(f"sigma_min must be >= 0, got {sigma_min!r}")
        self.sigma_min = sigma_min
        self.T_0_E_desired = np.array(T_0_E_desired, dtype=float)
        self._data = robot.model.createData()
        self._q = robot.neutral()
        arm = robot.arm_v
        contiguous = arm.size and np.array_equal(arm, np.arange(arm[0], arm[0] + arm.size))
        self._arm = slice(int(arm[0]), int(arm[0]) + arm.size) if contiguous else arm
        self._q[robot.base_v] = self.eta0
        m = robot.model
        self._f3, self._f6, self._f9, self._fE = (robot.frame_id(f) for f in ("3", "6", "9", "E"))
        pin.framesForwardKinematics(m, self._data, self._q)
        R_3_0 = self._data.oMf[self._f3].rotation.T  # depends on η0 only
        kernel = jddag_law_kernel(self.sigma_min)
        self._kernel, self._params = kernel if kernel is not None else (None, None)
        self._J6, self._JD = np.empty((6, 6)), np.empty((6, 6))
        #: ³₀R(η0)·K_c, fixed for the run
        self.R30_Kc = coordinate_frame_transform(R_3_0) @ self.Kc

    def jddag_3_E_in_3(self, theta: np.ndarray) -> np.ndarray:
        """³J‡_{3,E}(θ) = ⁶J‡_{3,9} (⁶Φ_{9,E})⁻¹ ⁶₃R, evaluated at (η0, θ)."""
        m, d, q = self.robot.model, self._data, self._q
        q[self._arm] = theta
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        oMf = d.oMf
        R_6_0 = oMf[self._f6].rotation.T
        J = pin.getFrameJacobian(m, d, self._f9, pin.LOCAL_WORLD_ALIGNED)[:, self._arm]
        J_3_9_in_6 = (R_6_0 @ J.reshape(2, 3, 6)).reshape(6, 6)  # both halves into frame 6 at once
        p_9_E_in_6 = R_6_0 @ (oMf[self._fE].translation - oMf[self._f9].translation)
        R_6_3 = R_6_0 @ oMf[self._f3].rotation
        return approx_pseudo_inverse_3_E(J_3_9_in_6, p_9_E_in_6, R_6_3, self.sigma_min)

    def delta_theta(self, theta: np.ndarray, T_0_E: np.ndarray) -> np.ndarray:
        if self._kernel is not None:  # the same law in one compiled call (numba installed)
            m, d, q = self.robot.model, self._data, self._q
            q[self._arm] = theta
            pin.computeJointJacobians(m, d, q)
            pin.updateFramePlacements(m, d)
            oMf = d.oMf
            J = pin.getFrameJacobian(m, d, self._f9, pin.LOCAL_WORLD_ALIGNED)[:, self._arm]
            out = np.empty(6)
            code = self._kernel(J, oMf[self._f6].rotation, oMf[self._f9].translation, oMf[self._fE].translation,
                                oMf[self._f3].rotation, T_0_E, self.T_0_E_desired, self.R30_Kc, self._params,
                                self._J6, self._JD, out)
            if code < 2:
                return out
        return self._delta_theta_numpy(theta, T_0_E)

    def _delta_theta_numpy(self, theta: np.ndarray, T_0_E: np.ndarray) -> np.ndarray:
        # inertial_error(T_0_E_desired, T_0_E) without its checks: this runs every 5.1 ms
        Td = self.T_0_E_desired
        dR = Td[:3, :3] @ T_0_E[:3, :3].T
        e = np.array([Td[0, 3] - T_0_E[0, 3], Td[1, 3] - T_0_E[1, 3], Td[2, 3] - T_0_E[2, 3],
                      dR[2, 1], dR[0, 2], dR[1, 0]])
        return self.jddag_3_E_in_3(theta) @ (self.R30_Kc @ e)

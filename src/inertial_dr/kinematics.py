"""Poses, Jacobians in any frame, the report's transforms (Eq. 2.4–2.6), the closed-form
⁶J_{3,9} (Eq. 2.7), the singularity analysis (Eq. 2.10–2.13) and the dynamics terms.

Naming: ``T_i_j`` maps frame-j coordinates to frame-i coordinates; ``J_i_j_in_k`` is the
report's ᵏJ_{i,j}: the differential displacement [dp; dφ] of frame j relative to frame
i, in frame-k coordinates, for the joints after frame i (one column each).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .errors import ConfigurationError, ShapeError
from .mdh import CART_PUMA_MDH
from .model import Robot, check_vector

# Table 2.1 parameters in the report's symbols (a_i is the a_{i} column entry of row i+1).
A5 = CART_PUMA_MDH[5].a_prev  # 0.43182, upper arm
A6 = CART_PUMA_MDH[6].a_prev  # -0.02031, elbow offset
D5 = CART_PUMA_MDH[4].d  # 0.243
D6 = CART_PUMA_MDH[5].d  # -0.09391
D7 = CART_PUMA_MDH[6].d  # 0.433, forearm


# ----------------------------------------------------------------------------- poses


def _update(robot: Robot, q: np.ndarray) -> None:
    pin.forwardKinematics(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)


def frame_pose(robot: Robot, q, frame) -> np.ndarray:
    """``T_0_j``: pose of ``frame`` in the base frame, 4×4."""
    q = robot.check_q(q)
    fid = robot.frame_id(frame)
    _update(robot, q)
    return robot.data.oMf[fid].homogeneous.copy()


def relative_pose(robot: Robot, q, i, j) -> np.ndarray:
    """``T_i_j`` (maps frame-j coordinates to frame-i coordinates)."""
    q = robot.check_q(q)
    fi, fj = robot.frame_id(i), robot.frame_id(j)
    _update(robot, q)
    return (robot.data.oMf[fi].actInv(robot.data.oMf[fj])).homogeneous.copy()


# ------------------------------------------------------------------------- Jacobians


def joints_after(robot: Robot, frame) -> np.ndarray:
    """Velocity indices of the joints after ``frame``: those that move it relative to nothing
    before it. These are the columns of ``J_i_j_in_k`` for reference frame i = ``frame``."""
    parent = robot.model.frames[robot.frame_id(frame)].parentJoint
    key = ("joints_after", parent)
    if key not in robot.cache:  # a Python loop over the tree: done once per reference frame
        cols = []
        for jid in range(1, robot.model.njoints):
            if jid != parent and parent in robot.model.supports[jid].tolist():
                joint = robot.model.joints[jid]
                cols.extend(range(joint.idx_v, joint.idx_v + joint.nv))
        robot.cache[key] = np.array(sorted(cols), dtype=int)
    return robot.cache[key].copy()


def jacobian(robot: Robot, q, i, j, k) -> np.ndarray:
    """ᵏJ_{i,j} (``J_i_j_in_k``), shape (6, number of joints after frame i).

    Built on Pinocchio's frame Jacobian at j in base-aligned axes: with the joints up to
    frame i held still, frame i is fixed, so base-frame velocities are velocities relative
    to frame i; rotating them by ``R_k_0`` changes the coordinate frame (Eq. 2.5).
    """
    q = robot.check_q(q)
    fj, fk = robot.frame_id(j), robot.frame_id(k)
    cols = joints_after(robot, i)
    pin.computeJointJacobians(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)
    J0 = pin.getFrameJacobian(robot.model, robot.data, fj, pin.LOCAL_WORLD_ALIGNED)[:, cols]
    R_k_0 = robot.data.oMf[fk].rotation.T
    return coordinate_frame_transform(R_k_0) @ J0


def skew(p) -> np.ndarray:
    """Cross-product matrix p̃ with p̃ w = p × w."""
    x, y, z = check_vector(p, 3, "p")
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def velocity_frame_transform(p_j_l_in_k) -> np.ndarray:
    """ᵏΦ_{j,l} of Eq. 2.4: maps ᵏJ_{i,j} to ᵏJ_{i,l}, given ᵏp_{j,l}."""
    Phi = np.eye(6)
    Phi[:3, 3:] = -skew(p_j_l_in_k)
    return Phi


def coordinate_frame_transform(R_m_k) -> np.ndarray:
    """ₖᵐ**R** of Eq. 2.5: block-diag(R_m_k, R_m_k), maps ᵏJ to ᵐJ."""
    R = np.asarray(R_m_k, dtype=float)
    if R.shape != (3, 3):
        raise ShapeError(f"rotation must have shape (3, 3), got {R.shape}")
    out = np.zeros((6, 6))
    out[:3, :3] = R
    out[3:, 3:] = R
    return out


# ---------------------------------------------------------------- closed forms (PUMA)


def arm_angles(theta) -> np.ndarray:
    """θ = (q4..q9) from either the 6 arm angles or a full 9-vector q."""
    arr = np.asarray(theta, dtype=float)
    if arr.shape == (9,):
        arr = arr[3:]
    return check_vector(arr, 6, "theta")


def jacobian_3_9_in_6_closed_form(theta) -> np.ndarray:
    """⁶J_{3,9} from Eq. 2.7 (Table 2.1 geometry), independent of Pinocchio.

    Eq. 2.7 is printed correctly: it equals Pinocchio's ⁶J_{3,9} to 1e-12 at random
    configurations (tests/test_kinematics.py).
    """
    q4, q5, q6, q7, q8, q9 = arm_angles(theta)
    C5 = math.cos(q5)
    S6, C6 = math.sin(q6), math.cos(q6)
    S56, C56 = math.sin(q5 + q6), math.cos(q5 + q6)
    S7, C7 = math.sin(q7), math.cos(q7)
    S8, C8 = math.sin(q8), math.cos(q8)
    d56 = D5 + D6
    return np.array(
        [
            [-d56 * C56, D7 + A5 * S6, D7, 0.0, 0.0, 0.0],
            [d56 * S56, A6 + A5 * C6, A6, 0.0, 0.0, 0.0],
            [A5 * C5 + A6 * C56 + D7 * S56, 0.0, 0.0, 0.0, 0.0, 0.0],
            [-S56, 0.0, 0.0, 0.0, -S7, C7 * S8],
            [-C56, 0.0, 0.0, -1.0, 0.0, -C8],
            [0.0, 1.0, 1.0, 0.0, C7, S7 * S8],
        ]
    )


def singularity_factors(theta) -> dict[str, float]:
    """The three factors of det J (Eq. 2.10): zero exactly at each PUMA singularity."""
    q4, q5, q6, q7, q8, q9 = arm_angles(theta)
    return {
        "arm_fully_stretched": A6 * math.sin(q6) - D7 * math.cos(q6),
        "hand_over_head": A5 * math.cos(q5) + A6 * math.cos(q5 + q6) + D7 * math.sin(q5 + q6),
        "wrist": math.sin(q8),
    }


def det_closed_form(theta) -> float:
    """det(⁶J_{3,9}) = det B · det E.

    Erratum (Eq. 2.10): det E = -S8, so det J = -a5 (a6 S6 - d7 C6)(a5 C5 + a6 C56 + d7 S56) S8;
    the report drops the minus sign. Proven by
    tests/test_kinematics.py::test_erratum_eq_2_10_det_J_has_a_minus_sign.
    """
    f = singularity_factors(theta)
    return -A5 * f["arm_fully_stretched"] * f["hand_over_head"] * f["wrist"]


SINGULARITIES = ("arm_fully_stretched", "hand_over_head", "wrist")


def singular_angle(kind: str, theta=None, n: int = 0) -> float:
    """The joint angle that puts the arm exactly in singularity ``kind`` (branch ``n``).

    * ``arm_fully_stretched``: q6 = atan(d7/a6) + nπ (Eq. 2.11)
    * ``hand_over_head``: q5 = atan((a5 + a6 C6 + d7 S6)/(a6 S6 - d7 C6)) + nπ (Eq. 2.12, with
      the report's C5 in the denominator corrected to C6; needs q6 from ``theta``; see
      tests/test_kinematics.py::test_erratum_eq_2_12_denominator_is_a6_S6_minus_d7_C6)
    * ``wrist``: q8 = nπ (Eq. 2.13)
    """
    if kind == "arm_fully_stretched":
        return math.atan(D7 / A6) + n * math.pi
    if kind == "hand_over_head":
        q6 = arm_angles(theta)[2]
        num = A5 + A6 * math.cos(q6) + D7 * math.sin(q6)
        den = A6 * math.sin(q6) - D7 * math.cos(q6)
        # atan(num/den) without dividing: den = 0 exactly at the arm-fully-stretched singularity.
        base = math.atan2(num, den)
        base = base - math.pi if base > math.pi / 2 else base + math.pi if base <= -math.pi / 2 else base
        return base + n * math.pi
    if kind == "wrist":
        return n * math.pi
    raise ConfigurationError(f"unknown singularity {kind!r}; expected one of {SINGULARITIES}")


#: Which arm angle (index into θ = q4..q9) each singularity is crossed with.
SINGULAR_JOINT = {"arm_fully_stretched": 2, "hand_over_head": 1, "wrist": 4}


def singular_configuration(kind: str, q, n: int = 0) -> np.ndarray:
    """``q`` (9 or 6 angles) with the one joint changed that puts it in singularity ``kind``."""
    out = np.array(q, dtype=float)
    offset = 3 if out.shape == (9,) else 0
    arm_angles(out)  # validates
    out[offset + SINGULAR_JOINT[kind] if kind in SINGULAR_JOINT else 0] = singular_angle(kind, out, n)
    return out


def singularities_at(theta, tol: float = 1e-9) -> list[str]:
    """Names of the singularities whose factor vanishes (|factor| ≤ tol) at θ."""
    return [k for k, v in singularity_factors(theta).items() if abs(v) <= tol]


def manipulability(J) -> float:
    """Yoshikawa's measure: the product of the singular values, sqrt(det(J Jᵀ)) for a wide J
    (sqrt(det(Jᵀ J)) for a tall one). For square J it is |det J|: Eq. 2.18 omits the absolute value."""
    J = np.asarray(J, dtype=float)
    return float(np.prod(np.linalg.svd(J, compute_uv=False)))


def condition_number(J) -> float:
    """σ1/σm (Eq. 2.17); inf at a singularity."""
    s = np.linalg.svd(np.asarray(J, dtype=float), compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else math.inf


# -------------------------------------------------------------------------- dynamics


def mass_matrix(robot: Robot, q) -> np.ndarray:
    """M(q), symmetric (CRBA fills the upper triangle only), armature on the diagonal."""
    q = robot.check_q(q)
    M = pin.crba(robot.model, robot.data, q)
    return np.triu(M) + np.triu(M, 1).T


def gravity(robot: Robot, q) -> np.ndarray:
    """g(q): the joint torques that hold q against gravity."""
    return pin.computeGeneralizedGravity(robot.model, robot.data, robot.check_q(q)).copy()


def potential_energy(robot: Robot, q) -> float:
    return float(pin.computePotentialEnergy(robot.model, robot.data, robot.check_q(q)))


def forward_dynamics(robot: Robot, q, v, tau) -> np.ndarray:
    """Joint accelerations (ABA) for torques ``tau``."""
    q, v = robot.check_q(q), robot.check_v(v)
    tau = check_vector(tau, robot.nv, "tau")
    return pin.aba(robot.model, robot.data, q, v, tau).copy()


def inverse_dynamics(robot: Robot, q, v, a) -> np.ndarray:
    """Joint torques (RNEA) that produce accelerations ``a``."""
    q, v = robot.check_q(q), robot.check_v(v)
    a = check_vector(a, robot.nv, "a")
    return pin.rnea(robot.model, robot.data, q, v, a).copy()

"""The report's closed forms for the cart + PUMA (Table 2.1 geometry): ⁶J_{3,9} (Eq. 2.7), the
singularity factors and det J (Eq. 2.10), the singular angles (Eq. 2.11–2.13)."""

from __future__ import annotations

import math

import numpy as np

from inertial_dr.core.checks import check_vector
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.studies.cirsse130.cart_puma import CART_PUMA_MDH

# Table 2.1 parameters in the report's symbols (a_i is the a_{i} column entry of row i+1).
A5 = CART_PUMA_MDH[5].a_prev  # 0.43182, upper arm
A6 = CART_PUMA_MDH[6].a_prev  # -0.02031, elbow offset
D5 = CART_PUMA_MDH[4].d  # 0.243
D6 = CART_PUMA_MDH[5].d  # -0.09391
D7 = CART_PUMA_MDH[6].d  # 0.433, forearm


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

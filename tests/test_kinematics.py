"""Poses, Jacobians, the transforms of Eq. 2.4–2.6, the closed form Eq. 2.7 and the singularity
analysis of Section 2.1.4, against finite differences on the manifold, numpy linear algebra and
the report's own claims (errata tests are named ``test_erratum_*``)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import inertial_dr as idr
from inertial_dr.studies import cirsse130
import conftest
from conftest import random_configurations
from inertial_dr.kinematics import jacobians as K
from inertial_dr.studies.cirsse130 import closed_forms as CF
from inertial_dr.core.errors import ConfigurationError, ShapeError, UnknownFrameError
from inertial_dr.studies.cirsse130.cart_puma import CART_PUMA_MDH

# Table 2.1 symbols, read from the table rows (a_i is the a column of row i+1).
a5, a6 = CART_PUMA_MDH[5].a_prev, CART_PUMA_MDH[6].a_prev
d5, d6, d7 = CART_PUMA_MDH[4].d, CART_PUMA_MDH[5].d, CART_PUMA_MDH[6].d


# ------------------------------------------------------------------ oracle helpers


def _poses(robot, q):
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return robot.data.oMf


def _T(robot, q, i, j):
    oMf = _poses(robot, q)
    return oMf[robot.frame_id(i)].actInv(oMf[robot.frame_id(j)])


def report_columns(i: str) -> list[int]:
    """The joints after frame i in the report's numbering: frame n is moved by joints 1..n."""
    return [] if i == "E" else list(range(int(i), 9))


def fd_jacobian(robot, q, i, j, k) -> np.ndarray:
    return conftest.fd_jacobian(robot, q, i, j, k, report_columns(i))


def printed_det_eq_2_10(theta) -> float:
    """det J exactly as printed in Eq. 2.10 (no minus sign)."""
    _, q5, q6, _, q8, _ = theta
    return a5 * (a6 * math.sin(q6) - d7 * math.cos(q6)) * (
        a5 * math.cos(q5) + a6 * math.cos(q5 + q6) + d7 * math.sin(q5 + q6)
    ) * math.sin(q8)


def printed_q5_eq_2_12(theta) -> float:
    """q5 exactly as printed in Eq. 2.12 (C5 in the denominator)."""
    _, q5, q6, *_ = theta
    return math.atan((a5 + a6 * math.cos(q6) + d7 * math.sin(q6)) / (a6 * math.sin(q6) - d7 * math.cos(q5)))


def _angle_mod_pi(a, b) -> float:
    """Distance between two angles modulo π (the branches n of Eq. 2.11–2.13)."""
    d = (a - b) % math.pi
    return min(d, math.pi - d)


# ---------------------------------------------------------------------------- poses


def test_relative_poses_compose(robot, rng):
    q = random_configurations(robot, rng, 1)[0]
    T_0_3, T_3_E = idr.relative_pose(robot, q, "0", "3"), idr.relative_pose(robot, q, "3", "E")
    np.testing.assert_allclose(T_0_3 @ T_3_E, idr.frame_pose(robot, q, "E"), atol=1e-12)
    np.testing.assert_allclose(idr.relative_pose(robot, q, "E", "3"), np.linalg.inv(T_3_E), atol=1e-12)


def test_frames_accept_int_string_and_link_names(robot, q_nominal):
    T = idr.frame_pose(robot, q_nominal, "6")
    np.testing.assert_array_equal(idr.frame_pose(robot, q_nominal, 6), T)
    np.testing.assert_array_equal(idr.frame_pose(robot, q_nominal, "link_6"), T)


# ------------------------------------------------------------------------ Jacobians


def test_closed_form_eq_2_7_equals_pinocchio(robot, rng):
    worst = 0.0
    for q in random_configurations(robot, rng, 200):
        J = idr.jacobian(robot, q, "3", "9", "6")
        worst = max(worst, np.abs(J - cirsse130.jacobian_3_9_in_6_closed_form(q)).max())
    assert worst < 1e-10


def test_closed_form_accepts_the_six_arm_angles(q_nominal):
    np.testing.assert_array_equal(
        cirsse130.jacobian_3_9_in_6_closed_form(q_nominal[3:]), cirsse130.jacobian_3_9_in_6_closed_form(q_nominal)
    )


IJK = [
    ("3", "9", "6"),  # the report's simplest Jacobian
    ("3", "E", "0"),  # the controller's Jacobian
    ("0", "E", "0"),  # whole robot, 9 columns
    ("0", "9", "3"),
    ("3", "E", "E"),
    ("5", "7", "2"),
    ("1", "8", "9"),
    ("6", "6", "0"),  # frame relative to itself: joints after it do not move it
    ("7", "4", "0"),  # j before i: columns exist, all zero
    ("9", "3", "E"),  # j before i, no joints after frame 9: no columns
    ("9", "E", "0"),  # no columns
    ("E", "E", "E"),  # no columns
]


@pytest.mark.parametrize("i,j,k", IJK)
def test_jacobian_equals_central_differences_on_the_manifold(robot, rng, i, j, k):
    for q in random_configurations(robot, rng, 3):
        J = idr.jacobian(robot, q, i, j, k)
        assert J.shape == (6, len(report_columns(i)))
        np.testing.assert_allclose(J, fd_jacobian(robot, q, i, j, k), atol=1e-8)


@pytest.mark.parametrize("i,j", [("7", "4"), ("6", "6"), ("5", "2")])
def test_jacobian_of_a_frame_not_moved_by_the_joints_after_i_is_zero(robot, q_nominal, i, j):
    J = idr.jacobian(robot, q_nominal, i, j, "0")
    assert J.shape[1] > 0 and np.array_equal(J, np.zeros_like(J))


def test_velocity_frame_transform_eq_2_4_moves_9_to_E(robot, rng):
    for q in random_configurations(robot, rng, 5):
        for i, k in [("3", "6"), ("0", "0"), ("5", "E")]:
            T_k_9, T_k_E = _T(robot, q, k, "9"), _T(robot, q, k, "E")
            p_9_E_in_k = T_k_E.translation - T_k_9.translation
            Phi = idr.velocity_frame_transform(p_9_E_in_k)
            np.testing.assert_allclose(
                Phi @ idr.jacobian(robot, q, i, "9", k), idr.jacobian(robot, q, i, "E", k), atol=1e-12
            )


def test_coordinate_frame_transform_eq_2_5_between_any_frames(robot, rng):
    q = random_configurations(robot, rng, 1)[0]
    for k, m in [("6", "0"), ("0", "6"), ("E", "3"), ("9", "9"), ("2", "7")]:
        R_m_k = _T(robot, q, m, k).rotation
        np.testing.assert_allclose(
            idr.coordinate_frame_transform(R_m_k) @ idr.jacobian(robot, q, "3", "E", k),
            idr.jacobian(robot, q, "3", "E", m),
            atol=1e-12,
        )


def test_eq_2_6_gives_J_3_E_in_0_from_J_3_9_in_6(robot, rng):
    """⁰J_{3,E} = ⁰₆R ⁶Φ_{9,E} ⁶J_{3,9}, with ⁶J_{3,9} from the closed form Eq. 2.7."""
    for q in random_configurations(robot, rng, 5):
        T_6_9, T_6_E = _T(robot, q, "6", "9"), _T(robot, q, "6", "E")
        R_0_6 = _T(robot, q, "0", "6").rotation
        J = (
            idr.coordinate_frame_transform(R_0_6)
            @ idr.velocity_frame_transform(T_6_E.translation - T_6_9.translation)
            @ cirsse130.jacobian_3_9_in_6_closed_form(q)
        )
        np.testing.assert_allclose(J, idr.jacobian(robot, q, "3", "E", "0"), atol=1e-12)


def test_J_3_9_in_6_is_block_lower_triangular(robot, random_qs):
    for q in random_qs:
        assert np.abs(idr.jacobian(robot, q, "3", "9", "6")[:3, 3:]).max() < 1e-15


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=6, max_size=6))
def test_skew_is_the_cross_product_and_rotates_as_notation_item_5(values):
    p, w = np.array(values[:3]), np.array(values[3:])
    np.testing.assert_allclose(K.skew(p) @ w, np.cross(p, w), atol=1e-12)
    R = pin.exp3(w / 10)
    np.testing.assert_allclose(R @ K.skew(p) @ R.T, K.skew(R @ p), atol=1e-12)
    Phi = idr.velocity_frame_transform(p)
    np.testing.assert_allclose(Phi @ idr.velocity_frame_transform(-p), np.eye(6), atol=1e-12)


# -------------------------------------------------------------------- singularities


def test_erratum_eq_2_10_det_J_has_a_minus_sign(robot, rng):
    """det E = −S8, so det J = −a5(a6 S6 − d7 C6)(a5 C5 + a6 C56 + d7 S56) S8; the printed
    Eq. 2.10 has the opposite sign at every non-singular configuration."""
    for q in random_configurations(robot, rng, 50):
        J = idr.jacobian(robot, q, "3", "9", "6")
        det = np.linalg.det(J)
        assert np.linalg.det(J[3:, 3:]) == pytest.approx(-math.sin(q[7]), abs=1e-12)
        assert np.linalg.det(J[:3, :3]) == pytest.approx(-det / math.sin(q[7]), rel=1e-9)
        assert cirsse130.det_closed_form(q) == pytest.approx(det, rel=1e-9, abs=1e-14)
        assert printed_det_eq_2_10(q[3:]) == pytest.approx(-det, rel=1e-9, abs=1e-14)


@pytest.mark.parametrize("n", [-1, 0, 1])
def test_eq_2_11_arm_fully_stretched_angle_zeroes_det_J(robot, q_nominal, n):
    q6 = math.atan(d7 / a6) + n * math.pi
    assert cirsse130.singular_angle("arm_fully_stretched", q_nominal, n) == pytest.approx(q6, abs=1e-15)
    q = q_nominal.copy()
    q[5] = q6
    assert abs(np.linalg.det(idr.jacobian(robot, q, "3", "9", "6"))) < 1e-14


@pytest.mark.parametrize("n", [-1, 0, 1])
def test_eq_2_12_hand_over_head_angle_zeroes_det_J(robot, rng, n):
    for q in random_configurations(robot, rng, 10):
        q[4] = cirsse130.singular_angle("hand_over_head", q, n)
        assert abs(np.linalg.det(idr.jacobian(robot, q, "3", "9", "6"))) < 1e-14


def test_erratum_eq_2_12_denominator_is_a6_S6_minus_d7_C6(robot, rng):
    """The printed denominator a6 S6 − d7 C5 is wrong: the true singular q5 (a root of det J)
    does not satisfy the printed formula, and the printed q5 leaves det J far from zero."""
    misses = 0
    for q in random_configurations(robot, rng, 20):
        theta = q[3:].copy()
        theta[1] = cirsse130.singular_angle("hand_over_head", theta)  # corrected formula
        q_true = np.r_[q[:3], theta]
        det_scale = np.abs(np.linalg.det(idr.jacobian(robot, q, "3", "9", "6")))
        assert abs(np.linalg.det(idr.jacobian(robot, q_true, "3", "9", "6"))) < 1e-14
        # At the true root, the printed formula should give back q5 (mod π); it does not.
        if _angle_mod_pi(printed_q5_eq_2_12(theta), theta[1]) > math.radians(1):
            misses += 1
        q_printed = q.copy()
        q_printed[4] = printed_q5_eq_2_12(q[3:])
        assert abs(np.linalg.det(idr.jacobian(robot, q_printed, "3", "9", "6"))) > 1e-6 * det_scale
    assert misses >= 18  # only where C5 ≈ C6 could the printed formula come close


def test_hand_over_head_angle_where_the_denominator_is_exactly_zero(robot, q_nominal):
    """At the arm-fully-stretched singularity a6 S6 − d7 C6 can be exactly 0.0 in floating point
    (q6 = 1.617667284989263): Eq. 2.12 then gives q5 = π/2 + nπ, with no division by zero."""
    q = q_nominal.copy()
    q[5] = 1.617667284989263
    assert a6 * math.sin(q[5]) - d7 * math.cos(q[5]) == 0.0
    q5 = cirsse130.singular_angle("hand_over_head", q)
    assert _angle_mod_pi(q5, math.pi / 2) < 1e-15
    q[4] = q5
    assert cirsse130.singularities_at(q) == ["arm_fully_stretched", "hand_over_head"]


@pytest.mark.parametrize("n", [-1, 0, 1, 2])
def test_eq_2_13_wrist_angle_zeroes_det_J(robot, q_nominal, n):
    q = q_nominal.copy()
    q[7] = cirsse130.singular_angle("wrist", q, n)
    assert q[7] == n * math.pi
    assert abs(np.linalg.det(idr.jacobian(robot, q, "3", "9", "6"))) < 1e-14


@pytest.mark.parametrize("kind", CF.SINGULARITIES)
def test_singular_configuration_changes_one_joint_and_is_detected(robot, rng, kind):
    for q in random_configurations(robot, rng, 10):
        assert cirsse130.singularities_at(q) == []
        qs = cirsse130.singular_configuration(kind, q)
        changed = np.flatnonzero(qs != q)
        assert changed.tolist() == [3 + CF.SINGULAR_JOINT[kind]]
        assert cirsse130.singularities_at(qs) == [kind]
        assert abs(cirsse130.singularity_factors(qs)[kind]) < 1e-12
        s = np.linalg.svd(idr.jacobian(robot, qs, "3", "9", "6"), compute_uv=False)
        assert s[-1] < 1e-12 * s[0]
        # The arm-angle form gives the same answer.
        np.testing.assert_array_equal(cirsse130.singular_configuration(kind, q[3:]), qs[3:])


@pytest.mark.parametrize("kind", CF.SINGULARITIES)
def test_singularity_factor_changes_sign_across_the_singular_angle(robot, q_nominal, kind):
    qs = cirsse130.singular_configuration(kind, q_nominal)
    idx = 3 + CF.SINGULAR_JOINT[kind]
    below, above = qs.copy(), qs.copy()
    below[idx] -= 0.01
    above[idx] += 0.01
    f_below, f_above = cirsse130.singularity_factors(below)[kind], cirsse130.singularity_factors(above)[kind]
    assert f_below * f_above < 0
    assert np.sign(np.linalg.det(idr.jacobian(robot, below, "3", "9", "6"))) != np.sign(
        np.linalg.det(idr.jacobian(robot, above, "3", "9", "6"))
    )


def test_two_singularities_at_once_are_both_reported(q_nominal):
    q = cirsse130.singular_configuration("wrist", cirsse130.singular_configuration("arm_fully_stretched", q_nominal))
    assert cirsse130.singularities_at(q) == ["arm_fully_stretched", "wrist"]


def test_section_2_1_4_hand_over_head_blocks_inertial_Y(robot, q_nominal):
    """"if q2 = q3 = q4 = 0 and Eq. (2.12) is satisfied, instantaneous motion in the inertial Y
    direction is impossible": the left null vector of ⁰J_{3,9} is ±Y."""
    q = q_nominal.copy()
    q[1:4] = 0.0
    q = cirsse130.singular_configuration("hand_over_head", q)
    U, s, _ = np.linalg.svd(idr.jacobian(robot, q, "3", "9", "0"))
    assert s[-1] < 1e-12
    np.testing.assert_allclose(np.abs(U[:, -1]), [0, 1, 0, 0, 0, 0], atol=1e-12)


def test_section_2_1_4_wrist_singularity_at_home_blocks_rotation_about_inertial_X(robot):
    U, s, _ = np.linalg.svd(idr.jacobian(robot, np.zeros(9), "3", "E", "0"))
    assert cirsse130.singularities_at(np.zeros(9)) == ["wrist"]
    assert s[-1] < 1e-12
    np.testing.assert_allclose(np.abs(U[:, -1]), [0, 0, 0, 1, 0, 0], atol=1e-12)


def test_section_2_1_4_arm_fully_stretched_is_the_workspace_boundary(robot, q_nominal):
    """Eq. 2.11's two branches are where the shoulder-to-wrist distance |p_5_9| (a function of
    q6 only) is extremal: the fully stretched arm (maximum reach) and the fully folded arm."""
    q6_grid = np.radians(np.arange(-180.0, 180.0, 0.5))

    def reach(q6):
        q = q_nominal.copy()
        q[5] = q6
        return np.linalg.norm(_T(robot, q, "5", "9").translation)

    reaches = np.array([reach(x) for x in q6_grid])
    stretched = [cirsse130.singular_angle("arm_fully_stretched", q_nominal, n) for n in (0, 1)]
    extremes = (q6_grid[reaches.argmax()], q6_grid[reaches.argmin()])
    for q6 in stretched:
        assert min(abs((q6 - e + math.pi) % (2 * math.pi) - math.pi) for e in extremes) <= math.radians(0.5)
        h = 1e-5
        assert abs(reach(q6 + h) - reach(q6 - h)) / (2 * h) < 1e-9  # stationary
    assert max(reach(q6) for q6 in stretched) == pytest.approx(reaches.max(), abs=1e-4)


# ----------------------------------------------------------- measures of singularity


def test_manipulability_is_abs_det_and_product_of_singular_values(robot, random_qs):
    for q in random_qs:
        J = idr.jacobian(robot, q, "3", "9", "6")
        mom = idr.manipulability(J)
        assert mom == pytest.approx(abs(np.linalg.det(J)), rel=1e-9)
        assert mom == pytest.approx(math.sqrt(np.linalg.det(J @ J.T)), rel=1e-9)


def test_manipulability_of_non_square_jacobians(robot, q_nominal):
    wide = idr.jacobian(robot, q_nominal, "0", "E", "0")  # 6 × 9
    tall = idr.jacobian(robot, q_nominal, "6", "E", "0")  # 6 × 3
    assert idr.manipulability(wide) == pytest.approx(math.sqrt(np.linalg.det(wide @ wide.T)), rel=1e-9)
    assert idr.manipulability(tall) == pytest.approx(math.sqrt(np.linalg.det(tall.T @ tall)), rel=1e-9)


def test_erratum_eq_2_18_manipulability_is_abs_det_not_det(robot, rng):
    """MOM = σ1···σm ≥ 0, while det J takes both signs: Eq. 2.18 needs |det J|."""
    dets = [np.linalg.det(idr.jacobian(robot, q, "3", "9", "6")) for q in random_configurations(robot, rng, 20)]
    assert min(dets) < 0 < max(dets)
    q = random_configurations(robot, rng, 1)[0]
    J = idr.jacobian(robot, q, "3", "9", "6")
    if np.linalg.det(J) > 0:
        q[7] = -q[7]  # det J is odd in S8
        J = idr.jacobian(robot, q, "3", "9", "6")
    assert idr.manipulability(J) == pytest.approx(-np.linalg.det(J), rel=1e-9)


def test_condition_number_eq_2_17(robot, random_qs):
    for q in random_qs[:5]:
        J = idr.jacobian(robot, q, "3", "9", "6")
        assert idr.condition_number(J) == pytest.approx(np.linalg.cond(J, 2), rel=1e-9)
        assert idr.condition_number(J) == pytest.approx(
            np.linalg.norm(J, 2) * np.linalg.norm(np.linalg.inv(J), 2), rel=1e-9
        )
    assert idr.condition_number(np.diag([1.0, 2.0, 0.0])) == math.inf


def test_condition_number_grows_without_bound_at_each_singularity(robot, q_nominal):
    for kind in CF.SINGULARITIES:
        J = idr.jacobian(robot, cirsse130.singular_configuration(kind, q_nominal), "3", "9", "6")
        assert idr.condition_number(J) > 1e12
        assert idr.manipulability(J) < 1e-14


# ------------------------------------------------------------------------ bad input


@pytest.mark.parametrize(
    "q,fragment",
    [
        (np.zeros(8), r"shape \(9,\)"),
        (np.zeros((1, 9)), r"shape \(9,\)"),
        (np.r_[np.zeros(8), np.nan], "NaN"),
        (np.r_[np.zeros(8), np.inf], "NaN or inf"),
        ("not a vector", "numeric vector of length 9"),
    ],
)
def test_bad_q_is_refused_with_the_expected_shape(robot, q, fragment):
    for call in (
        lambda: idr.frame_pose(robot, q, "E"),
        lambda: idr.jacobian(robot, q, "3", "9", "6"),
        lambda: idr.relative_pose(robot, q, "0", "E"),
    ):
        with pytest.raises(ShapeError, match=fragment):
            call()


@pytest.mark.parametrize("call", ["pose", "jacobian_j", "jacobian_i", "jacobian_k"])
def test_unknown_frame_lists_the_valid_frames(robot, q_nominal, call):
    calls = {
        "pose": lambda: idr.frame_pose(robot, q_nominal, "10"),
        "jacobian_j": lambda: idr.jacobian(robot, q_nominal, "3", "10", "6"),
        "jacobian_i": lambda: idr.jacobian(robot, q_nominal, "tool", "9", "6"),
        "jacobian_k": lambda: idr.jacobian(robot, q_nominal, "3", "9", 11),
    }
    with pytest.raises(UnknownFrameError, match=r"unknown frame .*valid frames: 0, 1, 2, .*9, E"):
        calls[call]()
    with pytest.raises(KeyError):  # also catchable as the builtin
        calls[call]()


def test_bad_arm_angles_and_transform_shapes():
    with pytest.raises(ShapeError, match=r"theta must have shape \(6,\)"):
        cirsse130.jacobian_3_9_in_6_closed_form(np.zeros(7))
    with pytest.raises(ShapeError, match="NaN"):
        cirsse130.det_closed_form(np.full(6, np.nan))
    with pytest.raises(ShapeError, match=r"p must have shape \(3,\)"):
        idr.velocity_frame_transform(np.zeros(4))
    with pytest.raises(ShapeError, match=r"rotation must have shape \(3, 3\)"):
        idr.coordinate_frame_transform(np.eye(4))


def test_unknown_singularity_lists_the_known_ones(q_nominal):
    with pytest.raises(ConfigurationError, match="unknown singularity 'elbow'.*arm_fully_stretched"):
        cirsse130.singular_angle("elbow", q_nominal)
    with pytest.raises(ConfigurationError, match="unknown singularity 'elbow'"):
        cirsse130.singular_configuration("elbow", q_nominal)

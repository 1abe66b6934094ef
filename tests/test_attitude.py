"""Attitude error (Section 3.4.1) and the equivalent axis/angle (Eq. 5.1) against rotations
built from a known axis and angle with an independent Rodrigues formula."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import inertial_dr as idr
from inertial_dr.core.errors import ShapeError


def rodrigues(axis, angle) -> np.ndarray:
    """exp(k̃ φ) = I + sin φ k̃ + (1 − cos φ) k̃², plain numpy."""
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def random_rotation(rng) -> np.ndarray:
    return rodrigues(rng.normal(size=3), rng.uniform(0, math.pi))


axes = st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1)


def test_attitude_error_matrix_eq_3_38_rotates_actual_onto_desired(rng):
    for _ in range(10):
        R_d, R_k = random_rotation(rng), random_rotation(rng)
        dR = idr.attitude_error_matrix(R_d, R_k)
        np.testing.assert_allclose(dR @ R_k, R_d, atol=1e-12)
        np.testing.assert_allclose(dR @ dR.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(dR) == pytest.approx(1.0, abs=1e-12)


def test_attitude_error_of_a_known_inertial_rotation(rng):
    """If the desired attitude is the actual one rotated by φ about an inertial axis k,
    ΔR = exp(k̃ φ) and Eq. 5.1 recovers (k, φ)."""
    k, phi = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5]), 0.7
    R_k = random_rotation(rng)
    axis, angle = idr.equivalent_axis_angle(idr.attitude_error_matrix(rodrigues(k, phi) @ R_k, R_k))
    np.testing.assert_allclose(axis, k, atol=1e-12)
    assert angle == pytest.approx(phi, abs=1e-12)


@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (0.3, -0.5, 0.8)])
def test_small_angle_vector_eq_3_40_is_the_rotation_vector_to_second_order(axis):
    """‖[ΔR(3,2), ΔR(1,3), ΔR(2,1)] − φk‖ = O(φ²): the ratio error/φ² stays bounded (≤ 1/2,
    from the (1 − cos φ) k̃² term) and the error falls 100× per decade of φ."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    errors = []
    for phi in (1e-1, 1e-2, 1e-3):
        err = np.linalg.norm(idr.small_angle_vector(rodrigues(k, phi)) - phi * k)
        assert err <= 0.5 * phi**2 * (1 + 1e-6) + 1e-15
        errors.append(err)
    if np.count_nonzero(k) > 1:  # off-axis: the φ² term is really there
        assert errors[0] / errors[1] == pytest.approx(100, rel=0.05)
        assert errors[1] / errors[2] == pytest.approx(100, rel=0.05)


def test_eq_3_39_attitude_error_tends_to_I_plus_skew_dphi():
    dphi = np.array([2e-4, -1e-4, 3e-4])
    dR = rodrigues(dphi, np.linalg.norm(dphi))
    x, y, z = dphi
    dR_report = np.array([[1, -z, y], [z, 1, -x], [-y, x, 1]])
    assert np.abs(dR - dR_report).max() < np.linalg.norm(dphi) ** 2


NEAR_0_AND_PI = [1e-12, 1e-9, 1e-6, 1e-3, 0.5, 2.0, 3.0, math.pi - 0.01, math.pi - 0.005, math.pi - 1e-3,
                 math.pi - 1e-6, math.pi - 1e-9, math.pi - 1e-12]


@pytest.mark.parametrize("phi", NEAR_0_AND_PI)
def test_equivalent_axis_angle_is_exact_near_0_and_180_degrees(phi):
    """φ_e to machine precision (absolute, as carried by the entries of ΔR), everywhere from
    1e-12 rad to π − 1e-12, and the rotation vector to 1e-13; acos((tr − 1)/2) would be off by
    ~1e-8 rad at both ends, and the norm of pin.log3 by ~1e-11 rad around π − 0.005."""
    k = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    axis, angle = idr.equivalent_axis_angle(rodrigues(k, phi))
    assert abs(angle - phi) <= 2 * np.finfo(float).eps * max(phi, 1.0)
    # The axis comes from pin.log3: ~1e-14 near π − 0.005, ~1e-16 elsewhere.
    assert np.linalg.norm(angle * axis - phi * k) < 1e-13
    assert np.linalg.norm(axis) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(rodrigues(axis, angle), rodrigues(k, phi), atol=1e-13)


def test_equivalent_axis_angle_at_exactly_0_and_180_degrees():
    axis, angle = idr.equivalent_axis_angle(np.eye(3))
    assert angle == 0.0 and np.array_equal(axis, [0.0, 0.0, 1.0])
    k = np.array([2.0, 1.0, -2.0]) / 3.0
    axis, angle = idr.equivalent_axis_angle(rodrigues(k, math.pi))
    assert angle == pytest.approx(math.pi, abs=1e-15)
    np.testing.assert_allclose(np.abs(axis @ k), 1.0, atol=1e-12)  # ±k: both are exp(k̃π)
    np.testing.assert_allclose(rodrigues(axis, angle), rodrigues(k, math.pi), atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(axes, st.floats(0.0, math.pi))
def test_equivalent_axis_angle_recovers_any_rotation(axis, phi):
    k = np.asarray(axis) / np.linalg.norm(axis)
    got_axis, got_angle = idr.equivalent_axis_angle(rodrigues(k, phi))
    assert 0.0 <= got_angle <= math.pi
    np.testing.assert_allclose(rodrigues(got_axis, got_angle), rodrigues(k, phi), atol=1e-14)
    if 1e-6 < phi < math.pi - 1e-6:
        np.testing.assert_allclose(got_axis, k, atol=1e-9)
        assert got_angle == pytest.approx(phi, abs=1e-14)


def test_small_angle_vector_and_axis_angle_agree_for_small_errors(rng):
    for _ in range(5):
        dR = rodrigues(rng.normal(size=3), 1e-4)
        axis, angle = idr.equivalent_axis_angle(dR)
        np.testing.assert_allclose(idr.small_angle_vector(dR), angle * axis, atol=1e-8)


@pytest.mark.parametrize(
    "f,args,fragment",
    [
        (idr.attitude_error_matrix, (np.eye(4), np.eye(3)), r"R_0_E_desired must be a finite 3×3 rotation matrix, got shape \(4, 4\)"),
        (idr.attitude_error_matrix, (np.eye(3), np.full((3, 3), np.nan)), "R_0_E must be a finite 3×3"),
        (idr.small_angle_vector, (np.eye(2),), r"dR must be a finite 3×3 rotation matrix, got shape \(2, 2\)"),
        (idr.equivalent_axis_angle, (np.ones(9),), r"got shape \(9,\)"),
    ],
)
def test_bad_rotations_are_refused(f, args, fragment):
    with pytest.raises(ShapeError, match=fragment):
        f(*args)


def test_pose_residual_is_the_translation_and_rotation_vector_between_two_poses():
    """T_target = (p + dp, exp3(w) R): the residual is [dp; w] exactly (|w| < π)."""
    import pinocchio as pin

    from inertial_dr.kinematics import pose_residual

    rng = np.random.default_rng(7)
    for _ in range(20):
        R = pin.exp3(rng.normal(size=3))
        p, dp, w = rng.normal(size=3), rng.normal(size=3), rng.uniform(-1, 1, 3)
        T, T_target = np.eye(4), np.eye(4)
        T[:3, :3], T[:3, 3] = R, p
        T_target[:3, :3], T_target[:3, 3] = pin.exp3(w) @ R, p + dp
        np.testing.assert_allclose(pose_residual(T_target, T), np.r_[dp, w], atol=1e-12)

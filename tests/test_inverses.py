"""J⁻¹, J† and J‡ (Chapter 2) against numpy's inv/pinv/lstsq, the Moore–Penrose conditions,
the report's block algebra (Eq. 2.29–2.34, 3.21, 3.31) and the robot's Jacobians in every
frame, for both the reference definitions and the public (fast) functions; J‡ of 6×n
Jacobians (n ≥ 6). Errata tests are named ``test_erratum_*``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import inertial_dr as idr
from inertial_dr.studies import cirsse130
from conftest import near_singular_configurations, random_configurations
from inertial_dr import inverses
from inertial_dr.core.errors import ConfigurationError, NotSphericalWristError, ShapeError, SingularMatrixError
from inertial_dr.core.linalg import keep_singular_values
from inertial_dr.inverses import reference
from inertial_dr.inverses.reference import wrist_blocks

#: The definitions and the functions users call (fast); both must have every property below.
IMPLEMENTATIONS = [pytest.param(reference, id="reference"), pytest.param(inverses, id="public")]

FRAMES = [str(i) for i in range(10)] + ["E"]
SIGMA_MIN = 0.1


# ------------------------------------------------------------------------ helpers


def matrix_with_singular_values(rng, s, m=3, n=3) -> np.ndarray:
    """U diag(s) Vᵀ with random orthogonal U, V (exact zeros give an exactly rank-deficient matrix
    up to rounding)."""
    U, _ = np.linalg.qr(rng.normal(size=(m, m)))
    V, _ = np.linalg.qr(rng.normal(size=(n, n)))
    S = np.zeros((m, n))
    S[: len(s), : len(s)] = np.diag(s)
    return U @ S @ V.T


def block_triangular(rng, sB, sE) -> np.ndarray:
    J = np.zeros((6, 6))
    J[:3, :3] = matrix_with_singular_values(rng, sB)
    J[3:, :3] = rng.normal(size=(3, 3))
    J[3:, 3:] = matrix_with_singular_values(rng, sE)
    return J


def kept(s, sigma_min) -> np.ndarray:
    """Singular values a threshold σ_min keeps (plus the machine-precision floor)."""
    s = np.asarray(s)
    return (s >= sigma_min) & (s > np.finfo(float).eps * 3 * s.max(initial=0.0))


# Singular values of a 3×3 block: 0 (exact), below σ_min, or comfortably above it.
block_spectrum = st.lists(st.sampled_from([0.0, 0.03, 0.08, 0.3, 1.0, 2.5]), min_size=3, max_size=3)


def _assert_moore_penrose(J, P, atol):
    np.testing.assert_allclose(J @ P @ J, J, atol=atol)  # Eq. 2.23
    np.testing.assert_allclose(P @ J @ P, P, atol=atol)  # Eq. 2.24
    np.testing.assert_allclose((J @ P).T, J @ P, atol=atol)  # Eq. 2.25
    np.testing.assert_allclose((P @ J).T, P @ J, atol=atol)  # Eq. 2.26


# -------------------------------------------------------------------- nonsingular J


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_nonsingular_J_ddag_equals_J_inverse_equals_J_dagger(impl, robot, random_qs):
    for q in random_qs:
        J = idr.jacobian(robot, q, "3", "9", "6")
        J_inv = np.linalg.inv(J)
        tol = 1e-12 * np.linalg.norm(J_inv, 2) * np.linalg.cond(J)
        for P in (impl.inverse(J), impl.pseudo_inverse(J), impl.approx_pseudo_inverse(J)):
            np.testing.assert_allclose(P, J_inv, atol=tol)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_thresholds_bite_on_different_matrices_for_J_dagger_and_J_ddag(impl, robot, rng):
    """σ_min(J) ≤ min(σ_min(B), σ_min(E)) for J = [[B, 0], [D, E]], so near a singularity J†
    can already drop a direction where J‡ is still J⁻¹: "J‡ = J† when nonsingular" holds for
    σ_min = 0, and for σ_min > 0 only where σ_min(J) ≥ σ_min."""
    seen = 0
    for _, q in near_singular_configurations(robot, rng, 60):
        J = idr.jacobian(robot, q, "3", "9", "6")
        B, _, E = wrist_blocks(J)
        sJ = np.linalg.svd(J, compute_uv=False)[-1]
        sB, sE = np.linalg.svd(B, compute_uv=False)[-1], np.linalg.svd(E, compute_uv=False)[-1]
        assert sJ <= min(sB, sE) * (1 + 1e-12) + 1e-15
        if min(sB, sE) >= SIGMA_MIN > sJ:
            seen += 1
            np.testing.assert_allclose(impl.approx_pseudo_inverse(J, SIGMA_MIN), np.linalg.inv(J), atol=1e-9)
            assert not np.allclose(impl.pseudo_inverse(J, SIGMA_MIN), np.linalg.inv(J))
    assert seen > 0


# -------------------------------------------------------------------------------- J†


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([(6, 6), (6, 9), (6, 3), (3, 3)]), st.integers(0, 3))
def test_pseudo_inverse_satisfies_the_four_moore_penrose_conditions(impl, seed, shape, rank_drop):
    rng = np.random.default_rng(seed)
    m, n = shape
    k = min(m, n)
    s = np.r_[rng.uniform(0.2, 3.0, k - min(rank_drop, k)), np.zeros(min(rank_drop, k))]
    J = matrix_with_singular_values(rng, s, m, n)
    P = impl.pseudo_inverse(J)
    _assert_moore_penrose(J, P, atol=1e-10)
    np.testing.assert_allclose(P, np.linalg.pinv(J, rcond=1e-10), atol=1e-10)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_pseudo_inverse_at_robot_singularities_satisfies_moore_penrose(impl, robot, q_nominal):
    for kind in ("arm_fully_stretched", "hand_over_head", "wrist"):
        J = idr.jacobian(robot, cirsse130.singular_configuration(kind, q_nominal), "3", "E", "0")
        P = impl.pseudo_inverse(J)
        _assert_moore_penrose(J, P, atol=1e-10)
        assert np.linalg.matrix_rank(J @ P, tol=1e-8) == 5


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_thresholded_pseudo_inverse(impl, robot, rng):
    """With σ_min > 0, J† is the pseudoinverse of the truncated J: Eq. 2.24–2.26 hold, and
    Eq. 2.23 misses by exactly the largest dropped singular value. Equals numpy's pinv with
    the same (relative) cut."""
    for _, q in near_singular_configurations(robot, rng, 15):
        J = idr.jacobian(robot, q, "3", "9", "6")
        P = impl.pseudo_inverse(J, SIGMA_MIN)
        s = np.linalg.svd(J, compute_uv=False)
        dropped = s[~kept(s, SIGMA_MIN)]
        np.testing.assert_allclose(P @ J @ P, P, atol=1e-9)
        np.testing.assert_allclose((J @ P).T, J @ P, atol=1e-9)
        np.testing.assert_allclose((P @ J).T, P @ J, atol=1e-9)
        assert idr.generalized_inverse_error(J, P) == pytest.approx(dropped.max(initial=0.0), abs=1e-12)
        np.testing.assert_allclose(P, np.linalg.pinv(J, rcond=SIGMA_MIN / s[0] * (1 - 1e-12)), atol=1e-9)
        assert np.linalg.norm(P, 2) <= 1 / SIGMA_MIN * (1 + 1e-12)


# ------------------------------------------------------------------------------- J‡


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), block_spectrum, block_spectrum, st.sampled_from([0.0, SIGMA_MIN]))
def test_block_algebra_eq_2_29_2_30_and_3_21(impl, seed, sB, sE, sigma_min):
    rng = np.random.default_rng(seed)
    J = block_triangular(rng, sB, sE)
    B, D, E = J[:3, :3], J[3:, :3], J[3:, 3:]
    Bp, Ep = impl.pseudo_inverse(B, sigma_min), impl.pseudo_inverse(E, sigma_min)
    Jd = impl.approx_pseudo_inverse(J, sigma_min)
    I3, Z = np.eye(3), np.zeros((3, 3))
    # Definition (2.27)
    np.testing.assert_allclose(Jd, np.block([[Bp, Z], [-Ep @ D @ Bp, Ep]]), atol=1e-12)
    # (3.21): J J‡
    np.testing.assert_allclose(J @ Jd, np.block([[B @ Bp, Z], [(I3 - E @ Ep) @ D @ Bp, E @ Ep]]), atol=1e-9)
    # (2.29): J J‡ J
    lower_left = D @ Bp @ B + E @ Ep @ D @ (I3 - Bp @ B)
    np.testing.assert_allclose(J @ Jd @ J, np.block([[B @ Bp @ B, Z], [lower_left, E @ Ep @ E]]), atol=1e-9)
    # (2.30): J J‡ J − J = −diag(I, I − E E†) J diag(I − B† B, I)
    left = np.block([[I3, Z], [Z, I3 - E @ Ep]])
    right = np.block([[I3 - Bp @ B, Z], [Z, I3]])
    np.testing.assert_allclose(J @ Jd @ J - J, -left @ J @ right, atol=1e-9)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), block_spectrum, block_spectrum, st.sampled_from([0.0, SIGMA_MIN]))
def test_block_diagonal_J_makes_J_ddag_the_pseudoinverse_sec_2_3_2(impl, seed, sB, sE, sigma_min):
    """"If J had a block-diagonal structure ... the approximate pseudoinverse would be identical
    to the pseudoinverse" (D = 0; the singular values of J are those of B and E)."""
    J = block_triangular(np.random.default_rng(seed), sB, sE)
    J[3:, :3] = 0.0
    np.testing.assert_allclose(impl.approx_pseudo_inverse(J, sigma_min), impl.pseudo_inverse(J, sigma_min), atol=1e-9)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), block_spectrum, block_spectrum, st.sampled_from([0.0, SIGMA_MIN]))
def test_spectrum_of_J_Jddag_is_r_plus_s_ones_eq_3_31(impl, seed, sB, sE, sigma_min):
    rng = np.random.default_rng(seed)
    J = block_triangular(rng, sB, sE)
    r = int(kept(np.linalg.svd(J[:3, :3], compute_uv=False), sigma_min).sum())
    s = int(kept(np.linalg.svd(J[3:, 3:], compute_uv=False), sigma_min).sum())
    eig = np.sort(np.real_if_close(np.linalg.eigvals(J @ impl.approx_pseudo_inverse(J, sigma_min))).real)
    np.testing.assert_allclose(eig, [0.0] * (6 - r - s) + [1.0] * (r + s), atol=1e-8)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 7), st.integers(1, 7), st.integers(0, 7))
def test_theorem_3_1_spectrum_of_A_Adagger_any_shape(impl, seed, m, n, rank):
    """r ones and m − r zeros; the proof needs no m ≤ n (it holds for tall A too)."""
    rng = np.random.default_rng(seed)
    r = min(rank, m, n)
    A = matrix_with_singular_values(rng, np.r_[rng.uniform(0.5, 2.0, r), np.zeros(min(m, n) - r)], m, n)
    eig = np.sort(np.linalg.eigvals(A @ impl.pseudo_inverse(A)).real)
    np.testing.assert_allclose(eig, [0.0] * (m - r) + [1.0] * r, atol=1e-9)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_decoupled_minimum_norm_property_eq_2_28(impl, robot, rng):
    """dq = J‡ du: dq1 is the minimum-norm least-squares solution of B dq1 ≈ dp, and dq2 that of
    E dq2 ≈ dφ − D dq1 (numpy's lstsq on the 3×3 blocks, same cut σ_min)."""
    for _, q in near_singular_configurations(robot, rng, 20):
        J = idr.jacobian(robot, q, "3", "9", "6")
        B, D, E = J[:3, :3], J[3:, :3], J[3:, 3:]
        du = rng.normal(size=6)
        dq = impl.approx_pseudo_inverse(J, SIGMA_MIN) @ du
        cut = 1 - 1e-12  # lstsq drops s ≤ rcond·σ1; J‡ drops s < σ_min
        dq1 = np.linalg.lstsq(B, du[:3], rcond=SIGMA_MIN / np.linalg.norm(B, 2) * cut)[0]
        dq2 = np.linalg.lstsq(E, du[3:] - D @ dq1, rcond=SIGMA_MIN / np.linalg.norm(E, 2) * cut)[0]
        np.testing.assert_allclose(dq, np.r_[dq1, dq2], atol=1e-9)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_erratum_sec_2_3_3_angular_residual_includes_D_dq1(impl, robot, random_qs):
    """Section 2.3.3 says dq = J‡ du minimizes ‖E dq2 − dφ‖; it minimizes ‖D dq1 + E dq2 − dφ‖.
    At a nonsingular J (J‡ = J⁻¹) the latter is 0 while ‖E dq2 − dφ‖ = ‖D dq1‖ > 0."""
    rng = np.random.default_rng(1)
    for q in random_qs[:5]:
        J = idr.jacobian(robot, q, "3", "9", "6")
        D, E = J[3:, :3], J[3:, 3:]
        du = rng.normal(size=6)
        dq = impl.approx_pseudo_inverse(J) @ du
        assert np.linalg.norm(D @ dq[:3] + E @ dq[3:] - du[3:]) < 1e-9
        assert np.linalg.norm(E @ dq[3:] - du[3:]) == pytest.approx(np.linalg.norm(D @ dq[:3]), rel=1e-9)
        assert np.linalg.norm(D @ dq[:3]) > 1e-3
        # ... and the printed objective has a strictly better minimizer: E⁻¹ dφ.
        assert np.linalg.norm(E @ np.linalg.solve(E, du[3:]) - du[3:]) < 1e-12


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
@pytest.mark.parametrize("kinds", [("wrist",), ("hand_over_head",), ("arm_fully_stretched",), ("arm_fully_stretched", "wrist")])
def test_J_ddag_is_not_the_pseudoinverse_when_singular(impl, robot, q_nominal, kinds):
    """Property 2 of Section 2.3.3. Measured: at the PUMA's singularities (σ_min = 0) J‡ still
    satisfies Eq. 2.23 and 2.24 (a reflexive generalized inverse) but not both symmetry
    conditions 2.25/2.26, so J‡ ≠ J†."""
    q = q_nominal.copy()
    for kind in kinds:
        q = cirsse130.singular_configuration(kind, q)
    J = idr.jacobian(robot, q, "3", "9", "6")
    Jd = impl.approx_pseudo_inverse(J)
    np.testing.assert_allclose(J @ Jd @ J, J, atol=1e-12)
    np.testing.assert_allclose(Jd @ J @ Jd, Jd, atol=1e-12)
    asym = max(np.abs((J @ Jd).T - J @ Jd).max(), np.abs((Jd @ J).T - Jd @ J).max())
    assert asym > 0.5
    assert np.abs(Jd - impl.pseudo_inverse(J)).max() > 0.5


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_J_ddag_misses_eq_2_23_when_both_blocks_are_singular(impl, rng):
    """JJ‡J − J = −(I − EE†) D (I − B†B) in the lower-left block (Eq. 2.30) when σ_min = 0:
    non-zero for a generic D once both B and E are singular."""
    J = block_triangular(rng, [1.0, 0.5, 0.0], [2.0, 0.0, 0.0])
    err = idr.generalized_inverse_error(J, impl.approx_pseudo_inverse(J))
    assert err > 1e-2
    assert err <= impl.approximation_error_bound(J) == pytest.approx(np.linalg.norm(J, 2))


# ------------------------------------------------------------------ J‡ of a 6×n Jacobian


def wrist_jacobian(rng, n, sB, sE):
    """J = [[B, 0], [D, E]] (6×n) with B 3×(n−3) and E 3×3 of prescribed singular values, and
    a function σ_min ↦ (B†, E†) built from the same factors (no SVD involved)."""
    a = n - 3
    UB, VB, UE, VE = (np.linalg.qr(rng.normal(size=(k, k)))[0] for k in (3, a, 3, 3))
    J = np.zeros((6, n))
    J[:3, :a] = UB @ np.diag(sB) @ VB[:, :3].T
    J[3:, :a] = rng.normal(size=(3, a))
    J[3:, a:] = UE @ np.diag(sE) @ VE.T

    def pinvs(sigma_min):
        inv = lambda s: np.diag([1 / x if x >= sigma_min and x > 0 else 0.0 for x in s])  # noqa: E731
        return VB[:, :3] @ inv(sB) @ UB.T, VE @ inv(sE) @ UE.T

    return J, pinvs


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([6, 7, 8, 9]), block_spectrum, block_spectrum,
       st.sampled_from([0.0, SIGMA_MIN]))
def test_J_ddag_of_a_6_by_n_jacobian_is_the_block_formula(impl, seed, n, sB, sE, sigma_min):
    """J‡ = [[B†, 0], [−E† D B†, E†]] (n×6) for the arm columns B, D and the wrist's E, with
    B† and E† from the factors the blocks were built from; a batch equals its members."""
    rng = np.random.default_rng(seed)
    J, pinvs = wrist_jacobian(rng, n, sB, sE)
    Bp, Ep = pinvs(sigma_min)
    D = J[3:, : n - 3]
    expected = np.block([[Bp, np.zeros((n - 3, 3))], [-Ep @ D @ Bp, Ep]])
    Jd = impl.approx_pseudo_inverse(J, sigma_min)
    assert Jd.shape == (n, 6)
    np.testing.assert_allclose(Jd, expected, atol=1e-12 * max(1.0, np.abs(expected).max()))
    J2, _ = wrist_jacobian(rng, n, sE, sB)
    batch = impl.approx_pseudo_inverse(np.stack([J, J2, J]), sigma_min)
    assert batch.shape == (3, n, 6)
    np.testing.assert_allclose(batch[0], Jd, atol=1e-14)
    np.testing.assert_allclose(batch[1], impl.approx_pseudo_inverse(J2, sigma_min), atol=1e-14)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
@pytest.mark.parametrize("n", [7, 9])
def test_J_ddag_of_a_full_rank_6_by_n_jacobian_is_a_right_inverse_but_not_J_dagger(impl, rng, n):
    """With B of rank 3 and E invertible, J J‡ = I: Eq. 2.23–2.25 hold. But J‡ J has the
    lower-left block E† D (I − B† B) ≠ 0, so Eq. 2.26 fails and J‡ is not the minimum-norm
    inverse J† (for n = 6 it is J⁻¹)."""
    J, _ = wrist_jacobian(rng, n, [2.0, 1.0, 0.5], [1.5, 1.0, 0.4])
    Jd = impl.approx_pseudo_inverse(J, SIGMA_MIN)
    np.testing.assert_allclose(J @ Jd, np.eye(6), atol=1e-12)
    np.testing.assert_allclose(J @ Jd @ J, J, atol=1e-12)  # Eq. 2.23
    np.testing.assert_allclose(Jd @ J @ Jd, Jd, atol=1e-12)  # Eq. 2.24
    assert np.abs((Jd @ J).T - Jd @ J).max() > 1e-2  # Eq. 2.26 fails
    assert np.abs(Jd - np.linalg.pinv(J)).max() > 1e-2


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_wrist_blocks_of_a_6_by_7_jacobian_take_the_last_three_columns_as_the_wrist(impl, rng):
    J, _ = wrist_jacobian(rng, 7, [1.0, 1.0, 1.0], [1.0, 1.0, 1.0])
    B, D, E = impl.wrist_blocks(J)
    np.testing.assert_array_equal(B, J[:3, :4])
    np.testing.assert_array_equal(D, J[3:, :4])
    np.testing.assert_array_equal(E, J[3:, 4:])
    J[0, 4] = 1e-3  # the wrist's first column moving the wrist centre
    with pytest.raises(NotSphericalWristError, match=r"upper-right block has max \|entry\| 0.001"):
        impl.approx_pseudo_inverse(J)


# ------------------------------------------------------------------ the SVD keep rule


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 9), st.integers(1, 9), st.integers(0, 9))
def test_keep_rule_at_sigma_min_zero_counts_numpys_matrix_rank(seed, m, n, rank):
    """numpy's matrix_rank counts s > max(m, n) · eps · s_max: the same floor."""
    rng = np.random.default_rng(seed)
    r = min(rank, m, n)
    A = matrix_with_singular_values(rng, np.r_[rng.uniform(0.5, 2.0, r), np.zeros(min(m, n) - r)], m, n)
    s = np.linalg.svd(A, compute_uv=False)
    assert keep_singular_values(s, 0.0, m, n).sum() == np.linalg.matrix_rank(A) == r


def test_keep_rule_keeps_sigma_min_itself_and_works_on_batches():
    s = np.array([[2.0, 0.1, np.nextafter(0.1, 0.0)], [1.0, 1e-15, 0.0], [0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(
        keep_singular_values(s, 0.1, 3, 3), [[True, True, False], [True, False, False], [False, False, False]])
    # the floor: 3·eps·s_max = 6.7e-16 for s_max = 1 (kept above it, dropped at or below)
    np.testing.assert_array_equal(keep_singular_values([[1.0, 7e-16, 6e-16]], 0.0, 3, 3), [[True, True, False]])
    np.testing.assert_array_equal(keep_singular_values([[1.0, 7e-16, 6e-16]], 0.0, 3, 7), [[True, False, False]])


# ------------------------------------------------------------------ error bounds 2.31–2.34


def _bound_case(J, sigma_min):
    B, _, E = wrist_blocks(J)
    b_ok = kept(np.linalg.svd(B, compute_uv=False), sigma_min).all()
    e_ok = kept(np.linalg.svd(E, compute_uv=False), sigma_min).all()
    return {(True, True): "2.34", (True, False): "2.32", (False, True): "2.33", (False, False): "2.31"}[(b_ok, e_ok)]


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_approximation_error_bounds_eq_2_31_to_2_34(impl, robot, rng):
    cases = random_configurations(robot, rng, 20).tolist() + [q for _, q in near_singular_configurations(robot, rng, 100)]
    seen = set()
    for q in cases:
        J = idr.jacobian(robot, np.asarray(q), "3", "9", "6")
        B, _, E = wrist_blocks(J)
        err = idr.generalized_inverse_error(J, impl.approx_pseudo_inverse(J, SIGMA_MIN))
        bound = impl.approximation_error_bound(J, SIGMA_MIN)
        case = _bound_case(J, SIGMA_MIN)
        seen.add(case)
        report_bound = {
            "2.34": 0.0,
            "2.32": np.linalg.norm(E, 2),
            "2.33": np.linalg.norm(B, 2),
            "2.31": np.linalg.norm(J, 2),
        }[case]
        assert bound == pytest.approx(report_bound, abs=1e-15)
        assert err <= bound + 1e-12
        sB, sE = np.linalg.svd(B, compute_uv=False), np.linalg.svd(E, compute_uv=False)
        if case == "2.32":  # first line of 2.32: exactly ‖(I − E E†) E‖ = largest dropped σ of E
            assert err == pytest.approx(sE[~kept(sE, SIGMA_MIN)].max(), rel=1e-9)
        if case == "2.33":
            assert err == pytest.approx(sB[~kept(sB, SIGMA_MIN)].max(), rel=1e-9)
    assert seen == {"2.31", "2.32", "2.33", "2.34"}


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_bound_is_zero_and_error_vanishes_at_sigma_min_zero_off_singularities(impl, robot, random_qs):
    for q in random_qs:
        J = idr.jacobian(robot, q, "3", "9", "6")
        assert impl.approximation_error_bound(J) == 0.0
        assert idr.generalized_inverse_error(J, impl.approx_pseudo_inverse(J)) < 1e-12


def test_erratum_eq_3_35_sigma_max_of_Mk_can_exceed_sigma_max_of_Kc(robot, q_nominal):
    """Eq. 3.35 claims σ̄(M_k) ≤ σ̄(J J‡) σ̄(K_c) ≤ σ̄(K_c) because "velocity and coordinate frame
    transformations are orthogonal". ⁶Φ_{9,E} is not orthogonal, and σ̄(J J‡) > 1 when E is
    singular ((I − E E†) D B† ≠ 0). At the wrist singularity, δ = 0, K_c = I: σ̄(M_k) > 1."""
    q = cirsse130.singular_configuration("wrist", q_nominal)
    J = idr.jacobian(robot, q, "3", "9", "6")
    assert np.linalg.norm(J @ idr.approx_pseudo_inverse(J, SIGMA_MIN), 2) > 1.2
    M_k = idr.jacobian(robot, q, "3", "E", "0") @ cirsse130.inverse_jacobian_3_E(robot, q, "0", sigma_min=SIGMA_MIN)
    assert np.linalg.norm(M_k, 2) > 1.2
    # The spectrum argument of Section 3.3.2 survives: eigenvalues are still r + s ones and zeros.
    np.testing.assert_allclose(np.sort(np.abs(np.linalg.eigvals(M_k))), [0, 1, 1, 1, 1, 1], atol=1e-9)
    p = idr.relative_pose(robot, q, "9", "E")[:3, 3]
    Phi = idr.velocity_frame_transform(p)
    assert not np.allclose(Phi.T @ Phi, np.eye(6))


# --------------------------------------------------------------- the robot's ᵏJ‡_{3,E}


@pytest.mark.parametrize("k", FRAMES)
def test_inverse_jacobian_3_E_in_frame_k_nonsingular(robot, rng, k):
    """All three maps equal the inverse of ᵏJ_{3,E} computed directly in frame k."""
    q = random_configurations(robot, rng, 1)[0]
    J = idr.jacobian(robot, q, "3", "E", k)
    J_inv = np.linalg.inv(J)
    tol = 1e-12 * np.linalg.norm(J_inv, 2) * np.linalg.cond(J)
    for method in ("inverse", "pseudo_inverse", "approx_pseudo_inverse"):
        np.testing.assert_allclose(cirsse130.inverse_jacobian_3_E(robot, q, k, method, sigma_min=0.0), J_inv, atol=tol)


@pytest.mark.parametrize("k", FRAMES)
def test_inverse_jacobian_3_E_in_frame_k_at_singularities(robot, q_nominal, k):
    """ᵏJ‡_{3,E} ᵏJ_{3,E} = ⁶J‡_{3,9} ⁶J_{3,9} (the frame maps cancel), and changing the
    coordinate frame only right-multiplies by a rotation: ᵏJ‡ = ⁰J‡ ⁰ₖR."""
    for kind in ("arm_fully_stretched", "hand_over_head", "wrist"):
        q = cirsse130.singular_configuration(kind, q_nominal)
        Jd_k = cirsse130.inverse_jacobian_3_E(robot, q, k, sigma_min=SIGMA_MIN)
        J_k = idr.jacobian(robot, q, "3", "E", k)
        J39 = idr.jacobian(robot, q, "3", "9", "6")
        np.testing.assert_allclose(Jd_k @ J_k, idr.approx_pseudo_inverse(J39, SIGMA_MIN) @ J39, atol=1e-10)
        R_0_k = idr.relative_pose(robot, q, "0", k)[:3, :3]
        Jd_0 = cirsse130.inverse_jacobian_3_E(robot, q, "0", sigma_min=SIGMA_MIN)
        np.testing.assert_allclose(Jd_k, Jd_0 @ idr.coordinate_frame_transform(R_0_k), atol=1e-10)


def test_inverse_jacobian_3_E_refuses_singular_J_inverse_and_unknown_method(robot, q_nominal):
    q = cirsse130.singular_configuration("wrist", q_nominal)
    with pytest.raises(SingularMatrixError, match="J is singular.*use pseudo_inverse or approx_pseudo_inverse"):
        cirsse130.inverse_jacobian_3_E(robot, q, "0", "inverse")
    with pytest.raises(ConfigurationError, match="unknown method 'svd'; expected one of"):
        cirsse130.inverse_jacobian_3_E(robot, q, "0", "svd")
    with pytest.raises(idr.UnknownFrameError, match="valid frames"):
        cirsse130.inverse_jacobian_3_E(robot, q, "tool")


# --------------------------------------------------------------------------- batches


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_batched_forms_equal_single_matrix_forms(impl, robot, rng):
    qs = random_configurations(robot, rng, 4).tolist() + [q for _, q in near_singular_configurations(robot, rng, 8)]
    Js = np.array([idr.jacobian(robot, np.asarray(q), "3", "9", "6") for q in qs])
    Js[0, 3:, 3:] = 0.0  # an exactly singular E in the batch
    for sigma_min in (0.0, SIGMA_MIN):
        for f in (impl.pseudo_inverse, impl.approx_pseudo_inverse, idr.approximation_error_bound):
            batch = f(Js, sigma_min)
            np.testing.assert_allclose(batch, np.array([f(J, sigma_min) for J in Js]), atol=1e-12)
            # (a, b, 6, 6) batches keep their shape
            np.testing.assert_allclose(f(Js.reshape(3, 4, 6, 6), sigma_min), batch.reshape((3, 4) + batch.shape[1:]), atol=1e-12)
        P = impl.approx_pseudo_inverse(Js, sigma_min)
        np.testing.assert_allclose(
            idr.generalized_inverse_error(Js, P), [idr.generalized_inverse_error(J, p) for J, p in zip(Js, P)], atol=1e-12
        )
    # Moore–Penrose on the whole batch at once (thresholded: Eq. 2.24–2.26).
    P = impl.pseudo_inverse(Js, SIGMA_MIN)
    T = lambda A: np.swapaxes(A, -1, -2)  # noqa: E731
    np.testing.assert_allclose(P @ Js @ P, P, atol=1e-9)
    np.testing.assert_allclose(T(Js @ P), Js @ P, atol=1e-9)
    np.testing.assert_allclose(T(P @ Js), P @ Js, atol=1e-9)
    good = Js[1:4]
    np.testing.assert_allclose(impl.inverse(good), np.linalg.inv(good), atol=1e-9)
    with pytest.raises(SingularMatrixError):
        impl.inverse(Js)


# ------------------------------------------------------------------------ bad input


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
@pytest.mark.parametrize("bad", [-0.1, math.nan, math.inf, "big", "0.1", None, True, [0.1]])
def test_bad_sigma_min_is_refused(impl, bad):
    for f in (impl.pseudo_inverse, impl.approx_pseudo_inverse, impl.approximation_error_bound):
        with pytest.raises(ConfigurationError, match=r"^sigma_min must be (a number|finite|>= 0), got"):
            f(np.eye(6), bad)
        with pytest.raises(ValueError):
            f(np.eye(6), bad)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_J_ddag_refuses_a_non_zero_upper_right_block(impl, rng):
    J = block_triangular(rng, [1, 1, 1], [1, 1, 1])
    J[1, 4] = 1e-3
    for f in (impl.approx_pseudo_inverse, impl.approximation_error_bound):
        with pytest.raises(NotSphericalWristError, match=r"block lower-triangular.*upper-right block has max \|entry\| 0.001"):
            f(J)
    J[1, 4] = 1e-13  # rounding-level entries (e.g. from a frame transform) are accepted
    np.testing.assert_allclose(impl.approx_pseudo_inverse(J), np.linalg.inv(J), atol=1e-9)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
@pytest.mark.parametrize(
    "name,J,error,fragment",
    [
        ("pseudo_inverse", np.ones(6), ShapeError, r"matrix or a batch of matrices, got shape \(6,\)"),
        ("pseudo_inverse", np.ones((6, 0)), ShapeError, r"matrix or a batch of matrices, got shape \(6, 0\)"),
        ("inverse", np.ones((6, 5)), ShapeError, r"J must be square, got shape \(6, 5\)"),
        ("approx_pseudo_inverse", np.eye(5), ShapeError, r"shape \(\.\.\., 6, n\) with n >= 6, got \(5, 5\)"),
        ("approx_pseudo_inverse", np.ones((5, 7)), ShapeError, r"shape \(\.\.\., 6, n\) with n >= 6, got \(5, 7\)"),
        ("approx_pseudo_inverse", np.full((6, 6), np.nan), ShapeError, "contains NaN or inf"),
        ("approx_pseudo_inverse", np.eye(6) * 1j, ShapeError, "must be real, got complex"),
        ("pseudo_inverse", [["a", "b"], ["c", "d"]], ShapeError, "must be a numeric matrix"),
        ("inverse", np.zeros((6, 6)), SingularMatrixError, "J is singular"),
        ("approximation_error_bound", np.zeros((6, 7)), ShapeError, r"6x6 J, got shape \(6, 7\)"),
    ],
)
def test_bad_matrices_are_refused_with_what_was_expected(impl, name, J, error, fragment):
    with pytest.raises(error, match=fragment):
        getattr(impl, name)(J)


@pytest.mark.parametrize("invert", [inverses.inverse, reference.inverse], ids=["inverse", "reference"])
@pytest.mark.parametrize("scale", [1e-320, 1e-310, 1e-200, 1e308, 1e200])
def test_a_J_out_of_scale_is_refused_as_such_not_as_singular_nor_as_nan(invert, scale, robot, q_nominal):
    J = idr.jacobian(robot, q_nominal, "3", "9", "6")
    with pytest.raises(ShapeError, match=r"J is out of scale for an inverse: its largest \|entry\| is .*; rescale J's units"):
        invert(J * scale)


@pytest.mark.parametrize("invert", [inverses.inverse, reference.inverse], ids=["inverse", "reference"])
@pytest.mark.parametrize("scale", [1e-150, 1e150])
def test_a_well_conditioned_J_at_any_representable_scale_is_inverted(invert, scale, robot, q_nominal):
    J = idr.jacobian(robot, q_nominal, "3", "9", "6")
    np.testing.assert_allclose(invert(J * scale) * scale, np.linalg.inv(J), rtol=1e-10, atol=1e-10)


def test_singularity_is_judged_on_conditioning_whatever_the_scale():
    J = np.diag([2.0, 1.0, 0.0]) * 1e100  # in scale, and singular
    with pytest.raises(SingularMatrixError, match=r"smallest singular value 0, 0 of the largest"):
        reference.inverse(J)
    with pytest.raises(SingularMatrixError, match=r"smallest singular value 0, 0 of the largest"):
        inverses.inverse(np.stack([np.eye(3), J]))
    with pytest.raises(SingularMatrixError, match=r"J is singular \(it is zero\)"):
        reference.inverse(np.zeros((6, 6)))

"""The fast J‡ (closed form, numpy and compiled backends) equals the reference
``approx_pseudo_inverse`` followed by the report's frame change, everywhere: random,
near-singular and at-threshold configurations, single and batched, with the same errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

import inertial_dr as idr
from inertial_dr.inverses import fast as inverses
from inertial_dr.core.errors import NotSphericalWristError, ShapeError
from inertial_dr.inverses.reference import approx_pseudo_inverse
from inertial_dr.inverses.fast import approx_pseudo_inverse_3_E, approx_pseudo_inverse_fast
from inertial_dr.studies.cirsse130.closed_forms import SINGULAR_JOINT, SINGULARITIES, singular_configuration

from conftest import near_singular_configurations, random_configurations

BACKENDS = ["numpy", pytest.param("numba", marks=pytest.mark.skipif(
    not inverses.numba_available(), reason="numba not installed"))]
TOL = 1e-12


def inputs(robot, q, k="0"):
    """⁶J_{3,9}, ⁶p_{9,E}, ⁶ₖR from the library's own kinematics."""
    J = idr.jacobian(robot, q, "3", "9", "6")
    p = idr.relative_pose(robot, q, "6", "E")[:3, 3] - idr.relative_pose(robot, q, "6", "9")[:3, 3]
    R = idr.relative_pose(robot, q, "6", k)[:3, :3]
    return J, p, R


def reference(J, p, R, sigma_min):
    """ᵏJ‡_{3,E} exactly as Section 2.4.3 composes it, with the reference J‡."""
    return approx_pseudo_inverse(J, sigma_min) @ idr.velocity_frame_transform(-p) @ idr.coordinate_frame_transform(R)


def assert_close(fast, ref):
    scale = max(1.0, float(np.abs(ref).max()))
    assert np.abs(fast - ref).max() <= TOL * scale, np.abs(fast - ref).max() / scale


def stack(robot, qs, k="0"):
    J, p, R = zip(*(inputs(robot, q, k) for q in qs))
    return np.array(J), np.array(p), np.array(R)


def assert_batch_and_single_match_reference(inputs, sigma_min, backend):
    """The fast J‡, batched and one configuration at a time, equals the reference at each."""
    J, p, R = inputs
    batch = approx_pseudo_inverse_3_E(J, p, R, sigma_min, backend=backend)
    for i in range(len(J)):
        ref = reference(J[i], p[i], R[i], sigma_min)
        assert_close(batch[i], ref)
        assert_close(approx_pseudo_inverse_3_E(J[i], p[i], R[i], sigma_min, backend=backend), ref)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("sigma_min", [0.1, 0.05, 0.0])
def test_fast_equals_reference_at_random_configurations(robot, rng, backend, sigma_min):
    assert_batch_and_single_match_reference(stack(robot, random_configurations(robot, rng, 60)), sigma_min, backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_fast_equals_reference_near_singularities(robot, rng, backend):
    qs = [q for _, q in near_singular_configurations(robot, rng, 40)]
    for kind in SINGULARITIES:  # exactly singular, then tiny to moderate offsets
        for offset in (0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-2, -1e-3):
            q = singular_configuration(kind, random_configurations(robot, rng, 1)[0])
            q[3 + SINGULAR_JOINT[kind]] += offset
            qs.append(q)
    inputs = stack(robot, qs)
    for sigma_min in (0.1, 0.0):
        assert_batch_and_single_match_reference(inputs, sigma_min, backend)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("block", ["B", "E"])
@pytest.mark.parametrize("which", [-1, -2])
def test_threshold_exactly_at_and_around_a_singular_value(robot, rng, backend, block, which):
    """σ_min set to (1 + ε) times a singular value of B or E: the keep/drop decision (and so
    the result, which jumps there) must be the reference's on both sides and at equality."""
    q = random_configurations(robot, rng, 1)[0]
    J, p, R = inputs(robot, q)
    blk = J[:3, :3] if block == "B" else J[3:, 3:]
    sigma = np.linalg.svd(blk, compute_uv=False)[which]
    for eps in (0.0, 1e-15, -1e-15, 1e-12, -1e-12, 1e-9, -1e-9, 1e-6, -1e-6, 1e-3, -1e-3):
        sigma_min = sigma * (1.0 + eps)
        ref = reference(J, p, R, sigma_min)
        assert_close(approx_pseudo_inverse_3_E(J, p, R, sigma_min, backend=backend), ref)
        assert_close(approx_pseudo_inverse_3_E(J[None], p[None], R[None], sigma_min, backend=backend)[0], ref)


def _orthogonal(rng):
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return Q


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("sB,sE", [
    ((1.0, 0.5, 0.0), (1.0, 1.0, 1.0)),  # B rank 2: one direction dropped
    ((0.8, 0.05, 0.01), (1.0, 0.3, 0.2)),  # B keeps one
    ((0.05, 0.02, 0.0), (0.9, 0.9, 0.0)),  # B all dropped; E a repeated pair kept
    ((0.0, 0.0, 0.0), (0.5, 0.5, 0.5)),  # B = 0; E a multiple of a rotation
    ((0.3, 0.3, 0.3), (2.0, 0.1, 0.1)),  # threshold exactly on a repeated value
    ((0.1 * (1 + 1e-7), 0.1, 0.1 * (1 - 1e-7)), (1.0, 0.7, 0.4)),  # a cluster straddling it
    ((1.0, 0.1001, 0.0999), (1.0, 0.2, 0.0999)),  # kept and dropped close together: ill-posed directions
    ((1.0, 0.1002, 0.0998), (0.1003, 0.0997, 0.01)),
])
def test_synthetic_blocks_cover_every_branch(rng, backend, sB, sE):
    """Blocks with prescribed singular values: all kept, one or two or all dropped,
    repeated values, exact zeros and clusters at the threshold."""
    sigma_min = 0.1
    J = np.zeros((6, 6))
    J[:3, :3] = _orthogonal(rng) @ np.diag(sB) @ _orthogonal(rng).T
    J[3:, 3:] = _orthogonal(rng) @ np.diag(sE) @ _orthogonal(rng).T
    J[3:, :3] = rng.normal(size=(3, 3))
    p, R = rng.normal(size=3) * 0.2, _orthogonal(rng)
    ref = reference(J, p, R, sigma_min)
    assert_close(approx_pseudo_inverse_3_E(J, p, R, sigma_min, backend=backend), ref)
    assert_close(approx_pseudo_inverse_fast(J, sigma_min), approx_pseudo_inverse(J, sigma_min))


@pytest.mark.skipif(not inverses.numba_available(), reason="numba not installed")
def test_compiled_kernel_takes_the_closed_form_almost_everywhere(robot, rng):
    """The equality tests above would pass trivially if every matrix fell back to the
    reference: the kernel must decide in closed form for nearly all configurations,
    including those with a block below the threshold."""
    from inertial_dr.inverses import _kernels as kern

    qs = np.vstack([random_configurations(robot, rng, 200),
                    [q for _, q in near_singular_configurations(robot, rng, 60)]])
    J, p, R = stack(robot, qs)
    out, codes = np.empty(J.shape), np.empty(len(J), dtype=np.int64)
    kern.jddag_3_E_batch(J, p, R, inverses._kernel_params(0.1), out, codes)
    sB = np.linalg.svd(J[:, :3, :3], compute_uv=False)[:, -1]
    sE = np.linalg.svd(J[:, 3:, 3:], compute_uv=False)[:, -1]
    singular_region = (np.minimum(sB, sE) < 0.1) & (codes == 0)
    assert np.mean(codes == 0) > 0.9  # closed form
    assert singular_region.sum() > 0.2 * len(J)
    assert np.all(codes <= 1)  # the rest by LAPACK inside the kernel; none left to the reference


@pytest.mark.skipif(not inverses.numba_available(), reason="numba not installed")
def test_compiled_kernel_leaves_only_threshold_ties_to_the_reference(robot, rng):
    from inertial_dr.inverses import _kernels as kern

    def code(J, sigma_min):
        return kern.jddag_3_E(J, np.zeros(3), np.eye(3), inverses._kernel_params(sigma_min), np.empty((6, 6)))

    J = np.zeros((6, 6))
    J[:3, :3] = _orthogonal(rng) @ np.diag([1.0, 0.1001, 0.0999]) @ _orthogonal(rng).T
    J[3:, 3:] = _orthogonal(rng)
    assert code(J, 0.1) == 1  # the closed form declines (ill-separated directions); LAPACK decides
    J, _, _ = inputs(robot, random_configurations(robot, rng, 1)[0])
    sigma = np.linalg.svd(J[:3, :3], compute_uv=False)[-1]
    assert code(J, sigma) == 2  # an exact tie: the reference's own SVD decides
    assert code(J, sigma * (1 + 4e-15)) == 2  # a few ulps apart: two LAPACK builds could disagree
    assert code(J, sigma * (1 + 1e-9)) in (0, 1)


def test_numpy_closed_form_certifies_well_conditioned_blocks(robot, rng):
    J, _, _ = stack(robot, random_configurations(robot, rng, 100))
    _, ok = inverses._certified_inv3(np.ascontiguousarray(J[:, :3, :3]), 0.1**2)
    s = np.linalg.svd(J[:, :3, :3], compute_uv=False)[:, -1]
    assert np.all(ok <= (s > 0.1))  # never certifies a block the reference would threshold
    assert ok[s > 0.2].all()  # and certifies the clearly nonsingular ones


def test_fast_batch_keeps_shapes_and_broadcasts(robot, rng):
    J, p, R = stack(robot, random_configurations(robot, rng, 12))
    ref = approx_pseudo_inverse(J, 0.1)
    assert_close(approx_pseudo_inverse_fast(J.reshape(3, 4, 6, 6), 0.1).reshape(12, 6, 6), ref)
    full = approx_pseudo_inverse_3_E(J.reshape(3, 4, 6, 6), p.reshape(3, 4, 3), R[0], 0.1)
    assert full.shape == (3, 4, 6, 6)
    assert_close(full.reshape(12, 6, 6)[5], reference(J[5], p[5], R[0], 0.1))
    # R omitted: frame 6
    assert_close(approx_pseudo_inverse_3_E(J[0], p[0], None, 0.1), reference(J[0], p[0], np.eye(3), 0.1))


@pytest.mark.parametrize("backend", BACKENDS)
def test_fast_raises_the_reference_errors(robot, q_nominal, backend):
    J, p, R = inputs(robot, q_nominal)
    bad = J.copy()
    bad[0, 4] = 0.3  # not block lower-triangular
    for args in ((bad, p, R), (bad[None], p[None], R[None])):
        with pytest.raises(NotSphericalWristError):
            approx_pseudo_inverse_3_E(*args, 0.1, backend=backend)
    nan = J.copy()
    nan[4, 1] = math.nan
    with pytest.raises(ShapeError):
        approx_pseudo_inverse_3_E(nan, p, R, 0.1, backend=backend)
    with pytest.raises(ShapeError):
        approx_pseudo_inverse_3_E(J[:5], p, R, 0.1, backend=backend)
    with pytest.raises(ShapeError):
        approx_pseudo_inverse_3_E(J, p[:2], R, 0.1, backend=backend)
    for sigma_min in (-0.1, math.nan, "x"):
        with pytest.raises(ValueError):
            approx_pseudo_inverse_3_E(J, p, R, sigma_min, backend=backend)
    with pytest.raises(ValueError):
        approx_pseudo_inverse_3_E(J, p, R, 0.1, backend="fortran")
    with pytest.raises(NotSphericalWristError):
        approx_pseudo_inverse_fast(bad, 0.1)


@pytest.mark.skipif(not inverses.numba_available(), reason="numba not installed")
@pytest.mark.parametrize("sigma_min", [0.1, 0.0])
def test_compiled_law_step_equals_the_numpy_law(robot, rng, sigma_min):
    """JddagLaw.delta_theta on the compiled step equals its numpy path (Eq. 3.6) at random,
    singular and near-singular configurations, for a non-trivial K_c."""
    from inertial_dr.control import BoundLaw, JddagLaw
    from inertial_dr.studies.cirsse130.closed_forms import SINGULAR_JOINT, SINGULARITIES, singular_configuration
    from inertial_dr.kinematics.poses import frame_pose

    q0 = np.r_[0.0, 0.0, 0.0, np.radians((4, -20, 160, 0, 40, 0))]
    Kc = np.diag([1.0, 0.8, 0.9, 1.2, 0.7, 1.1])
    law = JddagLaw(Kc=Kc, sigma_min=sigma_min).bind(robot, np.r_[0.1, 0.2, -0.1, q0[3:]], frame_pose(robot, q0, "E"))
    assert law._kernel is not None
    for i in range(300):
        q = robot.random_configuration(rng)
        if i % 2:
            q = singular_configuration(SINGULARITIES[i % 3], q)
            q[3:] += rng.normal(0, 1e-3 if i % 4 == 1 else 0.0, 6)
        T = frame_pose(robot, q, "E")
        fast, ref = law.delta_theta(q[3:], T), BoundLaw.delta_theta(law, q[3:], T)  # the numpy path
        np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(ref).max()))

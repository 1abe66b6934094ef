"""The fast maps equal the reference definitions, with the same errors: the public
``inverse``, ``pseudo_inverse``, ``approx_pseudo_inverse`` (compiled and numpy backends)
against :mod:`inertial_dr.inverses.reference`, and ᵏJ‡_{3,E} against the reference
``approx_pseudo_inverse`` followed by the report's frame change. Random, near-singular,
ill-conditioned and at-threshold matrices, single and batched, every input kind."""

from __future__ import annotations

import math

import numpy as np
import pytest

import inertial_dr as idr
from inertial_dr import inverses as public
from inertial_dr.core.errors import ConfigurationError, NotSphericalWristError, ShapeError
from inertial_dr.inverses import fast, reference
from inertial_dr.inverses._compiled import FAST_EIG_TOL
from inertial_dr.inverses.reference import approx_pseudo_inverse
from inertial_dr.inverses.fast import approx_pseudo_inverse_3_E, approx_pseudo_inverse_fast
from inertial_dr.studies.cirsse130.closed_forms import SINGULAR_JOINT, SINGULARITIES, singular_configuration

from conftest import near_singular_configurations, random_configurations

needs_numba = pytest.mark.skipif(not fast.numba_available(), reason="numba not installed")
BACKENDS = ["numpy", pytest.param("numba", marks=needs_numba)]
PUBLIC_BACKENDS = ["auto", "numpy", pytest.param("numba", marks=needs_numba)]
TOL = 1e-12  # the stated agreement: |fast − reference| ≤ TOL · max(1, max |reference|)


def inputs(robot, q, k="0"):
    """⁶J_{3,9}, ⁶p_{9,E}, ⁶ₖR from the library's own kinematics."""
    J = idr.jacobian(robot, q, "3", "9", "6")
    p = idr.relative_pose(robot, q, "6", "E")[:3, 3] - idr.relative_pose(robot, q, "6", "9")[:3, 3]
    R = idr.relative_pose(robot, q, "6", k)[:3, :3]
    return J, p, R


def reference_3_E(J, p, R, sigma_min):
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
        ref = reference_3_E(J[i], p[i], R[i], sigma_min)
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
        ref = reference_3_E(J, p, R, sigma_min)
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
    ref = reference_3_E(J, p, R, sigma_min)
    assert_close(approx_pseudo_inverse_3_E(J, p, R, sigma_min, backend=backend), ref)
    assert_close(approx_pseudo_inverse_fast(J, sigma_min), approx_pseudo_inverse(J, sigma_min))


@needs_numba
def test_compiled_kernel_takes_the_closed_form_almost_everywhere(robot, rng):
    """The equality tests above would pass trivially if every matrix fell back to the
    reference: the kernel must decide in closed form for nearly all configurations,
    including those with a block below the threshold."""
    from inertial_dr.inverses import _kernels as kern

    qs = np.vstack([random_configurations(robot, rng, 200),
                    [q for _, q in near_singular_configurations(robot, rng, 60)]])
    J, p, R = stack(robot, qs)
    out, codes = np.empty(J.shape), np.empty(len(J), dtype=np.int64)
    kern.jddag_3_E_batch(J, p, R, fast._kernel_params(0.1), out, codes)
    sB = np.linalg.svd(J[:, :3, :3], compute_uv=False)[:, -1]
    sE = np.linalg.svd(J[:, 3:, 3:], compute_uv=False)[:, -1]
    singular_region = (np.minimum(sB, sE) < 0.1) & (codes == 0)
    assert np.mean(codes == 0) > 0.9  # closed form
    assert singular_region.sum() > 0.2 * len(J)
    assert np.all(codes <= 1)  # the rest by LAPACK inside the kernel; none left to the reference


@needs_numba
def test_compiled_kernel_leaves_only_threshold_ties_to_the_reference(robot, rng):
    from inertial_dr.inverses import _kernels as kern

    def code(J, sigma_min):
        return kern.jddag_3_E(J, np.zeros(3), np.eye(3), fast._kernel_params(sigma_min), np.empty((6, 6)))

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
    _, ok = fast._certified_inv3(np.ascontiguousarray(J[:, :3, :3]), 0.1**2)
    s = np.linalg.svd(J[:, :3, :3], compute_uv=False)[:, -1]
    assert np.all(ok <= (s > 0.1))  # never certifies a block the reference would threshold
    assert ok[s > 0.2].all()  # and certifies the clearly nonsingular ones


def test_fast_batch_keeps_shapes_and_broadcasts(robot, rng):
    J, p, R = stack(robot, random_configurations(robot, rng, 12))
    ref = approx_pseudo_inverse(J, 0.1)
    assert_close(approx_pseudo_inverse_fast(J.reshape(3, 4, 6, 6), 0.1).reshape(12, 6, 6), ref)
    full = approx_pseudo_inverse_3_E(J.reshape(3, 4, 6, 6), p.reshape(3, 4, 3), R[0], 0.1)
    assert full.shape == (3, 4, 6, 6)
    assert_close(full.reshape(12, 6, 6)[5], reference_3_E(J[5], p[5], R[0], 0.1))
    # R omitted: frame 6
    assert_close(approx_pseudo_inverse_3_E(J[0], p[0], None, 0.1), reference_3_E(J[0], p[0], np.eye(3), 0.1))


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


@needs_numba
@pytest.mark.parametrize("sigma_min", [0.1, 0.0])
def test_compiled_law_step_equals_the_numpy_law(robot, rng, sigma_min):
    """JddagLaw.delta_theta on the compiled step equals its numpy path (Eq. 3.6) at random,
    singular and near-singular configurations, for a non-trivial K_c."""
    from inertial_dr.control import BoundLaw, JddagLaw
    from inertial_dr.studies.cirsse130.closed_forms import SINGULARITIES, singular_configuration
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


# ------------------------------------------------- public J⁻¹, J†, J‡ against the reference

MAPS = {  # name → (public, reference, takes σ_min)
    "inverse": (public.inverse, reference.inverse, False),
    "pseudo_inverse": (public.pseudo_inverse, reference.pseudo_inverse, True),
    "approx_pseudo_inverse": (public.approx_pseudo_inverse, reference.approx_pseudo_inverse, True),
}


def outcome(f, *args, **kwargs):
    """f's value, or (type, message) of what it raised."""
    try:
        return f(*args, **kwargs)
    except Exception as exc:  # noqa: BLE001 - compared with the reference's below
        return type(exc), str(exc)


def assert_same_outcome(name, J, sigma_min, backend):
    """The public map gives the reference's value (to TOL) or raises its error, word for word."""
    pub, ref, takes_sigma = MAPS[name]
    args = (J, sigma_min) if takes_sigma else (J,)
    expected, got = outcome(ref, *args), outcome(pub, *args, backend=backend)
    if isinstance(expected, tuple):
        assert got == expected
    else:
        assert not isinstance(got, tuple), got
        assert got.shape == expected.shape
        assert_close(got, expected)


def robot_jacobians(robot, rng, n_random=40, n_singular=40):
    qs = np.vstack([random_configurations(robot, rng, n_random), [q for _, q in near_singular_configurations(robot, rng, n_singular)]])
    for kind in SINGULARITIES:
        qs = np.vstack([qs, singular_configuration(kind, qs[0])])
    J_3_9 = np.array([idr.jacobian(robot, q, "3", "9", "6") for q in qs])
    J_3_E = np.array([idr.jacobian(robot, q, "3", "E", "0") for q in qs])
    return J_3_9, J_3_E


@pytest.mark.parametrize("backend", PUBLIC_BACKENDS)
def test_public_maps_equal_the_reference_on_robot_jacobians(robot, rng, backend):
    J_3_9, J_3_E = robot_jacobians(robot, rng)
    for sigma_min in (0.1, 0.05, 0.0):
        for name, Js in (("pseudo_inverse", J_3_E), ("pseudo_inverse", J_3_9), ("approx_pseudo_inverse", J_3_9)):
            for J in Js:
                assert_same_outcome(name, J, sigma_min, backend)
            assert_same_outcome(name, Js, sigma_min, backend)
            assert_same_outcome(name, Js[:80].reshape((2, 40, 6, 6)), sigma_min, backend)
    for Js in (J_3_E, J_3_9):
        for J in Js:  # exactly singular ones raise the reference's SingularMatrixError
            assert_same_outcome("inverse", J, None, backend)
        regular = Js[np.linalg.svd(Js, compute_uv=False)[:, -1] > 1e-6]
        assert len(regular) >= 40
        assert_same_outcome("inverse", regular, None, backend)
        assert_same_outcome("inverse", Js, None, backend)  # one singular J: the batch raises


def matrix_with_singular_values(rng, s):
    U, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    return U @ np.diag(s) @ V.T


@pytest.mark.parametrize("backend", PUBLIC_BACKENDS)
@pytest.mark.parametrize("cond", [1.0, 10.0, 1e3, 2e3, 3e3, 1e4, 1e8, 1e15, 1e17])
def test_public_inverse_and_pseudo_inverse_equal_the_reference_at_any_condition_number(rng, backend, cond):
    """Up to cond ~3e3 the compiled LU answers; beyond, the reference SVD does: either way the
    value is the reference's, and at cond 1e17 (singular to machine precision) the error."""
    for scale in (1.0, 1e-3, 1e4):
        J = scale * matrix_with_singular_values(rng, np.geomspace(1.0, 1.0 / cond, 6))
        Js = np.stack([J, scale * matrix_with_singular_values(rng, np.geomspace(1.0, 1.0 / cond, 6))])
        for A in (J, Js):
            assert_same_outcome("inverse", A, None, backend)
            for sigma_min in (0.0, 0.5 * scale / cond, 2 * scale / cond):
                assert_same_outcome("pseudo_inverse", A, sigma_min, backend)


@pytest.mark.parametrize("backend", PUBLIC_BACKENDS)
@pytest.mark.parametrize("which", [-1, -2, 0])
def test_public_pseudo_inverse_at_and_around_a_singular_value(rng, backend, which):
    """σ_min within rounding of a singular value: the keep/drop decision is the reference's."""
    J = matrix_with_singular_values(rng, [2.0, 1.5, 1.0, 0.7, 0.5, 0.3])
    sigma = np.linalg.svd(J, compute_uv=False)[which]
    for eps in (0.0, 1e-15, -1e-15, 1e-12, -1e-12, 1e-9, -1e-9, 1e-6, -1e-6, 1e-3, -1e-3):
        assert_same_outcome("pseudo_inverse", J, sigma * (1.0 + eps), backend)
        assert_same_outcome("pseudo_inverse", J[None], sigma * (1.0 + eps), backend)


def test_public_maps_take_every_input_kind_to_the_same_values(robot, q_nominal):
    """Lists, Fortran order, strided views, read-only arrays, integers and float32 take the
    checked path to the kernels (or the reference) and give the reference's values."""
    J = idr.jacobian(robot, q_nominal, "3", "9", "6")
    readonly = J.copy()
    readonly.setflags(write=False)
    big = np.zeros((12, 12))
    big[::2, ::2] = J
    kinds = [J.tolist(), np.asfortranarray(J), big[::2, ::2], readonly, np.round(J * 10).astype(int),
             J.astype(np.float32), np.broadcast_to(J, (3, 6, 6)), np.float64(0.1) * J]
    for A in kinds:
        for name in MAPS:
            for sigma_min in (0.1, np.float64(0.1), 0, 1):
                if name != "inverse" or sigma_min == 0.1:
                    assert_same_outcome(name, A, sigma_min, "auto")


NAN_J, INF_J = np.eye(6), np.eye(6)
NAN_J[4, 1], INF_J[2, 2] = math.nan, -math.inf
NOT_WRIST = np.eye(6)
NOT_WRIST[0, 4] = 0.3
BAD_MATRICES = {
    "nan": NAN_J, "inf": INF_J, "not block lower-triangular": NOT_WRIST, "singular": np.diag([1.0] * 5 + [0.0]),
    "5x5": np.eye(5), "vector": np.ones(6), "6x5": np.ones((6, 5)), "strings": [["a"] * 6] * 6, "complex": np.eye(6) * 1j,
    "empty": np.ones((6, 0)), "ragged": [[1.0, 2.0], [3.0]], "None": None,
}


@pytest.mark.parametrize("backend", PUBLIC_BACKENDS)
@pytest.mark.parametrize("name", list(MAPS))
@pytest.mark.parametrize("bad", list(BAD_MATRICES))
def test_public_maps_raise_the_reference_errors_for_bad_matrices(backend, name, bad):
    """Word for word the reference's error (or value: a 6×5 J has a J†), alone and in a batch."""
    J = BAD_MATRICES[bad]
    assert_same_outcome(name, J, 0.1, backend)
    if isinstance(J, np.ndarray) and J.shape == (6, 6):
        batch = np.stack([np.eye(6), J, 2 * np.eye(6)])
        assert_same_outcome(name, batch, 0.1, backend)


@pytest.mark.parametrize("backend", PUBLIC_BACKENDS)
@pytest.mark.parametrize("name", ["pseudo_inverse", "approx_pseudo_inverse"])
@pytest.mark.parametrize("sigma_min", ["abc", "0.1", None, -0.1, -1, math.nan, math.inf, True, [0.1], np.array([0.1])])
def test_public_maps_raise_the_reference_errors_for_a_bad_sigma_min(backend, name, sigma_min):
    for J in (np.eye(6), np.stack([np.eye(6)] * 3), BAD_MATRICES["nan"]):
        assert_same_outcome(name, J, sigma_min, backend)
    with pytest.raises(ConfigurationError, match="^sigma_min must be"):
        MAPS[name][0](np.eye(6), sigma_min, backend=backend)


@pytest.mark.parametrize("name", list(MAPS))
def test_public_maps_refuse_an_unknown_backend(name):
    with pytest.raises(ConfigurationError, match="backend must be one of auto, numba, numpy; got 'fortran'"):
        MAPS[name][0](np.eye(6), backend="fortran")


@needs_numba
def test_compiled_maps_answer_in_the_kernel_almost_everywhere(robot, rng):
    """The equality tests above would pass trivially if every matrix fell back to the
    reference: the compiled J⁻¹ must answer for nearly all regular robot Jacobians, and J‡
    for all of them, singular region included; neither may certify past its claim."""
    from inertial_dr.inverses import _kernels as kern

    J_3_9, J_3_E = robot_jacobians(robot, rng, 200, 60)
    out, codes = np.empty(J_3_9.shape), np.empty(len(J_3_9), dtype=np.int64)
    kern.certified_inverse_batch(J_3_E, fast._kernel_params(0.0), out, codes)
    s = np.linalg.svd(J_3_E, compute_uv=False)
    cond = s[:, 0] / s[:, -1]
    assert np.mean(codes[:200] == 0) > 0.9
    assert np.all(codes[cond > np.sqrt(6 / FAST_EIG_TOL)] == 2)  # ‖J‖_F ≤ √6 ‖J‖₂
    kern.certified_inverse_batch(J_3_E, fast._kernel_params(0.1), out, codes)
    assert np.all(codes[s[:, -1] < 0.1] == 2)  # J† drops a value: never J⁻¹
    kern.pseudo_inverse_batch(J_3_E, fast._kernel_params(0.1), out, codes)
    assert np.all(codes[s[:, -1] < 0.1] == 1) and np.all(codes[s[:, -1] > 0.2] == 0)
    assert np.mean(codes <= 1) > 0.9
    kern.jddag_batch(J_3_9, fast._kernel_params(0.1), out, codes)
    assert np.all(codes <= 1)
    assert np.mean(codes == 0) > 0.9


@needs_numba
@pytest.mark.parametrize("s,sigma_min,code", [
    ([2.0, 1.5, 1.0, 0.7, 0.5, 0.3], 0.1, 0),  # all kept, well conditioned: LU
    ([2.0, 1.5, 1.0, 0.7, 0.5, 0.05], 0.1, 1),  # one dropped, far from the kept: the kernel's SVD
    ([2.0, 1.5, 1.0, 0.7, 0.5, 0.0], 0.1, 1),  # rank 5
    ([2.0, 1.5, 1.0, 0.7, 0.5, 0.0], 0.0, 2),  # rank 5, σ_min = 0: rounding noise at the floor
    ([2.0, 1.5, 1.0, 0.10005, 0.09995, 0.05], 0.1, 2),  # kept and dropped 1e-4 apart: the reference
    ([1.0, 1.0, 1.0, 1.0, 1.0, 1e-5], 0.0, 2),  # a kept value at 1e-5 s_max: the reference
    ([1.0, 1.0, 1.0, 1.0, 0.1, 1e-5], 0.1, 2),  # a value at σ_min: the reference
])
def test_compiled_pseudo_inverse_leaves_ill_posed_cases_to_the_reference(rng, s, sigma_min, code):
    from inertial_dr.inverses import _kernels as kern

    J = matrix_with_singular_values(rng, s)
    if code == 2 and s[4] == 0.1:
        J *= 0.1 / np.linalg.svd(J, compute_uv=False)[4]  # exactly at the threshold in double precision
    out = np.empty((6, 6))
    assert kern.pseudo_inverse(J, fast._kernel_params(sigma_min), out) == code
    assert_same_outcome("pseudo_inverse", J, sigma_min, "numba")


# --------------------------------------------------------- ᵏJ‡_{3,E}: NaN and inf are refused


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("where", ["J", "p", "R"])
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_fast_J_ddag_3_E_refuses_nan_and_inf_in_every_input(robot, q_nominal, backend, where, value):
    J, p, R = inputs(robot, q_nominal)
    args = {"J": J.copy(), "p": p.copy(), "R": R.copy()}
    args[where][(1,) * args[where].ndim] = value
    name = {"J": "J_3_9_in_6", "p": "p_9_E_in_6", "R": "R_6_k"}[where]
    with pytest.raises(ShapeError, match=f"^{name} contains NaN or inf$"):
        approx_pseudo_inverse_3_E(args["J"], args["p"], args["R"], 0.1, backend=backend)
    batch = [np.stack([x, x]) for x in (J, p, R)]
    batch[["J", "p", "R"].index(where)][1] = args[where]
    with pytest.raises(ShapeError, match=f"^{name} contains NaN or inf$"):
        approx_pseudo_inverse_3_E(*batch, 0.1, backend=backend)

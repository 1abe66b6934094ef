"""DLS, variable DLS, SDLS and Jᵀ against independent oracles, and every registered law's
linearisation against central differences of its own Δθ_d in the measured pose."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from inertial_dr.control.laws import LAWS, DlsLaw, SdlsLaw, TransposeLaw, VariableDlsLaw, law_by_name
from inertial_dr.control.laws.dls import damped_inverse
from inertial_dr.control.laws.sdls import sdls_step
from inertial_dr.core.errors import ConfigurationError


def tool_pose(robot, q):
    d = robot.model.createData()
    pin.framesForwardKinematics(robot.model, d, q)
    return d.oMf[robot.frame_id(robot.roles.tool)].homogeneous.copy(), d.oMf[robot.frame_id(robot.roles.mount)].rotation


def mount_jacobian_fd(robot, q, h=1e-6):
    """ᵐJ_{m,E} by central differences of the tool pose over the arm joints (world twist, then mount coords)."""
    _, R_0_m = tool_pose(robot, q)
    cols = []
    for j in robot.arm_v:
        dv = np.zeros(robot.nv)
        dv[j] = h
        Tp, _ = tool_pose(robot, pin.integrate(robot.model, q, dv))
        Tm, _ = tool_pose(robot, pin.integrate(robot.model, q, -dv))
        lin = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        ang = pin.log3(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
        cols.append(np.r_[R_0_m.T @ lin, R_0_m.T @ ang])
    return np.array(cols).T


def pose_with_error(T_des, e):
    """A measured pose whose inertial error (Eq. 3.37–3.40) from T_des is e to first order."""
    T = T_des.copy()
    T[:3, 3] -= e[:3]
    T[:3, :3] = pin.exp3(-e[3:]) @ T_des[:3, :3]
    return T


@pytest.fixture
def q_off(q_nominal):
    """A pose off the nominal one and off the base's zero (tilted, panned)."""
    q = q_nominal.copy()
    q[:3] = [0.2, 0.1, 0.4]
    q[3:] += np.radians([10.0, -15.0, 20.0, 30.0, -25.0, 40.0])
    return q


@pytest.mark.parametrize("damping", [0.0, 0.05, 0.3])
def test_dls_equals_the_normal_equations_solved_directly(robot, q_off, damping):
    law = DlsLaw(damping=damping).bind(robot, q_off, tool_pose(robot, q_off)[0])
    J = mount_jacobian_fd(robot, q_off)
    direct = np.linalg.solve(J.T @ J + damping**2 * np.eye(6), J.T)
    np.testing.assert_allclose(law.jacobian_inverse(q_off[3:]), direct, atol=1e-6 * np.abs(direct).max())


def test_damped_inverse_equals_normal_equations_on_random_rectangular_matrices(rng):
    for m, n in ((6, 6), (6, 7), (6, 4)):
        J = rng.normal(size=(m, n))
        lam = 0.2
        np.testing.assert_allclose(damped_inverse(J, lam), np.linalg.solve(J.T @ J + lam**2 * np.eye(n), J.T),
                                   atol=1e-12)


def test_variable_dls_is_the_exact_inverse_outside_the_region_and_damped_by_the_schedule_inside(robot, q_nominal):
    T = tool_pose(robot, q_nominal)[0]
    J = mount_jacobian_fd(robot, q_nominal)
    sigma_n = np.linalg.svd(J, compute_uv=False)[-1]
    outside = VariableDlsLaw(epsilon=0.5 * sigma_n, damping_max=0.3).bind(robot, q_nominal, T)
    np.testing.assert_allclose(outside.jacobian_inverse(q_nominal[3:]), np.linalg.inv(J), atol=1e-5)
    eps, lam_max = 2.0 * sigma_n, 0.3
    inside = VariableDlsLaw(epsilon=eps, damping_max=lam_max).bind(robot, q_nominal, T)
    lam2 = (1.0 - (sigma_n / eps) ** 2) * lam_max**2  # Chiaverini et al. 1994, Eq. 14
    direct = np.linalg.solve(J.T @ J + lam2 * np.eye(6), J.T)
    np.testing.assert_allclose(inside.jacobian_inverse(q_nominal[3:]), direct, atol=1e-5)


def _sdls_by_the_paper(J, e, gamma_max):
    """Buss & Kim (2005) Section 4 written out element by element, two 3-row end effectors."""
    m, n = J.shape
    U, s, Vt = np.linalg.svd(J)
    k = m // 3
    rho = [[math.sqrt(sum(J[3 * l + r, j] ** 2 for r in range(3))) for j in range(n)] for l in range(k)]
    total = np.zeros(n)
    for i in range(min(m, n)):
        if s[i] < 1e-12 * s[0]:
            continue
        alpha = sum(U[r, i] * e[r] for r in range(m))
        N = sum(math.sqrt(sum(U[3 * l + r, i] ** 2 for r in range(3))) for l in range(k))
        M = sum(abs(Vt[i, j]) * sum(rho[l][j] for l in range(k)) for j in range(n)) / s[i]
        gamma = min(1.0, N / M) * gamma_max
        phi = alpha / s[i] * Vt[i]
        if np.max(np.abs(phi)) > gamma:
            phi = gamma * phi / np.max(np.abs(phi))
        total += phi
    if np.max(np.abs(total)) > gamma_max:
        total = gamma_max * total / np.max(np.abs(total))
    return total


def test_sdls_follows_buss_and_kims_clamping_on_random_jacobians(rng):
    clamped = 0
    for trial in range(40):
        n = (6, 7, 5)[trial % 3]
        J = rng.normal(size=(6, n)) * rng.uniform(0.1, 2.0, size=(6, 1))
        if trial % 4 == 0:  # near-singular: one tiny singular value
            U, s, Vt = np.linalg.svd(J, full_matrices=False)
            s[-1] = 1e-4
            J = (U * s) @ Vt
        e = rng.normal(size=6) * rng.choice([1e-3, 0.1, 1.0])
        want = _sdls_by_the_paper(J, e, math.pi / 4)
        got = sdls_step(J, e, math.pi / 4)
        np.testing.assert_allclose(got, want, atol=1e-12)
        clamped += not np.allclose(got, np.linalg.pinv(J) @ e)
    assert clamped >= 10  # the clamps were exercised, not only the pseudoinverse


def test_sdls_never_moves_a_joint_more_than_gamma_max(robot, q_nominal):
    T = tool_pose(robot, q_nominal)[0]
    law = SdlsLaw(gamma_max=0.05).bind(robot, q_nominal, T)
    step = law.delta_theta(q_nominal[3:], pose_with_error(T, np.array([0.3, -0.2, 0.1, 0.5, 0.2, -0.4])))
    assert np.abs(step).max() <= 0.05 + 1e-15


def test_transpose_law_is_alpha_times_jacobian_transpose_with_unit_gain_on_the_stiffest_direction(robot, q_nominal):
    T = tool_pose(robot, q_nominal)[0]
    law = TransposeLaw().bind(robot, q_nominal, T)
    J = mount_jacobian_fd(robot, q_nominal)
    s_max = np.linalg.svd(J, compute_uv=False)[0]
    np.testing.assert_allclose(law.jacobian_inverse(q_nominal[3:]), J.T / s_max**2, atol=1e-6)
    fixed = TransposeLaw(alpha=0.7).bind(robot, q_nominal, T)
    np.testing.assert_allclose(fixed.jacobian_inverse(q_nominal[3:]), 0.7 * J.T, atol=1e-6)


@pytest.mark.parametrize("name", sorted(LAWS))
def test_linearization_is_the_derivative_of_delta_theta_in_the_error(robot, q_off, name):
    if name in ("qp", "pink"):
        pytest.importorskip({"qp": "qpsolvers", "pink": "pink"}[name])  # the `laws` extra
    Kc = np.diag([1.0, 0.8, 1.2, 0.9, 1.1, 1.0])
    law = law_by_name(name, Kc=Kc)
    theta = q_off[3:].copy()
    q_bind = q_off.copy()
    q_bind[:3] = 0.0  # nominal base differs from where the tool pose came from: the law must not care
    T_des = tool_pose(robot, q_off)[0]
    bound = law.bind(robot, q_bind, T_des)
    h = 1e-5  # IK iterates to 1e-12: its error is 1e-7 of h
    fd = np.empty((robot.n_arm, 6))
    for k in range(6):
        de = np.zeros(6)
        de[k] = h
        fd[:, k] = (bound.delta_theta(theta, pose_with_error(T_des, de))
                    - bound.delta_theta(theta, pose_with_error(T_des, -de))) / (2 * h)
    G = bound.linearization(theta)
    np.testing.assert_allclose(fd, G @ Kc, atol=1e-5 * max(1.0, np.abs(G).max()))


@pytest.mark.parametrize("kwargs", [dict(damping=-0.1), dict(damping="big"), dict(damping=math.nan)])
def test_bad_damping_is_refused(kwargs):
    with pytest.raises(ConfigurationError, match="damping"):
        DlsLaw(**kwargs)


def test_unknown_law_names_the_known_ones():
    with pytest.raises(ConfigurationError, match="dls_variable"):
        law_by_name("dsl")

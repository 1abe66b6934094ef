"""The joint-limit laws (QP and clamped J†): every bound holds; inside the bounds they are the
plain DLS / J† steps."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from inertial_dr.control.laws import ClampedLaw, QpLaw
from inertial_dr.control.laws.clamped import clamped_step
from inertial_dr.control.laws.limits import StepBounds
from inertial_dr.core.errors import ConfigurationError


def _tool(robot, q):
    d = robot.model.createData()
    pin.framesForwardKinematics(robot.model, d, q)
    return d.oMf[robot.frame_id(robot.roles.tool)].homogeneous.copy()


def _mount_jacobian(robot, q):
    d = robot.model.createData()
    J = pin.computeFrameJacobian(robot.model, d, q, robot.frame_id(robot.roles.tool), pin.LOCAL_WORLD_ALIGNED)
    R = d.oMf[robot.frame_id(robot.roles.mount)].rotation.T
    return np.vstack([R @ J[:3, robot.arm_v], R @ J[3:, robot.arm_v]])


@pytest.fixture
def qp():
    """Skip without the `laws` extra (qpsolvers + proxsuite)."""
    pytest.importorskip("qpsolvers")


def _cases(robot, q_nominal, rng, n):
    """(θ, T_meas, T_des): joints near and past their limits, tool errors up to 5 cm / 6°."""
    lo, hi = robot.lower_limits[robot.arm_q], robot.upper_limits[robot.arm_q]
    for _ in range(n):
        q = q_nominal.copy()
        near = rng.random(6) < 0.5
        q[3:] = np.where(near, np.where(rng.random(6) < 0.5, lo, hi) + rng.uniform(-0.06, 0.06, 6), q[3:])
        T = _tool(robot, q)
        T_des = T.copy()
        T_des[:3, 3] += rng.uniform(-0.05, 0.05, 3)
        T_des[:3, :3] = pin.exp3(rng.uniform(-0.1, 0.1, 3)) @ T[:3, :3]
        yield q, T, T_des


@pytest.mark.parametrize("cls", [QpLaw, ClampedLaw])
def test_joint_limit_laws_respect_every_position_and_speed_bound(robot, q_nominal, rng, cls):
    if cls is QpLaw:
        pytest.importorskip("qpsolvers")
    law = cls(margin_rad=0.03, period_s=0.0051)
    lo, hi = robot.lower_limits[robot.arm_q] + 0.03, robot.upper_limits[robot.arm_q] - 0.03
    vmax = robot.model.velocityLimit[robot.arm_v] * 0.0051
    active = 0
    for q, T, T_des in _cases(robot, q_nominal, rng, 30):
        theta = q[3:]
        step = law.bind(robot, q_nominal, T_des).delta_theta(theta, T)
        tol = 1e-9
        assert np.all(np.abs(step) <= vmax + tol)  # first call: the previous target is θ
        inside = (theta >= lo) & (theta <= hi)  # a joint already outside must not move further out
        assert np.all(theta[inside] + step[inside] >= lo[inside] - tol)
        assert np.all(theta[inside] + step[inside] <= hi[inside] + tol)
        assert np.all(step[theta < lo] >= -tol) and np.all(step[theta > hi] <= tol)
        active += np.any(np.abs(step) >= vmax - 1e-9) or np.any(np.isclose(theta + step, lo)) \
            or np.any(np.isclose(theta + step, hi))
    assert active >= 10  # the bounds were the binding constraint in many cases


@pytest.mark.parametrize("cls", [QpLaw, ClampedLaw])
def test_joint_limit_laws_move_their_target_no_faster_than_the_speed_limit(robot, q_nominal, cls):
    if cls is QpLaw:
        pytest.importorskip("qpsolvers")
    T = _tool(robot, q_nominal)
    T_des = T.copy()
    T_des[:3, 3] += [0.05, -0.05, 0.03]  # far: every call is speed-bound
    bound = cls(period_s=0.0051).bind(robot, q_nominal, T_des)
    vmax = robot.model.velocityLimit[robot.arm_v] * 0.0051
    theta = q_nominal[3:].copy()
    target = theta
    for k in range(4):
        theta = theta + 0.3 * (target - theta)  # a servo lagging its setpoint
        step = bound.delta_theta(theta, _tool(robot, np.r_[q_nominal[:3], theta]))
        new_target = theta + step
        assert np.all(np.abs(new_target - target) <= vmax + 1e-9)
        target = new_target
    assert np.abs(step).max() > vmax.min()  # Δθ itself may exceed one period's motion (the servo's lag)


def test_qp_law_away_from_the_bounds_is_the_damped_least_squares_step(robot, q_nominal, qp):
    T = _tool(robot, q_nominal)
    T_des = T.copy()
    T_des[:3, 3] += [1e-3, -2e-3, 1e-3]  # small: no speed bound active
    law = QpLaw(damping=0.02)
    step = law.bind(robot, q_nominal, T_des).delta_theta(q_nominal[3:], T)
    J = _mount_jacobian(robot, q_nominal)
    e = np.r_[T_des[:3, 3] - T[:3, 3], 0, 0, 0]  # base at zero: mount coordinates are world coordinates
    np.testing.assert_allclose(step, np.linalg.solve(J.T @ J + 0.02**2 * np.eye(6), J.T @ e), atol=1e-12)


def test_qp_law_on_a_bound_is_optimal_among_feasible_steps(robot, q_nominal, rng, qp):
    """KKT by sampling: no feasible step near the QP's has a lower cost."""
    law = QpLaw(damping=0.02)
    for q, T, T_des in _cases(robot, q_nominal, rng, 5):
        bound = law.bind(robot, q_nominal, T_des)
        theta = q[3:]
        x = bound.delta_theta(theta, T)
        J, e = bound.mount_jacobian(theta), bound.mount_error(T)
        lb, ub = bound.bounds(theta)
        cost = lambda y: 0.5 * np.sum((J @ y - e) ** 2) + 0.5 * 0.02**2 * np.sum(y**2)  # noqa: E731
        for _ in range(200):
            y = np.clip(x + rng.normal(0, 1e-3, 6), lb, ub)
            assert cost(y) >= cost(x) - 1e-12


def test_clamped_step_equals_the_pseudoinverse_when_nothing_is_clamped_and_re_solves_when_one_is(rng):
    J = rng.normal(size=(6, 7))
    e = rng.normal(size=6)
    free = np.linalg.pinv(J) @ e
    wide = np.full(7, 10.0)
    np.testing.assert_allclose(clamped_step(J, e, -wide, wide, 0.0), free, atol=1e-12)
    k = int(np.argmax(np.abs(free)))
    lo, hi = -wide.copy(), wide.copy()
    (hi if free[k] > 0 else lo)[k] = 0.5 * free[k]
    step = clamped_step(J, e, lo, hi, 0.0)
    others = np.delete(np.arange(7), k)
    assert step[k] == pytest.approx(0.5 * free[k])
    want = np.linalg.pinv(J[:, others]) @ (e - J[:, k] * step[k])  # re-solved on the other six
    np.testing.assert_allclose(step[others], want, atol=1e-10)


def test_a_margin_that_leaves_no_range_is_refused():
    with pytest.raises(ConfigurationError, match="margin"):
        StepBounds([-0.1], [0.1], [1.0], margin=0.2, period_s=0.005)

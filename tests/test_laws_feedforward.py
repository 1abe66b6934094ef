"""Feedforward of the base rate cancels the base-induced tool motion to first order."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from inertial_dr.control.laws import DlsLaw, FeedforwardLaw, JddagLaw
from inertial_dr.core.errors import ConfigurationError, ShapeError


def _tool(robot, q):
    d = robot.model.createData()
    pin.framesForwardKinematics(robot.model, d, q)
    return d.oMf[robot.frame_id(robot.roles.tool)].homogeneous.copy()


def _pose_change(T0, T1):
    return np.linalg.norm(np.r_[T1[:3, 3] - T0[:3, 3], pin.log3(T1[:3, :3] @ T0[:3, :3].T)])


@pytest.mark.parametrize("feedback", [None, DlsLaw(damping=0.0)])
def test_feedforward_cancels_a_pure_base_rotation_to_first_order(robot, q_nominal, feedback):
    T0 = _tool(robot, q_nominal)
    horizon = 0.01
    law = FeedforwardLaw(feedback=feedback, horizon_s=horizon).bind(robot, q_nominal, T0)
    eta_dot = np.array([0.0, 0.0, 0.5])  # pan only, 0.5 rad/s
    theta = q_nominal[3:]
    ff_rate = law.feedforward(theta, eta_dot) / horizon
    residual, uncompensated = [], []
    for dt in (1e-3, 5e-4, 2.5e-4):
        dv = np.r_[eta_dot, ff_rate] * dt
        residual.append(_pose_change(T0, _tool(robot, pin.integrate(robot.model, q_nominal, dv))))
        uncompensated.append(_pose_change(T0, _tool(robot, pin.integrate(robot.model, q_nominal, np.r_[eta_dot * dt, 0, 0, 0, 0, 0, 0]))))
    # first order gone: the residual falls as dt², the uncompensated motion as dt
    assert residual[0] / residual[1] == pytest.approx(4.0, rel=0.05)
    assert residual[1] / residual[2] == pytest.approx(4.0, rel=0.05)
    assert uncompensated[0] / uncompensated[1] == pytest.approx(2.0, rel=0.01)
    assert residual[0] < 1e-3 * uncompensated[0]


def test_without_a_base_rate_feedforward_is_its_feedback_law(robot, q_nominal):
    T0 = _tool(robot, q_nominal)
    T = T0.copy()
    T[:3, 3] += [0.002, 0.0, -0.001]
    ff = FeedforwardLaw().bind(robot, q_nominal, T0)
    fb = JddagLaw().bind(robot, q_nominal, T0)
    np.testing.assert_array_equal(ff.delta_theta(q_nominal[3:], T), fb.delta_theta(q_nominal[3:], T))
    assert not np.allclose(ff.delta_theta(q_nominal[3:], T, base_velocity=[0.1, 0.0, 0.0]),
                           fb.delta_theta(q_nominal[3:], T))


def test_feedforward_refuses_a_wrong_base_rate_and_nesting(robot, q_nominal):
    law = FeedforwardLaw().bind(robot, q_nominal, _tool(robot, q_nominal))
    with pytest.raises(ShapeError, match=r"base_velocity must have shape \(3,\)"):
        law.delta_theta(q_nominal[3:], _tool(robot, q_nominal), base_velocity=[1.0, 2.0])
    with pytest.raises(ConfigurationError, match="feedback"):
        FeedforwardLaw(feedback=FeedforwardLaw())

"""The position-level IK law lands the nominal-base model's tool on the pose the error asks for."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.control.laws import IkLaw


def _tool(robot, q):
    d = robot.model.createData()
    pin.framesForwardKinematics(robot.model, d, q)
    return d.oMf[robot.frame_id(robot.roles.tool)].homogeneous.copy()


def test_ik_law_reaches_the_desired_pose_in_one_call(robot, q_nominal, rng):
    law = IkLaw()
    for _ in range(5):
        q_goal = q_nominal.copy()
        q_goal[3:] += rng.uniform(-0.3, 0.3, 6)  # a pose up to ~17° per joint away
        T_des = _tool(robot, q_goal)
        bound = law.bind(robot, q_nominal, T_des)
        theta = q_nominal[3:]
        step = bound.delta_theta(theta, _tool(robot, q_nominal))  # sensor = model: base at nominal
        T_reached = _tool(robot, np.r_[q_nominal[:3], theta + step])
        assert bound.converged
        np.testing.assert_allclose(T_reached[:3, 3], T_des[:3, 3], atol=1e-10)
        assert np.linalg.norm(pin.log3(T_reached[:3, :3] @ T_des[:3, :3].T)) < 1e-10


def test_ik_law_with_a_half_gain_goes_half_way_in_the_error(robot, q_nominal):
    q_goal = q_nominal.copy()
    q_goal[3:] += 0.05
    T_des, T_now = _tool(robot, q_goal), _tool(robot, q_nominal)
    bound = IkLaw(Kc=0.5).bind(robot, q_nominal, T_des)
    T_reached = _tool(robot, np.r_[q_nominal[:3], q_nominal[3:] + bound.delta_theta(q_nominal[3:], T_now)])
    np.testing.assert_allclose(T_reached[:3, 3], 0.5 * (T_now[:3, 3] + T_des[:3, 3]), atol=1e-12)
    half = pin.exp3(0.5 * pin.log3(T_des[:3, :3] @ T_now[:3, :3].T)) @ T_now[:3, :3]
    assert np.linalg.norm(pin.log3(T_reached[:3, :3] @ half.T)) < 1e-10


def test_ik_law_reports_when_its_iterations_do_not_converge(robot, q_nominal):
    q_goal = q_nominal.copy()
    q_goal[3:] += 0.4
    bound = IkLaw(max_iterations=1).bind(robot, q_nominal, _tool(robot, q_goal))
    bound.delta_theta(q_nominal[3:], _tool(robot, q_nominal))
    assert not bound.converged and bound.failures == 1

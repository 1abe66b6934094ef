"""MuJoCo as the peer of the free-floating plant: the same tree with a free joint, gravity off,
the same torques and the bus's actuators; the trajectories agree over 0.3 s."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import inertial_dr as idr
from inertial_dr.bases.spacecraft import FreeFloatingBase, ThrusterPulse, WheelTorque
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.sim.free_floating_plant import FreeFloatingPlant

pytest.importorskip("mujoco")
from inertial_dr.sim.mujoco_free_floating import MujocoFreeFloatingPlant  # noqa: E402

#: A thruster pulse that starts and ends inside servo periods, and a constant wheel torque.
BUS = FreeFloatingBase(actuators=(ThrusterPulse(0.1013, 0.15, [5.0, -2.0, 1.0], [0.1, 0.3, 0.0]),
                                  WheelTorque(0.2, 0.08, [0.0, 0.4, 1.0])))


@pytest.mark.parametrize("name", ["ur5", "kinova"])  # kinova: unbounded joints, (cos, sin) in Pinocchio
@pytest.mark.parametrize("integrator", ["rk4", "semi_implicit_euler"])
def test_mujoco_and_pinocchio_agree_to_1e_6_over_0_3_s_under_the_same_torques_and_actuators(name, integrator):
    robot = idr.load_robot(name, base="microsat")
    ours, peer = FreeFloatingPlant(robot, BUS, integrator), MujocoFreeFloatingPlant(robot, BUS, integrator)
    q = robot.nominal_q.copy()
    q[robot.base_q] = pin.SE3ToXYZQUAT(pin.SE3(pin.rpy.rpyToMatrix(0.2, 0.1, -0.3), np.array([0.1, 0.0, 0.2])))
    v = np.zeros(robot.nv)
    v[robot.base_v] = [0.01, 0.02, -0.01, 0.05, -0.02, 0.03]  # the bus already tumbling
    q_peer, v_peer, tau = q.copy(), v.copy(), np.zeros(robot.nv)
    scale = 0.5 if name == "ur5" else 0.02  # N·m: the arm swings through a good part of its range
    worst = 0.0
    for k in range(67):  # 0.3 s of 4.5 ms servo periods of 15 ticks
        tau[robot.arm_v] = scale * np.sin(0.05 * k + np.arange(robot.n_arm))
        ours.step(q, v, tau, 3e-4, 15)
        peer.step(q_peer, v_peer, tau, 3e-4, 15)
        worst = max(worst, np.abs(pin.difference(robot.model, q, q_peer)).max(), np.abs(v - v_peer).max())
    assert np.abs(v[robot.arm_v]).max() > 0.2  # rad/s: a real motion
    assert np.abs(v[robot.base_v][:3]).max() > 0.01  # m/s: the thruster pushed the bus
    assert worst < 1e-6


def test_the_bus_actuators_move_the_peer_as_they_move_pinocchios_bus():
    """Without them the peer's bus drifts where Pinocchio's is pushed (the old peer applied none)."""
    robot = idr.load_robot("ur5", base="microsat")
    q0, v0, tau = robot.nominal_q.copy(), np.zeros(robot.nv), np.zeros(robot.nv)
    runs = []
    for plant in (FreeFloatingPlant(robot, BUS, "rk4"), MujocoFreeFloatingPlant(robot, BUS, "rk4"),
                  MujocoFreeFloatingPlant(robot, None, "rk4")):
        q, v = q0.copy(), v0.copy()
        plant.step(q, v, tau, 3e-4, 900)
        runs.append(v[robot.base_v])
    np.testing.assert_allclose(runs[1], runs[0], rtol=0, atol=1e-9)
    assert np.abs(runs[2] - runs[0]).max() > 1e-2


def test_the_peer_converts_coordinates_both_ways(rng):
    robot = idr.load_robot("kinova", base="microsat")
    peer = MujocoFreeFloatingPlant(robot)
    q = pin.randomConfiguration(robot.model, -np.ones(robot.nq), np.ones(robot.nq))
    v = rng.normal(size=robot.nv)
    qpos, qvel = peer.to_mujoco(q, v)
    q2, v2 = np.empty_like(q), np.empty_like(v)
    peer.from_mujoco(qpos, qvel, q2, v2)
    np.testing.assert_allclose(q2, q, atol=1e-14)
    np.testing.assert_allclose(v2, v, atol=1e-14)


def test_the_peer_refuses_a_model_without_a_free_root():
    with pytest.raises(ConfigurationError, match="free-flyer root"):
        MujocoFreeFloatingPlant(idr.load_robot("ur5"))

"""The spacecraft mount, the free-floating base and its plant: the bus composes as a free-flyer,
momentum is conserved (RK4 on the manifold and the symplectic default), the actuators' wrench
changes it by their impulse, and a closed-loop run on orbit keeps the bus unservoed."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import inertial_dr as idr
from inertial_dr.bases.spacecraft import FreeFloatingBase, ThrusterPulse, WheelTorque
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.kinematics.generalized_jacobian import centroidal_momentum
from inertial_dr.robots.spacecraft import ETS_VII, MICROSAT, SPACECRAFT_JOINT, SpacecraftBody, bus_inertia, with_inertia
from inertial_dr.sim.free_floating_plant import FreeFloatingPlant
from inertial_dr.sim.plant import plant_for
from inertial_dr.studies.orbit.report import free_drift


@pytest.fixture(scope="module")
def ur5():
    return idr.load_robot("ur5", base="microsat")


def _body_momentum_about_origin(model, q, v):
    """Σ over bodies of their spatial momentum about the inertial origin (an oracle that does not
    use Pinocchio's centroidal algorithms)."""
    data = model.createData()
    pin.forwardKinematics(model, data, q, v)
    h = np.zeros(6)
    for i in range(1, model.njoints):
        h += data.oMi[i].act(model.inertias[i] * data.v[i]).vector
    return h


# ------------------------------------------------------------------ mount and base


def test_the_bus_is_a_free_flyer_carrying_the_arm_at_the_top_face_edge(ur5):
    fixed = idr.load_robot("ur5", base=None)
    assert ur5.base_joints == (SPACECRAFT_JOINT,) and ur5.base_q.size == 7 and ur5.base_v.size == 6
    assert ur5.roles.mount == "bus" and ur5.model.gravity.vector @ ur5.model.gravity.vector == 0
    height = ur5.assembly.pedestal_height_m
    yaw = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.array([1.0, -2.0, 0.5]))
    q = ur5.nominal_q.copy()
    q[ur5.base_q] = pin.SE3ToXYZQUAT(yaw)
    data, fdata = ur5.model.createData(), fixed.model.createData()
    pin.framesForwardKinematics(ur5.model, data, q)
    pin.framesForwardKinematics(fixed.model, fdata, fixed.nominal_q)
    root = pin.SE3(np.eye(3), np.array([MICROSAT.size_m[0] / 2, 0, MICROSAT.size_m[2] / 2 + height]))
    expected = yaw * root * fdata.oMf[fixed.frame_id(fixed.roles.tool)]
    np.testing.assert_allclose(data.oMf[ur5.frame_id(ur5.roles.tool)].homogeneous, expected.homogeneous, atol=1e-12)


def test_the_system_mass_is_the_bus_plus_the_arm_and_with_inertia_swaps_the_bus():
    default = idr.load_robot("ur5", base="spacecraft")
    arm_mass = sum(i.mass for i in idr.load_robot("ur5", base=None).model.inertias)
    assert pin.computeTotalMass(default.model) == pytest.approx(ETS_VII.mass_kg + arm_mass, rel=1e-12)
    light = with_inertia(default, 100.0, [10.0, 20.0, 30.0])
    assert pin.computeTotalMass(light.model) == pytest.approx(100.0 + arm_mass, rel=1e-12)
    np.testing.assert_allclose(bus_inertia(light).inertia, np.diag([10.0, 20.0, 30.0]))
    back = with_inertia(light, ETS_VII.mass_kg, ETS_VII.inertia().inertia)  # the arm's root link stays merged
    j = default.model.getJointId(SPACECRAFT_JOINT)
    np.testing.assert_allclose(back.model.inertias[j].matrix(), default.model.inertias[j].matrix(), atol=1e-9)
    # a uniform box: I = m (b² + c²) / 12 about x
    assert MICROSAT.inertia().inertia[0, 0] == pytest.approx(60.0 * (0.36 + 0.36) / 12)


def test_the_bundled_puma_rides_its_locked_cart_on_the_bus():
    puma = idr.load_robot(base="spacecraft")
    assert puma.base_joints == (SPACECRAFT_JOINT,) and puma.roles.tool == "E" and puma.wrist.spherical


@pytest.mark.parametrize("bad, match", [
    (dict(eta0=[0, 0, 0, 0, 0, 0, 2.0]), "unit norm"),
    (dict(eta0=[0, 0, 0]), r"shape \(7,\)"),
    (dict(actuators=("thrust",)), "ThrusterPulse or WheelTorque"),
    (dict(law_jacobian="exact"), "law_jacobian"),
])
def test_bad_free_floating_bases_are_refused_in_one_line(bad, match):
    with pytest.raises(ConfigurationError, match=match):
        FreeFloatingBase(**bad)


def test_bad_bodies_and_actuators_are_refused():
    with pytest.raises(ConfigurationError, match="mass_kg"):
        SpacecraftBody(0.0, (1, 1, 1))
    with pytest.raises(ConfigurationError, match="positive edges"):
        SpacecraftBody(10.0, (1, -1, 1))
    with pytest.raises(ConfigurationError, match="duration_s"):
        ThrusterPulse(0.0, -1.0, [1, 0, 0])
    with pytest.raises(ConfigurationError, match="torque_Nm"):
        WheelTorque(0.0, 1.0, [1, 0])
    with pytest.raises(ConfigurationError, match="not an arm on a spacecraft"):
        with_inertia(idr.load_robot("ur5"), 10.0, [1, 1, 1])
    with pytest.raises(ConfigurationError, match="positive definite"):
        with_inertia(idr.load_robot("ur5", base="microsat"), 10.0, [1, -1, 1])


def test_a_free_base_refuses_a_cart_robot_and_gravity(ur5):
    with pytest.raises(ConfigurationError, match="free-flyer base joint"):
        FreeFloatingBase().check_robot(idr.load_robot())
    with pytest.raises(ConfigurationError, match="gravity=False"):
        plant_for(ur5, FreeFloatingBase(), gravity=True)
    assert isinstance(plant_for(ur5, FreeFloatingBase(), gravity=False), FreeFloatingPlant)
    gains = FreeFloatingBase().servo_gains(ur5, ur5.nominal_q)
    assert gains.n == 6 and not gains.kp.any() and not gains.ki.any() and not gains.kd.any()


def test_actuator_wrenches_are_a_force_at_a_point_and_a_couple():
    pulse = ThrusterPulse(1.0, 0.5, force_N=[0, 10.0, 0], point_m=[0.5, 0, 0])
    np.testing.assert_array_equal(pulse.wrench(0.99), np.zeros(6))
    np.testing.assert_allclose(pulse.wrench(1.2), [0, 10, 0, 0, 0, 5.0])  # r × f = 0.5 x̂ × 10 ŷ
    np.testing.assert_array_equal(pulse.wrench(1.5), np.zeros(6))
    wheel = WheelTorque(0.0, 2.0, [0, 0, 2.0], period_s=4.0)
    np.testing.assert_allclose(wheel.wrench(1.0), [0, 0, 0, 0, 0, 2.0])  # sin(π/2)
    base = FreeFloatingBase(actuators=(pulse, wheel))
    np.testing.assert_allclose(base.wrench(1.2), pulse.wrench(1.2) + wheel.wrench(1.2))


# ------------------------------------------------------------------ momentum


def test_centroidal_momentum_equals_the_sum_of_the_bodies_momenta(ur5, rng):
    """h_G (about the CoM) and Σ bodies about the origin have the same linear part, and their
    angular parts differ by c × p."""
    for _ in range(3):
        q = pin.randomConfiguration(ur5.model, -np.ones(ur5.nq), np.ones(ur5.nq))
        v = rng.normal(size=ur5.nv)
        hg = centroidal_momentum(ur5.model, ur5.model.createData(), q, v)
        h0 = _body_momentum_about_origin(ur5.model, q, v)
        c = pin.centerOfMass(ur5.model, ur5.model.createData(), q)
        np.testing.assert_allclose(hg[:3], h0[:3], atol=1e-10)
        np.testing.assert_allclose(hg[3:], h0[3:] - np.cross(c, h0[:3]), atol=1e-10)


def test_rk4_on_the_manifold_conserves_momentum_over_10_s_to_1e_9_of_the_arms_momentum(ur5):
    """No actuator: h_G stays at its initial zero. The reference scale is the largest momentum
    the arm's own joint motion carries over the run (max ‖A_m q̇_m‖), which the bus cancels."""
    drift = free_drift(ur5, "rk4", 10.0)
    assert min(drift["scale"]) > 1.0  # the arm really moves: kg·m/s and kg·m²/s
    assert drift["drift_rel"] < 1e-9, drift


def test_the_symplectic_default_drifts_in_first_order():
    """Semi-implicit Euler keeps no exact momentum on this system: its drift halves with the tick
    (first order), so it is a discretisation error, not a leak."""
    robot = idr.load_robot("ur5", base="microsat")
    coarse = np.array(free_drift(robot, "semi_implicit_euler", 2.0, 6e-4, 8)["drift"])
    fine = np.array(free_drift(robot, "semi_implicit_euler", 2.0, 3e-4, 16)["drift"])
    assert 1e-7 < fine.max() < 1e-2
    np.testing.assert_allclose(coarse / fine, 2.0, rtol=0.25)


def test_a_thruster_pulse_changes_the_momentum_by_its_impulse(ur5):
    """The bus fires 20 N along its x for 0.1 s with the arm at rest: the linear momentum gains the
    impulse, rotated by the bus's attitude at the time (the bus barely turns in 0.1 s from rest
    with the force through its centre: no couple)."""
    pulse = ThrusterPulse(0.05, 0.1, force_N=[20.0, 0, 0])
    plant = FreeFloatingPlant(ur5, FreeFloatingBase(actuators=(pulse,)), "rk4")
    q, v, tau = ur5.nominal_q.copy(), np.zeros(ur5.nv), np.zeros(ur5.nv)
    plant.step(q, v, tau, 1e-3, 300)
    h = centroidal_momentum(ur5.model, ur5.model.createData(), q, v)
    assert plant.clock_s == pytest.approx(0.3)
    np.testing.assert_allclose(h[:3], [2.0, 0, 0], atol=2e-3)  # N·s; the bus's small turn tilts it


def test_a_wheel_couple_changes_only_the_angular_momentum(ur5):
    wheel = WheelTorque(0.0, 0.2, [0, 0, 5.0])
    plant = FreeFloatingPlant(ur5, FreeFloatingBase(actuators=(wheel,)), "rk4")
    q, v, tau = ur5.nominal_q.copy(), np.zeros(ur5.nv), np.zeros(ur5.nv)
    plant.step(q, v, tau, 1e-3, 200)
    h = centroidal_momentum(ur5.model, ur5.model.createData(), q, v)
    np.testing.assert_allclose(h[:3], 0.0, atol=1e-10)
    assert np.linalg.norm(h[3:]) == pytest.approx(1.0, rel=1e-3)  # 5 N·m × 0.2 s, the bus turning little

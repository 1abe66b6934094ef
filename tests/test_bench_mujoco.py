"""The MuJoCo peers against Pinocchio's plants, the oracle, on every base kind and mounted robot:
the MJCF of the mounted model, the accelerations at random states, and the closed loop with only
the plant swapped, at two steps."""

from __future__ import annotations

import functools
import math

import numpy as np
import pinocchio as pin
import pytest

import inertial_dr as idr
from inertial_dr.bases.disturbances import Sine
from inertial_dr.bases.recorded import RecordedMotionBase
from inertial_dr.bases.ship import ShipBase
from inertial_dr.bases.spacecraft import FreeFloatingBase, ThrusterPulse, WheelTorque
from inertial_dr.bases.waves import SeaState
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.kinematics.dynamics import mass_matrix
from inertial_dr.sim import Scenario, simulate
from inertial_dr.sim.free_floating_plant import FreeFloatingPlant
from inertial_dr.sim.friction import JointFriction
from inertial_dr.sim.mjcf import MIN_MASS_KG, mjcf_from_model, physical_model, pinocchio_twin
from inertial_dr.sim.mujoco_plant import mujoco_plant_for
from inertial_dr.sim.plant import INTEGRATORS, RigidBodyPlant
from inertial_dr.sim.prescribed_plant import PrescribedBasePlant
from inertial_dr.sim.schedule import Schedule

pytest.importorskip("mujoco")
from inertial_dr.sim.mujoco_free_floating import MujocoFreeFloatingPlant  # noqa: E402
from inertial_dr.sim.mujoco_plant import MujocoPlant, MujocoPrescribedPlant  # noqa: E402

H = 0.0003  # the report's base tick, s
#: Both evaluate the same rigid-body dynamics in double precision (MuJoCo: CRB and factorisation;
#: Pinocchio: ABA, or CRBA and RNEA), so they agree to rounding: at most 4e-13 of max |a| seen
#: over 3 random states of each robot (the Kinova's (cos, sin) joints the largest).
ACC_RTOL = 1e-11
SHIP = ShipBase(SeaState(hs_m=2.0, tp_s=6.0, n_frequencies=12, seed=2), ramp_s=0.1)
BUS = FreeFloatingBase(actuators=(ThrusterPulse(0.05, 0.1, [20.0, 0, 0], [0, 0.3, 0]),
                                  WheelTorque(0.1, 1.0, [0, 0, 2.0], 0.2, np.pi / 2)))
#: (robot spec, load_robot's base, the base of the runs)
CASES = {
    "cart_puma": ("cart_puma", "cart", None),
    "cart_ur5": ("ur5", "cart", None),
    "cart_kinova": ("kinova", "cart", None),  # unbounded joints: (cos, sin) in Pinocchio
    "ship_ur5": ("ur5", "ship", SHIP),
    "ship_kinova": ("kinova", "ship", SHIP),
    "recorded_ur5": ("ur5", "ship", "recorded"),
    "microsat_ur5": ("ur5", "microsat", BUS),
    "microsat_kinova": ("kinova", "microsat", BUS),
}


@pytest.fixture(scope="module")
def motion_log(tmp_path_factory):
    """A 100 Hz log of the ship base's own motion (t, x, y, z, roll, pitch, yaw)."""
    t = np.arange(0.0, 2.0, 0.01)
    eta = SHIP.ship_motion(t)[0]
    rows = ["t,x,y,z,roll,pitch,yaw"] + [",".join(repr(float(x)) for x in (ti, *row)) for ti, row in zip(t, eta)]
    path = tmp_path_factory.mktemp("log") / "mru.csv"
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return str(path)


@functools.cache
def twin(spec, mount):
    """The robot as MuJoCo is given it (its physical twin), loaded once."""
    return pinocchio_twin(idr.load_robot(spec, base=mount))


def case(name, motion_log):
    """(robot the peer is given, base) of a case."""
    spec, mount, base = CASES[name]
    robot = twin(spec, mount)
    if base == "recorded":
        base = RecordedMotionBase(motion_log)
    return robot, base if base is not None else idr.CartBase()


def oracle_acceleration(robot, base, q, v, tau, t):
    """Pinocchio's v̇ at the state (the prescribed base put on its trajectory at ``t`` first)."""
    if base.motion == "free":
        return FreeFloatingPlant(robot, base).acceleration(q[None], v[None], tau[None], t)[0].copy()
    if base.motion == "prescribed":
        plant = PrescribedBasePlant(robot, base)
        Q, V = q[None].copy(), v[None].copy()
        plant.constrain(Q, V, t)
        return plant.acceleration(Q, V, tau[None], t)[0].copy()
    return pin.aba(robot.model, robot.model.createData(), q, v, tau)


@pytest.mark.parametrize("name", CASES)
def test_mujocos_accelerations_equal_pinocchios_at_random_states(name, motion_log, rng):
    robot, base = case(name, motion_log)
    peer = mujoco_plant_for(robot, base, gravity=base.motion != "free")
    for _ in range(3):
        q = pin.randomConfiguration(robot.model, -np.ones(robot.nq), np.ones(robot.nq))
        v, tau, t = rng.normal(size=robot.nv), rng.normal(size=robot.nv) * 20.0, 0.08  # the thruster firing
        want = oracle_acceleration(robot, base, q, v, tau, t)
        if base.motion == "prescribed":
            Q, V = q[None].copy(), v[None].copy()
            peer.constrain(Q, V, t)
            got = peer.acceleration(Q, V, tau[None], t)[0]
        else:
            got = peer.forward_acceleration(q, v, tau, t)
        np.testing.assert_allclose(got, want, rtol=0, atol=ACC_RTOL * np.abs(want).max())


def scenario(robot, base, integrator, halving):
    """0.12 s of the case's disturbance with J†, at the report's tick divided by ``halving``."""
    k = halving
    sched = Schedule(base_dt_s=H / k, servo_ticks=15 * k, sensor_ticks=12 * k, law_ticks=17 * k)
    extra = {"disturbance": Sine("pan", math.radians(10.0), 1.0)} if base.motion == "servoed" else {"base": base}
    return Scenario(duration_s=0.12, robot=robot, law=idr.JdaggerLaw(), integrator=integrator, schedule=sched,
                    gravity=base.motion != "free", **extra)


#: The largest gap of a free-floating closed loop at the report's tick, per integrator: measured
#: 6.1e-9 (Euler) and 6.7e-10 (RK4) over 0.12 s, halving to 3.0e-9 and quartering to 1.7e-10 at
#: h/2. An integration difference: MuJoCo's Euler moves the free joint by world-frame translation
#: and body-frame rotation where Pinocchio takes SE(3)'s exponential (O(h)); MuJoCo's RK4 holds the
#: wheel's sine torque at its Simpson mean over each step where Pinocchio's stages sample it
#: (O(h²); 1.6e-12 without the wheel).
FREE_GAP = {"semi_implicit_euler": 2e-8, "rk4": 2e-9}


#: Each robot with each scheme; the free-floating bus with the schemes whose step halves with the
#: tick (an event step spans the same interval at either tick, so MuJoCo's O(h²) difference
#: there cannot be shown to shrink: event_rk4 on the bus is checked against a converged
#: reference in tests/test_event_integration.py).
MUJOCO_CASES = [(name, integrator) for name in ("cart_puma", "cart_ur5", "cart_kinova", "ship_ur5", "recorded_ur5",
                                                "microsat_ur5") for integrator in INTEGRATORS
                if not (name == "microsat_ur5" and integrator == "event_rk4")]


@pytest.mark.parametrize("name, integrator", MUJOCO_CASES)
def test_the_closed_loop_on_mujoco_agrees_with_pinocchios_and_the_gap_is_rounding_or_shrinks_with_h(
        name, integrator, motion_log):
    robot, base = case(name, motion_log)
    gaps = []
    for halving in (1, 2):
        sc = scenario(robot, base, integrator, halving)
        ours = simulate(sc)
        peer = simulate(sc, plant=mujoco_plant_for(robot, sc.base, integrator, sc.gravity))
        assert np.abs(ours.error[:, :3]).max() > 1e-4  # the base really moved the tool
        gaps.append(max(np.abs(peer.error - ours.error).max(), np.abs(peer.q - ours.q).max()))
    if base.motion == "free":
        assert gaps[0] < FREE_GAP[integrator]
        assert gaps[1] < 0.6 * gaps[0]  # an integration difference: it shrinks with h
    else:
        # the same integrator's arithmetic on the same dynamics: rounding (1.6e-15 seen at both
        # steps), not an O(h^p) difference, and far below each integrator's own error
        assert max(gaps) < 1e-12


def test_the_mounted_model_is_written_whole_with_its_armature(robot):
    import mujoco

    plant = MujocoPlant(robot)
    m = plant.model
    assert m.nv == robot.nv and m.nq == robot.nq  # the cart's three joints and the arm's six
    np.testing.assert_array_equal(m.dof_armature, robot.model.armature)
    twin = pinocchio_twin(robot)
    assert math.isclose(float(m.body_mass.sum()), sum(I.mass for I in twin.model.inertias), rel_tol=1e-15)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "joint_1") >= 0


@pytest.mark.parametrize("spec, base", [("ur5", "cart"), ("kinova", "cart"), ("ur5", "ship")])
def test_mass_matrix_equals_pinocchios_for_a_mounted_arm(spec, base, rng):
    robot = idr.load_robot(spec, base=base)  # MujocoPlant read the bare arm's URDF: "nq = 6"
    plant = MujocoPlant(robot)
    for _ in range(2):
        q = pin.randomConfiguration(robot.model, -np.ones(robot.nq), np.ones(robot.nq))
        M = mass_matrix(robot, q)
        np.testing.assert_allclose(plant.mass_matrix(q), M, rtol=0, atol=1e-12 * np.abs(M).max())


def test_the_bundled_model_gets_only_the_documented_link_1_adjustment(robot):
    model, changes = physical_model(robot.model)
    j = robot.model.getJointId("joint_4")
    # AKB's link 1: mass 0, moments 0, 0, 0.35 → mass 1e-6, moments 0.175, 0.175, 0.35.
    assert model.inertias[j].mass == MIN_MASS_KG
    np.testing.assert_allclose(model.inertias[j].inertia, np.diag([0.175, 0.175, 0.35]), rtol=0, atol=1e-15)
    assert len(changes) == 2 and all(c.startswith("joint_4:") for c in changes)
    for k in range(1, robot.model.njoints):  # every other body is untouched
        if k != j:
            assert model.inertias[k] == robot.model.inertias[k]


@pytest.mark.parametrize("moments, expected", [
    ((0.0, 0.0, 0.35), (0.175, 0.175, 0.35)),  # deficit 0.35 shared equally by the smaller two
    ((1.0, 0.1, 0.3), (1.0, 0.4, 0.6)),  # largest on x: y and z each gain (1 - 0.4) / 2
    ((0.3, 0.4, 0.5), (0.3, 0.4, 0.5)),  # physical: unchanged
])
def test_a_non_physical_inertia_is_raised_to_the_triangle_inequality(moments, expected):
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j")
    model.appendBodyToJoint(j, pin.Inertia(2.0, np.zeros(3), np.diag(moments)), pin.SE3.Identity())
    out, changes = physical_model(model)
    np.testing.assert_allclose(np.diag(out.inertias[j].inertia), expected, rtol=0, atol=1e-15)
    assert out.inertias[j].mass == 2.0
    assert len(changes) == (0 if moments == expected else 1)


def test_a_peer_reused_for_a_second_run_starts_the_base_clock_again(motion_log):
    robot, base = case("ship_ur5", motion_log)
    sc = scenario(robot, base, "semi_implicit_euler", 1).with_(duration_s=0.05)
    plant = mujoco_plant_for(robot, base)
    assert isinstance(plant, MujocoPrescribedPlant)
    first, second = simulate(sc, plant=plant), simulate(sc, plant=plant)
    np.testing.assert_array_equal(second.q, first.q)


@pytest.mark.parametrize("name, kind", [("cart_puma", MujocoPlant), ("ship_ur5", MujocoPrescribedPlant),
                                        ("recorded_ur5", MujocoPrescribedPlant),
                                        ("microsat_ur5", MujocoFreeFloatingPlant)])
def test_each_base_motion_gets_its_peer(name, kind, motion_log):
    robot, base = case(name, motion_log)
    assert type(mujoco_plant_for(robot, [base], gravity=base.motion != "free")) is kind


def test_what_the_peers_cannot_take_is_refused_in_one_line(robot):
    cart, space = idr.CartBase(), idr.load_robot("ur5", base="microsat")
    for call, match in [
        (lambda: mujoco_plant_for(robot, cart, friction=JointFriction(np.ones(6), np.ones(6), np.ones(6))), "no joint friction"),
        (lambda: mujoco_plant_for(robot, [cart, cart]), "one member, not a batch of 2"),
        (lambda: mujoco_plant_for(space, FreeFloatingBase()), "zero gravity"),
        (lambda: MujocoPlant(space), "free-flyer"),
        (lambda: MujocoPlant(robot, "euler"), "integrator"),
        (lambda: mujoco_plant_for(robot, SHIP), "deck"),
    ]:
        with pytest.raises(ConfigurationError, match=match) as info:
            call()
        assert "\n" not in str(info.value)


def test_a_joint_mujoco_has_no_counterpart_for_is_refused():
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(ConfigurationError, match="no joint for Pinocchio's JointModelSpherical"):
        mjcf_from_model(model)


def test_without_gravity_the_robot_at_rest_stays_at_rest(robot):
    q = robot.nominal_q.copy()
    v = np.zeros(robot.nv)
    MujocoPlant(robot, gravity=False).step(q, v, np.zeros(robot.nv), H, 100)
    np.testing.assert_array_equal(q, robot.nominal_q)
    np.testing.assert_array_equal(v, 0.0)


def test_zero_ticks_leave_the_state_alone(robot):
    q, v = robot.nominal_q.copy(), np.ones(robot.nv)
    MujocoPlant(robot, "rk4").step(q, v, np.zeros(robot.nv), H, 0)
    np.testing.assert_array_equal(q, robot.nominal_q)
    np.testing.assert_array_equal(v, 1.0)


def test_one_tick_of_mujocos_euler_is_the_semi_implicit_step(robot, rng):
    twin = pinocchio_twin(robot)
    plant = MujocoPlant(robot)
    q0 = twin.random_configuration(rng)
    v0, tau = rng.normal(size=robot.nv), rng.normal(size=robot.nv) * 20.0
    q, v = q0.copy(), v0.copy()
    plant.step(q, v, tau, H, 1)
    q_pin, v_pin = q0.copy(), v0.copy()
    RigidBodyPlant(twin).step(q_pin, v_pin, tau, H, 1)
    np.testing.assert_allclose(v, v_pin, rtol=0, atol=1e-13)
    np.testing.assert_allclose(q, q0 + H * v, rtol=0, atol=1e-15)  # semi-implicit: q uses the new v


def test_a_state_mujoco_flags_unstable_comes_back_nan_not_reset(robot, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs the warning to ./MUJOCO_LOG.TXT
    plant = MujocoPlant(robot)
    q, v = robot.nominal_q.copy(), np.zeros(robot.nv)
    plant.step(q, v, np.full(robot.nv, 1e300), H, 3)
    assert np.isnan(q).all() and np.isnan(v).all()
    q, v = robot.nominal_q.copy(), np.zeros(robot.nv)  # the plant works again afterwards
    plant.step(q, v, np.zeros(robot.nv), H, 3)
    assert np.isfinite(q).all() and np.abs(q - robot.nominal_q).max() < 1e-3

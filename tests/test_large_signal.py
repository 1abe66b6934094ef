"""The testbed's large-signal effects against their formulas: torque saturation clips at exactly
the limit and is the identity below it; stiction holds a joint under a load below breakaway (the
force balance's holding torque is the load itself) and, above it, releases the joint to the
sliding friction's motion; bad parameters are one-line errors."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from inertial_dr.control.joint_servo import JointServo
from inertial_dr.control.servo import PIDGains
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import load_robot
from inertial_dr.sim.friction import JointFriction
from inertial_dr.sim.friction_plant import FRICTION_BAND, FrictionPlant
from inertial_dr.studies.cirsse130 import testbed as T

H = 3e-4
WAIST = 0  # arm joint 1 (the report's joint 4)


def _waist_friction(coulomb=2.0, breakaway=5.0):
    """Coulomb friction C and breakaway S on the waist only (the other joints frictionless)."""
    c = np.zeros(6)
    c[WAIST] = coulomb
    s = np.zeros(6)
    s[WAIST] = breakaway
    return JointFriction(np.zeros(6), c, c, 0.01, s, s)


def _run(robot, friction, tau_waist, steps, v0=0.0):
    plant = FrictionPlant(robot, friction, robot.arm_v, gravity=False)
    q, v = robot.nominal_q.copy(), np.zeros(robot.nv)
    v[robot.arm_v[WAIST]] = v0
    tau = np.zeros(robot.nv)
    tau[robot.arm_v[WAIST]] = tau_waist
    plant.step(q, v, tau, H, steps)
    return q, v, plant


@pytest.mark.parametrize("tau_waist", [4.9, -4.9, 1.0])
def test_stiction_holds_a_joint_under_a_load_below_breakaway(tau_waist):
    robot = load_robot()
    q0 = robot.nominal_q.copy()
    q, v, plant = _run(robot, _waist_friction(), tau_waist, 400)
    i = robot.arm_q[WAIST]
    assert abs(q[i] - q0[i]) < 1e-15 and abs(v[robot.arm_v[WAIST]]) < 1e-15
    # Force balance at rest (no gravity, the other joints free): the holding friction cancels the
    # load, so every joint accelerates as if the waist had no torque at all.
    plant2 = FrictionPlant(robot, _waist_friction(), robot.arm_v, gravity=False)
    plant2._h = H
    tau = np.zeros(robot.nv)
    tau[robot.arm_v[WAIST]] = tau_waist
    a = plant2.acceleration(q0, np.zeros(robot.nv), tau, 0.0)
    model = pin.Model(robot.model)
    model.gravity = pin.Motion.Zero()
    free = pin.aba(model, model.createData(), q0, np.zeros(robot.nv), np.zeros(robot.nv))
    assert np.allclose(a, free, atol=1e-12) and a[robot.arm_v[WAIST]] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("tau_waist", [5.1, -6.0])
def test_stiction_releases_a_joint_above_breakaway_against_its_breakaway_torque(tau_waist):
    # Force balance at breakaway: the slipping joint's friction is S against the load, so the
    # arm accelerates as under the net waist torque τ − S sign(τ); out of the band, it slides.
    robot = load_robot()
    plant = FrictionPlant(robot, _waist_friction(), robot.arm_v, gravity=False)
    plant._h = H
    tau = np.zeros(robot.nv)
    tau[robot.arm_v[WAIST]] = tau_waist
    a = plant.acceleration(robot.nominal_q, np.zeros(robot.nv), tau, 0.0)
    model = pin.Model(robot.model)
    model.gravity = pin.Motion.Zero()
    net = tau.copy()
    net[robot.arm_v[WAIST]] = tau_waist - 5.0 * np.sign(tau_waist)
    assert np.allclose(a, pin.aba(model, model.createData(), robot.nominal_q, np.zeros(robot.nv), net), atol=1e-12)
    q, v, _ = _run(robot, _waist_friction(), tau_waist, 3000)
    moved = q[robot.arm_q[WAIST]] - robot.nominal_q[robot.arm_q[WAIST]]
    assert np.sign(moved) == np.sign(tau_waist) == np.sign(v[robot.arm_v[WAIST]]) and abs(moved) > 1e-3


def test_stiction_stops_the_creep_of_the_smoothed_coulomb_term():
    # Under a load below C the smoothed Coulomb term lets a joint creep at v_s atanh(load/C);
    # stiction (here S = C) holds it still.
    robot = load_robot()
    c = _waist_friction().coulomb_forward
    sliding = JointFriction(np.zeros(6), c, c, 0.01)
    q, v, _ = _run(robot, sliding, 1.0, 3000)
    assert v[robot.arm_v[WAIST]] > 0.5 * 0.01 * np.arctanh(0.5)
    q, v, _ = _run(robot, sliding.with_breakaway(1.0), 1.0, 3000)
    assert abs(v[robot.arm_v[WAIST]]) < 1e-15
    assert abs(q[robot.arm_q[WAIST]] - robot.nominal_q[robot.arm_q[WAIST]]) < 1e-15


def test_a_slow_joint_the_friction_can_stop_within_a_step_stops_in_one_step():
    # J v0 / h + load below S: one semi-implicit Euler step sets v = v0 + h·(−v0/h) = 0, q stays.
    robot = load_robot()
    q, v, _ = _run(robot, _waist_friction(), 1.0, 1, v0=1e-4)
    assert abs(v[robot.arm_v[WAIST]]) < 1e-15
    assert abs(q[robot.arm_q[WAIST]] - robot.nominal_q[robot.arm_q[WAIST]]) < 1e-18
    # faster, inside the band, it slips against S: slower after the step, still moving forward
    v0 = 0.5 * FRICTION_BAND * 0.01
    q, v, _ = _run(robot, _waist_friction(), 1.0, 1, v0=v0)
    assert 0 < v[robot.arm_v[WAIST]] < v0


def test_holds_compares_each_side_with_its_own_breakaway():
    f = JointFriction([0.0, 0.0], [1.0, 1.0], [2.0, 2.0], 0.01, [3.0, 3.0], [4.0, 4.0])
    # a holding torque of −3 resists a forward pull (S+ = 3); +4 a backward one (S− = 4)
    assert f.holds(np.array([-3.0, -3.0 - 1e-9])).tolist() == [True, False]
    assert f.holds(np.array([4.0, 4.0 + 1e-9])).tolist() == [True, False]
    assert f.holds(np.array([4.0]), [1]).tolist() == [True]
    assert not JointFriction([0.0], [1.0], [1.0]).holds(np.array([0.0])).any()


def test_saturation_clips_at_exactly_the_limit_and_is_the_identity_below():
    robot = load_robot()
    gains = PIDGains.from_bandwidth(15.0, 0.9, robot.n_arm)
    base = PIDGains.zero(3)

    def servo_torque(limits, error):
        servo = JointServo(robot, robot.model, gains, base, 0.0045, robot.nominal_q, torque_limits=limits)
        sp = robot.nominal_q.copy()
        sp[robot.arm_q] += error
        out = np.zeros((1, robot.nv))
        servo.torque(robot.nominal_q[None], sp[None], out)
        return out[0]

    effort = robot.effort_limits
    big = servo_torque(True, 1.0)
    free = servo_torque(False, 1.0)
    over = np.abs(free) > effort
    assert over[robot.arm_v].any()
    assert np.array_equal(big[over], np.sign(free[over]) * effort[over])
    assert np.array_equal(big[~over], free[~over])
    small_on, small_off = servo_torque(True, 1e-3), servo_torque(False, 1e-3)
    assert (np.abs(small_off) < effort).all() and np.array_equal(small_on, small_off)


def test_testbed_large_signal_effects_reach_the_scenario():
    cfg = T.testbed_config()
    assert "torque_saturation" in cfg.effects and "stiction" not in cfg.effects
    robot = T.testbed_robot(cfg)
    assert T.testbed_scenario("step_10deg", True, cfg, robot).torque_limits is True
    assert T.testbed_scenario("step_10deg", True, cfg.without("torque_saturation"), robot).torque_limits is False
    on = T.friction_of(cfg.with_effect("stiction").with_values(breakaway_ratio=1.5))
    off = T.friction_of(cfg)
    assert not off.has_stiction and np.allclose(on.breakaway_forward, 1.5 * off.coulomb_forward)
    assert np.allclose(on.breakaway_backward, 1.5 * off.coulomb_backward)


@pytest.mark.parametrize("make, match", [
    (lambda: JointFriction([0.0], [2.0], [2.0], 0.01, [1.0], [3.0]), "breakaway_forward must be >= coulomb_forward"),
    (lambda: JointFriction([0.0], [2.0], [2.0], 0.01, [3.0], None), "both breakaway"),
    (lambda: JointFriction([0.0], [2.0], [2.0]).with_breakaway(0.5), "breakaway ratio"),
    (lambda: FrictionPlant(load_robot(), _waist_friction(), load_robot().arm_v, integrator="rk4"),
     "stiction is modelled with the semi_implicit_euler"),
    (lambda: T.TestbedConfig(effects=("stiction",)), "stiction needs the friction effect"),
    (lambda: T.TestbedConfig(values={"breakaway_ratio": 0.9}), "outside its range"),
    (lambda: T.testbed_config().with_effect("glue"), "unknown testbed effect"),
])
def test_bad_large_signal_parameters_are_one_line_configuration_errors(make, match):
    with pytest.raises(ConfigurationError, match=match) as info:
        make()
    assert "\n" not in str(info.value)


def test_the_large_signal_comparison_switches_one_effect_at_a_time():
    from inertial_dr.studies.cirsse130 import large_signal as L

    cfg = T.testbed_config()
    got = L.configurations(cfg)
    assert got[0] == ("testbed", cfg)
    assert set(cfg.effects) - set(got[1][1].effects) == {"torque_saturation"}
    for (label, c), k in zip(got[2:], L.BREAKAWAY_RATIOS):
        assert set(c.effects) - set(cfg.effects) == {"stiction"} and c["breakaway_ratio"] == k and f"{k:g}" in label


def test_batched_testbed_runs_are_bit_for_bit_their_single_runs():
    cfg = T.testbed_config()
    robot = T.testbed_robot(cfg)
    runs = [("step_10deg", True, cfg, robot), ("step_10deg", True, cfg.with_effect("stiction"), robot),
            ("random_normal_0.25deg", False, cfg, robot)]
    batched = T.run_cases(runs, duration_s=0.3)
    for (case, rejection, c, r), got in zip(runs, batched):
        alone = T.run_case(case, rejection, c, r, duration_s=0.3)
        assert np.array_equal(got.q, alone.q) and np.array_equal(got.error, alone.error)


def test_a_friction_with_stiction_round_trips_through_a_scenario_file_part():
    from inertial_dr.sim.scenario_file import part_from_dict, part_to_dict

    f = T.puma_friction().with_breakaway(1.5)
    g = part_from_dict(part_to_dict(f))
    assert g.has_stiction and np.array_equal(g.breakaway_forward, f.breakaway_forward)
    assert np.array_equal(g.breakaway_backward, f.breakaway_backward)
    assert not part_from_dict(part_to_dict(T.puma_friction())).has_stiction

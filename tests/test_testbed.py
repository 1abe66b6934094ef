"""The testbed's effects, each against a closed form or a peer: quantised encoders, the delayed
setpoint, the payload's inertia, the PUMA friction; the testbed run's sensor; the default
`reproduce` path on a short case."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from inertial_dr.control.interpolation import LinearInterpolator
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import load_robot
from inertial_dr.sim.friction import FrictionStack, JointFriction
from inertial_dr.sim.payload import PayloadPart, payload_inertia, with_payload
from inertial_dr.sim.friction_plant import FrictionPlant
from inertial_dr.sim.plant import RigidBodyPlant
from inertial_dr.sim.scenario import Scenario
from inertial_dr.sim.engine import Run
from inertial_dr.sim.testbed import DelayedSetpoint, TestbedEffects, quantise
from inertial_dr.studies.cirsse130 import testbed as T


def test_backward_differences_of_a_quantised_ramp_have_the_sturmian_variance():
    # x_k = s k T; with α = frac(s T / Δ) irrational the quantised steps are 0 or Δ (times the
    # whole counts) with frequency α: variance α (1 − α) Δ² / T², mean s.
    delta, T = 1e-4, 0.0045
    alpha = (math.sqrt(5) - 1) / 2
    s = (3 + alpha) * delta / T
    x = s * T * np.arange(200_000) + 0.123 * delta
    v = np.diff(quantise(x, np.full(x.size, delta))) / T
    assert v.mean() == pytest.approx(s, rel=1e-4)
    assert v.var() == pytest.approx(alpha * (1 - alpha) * delta**2 / T**2, rel=1e-3)


def test_quantise_leaves_zero_resolution_coordinates_exact():
    q = np.array([0.123456789, -2.5e-5, 1.0])
    out = quantise(q, np.array([0.0, 1e-4, 0.25]))
    assert out[0] == q[0] and out[1] == 0.0 and out[2] == 1.0


@pytest.mark.parametrize("latency", [0.0, 0.0061])
def test_delayed_ramp_lags_a_sinusoid_by_one_period_plus_the_latency(latency):
    # Ramping to each new sample over the sample period P is linear interpolation delayed by P:
    # the triangle kernel is symmetric about P, so the first harmonic's phase lag is ω (P + L).
    P, omega = 0.0051, 2 * math.pi * 2.0
    sp = DelayedSetpoint(LinearInterpolator(np.zeros(1), P), latency)
    t_out = np.arange(0.0, 4.0, 0.0003)
    out = np.empty(t_out.size)
    next_law = 0.0
    for i, t in enumerate(t_out):
        while next_law <= t + 1e-12:
            sp.set_target(next_law, np.array([math.sin(omega * next_law)]))
            next_law += P
        out[i] = sp.value(t)[0]
    keep = t_out > 1.0  # whole periods of 0.5 s after the start
    A = np.column_stack([np.sin(omega * t_out[keep]), np.cos(omega * t_out[keep])])
    a, b = np.linalg.lstsq(A, out[keep], rcond=None)[0]
    assert -math.atan2(b, a) == pytest.approx(omega * (P + latency), abs=2e-4)


def test_the_payload_adds_the_parts_mass_centre_and_parallel_axis_inertia():
    parts = T.PAYLOAD_PARTS
    m = sum(p.mass_kg for p in parts)
    c = sum(p.mass_kg * np.array(p.com_m) for p in parts) / m
    I_origin = sum(np.diag(p.inertia_kgm2) + p.mass_kg * (np.dot(p.com_m, p.com_m) * np.eye(3)
                                                           - np.outer(p.com_m, p.com_m)) for p in parts)
    total = payload_inertia(parts)
    assert total.mass == pytest.approx(m) and np.allclose(total.lever, c)
    assert np.allclose(total.matrix()[3:, 3:], I_origin, atol=1e-12)
    robot = load_robot()
    heavy = with_payload(robot, T.PAYLOAD_JOINT, parts)
    j = robot.model.getJointId(T.PAYLOAD_JOINT)
    assert heavy.model.inertias[j].mass == pytest.approx(robot.model.inertias[j].mass + m)
    assert robot.model.inertias[j].mass == pytest.approx(0.09)  # the original is untouched
    assert m <= 2.5  # inside the PUMA 560's rated payload


def test_payload_errors_are_one_line():
    with pytest.raises(ConfigurationError, match="mass"):
        PayloadPart("x", -1.0, (0, 0, 0), (0, 0, 0))
    with pytest.raises(ConfigurationError, match="no joint"):
        with_payload(load_robot(), "joint_99", T.PAYLOAD_PARTS)


def test_puma_friction_matches_the_robotics_toolbox_link_friction():
    rtb = pytest.importorskip("roboticstoolbox")
    links = rtb.models.DH.Puma560().links
    f = T.puma_friction()
    for v in (0.7, -0.4):
        ours = f.torque(np.full(6, v))
        theirs = np.array([link.friction(v) for link in links])
        assert np.allclose(ours, theirs, rtol=1e-9, atol=1e-12)


def test_friction_torque_is_viscous_plus_smoothed_coulomb():
    f = JointFriction([2.0], [3.0], [5.0], smoothing_rad_s=0.01)
    assert f.torque(np.array([0.5]))[0] == pytest.approx(-(2.0 * 0.5 + 3.0 * math.tanh(50.0)))
    assert f.torque(np.array([-0.005]))[0] == pytest.approx(-(2.0 * -0.005 + 5.0 * math.tanh(-0.5)))
    assert f.torque(np.array([0.0]))[0] == 0.0
    with pytest.raises(ConfigurationError):
        JointFriction([-1.0], [0.0], [0.0])


def test_a_batch_of_frictions_gives_each_member_its_own_torque_bit_for_bit():
    frictions = [T.puma_friction().scaled(k) for k in (0.5, 1.0, 1.7)]
    frictions[2] = JointFriction(frictions[2].viscous, frictions[2].coulomb_forward, frictions[2].coulomb_backward, 0.03)
    V = np.random.default_rng(3).normal(scale=0.05, size=(3, 6))
    V[1, 2] = 0.0
    stacked = FrictionStack(frictions).torque(V)
    for row, f, v in zip(stacked, frictions, V):
        assert np.array_equal(row, f.torque(v))


def test_a_friction_plant_member_left_alone_keeps_its_own_friction():
    """After the others leave the batch (diverged), the last member's dynamics are still its own."""
    robot = load_robot()
    frictions = [T.puma_friction().scaled(k) for k in (0.5, 1.0, 2.0)]
    Q = np.tile(robot.nominal_q, (3, 1))
    V = np.full((3, robot.nv), 0.2)
    tau = np.linspace(-3, 3, robot.nv)
    batch = FrictionPlant(robot, frictions, robot.arm_v)
    batch.keep(np.array([2]))
    alone = FrictionPlant(robot, frictions[2], robot.arm_v)
    assert np.array_equal(batch.acceleration(Q[2:], V[2:], tau[None], 0.0), alone.acceleration(Q[2:], V[2:], tau[None], 0.0))


def test_friction_plant_without_friction_is_the_rigid_body_plant():
    robot = load_robot()
    q0 = robot.nominal_q.copy()
    tau = np.linspace(-3, 3, robot.nv)
    zero = JointFriction(np.zeros(6), np.zeros(6), np.zeros(6))
    states = []
    for plant in (RigidBodyPlant(robot), FrictionPlant(robot, zero, robot.arm_v)):
        q, v = q0.copy(), np.zeros(robot.nv)
        plant.step(q, v, tau, 3e-4, 50)
        states.append(np.r_[q, v])
    assert np.array_equal(states[0], states[1])


def test_the_sensor_reads_forward_kinematics_of_the_encoder_readings():
    robot = load_robot()
    res = T.encoder_resolution(robot)
    effects = TestbedEffects(encoder_resolution=tuple(res), sensor_from_encoders=True)
    run = Run(robot, [Scenario(duration_s=0.1, law=None, testbed=effects)])
    run.Q[0] += np.linspace(1.7e-5, 3.3e-5, robot.nq)  # between counts
    run.block(0, 30)
    run.servo(0, 0)  # the servo tick reads the encoders
    run.sensor(0)
    q = run.Q[0]
    model = robot.model.copy()
    data = model.createData()
    pin.framesForwardKinematics(model, data, quantise(q, res))
    expected = data.oMf[robot.frame_id("E")].homogeneous
    assert np.array_equal(run.Q_enc[0], quantise(q, res)) and not np.array_equal(run.Q_enc[0], q)
    assert np.allclose(run.T_meas[0], expected, atol=1e-14)
    assert not np.allclose(run.T_meas[0], run.log.T[0, 0], atol=1e-9)  # the log keeps the true pose


def test_testbed_parameters_refuse_values_outside_their_range():
    with pytest.raises(ConfigurationError, match="outside its range"):
        T.TestbedConfig(values={"latency_s": 0.05})
    with pytest.raises(ConfigurationError, match="unknown testbed parameters"):
        T.TestbedConfig(values={"spring": 1.0})
    with pytest.raises(ConfigurationError, match="unknown testbed effect"):
        T.testbed_config().without("magic")


def test_plain_reproduce_defaults_to_the_testbed_and_runs_a_short_case(tmp_path):
    from inertial_dr.cli import build_parser
    from inertial_dr.studies.cirsse130.report import reproduce

    assert build_parser().parse_args(["reproduce"]).plant == "testbed"
    ideal = reproduce(tmp_path / "i", cases=["step_10deg"], progress=False, probe_limit=False,
                      singularities=False, timings=False)
    rep = reproduce(tmp_path / "t", cases=["step_10deg"], progress=False, probe_limit=False, singularities=False,
                    timings=False, plant="testbed", ablation=False)
    key = lambda r: (r["axis"], r["quantity"])  # noqa: E731
    assert [key(r) for r in rep.rows] == [key(r) for r in ideal.rows]
    assert [r["value"] for r in rep.ideal_rows] == [r["value"] for r in ideal.rows]
    assert any(a["value"] != b["value"] for a, b in zip(rep.rows, ideal.rows))
    text = (tmp_path / "t" / "REPORT.md").read_text()
    assert "| report | testbed | ideal |" in text and "testbed_calibration.json" in text


def test_a_testbed_run_with_every_effect_off_is_the_ideal_run():
    from inertial_dr.sim import simulate
    from inertial_dr.studies.cirsse130 import cases as X

    sc = X.scenario("step_10deg", True, duration_s=0.7)
    a = simulate(sc)
    b = simulate(sc.with_(testbed=TestbedEffects()))
    assert np.array_equal(a.q, b.q) and np.array_equal(a.error, b.error)


def test_stale_messages_feed_the_law_the_previous_reading_and_are_seeded():
    from inertial_dr.sim import simulate
    from inertial_dr.studies.cirsse130 import cases as X

    sc = X.scenario("step_10deg", True, duration_s=0.9)
    fresh = simulate(sc)
    runs = [simulate(sc.with_(testbed=TestbedEffects(stale_probability=0.5, seed=s))) for s in (1, 1, 2)]
    assert np.array_equal(runs[0].q, runs[1].q)
    assert not np.array_equal(runs[0].q, runs[2].q) and not np.array_equal(runs[0].q, fresh.q)


def test_overshoot_past_zero_is_the_first_trough_of_a_decaying_sine():
    from inertial_dr.metrics import max_overshoot, overshoot_past_zero

    t = np.linspace(0.0, 20.0, 400_001)
    x = np.exp(-0.1 * t) * np.sin(t)
    trough_t = math.atan(10.0) + math.pi  # d/dt = 0: tan t = 1/0.1
    expected = -math.exp(-0.1 * trough_t) * math.sin(trough_t)
    assert overshoot_past_zero(t, x[:, None])[0] == pytest.approx(expected, rel=1e-8)
    assert max_overshoot(t, x[:, None])[0] == pytest.approx(math.exp(-0.1 * math.atan(10.0)) * math.sin(math.atan(10.0)),
                                                           rel=1e-8)
    assert overshoot_past_zero(t, np.exp(-t)[:, None])[0] == 0.0


@pytest.mark.parametrize("latency, expected_every", [(0.0045, 1), (0.00611, 2), (0.0105, 3)])
def test_an_overrunning_law_runs_every_ceil_latency_over_period_ticks(latency, expected_every, monkeypatch):
    from inertial_dr.studies.cirsse130 import cases as X

    robot = load_robot()
    sc = X.scenario("step_10deg", True, duration_s=0.2, testbed=TestbedEffects(latency_s=latency, overrun=True))
    run = Run(robot, [sc])
    ran = []
    law_class = type(run.members[0].law)
    original = law_class.delta_theta_batch

    def spy(laws, *args, **kwargs):
        ran.append(len(laws))
        return original(laws, *args, **kwargs)

    monkeypatch.setattr(law_class, "delta_theta_batch", spy)
    law_ticks = range(0, sc.n_ticks, sc.schedule.law_ticks)
    for n in law_ticks:
        run.law(n)
    assert len(ran) == -(-len(law_ticks) // expected_every)

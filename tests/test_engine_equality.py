"""A batch equals its single runs, on every part kind the engine takes: each member of a mixed
batch (N ≥ 3) equals its own ``simulate()`` to 1e-12 (relative, or absolute near zero), over every registered law × sensor source
(the stand-in, a direct sensor at its own 20 Hz rate, a base IMU, and on the deck an MRU at its own
rate with its lag, noise and bias) × velocity estimator × base kind
(cart, ship, spacecraft, recorded log, hexapod on a ship) × testbed effects on and off × plant (rigid bodies, with
friction), under the default scheme (event_rk4) and, for mixed law classes, Euler at the tick too.

The oracle is the single run: the batch of one, whose dynamics are ``pin.aba`` and whose gravity
is ``computeGeneralizedGravity`` per member, where a larger batch uses Pinocchio's parallel
routines (another summation order)."""

from __future__ import annotations

import dataclasses
import functools
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

import inertial_dr as idr
from inertial_dr.bases.disturbances import Sine
from inertial_dr.bases.hexapod import HexapodBase
from inertial_dr.bases.recorded import RecordedMotionBase
from inertial_dr.bases.ship import ShipBase
from inertial_dr.bases.spacecraft import FreeFloatingBase, WheelTorque
from inertial_dr.bases.waves import SeaState
from inertial_dr.control.laws import LAWS
from inertial_dr.control.velocity import BackwardDifference, KalmanVelocity, Tachometer
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.sim import Scenario, SensorModel, simulate
from inertial_dr.sim.batch import batch_key, simulate_batch
from inertial_dr.sim.payload import with_payload
from inertial_dr.sim.testbed import TestbedEffects
from inertial_dr.studies.cirsse130.testbed import PAYLOAD_PARTS, encoder_resolution, puma_friction

DURATION = 0.25
#: Members' sensors, by what they share: the sensor ticks' samples (stand-in, base IMU, a direct
#: sensor without a rate of its own), or a direct sensor's own 20 Hz task (its samples end event
#: steps between ticks, so its members share the rate: batch.SHARED_FIELDS).
SENSORS = {"ticks": (SensorModel(), SensorModel(source="base_imu", gyro_bias_rad_s=0.05, seed=1),
                     SensorModel(source="direct", noise_position_m=1e-4, delay_s=0.004, seed=2)),
           "20 Hz": (SensorModel(source="direct", rate_hz=20.0),
                     SensorModel(source="direct", rate_hz=20.0, noise_position_m=1e-4, seed=3),
                     SensorModel(source="direct", rate_hz=20.0, delay_s=0.012, noise_angle_rad=1e-4, seed=4))}
#: On the deck mount an MRU takes the stand-in's turn in three-member batches (four members see all
#: four): an MRU 5 with a 20 ms lag sampling at the sensor ticks (no rate of its own), or at its own
#: 20 Hz task beside the direct sensors at 20 Hz, with a latency of its own.
DECK = {"ticks": (dataclasses.replace(SensorModel.mru("mru5", seed=3), rate_hz=None, lag_s=0.02),
                  *SENSORS["ticks"][1:], SENSORS["ticks"][0]),
        "20 Hz": (dataclasses.replace(SensorModel.mru("mru5", seed=3), rate_hz=20.0, lag_s=0.02, delay_s=0.006),
                  *SENSORS["20 Hz"][1:], SENSORS["20 Hz"][0])}
ESTIMATORS = (None, BackwardDifference(), KalmanVelocity(), Tachometer())
FIELDS = ("t", "q", "v", "tau", "q_setpoint", "T_0_E", "error", "delta_theta_d")


def _equal(a, b, tol=1e-12):
    assert len(a) == len(b)
    for name in FIELDS:
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=tol, atol=tol, err_msg=name)


@functools.lru_cache(maxsize=None)
def _robot(base: str | None):
    return idr.load_robot(base=base) if base else idr.load_robot()


@functools.lru_cache(maxsize=None)
def _motion_log() -> str:
    """A 100 Hz log of a ship base's own motion (t, x, y, z, roll, pitch, yaw), written once."""
    ship = ShipBase(SeaState(hs_m=1.0, tp_s=6.0, n_frequencies=20, seed=4), ramp_s=0.1)
    t = np.arange(0.0, 1.0, 0.01)
    rows = ["t,x,y,z,roll,pitch,yaw"] + [",".join(repr(float(x)) for x in (ti, *row))
                                         for ti, row in zip(t, ship.ship_motion(t)[0])]
    path = Path(tempfile.mkdtemp(prefix="inertial_dr_log_")) / "mru.csv"
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return str(path)


def _base(kind: str):
    """(robot, scenario fields) of the bundled PUMA on a base of this kind."""
    if kind == "cart":
        return _robot(None), {"disturbance": Sine("pan", math.radians(5.0), 0.6)}
    if kind == "ship":
        sea = SeaState(hs_m=1.0, tp_s=6.0, n_frequencies=20, seed=4)
        return _robot("ship"), {"base": ShipBase(sea, ramp_s=0.1)}
    if kind == "recorded":
        return _robot("ship"), {"base": RecordedMotionBase(_motion_log())}
    if kind == "hexapod":  # a short, slow platform, so that its legs saturate within the run
        sea = SeaState(hs_m=1.0, tp_s=6.0, n_frequencies=20, seed=4)
        return _robot("ship"), {"base": HexapodBase(ShipBase(sea, ramp_s=0.1), stroke_m=0.01, max_speed_m_s=0.02)}
    wheel = WheelTorque(0.05, 0.1, [0, 0, 20.0])
    return _robot("microsat"), {"base": FreeFloatingBase(actuators=(wheel,)), "gravity": False}


def _members(kind: str, law_names, sensors: str = "ticks", **extra):
    """Three members on one base, each with its own law, sensor and velocity estimator."""
    robot, fields = _base(kind)
    group = DECK[sensors] if kind in ("ship", "recorded") else SENSORS[sensors]
    out = []
    for k, name in enumerate(law_names):
        law = LAWS[name]()
        out.append(Scenario(duration_s=DURATION, robot=robot, law=law, sensor=group[k % len(group)],
                            velocity_estimator=ESTIMATORS[k % 4], name=f"{kind}/{name}/{k}", **fields, **extra))
    return robot, out


def _check(robot, members):
    singles = []
    for sc in members:
        try:
            singles.append(simulate(sc))
        except ConfigurationError as exc:  # a law that refuses this robot or base refuses it in the batch too
            with pytest.raises(ConfigurationError, match=str(exc)[:40].replace("(", r"\(").replace("[", r"\[")):
                simulate_batch(members)
            return
    for got, single in zip(simulate_batch(members), singles):
        assert not isinstance(got, Exception), got
        _equal(got, single)


@pytest.mark.parametrize("sensors", sorted(SENSORS))
@pytest.mark.parametrize("kind", ["cart", "ship", "spacecraft", "recorded"])
@pytest.mark.parametrize("law", sorted(LAWS))
def test_each_member_of_a_mixed_batch_equals_its_single_run(kind, law, sensors):
    """Members share the law's class and differ in sensor and velocity estimator."""
    _check(*_members(kind, [law, law, law], sensors))


@pytest.mark.parametrize("law", sorted(LAWS))
def test_each_member_of_a_batch_on_the_hexapod_equals_its_single_run(law):
    """The hexapod on a ship, its legs saturating: a prescribed base derived from another's."""
    _check(*_members("hexapod", [law, law, law]))


def test_members_with_other_sensor_tasks_are_grouped_not_mixed():
    robot, (a, b, c) = _members("cart", ["jdagger"] * 3)
    at_20_hz = a.with_(sensor=SENSORS["20 Hz"][0])
    with pytest.raises(ConfigurationError, match=r"must share periodic tasks \(a sensor at its own rate\)"):
        simulate_batch([a, at_20_hz])
    from inertial_dr.sim.batch import simulate_many

    scenarios = [a, at_20_hz, b, at_20_hz.with_(sensor=SENSORS["20 Hz"][1])]
    got = dict(simulate_many(scenarios, robot))
    assert sorted(got) == [0, 1, 2, 3]
    for i, sc in enumerate(scenarios):
        _equal(got[i], simulate(sc))


@pytest.mark.parametrize("integrator", ["event_rk4", "semi_implicit_euler"])
@pytest.mark.parametrize("kind", ["cart", "ship", "spacecraft", "recorded", "hexapod"])
def test_members_of_several_law_classes_run_in_one_batch(kind, integrator):
    _check(*_members(kind, ["jdagger", "dls", "feedforward", "transpose"], integrator=integrator))


@pytest.mark.parametrize("testbed", [False, True])
@pytest.mark.parametrize("friction", [False, True])
def test_testbed_effects_and_friction_batch_as_their_single_runs(testbed, friction):
    """Testbed effects differ per member (encoders, latency with overrun, stale messages seeded);
    friction is each member's own."""
    robot = _robot(None)
    base = Scenario(duration_s=DURATION, robot=robot, disturbance=Sine("pan", math.radians(5.0), 0.6))
    effects = [TestbedEffects(encoder_resolution=tuple(encoder_resolution(robot)), sensor_from_encoders=True),
               TestbedEffects(latency_s=0.00611, overrun=True),
               TestbedEffects(stale_probability=0.3, seed=5, latency_s=0.002)]
    scale = [0.5, 1.0, 2.0]
    members = [base.with_(testbed=effects[k] if testbed else None,
                          friction=puma_friction().scaled(scale[k]) if friction else None,
                          law=LAWS[("jddag", "jdagger", "dls")[k]](), name=str(k)) for k in range(3)]
    _check(robot, members)


@pytest.mark.parametrize("kind", ["cart", "ship", "spacecraft"])
def test_members_with_their_own_payloads_share_a_batch_and_equal_their_single_runs(kind):
    """Copies of one robot with other payloads (other mass properties, one kinematics) share a
    batch key; each member integrates its own model (on the cart also with the testbed's effects
    and friction), and the robot without a payload rides along."""
    robot, fields = _base(kind)
    robots = [robot] + [with_payload(robot, "joint_9", PAYLOAD_PARTS, scale) for scale in (0.5, 1.5)]
    extra = [{}] * 3
    if kind == "cart":
        effects = TestbedEffects(encoder_resolution=tuple(encoder_resolution(robot)), latency_s=0.004, overrun=True)
        extra = [{"testbed": effects, "friction": puma_friction().scaled(k)} for k in (0.5, 1.0, 2.0)]
    members = [Scenario(duration_s=DURATION, robot=r, law=LAWS[name](), name=f"{kind}/{k}", **fields, **more)
               for k, (r, name, more) in enumerate(zip(robots, ("jddag", "jdagger", "dls"), extra))]
    assert len({batch_key(m) for m in members}) == 1
    _check(robot, members)
    assert batch_key(members[0].with_(robot=idr.load_robot("ur5"))) != batch_key(members[0])


def test_a_robot_that_is_not_the_scenarios_is_refused():
    with pytest.raises(ConfigurationError, match="is not the scenario's"):
        simulate(Scenario(duration_s=0.01), idr.load_robot("ur5"))
    ur5 = idr.load_robot("ur5")
    result = simulate(Scenario(duration_s=0.01, robot=ur5, law=LAWS["jdagger"]()))
    assert result.meta["robot"] == ur5.name


def test_a_toml_scenario_with_the_testbed_friction_a_direct_sensor_and_a_ship_round_trips(tmp_path):
    """Every part the engine takes is a scenario part: the file names them and reads them back
    to the bit, and the run from the file equals the run from Python."""
    from inertial_dr.sim.scenario_file import load_scenario, save_scenario, scenario_to_dict

    robot = idr.load_robot()
    testbed = Scenario(duration_s=0.2, robot=robot, disturbance=Sine("pan", math.radians(5.0), 0.6),
                       testbed=TestbedEffects(encoder_resolution=tuple(encoder_resolution(robot)), latency_s=0.004,
                                              overrun=True, stale_probability=0.2, seed=3),
                       friction=puma_friction().scaled(0.7), name="testbed")
    ship = Scenario(duration_s=0.2, robot="ship_cart_puma", sensor=SensorModel(source="direct", rate_hz=20.0),
                    base=ShipBase(SeaState(hs_m=1.0, tp_s=6.0, n_frequencies=12, seed=2), ramp_s=0.1), name="ship")
    for sc in (testbed, ship):
        path = save_scenario(sc, tmp_path / f"{sc.name}.toml")
        back = load_scenario(path)
        assert scenario_to_dict(back) == scenario_to_dict(sc)
        assert save_scenario(back, tmp_path / "again.toml").read_bytes() == path.read_bytes()
        _equal(simulate(back), simulate(sc), tol=0.0)


@pytest.mark.parametrize("law", ["jddag", "jdagger", "dls", "feedforward", "qp"])
def test_every_law_follows_a_moving_reference(law):
    """A ToolPath moves the target 5 cm in y in 0.6 s with the cart still: the tool arrives (its own
    poses say so, not the path model), the errors are taken against the moving target, and the run
    in a batch beside a fixed-target member equals its single run."""
    from inertial_dr.sim.reference import ToolPath

    robot = _robot(None)
    moving = Scenario(duration_s=1.8, robot=robot, law=LAWS[law](), reference=ToolPath([0.0, 0.05, 0.0], 0.6))
    result = simulate(moving)
    moved = result.T_0_E[-1, :3, 3] - result.T_0_E[0, :3, 3]
    np.testing.assert_allclose(moved, [0.0, 0.05, 0.0], atol=1e-3)
    assert np.abs(result.error[-1, :3]).max() < 1e-3  # against the target where it ended
    short = moving.with_(duration_s=0.4)
    _check(robot, [short, short.with_(reference=None),
                   short.with_(reference=ToolPath([0.02, 0.0, 0.0], 0.2, start_s=0.1))])

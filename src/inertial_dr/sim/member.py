"""One scenario's own parts in a batch ([`Member`][inertial_dr.sim.member.Member]: start pose, bound law, sensor,
setpoint ramp, testbed effects, log), each member's robot and model, and what a run would be
refused with at its start; the loop's body ([`Run`][inertial_dr.sim.engine.Run]) steps the members together.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.control.interpolation import ArmSpace, LinearInterpolator
from inertial_dr.control.laws.base import LoopTiming
from inertial_dr.core.arrays import as_slice
from inertial_dr.core.errors import ConfigurationError, InertialDRError
from inertial_dr.robots import Robot
from inertial_dr.sim.plant import without_gravity
from inertial_dr.sim.result import Log
from inertial_dr.sim.scenario import Scenario
from inertial_dr.sim.sensor import EndPointSensor
from inertial_dr.sim.servo_setup import initial_configuration, servo_setup
from inertial_dr.sim.testbed import DelayedSetpoint, TestbedEffects

_NO_EFFECTS = TestbedEffects()


class Member:
    """One scenario's own parts in a batch: its start, bound law, sensor, setpoint ramp, testbed
    effects and log.

    Parameters
    ----------
    robot : Robot
    scenario : Scenario
    model : pinocchio.Model
        The model the servo and sensor evaluate (gravity as the scenario has it).
    n_logs : int
        Rows of the log.

    Raises
    ------
    ConfigurationError
        The scenario does not fit the robot (base, law, gains, encoder resolutions).
    """

    def __init__(self, robot: Robot, scenario: Scenario, model: pin.Model, n_logs: int):
        sc, sched = scenario, scenario.schedule
        data = model.createData()
        self.scenario = sc
        self.q0 = q0 = initial_configuration(robot, sc)
        pin.framesForwardKinematics(model, data, q0)
        self.T_desired = T_des = data.oMf[robot.frame_id(robot.roles.tool)].homogeneous.copy()
        self.arm_gains, self.base_gains, self.base_integral0, self.servo_inertia = servo_setup(robot, sc, model, data, q0)
        self.law = None if sc.law is None else sc.law.bind(robot, q0, T_des)
        self.effects = effects = sc.testbed or _NO_EFFECTS
        if self.law is not None:  # the Jacobian the law inverts is the base's to say (J* in orbit)
            self.law.use_jacobian(sc.base.law_jacobian)
            self.law.use_timing(LoopTiming(sched.law_period_s, sched.servo_period_s, effects.latency_s, self.arm_gains))
        self.theta0 = q0[as_slice(robot.arm_q)].copy()
        self.space = None if robot.is_vector_space else ArmSpace(robot, q0)
        ramp = LinearInterpolator(self.theta0, sched.law_period_s, self.space)
        self.ramp = DelayedSetpoint(ramp, effects.latency_s) if effects.latency_s > 0 else ramp
        self.sensor = EndPointSensor(sc.sensor, T_des, sched.base_dt_s, sched.sensor_ticks)
        self.resolution = np.zeros(robot.nq)
        if effects.encoder_resolution is not None:
            self.resolution = np.asarray(effects.encoder_resolution, dtype=float)
            if self.resolution.size != robot.nq:
                raise ConfigurationError(f"encoder_resolution has {self.resolution.size} values; "
                                         f"{robot.name} has {robot.nq} coordinates")
        self.reference = sc.reference  # None: hold T_desired
        self.rng = np.random.default_rng(effects.seed)  # stale-message draws
        self.busy_until = -np.inf  # overrun: when the law's last computation ends
        self.log = Log(n_logs, robot.nq, robot.nv, robot.n_arm, T_des, run_meta(robot, sc))


def member_robots(robot: Robot, scenarios) -> list[Robot]:
    """Each member's robot: the Robot its scenario holds, or (for a name) the batch's ``robot``.

    Parameters
    ----------
    robot : Robot
    scenarios : sequence of Scenario

    Returns
    -------
    list of Robot
    """
    return [s.robot if isinstance(s.robot, Robot) else robot for s in scenarios]


def member_models(robot: Robot, model: pin.Model, scenarios) -> list | None:
    """Each member's own model (gravity as the scenarios have it), where some member's robot is
    another Robot than ``robot`` (one kinematics, other mass properties: a payload); None when
    every member integrates ``model``.

    Parameters
    ----------
    robot : Robot
        The batch's.
    model : pinocchio.Model
        ``robot``'s model, gravity as the scenarios have it.
    scenarios : sequence of Scenario

    Returns
    -------
    list of pinocchio.Model or None
    """
    robots = member_robots(robot, scenarios)
    if all(r is robot for r in robots):
        return None
    own: dict[int, pin.Model] = {id(robot): model}
    for r in robots:
        if id(r) not in own:
            own[id(r)] = r.model if scenarios[0].gravity else without_gravity(r.model)
    return [own[id(r)] for r in robots]


def setup_refusal(robot: Robot, scenario: Scenario) -> InertialDRError | None:
    """What a run of ``scenario`` on ``robot`` (or on the Robot the scenario holds,
    [`member_robots`][inertial_dr.sim.member.member_robots]) would be refused with at its start: its own parts set up as
    [`Member`][inertial_dr.sim.member.Member] sets them up (a law that refuses the arm, unstable gains, ...), or None
    when it would start.

    Parameters
    ----------
    robot : Robot
    scenario : Scenario

    Returns
    -------
    InertialDRError or None
    """
    (own,) = member_robots(robot, [scenario])
    model = own.model if scenario.gravity else without_gravity(own.model)
    try:
        Member(own, scenario, model, 1)
    except InertialDRError as exc:
        return exc
    return None


def run_meta(robot: Robot, scenario: Scenario) -> dict:
    """What a saved run records besides its arrays: the scenario, the robot and the column names.

    Parameters
    ----------
    robot : Robot
    scenario : Scenario

    Returns
    -------
    dict
    """
    v_names = coordinate_names(robot, "v")
    return {"scenario": scenario.describe(), "robot": scenario.robot_name, "q_names": coordinate_names(robot, "q"),
            "v_names": v_names, "arm_v_names": [v_names[i] for i in robot.arm_v]}


def coordinate_names(robot: Robot, space: str = "q") -> list[str]:
    """A name per configuration (``"q"``) or velocity (``"v"``) coordinate; a joint with several
    gets ``[k]`` suffixes.

    Parameters
    ----------
    robot : Robot
    space : {"q", "v"}

    Returns
    -------
    list of str
    """
    n = robot.nq if space == "q" else robot.nv
    names = [""] * n
    for j in range(1, robot.model.njoints):
        joint = robot.model.joints[j]
        size, start = (joint.nq, joint.idx_q) if space == "q" else (joint.nv, joint.idx_v)
        for k in range(size):
            names[start + k] = robot.model.names[j] + (f"[{k}]" if size > 1 else "")
    return names

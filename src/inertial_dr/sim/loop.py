"""The closed loop, assembled from parts: sensor → law → setpoint interpolation → joint servo →
plant, each at its own rate on one [`Schedule`][inertial_dr.sim.schedule.Schedule].

Within a tick that several tasks share, the order is sensor → law → servo, so each reads the
freshest data, as on the testbed. The loop walks the schedule's precomputed event pattern one
hyperperiod at a time and integrates the plant between events; torques are held between servo
ticks (zero-order hold). The base's setpoints for a hyperperiod are evaluated at once, so memory
stays flat however long the run.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from inertial_dr.control.interpolation import ArmSpace, LinearInterpolator
from inertial_dr.control.joint_servo import JointServo, arm_inertia, check_servo_stable, default_arm_gains
from inertial_dr.control.servo import servo_loop_radius
from inertial_dr.core.arrays import as_slice
from inertial_dr.core.errors import ConfigurationError, SimulationDivergedError
from inertial_dr.core.provenance import provenance
from inertial_dr.robots import Robot, load_robot
from inertial_dr.sim.plant import Plant, plant_for, without_gravity
from inertial_dr.sim.result import Log, SimResult
from inertial_dr.sim.scenario import Scenario
from inertial_dr.sim.sensor import EndPointSensor

#: A joint this far past its limit (rad, or m for a prismatic joint) means the run has diverged.
DIVERGENCE_MARGIN = 0.5
#: The most memory a run's log may take; longer runs must log less often (``log_every``).
MAX_LOG_BYTES = 4 * 2**30


@functools.lru_cache(maxsize=8)
def _cached_robot(spec: str) -> Robot:
    return load_robot(spec)


def robot_for(scenario: Scenario) -> Robot:
    """The robot ``scenario.robot`` names, loaded once per process (up to 8 cached).

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    Robot
    """
    return _cached_robot(scenario.robot)


def initial_configuration(robot: Robot, scenario: Scenario) -> np.ndarray:
    """The run's start, at rest: the base at η0 and the arm at θ0 (default: the robot's nominal).

    Parameters
    ----------
    robot : Robot
    scenario : Scenario

    Returns
    -------
    numpy.ndarray, shape (robot.nq,)
        The full configuration q.

    Raises
    ------
    ConfigurationError
        The scenario's base does not fit the robot.
    ShapeError
        θ0 is not the size of the robot's arm configuration.
    """
    scenario.base.check_robot(robot)
    theta0 = robot.nominal_q[robot.arm_q] if scenario.theta0 is None else scenario.theta0
    return robot.configuration(base=scenario.base.eta0, arm=theta0)


def check_servo_decoupled(robot: Robot, model: pin.Model, data: pin.Data, gains, period_s: float, q0,
                          inertia: str) -> None:
    """Refuse an arm servo whose coupled loop is unstable at the start: each mode of the arm sees the
    servo's gain times an eigenvalue λ of M⁻¹ S (S the servo's scaling, diag M or M), so the
    sampled single-joint loop must be stable on inertia 1/λ for every λ.

    Parameters
    ----------
    robot : Robot
    model : pinocchio.Model
        The model the servo evaluates (gravity as the scenario has it).
    data : pinocchio.Data
        Workspace for ``model``.
    gains : PIDGains
        The arm servo's gains.
    period_s : float
        Servo period, s.
    q0 : numpy.ndarray, shape (robot.nq,)
        The start configuration.
    inertia : {"diagonal", "full"}
        The servo's inertia scaling S.

    Raises
    ------
    ConfigurationError
        The sampled loop's spectral radius is ≥ 1 for the smallest or largest λ.
    """
    qn = q0.copy()
    M = arm_inertia(robot, model, data, qn, "full")
    lam = np.linalg.eigvals(np.linalg.solve(M, arm_inertia(robot, model, data, qn, inertia))).real
    for value in (lam.min(), lam.max()):
        radius = servo_loop_radius(gains, period_s, np.full(gains.n, 1.0 / value)).max()
        if radius >= 1.0:
            hint = " (servo_inertia=\"full\", --servo-inertia full, scales by the whole M)" if inertia == "diagonal" else ""
            raise ConfigurationError(
                f"the arm servo is unstable on {robot.name} at its start pose: a mode of M⁻¹·{inertia} M has "
                f"gain {value:.3g}, and the sampled loop's spectral radius is {radius:.4f} >= 1{hint}")


def build_servo(robot: Robot, scenario: Scenario, model: pin.Model, q0: np.ndarray) -> JointServo:
    """The joint servo of ``scenario`` on ``robot`` at rest at ``q0``, its base integrator already
    holding gravity (the base law has g = 0).

    Parameters
    ----------
    robot : Robot
    scenario : Scenario
    model : pinocchio.Model
        The model the servo evaluates (gravity as the scenario has it).
    q0 : numpy.ndarray, shape (robot.nq,)
        The start configuration, at rest.

    Returns
    -------
    JointServo

    Raises
    ------
    ConfigurationError
        Arm gains for the wrong number of joints, or an arm or base servo loop that is unstable.
    """
    period = scenario.schedule.servo_period_s
    arm_gains = scenario.arm_gains or default_arm_gains(robot.n_arm)
    if arm_gains.n != robot.n_arm:
        raise ConfigurationError(f"arm_gains are for {arm_gains.n} joints; {robot.name}'s arm has {robot.n_arm}")
    # With u scaled by M_ii each arm joint is a unit double integrator (Eq. 4.1).
    check_servo_stable(arm_gains, period, 1.0, "arm_gains")
    data = model.createData()
    check_servo_decoupled(robot, model, data, arm_gains, period, q0, scenario.servo_inertia)
    base_gains = scenario.base.servo_gains(robot, q0)
    base_inertia = np.diag(pin.crba(model, data, q0))[robot.base_v]
    if getattr(scenario.base, "gains", None) is not None:  # M = I: the loop's plant is the joint's own inertia
        check_servo_stable(base_gains, period, base_inertia, "base gains")
    g0 = pin.computeGeneralizedGravity(model, data, q0)[robot.base_v]
    integral0 = np.divide(g0, base_gains.ki, out=np.zeros(g0.size), where=base_gains.ki > 0)
    return JointServo(robot, model, arm_gains, base_gains, period, q0, integral0, scenario.torque_limits,
                      scenario.servo_inertia, scenario.velocity_estimator)


def simulate(
    scenario: Scenario,
    robot: Robot | None = None,
    *,
    plant: Plant | None = None,
    progress: bool = False,
    on_log: Callable[[float, np.ndarray, np.ndarray], None] | None = None,
    run_type: Callable[..., "SingleRun"] | None = None,
) -> SimResult:
    """Run ``scenario`` and return its log, one row per logged sensor sample.

    Parameters
    ----------
    scenario : Scenario
    robot : Robot, optional
        Default: ``load_robot(scenario.robot)`` (cached per process).
    plant : Plant, optional
        Default: the base's plant ([`plant_for`][inertial_dr.sim.plant.plant_for]; for the cart a
        [`RigidBodyPlant`][inertial_dr.sim.plant.RigidBodyPlant]) with the scenario's integrator.
    progress : bool
        Show a progress bar.
    on_log : callable, optional
        ``on_log(t, q, T_0_E)`` at each logged sample (the live viewer).
    run_type : callable, optional
        Makes the run's parts, ``run_type(robot, scenario, plant, on_log)``: a [`SingleRun`][inertial_dr.sim.loop.SingleRun]
        subclass such as the testbed's ([`inertial_dr.sim.testbed`][inertial_dr.sim.testbed]). Default SingleRun.

    Returns
    -------
    SimResult

    Raises
    ------
    SimulationDivergedError
        The state became non-finite or a joint went more than ``DIVERGENCE_MARGIN`` past its
        limit; the partial result is in ``.partial``.
    ConfigurationError
        The scenario does not fit the robot (law, base, gains), or its log would not fit in memory.
    """
    if not isinstance(scenario, Scenario):
        raise ConfigurationError(f"simulate() needs a Scenario, got {type(scenario).__name__}")
    robot = robot_for(scenario) if robot is None else robot
    started = time.time()
    run = (SingleRun if run_type is None else run_type)(robot, scenario, plant, on_log)
    bar = _progress_bar(scenario, progress)
    run.bar = bar
    # A diverging state may overflow before the once-per-hyperperiod check catches it: the
    # SimulationDivergedError says so, numpy need not warn on the way.
    saved_err = np.seterr(over="ignore", invalid="ignore")
    try:
        scenario.schedule.walk(scenario.n_ticks, run, law=run.bound_law is not None)
    finally:
        np.seterr(**saved_err)
        if bar is not None:
            bar.update(max(0.0, scenario.duration_s - bar.n))
            bar.close()
    run.end_block(scenario.n_ticks)
    run.log.meta["provenance"] = provenance(started)
    return run.log.result()


class SingleRun:
    """One run's parts and state, driven by [`walk`][inertial_dr.sim.schedule.Schedule.walk]
    (the [`Tasks`][inertial_dr.sim.schedule.Tasks] of [`simulate`][inertial_dr.sim.loop.simulate]).

    Parameters
    ----------
    robot : Robot
    scenario : Scenario
    plant : Plant or None
        None: the base's plant ([`plant_for`][inertial_dr.sim.plant.plant_for]) with the scenario's integrator.
    on_log : callable, optional
        ``on_log(t, q, T_0_E)`` at each logged sample.

    Raises
    ------
    ConfigurationError
        The scenario does not fit the robot, or its log would exceed ``MAX_LOG_BYTES``.
    """

    def __init__(self, robot: Robot, scenario: Scenario, plant: Plant | None, on_log=None):
        sc, sched = scenario, scenario.schedule
        self.h = h = sched.base_dt_s
        n_logs = (sc.n_ticks - 1) // (sched.sensor_ticks * sc.log_every) + 1
        log_bytes = n_logs * Log.row_bytes(robot.nq, robot.nv, robot.n_arm)
        if log_bytes > MAX_LOG_BYTES:
            raise ConfigurationError(
                f"a {sc.duration_s:g} s run logs {n_logs} samples ({log_bytes / 2**30:.3g} GiB, limit "
                f"{MAX_LOG_BYTES / 2**30:g} GiB): raise log_every or shorten the run")
        self.robot, self.scenario, self.on_log, self.bar = robot, sc, on_log, None
        self.plant = plant_for(robot, sc.base, sc.integrator, sc.gravity) if plant is None else plant
        model = robot.model if sc.gravity else without_gravity(robot.model)  # what the servo evaluates
        self.model, self.data = model, model.createData()
        self.aq, self.bq = as_slice(robot.arm_q), as_slice(robot.base_q)
        self.f_tool = robot.frame_id(robot.roles.tool)
        self.f_mount = robot.frame_id(robot.roles.mount)
        self._mount_pose = sc.sensor.needs_mount_pose  # the base-IMU sensor integrates the mount's motion
        self._base_velocity = getattr(sc.law, "uses_base_velocity", False)  # feedforward of the base's rate

        self.q = q = initial_configuration(robot, sc)
        self.v = np.zeros(robot.nv)
        pin.framesForwardKinematics(model, self.data, q)
        T_des = self.data.oMf[self.f_tool].homogeneous.copy()
        self.joint_servo = build_servo(robot, sc, model, q)
        self.bound_law = None if sc.law is None else sc.law.bind(robot, q, T_des)
        if self.bound_law is not None:  # the Jacobian the law inverts is the base's to say (J* in orbit)
            self.bound_law.use_jacobian(getattr(sc.base, "law_jacobian", "fixed"))
        self.theta0 = q[self.aq].copy()
        self.space = None if robot.is_vector_space else ArmSpace(robot, q)
        self.interp = LinearInterpolator(self.theta0, sched.law_period_s, self.space)
        self.end_point = EndPointSensor(sc.sensor, T_des, h, sched.sensor_ticks)
        self.log = Log(n_logs, robot.nq, robot.nv, robot.n_arm, T_des, _meta(robot, sc))
        self.lo = robot.lower_limits - DIVERGENCE_MARGIN
        self.hi = robot.upper_limits + DIVERGENCE_MARGIN
        self.tau = np.zeros(robot.nv)
        self.setpoint = q.copy()
        self.theta_enc = self.theta0.copy()  # encoder reading, refreshed at the servo rate
        self.dtheta = np.zeros(robot.n_arm)
        self.T_meas = T_des
        self.sensor_k = 0
        self.base_sp = None
        self._servoed_base = sc.base.motion == "servoed"
        self._servo_ticks = sched.servo_ticks
        # q, v and τ are only ever updated in place, so the plant step can be bound once
        self.advance = functools.partial(self.plant.step, self.q, self.v, self.tau, self.h)

    def block(self, start: int, stop: int) -> None:
        """Evaluate a servoed base's setpoints at the block's servo ticks, at once.

        Parameters
        ----------
        start, stop : int
            The block's base ticks, [start, stop).
        """
        if self._servoed_base:
            servo_n = np.arange(start, stop, self._servo_ticks)
            self.base_sp = self.scenario.base.eta0 + self.scenario.disturbance(servo_n * self.h)

    def advance(self, ticks: int) -> None:  # replaced per instance by the bound plant step
        """Integrate the plant ``ticks`` base ticks with the torques held.

        Parameters
        ----------
        ticks : int
        """
        self.plant.step(self.q, self.v, self.tau, self.h, ticks)

    def sensor(self, n: int) -> None:
        """Read the end-point sensor at tick ``n``, logging every ``log_every``-th sample.

        Parameters
        ----------
        n : int
            Base tick.
        """
        q, log = self.q, self.log
        pin.forwardKinematics(self.model, self.data, q)
        T_true = pin.updateFramePlacement(self.model, self.data, self.f_tool).homogeneous
        if self.sensor_k % self.scenario.log_every == 0:
            k, t = log.k, n * self.h
            log.t[k] = t
            log.q[k] = q
            log.v[k] = self.v
            log.tau[k] = self.tau
            log.sp[k] = self.setpoint
            log.T[k] = T_true
            log.dth[k] = self.dtheta
            log.k += 1
            if self.on_log is not None:
                self.on_log(t, q.copy(), T_true.copy())
            if self.bar is not None and k % 250 == 0:
                self.bar.update(t - self.bar.n)
        self.sensor_k += 1
        if self._mount_pose:
            T_0_m = pin.updateFramePlacement(self.model, self.data, self.f_mount).homogeneous
            self.T_meas = self.end_point.read(T_true, T_0_m)
        else:
            self.T_meas = self.end_point.read(T_true)

    def law(self, n: int) -> None:
        """Run the bound law on the encoder reading and the measured pose; ramp the arm setpoint to
        θ + Δθ_d over one law period.

        Parameters
        ----------
        n : int
            Base tick.
        """
        theta, space = self.theta_enc, self.space
        if self._base_velocity:  # the base encoders' filtered rate, as the servo estimates it
            base_rate = self.joint_servo.pid.velocity[self.robot.base_v]
            self.dtheta = dtheta = self.bound_law.delta_theta(theta, self.T_meas, base_velocity=base_rate)
        else:
            self.dtheta = dtheta = self.bound_law.delta_theta(theta, self.T_meas)
        self.interp.set_target(n * self.h, theta + dtheta if space is None else space.integrate(theta, dtheta))

    def servo(self, n: int, k: int) -> None:
        """Sample the encoders, set the arm and base setpoints, and compute the servo torques.

        Parameters
        ----------
        n : int
            Base tick.
        k : int
            Index of this servo tick within the block (into the base setpoints).
        """
        q, aq = self.read_encoders(), self.aq
        self.theta_enc = q[aq].copy()
        self.setpoint[aq] = self.interp.value(n * self.h) if self.bound_law is not None else self.theta0
        if self._servoed_base:  # other bases' setpoints stay at η0 (their servo gains are zero)
            self.setpoint[self.bq] = self.base_sp[k]
        self.joint_servo.torque(q, self.setpoint, self.tau, self.v)

    def read_encoders(self) -> np.ndarray:
        """The joint positions the servo reads this tick: the true ones (exact encoders).

        Returns
        -------
        numpy.ndarray, shape (robot.nq,)
        """
        return self.q

    def end_block(self, n: int) -> None:
        """Check the state against the joint limits widened by ``DIVERGENCE_MARGIN`` (once per
        hyperperiod; the error then names the first logged sample past the margin, so "when"
        keeps the sensor's resolution).

        Parameters
        ----------
        n : int
            The last tick run.

        Raises
        ------
        SimulationDivergedError
            The state is non-finite or past the margin; the error names the first logged sample
            outside.
        """
        q = self.q
        if not ((q >= self.lo).all() and (q <= self.hi).all()):  # NaN fails both comparisons
            raise _diverged(self.robot, q, n * self.h, self.log, self.lo, self.hi)


def _diverged(robot: Robot, q: np.ndarray, t: float, log: Log, lo: np.ndarray, hi: np.ndarray) -> SimulationDivergedError:
    """The error for a run whose state left [lo, hi] by time ``t``: it reports the first logged
    sample outside, and the partial result ends just before it."""
    logged = log.q[: log.k]
    first = np.flatnonzero(~((logged >= lo) & (logged <= hi)).all(axis=1))
    if first.size:
        log.k = int(first[0])
        t, q = float(log.t[log.k]), logged[log.k].copy()
    names = _coordinate_names(robot)
    if not np.all(np.isfinite(q)):
        where = "the state became NaN/inf"
    else:
        lo, hi = robot.lower_limits, robot.upper_limits
        excess = np.maximum(lo - q, q - hi)
        i = int(np.argmax(excess))
        where = (f"{names[i]} = {q[i]:+.3f} is {excess[i]:.3f} past its limit "
                 f"[{lo[i]:+.3f}, {hi[i]:+.3f}]")
    return SimulationDivergedError(
        f"simulation diverged at t = {t:.4f} s: {where}; the partial result "
        f"({log.k} samples) is in the exception's .partial", partial=log.result(), time_s=t)


def _progress_bar(sc: Scenario, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=float(sc.duration_s), desc=sc.name, unit="s", leave=False,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s sim")


def _meta(robot: Robot, scenario: Scenario) -> dict:
    """What a saved run records besides its arrays: the scenario, the robot and the column names."""
    v_names = _coordinate_names(robot, "v")
    return {"scenario": scenario.describe(), "robot": scenario.robot, "q_names": _coordinate_names(robot, "q"),
            "v_names": v_names, "arm_v_names": [v_names[i] for i in robot.arm_v]}


def _coordinate_names(robot: Robot, space: str = "q") -> list[str]:
    """A name per configuration (``"q"``) or velocity (``"v"``) coordinate; a joint with several
    gets ``[k]`` suffixes."""
    n = robot.nq if space == "q" else robot.nv
    names = [""] * n
    for j in range(1, robot.model.njoints):
        joint = robot.model.joints[j]
        size, start = (joint.nq, joint.idx_q) if space == "q" else (joint.nv, joint.idx_v)
        for k in range(size):
            names[start + k] = robot.model.names[j] + (f"[{k}]" if size > 1 else "")
    return names

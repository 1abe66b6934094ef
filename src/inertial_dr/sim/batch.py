"""Many scenarios of one robot in lockstep: [`simulate_batch`][inertial_dr.sim.batch.simulate_batch].

A batch is another [`Tasks`][inertial_dr.sim.schedule.Tasks] driven by the same
[`Schedule.walk`][inertial_dr.sim.schedule.Schedule.walk] as a single run, so every member sees the events of its own
[`simulate`][inertial_dr.sim.loop.simulate] in the same order. Each member is set up exactly as a
single run ([`SingleRun`][inertial_dr.sim.loop.SingleRun]: start pose, servo, bound law, sensor,
log); what runs every tick or event is vectorised over the members:

* plant: Pinocchio's batched ABA with the integration on (N, nq)/(N, nv) stacks
  ([`BatchPlant`][inertial_dr.sim.batch_plant.BatchPlant]);
* servo: one PID step over the stack and one batched gravity call
  ([`BatchJointServo`][inertial_dr.control.joint_servo.BatchJointServo]; per member on robots whose
  configuration is not a plain vector);
* law: the members' Jacobians, then the J‡ algebra in one compiled batch call
  (``BoundLaw.delta_theta_batch``); setpoint ramps and logging on the stacks;
* sensor: forward kinematics per member; noise and delay per member's own generator.

A member that diverges is frozen (dropped from the stacks) and reported; the others go on.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from inertial_dr.control.interpolation import LinearInterpolator
from inertial_dr.control.joint_servo import BatchJointServo
from inertial_dr.core.checks import check_int
from inertial_dr.core.errors import ConfigurationError, SimulationDivergedError
from inertial_dr.robots import Robot
from inertial_dr.sim.batch_plant import BatchPlant
from inertial_dr.sim.loop import MAX_LOG_BYTES, SingleRun, _diverged, robot_for
from inertial_dr.sim.result import Log, SimResult
from inertial_dr.sim.scenario import Scenario

#: The fields all members of a batch share (they fix the event pattern, the plant and the log).
SHARED_FIELDS = ("robot", "schedule", "duration_s", "integrator", "gravity", "log_every")


def batch_key(scenario: Scenario) -> tuple:
    """What scenarios must share to run in one batch: the [`SHARED_FIELDS`][inertial_dr.sim.batch.SHARED_FIELDS] and the law's
    class (or no law). Scenarios with equal keys can go to [`simulate_batch`][inertial_dr.sim.batch.simulate_batch] together.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    tuple
        Hashable.
    """
    return tuple(getattr(scenario, f) for f in SHARED_FIELDS) + (type(scenario.law),)


def simulate_batch(scenarios: Sequence[Scenario], robot: Robot | None = None, *,
                   threads: int = 1) -> list[SimResult | SimulationDivergedError]:
    """Run N scenarios of one robot in lockstep; each member's result is its
    [`simulate`][inertial_dr.sim.loop.simulate] result (to rounding, ~1e-12: the batched ABA sums
    in another order).

    The members share the robot, the schedule, the duration, the integrator, gravity,
    ``log_every`` and the law's class ([`batch_key`][inertial_dr.sim.batch.batch_key]); they may differ in disturbance, base
    nominal η0, start pose, law gains and threshold, servo gains and inertia scaling, torque
    limits and sensor noise, delay and seed.

    Parameters
    ----------
    scenarios : sequence of Scenario
        N >= 1 scenarios with one [`batch_key`][inertial_dr.sim.batch.batch_key].
    robot : Robot, optional
        Default: ``load_robot(scenarios[0].robot)`` (cached per process).
    threads : int
        Threads for Pinocchio's batched ABA and gravity (the rest runs on one).

    Returns
    -------
    list of SimResult or SimulationDivergedError
        One entry per scenario, in order: its result, or, for a member that diverged, the
        [`SimulationDivergedError`][inertial_dr.core.errors.SimulationDivergedError] that ``simulate`` would raise (partial result in
        ``.partial``). A diverged member is frozen; it does not stop the others.

    Raises
    ------
    ConfigurationError
        No scenarios, a non-Scenario, members that differ in a shared field, a member that
        does not fit the robot, or logs that would not fit in memory.
    """
    scenarios = list(scenarios)
    if not scenarios:
        raise ConfigurationError("simulate_batch needs at least one scenario, got none")
    for i, sc in enumerate(scenarios):
        if not isinstance(sc, Scenario):
            raise ConfigurationError(f"simulate_batch needs Scenarios; member {i} is a {type(sc).__name__}")
    key = batch_key(scenarios[0])
    for i, sc in enumerate(scenarios[1:], 1):
        if batch_key(sc) != key:
            field = next((f for f in SHARED_FIELDS if getattr(sc, f) != getattr(scenarios[0], f)), "law class")
            first = type(scenarios[0].law).__name__ if field == "law class" else getattr(scenarios[0], field)
            this = type(sc.law).__name__ if field == "law class" else getattr(sc, field)
            raise ConfigurationError(f"a batch's members must share {field}: member 0 has {first!r}, "
                                     f"member {i} has {this!r}")
    threads = check_int(threads, "threads", minimum=1)
    robot = robot_for(scenarios[0]) if robot is None else robot
    batch = BatchRun(robot, scenarios, threads)
    sc = scenarios[0]
    saved_err = np.seterr(over="ignore", invalid="ignore")  # as simulate(): divergence is reported
    try:
        sc.schedule.walk(sc.n_ticks, batch, law=sc.law is not None)
        batch.end_block(sc.n_ticks)
    except _AllDiverged:
        pass  # every member is reported; nothing is left to run
    finally:
        np.seterr(**saved_err)
    return batch.results()


class _AllDiverged(Exception):
    """Every member of the batch has diverged: the walk stops early."""


class BatchRun:
    """N runs' parts and stacked state, driven by [`walk`][inertial_dr.sim.schedule.Schedule.walk].

    ``self.live`` lists the members still running (indices into the scenarios); row j of every
    stack (``Q``, ``V``, ``TAU``, ...) is member ``live[j]``.

    Parameters
    ----------
    robot : Robot
    scenarios : list of Scenario
        Members with one [`batch_key`][inertial_dr.sim.batch.batch_key] (not checked here: [`simulate_batch`][inertial_dr.sim.batch.simulate_batch] does).
    threads : int
        Threads for Pinocchio's batched ABA and gravity.

    Raises
    ------
    ConfigurationError
        A member does not fit the robot, or the logs would exceed ``MAX_LOG_BYTES``.
    """

    def __init__(self, robot: Robot, scenarios: list[Scenario], threads: int):
        sc, sched = scenarios[0], scenarios[0].schedule
        n = len(scenarios)
        n_logs = (sc.n_ticks - 1) // (sched.sensor_ticks * sc.log_every) + 1
        log_bytes = n * n_logs * Log.row_bytes(robot.nq, robot.nv, robot.n_arm)
        if log_bytes > MAX_LOG_BYTES:
            raise ConfigurationError(
                f"{n} runs of {sc.duration_s:g} s log {n} × {n_logs} samples ({log_bytes / 2**30:.3g} GiB, limit "
                f"{MAX_LOG_BYTES / 2**30:g} GiB): raise log_every, shorten the runs or split the batch")
        other = [s.base.kind for s in scenarios if s.base.motion != "servoed"]
        if other:  # the batched plant integrates the rigid-body model only
            raise ConfigurationError(f"simulate_batch runs bases with servoed joints (the cart); run the "
                                     f"{other[0]!r} base's scenarios one by one with simulate()")
        # Each member set up as a single run (exactly its start, servo, law and sensor).
        self.members = [SingleRun(robot, s, _NO_PLANT) for s in scenarios]
        self.robot, self.scenario, self.h = robot, sc, sched.base_dt_s
        self.errors: dict[int, SimulationDivergedError] = {}
        self.live = np.arange(n)
        m0 = self.members[0]
        self.aq, self.bq, self.f_tool = m0.aq, m0.bq, m0.f_tool
        self.model, self.data = m0.model, m0.model.createData()
        self.plant = BatchPlant(robot, sc.integrator, sc.gravity, threads)
        self.Q = np.stack([m.q for m in self.members])
        self.V = np.stack([m.v for m in self.members])
        self.TAU = np.zeros(self.V.shape)
        self.SP = self.Q.copy()
        self.theta0 = np.stack([m.theta0 for m in self.members])
        self.theta_enc = self.theta0.copy()
        self.dtheta = np.zeros(self.theta0.shape)
        self.T_meas = np.stack([m.T_meas for m in self.members])
        self.lo, self.hi = m0.lo, m0.hi
        self.vector = robot.is_vector_space
        self.joint_servo = BatchJointServo([m.joint_servo for m in self.members], threads) if self.vector else None
        self.laws = None if m0.bound_law is None else [m.bound_law for m in self.members]
        self.law_cls = None if self.laws is None else type(self.laws[0])
        # setpoint ramps (vector space; on a manifold each member's own interpolator)
        self.ramp_start, self.ramp_target = self.theta0.copy(), self.theta0.copy()
        self.ramp_step = np.zeros(self.theta0.shape)
        self.ramp_t0, self.law_period = 0.0, sched.law_period_s
        # sensors that only pass the reading on need no call
        self.sensing = np.array([m.scenario.sensor.noisy or bool(m.end_point._line) for m in self.members])
        # the logs of all members in one set of stacks; each member's Log views its column
        self.log = Log(n_logs, robot.nq, robot.nv, robot.n_arm, None, {})
        self.log.q, self.log.v, self.log.tau, self.log.sp, self.log.dth = (
            np.empty((n_logs, n, k)) for k in (robot.nq, robot.nv, robot.nv, robot.nq, robot.n_arm))
        self.log.T = np.empty((n_logs, n, 4, 4))
        for i, m in enumerate(self.members):
            m.log.t = self.log.t
            m.log.q, m.log.v, m.log.tau = self.log.q[:, i], self.log.v[:, i], self.log.tau[:, i]
            m.log.sp, m.log.T, m.log.dth = self.log.sp[:, i], self.log.T[:, i], self.log.dth[:, i]
        self.T_true = np.empty((n, 4, 4))
        self.sensor_k = 0
        self.base_sp = None
        self._servo_ticks = sched.servo_ticks

    # ------------------------------------------------------------------ the tasks

    def block(self, start: int, stop: int) -> None:
        # each live member's base setpoints at this hyperperiod's servo ticks, (L, k, n_base)
        """Evaluate each live member's base setpoints at the block's servo ticks.

        Parameters
        ----------
        start, stop : int
            The block's base ticks, [start, stop).
        """
        t = np.arange(start, stop, self._servo_ticks) * self.h
        self.base_sp = np.stack([self.members[i].scenario.base.eta0 + self.members[i].scenario.disturbance(t)
                                 for i in self.live])

    def advance(self, ticks: int) -> None:
        """Integrate the live members' stacks ``ticks`` base ticks, torques held.

        Parameters
        ----------
        ticks : int
        """
        if not self.live.size:  # every member diverged: nothing left to run
            return
        self.plant.step(self.Q, self.V, self.TAU, self.h, ticks)

    def sensor(self, n: int) -> None:
        """Forward kinematics per live member, the logged sample, and each member's sensor model.

        Parameters
        ----------
        n : int
            Base tick.
        """
        model, data, f, T_true = self.model, self.data, self.f_tool, self.T_true[: self.live.size]
        for j, q in enumerate(self.Q):
            pin.forwardKinematics(model, data, q)
            T_true[j] = pin.updateFramePlacement(model, data, f).homogeneous
        if self.sensor_k % self.scenario.log_every == 0:
            log, k, cols = self.log, self.log.k, self._columns()
            log.t[k] = n * self.h
            log.q[k, cols] = self.Q
            log.v[k, cols] = self.V
            log.tau[k, cols] = self.TAU
            log.sp[k, cols] = self.SP
            log.T[k, cols] = T_true
            log.dth[k, cols] = self.dtheta
            log.k += 1
        self.sensor_k += 1
        self.T_meas[:] = T_true
        for j in np.flatnonzero(self.sensing[self.live]):
            self.T_meas[j] = self.members[self.live[j]].end_point.read(T_true[j])

    def law(self, n: int) -> None:
        """The law for all live members in one batched call, and the setpoint ramps on the stacks.

        Parameters
        ----------
        n : int
            Base tick.
        """
        if not self.live.size:
            return
        t, theta = n * self.h, self.theta_enc
        self.dtheta = dtheta = self.law_cls.delta_theta_batch([self.laws[i] for i in self.live], theta, self.T_meas)
        if not self.vector:
            for j, i in enumerate(self.live):
                m = self.members[i]
                m.interp.set_target(t, m.space.integrate(theta[j], dtheta[j]))
            return
        # LinearInterpolator.set_target on the stacks: ramp from the current value to the target
        self.ramp_start = self._ramp_value(t)
        self.ramp_target = theta + dtheta
        self.ramp_step = self.ramp_target - self.ramp_start
        self.ramp_t0 = t

    def servo(self, n: int, k: int) -> None:
        """Sample the encoders, set the setpoints and compute the servo torques for the live members.

        Parameters
        ----------
        n : int
            Base tick.
        k : int
            Index of this servo tick within the block.
        """
        if not self.live.size:
            return
        Q, aq = self.Q, self.aq
        t = n * self.h
        self.theta_enc = Q[:, aq].copy()
        if self.laws is None:
            self.SP[:, aq] = self.theta0[self.live]
        elif self.vector:
            self.SP[:, aq] = self._ramp_value(t)
        else:
            for j, i in enumerate(self.live):
                self.SP[j, aq] = self.members[i].interp.value(t)
        self.SP[:, self.bq] = self.base_sp[:, k]
        if self.joint_servo is not None:
            self.joint_servo.torque(Q, self.SP, self.TAU)
        else:
            for j, i in enumerate(self.live):
                self.members[i].joint_servo.torque(Q[j], self.SP[j], self.TAU[j])

    def end_block(self, n: int) -> None:
        """Freeze the live members past the joint limits' margin, recording each one's divergence.

        Parameters
        ----------
        n : int
            The last tick run.
        """
        Q = self.Q
        ok = ((Q >= self.lo) & (Q <= self.hi)).all(axis=1)  # NaN fails both comparisons
        if ok.all():
            return
        for j in np.flatnonzero(~ok):
            i = int(self.live[j])
            m = self.members[i]
            m.log.k = self.log.k
            self.errors[i] = _diverged(self.robot, Q[j].copy(), n * self.h, m.log, self.lo, self.hi)
        self._keep(np.flatnonzero(ok))
        if not self.live.size:
            raise _AllDiverged

    # ---------------------------------------------------------------- the batch

    def results(self) -> list[SimResult | SimulationDivergedError]:
        """Each member's result (or its divergence), in the scenarios' order.

        Returns
        -------
        list of SimResult or SimulationDivergedError
        """
        out = []
        for i, m in enumerate(self.members):
            if i in self.errors:
                out.append(self.errors[i])
            else:
                m.log.k = self.log.k
                out.append(m.log.result())
        return out

    def _columns(self):
        """The live members' columns of the log stacks (a slice while all are live)."""
        return slice(None) if self.live.size == len(self.members) else self.live

    def _ramp_value(self, t: float) -> np.ndarray:
        """LinearInterpolator.value on the stacks (all ramps start together, at the law tick)."""
        s = (t - self.ramp_t0) / self.law_period
        if s >= 1.0:
            return self.ramp_target.copy()
        return LinearInterpolator.blend(self.ramp_start, self.ramp_step, max(s, 0.0))

    def _keep(self, rows: np.ndarray) -> None:
        """Freeze every member but the live ones at ``rows``: drop the others from the stacks."""
        self.live = self.live[rows]
        for name in ("Q", "V", "TAU", "SP", "theta_enc", "dtheta", "T_meas", "base_sp",
                     "ramp_start", "ramp_target", "ramp_step"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[rows]))
        if self.joint_servo is not None:
            self.joint_servo.keep(rows)


class _NoPlant:
    """Stands in for a member's own plant: the batch integrates all members together."""

    def step(self, q, v, tau, h, count):
        raise RuntimeError("a batch member's plant is the batch's")


_NO_PLANT = _NoPlant()

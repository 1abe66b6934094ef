"""The closed loop's one body: N ≥ 1 runs of one robot in lockstep, driven by
[`walk`][inertial_dr.sim.schedule.Schedule.walk].

[`simulate`][inertial_dr.sim.loop.simulate] is a batch of one through this code and
[`simulate_batch`][inertial_dr.sim.batch.simulate_batch] a batch of many, so a member's result is its single
run's. Each member is set up from its own scenario ([`Member`][inertial_dr.sim.member.Member]: start pose, law, sensor,
setpoint ramp, testbed effects, log); the state and what acts on it every tick are stacks with a
leading member axis:

* plant: the scenario's plant over the (N, nq)/(N, nv) stacks ([`inertial_dr.sim.plant`][inertial_dr.sim.plant]);
  members whose robots differ in mass properties only (a payload) each integrate their own
  model ([`member_models`][inertial_dr.sim.member.member_models]), as their single runs do;
* servo: one [`JointServo`][inertial_dr.control.joint_servo.JointServo] over the stacks;
* law: one ``delta_theta_batch`` call per law class among the members, with the inputs each
  class declares ([`inputs`][inertial_dr.control.laws.base.BoundLaw.inputs]);
* sensor: forward kinematics and each member's own sensor model (its own generator and rate).

Within a tick the order is sensor → law → servo, so each reads the freshest data, as on the
testbed. A member that diverges is frozen (dropped from the stacks) and reported; the others go on.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from inertial_dr.control.joint_servo import JointServo
from inertial_dr.control.laws.base import BoundLaw
from inertial_dr.core.arrays import as_slice
from inertial_dr.core.errors import ConfigurationError, SimulationDivergedError
from inertial_dr.robots import Robot
from inertial_dr.sim.integration_error import IntegrationError
from inertial_dr.sim.integrators import ORDERS, SCHEMES
from inertial_dr.sim.member import Member, coordinate_names, member_models, member_robots
from inertial_dr.sim.plant import Plant, plant_for, without_gravity
from inertial_dr.sim.result import Log
from inertial_dr.sim.scenario import Scenario
from inertial_dr.sim.sensor import SAMPLE_TASK
from inertial_dr.sim.testbed import quantise

#: A joint this far past its limit (rad, or m for a prismatic joint) means the run has diverged.
DIVERGENCE_MARGIN = 0.5
#: The most memory a run's (or a batch's) log may take; longer runs must log less often.
MAX_LOG_BYTES = 4 * 2**30


class AllDiverged(Exception):
    """Every member of the batch has diverged: the walk stops early."""


class Run:
    """N runs' parts and stacked state, driven by [`walk`][inertial_dr.sim.schedule.Schedule.walk]
    (its [`Tasks`][inertial_dr.sim.schedule.Tasks]).

    ``self.live`` lists the members still running (indices into the scenarios); row j of every
    stack (``Q``, ``V``, ``TAU``, ...) is member ``live[j]``.

    Parameters
    ----------
    robot : Robot
    scenarios : list of Scenario
        Members that share the fields `shared_field_mismatch` checks.
    plant : Plant, optional
        Default: the scenarios' own ([`plant_for`][inertial_dr.sim.plant.plant_for]).
    threads : int
        Threads for the batched dynamics.
    on_log : callable, optional
        ``on_log(t, q, T_0_E)`` at each logged sample of a batch of one (the live viewer).
    exact : bool
        Each member's arithmetic bit for bit its single run's: its own Pinocchio calls (no
        parallel routine) and its own law call (no vectorised kernel), the rest stacked as always.

    Raises
    ------
    ConfigurationError
        A member does not fit the robot, the logs would exceed ``MAX_LOG_BYTES``, or a plant
        that cannot take this many members.
    """

    def __init__(self, robot: Robot, scenarios: list[Scenario], plant: Plant | None = None, threads: int = 1,
                 on_log=None, exact: bool = False):
        sc, sched = scenarios[0], scenarios[0].schedule
        n = len(scenarios)
        n_logs = (sc.n_ticks - 1) // (sched.sensor_ticks * sc.log_every) + 1
        log_bytes = n * n_logs * Log.row_bytes(robot.nq, robot.nv, robot.n_arm)
        if log_bytes > MAX_LOG_BYTES:
            raise ConfigurationError(
                f"{n} run(s) of {sc.duration_s:g} s log {n} × {n_logs} samples ({log_bytes / 2**30:.3g} GiB, "
                f"limit {MAX_LOG_BYTES / 2**30:g} GiB): raise log_every, shorten the runs or split the batch")
        self.robot, self.scenario, self.h = robot, sc, sched.base_dt_s
        self.model = model = robot.model if sc.gravity else without_gravity(robot.model)
        self.data = model.createData()
        models = member_models(robot, model, scenarios)  # None: all integrate `model`
        if exact and models is None and n > 1:  # the member-by-member routines of a single run
            models = [model] * n
        self.exact = exact
        self.members = members = [Member(r, s, m, n_logs) for r, s, m in
                                  zip(member_robots(robot, scenarios), scenarios, models or [model] * n)]
        if plant is None:
            plant = plant_for(robot, [s.base for s in scenarios], sc.integrator, sc.gravity,
                              friction=[s.friction for s in scenarios], threads=threads, models=models)
        elif models is not None:
            raise ConfigurationError(f"{type(plant).__name__} integrates one model: give it members of one robot")
        elif plant.max_members is not None and n > plant.max_members:
            raise ConfigurationError(f"{type(plant).__name__} advances {plant.max_members} run(s) at a time, "
                                     f"not a batch of {n}")
        self.plant = plant
        stepper, layout = SCHEMES[sc.integrator]
        self.per_event = layout == "event"
        # steps end on ticks, so every stage lies on the tick grid (Euler) or, with an error check's
        # half steps, the quarter-tick grid (RK4's midpoints); Euler's checks sample their half ticks
        # one by one (one interval in ERROR_CHECK_EVERY)
        plant.time_grid_s = (0.25 if stepper == "rk4" else 1.0) * self.h
        self.target = 0  # the walk's tick; event steps integrate up to it when a task reads the state
        self.t_off = None  # the state's time when a periodic task left it between two ticks
        self.periodic_tasks = sc.periodic_tasks()  # the members share them (batch.SHARED_FIELDS)
        self._periodic = {SAMPLE_TASK: self._sample}
        unknown = sorted({task.name for task in self.periodic_tasks} - set(self._periodic))
        if unknown:
            raise ConfigurationError(f"no part of the loop runs the periodic task(s) {unknown}; "
                                     f"it runs {sorted(self._periodic)}")
        # event steps also end where a base's motion is not smooth (shared by the members)
        self.breakpoints = np.array(sc.base.breakpoints_s() if self.per_event else (), dtype=float)
        self.error = IntegrationError(n, ORDERS[stepper], model, robot.is_vector_space)
        self.on_log, self.bar = on_log, None
        self.aq, self.bq = as_slice(robot.arm_q), as_slice(robot.base_q)
        self.base_v = as_slice(robot.base_v)
        self.f_tool = robot.frame_id(robot.roles.tool)
        self.f_mount = robot.frame_id(robot.roles.mount)
        self.errors: dict[int, SimulationDivergedError] = {}
        self.live = np.arange(n)
        self.tick = 0
        self.Q = np.stack([m.q0 for m in members])
        self.V = np.zeros((n, robot.nv))
        self.TAU = np.zeros((n, robot.nv))
        self.SP = self.Q.copy()
        self.theta0 = np.stack([m.theta0 for m in members])
        self.theta_enc = self.theta0.copy()
        self.dtheta = np.zeros((n, robot.n_arm))
        self.T_meas = np.stack([m.T_desired for m in members])
        self.T_previous = self.T_meas.copy()  # the reading before the newest (stale messages)
        self.T_true = np.empty((n, 4, 4))
        self.resolution = np.stack([m.resolution for m in members])
        self.quantised = bool(self.resolution.any())
        self.Q_enc = quantise(self.Q, self.resolution)
        self.joint_servo = JointServo(robot, model if models is None else models, [m.arm_gains for m in members], [m.base_gains for m in members],
                                sched.servo_period_s, self.Q, np.stack([m.base_integral0 for m in members]),
                                [s.torque_limits for s in scenarios], [m.servo_inertia for m in members],
                                [s.velocity_estimator for s in scenarios], threads)
        self.lo = robot.lower_limits - DIVERGENCE_MARGIN
        self.hi = robot.upper_limits + DIVERGENCE_MARGIN
        self.with_law = members[0].law is not None
        self.law_reads_state = sc.law is not None and sc.law.reads_state_at_tick  # shared by the members
        classes = {type(m.law) for m in members}
        self._laws = [m.law for m in members]  # the live members' (kept in step by _keep)
        self._live = list(members)  # the live members, in the stacks' order
        self.log_every = sc.log_every
        self._one_class, self._law_class = len(classes) == 1, next(iter(classes))
        self.mount_pose = any(s.sensor.needs_mount_pose for s in scenarios)
        self.from_encoders = np.array([m.effects.sensor_from_encoders for m in members])
        self.stale = np.array([m.effects.stale_probability > 0 for m in members])
        self.overrun = np.array([m.effects.overrun for m in members])
        self.any_stale, self.any_overrun = bool(self.stale.any()), bool(self.overrun.any())
        self.any_from_encoders = bool(self.from_encoders.any())
        self.moving = [i for i, m in enumerate(members) if m.reference is not None]  # moving references
        self.base_sp = None
        self.sensor_k = 0
        # the logs of all members in one set of stacks; each member's Log views its column
        self.log = log = Log(n_logs, robot.nq, robot.nv, robot.n_arm, None, {})
        log.q, log.v, log.tau, log.sp, log.dth = (
            np.empty((n_logs, n, k)) for k in (robot.nq, robot.nv, robot.nv, robot.nq, robot.n_arm))
        log.T = np.empty((n_logs, n, 4, 4))
        if self.moving:  # the targets at each logged instant, for the errors
            log.T_ref = np.repeat(np.stack([m.T_desired for m in members])[None], n_logs, axis=0)
        for i, m in enumerate(members):
            m.log.t = log.t
            m.log.q, m.log.v, m.log.tau = log.q[:, i], log.v[:, i], log.tau[:, i]
            m.log.sp, m.log.T, m.log.dth = log.sp[:, i], log.T[:, i], log.dth[:, i]
            if m.reference is not None:
                m.log.T_ref = log.T_ref[:, i]

    # ------------------------------------------------------------------ the tasks

    def block(self, start: int, stop: int) -> None:
        """Evaluate each live member's base setpoints at the block's servo ticks, at once.

        Parameters
        ----------
        start, stop : int
            The block's base ticks, [start, stop).
        """
        sched = self.scenario.schedule
        if self.per_event:  # the block's step ends (the tasks' ticks and the periodic tasks' instants), their
            # midpoints and quarters
            ticks = np.array([start + e.tick for e in sched.events(False) if start + e.tick < stop] + [stop])
            own = [task.times(self.target * self.h, stop * self.h) for task in self.periodic_tasks]
            ends = np.unique(np.concatenate([np.r_[self.target, ticks] * self.h, *own]))
            a, b = ends[:-1], ends[1:]
            self.plant.prepare(np.concatenate([ends] + [a + f * (b - a) for f in (0.25, 0.5, 0.75)]))
        t = np.arange(start, stop, sched.servo_ticks) * self.h
        sps = [self.members[i].scenario.base.setpoints(self.members[i].scenario.disturbance, t) for i in self.live]
        self.base_sp = None if sps[0] is None else np.stack(sps)

    def advance(self, ticks: int) -> None:
        """Integrate the live members' stacks ``ticks`` base ticks, torques held; with event steps,
        when a task next reads the state (the law reads only the sensor's and encoders' samples,
        unless it reads the state at its ticks: ``reads_state_at_tick``).

        Parameters
        ----------
        ticks : int
        """
        self.target += ticks
        if not self.per_event:
            self._sync()

    def _sync(self) -> None:
        """Integrate up to the walk's tick (the ticks advanced but not yet integrated)."""
        if self.target > self.tick:
            self._integrate(self.target - self.tick)

    def _integrate(self, ticks: int) -> None:
        """``ticks`` base ticks: that many steps of the tick, or one step (event steps; cut at
        the base's breakpoints inside)."""
        if not self.per_event:
            self._step(self.tick * self.h, self.h, ticks)
        else:
            self._span(self.tick * self.h if self.t_off is None else self.t_off, (self.tick + ticks) * self.h)
            self.t_off = None
        self.tick += ticks

    def _span(self, t0: float, t1: float) -> None:
        """One event step from ``t0`` to ``t1``, cut at the base's breakpoints inside."""
        bps = self.breakpoints  # sorted: a log's may be long
        inside = bps[np.searchsorted(bps, t0 + 1e-12, "right"):np.searchsorted(bps, t1 - 1e-12, "left")]
        for a, b in zip([t0, *inside], [*inside, t1]):
            self._step(a, b - a, 1)

    def periodic(self, name: str, t: float) -> None:
        """A part's own task due at ``t``: the state integrated to ``t`` first (event steps end
        there), then the task.

        Parameters
        ----------
        name : str
            A [`PeriodicTask`][inertial_dr.sim.schedule.PeriodicTask]'s name.
        t : float
            s.
        """
        if not self.per_event:  # t is a tick's: step on to it
            self._sync()
            ticks = round(t / self.h) - self.tick
            if ticks > 0:
                self._integrate(ticks)
        else:  # one step to t, past the ticks advanced that no task read (their steps' ends: ``block``)
            t_state = self.tick * self.h if self.t_off is None else self.t_off
            if t > t_state + 1e-12:
                self._span(t_state, t)
                self.t_off = t
        self._periodic[name](t)

    def _sample(self, t: float) -> None:
        """Each live member's sensor takes one of its own samples at ``t``: of the tool (a direct
        sensor), of the deck (an MRU)."""
        model, data, f, mount = self.model, self.data, self.f_tool, self.mount_pose
        for q, member in zip(self.Q, self._live):
            pin.forwardKinematics(model, data, q)
            T_mount = pin.updateFramePlacement(model, data, self.f_mount).homogeneous if mount else None
            member.sensor.sample(pin.updateFramePlacement(model, data, f).homogeneous, t, T_mount)

    def _step(self, t0: float, h: float, count: int) -> None:
        """``count`` steps of ``h`` from ``t0``; one interval in ``ERROR_CHECK_EVERY`` is checked
        by step doubling."""
        if self.error.due():
            Q, V = self.Q.copy(), self.V.copy()
            self.plant.advance(self.Q, self.V, self.TAU, t0, h, count)
            self.plant.advance(Q, V, self.TAU, t0, 0.5 * h, 2 * count)
            self.error.record(self.Q, Q)
        else:
            self.plant.advance(self.Q, self.V, self.TAU, t0, h, count)

    def sensor(self, n: int) -> None:
        """Forward kinematics per live member, the logged sample, and each member's sensor.

        Parameters
        ----------
        n : int
            Base tick.
        """
        self._sync()
        model, data, f, T_true = self.model, self.data, self.f_tool, self.T_true[: self.live.size]
        T_meas, mount = self.T_meas, self.mount_pose
        if self.any_stale:
            self.T_previous[:] = T_meas
        for j, (q, member) in enumerate(zip(self.Q, self._live)):
            pin.forwardKinematics(model, data, q)
            T_true[j] = pin.updateFramePlacement(model, data, f).homogeneous
            # the base-IMU sensor integrates the mount's motion
            T_mount = pin.updateFramePlacement(model, data, self.f_mount).homogeneous if mount else None
            T_meas[j] = member.sensor.read(T_true[j], T_mount, n * self.h)
        if self.sensor_k % self.log_every == 0:
            self._log(n * self.h, T_true)
        self.sensor_k += 1
        if self.any_from_encoders:  # FK of the last servo tick's readings
            for j in np.flatnonzero(self.from_encoders[self.live]):
                pin.forwardKinematics(model, data, self.Q_enc[j])
                T_meas[j] = pin.updateFramePlacement(model, data, f).homogeneous

    def _log(self, t: float, T_true: np.ndarray) -> None:
        log, k = self.log, self.log.k
        cols = slice(None) if self.live.size == len(self.members) else self.live
        log.t[k] = t
        log.q[k, cols] = self.Q
        log.v[k, cols] = self.V
        log.tau[k, cols] = self.TAU
        log.sp[k, cols] = self.SP
        log.T[k, cols] = T_true
        log.dth[k, cols] = self.dtheta
        if self.moving:
            for i in self.moving:
                m = self.members[i]
                log.T_ref[k, i] = m.reference.poses(t, m.T_desired)[0]
        log.k += 1
        if self.on_log is not None:
            self.on_log(t, self.Q[0].copy(), T_true[0].copy())
        if self.bar is not None and k % 250 == 0:
            self.bar.update(t - self.bar.n)

    def law(self, n: int) -> None:
        """The laws of the members that run at this tick, one batched call per law class; each
        member's setpoint ramps to θ + Δθ_d over one law period.

        Parameters
        ----------
        n : int
            Base tick.
        """
        if not self.with_law:
            return
        self._freeze_non_finite(n)
        if self.law_reads_state:
            self._sync()
        t, members, live = n * self.h, self.members, self.live
        if self.moving:  # every law follows its moving target
            for i in self.moving:
                m = members[i]
                m.law.set_target(m.reference.poses(t, m.T_desired)[0])
        rows = self._law_rows(t)
        if not isinstance(rows, slice) and not rows.size:
            return  # every member's last computation is still running
        each = range(live.size) if isinstance(rows, slice) else rows
        T_used = self.T_meas
        if self.any_stale:  # stale messages: this tick reads the sensor's previous sample
            stale = [j for j in each if self.stale[live[j]]
                     and members[live[j]].rng.random() < members[live[j]].effects.stale_probability]
            if stale:
                T_used = self.T_meas.copy()
                T_used[stale] = self.T_previous[stale]
        for cls, js in self._by_class(rows):
            self._run_laws(cls, js, T_used)
        for j in each:  # each setpoint ramps to θ + Δθ_d
            m, theta, dtheta = self._live[j], self.theta_enc[j], self.dtheta[j]
            m.ramp.set_target(t, theta + dtheta if m.space is None else m.space.integrate(theta, dtheta))

    def _run_laws(self, cls: type, js, T_used: np.ndarray) -> None:
        """Δθ_d of the live rows ``js`` (a slice or indices), whose laws are of class ``cls``, in
        one call with the inputs the class declares."""
        inputs = {}
        if "base_velocity" in cls.inputs:  # the base encoders' filtered rate, as the servo estimates it
            inputs["base_velocity"] = self.joint_servo.velocity[js][:, self.base_v]
        if "base_position" in cls.inputs:  # the base encoders read at this tick (the state brought up to it)
            Q = quantise(self.Q, self.resolution) if self.quantised else self.Q
            inputs["base_position"] = Q[js][:, self.bq]
        laws = self._laws if isinstance(js, slice) else [self._live[j].law for j in js]
        call = BoundLaw.delta_theta_batch if self.exact else cls.delta_theta_batch  # the former: law by law
        self.dtheta[js] = call(laws, self.theta_enc[js], T_used[js], **inputs)

    def _law_rows(self, t: float):
        """The live rows whose law runs at ``t`` (a slice for all): all but those whose last
        computation is still running (overrun)."""
        live = self.live
        if not self.any_overrun:
            return slice(None)
        run = np.ones(live.size, dtype=bool)
        for j in np.flatnonzero(self.overrun[live]):
            m = self.members[live[j]]
            if t < m.busy_until - 1e-12:
                run[j] = False
            else:
                m.busy_until = t + m.effects.latency_s
        return np.flatnonzero(run)

    def _by_class(self, rows: np.ndarray):
        """(law class, rows) for each law class among ``rows``."""
        if self._one_class:
            return [(self._law_class, rows)]
        groups: dict[type, list[int]] = {}
        for j in (range(self.live.size) if isinstance(rows, slice) else rows):
            groups.setdefault(type(self.members[self.live[j]].law), []).append(j)
        return [(cls, np.array(js)) for cls, js in groups.items()]

    def _freeze_non_finite(self, n: int) -> None:
        """A member whose readings became NaN/inf between the divergence checks has diverged:
        it must not reach its law (whose kernels refuse non-finite input)."""
        total = self.theta_enc.sum() + self.T_meas.sum() + (self.T_previous.sum() if self.any_stale else 0.0)
        if math.isfinite(total):
            return  # (a sum that overflows only sends it to the member-by-member check)
        bad = ~(np.isfinite(self.theta_enc).all(axis=1) & np.isfinite(self.T_meas).all(axis=(1, 2))
                & np.isfinite(self.T_previous).all(axis=(1, 2)))
        if bad.any():
            self.end_block(n, force=np.flatnonzero(bad))

    def servo(self, n: int, k: int) -> None:
        """Sample the encoders, set the arm and base setpoints, and compute the servo torques.

        Parameters
        ----------
        n : int
            Base tick.
        k : int
            Index of this servo tick within the block (into the base setpoints).
        """
        self._sync()
        if self.quantised:
            self.Q_enc = quantise(self.Q, self.resolution)
            q_read = self.Q_enc
        else:
            q_read = self.Q_enc = self.Q
        self.theta_enc = q_read[:, self.aq].copy()
        t, SP, aq = n * self.h, self.SP, self.aq
        if self.with_law:
            for j, member in enumerate(self._live):
                SP[j, aq] = member.ramp.value(t)
        else:
            SP[:, aq] = self.theta0[self.live]
        if self.base_sp is not None:  # other bases' setpoints stay at η0 (their servo gains are zero)
            SP[:, self.bq] = self.base_sp[:, k]
        self.joint_servo.torque(q_read, SP, self.TAU, self.V)

    def end_block(self, n: int, force: np.ndarray | None = None) -> None:
        """Freeze the live members past the joint limits' margin (or those in ``force``), recording
        each one's divergence; the error names the first logged sample past the margin, so
        "when" keeps the sensor's resolution.

        Parameters
        ----------
        n : int
            The last tick run.
        force : numpy.ndarray of int, optional
            Rows that have diverged whatever their state says.

        Raises
        ------
        AllDiverged
            No member is left.
        """
        self._sync()
        Q = self.Q
        ok = ((Q >= self.lo) & (Q <= self.hi)).all(axis=1)  # NaN fails both comparisons
        if force is not None:
            ok[force] = False
        if ok.all():
            return
        for j in np.flatnonzero(~ok):
            i = int(self.live[j])
            m = self.members[i]
            m.log.k = self.log.k
            self.errors[i] = diverged(self.robot, Q[j].copy(), n * self.h, m.log, self.lo, self.hi)
        self._keep(np.flatnonzero(ok))
        if not self.live.size:
            raise AllDiverged

    def _keep(self, rows: np.ndarray) -> None:
        """Freeze every member but the live ones at ``rows``: drop the others from the stacks."""
        self.live = self.live[rows]
        for name in ("Q", "V", "TAU", "SP", "theta_enc", "dtheta", "T_meas", "T_previous", "resolution", "Q_enc"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[rows]))
        if self.base_sp is not None:
            self.base_sp = self.base_sp[rows]
        self.joint_servo.keep(rows)
        self.error.keep(rows)
        self._live = [self.members[i] for i in self.live]
        self._laws = [m.law for m in self._live]
        if hasattr(self.plant, "keep"):
            self.plant.keep(rows)

    def results(self) -> list:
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
                m.log.meta["integration"] = self.error.summary(i, self.scenario.integrator)
                out.append(m.log.result())
        return out


def diverged(robot: Robot, q: np.ndarray, t: float, log: Log, lo: np.ndarray, hi: np.ndarray) -> SimulationDivergedError:
    """The error for a run whose state left [lo, hi] by time ``t``: it reports the first logged
    sample outside, and the partial result ends just before it.

    Parameters
    ----------
    robot : Robot
    q : numpy.ndarray, shape (nq,)
        The state found outside.
    t : float
        When, s.
    log : Log
        The run's log (cut at the first sample outside).
    lo, hi : numpy.ndarray, shape (nq,)
        The limits widened by the margin.

    Returns
    -------
    SimulationDivergedError
    """
    logged = log.q[: log.k]
    first = np.flatnonzero(~((logged >= lo) & (logged <= hi)).all(axis=1))
    if first.size:
        log.k = int(first[0])
        t, q = float(log.t[log.k]), logged[log.k].copy()
    names = coordinate_names(robot)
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

"""The report's joint servo for a whole robot (Eq. 4.1): one PID per joint on a filtered
backward-difference velocity; the arm's command is an acceleration scaled by diag M(θ) plus
gravity compensation g(θ), both evaluated with the base at its *nominal* configuration (the servo
does not know the true base either); the base's servo is the same law with M = I and g = 0.
Torques are clipped to the robot's effort limits.

``inertia="full"`` scales by the whole arm block of M(θ) instead (computed torque). The report's
diagonal scaling decouples the joints only where M is nearly diagonal: each mode of the loop sees
its gain multiplied by an eigenvalue of M⁻¹ diag M, and with equal gains on every joint the default
servo is unstable past ≈ 14 (a Panda at a tool-down pose reaches 17–57, see ``robots.nominal``).

The velocity estimate is the report's filtered backward difference, run inside
[`pid_step`][inertial_dr.control.servo.pid_step], unless a [`VelocityEstimator`][inertial_dr.control.velocity.VelocityEstimator]
is given: then the estimator's output is the velocity pid_step uses (its own filter bypassed:
memory 0, raw gain 1), and the rest of Eq. 4.1 is unchanged.

Errors and velocities are tangent vectors (``pin.difference``), so joints whose configuration is
not a plain angle (a continuous joint's cos/sin pair) are handled; on vector-space robots the
difference is a subtraction, done in place.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin

from inertial_dr.control.servo import PIDCoefficients, PIDGains, PIDServo, pid_step, servo_loop_radius
from inertial_dr.control.velocity import VelocityEstimator
from inertial_dr.core.arrays import as_slice
from inertial_dr.core.checks import check_choice, check_int
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import Robot


#: How the arm servo scales its command: by diag M (the report's Eq. 4.1) or by the full M.
SERVO_INERTIA = ("diagonal", "full")


def arm_inertia(robot: Robot, model: pin.Model, data: pin.Data, q_nominal: np.ndarray, kind: str) -> np.ndarray:
    """The matrix the arm servo multiplies its command u by: diag M_arm or M_arm (the arm block
    of the joint-space inertia, armature included).

    Parameters
    ----------
    robot : Robot
    model : pinocchio.Model
    data : pinocchio.Data
        Workspace for ``model``.
    q_nominal : numpy.ndarray, shape (nq,)
        Configuration at which M is evaluated.
    kind : {"diagonal", "full"}

    Returns
    -------
    numpy.ndarray, shape (n_arm, n_arm)
        kg·m² (kg for a prismatic joint).
    """
    M = pin.crba(model, data, q_nominal)
    av = robot.arm_v
    if kind == "diagonal":
        return np.diag(M.diagonal()[av])
    M = np.triu(M) + np.triu(M, 1).T
    return M[np.ix_(av, av)]


def default_arm_gains(n: int) -> PIDGains:
    """The arm servo's default (u is an acceleration: Eq. 4.1 multiplies it by M_ii):
    ω = 15 rad/s, ζ = 0.9, an integral zero at 3 rad/s, a 20 Hz velocity filter.

    Parameters
    ----------
    n : int
        Number of arm joints.

    Returns
    -------
    PIDGains
    """
    return PIDGains.from_bandwidth(omega=15.0, zeta=0.9, n=n, integral_ratio=0.2, velocity_filter_hz=20.0)


def check_servo_stable(gains: PIDGains, period_s: float, inertia, name: str) -> None:
    """Refuse servo gains whose sampled single-joint loop (``servo_loop_poles``) is unstable.

    Parameters
    ----------
    gains : PIDGains
    period_s : float
        Servo period, s.
    inertia : float or array_like, shape (n,)
        Each joint's inertia as the loop sees it (1 for the arm's M-scaled command).
    name : str
        What the gains are, for the message.

    Raises
    ------
    ConfigurationError
        A joint's loop has spectral radius ≥ 1.
    """
    radius = servo_loop_radius(gains, period_s, inertia)
    bad = np.flatnonzero(radius >= 1.0)
    if bad.size:
        raise ConfigurationError(
            f"{name} are outside their stable range: the sampled servo loop of joint(s) "
            f"{[int(i) + 1 for i in bad]} has spectral radius {np.round(radius[bad], 4).tolist()} >= 1 "
            f"at the {period_s * 1e3:g} ms servo period; lower kp/ki/kd")


class JointServo:
    """Eq. 4.1 for every joint of ``robot``, started at rest at ``q0`` (nq,).

    Parameters
    ----------
    robot : Robot
    model : pin.Model
        The model the servo evaluates M and g on (the plant's, e.g. without gravity).
    arm_gains, base_gains : PIDGains
        Gains for the arm joints (accelerations) and the base joints (torques).
    period_s : float
        Servo period, s.
    q0 : ndarray, shape (nq,)
        Initial configuration; its base part is the nominal base the model is evaluated at.
    base_integral0 : ndarray, shape (n_base,), optional
        Initial integrator state of the base servo (e.g. holding gravity from the start).
    torque_limits : bool
        Clip the torques to ``robot.effort_limits``.
    inertia : str
        ``"diagonal"`` (Eq. 4.1) or ``"full"`` (see the module note).
    velocity_estimator : VelocityEstimator, optional
        How joint velocities are estimated (None: the report's filtered backward difference,
        inside ``pid_step``). One estimator runs over every joint, arm and base.
    """

    def __init__(self, robot: Robot, model: pin.Model, arm_gains: PIDGains, base_gains: PIDGains | None,
                 period_s: float, q0: np.ndarray, base_integral0=None, torque_limits: bool = True,
                 inertia: str = "diagonal", velocity_estimator: VelocityEstimator | None = None):
        self.robot = robot
        self._model = model
        self._data = model.createData()
        self._vector = robot.is_vector_space
        av, bv = as_slice(robot.arm_v), as_slice(robot.base_v)
        self._av, self._aq = av, as_slice(robot.arm_q)
        groups = [(robot.arm_v, arm_gains)] + ([(robot.base_v, base_gains)] if robot.base_v.size else [])
        integral0 = np.zeros(model.nv)
        if base_integral0 is not None:
            integral0[bv] = base_integral0
        if self._vector:
            self.pid = PIDServo.stacked(groups, period_s, q0, integral0)
        else:
            self.pid = PIDServo.stacked(groups, period_s, np.zeros(model.nv), integral0)
            self._prev = np.array(q0, dtype=float)
        self._estimator = None
        self.velocity_estimator = velocity_estimator
        if velocity_estimator is not None:
            if not isinstance(velocity_estimator, VelocityEstimator):
                raise ConfigurationError(f"velocity_estimator must be a VelocityEstimator, got {velocity_estimator!r}")
            c = self.pid.coefficients
            filter_hz = -np.log(c.keep) / (2 * np.pi * c.T)  # each joint's filter corner, for the estimator
            self._estimator = velocity_estimator.start(period_s, filter_hz)
            self._needs_v = velocity_estimator.needs_true_velocity
            # pid_step's filter then passes the estimate through unchanged: v = 0·v + 1·estimate
            self.pid.coefficients = replace(c, keep=np.zeros_like(c.keep), gain_raw=np.ones_like(c.gain_raw))
            self._prev = np.array(q0, dtype=float)
        self.q_nominal = np.array(q0, dtype=float)  # arm part refreshed from the encoders each tick
        self._full = check_choice(inertia, SERVO_INERTIA, "servo inertia") == "full"
        self._scale = np.ones(model.nv)  # diag M on the arm, 1 on the base (M = I)
        self._gcomp = np.zeros(model.nv)  # g on the arm, 0 on the base
        effort = robot.effort_limits if torque_limits else None
        self._effort = effort
        self._neg_effort = None if effort is None else -effort

    def torque(self, q: np.ndarray, setpoint: np.ndarray, out: np.ndarray, v: np.ndarray | None = None) -> None:
        """One servo period: τ into ``out`` for the measured ``q`` and the ``setpoint``.

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
            Measured configuration.
        setpoint : numpy.ndarray, shape (nq,)
            Servo setpoint.
        out : numpy.ndarray, shape (nv,)
            Receives the torques/forces (N·m, N), clipped to the effort limits if set.
        v : numpy.ndarray, shape (nv,), optional
            True joint rates, read by a tachometer estimator only.

        Raises
        ------
        ConfigurationError
            A tachometer estimator and no ``v``.
        """
        if self._estimator is not None:
            u = self._update_with_estimator(q, setpoint, v)
        elif self._vector:
            u = self.pid.update(q, setpoint)
        else:
            m = self._model
            u = self.pid.update_tangent(pin.difference(m, self._prev, q), pin.difference(m, q, setpoint))
            self._prev[:] = q
        qn, av = self.q_nominal, self._av
        qn[self._aq] = q[self._aq]
        if self._full:
            np.copyto(out, u)
            out[av] = arm_inertia(self.robot, self._model, self._data, qn, "full") @ u[av]
        else:
            self._scale[av] = pin.crba(self._model, self._data, qn).diagonal()[av]
            np.multiply(self._scale, u, out=out)
        self._gcomp[av] = pin.computeGeneralizedGravity(self._model, self._data, qn)[av]
        out += self._gcomp
        if self._effort is not None:
            np.minimum(np.maximum(out, self._neg_effort, out=out), self._effort, out=out)

    def _update_with_estimator(self, q, setpoint, v):
        if self._needs_v and v is None:
            raise ConfigurationError(f"the {self.velocity_estimator.name} estimator needs the true joint "
                                     "velocities: pass v to JointServo.torque")
        m = self._model
        if self._vector:
            dq, e = q - self._prev, setpoint - q
        else:
            dq, e = pin.difference(m, self._prev, q), pin.difference(m, q, setpoint)
        self._prev[:] = q
        return self.pid.update_tangent(self._estimator.update(dq, v), e)



class BatchJointServo:
    """The [`JointServo`][inertial_dr.control.joint_servo.JointServo] of each of N runs of one vector-space robot, advanced together:
    the PID bracket on (N, nv) stacks in one [`pid_step`][inertial_dr.control.servo.pid_step], the
    gravity compensation of all members in one ``pin.rneaInParallel`` call, diag M (or M) per
    member. Each member keeps its own gains, nominal base, inertia scaling and torque limits;
    the values are those its own servo would give.

    Parameters
    ----------
    servos : list of JointServo
        Freshly built servos of one robot on one model (one servo period), e.g. the members'
        of a batch; their state is copied.
    threads : int
        Threads of the batched gravity evaluation.

    Raises
    ------
    ConfigurationError
        A robot whose configuration is not a plain vector, a member with a velocity estimator,
        or servos of different periods.
    """

    def __init__(self, servos: list[JointServo], threads: int = 1):
        first = servos[0]
        if not first._vector:
            raise ConfigurationError(f"BatchJointServo needs a vector-space robot; {first.robot.name} is not one")
        if any(s._estimator is not None for s in servos):
            raise ConfigurationError("BatchJointServo runs the report's velocity filter only; "
                                     "members with another velocity estimator run one by one")
        self.robot, self._model, self._data = first.robot, first._model, first._model.createData()
        self._av, self._aq = first._av, first._aq
        self.coefficients = PIDCoefficients.stacked([s.pid.coefficients for s in servos])
        self.prev = np.stack([s.pid._prev for s in servos])
        self.velocity = np.stack([s.pid.velocity for s in servos])
        self.integral = np.stack([s.pid.integral for s in servos])
        self.q_nominal = np.stack([s.q_nominal for s in servos])
        self.full = np.array([s._full for s in servos])
        self.effort = np.stack([np.full(self._model.nv, np.inf) if s._effort is None else s._effort for s in servos])
        self._pool = pin.ModelPool(self._model, check_int(threads, "threads", minimum=1))
        self._threads = threads
        self._zero = np.zeros((0, self._model.nv))

    def __len__(self) -> int:
        return self.prev.shape[0]

    def keep(self, rows: np.ndarray) -> None:
        """Keep only the members ``rows`` (indices into the current stack), in that order.

        Parameters
        ----------
        rows : numpy.ndarray of int
        """
        for name in ("prev", "velocity", "integral", "q_nominal", "full", "effort"):
            setattr(self, name, getattr(self, name)[rows])
        c = self.coefficients
        self.coefficients = PIDCoefficients(**{k: getattr(c, k)[rows] for k in
                                       ("kp", "ki", "kd", "keep", "gain_raw", "has_integral")}, T=c.T)

    def torque(self, Q: np.ndarray, setpoint: np.ndarray, out: np.ndarray) -> None:
        """One servo period of every member: τ into ``out``.

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq)
            Measured configurations.
        setpoint : numpy.ndarray, shape (N, nq)
            Servo setpoints.
        out : numpy.ndarray, shape (N, nv)
            Receives the torques/forces (N·m, N), clipped to each member's effort limits.
        """
        dq = Q - self.prev
        self.prev[:] = Q
        u = pid_step(self.coefficients, self.velocity, self.integral, dq, setpoint - Q)
        qn, av, m, d = self.q_nominal, self._av, self._model, self._data
        qn[:, self._aq] = Q[:, self._aq]
        np.copyto(out, u)
        for i in range(qn.shape[0]):
            if self.full[i]:
                out[i, av] = arm_inertia(self.robot, m, d, qn[i], "full") @ u[i, av]
            else:
                out[i, av] *= pin.crba(m, d, qn[i]).diagonal()[av]
        if self._zero.shape != out.shape:
            self._zero = np.zeros(out.shape)
        g = pin.rneaInParallel(self._threads, self._pool, qn.T, self._zero.T, self._zero.T)
        out[:, av] += np.reshape(g, (m.nv, -1)).T[:, av]  # (nv,) for a batch of one, (nv, N) otherwise
        np.minimum(np.maximum(out, -self.effort, out=out), self.effort, out=out)

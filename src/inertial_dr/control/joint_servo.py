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
    """Eq. 4.1 for every joint of ``robot``, for a batch of N members started at rest at ``Q0``.

    Each member keeps its own gains, nominal base, inertia scaling, torque limits and velocity
    estimator; the PID bracket runs on the (N, nv) stacks in one
    [`pid_step`][inertial_dr.control.servo.pid_step]. M is evaluated per member; g per member for a
    batch of one, or of members with their own models, and in one ``pin.rneaInParallel`` call
    for more (the same values to rounding).

    Parameters
    ----------
    robot : Robot
    model : pin.Model or sequence of pin.Model
        The model the servo evaluates M and g on (the plant's, e.g. without gravity), or each
        member's own (robots of one kinematics whose mass properties differ: a payload).
    arm_gains, base_gains : PIDGains or sequence of PIDGains
        Gains for the arm joints (accelerations) and the base joints (torques): one for all
        members or one each.
    period_s : float
        Servo period, s.
    Q0 : ndarray, shape (N, nq) or (nq,)
        Initial configurations; their base part is the nominal base the model is evaluated at.
    base_integral0 : ndarray, shape (N, n_base) or (n_base,), optional
        Initial integrator state of the base servo (e.g. holding gravity from the start).
    torque_limits : bool or sequence of bool
        Clip the torques to ``robot.effort_limits``.
    inertia : str or sequence of str
        ``"diagonal"`` (Eq. 4.1) or ``"full"`` (see the module note).
    velocity_estimator : VelocityEstimator or sequence of (VelocityEstimator or None), optional
        How joint velocities are estimated (None: the report's filtered backward difference,
        inside ``pid_step``). One estimator runs over every joint, arm and base.
    threads : int
        Threads of the batched gravity evaluation.

    Raises
    ------
    ConfigurationError
        An unknown inertia scaling, a velocity estimator that is not one, or ``threads`` < 1.
    """

    def __init__(self, robot: Robot, model: pin.Model, arm_gains, base_gains, period_s: float, Q0,
                 base_integral0=None, torque_limits=True, inertia="diagonal", velocity_estimator=None,
                 threads: int = 1):
        Q0 = np.atleast_2d(np.asarray(Q0, dtype=float))
        n = Q0.shape[0]
        each = lambda value: list(value) if isinstance(value, (list, tuple)) else [value] * n  # noqa: E731
        arm_gains, base_gains, limits = each(arm_gains), each(base_gains), each(torque_limits)
        inertia, estimators = each(inertia), each(velocity_estimator)
        self._models = None if isinstance(model, pin.Model) else list(model)  # each member's own
        if self._models is not None:
            model = self._models[0]
            self._datas = [m.createData() for m in self._models]
        self.robot, self._model, self._data = robot, model, model.createData()
        self._vector = robot.is_vector_space
        self._av, self._aq, bv = as_slice(robot.arm_v), as_slice(robot.arm_q), as_slice(robot.base_v)
        integral0 = np.zeros((n, model.nv))
        if base_integral0 is not None:
            integral0[:, bv] = base_integral0
        coefficients = []
        for i in range(n):
            groups = [(robot.arm_v, arm_gains[i])] + ([(robot.base_v, base_gains[i])] if robot.base_v.size else [])
            coefficients.append(PIDServo.stacked(groups, period_s, np.zeros(model.nv)).coefficients)
        self._estimators = []
        for i, est in enumerate(estimators):
            if est is None:
                self._estimators.append(None)
                continue
            if not isinstance(est, VelocityEstimator):
                raise ConfigurationError(f"velocity_estimator must be a VelocityEstimator, got {est!r}")
            c = coefficients[i]
            filter_hz = -np.log(c.keep) / (2 * np.pi * c.T)  # each joint's filter corner, for the estimator
            self._estimators.append((est, est.start(period_s, filter_hz)))
            # pid_step's filter then passes the estimate through unchanged: v = 0·v + 1·estimate
            coefficients[i] = replace(c, keep=np.zeros_like(c.keep), gain_raw=np.ones_like(c.gain_raw))
        self.coefficients = PIDCoefficients.stacked(coefficients)
        self.prev = Q0.copy()
        self.velocity = np.zeros((n, model.nv))  # filtered estimate v_f (the law's base rate reads it)
        self.integral = integral0
        self.q_nominal = Q0.copy()  # arm part refreshed from the encoders each tick
        self.full = [check_choice(k, SERVO_INERTIA, "servo inertia") == "full" for k in inertia]
        self.effort = np.stack([robot.effort_limits if on else np.full(model.nv, np.inf) for on in limits])
        self._neg_effort = -self.effort
        self._any_estimator = any(e is not None for e in self._estimators)
        self._threads = check_int(threads, "threads", minimum=1)
        self._pool = None
        self._zero = np.zeros((0, model.nv))

    def __len__(self) -> int:
        return self.prev.shape[0]

    def keep(self, rows: np.ndarray) -> None:
        """Keep only the members ``rows`` (indices into the current stack), in that order.

        Parameters
        ----------
        rows : numpy.ndarray of int
        """
        for name in ("prev", "velocity", "integral", "q_nominal", "effort", "_neg_effort"):
            setattr(self, name, getattr(self, name)[rows])
        self.full = [self.full[i] for i in rows]
        if self._models is not None:
            self._models, self._datas = [self._models[i] for i in rows], [self._datas[i] for i in rows]
        self._estimators = [self._estimators[i] for i in rows]
        self._any_estimator = any(e is not None for e in self._estimators)
        c = self.coefficients
        self.coefficients = PIDCoefficients(**{k: getattr(c, k)[rows] for k in
                                               ("kp", "ki", "kd", "keep", "gain_raw", "has_integral")}, T=c.T)

    def torque(self, Q: np.ndarray, setpoint: np.ndarray, out: np.ndarray, V: np.ndarray | None = None) -> None:
        """One servo period of every member: τ into ``out``.

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq)
            Measured configurations.
        setpoint : numpy.ndarray, shape (N, nq)
            Servo setpoints.
        out : numpy.ndarray, shape (N, nv)
            Receives the torques/forces (N·m, N), clipped to each member's effort limits.
        V : numpy.ndarray, shape (N, nv), optional
            True joint rates, read by a tachometer estimator only.

        Raises
        ------
        ConfigurationError
            A tachometer estimator and no ``V``.
        """
        m, d = self._model, self._data
        if self._vector:
            dq, e = Q - self.prev, setpoint - Q
        else:
            dq = np.array([pin.difference(m, a, b) for a, b in zip(self.prev, Q)])
            e = np.array([pin.difference(m, a, b) for a, b in zip(Q, setpoint)])
        self.prev[:] = Q
        for i, est in enumerate(self._estimators if self._any_estimator else ()):
            if est is not None:
                if est[0].needs_true_velocity and V is None:
                    raise ConfigurationError(f"the {est[0].name} estimator needs the true joint velocities: "
                                             "pass V to JointServo.torque")
                dq[i] = est[1].update(dq[i], None if V is None else V[i])
        u = pid_step(self.coefficients, self.velocity, self.integral, dq, e)
        qn, av = self.q_nominal, self._av
        qn[:, self._aq] = Q[:, self._aq]
        np.copyto(out, u)
        for i, full in enumerate(self.full):
            if self._models is not None:
                m, d = self._models[i], self._datas[i]
            if full:
                out[i, av] = arm_inertia(self.robot, m, d, qn[i], "full") @ u[i, av]
            else:
                out[i, av] *= pin.crba(m, d, qn[i]).diagonal()[av]
        out[..., av] += self._gravity(qn)[..., av]
        np.minimum(np.maximum(out, self._neg_effort, out=out), self.effort, out=out)

    def _gravity(self, qn: np.ndarray) -> np.ndarray:
        """g(q) of each member, (N, nv) (or (nv,) for one)."""
        m = self._model
        if self._models is not None:  # each member's own mass properties: one call each
            return np.array([pin.computeGeneralizedGravity(mi, di, q).copy()
                             for mi, di, q in zip(self._models, self._datas, qn)])
        if qn.shape[0] == 1:  # (nv,): it broadcasts over the batch of one
            return pin.computeGeneralizedGravity(m, self._data, qn[0])
        if self._zero.shape != qn.shape[:1] + (m.nv,):
            self._zero = np.zeros((qn.shape[0], m.nv))
        if self._pool is None:
            self._pool = pin.ModelPool(m, self._threads)
        g = pin.rneaInParallel(self._threads, self._pool, qn.T, self._zero.T, self._zero.T)
        return np.reshape(g, (m.nv, -1)).T

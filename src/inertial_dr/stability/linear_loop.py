"""The linearised sampled-data loop, built from the simulation's own parts.

Linearisation of the loop that [`inertial_dr.sim.simulate`][inertial_dr.sim.loop.simulate] runs: the plant (Pinocchio's
analytic ABA derivatives, sampled with zero-order hold by python-control), the joint servo's
PID recurrence ([`pid_step`][inertial_dr.control.servo.pid_step], the very function the simulation
calls, applied to deviation states), its model-based torque (diag M and g, differentiated), the
end-point sensor with its delay line (``SensorModel.delay_samples``), the law's linearisation
([`linearization`][inertial_dr.control.laws.base.BoundLaw.linearization]) and the setpoint ramp
([`blend`][inertial_dr.control.interpolation.LinearInterpolator.blend]), on the scenario's
[`Schedule`][inertial_dr.sim.schedule.Schedule] event pattern, about the equilibrium where the base
sits at η0 + δ and the tool at its desired pose.

Multi-rate handling: exact lifting. The loop is periodic with the schedule's hyperperiod
(1020 ticks = 0.306 s for the report's rates, 60 law periods). Each event (sensor sample, law
update, servo update, plant segment) is a linear map of one stacked state; their product over a
hyperperiod is the monodromy matrix Φ, and the loop is asymptotically stable iff ρ(Φ) < 1.
Nothing is approximated beyond the linearisation itself. Radii are reported per law period,
ρ(Φ)^(T_law/T_hyper), to compare with the kinematic map. The events act as row operations on Φ
(never as dense products), batched over k_c. Deviations of the configuration are tangent
vectors (``pin.difference``), so joints on a manifold are handled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import pinocchio as pin

from inertial_dr.control.interpolation import LinearInterpolator
from inertial_dr.control.joint_servo import arm_inertia, default_arm_gains
from inertial_dr.control.servo import PIDCoefficients, PIDGains, pid_step
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.kinematics.attitude import pose_residual
from inertial_dr.kinematics.jacobians import jacobian
from inertial_dr.robots import Robot
from inertial_dr.sim.loop import initial_configuration
from inertial_dr.sim.scenario import Scenario
from inertial_dr.sim.servo_setup import servo_inertia_of
from inertial_dr.sim.schedule import Schedule
from inertial_dr.stability.kinematic import _check_delta, spectral_radius


def linearize_plant(robot: Robot, q, tau=None) -> control.StateSpace:
    """The continuous plant about (q, v = 0, τ) as a python-control system.

    Parameters
    ----------
    robot : Robot
    q : array_like, shape (nq,)
    tau : array_like, shape (nv,), optional
        Default g(q): an equilibrium at rest.

    Returns
    -------
    control.StateSpace
        x = [dq; dv] (2 nv, tangent), u = dτ (nv), y = x; A = [[0, I], [∂q̈/∂q, ∂q̈/∂v]],
        B = [0; M⁻¹], from ``pin.computeABADerivatives``.
    """
    model = robot.model
    data = model.createData()
    q = robot.check_q(q)
    v = np.zeros(model.nv)
    tau = pin.computeGeneralizedGravity(model, data, q).copy() if tau is None else robot.check_v(tau, "tau")
    ddq_dq, ddq_dv, ddq_dtau = (np.array(x) for x in pin.computeABADerivatives(model, data, q, v, tau))
    n = model.nv
    A = np.block([[np.zeros((n, n)), np.eye(n)], [ddq_dq, ddq_dv]])
    B = np.vstack([np.zeros((n, n)), ddq_dtau])
    names_q = [f"q{i + 1}" for i in range(n)]
    return control.ss(A, B, np.eye(2 * n), np.zeros((2 * n, n)),
                      inputs=[f"tau{i + 1}" for i in range(n)],
                      outputs=names_q + [f"v{i + 1}" for i in range(n)], name="plant")


def equilibrium_arm_pose(robot: Robot, eta, theta_start, T_0_E_desired, *, tol: float = 1e-12) -> np.ndarray:
    """θ* with T_0_E(η, θ*) = T_0_E_desired: Newton on the arm Jacobian ⁰J_{m,E}, from ``theta_start``.

    Parameters
    ----------
    robot : Robot
    eta : array_like
        Base configuration.
    theta_start : array_like
        Starting arm configuration (arm configuration coordinates).
    T_0_E_desired : ndarray, shape (4, 4)
    tol : float
        Convergence threshold on the pose error (m and rad).

    Returns
    -------
    ndarray
        θ* (arm configuration coordinates).

    Raises
    ------
    ConfigurationError
        No arm pose holds the tool there (out of reach).
    """
    q = robot.configuration(base=eta, arm=theta_start)
    f_tool, mount, tool = robot.frame_id(robot.roles.tool), robot.roles.mount, robot.roles.tool
    data = robot.model.createData()
    for _ in range(100):
        pin.framesForwardKinematics(robot.model, data, q)
        T = data.oMf[f_tool].homogeneous
        err = pose_residual(T_0_E_desired, T)
        if np.linalg.norm(err) < tol:
            return q[robot.arm_q].copy()
        J = jacobian(robot, q, mount, tool, robot.roles.world)
        step = np.linalg.lstsq(J, err, rcond=None)[0]
        dv = np.zeros(robot.nv)
        dv[robot.arm_v] = step * min(1.0, 0.3 / max(np.abs(step).max(), 1e-300))  # damped far away
        q = pin.integrate(robot.model, q, dv)
    raise ConfigurationError(f"no arm pose holds the tool at its desired pose with the base at {np.round(eta, 6)}")


@dataclass(frozen=True, eq=False)
class LinearLoop:
    """The linearised sampled-data loop at one base offset δ (see the module note); made by
    [`linearize_loop`][inertial_dr.stability.linear_loop.linearize_loop].

    Stacked state (deviations from the equilibrium): Q, V plant (tangent, nv each); TAU torques
    held since the last servo tick; SP, SF, SI the joint servo's previous sample, filtered
    velocity and integral (nv each, arm and base stacked as in the simulation); ENC the arm
    encoder value of the last servo tick (what the law reads); SR0..SRm sensor readings in flight
    (SRm is the one the law uses); IS, IT start and target of the setpoint ramp.

    Parameters
    ----------
    robot : Robot
    delta : numpy.ndarray, shape (3,)
        The base offset [track m, pan rad, tilt rad].
    q_eq : numpy.ndarray, shape (nq,)
        Equilibrium: base at η0 + δ, arm at θ*.
    tau_eq : numpy.ndarray, shape (nv,)
        g(q_eq), N·m (N).
    plant : control.StateSpace
        The continuous plant, 2 nv states ([`linearize_plant`][inertial_dr.stability.linear_loop.linearize_plant]).
    J_pose : numpy.ndarray, shape (6, nv)
        d[p; φ] of the tool in the world per dq (the sensor).
    G1 : numpy.ndarray, shape (n_arm, 6)
        The law's linearisation for K_c = I (Δθ_d = k_c G1 e; the derivative of the inverse
        multiplies e* = 0 and drops out).
    arm_mass : numpy.ndarray, shape (n_arm, n_arm)
        diag M or M of the arm at (η0, θ*), the servo's scaling.
    arm_torque_gradient : numpy.ndarray, shape (n_arm, n_arm)
        ∂(S(η0, ·) u* + g(η0, ·))/∂θ at θ*, S the scaling.
    arm_gains, base_gains : PIDGains
    schedule : Schedule
    delay_samples : int
        Sensor delay, in sensor samples.
    saturated : bool
        The equilibrium torque exceeds the effort limits (saturation is not modelled).
    """

    robot: Robot
    delta: np.ndarray
    q_eq: np.ndarray  # (nq,) base at η0 + δ, arm at θ*
    tau_eq: np.ndarray  # (nv,) = g(q_eq)
    plant: control.StateSpace  # continuous, 2 nv states
    J_pose: np.ndarray  # (6, nv): d[p; φ] of the tool in the world per dq (the sensor)
    G1: np.ndarray  # (n_arm, 6)
    arm_mass: np.ndarray  # (n_arm, n_arm): diag M or M of the arm at (η0, θ*), the servo's scaling
    arm_torque_gradient: np.ndarray  # (n_arm, n_arm): ∂(S(η0, ·) u* + g(η0, ·))/∂θ at θ*, S the scaling
    arm_gains: PIDGains
    base_gains: PIDGains
    schedule: Schedule
    delay_samples: int = 0
    saturated: bool = False

    # ----------------------------------------------------------- state layout
    def _layout(self):
        nv, na, m = self.robot.nv, self.robot.n_arm, self.delay_samples
        sizes = [("Q", nv), ("V", nv), ("TAU", nv), ("SP", nv), ("SF", nv), ("SI", nv), ("ENC", na)] + \
            [(f"SR{j}", 6) for j in range(m + 1)] + [("IS", na), ("IT", na)]
        out, i = {}, 0
        for name, size in sizes:
            out[name] = slice(i, i + size)
            i += size
        return out, i, m

    @property
    def n_states(self) -> int:
        """Size of the stacked state."""
        return self._layout()[1]

    @property
    def hyperperiod_ticks(self) -> int:
        """The period of the linearised loop in base ticks (the schedule's hyperperiod)."""
        return self.schedule.hyperperiod_ticks

    def _servo_coefficients(self) -> PIDCoefficients:
        r = self.robot
        n = r.nv
        arrays = np.zeros((4, n))
        for idx, g in ((r.arm_v, self.arm_gains), (r.base_v, self.base_gains)):
            arrays[:, idx] = np.vstack([g.kp, g.ki, g.kd, np.full(g.n, float(g.velocity_filter_hz))])
        return PIDCoefficients.of(*arrays, self.schedule.servo_period_s).column()

    def _plant_segment(self, ticks: int, cache: dict):
        """ZOH transition over ``ticks`` base ticks with the torque held: python-control samples
        the plant once at the base tick; k ticks with the same held input are the k-th power
        of the augmented map [[A_d, B_d], [0, I]] (exact, and far cheaper than k expm calls)."""
        if ticks not in cache:
            if "base" not in cache:
                d = control.sample_system(self.plant, self.schedule.base_dt_s, method="zoh")
                nx, nu = d.A.shape[0], d.B.shape[1]
                cache["base"] = np.block([[np.asarray(d.A), np.asarray(d.B)], [np.zeros((nu, nx)), np.eye(nu)]])
            F = np.linalg.matrix_power(cache["base"], ticks)
            nx = self.plant.nstates
            cache[ticks] = (F[:nx, :nx], F[:nx, nx:])
        return cache[ticks]

    def _events(self):
        """The hyperperiod as (kind, argument) steps, from the schedule's event pattern: within a
        tick sensor → law → servo, then the plant runs to the next event tick."""
        events = self.schedule.events()
        out = []
        for i, e in enumerate(events):
            if e.sensor:
                out.append(("sensor", e.tick))
            if e.law:
                out.append(("law", e.tick))
            if e.servo:
                out.append(("servo", e.law_phase))
            nxt = events[i + 1].tick if i + 1 < len(events) else self.hyperperiod_ticks
            out.append(("plant", nxt - e.tick))
        return out

    # ------------------------------------------------------------ the events
    def _apply(self, Z: np.ndarray, kc: np.ndarray, events, cache: dict) -> np.ndarray:
        """Apply the linear events to the rows of Z (shape (n_kc, n_states, ncols)), in place."""
        L, _, m = self._layout()
        arm, base = self.robot.arm_v, self.robot.base_v
        c = cache.setdefault("servo", self._servo_coefficients())
        G = kc[:, None, None] * self.G1  # (n_kc, n_arm, 6)
        X = slice(L["Q"].start, L["V"].stop)
        for kind, arg in events:
            if kind == "plant":
                A, B = self._plant_segment(arg, cache)
                Z[:, X] = A @ Z[:, X] + B @ Z[:, L["TAU"]]
            elif kind == "sensor":
                for j in range(m, 0, -1):
                    Z[:, L[f"SR{j}"]] = Z[:, L[f"SR{j - 1}"]]
                Z[:, L["SR0"]] = self.J_pose @ Z[:, L["Q"]]
            elif kind == "law":
                # the ramp has completed (phase 1): the new ramp starts at the old target
                Z[:, L["IS"]] = Z[:, L["IT"]]
                Z[:, L["IT"]] = Z[:, L["ENC"]] - G @ Z[:, L[f"SR{m}"]]  # e = −J_pose dq
            else:  # servo, arg = the ramp's phase
                q = Z[:, L["Q"]].copy()
                enc = q[:, arm]
                Z[:, L["ENC"]] = enc
                dq = q - Z[:, L["SP"]]
                Z[:, L["SP"]] = q
                e = -q  # the base is held at its setpoint η0 + δ: zero deviation
                e[:, arm] += LinearInterpolator.blend(Z[:, L["IS"]], Z[:, L["IT"]] - Z[:, L["IS"]], arg)
                u = pid_step(c, Z[:, L["SF"]], Z[:, L["SI"]], dq, e)
                tau = Z[:, L["TAU"]]
                tau[:, arm] = self.arm_mass @ u[:, arm] + self.arm_torque_gradient @ enc
                tau[:, base] = u[:, base]
        return Z

    def monodromy(self, kc) -> np.ndarray:
        """Φ(k_c): the state transition over one hyperperiod.

        Parameters
        ----------
        kc : float or array_like, shape (n_kc,)
            Scalar gains.

        Returns
        -------
        numpy.ndarray, shape (n_kc, n_states, n_states)
        """
        kc = np.atleast_1d(np.asarray(kc, dtype=float))
        n = self.n_states
        Z = np.broadcast_to(np.eye(n), (kc.size, n, n)).copy()
        return self._apply(Z, kc, self._events(), {})

    def radius(self, kc) -> np.ndarray:
        """Spectral radius per law period, ρ(Φ)^(T_law / T_hyper), for each k_c.

        Parameters
        ----------
        kc : float or array_like, shape (n_kc,)

        Returns
        -------
        numpy.ndarray, shape (n_kc,)
        """
        r = spectral_radius(self.monodromy(kc))
        return r ** (self.schedule.law_ticks / self.hyperperiod_ticks)

    def simulate_linear(self, z0, kc: float, n_hyperperiods: int = 1):
        """Run the linear model from a deviation state, for comparison with the simulation.

        Parameters
        ----------
        z0 : array_like, shape (n_states,)
            Initial deviation ([`initial_deviation`][inertial_dr.stability.linear_loop.LinearLoop.initial_deviation]).
        kc : float
            Scalar gain.
        n_hyperperiods : int
            Length of the run.

        Returns
        -------
        ticks : numpy.ndarray of int, shape (n_samples,)
            Base tick of each sensor sample.
        poses : numpy.ndarray, shape (n_samples, 6)
            J_pose dq at each sample (before the sample is taken): tool deviation, m and rad.
        """
        L, n, _ = self._layout()
        Z = np.asarray(z0, dtype=float).reshape(1, n, 1).copy()
        kcs = np.array([float(kc)])
        cache: dict = {}
        ticks, poses = [], []
        base = 0
        for _ in range(n_hyperperiods):
            for event in self._events():
                if event[0] == "sensor":
                    ticks.append(base + event[1])
                    poses.append(self.J_pose @ Z[0, L["Q"], 0])
                self._apply(Z, kcs, [event], cache)
            base += self.hyperperiod_ticks
        return np.array(ticks), np.array(poses)

    def initial_deviation(self, scenario: Scenario) -> np.ndarray:
        """The deviation from this equilibrium of the simulation's initial state for ``scenario``
        (at rest at (η0, θ0), the servo's integrators as the simulation sets them).

        Parameters
        ----------
        scenario : Scenario
            The scenario the loop was linearised from.

        Returns
        -------
        numpy.ndarray, shape (n_states,)
        """
        robot = self.robot
        L, n, m = self._layout()
        z = np.zeros(n)
        q0 = initial_configuration(robot, scenario)
        dq = pin.difference(robot.model, self.q_eq, q0)
        arm, base = robot.arm_v, robot.base_v
        z[L["Q"]] = dq
        z[L["SP"]] = dq
        z[L["ENC"]] = dq[arm]
        z[L["IS"]] = dq[arm]
        z[L["IT"]] = dq[arm]
        for j in range(m + 1):  # until the first reading arrives the law sees the desired pose, i.e. q0's
            z[L[f"SR{j}"]] = self.J_pose @ dq
        g0 = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q0)[base]
        si = z[L["SI"]]
        si[base] = (g0 - self.tau_eq[base]) / self.base_gains.ki
        u_eq = np.linalg.solve(self.arm_mass, self.tau_eq[arm] - _nominal_gravity(robot, self.q_eq, scenario.base.eta0)[arm])
        si[arm] = -u_eq / self.arm_gains.ki
        return z


def _nominal_gravity(robot: Robot, q, eta0) -> np.ndarray:
    qn = np.array(q, dtype=float)
    qn[robot.base_q] = eta0
    return pin.computeGeneralizedGravity(robot.model, robot.model.createData(), qn).copy()


def _arm_torque_gradient(robot: Robot, q_nom: np.ndarray, u_eq: np.ndarray, inertia: str) -> np.ndarray:
    """∂/∂θ of τ_arm = S(η0, θ) u + g(η0, θ) at fixed u = u*, S = diag M or M (the servo's
    scaling): Pinocchio's gravity and RNEA derivatives, since ∂(M a)/∂q = ∂RNEA(q, 0, a)/∂q − ∂g/∂q."""
    model, data = robot.model, robot.model.createData()
    arm = robot.arm_v
    dg = np.array(pin.computeGeneralizedGravityDerivatives(model, data, q_nom))
    out = dg[np.ix_(arm, arm)].copy()
    zeros = np.zeros(model.nv)
    if inertia == "full":
        a = zeros.copy()
        a[arm] = u_eq
        dMu_dq = np.array(pin.computeRNEADerivatives(model, data, q_nom, zeros, a)[0]) - dg
        return out + dMu_dq[np.ix_(arm, arm)]
    for row, i in enumerate(arm):
        a = zeros.copy()
        a[i] = 1.0
        dtau_dq = np.array(pin.computeRNEADerivatives(model, data, q_nom, zeros, a)[0])
        dMii_dq = dtau_dq[i] - dg[i]
        out[row] += u_eq[row] * dMii_dq[arm]
    return out


def linearize_loop(robot: Robot, scenario: Scenario, delta, *, servo_gain: float = 1.0) -> LinearLoop:
    """Linearise ``scenario``'s closed loop about the equilibrium with the base held at η0 + δ.

    Parameters
    ----------
    robot : Robot
    scenario : Scenario
        Its law (K_c is not used: the loop is linear in k_c, see [`LinearLoop.radius`][inertial_dr.stability.linear_loop.LinearLoop.radius]),
        base η0, start pose, gains, schedule and sensor delay.
    delta : array_like, shape (3,)
        The base offset, [track m, pan rad, tilt rad].
    servo_gain : float
        Scales the arm servo's Kp, Ki, Kd together.

    Returns
    -------
    LinearLoop

    Raises
    ------
    ConfigurationError
        No law, or no arm pose holds the tool at its desired pose (out of reach).

    Notes
    -----
    Equilibrium: the arm at θ* with T_0_E(η0+δ, θ*) = T_0_E(η0, θ0) (the pose the law holds), at
    rest, τ* = g(q*); the servo integrators hold what the servo's model (at the nominal η0) gets
    wrong. Not modelled: torque saturation (``saturated`` flags an equilibrium beyond the effort
    limits), sensor noise, and the simulator's integrator (the plant is sampled exactly (ZOH)
    where the simulation integrates with semi-implicit Euler at 0.3 ms, an O(h) difference).
    """
    if scenario.law is None:
        raise ConfigurationError("a loop without a law has nothing to linearise: give the scenario a law")
    delta = _check_delta(delta)
    eta0 = scenario.base.eta0
    q0 = initial_configuration(robot, scenario)
    data = robot.model.createData()
    f_tool = robot.frame_id(robot.roles.tool)
    pin.framesForwardKinematics(robot.model, data, q0)
    T_des = data.oMf[f_tool].homogeneous.copy()

    # continue the IK along δ so the equilibrium is the branch reached from θ0
    steps = max(1, int(math.ceil(np.abs(delta).max() / math.radians(5.0))))
    theta = q0[robot.arm_q].copy()
    for k in range(1, steps + 1):
        theta = equilibrium_arm_pose(robot, eta0 + delta * k / steps, theta, T_des)
    q_eq = robot.configuration(base=eta0 + delta, arm=theta)
    tau_eq = pin.computeGeneralizedGravity(robot.model, data, q_eq).copy()

    arm = robot.arm_v
    arm_gains = (scenario.arm_gains or default_arm_gains(robot.n_arm)).scaled(servo_gain)
    base_gains = scenario.base.servo_gains(robot, q0)
    q_nom = q_eq.copy()
    q_nom[robot.base_q] = eta0  # the servo evaluates its model at the nominal base
    inertia = servo_inertia_of(robot, scenario)
    mass = arm_inertia(robot, robot.model, data, q_nom, inertia)
    u_eq = np.linalg.solve(mass, tau_eq[arm] - _nominal_gravity(robot, q_eq, eta0)[arm])
    saturated = bool(np.any(np.abs(tau_eq) > robot.effort_limits))

    G1 = scenario.law.bind(robot, q0, T_des).linearization(theta)
    pin.computeJointJacobians(robot.model, data, q_eq)
    pin.updateFramePlacements(robot.model, data)
    J_pose = np.array(pin.getFrameJacobian(robot.model, data, f_tool, pin.LOCAL_WORLD_ALIGNED))

    sched = scenario.schedule
    return LinearLoop(
        robot=robot, delta=delta, q_eq=q_eq, tau_eq=tau_eq, plant=linearize_plant(robot, q_eq, tau_eq),
        J_pose=J_pose, G1=G1, arm_mass=mass,
        arm_torque_gradient=_arm_torque_gradient(robot, q_nom, u_eq, inertia),
        arm_gains=arm_gains, base_gains=base_gains, schedule=sched,
        delay_samples=scenario.sensor.delay_samples(sched.base_dt_s, sched.sensor_ticks), saturated=saturated,
    )

"""The linearised sampled-data loop.

Linearisation of the loop that :func:`inertial_dr.sim.loop.simulate` runs: the 9-DOF plant
(Pinocchio's analytic ABA derivatives, sampled with zero-order hold by python-control),
the arm and platform PID servos with their velocity filters (every servo period), the
inertial end-point sensor (every sensor period, optionally delayed), and the J‡ law with
its linear setpoint interpolation (every J‡ period), about the equilibrium where the
platform sits at η0 + δ and the end-effector at its desired pose.

Multi-rate handling: exact lifting. All periods are multiples of the base tick (0.3 ms:
15, 12, 17 ticks), so the linearised loop is periodic with the hyperperiod
lcm(15, 12, 17) = 1020 ticks = 0.306 s (60 J‡ periods). Each event (sensor sample, J‡
update, servo update, plant segment) is a linear map of one stacked state; their product
over a hyperperiod is the monodromy matrix Φ, and the loop is asymptotically stable iff
ρ(Φ) < 1. Nothing is approximated beyond the linearisation itself. Radii are reported per
J‡ period, ρ(Φ)^(T_J/T_hyper), to compare with the kinematic map. The events are written
as row operations applied to Φ (never as dense 78×78 products), batched over k_c.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import pinocchio as pin

from inertial_dr.control.kinematic_law import JddagLaw
from inertial_dr.core.checks import check_vector
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.kinematics.jacobians import coordinate_frame_transform, jacobian
from inertial_dr.robots import Robot
from inertial_dr.sim.loop import default_arm_gains, default_platform_gains
from inertial_dr.stability.kinematic import _check_delta, platform_rotation, spectral_radius


def linearize_plant(robot: Robot, q, tau=None) -> control.StateSpace:
    """The continuous 9-DOF plant about (q, v = 0, τ) as a python-control system.

    x = [dq; dv] (18), u = dτ (9), y = x. A = [[0, I], [∂q̈/∂q, ∂q̈/∂v]], B = [0; M⁻¹], from
    ``pin.computeABADerivatives``. τ defaults to g(q), i.e. an equilibrium at rest.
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


def _pose_error_world(T_des, T) -> np.ndarray:
    return np.concatenate([T_des[:3, 3] - T[:3, 3], pin.log3(T_des[:3, :3] @ T[:3, :3].T)])


def equilibrium_arm_pose(robot: Robot, eta, theta_start, T_0_E_desired, *, tol: float = 1e-12) -> np.ndarray:
    """θ* with T_0_E(η, θ*) = T_0_E_desired: Newton on the arm Jacobian ⁰J_{3,E}, continued
    from ``theta_start`` in steps of the platform offset (the branch the J‡ loop follows)."""
    eta = check_vector(eta, 3, "eta")
    theta = check_vector(theta_start, 6, "theta_start").copy()
    fE = robot.frame_id("E")
    data = robot.model.createData()
    for _ in range(100):
        q = np.concatenate([eta, theta])
        pin.framesForwardKinematics(robot.model, data, q)
        err = _pose_error_world(T_0_E_desired, data.oMf[fE].homogeneous)
        if np.linalg.norm(err) < tol:
            return theta
        J = jacobian(robot, q, "3", "E", "0")
        step = np.linalg.lstsq(J, err, rcond=None)[0]
        theta += step * min(1.0, 0.3 / max(np.abs(step).max(), 1e-300))  # damped far away
    raise ConfigurationError(f"no arm pose holds the end-effector at its desired pose with the platform at {eta}")


@dataclass(frozen=True, eq=False)
class LinearLoop:
    """The linearised sampled-data loop at one platform offset δ (see the section note).

    ``G1`` is the J‡ law's gain for K_c = I, ³J‡_{3,E}(θ*) ³₀R(η0): Δθ_d = k_c G1 e (the
    derivative of J‡(θ) multiplies e* = 0 and drops out).

    Stacked state (deviations from the equilibrium): Q, V plant; TAU torques held since the
    last servo tick; AP, AF, AI arm servo (previous sample, filtered velocity, integral);
    PP, PF, PI the same for the platform; ENC the arm encoder value of the last servo tick
    (what the J‡ law reads); SR0..SRm sensor readings in flight (SRm is the one the law
    uses, m = ⌈delay / sensor period⌉); IS, IT start and target of the setpoint ramp.
    """

    robot: Robot
    delta: np.ndarray
    q_eq: np.ndarray  # (9,) platform at η0 + δ, arm at θ*
    tau_eq: np.ndarray  # (9,) = g(q_eq)
    plant: control.StateSpace  # continuous, 18 states
    J_pose: np.ndarray  # (6, 9): d[p; φ] of E in frame 0 per dq (the sensor)
    G1: np.ndarray  # (6, 6)
    arm_mass_diag: np.ndarray  # diag M(η0, θ*) of the arm joints (the servo's scaling)
    arm_torque_gradient: np.ndarray  # (6, 6): ∂(diag M u* + g(η0, ·))/∂θ at θ*
    arm_gains: object  # PIDGains
    platform_gains: object  # PIDGains
    rates: object  # simulate.Rates
    sensor_delay_ticks: int = 0
    saturated: bool = False

    # ----------------------------------------------------------- state layout
    def _layout(self):
        m = -(-self.sensor_delay_ticks // self.rates.sensor_ticks)  # ceil: readings in flight
        sizes = [("Q", 9), ("V", 9), ("TAU", 9), ("AP", 6), ("AF", 6), ("AI", 6), ("PP", 3), ("PF", 3),
                 ("PI", 3), ("ENC", 6)] + [(f"SR{j}", 6) for j in range(m + 1)] + [("IS", 6), ("IT", 6)]
        out, i = {}, 0
        for name, size in sizes:
            out[name] = slice(i, i + size)
            i += size
        return out, i, m

    @property
    def n_states(self) -> int:
        return self._layout()[1]

    @property
    def hyperperiod_ticks(self) -> int:
        """The period of the linearised loop in base ticks (the rates' hyperperiod)."""
        return self.rates.hyperperiod_ticks

    def _plant_segment(self, ticks: int, cache: dict):
        """ZOH transition over ``ticks`` base ticks with the torque held: python-control samples
        the plant once at the base tick; k ticks with the same held input are the k-th power
        of the augmented map [[A_d, B_d], [0, I]] (exact, and far cheaper than k expm calls)."""
        if ticks not in cache:
            if "base" not in cache:
                d = control.sample_system(self.plant, self.rates.base_dt_s, method="zoh")
                nx, nu = d.A.shape[0], d.B.shape[1]
                cache["base"] = np.block([[np.asarray(d.A), np.asarray(d.B)], [np.zeros((nu, nx)), np.eye(nu)]])
            F = np.linalg.matrix_power(cache["base"], ticks)
            nx = self.plant.nstates
            cache[ticks] = (F[:nx, :nx], F[:nx, nx:])
        return cache[ticks]

    def _events(self):
        """The hyperperiod as a list of (kind, argument): simulate.simulate's order within a
        tick is sensor → J‡ → servo, then the plant runs to the next event tick."""
        r = self.rates
        H = self.hyperperiod_ticks
        ticks = sorted({n for p in (r.sensor_ticks, r.jddag_ticks, r.servo_ticks) for n in range(0, H, p)})
        events = []
        for i, n in enumerate(ticks):
            if n % r.sensor_ticks == 0:
                events.append(("sensor", n))
            if n % r.jddag_ticks == 0:
                events.append(("jddag", n))
            if n % r.servo_ticks == 0:
                s = (n - r.jddag_ticks * (n // r.jddag_ticks)) / r.jddag_ticks
                events.append(("servo", s))
            nxt = ticks[i + 1] if i + 1 < len(ticks) else H
            events.append(("plant", nxt - n))
        return events

    # ------------------------------------------------------------ the events
    def _apply(self, Z: np.ndarray, kc: np.ndarray, events, cache: dict) -> np.ndarray:
        """Apply the linear events to the rows of Z (shape (n_kc, n_states, ncols)), in place."""
        L, _, m = self._layout()
        T = self.rates.servo_period_s
        arm, plat = self.robot.arm_v, self.robot.base_v
        ga, gp = self.arm_gains, self.platform_gains
        aa = 1.0 - math.exp(-2 * math.pi * ga.velocity_filter_hz * T)
        ap = 1.0 - math.exp(-2 * math.pi * gp.velocity_filter_hz * T)
        G = kc[:, None, None] * self.G1  # (n_kc, 6, 6)
        Qi = np.arange(L["Q"].start, L["Q"].stop)
        X = slice(L["Q"].start, L["V"].stop)
        for kind, arg in events:
            if kind == "plant":
                A, B = self._plant_segment(arg, cache)
                Z[:, X] = A @ Z[:, X] + B @ Z[:, L["TAU"]]
            elif kind == "sensor":
                for j in range(m, 0, -1):
                    Z[:, L[f"SR{j}"]] = Z[:, L[f"SR{j - 1}"]]
                Z[:, L["SR0"]] = self.J_pose @ Z[:, L["Q"]]
            elif kind == "jddag":
                # ramp complete (s = 1): the new ramp starts at the old target
                Z[:, L["IS"]] = Z[:, L["IT"]]
                Z[:, L["IT"]] = Z[:, L["ENC"]] - G @ Z[:, L[f"SR{m}"]]  # e = −J_pose dq
            else:  # servo, arg = interpolation phase s
                enc = Z[:, Qi[arm]].copy()
                Z[:, L["ENC"]] = enc
                vraw = (enc - Z[:, L["AP"]]) / T
                Z[:, L["AP"]] = enc
                Z[:, L["AF"]] += aa * (vraw - Z[:, L["AF"]])
                e = Z[:, L["IS"]] + arg * (Z[:, L["IT"]] - Z[:, L["IS"]]) - enc
                Z[:, L["AI"]] += T * e
                Z[:, L["AI"]] *= ga.ki[:, None] > 0  # without integral action the state does not exist
                u = ga.kp[:, None] * e + ga.ki[:, None] * Z[:, L["AI"]] - ga.kd[:, None] * Z[:, L["AF"]]
                tau_arm = self.arm_mass_diag[:, None] * u + self.arm_torque_gradient @ enc
                qp = Z[:, Qi[plat]].copy()
                vraw = (qp - Z[:, L["PP"]]) / T
                Z[:, L["PP"]] = qp
                Z[:, L["PF"]] += ap * (vraw - Z[:, L["PF"]])
                Z[:, L["PI"]] += T * (-qp)
                Z[:, L["PI"]] *= gp.ki[:, None] > 0
                tau_p = -gp.kp[:, None] * qp + gp.ki[:, None] * Z[:, L["PI"]] - gp.kd[:, None] * Z[:, L["PF"]]
                tau = Z[:, L["TAU"]]
                tau[:, arm] = tau_arm
                tau[:, plat] = tau_p
        return Z

    def monodromy(self, kc) -> np.ndarray:
        """Φ(k_c): the state transition over one hyperperiod, shape (n_kc, n, n)."""
        kc = np.atleast_1d(np.asarray(kc, dtype=float))
        n = self.n_states
        Z = np.broadcast_to(np.eye(n), (kc.size, n, n)).copy()
        return self._apply(Z, kc, self._events(), {})

    def radius(self, kc) -> np.ndarray:
        """Spectral radius per J‡ period, ρ(Φ)^(T_J / T_hyper), for each k_c."""
        r = spectral_radius(self.monodromy(kc))
        return r ** (self.rates.jddag_ticks / self.hyperperiod_ticks)

    def simulate_linear(self, z0, kc: float, n_hyperperiods: int = 1):
        """Run the linear model from deviation state z0; returns (ticks, J_pose dq) at each
        sensor sample (before the sample is taken), for comparison with simulate.simulate."""
        L, n, _ = self._layout()
        Z = np.asarray(z0, dtype=float).reshape(1, n, 1).copy()
        kcs = np.array([float(kc)])
        cache: dict = {}
        ticks, poses = [], []
        base = 0
        for _ in range(n_hyperperiods):
            n_tick = 0
            for event in self._events():
                if event[0] == "sensor":
                    ticks.append(base + event[1])
                    poses.append(self.J_pose @ Z[0, L["Q"], 0])
                self._apply(Z, kcs, [event], cache)
                if event[0] == "plant":
                    n_tick += event[1]
            base += n_tick
        return np.array(ticks), np.array(poses)

    def initial_deviation(self, scenario, robot: Robot | None = None) -> np.ndarray:
        """The deviation from this equilibrium of simulate.simulate's initial state for
        ``scenario`` (at rest at (η0, θ0), servo integrators as simulate sets them)."""
        robot = robot or self.robot
        L, n, m = self._layout()
        z = np.zeros(n)
        q0 = np.concatenate([scenario.eta0, scenario.theta0])
        dq = q0 - self.q_eq
        arm, plat = robot.arm_v, robot.base_v
        z[L["Q"]] = dq
        z[L["AP"]] = dq[arm]
        z[L["ENC"]] = dq[arm]
        z[L["IS"]] = dq[arm]
        z[L["IT"]] = dq[arm]
        z[L["PP"]] = dq[plat]
        for j in range(m + 1):  # until the first reading arrives the law sees the desired pose, i.e. q0's
            z[L[f"SR{j}"]] = self.J_pose @ dq
        data = robot.model.createData()
        g0 = pin.computeGeneralizedGravity(robot.model, data, q0)[plat]
        gp = self.platform_gains
        z[L["PI"]] = (g0 - self.tau_eq[plat]) / gp.ki
        u_eq = (self.tau_eq[arm] - _nominal_gravity(robot, self.q_eq, scenario.eta0)[arm]) / self.arm_mass_diag
        z[L["AI"]] = -u_eq / self.arm_gains.ki
        return z


def _nominal_gravity(robot: Robot, q, eta0) -> np.ndarray:
    qn = np.array(q, dtype=float)
    qn[robot.base_v] = eta0
    return pin.computeGeneralizedGravity(robot.model, robot.model.createData(), qn).copy()


def _arm_torque_gradient(robot: Robot, q_nom: np.ndarray, u_eq: np.ndarray) -> np.ndarray:
    """∂/∂θ of τ_arm = diag(M(η0, θ)) u + g(η0, θ) at fixed u = u*: Pinocchio's gravity
    derivatives, and ∂M_ii/∂q from RNEA derivatives with a = e_i, v = 0:
    ∂(M e_i + g)/∂q − ∂g/∂q."""
    model, data = robot.model, robot.model.createData()
    arm = robot.arm_v
    dg = np.array(pin.computeGeneralizedGravityDerivatives(model, data, q_nom))
    out = dg[np.ix_(arm, arm)].copy()
    zeros = np.zeros(model.nv)
    for row, i in enumerate(arm):
        a = zeros.copy()
        a[i] = 1.0
        dtau_dq = np.array(pin.computeRNEADerivatives(model, data, q_nom, zeros, a)[0])
        dMii_dq = dtau_dq[i] - dg[i]
        out[row] += u_eq[row] * dMii_dq[arm]
    return out


def linearize_loop(robot: Robot, scenario, delta, *, servo_gain: float = 1.0) -> LinearLoop:
    """Linearise ``scenario``'s closed loop (simulate.Scenario: η0, θ0, σ_min, gains, rates,
    sensor delay; its K_c is not used, the loop is linear in k_c) about the equilibrium with
    the platform held at η0 + δ. ``servo_gain`` scales the arm's Kp, Ki, Kd together.

    Equilibrium: the arm at θ* with T_0_E(η0+δ, θ*) = T_0_E(η0, θ0) (the pose the J‡ law
    holds), at rest, τ* = g(q*); the servo integrators hold what the servo's model (evaluated
    at the nominal η0) gets wrong. Raises ConfigurationError if no such arm pose exists.

    Not modelled: torque saturation (``saturated`` flags an equilibrium beyond the effort
    limits), sensor noise, and the simulator's integrator: the plant is sampled exactly (ZOH)
    where simulate() integrates with semi-implicit Euler at 0.3 ms, an O(h) difference.
    """

    delta = _check_delta(delta)
    eta0, theta0 = scenario.eta0, scenario.theta0
    q0 = np.concatenate([eta0, theta0])
    data = robot.model.createData()
    fE = robot.frame_id("E")
    pin.framesForwardKinematics(robot.model, data, q0)
    T_des = data.oMf[fE].homogeneous.copy()

    # continue the IK along δ so the equilibrium is the branch reached from θ0
    steps = max(1, int(math.ceil(np.abs(delta).max() / math.radians(5.0))))
    theta = theta0.copy()
    for k in range(1, steps + 1):
        theta = equilibrium_arm_pose(robot, eta0 + delta * k / steps, theta, T_des)
    q_eq = np.concatenate([eta0 + delta, theta])
    tau_eq = pin.computeGeneralizedGravity(robot.model, data, q_eq).copy()

    arm, plat = robot.arm_v, robot.base_v
    arm_gains = (scenario.arm_gains or default_arm_gains()).scaled(servo_gain)
    plat_gains = scenario.platform_gains or default_platform_gains(robot, q0)
    q_nom = q_eq.copy()
    q_nom[plat] = eta0  # the servo evaluates its model at the nominal platform
    M_nom = pin.crba(robot.model, data, q_nom)
    mass_diag = np.diag(M_nom)[arm].copy()
    u_eq = (tau_eq[arm] - _nominal_gravity(robot, q_eq, eta0)[arm]) / mass_diag
    saturated = bool(np.any(np.abs(tau_eq) > robot.effort_limits))

    law = JddagLaw(robot, eta0, 1.0, scenario.sigma_min, T_des)
    G1 = law.jddag_3_E_in_3(theta) @ coordinate_frame_transform(platform_rotation(robot, eta0).T)
    pin.computeJointJacobians(robot.model, data, q_eq)
    pin.updateFramePlacements(robot.model, data)
    J_pose = np.array(pin.getFrameJacobian(robot.model, data, fE, pin.LOCAL_WORLD_ALIGNED))

    rates = scenario.rates
    return LinearLoop(
        robot=robot, delta=delta, q_eq=q_eq, tau_eq=tau_eq, plant=linearize_plant(robot, q_eq, tau_eq),
        J_pose=J_pose, G1=G1, arm_mass_diag=mass_diag,
        arm_torque_gradient=_arm_torque_gradient(robot, q_nom, u_eq),
        arm_gains=arm_gains, platform_gains=plat_gains, rates=rates,
        sensor_delay_ticks=int(round(scenario.sensor.delay_s / rates.base_dt_s)), saturated=saturated,
    )

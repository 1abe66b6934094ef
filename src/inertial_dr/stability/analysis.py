"""Stability of the J‡ closed loop.

Kinematic loop (Sections 3.2–3.4, perfect servo, Eq. 3.7):

    ⁰u_k = (I − M_{k,k−1}) ⁰u_{k−1} + M_{k,k−1} ⁰u_d + Δv_k                    (3.10)
    M_{k,k−1} = ⁰₃R(η0+δ_k) ³J_{3,E}(θ_k) ³J‡_{3,E}(θ_{k−1}) ³₀R(η0) K_c          (3.9)

is stable when every eigenvalue λ of M lies in the disc |λ − 1| ≤ 1 (3.11–3.12). With
α the largest eigenvalue rotation (3.13), the disc's radius along the ray at angle α is
ρ(α) = 2/√(tan²α + 1) = 2 cos α (3.19), so σ̄(K_c) ≤ ρ(α) is sufficient (3.36).

Erratum/precision: Eq. 3.19 is only meaningful for |α| < 90°. Its literal value
2/√(tan²α + 1) = 2|cos α| stays positive beyond 90°, but an eigenvalue with Re λ < 0 lies
outside the disc for every gain k_c > 0, so :func:`rho` returns 0 there.

The full sampled-data loop (plant + PID servo + J‡ law at their own rates) is analysed in
the second half of this module.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np
import pinocchio as pin
from scipy.optimize import bisect

from inertial_dr.control.kinematic_law import JddagLaw, check_gain_matrix  # K_c: scalar or 6×6
from inertial_dr.control.servo import PIDGains
from inertial_dr.bases.disturbances import Sampled
from inertial_dr.core.errors import ConfigurationError, ShapeError, SimulationDivergedError, UnstableGainWarning
from inertial_dr.core.files import atomic_write_text
from inertial_dr.studies.cirsse130.inverse_maps import inverse_jacobian_3_E
from inertial_dr.kinematics.jacobians import coordinate_frame_transform, jacobian
from inertial_dr.kinematics.poses import frame_pose
from inertial_dr.robots import Robot, load_robot
from inertial_dr.core.checks import check_vector
from inertial_dr.sim.loop import Rates, Scenario, default_arm_gains, default_platform_gains, simulate

#: Period of the J‡ controller (Section 4.3.4), s: the simulator's schedule.
T_JDDAG_S = Rates().jddag_period_s

#: Platform rotational axes: name → index into η = (q1, q2, q3). Pan is joint 2 (about the
#: vertical Z0), tilt joint 3.
ROTATION_AXES: dict[str, int] = {"pan": 1, "tilt": 2}

#: A loop is called stable when its spectral radius is below this: radius 1 to rounding
#: (a J‡ singular direction, or k_c = 0) is marginal, not asymptotically stable.
_STABLE_BELOW = 1.0 - 1e-9

#: |eigenvalues| below this are "at zero" (J singular) and have no meaningful argument.
_ZERO_EIGENVALUE = 1e-9


# ------------------------------------------------------------------------ inputs


def _check_delta(delta, name: str = "delta") -> np.ndarray:
    if np.ndim(delta) == 0:
        raise ShapeError(f"{name} must be a 3-vector of platform offsets [track m, pan rad, tilt rad]")
    return check_vector(delta, 3, name)


def _full_q(eta, theta) -> np.ndarray:
    return np.concatenate([check_vector(eta, 3, "eta0"), check_vector(theta, 6, "theta")])


def _axis_index(axis) -> int:
    if axis in ROTATION_AXES:
        return ROTATION_AXES[axis]
    raise ConfigurationError(f"unknown platform rotational axis {axis!r}; expected one of {tuple(ROTATION_AXES)}")


# --------------------------------------------------------------- M_k and spectra


def platform_rotation(robot: Robot, eta) -> np.ndarray:
    """⁰₃R(η): orientation of frame 3 for platform joints η (independent of the arm)."""
    q = np.concatenate([check_vector(eta, 3, "eta"), np.zeros(6)])
    return frame_pose(robot, q, "3")[:3, :3]


def disturbance_rotation(robot: Robot, eta0, delta) -> np.ndarray:
    """⁰₃R(η0+δ) ³₀R(η0), the 3×3 rotation whose spectrum gives α in Eq. 3.42."""
    eta0 = check_vector(eta0, 3, "eta0")
    return platform_rotation(robot, eta0 + _check_delta(delta)) @ platform_rotation(robot, eta0).T


def closed_loop_matrix(
    robot: Robot,
    theta,
    eta0,
    delta=(0.0, 0.0, 0.0),
    Kc=1.0,
    *,
    theta_prev=None,
    sigma_min: float = 0.1,
    method: str = "approx_pseudo_inverse",
) -> np.ndarray:
    """M_k (Eq. 3.33) or, with ``theta_prev``, M_{k,k−1} (Eq. 3.9); 6×6.

    ``method`` selects the inverse in the law (J‡ by default; "inverse"/"pseudo_inverse"
    for comparison). The Jacobian is the true ³J_{3,E}(θ_k); the law's inverse is taken at
    θ_{k−1} and rotated with the *nominal* platform η0, the true platform is η0 + δ.
    """
    Kc = check_gain_matrix(Kc)
    eta0 = check_vector(eta0, 3, "eta0")
    q = _full_q(eta0, theta)
    q_prev = q if theta_prev is None else _full_q(eta0, theta_prev)
    J_3_E_in_3 = jacobian(robot, q, "3", "E", "3")
    J_ddag = inverse_jacobian_3_E(robot, q_prev, k="3", method=method, sigma_min=sigma_min)
    R_dist = coordinate_frame_transform(platform_rotation(robot, eta0 + _check_delta(delta)))
    R_nom_T = coordinate_frame_transform(platform_rotation(robot, eta0).T)
    return R_dist @ J_3_E_in_3 @ J_ddag @ R_nom_T @ Kc


def closed_loop_system(M, dt: float = T_JDDAG_S) -> control.StateSpace:
    """Eq. 3.10 as a discrete-time python-control system: state ⁰u, input ⁰u_d.

    (The disturbance term Δv_k enters like a second input and does not change the poles.)
    """
    M = np.asarray(M, dtype=float)
    if M.shape != (6, 6) or not np.all(np.isfinite(M)):
        raise ShapeError(f"M must be a finite 6×6 matrix, got shape {M.shape}")
    return control.ss(np.eye(6) - M, M, np.eye(6), np.zeros((6, 6)), dt=dt)


def spectral_radius(A) -> np.ndarray:
    """max |eig| of a matrix or of each matrix in a batch (..., n, n)."""
    return np.abs(np.linalg.eigvals(np.asarray(A, dtype=float))).max(axis=-1)


def eigen_rotation(eigenvalues) -> float:
    """α = max |arg λ| over the non-zero eigenvalues (Eq. 3.13); 0 if all are zero."""
    lam = np.asarray(eigenvalues, dtype=complex).ravel()
    lam = lam[np.abs(lam) > _ZERO_EIGENVALUE]
    return float(np.abs(np.angle(lam)).max()) if lam.size else 0.0


def rho(alpha):
    """ρ(α) of Eq. 3.19: the distance from 0 to the disc boundary |λ − 1| = 1 along the ray
    at angle α; equals 2 cos α for |α| < 90° and 0 beyond (see the module note)."""
    a = np.abs(np.asarray(alpha, dtype=float))
    out = np.where(a < math.pi / 2, 2.0 * np.cos(np.minimum(a, math.pi / 2)), 0.0)
    return float(out) if out.ndim == 0 else out


def rho_eq_3_19(alpha):
    """Eq. 3.19 exactly as printed, 2/√(tan²α + 1); for the test that it equals 2 cos α."""
    return 2.0 / np.sqrt(np.tan(np.asarray(alpha, dtype=float)) ** 2 + 1.0)


def sufficient_condition(Kc, alpha: float) -> bool:
    """Eq. 3.36: σ̄(K_c) ≤ ρ(α)."""
    return bool(np.linalg.norm(check_gain_matrix(Kc), 2) <= rho(alpha) + 1e-12)


@dataclass(frozen=True)
class GainChoice:
    """The gain of Eq. 3.42–3.43 for a maximum platform deviation δ̄.

    alpha_rad: largest eigenvalue rotation of ⁰₃R(η0+δ) ³₀R(η0) over the corners δ of the
    box |δ_i| ≤ δ̄_i (the report evaluates δ = δ̄ only; the sign of each offset can matter);
    kc: 2 cos α, the largest stable scalar gain; eigenvalues: the spectrum at the worst corner.
    """

    alpha_rad: float
    kc: float
    eigenvalues: np.ndarray
    worst_delta: np.ndarray


def choose_gain(robot: Robot, eta0, delta_max) -> GainChoice:
    """k_c = 2 cos α with α from the spectrum of ⁰₃R(η0+δ̄) ³₀R(η0) (Eq. 3.42–3.43)."""
    eta0 = check_vector(eta0, 3, "eta0")
    delta_max = np.abs(_check_delta(delta_max, "delta_max"))
    best = None
    for signs in np.array(np.meshgrid([1, -1], [1, -1], [1, -1])).T.reshape(-1, 3):
        delta = signs * delta_max
        lam = np.linalg.eigvals(disturbance_rotation(robot, eta0, delta))
        a = eigen_rotation(lam)
        if best is None or a > best[0] + 1e-15:
            best = (a, lam, delta)
    alpha, lam, delta = best
    return GainChoice(alpha_rad=alpha, kc=float(rho(alpha)), eigenvalues=lam, worst_delta=delta)


def check_gain(Kc, robot: Robot, eta0, delta_max) -> bool:
    """True if K_c meets Eq. 3.36 for disturbances up to δ̄; otherwise warn
    (:class:`UnstableGainWarning`, with the bound) and return False."""
    Kc = check_gain_matrix(Kc)
    choice = choose_gain(robot, eta0, delta_max)
    sigma = float(np.linalg.norm(Kc, 2))
    if sigma <= choice.kc + 1e-12:
        return True
    warnings.warn(
        f"σ̄(Kc) = {sigma:.4g} exceeds the stability bound ρ(α) = 2 cos α = {choice.kc:.4g} "
        f"(Eq. 3.36) for the platform deviation δ̄ = {np.round(delta_max, 6).tolist()} "
        f"(α = {math.degrees(choice.alpha_rad):.3f}°); the kinematic loop may be unstable",
        UnstableGainWarning,
        stacklevel=2,
    )
    return False


# -------------------------------------------------------------- kinematic maps


@dataclass(frozen=True)
class StabilityMap:
    """One row per grid point (the CSV columns), flat arrays of equal length.

    ``spectral_radius`` is per J‡ period (for the dynamic loop: the per-period equivalent
    of the lifted monodromy matrix, see :func:`dynamic_map`); stable ⇔ radius < 1.
    """

    axis: np.ndarray
    kc: np.ndarray
    delta_deg: np.ndarray
    servo_gain: np.ndarray
    spectral_radius: np.ndarray
    stable: np.ndarray

    COLUMNS = ("axis", "kc", "delta_deg", "servo_gain", "spectral_radius", "stable")

    def __len__(self) -> int:
        return len(self.kc)

    def select(self, axis: str, servo_gain: float = 1.0):
        """(kc values, delta_deg values, radius[n_delta, n_kc]) for one axis and servo gain."""
        m = (self.axis == axis) & np.isclose(self.servo_gain, servo_gain)
        if not np.any(m):
            raise ConfigurationError(f"no grid points for axis {axis!r} and servo gain {servo_gain}")
        kc, dd = np.unique(self.kc[m]), np.unique(self.delta_deg[m])
        radius = np.full((dd.size, kc.size), np.nan)
        radius[np.searchsorted(dd, self.delta_deg[m]), np.searchsorted(kc, self.kc[m])] = self.spectral_radius[m]
        return kc, dd, radius

    def csv_text(self) -> str:
        lines = [",".join(self.COLUMNS)]
        for a, k, d, g, r, s in zip(self.axis, self.kc, self.delta_deg, self.servo_gain, self.spectral_radius, self.stable):
            lines.append(f"{a},{k:.6g},{d:.6g},{g:.6g},{r:.9g},{int(bool(s))}")
        return "\n".join(lines) + "\n"

    def save_csv(self, path):

        return atomic_write_text(path, self.csv_text())

    @staticmethod
    def concatenate(maps) -> "StabilityMap":
        maps = list(maps)
        return StabilityMap(*(np.concatenate([getattr(m, c) for m in maps]) for c in StabilityMap.COLUMNS))


def _rows(axis, kc, delta_rad, servo_gain, radius) -> StabilityMap:
    """Flatten a radius grid [n_delta, n_kc] into map rows."""
    D, K = np.meshgrid(np.degrees(delta_rad), kc, indexing="ij")
    r = np.asarray(radius, dtype=float).ravel()
    n = r.size
    return StabilityMap(
        axis=np.full(n, axis, dtype=object),
        kc=K.ravel(),
        delta_deg=D.ravel(),
        servo_gain=np.full(n, float(servo_gain)),
        spectral_radius=r,
        stable=r < _STABLE_BELOW,
    )


def unit_gain_matrices(robot: Robot, theta, eta0, axis: str, delta_rad, *, sigma_min: float = 0.1) -> np.ndarray:
    """M_k with K_c = I for a batch of offsets δ on one platform axis, (n_delta, 6, 6).

    J J‡ depends on θ only, so it is computed once; only ⁰₃R(η0+δ) changes with δ.
    """
    eta0 = check_vector(eta0, 3, "eta0")
    i = _axis_index(axis)
    base = closed_loop_matrix(robot, theta, eta0, Kc=1.0, sigma_min=sigma_min)  # R0 JJ‡ R0ᵀ
    R0 = platform_rotation(robot, eta0)
    out = np.empty((np.size(delta_rad), 6, 6))
    for n, d in enumerate(np.atleast_1d(delta_rad)):
        eta = eta0.copy()
        eta[i] += d
        out[n] = coordinate_frame_transform(platform_rotation(robot, eta) @ R0.T) @ base
    return out


def kinematic_radius(robot: Robot, theta, eta0, axis: str, kc, delta_rad, *, sigma_min: float = 0.1) -> np.ndarray:
    """Spectral radius of I − k_c M_k(δ) over the grid, shape (n_delta, n_kc).

    M_k is linear in k_c for K_c = k_c I, so eig(I − k_c M) = 1 − k_c eig(M): one batched
    eig over δ, then broadcasting over k_c.
    """
    lam = np.linalg.eigvals(unit_gain_matrices(robot, theta, eta0, axis, delta_rad, sigma_min=sigma_min))
    kc = np.atleast_1d(np.asarray(kc, dtype=float))
    return np.abs(1.0 - kc[None, :, None] * lam[:, None, :]).max(axis=-1)


def kinematic_map(
    robot: Robot, theta, eta0, kc, delta_rad, axes=tuple(ROTATION_AXES), *, sigma_min: float = 0.1
) -> StabilityMap:
    """The kinematic stability map over (k_c, δ) for each platform axis (servo_gain = 1,
    i.e. the perfect servo of Eq. 3.7)."""
    kc = np.atleast_1d(np.asarray(kc, dtype=float))
    delta_rad = np.atleast_1d(np.asarray(delta_rad, dtype=float))
    return StabilityMap.concatenate(
        _rows(a, kc, delta_rad, 1.0, kinematic_radius(robot, theta, eta0, a, kc, delta_rad, sigma_min=sigma_min))
        for a in axes
    )


def analytic_boundary_kc(delta_rad):
    """The boundary k_c = 2 cos δ (Eq. 3.42–3.43 for a rotation δ about one axis, whose
    eigenvalues are e^{±iδ}); 0 beyond 90°."""
    return rho(delta_rad)


def kinematic_boundary(
    robot: Robot, theta, eta0, axis: str, kc: float = 1.0, *, sigma_min: float = 0.1, xtol_rad: float = 1e-9
) -> float:
    """The smallest δ > 0 (rad) at which I − k_c M_k(δ) reaches spectral radius 1, by bisection
    on [0, 90°]. Raises ConfigurationError if the loop is unstable at δ = 0 or stable at 90°."""

    def f(d):
        return float(kinematic_radius(robot, theta, eta0, axis, [kc], [d], sigma_min=sigma_min)[0, 0]) - 1.0

    lo, hi = 0.0, math.pi / 2
    if f(lo) >= 0 or f(hi) < 0:
        raise ConfigurationError(f"k_c = {kc} has no stability boundary on 0 ≤ δ ≤ 90° for axis {axis!r}")
    return float(bisect(f, lo, hi, xtol=xtol_rad))


# ============================================================ the full dynamic loop
#
# Linearisation of the sampled-data loop that simulate.simulate runs: the 9-DOF plant
# (Pinocchio's analytic ABA derivatives, sampled with zero-order hold by python-control),
# the arm and platform PID servos with their velocity filters (every servo period), the
# inertial end-point sensor (every sensor period, optionally delayed), and the J‡ law with
# its linear setpoint interpolation (every J‡ period), about the equilibrium where the
# platform sits at η0 + δ and the end-effector at its desired pose.
#
# Multi-rate handling: exact lifting. All periods are multiples of the base tick (0.3 ms:
# 15, 12, 17 ticks), so the linearised loop is periodic with the hyperperiod
# lcm(15, 12, 17) = 1020 ticks = 0.306 s (60 J‡ periods). Each event (sensor sample, J‡
# update, servo update, plant segment) is a linear map of one stacked state; their product
# over a hyperperiod is the monodromy matrix Φ, and the loop is asymptotically stable iff
# ρ(Φ) < 1. Nothing is approximated beyond the linearisation itself. Radii are reported per
# J‡ period, ρ(Φ)^(T_J/T_hyper), to compare with the kinematic map. The events are written
# as row operations applied to Φ (never as dense 78×78 products), batched over k_c.
#
# The single-rate alternative (everything at the servo period, python-control interconnect)
# is :func:`single_rate_loop`; :func:`single_rate_cost` measures what it gets wrong.


def _lcm(*values: int) -> int:
    out = 1
    for v in values:
        out = out * v // math.gcd(out, v)
    return out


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
        r = self.rates
        return _lcm(r.servo_ticks, r.sensor_ticks, r.jddag_ticks)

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

    def lifted_system(self, kc: float) -> control.StateSpace:
        """The lifted loop at one k_c as a python-control discrete system (dt = hyperperiod)."""
        Phi = self.monodromy([kc])[0]
        n = Phi.shape[0]
        return control.ss(Phi, np.zeros((n, 1)), np.eye(n), np.zeros((n, 1)),
                          dt=self.hyperperiod_ticks * self.rates.base_dt_s)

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


def single_rate_loop(loop: LinearLoop, kc: float, period_s: float | None = None) -> control.StateSpace:
    """The same loop with every block at one period T (default: the servo period), built
    from python-control blocks (plant sampled with ZOH, servo PID with its velocity filter,
    sensor, J‡ law with one-period setpoint hold) and ``control.interconnect``.

    At one rate the schedule within a tick is: sensor samples q_k, the J‡ law sets the new
    target from the encoder value of the previous tick, the servo tracks the previous target
    (the interpolation ramp is one period long, so it has just reached it).
    With every block at T, this equals the lifted model for Rates(T, 1, 1, 1).
    """
    T = loop.rates.servo_period_s if period_s is None else float(period_s)
    robot = loop.robot
    arm, plat = robot.arm_v, robot.base_v
    n = robot.nv
    qn = [f"q{i + 1}" for i in range(n)]
    tn = [f"tau{i + 1}" for i in range(n)]
    th = [qn[i] for i in arm]
    en = [f"e{i}" for i in range(6)]
    sp = [f"sp{i}" for i in range(6)]
    un = [f"u{i}" for i in range(6)]
    I6, Z6 = np.eye(6), np.zeros((6, 6))

    plant_c = loop.plant[:n, :]  # outputs dq only
    plant = control.sample_system(plant_c, T, method="zoh", name="plant")
    sensor = control.ss([], [], [], -loop.J_pose, dt=T, inputs=qn, outputs=en, name="sensor")
    G = float(kc) * loop.G1
    law = control.ss(np.block([[Z6, Z6], [I6, Z6]]), np.block([[Z6, I6], [G, Z6]]), np.hstack([Z6, I6]),
                     np.zeros((6, 12)), dt=T, inputs=en + th, outputs=sp, name="jddag")

    def pid(gains, n_j, inputs, outputs, name, with_setpoint=True):
        a = 1.0 - math.exp(-2 * math.pi * gains.velocity_filter_hz * T)
        Kp, Ki, Kd = (np.diag(x) for x in (gains.kp, gains.ki, gains.kd))
        I, Z = np.eye(n_j), np.zeros((n_j, n_j))
        # x = [θ_prev, v_f, integral]; inputs [θ, θ_d]; u uses the updated v_f and integral
        A = np.block([[Z, Z, Z], [-a / T * I, (1 - a) * I, Z], [Z, Z, I]])
        B = np.block([[I, Z], [a / T * I, Z], [-T * I, T * I]])
        C = np.hstack([Kd * a / T, -Kd * (1 - a), Ki])
        D = np.hstack([-Kp - Ki * T - Kd * a / T, Kp + Ki * T])
        keep = np.r_[np.ones(2 * n_j, bool), gains.ki > 0]  # no integral state without K_I
        A, B, C = A[np.ix_(keep, keep)], B[keep], C[:, keep]
        if not with_setpoint:
            B, D = B[:, :n_j], D[:, :n_j]
        return control.ss(A, B, C, D, dt=T, inputs=inputs, outputs=outputs, name=name)

    arm_servo = pid(loop.arm_gains, 6, th + sp, un, "arm_servo")
    arm_torque = control.ss([], [], [], np.hstack([np.diag(loop.arm_mass_diag), loop.arm_torque_gradient]), dt=T,
                            inputs=un + th, outputs=[tn[i] for i in arm], name="arm_torque")
    plat_servo = pid(loop.platform_gains, 3, [qn[i] for i in plat], [tn[i] for i in plat], "platform_servo",
                     with_setpoint=False)
    return control.interconnect([plant, sensor, law, arm_servo, arm_torque, plat_servo],
                                inplist=[], outlist=qn, name="single_rate_loop", check_unused=False)


def single_rate_radius(loop: LinearLoop, kc, period_s: float | None = None) -> np.ndarray:
    """Spectral radius of :func:`single_rate_loop` for each k_c, converted to one J‡ period.

    The closed-loop matrix is affine in k_c (the law has no feedthrough), so two
    interconnections give A(k_c) = A(0) + k_c (A(1) − A(0)) and one batched eig does the rest.
    """
    T = loop.rates.servo_period_s if period_s is None else float(period_s)
    A0 = np.asarray(single_rate_loop(loop, 0.0, T).A)
    A1 = np.asarray(single_rate_loop(loop, 1.0, T).A) - A0
    kc = np.atleast_1d(np.asarray(kc, dtype=float))
    return spectral_radius(A0 + kc[:, None, None] * A1) ** (loop.rates.jddag_period_s / T)


def axis_offset(axis: str, d: float) -> np.ndarray:
    """The platform offset δ (3,) with ``d`` (rad) on ``axis`` ("pan"/"tilt") and 0 elsewhere."""
    delta = np.zeros(3)
    delta[_axis_index(axis)] = d
    return delta


def dynamic_map(robot: Robot, scenario, kc, delta_rad, axes=tuple(ROTATION_AXES), servo_gains=(1.0,),
                *, method: str = "lifted") -> StabilityMap:
    """Spectral radius (per J‡ period) of the linearised full loop over (axis, servo gain, δ, k_c).

    ``method``: "lifted" (exact multi-rate) or "single_rate" (every block at the servo
    period). Where no arm pose holds the end-effector at its desired pose (the platform
    offset puts it out of reach) the radius is NaN and the point is not stable.
    """
    if method not in ("lifted", "single_rate"):
        raise ConfigurationError(f"method must be 'lifted' or 'single_rate', got {method!r}")
    kc = np.atleast_1d(np.asarray(kc, dtype=float))
    delta_rad = np.atleast_1d(np.asarray(delta_rad, dtype=float))
    maps = []
    for axis in axes:
        for g in servo_gains:
            radius = np.full((delta_rad.size, kc.size), np.nan)
            for i, d in enumerate(delta_rad):
                try:
                    loop = linearize_loop(robot, scenario, axis_offset(axis, d), servo_gain=g)
                except ConfigurationError:
                    continue  # no equilibrium: stays NaN
                radius[i] = loop.radius(kc) if method == "lifted" else single_rate_radius(loop, kc)
            maps.append(_rows(axis, kc, delta_rad, g, radius))
    return StabilityMap.concatenate(maps)


def first_crossing(radius_of, grid, *, xtol: float = 1e-6) -> float:
    """The smallest x on ``grid`` (increasing) where ``radius_of(x)`` reaches 1, refined by
    bisection in the bracketing cell; NaN if it never does. A point with no equilibrium
    (NaN radius) counts as a crossing."""
    grid = np.asarray(grid, dtype=float)

    def f(x):
        r = radius_of(x)
        return 1.0 if not np.isfinite(r) else r - _STABLE_BELOW

    prev = grid[0]
    if f(prev) >= 0:
        return float(prev)
    for x in grid[1:]:
        if f(x) >= 0:
            return float(bisect(f, prev, x, xtol=xtol))
        prev = x
    return math.nan


def boundary_cause(robot: Robot, scenario, delta, kc: float = 1.0) -> str:
    """Why the full loop is not asymptotically stable at ``delta``: "unstable" (radius > 1),
    "marginal (sigma_min well)" (radius 1: J‡ drops a singular direction, the error there is
    left alone), "no equilibrium" (the desired pose is out of reach), or "stable"."""
    try:
        r = float(linearize_loop(robot, scenario, delta).radius([kc])[0])
    except ConfigurationError:
        return "no equilibrium"
    if abs(r - 1.0) <= 1e-9:
        return "marginal (sigma_min well)"
    return "unstable" if r > 1.0 else "stable"


def dynamic_boundary(robot: Robot, scenario, axis: str, kc: float = 1.0, *, sign: float = 1.0,
                     servo_gain: float = 1.0, step_deg: float = 2.5, max_deg: float = 85.0,
                     method: str = "lifted") -> float:
    """The smallest |δ| (rad, on the side ``sign``) at which the linearised full loop with
    K_c = k_c I stops being asymptotically stable (``method`` as in :func:`dynamic_map`)."""

    def radius_of(d):
        try:
            loop = linearize_loop(robot, scenario, axis_offset(axis, sign * d), servo_gain=servo_gain)
        except ConfigurationError:
            return math.nan
        return float(loop.radius([kc])[0] if method == "lifted" else single_rate_radius(loop, [kc])[0])

    return first_crossing(radius_of, np.radians(np.arange(0.0, max_deg + 1e-9, step_deg)), xtol=2e-4)


# ------------------------------------------------------- validation by simulation

#: Classification of a nonlinear run (see :func:`classify_run`).
CLASSIFICATION_RULE = (
    "a run converged if simulate() raised no SimulationDivergedError and the end-effector error "
    "E(t) = |p − p_d| + 0.1 m·φ_e has max over the last 20 % of the run at most 0.9 × its max over "
    "40–60 % of the run (decaying), or below 1e-6 m (settled); otherwise it diverged or did not converge"
)


def classify_run(result=None, error: Exception | None = None) -> tuple[bool, str]:
    """(converged, reason) for a :class:`~inertial_dr.simulate.SimResult` or a divergence."""
    if error is not None or result is None:
        when = getattr(error, "time_s", None)
        return False, f"diverged at t = {when:.2f} s" if when is not None else "diverged"
    t = result.t
    E = np.linalg.norm(result.error[:, :3], axis=1) + 0.1 * result.error[:, 3]
    T = t[-1]
    mid = E[(t >= 0.4 * T) & (t < 0.6 * T)].max()
    late = E[t >= 0.8 * T].max()
    if late < 1e-6:
        return True, f"settled (final error {late:.1e})"
    if late <= 0.9 * mid:
        return True, f"decaying ({late / mid:.2g}× over the last 40 %)"
    return False, f"not decaying ({late / mid:.2g}× over the last 40 %, final error {late:.1e})"


def ramped_offset(axis: str, delta: float, ramp_s: float):
    """A disturbance that brings ``axis`` to ``delta`` along a raised cosine over ``ramp_s`` and holds it."""

    t = np.linspace(0.0, ramp_s, 41)
    return Sampled(t, delta * (0.5 - 0.5 * np.cos(np.pi * t / ramp_s)), joint=axis)


@dataclass(frozen=True)
class ValidationRuns:
    """Nonlinear runs at grid points, with both predictions (flat arrays, one per run)."""

    axis: np.ndarray
    kc: np.ndarray
    delta_deg: np.ndarray
    servo_gain: np.ndarray
    kinematic_stable: np.ndarray
    dynamic_stable: np.ndarray
    dynamic_radius: np.ndarray
    converged: np.ndarray
    reason: np.ndarray

    COLUMNS = ("axis", "kc", "delta_deg", "servo_gain", "kinematic_stable", "dynamic_stable", "dynamic_radius",
               "converged", "reason")

    def agreement(self, which: str, axis: str | None = None) -> float:
        """Percentage of runs whose outcome matches the ``which`` ("kinematic"/"dynamic") prediction."""
        pred = self.kinematic_stable if which == "kinematic" else self.dynamic_stable
        m = np.ones(self.kc.size, bool) if axis is None else self.axis == axis
        return float(100.0 * np.mean(pred[m] == self.converged[m])) if np.any(m) else math.nan

    def csv_text(self) -> str:
        lines = [",".join(self.COLUMNS)]
        for row in zip(*(getattr(self, c) for c in self.COLUMNS)):
            a, k, d, g, ks, ds, r, c, why = row
            lines.append(f"{a},{k:.6g},{d:.6g},{g:.6g},{int(ks)},{int(ds)},{r:.9g},{int(c)},\"{why}\"")
        return "\n".join(lines) + "\n"


def validate_by_simulation(robot: Robot, scenario, points, *, duration_s: float = 10.0, ramp_s: float = 2.0,
                           progress=None) -> ValidationRuns:
    """Run simulate.simulate at each (axis, δ rad, k_c) of ``points`` and classify it.

    The platform offset is ramped in smoothly over ``ramp_s`` (a raised cosine) and then held,
    so the run tests the stability of the equilibrium at η0 + δ rather than the response to
    an impulsive step. Both predictions are evaluated at the same points.
    """

    rows = []
    for i, (axis, d, kc) in enumerate(points):
        try:
            loop = linearize_loop(robot, scenario, axis_offset(axis, d))
            dyn, theta_eq = float(loop.radius([kc])[0]), loop.q_eq[3:]
        except ConfigurationError:
            dyn, theta_eq = math.nan, scenario.theta0
        # the kinematic prediction at the pose the arm holds when disturbed (M_k at θ_k = θ*)
        kin = float(kinematic_radius(robot, theta_eq, scenario.eta0, axis, [kc], [d], sigma_min=scenario.sigma_min)[0, 0])
        sc = scenario.with_(duration_s=duration_s, disturbance=ramped_offset(axis, d, ramp_s), Kc=kc,
                            name=f"stability {axis} {math.degrees(d):g} deg kc={kc:g}")
        try:
            converged, why = classify_run(simulate(sc, robot))
        except SimulationDivergedError as exc:
            converged, why = classify_run(error=exc)
        rows.append((axis, kc, math.degrees(d), 1.0, kin < _STABLE_BELOW, bool(np.isfinite(dyn) and dyn < _STABLE_BELOW), dyn,
                     converged, why))
        if progress is not None:
            progress(i + 1, len(points))
    cols = list(zip(*rows))
    return ValidationRuns(
        axis=np.array(cols[0], dtype=object), kc=np.array(cols[1], float), delta_deg=np.array(cols[2], float),
        servo_gain=np.array(cols[3], float), kinematic_stable=np.array(cols[4], bool),
        dynamic_stable=np.array(cols[5], bool), dynamic_radius=np.array(cols[6], float),
        converged=np.array(cols[7], bool), reason=np.array(cols[8], dtype=object))


# ------------------------------------------------------------------ the analysis


@dataclass(frozen=True)
class StabilityResults:
    """Everything the ``stability`` command writes (maps as rows, key numbers in ``summary``)."""

    kinematic: StabilityMap
    dynamic: StabilityMap  # lifted multi-rate loop, servo_gain 1 grid + servo-gain grid
    single_rate: StabilityMap  # the single-rate approximation on the servo_gain 1 grid
    validation: ValidationRuns | None
    example_eigenvalues: np.ndarray  # M_k at the Figure 3.2 example
    example_alpha_rad: float
    summary: dict


def analyse(robot: Robot | None = None, scenario=None, *, quick: bool = False, validate: bool = True,
            progress=None) -> StabilityResults:
    """The whole stability analysis on the nominal configuration of ``scenario``
    (default: simulate.Scenario defaults). ``quick`` uses coarse grids (for tests/reports)."""
    import time


    robot = robot or load_robot()
    scenario = scenario or Scenario(duration_s=1.0)
    say = progress or (lambda msg: None)
    t_start = time.perf_counter()
    theta, eta0 = scenario.theta0, scenario.eta0

    # kinematic maps and the 60° claim
    kin_kc = np.round(np.linspace(0.0, 4.0, 41 if quick else 81), 6)
    kin_d = np.radians(np.arange(-90.0, 90.1, 5.0 if quick else 2.0))
    kinematic = kinematic_map(robot, theta, eta0, kin_kc, kin_d, sigma_min=scenario.sigma_min)
    kin_boundary = {a: math.degrees(kinematic_boundary(robot, theta, eta0, a, 1.0, sigma_min=scenario.sigma_min))
                    for a in ROTATION_AXES}
    say(f"kinematic boundary at K_c = I: {kin_boundary}")

    # the full loop
    dyn_kc = np.round(np.geomspace(0.02, 20.0, 25 if quick else 61), 6)
    dyn_d = np.radians(np.arange(-80.0 if quick else -85.0, 86.0, 20.0 if quick else 5.0))
    say("dynamic map (lifted multi-rate loop)")
    dynamic = dynamic_map(robot, scenario, dyn_kc, dyn_d)
    gains = np.round(np.geomspace(0.25, 4.0, 3) if quick else np.geomspace(0.125, 16.0, 15), 6)
    gain_deltas = np.radians([15.0, 45.0])
    say("servo gain map")
    by_gain = dynamic_map(robot, scenario, dyn_kc, gain_deltas, servo_gains=[g for g in gains if g != 1.0])
    say("single-rate approximation")
    single = dynamic_map(robot, scenario, dyn_kc, dyn_d, method="single_rate")
    step = 10.0 if quick else 2.5
    dyn_boundary, dyn_cause = {}, {}
    for a in ROTATION_AXES:
        for sign, tag in ((1.0, "+"), (-1.0, "-")):
            d = dynamic_boundary(robot, scenario, a, 1.0, sign=sign, step_deg=step)
            dyn_boundary[f"{a}{tag}"] = math.degrees(d)
            dyn_cause[f"{a}{tag}"] = boundary_cause(robot, scenario, axis_offset(a, sign * (d + math.radians(0.5))))
    say(f"dynamic boundary at K_c = I: {dyn_boundary} ({dyn_cause})")
    by_gain_boundary, pd_boundary = {"1": dyn_boundary["pan+"]}, None
    if not quick:
        for g in (0.5, 2.0, 4.0, 8.0):
            by_gain_boundary[f"{g:g}"] = math.degrees(dynamic_boundary(robot, scenario, "pan", 1.0, servo_gain=g,
                                                                       step_deg=step))

        ga = scenario.arm_gains or default_arm_gains()
        pd = scenario.with_(arm_gains=PIDGains(ga.kp, 0.0 * ga.ki, ga.kd, ga.velocity_filter_hz))
        pd_boundary = math.degrees(dynamic_boundary(robot, pd, "pan", 1.0, step_deg=step))
        by_gain_boundary = dict(sorted(by_gain_boundary.items(), key=lambda kv: float(kv[0])))
        say(f"pan boundary at K_c = I by servo gain scale: {by_gain_boundary}; without integral action {pd_boundary:.2f}")

    lr, sr = dynamic.spectral_radius, single.spectral_radius  # same grid, same row order
    ok = np.isfinite(lr) & np.isfinite(sr)
    single_cost = {
        "pan_boundary_deg_at_Kc_I": math.degrees(dynamic_boundary(robot, scenario, "pan", 1.0, step_deg=step,
                                                                  method="single_rate")),
        "stable_kc_range_at_delta0": _stable_range(single, "pan", 0.0),
        "max_abs_radius_difference": float(np.max(np.abs(lr[ok] - sr[ok]))),
        "classification_disagreement_percent": float(100.0 * np.mean((lr[ok] < _STABLE_BELOW) != (sr[ok] < _STABLE_BELOW))),
    }

    # Figure 3.2 example: pan 30°, K_c = I
    M = closed_loop_matrix(robot, theta, eta0, axis_offset("pan", math.radians(30.0)), 1.0, sigma_min=scenario.sigma_min)
    lam = np.linalg.eigvals(M)

    validation = None
    if validate:
        deltas = (30.0, 60.0) if quick else (10.0, 30.0, 40.0, 50.0, 60.0)
        kcs = (0.05, 1.0, 3.0, 14.0) if quick else (0.05, 0.3, 1.0, 1.8, 3.0, 6.0, 14.0)
        points = [(a, math.radians(d), k) for a in ROTATION_AXES for d in deltas for k in kcs]
        say(f"validation: {len(points)} nonlinear runs")
        validation = validate_by_simulation(robot, scenario, points)

    summary = {
        "nominal_theta_deg": np.degrees(theta).round(6).tolist(),
        "eta0": eta0.tolist(),
        "sigma_min": float(scenario.sigma_min),
        "kinematic_boundary_deg_at_Kc_I": kin_boundary,
        "dynamic_boundary_deg_at_Kc_I": dyn_boundary,
        "dynamic_boundary_cause": dyn_cause,
        "dynamic_pan_boundary_deg_at_Kc_I_by_servo_gain": by_gain_boundary,
        "dynamic_pan_boundary_deg_at_Kc_I_without_integral": pd_boundary,
        "dynamic_stable_kc_range_at_delta0": _stable_range(dynamic, "pan", 0.0),
        "single_rate_cost": single_cost,
        "rates": {"base_dt_s": scenario.rates.base_dt_s, "servo_ticks": scenario.rates.servo_ticks,
                  "sensor_ticks": scenario.rates.sensor_ticks, "jddag_ticks": scenario.rates.jddag_ticks},
        "hyperperiod_s": _lcm(scenario.rates.servo_ticks, scenario.rates.sensor_ticks, scenario.rates.jddag_ticks)
        * scenario.rates.base_dt_s,
        "grids": {"kinematic_kc": [float(kin_kc[0]), float(kin_kc[-1]), int(kin_kc.size)],
                  "kinematic_delta_deg": [float(np.degrees(kin_d[0])), float(np.degrees(kin_d[-1])), int(kin_d.size)],
                  "dynamic_kc_geometric": [float(dyn_kc[0]), float(dyn_kc[-1]), int(dyn_kc.size)],
                  "dynamic_delta_deg": [float(np.degrees(dyn_d[0])), float(np.degrees(dyn_d[-1])), int(dyn_d.size)],
                  "servo_gains": gains.tolist(), "servo_gain_deltas_deg": np.degrees(gain_deltas).tolist()},
        "example": {"axis": "pan", "delta_deg": 30.0, "kc": 1.0, "alpha_deg": math.degrees(eigen_rotation(lam)),
                    "rho": float(rho(eigen_rotation(lam)))},
        "quick": bool(quick),
    }
    if validation is not None:
        summary["validation"] = {
            "runs": int(validation.kc.size),
            "rule": CLASSIFICATION_RULE,
            "duration_s": 10.0, "ramp_s": 2.0,
            "agreement_percent": {
                "kinematic": validation.agreement("kinematic"), "dynamic": validation.agreement("dynamic"),
                **{f"kinematic_{a}": validation.agreement("kinematic", a) for a in ROTATION_AXES},
                **{f"dynamic_{a}": validation.agreement("dynamic", a) for a in ROTATION_AXES},
            },
            "converged": int(validation.converged.sum()),
            "dynamic_mismatches": [
                {"axis": str(a), "delta_deg": float(d), "kc": float(k), "predicted_stable": bool(p), "outcome": str(w)}
                for a, d, k, p, c, w in zip(validation.axis, validation.delta_deg, validation.kc,
                                            validation.dynamic_stable, validation.converged, validation.reason)
                if p != c
            ],
        }
    summary["runtime_s"] = round(time.perf_counter() - t_start, 1)
    return StabilityResults(kinematic=kinematic, dynamic=StabilityMap.concatenate([dynamic, by_gain]),
                            single_rate=single, validation=validation, example_eigenvalues=lam,
                            example_alpha_rad=eigen_rotation(lam), summary=summary)


def _stable_range(smap: StabilityMap, axis: str, delta_deg: float) -> list[float]:
    m = (smap.axis == axis) & np.isclose(smap.delta_deg, delta_deg) & (smap.servo_gain == 1.0) & smap.stable
    return [float(smap.kc[m].min()), float(smap.kc[m].max())] if np.any(m) else []


FIGURES = {
    "stability_lambda_plane.png": "Figure 3.2: eigenvalues of M_k (pan 30°, K_c = I) in the stable disc |λ − 1| ≤ 1",
    "stability_kinematic.png": "kinematic (perfect-servo) map: spectral radius of I − M_k over (δ, k_c), analytic 2 cos δ",
    "stability_dynamic.png": "full sampled-data loop (lifted, exact multi-rate) over (δ, k_c), kinematic boundary dashed",
    "stability_servo_gain.png": "full loop over (servo gain scale, k_c) at δ = 15° and 45°",
    "stability_validation.png": "nonlinear simulations (o converged, x not) over both predicted boundaries",
}


def save_results(results: StabilityResults, out_dir) -> list:
    """Write the CSVs (atomically) and ``stability_summary.json``; returns the paths."""
    import json


    out = Path(out_dir)
    paths = [results.kinematic.save_csv(out / "stability_kinematic.csv"),
             results.dynamic.save_csv(out / "stability_dynamic.csv"),
             results.single_rate.save_csv(out / "stability_single_rate.csv")]
    if results.validation is not None:
        paths.append(atomic_write_text(out / "stability_validation.csv", results.validation.csv_text()))
    paths.append(atomic_write_text(out / "stability_summary.json", json.dumps(results.summary, indent=2) + "\n"))
    return paths


def _fmt_range(r) -> str:
    return f"[{r[0]:.3g}, {r[1]:.3g}]" if len(r) == 2 else "none"


def report_section(out_dir) -> str:
    """Markdown for REPORT.md from the files the ``stability`` command wrote in ``out_dir``."""
    import json

    out = Path(out_dir)
    path = out / "stability_summary.json"
    if not path.is_file():
        raise ConfigurationError(f"no stability results in {out} (run `inertial-dr stability --out {out}` first)")
    s = json.loads(path.read_text())
    kb, db, cause = s["kinematic_boundary_deg_at_Kc_I"], s["dynamic_boundary_deg_at_Kc_I"], s["dynamic_boundary_cause"]
    bg = s["dynamic_pan_boundary_deg_at_Kc_I_by_servo_gain"]
    lo, hi = (s["dynamic_stable_kc_range_at_delta0"] + [math.nan, math.nan])[:2]
    sc = s["single_rate_cost"]
    pd = s["dynamic_pan_boundary_deg_at_Kc_I_without_integral"]
    lines = [
        "## Stability (Sections 3.2–3.4)",
        "",
        f"Nominal pose θ = {s['nominal_theta_deg']}°, η0 = {s['eta0']}, σ_min = {s['sigma_min']}. "
        "Kinematic loop: perfect servo (Eq. 3.7), spectral radius of I − M_k. Full loop: the 9-DOF plant, "
        "PID servos, end-point sensor and J‡ law with their own periods, linearised about the equilibrium "
        "with the platform held at η0 + δ, lifted exactly over the hyperperiod "
        f"({s['hyperperiod_s']:.3f} s = lcm of 4.5, 3.6 and 5.1 ms).",
        "",
        "| K_c = I | pan, δ > 0 | pan, δ < 0 | tilt, δ > 0 | tilt, δ < 0 |",
        "|---|---|---|---|---|",
        f"| kinematic boundary (report: 60°) | {kb['pan']:.3f}° | {kb['pan']:.3f}° | {kb['tilt']:.3f}° | {kb['tilt']:.3f}° |",
        f"| full loop: first loss of asymptotic stability | {db['pan+']:.2f}° | {db['pan-']:.2f}° | "
        f"{db['tilt+']:.2f}° | {db['tilt-']:.2f}° |",
        f"| cause | {cause['pan+']} | {cause['pan-']} | {cause['tilt+']} | {cause['tilt-']} |",
        "",
        "Full-loop pan boundary at K_c = I against the arm servo gain scale (Kp, Ki, Kd together): "
        + ", ".join(f"×{g}: {v:.1f}°" for g, v in bg.items())
        + (f"; without the servo's integral action: {pd:.1f}°. " if pd is not None else ". ")
        + f"At δ = 0 the full loop is stable from the grid's smallest k_c = {lo:.3g} up to k_c = {hi:.3g} "
        "(perfect servo: 0 < k_c < 2).",
        "",
        "Single-rate approximation (every block at the servo period 4.5 ms, python-control `interconnect`): "
        f"pan boundary at K_c = I {sc['pan_boundary_deg_at_Kc_I']:.2f}° (exact: {db['pan+']:.2f}°), stable "
        f"k_c range at δ = 0 {_fmt_range(sc['stable_kc_range_at_delta0'])} (exact: {_fmt_range([lo, hi])}); "
        f"up to {sc['max_abs_radius_difference']:.3g} off in radius per J‡ period, "
        f"{sc['classification_disagreement_percent']:.1f} % of the grid points classified differently.",
    ]
    if "validation" in s:
        v = s["validation"]
        a = v["agreement_percent"]
        lines += [
            "",
            f"Validation: {v['runs']} nonlinear runs ({v['duration_s']:g} s, offset ramped in over {v['ramp_s']:g} s); "
            f"{v['rule']}. Agreement with the prediction: full loop {a['dynamic']:.0f} % "
            f"(pan {a['dynamic_pan']:.0f} %, tilt {a['dynamic_tilt']:.0f} %), kinematic {a['kinematic']:.0f} % "
            f"(pan {a['kinematic_pan']:.0f} %, tilt {a['kinematic_tilt']:.0f} %).",
        ]
        miss = v.get("dynamic_mismatches", [])
        if miss:
            lines.append("Full-loop mispredictions: " + "; ".join(
                f"{m['axis']} {m['delta_deg']:g}°, k_c = {m['kc']:g} (predicted "
                f"{'stable' if m['predicted_stable'] else 'unstable'}, {m['outcome']})" for m in miss) + ".")
    lines.append("")
    for name, caption in FIGURES.items():
        if (out / name).is_file():
            lines += [f"![{caption}]({name})", ""]
    return "\n".join(lines)

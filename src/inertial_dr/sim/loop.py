"""The multi-rate closed loop: J‡ law → interpolated arm setpoints → PID servos → 9-DOF plant.

Schedule (exact, on a 0.3 ms base tick): end-point sensor every 12 ticks (3.6 ms), J‡ law
every 17 ticks (5.1 ms), servos every 15 ticks (4.5 ms). Within a tick that several share,
the order is sensor → J‡ → servo, so each reads the freshest data, as on the testbed. The
schedule repeats every lcm(12, 15, 17) = 1020 ticks (0.306 s); the loop walks a precomputed
pattern of one such hyperperiod and integrates the plant between its events.

Plant: the full coupled model from the URDF (platform + arm), Pinocchio's forward dynamics
(ABA) integrated per tick. The default integrator is semi-implicit (symplectic) Euler,
``v += h·ABA(q, v, τ); q += h·v``: one ABA call per tick, energy error bounded rather than
drifting; ``integrator="rk4"`` is the classical 4-stage method for convergence checks.
Torques are held between servo ticks (zero-order hold).
"""

from __future__ import annotations

import json
import math
import zipfile
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pinocchio as pin

from inertial_dr.kinematics.attitude import rotation_angles
from inertial_dr.control import JddagLaw, LinearInterpolator, PIDGains, PIDServo, check_gain_matrix, servo_loop_poles
from inertial_dr.bases.disturbances import Disturbance, Zero, as_disturbance
from inertial_dr.core.errors import ConfigurationError, ResultFileNotFoundError, ShapeError, SimulationDivergedError
from inertial_dr.core.files import atomic_write
from inertial_dr.studies.cirsse130.cart_puma import NOMINAL_ETA0, NOMINAL_THETA_DEG
from inertial_dr.robots import Robot, load_robot
from inertial_dr.core.checks import check_vector
from inertial_dr.sim.plant import Plant, RigidBodyPlant

INTEGRATORS = ("semi_implicit_euler", "rk4")
#: A joint this far past its limit (rad, or m for the track) means the run has diverged.
DIVERGENCE_MARGIN = 0.5


@dataclass(frozen=True)
class Rates:
    """The report's multi-rate timing as multiples of one base tick."""

    base_dt_s: float = 0.0003
    servo_ticks: int = 15  # 4.5 ms: channel drivers and joint servos
    sensor_ticks: int = 12  # 3.6 ms: inertial end-point sensor
    jddag_ticks: int = 17  # 5.1 ms: J‡ controller

    def __post_init__(self):
        if not (math.isfinite(self.base_dt_s) and self.base_dt_s > 0):
            raise ConfigurationError(f"base_dt_s must be > 0, got {self.base_dt_s!r}")
        for name in ("servo_ticks", "sensor_ticks", "jddag_ticks"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 1:
                raise ConfigurationError(f"{name} must be a positive integer, got {value!r}")

    @property
    def servo_period_s(self) -> float:
        return self.servo_ticks * self.base_dt_s

    @property
    def sensor_period_s(self) -> float:
        return self.sensor_ticks * self.base_dt_s

    @property
    def jddag_period_s(self) -> float:
        return self.jddag_ticks * self.base_dt_s

    @property
    def hyperperiod_ticks(self) -> int:
        """lcm of the three periods in ticks (1020 ticks = 0.306 s for the report's rates)."""
        return math.lcm(self.servo_ticks, self.sensor_ticks, self.jddag_ticks)

    def refined(self, factor: int) -> "Rates":
        """The same controller periods on a base tick ``factor`` times finer (convergence checks)."""
        return Rates(self.base_dt_s / factor, self.servo_ticks * factor, self.sensor_ticks * factor,
                     self.jddag_ticks * factor)


@dataclass(frozen=True)
class SensorModel:
    """The inertial end-point sensor: forward kinematics with the true state, optionally with
    white noise (position in m, rotation vector in rad, per axis std) and a transport delay."""

    noise_position_m: float = 0.0
    noise_angle_rad: float = 0.0
    delay_s: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for name in ("noise_position_m", "noise_angle_rad", "delay_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigurationError(f"sensor {name} must be >= 0, got {value!r}")


def check_servo_stable(gains: PIDGains, period_s: float, inertia, name: str) -> None:
    """Refuse servo gains whose sampled single-joint loop (``servo_loop_poles``) is unstable."""
    radius = np.abs(servo_loop_poles(gains, period_s, inertia)).max(axis=1)
    bad = np.flatnonzero(radius >= 1.0)
    if bad.size:
        raise ConfigurationError(
            f"{name} are outside their stable range: the sampled servo loop of joint(s) "
            f"{[int(i) + 1 for i in bad]} has spectral radius {np.round(radius[bad], 4).tolist()} >= 1 "
            f"at the {period_s * 1e3:g} ms servo period; lower kp/ki/kd")


def default_arm_gains() -> PIDGains:
    """Arm servo (u is an acceleration: Eq. 4.1 multiplies it by M_ii): ω = 15 rad/s, ζ = 0.9."""
    return PIDGains.from_bandwidth(omega=15.0, zeta=0.9, n=6, integral_ratio=0.2, velocity_filter_hz=20.0)


def default_platform_gains(robot: Robot, q0: np.ndarray) -> PIDGains:
    """Platform servo (M = I, so gains are torques): ω = 8 rad/s, ζ = 0.8 on each joint's
    inertia at the start configuration, as one would tune the cart drives."""
    M = pin.crba(robot.model, robot.model.createData(), q0)
    inertia = np.diag(M)[robot.base_v]
    return PIDGains.from_bandwidth(omega=8.0, zeta=0.8, n=robot.base_v.size, integral_ratio=0.2,
                                   inertia=inertia, velocity_filter_hz=20.0)


@dataclass(frozen=True, eq=False)
class Scenario:
    """One closed-loop run. Angles in rad, lengths in m, times in s."""

    duration_s: float
    disturbance: Disturbance = field(default_factory=Zero)
    rejection: bool = True
    Kc: float | np.ndarray = 1.0
    sigma_min: float = 0.1
    eta0: np.ndarray = field(default_factory=lambda: np.array(NOMINAL_ETA0))
    theta0: np.ndarray = field(default_factory=lambda: np.radians(NOMINAL_THETA_DEG))
    arm_gains: PIDGains | None = None  # default_arm_gains()
    platform_gains: PIDGains | None = None  # default_platform_gains(robot, q0)
    rates: Rates = field(default_factory=Rates)
    sensor: SensorModel = field(default_factory=SensorModel)
    integrator: str = "semi_implicit_euler"
    gravity: bool = True
    torque_limits: bool = True
    log_every: int = 1  # log one sensor sample in this many
    name: str = "custom"

    def __post_init__(self):
        d = self.duration_s
        if isinstance(d, bool) or not isinstance(d, (int, float, np.number)) or not math.isfinite(d) or d <= 0:
            raise ConfigurationError(f"duration_s must be a positive number of seconds, got {d!r}")
        object.__setattr__(self, "disturbance", as_disturbance(self.disturbance))
        object.__setattr__(self, "Kc", check_gain_matrix(self.Kc))
        s = float(self.sigma_min)
        if not math.isfinite(s) or s < 0:
            raise ConfigurationError(f"sigma_min must be >= 0, got {self.sigma_min!r}")
        try:
            object.__setattr__(self, "eta0", check_vector(self.eta0, 3, "eta0"))
            object.__setattr__(self, "theta0", check_vector(self.theta0, 6, "theta0"))
        except ShapeError as exc:
            raise ConfigurationError(str(exc)) from None
        if self.integrator not in INTEGRATORS:
            raise ConfigurationError(f"integrator must be one of {INTEGRATORS}, got {self.integrator!r}")
        if not isinstance(self.log_every, (int, np.integer)) or self.log_every < 1:
            raise ConfigurationError(f"log_every must be a positive integer, got {self.log_every!r}")
        for name, n in (("arm_gains", 6), ("platform_gains", 3)):
            gains = getattr(self, name)
            if gains is not None and (not isinstance(gains, PIDGains) or gains.n != n):
                raise ConfigurationError(f"{name} must be PIDGains for {n} joints")
        if self.arm_gains is not None:
            # With u scaled by M_ii each arm joint is a unit double integrator (Eq. 4.1).
            check_servo_stable(self.arm_gains, self.rates.servo_period_s, 1.0, "arm_gains")

    def with_(self, **changes) -> "Scenario":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def describe(self) -> dict:
        """JSON-safe summary stored with saved results."""
        return {
            "name": self.name,
            "duration_s": float(self.duration_s),
            "disturbance": repr(self.disturbance),
            "rejection": bool(self.rejection),
            "Kc": self.Kc.tolist(),
            "sigma_min": float(self.sigma_min),
            "eta0": self.eta0.tolist(),
            "theta0": self.theta0.tolist(),
            "rates": [self.rates.base_dt_s, self.rates.servo_ticks, self.rates.sensor_ticks, self.rates.jddag_ticks],
            "integrator": self.integrator,
            "gravity": bool(self.gravity),
        }


_ARRAYS = ("t", "q", "v", "tau", "q_setpoint", "T_0_E", "T_0_E_desired", "error", "delta_theta_d")


@dataclass(frozen=True, eq=False)
class SimResult:
    """A run as arrays, one row per logged sensor sample.

    ``error`` is (N, 4): X, Y, Z of the actual minus the desired end-effector position (m,
    frame 0) and the equivalent angle φ_e ≥ 0 of ΔR (rad, Eq. 5.1).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    q_setpoint: np.ndarray
    T_0_E: np.ndarray
    T_0_E_desired: np.ndarray
    error: np.ndarray
    delta_theta_d: np.ndarray
    meta: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return self.t.size

    def save(self, path: str | Path) -> Path:
        """Write an .npz atomically: an interrupted save leaves no half-written file."""
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        meta = json.dumps(self.meta)

        def write(f):
            np.savez_compressed(f, meta=np.array(meta), **arrays)

        return atomic_write(path, write)

    @classmethod
    def load(cls, path: str | Path) -> "SimResult":
        path = Path(path)
        if not path.is_file():
            raise ResultFileNotFoundError(f"no saved run at {path}")
        try:
            with np.load(path, allow_pickle=False) as z:
                missing = [k for k in _ARRAYS + ("meta",) if k not in z.files]
                if missing:
                    raise ConfigurationError(f"{path} is not a saved SimResult (missing {missing})")
                arrays = {k: z[k] for k in _ARRAYS}
                meta = json.loads(str(z["meta"]))
        except ConfigurationError:
            raise
        except (OSError, ValueError, zipfile.BadZipFile) as exc:
            raise ConfigurationError(f"cannot read {path} as a saved SimResult: {exc}") from None
        return cls(meta=meta, **arrays)


def errors_from_poses(T_0_E: np.ndarray, T_0_E_desired: np.ndarray) -> np.ndarray:
    """(N, 4) [X, Y, Z, φ_e]: position of actual minus desired, equivalent angle of ΔR = R_d Rᵀ."""
    dp = T_0_E[:, :3, 3] - T_0_E_desired[:3, 3]
    dR = T_0_E_desired[:3, :3] @ np.swapaxes(T_0_E[:, :3, :3], -1, -2)
    return np.column_stack([dp, rotation_angles(dR)])


class _Log:
    """Preallocated log buffers; ``result(k)`` gives the first k rows as a SimResult."""

    def __init__(self, n: int, nq: int, T_des: np.ndarray, meta: dict):
        self.t = np.empty(n)
        self.q = np.empty((n, nq))
        self.v = np.empty((n, nq))
        self.tau = np.empty((n, nq))
        self.sp = np.empty((n, nq))
        self.T = np.empty((n, 4, 4))
        self.dth = np.empty((n, 6))
        self.k = 0
        self.T_des = T_des
        self.meta = meta

    def result(self) -> SimResult:
        k = self.k
        T = self.T[:k]
        return SimResult(t=self.t[:k].copy(), q=self.q[:k].copy(), v=self.v[:k].copy(), tau=self.tau[:k].copy(),
                         q_setpoint=self.sp[:k].copy(), T_0_E=T.copy(), T_0_E_desired=self.T_des.copy(),
                         error=errors_from_poses(T, self.T_des), delta_theta_d=self.dth[:k].copy(),
                         meta=dict(self.meta))


def simulate(
    scenario: Scenario,
    robot: Robot | None = None,
    progress: bool = False,
    on_log: Callable[[float, np.ndarray, np.ndarray], None] | None = None,
    plant: Plant | None = None,
) -> SimResult:
    """Run ``scenario`` on ``robot`` (default: the bundled cart + PUMA) and return the log.

    Raises :class:`SimulationDivergedError` (with the partial result) if the state becomes
    non-finite or a joint goes more than ``DIVERGENCE_MARGIN`` past its limit.
    """
    if not isinstance(scenario, Scenario):
        raise ConfigurationError(f"simulate() needs a Scenario, got {type(scenario).__name__}")
    robot = load_robot() if robot is None else robot
    if not all(f in robot.frames for f in ("3", "6", "9", "E")):
        raise ConfigurationError("simulate() needs the cart + PUMA model (frames 0-9, E and the two joint groups)")
    sc = scenario
    rates = sc.rates
    h = rates.base_dt_s
    model = robot.model if sc.gravity else _without_gravity(robot.model)
    data = model.createData()
    ctrl_data = model.createData()  # the servo's own model evaluations, at the nominal platform
    pv, av = _as_slice(robot.base_v), _as_slice(robot.arm_v)  # slices index cheaper in the loop
    fE = robot.frame_id("E")

    q = robot.neutral()
    q[pv] = sc.eta0
    q[av] = sc.theta0
    v = np.zeros(model.nv)
    pin.framesForwardKinematics(model, data, q)
    T_des = data.oMf[fE].homogeneous.copy()

    arm_gains = sc.arm_gains or default_arm_gains()
    plat_gains = sc.platform_gains or default_platform_gains(robot, q)
    if sc.platform_gains is not None:  # M = I: the loop's plant is the joint's own inertia
        check_servo_stable(plat_gains, rates.servo_period_s, np.diag(pin.crba(model, ctrl_data, q))[pv],
                           "platform_gains")
    # Start at rest in equilibrium: the platform integrator already holds gravity (its law has g = 0).
    integral0 = np.zeros(model.nv)
    g0 = pin.computeGeneralizedGravity(model, ctrl_data, q)[pv]
    integral0[pv] = np.divide(g0, plat_gains.ki, out=np.zeros(3), where=plat_gains.ki > 0)
    # Arm and platform laws of Eq. 4.1 advanced together, one update per servo tick.
    servo = PIDServo.stacked([(pv, plat_gains), (av, arm_gains)], rates.servo_period_s, q, integral0)
    law = JddagLaw(robot, sc.eta0, sc.Kc, sc.sigma_min, T_des) if sc.rejection else None
    interp = LinearInterpolator(sc.theta0, rates.jddag_period_s)

    n_ticks = int(round(sc.duration_s / h))
    n_logs = (n_ticks - 1) // (rates.sensor_ticks * sc.log_every) + 1
    log = _Log(n_logs, model.nq, T_des, {"scenario": sc.describe()})

    effort = robot.effort_limits if sc.torque_limits else None
    neg_effort = None if effort is None else -effort
    lo = robot.lower_limits - DIVERGENCE_MARGIN
    hi = robot.upper_limits + DIVERGENCE_MARGIN
    q_nom = q.copy()
    tau = np.zeros(model.nv)
    scale = np.ones(model.nv)  # diag M on the arm, 1 on the platform (M = I)
    gcomp = np.zeros(model.nv)  # g on the arm, 0 on the platform
    setpoint = q.copy()
    theta_enc = sc.theta0.copy()  # encoder reading, refreshed at the servo rate
    dtheta = np.zeros(6)
    rng = np.random.default_rng(sc.sensor.seed)
    noisy = sc.sensor.noise_position_m > 0 or sc.sensor.noise_angle_rad > 0
    delay_ticks = int(round(sc.sensor.delay_s / h))
    pending: deque[tuple[int, np.ndarray]] = deque()
    T_meas = T_des.copy()

    plant = RigidBodyPlant(robot, sc.integrator, sc.gravity) if plant is None else plant
    bar = _progress_bar(sc, progress)
    pattern = event_pattern(rates, sc.rejection)
    period = rates.hyperperiod_ticks
    sensor_k = 0
    n_done = 0  # ticks integrated so far
    # A diverging state may overflow before the once-per-hyperperiod check catches it: the
    # SimulationDivergedError says so, numpy need not warn on the way.
    saved_err = np.seterr(over="ignore", invalid="ignore")
    try:
        for block in range(0, n_ticks, period):
            # Platform setpoints of this hyperperiod's servo ticks, vectorised; evaluating them
            # block by block keeps memory flat however long the run.
            servo_n = np.arange(block, min(block + period, n_ticks), rates.servo_ticks)
            platform_sp = sc.eta0 + sc.disturbance(servo_n * h)
            servo_k = 0
            for offset, is_sensor, is_jddag, is_servo in pattern:
                n = block + offset
                if n >= n_ticks:
                    break
                plant.step(q, v, tau, h, n - n_done)
                n_done = n
                t = n * h
                if is_sensor:
                    pin.forwardKinematics(model, data, q)
                    T_true = pin.updateFramePlacement(model, data, fE).homogeneous
                    if sensor_k % sc.log_every == 0:
                        k = log.k
                        log.t[k] = t
                        log.q[k] = q
                        log.v[k] = v
                        log.tau[k] = tau
                        log.sp[k] = setpoint
                        log.T[k] = T_true
                        log.dth[k] = dtheta
                        log.k += 1
                        if on_log is not None:
                            on_log(t, q.copy(), T_true.copy())
                        if bar is not None and k % 250 == 0:
                            bar.update(t - bar.n)
                    sensor_k += 1
                    reading = _add_noise(T_true, sc.sensor, rng) if noisy else T_true
                    if delay_ticks == 0:
                        T_meas = reading
                    else:
                        pending.append((n, reading))
                        while pending and pending[0][0] <= n - delay_ticks:
                            T_meas = pending.popleft()[1]
                if is_jddag:
                    dtheta = law.delta_theta(theta_enc, T_meas)
                    interp.set_target(t, theta_enc + dtheta)
                if is_servo:
                    theta_enc = q[av].copy()
                    setpoint[av] = interp.value(t) if law is not None else sc.theta0
                    setpoint[pv] = platform_sp[servo_k]
                    servo_k += 1
                    u = servo.update(q, setpoint)
                    q_nom[av] = theta_enc
                    scale[av] = pin.crba(model, ctrl_data, q_nom).diagonal()[av]
                    gcomp[av] = pin.computeGeneralizedGravity(model, ctrl_data, q_nom)[av]
                    np.multiply(scale, u, out=tau)
                    tau += gcomp
                    if effort is not None:
                        np.minimum(np.maximum(tau, neg_effort, out=tau), effort, out=tau)
            # Divergence is checked once per hyperperiod (0.306 s); the error then names the first
            # logged sample past the margin, so "when" keeps the sensor's resolution.
            if not ((q >= lo).all() and (q <= hi).all()):  # NaN fails both comparisons
                raise _diverged(robot, q, n_done * h, log, lo, hi)
        plant.step(q, v, tau, h, n_ticks - n_done)
    finally:
        np.seterr(**saved_err)
        if bar is not None:
            bar.update(max(0.0, sc.duration_s - bar.n))
            bar.close()
    if not ((q >= lo).all() and (q <= hi).all()):
        raise _diverged(robot, q, n_ticks * h, log, lo, hi)
    return log.result()


def _as_slice(index: np.ndarray):
    """A contiguous index array as a slice (views, no fancy-indexing copies), else unchanged."""
    if index.size and np.array_equal(index, np.arange(index[0], index[0] + index.size)):
        return slice(int(index[0]), int(index[0]) + index.size)
    return index


def event_pattern(rates: Rates, jddag: bool = True) -> list[tuple[int, bool, bool, bool]]:
    """The ticks of one hyperperiod at which something happens, as
    ``(offset, sensor, J‡, servo)``; the schedule repeats every ``rates.hyperperiod_ticks``."""
    period = rates.hyperperiod_ticks
    out = []
    for n in range(period):
        flags = (n % rates.sensor_ticks == 0, jddag and n % rates.jddag_ticks == 0, n % rates.servo_ticks == 0)
        if any(flags):
            out.append((n, *flags))
    return out


def _without_gravity(model: pin.Model) -> pin.Model:
    m = model.copy()
    m.gravity = pin.Motion.Zero()
    return m


def _add_noise(T: np.ndarray, sensor: SensorModel, rng: np.random.Generator) -> np.ndarray:
    out = T.copy()
    out[:3, 3] += rng.normal(0.0, sensor.noise_position_m, 3)
    if sensor.noise_angle_rad > 0:
        out[:3, :3] = pin.exp3(rng.normal(0.0, sensor.noise_angle_rad, 3)) @ T[:3, :3]
    return out


def _diverged(robot: Robot, q: np.ndarray, t: float, log: _Log, lo: np.ndarray, hi: np.ndarray) -> SimulationDivergedError:
    """The error for a run whose state left [lo, hi] by time ``t``: it reports the first logged
    sample outside, and the partial result ends just before it."""
    logged = log.q[: log.k]
    first = np.flatnonzero(~((logged >= lo) & (logged <= hi)).all(axis=1))
    if first.size:
        log.k = int(first[0])
        t, q = float(log.t[log.k]), logged[log.k].copy()
    names = robot.base_joints + robot.arm_joints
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

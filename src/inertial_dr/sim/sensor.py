"""The end-point sensor: the measured tool pose ``T_0_E`` at its own rate.

Three sources (the report's future-research item 1, "implement direct inertial end-point sensing"):

* ``"standin"`` (default) — the report's stand-in (Section 4.3.2): forward kinematics of the true
  state, with optional seeded white noise (position, m; rotation vector, rad; per axis) and a
  transport delay. A reading taken at sensor tick n is seen by the law from tick n + delay on,
  so the law sees the reading ``delay_samples`` sensor samples back.
* ``"direct"`` — an inertial end-point sensor that measures the tool itself and does not know the
  base (a laser tracker, a camera): its own sample rate ``rate_hz``, a task of the schedule that
  samples the tool at k / rate_hz ([`SensorModel.tasks`][inertial_dr.sim.sensor.SensorModel.tasks]),
  its latency ``delay_s`` (a sample taken at τ arrives at τ + delay_s; each sensor tick sees the
  newest sample arrived by then) and its white noise. Presets [`SensorModel.laser_tracker`][inertial_dr.sim.sensor.SensorModel.laser_tracker] and
  [`SensorModel.camera`][inertial_dr.sim.sensor.SensorModel.camera].
* ``"base_imu"`` — an IMU on the base plus the arm encoders: T̂_0_E = T̂_0_m · T_m_E, where the arm
  part T_m_E is exact (encoders) and the base's pose T̂_0_m carries the IMU's strapdown errors,
  growing from zero at the start: attitude δφ = b_g t + ∫ white gyro noise (bias drift and angle
  random walk), position δp = ½ b_a t² + ∬ white accelerometer noise (bias and velocity random
  walk). Biases are drawn once per run (seeded), N(0, bias²) per axis. Preset
  [`SensorModel.base_imu_tactical`][inertial_dr.sim.sensor.SensorModel.base_imu_tactical]. It needs the mount pose at each reading (``read``'s
  ``T_0_m``).
* ``"mru"`` — a ship's motion reference unit on the deck plus the arm encoders: the same
  composition T̂_0_E = T̂_0_m · T_m_E, the deck's pose T̂_0_m being the MRU's reading of it
  (per-axis white noise on roll, pitch, yaw, surge, sway and heave, a bias drawn once per run, a
  first-order lag and its own output rate ``rate_hz``: a task of the schedule, as a direct
  sensor's, that samples the deck at k / rate_hz, each sensor tick reading the newest sample
  arrived with the encoders current; [`inertial_dr.sim.mru`][inertial_dr.sim.mru]). Presets from datasheets:
  [`SensorModel.mru`][inertial_dr.sim.sensor.SensorModel.mru]. Robots on the deck mount only.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from inertial_dr.core.checks import check_choice, check_int, check_number
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.sim.mru import MotionReference, check_axes, preset_fields
from inertial_dr.sim.schedule import PeriodicTask

#: The task name of a sensor's own samples (a direct sensor at its own rate).
SAMPLE_TASK = "sensor.sample"
#: The sensor sources (see the module note).
SENSOR_SOURCES = ("standin", "direct", "base_imu", "mru")
#: The sources that sample at their own ``rate_hz``.
RATED_SOURCES = ("direct", "mru")
_IMU_FIELDS = ("gyro_bias_rad_s", "gyro_noise_rad_sqrt_s", "accel_bias_m_s2", "accel_noise_m_s_sqrt_s")
_MRU_VECTORS = ("mru_noise_angle_rad", "mru_noise_position_m", "mru_bias_angle_rad", "mru_bias_position_m")


@dataclass(frozen=True)
class SensorModel:
    """The sensor's source, noise and latency.

    Parameters
    ----------
    noise_position_m, noise_angle_rad : float
        Standard deviation of the white noise per axis (m; rad, as a rotation vector).
    delay_s : float
        Transport delay (latency), s.
    seed : int
        Seed of the noise generator (>= 0).
    source : str, optional
        Where the reading comes from: ``"standin"`` (None means it too), ``"direct"`` or
        ``"base_imu"`` (module note). Options that do not apply to a source stay None, so a
        stand-in's description (and scenario file) is what it always was.
    rate_hz : float, optional
        ``"direct"`` and ``"mru"``: the sensor's own sample rate, Hz (None: a sample every sensor
        tick).
    gyro_bias_rad_s, gyro_noise_rad_sqrt_s : float, optional
        ``"base_imu"``: gyro bias (1σ per axis, rad/s) and angle random walk (rad/√s); None: 0.
    accel_bias_m_s2, accel_noise_m_s_sqrt_s : float, optional
        ``"base_imu"``: accelerometer bias (1σ per axis, m/s², after gravity compensation) and
        velocity random walk (m/s/√s); None: 0.
    lag_s : float, optional
        ``"mru"``: the first-order lag τ of the deck reading, s; None: 0.
    mru_noise_angle_rad, mru_bias_angle_rad : array_like, shape (3,), optional
        ``"mru"``: white noise and bias (1σ) on roll, pitch and yaw, rad; None: 0. Stored as tuples.
    mru_noise_position_m, mru_bias_position_m : array_like, shape (3,), optional
        ``"mru"``: white noise and bias (1σ) on surge, sway and heave (x, y, z of the deck point), m;
        None: 0.
    mru_noise_correlation_s : float, optional
        ``"mru"``: the correlation time of its noise (a first-order Gauss–Markov process), s; None
        or 0: white noise, a fresh draw per sample.
    """

    noise_position_m: float = 0.0
    noise_angle_rad: float = 0.0
    delay_s: float = 0.0
    seed: int = 0
    source: str | None = None
    rate_hz: float | None = None
    gyro_bias_rad_s: float | None = None
    gyro_noise_rad_sqrt_s: float | None = None
    accel_bias_m_s2: float | None = None
    accel_noise_m_s_sqrt_s: float | None = None
    lag_s: float | None = None
    mru_noise_angle_rad: tuple | np.ndarray | None = None
    mru_noise_position_m: tuple | np.ndarray | None = None
    mru_bias_angle_rad: tuple | np.ndarray | None = None
    mru_bias_position_m: tuple | np.ndarray | None = None
    mru_noise_correlation_s: float | None = None

    def __post_init__(self):
        for name in ("noise_position_m", "noise_angle_rad", "delay_s"):
            check_number(getattr(self, name), f"sensor {name}", minimum=0.0)
        for name in _IMU_FIELDS:
            if getattr(self, name) is not None:
                check_number(getattr(self, name), f"sensor {name}", minimum=0.0)
        check_int(self.seed, "sensor seed", minimum=0)
        if self.source is not None:
            check_choice(self.source, SENSOR_SOURCES, "sensor source")
        if self.rate_hz is not None:
            if self.kind not in RATED_SOURCES:
                raise ConfigurationError(f"rate_hz applies to the 'direct' and 'mru' sensor sources, not {self.kind!r}")
            check_number(self.rate_hz, "sensor rate_hz", positive=True)
        if self.kind != "base_imu" and any(getattr(self, f) is not None for f in _IMU_FIELDS):
            raise ConfigurationError(f"IMU parameters apply to the 'base_imu' sensor source, not {self.kind!r}")
        if self.kind != "mru" and any(getattr(self, f) is not None for f in ("lag_s", "mru_noise_correlation_s",
                                                                      *_MRU_VECTORS)):
            raise ConfigurationError(f"MRU parameters apply to the 'mru' sensor source, not {self.kind!r}")
        if self.kind == "mru" and self.noisy:  # the tool's own noise: an MRU reads the deck, not the tool
            raise ConfigurationError("noise_position_m and noise_angle_rad are a tool sensor's noise; an MRU's is "
                                     "mru_noise_position_m and mru_noise_angle_rad, per axis")
        for name in ("lag_s", "mru_noise_correlation_s"):
            if getattr(self, name) is not None:
                check_number(getattr(self, name), f"sensor {name}", minimum=0.0)
        for name in _MRU_VECTORS:
            if getattr(self, name) is not None:
                object.__setattr__(self, name, check_axes(getattr(self, name), f"sensor {name}"))

    @classmethod
    def laser_tracker(cls, seed: int = 0) -> "SensorModel":
        """A 6-DoF laser tracker on the tool (typical published figures for the class, e.g. a
        Leica AT960 with a T-Mac probe: up to 1 kHz, ±15 µm + 6 µm/m, ±0.01°): 1 kHz, 2 ms
        latency, 20 µm and 5·10⁻⁵ rad (0.003°) white noise per axis (1σ).

        Parameters
        ----------
        seed : int
            Noise seed (≥ 0).

        Returns
        -------
        SensorModel
        """
        return cls(source="direct", rate_hz=1000.0, delay_s=0.002, noise_position_m=20e-6, noise_angle_rad=5e-5,
                   seed=seed)

    @classmethod
    def camera(cls, seed: int = 0) -> "SensorModel":
        """An optical motion-capture system tracking the tool (typical of the class, e.g. Vicon /
        OptiTrack: 100–250 Hz, sub-millimetre): 120 Hz, 10 ms latency, 0.2 mm and 10⁻³ rad
        (0.06°) white noise per axis (1σ).

        Parameters
        ----------
        seed : int
            Noise seed (≥ 0).

        Returns
        -------
        SensorModel
        """
        return cls(source="direct", rate_hz=120.0, delay_s=0.010, noise_position_m=2e-4, noise_angle_rad=1e-3,
                   seed=seed)

    @classmethod
    def base_imu_tactical(cls, seed: int = 0) -> "SensorModel":
        """A tactical-grade MEMS IMU on the base with the arm encoders (figures of the class, e.g.
        an ADIS16495: gyro bias instability 0.8°/h, angle random walk 0.1°/√h, accelerometer
        bias 3.2 µg, velocity random walk 0.008 m/s/√h; here the bias left after calibration is
        taken as 1°/h and 30 µg): b_g = 4.8·10⁻⁶ rad/s, ARW 2.9·10⁻⁵ rad/√s, b_a = 3·10⁻⁴ m/s²,
        VRW 1.3·10⁻⁴ m/s/√s.

        Parameters
        ----------
        seed : int
            Seed of the bias draw and the noise (≥ 0).

        Returns
        -------
        SensorModel
        """
        return cls(source="base_imu", gyro_bias_rad_s=4.8e-6, gyro_noise_rad_sqrt_s=2.9e-5, accel_bias_m_s2=3e-4,
                   accel_noise_m_s_sqrt_s=1.3e-4, seed=seed)

    @classmethod
    def mru(cls, preset: str = "mru5", seed: int = 0) -> "SensorModel":
        """A motion reference unit on the deck with the arm encoders, from a datasheet: ``"mru5"``
        (Kongsberg Seatex MRU 5: roll and pitch 0.02°, heave 5 cm, 200 Hz), ``"mru5plus"`` (MRU 5+:
        0.01°) or ``"mru3"`` (MRU 3: 0.08°), per Kongsberg Seatex's "5th generation MRU products"
        (2013). Yaw, surge and sway noise, the bias, the 5 ms lag and the noise's 2 s correlation
        time are assumptions, stated in [`inertial_dr.sim.mru`][inertial_dr.sim.mru].

        Parameters
        ----------
        preset : str
            A key of [`MRU_PRESETS`][inertial_dr.sim.mru.MRU_PRESETS].
        seed : int
            Seed of the bias draw and the noise (≥ 0).

        Returns
        -------
        SensorModel

        Raises
        ------
        ConfigurationError
            An unknown preset.
        """
        return cls(source="mru", seed=seed, **preset_fields(preset))

    @property
    def kind(self) -> str:
        """The source's name: ``source``, or ``"standin"`` when it is None."""
        return "standin" if self.source is None else self.source

    def imu(self, name: str) -> float:
        """An IMU option's value (0 when None).

        Parameters
        ----------
        name : str
            One of the ``gyro_*`` / ``accel_*`` fields.

        Returns
        -------
        float
        """
        value = getattr(self, name)
        return 0.0 if value is None else float(value)

    @property
    def noisy(self) -> bool:
        """Whether any white noise is set (position or angle > 0)."""
        return self.noise_position_m > 0 or self.noise_angle_rad > 0

    @property
    def own_rate(self) -> bool:
        """Whether the sensor samples at its own rate (a task of the schedule) rather than at the
        sensor ticks."""
        return self.kind in RATED_SOURCES and self.rate_hz is not None

    def tasks(self) -> tuple[PeriodicTask, ...]:
        """The sensor's own periodic tasks: a direct sensor or an MRU at its own rate samples the
        tool or the deck at k / rate_hz (a [`SAMPLE_TASK`][inertial_dr.sim.sensor.SAMPLE_TASK]);
        the others none.

        Returns
        -------
        tuple of PeriodicTask
        """
        return (PeriodicTask(SAMPLE_TASK, 1.0 / self.rate_hz),) if self.own_rate else ()

    @property
    def needs_mount_pose(self) -> bool:
        """Whether ``EndPointSensor.read`` needs the mount pose ``T_0_m`` (the base-IMU and MRU sources)."""
        return self.kind in ("base_imu", "mru")

    def mru_vector(self, name: str) -> np.ndarray:
        """An MRU vector option's value (zeros when None).

        Parameters
        ----------
        name : str
            One of the ``mru_*`` fields.

        Returns
        -------
        numpy.ndarray, shape (3,)
        """
        value = getattr(self, name)
        return np.zeros(3) if value is None else np.array(value, dtype=float)

    def delay_samples(self, base_dt_s: float, sensor_ticks: int) -> int:
        """How many sensor samples back the law's reading is: ⌈delay / sensor period⌉, the delay
        rounded to whole base ticks.

        Parameters
        ----------
        base_dt_s : float
            The schedule's base tick, s.
        sensor_ticks : int
            The sensor period in base ticks.

        Returns
        -------
        int
        """
        delay_ticks = int(round(self.delay_s / base_dt_s))
        return -(-delay_ticks // sensor_ticks)

    def describe(self) -> dict:
        """The model as plain data; source options only for a source other than the stand-in.

        Returns
        -------
        dict
        """
        out = {"noise_position_m": self.noise_position_m, "noise_angle_rad": self.noise_angle_rad,
               "delay_s": self.delay_s, "seed": self.seed}
        if self.kind != "standin":
            out["source"] = self.kind
        if self.kind in RATED_SOURCES:
            out["rate_hz"] = self.rate_hz
        if self.kind == "base_imu":
            out.update({f: self.imu(f) for f in _IMU_FIELDS})
        if self.kind == "mru":
            out["lag_s"] = 0.0 if self.lag_s is None else float(self.lag_s)
            out["mru_noise_correlation_s"] = float(self.mru_noise_correlation_s or 0.0)
            out.update({f: self.mru_vector(f).tolist() for f in _MRU_VECTORS})
        return out


class EndPointSensor:
    """A running sensor: ``read(T_true)`` at each sensor tick returns what the law sees.

    Parameters
    ----------
    model : SensorModel
    T_initial : ndarray, shape (4, 4)
        What the law sees until the first (delayed) reading arrives.
    base_dt_s : float
        The schedule's base tick, s.
    sensor_ticks : int
        The sensor task's period in base ticks (``read`` is called once per period).
    """

    def __init__(self, model: SensorModel, T_initial: np.ndarray, base_dt_s: float, sensor_ticks: int):
        self.model = model
        self._rng = np.random.default_rng(model.seed)
        # a sensor at its own rate delays each sample by delay_s itself (``sample``)
        self._delay = 0 if model.own_rate else model.delay_samples(base_dt_s, sensor_ticks)
        self._arriving: deque[tuple[float, np.ndarray]] = deque()  # own samples: (arrival, pose)
        # readings in flight, oldest first: only those taken so far (memory grows with the run, not
        # with the delay); until the first reading arrives the law sees T_initial
        self._line: deque[np.ndarray] = deque()
        self._initial = T_initial.copy()
        self._period_s = base_dt_s * sensor_ticks
        self._k = 0  # readings so far
        self._held = T_initial.copy()  # the newest own sample arrived (an MRU's: its output, shape (6,))
        if model.kind == "base_imu":
            self._imu = _StrapdownError(model, self._rng, self._period_s)
        if model.kind == "mru":
            v = model.mru_vector
            self._mru = MotionReference(np.r_[v("mru_noise_angle_rad"), v("mru_noise_position_m")],
                                        np.r_[v("mru_bias_angle_rad"), v("mru_bias_position_m")],
                                        0.0 if model.lag_s is None else model.lag_s, self._rng,
                                        float(model.mru_noise_correlation_s or 0.0))

    def sample(self, T_true: np.ndarray, t: float, T_0_m: np.ndarray | None = None) -> None:
        """Take one of the sensor's own samples (its [`SAMPLE_TASK`][inertial_dr.sim.sensor.SAMPLE_TASK]), arriving at
        ``t + delay_s``: a direct sensor's of the tool, an MRU's of the deck.

        Parameters
        ----------
        T_true : ndarray, shape (4, 4)
            The true tool pose at ``t``.
        t : float
            s.
        T_0_m : ndarray, shape (4, 4), optional
            The true mount pose at ``t`` (an MRU's only).

        Raises
        ------
        ConfigurationError
            An MRU sampled without the mount pose.
        """
        self._arriving.append((t + self.model.delay_s, np.array(self._reading(T_true, t, T_0_m), dtype=float)))

    def _reading(self, T_true: np.ndarray, t: float, T_0_m: np.ndarray | None = None) -> np.ndarray:
        """One sample: an MRU's output (shape (6,)), or the tool pose with the sensor's noise."""
        if self.model.kind == "mru":
            return self._mru.sample(self._mount(T_0_m), t)
        return self._noisy(T_true) if self.model.noisy else T_true

    def read(self, T_true: np.ndarray, T_0_m: np.ndarray | None = None, t: float = 0.0) -> np.ndarray:
        """What the law sees at this sensor tick.

        Parameters
        ----------
        T_true : ndarray, shape (4, 4)
            The true tool pose now.
        T_0_m : ndarray, shape (4, 4), optional
            The true mount pose now (needed by the ``"base_imu"`` and ``"mru"`` sources only).
        t : float
            Now, s (a sensor at its own rate: the newest sample arrived by then).

        Returns
        -------
        ndarray, shape (4, 4)

        Raises
        ------
        ConfigurationError
            A base-IMU or MRU sensor read without the mount pose.
        """
        source = self.model.kind
        if source in ("standin", "direct"):
            reading = self._newest_arrived(t) if self.model.own_rate else self._reading(T_true, t)
        elif source == "base_imu":
            dphi, dp = self._imu.step(self._k * self._period_s)
            reading = carried(T_true, self._mount(T_0_m), pin.exp3(dphi), dp)
        else:
            T_0_m = self._mount(T_0_m)
            own = self.model.own_rate  # else a sample at each sensor tick, k periods in
            out = self._newest_arrived(t) if own else self._reading(T_true, self._k * self._period_s, T_0_m)
            # a pose: no MRU sample has arrived yet, the law sees the initial pose
            reading = out.copy() if out.ndim == 2 else carried(T_true, T_0_m, *self._mru.error(out, T_0_m))
        self._k += 1
        if not self._delay:
            return reading
        self._line.append(reading.copy())
        return self._line.popleft() if len(self._line) > self._delay else self._initial.copy()

    def _newest_arrived(self, t: float) -> np.ndarray:
        arriving = self._arriving
        while arriving and arriving[0][0] <= t + 1e-12:
            self._held = arriving.popleft()[1]
        return self._held

    def _mount(self, T_0_m: np.ndarray | None) -> np.ndarray:
        if T_0_m is None:
            raise ConfigurationError(f"the {self.model.kind} sensor needs the mount pose T_0_m at each reading; "
                                     "this loop passes only the tool pose")
        return T_0_m

    def _noisy(self, T: np.ndarray) -> np.ndarray:
        out = T.copy()
        out[:3, 3] += self._rng.normal(0.0, self.model.noise_position_m, 3)
        if self.model.noise_angle_rad > 0:
            out[:3, :3] = pin.exp3(self._rng.normal(0.0, self.model.noise_angle_rad, 3)) @ T[:3, :3]
        return out


def carried(T_true: np.ndarray, T_0_m: np.ndarray, dR: np.ndarray, dp: np.ndarray) -> np.ndarray:
    """T̂_0_E = T̂_0_m · T_m_E: the tool pose seen through a measured mount pose T̂_0_m, off the true
    T_0_m by the rotation dR (world frame, about the mount) and the translation dp, with the arm's
    part T_m_E = T_0_m⁻¹ T_true exact (encoders and kinematics).

    Parameters
    ----------
    T_true, T_0_m : numpy.ndarray, shape (4, 4)
        The true tool and mount poses.
    dR : numpy.ndarray, shape (3, 3)
        T̂_0_m's rotation times T_0_m's transposed.
    dp : numpy.ndarray, shape (3,)
        T̂_0_m's position minus T_0_m's, m.

    Returns
    -------
    numpy.ndarray, shape (4, 4)
        Rotation dR R_E, position p_E + (dR − I)(p_E − p_m) + dp (= p_m + dp + dR (p_E − p_m),
        written so that a zero error returns ``T_true`` bit for bit).
    """
    out = np.array(T_true, dtype=float)
    p_E = T_true[:3, 3]
    out[:3, :3] = dR @ T_true[:3, :3]
    out[:3, 3] = p_E + (dR - np.eye(3)) @ (p_E - T_0_m[:3, 3]) + dp
    return out


class _StrapdownError:
    """The base pose error of an unaided strapdown IMU at the sensor's sample times: attitude
    δφ(t) = b_g t + Σ w_g √Δt, position δp(t) = ½ b_a t² + Σ v Δt with v = Σ w_a √Δt."""

    def __init__(self, model: SensorModel, rng: np.random.Generator, period_s: float):
        self._m, self._rng, self._dt = model, rng, period_s
        self.bias_gyro = rng.normal(0.0, 1.0, 3) * model.imu("gyro_bias_rad_s")
        self.bias_accel = rng.normal(0.0, 1.0, 3) * model.imu("accel_bias_m_s2")
        self._walk_angle = np.zeros(3)
        self._walk_velocity = np.zeros(3)
        self._walk_position = np.zeros(3)

    def step(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(δφ, δp) at time t (called once per sensor tick, in order; zero at t = 0)."""
        if t > 0:
            root = np.sqrt(self._dt)
            self._walk_angle += self._rng.normal(0.0, 1.0, 3) * (self._m.imu("gyro_noise_rad_sqrt_s") * root)
            self._walk_position += self._walk_velocity * self._dt
            self._walk_velocity += self._rng.normal(0.0, 1.0, 3) * (self._m.imu("accel_noise_m_s_sqrt_s") * root)
        return self.bias_gyro * t + self._walk_angle, 0.5 * self.bias_accel * t * t + self._walk_position

"""A motion reference unit (MRU): the deck's pose as a ship's motion sensor reports it.

The MRU reads the deck (mount) frame's six coordinates c = [roll, pitch, yaw, x, y, z]: the
Z-Y-X Euler angles of its rotation, R = Rz(yaw) Ry(pitch) Rx(roll) (rad), and the position of the
point it reports (the arm's mount, the MRU's monitoring point; surge, sway and heave, m). Per axis,
at the MRU's own output instants t_k = k / rate (a periodic task of the schedule, as a direct
sensor's samples: [`SensorModel.tasks`][inertial_dr.sim.sensor.SensorModel.tasks]; at every sensor
tick when it has no rate of its own):

    τ ẏ = c − y,   y(0) = c(0),   the input c linear between two samples,
    ĉ_k = y(t_k) + b + n_k,        b ~ N(0, bias²) once per run,  n_k ~ N(0, noise²),
    n_k = φ_k n_{k−1} + √(1 − φ_k²) noise w_k,   φ_k = exp(−(t_k − t_{k−1}) / τ_n),   w_k ~ N(0, 1),

the lag advanced exactly from one sample to the next
([`lag_weights`][inertial_dr.sim.mru.lag_weights]): a ramp of the deck comes out of it as the
closed form a (t − τ (1 − e^{−t/τ})) to rounding. At its own rate each sample arrives
``delay_s`` after its instant, and each sensor tick reads the newest arrived, composed with the
arm's encoders, which stay current at every tick (without a rate of its own, the whole reading is
delayed, as the stand-in's). The noise is added after the lag, so the stated figure is the RMS of the
output's error, which is what a datasheet quotes. The noise is a first-order Gauss–Markov
process of correlation time τ_n, sampled exactly at the output instants (its RMS is ``noise``
whatever the instants; n_0 is drawn from that stationary law); τ_n = 0 is white noise, a fresh
draw per sample.

**Why the noise is slow.** An MRU's heave is its accelerometers integrated twice and high-pass
filtered at periods longer than the waves': its error is smooth, at and below wave frequencies,
not a jitter from one 5 ms sample to the next. The difference decides what reaches the tool. The
loop filters a white error (the servos do not follow a 200 Hz jitter), but it follows a slow one,
so the tool moves by the error itself. UR5, DLS, Hs 1 m, Tp 8 s, head seas, one 120 s record
through the MRU 5 figures, the position error of the tool after the ramp:

| noise | RMS | p95 | within 5 cm |
|---|---|---|---|
| perfect sensor | 0.35 cm | 0.59 cm | 100 % |
| white (τ_n = 0) | 1.87 cm | 3.03 cm | 100 % |
| slow, τ_n = 0.5 / 2 / 8 s | 9.45 / 9.38 / 9.13 cm | 16.0 / 15.3 / 14.1 cm | 17 / 14 / 15 % |
| slow, τ_n = 2 s, heave alone (surge and sway exact) | 6.13 cm | 11.5 cm | 53 % |

So a sensor whose position error is 5 cm RMS cannot hold the tool within 5 cm, whatever the arm:
once the noise is slow, its correlation time hardly matters (0.5–8 s above), and its RMS sets
the floor.

**Why a first-order lag and not a delay.** An MRU's output comes from its Kalman (or
complementary) filter; well inside its bandwidth, the filter's effect on the motion is a phase
lag that grows with frequency, ωτ — the same as a delay τ at wave frequencies (at Tp = 8 s and
τ = 5 ms, 0.2° of phase) — but it also rolls off above 1/τ, as a filter does and a delay does
not. It keeps one state per axis where a delay line holds every sample in flight, and its
response has a closed form. The latency of each output sample stays available as the sensor's
``delay_s``. τ = 0 is no lag (y = c to the bit).

**Presets** ([`MRU_PRESETS`][inertial_dr.sim.mru.MRU_PRESETS]): the figures Kongsberg Seatex gives
for its fifth-generation MRUs (product overview "5th generation MRU products", Kongsberg Seatex,
2013): roll and pitch accuracy 0.01° (MRU 5+), 0.02° (MRU 5), 0.08° (MRU 3); heave 5 cm for each
(the datasheets: 5 cm or 5 % of the heave, whichever is greater); output data rate 200 Hz. SBG
Systems' Apogee hardware manual (APOGEEHM.1.5, Sec. 2.3.2.1) gives the same real-time heave
accuracy, 5 cm or 5 %. What the sources do not give is assumed, and said so:

* *Heave's 5 %* is dropped: a fixed 5 cm (1σ) stands for it; the fixed figure is the greater
  while the heave amplitude is below 1 m (5 % of 1 m is 5 cm).
* *Yaw*: no figure (an MRU takes heading from an external gyrocompass); assumed equal to the roll
  and pitch figure, the wave-frequency yaw being measured by the same gyros.
* *Surge and sway*: no figure; assumed equal to heave's 5 cm, the same double integration of
  the accelerometers (SBG's knowledge base warns that surge and sway are meaningful only near
  static conditions, so this is if anything optimistic).
* *Bias*: roll, pitch and yaw 1σ equal to the roll and pitch figure (a residual mounting
  misalignment); none on surge, sway and heave, which an MRU high-pass filters to zero mean
  (SBG's knowledge base: they return to zero in static conditions).
* *Lag*: τ = 5 ms, one output period at 200 Hz; no latency figure was at hand.
* *The noise's correlation time*: τ_n = 2 s (``PRESET_CORRELATION_S``), about 1/ω at wave
  periods of 6–12 s; the datasheets give the error's size, not its spectrum. The table above
  shows that the tool's error hardly depends on it between 0.5 and 8 s. White noise
  (``mru_noise_correlation_s=0``) is the optimistic reading for the tool, not the pessimistic one.
"""

from __future__ import annotations

import math

import numpy as np

from inertial_dr.bases.ship import euler_zyx
from inertial_dr.core.checks import check_vector
from inertial_dr.core.errors import ConfigurationError, ShapeError

#: The deck coordinates an MRU reports, in the order of its noise and bias vectors: angles first.
MRU_AXES = ("roll", "pitch", "yaw", "surge", "sway", "heave")
#: The assumed lag of every preset, s (module note: no latency figure was at hand).
PRESET_LAG_S = 0.005
#: The assumed correlation time of every preset's noise, s (module note: slow, as a heave
#: filter's error is; the datasheets give no spectrum).
PRESET_CORRELATION_S = 2.0
#: The presets' datasheet figures (module note): roll and pitch accuracy (deg, 1σ), heave
#: accuracy (m, 1σ), output data rate (Hz). Yaw, surge, sway, bias and lag are assumptions.
MRU_PRESETS = {
    "mru5": {"label": "Kongsberg Seatex MRU 5", "roll_pitch_deg": 0.02, "heave_m": 0.05, "rate_hz": 200.0},
    "mru5plus": {"label": "Kongsberg Seatex MRU 5+", "roll_pitch_deg": 0.01, "heave_m": 0.05, "rate_hz": 200.0},
    "mru3": {"label": "Kongsberg Seatex MRU 3", "roll_pitch_deg": 0.08, "heave_m": 0.05, "rate_hz": 200.0},
}


def preset_fields(name: str) -> dict:
    """A preset's sensor fields in SI units: the datasheet figures and the assumptions of the
    module note.

    Parameters
    ----------
    name : str
        A key of [`MRU_PRESETS`][inertial_dr.sim.mru.MRU_PRESETS].

    Returns
    -------
    dict
        ``rate_hz``, ``lag_s`` and the four ``mru_*`` vectors of
        [`SensorModel`][inertial_dr.sim.sensor.SensorModel].

    Raises
    ------
    ConfigurationError
        An unknown preset.
    """
    if name not in MRU_PRESETS:
        raise ConfigurationError(f"MRU preset must be one of {', '.join(MRU_PRESETS)}, got {name!r}")
    sheet = MRU_PRESETS[name]
    angle = math.radians(sheet["roll_pitch_deg"])
    return {"rate_hz": sheet["rate_hz"], "lag_s": PRESET_LAG_S,
            "mru_noise_angle_rad": (angle,) * 3, "mru_noise_position_m": (sheet["heave_m"],) * 3,
            "mru_bias_angle_rad": (angle,) * 3, "mru_bias_position_m": (0.0,) * 3,
            "mru_noise_correlation_s": PRESET_CORRELATION_S}


def preset_summary(name: str) -> str:
    """A preset in one line: the unit, its datasheet figures and what is assumed.

    Parameters
    ----------
    name : str
        A key of [`MRU_PRESETS`][inertial_dr.sim.mru.MRU_PRESETS].

    Returns
    -------
    str

    Raises
    ------
    ConfigurationError
        An unknown preset.
    """
    preset_fields(name)  # an unknown name is refused with the one message
    sheet = MRU_PRESETS[name]
    return (f"{sheet['label']} (datasheet: roll and pitch {sheet['roll_pitch_deg']:g}°, heave "
            f"{100 * sheet['heave_m']:g} cm, {sheet['rate_hz']:g} Hz; assumed: yaw {sheet['roll_pitch_deg']:g}°, "
            f"surge and sway {100 * sheet['heave_m']:g} cm, angle bias {sheet['roll_pitch_deg']:g}° (1σ, once per "
            f"record), a {1000 * PRESET_LAG_S:g} ms first-order lag, noise correlated over {PRESET_CORRELATION_S:g} s)")


def check_axes(value, name: str) -> tuple:
    """Three finite numbers ≥ 0 (one per axis), as a tuple of floats.

    Parameters
    ----------
    value : array_like, shape (3,)
    name : str
        For the message.

    Returns
    -------
    tuple of float

    Raises
    ------
    ConfigurationError
        Not three finite numbers, or a negative one.
    """
    try:
        arr = check_vector(value, 3, name)
    except ShapeError as exc:
        raise ConfigurationError(str(exc)) from None
    if (arr < 0).any():
        raise ConfigurationError(f"{name} must be >= 0 on every axis, got [{', '.join(f'{v:g}' for v in arr)}]")
    return tuple(float(v) for v in arr)


def deck_angles(R: np.ndarray) -> np.ndarray:
    """[roll, pitch, yaw] of R = Rz(yaw) Ry(pitch) Rx(roll) (pitch within ±90°).

    Parameters
    ----------
    R : numpy.ndarray, shape (3, 3)

    Returns
    -------
    numpy.ndarray, shape (3,)
        rad.
    """
    return np.array([math.atan2(R[2, 1], R[2, 2]), math.asin(min(1.0, max(-1.0, -R[2, 0]))),
                     math.atan2(R[1, 0], R[0, 0])])


class MotionReference:
    """A running MRU (module note): call [`sample`][inertial_dr.sim.mru.MotionReference.sample] at
    each of its output instants, in order; [`error`][inertial_dr.sim.mru.MotionReference.error]
    turns a held output into the deck reading's error against the true pose.

    Parameters
    ----------
    noise, bias : array_like, shape (6,)
        1σ per axis of [`MRU_AXES`][inertial_dr.sim.mru.MRU_AXES] (rad, rad, rad, m, m, m).
    lag_s : float
        The first-order lag τ, s (0: none).
    rng : numpy.random.Generator
        The run's generator: the bias is drawn from it here, the noise at each output sample.
    correlation_s : float
        The noise's correlation time τ_n, s (0: white).
    """

    def __init__(self, noise, bias, lag_s: float, rng: np.random.Generator, correlation_s: float = 0.0):
        self._noise = np.asarray(noise, dtype=float)
        self._rng = rng
        self._tau = float(lag_s)
        self._tau_n = float(correlation_s)
        self.bias = rng.standard_normal(6) * np.asarray(bias, dtype=float)
        self._lagged: np.ndarray | None = None  # y at the previous sample
        self._input: np.ndarray | None = None  # c at the previous sample
        self._n: np.ndarray | None = None  # the noise at the previous sample
        self._t = 0.0

    def sample(self, T_0_m: np.ndarray, t: float) -> np.ndarray:
        """One output sample: the lag filter advanced from the previous sample to ``t``, then the
        bias and the noise (a fresh draw, or its Gauss–Markov step from the previous sample).

        Parameters
        ----------
        T_0_m : numpy.ndarray, shape (4, 4)
            The deck's true pose at ``t``.
        t : float
            The sample's instant, s (after the previous one's).

        Returns
        -------
        numpy.ndarray, shape (6,)
            ĉ, the output [roll, pitch, yaw, x, y, z] (rad, m).
        """
        c = np.concatenate([deck_angles(T_0_m[:3, :3]), T_0_m[:3, 3]])
        first = self._lagged is None
        if first or self._tau == 0.0:
            self._lagged = c
        elif t > self._t:  # else two samples at one tick of a tick scheme: the filter stays
            beta, now, then = lag_weights(t - self._t, self._tau)
            self._lagged = beta * self._lagged + now * c + then * self._input
        fresh = self._rng.standard_normal(6) * self._noise
        if first or self._tau_n == 0.0:
            self._n = fresh
        else:  # the exact Gauss–Markov step over the interval: the RMS stays ``noise``
            phi = math.exp(-(t - self._t) / self._tau_n)
            self._n = phi * self._n + math.sqrt(1.0 - phi * phi) * fresh
        self._input, self._t = c, t
        return self._lagged + self.bias + self._n

    @staticmethod
    def error(reading: np.ndarray, T_0_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A held output's error against the deck's true pose now.

        Parameters
        ----------
        reading : numpy.ndarray, shape (6,)
            An output of [`sample`][inertial_dr.sim.mru.MotionReference.sample].
        T_0_m : numpy.ndarray, shape (4, 4)
            The deck's true pose now.

        Returns
        -------
        dR : numpy.ndarray, shape (3, 3)
            R(ĉ's angles) R_0_mᵀ, the reading's rotation error in the world frame (exactly the
            identity when the reading's angles are the true ones, so a perfect MRU reads the
            deck bit for bit).
        dp : numpy.ndarray, shape (3,)
            The reading's position minus the true one, m.
        """
        angles = deck_angles(T_0_m[:3, :3])
        if (reading[:3] - angles).any():
            roll, pitch, yaw = reading[:3]
            dR = euler_zyx(yaw, pitch, roll) @ T_0_m[:3, :3].T
        else:
            dR = np.eye(3)
        return dR, reading[3:] - T_0_m[:3, 3]


def lag_weights(interval_s: float, lag_s: float) -> tuple[float, float, float]:
    """The weights of the input now and at the previous sample in the first-order lag's update
    y_k = β y_{k−1} + a c_k + b c_{k−1}, β = e^{−Δ/τ}, exact for an input linear between the two
    samples: a = 1 − τ (1 − β) / Δ, b = τ (1 − β) / Δ − β.

    Parameters
    ----------
    interval_s : float
        Δ, the time since the previous sample, s (> 0).
    lag_s : float
        τ, s (> 0).

    Returns
    -------
    beta, a, b : float
    """
    beta = math.exp(-interval_s / lag_s)
    spread = lag_s * -math.expm1(-interval_s / lag_s) / interval_s  # τ (1 − β) / Δ, accurate for small Δ / τ
    return beta, 1.0 - spread, spread - beta

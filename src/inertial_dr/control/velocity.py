"""Joint velocity estimators for the servo (the report's future-research item 3: "the limiting
factor ... appears to be velocity noise, which arises from backward differencing the joint
positions. This noise could be reduced by Kalman filtering or by directly measuring the joint
velocities with tachometers").

* [`BackwardDifference`][inertial_dr.control.velocity.BackwardDifference] — the report's estimator: v_raw = Δθ/T through a first-order
  low-pass filter, v_f += a (v_raw − v_f), a = 1 − exp(−2π f_c T) (the recurrence of
  [`pid_step`][inertial_dr.control.servo.pid_step], which the servo runs itself by default);
* [`KalmanVelocity`][inertial_dr.control.velocity.KalmanVelocity] — a steady-state Kalman filter per joint on a constant-acceleration
  model (state [θ, θ̇, θ̈], white jerk of spectral density q, measurement θ with the encoder's
  quantisation noise r = Δ²/12); the gain solves the discrete algebraic Riccati equation once;
* [`Tachometer`][inertial_dr.control.velocity.Tachometer] — ideal measured velocity (the loop must pass the true joint rates).

[`noise_and_lag`][inertial_dr.control.velocity.noise_and_lag] measures an estimator's velocity-noise RMS and phase lag on quantised
encoder readings of a sinusoid.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import scipy.linalg

from inertial_dr.core.checks import check_choice, check_int, check_number
from inertial_dr.core.errors import ConfigurationError

#: q of each Kalman model matched to the report's filter's lag at 5 Hz (14.4°; see KalmanVelocity).
LAG_MATCHED_PSD = {"constant_acceleration": 0.197, "constant_velocity": 1.65e-3}
#: Encoder resolution the measurements assume, rad per count: ≈ 10⁴ counts/rad, the order of
#: the PUMA 560's joint encoders (1000-count motor encoders through 53–76:1 gear trains).
ENCODER_RESOLUTION_RAD = 1e-4


class RunningEstimator(ABC):
    """An estimator's state over ``n`` joints; ``update`` once per servo period."""

    @abstractmethod
    def update(self, dq: np.ndarray, v_true: np.ndarray | None = None) -> np.ndarray:
        """The velocity estimate after one servo period.

        Parameters
        ----------
        dq : numpy.ndarray, shape (n,)
            The joints' motion over the period (tangent), rad or m.
        v_true : numpy.ndarray, shape (n,), optional
            The true joint rates (read by the tachometer only).

        Returns
        -------
        numpy.ndarray, shape (n,)
            rad/s (m/s for a prismatic joint).
        """


@dataclass(frozen=True)
class VelocityEstimator(ABC):
    """An estimator's configuration; [`start`][inertial_dr.control.velocity.VelocityEstimator.start] makes its running state."""

    name: ClassVar[str] = ""
    #: whether ``update`` needs the true joint rates
    needs_true_velocity: ClassVar[bool] = False

    @abstractmethod
    def start(self, period_s: float, filter_hz: np.ndarray) -> RunningEstimator:
        """Running state at rest for joints whose servo filters are at ``filter_hz``.

        Parameters
        ----------
        period_s : float
            Servo period, s (``update`` runs once per period).
        filter_hz : numpy.ndarray, shape (n,)
            The servo's velocity-filter corners, Hz (used by the backward difference only).

        Returns
        -------
        RunningEstimator
        """

    def describe(self) -> dict:
        """JSON-safe description (``name``, plus the estimator's options).

        Returns
        -------
        dict
        """
        return {"name": self.name}


@dataclass(frozen=True)
class BackwardDifference(VelocityEstimator):
    """The report's backward difference through a first-order filter at the servo's f_c."""

    name: ClassVar[str] = "backward_difference"

    def start(self, period_s, filter_hz):
        return _RunningBackwardDifference(period_s, filter_hz)


class _RunningBackwardDifference(RunningEstimator):
    def __init__(self, period_s, filter_hz):
        a = 1.0 - np.exp(-2 * math.pi * np.asarray(filter_hz, dtype=float) * period_s)
        self._keep, self._gain = 1.0 - a, a / period_s
        self.velocity = np.zeros(np.size(filter_hz))

    def update(self, dq, v_true=None):
        self.velocity = self._keep * self.velocity + self._gain * dq
        return self.velocity


def kinematic_model(period_s: float, order: int, psd: float) -> tuple[np.ndarray, np.ndarray]:
    """(F, Q) of the kinematic model of ``order`` states sampled at T, driven by white noise of
    PSD q in its highest derivative. Exact discretisation: Q = ∫₀ᵀ e^{As} G q Gᵀ e^{Aᵀs} ds
    (Bar-Shalom, Li & Kirubarajan 2001, Sections 6.2–6.3).

    Parameters
    ----------
    period_s : float
        Sample period T, s.
    order : int
        2: constant velocity (q in rad²/s³); 3: constant acceleration (white jerk, rad²/s⁵).
    psd : float
        Spectral density q.

    Returns
    -------
    F : numpy.ndarray, shape (order, order)
        State transition.
    Q : numpy.ndarray, shape (order, order)
        Process noise covariance.
    """
    T = period_s
    F = np.array([[T**(j - i) / math.factorial(j - i) if j >= i else 0.0 for j in range(order)] for i in range(order)])
    # entry (i, j) of Q: q T^(2n−1−i−j) / ((n−1−i)! (n−1−j)! (2n−1−i−j)), n = order
    n = order
    Q = np.array([[psd * T**(2 * n - 1 - i - j) / (math.factorial(n - 1 - i) * math.factorial(n - 1 - j)
                                                    * (2 * n - 1 - i - j)) for j in range(n)] for i in range(n)])
    return F, Q


def steady_state_gain(F: np.ndarray, Q: np.ndarray, r: float) -> np.ndarray:
    """The steady-state Kalman gain K for a position measurement of variance r: from the
    a-priori covariance P that solves the DARE P = F P Fᵀ − F P Hᵀ (H P Hᵀ + r)⁻¹ H P Fᵀ + Q.

    Parameters
    ----------
    F : numpy.ndarray, shape (n, n)
        State transition.
    Q : numpy.ndarray, shape (n, n)
        Process noise covariance.
    r : float
        Measurement variance, rad².

    Returns
    -------
    numpy.ndarray, shape (n,)
    """
    H = np.zeros((1, F.shape[0]))
    H[0, 0] = 1.0
    P = scipy.linalg.solve_discrete_are(F.T, H.T, Q, np.array([[r]]))
    return (P @ H.T / (H @ P @ H.T + r)).ravel()


#: Kalman models: number of states.
KALMAN_MODELS = {"constant_velocity": 2, "constant_acceleration": 3}


@dataclass(frozen=True)
class KalmanVelocity(VelocityEstimator):
    """Steady-state Kalman filter on a kinematic model, per joint.

    Parameters
    ----------
    model : str
        ``"constant_acceleration"`` (state [θ, θ̇, θ̈], white jerk) or ``"constant_velocity"``
        (state [θ, θ̇], white acceleration).
    psd : float, optional
        Spectral density q of the model's driving noise (rad²/s⁵ for constant acceleration,
        rad²/s³ for constant velocity): larger follows faster motion (less lag) with more
        noise. None: the value that, on the report's 4.5 ms servo and 10⁻⁴ rad encoders, lags
        the 5 Hz test motion of [`noise_and_lag`][inertial_dr.control.velocity.noise_and_lag] by the report's filter's 14.4°
        (``LAG_MATCHED_PSD``).
    resolution_rad : float
        Encoder resolution Δ, rad per count (measurement variance Δ²/12).
    """

    model: str = "constant_acceleration"
    psd: float | None = None
    resolution_rad: float = ENCODER_RESOLUTION_RAD
    name: ClassVar[str] = "kalman"

    def __post_init__(self):
        check_choice(self.model, KALMAN_MODELS, "Kalman model")
        if self.psd is not None:
            check_number(self.psd, "psd", positive=True)
        check_number(self.resolution_rad, "resolution_rad", positive=True)

    @property
    def driving_psd(self) -> float:
        """q: ``psd`` or the lag-matched default (rad²/s⁵ or rad²/s³)."""
        return LAG_MATCHED_PSD[self.model] if self.psd is None else self.psd

    def gain(self, period_s: float) -> np.ndarray:
        """The steady-state gain K at servo period ``period_s``.

        Parameters
        ----------
        period_s : float
            Servo period, s.

        Returns
        -------
        numpy.ndarray, shape (n_states,)
        """
        F, Q = kinematic_model(period_s, KALMAN_MODELS[self.model], self.driving_psd)
        return steady_state_gain(F, Q, self.resolution_rad**2 / 12.0)

    def start(self, period_s, filter_hz):
        return _RunningKalman(kinematic_model(period_s, KALMAN_MODELS[self.model], 0.0)[0], self.gain(period_s),
                              np.size(filter_hz))

    def describe(self) -> dict:
        """JSON-safe description: ``name``, ``model``, the ``psd`` in use and ``resolution_rad``.

        Returns
        -------
        dict
        """
        return {"name": self.name, "model": self.model, "psd": self.driving_psd, "resolution_rad": self.resolution_rad}


class _RunningKalman(RunningEstimator):
    """The filter's state per joint with its position kept relative to the measurement
    (x₀ − z), so that it stays bounded however far the joint turns."""

    def __init__(self, F, K, n):
        self._F, self._K = F, K[:, None]
        self._x = np.zeros((F.shape[0], n))  # [θ̂ − z; θ̂̇; (θ̂̈)]

    def update(self, dq, v_true=None):
        x = self._F @ self._x  # predict (F maps θ̂ − z like θ̂: its first row has a unit diagonal)
        x[0] -= dq  # the measurement moved by dq
        x -= self._K * x[0]  # innovation z − θ̂⁻ = −(θ̂⁻ − z)
        self._x = x
        return x[1].copy()


@dataclass(frozen=True)
class Tachometer(VelocityEstimator):
    """Ideal measured joint velocity (the loop passes the true rates)."""

    name: ClassVar[str] = "tachometer"
    needs_true_velocity: ClassVar[bool] = True

    def start(self, period_s, filter_hz):
        return _RunningTachometer()


class _RunningTachometer(RunningEstimator):
    def update(self, dq, v_true=None):
        if v_true is None:
            raise ConfigurationError("the tachometer needs the true joint velocities at each servo period")
        return np.array(v_true, dtype=float)


#: Estimators by name.
ESTIMATORS: dict[str, type[VelocityEstimator]] = {c.name: c for c in (BackwardDifference, KalmanVelocity, Tachometer)}


@dataclass(frozen=True)
class NoiseAndLag:
    """An estimator's response to a quantised sinusoid.

    Parameters
    ----------
    noise_rms : float
        RMS of the estimate left after the fitted sinusoid at the test frequency, rad/s.
    lag_deg : float
        Phase lag behind the true velocity, degrees.
    gain : float
        Amplitude ratio of the estimate to the true velocity.
    """

    noise_rms: float
    lag_deg: float
    gain: float


def noise_and_lag(estimator: VelocityEstimator, *, period_s: float = 0.0045, frequency_hz: float = 5.0,
                  amplitude_rad: float = 0.05, resolution_rad: float = ENCODER_RESOLUTION_RAD,
                  filter_hz: float = 20.0, duration_s: float = 20.0, settle_s: float = 1.0,
                  seed: int = 0) -> NoiseAndLag:
    """Run ``estimator`` on encoder readings round(θ(t)/Δ)·Δ of θ(t) = A sin(2π f t + φ0) + ω0 t
    (a random phase φ0 and a slow drift ω0 so that the quantisation error is not periodic) and
    fit the estimate by least squares with a constant, a ramp and the sinusoid at f.

    Parameters
    ----------
    estimator : VelocityEstimator
    period_s : float
        Servo period, s (the report's 4.5 ms).
    frequency_hz, amplitude_rad : float
        The test motion.
    resolution_rad : float
        Encoder resolution Δ; 0 for no quantisation.
    filter_hz : float
        The servo's filter corner (the report's estimator uses it).
    duration_s, settle_s : float
        Run length and the start-up discarded before the fit, s.
    seed : int

    Returns
    -------
    NoiseAndLag
    """
    for name, value in (("period_s", period_s), ("frequency_hz", frequency_hz), ("amplitude_rad", amplitude_rad),
                        ("filter_hz", filter_hz), ("duration_s", duration_s)):
        check_number(value, name, positive=True)
    check_number(resolution_rad, "resolution_rad", minimum=0.0)
    check_number(settle_s, "settle_s", minimum=0.0, maximum=0.5 * duration_s)
    check_int(seed, "seed", minimum=0)
    rng = np.random.default_rng(seed)
    w, phase0, drift = 2 * math.pi * frequency_hz, rng.uniform(0, 2 * math.pi), rng.uniform(0.01, 0.02)
    t = np.arange(int(round(duration_s / period_s)) + 1) * period_s
    theta = amplitude_rad * np.sin(w * t + phase0) + drift * t
    v_true = amplitude_rad * w * np.cos(w * t + phase0) + drift
    enc = np.round(theta / resolution_rad) * resolution_rad if resolution_rad > 0 else theta
    running = estimator.start(period_s, np.array([filter_hz]))
    est = np.empty(t.size)
    est[0] = 0.0
    for k in range(1, t.size):
        est[k] = running.update(np.array([enc[k] - enc[k - 1]]), np.array([v_true[k]]))[0]
    keep = t >= settle_s
    tk = t[keep]
    basis = np.column_stack([np.ones(tk.size), tk, np.cos(w * tk + phase0), np.sin(w * tk + phase0)])
    coef, *_ = np.linalg.lstsq(basis, est[keep], rcond=None)
    residual = est[keep] - basis @ coef
    # estimate ≈ g A w cos(w t + φ0 − lag): cos coefficient g A w cos(lag), sin coefficient g A w sin(lag)
    response = complex(coef[2], coef[3]) / (amplitude_rad * w)
    return NoiseAndLag(float(np.sqrt(np.mean(residual**2))), float(math.degrees(math.atan2(response.imag, response.real))),
                       float(abs(response)))

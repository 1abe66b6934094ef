"""The joint servo of Eq. 4.1: PID on each joint, scaled by diag M(θ), plus gravity
compensation, on a velocity estimate from backward differences through a first-order
low-pass filter. The platform servo is the same law with M = I and g = 0.

Discrete, one call per servo period T:
    v_raw = (θ_k − θ_{k−1}) / T,   v_f += a (v_raw − v_f),   a = 1 − exp(−2π f_c T)
    e = θ_d − θ_k,   I += e T,   u = K_P e + K_I I + K_D (θ̇_d − v_f)
    τ = diag(M) u + g   (arm),    τ = u   (platform)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from inertial_dr.core.errors import ConfigurationError


@dataclass(frozen=True, eq=False)
class PIDGains:
    """Per-joint gains. For the arm, ``u`` is an acceleration (it is multiplied by M_ii), so
    K_P is in s⁻², K_I in s⁻³, K_D in s⁻¹; for the platform (M = I) they are torque gains.

    Parameters
    ----------
    kp, ki, kd : float or array_like, shape (n,)
        Proportional (> 0), integral and derivative (≥ 0) gains; scalars broadcast to the
        longest.
    velocity_filter_hz : float
        Corner f_c > 0 of the velocity estimate's low-pass filter, Hz.

    Raises
    ------
    ConfigurationError
        Non-finite or negative gains, kp ≤ 0, unequal lengths, or f_c ≤ 0.
    """

    kp: np.ndarray
    ki: np.ndarray
    kd: np.ndarray
    velocity_filter_hz: float = 20.0

    def __post_init__(self):
        arrays = []
        for name in ("kp", "ki", "kd"):
            arr = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if arr.ndim != 1 or not np.all(np.isfinite(arr)):
                raise ConfigurationError(f"{name} must be a finite 1-D array, got {getattr(self, name)!r}")
            if np.any(arr < 0):
                raise ConfigurationError(f"{name} must be >= 0, got {arr}")
            arrays.append(arr)
        n = max(a.size for a in arrays)
        for name, arr in zip(("kp", "ki", "kd"), arrays):
            if arr.size not in (1, n):
                raise ConfigurationError(f"gain arrays must have equal lengths, got {[a.size for a in arrays]}")
            object.__setattr__(self, name, np.broadcast_to(arr, (n,)).copy())
        if np.any(self.kp <= 0):
            raise ConfigurationError(f"kp must be > 0 for every joint, got {self.kp}")
        fc = float(self.velocity_filter_hz)
        if not math.isfinite(fc) or fc <= 0:
            raise ConfigurationError(f"velocity_filter_hz must be > 0, got {self.velocity_filter_hz!r}")

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.kp.size

    @classmethod
    def zero(cls, n: int) -> "PIDGains":
        """Zero gains for ``n`` joints nothing drives (a prescribed or free base): the servo
        commands no torque on them. The only gains with kp = 0, which a servoed joint refuses.

        Parameters
        ----------
        n : int
            Number of joints.

        Returns
        -------
        PIDGains
        """
        gains = cls(kp=np.ones(n), ki=np.zeros(n), kd=np.zeros(n))
        object.__setattr__(gains, "kp", np.zeros(n))
        return gains

    @classmethod
    def from_bandwidth(cls, omega: float, zeta: float, n: int, integral_ratio: float = 0.2,
                       inertia=1.0, velocity_filter_hz: float = 20.0) -> "PIDGains":
        """Gains placing the continuous PD poles at ω, ζ (times ``inertia``), with an integral
        zero at ``integral_ratio``·ω.

        Parameters
        ----------
        omega : float
            Bandwidth ω, rad/s.
        zeta : float
            Damping ratio ζ.
        n : int
            Number of joints.
        integral_ratio : float
            The integral zero as a fraction of ω.
        inertia : float or array_like, shape (n,)
            Per-joint inertia the gains are scaled by (1 for an acceleration command).
        velocity_filter_hz : float
            Velocity filter corner, Hz.

        Returns
        -------
        PIDGains
        """
        inertia = np.broadcast_to(np.asarray(inertia, dtype=float), (n,))
        kp = inertia * omega**2
        return cls(kp=kp, ki=kp * integral_ratio * omega, kd=inertia * 2 * zeta * omega,
                   velocity_filter_hz=velocity_filter_hz)

    def describe(self) -> dict:
        """JSON-safe gains (lists per joint).

        Returns
        -------
        dict
        """
        return {"kp": self.kp.tolist(), "ki": self.ki.tolist(), "kd": self.kd.tolist(),
                "velocity_filter_hz": float(self.velocity_filter_hz)}

    def scaled(self, factor: float) -> "PIDGains":
        """All three gains times ``factor`` (a servo-gain scale for stability maps).

        Parameters
        ----------
        factor : float

        Returns
        -------
        PIDGains

        Raises
        ------
        ConfigurationError
            ``factor`` makes kp ≤ 0 or a gain negative or non-finite.
        """
        return PIDGains(self.kp * factor, self.ki * factor, self.kd * factor, self.velocity_filter_hz)


def servo_loop_poles(gains: PIDGains, period_s: float, inertia=1.0) -> np.ndarray:
    """Closed-loop poles (z-plane), per joint, of the discrete servo on ``inertia``·θ̈ = τ
    with the torque held over the period (zero-order hold).

    State: [θ, θ̇, θ_{k−1}, v_f, I]. With τ = inertia·u this is the decoupled loop the
    diag-M scaling aims for; the platform servo (M = I) passes its true joint inertia.

    Parameters
    ----------
    gains : PIDGains
    period_s : float
        Servo period, s.
    inertia : float or array_like, shape (n,)
        Each joint's inertia as the loop sees it.

    Returns
    -------
    numpy.ndarray of complex, shape (n, 5)
        With K_I = 0 the integrator's pole is reported at 0 (it then has no effect on the loop).
    """
    T = float(period_s)
    a = 1.0 - math.exp(-2 * math.pi * gains.velocity_filter_hz * T)
    inertia = np.broadcast_to(np.asarray(inertia, dtype=float), (gains.n,))
    poles = []
    for kp, ki, kd, m in zip(gains.kp, gains.ki, gains.kd, inertia):
        # v_f' = (1-a) v_f + (a/T)(θ - θ_prev);  I' = I - T θ;  u = -kp θ + ki I' - kd v_f'
        vf_row = np.array([a / T, 0.0, -a / T, 1 - a, 0.0])
        i_row = np.array([-T, 0.0, 0.0, 0.0, 1.0])
        u_row = -kp * np.array([1.0, 0, 0, 0, 0]) + ki * i_row - kd * vf_row
        acc = u_row / m  # θ̈ = τ/m = u/m
        A = np.zeros((5, 5))
        A[0] = np.array([1.0, T, 0, 0, 0]) + 0.5 * T**2 * acc
        A[1] = np.array([0.0, 1.0, 0, 0, 0]) + T * acc
        A[2] = [1.0, 0, 0, 0, 0]
        A[3] = vf_row
        A[4] = i_row
        if ki == 0.0:  # the integrator then feeds nothing back: drop its (uncoupled) pole at 1
            A[4, :4] = 0.0
            A[4, 4] = 0.0
        poles.append(np.linalg.eigvals(A))
    return np.array(poles)


@dataclass(frozen=True, eq=False)
class PIDCoefficients:
    """The discrete recurrence's coefficients per joint, for one servo period ``T`` (arrays
    broadcastable against the state: shape (n,) in the loop, (n, 1) over columns of a lifted
    map, (N, n) for a batch).

    Parameters
    ----------
    kp, ki, kd : numpy.ndarray
        The gains.
    keep : numpy.ndarray
        1 − a: the filter's memory.
    gain_raw : numpy.ndarray
        a / T: weight of the raw backward difference, 1/s.
    has_integral : numpy.ndarray
        1.0 where K_I > 0 (else the integral state does not exist), 0.0 elsewhere.
    T : float
        Servo period, s.
    """

    kp: np.ndarray
    ki: np.ndarray
    kd: np.ndarray
    keep: np.ndarray  # 1 − a: the filter's memory
    gain_raw: np.ndarray  # a / T: weight of the raw backward difference
    has_integral: np.ndarray  # 1.0 where K_I > 0 (else the integral state does not exist)
    T: float

    @classmethod
    def of(cls, kp, ki, kd, filter_hz, period_s: float) -> "PIDCoefficients":
        """The coefficients for gains, filter corners and a period.

        Parameters
        ----------
        kp, ki, kd : array_like, shape (n,)
            The gains.
        filter_hz : array_like, shape (n,)
            Velocity filter corners, Hz.
        period_s : float
            Servo period, s.

        Returns
        -------
        PIDCoefficients
        """
        T = float(period_s)
        a = 1.0 - np.exp(-2 * math.pi * np.asarray(filter_hz, dtype=float) * T)
        ki = np.asarray(ki, dtype=float)
        return cls(np.asarray(kp, dtype=float), ki, np.asarray(kd, dtype=float), 1.0 - a, a / T,
                   (ki > 0).astype(float), T)

    @classmethod
    def stacked(cls, members: "list[PIDCoefficients]") -> "PIDCoefficients":
        """The coefficients of several servos of one period as rows: one [`pid_step`][inertial_dr.control.servo.pid_step] then
        advances N independent servos (a batch of runs).

        Parameters
        ----------
        members : list of PIDCoefficients
            N coefficient sets of shape (n,), one period.

        Returns
        -------
        PIDCoefficients
            Arrays of shape (N, n).

        Raises
        ------
        ConfigurationError
            The members' periods differ.
        """
        if len({c.T for c in members}) != 1:
            raise ConfigurationError(f"stacked servos need one period, got {sorted({c.T for c in members})} s")
        c = {k: np.stack([getattr(m, k) for m in members]) for k in
             ("kp", "ki", "kd", "keep", "gain_raw", "has_integral")}
        return cls(**c, T=members[0].T)

    def column(self) -> "PIDCoefficients":
        """The same coefficients shaped (n, 1), to act on a stack of state columns.

        Returns
        -------
        PIDCoefficients
        """
        c = {k: getattr(self, k)[:, None] for k in ("kp", "ki", "kd", "keep", "gain_raw", "has_integral")}
        return PIDCoefficients(**c, T=self.T)


def pid_step(c: PIDCoefficients, velocity: np.ndarray, integral: np.ndarray, dq: np.ndarray, e: np.ndarray,
             qd_error: np.ndarray | None = None) -> np.ndarray:
    """One servo period of the bracket of Eq. 4.1, in place on the state.

    The same recurrence runs the simulation (on states) and the stability analysis (on the
    columns of a transition matrix): it is linear in (velocity, integral, dq, e).

    Parameters
    ----------
    c : PIDCoefficients
    velocity : numpy.ndarray
        Filtered velocity estimate v_f, updated in place.
    integral : numpy.ndarray
        Integral of the error, updated in place.
    dq : numpy.ndarray
        θ_k − θ_{k−1} (overwritten).
    e : numpy.ndarray
        θ_d − θ_k.
    qd_error : numpy.ndarray, optional
        θ̇_d; None: zero.

    Returns
    -------
    numpy.ndarray
        u, shaped as ``e`` (an acceleration for the arm, a torque for the platform).
    """
    velocity *= c.keep
    dq *= c.gain_raw
    velocity += dq
    integral += c.T * e
    integral *= c.has_integral
    u = c.kp * e
    u += c.ki * integral
    if qd_error is None:
        u -= c.kd * velocity
    else:
        u += c.kd * (qd_error - velocity)
    return u


_RADIUS_CACHE: dict = {}


def servo_loop_radius(gains: PIDGains, period_s: float, inertia=1.0) -> np.ndarray:
    """The spectral radius of [`servo_loop_poles`][inertial_dr.control.servo.servo_loop_poles] per joint, shape (n,), remembered per
    (gains, period, inertia): every run checks its servo, and a sweep's runs share theirs.

    Parameters
    ----------
    gains : PIDGains
    period_s : float
        Servo period, s.
    inertia : float or array_like, shape (n,)
        Each joint's inertia as in [`servo_loop_poles`][inertial_dr.control.servo.servo_loop_poles].

    Returns
    -------
    numpy.ndarray, shape (n,)
    """
    inertia = np.broadcast_to(np.asarray(inertia, dtype=float), (gains.n,))
    key = (gains.kp.tobytes(), gains.ki.tobytes(), gains.kd.tobytes(), float(gains.velocity_filter_hz),
           float(period_s), inertia.tobytes())
    radius = _RADIUS_CACHE.get(key)
    if radius is None:
        if len(_RADIUS_CACHE) > 4096:
            _RADIUS_CACHE.clear()
        radius = _RADIUS_CACHE[key] = np.abs(servo_loop_poles(gains, period_s, inertia)).max(axis=1)
    return radius.copy()


class PIDServo:
    """Stateful discrete PID of Eq. 4.1 (the bracket) over the joints of ``q0``; the caller
    applies diag M and g. Joints in several groups (arm, base) run in one update.

    Parameters
    ----------
    gains : PIDGains
    period_s : float
        Servo period, s.
    q0 : numpy.ndarray, shape (n,)
        Initial position (at rest).
    integral0 : numpy.ndarray, shape (n,), optional
        Initial integrator state (default zero).

    Raises
    ------
    ConfigurationError
        ``q0`` does not match the number of joints.
    """

    def __init__(self, gains: PIDGains, period_s: float, q0: np.ndarray, integral0: np.ndarray | None = None):
        self._init(gains.kp, gains.ki, gains.kd, np.full(gains.n, float(gains.velocity_filter_hz)),
                   period_s, q0, integral0)

    @classmethod
    def stacked(cls, groups, period_s: float, q0: np.ndarray, integral0: np.ndarray | None = None) -> "PIDServo":
        """One servo for several joint groups, each ``(indices, PIDGains)``, in ``q0``'s order.

        Parameters
        ----------
        groups : sequence of (array of int, PIDGains)
            Joint indices and their gains; together they cover each joint exactly once.
        period_s : float
            Servo period, s.
        q0 : numpy.ndarray, shape (n,)
            Initial position.
        integral0 : numpy.ndarray, shape (n,), optional
            Initial integrator state.

        Returns
        -------
        PIDServo

        Raises
        ------
        ConfigurationError
            A joint left uncovered by the groups.
        """
        n = np.asarray(q0).size
        arrays = np.full((4, n), np.nan)
        for idx, g in groups:
            arrays[:, idx] = np.vstack([g.kp, g.ki, g.kd, np.full(g.n, float(g.velocity_filter_hz))])
        if np.isnan(arrays).any():
            raise ConfigurationError("the joint groups must cover every joint exactly once")
        servo = cls.__new__(cls)
        servo._init(*arrays, period_s, q0, integral0)
        return servo

    def _init(self, kp, ki, kd, filter_hz, period_s, q0, integral0) -> None:
        q0 = np.asarray(q0, dtype=float)
        if q0.shape != np.shape(kp):
            raise ConfigurationError(f"servo for {np.size(kp)} joints got an initial position of shape {q0.shape}")
        self.coefficients = PIDCoefficients.of(kp, ki, kd, filter_hz, period_s)
        self.period_s = float(period_s)
        self._prev = q0.copy()
        self._dq = np.empty_like(q0)
        self.velocity = np.zeros_like(q0)  # filtered estimate v_f
        self.integral = np.zeros_like(q0) if integral0 is None else np.array(integral0, dtype=float)

    def update(self, q_measured: np.ndarray, q_desired: np.ndarray, qd_desired=None) -> np.ndarray:
        """One servo period on vector-space joints.

        Parameters
        ----------
        q_measured : numpy.ndarray, shape (n,)
        q_desired : numpy.ndarray, shape (n,)
        qd_desired : numpy.ndarray, shape (n,), optional
            Desired rate θ̇_d; None: zero.

        Returns
        -------
        numpy.ndarray, shape (n,)
            u, the bracket of Eq. 4.1.
        """
        np.subtract(q_measured, self._prev, out=self._dq)
        self._prev[:] = q_measured
        return pid_step(self.coefficients, self.velocity, self.integral, self._dq, q_desired - q_measured, qd_desired)

    def update_tangent(self, dq: np.ndarray, e: np.ndarray, qd_desired=None) -> np.ndarray:
        """One servo period from tangent quantities (joints on a manifold).

        Parameters
        ----------
        dq : numpy.ndarray, shape (n,)
            The motion since the last period (velocity space).
        e : numpy.ndarray, shape (n,)
            The error θ_d ⊖ θ.
        qd_desired : numpy.ndarray, shape (n,), optional
            Desired rate; None: zero.

        Returns
        -------
        numpy.ndarray, shape (n,)
            u.
        """
        self._dq[:] = dq
        return pid_step(self.coefficients, self.velocity, self.integral, self._dq, e, qd_desired)

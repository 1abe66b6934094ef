"""Platform disturbance signals δ(t): offsets of the platform joints from their nominal
position η0, as ``[track (m), pan (rad), tilt (rad)]``.

A disturbance is what the platform servo is commanded to do; the controller never
sees it. Signals compose with ``+``. Calling one with a scalar time returns shape (3,),
with an array of N times shape (N, 3).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from inertial_dr.core.checks import check_bool, check_choice, check_int, check_number
from inertial_dr.core.deprecation import renamed_fields
from inertial_dr.core.errors import ConfigurationError

#: A RandomSteps drawing more samples than this (duration / sample period) is refused.
MAX_RANDOM_SAMPLES = 10_000_000

#: Platform joints by role. "pan" (joint 2, about the vertical Z0) is the report's
#: "platform rotation" of Chapter 5: Table 2.1 makes z_2 vertical, and the report's sine
#: runs show the small Z errors of a rotation about the vertical.
PLATFORM_AXES = {"track": 0, "pan": 1, "tilt": 2}
_JOINT_NAMES = {"joint_1": 0, "joint_2": 1, "joint_3": 2}


def platform_index(joint: str | int) -> int:
    """0, 1 or 2 for ``"track"``/``"pan"``/``"tilt"``, ``"joint_1"``..``"joint_3"`` or an index.

    Parameters
    ----------
    joint : str or int
        Platform joint: ``"track"``, ``"pan"``, ``"tilt"``, ``"joint_1"``..``"joint_3"`` or 0..2.

    Returns
    -------
    int
        Index of the joint in the platform offsets δ = [track, pan, tilt].

    Raises
    ------
    ConfigurationError
        ``joint`` names no platform joint.
    """
    if isinstance(joint, (int, np.integer)) and not isinstance(joint, bool) and 0 <= joint < 3:
        return int(joint)
    if isinstance(joint, str):
        key = joint.lower()
        if key in PLATFORM_AXES:
            return PLATFORM_AXES[key]
        if key in _JOINT_NAMES:
            return _JOINT_NAMES[key]
    valid = list(PLATFORM_AXES) + list(_JOINT_NAMES) + [0, 1, 2]
    raise ConfigurationError(f"unknown platform joint {joint!r}; expected one of {valid}")


def is_rotation(joint: str | int) -> bool:
    """Whether a platform joint turns (pan, tilt: its offsets in rad) rather than slides (the
    track: in m).

    Parameters
    ----------
    joint : str or int
        A platform joint ([`platform_index`][inertial_dr.bases.disturbances.platform_index]).

    Returns
    -------
    bool

    Raises
    ------
    ConfigurationError
        ``joint`` names no platform joint.
    """
    return platform_index(joint) != PLATFORM_AXES["track"]


def _positive(value: float, name: str) -> float:
    return check_number(value, name, positive=True)


def _finite(value: float, name: str) -> float:
    return check_number(value, name)


def _float_array(value, name: str) -> np.ndarray:
    """``value`` as a float array, or a ConfigurationError (strings, ragged lists, objects)."""
    try:
        if not np.iscomplexobj(value):
            return np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        pass
    raise ConfigurationError(f"{name} must be an array of real numbers, got {value!r:.80}")


class Disturbance:
    """Base class: subclasses implement `_offsets` for an array of times.

    Calling a disturbance with a time ``t`` (s; scalar or array of N) returns the platform
    offsets δ(t) = [track (m), pan (rad), tilt (rad)], shape (3,) or (N, 3). Two
    disturbances add with ``+``.
    """

    #: The fields in the unit of the one joint it moves (m on the track, rad on pan and tilt).
    joint_unit_fields: ClassVar[tuple[str, ...]] = ()

    def __call__(self, t):
        t_arr = np.asarray(t, dtype=float)
        out = self._offsets(np.atleast_1d(t_arr))
        return out[0] if t_arr.ndim == 0 else out

    def _offsets(self, t: np.ndarray) -> np.ndarray:  # (N,) -> (N, 3)
        raise NotImplementedError

    def __add__(self, other: "Disturbance") -> "Disturbance":
        if not isinstance(other, Disturbance):
            return NotImplemented
        return Sum((self, other))

    def max_abs(self, duration_s: float, dt: float = 1e-3) -> np.ndarray:
        """max |δ_i(t)| over [0, duration] on a grid (the report's δ̄ for this signal).

        Parameters
        ----------
        duration_s : float
            End of the interval (s).
        dt : float, optional
            Grid step (s; default 1 ms).

        Returns
        -------
        numpy.ndarray, shape (3,)
            Largest |offset| per platform joint (m, rad, rad).
        """
        t = np.arange(0.0, duration_s + dt, dt)
        return np.abs(self(t)).max(axis=0)


def _single_axis(joint, values: np.ndarray) -> np.ndarray:
    out = np.zeros((values.shape[0], 3))
    out[:, platform_index(joint)] = values
    return out


@dataclass(frozen=True, eq=False)
class Zero(Disturbance):
    """No disturbance."""

    def _offsets(self, t):
        return np.zeros((t.shape[0], 3))


@renamed_fields(t0_s="start_s")
@dataclass(frozen=True, eq=False)
class Step(Disturbance):
    """``amplitude`` (m or rad) on ``joint`` from time ``start_s`` on.

    Parameters
    ----------
    joint : str or int
        Platform joint: ``"track"``, ``"pan"``, ``"tilt"``, ``"joint_1"``..``"joint_3"`` or 0..2.
    amplitude : float
        Step height (m for the track, rad for pan and tilt).
    start_s : float, optional
        Step time (s; default 0.5; ``t0_s``, its old name, is deprecated).

    Raises
    ------
    ConfigurationError
        Unknown joint, or a non-finite amplitude or time.
    """

    joint: str | int
    amplitude: float
    start_s: float = 0.5
    joint_unit_fields: ClassVar[tuple[str, ...]] = ("amplitude",)

    def __post_init__(self):
        platform_index(self.joint)
        _finite(self.amplitude, "amplitude")
        _finite(self.start_s, "start_s")

    def _offsets(self, t):
        return _single_axis(self.joint, np.where(t >= self.start_s, self.amplitude, 0.0))


@renamed_fields(t0_s="start_s")
@dataclass(frozen=True, eq=False)
class Sine(Disturbance):
    """``amplitude · sin(2π (t − start_s)/period + phase)`` on ``joint``, zero before ``start_s``.

    Parameters
    ----------
    joint : str or int
        Platform joint: ``"track"``, ``"pan"``, ``"tilt"``, ``"joint_1"``..``"joint_3"`` or 0..2.
    amplitude : float
        Amplitude (m for the track, rad for pan and tilt).
    period_s : float
        Period (s, > 0).
    phase_rad : float, optional
        Phase at ``start_s`` (rad; default 0).
    start_s : float, optional
        Start time (s; default 0; ``t0_s``, its old name, is deprecated).

    Raises
    ------
    ConfigurationError
        Unknown joint, a non-finite value, or a period that is not positive.
    """

    joint: str | int
    amplitude: float
    period_s: float
    phase_rad: float = 0.0
    start_s: float = 0.0
    joint_unit_fields: ClassVar[tuple[str, ...]] = ("amplitude",)

    def __post_init__(self):
        platform_index(self.joint)
        _finite(self.amplitude, "amplitude")
        _positive(self.period_s, "period_s")
        _finite(self.phase_rad, "phase_rad")

    def _offsets(self, t):
        s = self.amplitude * np.sin(2 * np.pi * (t - self.start_s) / self.period_s + self.phase_rad)
        return _single_axis(self.joint, np.where(t >= self.start_s, s, 0.0))


@renamed_fields(t0_s="start_s")
@dataclass(frozen=True, eq=False)
class RandomSteps(Disturbance):
    """Seeded random disturbance sampled every ``sample_period_s`` and held in between.

    ``distribution`` is ``"uniform"`` (Unif(−scale, +scale)) or ``"normal"`` (N(0, scale)).
    With ``accumulate=True`` (our reading of the report's random runs, see docs/reproduction.md) each
    sample is an *increment* of the platform position, a random walk; with ``False`` each
    sample is the position itself.

    Parameters
    ----------
    joint : str or int
        Platform joint: ``"track"``, ``"pan"``, ``"tilt"``, ``"joint_1"``..``"joint_3"`` or 0..2.
    distribution : {"uniform", "normal"}
        Distribution of each sample.
    scale : float
        Half-width (uniform) or standard deviation (normal), in m or rad; > 0.
    sample_period_s : float
        Time between samples (s, > 0).
    duration_s : float
        Length of the drawn sequence (s, > 0); the last value holds afterwards.
    seed : int, optional
        Seed of ``numpy.random.default_rng`` (default 0).
    accumulate : bool, optional
        Samples are increments (a random walk; default) or positions.
    start_s : float, optional
        Start time (s; default 0; ``t0_s``, its old name, is deprecated).

    Raises
    ------
    ConfigurationError
        Unknown joint or distribution, a scale or period that is not positive, a negative
        seed, or more than [`MAX_RANDOM_SAMPLES`][inertial_dr.bases.disturbances.MAX_RANDOM_SAMPLES] samples to draw.
    """

    joint: str | int
    distribution: str
    scale: float
    sample_period_s: float
    duration_s: float
    seed: int = 0
    accumulate: bool = True
    start_s: float = 0.0
    joint_unit_fields: ClassVar[tuple[str, ...]] = ("scale",)
    _values: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        platform_index(self.joint)
        check_choice(self.distribution, ("uniform", "normal"), "distribution")
        _positive(self.scale, "scale")
        _positive(self.sample_period_s, "sample_period_s")
        _positive(self.duration_s, "duration_s")
        check_int(self.seed, "seed", minimum=0)
        check_bool(self.accumulate, "accumulate")
        _finite(self.start_s, "start_s")
        draws = self.duration_s / self.sample_period_s  # inf when the ratio overflows
        if not draws < MAX_RANDOM_SAMPLES:
            raise ConfigurationError(
                f"a RandomSteps of {self.duration_s:g} s every {self.sample_period_s:g} s draws {draws:.3g} samples; "
                f"at most {MAX_RANDOM_SAMPLES} are allowed")
        n = int(math.ceil(draws)) + 1
        rng = np.random.default_rng(self.seed)
        if self.distribution == "uniform":
            draws = rng.uniform(-self.scale, self.scale, n)
        else:
            draws = rng.normal(0.0, self.scale, n)
        values = np.cumsum(draws) if self.accumulate else draws
        object.__setattr__(self, "_values", values)

    def _offsets(self, t):
        k = np.floor((t - self.start_s) / self.sample_period_s).astype(int)
        k = np.clip(k, 0, self._values.size - 1)
        return _single_axis(self.joint, np.where(t >= self.start_s, self._values[k], 0.0))


@dataclass(frozen=True, eq=False)
class Sampled(Disturbance):
    """A user-supplied sampled signal, linearly interpolated (held constant past the ends).

    Parameters
    ----------
    t_s : array_like, shape (N,)
        Sample times (s), strictly increasing, N ≥ 2.
    values : array_like, shape (N,) or (N, 3)
        Offsets (m or rad) of one ``joint``, or of all three platform joints with ``joint=None``.
    joint : str or int, optional
        The joint of a one-column signal (see [`platform_index`][inertial_dr.bases.disturbances.platform_index]).

    Raises
    ------
    ConfigurationError
        Times not increasing, values of the wrong shape, or NaN/inf.
    """

    t_s: np.ndarray
    values: np.ndarray
    joint: str | int | None = None

    def __post_init__(self):
        t = _float_array(self.t_s, "t_s")
        v = _float_array(self.values, "values")
        if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(t)):
            raise ConfigurationError("t_s must be a strictly increasing 1-D array of at least 2 times")
        expected = (t.size,) if self.joint is not None else (t.size, 3)
        if v.shape != expected:
            raise ConfigurationError(f"values must have shape {expected}, got {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ConfigurationError("values contain NaN or inf")
        if self.joint is not None:
            platform_index(self.joint)
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "values", v)

    def _offsets(self, t):
        if self.joint is not None:
            return _single_axis(self.joint, np.interp(t, self.t_s, self.values))
        return np.stack([np.interp(t, self.t_s, self.values[:, i]) for i in range(3)], axis=1)


@dataclass(frozen=True, eq=False)
class FromCallable(Disturbance):
    """Wrap ``fn(t) -> (3,)`` for a scalar time.

    Parameters
    ----------
    fn : callable
        ``fn(t)`` for a time t (s) returns the three platform offsets (m, rad, rad). A
        result of another shape or with NaN/inf raises ConfigurationError when evaluated.
    """

    fn: Callable[[float], np.ndarray]

    def _offsets(self, t):
        try:
            out = np.array([np.asarray(self.fn(float(ti)), dtype=float) for ti in t])
        except (TypeError, ValueError, OverflowError) as exc:  # a string, a ragged list, None, ...
            raise ConfigurationError(f"a disturbance callable must return 3 finite platform offsets: {exc}") from None
        if out.shape != (t.shape[0], 3) or not np.all(np.isfinite(out)):
            raise ConfigurationError("a disturbance callable must return 3 finite platform offsets")
        return out


@dataclass(frozen=True, eq=False)
class Sum(Disturbance):
    """The sum of disturbances (what ``a + b`` builds).

    Parameters
    ----------
    terms : tuple of Disturbance
        The summands (at least one).

    Raises
    ------
    ConfigurationError
        No term, or a term that is not a Disturbance.
    """

    terms: tuple[Disturbance, ...]

    def __post_init__(self):
        if not isinstance(self.terms, (tuple, list)) or not self.terms:
            raise ConfigurationError(f"a Sum needs at least one term, got {self.terms!r:.80}")
        for term in self.terms:
            if not isinstance(term, Disturbance):
                raise ConfigurationError(f"Sum terms must be Disturbances, got {type(term).__name__}")
        object.__setattr__(self, "terms", tuple(self.terms))

    def _offsets(self, t):
        return sum(term._offsets(t) for term in self.terms)

    def __add__(self, other):
        if not isinstance(other, Disturbance):
            return NotImplemented
        return Sum(self.terms + (other,))


def as_disturbance(d) -> Disturbance:
    """Accept a Disturbance, ``None`` (no disturbance) or a callable ``t -> (3,)``.

    Parameters
    ----------
    d : Disturbance, callable or None
        The disturbance, a function of time (s) returning 3 offsets, or None.

    Returns
    -------
    Disturbance
        ``d`` itself, [`Zero`][inertial_dr.bases.disturbances.Zero] for None, or [`FromCallable`][inertial_dr.bases.disturbances.FromCallable] around a callable.

    Raises
    ------
    ConfigurationError
        ``d`` is none of these.
    """
    if d is None:
        return Zero()
    if isinstance(d, Disturbance):
        return d
    if callable(d):
        return FromCallable(d)
    raise ConfigurationError(f"disturbance must be a Disturbance or a callable t -> (3,), got {type(d).__name__}")

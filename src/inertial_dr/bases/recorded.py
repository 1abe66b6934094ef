"""A recorded 6-DOF motion as a prescribed base: the arm's mount follows a motion log, as a ship's
motion reference unit (MRU) or a vehicle's data logger writes it.

The log is a CSV with a header row and one sample a row::

    t,x,y,z,roll,pitch,yaw            (s, m, rad)
    t,x,y,z,roll_deg,pitch_deg,yaw_deg  (angles in degrees, converted on reading)

the motion of the log's reference point (the motion centre) in its own axes (x forward, y port,
z up; roll, pitch, yaw about x, y, z, applied as yaw · pitch · roll, the ship base's convention).
The arm stands at ``deck_position_m`` from that point, so the deck joints follow as for a ship
([`deck_coordinates`][inertial_dr.bases.ship.deck_coordinates]).

Between samples the motion is a cubic spline (``scipy.interpolate.CubicSpline``): positions,
rates and accelerations are continuous, as the hybrid dynamics need (a linear interpolation
would make the accelerations impulses). A log is refused with one line when its times are not
increasing, a value is not finite, two samples are further apart than ``max_gap_s`` or an angle
jumps by more than ``max_angle_step_rad`` between samples (a wrapped angle: unwrap it first).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from inertial_dr.bases.base import Base
from inertial_dr.bases.ship import deck_coordinates
from inertial_dr.core.checks import check_number, check_vector
from inertial_dr.core.errors import ConfigurationError, ShapeError
from inertial_dr.core.inputs import read_input_text
from inertial_dr.robots import Robot
from inertial_dr.robots.deck import DECK_JOINTS, check_on_deck

#: The columns of a motion log, and their degree-suffixed alternatives for the angles.
LOG_COLUMNS = ("t", "x", "y", "z", "roll", "pitch", "yaw")
#: The largest log read (bytes) and the most samples it may hold.
MAX_LOG_BYTES = 256 * 2**20
MAX_LOG_SAMPLES = 5_000_000


@dataclass(frozen=True)
class MotionLog:
    """A checked 6-DOF motion log.

    Parameters
    ----------
    t : array_like, shape (T,)
        Sample times, s, strictly increasing (T ≥ 4).
    eta : array_like, shape (T, 6)
        [x, y, z, roll, pitch, yaw] at each sample (m, rad).
    max_gap_s : float
        The longest interval allowed between samples, s.
    max_angle_step_rad : float
        The largest change of an angle between samples, rad.
    where : str
        The log's name in error messages.

    Raises
    ------
    ConfigurationError
        Too few samples, non-finite values, times that do not increase, a gap or an angle step
        past its limit.
    """

    t: np.ndarray
    eta: np.ndarray
    max_gap_s: float = 1.0
    max_angle_step_rad: float = 0.5
    where: str = "motion log"

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float)
        eta = np.asarray(self.eta, dtype=float)
        w = self.where
        if t.ndim != 1 or eta.shape != (t.size, 6):
            raise ConfigurationError(f"{w}: needs times (T,) and motions (T, 6), got {t.shape} and {eta.shape}")
        if t.size < 4:
            raise ConfigurationError(f"{w}: needs at least 4 samples for a cubic spline, got {t.size}")
        bad = ~np.isfinite(np.column_stack([t, eta])).all(axis=1)
        if bad.any():
            raise ConfigurationError(f"{w}: row {int(np.argmax(bad)) + 1} has a value that is not finite")
        dt = np.diff(t)
        if np.any(dt <= 0):
            k = int(np.argmax(dt <= 0))
            what = "repeats" if dt[k] == 0 else "goes back from"
            raise ConfigurationError(f"{w}: times must increase; row {k + 2} {what} t = {t[k]:g} s")
        gap = check_number(self.max_gap_s, "max_gap_s", positive=True)
        if dt.max() > gap:
            k = int(np.argmax(dt))
            raise ConfigurationError(f"{w}: a gap of {dt[k]:g} s between t = {t[k]:g} and {t[k + 1]:g} s "
                                     f"(max_gap_s = {gap:g} s)")
        step = check_number(self.max_angle_step_rad, "max_angle_step_rad", positive=True)
        jumps = np.abs(np.diff(eta[:, 3:], axis=0))
        if jumps.max() > step:
            k, j = np.unravel_index(int(np.argmax(jumps)), jumps.shape)
            raise ConfigurationError(
                f"{w}: {LOG_COLUMNS[4 + j]} jumps by {jumps[k, j]:.3g} rad between t = {t[k]:g} and "
                f"{t[k + 1]:g} s (max_angle_step_rad = {step:g}); unwrap wrapped angles (numpy.unwrap)")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "eta", eta)

    @classmethod
    def read(cls, path: str | Path, **limits) -> "MotionLog":
        """A log from a CSV file (see the module note for its columns).

        Parameters
        ----------
        path : str or Path
        **limits
            ``max_gap_s``, ``max_angle_step_rad``.

        Returns
        -------
        MotionLog

        Raises
        ------
        ConfigurationError
            No such file, one too large, not UTF-8 text, a header without the columns, a row
            that is not numbers, or a log [`MotionLog`][inertial_dr.bases.recorded.MotionLog] refuses.
        """
        path = Path(path)
        lines = read_input_text(path, "motion log", max_bytes=MAX_LOG_BYTES,
                                missing=ConfigurationError).splitlines()
        rows = [ln for ln in lines if ln.strip() and not ln.lstrip().startswith("#")]
        if not rows:
            raise ConfigurationError(f"{path}: empty")
        header = [h.strip() for h in rows[0].split(",")]
        scale, order = [], []
        for name in LOG_COLUMNS:
            if name in header:
                order.append(header.index(name))
                scale.append(1.0)
            elif name in LOG_COLUMNS[4:]:  # an angle may be given in degrees
                deg = f"{name}_deg"
                if deg not in header:
                    raise ConfigurationError(f"{path}: the header needs {name} (rad) or {deg}; it has {header}")
                order.append(header.index(deg))
                scale.append(np.pi / 180.0)
            else:
                raise ConfigurationError(f"{path}: the header needs the columns {', '.join(LOG_COLUMNS)}; "
                                         f"it has {header}")
        if len(rows) - 1 > MAX_LOG_SAMPLES:
            raise ConfigurationError(f"{path}: {len(rows) - 1} samples, more than {MAX_LOG_SAMPLES}")
        data = np.empty((len(rows) - 1, len(header)))
        for k, row in enumerate(rows[1:]):
            cells = row.split(",")
            if len(cells) != len(header):
                raise ConfigurationError(f"{path}: row {k + 2} has {len(cells)} values, the header {len(header)}")
            try:
                data[k] = [float(c) for c in cells]
            except ValueError:
                raise ConfigurationError(f"{path}: row {k + 2} is not all numbers: {row.strip()[:80]!r}") from None
        values = data[:, order] * np.array(scale)
        return cls(values[:, 0], values[:, 1:], where=str(path), **limits)


@dataclass(frozen=True, eq=False)
class RecordedMotionBase(Base):
    """An arm on a platform that follows a recorded motion log: six prescribed base joints (the
    deck mount, ``load_robot(..., base="ship")``).

    Parameters
    ----------
    log : str
        The motion log's CSV path (see the module note).
    deck_position_m : array_like, shape (3,)
        Where the arm stands, from the log's reference point in its axes, m.
    start_s : float
        The log time at the run's t = 0, s.
    max_gap_s, max_angle_step_rad : float
        The log's checks ([`MotionLog`][inertial_dr.bases.recorded.MotionLog]).

    Raises
    ------
    ConfigurationError
        A bad field or a log that is refused.
    """

    log: str
    deck_position_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    start_s: float | None = None
    max_gap_s: float = 1.0
    max_angle_step_rad: float = 0.5
    eta0: np.ndarray = field(init=False, default_factory=lambda: np.zeros(len(DECK_JOINTS)))
    kind: ClassVar[str] = "recorded"
    motion: ClassVar[str] = "prescribed"

    def __post_init__(self):
        if not isinstance(self.log, (str, Path)) or not str(self.log):
            raise ConfigurationError(f"log must be a motion log's CSV path, got {self.log!r}")
        object.__setattr__(self, "log", str(self.log))
        try:
            object.__setattr__(self, "deck_position_m", check_vector(self.deck_position_m, 3, "deck_position_m"))
        except ShapeError as exc:
            raise ConfigurationError(str(exc)) from None
        motion = MotionLog.read(self.log, max_gap_s=self.max_gap_s, max_angle_step_rad=self.max_angle_step_rad)
        start = motion.t[0] if self.start_s is None else check_number(self.start_s, "start_s")
        if not motion.t[0] <= start < motion.t[-1]:
            raise ConfigurationError(f"start_s = {start:g} s is outside the log's {motion.t[0]:g}–{motion.t[-1]:g} s")
        from scipy.interpolate import CubicSpline

        object.__setattr__(self, "start_s", float(start))
        object.__setattr__(self, "_spline", CubicSpline(motion.t, motion.eta, axis=0))
        object.__setattr__(self, "_span", (float(motion.t[0]), float(motion.t[-1])))

    @property
    def max_duration_s(self) -> float:
        """How long a run the log covers from ``start_s``, s (a scenario refuses a longer run)."""
        return self._span[1] - self.start_s

    def breakpoints_s(self) -> tuple[float, ...]:
        """The log's sample instants in run time: the spline's third derivative jumps at each.

        Returns
        -------
        tuple of float
            s, from the run's start.
        """
        knots = self._spline.x - self.start_s
        return tuple(knots[knots > 0.0].tolist())

    def platform_motion(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """η, η̇, η̈ of the log's reference point at run times ``t`` (the spline and its
        derivatives); past the log's end, the end's values (only a plant's look-ahead asks for
        them: a scenario refuses a run longer than the log).

        Parameters
        ----------
        t : array_like, shape (T,)
            Run times, s.

        Returns
        -------
        eta, eta_dot, eta_ddot : numpy.ndarray, shape (T, 6)
        """
        s = np.minimum(self.start_s + np.asarray(t, dtype=float), self._span[1])
        return self._spline(s), self._spline(s, 1), self._spline(s, 2)

    def trajectory(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The base joints' prescribed (q, v, a) at run times ``t``.

        Parameters
        ----------
        t : array_like, shape (T,)
            Run times, s.

        Returns
        -------
        q, v, a : numpy.ndarray, shape (T, 6)
            In the order of [`inertial_dr.robots.deck.DECK_JOINTS`][inertial_dr.robots.deck.DECK_JOINTS].
        """
        return deck_coordinates(*self.platform_motion(t), self.deck_position_m)

    def check_robot(self, robot: Robot) -> None:
        """Refuse a robot that is not on the deck mount.

        Parameters
        ----------
        robot : Robot

        Raises
        ------
        ConfigurationError
            ``robot``'s base joints are not [`DECK_JOINTS`][inertial_dr.robots.deck.DECK_JOINTS].
        """
        check_on_deck(robot, "a recorded-motion base")

    def describe(self) -> dict:
        """The base as plain data.

        Returns
        -------
        dict
        """
        return {"kind": self.kind, "log": self.log, "deck_position_m": self.deck_position_m.tolist(),
                "start_s": self.start_s, "max_gap_s": self.max_gap_s, "max_angle_step_rad": self.max_angle_step_rad}

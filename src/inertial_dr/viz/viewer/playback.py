"""When a playback draws what: the animation's keyframes, the live drawer's frame slots, and the
limits that keep a playback bounded (checked before anything is allocated)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from inertial_dr.core.checks import check_number
from inertial_dr.core.errors import ConfigurationError

DEFAULT_FPS = 30.0
#: A playback of more frames than this is refused (an exported page would be tens of MB).
MAX_ANIMATION_FRAMES = 20_000
#: A playback lasting longer than this (s of wall-clock time) is refused.
MAX_PLAYBACK_S = 24 * 3600.0
#: The frame rates a playback may have (frames per second of wall-clock time): below, one frame
#: would hold a run for many seconds; above, no screen shows them.
FPS_RANGE = (1.0, 240.0)

_TOL = 1e-9  # in frames: a sample this close before a frame time is due at that frame


def check_rate(value, name: str) -> float:
    """A playback speed or frame rate: a positive finite number, as a float.

    Raises
    ------
    ConfigurationError
        ``value`` is not a positive finite number.
    """
    return check_number(value, name, positive=True)


def check_fps(value) -> float:
    """A playback's frame rate, within [`FPS_RANGE`][inertial_dr.viz.viewer.playback.FPS_RANGE], as a float.

    Parameters
    ----------
    value : float
        Frames per second.

    Returns
    -------
    float

    Raises
    ------
    ConfigurationError
        ``value`` is not a number within [`FPS_RANGE`][inertial_dr.viz.viewer.playback.FPS_RANGE].
    """
    fps = check_rate(value, "fps")
    if not FPS_RANGE[0] <= fps <= FPS_RANGE[1]:
        raise ConfigurationError(f"fps must be between {FPS_RANGE[0]:g} and {FPS_RANGE[1]:g} frames per second, "
                                 f"got {value!r}")
    return fps


def check_playback(duration_s: float, speed: float, fps: float, n_samples: int | None = None) -> int:
    """The number of frames a playback of ``duration_s`` of simulated time draws, or a clear error.

    Estimated from the numbers alone (nothing is allocated): ``duration_s / speed × fps`` frame
    slots, capped by ``n_samples`` (no sample is drawn twice; an animation stores at most two
    keyframes per sample shown).

    Parameters
    ----------
    duration_s : float
        Simulated time played (s).
    speed : float
        Playback speed, × real time.
    fps : float
        Frames per second of playback.
    n_samples : int, optional
        Logged samples in the run (no cap when None).

    Returns
    -------
    int
        The estimated number of frames.

    Raises
    ------
    ConfigurationError
        The speed is not positive, the frame rate outside [`FPS_RANGE`][inertial_dr.viz.viewer.playback.FPS_RANGE], the playback
        would last longer than [`MAX_PLAYBACK_S`][inertial_dr.viz.viewer.playback.MAX_PLAYBACK_S], or it would draw more than
        [`MAX_ANIMATION_FRAMES`][inertial_dr.viz.viewer.playback.MAX_ANIMATION_FRAMES] frames.
    """
    speed, fps = check_rate(speed, "speed"), check_fps(fps)
    duration_s = check_number(duration_s, "duration_s", minimum=0.0)
    wall_s = duration_s / speed
    if wall_s > MAX_PLAYBACK_S:
        raise ConfigurationError(
            f"playing {duration_s:.4g} s at speed {speed:g} takes {wall_s:.3g} s, more than "
            f"{MAX_PLAYBACK_S:.0f} s: raise --speed (or shorten --duration)")
    frames = math.floor(wall_s * fps + _TOL) + 2  # the frame slots and a final frame
    if n_samples is not None:
        frames = min(frames, int(n_samples))
    if frames > MAX_ANIMATION_FRAMES:
        raise ConfigurationError(
            f"{frames} frames ({duration_s:.4g} s at speed {speed:g} and {fps:g} fps) exceed "
            f"{MAX_ANIMATION_FRAMES}: raise --speed, lower --fps or shorten --duration")
    return frames


def keyframes(t: np.ndarray, speed: float, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Animation keyframes of a run: frame k shows the last sample at or before t[0] + k·speed/fps.

    A sample shown for several frames gets a key at its first and at its last frame (the
    animation holds it, then moves on), so the keys are at most twice the samples shown.
    When the frame grid stops short of the last sample, one more frame shows it.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Non-decreasing sample times (s), checked by the caller with [`check_playback`][inertial_dr.viz.viewer.playback.check_playback].
    speed, fps : float
        Playback speed (× real time) and frames per second of playback.

    Returns
    -------
    frames : ndarray of int, shape (K,)
        Increasing frame numbers of the keys.
    samples : ndarray of int, shape (K,)
        The sample each key shows.
    """
    scale = fps / speed
    first = np.ceil((t - t[0]) * scale - _TOL).astype(np.int64)  # the first frame due at or after each sample
    last_frame = math.floor((t[-1] - t[0]) * scale + _TOL)
    end = np.r_[first[1:] - 1, max(int(first[-1]), last_frame)]  # a sample is on screen until the next is due
    shown = np.flatnonzero(end >= first)
    frames = np.column_stack([first[shown], end[shown]]).ravel()
    samples = np.repeat(shown, 2)
    keep = np.r_[True, frames[1:] != frames[:-1]]  # one key for a sample shown for one frame
    return frames[keep], samples[keep]


class LiveDrawer:
    """The ``on_log(t, q, T_0_E)`` callback of [`Viewer.live`][inertial_dr.viz.viewer.scene.Viewer.live].

    Draws the first sample at or after each multiple of ``speed``/``fps`` s of simulated time
    (counted from the first sample) and returns at once for the others, so a run slows down
    only by the time spent drawing. With ``speed`` given, it also holds the run back to
    ``speed`` × real time (a person can follow it); with ``speed=None`` it never waits.
    [`flush`][inertial_dr.viz.viewer.playback.LiveDrawer.flush] draws the last sample if it was skipped.

    Parameters
    ----------
    viewer : Viewer
        Anything with ``draw(q, T_0_E)``.
    fps : float
        Frames per second (of wall-clock time when paced, else of simulated time).
    speed : float or None
        Pace, × real time; None: as fast as the run computes.
    clock, sleep : callable
        Time source (s) and sleep, for tests.

    Raises
    ------
    ConfigurationError
        ``fps`` or ``speed`` is not a positive finite number.
    """

    def __init__(
        self,
        viewer,
        fps: float = DEFAULT_FPS,
        speed: float | None = None,
        *,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ):
        self.viewer = viewer
        self.speed = None if speed is None else check_rate(speed, "speed")
        self.period = (self.speed or 1.0) / check_rate(fps, "fps")
        self.frames_drawn = 0
        self._clock, self._sleep = clock, sleep
        self._t0: float | None = None
        self._wall0 = 0.0
        self._next_slot = 0
        self._pending = None

    def __call__(self, t: float, q, T_0_E) -> None:
        t = float(t)
        if self._t0 is None:
            self._t0, self._wall0 = t, self._clock()
        slot = math.floor((t - self._t0) / self.period + _TOL)
        if slot < self._next_slot:
            self._pending = (np.array(q, dtype=float), np.array(T_0_E, dtype=float))
            return
        if self.speed is not None:
            self._sleep(max(0.0, self._wall0 + (t - self._t0) / self.speed - self._clock()))
        self.viewer.draw(q, T_0_E)
        self.frames_drawn += 1
        self._next_slot = slot + 1
        self._pending = None

    def flush(self) -> None:
        """Draw the last sample if it was skipped (call when the run ends)."""
        if self._pending is not None:
            self.viewer.draw(*self._pending)
            self.frames_drawn += 1
            self._pending = None

"""Linear setpoint interpolation between J‡ updates, evaluated at the servo rate (the
testbed's interpLib): each new target is approached in a straight line over one J‡ period."""

from __future__ import annotations

import numpy as np


class LinearInterpolator:
    def __init__(self, initial: np.ndarray, period_s: float):
        self._start = np.array(initial, dtype=float)
        self._target = self._start.copy()
        self._step = np.zeros_like(self._start)
        self._t0 = 0.0
        self._period = float(period_s)

    def value(self, t: float) -> np.ndarray:
        s = (t - self._t0) / self._period
        if s >= 1.0:
            return self._target.copy()
        return self._start + max(s, 0.0) * self._step

    def set_target(self, t: float, target: np.ndarray) -> None:
        """Start a new ramp at time ``t`` from the current interpolated value to ``target``."""
        self._start = self.value(t)
        self._target = np.asarray(target, dtype=float)  # the caller's array: it must not change it
        self._step = self._target - self._start
        self._t0 = t

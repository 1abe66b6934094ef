"""Linear setpoint interpolation between J‡ updates, evaluated at the servo rate (the
testbed's interpLib): each new target is approached in a straight line over one J‡ period."""

from __future__ import annotations

import numpy as np


class LinearInterpolator:
    def __init__(self, initial: np.ndarray, period_s: float):
        self._start = np.array(initial, dtype=float)
        self._target = self._start.copy()
        self._t0 = 0.0
        self._period = float(period_s)

    def value(self, t: float) -> np.ndarray:
        s = min(1.0, max(0.0, (t - self._t0) / self._period))
        return self._start + s * (self._target - self._start)

    def set_target(self, t: float, target: np.ndarray) -> None:
        """Start a new ramp at time ``t`` from the current interpolated value to ``target``."""
        self._start = self.value(t)
        self._target = np.array(target, dtype=float)
        self._t0 = t

"""The end-point sensor: the measured tool pose ``T_0_E`` at its own rate.

The report's stand-in (Section 4.3.2) is forward kinematics; here of the true state, with
optional seeded white noise (position, m; rotation vector, rad; per axis) and a transport
delay. A reading taken at sensor tick n is seen by the law from tick n + delay on, so the law
sees the reading ``delay_samples`` sensor samples back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from inertial_dr.core.checks import check_int, check_number


@dataclass(frozen=True)
class SensorModel:
    """The sensor's noise and latency.

    Parameters
    ----------
    noise_position_m, noise_angle_rad : float
        Standard deviation of the white noise per axis (m; rad, as a rotation vector).
    delay_s : float
        Transport delay, s.
    seed : int
        Seed of the noise generator (>= 0).
    """

    noise_position_m: float = 0.0
    noise_angle_rad: float = 0.0
    delay_s: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for name in ("noise_position_m", "noise_angle_rad", "delay_s"):
            check_number(getattr(self, name), f"sensor {name}", minimum=0.0)
        check_int(self.seed, "sensor seed", minimum=0)

    @property
    def noisy(self) -> bool:
        return self.noise_position_m > 0 or self.noise_angle_rad > 0

    def delay_samples(self, base_dt_s: float, sensor_ticks: int) -> int:
        """How many sensor samples back the law's reading is: ⌈delay / sensor period⌉."""
        delay_ticks = int(round(self.delay_s / base_dt_s))
        return -(-delay_ticks // sensor_ticks)

    def describe(self) -> dict:
        return {"noise_position_m": self.noise_position_m, "noise_angle_rad": self.noise_angle_rad,
                "delay_s": self.delay_s, "seed": self.seed}


class EndPointSensor:
    """A running sensor: ``read(T_true)`` at each sensor tick returns what the law sees."""

    def __init__(self, model: SensorModel, T_initial: np.ndarray, base_dt_s: float, sensor_ticks: int):
        self.model = model
        self._rng = np.random.default_rng(model.seed)
        m = model.delay_samples(base_dt_s, sensor_ticks)
        # readings in flight, oldest first; until the first reading arrives the law sees T_initial
        self._line = [T_initial.copy() for _ in range(m)]

    def read(self, T_true: np.ndarray) -> np.ndarray:
        reading = self._noisy(T_true) if self.model.noisy else T_true
        if not self._line:
            return reading
        self._line.append(reading.copy())
        return self._line.pop(0)

    def _noisy(self, T: np.ndarray) -> np.ndarray:
        out = T.copy()
        out[:3, 3] += self._rng.normal(0.0, self.model.noise_position_m, 3)
        if self.model.noise_angle_rad > 0:
            out[:3, :3] = pin.exp3(self._rng.normal(0.0, self.model.noise_angle_rad, 3)) @ T[:3, :3]
        return out



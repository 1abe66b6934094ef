"""A testbed's imperfections as parts of the closed loop (see ``docs/reproduction.md``).

* **Encoders** — the servo reads each joint quantised to its encoder resolution, and its
  velocity is the backward difference of those readings through the servo's first-order filter
  (so the quantisation becomes velocity noise, the report's "limiting factor", Section 6.2).
* **End-point sensor from encoders** — the sensor driver computes T_0_E by forward kinematics of
  the newest encoder readings in shared memory, platform encoders included (Section 4.3.2): the
  readings of the last servo tick, not the true state at the sensor tick.
* **Setpoint latency** — a J‡ result computed from the data of law tick t reaches the servo's
  interpolator at t + ``latency_s`` (Table 2.2: ³J‡ alone takes 6.11 ms on the 68030, more than
  the 5.1 ms period); [`DelayedSetpoint`][inertial_dr.sim.testbed.DelayedSetpoint].
* **Overrun** — with ``overrun``, a law tick is skipped while the previous one's result is still
  being computed (t < its start + ``latency_s``): a J‡ that takes 6.11 ms cannot start every 5.1 ms,
  so it runs every second period.
* **Stale messages** — with probability ``stale_probability`` a law tick reads the sensor's
  previous sample instead of its newest (asynchronous CTOS messages and shared memory,
  Section 4.2.2); seeded.

Each is a field of [`TestbedEffects`][inertial_dr.sim.testbed.TestbedEffects], a scenario's ``testbed`` part, applied by the loop's
one body ([`inertial_dr.sim.engine`][inertial_dr.sim.engine]). Friction and the payload belong to the plant and the
model (the scenario's ``friction`` ([`FrictionPlant`][inertial_dr.sim.friction_plant.FrictionPlant],
[`inertial_dr.sim.payload`][inertial_dr.sim.payload]); the servo's gains to the scenario.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from inertial_dr.control.interpolation import LinearInterpolator
from inertial_dr.core.checks import check_bool, check_int, check_number
from inertial_dr.core.errors import ConfigurationError


def quantise(q: np.ndarray, resolution: np.ndarray) -> np.ndarray:
    """Encoder readings of ``q``: each coordinate rounded to a multiple of its resolution
    (0: read exactly).

    Parameters
    ----------
    q : numpy.ndarray, shape (n,)
        Joint positions, rad (m for a prismatic joint).
    resolution : numpy.ndarray, shape (n,)
        One count, in the units of ``q`` (≥ 0).

    Returns
    -------
    numpy.ndarray, shape (n,)
    """
    exact = resolution == 0
    step = np.where(exact, 1.0, resolution)
    return np.where(exact, q, np.round(q / step) * step)


class DelayedSetpoint:
    """A [`LinearInterpolator`][inertial_dr.control.interpolation.LinearInterpolator] whose targets arrive
    ``latency_s`` after they are set: a target set at t starts its ramp at t + latency.

    Parameters
    ----------
    inner : LinearInterpolator
    latency_s : float
        Delay, s (≥ 0).
    """

    def __init__(self, inner: LinearInterpolator, latency_s: float):
        self.inner = inner
        self.latency_s = check_number(latency_s, "latency_s", minimum=0.0)
        self._pending: deque = deque()

    def set_target(self, t: float, target: np.ndarray) -> None:
        """Queue ``target``; it reaches the interpolator at ``t + latency_s``.

        Parameters
        ----------
        t : float
            Time it was computed, s.
        target : numpy.ndarray
            Arm configuration coordinates (kept by reference).
        """
        self._pending.append((t + self.latency_s, target))

    def value(self, t: float) -> np.ndarray:
        """The setpoint at ``t``, after every queued target due by then has arrived.

        Parameters
        ----------
        t : float
            Time, s (non-decreasing from call to call).

        Returns
        -------
        numpy.ndarray
        """
        pending, inner = self._pending, self.inner
        while pending and pending[0][0] <= t + 1e-12:
            arrival, target = pending.popleft()
            inner.set_target(arrival, target)
        return inner.value(t)


@dataclass(frozen=True)
class TestbedEffects:
    """The loop-side imperfections of a testbed (module note); each is off at its zero value.

    Parameters
    ----------
    encoder_resolution : array_like, shape (nq,), optional
        One encoder count per configuration coordinate, rad or m (0: exact). None: exact encoders.
    sensor_from_encoders : bool
        The end-point sensor is forward kinematics of the last servo tick's encoder readings.
    latency_s : float
        Delay from a law tick to its setpoint reaching the servo, s.
    overrun : bool
        Skip a law tick that falls within ``latency_s`` of the last one that ran.
    stale_probability : float
        Chance that a law tick reads the sensor's previous sample, in [0, 1).
    seed : int
        Seed of the stale-message draws.

    Raises
    ------
    ConfigurationError
        A value out of its range.
    """

    __test__ = False  # not a pytest class

    encoder_resolution: np.ndarray | None = None  # stored as a tuple (the effects are hashable)
    sensor_from_encoders: bool = False
    latency_s: float = 0.0
    stale_probability: float = 0.0
    seed: int = 0
    overrun: bool = False

    def __post_init__(self):
        if self.encoder_resolution is not None:
            res = np.asarray(self.encoder_resolution, dtype=float)
            if res.ndim != 1 or not np.all(np.isfinite(res)) or np.any(res < 0):
                raise ConfigurationError(f"encoder_resolution must be a vector of counts >= 0, got {res}")
            object.__setattr__(self, "encoder_resolution", tuple(res.tolist()))
        check_bool(self.sensor_from_encoders, "sensor_from_encoders")
        check_number(self.latency_s, "latency_s", minimum=0.0)
        check_bool(self.overrun, "overrun")
        p = check_number(self.stale_probability, "stale_probability", minimum=0.0)
        if p >= 1.0:
            raise ConfigurationError(f"stale_probability must be below 1, got {p}")
        check_int(self.seed, "seed", minimum=0)

    def describe(self) -> dict:
        """The effects as plain data.

        Returns
        -------
        dict
        """
        return {"encoder_resolution": None if self.encoder_resolution is None else list(self.encoder_resolution),
                "sensor_from_encoders": self.sensor_from_encoders, "latency_s": self.latency_s, "overrun": self.overrun,
                "stale_probability": self.stale_probability, "seed": self.seed}

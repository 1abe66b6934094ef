"""The schedule every part runs on: the base tick, each task's period in ticks, and the event
pattern (which tasks run at which tick, in the order sensor → law → servo within a tick).

The report's rates (Section 4.2): base tick 0.3 ms, end-point sensor every 12 ticks (3.6 ms),
the kinematic law every 17 (5.1 ms), the servos every 15 (4.5 ms). The pattern repeats every
lcm of the three periods, the hyperperiod (1020 ticks = 0.306 s); the loop and the stability
analysis's lifting both walk one hyperperiod of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Protocol

from inertial_dr.core.checks import check_int, check_number
from inertial_dr.core.errors import ConfigurationError

#: The longest hyperperiod (ticks) a schedule may have: its event pattern is materialised once
#: (and lifted by the stability analysis). Periods like 997, 991, 983 ticks would need 971
#: million ticks; they are refused rather than walked.
MAX_HYPERPERIOD_TICKS = 200_000


@dataclass(frozen=True)
class Event:
    """The tasks due at one tick of the hyperperiod.

    Parameters
    ----------
    tick : int
        Offset within the hyperperiod, in base ticks.
    sensor, law, servo : bool
        Whether the end-point sensor, the kinematic law and the joint servos run at this tick.
    law_phase : float
        The tick's position within the current law period, in [0, 1) (for the setpoint ramp).
    """

    tick: int
    sensor: bool
    law: bool
    servo: bool
    law_phase: float


class Tasks(Protocol):
    """What [`Schedule.walk`][inertial_dr.sim.schedule.Schedule.walk] drives (a single run, or a batch of runs in lockstep)."""

    def block(self, start: int, stop: int) -> None:
        """Prepare a hyperperiod's block of ticks.

        Parameters
        ----------
        start, stop : int
            The block's base ticks, [start, stop).
        """

    def advance(self, ticks: int) -> None:
        """Integrate the plant, torques held.

        Parameters
        ----------
        ticks : int
            Base ticks to integrate (≥ 0).
        """

    def sensor(self, n: int) -> None:
        """Take the end-point sensor sample due at tick ``n``.

        Parameters
        ----------
        n : int
            Base tick (time ``n * base_dt_s``).
        """

    def law(self, n: int) -> None:
        """Run the kinematic law at tick ``n``.

        Parameters
        ----------
        n : int
            Base tick.
        """

    def servo(self, n: int, k: int) -> None:
        """Run the joint servos at tick ``n``.

        Parameters
        ----------
        n : int
            Base tick.
        k : int
            Index of this servo tick within the current block.
        """

    def end_block(self, n: int) -> None:
        """Close a block after its last event.

        Parameters
        ----------
        n : int
            The last tick run.
        """


@dataclass(frozen=True)
class Schedule:
    """Task periods as multiples of one base tick (the report's rates by default).

    Parameters
    ----------
    base_dt_s : float
        The base tick, s (the plant is integrated once per tick).
    servo_ticks, sensor_ticks, law_ticks : int
        Periods of the joint servos, the end-point sensor and the kinematic law, in ticks.

    Raises
    ------
    ConfigurationError
        A non-positive tick or period, or a hyperperiod longer than ``MAX_HYPERPERIOD_TICKS``.
    """

    base_dt_s: float = 0.0003
    servo_ticks: int = 15  # 4.5 ms: channel drivers and joint servos
    sensor_ticks: int = 12  # 3.6 ms: inertial end-point sensor
    law_ticks: int = 17  # 5.1 ms: the kinematic (J‡) controller

    def __post_init__(self):
        check_number(self.base_dt_s, "base_dt_s", positive=True)
        for name in ("servo_ticks", "sensor_ticks", "law_ticks"):
            check_int(getattr(self, name), name, minimum=1)
        if self.hyperperiod_ticks > MAX_HYPERPERIOD_TICKS:
            raise ConfigurationError(
                f"the periods {self.servo_ticks}, {self.sensor_ticks}, {self.law_ticks} ticks repeat only every "
                f"{self.hyperperiod_ticks} ticks (limit {MAX_HYPERPERIOD_TICKS}); choose periods with common factors")

    @property
    def servo_period_s(self) -> float:
        """Servo period, s."""
        return self.servo_ticks * self.base_dt_s

    @property
    def sensor_period_s(self) -> float:
        """End-point sensor period, s."""
        return self.sensor_ticks * self.base_dt_s

    @property
    def law_period_s(self) -> float:
        """Kinematic law period, s."""
        return self.law_ticks * self.base_dt_s

    @property
    def hyperperiod_ticks(self) -> int:
        """lcm of the three periods, in ticks (1020 = 0.306 s for the report's rates)."""
        return math.lcm(self.servo_ticks, self.sensor_ticks, self.law_ticks)

    @property
    def hyperperiod_s(self) -> float:
        """Hyperperiod, s (0.306 s for the report's rates)."""
        return self.hyperperiod_ticks * self.base_dt_s

    def refined(self, factor: int) -> "Schedule":
        """The same task periods on a base tick ``factor`` times finer (convergence checks).

        Parameters
        ----------
        factor : int
            Refinement factor ≥ 1.

        Returns
        -------
        Schedule

        Raises
        ------
        ConfigurationError
            ``factor`` is not an integer ≥ 1.
        """
        factor = check_int(factor, "factor", minimum=1)
        return Schedule(self.base_dt_s / factor, self.servo_ticks * factor, self.sensor_ticks * factor,
                        self.law_ticks * factor)

    def events(self, law: bool = True) -> tuple[Event, ...]:
        """The ticks of one hyperperiod at which a task runs (computed once per schedule).

        Parameters
        ----------
        law : bool
            Include the law task; False: a run without a law.

        Returns
        -------
        tuple of Event
            In tick order.
        """
        return self._events_with_law if law else self._events_without_law

    @cached_property
    def _events_with_law(self) -> tuple[Event, ...]:
        return self._pattern(True)

    @cached_property
    def _events_without_law(self) -> tuple[Event, ...]:
        return self._pattern(False)

    def _pattern(self, with_law: bool) -> tuple[Event, ...]:
        ticks = sorted({n for p in (self.sensor_ticks, self.law_ticks, self.servo_ticks)
                        for n in range(0, self.hyperperiod_ticks, p)})
        out = []
        for n in ticks:
            sensor, law, servo = n % self.sensor_ticks == 0, n % self.law_ticks == 0, n % self.servo_ticks == 0
            if sensor or (law and with_law) or servo:
                out.append(Event(n, sensor, law and with_law, servo, (n % self.law_ticks) / self.law_ticks))
        return tuple(out)

    def walk(self, n_ticks: int, tasks: "Tasks", law: bool = True) -> None:
        """Drive ``tasks`` through ``n_ticks`` base ticks, one hyperperiod of the event pattern at a
        time: the one loop that a single run and a batch of runs share.

        Per hyperperiod ``tasks.block(start, stop)`` first; then for each event tick n, the plant
        ``tasks.advance(ticks)`` up to n and the due tasks in the order sensor → law → servo
        (``servo(n, k)`` with k counting the block's servo ticks); ``tasks.end_block(n)`` after
        the block's last event; finally the plant runs to ``n_ticks``.

        Parameters
        ----------
        n_ticks : int
            Length of the run in base ticks.
        tasks : Tasks
            What to drive.
        law : bool
            Whether the law task runs.
        """
        pattern = [(e.tick, e.sensor, e.law, e.servo) for e in self.events(law)]
        period = self.hyperperiod_ticks
        # bound once: this loop runs ~2000 events per simulated second
        block, advance, sensor, law_task, servo, end_block = (tasks.block, tasks.advance, tasks.sensor, tasks.law,
                                                              tasks.servo, tasks.end_block)
        done = 0
        for start in range(0, n_ticks, period):
            block(start, min(start + period, n_ticks))
            k = 0
            for offset, is_sensor, is_law, is_servo in pattern:
                n = start + offset
                if n >= n_ticks:
                    break
                advance(n - done)
                done = n
                if is_sensor:
                    sensor(n)
                if is_law:
                    law_task(n)
                if is_servo:
                    servo(n, k)
                    k += 1
            end_block(done)
        advance(n_ticks - done)

    def describe(self) -> dict:
        """The schedule as plain data (base tick and periods), for scenario files.

        Returns
        -------
        dict
        """
        return {"base_dt_s": self.base_dt_s, "servo_ticks": self.servo_ticks, "sensor_ticks": self.sensor_ticks,
                "law_ticks": self.law_ticks}

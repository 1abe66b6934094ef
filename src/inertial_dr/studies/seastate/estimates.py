"""What a cell's records estimate: its time within tolerance and its p95 errors with their 90 %
intervals ([`intervals`][inertial_dr.studies.seastate.intervals]), whether it is operable, and what decided it.

A cell is **operable** when the lower bound of its interval on the time within tolerance (actuator
limits counted, [`metrics`][inertial_dr.studies.seastate.metrics]) meets the requirement, and none of its records failed to
run. What **decided** a cell that is not operable: ``"reach"`` when a record diverged (a joint
past its range); otherwise, when its errors alone would meet the requirement, the limit that took
the most of its time (``"reach"``, ``"joint speed"`` or ``"torque"``); otherwise ``"the law"`` (the
tracking error itself).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from inertial_dr.studies.seastate.intervals import Interval, mean_interval

#: A cell's statuses, the worst of its records' first: a record that could not run (error, lost)
#: leaves the cell without an estimate; a diverged record is a result (its missing time is out).
STATUS_ORDER = ("error", "lost", "diverged", "ok")
#: The limits by the name reports give them, and the record score of the time each took.
LIMITS = {"reach": "lost_to_joint_pct", "joint speed": "lost_to_speed_pct", "torque": "lost_to_torque_pct"}
#: The record scores with an interval, and their range.
RANGES = {"within_tolerance_pct": (0.0, 100.0), "error_within_pct": (0.0, 100.0), "p95_position_m": (0.0, math.inf),
          "p95_angle_rad": (0.0, math.inf)}


@dataclass(frozen=True)
class Cell:
    """One map cell's coordinates and its records' rows.

    Parameters
    ----------
    robot, law : str
        The robot and the law that ran (its resolved name, or ``"none"``).
    hs_m, tp_s, heading_deg : float
    records : tuple of dict
        One sweep row per record, in record order ([`CellRunner`][inertial_dr.sweep.seastate.CellRunner]'s, or a sweep's
        failure row).
    """

    robot: str
    law: str
    hs_m: float
    tp_s: float
    heading_deg: float
    records: tuple

    @property
    def scores(self) -> list[dict]:
        """The records' sea-state scores (those that ran)."""
        return [r["seastate"] for r in self.records if r.get("seastate")]

    @property
    def status(self) -> str:
        """The worst of its records' statuses ([`STATUS_ORDER`][inertial_dr.studies.seastate.estimates.STATUS_ORDER]; ``lost`` for no record)."""
        statuses = {str(r.get("status", "lost")) for r in self.records} or {"lost"}
        if not self.records or len(self.scores) < len(self.records):
            statuses.add("error" if "error" in statuses else "lost")
        return next(s for s in STATUS_ORDER if s in statuses)

    @property
    def diverged(self) -> int:
        """Records that diverged."""
        return sum(r.get("status") == "diverged" for r in self.records)

    @property
    def message(self) -> str:
        """The first record's message that says why it did not finish ("" when all did)."""
        return next((str(r["message"]) for r in self.records if r.get("message")), "")

    @property
    def integration_errors(self) -> list:
        """Each record's estimate of its own integration error (None where it did not finish)."""
        return [r.get("integration_error_rad") for r in self.records]

    @property
    def wall_s(self) -> float:
        """The records' wall time, s (a batch's shared out)."""
        return float(sum(r.get("wall_s", math.nan) for r in self.records))

    def mean(self, key: str) -> float:
        """A score's mean over the records (nan when none ran).

        Parameters
        ----------
        key : str
            A [`SeaStateMetrics`][inertial_dr.studies.seastate.metrics.SeaStateMetrics] field.

        Returns
        -------
        float
        """
        values = [s[key] for s in self.scores if s.get(key) is not None]
        return float(sum(values) / len(values)) if values else math.nan

    def total(self, key: str) -> int:
        """A count's sum over the records (limit hits, samples).

        Parameters
        ----------
        key : str

        Returns
        -------
        int
        """
        return int(sum(s.get(key, 0) for s in self.scores))

    def interval(self, key: str, first: int | None = None) -> Interval:
        """A score's estimate and 90 % interval over the records (or the ``first`` of them);
        no interval (nan) when a record did not run.

        Parameters
        ----------
        key : str
            A key of [`RANGES`][inertial_dr.studies.seastate.estimates.RANGES].
        first : int, optional
            Only the first records (the convergence figure).

        Returns
        -------
        Interval
        """
        if self.status in ("error", "lost"):
            return Interval(math.nan, math.nan, math.nan, 0)
        lower, upper = RANGES[key]
        values = [s[key] for s in self.scores[:first] if s.get(key) is not None]
        return mean_interval(values, lower=lower, upper=upper)

    @property
    def within(self) -> Interval:
        """The time within tolerance (actuator limits counted), %."""
        return self.interval("within_tolerance_pct")

    def operable(self, required_pct: float) -> bool:
        """Every record ran, and the lower bound of the time within tolerance meets ``required_pct``.

        Parameters
        ----------
        required_pct : float

        Returns
        -------
        bool
        """
        return self.status in ("ok", "diverged") and self.within.low >= required_pct

    def decided_by(self, required_pct: float) -> str:
        """What kept the cell from operability (see the module note; "" when operable, the status
        when a record did not run).

        Parameters
        ----------
        required_pct : float

        Returns
        -------
        str
        """
        if self.operable(required_pct):
            return ""
        if self.status in ("error", "lost"):
            return self.status
        if self.diverged:
            return "reach"
        if self.interval("error_within_pct").low >= required_pct:
            return max(LIMITS, key=lambda name: self.mean(LIMITS[name]))
        return "the law"

    def limits_hit(self) -> list[str]:
        """Every limit a record ran into: ``"reach"`` (a joint past its position limit, or a record
        that diverged past it), ``"joint speed"``, ``"torque"``; ``["the law"]`` when none.

        Returns
        -------
        list of str
        """
        hit = [name for name, yes in (("reach", self.diverged > 0 or self.total("joint_limit_hits") > 0),
                                      ("joint speed", self.total("speed_limit_hits") > 0),
                                      ("torque", self.total("torque_limit_hits") > 0)) if yes]
        return hit or ["the law"]

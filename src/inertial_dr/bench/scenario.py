"""The one closed-loop run every timed section uses (kept here alone so it adapts in one place)."""

from __future__ import annotations

import math


def bench_scenario(duration_s: float):
    """The report's 10°, 16 s sine in platform rotation, with rejection (Table 5.4).

    Parameters
    ----------
    duration_s : float
        Simulated seconds.

    Returns
    -------
    inertial_dr.sim.Scenario
    """
    from inertial_dr.bases.disturbances import Sine
    from inertial_dr.sim import Scenario

    return Scenario(duration_s=duration_s, disturbance=Sine("pan", math.radians(10.0), 16.0), name="bench_sine")

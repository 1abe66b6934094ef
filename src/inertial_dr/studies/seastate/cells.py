"""The cells of an operability map: one closed-loop run of an arm on the ship's deck per
(law, Hs, Tp, heading), and the row it scores.

A cell's scenario is the arm at its nominal pose on the deck of [`ShipBase`][inertial_dr.bases.ship.ShipBase]
(long-crested JONSWAP seas unless spread, the bundled supply vessel unless another RAO table is
named), holding its start pose in inertial space with the law, on the report's schedule and servo.
[`run_cell`][inertial_dr.studies.seastate.cells.run_cell] runs one and never raises for a failed run: its row has a status, as the sweep
package's rows do, and the scores of [`metrics`][inertial_dr.studies.seastate.metrics] under ``"seastate"``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from inertial_dr.bases.rao import load_rao
from inertial_dr.bases.ship import DEFAULT_DECK_POSITION_M, ShipBase
from inertial_dr.bases.waves import SeaState, wave_library
from inertial_dr.control.laws import default_law, law_by_name
from inertial_dr.core.checks import check_number
from inertial_dr.core.errors import ConfigurationError, InertialDRError, SimulationDivergedError
from inertial_dr.metrics import max_error, mse
from inertial_dr.robots import Robot, load_robot
from inertial_dr.robots.catalog import ARMS
from inertial_dr.sim import Scenario, simulate
from inertial_dr.studies.seastate.metrics import Tolerance, seastate_metrics

#: The robot names a map takes: the bundled PUMA or an example-robot-data arm.
BUNDLED_ROBOT = "cart_puma"
#: The base's kind, the prefix of a robot's name on it.
SHIP = "ship"


@lru_cache(maxsize=8)
def ship_robot(name: str) -> Robot:
    """``name`` (``"cart_puma"`` or a catalog arm) on the ship's deck, loaded once per process.

    Parameters
    ----------
    name : str
        The robot, without the ``"ship_"`` prefix (which is accepted too).

    Returns
    -------
    Robot

    Raises
    ------
    ConfigurationError
        An unknown robot name.
    """
    name = name.removeprefix(f"{SHIP}_")
    if name != BUNDLED_ROBOT and name not in ARMS:
        raise ConfigurationError(f"--robot must be {BUNDLED_ROBOT} or one of {sorted(ARMS)}, got {name!r}")
    return load_robot(None if name == BUNDLED_ROBOT else name, base=SHIP)


@dataclass(frozen=True)
class SeaStateSetup:
    """What every cell of a map shares (SI units).

    Parameters
    ----------
    duration_s : float
        Each run's length, s (longer than ``ramp_s``).
    gamma : float
        JONSWAP γ.
    spreading_s : float
        cos-2s exponent (0: long-crested).
    n_directions : int
        Directions when spread.
    n_frequencies : int
        Frequency components.
    seed : int
        The sea's seed (the same phases in every cell).
    vessel : str
        RAO table name or path.
    deck_position_m : tuple of float
        Where the arm stands, ship axes, m.
    ramp_s : float
        The sea's smooth start; scores count after it, s.
    tolerance : Tolerance

    Raises
    ------
    ConfigurationError
        A duration not longer than the ramp, a malformed RAO table, or no wave library.
    ResultFileNotFoundError
        An unknown vessel.
    """

    duration_s: float = 600.0
    gamma: float = 3.3
    spreading_s: float = 0.0
    n_directions: int = 1
    n_frequencies: int = 200
    seed: int = 0
    vessel: str = "supply"
    deck_position_m: tuple = DEFAULT_DECK_POSITION_M
    ramp_s: float = 20.0
    tolerance: Tolerance = field(default_factory=Tolerance)

    def __post_init__(self):
        d = check_number(self.duration_s, "duration_s", positive=True)
        if d <= check_number(self.ramp_s, "ramp_s", positive=True):
            raise ConfigurationError(f"the duration ({d:g} s) must be longer than the sea's ramp ({self.ramp_s:g} s)")
        load_rao(self.vessel)  # a bad table, or no wave library, is refused before any run
        wave_library()


def cell_scenario(robot: Robot, law: str, hs_m: float, tp_s: float, heading_deg: float,
                  setup: SeaStateSetup) -> Scenario:
    """The scenario of one cell.

    Parameters
    ----------
    robot : Robot
        On the deck ([`ship_robot`][inertial_dr.studies.seastate.cells.ship_robot]).
    law : str
        A law name (``control.laws.LAWS``), ``"auto"`` (by the wrist) or ``"none"``.
    hs_m, tp_s, heading_deg : float
        The sea state: Hs (m), Tp (s) and the waves' direction of travel relative to the bow
        (deg; 180: head seas).
    setup : SeaStateSetup

    Returns
    -------
    Scenario

    Raises
    ------
    ConfigurationError
        A bad law name or sea state.
    """
    sea = SeaState(hs_m=float(hs_m), tp_s=float(tp_s), gamma=setup.gamma, heading_rad=math.radians(heading_deg),
                   spreading_s=setup.spreading_s, n_frequencies=setup.n_frequencies,
                   n_directions=setup.n_directions, seed=setup.seed)
    base = ShipBase(sea, vessel=setup.vessel, deck_position_m=np.asarray(setup.deck_position_m, dtype=float),
                    ramp_s=setup.ramp_s)
    kinematic_law = default_law(robot) if law == "auto" else law_by_name(law)
    name = f"{robot.name} {law} Hs {hs_m:g} m Tp {tp_s:g} s {heading_deg:g} deg"
    return Scenario(duration_s=setup.duration_s, base=base, law=kinematic_law, robot=robot.name, name=name)


def run_cell(scenario: Scenario, tolerance: Tolerance = Tolerance()) -> dict:
    """Run one cell; never raises for a failed run (a sweep ``run`` function).

    Parameters
    ----------
    scenario : Scenario
        From [`cell_scenario`][inertial_dr.studies.seastate.cells.cell_scenario] (its robot named ``ship_<robot>``).
    tolerance : Tolerance

    Returns
    -------
    dict
        A sweep row (``status``, ``message``, ``max_error``, ``mse``, ``samples``, ``params``,
        ``name``, ``wall_s``) and ``"seastate"``: the [`SeaStateMetrics`][inertial_dr.studies.seastate.metrics.SeaStateMetrics] as a dict
        (None when the run could not start).
    """
    t0 = time.perf_counter()
    row = {"status": "ok", "message": "", "max_error": [math.nan] * 4, "mse": [math.nan] * 4, "samples": 0,
           "name": scenario.name, "params": scenario.describe(), "seastate": None}
    try:
        robot = ship_robot(scenario.robot)
        try:
            result = simulate(scenario, robot)
        except SimulationDivergedError as exc:
            row.update(status="diverged", message=str(exc))
            result = exc.partial
        log_dt = scenario.schedule.sensor_ticks * scenario.log_every * scenario.schedule.base_dt_s
        scores = seastate_metrics(robot, result, scenario.base, scenario.duration_s, log_dt, tolerance)
        row["seastate"] = scores.as_dict()
        if len(result):
            row.update(max_error=max_error(result.error).tolist(), mse=mse(result.error).tolist(), samples=len(result))
    except (InertialDRError, ValueError, ArithmeticError) as exc:
        row.update(status="error", message=f"{type(exc).__name__}: {exc}")
    row["wall_s"] = time.perf_counter() - t0
    return row

"""The cells of an operability map: per (law, Hs, Tp, heading), independent records of the sea
state (closed-loop runs of an arm on the ship's deck, each with its own seed), and the rows they
score.

A cell's scenario is the arm at its nominal pose (or the setup's start pose, e.g. a sea pose of
[`sea_pose`][inertial_dr.studies.seastate.sea_pose]) on the deck of [`ShipBase`][inertial_dr.bases.ship.ShipBase]
(short-crested JONSWAP seas by default: cos-2s spreading of the directional spread of a cos² wind
sea, [`WIND_SEA_SPREADING_S`][inertial_dr.bases.waves.WIND_SEA_SPREADING_S], over
[`WIND_SEA_DIRECTIONS`][inertial_dr.bases.waves.WIND_SEA_DIRECTIONS] directions; long-crested with
``spreading_s=0``; the bundled supply vessel unless another RAO table is named), holding its start
pose in inertial space with the law, on the report's schedule and servo; the law sees the tool
through a motion reference unit on the deck and the arm encoders (an MRU 5 unless another sensor is
named; the perfect sensor is an option).
[`CellRunner`][inertial_dr.sweep.seastate.CellRunner] runs them and never raises for a failed run: its row has a status, as the sweep
package's rows do, and the scores of [`metrics`][inertial_dr.studies.seastate.metrics] under ``"seastate"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from inertial_dr.bases.hexapod import HexapodBase
from inertial_dr.bases.rao import load_rao
from inertial_dr.bases.ship import DEFAULT_DECK_POSITION_M, ShipBase
from inertial_dr.bases.waves import WIND_SEA_DIRECTIONS, WIND_SEA_SPREADING_S, SeaState, directions_of, wave_library
from inertial_dr.control.laws import law_named
from inertial_dr.core.checks import check_choice, check_int, check_number, check_vector
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import Robot, load_robot
from inertial_dr.robots.loading import arm_name
from inertial_dr.sim import Scenario, SensorModel
from inertial_dr.sim.mru import MRU_PRESETS, preset_summary
from inertial_dr.studies.seastate.metrics import Tolerance

#: The base's kind, the prefix of a robot's name on it.
SHIP = "ship"
#: The perfect sensor's name: the law sees the tool's true pose.
PERFECT = "perfect"
#: The tool pose's sensors a map takes: an MRU preset ([`MRU_PRESETS`][inertial_dr.sim.mru.MRU_PRESETS])
#: with the arm encoders, or the perfect sensor.
SEASTATE_SENSORS = (*MRU_PRESETS, PERFECT)
#: The map's default sensor.
DEFAULT_SENSOR = "mru5"


def sensor_named(name: str, seed: int = 0) -> SensorModel:
    """The sensor a name of [`SEASTATE_SENSORS`][inertial_dr.studies.seastate.cells.SEASTATE_SENSORS]
    stands for: an MRU preset on the deck with the arm encoders
    ([`SensorModel.mru`][inertial_dr.sim.sensor.SensorModel.mru]), or the perfect sensor (the
    stand-in without noise or delay).

    Parameters
    ----------
    name : str
    seed : int
        An MRU's seed (≥ 0).

    Returns
    -------
    SensorModel

    Raises
    ------
    ConfigurationError
        An unknown name.
    """
    check_choice(name, SEASTATE_SENSORS, "sensor")
    return SensorModel() if name == PERFECT else SensorModel.mru(name, seed=seed)


def sensor_line(name: str) -> str:
    """A sensor of [`SEASTATE_SENSORS`][inertial_dr.studies.seastate.cells.SEASTATE_SENSORS] in one
    line, for the reports.

    Parameters
    ----------
    name : str

    Returns
    -------
    str

    Raises
    ------
    ConfigurationError
        An unknown name.
    """
    check_choice(name, SEASTATE_SENSORS, "sensor")
    if name == PERFECT:
        return "perfect: the law sees the tool's true pose, no noise and no delay"
    return f"{name}: {preset_summary(name)}, with the arm encoders and kinematics"


#: What the arm may stand on, on the deck: the deck itself, or a motion-compensated hexapod
#: ([`HexapodBase`][inertial_dr.bases.hexapod.HexapodBase], its stated design) on it.
PLATFORMS = ("none", "hexapod")


@lru_cache(maxsize=8)
def ship_robot(name: str) -> Robot:
    """``name``'s arm on the ship's deck, loaded once per process.

    Parameters
    ----------
    name : str
        ``"cart_puma"`` (the bundled PUMA on its locked cart), a catalog arm, or a URDF path; a
        registered name on another base (``"cart_ur5"``, ``"ship_ur5"``) is its arm
        ([`arm_name`][inertial_dr.robots.loading.arm_name]).

    Returns
    -------
    Robot
        Named ``"ship_<arm>"``.

    Raises
    ------
    ModelFileNotFoundError, URDFError, ConfigurationError
        An unknown robot, or a URDF that cannot be mounted.
    """
    return load_robot(arm_name(name), base=SHIP)


@dataclass(frozen=True)
class SeaStateSetup:
    """What every cell of a map shares (SI units).

    Parameters
    ----------
    record_s : float
        Each record's scored length, s (the run is ``ramp_s`` longer: ``duration_s``).
    records : int
        Independent records per cell (record k has the sea's seed ``seed + k``). The default,
        nine records of 20 minutes, is the 3-hour short-term sea state of offshore practice.
    gamma : float
        JONSWAP γ.
    spreading_s : float
        cos-2s exponent: by default the short-crested wind sea
        [`WIND_SEA_SPREADING_S`][inertial_dr.bases.waves.WIND_SEA_SPREADING_S] (5.61); 0: long-crested.
    n_directions : int, optional
        Directions when spread (odd, >= 3); by default
        [`WIND_SEA_DIRECTIONS`][inertial_dr.bases.waves.WIND_SEA_DIRECTIONS] when spread, 1 when
        long-crested.
    n_frequencies : int
        Frequency components.
    seed : int
        The first record's seed (record k of every cell has ``seed + k``: the same phases in
        every cell).
    vessel : str
        RAO table name or path.
    deck_position_m : tuple of float
        Where the arm stands, ship axes, m.
    ramp_s : float
        The sea's smooth start; scores count after it, s.
    tolerance : Tolerance
    servo_inertia : {"auto", "diagonal", "full"}
        The arm servo's inertia scaling (``Scenario.servo_inertia``).
    sensor : str
        What the law measures the tool's pose with ([`SEASTATE_SENSORS`][inertial_dr.studies.seastate.cells.SEASTATE_SENSORS]):
        an MRU preset on the deck with the arm encoders ([`SensorModel.mru`][inertial_dr.sim.sensor.SensorModel.mru];
        default ``"mru5"``; record k's MRU has the seed ``seed + k``), or ``"perfect"``, the tool's
        true pose.
    theta0 : tuple of float, optional
        Every record's start pose, arm configuration coordinates (``Scenario.theta0``; a sea
        pose's [`SeaPose.arm_q`][inertial_dr.studies.seastate.sea_pose.SeaPose.arm_q]); None:
        the robot's nominal pose.
    platform : str
        One of [`PLATFORMS`][inertial_dr.studies.seastate.cells.PLATFORMS]: what the arm stands on.
    posture_gain : float
        The law's null-space posture gain k ([`JdaggerLaw`][inertial_dr.control.laws.jdagger.JdaggerLaw]'s
        ``posture_gain``: it holds a 7-DOF arm's self-motion at its start pose); 0: none. A law
        without a posture term is refused beside k > 0 (``"none"``, no law, has none to add).

    Raises
    ------
    ConfigurationError
        A record that is not a positive length, fewer than one record, a negative spreading, a
        spread sea's even or too few directions, a long-crested sea's more than one, an unknown
        sensor or platform, a malformed RAO table, or no wave library.
    ShapeError
        A ``theta0`` that is not a finite vector.
    ResultFileNotFoundError
        An unknown vessel.
    """

    record_s: float = 1200.0
    records: int = 9
    gamma: float = 3.3
    spreading_s: float = WIND_SEA_SPREADING_S
    n_directions: int | None = None
    n_frequencies: int = 200
    seed: int = 0
    vessel: str = "supply"
    deck_position_m: tuple = DEFAULT_DECK_POSITION_M
    ramp_s: float = 20.0
    tolerance: Tolerance = field(default_factory=Tolerance)
    servo_inertia: str = "auto"
    sensor: str = DEFAULT_SENSOR
    theta0: tuple | None = None
    platform: str = "none"
    posture_gain: float = 0.0

    def __post_init__(self):
        check_number(self.posture_gain, "posture_gain", minimum=0.0)
        check_choice(self.sensor, SEASTATE_SENSORS, "sensor")
        check_choice(self.platform, PLATFORMS, "platform")
        check_number(self.record_s, "record_s", positive=True)
        check_number(self.ramp_s, "ramp_s", positive=True)
        check_int(self.records, "records", minimum=1)
        if self.n_directions is None:
            object.__setattr__(self, "n_directions", WIND_SEA_DIRECTIONS if self.spreading_s != 0 else 1)
        SeaState(hs_m=1.0, tp_s=8.0, gamma=self.gamma, spreading_s=self.spreading_s,  # its checks, now
                 n_frequencies=self.n_frequencies, n_directions=self.n_directions)
        if self.theta0 is not None:
            object.__setattr__(self, "theta0", tuple(float(x) for x in check_vector(self.theta0, np.size(self.theta0),
                                                                                     "theta0")))
        load_rao(self.vessel)  # a bad table, or no wave library, is refused before any run
        wave_library()

    @property
    def duration_s(self) -> float:
        """Each record's run: the ramp and the scored record, s."""
        return self.ramp_s + self.record_s

    def sensor_model(self, record: int = 0) -> SensorModel:
        """Record ``record``'s sensor (an MRU's seed is the record's sea seed).

        Parameters
        ----------
        record : int

        Returns
        -------
        SensorModel
        """
        return sensor_named(self.sensor, self.seed + int(record))

    @property
    def start_pose(self) -> str:
        """The records' start pose by name: ``"nominal"`` (no ``theta0``) or ``"sea"``."""
        return "nominal" if self.theta0 is None else "sea"

    def sensor_summary(self) -> str:
        """The sensor in one line, for the reports.

        Returns
        -------
        str
        """
        return sensor_line(self.sensor)

    def seeds(self) -> list[int]:
        """The records' seeds, in order.

        Returns
        -------
        list of int
        """
        return [self.seed + k for k in range(self.records)]


def cell_ship(scenario: Scenario) -> ShipBase:
    """The ship under a cell's arm: the scenario's base, or the deck its platform stands on.

    Parameters
    ----------
    scenario : Scenario
        From [`cell_scenario`][inertial_dr.studies.seastate.cells.cell_scenario].

    Returns
    -------
    ShipBase
        Its ramp and sea score the record.
    """
    base = scenario.base
    return base.deck if isinstance(base, HexapodBase) else base


def cell_scenario(robot: Robot, law: str, hs_m: float, tp_s: float, heading_deg: float,
                  setup: SeaStateSetup, record: int = 0) -> Scenario:
    """The scenario of one record of one cell.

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
    record : int
        Which record (0 to ``setup.records`` − 1): its sea's seed is ``setup.seed + record``.

    Returns
    -------
    Scenario

    Raises
    ------
    ConfigurationError
        A bad law name, a sea state no sea has ([`SeaState`][inertial_dr.bases.waves.SeaState]), a deck
        position on no ship, or a wave direction the vessel's RAO table does not span.
    """
    sea = SeaState(hs_m=float(hs_m), tp_s=float(tp_s), gamma=setup.gamma, heading_rad=math.radians(heading_deg),
                   spreading_s=setup.spreading_s, n_frequencies=setup.n_frequencies,
                   n_directions=setup.n_directions, seed=setup.seed + int(record))
    base = ShipBase(sea, vessel=setup.vessel, deck_position_m=np.asarray(setup.deck_position_m, dtype=float),
                    ramp_s=setup.ramp_s)
    if setup.platform == "hexapod":
        base = HexapodBase(base)
    rao = load_rao(setup.vessel)  # its headings are checked now, not in the cell's run
    rao.check_headings(sea.heading_rad)
    try:
        rao.check_headings(directions_of(sea)[0])
    except ConfigurationError as exc:
        raise ConfigurationError(f"{exc} (a direction of the short-crested sea about heading {heading_deg:g} deg; "
                                 "a long-crested sea has its heading only)") from None
    kinematic_law = law_named(law, robot)
    if setup.posture_gain > 0 and kinematic_law is not None:  # "none": no law, no posture term
        if not hasattr(kinematic_law, "posture_gain"):
            raise ConfigurationError(f"law {law!r} has no posture term; a posture gain ({setup.posture_gain:g}) "
                                     "takes jdagger")
        kinematic_law = kinematic_law.with_(posture_gain=setup.posture_gain)
    law = "none" if kinematic_law is None else kinematic_law.name  # "auto" resolved
    on = "" if setup.platform == "none" else f" on {setup.platform}"
    name = f"{robot.name}{on} {law} Hs {hs_m:g} m Tp {tp_s:g} s {heading_deg:g} deg record {record}"
    theta0 = None if setup.theta0 is None else np.asarray(setup.theta0, dtype=float)
    return Scenario(duration_s=setup.duration_s, base=base, law=kinematic_law, robot=robot.name, theta0=theta0,
                    servo_inertia=setup.servo_inertia, sensor=setup.sensor_model(record), name=name)

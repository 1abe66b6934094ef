"""The CIRSSE testbed as the report describes it (Chapter 4), on the toolkit's testbed parts.

Each effect, its source and the range a parameter may take (``PARAMETERS``); ``docs/reproduction.md``
gives the reasoning. The calibrated values (``inertial-dr calibrate``) are stored in
``inertial_dr/data/testbed_calibration.json`` and loaded by [`testbed_config`][inertial_dr.studies.cirsse130.testbed.testbed_config].

* **encoders** — PUMA joints: 250-line incremental encoders on the motors read in quadrature
  (1000 counts per motor turn) through the gear ratios G of Armstrong, Khatib & Burdick (1986):
  one count = 2π / (1000 |G|) ≈ 0.8–1.2·10⁻⁴ rad. Platform (Aronson cart, report silent):
  10⁻⁴ rad on pan and tilt, 10 µm on the track, the order of the arm's.
* **sensor from encoders** — Section 4.3.2.
* **latency** — Table 2.2 (6.11 ms for ³J‡ on the 68030) and Section 4.3.4.
* **overrun** — the same figure: a J‡ that takes longer than its 5.1 ms period skips the ticks that
  fall while it computes (with ``latency_s`` above 5.1 ms it runs every second period).
* **stale messages** — Section 4.2.2 (CTOS messages, shared memory).
* **friction** — PUMA 560 viscous and Coulomb friction of Corke's model (Corke 1996, "A robotics
  toolbox for MATLAB"; the values of Armstrong, Khatib & Burdick 1986 and Corke &
  Armstrong-Hélouvry 1994), motor-side values referred to the joints: B·G², |G|·T_c.
* **payload** — Section 4.1.2: force/torque sensor, pneumatic gripper, two cameras on a bracket,
  within the 23.9 cm tool transform; masses are typical of the parts' classes (the report gives
  none), and their sum is inside the PUMA 560's 2.5 kg rating.
* **torque saturation** — each joint's torque clipped at its peak torque
  (``cart_puma.EFFORT_LIMITS``: the PUMA's 97.6, 186.4, 89.4, 24.2, 20.1, 21.3 N·m, the values
  commonly quoted for the PUMA 560; the cart's drives our choice). The ideal plant clips there
  too; the effect makes the clip switchable. The amplifier current limits and motor torque
  constants behind those torques (I_max, K_m, so τ_max = |G| K_m I_max) were not found in a source
  reachable here, so no lower, amplifier-side limit is modelled.
* **stiction** (off by default) — a slow joint is held while the friction that holds it is within
  its breakaway torque, ``breakaway_ratio`` times its Coulomb torque
  ([`FrictionPlant`][inertial_dr.sim.friction_plant.FrictionPlant]). Breakaway above Coulomb friction on the
  PUMA is reported by Armstrong-Hélouvry (1991, "Control of machines with friction"); no published
  PUMA breakaway torque was found in a source reachable here, so the ratio has no measured value:
  its default 1 (breakaway at the Coulomb level) is the least stiction, and REPORT.md shows larger
  ratios as a sensitivity, not as data. Needs the friction effect.
* **platform servo** — Section 4.3.3: Eq. 4.1 with M = I and g = 0; a critically damped design.
* **arm servo** — Eq. 4.1; the report gives no gains, so bandwidth, damping, integral zero and
  velocity-filter corner are calibrated.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from importlib import resources

import numpy as np
import pinocchio as pin

from inertial_dr.bases.cart import CartBase
from inertial_dr.control.servo import PIDGains
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import Robot, load_robot
from inertial_dr.sim import Scenario, SimResult, simulate
from inertial_dr.sim.friction import JointFriction
from inertial_dr.sim.payload import PayloadPart, with_payload
from inertial_dr.sim.testbed import TestbedEffects
from inertial_dr.studies.cirsse130 import cases as X
from inertial_dr.studies.cirsse130.cart_puma import load_akb

#: Corke's PUMA 560 friction, motor side, per joint 1..6 of the arm (the report's 4..9):
#: viscous B (N·m·s/rad), Coulomb T_c+ and T_c− (N·m); roboticstoolbox ``models.DH.Puma560``.
CORKE_PUMA560_FRICTION = (
    (1.48e-3, 0.395, -0.435),
    (0.817e-3, 0.126, -0.071),
    (1.38e-3, 0.132, -0.105),
    (71.2e-6, 11.2e-3, -16.9e-3),
    (82.6e-6, 9.26e-3, -14.5e-3),
    (36.7e-6, 3.96e-3, -10.5e-3),
)
#: The parts at the flange (link 9 frame, z along the tool), Section 4.1.2.
PAYLOAD_PARTS = (
    PayloadPart("force/torque sensor", 0.35, (0.0, 0.0, 0.02), (2.0e-4, 2.0e-4, 3.0e-4)),
    PayloadPart("camera bracket", 0.20, (0.0, 0.0, 0.06), (3.0e-4, 1.0e-4, 3.0e-4)),
    PayloadPart("camera 1", 0.25, (0.0, 0.07, 0.09), (1.5e-4, 1.5e-4, 0.8e-4)),
    PayloadPart("camera 2", 0.25, (0.0, -0.07, 0.09), (1.5e-4, 1.5e-4, 0.8e-4)),
    PayloadPart("pneumatic gripper", 0.70, (0.0, 0.0, 0.16), (1.2e-3, 1.2e-3, 4.0e-4)),
)
PAYLOAD_JOINT = "joint_9"
#: Platform encoder counts (track m, pan rad, tilt rad): the report is silent; the arm's order.
PLATFORM_ENCODER = (1e-5, 1e-4, 1e-4)
#: Quadrature counts per motor turn of the PUMA's 250-line encoders.
PUMA_COUNTS_PER_TURN = 1000


@dataclass(frozen=True)
class Parameter:
    """A testbed parameter: default, physical range and where it comes from."""

    default: float
    low: float
    high: float
    unit: str
    source: str
    calibrated: bool = True


#: Every parameter of the testbed configuration; ``calibrated`` ones are fitted (at most 8).
PARAMETERS: dict[str, Parameter] = {
    "arm_omega_rad_s": Parameter(15.0, 5.0, 20.0, "rad/s", "Eq. 4.1; gains not given (typical PUMA PID bandwidths)"),
    "arm_zeta": Parameter(0.9, 0.5, 1.3, "", "Eq. 4.1; gains not given"),
    "arm_integral_ratio": Parameter(0.2, 0.0, 0.5, "", "Eq. 4.1 (K_I zero as a fraction of ω)"),
    "velocity_filter_hz": Parameter(20.0, 5.0, 40.0, "Hz", "Section 4.3.3 first-order filter; corner not given"),
    "latency_s": Parameter(0.0, 0.0, 0.0072, "s", "Table 2.2: 6.11 ms for ³J‡, plus up to a servo tick"),
    "friction_scale": Parameter(1.0, 0.5, 2.0, "", "Corke's PUMA friction; PUMAs differ ~2× (Corke & Armstrong-Hélouvry 1994)"),
    "payload_mass_scale": Parameter(1.0, 0.5, 1.5, "", "Section 4.1.2 parts, typical masses (1.75 kg in all)"),
    "platform_omega_rad_s": Parameter(8.0, 4.0, 16.0, "rad/s", "Section 4.3.3 (M = I, g = 0); Aronson drives, not given"),
    "platform_zeta": Parameter(1.0, 1.0, 1.0, "", "critically damped (a well-tuned drive)", calibrated=False),
    "platform_integral_ratio": Parameter(0.05, 0.05, 0.05, "", "small integral action", calibrated=False),
    "stale_probability": Parameter(0.1, 0.0, 0.5, "", "Section 4.2.2 (asynchronous messages)", calibrated=False),
    "breakaway_ratio": Parameter(1.0, 1.0, 3.0, "", "stiction S/C; no published PUMA value found (sensitivity only)",
                                 calibrated=False),
}
EFFECTS = ("encoders", "sensor_from_encoders", "latency", "overrun", "stale_messages", "friction", "payload",
           "platform_servo", "arm_servo", "torque_saturation", "stiction")
#: The effects on unless told otherwise: all but stiction (whose breakaway has no published value).
DEFAULT_EFFECTS = tuple(e for e in EFFECTS if e != "stiction")
#: The large-signal effects: REPORT.md shows each one's part in the steps.
LARGE_SIGNAL_EFFECTS = ("torque_saturation", "stiction")
CALIBRATION_FILE = "testbed_calibration.json"


def _check_effect(effect: str) -> None:
    if effect not in EFFECTS:
        raise ConfigurationError(f"unknown testbed effect {effect!r}; effects: {', '.join(EFFECTS)}")


@dataclass(frozen=True)
class TestbedConfig:
    """Values of ``PARAMETERS`` and the effects switched on (default: ``DEFAULT_EFFECTS``).

    Parameters
    ----------
    values : dict
        Parameter name → value; missing ones take their default.
    effects : tuple of str
        The effects on, a subset of ``EFFECTS`` (stiction only with friction).
    seed : int
        Seed of the stale-message draws.
    integrator : str
        The scheme its runs integrate with: the one its stored calibration was fitted on (the
        report's Euler at the 0.3 ms tick). The encoders' quantisation makes the testbed's runs
        differ by whole counts between any two integrations, so a model fitted on one scheme is
        run on it (docs/integration.md).

    Raises
    ------
    ConfigurationError
        An unknown parameter or effect, a value outside its range, or stiction without friction.
    """

    __test__ = False

    values: dict = field(default_factory=dict)
    effects: tuple = DEFAULT_EFFECTS
    seed: int = 130
    integrator: str = "semi_implicit_euler"

    def __post_init__(self):
        unknown = set(self.values) - set(PARAMETERS)
        if unknown:
            raise ConfigurationError(f"unknown testbed parameters {sorted(unknown)}; known: {', '.join(PARAMETERS)}")
        for name, value in self.values.items():
            p = PARAMETERS[name]
            if not (p.low - 1e-12 <= float(value) <= p.high + 1e-12):
                raise ConfigurationError(f"testbed {name} = {value} is outside its range [{p.low}, {p.high}]")
        bad = set(self.effects) - set(EFFECTS)
        if bad:
            raise ConfigurationError(f"unknown testbed effects {sorted(bad)}; effects: {', '.join(EFFECTS)}")
        if "stiction" in self.effects and "friction" not in self.effects:
            raise ConfigurationError("testbed stiction needs the friction effect on")

    def __getitem__(self, name: str) -> float:
        return float(self.values.get(name, PARAMETERS[name].default))

    def without(self, effect: str) -> "TestbedConfig":
        """The same configuration with ``effect`` switched off (the ablation).

        Parameters
        ----------
        effect : str

        Returns
        -------
        TestbedConfig
        """
        _check_effect(effect)
        return replace(self, effects=tuple(e for e in self.effects if e != effect))

    def with_effect(self, effect: str) -> "TestbedConfig":
        """The same configuration with ``effect`` switched on as well.

        Parameters
        ----------
        effect : str

        Returns
        -------
        TestbedConfig
        """
        _check_effect(effect)
        return replace(self, effects=tuple(e for e in EFFECTS if e in self.effects or e == effect))

    def with_values(self, **values) -> "TestbedConfig":
        """A copy with some parameter values changed.

        Parameters
        ----------
        **values
            Parameter name → value.

        Returns
        -------
        TestbedConfig
        """
        return replace(self, values={**self.values, **values})


def puma_friction() -> JointFriction:
    """Corke's PUMA 560 friction referred to the joints: B·G², |G|·T_c+, |G|·|T_c−|.

    Returns
    -------
    JointFriction
    """
    gears = np.array([abs(link.gear_ratio) for link in load_akb()])
    b, cp, cn = (np.array(col) for col in zip(*CORKE_PUMA560_FRICTION))
    return JointFriction(b * gears**2, cp * gears, np.abs(cn) * gears)


def encoder_resolution(robot: Robot) -> np.ndarray:
    """One encoder count per coordinate of the cart + PUMA: platform ``PLATFORM_ENCODER``, arm
    2π / (``PUMA_COUNTS_PER_TURN`` |G|).

    Parameters
    ----------
    robot : Robot
        The bundled cart + PUMA 560.

    Returns
    -------
    numpy.ndarray, shape (robot.nq,)
    """
    out = np.zeros(robot.nq)
    out[robot.base_q] = PLATFORM_ENCODER
    out[robot.arm_q] = [2 * math.pi / (PUMA_COUNTS_PER_TURN * abs(link.gear_ratio)) for link in load_akb()]
    return out


def testbed_robot(config: TestbedConfig, robot: Robot | None = None) -> Robot:
    """The cart + PUMA with the payload at the flange when that effect is on.

    Parameters
    ----------
    config : TestbedConfig
    robot : Robot, optional
        Default: the bundled cart + PUMA 560.

    Returns
    -------
    Robot
    """
    robot = load_robot() if robot is None else robot
    if "payload" not in config.effects:
        return robot
    return with_payload(robot, PAYLOAD_JOINT, PAYLOAD_PARTS, config["payload_mass_scale"])


def _gains(config: TestbedConfig, robot: Robot) -> tuple[PIDGains | None, CartBase]:
    arm = None
    if "arm_servo" in config.effects:
        arm = PIDGains.from_bandwidth(config["arm_omega_rad_s"], config["arm_zeta"], robot.n_arm,
                                      config["arm_integral_ratio"], velocity_filter_hz=config["velocity_filter_hz"])
    base = CartBase()
    if "platform_servo" in config.effects:
        q0 = robot.configuration(base=base.eta0, arm=robot.nominal_q[robot.arm_q])
        inertia = np.diag(pin.crba(robot.model, robot.model.createData(), q0))[robot.base_v]
        base = CartBase(gains=PIDGains.from_bandwidth(config["platform_omega_rad_s"], config["platform_zeta"], 3,
                                                      config["platform_integral_ratio"], inertia=inertia,
                                                      velocity_filter_hz=config["velocity_filter_hz"]))
    return arm, base


def effects_of(config: TestbedConfig, robot: Robot) -> TestbedEffects:
    """The loop-side effects of ``config`` on ``robot``.

    Parameters
    ----------
    config : TestbedConfig
    robot : Robot

    Returns
    -------
    TestbedEffects
    """
    on = config.effects
    return TestbedEffects(
        encoder_resolution=tuple(encoder_resolution(robot)) if "encoders" in on else None,
        sensor_from_encoders="sensor_from_encoders" in on,
        latency_s=config["latency_s"] if "latency" in on else 0.0,
        overrun="overrun" in on and "latency" in on,
        stale_probability=config["stale_probability"] if "stale_messages" in on else 0.0,
        seed=config.seed)


def testbed_scenario(case: X.Case | str, rejection: bool, config: TestbedConfig, robot: Robot | None = None,
                     **overrides) -> Scenario:
    """One Chapter 5 case on the testbed configuration, as a scenario: the robot with its payload,
    the testbed's effects and friction are its parts (so a batch carries them).

    Parameters
    ----------
    case : Case or str
    rejection : bool
        With the report's law (True) or none.
    config : TestbedConfig
    robot : Robot, optional
        The cart + PUMA with its payload ([`testbed_robot`][inertial_dr.studies.cirsse130.testbed.testbed_robot]); default built from ``config``.
    **overrides
        Scenario fields (e.g. ``duration_s``).

    Returns
    -------
    Scenario
    """
    robot = testbed_robot(config) if robot is None else robot
    arm, base = _gains(config, robot)
    overrides.setdefault("integrator", config.integrator)
    return X.scenario(case, rejection, arm_gains=arm, base=base, robot=robot, testbed=effects_of(config, robot),
                      friction=friction_of(config), torque_limits="torque_saturation" in config.effects, **overrides)


def friction_of(config: TestbedConfig) -> JointFriction | None:
    """The arm's friction of ``config``: Corke's PUMA friction times ``friction_scale``, with
    breakaway torques ``breakaway_ratio`` times the Coulomb ones when stiction is on.

    Parameters
    ----------
    config : TestbedConfig

    Returns
    -------
    JointFriction or None
        None with the friction effect off.
    """
    if "friction" not in config.effects:
        return None
    friction = puma_friction().scaled(config["friction_scale"])
    return friction.with_breakaway(config["breakaway_ratio"]) if "stiction" in config.effects else friction


def run_case(case: X.Case | str, rejection: bool, config: TestbedConfig, robot: Robot | None = None,
             **overrides) -> SimResult:
    """One Chapter 5 case on the testbed configuration ([`testbed_scenario`][inertial_dr.studies.cirsse130.testbed.testbed_scenario], simulated).

    Parameters
    ----------
    case : Case or str
    rejection : bool
        With the report's law (True) or none.
    config : TestbedConfig
    robot : Robot, optional
        The cart + PUMA with its payload ([`testbed_robot`][inertial_dr.studies.cirsse130.testbed.testbed_robot]); default built from ``config``.
    **overrides
        Scenario fields (e.g. ``duration_s``).

    Returns
    -------
    SimResult
    """
    return simulate(testbed_scenario(case, rejection, config, robot, **overrides))


def run_cases(runs, **overrides) -> list[SimResult]:
    """Several testbed runs batched where they may be, each bit for bit its
    [`run_case`][inertial_dr.studies.cirsse130.testbed.run_case] result (``simulate_many`` with
    ``exact``).

    Parameters
    ----------
    runs : sequence of (case, rejection, config, robot)
        As ``run_case``'s arguments; ``robot`` the configuration's testbed robot.
    **overrides
        Scenario fields of every run.

    Returns
    -------
    list of SimResult
        In the order of ``runs``.

    Raises
    ------
    InertialDRError
        The first run that failed (a divergence or a refused scenario).
    """
    from inertial_dr.sim.batch import simulate_many

    scenarios = [testbed_scenario(case, rejection, config, robot, **overrides) for case, rejection, config, robot in runs]
    results = dict(simulate_many(scenarios, exact=True))
    for i in range(len(scenarios)):
        if isinstance(results[i], Exception):
            raise results[i]
    return [results[i] for i in range(len(scenarios))]


def stored_calibration() -> dict:
    """The stored result of ``inertial-dr calibrate`` (parameters, ranges, residuals, seed).

    Returns
    -------
    dict
        Empty when no calibration is stored.
    """
    path = resources.files("inertial_dr.data").joinpath(CALIBRATION_FILE)
    if not path.is_file():
        return {}
    return json.loads(path.read_text())


def testbed_config(effects=DEFAULT_EFFECTS) -> TestbedConfig:
    """The testbed configuration with the stored calibration's values (defaults where none is stored).

    Parameters
    ----------
    effects : tuple of str
        The effects on.

    Returns
    -------
    TestbedConfig

    Raises
    ------
    ConfigurationError
        A stored value outside its range (the file was edited by hand).
    """
    stored = stored_calibration()
    return TestbedConfig(values=dict(stored.get("parameters", {})), effects=tuple(effects),
                         seed=int(stored.get("seed", 130)))

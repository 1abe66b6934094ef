"""One closed-loop run described as data: the robot, its base and the base's disturbance, the
law, the servo, the sensor, the schedule and the plant's options. Angles in rad, lengths in m,
times in s."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from inertial_dr.bases.base import Base
from inertial_dr.bases.cart import CartBase
from inertial_dr.bases.disturbances import Disturbance, Zero, as_disturbance
from inertial_dr.control.laws import KinematicLaw, default_law
from inertial_dr.control.joint_servo import SERVO_INERTIA
from inertial_dr.control.servo import PIDGains
from inertial_dr.control.velocity import VelocityEstimator
from inertial_dr.core.checks import check_bool, check_choice, check_int, check_number
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import Robot
from inertial_dr.robots.loading import registered_name
from inertial_dr.sim.friction import JointFriction
from inertial_dr.sim.integrators import DEFAULT_INTEGRATOR, INTEGRATORS
from inertial_dr.sim.reference import ToolPath
from inertial_dr.sim.schedule import Schedule
from inertial_dr.sim.sensor import SensorModel
from inertial_dr.sim.testbed import TestbedEffects

#: A run longer than this many base ticks is refused (2**40 ticks: ~10 years at 0.3 ms).
MAX_TICKS = 2**40
#: The fields a scenario chooses from its robot and base when left at these values (see Scenario).
AUTO = {"law": "auto", "gravity": None}


@dataclass(frozen=True, eq=False)
class Scenario:
    """One closed-loop run.

    Parameters
    ----------
    duration_s : float
        Simulated time, s (at least one base tick).
    disturbance : Disturbance or callable, optional
        The base's commanded offsets δ(t) from its nominal configuration (None: none).
    law : KinematicLaw, "auto" or None
        The kinematic law; ``"auto"`` (default): the law the robot takes
        ([`default_law`][inertial_dr.control.laws.default_law]: J‡ for a spherical wrist, J† otherwise,
        K_c = I, σ_min = 0.1), which replaces it; None: no rejection, the arm holds its initial
        setpoint.
    robot : str or Robot
        The robot: a name or URDF path [`load_robot`][inertial_dr.robots.loading.load_robot] loads, or a loaded
        [`Robot`][inertial_dr.robots.robot.Robot] (a scenario file can name only the former). A name is kept as
        its registered name ([`registered_name`][inertial_dr.robots.loading.registered_name]: ``"ur5"`` is
        ``"cart_ur5"``).
    base : Base
        The base and its nominal configuration η0 (default the report's cart, [`CartBase`][inertial_dr.bases.cart.CartBase]).
    theta0 : array_like, optional
        Initial arm configuration (arm configuration coordinates); default the robot's nominal.
    arm_gains : PIDGains, optional
        Arm servo gains (default [`default_arm_gains`][inertial_dr.control.joint_servo.default_arm_gains]).
    servo_inertia : str
        The arm servo scales its command by ``"diagonal"`` M (the report's Eq. 4.1) or the
        ``"full"`` arm inertia (computed torque); ``"auto"`` (default): the diagonal M where its
        sampled loop is stable at the start, else the full one, chosen when the run starts
        ([`choose_servo_inertia`][inertial_dr.sim.servo_setup.choose_servo_inertia]).
    velocity_estimator : VelocityEstimator, optional
        The servo's velocity estimate (default: the report's filtered backward difference).
    schedule : Schedule
        Base tick and task periods.
    sensor : SensorModel
        End-point sensor noise and delay (at most ``duration_s``).
    integrator : str
        The integration scheme ([`SCHEMES`][inertial_dr.sim.integrators.SCHEMES]): ``"event_rk4"``
        (default: one RK4 step from each event to the next), ``"semi_implicit_euler"`` or
        ``"rk4"`` (a step per base tick; Euler is the report's own and pins the regression file
        ``tests/data/reproduce_ideal_metrics.csv``).
    gravity : bool or None
        Plant with gravity; None (default): as the base has it (``Base.gravity``: the cart and
        the ship with gravity, a free-floating spacecraft without).
    torque_limits : bool
        Servo torques clipped to the effort limits.
    reference : ToolPath, optional
        The tool's target when it moves (every law follows it; the errors are taken against it);
        None: hold the start pose.
    testbed : TestbedEffects, optional
        A testbed's loop-side imperfections (encoders, sensor from encoders, latency, overrun,
        stale messages); None: an ideal loop. Its sensor replaces ``sensor``, which must then be
        the default stand-in.
    friction : JointFriction, optional
        Friction on the arm's joints (the plant's τ + τ_f(v)); None: none. Servoed bases only.
    log_every : int
        Log one sensor sample in this many (the run must log at least two).
    name : str
        A label for tables and plots.
    """

    duration_s: float
    disturbance: Disturbance = field(default_factory=Zero)
    law: KinematicLaw | str | None = "auto"
    robot: str = "cart_puma"
    base: Base = field(default_factory=CartBase)
    theta0: np.ndarray | None = None
    arm_gains: PIDGains | None = None
    servo_inertia: str = "auto"
    velocity_estimator: VelocityEstimator | None = None
    schedule: Schedule = field(default_factory=Schedule)
    sensor: SensorModel = field(default_factory=SensorModel)
    integrator: str = DEFAULT_INTEGRATOR
    gravity: bool | None = None
    torque_limits: bool = True
    reference: ToolPath | None = None
    testbed: TestbedEffects | None = None
    friction: JointFriction | None = None
    log_every: int = 1
    name: str = "custom"
    #: the fields given as AUTO and chosen from the robot and base (``with_`` chooses them again)
    _auto: frozenset = field(init=False, repr=False, default=frozenset())

    def __post_init__(self):
        for name, kind in (("schedule", Schedule), ("sensor", SensorModel), ("base", Base)):
            if not isinstance(getattr(self, name), kind):
                raise ConfigurationError(f"{name} must be a {kind.__name__}, got {type(getattr(self, name)).__name__}")
        d = check_number(self.duration_s, "duration_s", positive=True)
        ticks = d / self.schedule.base_dt_s
        if ticks < 1 or not math.isfinite(ticks) or ticks > MAX_TICKS:
            raise ConfigurationError(
                f"duration_s must be between one base tick ({self.schedule.base_dt_s:g} s) and "
                f"{MAX_TICKS * self.schedule.base_dt_s:.3g} s, got {self.duration_s!r}")
        longest = self.base.max_duration_s
        if longest is not None and d > longest + 1e-9:
            raise ConfigurationError(f"duration_s = {d:g} s is longer than the {longest:g} s the {self.base.kind} "
                                     "base's motion covers")
        object.__setattr__(self, "disturbance", as_disturbance(self.disturbance))
        if self.base.motion == "prescribed" and not isinstance(self.disturbance, Zero):
            raise ConfigurationError(f"a {self.base.kind} base prescribes its own motion: disturbance must be none, "
                                     f"got {type(self.disturbance).__name__}")
        if self.law is not None and not isinstance(self.law, KinematicLaw) and self.law != "auto":
            raise ConfigurationError(f"law must be a KinematicLaw, \"auto\" or None, got {self.law!r}")
        if not (isinstance(self.robot, Robot) or (isinstance(self.robot, str) and self.robot)):
            raise ConfigurationError(f"robot must be a Robot, a robot name or a URDF path, got {self.robot!r}")
        if isinstance(self.robot, str):
            object.__setattr__(self, "robot", registered_name(self.robot))
        if self.reference is not None and not isinstance(self.reference, ToolPath):
            raise ConfigurationError(f"reference must be a ToolPath or None, got {type(self.reference).__name__}")
        if self.testbed is not None:
            if not isinstance(self.testbed, TestbedEffects):
                raise ConfigurationError(f"testbed must be TestbedEffects or None, got {type(self.testbed).__name__}")
            if self.sensor != SensorModel():
                raise ConfigurationError("the testbed's end-point sensor replaces the scenario's: give the scenario "
                                         "the default SensorModel()")
        if self.friction is not None and not isinstance(self.friction, JointFriction):
            raise ConfigurationError(f"friction must be JointFriction or None, got {type(self.friction).__name__}")
        if self.friction is not None and self.base.motion != "servoed":
            raise ConfigurationError(f"friction is modelled on servoed bases only, not on a {self.base.kind!r} base")
        if self.theta0 is not None:
            theta0 = np.asarray(self.theta0)
            if np.iscomplexobj(theta0) or theta0.ndim != 1 or not np.all(np.isfinite(theta0.astype(float))):
                raise ConfigurationError(f"theta0 must be a finite real vector, got {self.theta0!r}")
            object.__setattr__(self, "theta0", theta0.astype(float))
        if self.arm_gains is not None and not isinstance(self.arm_gains, PIDGains):
            raise ConfigurationError(f"arm_gains must be PIDGains, got {type(self.arm_gains).__name__}")
        check_choice(self.integrator, INTEGRATORS, "integrator")
        check_choice(self.servo_inertia, ("auto", *SERVO_INERTIA), "servo_inertia")
        if self.velocity_estimator is not None and not isinstance(self.velocity_estimator, VelocityEstimator):
            raise ConfigurationError(f"velocity_estimator must be a VelocityEstimator, got {self.velocity_estimator!r}")
        if self.gravity is not None:
            check_bool(self.gravity, "gravity")
        check_bool(self.torque_limits, "torque_limits")
        check_int(self.log_every, "log_every", minimum=1)
        sensor_period_s = self.schedule.sensor_ticks * self.schedule.base_dt_s
        most = (self.n_ticks - 1) // self.schedule.sensor_ticks  # the largest log_every that logs two samples
        if most < 1:
            raise ConfigurationError(f"duration_s must be longer than one sensor period ({sensor_period_s:g} s) for "
                                     f"the run to log at least 2 samples, got {self.duration_s!r}")
        if self.log_every > most:
            raise ConfigurationError(f"log_every must be at most {most} for a {d:g} s run to log at least 2 samples, "
                                     f"got {self.log_every!r}")
        if self.sensor.delay_s > d:  # the delay line holds every reading in flight: bounded by the run
            raise ConfigurationError(f"sensor delay_s ({self.sensor.delay_s:g} s) must be at most the run's "
                                     f"duration_s ({d:g} s)")
        if not isinstance(self.name, str):
            raise ConfigurationError(f"name must be a string, got {self.name!r}")
        self._choose_auto()

    def _choose_auto(self) -> None:
        """Replace the fields left at [`AUTO`][inertial_dr.sim.scenario.AUTO] by what the robot and base take,
        last, once every other field is checked."""
        auto = frozenset(k for k, v in AUTO.items() if isinstance(getattr(self, k), type(v)) and getattr(self, k) == v)
        object.__setattr__(self, "_auto", auto)
        if "gravity" in auto:
            object.__setattr__(self, "gravity", self.base.gravity)
        if "law" in auto:
            from inertial_dr.sim.loop import robot_for  # it runs scenarios: loaded after this module

            object.__setattr__(self, "law", default_law(robot_for(self)))

    @property
    def auto_fields(self) -> frozenset:
        """The fields given as [`AUTO`][inertial_dr.sim.scenario.AUTO] and chosen from the robot and base."""
        return self._auto

    def periodic_tasks(self) -> tuple:
        """The parts' own periodic tasks, beside the schedule's three (a sensor at its own rate).

        Returns
        -------
        tuple of PeriodicTask
        """
        return self.sensor.tasks()

    @property
    def robot_name(self) -> str:
        """The robot's name, as outputs and saved runs record it."""
        return self.robot if isinstance(self.robot, str) else self.robot.name

    @property
    def n_ticks(self) -> int:
        """Base ticks the run integrates."""
        return int(round(self.duration_s / self.schedule.base_dt_s))

    def with_(self, **changes) -> "Scenario":
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and their new values.

        Returns
        -------
        Scenario

        Raises
        ------
        ConfigurationError
            A changed value is invalid.
        """
        auto = {k: AUTO[k] for k in self._auto if k not in changes}  # chosen again, for the changed scenario
        return replace(self, **auto, **changes)

    def describe(self) -> dict:
        """The scenario as plain data, stored with saved runs: ``scenario_file.scenario_from_dict``
        reads it back (see [`inertial_dr.sim.scenario_file`][inertial_dr.sim.scenario_file]).

        Returns
        -------
        dict
            JSON-serialisable; parts that cannot be written are described, not refused.
        """
        from inertial_dr.sim.scenario_file import scenario_to_dict

        return scenario_to_dict(self, strict=False)

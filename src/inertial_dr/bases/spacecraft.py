"""A free-floating base: the arm on a spacecraft in orbit (the report's Section 6.2, item 5).

Nothing drives the bus: its free-flyer joint is unactuated (zero servo gains) and it reacts to the
arm, in zero gravity. Its disturbances are the bus's attitude-control actuators, acting as
external wrenches on the bus: a [`ThrusterPulse`][inertial_dr.bases.spacecraft.ThrusterPulse] (a force at a point of the bus, so it
changes the system's momentum) and a [`WheelTorque`][inertial_dr.bases.spacecraft.WheelTorque] (a reaction-wheel couple on the bus:
it changes the angular momentum of the bus + arm, the wheel's own being outside the model). The
plant that applies them is [`FreeFloatingPlant`][inertial_dr.sim.free_floating_plant.FreeFloatingPlant].

For the kinematic laws the tool's Jacobian on this base is the generalized Jacobian J*
([`inertial_dr.kinematics.generalized_jacobian`][inertial_dr.kinematics.generalized_jacobian]), chosen by the loop from ``motion == "free"``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import pinocchio as pin

from inertial_dr.bases.base import Base
from inertial_dr.control.laws.base import JACOBIANS
from inertial_dr.core.checks import check_choice, check_number, check_vector
from inertial_dr.core.errors import ConfigurationError, ShapeError
from inertial_dr.robots import Robot

#: The bus at the inertial origin, unrotated: [x, y, z, qx, qy, qz, qw].
IDENTITY_POSE = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


def _vector(x, n: int, name: str) -> np.ndarray:
    try:
        return check_vector(x, n, name)
    except ShapeError as exc:  # a scenario field: a configuration error like the others
        raise ConfigurationError(str(exc)) from None


def _window(start_s, duration_s, where: str) -> tuple[float, float]:
    return (check_number(start_s, f"{where}.start_s", minimum=0.0),
            check_number(duration_s, f"{where}.duration_s", minimum=0.0))


@dataclass(frozen=True, eq=False)
class ThrusterPulse:
    """A thruster firing a constant force at a point of the bus over [start, start + duration).

    Parameters
    ----------
    start_s, duration_s : float
        When it fires and for how long, s (≥ 0).
    force_N : array_like, shape (3,)
        The force in bus coordinates, N.
    point_m : array_like, shape (3,)
        Where it acts, in bus coordinates from the bus's centre, m.
    """

    start_s: float
    duration_s: float
    force_N: np.ndarray
    point_m: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        start, duration = _window(self.start_s, self.duration_s, "ThrusterPulse")
        object.__setattr__(self, "start_s", start)
        object.__setattr__(self, "duration_s", duration)
        object.__setattr__(self, "force_N", _vector(self.force_N, 3, "force_N"))
        object.__setattr__(self, "point_m", _vector(self.point_m, 3, "point_m"))

    def wrench(self, t: float) -> np.ndarray:
        """The wrench on the bus at time ``t``, about the bus's centre in bus coordinates.

        Parameters
        ----------
        t : float
            s.

        Returns
        -------
        numpy.ndarray, shape (6,)
            [force N; torque N·m].
        """
        if not self.start_s <= t < self.start_s + self.duration_s:
            return np.zeros(6)
        return np.r_[self.force_N, np.cross(self.point_m, self.force_N)]

    @property
    def impulse_Ns(self) -> np.ndarray:
        """The linear impulse it delivers, N·s (bus coordinates)."""
        return self.force_N * self.duration_s


@dataclass(frozen=True, eq=False)
class WheelTorque:
    """A reaction-wheel torque on the bus over [start, start + duration): constant, or
    ``torque_Nm · sin(2π (t − start) / period_s + phase_rad)`` when ``period_s > 0``.

    Parameters
    ----------
    start_s, duration_s : float
        s (≥ 0).
    torque_Nm : array_like, shape (3,)
        Torque (amplitude) in bus coordinates, N·m.
    period_s : float
        0: constant.
    phase_rad : float
        The sine's phase at ``start_s`` (π/2: a cosine, so the bus's rate oscillates about zero).
    """

    start_s: float
    duration_s: float
    torque_Nm: np.ndarray
    period_s: float = 0.0
    phase_rad: float = 0.0

    def __post_init__(self):
        start, duration = _window(self.start_s, self.duration_s, "WheelTorque")
        object.__setattr__(self, "start_s", start)
        object.__setattr__(self, "duration_s", duration)
        object.__setattr__(self, "torque_Nm", _vector(self.torque_Nm, 3, "torque_Nm"))
        object.__setattr__(self, "period_s", check_number(self.period_s, "period_s", minimum=0.0))
        object.__setattr__(self, "phase_rad", check_number(self.phase_rad, "phase_rad"))

    def wrench(self, t: float) -> np.ndarray:
        """The wrench on the bus at time ``t`` (a pure couple).

        Parameters
        ----------
        t : float
            s.

        Returns
        -------
        numpy.ndarray, shape (6,)
            [0; torque N·m], bus coordinates.
        """
        if not self.start_s <= t < self.start_s + self.duration_s:
            return np.zeros(6)
        scale = 1.0 if self.period_s == 0 else np.sin(2 * np.pi * (t - self.start_s) / self.period_s + self.phase_rad)
        return np.r_[np.zeros(3), scale * self.torque_Nm]


@dataclass(frozen=True, eq=False)
class FreeFloatingBase(Base):
    """An unactuated spacecraft bus (a free-flyer joint), in zero gravity.

    Parameters
    ----------
    eta0 : array_like, shape (7,)
        The bus's initial pose [x, y, z (m), qx, qy, qz, qw] in the inertial frame (unit quaternion).
    actuators : tuple of ThrusterPulse or WheelTorque
        The bus's attitude-control actuators, the run's disturbance.
    law_jacobian : {"generalized", "fixed"}
        The Jacobian the kinematic law inverts ([`inertial_dr.control.laws.base.JACOBIANS`][inertial_dr.control.laws.base.JACOBIANS]):
        J* (default), or the fixed-base one, as a law designed on the ground would (for comparison).

    Raises
    ------
    ConfigurationError
        A pose of the wrong size or a quaternion far from unit norm, or an actuator of another type.
    """

    eta0: np.ndarray = field(default_factory=IDENTITY_POSE.copy)
    actuators: tuple = ()
    law_jacobian: str = "generalized"
    kind: ClassVar[str] = "spacecraft"
    motion: ClassVar[str] = "free"
    gravity: ClassVar[bool] = False  # in orbit

    def __post_init__(self):
        eta0 = _vector(self.eta0, 7, "eta0")
        norm = np.linalg.norm(eta0[3:])
        if abs(norm - 1.0) > 1e-6:
            raise ConfigurationError(f"eta0's quaternion [qx, qy, qz, qw] must have unit norm, got {norm:.6g}")
        eta0[3:] /= norm
        object.__setattr__(self, "eta0", eta0)
        actuators = tuple(self.actuators)
        bad = [type(a).__name__ for a in actuators if not isinstance(a, (ThrusterPulse, WheelTorque))]
        if bad:
            raise ConfigurationError(f"actuators must be ThrusterPulse or WheelTorque, got {bad}")
        object.__setattr__(self, "actuators", actuators)
        object.__setattr__(self, "law_jacobian", check_choice(self.law_jacobian, JACOBIANS, "law_jacobian"))

    def check_robot(self, robot: Robot) -> None:
        """Refuse a robot whose base is not one free-flyer joint.

        Parameters
        ----------
        robot : Robot
            The arm on its base.

        Raises
        ------
        ConfigurationError
            ``robot``'s base joints are not a single free-flyer joint.
        """
        joints = [robot.model.joints[robot.model.getJointId(j)] for j in robot.base_joints]
        if len(joints) != 1 or joints[0].shortname() != pin.JointModelFreeFlyer().shortname():
            raise ConfigurationError(f"a free-floating base needs one free-flyer base joint; {robot.name} has "
                                     f"{list(robot.base_joints)} (load it with base='spacecraft')")

    def breakpoints_s(self) -> tuple[float, ...]:
        """The actuators' switching instants (each one's start and end).

        Returns
        -------
        tuple of float
            s, sorted.
        """
        return tuple(sorted({e for a in self.actuators for e in (a.start_s, a.start_s + a.duration_s)}))

    def wrench(self, t: float) -> np.ndarray:
        """The actuators' total wrench on the bus at ``t``.

        Parameters
        ----------
        t : float
            s.

        Returns
        -------
        numpy.ndarray, shape (6,)
            [force N; torque N·m] about the bus's centre, bus coordinates.
        """
        out = np.zeros(6)
        for a in self.actuators:
            out += a.wrench(t)
        return out

    def describe(self) -> dict:
        """The base as plain data: kind, η0 and the actuators.

        Returns
        -------
        dict
            JSON-serialisable.
        """
        acts = [{"kind": type(a).__name__, **{k: (v.tolist() if isinstance(v, np.ndarray) else v)
                                               for k, v in vars(a).items()}} for a in self.actuators]
        return {"kind": self.kind, "eta0": self.eta0.tolist(), "actuators": acts, "law_jacobian": self.law_jacobian}

"""What the closed loop needs of a base: the joints the arm is mounted on, and how they move.

A base kind says how its joints (``robot.base_q`` / ``robot.base_v``) move during a run:

* ``"servoed"``: a servo drives them to ``eta0 + δ(t)`` (the report's cart);
* ``"prescribed"``: their motion is given, and the arm's dynamics respond to it exactly (a ship,
  far heavier than the arm, whose reaction on it is neglected);
* ``"free"``: nothing drives them; they respond to the arm (a free-floating spacecraft).

A base that is not servoed keeps [`Base.servo_gains`][inertial_dr.bases.base.Base.servo_gains]'s zero gains, so the joint servo
commands no torque on its joints. Which plant integrates a base kind is chosen once, in
[`inertial_dr.sim.plant.plant_for`][inertial_dr.sim.plant.plant_for].
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from inertial_dr.control.servo import PIDGains
from inertial_dr.robots import Robot

#: How a base's joints move (see the module note).
BASE_MOTIONS = ("servoed", "prescribed", "free")


class Base(ABC):
    """A base kind. Subclasses are frozen dataclasses with an ``eta0`` field (the base joints'
    nominal configuration, shape ``(robot.base_q.size,)``) and set ``kind`` and ``motion``."""

    #: the name scenario files and provenance use
    kind: ClassVar[str] = ""
    #: one of [`BASE_MOTIONS`][inertial_dr.bases.base.BASE_MOTIONS]
    motion: ClassVar[str] = "servoed"
    #: the Jacobian a law inverts on this base (see ``control.laws.base.JACOBIANS``)
    law_jacobian: ClassVar[str] = "fixed"
    #: whether the base's world has gravity: a scenario's default (a free-floating spacecraft's has none)
    gravity: ClassVar[bool] = True
    #: the longest run the base can carry, s (None: any; a recorded motion's log ends)
    max_duration_s: float | None = None
    eta0: np.ndarray

    @abstractmethod
    def check_robot(self, robot: Robot) -> None:
        """Refuse a robot this base cannot carry.

        Parameters
        ----------
        robot : Robot
            The arm on its base.

        Raises
        ------
        ConfigurationError
            ``robot``'s base joints do not fit this base.
        """

    def servo_gains(self, robot: Robot, q0: np.ndarray) -> PIDGains:
        """The base servo's gains. This default is the rule for a base that is not servoed: zero
        gains on every base joint, so the servo commands no torque on them; a servoed base
        overrides it.

        Parameters
        ----------
        robot : Robot
            The arm on its base.
        q0 : numpy.ndarray, shape (robot.model.nq,)
            The start configuration.

        Returns
        -------
        PIDGains
            Gains for the base joints.
        """
        return PIDGains.zero(robot.base_v.size)

    def breakpoints_s(self) -> tuple[float, ...]:
        """The instants at which the base's motion or forcing is not smooth (a ramp's end, an
        actuator switching): event steps end there too, so no high-order step straddles a jump
        in a derivative. None by default.

        Returns
        -------
        tuple of float
            s, sorted.
        """
        return ()

    def setpoints(self, disturbance, t: np.ndarray) -> np.ndarray | None:
        """The base servo's setpoints at times ``t``. This default is the rule for a base that is
        not servoed: none (its setpoints stay at η0, and its gains are zero); a servoed base
        overrides it.

        Parameters
        ----------
        disturbance : Disturbance
            The scenario's δ(t).
        t : numpy.ndarray, shape (k,)
            s.

        Returns
        -------
        numpy.ndarray, shape (k, robot.base_q.size), or None
        """
        return None

    @abstractmethod
    def describe(self) -> dict:
        """The base as plain data, for scenario files and provenance.

        Returns
        -------
        dict
            JSON-serialisable, with a ``"kind"`` key.
        """

"""The report's base: a cart whose three joints (track, pan about the vertical, tilt) are servoed
to a setpoint. The disturbance is what the cart is commanded to do; the arm's controller never
sees it. The cart's servo is Eq. 4.1 with M = I and g = 0 (Section 4.3.3).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import pinocchio as pin

from inertial_dr.bases.base import Base
from inertial_dr.control.servo import PIDGains
from inertial_dr.core.checks import check_vector
from inertial_dr.core.errors import ConfigurationError, ShapeError
from inertial_dr.robots import Robot

#: The cart's coordinates, in the order of its joints: track (m), pan (rad), tilt (rad).
CART_AXES = ("track", "pan", "tilt")
#: The cart's rotational axes by name → index into its coordinates. Pan is joint 2 (about the
#: vertical Z0), tilt joint 3.
CART_ROTATION_AXES: dict[str, int] = {"pan": 1, "tilt": 2}


@dataclass(frozen=True, eq=False)
class CartBase(Base):
    """Three servoed cart joints commanded to ``eta0 + δ(t)``.

    Parameters
    ----------
    eta0 : array_like, shape (3,)
        The nominal cart configuration η0 [track m, pan rad, tilt rad]: where the arm's law and
        servo assume the cart is.
    gains : PIDGains, optional
        The cart servo's gains (torques: M = I); default [`servo_gains`][inertial_dr.bases.cart.CartBase.servo_gains].
    """

    eta0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gains: PIDGains | None = None
    kind: ClassVar[str] = "cart"
    motion: ClassVar[str] = "servoed"

    def __post_init__(self):
        try:
            object.__setattr__(self, "eta0", check_vector(self.eta0, 3, "eta0"))
        except ShapeError as exc:  # a scenario field: a configuration error like the others
            raise ConfigurationError(str(exc)) from None
        if self.gains is not None and (not isinstance(self.gains, PIDGains) or self.gains.n != 3):
            raise ConfigurationError("the cart's gains must be PIDGains for 3 joints")

    def check_robot(self, robot: Robot) -> None:
        """Refuse a robot that has no three base joints to servo.

        Parameters
        ----------
        robot : Robot
            The arm on its base.

        Raises
        ------
        ConfigurationError
            ``robot`` does not have exactly 3 base joints.
        """
        if robot.base_v.size != 3:
            raise ConfigurationError(f"a cart base needs 3 base joints; {robot.name} has {list(robot.base_joints)}")

    def servo_gains(self, robot: Robot, q0: np.ndarray) -> PIDGains:
        """``gains``, or the default: ω = 8 rad/s, ζ = 0.8 on each joint's inertia at ``q0``, as one
        would tune the cart drives.

        Parameters
        ----------
        robot : Robot
            The arm on its base.
        q0 : numpy.ndarray, shape (robot.model.nq,)
            Full configuration (base and arm) whose joint-space inertia diagonal scales the default.

        Returns
        -------
        PIDGains
            Gains for the 3 cart joints.
        """
        if self.gains is not None:
            return self.gains
        M = pin.crba(robot.model, robot.model.createData(), q0)
        inertia = np.diag(M)[robot.base_v]
        return PIDGains.from_bandwidth(omega=8.0, zeta=0.8, n=3, integral_ratio=0.2, inertia=inertia,
                                       velocity_filter_hz=20.0)

    def setpoints(self, disturbance, t):
        """η0 + δ(t) (see [`Base.setpoints`][inertial_dr.bases.base.Base.setpoints]).

        Parameters
        ----------
        disturbance : Disturbance
        t : numpy.ndarray, shape (k,)

        Returns
        -------
        numpy.ndarray, shape (k, 3)
        """
        return self.eta0 + disturbance(t)

    def describe(self) -> dict:
        """The base as plain data (kind, η0, and the gains if set), for scenario files and provenance.

        Returns
        -------
        dict
            JSON-serialisable description.
        """
        out = {"kind": self.kind, "eta0": self.eta0.tolist()}
        if self.gains is not None:
            out["gains"] = self.gains.describe()
        return out

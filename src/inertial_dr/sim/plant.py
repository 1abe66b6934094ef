"""The plant: the robot's rigid-body dynamics integrated over base ticks with the torque held.

A [`Plant`][inertial_dr.sim.plant.Plant] advances ``(q, v)`` in place by ``count`` ticks of length ``h`` under a held
torque. [`RigidBodyPlant`][inertial_dr.sim.plant.RigidBodyPlant] is Pinocchio's ABA with an integrator on the configuration
manifold (``pin.integrate``); for a model whose configuration is a plain vector (revolute and
prismatic joints only) the manifold is Rⁿ and integration is addition, done in place. Peers (the
MuJoCo plant of ``inertial-dr bench``) implement the same interface. [`FrictionPlant`][inertial_dr.sim.plant.FrictionPlant] adds
joint friction ([`inertial_dr.sim.friction`][inertial_dr.sim.friction]) to the rigid bodies.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import pinocchio as pin

from inertial_dr.core.checks import check_choice
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import Robot

INTEGRATORS = ("semi_implicit_euler", "rk4")


def without_gravity(model: pin.Model) -> pin.Model:
    """A copy of ``model`` with zero gravity.

    Parameters
    ----------
    model : pin.Model

    Returns
    -------
    pin.Model
    """
    out = model.copy()
    out.gravity = pin.Motion.Zero()
    return out


class Plant(ABC):
    """What the closed loop needs of a plant."""

    @abstractmethod
    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, h: float, count: int) -> None:
        """Advance ``q`` and ``v`` in place by ``count`` ticks of ``h`` s, τ held.

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
            Configuration, updated in place.
        v : numpy.ndarray, shape (nv,)
            Velocity, updated in place.
        tau : numpy.ndarray, shape (nv,)
            Joint torques/forces (N·m, N), held over the ticks.
        h : float
            Tick length, s.
        count : int
            Number of ticks (≥ 0).
        """


class RigidBodyPlant(Plant):
    """Pinocchio's forward dynamics (ABA) of ``robot``, integrated per tick.

    Parameters
    ----------
    robot : Robot
    integrator : {"semi_implicit_euler", "rk4"}
        ``"semi_implicit_euler"`` (symplectic: ``v += h·a; q ← q ⊕ h·v``, one ABA call a tick,
        bounded energy error) or ``"rk4"`` (classical, four calls, for convergence checks).
    gravity : bool
        False: integrate the model with zero gravity.

    Raises
    ------
    ConfigurationError
        An unknown ``integrator``.
    """

    def __init__(self, robot: Robot, integrator: str = "semi_implicit_euler", gravity: bool = True):
        self.integrator = check_choice(integrator, INTEGRATORS, "integrator")
        model = robot.model if gravity else without_gravity(robot.model)
        self.model = model
        self.data = model.createData()
        self.vector_space = robot.is_vector_space
        self.step = self._euler if integrator == "semi_implicit_euler" else self._rk4

    def _integrate(self, q, dq):
        return q + dq if self.vector_space else pin.integrate(self.model, q, dq)

    def _euler(self, q, v, tau, h, count):
        """Advance ``q`` and ``v`` in place by ``count`` ticks of ``h`` s, τ held (``step``; this is
        the semi-implicit Euler one, ``rk4`` has the same signature).

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
            Configuration, updated in place.
        v : numpy.ndarray, shape (nv,)
            Velocity, updated in place.
        tau : numpy.ndarray, shape (nv,)
            Joint torques/forces (N·m, N), held.
        h : float
            Tick length, s.
        count : int
            Number of ticks.
        """
        model, data, aba = self.model, self.data, pin.aba
        if self.vector_space:
            for _ in range(count):
                v += h * aba(model, data, q, v, tau)
                q += h * v
            return
        integrate = pin.integrate
        for _ in range(count):
            v += h * aba(model, data, q, v, tau)
            q[:] = integrate(model, q, h * v)

    def _rk4(self, q, v, tau, h, count):
        model, data, aba, integrate = self.model, self.data, pin.aba, self._integrate
        for _ in range(count):
            a1 = aba(model, data, q, v, tau).copy()
            v2 = v + 0.5 * h * a1
            a2 = aba(model, data, integrate(q, 0.5 * h * v), v2, tau).copy()
            v3 = v + 0.5 * h * a2
            a3 = aba(model, data, integrate(q, 0.5 * h * v2), v3, tau).copy()
            v4 = v + h * a3
            a4 = aba(model, data, integrate(q, h * v3), v4, tau).copy()
            q[:] = integrate(q, h / 6.0 * (v + 2 * v2 + 2 * v3 + v4))
            v += h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)

    step = _euler  # replaced per instance in __init__


class FrictionPlant(RigidBodyPlant):
    """[`RigidBodyPlant`][inertial_dr.sim.plant.RigidBodyPlant] with joint friction on some joints: each tick the ABA sees
    τ + τ_f(v) (semi-implicit Euler; the friction is evaluated at the tick's start velocity).

    Parameters
    ----------
    robot : Robot
    friction : JointFriction
        Friction of the joints ``joints`` (velocity indices).
    joints : array_like of int
        Velocity indices the friction acts on (e.g. ``robot.arm_v``).
    gravity : bool
        False: integrate the model with zero gravity.

    Raises
    ------
    ConfigurationError
        ``friction`` is for another number of joints than ``joints``, or the robot's
        configuration is not a plain vector.
    """

    def __init__(self, robot: Robot, friction, joints, gravity: bool = True):
        super().__init__(robot, "semi_implicit_euler", gravity)
        self.joints = np.asarray(joints, dtype=int)
        if friction.n != self.joints.size:
            raise ConfigurationError(f"friction for {friction.n} joints, applied to {self.joints.size}")
        if not self.vector_space:
            raise ConfigurationError(f"FrictionPlant needs a vector-space robot; {robot.name} is not one")
        self.friction = friction
        self._tau = np.zeros(robot.nv)
        self.step = self._euler_with_friction

    def _euler_with_friction(self, q, v, tau, h, count):
        model, data, aba, torque, joints, total = (self.model, self.data, pin.aba, self.friction.torque,
                                                   self.joints, self._tau)
        for _ in range(count):
            np.copyto(total, tau)
            total[joints] += torque(v[joints])
            v += h * aba(model, data, q, v, total)
            q += h * v


def plant_for(robot: Robot, base, integrator: str = "semi_implicit_euler", gravity: bool = True) -> Plant:
    """The plant a run on ``base`` integrates by default: one rule per base motion (see
    [`inertial_dr.bases.base`][inertial_dr.bases.base]). A servoed base's joints are ordinary joints of the rigid-body
    model.

    Parameters
    ----------
    robot : Robot
    base : Base
        The scenario's base.
    integrator : {"semi_implicit_euler", "rk4"}
    gravity : bool
        False: zero gravity.

    Returns
    -------
    Plant

    Raises
    ------
    ConfigurationError
        A base motion no plant here integrates, gravity on a free-floating base, or an unknown
        ``integrator``.
    """
    if base.motion == "servoed":
        return RigidBodyPlant(robot, integrator, gravity)
    if base.motion == "prescribed":  # the base's trajectory is given; the arm's dynamics respond to it
        from inertial_dr.sim.prescribed_plant import PrescribedBasePlant

        return PrescribedBasePlant(robot, base, integrator, gravity)
    if base.motion == "free":  # in orbit: zero gravity, the bus's actuators as an external wrench
        if gravity:
            raise ConfigurationError(f"a {base.kind!r} base floats in zero gravity: run it with gravity=False")
        from inertial_dr.sim.free_floating_plant import FreeFloatingPlant  # it builds on this module

        return FreeFloatingPlant(robot, base, integrator)
    raise ConfigurationError(f"no plant integrates a {base.kind!r} base whose joints are {base.motion}")

"""The plant of a free-floating base: ABA with the bus's actuator wrench as an external force,
integrated on the configuration manifold (``pin.integrate``), in zero gravity.

The plant counts its own time (ticks × h since it was made), because the actuators' wrench
([`wrench`][inertial_dr.bases.spacecraft.FreeFloatingBase.wrench]) is a function of time and each
integrator stage needs it at its own instant. Pinocchio's ``fext`` is per joint, in the joint's
frame: the wrench is given in bus coordinates about the bus's centre, the free-flyer joint's
origin, so it enters as it is.

Without actuators the system's momentum about its centre of mass is conserved
([`centroidal_momentum`][inertial_dr.kinematics.generalized_jacobian.centroidal_momentum]); how well each
integrator keeps it is in the README (``inertial-dr space``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.core.checks import check_choice
from inertial_dr.robots import Robot
from inertial_dr.sim.plant import INTEGRATORS, Plant, without_gravity


class FreeFloatingPlant(Plant):
    """Forward dynamics of an arm on a free-floating bus, the bus's actuators applied.

    Parameters
    ----------
    robot : Robot
        Its base joint a free-flyer (``load_robot(..., base="spacecraft")``).
    base : FreeFloatingBase
        Supplies the actuators' wrench ``base.wrench(t)``.
    integrator : {"semi_implicit_euler", "rk4"}
        As [`RigidBodyPlant`][inertial_dr.sim.plant.RigidBodyPlant] (the symplectic default; RK4 on the
        manifold for accuracy).

    Raises
    ------
    ConfigurationError
        An unknown ``integrator``.
    """

    def __init__(self, robot: Robot, base, integrator: str = "semi_implicit_euler"):
        self.integrator = check_choice(integrator, INTEGRATORS, "integrator")
        self.model = without_gravity(robot.model)
        self.data = self.model.createData()
        self.base = base
        self.t = 0.0
        self._joint = robot.model.joints[robot.model.getJointId(robot.base_joints[0])].id
        self._fext = [pin.Force.Zero() for _ in range(self.model.njoints)]
        self._actuated = len(base.actuators) > 0
        self.step = self._euler if integrator == "semi_implicit_euler" else self._rk4

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float) -> np.ndarray:
        """v̇ at (q, v) under τ and the actuators' wrench at ``t``.

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
        v : numpy.ndarray, shape (nv,)
        tau : numpy.ndarray, shape (nv,)
            Joint torques (the bus's entries are zero: it is unactuated).
        t : float
            s.

        Returns
        -------
        numpy.ndarray, shape (nv,)
        """
        if not self._actuated:
            return pin.aba(self.model, self.data, q, v, tau).copy()
        self._fext[self._joint] = pin.Force(self.base.wrench(t))
        return pin.aba(self.model, self.data, q, v, tau, self._fext).copy()

    def _euler(self, q, v, tau, h, count):
        """Advance ``q`` and ``v`` in place by ``count`` ticks of ``h`` s, τ held (``step``;
        semi-implicit Euler: ``v += h·a; q ← q ⊕ h·v``; ``rk4`` has the same signature).

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
            Configuration, updated in place.
        v : numpy.ndarray, shape (nv,)
            Velocity, updated in place.
        tau : numpy.ndarray, shape (nv,)
            Joint torques (N·m, N), held.
        h : float
            Tick length, s.
        count : int
            Number of ticks.
        """
        model, accel = self.model, self.acceleration
        for _ in range(count):
            v += h * accel(q, v, tau, self.t)
            q[:] = pin.integrate(model, q, h * v)
            self.t += h

    def _rk4(self, q, v, tau, h, count):
        model, accel, integrate = self.model, self.acceleration, pin.integrate
        for _ in range(count):
            t = self.t
            a1 = accel(q, v, tau, t)
            v2 = v + 0.5 * h * a1
            a2 = accel(integrate(model, q, 0.5 * h * v), v2, tau, t + 0.5 * h)
            v3 = v + 0.5 * h * a2
            a3 = accel(integrate(model, q, 0.5 * h * v2), v3, tau, t + 0.5 * h)
            v4 = v + h * a3
            a4 = accel(integrate(model, q, h * v3), v4, tau, t + h)
            q[:] = integrate(model, q, h / 6.0 * (v + 2 * v2 + 2 * v3 + v4))
            v += h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
            self.t += h

    step = _euler  # replaced per instance in __init__

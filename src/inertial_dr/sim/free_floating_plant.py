"""The plant of a free-floating base: ABA with the bus's actuator wrench as an external force,
integrated on the configuration manifold (``pin.integrate``), in zero gravity.

The actuators' wrench ([`wrench`][inertial_dr.bases.spacecraft.FreeFloatingBase.wrench]) is a
function of time: each integrator stage evaluates it at its own instant of the run's clock. Pinocchio's ``fext`` is per joint, in the joint's
frame: the wrench is given in bus coordinates about the bus's centre, the free-flyer joint's
origin, so it enters as it is.

Without actuators the system's momentum about its centre of mass is conserved
([`centroidal_momentum`][inertial_dr.kinematics.generalized_jacobian.centroidal_momentum]); how well each
integrator keeps it is in the README (``inertial-dr space``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.robots import Robot
from inertial_dr.sim.integrators import STEPPERS, stepper_of
from inertial_dr.sim.plant import Plant, without_gravity


class FreeFloatingPlant(Plant):
    """Forward dynamics of an arm on a free-floating bus, the bus's actuators applied; a batch's
    members each on their own bus.

    Parameters
    ----------
    robot : Robot
        Its base joint a free-flyer (``load_robot(..., base="spacecraft")``).
    bases : FreeFloatingBase or sequence of FreeFloatingBase
        Supply the actuators' wrench ``base.wrench(t)``, one per member.
    integrator : {"semi_implicit_euler", "rk4"}
        As [`RigidBodyPlant`][inertial_dr.sim.plant.RigidBodyPlant] (the symplectic default; RK4 on the
        manifold for accuracy).

    Raises
    ------
    ConfigurationError
        An unknown ``integrator``.
    """

    def __init__(self, robot: Robot, bases, integrator: str = "semi_implicit_euler"):
        self.integrator = stepper_of(integrator)
        self.model = without_gravity(robot.model)
        self.data = self.model.createData()
        self.vector_space = robot.is_vector_space
        self.bases = list(bases) if isinstance(bases, (list, tuple)) else [bases]
        self.base = self.bases[0]
        self._joint = robot.model.joints[robot.model.getJointId(robot.base_joints[0])].id
        self._fext = [pin.Force.Zero() for _ in range(self.model.njoints)]
        self._out = np.zeros((0, robot.nv))
        self._interval = None  # the (sub)step being taken, for the actuators' one-sided values

    def advance(self, Q, V, TAU, t0, h, count):
        """As [`Plant.advance`][inertial_dr.sim.plant.Plant.advance], with the steps split at the actuators' switching instants: a
        pulse that starts or ends inside a step would put a jump inside an RK4 step (an O(h)
        error). Each (sub)step's stages see the actuators as they are inside it (their one-sided
        value at its ends).

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq)
            Configurations, updated in place.
        V : numpy.ndarray, shape (N, nv)
            Velocities, updated in place.
        TAU : numpy.ndarray, shape (N, nv)
            Joint torques/forces (N·m, N), held.
        t0 : float
            Time at the start, s.
        h : float
            Step, s.
        count : int
            Number of steps.
        """
        t_end = t0 + count * h
        cuts = sorted({e for base in self.bases for a in base.actuators
                       for e in (a.start_s, a.start_s + a.duration_s) if t0 < e < t_end})
        if not cuts:  # no switch inside: one pass, stages at its ends one-sided
            self._interval = (t0, t_end)
            super().advance(Q, V, TAU, t0, h, count)
            self._interval = None
            return
        stepper, grid = STEPPERS[self.integrator], t0 + h * np.arange(count + 1)
        for a, b in zip(grid[:-1], grid[1:]):
            inside = [e for e in cuts if a < e < b]
            for lo, hi in zip([a] + inside, inside + [b]):
                self._interval = (lo, hi)
                stepper(self, Q, V, TAU, lo, hi - lo, 1, self.vector_space)
        self._interval = None

    def acceleration(self, Q, V, TAU, t):
        """ABA of each member under τ and its bus actuators' wrench at ``t``.

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq)
        V : numpy.ndarray, shape (N, nv)
        TAU : numpy.ndarray, shape (N, nv)
            Joint torques/forces (N·m, N).
        t : float
            s.

        Returns
        -------
        numpy.ndarray, shape (N, nv)
            May be a buffer the next call reuses.
        """
        if self._interval is not None:  # the one-sided value at a step's ends
            lo, hi = self._interval
            t = min(max(t, lo + 1e-9 * (hi - lo)), hi - 1e-9 * (hi - lo))
        if self._out.shape != V.shape:
            self._out = np.zeros(V.shape)
        out = self._out
        for j, base in enumerate(self.bases[: Q.shape[0]]):
            model, data = self.dynamics(j)
            if base.actuators:
                self._fext[self._joint] = pin.Force(base.wrench(t))
                out[j] = pin.aba(model, data, Q[j], V[j], TAU[j], self._fext)
            else:
                out[j] = pin.aba(model, data, Q[j], V[j], TAU[j])
        return out

    def keep(self, rows: np.ndarray) -> None:
        """Keep only the members ``rows`` (a batch whose other members stopped).

        Parameters
        ----------
        rows : numpy.ndarray of int
        """
        super().keep(rows)
        self.bases = [self.bases[i] for i in rows]

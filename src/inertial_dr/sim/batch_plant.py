"""The plant of a batch: N copies of one robot advanced together, Pinocchio's batched ABA
(``pin.abaInParallel`` over a ``pin.ModelPool``) with the integration vectorised over members.

States are stacked row-wise, ``Q`` (N, nq) and ``V`` (N, nv), C-contiguous; their transposes
are the (nq, N) column stacks Pinocchio's parallel routines read, without a copy. On a
vector-space robot integration is an elementwise update of the whole stack (the same arithmetic
as [`RigidBodyPlant`][inertial_dr.sim.plant.RigidBodyPlant]); on others each member goes through
``pin.integrate``.

``abaInParallel`` evaluates ABA in Pinocchio's WORLD convention, ``pin.aba`` (the single run's
plant) in LOCAL: the accelerations agree to rounding (~1e-14 relative), not bit for bit.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.core.checks import check_choice, check_int
from inertial_dr.robots import Robot
from inertial_dr.sim.plant import INTEGRATORS, without_gravity


def model_pool(model: pin.Model, threads: int) -> pin.ModelPool:
    """A pool of ``model`` with one Data per thread, for Pinocchio's ``*InParallel`` routines.

    Parameters
    ----------
    model : pinocchio.Model
    threads : int
        Threads (≥ 1).

    Returns
    -------
    pinocchio.ModelPool

    Raises
    ------
    ConfigurationError
        ``threads`` is not an integer ≥ 1.
    """
    return pin.ModelPool(model, check_int(threads, "threads", minimum=1))


class BatchPlant:
    """Forward dynamics of N members of ``robot`` (ABA), integrated per tick with τ held.

    Parameters
    ----------
    robot : Robot
    integrator : str
        ``"semi_implicit_euler"`` or ``"rk4"`` (as [`RigidBodyPlant`][inertial_dr.sim.plant.RigidBodyPlant]).
    gravity : bool
        False: the model with zero gravity.
    threads : int
        Threads of the batched ABA (>= 1).

    Raises
    ------
    ConfigurationError
        An unknown ``integrator`` or ``threads`` < 1.
    """

    def __init__(self, robot: Robot, integrator: str = "semi_implicit_euler", gravity: bool = True,
                 threads: int = 1):
        self.integrator = check_choice(integrator, INTEGRATORS, "integrator")
        model = robot.model if gravity else without_gravity(robot.model)
        self.model = model
        self.threads = check_int(threads, "threads", minimum=1)
        self.pool = model_pool(model, self.threads)
        self.vector_space = robot.is_vector_space
        self._a = np.empty((0, model.nv))
        self.step = self._euler if self.integrator == "semi_implicit_euler" else self._rk4

    def _aba(self, Q, V, TAU) -> np.ndarray:
        """Accelerations (N, nv) of the stacks, into a reused buffer."""
        if self._a.shape != V.shape:
            self._a = np.empty(V.shape)
        pin.abaInParallel(self.threads, self.pool, Q.T, V.T, TAU.T, self._a.T)
        return self._a

    def _integrate(self, Q, dQ):
        """Q ⊕ dQ per member (new array)."""
        if self.vector_space:
            return Q + dQ
        return np.array([pin.integrate(self.model, q, dq) for q, dq in zip(Q, dQ)]).reshape(Q.shape)

    def _euler(self, Q: np.ndarray, V: np.ndarray, TAU: np.ndarray, h: float, count: int) -> None:
        """Advance the stacks in place by ``count`` ticks of ``h`` s, τ held (``step``; this is the
        semi-implicit Euler one, ``v += h·a; q ← q ⊕ h·v``; ``rk4`` has the same signature).

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq)
            Configurations, C-contiguous, updated in place.
        V : numpy.ndarray, shape (N, nv)
            Velocities, C-contiguous, updated in place.
        TAU : numpy.ndarray, shape (N, nv)
            Joint torques/forces (N·m, N), held.
        h : float
            Tick length, s.
        count : int
            Number of ticks.
        """
        for _ in range(count):
            a = self._aba(Q, V, TAU)
            a *= h
            V += a
            if self.vector_space:
                Q += h * V
            else:
                Q[:] = self._integrate(Q, h * V)

    def _rk4(self, Q: np.ndarray, V: np.ndarray, TAU: np.ndarray, h: float, count: int) -> None:
        """Classical RK4 per tick (four batched ABA calls), in place on the stacks."""
        integrate = self._integrate
        for _ in range(count):
            a1 = self._aba(Q, V, TAU).copy()
            v2 = V + 0.5 * h * a1
            a2 = self._aba(integrate(Q, 0.5 * h * V), v2, TAU).copy()
            v3 = V + 0.5 * h * a2
            a3 = self._aba(integrate(Q, 0.5 * h * v2), v3, TAU).copy()
            v4 = V + h * a3
            a4 = self._aba(integrate(Q, h * v3), v4, TAU).copy()
            Q[:] = integrate(Q, h / 6.0 * (V + 2 * v2 + 2 * v3 + v4))
            V += h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)

    step = _euler  # replaced per instance in __init__

"""The plant of a prescribed base: hybrid dynamics, the base's motion given and the arm's computed.

Each tick the base joints are set to the base's trajectory (``base.trajectory(t)`` → q_b, v_b, a_b)
and the arm's accelerations follow from the rigid-body equations with the base's acceleration
known (Pinocchio's CRBA and RNEA on the whole model):

    M_aa a_a = τ_a − [RNEA(q, v, [a_b; 0])]_a,

which is exact: the base's accelerations enter the arm's equations through M_ab and the
velocity terms. The base torques are whatever keeps the base on its trajectory (the ship is far
heavier than the arm: its reaction is neglected) and are never needed. The arm is integrated as
the rigid-body plant does (semi-implicit Euler, or RK4 with the base at each stage's time); the
base is set exactly at every tick, so it follows its trajectory to rounding, and the arm's error
is the integrator's alone (measured in tests/test_ship_base.py: halving the tick changes the
tool by O(h)).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.core.arrays import as_slice
from inertial_dr.robots import Robot
from inertial_dr.sim._kernels import solve_upper_spd
from inertial_dr.sim.integrators import stepper_of
from inertial_dr.sim.plant import Plant, without_gravity

#: Samples of base trajectory evaluated at once.
CHUNK_TICKS = 4096


class PrescribedBasePlant(Plant):
    """Hybrid dynamics of ``robot`` on bases whose joints follow ``base.trajectory``; a batch's
    members each follow their own base.

    Parameters
    ----------
    robot : Robot
    bases : Base or sequence of Base
        Prescribed bases with ``trajectory(t) -> (q, v, a)`` over their joints, one per member.
    integrator : {"semi_implicit_euler", "rk4"}
    gravity : bool
        False: zero gravity.

    Raises
    ------
    ConfigurationError
        An unknown ``integrator``.
    """

    constrained = True

    def __init__(self, robot: Robot, bases, integrator: str = "semi_implicit_euler", gravity: bool = True):
        self.integrator = stepper_of(integrator)
        self.model = robot.model if gravity else without_gravity(robot.model)
        self.data = self.model.createData()
        self.bases = list(bases) if isinstance(bases, (list, tuple)) else [bases]
        self.base, self.robot = self.bases[0], robot
        self.bq, self.bv = as_slice(robot.base_q), as_slice(robot.base_v)
        self.av, self.aq = as_slice(robot.arm_v), as_slice(robot.arm_q)
        self.vector_space = robot.is_vector_space
        self._chunks = [_Trajectory(b) for b in self.bases]
        self._a = np.zeros(robot.nv)
        self._out = np.zeros((0, robot.nv))
        self._base_acc = np.zeros((len(self.bases), self.bv.stop - self.bv.start))

    def arm_acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, base_acc: np.ndarray,
                         member: int = 0) -> np.ndarray:
        """a_a = M_aa⁻¹ (τ_a − RNEA(q, v, [a_b; 0])_a) (see the module note).

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
            Configuration (base part on its trajectory).
        v : numpy.ndarray, shape (nv,)
            Velocity.
        tau : numpy.ndarray, shape (nv,)
            Torques (the base part is ignored).
        base_acc : numpy.ndarray, shape (n_base,)
            The base joints' prescribed accelerations.
        member : int
            The member's row (whose model it is, where members have their own).

        Returns
        -------
        numpy.ndarray, shape (n_arm,)
            The arm's joint accelerations.
        """
        a, av = self._a, self.av
        a[self.bv] = base_acc
        a[av] = 0.0
        model, data = self.dynamics(member)
        rhs = tau[av] - pin.rnea(model, data, q, v, a)[av]
        M = pin.crba(model, data, q)[av, av]  # CRBA fills the upper triangle, which the solve reads
        out = np.empty_like(rhs)
        if not solve_upper_spd(M, rhs, out):  # a non-finite state: NaN, which the loop reports as a divergence
            out[:] = np.nan
        return out

    def constrain(self, Q, V, t):
        """Each member's base joints on its trajectory at ``t`` (and its acceleration kept for
        [`acceleration`][inertial_dr.sim.prescribed_plant.PrescribedBasePlant.acceleration] at the same ``t``).

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq)
        V : numpy.ndarray, shape (N, nv)
        t : float
            s.
        """
        for j, chunk in enumerate(self._chunks[: Q.shape[0]]):
            Q[j, self.bq], V[j, self.bv], self._base_acc[j] = chunk.at(t)

    def acceleration(self, Q, V, TAU, t):
        """The base's prescribed accelerations and the arm's response, per member (the base part
        of ``Q``, ``V`` already on the trajectory at ``t``: [`constrain`][inertial_dr.sim.prescribed_plant.PrescribedBasePlant.constrain]).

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
        if self._out.shape != V.shape:
            self._out = np.zeros(V.shape)
        out = self._out
        for j in range(Q.shape[0]):
            out[j, self.bv] = self._base_acc[j]
            out[j, self.av] = self.arm_acceleration(Q[j], V[j], TAU[j], self._base_acc[j], j)
        return out

    def advance(self, Q, V, TAU, t0, h, count):
        """As [`Plant.advance`][inertial_dr.sim.plant.Plant.advance], the bases' trajectories sampled on the steps' grid.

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
        dt = self.time_grid_s or (h if self.integrator == "semi_implicit_euler" else 0.5 * h)
        for chunk in self._chunks:
            chunk.on_grid(dt)
        super().advance(Q, V, TAU, t0, h, count)

    def prepare(self, times: np.ndarray) -> None:
        """Sample each member's trajectory at the instants the next steps will evaluate, at once.

        Parameters
        ----------
        times : numpy.ndarray
            s, on ``time_grid_s``.
        """
        for chunk in self._chunks:
            chunk.prepare(times, self.time_grid_s)

    def keep(self, rows: np.ndarray) -> None:
        """Keep only the members ``rows`` (a batch whose other members stopped).

        Parameters
        ----------
        rows : numpy.ndarray of int
        """
        super().keep(rows)
        self.bases = [self.bases[i] for i in rows]
        self._chunks = [self._chunks[i] for i in rows]
        self._base_acc = self._base_acc[rows]


class _Trajectory:
    """A base's trajectory sampled many instants at once, so each sample is computed once: on
    the grid the integrator steps on, ``CHUNK_TICKS`` samples at a time (``dt``: the step, or
    half of it for RK4's midpoints), or at the instants a run's next steps will evaluate
    ([`prepare`][inertial_dr.sim.prescribed_plant._Trajectory.prepare]). An instant neither covers
    (an error check's half steps) is sampled on its own."""

    def __init__(self, base):
        self.base = base
        self.dt = None
        self._first, self._chunk = 0, None  # the chunk's first grid index, and its samples
        self._index = None  # prepared: grid index → row of the samples

    def prepare(self, times: np.ndarray, dt: float) -> None:
        """Sample the instants ``times`` (on a grid of ``dt``) at once, for the steps to come.

        Parameters
        ----------
        times : numpy.ndarray
            s.
        dt : float
            The grid they lie on, s.
        """
        index = np.unique(np.round(np.asarray(times) / dt).astype(np.int64))
        self.dt, self._chunk = dt, self.base.trajectory(index * dt)
        self._index = {int(i): j for j, i in enumerate(index)}

    def at(self, t: float):
        """(q_b, v_b, a_b) at ``t``."""
        if self.dt is not None:
            k = t / self.dt
            i = round(k)
            if abs(k - i) < 1e-6:  # on the grid
                if self._index is not None:
                    j = self._index.get(i)
                else:
                    j = i - self._first
                    if self._chunk is None or not 0 <= j < CHUNK_TICKS:
                        self._first, j = i, 0
                        self._chunk = self.base.trajectory((i + np.arange(CHUNK_TICKS)) * self.dt)
                if j is not None:
                    q, v, a = self._chunk
                    return q[j], v[j], a[j]
        q, v, a = self.base.trajectory(np.array([t]))
        return q[0], v[0], a[0]

    def on_grid(self, dt: float) -> None:
        """Sample every ``dt`` s from now on (unless prepared)."""
        if dt != self.dt and self._index is None:
            self.dt, self._chunk = dt, None

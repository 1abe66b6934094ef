"""The plant of a prescribed base: hybrid dynamics, the base's motion given and the arm's computed.

Each tick the base joints are set to the base's trajectory (``base.trajectory(t)`` → q_b, v_b, a_b)
and the arm's accelerations follow from the rigid-body equations with the base's acceleration
known (Pinocchio's CRBA and RNEA on the whole model):

    M_aa a_a = τ_a − [RNEA(q, v, [a_b; 0])]_a,

which is exact: the base's accelerations enter the arm's equations through M_ab and the
velocity terms. The solve with M_aa is ABA on the arm's own model
([`arm_model`][inertial_dr.sim.prescribed_plant.arm_model]: without gravity and at rest, ABA is
M_aa⁻¹ τ, and M_aa does not depend on where the base is). A batch of more than one (members of one
model) makes the RNEA call for all members at once (``pin.rneaInParallel``, bit for bit ``pin.rnea``);
the ABA calls stay one per member (``pin.abaInParallel`` works in world coordinates and differs
from ``pin.aba`` by up to 1e-12 relative, which a law at its limits amplifies past 1e-12). The base torques are whatever keeps the base on its trajectory (the ship is far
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
from inertial_dr.sim.integrators import stepper_of
from inertial_dr.core.checks import check_int
from inertial_dr.sim.plant import Plant, without_gravity

#: Samples of base trajectory evaluated at once.
CHUNK_TICKS = 4096
#: How near (in grid steps) an instant must be to a grid point, or to an instant announced off
#: the grid, to be read as it.
_ON_GRID = 1e-6


def arm_model(model: pin.Model, first_arm_joint: int) -> pin.Model:
    """The arm's own model: the joints from ``first_arm_joint`` on (a chain below the base's) with
    their bodies' inertias and armature, rooted at the world, without gravity. Its mass matrix is
    the full model's arm block M_aa.

    Parameters
    ----------
    model : pinocchio.Model
    first_arm_joint : int
        Index of the arm's first joint; every joint from it on is the arm's.

    Returns
    -------
    pinocchio.Model
    """
    arm = pin.Model()
    new = {model.parents[first_arm_joint]: 0}
    for j in range(first_arm_joint, model.njoints):
        new[j] = arm.addJoint(new[model.parents[j]], model.joints[j], model.jointPlacements[j], model.names[j])
        arm.appendBodyToJoint(new[j], model.inertias[j], pin.SE3.Identity())
    arm.armature = model.armature[model.joints[first_arm_joint].idx_v:].copy()
    arm.gravity.setZero()
    return arm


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
    threads : int
        Threads of a batch's dynamics (≥ 1).

    Raises
    ------
    ConfigurationError
        An unknown ``integrator``, or ``threads`` < 1.
    """

    constrained = True

    def __init__(self, robot: Robot, bases, integrator: str = "semi_implicit_euler", gravity: bool = True,
                 threads: int = 1):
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
        self.threads = check_int(threads, "threads", minimum=1)
        self._first_arm_joint = next(j for j in range(1, robot.model.njoints)
                                     if robot.model.joints[j].idx_v == self.av.start)
        self._arms: dict[int, tuple] = {}  # id(model) → (its arm's model, data)
        self._pool = None  # a batch's, made at its first call
        # the instants the next steps evaluate (``prepare``): (grid, grid index → column, q, v, a
        # of shape (N, T, n_base)); None: each member's trajectory sampled on the steps' grid
        self._prepared = None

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
        arm, arm_data = self._arm(model)
        return pin.aba(arm, arm_data, q[self.aq], np.zeros_like(rhs), rhs).copy()

    def _arm(self, model: pin.Model) -> tuple:
        """(the arm's own model, its data) of ``model``, made once."""
        own = self._arms.get(id(model))
        if own is None:
            arm = arm_model(model, self._first_arm_joint)
            own = self._arms[id(model)] = (arm, arm.createData())
        return own

    def _batched(self, Q, V, TAU, out) -> None:
        """The members' accelerations: one RNEA call for all, then each one's ABA (module note)."""
        if self._pool is None:
            self._pool = pin.ModelPool(self.model, self.threads)
        n = Q.shape[0]
        out[:, self.bv] = self._base_acc[:n]
        out[:, self.av] = 0.0
        bias = np.reshape(pin.rneaInParallel(self.threads, self._pool, Q.T, V.T, out.T), (self.model.nv, -1)).T
        rhs = TAU[:, self.av] - bias[:, self.av]
        arm, arm_data = self._arm(self.model)
        zero = np.zeros(rhs.shape[1])
        for j, (q, r) in enumerate(zip(Q[:, self.aq], rhs)):
            out[j, self.av] = pin.aba(arm, arm_data, q, zero, r)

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
        n = Q.shape[0]
        if self._prepared is not None:
            dt, index, off, q, v, a = self._prepared
            k = t / dt
            i = round(k)
            if abs(k - i) < _ON_GRID:
                j = index.get(i)
            else:  # off the grid (a periodic task's instant): announced to within a rounding
                u = round(k / _ON_GRID)
                j = next((off[x] for x in (u, u - 1, u + 1) if x in off), None)
            if j is not None:  # every member's sample at once
                Q[:, self.bq], V[:, self.bv], self._base_acc[:n] = q[:n, j], v[:n, j], a[:n, j]
                return
            for j, base in enumerate(self.bases[:n]):  # an instant the steps did not announce
                (Q[j, self.bq],), (V[j, self.bv],), (self._base_acc[j],) = base.trajectory(np.array([t]))
            return
        for j, chunk in enumerate(self._chunks[:n]):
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
        out, n = self._out, Q.shape[0]
        if n > 1 and self.member_models is None:
            self._batched(Q, V, TAU, out)
            return out
        for j in range(n):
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
        if self._prepared is None:
            dt = self.time_grid_s or (h if self.integrator == "semi_implicit_euler" else 0.5 * h)
            for chunk in self._chunks:
                chunk.on_grid(dt)
        super().advance(Q, V, TAU, t0, h, count)

    def prepare(self, times: np.ndarray) -> None:
        """Sample each member's trajectory at the instants the next steps will evaluate, at once.

        Parameters
        ----------
        times : numpy.ndarray
            s: on ``time_grid_s``, or between its points (a periodic task's instants, and the
            stages of the steps they end).
        """
        dt = self.time_grid_s
        k = np.asarray(times, dtype=float) / dt
        on = np.abs(k - np.round(k)) < _ON_GRID
        index = np.unique(np.round(k[on]).astype(np.int64))
        off = np.unique(np.asarray(times, dtype=float)[~on])  # between the grid's points: at their own instants
        samples = [base.trajectory(np.r_[index * dt, off]) for base in self.bases]
        self._prepared = (dt, {int(i): j for j, i in enumerate(index)},
                          {round(t / dt / _ON_GRID): index.size + j for j, t in enumerate(off)},
                          *(np.stack([s[k] for s in samples]) for k in range(3)))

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
        if self._prepared is not None:
            self._prepared = (*self._prepared[:3], *(x[rows] for x in self._prepared[3:]))


class _Trajectory:
    """A base's trajectory sampled many instants at once, so each sample is computed once: on
    the grid the integrator steps on, ``CHUNK_TICKS`` samples at a time (``dt``: the step, or
    half of it for RK4's midpoints). An instant off the grid is sampled on its own. (Runs that
    announce their steps' instants use [`PrescribedBasePlant.prepare`][inertial_dr.sim.prescribed_plant.PrescribedBasePlant.prepare] instead.)"""

    def __init__(self, base):
        self.base = base
        self.dt = None
        self._first, self._chunk = 0, None  # the chunk's first grid index, and its samples

    def at(self, t: float):
        """(q_b, v_b, a_b) at ``t``."""
        if self.dt is not None:
            k = t / self.dt
            i = round(k)
            if abs(k - i) < _ON_GRID:  # on the grid
                j = i - self._first
                if self._chunk is None or not 0 <= j < CHUNK_TICKS:
                    self._first, j = i, 0
                    self._chunk = self.base.trajectory((i + np.arange(CHUNK_TICKS)) * self.dt)
                q, v, a = self._chunk
                return q[j], v[j], a[j]
        q, v, a = self.base.trajectory(np.array([t]))
        return q[0], v[0], a[0]

    def on_grid(self, dt: float) -> None:
        """Sample every ``dt`` s from now on."""
        if dt != self.dt:
            self.dt, self._chunk = dt, None

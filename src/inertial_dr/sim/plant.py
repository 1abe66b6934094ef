"""The plant: the robot's rigid-body dynamics integrated over base ticks with the torque held.

A [`Plant`][inertial_dr.sim.plant.Plant] advances ``(q, v)`` in place by ``count`` ticks of length ``h`` under a held
torque. [`RigidBodyPlant`][inertial_dr.sim.plant.RigidBodyPlant] is Pinocchio's ABA with an integrator on the configuration
manifold (``pin.integrate``); for a model whose configuration is a plain vector (revolute and
prismatic joints only) the manifold is Rⁿ and integration is addition, done in place. Peers (the
MuJoCo plant of ``inertial-dr bench``) implement the same interface. [`FrictionPlant`][inertial_dr.sim.friction_plant.FrictionPlant] adds
joint friction ([`inertial_dr.sim.friction`][inertial_dr.sim.friction]) to the rigid bodies.
"""

from __future__ import annotations

from abc import ABC

import numpy as np
import pinocchio as pin

from inertial_dr.core.checks import check_int
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import Robot
from inertial_dr.sim.integrators import INTEGRATORS, STEPPERS, stepper_of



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
    """What the closed loop needs of a plant: advance a batch of states, torques held.

    A plant of Pinocchio's dynamics implements [`acceleration`][inertial_dr.sim.plant.Plant.acceleration] (and, with prescribed
    coordinates, [`constrain`][inertial_dr.sim.plant.Plant.constrain]); [`advance`][inertial_dr.sim.plant.Plant.advance] then runs the scenario's integrator
    ([`inertial_dr.sim.integrators`][inertial_dr.sim.integrators]). A peer that integrates itself (MuJoCo) overrides
    [`advance`][inertial_dr.sim.plant.Plant.advance].

    Attributes
    ----------
    model : pinocchio.Model
        The model integrated (gravity as the scenario has it).
    integrator : str
        One of `INTEGRATORS`.
    vector_space : bool
        The configuration is a plain vector (revolute and prismatic joints only).
    max_members : int or None
        The most members one call may advance (None: any number).
    constrained : bool
        Some coordinates are prescribed ([`constrain`][inertial_dr.sim.plant.Plant.constrain] puts them on their values).
    clock_s : float
        The time of the state [`step`][inertial_dr.sim.plant.Plant.step] advances, s (from 0 at the plant's making).
    time_grid_s : float or None
        The grid the run's steps and stages fall on, s (set by the run; None: the steps' own), for
        plants that tabulate time-dependent inputs (a prescribed base's trajectory).
    member_models : list of pinocchio.Model or None
        Each member's own model, where the members' robots differ in mass properties (a payload;
        [`use_member_models`][inertial_dr.sim.plant.Plant.use_member_models]); None: every member integrates ``model``.
    """

    clock_s: float = 0.0
    time_grid_s: float | None = None
    constrained: bool = False
    model: pin.Model
    integrator: str = "semi_implicit_euler"
    vector_space: bool = True
    max_members: int | None = None
    member_models: list | None = None

    def use_member_models(self, models, datas=None) -> None:
        """Give each member its own model: robots of one kinematics whose mass properties differ
        (a payload at the flange). ``model`` is then the first member's.

        Parameters
        ----------
        models : sequence of pinocchio.Model
            One per member, in the stacks' order (gravity as the scenario has it).
        datas : sequence of pinocchio.Data, optional
            Their workspaces (default: new ones).
        """
        self.member_models = list(models)
        self._member_datas = [m.createData() for m in models] if datas is None else list(datas)
        self.model, self.data = self.member_models[0], self._member_datas[0]

    def dynamics(self, j: int) -> tuple:
        """The model and workspace member row ``j`` integrates.

        Parameters
        ----------
        j : int
            Row of the stacks.

        Returns
        -------
        tuple of (pinocchio.Model, pinocchio.Data)
        """
        if self.member_models is None:
            return self.model, self.data
        return self.member_models[j], self._member_datas[j]

    def acceleration(self, Q: np.ndarray, V: np.ndarray, TAU: np.ndarray, t: float) -> np.ndarray:
        """v̇ of each member at time ``t``.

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
        raise NotImplementedError(f"{type(self).__name__} integrates itself: use advance()")

    def constrain(self, Q: np.ndarray, V: np.ndarray, t: float) -> None:
        """Put the prescribed coordinates on their values at ``t``, in place (none here).

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq)
        V : numpy.ndarray, shape (N, nv)
        t : float
            s.
        """

    def integrate(self, Q: np.ndarray, dQ: np.ndarray) -> np.ndarray:
        """Q ⊕ dQ per member.

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq)
        dQ : numpy.ndarray, shape (N, nv)

        Returns
        -------
        numpy.ndarray, shape (N, nq)
            A new array.
        """
        if self.vector_space:
            return Q + dQ
        return np.array([pin.integrate(self.model, q, dq) for q, dq in zip(Q, dQ)]).reshape(Q.shape)

    def chart_rate(self, Q: np.ndarray, U: np.ndarray, V: np.ndarray) -> np.ndarray:
        """dexp⁻¹ per member: the rate of U that moves Q ⊕ U at velocity V (Pinocchio's
        ``dIntegrate`` in U, solved), V itself on a vector space.

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq)
        U, V : numpy.ndarray, shape (N, nv)

        Returns
        -------
        numpy.ndarray, shape (N, nv)
        """
        if self.vector_space:
            return V.copy()
        if Q.ndim == 1:
            return np.linalg.solve(pin.dIntegrate(self.model, Q, U, pin.ARG1), V)
        return np.array([np.linalg.solve(pin.dIntegrate(self.model, q, u, pin.ARG1), v) for q, u, v in zip(Q, U, V)])

    def advance(self, Q: np.ndarray, V: np.ndarray, TAU: np.ndarray, t0: float, h: float, count: int) -> None:
        """Advance the stacks in place by ``count`` steps of ``h`` s from time ``t0``, τ held.

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq)
            Configurations, C-contiguous, updated in place.
        V : numpy.ndarray, shape (N, nv)
            Velocities, C-contiguous, updated in place.
        TAU : numpy.ndarray, shape (N, nv)
            Joint torques/forces (N·m, N), held.
        t0 : float
            Time at the start, s (the run's clock: prescribed motion and actuators read it).
        h : float
            Step, s.
        count : int
            Number of steps (≥ 0).
        """
        STEPPERS[self.integrator](self, Q, V, TAU, t0, h, count, self.vector_space)

    def prepare(self, times: np.ndarray) -> None:
        """The instants the next steps will evaluate (step ends and midpoints), for plants that
        tabulate time-dependent inputs; nothing here.

        Parameters
        ----------
        times : numpy.ndarray
            s, on ``time_grid_s``.
        """

    def keep(self, rows: np.ndarray) -> None:
        """Keep only the members ``rows`` (a batch whose other members stopped); plants with
        per-member parts (bases, friction, models) drop the others'.

        Parameters
        ----------
        rows : numpy.ndarray of int
        """
        if self.member_models is not None:
            self.use_member_models([self.member_models[i] for i in rows], [self._member_datas[i] for i in rows])

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, h: float, count: int) -> None:
        """One state advanced in place by ``count`` steps of ``h`` s, τ held: [`advance`][inertial_dr.sim.plant.Plant.advance] on a
        batch of one, the plant keeping its own clock from t = 0 (so one instance serves one run).

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
            Configuration, updated in place.
        v : numpy.ndarray, shape (nv,)
            Velocity, updated in place.
        tau : numpy.ndarray, shape (nv,)
            Joint torques/forces (N·m, N), held over the steps.
        h : float
            Step, s.
        count : int
            Number of steps (≥ 0).
        """
        t0 = self.clock_s
        Q, V = q.reshape(1, -1), v.reshape(1, -1)
        if Q.base is None or V.base is None:  # not views (non-contiguous input): write back after
            Q, V = Q.copy(), V.copy()
        self.advance(Q, V, np.reshape(tau, (1, -1)), t0, h, count)
        q[:], v[:] = Q[0], V[0]
        self.clock_s = t0 + count * h


class PeerPlant(Plant):
    """A plant that integrates one state itself (another library's dynamics, e.g. MuJoCo's): it
    implements `step`, and runs a batch of one."""

    max_members = 1

    def advance(self, Q, V, TAU, t0, h, count):
        """`step` on the batch's one row, in place, from the run's clock ``t0``.

        Parameters
        ----------
        Q : numpy.ndarray, shape (1, nq)
        V : numpy.ndarray, shape (1, nv)
        TAU : numpy.ndarray, shape (1, nv)
        t0 : float
            s.
        h : float
            Step, s.
        count : int
            Number of steps.
        """
        self.clock_s = t0  # the run's clock: a peer reused for another run starts it again
        self.step(Q[0], V[0], TAU[0], h, count)


class RigidBodyPlant(Plant):
    """Pinocchio's forward dynamics (ABA) of ``robot``.

    A batch of one calls ``pin.aba``; a larger one ``pin.abaInParallel`` over a model pool, which
    evaluates in Pinocchio's WORLD convention: the accelerations agree with ``pin.aba``'s to
    rounding (~1e-14 relative), not bit for bit.

    Parameters
    ----------
    robot : Robot
    integrator : {"semi_implicit_euler", "rk4"}
        ``"semi_implicit_euler"`` (symplectic: ``v += h·a; q ← q ⊕ h·v``, one ABA call a step,
        bounded energy error) or ``"rk4"`` (classical, four calls).
    gravity : bool
        False: integrate the model with zero gravity.
    threads : int
        Threads of the batched ABA (≥ 1).

    Raises
    ------
    ConfigurationError
        An unknown ``integrator``, or ``threads`` < 1.
    """

    def __init__(self, robot: Robot, integrator: str = "semi_implicit_euler", gravity: bool = True,
                 threads: int = 1):
        self.integrator = stepper_of(integrator)
        model = robot.model if gravity else without_gravity(robot.model)
        self.model = model
        self.data = model.createData()
        self.vector_space = robot.is_vector_space
        self.threads = check_int(threads, "threads", minimum=1)
        self._pool = None
        self._a = np.empty((0, model.nv))

    def advance(self, Q, V, TAU, t0, h, count):
        """As [`Plant.advance`][inertial_dr.sim.plant.Plant.advance]; a batch of one steps its row (the same arithmetic, without
        the batch axis's per-tick cost).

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
        if Q.shape[0] == 1:
            Q, V, TAU = Q[0], V[0], TAU[0]
        STEPPERS[self.integrator](self, Q, V, TAU, t0, h, count, self.vector_space)

    def integrate(self, Q, dQ):
        """As [`Plant.integrate`][inertial_dr.sim.plant.Plant.integrate], also on one member's row (nq,).

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq) or (nq,)
        dQ : numpy.ndarray, shape (N, nv) or (nv,)

        Returns
        -------
        numpy.ndarray
            A new array, shaped as ``Q``.
        """
        if Q.ndim == 1:
            return Q + dQ if self.vector_space else pin.integrate(self.model, Q, dQ)
        return super().integrate(Q, dQ)

    def acceleration(self, Q, V, TAU, t):
        """ABA of each member (``t`` unused: the dynamics do not depend on time); of one member
        for rows of shape (nq,).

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
        if Q.ndim == 1:
            return pin.aba(self.model, self.data, Q, V, TAU)
        if self._a.shape != V.shape:
            self._a = np.empty(V.shape)
        if self.member_models is not None:  # each member its own mass properties: one call each
            for j in range(Q.shape[0]):
                self._a[j] = pin.aba(*self.dynamics(j), Q[j], V[j], TAU[j])
            return self._a
        if self._pool is None:
            self._pool = pin.ModelPool(self.model, self.threads)
        pin.abaInParallel(self.threads, self._pool, Q.T, V.T, TAU.T, self._a.T)
        return self._a


def plant_for(robot: Robot, bases, integrator: str = "semi_implicit_euler", gravity: bool = True, *,
              friction=None, threads: int = 1, models=None) -> Plant:
    """The plant a run (or a batch of runs) on ``bases`` integrates: one rule per base motion (see
    [`inertial_dr.bases.base`][inertial_dr.bases.base]). A servoed base's joints are ordinary joints of the rigid-body
    model.

    Parameters
    ----------
    robot : Robot
    bases : Base or sequence of Base
        Each member's base (one motion for all).
    integrator : {"semi_implicit_euler", "rk4"}
    gravity : bool
        False: zero gravity.
    friction : JointFriction or sequence of (JointFriction or None), optional
        Friction on the arm's joints (each member's own, or none).
    threads : int
        Threads of the batched ABA.
    models : sequence of pinocchio.Model, optional
        Each member's own model, where their robots differ in mass properties
        ([`Plant.use_member_models`][inertial_dr.sim.plant.Plant.use_member_models]).

    Returns
    -------
    Plant

    Raises
    ------
    ConfigurationError
        A base motion no plant here integrates, members on bases of different motions, friction on
        a base that is not servoed, gravity on a free-floating base, or an unknown ``integrator``.
    """
    plant = _plant_for(robot, bases, integrator, gravity, friction, threads)
    if models is not None:
        plant.use_member_models(models)
    return plant


def _plant_for(robot: Robot, bases, integrator: str, gravity: bool, friction, threads: int) -> Plant:
    bases = list(bases) if isinstance(bases, (list, tuple)) else [bases]
    motion, kind = bases[0].motion, bases[0].kind
    if any(b.motion != motion for b in bases):
        raise ConfigurationError("a batch's members must share their base's motion; "
                                 f"{sorted({b.motion for b in bases})} given")
    frictions = friction if isinstance(friction, (list, tuple)) else [friction] * len(bases)
    if any(f is not None for f in frictions):
        if motion != "servoed":
            raise ConfigurationError(f"friction is modelled on servoed bases only, not on a {kind!r} base")
        if any(f is None for f in frictions):
            raise ConfigurationError("either every member of a batch has friction or none has")
        from inertial_dr.sim.friction_plant import FrictionPlant  # it builds on this module

        return FrictionPlant(robot, list(frictions), robot.arm_v, gravity, integrator, threads)
    if motion == "servoed":
        return RigidBodyPlant(robot, integrator, gravity, threads)
    if motion == "prescribed":  # the base's trajectory is given; the arm's dynamics respond to it
        from inertial_dr.sim.prescribed_plant import PrescribedBasePlant

        return PrescribedBasePlant(robot, bases, integrator, gravity, threads)
    if motion == "free":  # in orbit: zero gravity, the bus's actuators as an external wrench
        if gravity:
            raise ConfigurationError(f"a {kind!r} base floats in zero gravity: run it with gravity=False")
        from inertial_dr.sim.free_floating_plant import FreeFloatingPlant  # it builds on this module

        return FreeFloatingPlant(robot, bases, integrator)
    raise ConfigurationError(f"no plant integrates a {kind!r} base whose joints are {motion}")

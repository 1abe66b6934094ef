"""MuJoCo as a peer plant: the robot's Pinocchio model written as MJCF, MuJoCo's dynamics.

``simulate(scenario, plant=mujoco_plant_for(robot, scenario.base, ...))`` runs the toolkit's loop
(schedule, sensor, law, servos) unchanged with MuJoCo in place of Pinocchio; only the plant
differs. MuJoCo is an optional dependency (the ``bench`` extra), imported when a plant is made.

The model MuJoCo is given is written by [`mjcf_from_model`][inertial_dr.sim.mjcf.mjcf_from_model]
from [`pinocchio_twin`][inertial_dr.sim.mjcf.pinocchio_twin]'s model (each non-physical body made
the nearest physical one), so MuJoCo has exactly the tree Pinocchio integrates.

Coordinates differ where the joints do: an unbounded revolute joint is (cos, sin) in Pinocchio
and an angle in MuJoCo; a free-flyer is ``[x, y, z, qx, qy, qz, qw]`` with its twist in body
coordinates in Pinocchio, ``[x, y, z, qw, qx, qy, qz]`` with the linear velocity in world
coordinates in MuJoCo. [`MujocoCoordinates`][inertial_dr.sim.mujoco_plant.MujocoCoordinates] converts both ways.

One peer per base motion ([`mujoco_plant_for`][inertial_dr.sim.mujoco_plant.mujoco_plant_for] picks it):

* servoed (the cart, or a fixed arm): [`MujocoPlant`][inertial_dr.sim.mujoco_plant.MujocoPlant], MuJoCo's forward dynamics of the
  whole tree stepped by MuJoCo's Euler (semi-implicit) or RK4, τ held;
* prescribed (a ship, a recorded motion): [`MujocoPrescribedPlant`][inertial_dr.sim.mujoco_plant.MujocoPrescribedPlant], the hybrid dynamics from
  MuJoCo's M(q) and bias forces, integrated by the toolkit's integrators;
* free (a spacecraft): [`MujocoFreeFloatingPlant`][inertial_dr.sim.mujoco_free_floating.MujocoFreeFloatingPlant], MuJoCo's free joint and its
  integrator, the bus's actuators as a generalized force.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.core.arrays import as_slice
from inertial_dr.core.checks import check_bool
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import Robot
from inertial_dr.sim.integrators import STEPPERS, stepper_of
from inertial_dr.sim.mjcf import joint_kind, mjcf_from_model, physical_model
from inertial_dr.sim.plant import PeerPlant
from inertial_dr.sim.prescribed_plant import _Trajectory  # the same samples of the base's trajectory


def _import_mujoco():
    try:
        import mujoco
    except ImportError:
        raise ConfigurationError("the MuJoCo peer needs MuJoCo: pip install 'inertial_dr[bench]'") from None
    return mujoco


class MujocoCoordinates:
    """Pinocchio's (q, v) and MuJoCo's (qpos, qvel) of the same tree, both ways, by joint name.

    Parameters
    ----------
    pin_model : pinocchio.Model
    mj_model : mujoco.MjModel
        Written from ``pin_model`` by [`mjcf_from_model`][inertial_dr.sim.mjcf.mjcf_from_model].
    mujoco : module
        The ``mujoco`` package (imported by the caller: it is optional).

    Attributes
    ----------
    dof : numpy.ndarray of int
        MuJoCo's dof of each of Pinocchio's velocity coordinates (a free joint's six in order;
        their meaning differs, see the module note).
    free : list of (int, int, int, int)
        Each free joint's (q index, v index, qpos address, dof address).
    identity : bool
        Every joint a bounded hinge or slide, in the same order: the vectors are the same.
    """

    def __init__(self, pin_model: pin.Model, mj_model, mujoco):
        simple_q, simple_qpos, rub_q, rub_qpos, self.free = [], [], [], [], []
        self.dof = np.empty(pin_model.nv, dtype=np.int64)
        for j in range(1, pin_model.njoints):
            joint = pin_model.joints[j]
            jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, pin_model.names[j])
            aq, av = int(mj_model.jnt_qposadr[jid]), int(mj_model.jnt_dofadr[jid])
            kind, _, unbounded = joint_kind(joint)
            self.dof[joint.idx_v: joint.idx_v + joint.nv] = np.arange(av, av + joint.nv)
            if kind == "free":
                self.free.append((joint.idx_q, joint.idx_v, aq, av))
            elif unbounded:
                rub_q.append(joint.idx_q)
                rub_qpos.append(aq)
            else:
                simple_q.append(joint.idx_q)
                simple_qpos.append(aq)
        self.simple_q, self.simple_qpos = np.array(simple_q, dtype=np.int64), np.array(simple_qpos, dtype=np.int64)
        self.rub_q, self.rub_qpos = np.array(rub_q, dtype=np.int64), np.array(rub_qpos, dtype=np.int64)
        self.identity = (not self.free and not rub_q and pin_model.nq == mj_model.nq
                         and np.array_equal(self.dof, np.arange(pin_model.nv)))

    def to_mujoco(self, q: np.ndarray, v: np.ndarray, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """MuJoCo's state of Pinocchio's (q, v), written into ``qpos`` and ``qvel``.

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
        v : numpy.ndarray, shape (nv,)
        qpos, qvel : numpy.ndarray
            MuJoCo's (``data.qpos``, ``data.qvel``), written in place.
        """
        if self.identity:
            qpos[:], qvel[:] = q, v
            return
        qpos[self.simple_qpos] = q[self.simple_q]
        qpos[self.rub_qpos] = np.arctan2(q[self.rub_q + 1], q[self.rub_q])
        qvel[self.dof] = v
        for iq, iv, aq, av in self.free:
            qpos[aq: aq + 3], qpos[aq + 3], qpos[aq + 4: aq + 7] = q[iq: iq + 3], q[iq + 6], q[iq + 3: iq + 6]
            self._rotation = pin.Quaternion(q[iq + 3: iq + 7]).toRotationMatrix()
            qvel[av: av + 3] = self._rotation @ v[iv: iv + 3]

    def from_mujoco(self, qpos: np.ndarray, qvel: np.ndarray, q: np.ndarray, v: np.ndarray) -> None:
        """Pinocchio's (q, v) of MuJoCo's state, written into ``q`` and ``v``.

        Parameters
        ----------
        qpos, qvel : numpy.ndarray
            MuJoCo's state.
        q : numpy.ndarray, shape (nq,)
            Written in place.
        v : numpy.ndarray, shape (nv,)
            Written in place.
        """
        if self.identity:
            q[:], v[:] = qpos, qvel
            return
        q[self.simple_q] = qpos[self.simple_qpos]
        angle = qpos[self.rub_qpos]
        q[self.rub_q], q[self.rub_q + 1] = np.cos(angle), np.sin(angle)
        v[:] = qvel[self.dof]
        for iq, iv, aq, av in self.free:
            q[iq: iq + 3], q[iq + 6], q[iq + 3: iq + 6] = qpos[aq: aq + 3], qpos[aq + 3], qpos[aq + 4: aq + 7]
            v[iv: iv + 3] = pin.Quaternion(q[iq + 3: iq + 7]).toRotationMatrix().T @ qvel[av: av + 3]


    def acceleration_from_mujoco(self, qacc: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Pinocchio's v̇ of MuJoCo's ``qacc`` at Pinocchio's velocity ``v``.

        A free joint's linear part is the rate of the world-frame velocity in MuJoCo and of the
        body-frame one in Pinocchio: a_b = Rᵀ a_world − ω × v_b.

        Parameters
        ----------
        qacc : numpy.ndarray, shape (MuJoCo's nv,)
        v : numpy.ndarray, shape (nv,)
            Pinocchio's velocity at the same state.

        Returns
        -------
        numpy.ndarray, shape (nv,)
        """
        a = qacc[self.dof].copy()
        for _, iv, _, av in self.free:
            a[iv: iv + 3] = self._rotation.T @ qacc[av: av + 3] - np.cross(v[iv + 3: iv + 6], v[iv: iv + 3])
        return a


class MujocoPeer(PeerPlant):
    """What every MuJoCo peer shares: the MJCF of the robot's physical model, MuJoCo's model and
    state, and the coordinate conversions.

    Parameters
    ----------
    robot : Robot
    integrator : {"semi_implicit_euler", "rk4"}
    gravity : bool
        False: zero gravity.
    wrench_on : str, optional
        As [`mjcf_from_model`][inertial_dr.sim.mjcf.mjcf_from_model].

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        MuJoCo's model and state (read them, e.g. ``mj_fullM``, for comparisons).
    pin_model : pinocchio.Model
        The model MuJoCo was given ([`pinocchio_twin`][inertial_dr.sim.mjcf.pinocchio_twin]'s), gravity as integrated.
    mjcf : str
        The MJCF MuJoCo read.
    adjustments : list of str
        The bodies [`physical_model`][inertial_dr.sim.mjcf.physical_model] made physical.
    coordinates : MujocoCoordinates

    Raises
    ------
    ConfigurationError
        An unknown ``integrator``, a joint MuJoCo cannot represent, a model MuJoCo refuses, or
        MuJoCo not installed.
    """

    def __init__(self, robot: Robot, integrator: str = "semi_implicit_euler", gravity: bool = True,
                 wrench_on: str | None = None):
        self.integrator = stepper_of(integrator)
        gravity = check_bool(gravity, "gravity")
        mujoco = self._mujoco = _import_mujoco()
        self._bad_qacc = int(mujoco.mjtWarning.mjWARN_BADQACC)
        pm, self.adjustments = physical_model(robot.model)
        if not gravity:
            pm.gravity = pin.Motion.Zero()
        self.pin_model, self.robot = pm, robot
        self.mjcf = mjcf_from_model(pm, wrench_on=wrench_on)
        try:
            m = mujoco.MjModel.from_xml_string(self.mjcf)
        except ValueError as exc:
            raise ConfigurationError(f"MuJoCo refuses {robot.name!r}'s model: {exc}") from None
        m.opt.integrator = (mujoco.mjtIntegrator.mjINT_EULER if self.integrator == "semi_implicit_euler"
                            else mujoco.mjtIntegrator.mjINT_RK4)
        self.model, self.data = m, mujoco.MjData(m)
        self._sparse_qM = hasattr(self.data, "qM")
        self.coordinates = MujocoCoordinates(pm, m, mujoco)
        self.vector_space = robot.is_vector_space

    def mj_step(self, count: int) -> bool:
        """``count`` MuJoCo steps of the state in ``data``; False if MuJoCo flagged it unstable
        (NaN, inf or huge acceleration: it then resets the state, which must not be read).

        Parameters
        ----------
        count : int

        Returns
        -------
        bool
        """
        unstable = self.data.warning[self._bad_qacc]
        seen = unstable.number
        self._mujoco.mj_step(self.model, self.data, count)
        return unstable.number == seen

    def apply(self, tau: np.ndarray, lo: float, hi: float) -> None:
        """Put the forces held over [lo, hi] into MuJoCo's state: τ on every joint here.

        Parameters
        ----------
        tau : numpy.ndarray, shape (nv,)
            Joint torques/forces (N·m, N).
        lo, hi : float
            The step's ends, s.
        """
        self.data.qfrc_applied[self.coordinates.dof] = tau

    def forward_acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float = 0.0) -> np.ndarray:
        """MuJoCo's forward dynamics of the whole tree at one state, in Pinocchio's coordinates.

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
        v : numpy.ndarray, shape (nv,)
        tau : numpy.ndarray, shape (nv,)
            Joint torques/forces (N·m, N).
        t : float
            s (the time of a base's actuators).

        Returns
        -------
        numpy.ndarray, shape (nv,)
            v̇.
        """
        d = self.data
        self.coordinates.to_mujoco(q, v, d.qpos, d.qvel)
        self.apply(tau, t, t)
        self._mujoco.mj_forward(self.model, d)
        return self.coordinates.acceleration_from_mujoco(d.qacc, v)

    def full_inertia(self, out: np.ndarray) -> None:
        """MuJoCo's dense M of the state ``mj_forward`` last evaluated, in MuJoCo's order, into ``out``.

        Parameters
        ----------
        out : numpy.ndarray, shape (nv, nv)
            Written in place.
        """
        if self._sparse_qM:  # MuJoCo 3: mj_fullM(m, dst, qM)
            self._mujoco.mj_fullM(self.model, out, self.data.qM)
        else:  # MuJoCo 4: mj_fullM(m, d, dst)
            self._mujoco.mj_fullM(self.model, self.data, out)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """MuJoCo's joint-space inertia M(q) (with armature), in Pinocchio's velocity order (a free
        joint's block in MuJoCo's coordinates).

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)

        Returns
        -------
        numpy.ndarray, shape (nv, nv)
        """
        mujoco, m, d = self._mujoco, self.model, self.data
        self.coordinates.to_mujoco(q, np.zeros(m.nv), d.qpos, d.qvel)
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        self.full_inertia(M)
        return M[np.ix_(self.coordinates.dof, self.coordinates.dof)]


class MujocoPlant(MujocoPeer):
    """MuJoCo's forward dynamics of ``robot``'s whole tree (a servoed base's joints are ordinary
    joints), stepped ``count`` times with τ held by MuJoCo's Euler or RK4.

    Parameters
    ----------
    robot : Robot
        Any robot without a free-flyer (the cart's arms, a fixed arm; unbounded joints included).
    integrator : str
        ``"semi_implicit_euler"`` (MuJoCo's Euler: ``v += h·a; q += h·v``, the arithmetic of
        [`RigidBodyPlant`][inertial_dr.sim.plant.RigidBodyPlant]'s default) or ``"rk4"``.
    gravity : bool
        False integrates with zero gravity.

    Raises
    ------
    ConfigurationError
        As [`MujocoPeer`][inertial_dr.sim.mujoco_plant.MujocoPeer], or a free-flyer in the model.
    """

    def __init__(self, robot: Robot, integrator: str = "semi_implicit_euler", gravity: bool = True):
        super().__init__(robot, integrator, gravity)
        if self.coordinates.free:
            raise ConfigurationError(f"MujocoPlant drives no free-flyer; {robot.name!r} has one: "
                                     "use MujocoFreeFloatingPlant (mujoco_plant_for picks it)")
        # MuJoCo's dof of each of Pinocchio's coordinates (a plain slice when the orders agree).
        dof = self.coordinates.dof
        self._order = slice(None) if np.array_equal(dof, np.arange(dof.size)) else dof

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, h: float, count: int) -> None:
        """Advance ``q`` and ``v`` in place by ``count`` MuJoCo steps of ``h`` s, τ held.

        A step MuJoCo flags as unstable (NaN, inf or huge acceleration) leaves ``q`` and ``v`` NaN
        (MuJoCo also logs it to ``MUJOCO_LOG.TXT`` in the working directory).

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
            Configuration in Pinocchio's coordinates, updated in place.
        v : numpy.ndarray, shape (nv,)
            Velocity, updated in place.
        tau : numpy.ndarray, shape (nv,)
            Joint torques/forces (N·m, N), held.
        h : float
            Step length, s.
        count : int
            Number of steps (≤ 0: nothing).
        """
        if count <= 0:
            return
        m, d, coords = self.model, self.data, self.coordinates
        m.opt.timestep = h
        coords.to_mujoco(q, v, d.qpos, d.qvel)
        self.apply(tau, self.clock_s, self.clock_s + count * h)
        stable = self.mj_step(count)
        self.clock_s += count * h
        if not stable:  # MuJoCo reset the state; NaN lets the loop's divergence check report it
            q[:] = np.nan
            v[:] = np.nan
            return
        coords.from_mujoco(d.qpos, d.qvel, q, v)


class MujocoPrescribedPlant(MujocoPeer):
    """Hybrid dynamics of ``robot`` on a prescribed base from MuJoCo's dynamics quantities.

    The base joints follow ``base.trajectory(t) -> (q_b, v_b, a_b)`` exactly; the arm responds:

        M_aa a_a = τ_a − c_a − M_ab a_b,

    with M (``mj_fullM``, armature included) and c (``qfrc_bias``: gravity, Coriolis and
    centrifugal terms) from MuJoCo's ``mj_forward`` at the state. MuJoCo's own integrators cannot
    hold coordinates on a trajectory inside a step, so the state is integrated by the toolkit's
    ([`inertial_dr.sim.integrators`][inertial_dr.sim.integrators]: semi-implicit Euler, or RK4 with the base set on its trajectory
    at each stage's time), as [`PrescribedBasePlant`][inertial_dr.sim.prescribed_plant.PrescribedBasePlant] does with Pinocchio's
    dynamics. The plant keeps its own clock (``clock_s``) for the trajectory.

    Parameters
    ----------
    robot : Robot
        Its base joints hinges and slides (the deck mount).
    base : Base
        A prescribed base (``ShipBase``, ``RecordedMotionBase``).
    integrator : {"semi_implicit_euler", "rk4"}
    gravity : bool
        False: zero gravity.

    Raises
    ------
    ConfigurationError
        As [`MujocoPeer`][inertial_dr.sim.mujoco_plant.MujocoPeer], or a free-flyer in the model.
    """

    constrained = True

    def __init__(self, robot: Robot, base, integrator: str = "semi_implicit_euler", gravity: bool = True):
        super().__init__(robot, integrator, gravity)
        if self.coordinates.free:
            raise ConfigurationError(f"a prescribed base moves hinges and slides; {robot.name!r} has a free-flyer")
        self.base = base
        self._trajectory = _Trajectory(base)
        self.bq, self.bv = as_slice(robot.base_q), as_slice(robot.base_v)
        self.av = as_slice(robot.arm_v)
        self._M = np.zeros((self.model.nv, self.model.nv))
        self._out = np.zeros((1, robot.nv))
        self._base_acc = np.zeros(robot.base_v.size)

    def constrain(self, Q: np.ndarray, V: np.ndarray, t: float) -> None:
        """The base joints on the trajectory at ``t`` (its acceleration kept for
        [`acceleration`][inertial_dr.sim.mujoco_plant.MujocoPrescribedPlant.acceleration] at the same ``t``).

        Parameters
        ----------
        Q : numpy.ndarray, shape (1, nq)
        V : numpy.ndarray, shape (1, nv)
        t : float
            s.
        """
        Q[0, self.bq], V[0, self.bv], self._base_acc[:] = self._trajectory.at(t)

    def acceleration(self, Q: np.ndarray, V: np.ndarray, TAU: np.ndarray, t: float) -> np.ndarray:
        """The base's prescribed accelerations and the arm's from MuJoCo's M and bias forces.

        Parameters
        ----------
        Q : numpy.ndarray, shape (1, nq)
            The base part on the trajectory at ``t`` ([`constrain`][inertial_dr.sim.mujoco_plant.MujocoPrescribedPlant.constrain]).
        V : numpy.ndarray, shape (1, nv)
        TAU : numpy.ndarray, shape (1, nv)
            Joint torques/forces (N·m, N); the base part is ignored.
        t : float
            s.

        Returns
        -------
        numpy.ndarray, shape (1, nv)
            A buffer the next call reuses.
        """
        mujoco, m, d, coords = self._mujoco, self.model, self.data, self.coordinates
        coords.to_mujoco(Q[0], V[0], d.qpos, d.qvel)
        mujoco.mj_forward(m, d)
        self.full_inertia(self._M)
        dof = coords.dof
        M = self._M[np.ix_(dof, dof)]
        bias = d.qfrc_bias[dof]
        av, bv, a_b = self.av, self.bv, self._base_acc
        out = self._out
        out[0, bv] = a_b
        out[0, av] = np.linalg.solve(M[av, av], TAU[0, av] - bias[av] - M[av, bv] @ a_b)
        return out

    def integrate(self, Q: np.ndarray, dQ: np.ndarray) -> np.ndarray:
        """Q ⊕ dQ on Pinocchio's configuration manifold.

        Parameters
        ----------
        Q : numpy.ndarray, shape (1, nq)
        dQ : numpy.ndarray, shape (1, nv)

        Returns
        -------
        numpy.ndarray, shape (1, nq)
            A new array.
        """
        if self.vector_space:
            return Q + dQ
        return pin.integrate(self.pin_model, Q[0], dQ[0]).reshape(1, -1)

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, h: float, count: int) -> None:
        """Advance ``q`` and ``v`` in place by ``count`` steps of ``h`` s from the plant's clock,
        τ held; the base ends on its trajectory.

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
            Configuration, updated in place.
        v : numpy.ndarray, shape (nv,)
            Velocity, updated in place.
        tau : numpy.ndarray, shape (nv,)
            Joint torques/forces (N·m, N), held.
        h : float
            Step, s.
        count : int
            Number of steps (≤ 0: nothing).
        """
        if count <= 0:
            return
        Q, V = q.reshape(1, -1), v.reshape(1, -1)
        if Q.base is None or V.base is None:  # not views: write back after
            Q, V = Q.copy(), V.copy()
        self._trajectory.on_grid(self.time_grid_s or (h if self.integrator == "semi_implicit_euler" else 0.5 * h))
        STEPPERS[self.integrator](self, Q, V, np.reshape(tau, (1, -1)), self.clock_s, h, count, self.vector_space)
        q[:], v[:] = Q[0], V[0]
        self.clock_s += count * h


def mujoco_plant_for(robot: Robot, base, integrator: str = "semi_implicit_euler", gravity: bool = True, *,
                     friction=None) -> PeerPlant:
    """The MuJoCo peer of [`inertial_dr.sim.plant.plant_for`][inertial_dr.sim.plant.plant_for]'s plant for one run on ``base``:
    ``simulate(sc, plant=mujoco_plant_for(robot, sc.base, sc.integrator, sc.gravity))``.

    Parameters
    ----------
    robot : Robot
    base : Base
        The run's base (one: a peer runs a batch of one).
    integrator : {"semi_implicit_euler", "rk4"}
    gravity : bool
        False: zero gravity (a free-floating base needs it).
    friction : JointFriction, optional
        Refused: the peers model no joint friction.

    Returns
    -------
    PeerPlant

    Raises
    ------
    ConfigurationError
        Several bases, friction, gravity on a free-floating base, a base motion no peer
        integrates, or what the peer's constructor refuses.
    """
    if isinstance(base, (list, tuple)):
        if len(base) != 1:
            raise ConfigurationError(f"a MuJoCo peer runs one member, not a batch of {len(base)}")
        base = base[0]
    if friction is not None:
        raise ConfigurationError("the MuJoCo peer models no joint friction: run friction on the Pinocchio plant")
    motion, kind = base.motion, base.kind
    base.check_robot(robot)
    if motion == "servoed":
        return MujocoPlant(robot, integrator, gravity)
    if motion == "prescribed":
        return MujocoPrescribedPlant(robot, base, integrator, gravity)
    if motion == "free":
        if gravity:
            raise ConfigurationError(f"a {kind!r} base floats in zero gravity: run it with gravity=False")
        from inertial_dr.sim.mujoco_free_floating import MujocoFreeFloatingPlant  # it builds on this module

        return MujocoFreeFloatingPlant(robot, base, integrator)
    raise ConfigurationError(f"no MuJoCo peer integrates a {kind!r} base whose joints are {motion}")

"""Joint friction on the rigid bodies: [`FrictionPlant`][inertial_dr.sim.friction_plant.FrictionPlant], the ABA with τ + τ_f(v)
([`inertial_dr.sim.friction`][inertial_dr.sim.friction]), its RK4 sub-step rule for slow joints and the stiction hold.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from inertial_dr.core.arrays import as_slice
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.sim.friction import FrictionStack
from inertial_dr.sim.plant import RigidBodyPlant

#: The friction rule of RK4 steps (see [`FrictionPlant.advance`][inertial_dr.sim.friction_plant.FrictionPlant.advance]):
#: a friction joint slower than this many v_s ...
FRICTION_BAND = 3.0
#: ... takes its step in sub-steps of at most this, s (four of the report's ticks: the
#: smoothed Coulomb term's stiffness near v = 0, C/v_s, needs it; 8.8e-9 rad on the cart's
#: 1 s sine with the testbed's friction against 1.4e-4 for Euler).
FRICTION_SUBSTEP_S = 1.2e-3


def slow_joints(V: np.ndarray, frictions) -> np.ndarray:
    """The friction rule's slow joints: each member's friction joints slower than
    ``FRICTION_BAND`` × its v_s (where the smoothed Coulomb term turns and a velocity may reverse
    within a step). The RK4 sub-steps and the stiction hold both act on these.

    Parameters
    ----------
    V : numpy.ndarray, shape (N, n) or (n,)
        The friction joints' rates, rad/s, one row per member (or one member's row).
    frictions : sequence of JointFriction
        Each member's (at least N).

    Returns
    -------
    numpy.ndarray of bool, shaped as ``V``
    """
    band = np.array([FRICTION_BAND * f.smoothing_rad_s for f in frictions])
    return np.abs(V) < (band[0] if V.ndim == 1 else band[: V.shape[0], None])


#: The one integration scheme stiction is modelled with: a held joint's acceleration is −v/h, so
#: one semi-implicit Euler step of h puts its velocity on zero and leaves its position.
STICTION_STEPPER = "semi_implicit_euler"


class FrictionPlant(RigidBodyPlant):
    """[`RigidBodyPlant`][inertial_dr.sim.plant.RigidBodyPlant] with joint friction on some joints: the ABA sees τ + τ_f(v).

    With stiction (a friction with breakaway torques), a slow joint ([`slow_joints`][inertial_dr.sim.plant.slow_joints]) is held
    still when the friction torque that holds it is within its breakaway torque
    ([`JointFriction.holds`][inertial_dr.sim.friction.JointFriction.holds]): that torque comes
    from the force balance with the held joints' accelerations set to −v/h (the others free, so
    the coupling through M⁻¹ is kept). A slow joint it would exceed slips, its friction at the
    breakaway torque against the pull (Karnopp's stick-slip rule: within the band friction
    opposes up to its breakaway, outside it is τ_f(v)), so a joint breaks away under a load above
    S and sticks again once the friction can stop it within a step; the smoothed Coulomb term's
    creep under a load below C (at v_s atanh(load/C)) is gone.

    Parameters
    ----------
    robot : Robot
    friction : JointFriction or sequence of JointFriction
        Friction of the joints ``joints`` (velocity indices); a sequence gives each member of a
        batch its own.
    joints : array_like of int
        Velocity indices the friction acts on (e.g. ``robot.arm_v``).
    gravity : bool
        False: integrate the model with zero gravity.
    integrator : {"semi_implicit_euler", "rk4"}
        The friction is evaluated at each stage's velocity.
    threads : int
        Threads of the batched ABA.

    Raises
    ------
    ConfigurationError
        ``friction`` is for another number of joints than ``joints``, the robot's
        configuration is not a plain vector, or stiction under another scheme than
        ``STICTION_STEPPER``.
    """

    def __init__(self, robot: Robot, friction, joints, gravity: bool = True,
                 integrator: str = "semi_implicit_euler", threads: int = 1):
        super().__init__(robot, integrator, gravity, threads)
        self.joints = np.asarray(joints, dtype=int)
        frictions = list(friction) if isinstance(friction, (list, tuple)) else [friction]
        for f in frictions:
            if f.n != self.joints.size:
                raise ConfigurationError(f"friction for {f.n} joints, applied to {self.joints.size}")
        if not self.vector_space:
            raise ConfigurationError(f"FrictionPlant needs a vector-space robot; {robot.name} is not one")
        if any(f.has_stiction for f in frictions) and self.integrator != STICTION_STEPPER:
            raise ConfigurationError(f"stiction is modelled with the {STICTION_STEPPER} integrator only, "
                                     f"not {integrator!r}")
        self.frictions = frictions
        self._h = None  # the step being taken (the stiction hold's −v/h)
        self._cols = as_slice(self.joints)  # a slice where the joints are consecutive (the arm's)
        self._tau = np.zeros((0, robot.nv))

    @property
    def frictions(self) -> list:
        """Each member's friction (one for all when a single one is given)."""
        return self._frictions

    @frictions.setter
    def frictions(self, frictions) -> None:
        self._frictions = list(frictions)
        self.friction = self._frictions[0]  # a batch of one's (or the one all members share)
        self._stack = FrictionStack(self._frictions) if len(self._frictions) > 1 else None
        self._stiction = any(f.has_stiction for f in self._frictions)

    def advance(self, Q, V, TAU, t0, h, count):
        """As [`RigidBodyPlant.advance`][inertial_dr.sim.plant.RigidBodyPlant.advance], with the
        non-smooth rule for RK4: a member with a friction joint slower than
        ``FRICTION_BAND`` × its v_s at a step's start (where the smoothed Coulomb term turns, and
        the velocity may reverse within the step) takes that step in sub-steps of at most
        ``FRICTION_SUBSTEP_S``. Each member's steps depend on its own state only, so a batch's
        members still equal their single runs.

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
        self._h = h
        if self.integrator != "rk4" or h <= FRICTION_SUBSTEP_S:
            super().advance(Q, V, TAU, t0, h, count)
        elif count > 1:  # the rule looks at each step's start
            for i in range(count):
                self.advance(Q, V, TAU, t0 + i * h, h, 1)
        else:
            self._substep_near_zero_speed(Q, V, TAU, t0, h)

    def _substep_near_zero_speed(self, Q, V, TAU, t0, h):
        """One step of ``h``, in sub-steps for the members near zero speed (the rule above)."""
        near = slow_joints(V[:, self._cols], self.frictions).any(axis=1)
        m = math.ceil(h / FRICTION_SUBSTEP_S - 1e-9)
        if not near.any() or near.all():
            RigidBodyPlant.advance(self, Q, V, TAU, t0, h / m if near.all() else h, m if near.all() else 1)
            return
        frictions, models = self.frictions, self.member_models
        datas = None if models is None else self._member_datas
        for rows, sub, n in ((np.flatnonzero(near), h / m, m), (np.flatnonzero(~near), h, 1)):
            Qr, Vr = Q[rows], V[rows]
            if len(frictions) > 1:
                self.frictions = [frictions[i] for i in rows]
            if models is not None:
                self.use_member_models([models[i] for i in rows], [datas[i] for i in rows])
            RigidBodyPlant.advance(self, Qr, Vr, np.ascontiguousarray(TAU[rows]), t0, sub, n)
            Q[rows], V[rows] = Qr, Vr
        self.frictions = frictions
        if models is not None:
            self.use_member_models(models, datas)

    def keep(self, rows):
        """As [`Plant.keep`][inertial_dr.sim.plant.Plant.keep]: each member's own friction.

        Parameters
        ----------
        rows : numpy.ndarray of int
        """
        super().keep(rows)
        if len(self.frictions) > 1:
            self.frictions = [self.frictions[i] for i in rows]

    def acceleration(self, Q, V, TAU, t):
        """ABA of each member under τ + τ_f(v).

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
        total, cols = self._tau, self._cols
        if total.shape != TAU.shape:
            total = self._tau = np.zeros(TAU.shape)
        np.copyto(total, TAU)
        if TAU.ndim == 1:  # one member's row: the hot path of a single run
            total[cols] += self.friction.torque(V[cols])
            a = pin.aba(self.model, self.data, Q, V, total)
            return self._hold(self.friction, self.model, self.data, Q, V, a) if self._stiction else a
        total[:, cols] += (self.friction if self._stack is None else self._stack).torque(V[:, cols])
        A = super().acceleration(Q, V, total, t)
        for j, f in enumerate(self.frictions[: Q.shape[0]] if self._stiction else ()):
            if f.has_stiction:
                A[j] = self._hold(f, *self.dynamics(j), Q[j], V[j], A[j])
        return A

    def _hold(self, friction, model, data, q, v, a):
        """``a`` with stiction on the slow joints (class note): those whose holding torque is
        within breakaway are held (acceleration −v/h); the others feel their breakaway torque
        against their pull, and the rest are tried again until all that remain hold."""
        cols = self.joints
        held = cols[slow_joints(v[cols], [friction])]
        if held.size == 0:
            return a
        Minv = pin.computeMinverse(model, data, q)
        Minv = np.triu(Minv) + np.triu(Minv, 1).T
        sliding = friction.torque(v[cols])
        while held.size:
            index = np.searchsorted(cols, held)
            # the friction added on the held joints that makes their accelerations −v/h
            extra = np.linalg.solve(Minv[np.ix_(held, held)], -v[held] / self._h - a[held])
            tau_hold = sliding[index] + extra
            ok = friction.holds(tau_hold, index)
            if ok.all():
                return a + Minv[:, held] @ extra
            out = index[~ok]
            limit = np.where(tau_hold[~ok] >= 0, friction.breakaway_backward[out], -friction.breakaway_forward[out])
            a = a + Minv[:, held[~ok]] @ (limit - sliding[out])
            held = held[ok]
        return a

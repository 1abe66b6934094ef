"""MuJoCo as the peer plant of a free-floating arm: the same rigid-body tree
([`mjcf_from_model`][inertial_dr.sim.mjcf.mjcf_from_model]) with a free joint at its root and gravity off, integrated by
MuJoCo's own dynamics and integrator.

The bus's actuators ([`wrench`][inertial_dr.bases.spacecraft.FreeFloatingBase.wrench]: force and torque about the bus's centre,
in bus coordinates) drive six MuJoCo motors on a site at the bus's centre, along the bus's axes
([`mjcf_from_model`][inertial_dr.sim.mjcf.mjcf_from_model]'s ``wrench_on``): the wrench turns with the bus inside a step, as
Pinocchio's ``fext`` in the free-flyer's frame does.

MuJoCo holds its controls over a step, where Pinocchio's
[`FreeFloatingPlant`][inertial_dr.sim.free_floating_plant.FreeFloatingPlant] evaluates the wrench at each stage's time. The steps are split at the
actuators' switching instants (as that plant does), and each (sub)step holds the wrench at its
start (Euler, the value Pinocchio's Euler uses) or its Simpson mean over the step (RK4: RK4's
weighting of the stages for the velocity; the position differs by O(h³) a step where the wrench
varies inside it, that is for a sine wheel torque only).
"""

from __future__ import annotations

import numpy as np

from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import Robot
from inertial_dr.sim.mjcf import joint_kind, mjcf_from_model
from inertial_dr.sim.mujoco_plant import MujocoPeer

__all__ = ["MujocoFreeFloatingPlant", "mjcf_from_model"]


class MujocoFreeFloatingPlant(MujocoPeer):
    """MuJoCo's forward dynamics of a free-floating arm, stepped ``count`` times with τ held and
    the bus's actuators applied; the state converted from and to Pinocchio's coordinates.

    Parameters
    ----------
    robot : Robot
        Its base a free-flyer root joint (``load_robot(..., base="microsat")``).
    base : FreeFloatingBase, optional
        Supplies the actuators' wrench ``base.wrench(t)`` (default: none).
    integrator : {"semi_implicit_euler", "rk4"}
        MuJoCo's Euler or RK4.

    Raises
    ------
    ConfigurationError
        A root that is not a free-flyer carrying the rest of the tree, or as
        [`MujocoPeer`][inertial_dr.sim.mujoco_plant.MujocoPeer].
    """

    def __init__(self, robot: Robot, base=None, integrator: str = "semi_implicit_euler"):
        model = robot.model
        if model.njoints < 2 or joint_kind(model.joints[1])[0] != "free" or any(
                model.parents[j] == 0 for j in range(2, model.njoints)):
            raise ConfigurationError("the MuJoCo peer needs one free-flyer root joint carrying the rest of the tree")
        super().__init__(robot, integrator, gravity=False, wrench_on=model.names[1])
        self.base = base
        self.actuators = tuple(base.actuators) if base is not None else ()
        (_, self._iv, _, self._av), = self.coordinates.free
        arm = np.ones(robot.nv, dtype=bool)
        arm[self._iv: self._iv + 6] = False
        self._arm_v, self._arm_dof = np.flatnonzero(arm), self.coordinates.dof[arm]

    def to_mujoco(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo's (qpos, qvel) of Pinocchio's (q, v).

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
        v : numpy.ndarray, shape (nv,)

        Returns
        -------
        qpos, qvel : numpy.ndarray
        """
        qpos, qvel = np.empty(self.model.nq), np.empty(self.model.nv)
        self.coordinates.to_mujoco(q, v, qpos, qvel)
        return qpos, qvel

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
        self.coordinates.from_mujoco(qpos, qvel, q, v)

    def apply(self, tau: np.ndarray, lo: float, hi: float) -> None:
        """τ on the arm's joints, and on the bus's motors its free-flyer part (a wrench in bus
        coordinates, as Pinocchio reads it: zero in a run, the bus has no servo) plus the bus's
        actuators' wrench held over [lo, hi] (see the module note).

        Parameters
        ----------
        tau : numpy.ndarray, shape (nv,)
            Joint torques (N·m, N).
        lo, hi : float
            The (sub)step's ends, s (equal: the wrench at that instant).
        """
        d = self.data
        d.qfrc_applied[self._arm_dof] = tau[self._arm_v]
        d.ctrl[:] = tau[self._iv: self._iv + 6]
        if not self.actuators:
            return
        eps = 1e-9 * (hi - lo)  # one-sided at the ends, as FreeFloatingPlant's stages see them
        w = self.base.wrench
        if self.integrator == "semi_implicit_euler" or hi == lo:
            d.ctrl[:] += w(lo + eps)
        else:
            d.ctrl[:] += (w(lo + eps) + 4.0 * w(0.5 * (lo + hi)) + w(hi - eps)) / 6.0

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, h: float, count: int) -> None:
        """Advance ``q`` and ``v`` in place by ``count`` MuJoCo steps of ``h`` s from the plant's
        clock, τ held.

        A step MuJoCo flags as unstable leaves ``q`` and ``v`` NaN.

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
            Pinocchio's configuration, updated in place.
        v : numpy.ndarray, shape (nv,)
            Velocity, updated in place.
        tau : numpy.ndarray, shape (nv,)
            Joint torques (N·m, N), held (the free joint's a wrench in bus coordinates).
        h : float
            Step length, s.
        count : int
            Number of steps (≤ 0: nothing).
        """
        if count <= 0:
            return
        m, d = self.model, self.data
        self.coordinates.to_mujoco(q, v, d.qpos, d.qvel)
        t0 = self.clock_s
        t_end = t0 + count * h
        self.clock_s = t_end
        stable = True
        if not self.actuators:
            m.opt.timestep = h
            self.apply(tau, t0, t_end)
            stable = self.mj_step(count)
        else:
            cuts = sorted({e for a in self.actuators for e in (a.start_s, a.start_s + a.duration_s)
                           if t0 < e < t_end})
            grid = t0 + h * np.arange(count + 1)
            for a, b in zip(grid[:-1], grid[1:]):
                inside = [e for e in cuts if a < e < b]
                for lo, hi in zip([a] + inside, inside + [b]):
                    m.opt.timestep = hi - lo
                    self.apply(tau, lo, hi)
                    stable = stable and self.mj_step(1)
                if not stable:
                    break
        if not stable:
            q[:] = np.nan
            v[:] = np.nan
            return
        self.coordinates.from_mujoco(d.qpos, d.qvel, q, v)

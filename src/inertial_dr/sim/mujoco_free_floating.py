"""MuJoCo as the peer plant of a free-floating arm: the same rigid-body tree with a free joint at
its root and gravity off, integrated by MuJoCo's own dynamics.

A spacecraft-mounted arm is composed in memory ([`inertial_dr.robots.spacecraft`][inertial_dr.robots.spacecraft]), so there
is no URDF file to hand MuJoCo as [`MujocoPlant`][inertial_dr.sim.mujoco_plant.MujocoPlant] does;
[`mjcf_from_model`][inertial_dr.sim.mujoco_free_floating.mjcf_from_model] writes the Pinocchio model's tree as MJCF instead — body placements,
masses, centres of mass and full inertias, hinge and slide axes, rotor armature — with contacts,
limits, damping and friction off, as ``mujoco_plant`` does for a URDF.

Coordinates differ at the root: Pinocchio's free-flyer is ``[x, y, z, qx, qy, qz, qw]`` with the
twist ``[v; ω]`` in body coordinates; MuJoCo's free joint is ``[x, y, z, qw, qx, qy, qz]`` with
the linear velocity in world coordinates and ω in body coordinates. An unbounded revolute joint is
(cos, sin) in Pinocchio and an angle in MuJoCo. [`MujocoFreeFloatingPlant`][inertial_dr.sim.mujoco_free_floating.MujocoFreeFloatingPlant] converts both
ways at each call.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.core.checks import check_choice
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import Robot
from inertial_dr.sim.plant import INTEGRATORS, PeerPlant

_AXES = {"X": "1 0 0", "Y": "0 1 0", "Z": "0 0 1"}


def _joint_kind(joint) -> tuple[str, str | None, bool]:
    """(MuJoCo joint type, axis, unbounded) of a Pinocchio joint model."""
    name = joint.shortname()
    if name == "JointModelFreeFlyer":
        return "free", None, False
    for prefix, kind in (("JointModelRUB", "hinge"), ("JointModelR", "hinge"), ("JointModelP", "slide")):
        if name.startswith(prefix) and name[len(prefix):] in _AXES:
            return kind, _AXES[name[len(prefix):]], prefix == "JointModelRUB"
    if name in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        axis = " ".join(repr(float(a)) for a in joint.axis)
        return ("hinge" if "Revolute" in name else "slide"), axis, False
    raise ConfigurationError(f"MuJoCo's peer model has no joint for Pinocchio's {name}")


def mjcf_from_model(model: pin.Model) -> str:
    """MJCF of ``model``'s tree: its root joint a free joint, the rest hinges and slides.

    Parameters
    ----------
    model : pinocchio.Model
        Joint 1 a free-flyer on the universe; every other joint revolute or prismatic; every body
        with positive mass.

    Returns
    -------
    str
        MJCF text, zero gravity.

    Raises
    ------
    ConfigurationError
        A joint MuJoCo's free, hinge or slide joints cannot represent, a root that is not a
        free-flyer, or a massless body.
    """
    if model.njoints < 2 or _joint_kind(model.joints[1])[0] != "free" or any(
            model.parents[j] == 0 for j in range(2, model.njoints)):
        raise ConfigurationError("the MuJoCo peer needs one free-flyer root joint carrying the rest of the tree")
    children = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[model.parents[j]].append(j)

    def body(j: int, depth: int) -> str:
        M, I = model.jointPlacements[j], model.inertias[j]
        if I.mass <= 0:
            raise ConfigurationError(f"MuJoCo needs a positive mass on joint {model.names[j]!r}'s body")
        kind, axis, _ = _joint_kind(model.joints[j])
        quat = pin.Quaternion(M.rotation)
        pad = "  " * depth
        Ic = I.inertia
        lines = [f'{pad}<body name="{model.names[j]}" pos="{_vec(M.translation)}" '
                 f'quat="{_vec(quat.coeffs()[[3, 0, 1, 2]])}">',
                 f'{pad}  <inertial pos="{_vec(I.lever)}" mass="{float(I.mass)!r}" '
                 f'fullinertia="{_vec(Ic[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]])}"/>']
        if kind == "free":
            lines.append(f'{pad}  <freejoint name="{model.names[j]}"/>')
        else:
            armature = float(model.armature[model.joints[j].idx_v])
            lines.append(f'{pad}  <joint name="{model.names[j]}" type="{kind}" axis="{axis}" armature="{armature!r}" '
                         'limited="false"/>')
        lines += [body(c, depth + 1) for c in children[j]]
        lines.append(f"{pad}</body>")
        return "\n".join(lines)

    return ("<mujoco>\n  <compiler angle=\"radian\" inertiafromgeom=\"false\" balanceinertia=\"false\"/>\n"
            "  <option gravity=\"0 0 0\"><flag contact=\"disable\" limit=\"disable\"/></option>\n"
            f"  <worldbody>\n{body(1, 2)}\n  </worldbody>\n</mujoco>\n")


def _vec(x) -> str:
    return " ".join(repr(float(a)) for a in x)


class MujocoFreeFloatingPlant(PeerPlant):
    """MuJoCo's forward dynamics of a free-floating arm ([`mjcf_from_model`][inertial_dr.sim.mujoco_free_floating.mjcf_from_model]), stepped
    ``count`` times with τ held; the state converted from and to Pinocchio's coordinates.

    Parameters
    ----------
    robot : Robot
        Its base a free-flyer root joint (``load_robot(..., base="spacecraft")``).
    integrator : {"semi_implicit_euler", "rk4"}
        MuJoCo's Euler or RK4.

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
    mjcf : str
        The MJCF MuJoCo read.

    Raises
    ------
    ConfigurationError
        As [`mjcf_from_model`][inertial_dr.sim.mujoco_free_floating.mjcf_from_model], an unknown ``integrator``, or MuJoCo not installed.
    """

    def __init__(self, robot: Robot, integrator: str = "semi_implicit_euler"):
        self.integrator = check_choice(integrator, INTEGRATORS, "integrator")
        try:
            import mujoco
        except ImportError:
            raise ConfigurationError("the MuJoCo peer needs MuJoCo: pip install 'inertial_dr[bench]'") from None
        self._mujoco = mujoco
        self.mjcf = mjcf_from_model(robot.model)
        m = mujoco.MjModel.from_xml_string(self.mjcf)
        m.opt.integrator = (mujoco.mjtIntegrator.mjINT_EULER if self.integrator == "semi_implicit_euler"
                            else mujoco.mjtIntegrator.mjINT_RK4)
        self.model, self.data = m, mujoco.MjData(m)
        pm = robot.model
        # per Pinocchio joint: (q index, v index, MuJoCo qpos address, dof address, kind, unbounded)
        self._joints = []
        for j in range(1, pm.njoints):
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, pm.names[j])
            kind, _, unbounded = _joint_kind(pm.joints[j])
            self._joints.append((pm.joints[j].idx_q, pm.joints[j].idx_v, int(m.jnt_qposadr[jid]),
                                 int(m.jnt_dofadr[jid]), kind, unbounded))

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
        for iq, iv, aq, av, kind, unbounded in self._joints:
            if kind == "free":
                R = pin.Quaternion(q[iq + 3: iq + 7]).toRotationMatrix()
                qpos[aq: aq + 3], qpos[aq + 3] = q[iq: iq + 3], q[iq + 6]
                qpos[aq + 4: aq + 7] = q[iq + 3: iq + 6]
                qvel[av: av + 3], qvel[av + 3: av + 6] = R @ v[iv: iv + 3], v[iv + 3: iv + 6]
            else:
                qpos[aq] = np.arctan2(q[iq + 1], q[iq]) if unbounded else q[iq]
                qvel[av] = v[iv]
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
        for iq, iv, aq, av, kind, unbounded in self._joints:
            if kind == "free":
                q[iq: iq + 3], q[iq + 6], q[iq + 3: iq + 6] = qpos[aq: aq + 3], qpos[aq + 3], qpos[aq + 4: aq + 7]
                R = pin.Quaternion(q[iq + 3: iq + 7]).toRotationMatrix()
                v[iv: iv + 3], v[iv + 3: iv + 6] = R.T @ qvel[av: av + 3], qvel[av + 3: av + 6]
            elif unbounded:
                q[iq], q[iq + 1] = np.cos(qpos[aq]), np.sin(qpos[aq])
                v[iv] = qvel[av]
            else:
                q[iq], v[iv] = qpos[aq], qvel[av]

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, h: float, count: int) -> None:
        """Advance ``q`` and ``v`` in place by ``count`` MuJoCo steps of ``h`` s, τ held.

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
            Pinocchio's configuration, updated in place.
        v : numpy.ndarray, shape (nv,)
            Velocity, updated in place.
        tau : numpy.ndarray, shape (nv,)
            Joint torques (N·m, N), held; the free joint's entries are not applied (the bus is
            unactuated).
        h : float
            Step length, s.
        count : int
            Number of steps (≤ 0: nothing).
        """
        if count <= 0:
            return
        m, d = self.model, self.data
        m.opt.timestep = h
        d.qpos[:], d.qvel[:] = self.to_mujoco(q, v)
        d.qfrc_applied[:] = 0.0
        for _, iv, _, av, kind, _ in self._joints:
            if kind != "free":  # a free joint's generalized force is in other coordinates; the bus has none
                d.qfrc_applied[av] = tau[iv]
        self._mujoco.mj_step(m, d, count)
        self.from_mujoco(d.qpos, d.qvel, q, v)

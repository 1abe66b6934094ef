"""A [`Plant`][inertial_dr.sim.plant.Plant] on MuJoCo: the same URDF, MuJoCo's dynamics and integrator.

``simulate(scenario, robot, plant=MujocoPlant(robot))`` runs the toolkit's loop (schedule, sensor,
law, servos) unchanged with MuJoCo in place of Pinocchio's ABA; only the plant differs. MuJoCo is
an optional dependency (the ``bench`` extra), imported when a plant is made.

What MuJoCo is given, so that its dynamics are the ones Pinocchio integrates:

* the robot's URDF with its geometry removed (contacts are off, and MuJoCo would otherwise derive
  inertia from geometry where a link has no ``<inertial>``, which Pinocchio does not);
* joint-limit constraints, contacts, joint damping and friction off (Pinocchio's ABA has none);
* the reflected rotor inertia as ``dof_armature`` (MuJoCo ignores URDF transmissions);
* the model's gravity, or none;
* Euler (semi-implicit, as [`RigidBodyPlant`][inertial_dr.sim.plant.RigidBodyPlant]'s default) or RK4.

MuJoCo refuses non-physical rigid bodies, which Pinocchio accepts: AKB's PUMA link 1 (mass 0,
Ixx = Iyy = 0, Izz = 0.35 kg·m²) is one. [`mujoco_urdf`][inertial_dr.sim.mujoco_plant.mujoco_urdf] makes each such body the nearest
physical one — mass at least 1e-6 kg, and the two smaller principal moments raised equally until
they sum to the largest (link 1: Ixx = Iyy = Izz/2) — and lists what it changed. The same adjusted
URDF loaded with [`inertial_dr.robots.load_robot`][inertial_dr.robots.loading.load_robot] is Pinocchio's twin of the MuJoCo model.
"""

from __future__ import annotations

import shutil
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import numpy as np

from inertial_dr.core.checks import check_bool, check_choice
from inertial_dr.core.errors import ConfigurationError, URDFError
from inertial_dr.robots import Robot, load_robot
from inertial_dr.sim.plant import INTEGRATORS, PeerPlant

#: Mass (kg) given to a massless body that carries inertia (MuJoCo needs both positive).
MIN_MASS_KG = 1e-6
_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _fix_inertial(link: ET.Element) -> list[str]:
    """Make ``link``'s inertial physical in place (see the module docstring); what changed."""
    inertial = link.find("inertial")
    if inertial is None:
        return []
    mass_el, inertia_el = inertial.find("mass"), inertial.find("inertia")
    if mass_el is None or inertia_el is None:
        return []
    try:
        mass = float(mass_el.get("value", "0"))
        moments = {k: float(inertia_el.get(k, "0")) for k in _INERTIA}
    except ValueError:
        raise URDFError(f"link {link.get('name')!r}: mass and inertia must be numbers") from None
    name, changes = link.get("name"), []
    principal = [moments["ixx"], moments["iyy"], moments["izz"]]
    if mass <= 0.0 and max(principal) > 0.0:
        mass_el.set("value", repr(MIN_MASS_KG))
        changes.append(f"{name}: mass {mass:g} → {MIN_MASS_KG:g} kg")
    diagonal = moments["ixy"] == moments["ixz"] == moments["iyz"] == 0.0
    largest = int(np.argmax(principal))
    others = [i for i in range(3) if i != largest]
    deficit = principal[largest] - principal[others[0]] - principal[others[1]]
    if diagonal and deficit > 0.0:
        keys = ("ixx", "iyy", "izz")
        before = " ".join(f"{keys[i]} = {principal[i]:g}" for i in others)
        for i in others:
            principal[i] += deficit / 2.0
            inertia_el.set(keys[i], repr(principal[i]))
        after = " ".join(f"{keys[i]} = {principal[i]:g}" for i in others)
        changes.append(f"{name}: {before} → {after} kg·m² (triangle inequality)")
    return changes


def mujoco_urdf(robot: Robot) -> tuple[str, list[str]]:
    """``robot``'s URDF as MuJoCo should read it: no geometry, static bodies kept, physical inertials.

    Parameters
    ----------
    robot : Robot
        A robot loaded from a URDF file (``robot.source``).

    Returns
    -------
    text : str
        The URDF text for ``mujoco.MjModel.from_xml_string`` (and for Pinocchio's twin).
    changes : list of str
        One line per inertial changed (empty when every body was physical).

    Raises
    ------
    ConfigurationError
        The robot has no URDF source (e.g. a model composed in memory).
    URDFError
        The file cannot be read as XML, or an inertial value is not a number.
    """
    if robot.source is None:
        raise ConfigurationError(f"MujocoPlant needs a robot loaded from a URDF file; {robot.name!r} has no source")
    try:
        root = ET.fromstring(robot.source.read_text())
    except (OSError, ET.ParseError, UnicodeDecodeError) as exc:
        raise URDFError(f"cannot read {robot.source} as XML: {exc}") from None
    changes = []
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
        changes += _fix_inertial(link)
    extension = ET.Element("mujoco")
    ET.SubElement(extension, "compiler", fusestatic="false", discardvisual="true", inertiafromgeom="false")
    root.insert(0, extension)
    return ET.tostring(root, encoding="unicode"), changes


def pinocchio_twin(robot: Robot) -> Robot:
    """``robot`` loaded by Pinocchio from the URDF MuJoCo reads ([`mujoco_urdf`][inertial_dr.sim.mujoco_plant.mujoco_urdf]), with its SRDF.

    Parameters
    ----------
    robot : Robot
        A robot loaded from a URDF file.

    Returns
    -------
    Robot
        The same robot with MuJoCo's physical inertials: the oracle for [`MujocoPlant`][inertial_dr.sim.mujoco_plant.MujocoPlant].
        Its ``source`` is None (the adjusted file was temporary).

    Raises
    ------
    ConfigurationError, URDFError
        As [`mujoco_urdf`][inertial_dr.sim.mujoco_plant.mujoco_urdf].
    """
    text, _ = mujoco_urdf(robot)
    srdf = robot.source.with_suffix(".srdf")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / robot.source.name
        path.write_text(text)
        if srdf.is_file():
            shutil.copy(srdf, path.with_suffix(".srdf"))
        return replace(load_robot(path), source=None)


class MujocoPlant(PeerPlant):
    """MuJoCo's forward dynamics of ``robot``'s URDF, stepped ``count`` times with τ held.

    Parameters
    ----------
    robot : Robot
        Loaded from a URDF, revolute and prismatic joints only (MuJoCo's hinge and slide).
    integrator : str
        ``"semi_implicit_euler"`` (MuJoCo's Euler: ``v += h·a; q += h·v``) or ``"rk4"``.
    gravity : bool
        False integrates with zero gravity.

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        The MuJoCo model and its state (read them, e.g. ``mj_fullM``, for comparisons).
    urdf_text : str
        The URDF MuJoCo read ([`mujoco_urdf`][inertial_dr.sim.mujoco_plant.mujoco_urdf]).
    adjustments : list of str
        The inertials [`mujoco_urdf`][inertial_dr.sim.mujoco_plant.mujoco_urdf] made physical.

    Raises
    ------
    ConfigurationError
        ``integrator`` unknown, a joint MuJoCo's hinge/slide cannot represent, no URDF source,
        or MuJoCo not installed.
    URDFError
        MuJoCo refuses the URDF.
    """

    def __init__(self, robot: Robot, integrator: str = "semi_implicit_euler", gravity: bool = True):
        self.integrator = check_choice(integrator, INTEGRATORS, "integrator")
        gravity = check_bool(gravity, "gravity")
        if not robot.is_vector_space:
            raise ConfigurationError("MujocoPlant needs revolute and prismatic joints only (hinge and slide); "
                                     f"{robot.name!r} has other joint types")
        try:
            import mujoco
        except ImportError:
            raise ConfigurationError("MujocoPlant needs MuJoCo: pip install 'inertial_dr[bench]'") from None
        self._mujoco = mujoco
        self._bad_qacc = int(mujoco.mjtWarning.mjWARN_BADQACC)
        self.urdf_text, self.adjustments = mujoco_urdf(robot)
        try:
            m = mujoco.MjModel.from_xml_string(self.urdf_text)
        except ValueError as exc:
            raise URDFError(f"MuJoCo refuses {robot.source}: {exc}") from None
        pm = robot.model
        if m.nv != pm.nv or m.nq != pm.nq or not np.array_equal(m.jnt_qposadr, m.jnt_dofadr):
            raise ConfigurationError(f"MuJoCo's model of {robot.source} has nq = {m.nq}, nv = {m.nv}; "
                                     f"Pinocchio's nq = {pm.nq}, nv = {pm.nv}")
        # MuJoCo's coordinate of each of Pinocchio's, by joint name (one coordinate per joint in both).
        order = np.empty(pm.nv, dtype=np.int64)
        for j in range(1, pm.njoints):
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, pm.names[j])
            if jid < 0:
                raise URDFError(f"MuJoCo's model of {robot.source} has no joint {pm.names[j]!r}")
            order[pm.joints[j].idx_v] = m.jnt_dofadr[jid]
        # Plain slices when the orders agree (the usual case: both walk the tree depth first).
        self._order = slice(None) if np.array_equal(order, np.arange(pm.nv)) else order
        m.opt.integrator = (mujoco.mjtIntegrator.mjINT_EULER if self.integrator == "semi_implicit_euler"
                            else mujoco.mjtIntegrator.mjINT_RK4)
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
        m.opt.gravity[:] = pm.gravity.linear if gravity else 0.0
        m.dof_armature[order] = pm.armature
        m.dof_damping[:] = 0.0
        m.dof_frictionloss[:] = 0.0
        m.jnt_stiffness[:] = 0.0
        self.model = m
        self.data = mujoco.MjData(m)

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, h: float, count: int) -> None:
        """Advance ``q`` and ``v`` in place by ``count`` MuJoCo steps of ``h`` s, τ held.

        A step MuJoCo flags as unstable (NaN, inf or huge acceleration) leaves ``q`` and ``v`` NaN
        (MuJoCo also logs it to ``MUJOCO_LOG.TXT`` in the working directory).

        Parameters
        ----------
        q : numpy.ndarray, shape (nq,)
            Configuration in Pinocchio's order, updated in place.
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
        m, d, order = self.model, self.data, self._order
        m.opt.timestep = h
        d.qpos[order] = q
        d.qvel[order] = v
        d.qfrc_applied[order] = tau
        unstable = d.warning[self._bad_qacc]
        seen = unstable.number
        self._mujoco.mj_step(m, d, count)
        if unstable.number != seen:
            # MuJoCo resets a diverged state to the model's reference pose and carries on; NaN
            # instead lets the loop's divergence check report it.
            q[:] = np.nan
            v[:] = np.nan
            return
        q[:] = d.qpos[order]
        v[:] = d.qvel[order]

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """MuJoCo's joint-space inertia M(q) (with armature), in Pinocchio's coordinate order.

        Parameters
        ----------
        q : ndarray, shape (nq,)

        Returns
        -------
        ndarray, shape (nv, nv)
        """
        mujoco, m, d, order = self._mujoco, self.model, self.data, self._order
        d.qpos[order] = q
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        return M[np.ix_(order, order)] if isinstance(order, np.ndarray) else M

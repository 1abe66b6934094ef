"""Any robot's Pinocchio model written as MJCF, for MuJoCo to integrate the same tree.

[`mjcf_from_model`][inertial_dr.sim.mjcf.mjcf_from_model] turns the mounted model (cart, deck or
free-flyer joints and the arm) into MJCF: one body per joint (Pinocchio has already merged the
fixed links into it), its placement, mass, centre of mass and full inertia, the joint's hinge,
slide or free axis and its rotor armature, with contacts, limits, damping and friction off
(Pinocchio's ABA has none), and the model's gravity.

MuJoCo refuses non-physical rigid bodies, which Pinocchio accepts: AKB's PUMA link 1 (mass 0,
principal moments 0, 0, 0.35 kg·m²) is one. [`physical_model`][inertial_dr.sim.mjcf.physical_model]
makes each such body the nearest physical one — mass at least ``MIN_MASS_KG``, and the two smaller
principal moments raised equally until they sum to the largest (link 1: 0.175, 0.175, 0.35) — and
lists what it changed; [`pinocchio_twin`][inertial_dr.sim.mjcf.pinocchio_twin] is the robot with
that model, the oracle of every MuJoCo peer.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin

from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import Robot


#: Mass (kg) given to a massless body that carries inertia (MuJoCo needs both positive).
MIN_MASS_KG = 1e-6
_AXES = {"X": "1 0 0", "Y": "0 1 0", "Z": "0 0 1"}


def joint_kind(joint) -> tuple[str, str | None, bool]:
    """(MuJoCo joint type, axis, unbounded) of a Pinocchio joint model.

    Parameters
    ----------
    joint : pinocchio.JointModel

    Returns
    -------
    kind : {"free", "hinge", "slide"}
    axis : str or None
        MJCF's ``axis`` (None for a free joint).
    unbounded : bool
        A revolute joint Pinocchio stores as (cos, sin).

    Raises
    ------
    ConfigurationError
        A joint MuJoCo's free, hinge and slide joints cannot represent (spherical, planar, ...).
    """
    name = joint.shortname()
    if name == "JointModelFreeFlyer":
        return "free", None, False
    for prefix, kind in (("JointModelRUB", "hinge"), ("JointModelR", "hinge"), ("JointModelP", "slide")):
        if name.startswith(prefix) and name[len(prefix):] in _AXES:
            return kind, _AXES[name[len(prefix):]], prefix == "JointModelRUB"
    if name in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        return ("hinge" if "Revolute" in name else "slide"), _vec(joint.axis), False
    raise ConfigurationError(f"MuJoCo's peer model has no joint for Pinocchio's {name}")


def physical_model(model: pin.Model) -> tuple[pin.Model, list[str]]:
    """A copy of ``model`` whose every body MuJoCo accepts (see the module note), and what changed.

    Parameters
    ----------
    model : pinocchio.Model

    Returns
    -------
    model : pinocchio.Model
        The same model where every body was physical.
    changes : list of str
        One line per change (empty when every body was physical).
    """
    out, changes = model.copy(), []
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        mass, rotational = float(inertia.mass), inertia.inertia.copy()
        moments, axes = np.linalg.eigh(rotational)  # ascending
        changed = False
        if mass <= 0.0 and moments[2] > 0.0:
            changes.append(f"{model.names[j]}: mass {mass:g} → {MIN_MASS_KG:g} kg")
            mass, changed = MIN_MASS_KG, True
        deficit = moments[2] - moments[0] - moments[1]
        if deficit > 0.0:
            before = f"{moments[0]:g}, {moments[1]:g}"
            moments[:2] += deficit / 2.0
            rotational = axes @ np.diag(moments) @ axes.T
            changes.append(f"{model.names[j]}: smaller principal moments {before} → {moments[0]:g}, "
                           f"{moments[1]:g} kg·m² (triangle inequality)")
            changed = True
        if changed:
            out.inertias[j] = pin.Inertia(mass, inertia.lever, rotational)
    return out, changes


def pinocchio_twin(robot: Robot) -> Robot:
    """``robot`` with the model MuJoCo is given ([`physical_model`][inertial_dr.sim.mjcf.physical_model]): the peers' oracle.

    Parameters
    ----------
    robot : Robot

    Returns
    -------
    Robot
        ``robot`` itself when every body was physical.
    """
    model, changes = physical_model(robot.model)
    if not changes:
        return robot
    return replace(robot, model=model, data=model.createData(), cache={})


def mjcf_from_model(model: pin.Model, gravity: bool = True, wrench_on: str | None = None) -> str:
    """MJCF of ``model``'s tree: one body per joint, free joints, hinges and slides.

    Parameters
    ----------
    model : pinocchio.Model
        Bodies MuJoCo accepts ([`physical_model`][inertial_dr.sim.mjcf.physical_model]); joints of
        [`joint_kind`][inertial_dr.sim.mjcf.joint_kind].
    gravity : bool
        False: zero gravity; otherwise the model's.
    wrench_on : str, optional
        A joint whose body carries six motors at its origin, along its own axes (force x, y, z,
        then torque), ``ctrl`` in N and N·m: a wrench in body coordinates that turns with the
        body inside a step (a spacecraft bus's actuators).

    Returns
    -------
    str
        MJCF text (contacts and limits disabled).

    Raises
    ------
    ConfigurationError
        A joint MuJoCo cannot represent.
    """
    children = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[model.parents[j]].append(j)

    def body(j: int, depth: int) -> str:
        M, I = model.jointPlacements[j], model.inertias[j]
        kind, axis, _ = joint_kind(model.joints[j])
        pad = "  " * depth
        lines = [f'{pad}<body name="{model.names[j]}" pos="{_vec(M.translation)}" '
                 f'quat="{_vec(pin.Quaternion(M.rotation).coeffs()[[3, 0, 1, 2]])}">',
                 f'{pad}  <inertial pos="{_vec(I.lever)}" mass="{float(I.mass)!r}" '
                 f'fullinertia="{_vec(I.inertia[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]])}"/>']
        if model.names[j] == wrench_on:
            lines.append(f'{pad}  <site name="{wrench_on}_wrench"/>')
        if kind == "free":
            lines.append(f'{pad}  <freejoint name="{model.names[j]}"/>')
        else:
            armature = float(model.armature[model.joints[j].idx_v])
            lines.append(f'{pad}  <joint name="{model.names[j]}" type="{kind}" axis="{axis}" '
                         f'armature="{armature!r}" limited="false"/>')
        lines += [body(c, depth + 1) for c in children[j]]
        lines.append(f"{pad}</body>")
        return "\n".join(lines)

    g = model.gravity.linear if gravity else np.zeros(3)
    bodies = "\n".join(body(c, 2) for c in children[0])
    motors = ""
    if wrench_on is not None:
        gears = ["1 0 0 0 0 0", "0 1 0 0 0 0", "0 0 1 0 0 0", "0 0 0 1 0 0", "0 0 0 0 1 0", "0 0 0 0 0 1"]
        motors = "  <actuator>\n" + "".join(
            f'    <motor name="{wrench_on}_{k}" site="{wrench_on}_wrench" gear="{g}" ctrllimited="false"/>\n'
            for k, g in enumerate(gears)) + "  </actuator>\n"
    return ('<mujoco>\n  <compiler angle="radian" inertiafromgeom="false" balanceinertia="false" '
            'boundmass="0" boundinertia="0"/>\n'
            f'  <option gravity="{_vec(g)}"><flag contact="disable" limit="disable"/></option>\n'
            f"  <worldbody>\n{bodies}\n  </worldbody>\n{motors}</mujoco>\n")


def _vec(x) -> str:
    return " ".join(repr(float(a)) for a in x)

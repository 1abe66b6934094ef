"""Mounting an arm on the report's 3-DOF cart: Pinocchio model composition, the pedestal height,
and the tool target of the automatic nominal pose.

The cart (``data/cart.urdf``, Table 2.1 rows 1-3) carries the arm on its frame 3 (``link_3``)
through a pedestal: ``T_3_root = Rx(+90 deg) Tz(h)``, the same rotation as the PUMA's row 4, so
the arm's root frame has z up and x along frame 3's x (away from the track) at η = 0, and its
first axis is the pan axis at zero tilt, as the PUMA's is.

Pedestal height and tool target (the workspace of the report's cases: pan disturbances of
±10..30 deg about the vertical, with the tool held). The reference is the bundled cart + PUMA at
its nominal pose: its tool sits ``r_P`` = 0.715 m from the pan axis, ``z_P`` = 0.418 m above
frame 3, pointing down, and its shoulder (the point of the first axis nearest the second)
``z_S`` = 0.828 m above frame 3. With ``s = min(1, reach / reach_PUMA)`` (reach: the largest
shoulder-to-tool distance over seeded configurations, the same estimator for both arms),

* the tool target is ``s r_P`` from the pan axis, straight out along x, at the PUMA's tool
  height ``z_P``, pointing down: an arm as long as the PUMA or longer (ur10) holds the tool where
  the PUMA does, a smaller one nearer the axis at the same height;
* the shoulder sits ``f s (z_S - z_P)`` above the tool target, which fixes ``h``; ``f`` is the
  first of [`SHOULDER_FRACTIONS`][inertial_dr.robots.mount.SHOULDER_FRACTIONS] (1: the PUMA's proportions) whose automatic nominal pose
  ranks best ([`inertial_dr.robots.nominal.pose_key`][inertial_dr.robots.nominal.pose_key]), since a fixed proportion puts some arms
  against their limits (z1's shoulder range 0..170 deg at ``f = 1``: margin 0.06).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from inertial_dr.core.errors import URDFError
from inertial_dr.robots.robot import configuration_indices, sample_configuration

CART = "cart"
#: The cart's frame the arm is mounted on, and its joints (the base joints).
MOUNT_LINK = "link_3"
CART_JOINTS = ("joint_1", "joint_2", "joint_3")
#: Configurations sampled (seeded) to estimate an arm's reach.
REACH_SAMPLES = 256
PEDESTAL_RADIUS_M = 0.06
#: Candidate shoulder heights above the tool target, as fractions of the scaled PUMA's.
SHOULDER_FRACTIONS = (1.0, 0.75, 0.5, 0.25, 0.0)


def cart_urdf_path() -> Path:
    """The cart alone (a copy of ``urdf/cart.urdf`` shipped as package data).

    Returns
    -------
    pathlib.Path
    """
    return Path(str(resources.files("inertial_dr.data").joinpath(f"{CART}.urdf")))


def mount_placement(height_m: float) -> pin.SE3:
    """``T_3_root``: the arm's root frame on a pedestal of ``height_m`` on cart frame 3.

    Parameters
    ----------
    height_m : float
        Pedestal height h, m.

    Returns
    -------
    pinocchio.SE3
        Rx(90°) Tz(h).
    """
    return pin.SE3(pin.utils.rotate("x", math.pi / 2), np.zeros(3)) * pin.SE3(np.eye(3), np.array([0, 0, height_m]))


def chain_joints(model: pin.Model, frame: str, dof: int) -> tuple[str, ...]:
    """The first ``dof`` actuated joints on the path from the root to ``frame``.

    Parameters
    ----------
    model : pinocchio.Model
    frame : str
        Frame name (the tool).
    dof : int
        Number of joints wanted.

    Returns
    -------
    tuple of str
        Joint names, root first.

    Raises
    ------
    URDFError
        No such frame, or fewer than ``dof`` actuated joints move it.
    """
    if not model.existFrame(frame):
        raise URDFError(f"the model has no frame {frame!r}")
    path = [j for j in model.supports[model.frames[model.getFrameId(frame)].parentJoint].tolist()[1:]
            if model.joints[j].nv > 0]
    if len(path) < dof:
        raise URDFError(f"{frame!r} is moved by {len(path)} joints, fewer than the arm's {dof}")
    return tuple(model.names[j] for j in path[:dof])


def rename_clashing_frames(model: pin.Model) -> None:
    """Give a joint frame named like a link ``<name>_joint`` (z1 has both a link and a joint
    ``gripperStator``; appending and lookups by name need names to be unique).

    Parameters
    ----------
    model : pinocchio.Model
        Renamed in place.
    """
    links = {f.name for f in model.frames if f.type == pin.FrameType.BODY}
    for f in model.frames:
        if f.type != pin.FrameType.BODY and f.name in links:
            f.name = f"{f.name}_joint"


def lock_other_joints(model: pin.Model, keep, geometry: pin.GeometryModel | None = None):
    """``model`` (and ``geometry``) with every actuated joint not in ``keep`` locked at neutral
    (``pin.buildReducedModel``).

    Parameters
    ----------
    model : pinocchio.Model
    keep : collection of str
        Joints to keep movable.
    geometry : pinocchio.GeometryModel, optional
        Reduced alongside the model.

    Returns
    -------
    model : pinocchio.Model
        The input itself when nothing is locked.
    geometry : pinocchio.GeometryModel or None
    locked : tuple of str
        Names of the locked joints.
    """
    lock = [j for j in range(1, model.njoints) if model.names[j] not in keep and model.joints[j].nv > 0]
    if not lock:
        return model, geometry, ()
    names = tuple(model.names[j] for j in lock)
    if geometry is None:
        return pin.buildReducedModel(model, lock, pin.neutral(model)), None, names
    reduced, (geom,) = pin.buildReducedModel(model, [geometry], lock, pin.neutral(model))
    return reduced, geom, names


def _axis(model: pin.Model, data: pin.Data, joint_id: int):
    """(point, unit direction) of a one-axis joint in world coordinates, at the last FK."""
    J = pin.getJointJacobian(model, data, joint_id, pin.LOCAL_WORLD_ALIGNED)[:, model.joints[joint_id].idx_v]
    w = J[3:]
    if np.linalg.norm(w) < 0.5:
        raise URDFError(f"joint {model.names[joint_id]!r} is not revolute")
    return data.oMi[joint_id].translation.copy(), w / np.linalg.norm(w)


def shoulder_point(model: pin.Model, q: np.ndarray, first: str, second: str) -> np.ndarray:
    """The point of the first joint's axis nearest the second joint's axis; the second joint's
    origin projected on the first axis when the axes are parallel.

    Parameters
    ----------
    model : pinocchio.Model
    q : numpy.ndarray, shape (nq,)
    first, second : str
        The first two arm joints (revolute).

    Returns
    -------
    numpy.ndarray, shape (3,)
        World coordinates, m.

    Raises
    ------
    URDFError
        A joint is not revolute.
    """
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    p1, a1 = _axis(model, data, model.getJointId(first))
    p2, a2 = _axis(model, data, model.getJointId(second))
    b = a1 @ a2
    denom = 1.0 - b * b
    w = p1 - p2
    t = (b * (a2 @ w) - (a1 @ w)) / denom if denom > 1e-12 else -(a1 @ w)
    return p1 + t * a1


def reach(model: pin.Model, arm: tuple[str, ...], tool: str, q0: np.ndarray) -> float:
    """Largest shoulder-to-tool distance over ``REACH_SAMPLES`` seeded configurations of the
    arm joints (the others as in ``q0``). The shoulder is fixed in the first arm link.

    Parameters
    ----------
    model : pinocchio.Model
    arm : tuple of str
        Arm joints.
    tool : str
        Tool frame.
    q0 : numpy.ndarray, shape (nq,)
        Configuration of the joints not sampled, and where the shoulder is located.

    Returns
    -------
    float
        m.
    """
    data = model.createData()
    j1 = model.getJointId(arm[0])
    pin.forwardKinematics(model, data, q0)
    local = data.oMi[j1].actInv(shoulder_point(model, q0, arm[0], arm[1]))
    arm_q = configuration_indices(model, arm)
    rng = np.random.default_rng(0)
    best, tool_id = 0.0, model.getFrameId(tool)
    for _ in range(REACH_SAMPLES):
        q = q0.copy()
        q[arm_q] = sample_configuration(model, rng)[arm_q]
        pin.framesForwardKinematics(model, data, q)
        best = max(best, float(np.linalg.norm(data.oMf[tool_id].translation - data.oMi[j1].act(local))))
    return best


@dataclass(frozen=True)
class Workspace:
    """Where the reference arm holds its tool, in the upright frame U at cart frame 3
    (``T_3_U = Rx(+90 deg)``: z up, x along frame 3's x).

    Parameters
    ----------
    tool_radius_m : float
        r_P: tool distance from the pan axis, m.
    tool_height_m : float
        z_P: tool height above frame 3, m.
    shoulder_height_m : float
        z_S: shoulder height above frame 3, m.
    reach_m : float
        The arm's reach ([`reach`][inertial_dr.robots.mount.reach]), m.
    """

    tool_radius_m: float  # r_P: tool distance from the pan axis
    tool_height_m: float  # z_P: tool height above frame 3
    shoulder_height_m: float  # z_S
    reach_m: float


@dataclass(frozen=True)
class Pedestal:
    """The pedestal height ``h`` and the nominal tool target of one arm (see the module note).

    Parameters
    ----------
    height_m : float
        h, m.
    scale : float
        s = min(1, reach / reach_PUMA).
    shoulder_fraction : float
        f.
    target_in_root : numpy.ndarray, shape (3,)
        Tool target in the arm's root frame, m.
    reach_m : float
        The arm's reach, m.
    """

    height_m: float
    scale: float  # s
    shoulder_fraction: float  # f
    target_in_root: np.ndarray  # (3,) m, tool target in the arm's root frame
    reach_m: float


def reference_workspace(model: pin.Model, q: np.ndarray, arm: tuple[str, ...], tool: str) -> Workspace:
    """The [`Workspace`][inertial_dr.robots.mount.Workspace] of a cart-mounted arm at ``q`` (the bundled PUMA at its nominal pose).

    Parameters
    ----------
    model : pinocchio.Model
    q : numpy.ndarray, shape (nq,)
    arm : tuple of str
        Arm joints.
    tool : str
        Tool frame (URDF link).

    Returns
    -------
    Workspace
    """
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    U = data.oMf[model.getFrameId(MOUNT_LINK)] * mount_placement(0.0)
    tool_U = U.actInv(data.oMf[model.getFrameId(tool)].translation)
    shoulder_U = U.actInv(shoulder_point(model, q, arm[0], arm[1]))
    return Workspace(float(np.hypot(tool_U[0], tool_U[1])), float(tool_U[2]), float(shoulder_U[2]),
                     reach(model, arm, tool, q))


def pedestal_for(arm_model: pin.Model, arm: tuple[str, ...], tool: str, reference: Workspace,
                 fraction: float) -> Pedestal:
    """Pedestal height and tool target of a fixed arm (root frame = its URDF root) for shoulder
    fraction ``f = fraction``, by the rule of the module note.

    Parameters
    ----------
    arm_model : pinocchio.Model
        The arm alone.
    arm : tuple of str
        Arm joints.
    tool : str
        Tool frame.
    reference : Workspace
        The bundled PUMA's.
    fraction : float
        f, the shoulder height as a fraction of the scaled PUMA's.

    Returns
    -------
    Pedestal

    Raises
    ------
    URDFError
        The shoulder would sit below the root (no pedestal fits).
    """
    q0 = pin.neutral(arm_model)
    arm_reach = reach(arm_model, arm, tool, q0)
    s = min(1.0, arm_reach / reference.reach_m)
    shoulder_in_root = shoulder_point(arm_model, q0, arm[0], arm[1])[2]
    shoulder = reference.tool_height_m + fraction * s * (reference.shoulder_height_m - reference.tool_height_m)
    height = shoulder - shoulder_in_root
    if height <= 0:
        raise URDFError(f"the arm's shoulder is {shoulder_in_root:.3f} m above its root: no pedestal fits")
    target = np.array([s * reference.tool_radius_m, 0.0, reference.tool_height_m - height])
    return Pedestal(float(height), float(s), float(fraction), target, float(arm_reach))


def pedestal_visual(model: pin.Model, height_m: float) -> pin.GeometryObject:
    """A cylinder from cart frame 3 up to the arm's root: the pedestal, for the viewer.

    Parameters
    ----------
    model : pinocchio.Model
        The cart with the arm appended.
    height_m : float
        Pedestal height, m.

    Returns
    -------
    pinocchio.GeometryObject
    """
    import coal

    frame = model.getFrameId(MOUNT_LINK)
    placement = model.frames[frame].placement * mount_placement(height_m / 2)
    obj = pin.GeometryObject("pedestal", model.frames[frame].parentJoint, frame, placement,
                             coal.Cylinder(PEDESTAL_RADIUS_M, height_m))
    obj.meshColor = np.array([0.20, 0.40, 0.70, 1.0])
    return obj


def append_arm(root: pin.Model, frame: str, placement: pin.SE3, arm_model: pin.Model,
               root_visual: pin.GeometryModel | None = None, arm_visual: pin.GeometryModel | None = None):
    """``arm_model`` appended to ``root``'s ``frame`` at ``placement`` (``pin.appendModel``, the
    visual models too when both are given): how every base carries an arm.

    Parameters
    ----------
    root : pinocchio.Model
        The base's model (its joints are the base joints).
    frame : str
        The frame of ``root`` the arm's root is fixed to.
    placement : pinocchio.SE3
        The arm's root frame in ``frame``.
    arm_model : pinocchio.Model
        The fixed-base arm.
    root_visual, arm_visual : pinocchio.GeometryModel, optional
        Their visual geometry.

    Returns
    -------
    model : pinocchio.Model
    visual : pinocchio.GeometryModel or None
        When both visual models are given.

    Raises
    ------
    URDFError
        ``root`` has no frame ``frame``.
    """
    if not root.existFrame(frame):
        raise URDFError(f"the base model has no frame {frame!r} to mount the arm on")
    fid = root.getFrameId(frame)
    if root_visual is None or arm_visual is None:
        return pin.appendModel(root, arm_model, fid, placement), None
    return pin.appendModel(root, arm_model, root_visual, arm_visual, fid, placement)


def mount_on_cart(arm_model: pin.Model, height_m: float, arm_visual: pin.GeometryModel | None = None):
    """The cart with ``arm_model`` appended on frame 3 at ``T_3_root = Rx(90 deg) Tz(height_m)``
    ([`append_arm`][inertial_dr.robots.mount.append_arm]; the visual models too when ``arm_visual`` is given).

    Parameters
    ----------
    arm_model : pinocchio.Model
    height_m : float
        Pedestal height, m.
    arm_visual : pinocchio.GeometryModel, optional
        The arm's visual geometry.

    Returns
    -------
    model : pinocchio.Model
    visual : pinocchio.GeometryModel or None
        The cart's and the arm's visuals with the pedestal, when ``arm_visual`` is given.
    """
    from inertial_dr.robots.urdf import read_urdf

    path = cart_urdf_path()
    cart, _ = read_urdf(path)
    cart_visual = None
    if arm_visual is not None:
        cart_visual = pin.buildGeomFromUrdf(cart, str(path), pin.GeometryType.VISUAL, package_dirs=[str(path.parent)])
    model, visual = append_arm(cart, MOUNT_LINK, mount_placement(height_m), arm_model, cart_visual, arm_visual)
    if visual is not None:
        visual.addGeometryObject(pedestal_visual(model, height_m))
    return model, visual

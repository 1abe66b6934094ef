"""``load_arm``: an example-robot-data arm as a [`Robot`][inertial_dr.robots.robot.Robot], mounted on the report's cart or fixed.

Steps (each in its own module): read the URDF with its checks ([`urdf`][inertial_dr.robots.urdf]); lock the gripper
fingers at neutral ([`mount.lock_other_joints`][inertial_dr.robots.mount.lock_other_joints]); choose the pedestal height and the tool
target ([`mount.pedestal_for`][inertial_dr.robots.mount.pedestal_for], against the bundled cart + PUMA); find the nominal pose
([`nominal`][inertial_dr.robots.nominal]), over a few pedestal heights; append the arm to the cart on frame 3
([`mount.mount_on_cart`][inertial_dr.robots.mount.mount_on_cart]).

The pedestal, target and nominal arm pose are the same with or without the cart (the fixed arm's
world frame is its root frame, where the pedestal's top would be), so a fixed arm and a mounted
one start from the same arm configuration. Everything is computed once per process and name.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pinocchio as pin

from inertial_dr.core.errors import ConfigurationError, URDFError
from inertial_dr.robots.catalog import arm_entry, arm_urdf, package_dirs
from inertial_dr.robots.deck import DECK_JOINTS, mount_on_deck
from inertial_dr.robots.mount import (CART, CART_JOINTS, SHOULDER_FRACTIONS, Pedestal, chain_joints,
                                      lock_other_joints, mount_on_cart, pedestal_for, reference_workspace,
                                      rename_clashing_frames)
from inertial_dr.robots.nominal import automatic_nominal, pose_key
from inertial_dr.robots.spacecraft import SPACECRAFT_MOUNTS
from inertial_dr.robots.robot import Assembly, Robot, configuration_indices, velocity_indices
from inertial_dr.robots.srdf import SemanticInfo
from inertial_dr.robots.urdf import read_urdf

#: The bases a catalog arm can be mounted on: name → (mount function, base joints). A mount
#: function takes (fixed arm model, pedestal height m, arm visual or None) and returns
#: (model, visual or None), as [`mount.mount_on_cart`][inertial_dr.robots.mount.mount_on_cart].
MOUNTS = {CART: (mount_on_cart, CART_JOINTS), "ship": (mount_on_deck, DECK_JOINTS), **SPACECRAFT_MOUNTS}


def _fixed_arm(name: str, with_visual: bool):
    """(model, visual or None, arm joints, locked joints) of an arm, fingers locked."""
    entry, path = arm_entry(name), arm_urdf(name)
    model, _ = read_urdf(path)
    rename_clashing_frames(model)
    arm = chain_joints(model, entry.tool, entry.dof)
    visual = None
    if with_visual:
        try:
            visual = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.VISUAL, package_dirs=package_dirs())
        except (RuntimeError, ValueError) as exc:
            raise URDFError(f"cannot read the visual geometry of {path}: {exc}") from None
    model, visual, locked = lock_other_joints(model, arm, visual)
    return model, visual, arm, locked


def approach_axis(model: pin.Model, q: np.ndarray, last_joint: str, tool: str) -> np.ndarray:
    """The tool's approach axis in tool coordinates: the last arm joint's axis, signed to point
    from that joint's origin towards the tool (as it is where the tool lies along the axis).

    Parameters
    ----------
    model : pinocchio.Model
    q : numpy.ndarray, shape (nq,)
        Configuration at which the axis is taken.
    last_joint : str
        The last arm joint.
    tool : str
        The tool frame.

    Returns
    -------
    numpy.ndarray, shape (3,)
        Unit vector.
    """
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    j = model.getJointId(last_joint)
    w = pin.getJointJacobian(model, data, j, pin.LOCAL_WORLD_ALIGNED)[3:, model.joints[j].idx_v]
    w = w / np.linalg.norm(w)
    M = data.oMf[model.getFrameId(tool)]
    if w @ (M.translation - data.oMi[j].translation) < 0:
        w = -w
    return M.rotation.T @ w


@lru_cache(maxsize=1)
def _reference():
    from inertial_dr.robots.loading import load_robot

    puma = load_robot()
    tool = puma.model.frames[puma.frame_id(puma.roles.tool)].name  # the URDF link behind the alias "E"
    return reference_workspace(puma.model, puma.nominal_q, puma.arm_joints, tool)


@lru_cache(maxsize=None)
def _plan(name: str) -> tuple[Pedestal, tuple[str, ...], tuple[str, ...], np.ndarray]:
    """(pedestal, arm joints, locked joints, nominal arm coordinates) of a catalog arm: the
    pedestal of [`SHOULDER_FRACTIONS`][inertial_dr.robots.mount.SHOULDER_FRACTIONS] whose nominal pose ranks best by
    [`pose_key`][inertial_dr.robots.nominal.pose_key] (first on ties)."""
    model, _, arm, locked = _fixed_arm(name, False)
    tool = arm_entry(name).tool
    arm_v, tool_id = velocity_indices(model, arm), model.getFrameId(tool)
    approach = approach_axis(model, pin.neutral(model), arm[-1], tool)
    best, best_key = None, (False, False, -np.inf)
    for fraction in SHOULDER_FRACTIONS:
        try:
            pedestal = pedestal_for(model, arm, tool, _reference(), fraction)
            q = automatic_nominal(model, arm_v, tool_id, approach, pedestal.target_in_root, pedestal.reach_m)
        except (ConfigurationError, URDFError):
            continue  # out of reach, or no room for a pedestal: try the next height
        key = pose_key(model, model.createData(), q, arm_v, tool_id, pedestal.reach_m)
        if key > best_key:
            best, best_key = (pedestal, q), key
    if best is None:
        raise ConfigurationError(f"{name}: no pedestal height lets the tool reach the report's workspace")
    pedestal, q = best
    return pedestal, arm, locked, q[configuration_indices(model, arm)]


@lru_cache(maxsize=None)
def _model(name: str, base: str | None) -> pin.Model:
    model, _, _, _ = _fixed_arm(name, False)
    if base is None:
        return model
    mount, _ = MOUNTS[base]
    return mount(model, _plan(name)[0].height_m)[0]


def load_arm(name: str, base: str | None = CART, *, roles: dict | None = None) -> Robot:
    """An example-robot-data arm ([`inertial_dr.robots.catalog.available_arms`][inertial_dr.robots.catalog.available_arms]) as a Robot.

    Parameters
    ----------
    name : str
        Catalog name, e.g. ``"ur5"``, ``"panda"``, ``"kinova"``.
    base : str or None
        ``"cart"``: on the report's 3-DOF cart (base joints track, pan, tilt; mount role = cart
        frame ``"3"``); another name of [`MOUNTS`][inertial_dr.robots.arms.MOUNTS]: on that base. None: the arm fixed at the
        world origin.
    roles : dict, optional
        Frame roles to override (keys of [`FrameRoles`][inertial_dr.robots.robot.FrameRoles]).

    Returns
    -------
    Robot
        Base at 0 and the arm at its automatic nominal pose in ``nominal_q``.

    Raises
    ------
    ConfigurationError
        Unknown arm or base.
    """
    from inertial_dr.robots.loading import build_robot

    if base is not None and base not in MOUNTS:
        raise ConfigurationError(f"base must be one of {(*MOUNTS, None)}, got {base!r}")
    pedestal, arm, locked, arm_nominal = _plan(name)
    model = pin.Model(_model(name, base))  # build_robot adds frames: keep the cached one as it was
    base_joints = () if base is None else MOUNTS[base][1]
    nominal = pin.neutral(model)
    nominal[configuration_indices(model, arm)] = arm_nominal
    semantic = SemanticInfo(groups={"base": base_joints, "arm": arm}, end_effector_link=arm_entry(name).tool)
    assembly = Assembly(name, base, pedestal.height_m, locked, pedestal.target_in_root.copy())
    return build_robot(model, name if base is None else f"{base}_{name}", arm_urdf(name), semantic,
                       roles=roles, nominal_q=nominal, assembly=assembly)


def assembled_visual_model(robot: Robot) -> pin.GeometryModel:
    """The visual geometry of a catalog arm, composed the same way as its model (fingers locked,
    appended to the cart with the pedestal drawn).

    Parameters
    ----------
    robot : Robot
        A catalog arm (``robot.assembly`` set).

    Returns
    -------
    pinocchio.GeometryModel

    Raises
    ------
    URDFError
        The visual geometry cannot be read, or does not match the robot's model.
    """
    a = robot.assembly
    model, visual, _, _ = _fixed_arm(a.arm, True)
    if a.base is not None:
        model, visual = MOUNTS[a.base][0](model, a.pedestal_height_m, visual)
    if model.njoints != robot.model.njoints or any(
            model.frames[i].name != robot.model.frames[i].name for i in range(model.nframes)):
        raise URDFError(f"the visual geometry of {robot.name!r} does not match its model")
    return visual

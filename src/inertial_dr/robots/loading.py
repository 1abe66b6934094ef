"""``load_robot``: the bundled cart + PUMA, an example-robot-data arm by name (mounted on the
report's cart, [`inertial_dr.robots.arms`][inertial_dr.robots.arms]), or a URDF file, as a [`Robot`][inertial_dr.robots.robot.Robot] with its roles.

Roles are found from the model where possible and can be given explicitly:

* base joints: the SRDF group ``base`` (or ``base_joints=``); none for a fixed arm;
* arm joints: the SRDF group ``arm``, else every other actuated joint;
* world: the root link; arm root: the parent link of the first arm joint; mount: the child link
  of the last base joint (the arm root when there is no base);
* tool: the SRDF end-effector link, else the deepest link after the last arm joint;
* wrist centre: fitted to the last three arm axes ([`inertial_dr.robots.wrist`][inertial_dr.robots.wrist]);
* nominal configuration: the SRDF group state ``nominal``, else the neutral one.
"""

from __future__ import annotations

import math
from dataclasses import replace
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from inertial_dr.core.checks import check_vector
from inertial_dr.core.errors import ConfigurationError, ModelFileNotFoundError, UnknownFrameError, URDFError
from inertial_dr.robots.robot import (Assembly, FrameRoles, Robot, WristGeometry, configuration_indices,
                                      velocity_indices)
from inertial_dr.robots.srdf import SemanticInfo, read_srdf
from inertial_dr.robots.urdf import read_urdf
from inertial_dr.robots.wrist import fit_wrist_centre, wrist_centre_frame

BUNDLED = "cart_puma"


def default_urdf_path() -> Path:
    """The bundled cart + PUMA model (a copy of ``urdf/cart_puma.urdf`` shipped as package data).

    Returns
    -------
    pathlib.Path
    """
    return Path(str(resources.files("inertial_dr.data").joinpath(f"{BUNDLED}.urdf")))


def load_robot(spec: str | Path | None = None, *, base="cart", base_joints=None, roles: dict | None = None) -> Robot:
    """Load a robot.

    Parameters
    ----------
    spec : None, str or Path
        None or ``"cart_puma"``: the bundled cart + PUMA 560 (its SRDF's groups, tool and nominal
        pose). A name of [`inertial_dr.robots.catalog.available_arms`][inertial_dr.robots.catalog.available_arms] (``"ur5"``,
        ``"panda"``, ...): that example-robot-data arm ([`inertial_dr.robots.arms.load_arm`][inertial_dr.robots.arms.load_arm]).
        ``"<base>_<arm>"`` (``"cart_ur5"``, ``"microsat_ur5"``, ``"ship_cart_puma"``, and
        ``"ship_<URDF path>"``): the name an arm on a base of ``arms.MOUNTS`` has, loaded as
        ``load_robot(arm, base=base)``. Otherwise a URDF path; a ``.srdf`` file next to it with the
        same stem supplies groups, the tool and the nominal configuration.
    base : str or None
        ``"cart"`` (default): a catalog arm on the report's 3-DOF cart, the bundled robot and URDF
        files as their file says. Another name of ``arms.MOUNTS``: a catalog arm, the bundled
        PUMA (on its cart locked at η = 0) or a URDF file's arm (its other joints locked) on that
        base. None: a catalog arm fixed.
    base_joints : sequence of str, optional
        Overrides the SRDF's base group (URDF files only).
    roles : dict, optional
        Overrides any detected frame role (keys of [`FrameRoles`][inertial_dr.robots.robot.FrameRoles]).

    Returns
    -------
    Robot

    Raises
    ------
    ModelFileNotFoundError, URDFError, UnknownFrameError, ConfigurationError
        Missing or unusable file, unknown joint or frame, unknown base.
    """
    from inertial_dr.robots import arms, catalog

    if isinstance(spec, str) and base == "cart" and base_joints is None:
        named = _registered(spec)
        if named is not None:
            spec, base = named  # the name load_robot(arm, base=mount) gives
    if isinstance(spec, str) and spec in catalog.ARMS:
        if base_joints is not None:
            raise ConfigurationError(f"{spec!r} takes base= ('cart' or None), not base_joints=")
        return arms.load_arm(spec, base, roles=roles)
    bundled = spec is None or str(spec) == BUNDLED
    path = default_urdf_path() if bundled else Path(spec)
    if isinstance(spec, str) and not path.exists() and path.suffix.lower() != ".urdf":
        raise ModelFileNotFoundError(f"unknown robot {spec!r}: not a URDF file; robots by name: {BUNDLED}, "
                                     f"{', '.join(catalog.available_arms())}")
    if base != "cart":
        if base in arms.MOUNTS and base_joints is None:
            return _mounted_urdf(path, base, roles, f"{base}_{BUNDLED if bundled else spec}")
        raise ConfigurationError(f"base= applies to the bundled robot, the example-robot-data arms "
                                 f"{catalog.available_arms()} and URDF files (bases {list(arms.MOUNTS)}), not "
                                 f"base={base!r} with {spec!r}")
    model, _ = read_urdf(path)
    srdf_path = path.with_suffix(".srdf")
    semantic = read_srdf(srdf_path) if srdf_path.is_file() else SemanticInfo()
    name = path.stem
    return build_robot(model, name, path, semantic, base_joints=base_joints, roles=roles)


def _registered(spec: str) -> tuple[str | None, str] | None:
    """(arm, base) of a registered robot name: ``"cart_puma"`` → (None, "cart"), a catalog arm
    ``"ur5"`` → ("ur5", "cart"), ``"<base>_<arm>"`` (``"ship_ur5"``, ``"microsat_cart_puma"``) and
    ``"<base>_<URDF path>"`` (a URDF mounted on a base) → (arm or path, base); None for others
    (a URDF path on its own)."""
    from inertial_dr.robots import arms, catalog

    if spec == BUNDLED:
        return None, "cart"
    if spec in catalog.ARMS:
        return spec, "cart"
    mount, _, rest = spec.partition("_")
    if mount not in arms.MOUNTS:
        return None
    if rest in catalog.ARMS:
        return rest, mount
    if rest == BUNDLED and mount != "cart":
        return None, mount
    if mount != "cart" and Path(rest).suffix.lower() == ".urdf" and not Path(spec).exists():
        return rest, mount
    return None


def registered_name(spec: str | Path | None) -> str:
    """The name of the robot ``load_robot(spec)`` gives, as every output names it: ``"ur5"`` is
    ``"cart_ur5"`` (the arm on the report's cart), a registered name stays as it is, and a URDF
    path is its own name.

    Parameters
    ----------
    spec : str, pathlib.Path or None
        As [`load_robot`][inertial_dr.robots.loading.load_robot] takes it (None: the bundled robot).

    Returns
    -------
    str
    """
    if spec is None:
        return BUNDLED
    named = _registered(str(spec))
    if named is None:
        return str(spec)
    arm, base = named
    return BUNDLED if arm is None and base == "cart" else f"{base}_{BUNDLED if arm is None else arm}"


def arm_name(spec: str | Path | None) -> str:
    """The arm of a robot name, without its base: ``"cart_ur5"`` and ``"ship_ur5"`` are ``"ur5"``,
    ``"ship_cart_puma"`` is ``"cart_puma"`` (the PUMA on its locked cart), a URDF path is itself;
    ``load_robot(arm_name(spec), base=...)`` puts that arm on another base.

    Parameters
    ----------
    spec : str, pathlib.Path or None
        As [`load_robot`][inertial_dr.robots.loading.load_robot] takes it (None: the bundled robot).

    Returns
    -------
    str
    """
    if spec is None:
        return BUNDLED
    named = _registered(str(spec))
    return str(spec) if named is None else (named[0] or BUNDLED)


def _mounted_urdf(path: Path, base: str, roles: dict | None, name: str) -> Robot:
    """A robot of a URDF file (the bundled one: the PUMA) on another base: the file's arm, with
    every other joint locked at neutral (the bundled cart locked at η = 0 is its rigid
    pedestal), whose root the base's joints (``arms.MOUNTS[base]``) carry; its tool and the
    arm's nominal pose are the file's."""
    from inertial_dr.robots import arms
    from inertial_dr.robots.mount import lock_other_joints

    plain = load_robot(path) if path != default_urdf_path() else load_robot()
    model, _ = read_urdf(path)
    arm = plain.arm_joints
    fixed, _, _ = lock_other_joints(model, arm)
    mount, base_joints = arms.MOUNTS[base]
    mounted, _ = mount(fixed, 0.0)
    tool = plain.model.frames[plain.frame_id(plain.roles.tool)].name  # the URDF link behind an alias such as "E"
    nominal = pin.neutral(mounted)
    nominal[configuration_indices(mounted, arm)] = plain.nominal_q[plain.arm_q]
    semantic = SemanticInfo({"base": base_joints, "arm": arm}, tool)
    return build_robot(mounted, name, path, semantic, roles=roles, nominal_q=nominal)


def _report_frame_aliases(model: pin.Model, frames: dict[str, int]) -> None:
    """Frames named ``link_<x>`` are also ``<x>`` when the root link is ``link_0`` (the report's
    numbered frames, so ``"0"``–``"9"`` and ``"E"`` name the bundled model's frames)."""
    if "link_0" not in frames:
        return
    for name, fid in list(frames.items()):
        if name.startswith("link_") and (name[5:].isdigit() or name[5:] == "E") and name[5:] not in frames:
            frames[name[5:]] = fid


def _finite_limits(model: pin.Model) -> None:
    """Unbounded URDF limits come through as ±inf or ±max float; keep them finite for sampling."""
    lo, hi = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    if model.nq == model.nv:
        model.lowerPositionLimit = np.where(np.isfinite(lo) & (lo > -1e10), lo, -math.pi)
        model.upperPositionLimit = np.where(np.isfinite(hi) & (hi < 1e10), hi, math.pi)


def _deepest_link_after(model: pin.Model, frames: dict[str, int], joint_id: int) -> str:
    """The BODY frame furthest down the tree below ``joint_id`` (ties: the last defined)."""
    below = {j for j in range(1, model.njoints) if joint_id in model.supports[j].tolist()}
    best, best_depth = None, -1
    for name, fid in frames.items():
        f = model.frames[fid]
        if f.type != pin.FrameType.BODY or f.parentJoint not in below or name != f.name:
            continue
        depth, parent = 0, f.parentFrame
        while parent > 0:
            depth, parent = depth + 1, model.frames[parent].parentFrame
        if depth >= best_depth:
            best, best_depth = name, depth
    if best is None:
        raise URDFError(f"no link below joint {model.names[joint_id]!r} to serve as the tool")
    return best


def build_robot(model: pin.Model, name: str, source: Path | None, semantic: SemanticInfo = SemanticInfo(), *,
                base_joints=None, roles: dict | None = None, nominal_q: np.ndarray | None = None,
                assembly: Assembly | None = None) -> Robot:
    """A [`Robot`][inertial_dr.robots.robot.Robot] from a Pinocchio model, with roles detected (see the module note).

    Parameters
    ----------
    model : pinocchio.Model
        Changed in place: unbounded position limits become ±π (vector-space models).
    name : str
    source : pathlib.Path or None
        The file the model came from.
    semantic : SemanticInfo
        Groups, end-effector link and named states (an SRDF's).
    base_joints : sequence of str, optional
        Overrides the ``base`` group.
    roles : dict, optional
        Frame roles to override (keys of [`FrameRoles`][inertial_dr.robots.robot.FrameRoles]).
    nominal_q : numpy.ndarray, shape (nq,), optional
        Replaces the SRDF's ``nominal`` state.
    assembly : Assembly, optional
        How a catalog arm was built.

    Returns
    -------
    Robot

    Raises
    ------
    UnknownFrameError
        Unknown base or arm joints, or a role that names no frame.
    URDFError
        Unknown role names, no link to serve as the tool, or an unusable nominal state.
    ShapeError
        ``nominal_q`` not of shape (nq,).
    """
    _finite_limits(model)
    frames = {model.frames[f].name: f for f in range(model.nframes)}
    _report_frame_aliases(model, frames)
    joint_names = [model.names[j] for j in range(1, model.njoints)]
    base = tuple(semantic.groups.get("base", ()) if base_joints is None else base_joints)
    unknown = [j for j in base if j not in joint_names]
    if unknown:
        raise UnknownFrameError(f"unknown base joints {unknown}; joints: {joint_names}")
    arm = tuple(semantic.groups.get("arm", ())) or tuple(
        j for j in joint_names if j not in base and model.joints[model.getJointId(j)].nv > 0)
    unknown = [j for j in arm if j not in joint_names]
    if unknown:
        raise UnknownFrameError(f"unknown arm joints {unknown}; joints: {joint_names}")
    given = dict(roles or {})
    unknown_roles = set(given) - set(FrameRoles.__dataclass_fields__)
    if unknown_roles:
        raise URDFError(f"unknown frame roles {sorted(unknown_roles)}; roles: {list(FrameRoles.__dataclass_fields__)}")

    first_arm, last_arm = model.getJointId(arm[0]), model.getJointId(arm[-1])
    # the root link, when it is fixed to the universe (a model built in code may have none)
    world = model.frames[1].name if model.nframes > 1 and model.frames[1].parentJoint == 0 else "universe"
    arm_root = next(n for n, f in frames.items() if f == _parent_body_frame(model, first_arm))
    mount = arm_root if not base else next(
        n for n, f in frames.items() if f == _joint_body_frame(model, model.getJointId(base[-1])))
    tool = semantic.end_effector_link or _deepest_link_after(model, frames, last_arm)
    wrist, wrist_frame = None, tool  # fewer than three arm joints: no wrist
    if len(arm) >= 3:
        centre, miss, forearm_id, offset = fit_wrist_centre(model, arm[-3:])
        wrist_frame = given.get("wrist_centre") or wrist_centre_frame(model, forearm_id, centre, frames, arm[-3:])
        forearm = next(n for n, f in frames.items() if f == _joint_body_frame(model, forearm_id))
    detected = {"world": world, "mount": mount, "arm_root": arm_root, "wrist_centre": wrist_frame, "tool": tool}
    detected.update(given)
    for role, frame in detected.items():
        if frame not in frames:
            raise UnknownFrameError(f"frame role {role} = {frame!r} is not a frame of {name}")
    # prefer the short aliases ("3", "E") where the model has them
    short = {v: k for k, v in frames.items() if len(k) < len(model.frames[v].name)}
    roles_ = FrameRoles(**{r: short.get(frames[f], f) for r, f in detected.items()})
    if len(arm) >= 3:
        wrist = WristGeometry(joints=tuple(arm[-3:]), miss_distance_m=miss,
                              forearm_frame=short.get(frames[forearm], forearm), centre_in_forearm=centre,
                              axes_offset_m=offset)

    nominal = pin.neutral(model) if nominal_q is None else check_vector(nominal_q, model.nq, "nominal_q")
    state = {} if nominal_q is not None else semantic.states.get("nominal", {})
    for joint, value in state.items():
        if joint not in joint_names:
            raise URDFError(f"{name}: nominal state names unknown joint {joint!r}")
        jm = model.joints[model.getJointId(joint)]
        if jm.nq != 1:
            raise URDFError(f"{name}: nominal state of multi-coordinate joint {joint!r} is not supported")
        nominal[jm.idx_q] = value
    return Robot(model=model, name=name, source=source, frames=frames, roles=roles_, base_joints=base,
                 arm_joints=arm, base_v=velocity_indices(model, base), arm_v=velocity_indices(model, arm),
                 base_q=configuration_indices(model, base), arm_q=configuration_indices(model, arm),
                 nominal_q=nominal, wrist=wrist, data=model.createData(), assembly=assembly)


def _joint_body_frame(model: pin.Model, joint_id: int) -> int:
    """The BODY frame of the link a joint moves (its child link)."""
    for f in range(model.nframes):
        fr = model.frames[f]
        if fr.parentJoint == joint_id and fr.type == pin.FrameType.BODY:
            return f
    return 0


def _parent_body_frame(model: pin.Model, joint_id: int) -> int:
    """The BODY frame of the link a joint is attached to (its parent link)."""
    return model.frames[model.getFrameId(model.names[joint_id], pin.FrameType.JOINT)].parentFrame


def with_roles(robot: Robot, **roles) -> Robot:
    """``robot`` with some frame roles replaced.

    Parameters
    ----------
    robot : Robot
    **roles
        Role names (fields of [`FrameRoles`][inertial_dr.robots.robot.FrameRoles]) and their frames.

    Returns
    -------
    Robot

    Raises
    ------
    UnknownFrameError
        A frame that is not one of the robot's.
    """
    for role, frame in roles.items():
        robot.frame_id(frame)
    return replace(robot, roles=replace(robot.roles, **roles))

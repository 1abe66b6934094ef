"""Reading a URDF into a Pinocchio model: structure checks urdfdom would reject without saying
why, physical consistency ([`inertial_dr.robots.consistency`][inertial_dr.robots.consistency]), and reflected rotor inertia
(Jm·G²) from ``<transmission>`` elements as armature."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pinocchio as pin

from inertial_dr.core.errors import ModelFileNotFoundError, URDFError
from inertial_dr.core.inputs import read_input_text
from inertial_dr.robots.consistency import check_physical_consistency

#: A model of more movable joints, or more joints of any kind, is refused before Pinocchio
#: builds it (the robot's analyses grow faster than the square of its size).
MAX_MOVABLE_JOINTS = 64
MAX_JOINTS = 1024


def _check_size(root: ET.Element, urdf_path: Path) -> None:
    """Refuse a model past [`MAX_MOVABLE_JOINTS`][inertial_dr.robots.urdf.MAX_MOVABLE_JOINTS] movable joints or `MAX_JOINTS` joints."""
    joints = root.findall("joint")
    movable = sum(j.get("type") != "fixed" for j in joints)
    if movable > MAX_MOVABLE_JOINTS:
        raise URDFError(f"{urdf_path} has {movable} movable joints; a model may have at most {MAX_MOVABLE_JOINTS}")
    if len(joints) > MAX_JOINTS:
        raise URDFError(f"{urdf_path} has {len(joints)} joints; a model may have at most {MAX_JOINTS}")


def _check_structure(root: ET.Element, urdf_path: Path) -> None:
    """Refuse what urdfdom would reject with a message that does not say why."""
    if root.tag != "robot":
        raise URDFError(f"{urdf_path}: expected a <robot> root element, got <{root.tag}>")
    links = {link.get("name") for link in root.findall("link")}
    if not links:
        raise URDFError(f"{urdf_path}: <robot> has no <link> elements")
    for joint in root.findall("joint"):
        for role in ("parent", "child"):
            element = joint.find(role)
            name = None if element is None else element.get("link")
            if name not in links:
                raise URDFError(
                    f"{urdf_path}: joint {joint.get('name')!r} references missing {role} link "
                    f"{name!r}; links: {', '.join(sorted(links))}"
                )


def check_mesh_paths(urdf_path: str | Path, package_dirs) -> None:
    """Refuse a URDF whose meshes resolve outside its folder and the package folders given,
    before any mesh file is opened (a ``../../etc/passwd``, an absolute path, a ``file://`` URL).

    Parameters
    ----------
    urdf_path : str or pathlib.Path
        The URDF file.
    package_dirs : sequence of str or pathlib.Path
        The folders ``package://NAME/...`` resolves in (``DIR/NAME/...``), as given to Pinocchio.

    Raises
    ------
    URDFError
        A mesh resolves (symbolic links followed) outside the URDF's folder and ``package_dirs``,
        or the file is not readable XML.
    """
    urdf_path = Path(urdf_path)
    text = read_input_text(urdf_path, "URDF", missing=ModelFileNotFoundError, error=URDFError)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise URDFError(f"{urdf_path} is not well-formed XML: {exc}") from None
    folders = [Path(d) for d in package_dirs]
    allowed = [urdf_path.parent.resolve(), *(d.resolve() for d in folders)]
    for link in root.iter("link"):
        for mesh in link.iter("mesh"):
            name = mesh.get("filename") or ""
            if name.startswith("package://"):
                targets = [d / name.removeprefix("package://") for d in folders]  # wherever Pinocchio may look
            else:
                target = Path(name.removeprefix("file://"))
                targets = [target if target.is_absolute() else urdf_path.parent / target]
            for target in (t.resolve() for t in targets):
                if not any(target.is_relative_to(a) for a in allowed):
                    raise URDFError(f"{urdf_path}: the mesh {name} of link {link.get('name')!r} resolves to {target}, "
                                    f"outside the URDF's folder {urdf_path.parent}")


def _read_armature(root: ET.Element) -> dict[str, float]:
    """Reflected rotor inertia Jm·G² per joint from ``<transmission>`` elements.

    Each actuator may carry ``<mechanicalReduction>`` (G) and ``<motorInertia>`` (Jm);
    transmissions without a motor inertia contribute nothing.
    """
    armature = {}
    for tr in root.iter("transmission"):
        joint = tr.find("joint")
        actuator = tr.find("actuator")
        if joint is None or actuator is None:
            continue
        jm = actuator.findtext("motorInertia")
        if jm is None:
            continue
        try:
            gear = float(actuator.findtext("mechanicalReduction") or 1.0)
            armature[joint.get("name")] = float(jm) * gear**2
        except ValueError:
            raise URDFError(f"transmission of joint {joint.get('name')!r}: motorInertia and "
                            "mechanicalReduction must be numbers") from None
    return armature


def read_urdf(path: str | Path) -> tuple[pin.Model, ET.Element]:
    """The Pinocchio model of a URDF file (armature applied) and its XML root.

    Parameters
    ----------
    path : str or pathlib.Path

    Returns
    -------
    model : pinocchio.Model
    root : xml.etree.ElementTree.Element

    Raises
    ------
    ModelFileNotFoundError
        No such file.
    URDFError
        Not UTF-8 text or too large ([`inertial_dr.core.inputs`][inertial_dr.core.inputs]), malformed XML, more joints
        than [`MAX_MOVABLE_JOINTS`][inertial_dr.robots.urdf.MAX_MOVABLE_JOINTS] / `MAX_JOINTS`, a structure urdfdom would reject,
        physically inconsistent inertias, bad transmissions, a model Pinocchio refuses, or no
        movable joint.
    """
    urdf_path = Path(path)
    if not urdf_path.is_file():
        raise ModelFileNotFoundError(f"URDF file not found: {urdf_path}")
    text = read_input_text(urdf_path, "URDF", missing=ModelFileNotFoundError, error=URDFError)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise URDFError(f"{urdf_path} is not well-formed XML: {exc}") from None
    _check_size(root, urdf_path)
    _check_structure(root, urdf_path)
    check_physical_consistency(root, urdf_path)
    armature = _read_armature(root)
    try:
        model = pin.buildModelFromXML(text)
    except (RuntimeError, ValueError) as exc:
        raise URDFError(f"{urdf_path} is not a valid URDF for Pinocchio: {exc}") from None
    if model.nv == 0:
        raise URDFError(f"{urdf_path} has no movable joints")
    joint_names = [model.names[j] for j in range(1, model.njoints)]
    for name, value in armature.items():
        if name not in joint_names:
            raise URDFError(f"transmission names unknown joint {name!r}")
        model.armature[model.joints[model.getJointId(name)].idx_v] = value
    return model, root

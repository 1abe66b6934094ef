"""Load a URDF into Pinocchio as a :class:`Robot`: the model, named frames and joint groups."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from inertial_dr.core.checks import check_vector
from inertial_dr.core.errors import ModelFileNotFoundError, UnknownFrameError, URDFError
from inertial_dr.studies.cirsse130.cart_puma import ARM_JOINTS, FRAME_NAMES, PLATFORM_JOINTS


def default_urdf_path() -> Path:
    """The bundled cart + PUMA model (a copy of ``urdf/cart_puma.urdf`` shipped as package data)."""
    return Path(str(resources.files("inertial_dr.data").joinpath("cart_puma.urdf")))


@dataclass(frozen=True)
class Robot:
    """A Pinocchio model plus the names the toolkit needs.

    ``frames`` maps every usable frame name to its Pinocchio frame id. For the
    bundled model the report's names ``"0"``–``"9"`` and ``"E"`` are included.
    ``platform_v`` and ``arm_v`` are velocity indices of the two joint groups.
    """

    model: pin.Model
    urdf_path: Path
    frames: dict[str, int]
    platform_joints: tuple[str, ...]
    arm_joints: tuple[str, ...]
    platform_v: np.ndarray
    arm_v: np.ndarray
    data: pin.Data = field(repr=False, compare=False)
    #: derived, per-model lookups (e.g. the columns of J_i_j_in_k per reference frame)
    cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    @property
    def is_cart_puma(self) -> bool:
        """True when the report's frame names 0–9, E are available."""
        return all(name in self.frames for name in FRAME_NAMES)

    def frame_id(self, frame: str | int) -> int:
        """Pinocchio frame id of a frame given as ``"E"``, ``6``, ``"6"`` or a URDF link name."""
        key = str(frame)
        try:
            return self.frames[key]
        except KeyError:
            valid = ", ".join(sorted(self.frames, key=_frame_sort_key))
            raise UnknownFrameError(f"unknown frame {frame!r}; valid frames: {valid}") from None

    def check_q(self, q, name: str = "q") -> np.ndarray:
        """``q`` as a float array of shape (nq,), or a clear error."""
        return check_vector(q, self.nq, name)

    def check_v(self, v, name: str = "v") -> np.ndarray:
        return check_vector(v, self.nv, name)

    @property
    def lower_limits(self) -> np.ndarray:
        return np.asarray(self.model.lowerPositionLimit)

    @property
    def upper_limits(self) -> np.ndarray:
        return np.asarray(self.model.upperPositionLimit)

    @property
    def effort_limits(self) -> np.ndarray:
        return np.asarray(self.model.effortLimit)

    def neutral(self) -> np.ndarray:
        return pin.neutral(self.model)

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """Uniform within the joint limits (seeded by the caller's generator)."""
        return rng.uniform(self.lower_limits, self.upper_limits)


def _frame_sort_key(name: str):
    return (0, int(name)) if name.isdigit() else (1 if name == "E" else 2, name)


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


def load_robot(
    path: str | Path | None = None,
    platform_joints: tuple[str, ...] | None = None,
) -> Robot:
    """Load a URDF (default: the bundled cart + PUMA) into a :class:`Robot`.

    For the bundled model the platform group is joints 1–3 and the arm group joints
    4–9. For any other URDF, ``platform_joints`` names the joints of the moving base
    (default: none) and every other actuated joint belongs to the arm.
    """
    urdf_path = default_urdf_path() if path is None else Path(path)
    if not urdf_path.is_file():
        raise ModelFileNotFoundError(f"URDF file not found: {urdf_path}")
    try:
        text = urdf_path.read_text()
        root = ET.fromstring(text)
    except (ET.ParseError, UnicodeDecodeError) as exc:
        raise URDFError(f"{urdf_path} is not well-formed XML: {exc}") from None
    _check_structure(root, urdf_path)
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

    frames = {model.frames[f].name: f for f in range(model.nframes)}
    if all(f"link_{n}" in frames for n in FRAME_NAMES) and platform_joints is None:
        for n in FRAME_NAMES:
            frames[n] = frames[f"link_{n}"]
        platform = PLATFORM_JOINTS
    else:
        platform = tuple(platform_joints or ())
    unknown = [j for j in platform if j not in joint_names]
    if unknown:
        raise UnknownFrameError(f"unknown platform joints {unknown}; joints: {joint_names}")
    arm = tuple(j for j in joint_names if j not in platform and model.joints[model.getJointId(j)].nv > 0)
    if platform == PLATFORM_JOINTS and arm != ARM_JOINTS:
        raise URDFError(f"expected arm joints {ARM_JOINTS}, found {arm}")

    def v_indices(names):
        idx = [model.joints[model.getJointId(n)].idx_v + k for n in names for k in range(model.joints[model.getJointId(n)].nv)]
        return np.array(idx, dtype=int)

    # Unbounded URDF limits come through as ±inf or ±max float; keep them finite for sampling.
    lo, hi = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    if model.nq == model.nv:
        model.lowerPositionLimit = np.where(np.isfinite(lo) & (lo > -1e10), lo, -math.pi)
        model.upperPositionLimit = np.where(np.isfinite(hi) & (hi < 1e10), hi, math.pi)

    return Robot(
        model=model,
        urdf_path=urdf_path,
        frames=frames,
        platform_joints=platform,
        arm_joints=arm,
        platform_v=v_indices(platform),
        arm_v=v_indices(arm),
        data=model.createData(),
    )

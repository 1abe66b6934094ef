"""A ship's deck as six base joints: the mount model an arm rides on at sea.

The deck frame's pose in the world is ``T_0_deck = Trans(x, y, z) · Rz(ψ) · Ry(θ) · Rx(φ)``: three
prismatic joints (x, y, z, m) and three revolute ones (yaw ψ, pitch θ, roll φ, rad), in that
order along the chain, so the rotation is the Z-Y-X (yaw-pitch-roll) Euler product of ship motion
(x forward, y to port, z up). At q = 0 the deck frame is the world frame. The joints carry the
*deck point* (where the arm stands), not the ship's motion centre: the lever arm from the centre
is the base's business ([`inertial_dr.bases.ship.ShipBase`][inertial_dr.bases.ship.ShipBase]), so one mount model serves any
deck position.

The arm's root stands on a pedestal ``height_m`` above the deck frame (``Tz(height_m)``, z up).
The deck plate (a box under the deck frame) and the pedestal are drawn for the viewer. The links'
masses are placeholders: a prescribed base's own dynamics are never integrated.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots.mount import PEDESTAL_RADIUS_M, append_arm

#: The deck's joints, root first: surge-, sway-, heave-direction translations of the deck point,
#: then yaw, pitch and roll.
DECK_JOINTS = ("deck_x", "deck_y", "deck_z", "deck_yaw", "deck_pitch", "deck_roll")
#: The frame the arm is mounted on (z up at rest).
DECK_FRAME = "deck"
#: The drawn deck plate: length, breadth, thickness (m).
DECK_PLATE_M = (3.0, 2.0, 0.1)
#: Joint ranges: ±50 m of deck travel, ±60° roll and pitch, ±180° yaw (far beyond any sea state;
#: they only bound the run's divergence check).
_LIMITS = ((-50.0, 50.0),) * 3 + ((-np.pi, np.pi), (-np.pi / 3, np.pi / 3), (-np.pi / 3, np.pi / 3))
_JOINT_MODELS = (pin.JointModelPX, pin.JointModelPY, pin.JointModelPZ, pin.JointModelRZ, pin.JointModelRY,
                 pin.JointModelRX)


def deck_model() -> pin.Model:
    """The six deck joints alone, ending in the [`DECK_FRAME`][inertial_dr.robots.deck.DECK_FRAME] body.

    Returns
    -------
    pinocchio.Model
        nq = nv = 6, joints [`DECK_JOINTS`][inertial_dr.robots.deck.DECK_JOINTS]; the deck body is a 1 t plate, the other links
        1 kg points.
    """
    model = pin.Model()
    parent = 0
    for name, joint, (lo, hi) in zip(DECK_JOINTS, _JOINT_MODELS, _LIMITS):
        parent = model.addJoint(parent, joint(), pin.SE3.Identity(), name, np.array([1e9]), np.array([1e3]),
                                np.array([lo]), np.array([hi]))
        inertia = pin.Inertia.FromBox(1000.0, *DECK_PLATE_M) if name == DECK_JOINTS[-1] else \
            pin.Inertia(1.0, np.zeros(3), np.eye(3) * 1e-3)
        model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
    model.addBodyFrame(DECK_FRAME, parent, pin.SE3.Identity(), 0)
    return model


def deck_plate(model: pin.Model) -> pin.GeometryObject:
    """The deck plate, a box whose top face lies 2 mm under the deck frame's xy plane (not on it, so
    a base standing on the deck is drawn without coincident faces), for the viewer.

    Parameters
    ----------
    model : pinocchio.Model
        A model with the [`DECK_FRAME`][inertial_dr.robots.deck.DECK_FRAME] frame.

    Returns
    -------
    pinocchio.GeometryObject
        Named ``"deck_plate"``.
    """
    import coal

    frame = model.getFrameId(DECK_FRAME)
    plate = pin.GeometryObject("deck_plate", model.frames[frame].parentJoint, frame,
                               model.frames[frame].placement * pin.SE3(np.eye(3), np.array([0, 0, -DECK_PLATE_M[2] / 2 - 0.002])),
                               coal.Box(*DECK_PLATE_M))
    plate.meshColor = np.array([0.55, 0.55, 0.50, 1.0])
    return plate


def with_deck_plate(robot, visual: pin.GeometryModel) -> pin.GeometryModel:
    """``visual`` with the deck plate added when ``robot`` stands on the deck and it has none (the
    bundled PUMA's visuals come from its URDF, which has no deck).

    Parameters
    ----------
    robot : Robot
    visual : pinocchio.GeometryModel
        Changed in place.

    Returns
    -------
    pinocchio.GeometryModel
        ``visual``.
    """
    if tuple(robot.base_joints) == DECK_JOINTS and not visual.existGeometryName("deck_plate"):
        visual.addGeometryObject(deck_plate(robot.model))
    return visual


def _deck_visual(model: pin.Model, height_m: float) -> pin.GeometryModel:
    """The deck plate under the deck frame and the pedestal up to the arm's root."""
    import coal

    frame = model.getFrameId(DECK_FRAME)
    joint = model.frames[frame].parentJoint
    visual = pin.GeometryModel()
    visual.addGeometryObject(deck_plate(model))
    if height_m > 0:
        pedestal = pin.GeometryObject("pedestal", joint, frame, pin.SE3(np.eye(3), np.array([0, 0, height_m / 2])),
                                      coal.Cylinder(PEDESTAL_RADIUS_M, height_m))
        pedestal.meshColor = np.array([0.20, 0.40, 0.70, 1.0])
        visual.addGeometryObject(pedestal)
    return visual


def mount_on_deck(arm_model: pin.Model, height_m: float, arm_visual: pin.GeometryModel | None = None):
    """The deck with ``arm_model`` standing ``height_m`` above it (``arms.MOUNTS["ship"]``).

    Parameters
    ----------
    arm_model : pinocchio.Model
        The fixed-base arm (its root frame z up).
    height_m : float
        Pedestal height above the deck frame, m (0 for the bundled PUMA, whose locked cart is
        its pedestal).
    arm_visual : pinocchio.GeometryModel, optional
        The arm's visual geometry.

    Returns
    -------
    model : pinocchio.Model
    visual : pinocchio.GeometryModel or None
        The deck plate, pedestal and arm, when ``arm_visual`` is given.
    """
    deck = deck_model()
    deck_visual = None if arm_visual is None else _deck_visual(deck, height_m)
    placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, height_m]))
    return append_arm(deck, DECK_FRAME, placement, arm_model, deck_visual, arm_visual)


def check_on_deck(robot, what: str) -> None:
    """Refuse a robot that is not on the deck mount.

    Parameters
    ----------
    robot : Robot
    what : str
        The base that needs it, for the message (``"a ship base"``).

    Raises
    ------
    ConfigurationError
        ``robot``'s base joints are not [`DECK_JOINTS`][inertial_dr.robots.deck.DECK_JOINTS].
    """
    if tuple(robot.base_joints) != DECK_JOINTS:
        raise ConfigurationError(f"{what} needs the deck mount (load_robot(..., base=\"ship\")); "
                                 f"{robot.name} has base joints {list(robot.base_joints)}")

"""Mounting an arm on a spacecraft: an unactuated free-flyer root joint (``pin.JointModelFreeFlyer``)
carrying a rigid bus, the arm's root fixed on the bus's top face.

The bus is a uniform box ([`SpacecraftBody`][inertial_dr.robots.spacecraft.SpacecraftBody]). The default, [`ETS_VII`][inertial_dr.robots.spacecraft.ETS_VII], has the mass of
the chaser satellite of NASDA's ETS-VII (Hikoboshi, 2,540 kg: M. Oda, "Summary of NASDA's ETS-VII
robot satellite mission", J. Robotics and Mechatronics 12(4), 2000), the first free-flying
satellite to carry a robot arm; its bus is taken as a 2 m cube, an assumption of ours (no inertia
is published there), giving ≈ 1,690 kg·m² about each axis: ``load_robot(ARM, base="spacecraft")``.
[`MICROSAT`][inertial_dr.robots.spacecraft.MICROSAT] (``base="microsat"``) is a light bus (60 kg, 0.6 m cube, assumed) on which a
catalog arm's reaction is large. [`with_inertia`][inertial_dr.robots.spacecraft.with_inertia] sets another mass and inertia.

The arm's root sits on the top face (+z) at its +x edge, ``height_m`` up on a pedestal, so the
nominal tool, held out along +x, is clear of the bus. The base joint's configuration is
[x, y, z, qx, qy, qz, qw] (the bus pose in the inertial frame), its velocity the bus's twist
[v; ω] in bus coordinates (Pinocchio's free-flyer convention).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import partial

import numpy as np
import pinocchio as pin

from inertial_dr.core.checks import check_number, check_vector
from inertial_dr.core.errors import ConfigurationError, ShapeError
from inertial_dr.robots.mount import PEDESTAL_RADIUS_M, append_arm
from inertial_dr.robots.robot import Robot

#: The free-flyer root joint (the base joint of a spacecraft-mounted arm) and the bus's frame.
SPACECRAFT_JOINT = "spacecraft"
#: The bus's frame (the free-flyer joint's child).
BUS_FRAME = "bus"


#: The heaviest bus, kg: twice the ISS (about 420 t), the heaviest spacecraft built. The arm's
#: momentum (a few kg·m/s) must stay well above the rounding of the bus's: on a 1e30 kg bus the
#: momentum drift reads 4e13 of the arm's, on 1e6 kg 2e-15.
MAX_BUS_MASS_KG = 1e6


def check_bus_mass(value, name: str = "mass_kg") -> float:
    """A bus mass, kg: a finite number in (0, [`MAX_BUS_MASS_KG`][inertial_dr.robots.spacecraft.MAX_BUS_MASS_KG]].

    Parameters
    ----------
    value : object
        The input.
    name : str
        Its name, for the error message.

    Returns
    -------
    float

    Raises
    ------
    ConfigurationError
        Not a number, not positive, or heavier than [`MAX_BUS_MASS_KG`][inertial_dr.robots.spacecraft.MAX_BUS_MASS_KG].
    """
    mass = check_number(value, name, positive=True)
    if mass > MAX_BUS_MASS_KG:
        raise ConfigurationError(f"{name} must be <= {MAX_BUS_MASS_KG:g} kg (twice the ISS, the heaviest spacecraft; "
                                 f"the arm's momentum drowns in the rounding of a far heavier bus), got {mass:g}")
    return mass


@dataclass(frozen=True)
class SpacecraftBody:
    """A spacecraft bus: a uniform box.

    Parameters
    ----------
    mass_kg : float
        Bus mass, kg (> 0, at most [`MAX_BUS_MASS_KG`][inertial_dr.robots.spacecraft.MAX_BUS_MASS_KG]).
    size_m : array_like, shape (3,)
        Box edges along the bus's x, y, z, m (> 0).
    source : str
        Where the numbers come from.

    Raises
    ------
    ConfigurationError
        A non-positive mass or edge.
    """

    mass_kg: float
    size_m: tuple[float, float, float]
    source: str = ""

    def __post_init__(self):
        object.__setattr__(self, "mass_kg", check_bus_mass(self.mass_kg))
        try:
            size = check_vector(self.size_m, 3, "size_m")
        except ShapeError as exc:
            raise ConfigurationError(str(exc)) from None
        if np.any(size <= 0):
            raise ConfigurationError(f"size_m must be positive edges (m), got {size.tolist()}")
        object.__setattr__(self, "size_m", tuple(float(s) for s in size))

    def inertia(self) -> pin.Inertia:
        """The bus's spatial inertia about its centre (the free-flyer joint's origin).

        Returns
        -------
        pinocchio.Inertia
        """
        return pin.Inertia.FromBox(self.mass_kg, *self.size_m)

    def describe(self) -> dict:
        """The body as plain data.

        Returns
        -------
        dict
            ``mass_kg``, ``size_m``, ``source``.
        """
        return {"mass_kg": self.mass_kg, "size_m": list(self.size_m), "source": self.source}


#: The ETS-VII chaser: 2540 kg (Oda 2000) on an assumed 2 m cubic bus.
ETS_VII = SpacecraftBody(2540.0, (2.0, 2.0, 2.0), "ETS-VII chaser mass (Oda 2000); 2 m cubic bus assumed")
#: A light bus, assumed: 60 kg, a 0.6 m cube.
MICROSAT = SpacecraftBody(60.0, (0.6, 0.6, 0.6), "a light bus, assumed (60 kg, 0.6 m cube)")
#: The buses by the base name ``load_robot(..., base=NAME)`` takes (``arms.MOUNTS``).
BODIES = {"spacecraft": ETS_VII, "microsat": MICROSAT}


def arm_root_placement(body: SpacecraftBody, height_m: float) -> pin.SE3:
    """``T_bus_root``: the arm's root on the top face's +x edge, ``height_m`` up.

    Parameters
    ----------
    body : SpacecraftBody
    height_m : float
        Pedestal height, m.

    Returns
    -------
    pinocchio.SE3
    """
    sx, _, sz = body.size_m
    return pin.SE3(np.eye(3), np.array([sx / 2, 0.0, sz / 2 + height_m]))


def spacecraft_model(body: SpacecraftBody = ETS_VII, with_visual: bool = False):
    """The bus alone on a free-flyer root joint, in zero gravity.

    Parameters
    ----------
    body : SpacecraftBody
    with_visual : bool
        Also build its visual geometry (a box).

    Returns
    -------
    model : pinocchio.Model
    visual : pinocchio.GeometryModel or None
    """
    model = pin.Model()
    model.gravity = pin.Motion.Zero()
    j = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), SPACECRAFT_JOINT)
    model.appendBodyToJoint(j, body.inertia(), pin.SE3.Identity())
    model.addBodyFrame(BUS_FRAME, j, pin.SE3.Identity(), 0)
    if not with_visual:
        return model, None
    visual = pin.GeometryModel()
    visual.addGeometryObject(bus_geometry(model, body))
    return model, visual


def bus_geometry(model: pin.Model, body: SpacecraftBody) -> pin.GeometryObject:
    """The bus drawn: a box named ``bus_box`` on the bus frame.

    Parameters
    ----------
    model : pinocchio.Model
        Has the frame [`BUS_FRAME`][inertial_dr.robots.spacecraft.BUS_FRAME].
    body : SpacecraftBody

    Returns
    -------
    pinocchio.GeometryObject
    """
    import coal

    frame = model.getFrameId(BUS_FRAME)
    box = pin.GeometryObject("bus_box", model.frames[frame].parentJoint, frame, pin.SE3.Identity(),
                             coal.Box(*body.size_m))
    box.meshColor = np.array([0.80, 0.65, 0.20, 1.0])  # gold foil
    return box


def with_bus_geometry(robot: Robot, visual: pin.GeometryModel) -> pin.GeometryModel:
    """``visual`` with the bus's box added when ``robot`` rides a spacecraft bus and it has none
    (the bundled PUMA's visuals come from its URDF, which has no bus).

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
    if robot.base_joints == (SPACECRAFT_JOINT,) and robot.name.split("_", 1)[0] in BODIES \
            and not visual.existGeometryName("bus_box"):
        visual.addGeometryObject(bus_geometry(robot.model, bus_body(robot)))
    return visual


def mount_on_spacecraft(arm_model: pin.Model, height_m: float, arm_visual: pin.GeometryModel | None = None,
                        body: SpacecraftBody = ETS_VII):
    """A spacecraft bus carrying ``arm_model`` ([`append_arm`][inertial_dr.robots.mount.append_arm]; the
    visual models too, the bus a box, when ``arm_visual`` is given). The mount function of
    ``arms.MOUNTS["spacecraft"]``.

    Parameters
    ----------
    arm_model : pinocchio.Model
        The fixed-base arm.
    height_m : float
        Pedestal height between the bus's top face and the arm's root, m.
    arm_visual : pinocchio.GeometryModel, optional
        The arm's visual geometry.
    body : SpacecraftBody
        The bus (default [`ETS_VII`][inertial_dr.robots.spacecraft.ETS_VII]).

    Returns
    -------
    model : pinocchio.Model
        Zero gravity.
    visual : pinocchio.GeometryModel or None
    """
    bus, bus_visual = spacecraft_model(body, arm_visual is not None)
    placement = arm_root_placement(body, height_m)
    model, visual = append_arm(bus, BUS_FRAME, placement, arm_model, bus_visual, arm_visual)
    model.gravity = pin.Motion.Zero()
    if visual is not None and height_m > 0:
        import coal

        frame = model.getFrameId(BUS_FRAME)
        middle = placement * pin.SE3(np.eye(3), np.array([0.0, 0.0, -height_m / 2]))
        post = pin.GeometryObject("pedestal", model.frames[frame].parentJoint, frame, middle,
                                  coal.Cylinder(PEDESTAL_RADIUS_M, height_m))
        post.meshColor = np.array([0.20, 0.40, 0.70, 1.0])
        visual.addGeometryObject(post)
    return model, visual


def with_inertia(robot: Robot, mass_kg: float, inertia_kgm2) -> Robot:
    """``robot`` (an arm on a spacecraft bus) with the bus's mass and inertia replaced, its
    geometry (the box drawn, where the arm sits) kept; the arm's root link, merged into the bus's
    joint when the arm was appended, is kept too.

    Parameters
    ----------
    robot : Robot
        Its base joint is [`SPACECRAFT_JOINT`][inertial_dr.robots.spacecraft.SPACECRAFT_JOINT], loaded with ``base="spacecraft"`` or
        ``base="microsat"``.
    mass_kg : float
        The bus's mass, kg (> 0).
    inertia_kgm2 : array_like, shape (3,) or (3, 3)
        Its inertia about its centre in bus axes (principal moments, or the full symmetric
        matrix), kg·m².

    Returns
    -------
    Robot
        A copy on its own model.

    Raises
    ------
    ConfigurationError
        ``robot`` is not on a spacecraft, a non-positive mass, or an inertia that is not
        symmetric positive definite.
    """
    bus_body(robot)  # refuses a robot on no bus
    mass = check_bus_mass(mass_kg)
    I = np.asarray(inertia_kgm2, dtype=float)
    I = np.diag(I) if I.shape == (3,) else I
    if I.shape != (3, 3) or not np.all(np.isfinite(I)) or not np.allclose(I, I.T) or np.linalg.eigvalsh(I).min() <= 0:
        raise ConfigurationError(f"inertia_kgm2 must be 3 positive moments or a symmetric positive definite 3×3 "
                                 f"matrix (kg·m²), got {np.asarray(inertia_kgm2).tolist()}")
    model = pin.Model(robot.model)
    j = model.getJointId(SPACECRAFT_JOINT)
    new = pin.Inertia(mass, np.zeros(3), I)
    model.inertias[j] = model.inertias[j] - bus_inertia(robot) + new
    return replace(robot, model=model, data=model.createData(), cache={"bus_inertia": new})


def bus_inertia(robot: Robot) -> pin.Inertia:
    """The bus's own spatial inertia (without the arm's root link merged into its joint).

    Parameters
    ----------
    robot : Robot
        An arm on a spacecraft bus.

    Returns
    -------
    pinocchio.Inertia
    """
    return robot.cache.get("bus_inertia") or bus_body(robot).inertia()


def bus_body(robot: Robot) -> SpacecraftBody:
    """The bus (of [`BODIES`][inertial_dr.robots.spacecraft.BODIES]) a robot was mounted on: its geometry, and its mass and inertia
    unless [`with_inertia`][inertial_dr.robots.spacecraft.with_inertia] changed them.

    Parameters
    ----------
    robot : Robot
        An arm on a spacecraft bus (named ``"<bus>_<arm>"``, as ``load_robot`` names it).

    Returns
    -------
    SpacecraftBody

    Raises
    ------
    ConfigurationError
        ``robot`` is not on a spacecraft bus.
    """
    bus = robot.name.split("_", 1)[0]
    if robot.base_joints != (SPACECRAFT_JOINT,) or bus not in BODIES:
        raise ConfigurationError(f"{robot.name} is not an arm on a spacecraft bus (bases {list(BODIES)})")
    return BODIES[bus]


#: ``arms.MOUNTS`` entries: base name → (mount function, base joints).
SPACECRAFT_MOUNTS = {name: (partial(mount_on_spacecraft, body=body), (SPACECRAFT_JOINT,)) for name, body in BODIES.items()}

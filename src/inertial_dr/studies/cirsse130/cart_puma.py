"""Table 2.1 of the report (modified DH), the AKB inertial parameters, and the
MDH → URDF generator that produces ``urdf/cart_puma.urdf``.

Modified DH (Craig): ``T_{i-1,i} = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``.
Each URDF link ``link_i`` *is* the report's frame i, so Pinocchio frame placements
and Jacobians map one-to-one onto the report's notation.

Platform inertials are not in the report; the values below are our documented
choice for a heavy cart on a 12 ft track (see docs/model.md, "The model").
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from importlib import resources

import numpy as np

DEG = math.pi / 180.0


@dataclass(frozen=True)
class MDHRow:
    """One row of an MDH table. Lengths in m, angles in rad."""

    alpha_prev: float
    a_prev: float
    d: float
    theta: float
    prismatic: bool = False


#: Table 2.1 (frames 1–3 platform: track, pan about vertical, tilt; 4–9 PUMA 560).
#: For the prismatic track joint d_1 = q_1; for revolute joints theta_i = q_i.
CART_PUMA_MDH: tuple[MDHRow, ...] = (
    MDHRow(-90 * DEG, 0.32000, 0.0, 0.0, prismatic=True),
    MDHRow(90 * DEG, 0.00000, 0.54400, 0.0),
    MDHRow(-90 * DEG, 0.00000, 0.00000, 0.0),
    MDHRow(90 * DEG, 0.00000, 0.82800, 0.0),
    MDHRow(-90 * DEG, 0.00000, 0.24300, 0.0),
    MDHRow(0 * DEG, 0.43182, -0.09391, 0.0),
    MDHRow(90 * DEG, -0.02031, 0.43300, 0.0),
    MDHRow(-90 * DEG, 0.00000, 0.00000, 0.0),
    MDHRow(90 * DEG, 0.00000, 0.00000, 0.0),
)

#: Tool transform ⁹T_E: origin of E between the gripper jaws, 23.9 cm along z_9 (Section 4.1.2).
TOOL_OFFSET_M = 0.239

#: The nominal pose of the reproduction (our choice; the report does not give one): platform at
#: η0 = 0 and the arm at θ = (4, −20, 160, 0, 40, 0) deg, gripper pointing down, away from all
#: three singularities. The end-effector then sits 0.69 m (X) and 0.20 m (Y) from the pan axis,
#: so a 10° pan sweeps it by ≈ 12 cm in Y and ≈ 4.5 cm in X, the magnitudes of Table 5.4.
NOMINAL_ETA0 = (0.0, 0.0, 0.0)
NOMINAL_THETA_DEG = (4.0, -20.0, 160.0, 0.0, 40.0, 0.0)

FRAME_NAMES: tuple[str, ...] = tuple(str(i) for i in range(10)) + ("E",)
PLATFORM_JOINTS: tuple[str, ...] = ("joint_1", "joint_2", "joint_3")
ARM_JOINTS: tuple[str, ...] = tuple(f"joint_{i}" for i in range(4, 10))

#: Joint limits. Track: 12 ft = 3.66 m, centred. Pan/tilt: our choice for the cart.
#: PUMA: the manufacturer's ranges as Corke's toolbox gives them for its standard-DH model
#: (mdl_puma560: ±160, −45..225, −225..45, −110..170, ±100, ±266 deg). Both conventions share
#: the zero pose, but the MDH axes of PUMA joints 2, 3 and 5 point the opposite way (+y where
#: standard DH has −y), so those ranges are mirrored here. Check: the arm stretches out at
#: q6 = +92.7° (Eq. 2.11), inside the mirrored elbow range, as a real PUMA does.
JOINT_LIMITS: tuple[tuple[float, float], ...] = (
    (-1.83, 1.83),
    (-180 * DEG, 180 * DEG),
    (-45 * DEG, 45 * DEG),
    (-160 * DEG, 160 * DEG),
    (-225 * DEG, 45 * DEG),
    (-45 * DEG, 225 * DEG),
    (-110 * DEG, 170 * DEG),
    (-100 * DEG, 100 * DEG),
    (-266 * DEG, 266 * DEG),
)

#: Actuator limits. Platform: our choice for the cart drives (N, N·m).
#: PUMA: peak joint torques commonly quoted for the PUMA 560 (N·m).
EFFORT_LIMITS: tuple[float, ...] = (20000.0, 5000.0, 5000.0, 97.6, 186.4, 89.4, 24.2, 20.1, 21.3)
VELOCITY_LIMITS: tuple[float, ...] = (1.0, 1.5, 1.5, 3.5, 3.5, 3.5, 5.0, 5.0, 5.0)


@dataclass(frozen=True)
class LinkInertial:
    """Mass, centre of mass and central inertia, all in the link's own MDH frame."""

    mass: float
    com: tuple[float, float, float]
    inertia_diag: tuple[float, float, float]


def _box_inertia(mass: float, sx: float, sy: float, sz: float) -> tuple[float, float, float]:
    return (
        mass * (sy**2 + sz**2) / 12.0,
        mass * (sx**2 + sz**2) / 12.0,
        mass * (sx**2 + sy**2) / 12.0,
    )


#: Platform links (our choice, documented in docs/model.md): a 450 kg carriage on the
#: track (frame 1: z_1 along the track, -y_1 up), a 120 kg pan turntable (frame 2,
#: z_2 vertical) and an 80 kg tilt head carrying the 0.828 m PUMA pedestal (frame 3,
#: pedestal along -y_3).
PLATFORM_INERTIALS: tuple[LinkInertial, ...] = (
    LinkInertial(450.0, (0.0, -0.20, 0.0), _box_inertia(450.0, 1.0, 0.4, 0.9)),
    LinkInertial(120.0, (0.0, 0.0, -0.10), _box_inertia(120.0, 0.7, 0.7, 0.2)),
    LinkInertial(80.0, (0.0, -0.40, 0.0), _box_inertia(80.0, 0.25, 0.8, 0.25)),
)


@dataclass(frozen=True)
class AKBLink:
    """One PUMA link of Armstrong, Khatib & Burdick (1986), MDH frame of the link."""

    inertial: LinkInertial
    motor_inertia: float  # Jm, kg·m²
    gear_ratio: float  # G (sign: motor direction)

    @property
    def reflected_inertia(self) -> float:
        """Rotor inertia reflected through the gearbox, Jm·G² (kg·m²)."""
        return self.motor_inertia * self.gear_ratio**2


def load_akb() -> tuple[AKBLink, ...]:
    """The six PUMA 560 links of AKB (1986), from the bundled CSV."""
    text = resources.files("inertial_dr.data").joinpath("puma560_akb.csv").read_text()
    links = []
    for row in csv.DictReader(text.splitlines()):
        f = {k: float(v) for k, v in row.items()}
        links.append(
            AKBLink(
                LinkInertial(
                    f["mass_kg"],
                    (f["com_x_m"], f["com_y_m"], f["com_z_m"]),
                    (f["Ixx_kgm2"], f["Iyy_kgm2"], f["Izz_kgm2"]),
                ),
                f["Jm_kgm2"],
                f["gear_ratio"],
            )
        )
    return tuple(links)


def mdh_transform(alpha_prev: float, a_prev: float, theta: float, d: float) -> np.ndarray:
    """``Rx(alpha) Tx(a) Rz(theta) Tz(d)`` as a 4×4 homogeneous matrix (plain numpy)."""
    ca, sa = math.cos(alpha_prev), math.sin(alpha_prev)
    ct, st = math.cos(theta), math.sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, a_prev],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def mdh_forward_kinematics(
    q: np.ndarray, table: tuple[MDHRow, ...] = CART_PUMA_MDH, tool_offset: float = TOOL_OFFSET_M
) -> list[np.ndarray]:
    """``[T_0_1, ..., T_0_n, T_0_E]`` from the MDH table alone (an oracle independent of Pinocchio)."""
    T = np.eye(4)
    poses = []
    for row, qi in zip(table, q):
        theta, d = (row.theta, row.d + qi) if row.prismatic else (row.theta + qi, row.d)
        T = T @ mdh_transform(row.alpha_prev, row.a_prev, theta, d)
        poses.append(T)
    tool = np.eye(4)
    tool[2, 3] = tool_offset
    poses.append(T @ tool)
    return poses


# --------------------------------------------------------------------------- URDF


def _fmt(x: float) -> str:
    """Shortest text that reads back as exactly the same float (so FK matches to 1e-15)."""
    x = float(x)
    return "0" if x == 0.0 else repr(x)


def _vec(v) -> str:
    return " ".join(_fmt(x) for x in v)


def _segment_visual(p: np.ndarray, radius: float, material: str) -> str:
    """A cylinder from the link origin to point ``p`` (link coordinates)."""
    length = math.hypot(*p)  # (not numpy's norm, whose last bit varies with its build)
    if length < 1e-6:
        return ""
    u = p / length
    # Rotation taking z to u, as roll-pitch-yaw: pitch about y, then yaw about z.
    pitch = math.acos(max(-1.0, min(1.0, u[2])))
    yaw = math.atan2(u[1], u[0])
    return (
        f'    <visual>\n      <origin xyz="{_vec(p / 2)}" rpy="0 {_fmt(pitch)} {_fmt(yaw)}"/>\n'
        f'      <geometry><cylinder radius="{_fmt(radius)}" length="{_fmt(length)}"/></geometry>\n'
        f'      <material name="{material}"/>\n    </visual>\n'
    )


def _joint_visual(radius: float, length: float, material: str) -> str:
    return (
        '    <visual>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <geometry><cylinder radius="{_fmt(radius)}" length="{_fmt(length)}"/></geometry>\n'
        f'      <material name="{material}"/>\n    </visual>\n'
    )


def _box_visual(xyz, size, material: str) -> str:
    return (
        f'    <visual>\n      <origin xyz="{_vec(xyz)}" rpy="0 0 0"/>\n'
        f'      <geometry><box size="{_vec(size)}"/></geometry>\n'
        f'      <material name="{material}"/>\n    </visual>\n'
    )


def _inertial(li: LinkInertial) -> str:
    ixx, iyy, izz = li.inertia_diag
    return (
        f'    <inertial>\n      <origin xyz="{_vec(li.com)}" rpy="0 0 0"/>\n'
        f'      <mass value="{_fmt(li.mass)}"/>\n'
        f'      <inertia ixx="{_fmt(ixx)}" ixy="0" ixz="0" iyy="{_fmt(iyy)}" iyz="0" izz="{_fmt(izz)}"/>\n'
        "    </inertial>\n"
    )


def _joint_origin(row: MDHRow) -> tuple[np.ndarray, float]:
    """URDF origin of an MDH joint: Rx(α)Tx(a)Tz(d) = Trans(a, -sα d, cα d) · Rx(α).

    For a prismatic joint d is the joint variable, so the fixed origin carries no d.
    """
    d = 0.0 if row.prismatic else row.d
    xyz = np.array([row.a_prev, -math.sin(row.alpha_prev) * d, math.cos(row.alpha_prev) * d])
    return xyz, row.alpha_prev


_MATERIALS = {
    "rail": "0.35 0.35 0.38 1",
    "cart": "0.20 0.40 0.70 1",
    "puma": "0.85 0.85 0.80 1",
    "joint": "0.15 0.15 0.15 1",
    "tool": "0.90 0.50 0.10 1",
}


def _urdf_head(comment: str, robot: str, materials) -> list[str]:
    """XML declaration, comment, ``<robot>`` and the materials, then the rail link ``link_0``."""
    return (
        ['<?xml version="1.0"?>\n', comment, f'<robot name="{robot}">\n']
        + [f'  <material name="{m}"><color rgba="{_MATERIALS[m]}"/></material>\n' for m in materials]
        + ['  <link name="link_0">\n', _box_visual((0.32, 0.0, -0.03), (0.25, 3.66 + 1.0, 0.06), "rail"),
           "  </link>\n"]
    )


def _mdh_link(i: int, li: LinkInertial, next_origin: np.ndarray | None) -> str:
    """``link_i``: its inertial and visuals (a segment to ``next_origin`` when given)."""
    out = [f'  <link name="link_{i}">\n', _inertial(li)]
    if i == 1:
        out.append(_box_visual((0.0, -0.20, 0.0), (1.0, 0.4, 0.9), "cart"))
    elif i == 2:
        out.append(_joint_visual(0.35, 0.10, "cart"))
    else:
        radius = 0.09 if i <= 6 else 0.045
        out.append(_joint_visual(radius, 2.2 * radius, "joint"))
        if next_origin is not None:
            out.append(_segment_visual(next_origin, 0.6 * radius, "cart" if i <= 3 else "puma"))
    out.append("  </link>\n")
    return "".join(out)


def _mdh_joint(i: int, row: MDHRow) -> str:
    """``joint_i`` from row i of Table 2.1, with its limits."""
    xyz, alpha = _joint_origin(row)
    lo, hi = JOINT_LIMITS[i - 1]
    kind = "prismatic" if row.prismatic else "revolute"
    return (
        f'  <joint name="joint_{i}" type="{kind}">\n'
        f'    <parent link="link_{i - 1}"/>\n    <child link="link_{i}"/>\n'
        f'    <origin xyz="{_vec(xyz)}" rpy="{_fmt(alpha)} 0 0"/>\n'
        '    <axis xyz="0 0 1"/>\n'
        f'    <limit lower="{_fmt(lo)}" upper="{_fmt(hi)}" effort="{_fmt(EFFORT_LIMITS[i - 1])}" '
        f'velocity="{_fmt(VELOCITY_LIMITS[i - 1])}"/>\n'
        "  </joint>\n"
    )


def generate_urdf() -> str:
    """The cart + PUMA 560 URDF, as text. Deterministic: same input, same bytes."""
    if any(row.theta != 0.0 for row in CART_PUMA_MDH):
        raise ValueError("URDF joints have no angle offset: MDH theta offsets must be zero")
    akb = load_akb()
    inertials = list(PLATFORM_INERTIALS) + [link.inertial for link in akb]
    n = len(CART_PUMA_MDH)
    # Next frame's origin in each link's coordinates, for the link visuals.
    next_origin = [_joint_origin(CART_PUMA_MDH[i + 1])[0] for i in range(n - 1)] + [np.array([0.0, 0.0, TOOL_OFFSET_M])]

    out = _urdf_head(
        "<!-- Generated by inertial_dr.mdh.generate_urdf() from Table 2.1 of CIRSSE report #130\n"
        "     (modified DH: link_i is the report's frame i) and the PUMA 560 inertial parameters of\n"
        "     Armstrong, Khatib & Burdick (1986). Platform masses/inertias are a documented choice:\n"
        "     450 kg carriage, 120 kg pan turntable, 80 kg tilt head with pedestal.\n"
        "     Do not edit by hand: run `inertial-dr urdf` to regenerate. -->\n",
        "cart_puma560", ("rail", "cart", "puma", "joint", "tool"))
    out += [_mdh_link(i, inertials[i - 1], next_origin[i - 1]) for i in range(1, n + 1)]
    out.append('  <link name="link_E">\n')
    out.append(_box_visual((0.0, 0.0, -0.02), (0.03, 0.10, 0.04), "tool"))
    out.append("  </link>\n")
    out += [_mdh_joint(i, row) for i, row in enumerate(CART_PUMA_MDH, start=1)]
    out.append(
        '  <joint name="joint_E" type="fixed">\n'
        '    <parent link="link_9"/>\n    <child link="link_E"/>\n'
        f'    <origin xyz="0 0 {_fmt(TOOL_OFFSET_M)}" rpy="0 0 0"/>\n'
        "  </joint>\n"
    )
    # Reflected motor inertia (Jm·G²) travels with the file as a transmission, and is
    # applied to the Pinocchio model as armature when it loads (model.load_robot).
    for i, link in enumerate(akb, start=4):
        out.append(
            f'  <transmission name="transmission_{i}">\n'
            "    <type>transmission_interface/SimpleTransmission</type>\n"
            f'    <joint name="joint_{i}"><hardwareInterface>hardware_interface/EffortJointInterface'
            "</hardwareInterface></joint>\n"
            f'    <actuator name="motor_{i}">\n'
            f"      <mechanicalReduction>{_fmt(link.gear_ratio)}</mechanicalReduction>\n"
            f"      <motorInertia>{_fmt(link.motor_inertia)}</motorInertia>\n"
            "    </actuator>\n"
            "  </transmission>\n"
        )
    out.append("</robot>\n")
    return "".join(out)


#: Rows of Table 2.1 that are the platform (track, pan about the vertical, tilt).
N_PLATFORM = len(PLATFORM_JOINTS)


def generate_cart_urdf() -> str:
    """The report's 3-DOF cart alone (Table 2.1 rows 1-3 and the platform inertials), as text.

    Any arm is mounted on its frame 3 (``link_3``) by [`inertial_dr.robots.mount.mount_on_cart`][inertial_dr.robots.mount.mount_on_cart],
    on a pedestal whose height suits the arm; the pedestal is drawn there, not here.
    """
    rows = CART_PUMA_MDH[:N_PLATFORM]
    if any(row.theta != 0.0 for row in rows):
        raise ValueError("URDF joints have no angle offset: MDH theta offsets must be zero")
    next_origin = [_joint_origin(rows[i + 1])[0] for i in range(N_PLATFORM - 1)] + [None]
    out = _urdf_head(
        "<!-- Generated by inertial_dr.studies.cirsse130.cart_puma.generate_cart_urdf() from rows 1-3 of\n"
        "     Table 2.1 of CIRSSE report #130 (modified DH: link_i is the report's frame i): the track,\n"
        "     the pan about the vertical and the tilt. Platform masses/inertias are a documented choice:\n"
        "     450 kg carriage, 120 kg pan turntable, 80 kg tilt head with pedestal.\n"
        "     Do not edit by hand: regenerate with generate_cart_urdf(). -->\n",
        "cart", ("rail", "cart", "joint"))
    out += [_mdh_link(i, PLATFORM_INERTIALS[i - 1], next_origin[i - 1]) for i in range(1, N_PLATFORM + 1)]
    out += [_mdh_joint(i, row) for i, row in enumerate(rows, start=1)]
    out.append("</robot>\n")
    return "".join(out)


def generate_srdf() -> str:
    """The cart + PUMA's semantic description: the base and arm joint groups, the tool link and
    the nominal configuration (group state ``nominal``), as text."""
    joints = PLATFORM_JOINTS + ARM_JOINTS
    nominal = list(NOMINAL_ETA0) + [math.radians(a) for a in NOMINAL_THETA_DEG]
    lines = ['<?xml version="1.0"?>',
             "<!-- Generated by inertial_dr.studies.cirsse130.cart_puma.generate_srdf(): the report's joint groups,",
             "     tool frame E and nominal pose (eta0 = 0, theta = (4, -20, 160, 0, 40, 0) deg). -->",
             '<robot name="cart_puma">',
             '  <group name="base">' + "".join(f'<joint name="{j}"/>' for j in PLATFORM_JOINTS) + "</group>",
             '  <group name="arm">' + "".join(f'<joint name="{j}"/>' for j in ARM_JOINTS) + "</group>",
             '  <end_effector name="tool" parent_link="link_E" group="arm"/>',
             '  <group_state name="nominal" group="all">']
    lines += [f'    <joint name="{j}" value="{_fmt(v)}"/>' for j, v in zip(joints, nominal)]
    lines += ["  </group_state>", "</robot>", ""]
    return "\n".join(lines)

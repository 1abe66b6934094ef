"""Table 2.1, the MDH → URDF generator and the bundled URDF, against independent oracles:
elementary rotations/translations, a plain-numpy MDH product, yourdfpy's forward kinematics."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from conftest import random_configurations
from inertial_dr.studies.cirsse130 import cart_puma as mdh
from inertial_dr.robots import FrameRoles, default_urdf_path, load_robot

REPO = Path(__file__).resolve().parents[1]
URDF_ON_DISK = REPO / "urdf" / "cart_puma.urdf"

#: Table 2.1 of the report, typed in from the report: (alpha_{i-1} deg, a_{i-1} m, d_i m or None for q1).
TABLE_2_1 = (
    (-90, 0.32000, None),
    (90, 0.00000, 0.54400),
    (-90, 0.00000, 0.00000),
    (90, 0.00000, 0.82800),
    (-90, 0.00000, 0.24300),
    (0, 0.43182, -0.09391),
    (90, -0.02031, 0.43300),
    (-90, 0.00000, 0.00000),
    (90, 0.00000, 0.00000),
)


def _rot_x(a):
    c, s = math.cos(a), math.sin(a)
    T = np.eye(4)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


def _rot_z(a):
    c, s = math.cos(a), math.sin(a)
    T = np.eye(4)
    T[0:2, 0:2] = [[c, -s], [s, c]]
    return T


def _trans(x=0.0, y=0.0, z=0.0):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def test_table_2_1_is_transcribed_from_the_report():
    assert len(mdh.CART_PUMA_MDH) == len(TABLE_2_1)
    for row, (alpha_deg, a, d) in zip(mdh.CART_PUMA_MDH, TABLE_2_1):
        assert row.alpha_prev == pytest.approx(math.radians(alpha_deg), abs=1e-15)
        assert row.a_prev == a
        assert row.theta == 0.0
        if d is None:
            assert row.prismatic and row.d == 0.0
        else:
            assert not row.prismatic and row.d == d
    assert mdh.TOOL_OFFSET_M == 0.239  # Section 4.1.2: 23.9 cm along z9


@pytest.mark.parametrize("alpha,a,theta,d", [(0.3, 0.1, -1.2, 0.5), (-math.pi / 2, 0.0, 2.0, -0.09), (math.pi, -0.02, 0.0, 0.0)])
def test_mdh_transform_is_rx_tx_rz_tz(alpha, a, theta, d):
    expected = _rot_x(alpha) @ _trans(x=a) @ _rot_z(theta) @ _trans(z=d)
    np.testing.assert_allclose(mdh.mdh_transform(alpha, a, theta, d), expected, atol=1e-15)


def test_urdf_frames_equal_mdh_product_at_1000_random_configurations(robot, rng):
    qs = random_configurations(robot, rng, 1000)
    fids = [robot.frame_id(name) for name in mdh.FRAME_NAMES[1:]]
    worst = 0.0
    for q in qs:
        pin.framesForwardKinematics(robot.model, robot.data, q)
        for fid, T_mdh in zip(fids, mdh.mdh_forward_kinematics(q)):
            worst = max(worst, np.abs(robot.data.oMf[fid].homogeneous - T_mdh).max())
    assert worst < 1e-10


def test_frame_0_is_the_base_and_tool_is_23_9_cm_along_z9(robot, rng):
    q = random_configurations(robot, rng, 1)[0]
    pin.framesForwardKinematics(robot.model, robot.data, q)
    assert np.array_equal(robot.data.oMf[robot.frame_id("0")].homogeneous, np.eye(4))
    T_9_E = robot.data.oMf[robot.frame_id("9")].actInv(robot.data.oMf[robot.frame_id("E")]).homogeneous
    np.testing.assert_allclose(T_9_E, _trans(z=0.239), atol=1e-12)


def test_urdf_on_disk_equals_generator_and_loads_in_pinocchio():
    assert URDF_ON_DISK.read_text() == mdh.generate_urdf()
    robot = load_robot(URDF_ON_DISK)
    assert robot.roles == FrameRoles(world="0", mount="3", arm_root="3", wrist_centre="9", tool="E")
    assert robot.nq == 9 and robot.base_joints == mdh.PLATFORM_JOINTS and robot.arm_joints == mdh.ARM_JOINTS


def test_srdf_on_disk_and_packaged_equal_the_generator():
    assert URDF_ON_DISK.with_suffix(".srdf").read_text() == mdh.generate_srdf()
    assert default_urdf_path().with_suffix(".srdf").read_text() == mdh.generate_srdf()
    robot = load_robot()
    np.testing.assert_array_equal(robot.nominal_q, np.r_[mdh.NOMINAL_ETA0, np.radians(mdh.NOMINAL_THETA_DEG)])


def test_packaged_urdf_copy_equals_generator():
    assert default_urdf_path().read_text() == mdh.generate_urdf()


def test_urdf_loads_in_yourdfpy_with_validation():
    urdf = yourdfpy.URDF.load(str(URDF_ON_DISK), load_meshes=False)
    assert urdf.validate()
    assert urdf.robot.name == "cart_puma560"
    assert [j.name for j in urdf.actuated_joints] == [f"joint_{i}" for i in range(1, 10)]


def test_yourdfpy_forward_kinematics_equals_pinocchio(robot, rng):
    """A second URDF reader (its own parser and scene graph) agrees with Pinocchio's."""
    urdf = yourdfpy.URDF.load(str(URDF_ON_DISK), load_meshes=False)
    for q in random_configurations(robot, rng, 5):
        urdf.update_cfg(q)
        pin.framesForwardKinematics(robot.model, robot.data, q)
        for name in mdh.FRAME_NAMES:
            T_ydf = urdf.get_transform(f"link_{name}", "link_0")
            np.testing.assert_allclose(T_ydf, robot.data.oMf[robot.frame_id(name)].homogeneous, atol=1e-12)


def test_urdf_inertials_and_transmissions_are_the_akb_csv():
    root = ET.fromstring(mdh.generate_urdf())
    links = {link.get("name"): link for link in root.iter("link")}
    for i, akb in enumerate(mdh.load_akb(), start=4):
        inertial = links[f"link_{i}"].find("inertial")
        assert float(inertial.find("mass").get("value")) == akb.inertial.mass
        assert tuple(float(x) for x in inertial.find("origin").get("xyz").split()) == akb.inertial.com
        inertia = inertial.find("inertia")
        assert tuple(float(inertia.get(k)) for k in ("ixx", "iyy", "izz")) == akb.inertial.inertia_diag
        assert all(float(inertia.get(k)) == 0.0 for k in ("ixy", "ixz", "iyz"))
    transmissions = {t.find("joint").get("name"): t.find("actuator") for t in root.iter("transmission")}
    assert sorted(transmissions) == [f"joint_{i}" for i in range(4, 10)]
    for i, akb in enumerate(mdh.load_akb(), start=4):
        act = transmissions[f"joint_{i}"]
        assert float(act.findtext("mechanicalReduction")) == akb.gear_ratio
        assert float(act.findtext("motorInertia")) == akb.motor_inertia


def test_akb_csv_loads_six_links_with_reflected_inertia_jm_g2():
    links = mdh.load_akb()
    assert len(links) == 6
    for link in links:
        assert link.reflected_inertia == pytest.approx(link.motor_inertia * link.gear_ratio**2, rel=1e-15)
    assert links[0].inertial.mass == 0.0  # AKB did not identify link 1's mass, only its Izz
    assert links[0].inertial.inertia_diag[2] == 0.35


def test_urdf_joint_limits_and_track_length():
    root = ET.fromstring(mdh.generate_urdf())
    joints = {j.get("name"): j for j in root.findall("joint")}  # not the transmissions' <joint>
    for i, (lo, hi) in enumerate(mdh.JOINT_LIMITS, start=1):
        limit = joints[f"joint_{i}"].find("limit")
        assert (float(limit.get("lower")), float(limit.get("upper"))) == (lo, hi)
    lo, hi = mdh.JOINT_LIMITS[0]
    assert hi - lo == pytest.approx(12 * 0.3048, rel=2e-3)  # 12 ft track
    assert joints["joint_1"].get("type") == "prismatic"
    assert all(joints[f"joint_{i}"].get("type") == "revolute" for i in range(2, 10))
    assert joints["joint_E"].get("type") == "fixed"


def test_generator_refuses_theta_offsets(monkeypatch):
    table = list(mdh.CART_PUMA_MDH)
    table[4] = mdh.MDHRow(table[4].alpha_prev, table[4].a_prev, table[4].d, 0.1)
    monkeypatch.setattr(mdh, "CART_PUMA_MDH", tuple(table))
    with pytest.raises(ValueError, match="theta offsets must be zero"):
        mdh.generate_urdf()


# ------------------------------------------------------------------- the cart alone


CART_ON_DISK = REPO / "urdf" / "cart.urdf"


def test_cart_urdf_on_disk_and_packaged_equal_the_generator():
    from inertial_dr.robots.mount import cart_urdf_path

    assert CART_ON_DISK.read_text() == mdh.generate_cart_urdf()
    assert cart_urdf_path().read_text() == mdh.generate_cart_urdf()


def test_cart_frames_equal_table_2_1_rows_1_to_3(rng):
    """yourdfpy's FK of cart.urdf equals the plain-numpy MDH product of rows 1-3."""
    urdf = yourdfpy.URDF.load(str(CART_ON_DISK), load_meshes=False)
    assert urdf.validate() and [j.name for j in urdf.actuated_joints] == list(mdh.PLATFORM_JOINTS)
    lo, hi = np.array(mdh.JOINT_LIMITS[:3]).T
    for q in rng.uniform(lo, hi, size=(20, 3)):
        urdf.update_cfg(q)
        for i, T in enumerate(mdh.mdh_forward_kinematics(q, mdh.CART_PUMA_MDH[:3])[:3], start=1):
            np.testing.assert_allclose(urdf.get_transform(f"link_{i}", "link_0"), T, atol=1e-12)


def test_cart_inertials_and_limits_are_the_platform_rows_of_cart_puma():
    """The cart's links and joints are byte-for-byte those of the bundled model's platform."""
    cart = ET.fromstring(mdh.generate_cart_urdf())
    full = ET.fromstring(mdh.generate_urdf())
    for i in (1, 2, 3):
        for kind in ("link", "joint"):
            a = cart.find(f"{kind}[@name='{kind}_{i}']")
            b = full.find(f"{kind}[@name='{kind}_{i}']")
            part = "inertial" if kind == "link" else "limit"
            assert ET.tostring(a.find(part)) == ET.tostring(b.find(part))
    assert {link.get("name") for link in cart.findall("link")} == {"link_0", "link_1", "link_2", "link_3"}

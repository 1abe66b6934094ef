"""example-robot-data arms by name: the catalog, the arm mounted on the report's cart (checked
against yourdfpy's FK of cart.urdf and of the arm's own URDF, composed by hand), frame roles,
locked fingers, the pedestal and nominal-pose rules, continuous joints, visual geometry."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

import inertial_dr as idr
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import catalog
from inertial_dr.robots.mount import append_arm, cart_urdf_path
from inertial_dr.robots.nominal import automatic_nominal
from inertial_dr.robots.srdf import read_srdf

ARMS = catalog.available_arms()
REQUIRED = ("ur5", "panda", "kinova", "z1", "xarm7")
#: Actuated joints that are not arm joints, by arm: locked at neutral.
FINGERS = {"panda": ("panda_finger_joint1", "panda_finger_joint2"), "z1": ("jointGripper",)}
#: The bundled PUMA's nominal tool point (m, world): pan axis at x = 0.32, frame 3 at z = 0.544.
PAN_AXIS_X, FRAME_3_Z = 0.32, 0.544


@pytest.fixture(scope="module")
def mounted():
    return {name: idr.load_robot(name) for name in ARMS}


@pytest.fixture(scope="module")
def fixed():
    return {name: idr.load_robot(name, base=None) for name in ARMS}


def _urdf(name) -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(catalog.arm_urdf(name)), load_meshes=False, load_collision_meshes=False)


def _angles(robot, q) -> dict[str, float]:
    """Joint angles by name from a Pinocchio configuration (cos/sin pairs to atan2)."""
    out = {}
    for j in range(1, robot.model.njoints):
        jm = robot.model.joints[j]
        out[robot.model.names[j]] = (q[jm.idx_q] if jm.nq == 1 else math.atan2(q[jm.idx_q + 1], q[jm.idx_q]))
    return out


def cart_then_arm(robot, urdf) -> np.ndarray:
    """T_0_root at base 0: frame 3 of cart.urdf (yourdfpy) then the pedestal Rx(90°) Tz(h)."""
    cart = yourdfpy.URDF.load(str(cart_urdf_path()), load_meshes=False)
    T_3_root = _rx(math.pi / 2)
    T_3_root[:3, 3] = T_3_root[:3, :3] @ [0.0, 0.0, robot.assembly.pedestal_height_m]
    return cart.get_transform("link_3", "link_0") @ T_3_root


def _rx(angle) -> np.ndarray:
    T = np.eye(4)
    c, s = math.cos(angle), math.sin(angle)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


# ---------------------------------------------------------------------------- catalog


def test_catalog_finds_the_installed_robots_folder_from_the_distribution():
    dist = metadata.distribution("example-robot-data")
    assert dist.version.split(".")[0] == "6"
    root = catalog.robots_dir()
    assert root.is_dir() and root.name == "robots"
    assert Path(str(dist.locate_file(""))).resolve() in root.resolve().parents
    assert set(REQUIRED) <= set(ARMS)
    assert ARMS == ("ur3", "ur5", "ur10", "panda", "kinova", "z1", "xarm7")  # measured on the installed 6.0.0


def test_unknown_arm_lists_the_available_ones():
    with pytest.raises(ConfigurationError, match=r"arm must be one of ur3, ur5, .*xarm7; got 'puma'"):
        catalog.arm_entry("puma")


@pytest.mark.parametrize("name", ARMS)
def test_tool_is_the_srdf_end_effector_where_erd_names_one(name):
    srdf = catalog.arm_srdf(name)
    link = read_srdf(srdf).end_effector_link if srdf is not None else None
    if link is not None:
        assert catalog.arm_entry(name).tool == link
    else:
        assert catalog.arm_entry(name).tool in {"tool0", "link_eef"}  # the maker's flange frame


def test_meshes_resolve_through_package_dirs():
    text = catalog.arm_urdf("panda").read_text()
    uri = next(m.get("filename") for m in ET.fromstring(text).iter("mesh"))
    assert uri.startswith("package://example-robot-data/")
    assert (Path(catalog.package_dirs()[0]) / uri[len("package://"):]).is_file()


# ------------------------------------------------------------------- mounting on the cart


@pytest.mark.parametrize("name", ARMS)
def test_mounted_arm_fk_equals_cart_then_pedestal_then_arm_by_yourdfpy(mounted, name, rng):
    """T_0_tool = T_0_3(cart.urdf) · Rx(90°) Tz(h) · T_root_tool(arm URDF, fingers at 0)."""
    robot = mounted[name]
    cart = yourdfpy.URDF.load(str(cart_urdf_path()), load_meshes=False)
    arm = _urdf(name)
    root = arm.base_link
    h = robot.assembly.pedestal_height_m
    T_3_root = _rx(math.pi / 2)
    T_3_root[:3, 3] = T_3_root[:3, :3] @ [0.0, 0.0, h]
    for _ in range(3):
        q = robot.random_configuration(rng)
        angles = _angles(robot, q)
        cart.update_cfg({j: angles[j] for j in ("joint_1", "joint_2", "joint_3")})
        arm.update_cfg({j: angles.get(j, 0.0) for j in arm.actuated_joint_names})
        pin.framesForwardKinematics(robot.model, robot.data, q)
        for link in (robot.roles.arm_root, robot.roles.tool):
            expected = cart.get_transform("link_3", "link_0") @ T_3_root @ arm.get_transform(link, root)
            np.testing.assert_allclose(robot.data.oMf[robot.frame_id(link)].homogeneous, expected, atol=1e-10)


@pytest.mark.parametrize("name", ARMS)
def test_mounted_roles_and_joint_groups(mounted, name):
    robot = mounted[name]
    entry = catalog.arm_entry(name)
    joints = {j.get("name"): j for j in ET.fromstring(catalog.arm_urdf(name).read_text()).findall("joint")}
    assert robot.base_joints == ("joint_1", "joint_2", "joint_3")
    np.testing.assert_array_equal(robot.base_v, [0, 1, 2])
    np.testing.assert_array_equal(robot.base_q, [0, 1, 2])
    assert len(robot.arm_joints) == entry.dof and robot.arm_v.size == entry.dof
    assert robot.roles.world == "0" and robot.roles.mount == "3" and robot.roles.tool == entry.tool
    assert robot.roles.arm_root == joints[robot.arm_joints[0]].find("parent").get("link")
    assert robot.assembly.locked_joints == FINGERS.get(name, ())
    moving = [j for j, e in joints.items() if e.get("type") in ("revolute", "continuous", "prismatic")]
    assert set(moving) == set(robot.arm_joints) | set(FINGERS.get(name, ()))


@pytest.mark.parametrize("name", ARMS)
def test_mounted_mass_is_the_cart_plus_the_arms_urdf(mounted, name):
    def urdf_mass(path):
        return sum(float(m.get("value")) for m in ET.fromstring(Path(path).read_text()).iter("mass"))

    total = sum(i.mass for i in mounted[name].model.inertias)
    assert total == pytest.approx(urdf_mass(cart_urdf_path()) + urdf_mass(catalog.arm_urdf(name)), rel=1e-12)


@pytest.mark.parametrize("name", ARMS)
def test_fixed_arm_keeps_the_arms_own_frames_and_the_same_nominal_pose(mounted, fixed, name):
    robot, on_cart = fixed[name], mounted[name]
    assert robot.base_joints == () and robot.base_v.size == 0
    assert robot.roles.mount == robot.roles.arm_root == on_cart.roles.arm_root
    assert robot.roles.world == _urdf(name).base_link
    assert robot.nq == on_cart.nq - 3
    np.testing.assert_array_equal(robot.nominal_q[robot.arm_q], on_cart.nominal_q[on_cart.arm_q])


def test_bundled_model_is_unchanged_by_name():
    a, b = idr.load_robot("cart_puma"), idr.load_robot()
    assert a.roles == b.roles and a.assembly is None and b.assembly is None
    np.testing.assert_array_equal(a.nominal_q, b.nominal_q)


def test_base_option_is_refused_where_it_does_not_apply():
    with pytest.raises(ConfigurationError, match=r"base must be one of \('cart', .*None\), got 'submarine'"):
        idr.load_robot("ur5", base="submarine")
    with pytest.raises(ConfigurationError, match="base= applies to the bundled robot, the example-robot-data arms .* and URDF files"):
        idr.load_robot(None, base=None)
    with pytest.raises(ConfigurationError, match="base= applies to the bundled robot"):
        idr.load_robot(cart_urdf_path(), base="submarine")
    with pytest.raises(ConfigurationError, match="takes base="):
        idr.load_robot("ur5", base_joints=())


def _turntable(arm_model, height_m, arm_visual=None):
    """A base of one yaw joint carrying the arm ``height_m`` above its axis (a test mount)."""
    root = pin.Model()
    j = root.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "table_yaw")
    root.appendBodyToJoint(j, pin.Inertia.FromBox(10.0, 1.0, 1.0, 0.1), pin.SE3.Identity())
    root.addBodyFrame("table", j, pin.SE3.Identity(), 0)
    return append_arm(root, "table", pin.SE3(np.eye(3), np.array([0.0, 0.0, height_m])), arm_model, None, arm_visual)


@pytest.fixture
def turntable(monkeypatch):
    from inertial_dr.robots import arms

    monkeypatch.setitem(arms.MOUNTS, "turntable", (_turntable, ("table_yaw",)))


def test_the_bundled_puma_on_another_base_is_its_cart_locked_at_zero_then_that_base(turntable, rng):
    cart, table = idr.load_robot(), idr.load_robot(base="turntable")
    assert table.base_joints == ("table_yaw",) and table.arm_joints == cart.arm_joints
    assert table.roles.world == "universe" and table.roles.mount == "table" and table.roles.tool == "E"
    for _ in range(3):
        theta, yaw = rng.uniform(-1, 1, 6), rng.uniform(-np.pi, np.pi)
        q_cart = cart.configuration(base=np.zeros(3), arm=theta)
        q_table = table.configuration(base=[yaw], arm=theta)
        expected = pin.SE3(pin.rpy.rpyToMatrix(0, 0, yaw), np.zeros(3)) * _tool(cart, q_cart)
        np.testing.assert_allclose(_tool(table, q_table).homogeneous, expected.homogeneous, atol=1e-12)
    np.testing.assert_array_equal(table.nominal_q[table.arm_q], cart.nominal_q[cart.arm_q])


def test_a_catalog_arm_on_another_base_is_its_fixed_arm_on_that_base(turntable, fixed):
    ur5 = idr.load_robot("ur5", base="turntable")
    assert ur5.name == "turntable_ur5" and ur5.base_joints == ("table_yaw",) and ur5.roles.mount == "table"
    height = ur5.assembly.pedestal_height_m
    q = ur5.nominal_q.copy()
    q[ur5.base_q] = 0.3
    expected = pin.SE3(pin.rpy.rpyToMatrix(0, 0, 0.3), np.array([0, 0, height])) * _tool(fixed["ur5"], fixed["ur5"].nominal_q)
    np.testing.assert_allclose(_tool(ur5, q).homogeneous, expected.homogeneous, atol=1e-12)


# ------------------------------------------------------------- pedestal and nominal pose


def _tool(robot, q):
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return robot.data.oMf[robot.frame_id(robot.roles.tool)].copy()


def _fd_jacobian(robot, q, h=1e-6):
    """6 x n_arm Jacobian of the tool (world-aligned) by central differences of FK."""
    cols = []
    for iv in robot.arm_v:
        dv = np.zeros(robot.nv)
        dv[iv] = h
        Mp, Mm = _tool(robot, pin.integrate(robot.model, q, dv)), _tool(robot, pin.integrate(robot.model, q, -dv))
        w = pin.log3(Mp.rotation @ Mm.rotation.T) / (2 * h)
        cols.append(np.r_[(Mp.translation - Mm.translation) / (2 * h), w])
    return np.array(cols).T


@pytest.mark.parametrize("name", ARMS)
def test_nominal_tool_is_held_at_the_pumas_height_pointing_down(mounted, name):
    """The bundled PUMA's nominal tool is 0.418 m above frame 3 (world z 0.962) and 0.715 m from
    the pan axis; each arm holds its tool at that height, at most that far out, pointing down."""
    puma = idr.load_robot()
    E = _tool(puma, puma.nominal_q)
    robot = mounted[name]
    M = _tool(robot, robot.nominal_q)
    np.testing.assert_allclose(M.translation[2], E.translation[2], atol=1e-8)
    radius = M.translation[0] - PAN_AXIS_X
    puma_radius = math.hypot(E.translation[0] - PAN_AXIS_X, E.translation[1])
    assert abs(M.translation[1]) < 1e-8 and 0.3 < radius <= puma_radius + 1e-8
    last = robot.model.getJointId(robot.arm_joints[-1])
    pin.computeJointJacobians(robot.model, robot.data, robot.nominal_q)
    J = pin.getJointJacobian(robot.model, robot.data, last, pin.LOCAL_WORLD_ALIGNED)
    axis = J[3:, robot.model.joints[last].idx_v]
    assert abs(axis @ [0, 0, -1]) == pytest.approx(1.0, abs=1e-8)  # the flange axis is vertical
    urdf = _urdf(name)  # nothing hangs below the tool: every joint but the flange is 2 cm above it
    urdf.update_cfg({j: a for j, a in _angles(robot, robot.nominal_q).items() if j in urdf.actuated_joint_names})
    T = cart_then_arm(robot, urdf)
    heights = [(T @ urdf.get_transform(urdf.joint_map[j].child, urdf.base_link))[2, 3] for j in robot.arm_joints[:-1]]
    assert min(heights) >= M.translation[2] + 0.02 - 1e-9


@pytest.mark.parametrize("name", ARMS)
def test_nominal_pose_is_valid_within_limits_and_away_from_singularities(mounted, name):
    robot = mounted[name]
    q = robot.nominal_q
    assert pin.isNormalized(robot.model, q, 1e-12)
    np.testing.assert_array_equal(q[robot.base_q], 0.0)
    bounded = [(robot.model.joints[robot.model.getJointId(j)].idx_q) for j in robot.arm_joints
               if robot.model.joints[robot.model.getJointId(j)].nq == 1]
    lo, hi = robot.lower_limits[bounded], robot.upper_limits[bounded]
    margin = np.minimum(q[bounded] - lo, hi - q[bounded]) / ((hi - lo) / 2)
    assert margin.min() > 0.25
    J = _fd_jacobian(robot, q)
    J[:3] /= robot.assembly.tool_target_in_root[0] + 0.3  # metres to a dimensionless scale near reach
    assert np.linalg.svd(J, compute_uv=False)[-1] > 0.02


@pytest.mark.parametrize("name", ARMS)
def test_pan_disturbance_of_30_degrees_is_absorbed_by_the_first_joint(mounted, name):
    """The arm's first axis is the pan axis at zero tilt, so holding the tool against a pan of
    ±30° is the nominal pose with the first joint turned back by 30°: within its range."""
    robot = mounted[name]
    q = robot.nominal_q.copy()
    T0 = _tool(robot, q).homogeneous
    first = robot.model.joints[robot.model.getJointId(robot.arm_joints[0])]
    pin.computeJointJacobians(robot.model, robot.data, q)
    up = pin.getJointJacobian(robot.model, robot.data, robot.model.getJointId(robot.arm_joints[0]),
                              pin.LOCAL_WORLD_ALIGNED)[5, first.idx_v]
    assert abs(up) == pytest.approx(1.0, abs=1e-12)  # vertical, up or down (kinova's points down)
    for pan in (math.radians(30), math.radians(-30)):
        qd = q.copy()
        qd[1] = pan
        dv = np.zeros(robot.nv)
        dv[first.idx_v] = -pan * up
        qd = pin.integrate(robot.model, qd, dv)
        np.testing.assert_allclose(_tool(robot, qd).homogeneous, T0, atol=1e-9)
        if first.nq == 1:
            assert robot.lower_limits[first.idx_q] <= qd[first.idx_q] <= robot.upper_limits[first.idx_q]


def test_nominal_search_is_deterministic(fixed):
    robot = fixed["ur5"]
    tool = robot.frame_id(robot.roles.tool)
    args = (robot.model, robot.arm_v, tool, np.array([0.0, 0.0, 1.0]), robot.assembly.tool_target_in_root, 0.95)
    a, b = automatic_nominal(*args), automatic_nominal(*args)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(_tool(robot, a).translation, robot.assembly.tool_target_in_root, atol=1e-8)


def test_unreachable_target_is_a_clear_error(fixed):
    robot = fixed["ur5"]
    with pytest.raises(ConfigurationError, match="out of reach"):
        automatic_nominal(robot.model, robot.arm_v, robot.frame_id("tool0"), np.array([0.0, 0.0, 1.0]),
                          np.array([3.0, 0.0, 0.0]), 0.95)


# -------------------------------------------------------------- continuous joints (kinova)


def test_kinova_continuous_joints_store_cos_sin_pairs(mounted, rng):
    robot = mounted["kinova"]
    assert (robot.nq, robot.nv) == (12, 9) and not robot.is_vector_space
    assert robot.arm_q.size == 9 and robot.arm_v.size == 6
    kinds = [robot.model.joints[robot.model.getJointId(j)].shortname() for j in robot.arm_joints]
    assert kinds.count("JointModelRUBZ") == 3
    a, b = robot.random_configuration(np.random.default_rng(3)), robot.random_configuration(np.random.default_rng(3))
    np.testing.assert_array_equal(a, b)
    for _ in range(20):
        q = robot.random_configuration(rng)
        assert pin.isNormalized(robot.model, q, 1e-12)
        one = [robot.model.joints[j].idx_q for j in range(1, robot.model.njoints) if robot.model.joints[j].nq == 1]
        assert np.all(q[one] >= robot.lower_limits[one]) and np.all(q[one] <= robot.upper_limits[one])
    q = robot.configuration(base=[0.1, 0.2, 0.0], arm=robot.nominal_q[robot.arm_q])
    np.testing.assert_array_equal(q[robot.base_q], [0.1, 0.2, 0.0])


# -------------------------------------------------------------------- visual geometry


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_composed_visual_model_has_cart_arm_and_pedestal(mounted, name):
    from inertial_dr.robots.geometry import load_visual_model

    robot = mounted[name]
    visual = load_visual_model(robot)
    cart_visuals = sum(1 for link in ET.fromstring(cart_urdf_path().read_text()).iter("link")
                       for _ in link.findall("visual"))
    arm_visuals = sum(1 for link in ET.fromstring(catalog.arm_urdf(name).read_text()).iter("link")
                      for _ in link.findall("visual"))
    assert visual.ngeoms == cart_visuals + arm_visuals + 1
    assert all(0 <= g.parentJoint < robot.model.njoints for g in visual.geometryObjects)
    data = visual.createData()
    q = robot.nominal_q
    pin.framesForwardKinematics(robot.model, robot.data, q)
    pin.updateGeometryPlacements(robot.model, robot.data, visual, data, q)
    pedestal = data.oMg[visual.getGeometryId("pedestal")]
    top = pedestal.act(np.array([0.0, 0.0, robot.assembly.pedestal_height_m / 2]))
    np.testing.assert_allclose(top, robot.data.oMf[robot.frame_id(_urdf(name).base_link)].translation, atol=1e-12)
    if name == "panda":  # the locked fingers are drawn on the hand
        hand = robot.model.frames[robot.frame_id("panda_hand")].parentJoint
        fingers = [g for g in visual.geometryObjects if "finger" in g.name]
        assert fingers and all(g.parentJoint == hand for g in fingers)


def test_an_unknown_robot_name_lists_the_robots_by_name():
    from inertial_dr.core.errors import ModelFileNotFoundError
    from inertial_dr.robots import load_robot

    with pytest.raises(ModelFileNotFoundError, match=r"unknown robot 'ur55'.*cart_puma, .*ur5.*panda"):
        load_robot("ur55")


def test_a_robot_on_another_base_loads_again_by_its_name(turntable):
    for spec, base in (("ur5", "turntable"), (None, "turntable")):
        robot = idr.load_robot(spec, base=base)
        again = idr.load_robot(robot.name)
        assert again.name == robot.name and again.base_joints == robot.base_joints
        np.testing.assert_array_equal(again.nominal_q, robot.nominal_q)
    assert idr.load_robot("cart_ur5").name == "cart_ur5" and idr.load_robot("cart_puma").name == "cart_puma"

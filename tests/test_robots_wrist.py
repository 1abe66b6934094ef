"""Wrist detection of the example-robot-data arms against an independent computation: the three
last arm axes as lines from yourdfpy's FK of the arm's own URDF (joint frame origin and URDF
axis), the least-squares points found by scipy's Levenberg-Marquardt, and closed forms from the URDF
offsets (UR5: half the 94.65 mm between its two axis crossings; kinova: spherical)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yourdfpy
from scipy.optimize import least_squares

import inertial_dr as idr
from inertial_dr.robots import catalog
from inertial_dr.robots.robot import sample_configuration
from inertial_dr.robots.wrist import SAMPLES

#: Measured (mm): (axes offset: how nearly the last three axes meet; miss distance of the
#: forearm-fixed wrist centre). Known elsewhere: kinova 0, ur5 47, z1 46, xarm7 51, panda 58 mm.
PINNED_MM = {
    "ur3": (42.68, 93.94),
    "ur5": (47.33, 104.18),
    "ur10": (57.85, 127.35),
    "panda": (58.67, 98.39),
    "kinova": (0.0, 0.0),
    "z1": (45.20, 71.33),
    "xarm7": (50.67, 97.30),
}


@pytest.fixture(scope="module")
def arms():
    return {name: idr.load_robot(name, base=None) for name in catalog.available_arms()}


@pytest.mark.parametrize("name", ["ur5", "z1"])
def test_wrist_fit_is_the_same_on_the_cart(arms, name):
    fixed, mounted = arms[name].wrist, idr.load_robot(name).wrist
    assert fixed.miss_distance_m == pytest.approx(mounted.miss_distance_m, abs=1e-12)
    assert fixed.axes_offset_m == pytest.approx(mounted.axes_offset_m, abs=1e-12)
    np.testing.assert_allclose(fixed.centre_in_forearm, mounted.centre_in_forearm, atol=1e-12)


def _configurations(robot):
    """The configurations the wrist fit samples: neutral, then seeded draws of the wrist joints."""
    rng = np.random.default_rng(0)
    ids = [robot.model.getJointId(j) for j in robot.wrist.joints]
    return [robot.neutral()] + [sample_configuration(robot.model, rng, ids) for _ in range(SAMPLES - 1)]


def _lines(urdf: yourdfpy.URDF, robot, q, frame: str):
    """(point, unit direction) of the wrist axes in ``frame`` coordinates, from yourdfpy."""
    cfg = {}
    for j in range(1, robot.model.njoints):
        jm = robot.model.joints[j]
        cfg[robot.model.names[j]] = q[jm.idx_q] if jm.nq == 1 else math.atan2(q[jm.idx_q + 1], q[jm.idx_q])
    urdf.update_cfg({n: cfg.get(n, 0.0) for n in urdf.actuated_joint_names})
    out = []
    for name in robot.wrist.joints:
        joint = urdf.joint_map[name]
        T = urdf.get_transform(joint.child, frame)
        axis = T[:3, :3] @ np.asarray(joint.axis, dtype=float)
        out.append((T[:3, 3], axis / np.linalg.norm(axis)))
    return out


def _distance(c, line):
    p, a = line
    w = c - p
    return float(np.linalg.norm(w - (w @ a) * a))


def _least_squares(lines) -> np.ndarray:
    """The point of least summed squared distance to the lines, by Levenberg-Marquardt on the
    perpendicular offsets."""
    def offsets(c):
        return np.concatenate([(c - p) - ((c - p) @ a) * a for p, a in lines])

    start = np.mean([p for p, _ in lines], axis=0)
    return least_squares(offsets, start, method="lm", xtol=1e-15, ftol=1e-15).x


@pytest.mark.parametrize("name", catalog.available_arms())
def test_wrist_offsets_equal_an_independent_least_squares_and_are_pinned(arms, name):
    robot = arms[name]
    urdf = yourdfpy.URDF.load(str(catalog.arm_urdf(name)), load_meshes=False, load_collision_meshes=False)
    forearm = urdf.joint_map[robot.wrist.joints[0]].parent
    assert robot.wrist.forearm_frame == forearm
    configs = _configurations(robot)
    per_config = [_lines(urdf, robot, q, urdf.base_link) for q in configs]
    offset = max(max(_distance(_least_squares(g), line) for line in g) for g in per_config)
    in_forearm = [line for q in configs for line in _lines(urdf, robot, q, forearm)]
    centre = _least_squares(in_forearm)
    miss = max(_distance(centre, line) for line in in_forearm)
    assert robot.wrist.axes_offset_m == pytest.approx(offset, abs=1e-6)
    assert robot.wrist.miss_distance_m == pytest.approx(miss, abs=1e-6)
    np.testing.assert_allclose(robot.wrist.centre_in_forearm, centre, atol=1e-5)
    measured_mm = (robot.wrist.axes_offset_m * 1e3, robot.wrist.miss_distance_m * 1e3)
    assert measured_mm == pytest.approx(PINNED_MM[name], abs=0.01)
    assert robot.wrist.spherical == (name == "kinova")


def test_ur5_offset_is_half_the_distance_between_its_axis_crossings(arms):
    """Wrist 1 meets wrist 2, wrist 2 meets wrist 3, 94.65 mm apart along wrist 2's axis: the
    least-squares point is midway, 47.325 mm from wrist 1's and wrist 3's axes."""
    joints = {j.get("name"): j for j in ET.fromstring(catalog.arm_urdf("ur5").read_text()).findall("joint")}
    d5 = float(joints["wrist_3_joint"].find("origin").get("xyz").split()[2])
    assert d5 == pytest.approx(0.09465)
    assert arms["ur5"].wrist.axes_offset_m == pytest.approx(d5 / 2, abs=1e-9)


def test_kinova_wrist_is_spherical_and_every_arm_joint_moves_its_centre_frame(arms):
    """The centre's frame is carried by the last wrist link: its Jacobian has a column for each
    arm joint, and the wrist's columns have no linear part (the block structure J‡ needs). The
    earlier link j2s6s200_link_5 has its origin there too, but the last joint does not move it."""
    from inertial_dr.kinematics import jacobian

    robot = arms["kinova"]
    assert robot.wrist.miss_distance_m < 1e-9 and robot.wrist.axes_offset_m < 1e-9
    assert robot.roles.wrist_centre != "j2s6s200_link_5"
    rng = np.random.default_rng(4)
    for _ in range(5):
        q = robot.random_configuration(rng)
        J = jacobian(robot, q, robot.roles.mount, robot.roles.wrist_centre, robot.roles.world)
        assert np.abs(J[:3, 3:]).max() < 1e-12
        assert np.linalg.norm(J, axis=0).min() > 0.5  # no joint left out


@pytest.mark.parametrize("name", ["panda", "xarm7"])
def test_seven_dof_wrists_are_the_last_three_joints(arms, name):
    robot = arms[name]
    assert len(robot.arm_joints) == 7 and robot.wrist.joints == robot.arm_joints[4:]

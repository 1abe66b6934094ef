"""Physical consistency at load: URDFs whose numbers are not a physical robot are refused with a
URDFError naming the link or joint; the bundled model (with AKB's massless link 1) and the
example-robot-data arms load."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import inertial_dr as idr
from inertial_dr.core.errors import URDFError
from inertial_dr.robots.catalog import arm_urdf, available_arms
from inertial_dr.robots.urdf import read_urdf

BUNDLED = idr.default_urdf_path().read_text()


def _masses(text: str) -> list[float]:
    return [float(m.get("value")) for m in ET.fromstring(text).iter("mass")]


def _edit(tmp_path, old: str, new: str, count: int = 1):
    assert BUNDLED.count(old) >= count, old
    path = tmp_path / "edited.urdf"
    path.write_text(BUNDLED.replace(old, new, count))
    return path


def test_nan_masses_are_refused_where_pinocchio_alone_loses_the_mass(tmp_path):
    """Three links of mass nan: Pinocchio's parser alone reads them as 0 (23 kg of 673), the
    loader names the first such link."""
    text = BUNDLED
    for mass in ("450.0", "120.0", "80.0"):
        text = text.replace(f'<mass value="{mass}"/>', '<mass value="nan"/>', 1)
    path = tmp_path / "nan.urdf"
    path.write_text(text)
    total = sum(_masses(BUNDLED))
    assert total == pytest.approx(673.0, abs=1.0)  # the documented platform and AKB's arm
    silently = pin.buildModelFromXML(text)
    assert sum(i.mass for i in silently.inertias) == pytest.approx(total - 650.0, rel=1e-9)
    with pytest.raises(URDFError, match=r"link 'link_1' has <mass value=\"nan\">"):
        idr.load_robot(path)


@pytest.mark.parametrize("old,new,message", [
    ('<mass value="450.0"/>', '<mass value="-5"/>', r"link 'link_1' has mass -5.0 kg: a mass must be finite and >= 0"),
    ('<mass value="450.0"/>', '<mass value="inf"/>', r"link 'link_1' has mass inf kg"),
    ('ixx="36.37500000000001"', 'ixx="-36.375"', r"link 'link_1' has an inertia that is not positive semi-definite"),
    ('ixx="36.37500000000001"', 'ixx="200.0"', r"link 'link_1' has principal moments .* triangle inequality"),
    ('ixx="36.37500000000001" ixy="0"', 'ixx="36.37500000000001" ixy="60"',
     r"link 'link_1' has an inertia that is not positive semi-definite"),
    ('<limit lower="-1.83" upper="1.83"', '<limit lower="1.83" upper="-1.83"',
     r"joint 'joint_1' has lower limit 1.83 above upper limit -1.83"),
    ('velocity="1.0"', 'velocity="-1.0"', r"joint 'joint_1' has a negative velocity limit -1.0"),
    ('effort="20000.0"', 'effort="-1"', r"joint 'joint_1' has a negative effort limit -1.0"),
    ('effort="20000.0"', 'effort="nan"', r"joint 'joint_1' has <limit effort=\"nan\">"),
    ('<origin xyz="0 -0.2 0"', '<origin xyz="0 nan 0"', r"link 'link_1' has <origin xyz=\"0 nan 0\">"),
    ('<mass value="450.0"/>', '<mass value="heavy"/>', r"link 'link_1' <mass value> must be numeric, got 'heavy'"),
    ('ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0.35"', 'ixx="0" ixy="0.01" ixz="0" iyy="0" iyz="0" izz="0.35"',
     r"link 'link_4' has mass 0 and inertia .*only a diagonal, positive semi-definite inertia"),
    ('ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0.35"', 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="-0.35"',
     r"link 'link_4' has mass 0 and inertia"),
])
def test_inconsistent_numbers_are_refused_naming_the_link_or_joint(tmp_path, old, new, message):
    path = _edit(tmp_path, old, new)
    with pytest.raises(URDFError, match=message):
        idr.load_robot(path)


def test_unbounded_joints_are_allowed(tmp_path):
    """A continuous pan (no position limits; urdfdom itself refuses the text "inf") loads, as a
    cos/sin pair."""
    path = _edit(tmp_path, '<joint name="joint_2" type="revolute">', '<joint name="joint_2" type="continuous">')
    robot = idr.load_robot(path)
    assert (robot.nq, robot.nv) == (10, 9) and not robot.is_vector_space


def test_triangle_inequality_uses_principal_moments_not_the_diagonal(tmp_path):
    """A thin rod along x tilted 45 deg about z: diagonal (1, 1, 2) with ixy = -1, principal
    moments (0, 2, 2) — consistent though ixx + iyy = izz only at the limit."""
    path = _edit(tmp_path, 'ixx="36.37500000000001" ixy="0" ixz="0" iyy="67.875" iyz="0" izz="43.50000000000001"',
                 'ixx="1" ixy="-1" ixz="0" iyy="1" iyz="0" izz="2"')
    assert idr.load_robot(path).nq == 9
    path = _edit(tmp_path, 'ixx="36.37500000000001" ixy="0" ixz="0" iyy="67.875" iyz="0" izz="43.50000000000001"',
                 'ixx="1" ixy="-1" ixz="0" iyy="1" iyz="0" izz="2.1"')
    with pytest.raises(URDFError, match="triangle inequality"):
        idr.load_robot(path)


def test_bundled_model_with_akbs_massless_link_loads_unchanged():
    """AKB's link 1: mass 0, only Izz = 0.35 identified — accepted as a massless link."""
    link = ET.fromstring(BUNDLED).find("link[@name='link_4']/inertial")
    assert float(link.find("mass").get("value")) == 0.0
    robot = idr.load_robot()
    assert robot.model.inertias[4].mass == 0.0
    np.testing.assert_allclose(robot.model.inertias[4].inertia, np.diag([0, 0, 0.35]), atol=0)


@pytest.mark.parametrize("name", available_arms())
def test_example_robot_data_arms_pass_the_checks(name):
    text = arm_urdf(name).read_text()
    masses = _masses(text)
    assert all(np.isfinite(masses)) and min(masses) >= 0
    assert not re.search(r'="[^"]*\bnan\b', text, flags=re.IGNORECASE)
    read_urdf(arm_urdf(name))  # the checks run here

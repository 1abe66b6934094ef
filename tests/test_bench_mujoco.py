"""MujocoPlant against RigidBodyPlant on the same (adjusted) URDF: one tick's accelerations, a
free-motion run, the mass matrix, and the closed loop with only the plant swapped."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from inertial_dr.core.errors import ConfigurationError
from inertial_dr.kinematics.dynamics import mass_matrix
from inertial_dr.sim.loop import simulate
from inertial_dr.sim.mujoco_plant import MIN_MASS_KG, _fix_inertial, mujoco_urdf, pinocchio_twin
from inertial_dr.sim.plant import INTEGRATORS, RigidBodyPlant

pytest.importorskip("mujoco")
from inertial_dr.sim.mujoco_plant import MujocoPlant  # noqa: E402

H = 0.0003  # the report's base tick, s
#: Both evaluate the same rigid-body dynamics in double precision (MuJoCo: CRB + factorisation;
#: Pinocchio: ABA), so they agree to rounding: 1e-14 of max |a| seen over 50 random states.
ACC_RTOL = 1e-12
#: 1000 ticks of either integrator: 6e-14 seen over 10 random states.
RUN_ATOL = 1e-11


@pytest.fixture(scope="module")
def twin(robot):
    return pinocchio_twin(robot)


def random_state(robot, rng):
    q = robot.random_configuration(rng)
    return q, rng.normal(size=robot.nv), rng.normal(size=robot.nv) * 20.0


def test_the_bundled_urdf_gets_only_the_documented_link_1_adjustment(robot):
    text, changes = mujoco_urdf(robot)
    root = ET.fromstring(text)
    source = ET.fromstring(robot.source.read_text())
    inertials = {link.get("name"): link.find("inertial") for link in root.findall("link")}
    link_4 = inertials["link_4"]
    # AKB's link 1: mass 0, Ixx = Iyy = 0, Izz = 0.35 → mass 1e-6, Ixx = Iyy = Izz / 2.
    assert float(link_4.find("mass").get("value")) == MIN_MASS_KG
    inertia = {k: float(v) for k, v in link_4.find("inertia").attrib.items()}
    assert inertia == {"ixx": 0.175, "ixy": 0.0, "ixz": 0.0, "iyy": 0.175, "iyz": 0.0, "izz": 0.35}
    assert len(changes) == 2 and all(c.startswith("link_4:") for c in changes)
    for link in source.findall("link"):  # every other inertial is untouched
        if link.get("name") != "link_4" and link.find("inertial") is not None:
            assert ET.tostring(link.find("inertial")) == ET.tostring(inertials[link.get("name")])
    assert not root.findall(".//visual") and not root.findall(".//collision")


@pytest.mark.parametrize("moments, expected", [
    ((0.0, 0.0, 0.35), (0.175, 0.175, 0.35)),  # deficit 0.35 shared equally by the smaller two
    ((1.0, 0.1, 0.3), (1.0, 0.4, 0.6)),  # largest on x: y and z each gain (1 - 0.4) / 2
    ((0.3, 0.4, 0.5), (0.3, 0.4, 0.5)),  # physical: unchanged
])
def test_a_non_physical_diagonal_inertia_is_raised_to_the_triangle_inequality(moments, expected):
    link = ET.fromstring(f'<link name="l"><inertial><mass value="2"/><inertia ixx="{moments[0]}" ixy="0" '
                         f'ixz="0" iyy="{moments[1]}" iyz="0" izz="{moments[2]}"/></inertial></link>')
    changes = _fix_inertial(link)
    inertia = link.find("inertial/inertia")
    got = tuple(float(inertia.get(k)) for k in ("ixx", "iyy", "izz"))
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-15)
    assert float(link.find("inertial/mass").get("value")) == 2.0
    assert len(changes) == (0 if moments == expected else 1)


@pytest.fixture(scope="module")
def plants(robot):
    return {integrator: MujocoPlant(robot, integrator) for integrator in INTEGRATORS}


def test_mass_matrix_equals_pinocchios_on_the_same_urdf(plants, twin, rng):
    for _ in range(3):
        q = twin.random_configuration(rng)
        M = mass_matrix(twin, q)
        np.testing.assert_allclose(plants["rk4"].mass_matrix(q), M, rtol=0, atol=1e-12 * np.abs(M).max())


def test_one_tick_accelerations_agree_with_rigid_body_plant(plants, twin, rng):
    ours = RigidBodyPlant(twin)
    for _ in range(5):
        q0, v0, tau = random_state(twin, rng)
        q_mj, v_mj = q0.copy(), v0.copy()
        plants["semi_implicit_euler"].step(q_mj, v_mj, tau, H, 1)
        q_pin, v_pin = q0.copy(), v0.copy()
        ours.step(q_pin, v_pin, tau, H, 1)
        a_mj, a_pin = (v_mj - v0) / H, (v_pin - v0) / H
        np.testing.assert_allclose(a_mj, a_pin, rtol=0, atol=ACC_RTOL * np.abs(a_pin).max())
        np.testing.assert_allclose(q_mj, q0 + H * v_mj, rtol=0, atol=1e-15)  # semi-implicit: q uses the new v


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_a_free_motion_run_agrees_with_rigid_body_plant(plants, twin, rng, integrator):
    q0, v0, tau = random_state(twin, rng)
    q_mj, v_mj = q0.copy(), v0.copy()
    plants[integrator].step(q_mj, v_mj, tau, H, 1000)
    q_pin, v_pin = q0.copy(), v0.copy()
    RigidBodyPlant(twin, integrator).step(q_pin, v_pin, tau, H, 1000)
    assert np.abs(q_pin - q0).max() > 0.05  # it really moved in the 0.3 s
    np.testing.assert_allclose(q_mj, q_pin, rtol=0, atol=RUN_ATOL)
    np.testing.assert_allclose(v_mj, v_pin, rtol=0, atol=RUN_ATOL)


def test_without_gravity_the_robot_at_rest_stays_at_rest(robot):
    q = robot.nominal_q.copy()
    v = np.zeros(robot.nv)
    MujocoPlant(robot, gravity=False).step(q, v, np.zeros(robot.nv), H, 100)
    np.testing.assert_array_equal(q, robot.nominal_q)
    np.testing.assert_array_equal(v, 0.0)


def test_zero_ticks_leave_the_state_alone(plants, robot):
    q, v = robot.nominal_q.copy(), np.ones(robot.nv)
    plants["rk4"].step(q, v, np.zeros(robot.nv), H, 0)
    np.testing.assert_array_equal(q, robot.nominal_q)
    np.testing.assert_array_equal(v, 1.0)


def test_closed_loop_on_mujoco_matches_our_plant_of_the_same_model(robot, twin, plants):
    from inertial_dr.bench.scenario import bench_scenario

    sc = bench_scenario(0.3)
    res_mj = simulate(sc, robot, plant=plants["semi_implicit_euler"])
    res_pin = simulate(sc, robot, plant=RigidBodyPlant(twin))
    assert np.abs(res_pin.error[:, :3]).max() > 1e-5  # the disturbance really moved the tool
    np.testing.assert_allclose(res_mj.error, res_pin.error, rtol=0, atol=1e-13)
    np.testing.assert_allclose(res_mj.q, res_pin.q, rtol=0, atol=1e-13)


def test_bad_input_gets_a_configuration_error(robot, twin):
    with pytest.raises(ConfigurationError, match="integrator"):
        MujocoPlant(robot, "euler")
    with pytest.raises(ConfigurationError, match="no source"):
        MujocoPlant(twin)  # built from a temporary file: no URDF to give MuJoCo


def test_a_state_mujoco_flags_unstable_comes_back_nan_not_reset(robot, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs the warning to ./MUJOCO_LOG.TXT
    plant = MujocoPlant(robot)
    q, v = robot.nominal_q.copy(), np.zeros(robot.nv)
    plant.step(q, v, np.full(robot.nv, 1e300), H, 3)
    assert np.isnan(q).all() and np.isnan(v).all()
    q, v = robot.nominal_q.copy(), np.zeros(robot.nv)  # the plant works again afterwards
    plant.step(q, v, np.zeros(robot.nv), H, 3)
    assert np.isfinite(q).all() and np.abs(q - robot.nominal_q).max() < 1e-3

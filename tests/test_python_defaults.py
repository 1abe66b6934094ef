"""Python defaults that work on every robot and base: the law the robot takes, gravity as the
base has it, a servo whose sampled loop is stable, one start-time name for every disturbance,
one name per robot, and a Robot that prints on one line."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import inertial_dr as idr
from inertial_dr.bases.disturbances import RandomSteps, Sine, Step
from inertial_dr.bases.spacecraft import FreeFloatingBase, WheelTorque
from inertial_dr.control.laws import JdaggerLaw, JddagLaw
from inertial_dr.core.errors import ConfigurationError, NotSphericalWristError
from inertial_dr.robots.catalog import robots_dir
from inertial_dr.robots.loading import arm_name, registered_name
from inertial_dr.sim import servo_setup
from inertial_dr.sim.scenario_file import load_scenario, save_scenario, scenario_to_dict


# ------------------------------------------------------------------ the law


def test_the_default_law_is_the_one_the_robot_takes():
    ur5 = idr.load_robot("ur5")
    with pytest.raises(NotSphericalWristError):  # what J‡ says of the UR5: the old default refused it
        JddagLaw().bind(ur5, ur5.nominal_q, np.eye(4))
    assert isinstance(idr.Scenario(duration_s=0.1, robot="ur5").law, JdaggerLaw)
    assert isinstance(idr.Scenario(duration_s=0.1).law, JddagLaw)  # the report's PUMA: J‡, as before
    run = idr.simulate(idr.Scenario(duration_s=0.2, robot="ur5", disturbance=Step("pan", 0.05, start_s=0.05)),
                       progress=False)
    assert np.isfinite(run.error).all() and len(run) > 10


def test_a_changed_scenario_chooses_its_defaults_again():
    panda = idr.Scenario(duration_s=0.1, robot="panda")
    assert panda.law.name == "jdagger" and panda.auto_fields == {"law", "gravity"}
    assert panda.with_(robot="cart_puma").law.name == "jddag"  # not the Panda's law carried over
    assert panda.with_(law=None).law is None


# ------------------------------------------------------------------ gravity


def test_gravity_defaults_from_the_base():
    microsat = idr.load_robot("ur5", base="microsat")
    wheel = WheelTorque(0.0, 0.1, [0.0, 0.0, 2.0])
    space = idr.Scenario(duration_s=0.2, robot=microsat.name, base=FreeFloatingBase(actuators=(wheel,)))
    assert space.gravity is False
    assert idr.Scenario(duration_s=0.1).gravity is True
    run = idr.simulate(space, progress=False)  # no setting needed in orbit
    assert np.isfinite(run.q).all() and len(run) > 10
    with pytest.raises(ConfigurationError, match="floats in zero gravity"):  # asked for, it is still refused
        idr.simulate(space.with_(gravity=True), progress=False)


# ------------------------------------------------------------------ the servo


def test_auto_servo_is_the_diagonal_where_stable_and_the_full_inertia_elsewhere():
    puma = idr.Scenario(duration_s=0.1)
    assert puma.servo_inertia == "auto"
    assert servo_setup.choose_servo_inertia(idr.sim.robot_for(puma), puma)[0] == "diagonal"
    panda = idr.Scenario(duration_s=0.1, robot="panda")
    choice, reason = servo_setup.choose_servo_inertia(idr.sim.robot_for(panda), panda)
    assert choice == "full" and "unstable on cart_panda" in reason


def test_the_panda_on_the_diagonal_servo_does_diverge(monkeypatch):
    """The oracle of auto's choice is the nonlinear run itself: with the start check removed (and
    the torques unclipped, so nothing bounds the unstable mode), the diagonal servo on the Panda
    blows up, while the default holds the tool."""
    sc = idr.Scenario(duration_s=0.4, robot="panda", disturbance=Step("pan", 0.05, start_s=0.02), torque_limits=False)
    held = idr.simulate(sc, progress=False)
    assert np.abs(held.error[:, :3]).max() < 0.02
    monkeypatch.setattr(servo_setup, "check_servo_decoupled", lambda *a, **k: None)
    with pytest.raises(idr.SimulationDivergedError):
        idr.simulate(sc.with_(servo_inertia="diagonal"), progress=False)


# ------------------------------------------------------------------ start times


@pytest.mark.parametrize("make", [lambda **t: Step("pan", 0.1, **t), lambda **t: Sine("pan", 0.1, 2.0, **t),
                                  lambda **t: RandomSteps("pan", "uniform", 0.01, 0.1, 2.0, **t)])
def test_every_disturbance_starts_at_start_s_and_the_old_name_still_reads(make):
    t = np.linspace(0.0, 2.0, 401)
    new = make(start_s=0.7)
    with pytest.warns(DeprecationWarning, match=r"\(t0_s=\) is deprecated: call it start_s"):
        old = make(t0_s=0.7)
    assert old.start_s == 0.7 and np.array_equal(old(t), new(t))
    assert np.all(new(t)[t < 0.7] == 0.0) and np.any(new(t)[t >= 0.7] != 0.0)
    with pytest.warns(DeprecationWarning, match="read start_s"):
        assert new.t0_s == 0.7
    with pytest.raises(ConfigurationError, match="give start_s, not both"):
        make(start_s=0.1, t0_s=0.2)


def test_a_scenario_file_with_the_old_name_still_reads(tmp_path):
    sc = idr.Scenario(duration_s=1.0, disturbance=Step("pan", 0.1, start_s=0.3))
    path = save_scenario(sc, tmp_path / "new.toml")
    text = path.read_text()
    assert "start_s = 0.3" in text and "t0_s" not in text
    old = tmp_path / "old.toml"
    old.write_text(text.replace("start_s = 0.3", "t0_s = 0.3"))
    with pytest.warns(DeprecationWarning):
        back = load_scenario(old)
    assert back.disturbance.start_s == 0.3 and scenario_to_dict(back) == scenario_to_dict(sc)


# ------------------------------------------------------------------ robots


def test_a_robot_prints_on_one_short_line():
    for spec, base in (("cart_puma", "cart"), ("ur5", "cart"), ("panda", "cart"), ("ship_ur5", "ship"),
                       ("microsat_kinova", "microsat"), ("ship_cart_puma", "ship")):
        robot = idr.load_robot(spec)
        text = repr(robot)
        assert "\n" not in text and len(text) < 120, text
        assert text.startswith(f"Robot({robot.name!r}, nq={robot.nq}, nv={robot.nv}, arm: ")
        assert text.endswith(f"base: {base})") and f"{robot.n_arm} joints" in text


def test_one_name_per_robot():
    assert registered_name("ur5") == "cart_ur5" == registered_name("cart_ur5") == idr.load_robot("ur5").name
    assert registered_name(None) == "cart_puma" and registered_name("ship_cart_puma") == "ship_cart_puma"
    assert arm_name("ship_ur5") == arm_name("cart_ur5") == "ur5" and arm_name("microsat_cart_puma") == "cart_puma"
    sc = idr.Scenario(duration_s=0.05, robot="ur5")
    assert sc.robot == "cart_ur5" and idr.simulate(sc, progress=False).meta["robot"] == "cart_ur5"


def test_a_urdf_arm_goes_on_a_ship_as_a_catalog_arm_does():
    """The tool's pose relative to the deck mount, at the nominal pose, is the plain URDF arm's
    tool pose relative to its root (an independent model, read as it is)."""
    path = robots_dir() / "ur_description/urdf/ur5_robot.urdf"
    plain = idr.load_robot(str(path))
    ship = idr.load_robot(str(path), base="ship")
    assert ship.name == f"ship_{path}" and idr.load_robot(ship.name).nq == ship.nq  # reloads by its name
    assert ship.arm_joints == plain.arm_joints and ship.base_kind == "ship"
    q = ship.nominal_q.copy()
    q[ship.arm_q] = np.linspace(-1.0, 1.0, ship.n_arm)
    data = ship.model.createData()
    pin.framesForwardKinematics(ship.model, data, q)
    mount, tool = data.oMf[ship.frame_id(ship.roles.mount)], data.oMf[ship.frame_id(ship.roles.tool)]
    pdata = plain.model.createData()
    qp = plain.nominal_q.copy()
    qp[plain.arm_q] = q[ship.arm_q]
    pin.framesForwardKinematics(plain.model, pdata, qp)
    expected = pdata.oMf[plain.frame_id(plain.roles.mount)].inverse() * pdata.oMf[plain.frame_id(plain.roles.tool)]
    assert np.allclose((mount.inverse() * tool).homogeneous, expected.homogeneous, atol=1e-12)


def test_the_shipped_scenario_files_use_the_new_name():
    files = sorted((Path(__file__).resolve().parents[1] / "examples" / "scenarios").glob("*.toml"))
    assert files
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        for path in files:
            load_scenario(path)

"""The orbit study behind `inertial-dr space`: its cases, its measures against the simulation,
the command's files and errors, the scenario where the fixed-base law loses the tool, the
scenario file and the viewer's bus."""

from __future__ import annotations

import base64
import json
import re

import numpy as np
import pinocchio as pin
import pytest

import inertial_dr as idr
from inertial_dr.bases.spacecraft import FreeFloatingBase, ThrusterPulse, WheelTorque
from inertial_dr.cli import main
from inertial_dr.control.laws import JdaggerLaw
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.sim.scenario import Scenario
from inertial_dr.sim.scenario_file import scenario_from_dict, scenario_to_dict
from inertial_dr.studies.orbit.cases import CASES, actuators_end_s, orbit_scenario
from inertial_dr.studies.orbit.report import JACOBIANS, SPACE_KEYS, jacobian_runs, space_robot, space_study
from inertial_dr.viz.viewer.runs import load_run


@pytest.fixture(scope="module")
def ur5():
    return idr.load_robot("ur5", base="microsat")


@pytest.mark.parametrize("case", sorted(set(CASES) - {"reach"}))
def test_every_disturbed_case_stops_its_actuators_before_the_run_ends(ur5, case):
    sc = orbit_scenario(ur5, case, JdaggerLaw(), CASES[case])
    assert 0 < actuators_end_s(sc.base) < sc.duration_s and not sc.gravity
    assert sc.base.law_jacobian == "generalized"


def test_orbit_scenarios_refuse_bad_input(ur5):
    with pytest.raises(ConfigurationError, match="needs at least 3 s"):
        orbit_scenario(ur5, "slew", JdaggerLaw(), 1.0)
    with pytest.raises(ConfigurationError, match="case"):
        orbit_scenario(ur5, "tumble", JdaggerLaw(), 5.0)
    with pytest.raises(ConfigurationError, match="not on a spacecraft"):
        orbit_scenario(idr.load_robot("ur5"), "slew", JdaggerLaw(), 5.0)
    with pytest.raises(ConfigurationError, match="bus"):
        space_robot("ur5", "asteroid")


def test_the_space_command_writes_its_files_and_its_numbers_check_out(tmp_path, capsys):
    out, saved = tmp_path / "space", tmp_path / "run.npz"
    code = main(["space", "--robot", "ur5", "--case", "thruster", "--duration", "1", "--quick", "--quiet",
                 "--out", str(out), "--save", str(saved)])
    assert code == 0, capsys.readouterr().err
    report = json.loads((out / "space.json").read_text())
    assert set(SPACE_KEYS) <= set(report)
    assert (out / "SPACE.md").read_text().startswith("# microsat_ur5 in orbit")
    assert (out / "space_runs.png").stat().st_size > 0 and (out / "space_singularities.png").stat().st_size > 0
    # the simulated tool twist is J* q̇_m plus the momentum's share; RK4 keeps the momentum
    assert report["jstar_residual"] < 1e-8 and report["momentum_drift_rel"] < 1e-9
    assert report["momentum_free"]["rk4"]["drift_rel"] < 1e-9
    assert report["base_attitude_change_rad"] > 0.05  # the thruster turned the bus
    run, robot = load_run(saved)  # the viewer's loader finds the arm on its bus
    assert robot.name == "microsat_ur5"
    assert run.q.shape[1] == robot.nq and run.v.shape[1] == robot.nv
    # the saved run is the one measured: its bus turned as reported
    quat = run.q[:, 3:7]
    angle = max(np.linalg.norm(pin.log3(pin.Quaternion(x).toRotationMatrix())) for x in quat)
    assert angle == pytest.approx(report["base_attitude_change_rad"], rel=1e-9)


@pytest.mark.parametrize("argv, match", [
    (["--case", "slew", "--duration", "1"], "needs at least 3 s"),
    (["--bus-mass", "-1"], "bus_mass_kg"),
    (["--law", "feedforward"], "no generalized-Jacobian form"),
    (["--law", "ik"], "'ik' law has no generalized-Jacobian form"),
    (["--strength", "0"], "strength"),
])
def test_bad_space_options_give_one_error_line(tmp_path, capsys, argv, match):
    assert main(["space", "--quick", "--quiet", "--out", str(tmp_path / "x"), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("inertial-dr: error:") and re.search(match, err[0])
    assert not (tmp_path / "x" / "space.json").exists()


def test_the_fixed_base_law_loses_the_tool_where_the_law_on_jstar_holds_it(tmp_path):
    """A UR5 on a 15 kg bus, the bus slewed ≈ 57° by its wheel: J† on J* holds the tool; J† on
    the fixed-base Jacobian lets it go."""
    r = space_study("ur5", "jdagger", "slew", 8.0, tmp_path, bus_mass_kg=15.0, strength=0.5, quick=True)
    star, fixed = r["runs"]["generalized"], r["runs"]["fixed"]
    assert star["outcome"] == "held" and star["max_position_error_m"] < 0.015
    assert fixed["outcome"] != "held" and fixed["final_position_error_m"] > 0.05
    assert star["base_attitude_change_rad"] > np.radians(50)


def test_the_two_laws_runs_share_a_batch_and_equal_their_runs_one_at_a_time(ur5, monkeypatch):
    """J* and the fixed-base Jacobian in one lockstep batch: each run as the study made them one
    at a time (the free-flyer's ABA is one call per member, so bit for bit)."""
    from inertial_dr.sim import batch

    sizes = []
    real = batch.simulate_batch
    monkeypatch.setattr(batch, "simulate_batch", lambda scs, *a, **k: sizes.append(len(scs)) or real(scs, *a, **k))
    args = (ur5, "thruster", JdaggerLaw(), 1.0)
    together = jacobian_runs(*args)
    alone = jacobian_runs(*args, batch_size=1)
    assert sizes == [2, 1, 1]
    for jacobian in JACOBIANS:
        (_, a, diverged_a), (_, b, diverged_b) = together[jacobian], alone[jacobian]
        assert diverged_a == diverged_b
        for name in ("t", "q", "v", "tau", "error", "delta_theta_d"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=f"{jacobian} {name}")


def test_a_free_floating_scenario_round_trips_through_a_scenario_file():
    base = FreeFloatingBase(actuators=(ThrusterPulse(0.1, 0.2, [1, 0, 0], [0, 0.3, 0]),
                                       WheelTorque(1.0, 1.0, [0, 0, 2.0], 4.0, np.pi / 2)), law_jacobian="fixed")
    sc = Scenario(duration_s=2.0, base=base, gravity=False, robot="ur5")
    back = scenario_from_dict(scenario_to_dict(sc)).base
    assert back.law_jacobian == "fixed" and back.describe() == base.describe()
    for t in (0.15, 1.3):
        np.testing.assert_array_equal(back.wrench(t), base.wrench(t))


@pytest.mark.parametrize("arm", ["ur5", None])  # None: the bundled PUMA, whose visuals come from its URDF
def test_the_viewer_draws_the_bus_where_the_model_puts_it(arm):
    import umsgpack

    import inertial_dr.viz.viewer as V

    ur5 = idr.load_robot(arm, base="microsat")
    q = ur5.nominal_q.copy()
    q[ur5.base_q] = pin.SE3ToXYZQUAT(pin.SE3(pin.rpy.rpyToMatrix(0.1, 0.2, 0.3), np.array([0.5, 0.0, 0.2])))
    with V.Viewer(ur5) as viewer:
        viewer.reset()
        viewer.draw(q)
        html = viewer.static_html()
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([^"]+)"\)', html)
    commands = [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]
    tf = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in commands if c["type"] == "set_transform"}
    data = ur5.model.createData()
    pin.framesForwardKinematics(ur5.model, data, q)
    np.testing.assert_allclose(tf["/meshcat/robot/visuals/bus_box"], data.oMf[ur5.frame_id("bus")].homogeneous, atol=1e-9)


def test_the_kinematic_loop_gain_on_orbit_is_one_for_jstar_and_jstar_jinv_for_the_fixed_law(ur5):
    from inertial_dr.kinematics.generalized_jacobian import generalized_jacobian
    from inertial_dr.studies.orbit.cases import kinematic_loop_eigenvalues

    np.testing.assert_allclose(kinematic_loop_eigenvalues(ur5, JdaggerLaw(), "generalized"), 1.0, atol=1e-10)
    q = ur5.nominal_q
    data = ur5.model.createData()
    pin.computeJointJacobians(ur5.model, data, q)
    J = pin.getFrameJacobian(ur5.model, data, ur5.frame_id(ur5.roles.tool), pin.LOCAL_WORLD_ALIGNED)[:, ur5.arm_v]
    expected = np.sort_complex(np.linalg.eigvals(generalized_jacobian(ur5, q) @ np.linalg.inv(J)))
    np.testing.assert_allclose(np.sort_complex(kinematic_loop_eigenvalues(ur5, JdaggerLaw(), "fixed")), expected,
                               atol=1e-10)
    assert expected.real.min() < 0.9  # the bus's reaction slows the fixed-base law's loop


def test_the_loop_hands_the_law_the_jacobian_its_base_names(ur5):
    from inertial_dr.sim.engine import Run

    cart = idr.load_robot("ur5")
    assert Run(cart, [Scenario(duration_s=0.01, law=JdaggerLaw(), robot="ur5")]).members[0].law.jacobian == "fixed"
    for jacobian in ("generalized", "fixed"):
        run = Run(ur5, [orbit_scenario(ur5, "thruster", JdaggerLaw(), 1.0, jacobian)])
        assert run.members[0].law.jacobian == jacobian


def test_the_path_is_a_half_cosine_from_zero_to_the_displacement():
    from inertial_dr.sim.reference import half_cosine_offset

    d = np.array([0.0, 0.1, 0.0])
    np.testing.assert_allclose(half_cosine_offset(d, 2.0, [0.0, 1.0, 2.0, 3.0]), [[0, 0, 0], [0, 0.05, 0], [0, 0.1, 0], [0, 0.1, 0]],
                               atol=1e-15)


def test_in_the_reach_case_the_tool_arrives_and_the_law_on_jstar_follows_the_path_closer(ur5):
    from inertial_dr.sim.loop import simulate
    from inertial_dr.studies.orbit.cases import REACH_DISPLACEMENT_M, run_measures

    measures = {}
    for jacobian in ("generalized", "fixed"):
        sc = orbit_scenario(ur5, "reach", JdaggerLaw(), 3.0, jacobian, "rk4")
        res = simulate(sc, robot=ur5)
        measures[jacobian] = m = run_measures(ur5, sc, res)
        moved = res.T_0_E[-1, :3, 3] - res.T_0_E[0, :3, 3]  # straight from the poses, not the path model
        np.testing.assert_allclose(moved, REACH_DISPLACEMENT_M, atol=2e-3)
        assert m["base_attitude_change_rad"] > np.radians(2)  # the bus reacts to the arm
        assert m["momentum_drift_rel"] < 1e-9  # nothing external acts
    assert measures["generalized"]["max_angle_error_rad"] < 0.5 * measures["fixed"]["max_angle_error_rad"]
    assert measures["generalized"]["max_position_error_m"] < measures["fixed"]["max_position_error_m"]

"""`inertial-dr simulate` on every base (the cart, a ship, a microsat or spacecraft bus, a motion
log): the run is the one the Python API gives for the same parts, it saves, reloads and shows in
the viewer; scenario files changed by --set and by the options beside them; bad input is one
line and exit code 2."""

from __future__ import annotations

import contextlib
import io
import math
from pathlib import Path

import numpy as np
import pytest

from inertial_dr.bases.recorded import RecordedMotionBase
from inertial_dr.bases.ship import ShipBase
from inertial_dr.bases.waves import WIND_SEA_DIRECTIONS, SeaState
from inertial_dr.cli import main
from inertial_dr.control.laws import DlsLaw, JdaggerLaw, JddagLaw
from inertial_dr.robots import load_robot
from inertial_dr.sim import Scenario, SimResult, simulate
from inertial_dr.sim.scenario_file import load_scenario, save_scenario, scenario_to_dict
from inertial_dr.studies.cirsse130 import cases as X
from inertial_dr.studies.orbit.cases import orbit_scenario

STEP = Path(__file__).resolve().parents[1] / "examples" / "scenarios" / "step_10deg_with.toml"


@pytest.fixture(scope="module")
def motion_log(tmp_path_factory) -> Path:
    """A 1.5 s log of a gently heaving, rolling and pitching platform (angles in degrees)."""
    t = np.arange(0.0, 1.5001, 0.05)
    path = tmp_path_factory.mktemp("log") / "motion.csv"
    rows = [f"{x:.2f},{0.01 * np.sin(2 * x):.6f},0,{0.02 * np.sin(3 * x):.6f},{np.sin(1.5 * x):.6f},"
            f"{0.5 * np.sin(x):.6f},0" for x in t]
    path.write_text("t,x,y,z,roll_deg,pitch_deg,yaw_deg\n" + "\n".join(rows) + "\n")
    return path


def _expected(base: str, log: Path) -> tuple[list[str], Scenario]:
    """The options of a short run on ``base``, and its scenario built through the Python API."""
    if base == "cart":
        return (["--case", "step_10deg", "--duration", "0.3"],  # the command line's servo: auto
                X.scenario("step_10deg", duration_s=0.3, servo_inertia="auto"))
    if base == "ship":
        sea = SeaState(hs_m=1.0, tp_s=8.0, heading_rad=math.pi / 2, n_frequencies=10)
        return (["--base", "ship", "--hs", "1", "--heading", "90", "--frequencies", "10", "--ramp", "0.2", "--duration",
                 "0.3"],
                Scenario(duration_s=0.3, base=ShipBase(sea, ramp_s=0.2), law=JddagLaw(), robot="ship_cart_puma"))
    if base == "log":
        return (["--base", "log", "--motion-log", str(log), "--deck-position", "0.5", "0", "0.2", "--duration", "0.3"],
                Scenario(duration_s=0.3, base=RecordedMotionBase(str(log), deck_position_m=[0.5, 0.0, 0.2]),
                         law=JddagLaw(), robot="ship_cart_puma"))
    arm = "ur5" if base == "microsat" else "cart_puma"
    robot = load_robot(None if arm == "cart_puma" else arm, base=base)
    law = JdaggerLaw() if arm == "ur5" else JddagLaw()  # auto: by the wrist of the arm on its bus
    return (["--base", base, "--robot", arm, "--case", "thruster", "--duration", "1"],
            orbit_scenario(robot, "thruster", law, 1.0))


@pytest.fixture(scope="module")
def saved_runs(tmp_path_factory, motion_log):
    """``run(base)``: (options, the scenario built in Python, the saved .npz, the CSV, what was
    printed) of the CLI's run on ``base``, run once per module."""
    done = {}

    def run(base: str):
        if base not in done:
            argv, expected = _expected(base, motion_log)
            folder = tmp_path_factory.mktemp(base)
            saved, csv = folder / "run.npz", folder / "run.csv"
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                assert main(["simulate", "--quiet", *argv, "--save", str(saved), "--csv", str(csv)]) == 0
            done[base] = argv, expected, saved, csv, out.getvalue()
        return done[base]

    return run


BASES = ["cart", "ship", "microsat", "spacecraft", "log"]


@pytest.mark.parametrize("base", BASES)
def test_a_run_on_each_base_is_the_python_apis_and_saves_and_reloads(saved_runs, base):
    argv, expected, saved, csv, printed = saved_runs(base)
    law = "jdagger" if "ur5" in argv else "jddag"  # auto: the law the arm's wrist takes
    assert f"on {expected.robot_name} ({law}): " in printed
    run = SimResult.load(saved)
    np.testing.assert_array_equal(run.q, simulate(expected).q)
    back = run.scenario()  # the run's own record reads back as the scenario built in Python
    assert {k: v for k, v in scenario_to_dict(back).items() if k != "name"} == \
        {k: v for k, v in scenario_to_dict(expected).items() if k != "name"}
    assert back.gravity is (base not in ("microsat", "spacecraft"))  # in orbit, none
    assert csv.read_text().startswith("t_s,") and len(csv.read_text().splitlines()) == len(run) + 1


@pytest.mark.parametrize("base", BASES)
def test_a_saved_run_on_each_base_shows_in_the_viewer(tmp_path, saved_runs, base):
    html = tmp_path / "run.html"
    assert main(["view", "--load", str(saved_runs(base)[2]), "--html", str(html)]) == 0
    assert html.stat().st_size > 10_000


def test_the_live_viewer_builds_the_same_run_from_the_same_options(tmp_path, motion_log):
    argv, _ = _expected("log", motion_log)
    html = tmp_path / "live.html"
    assert main(["view", *argv, "--html", str(html)]) == 0 and html.stat().st_size > 10_000


def _one_line(capsys, argv) -> str:
    """Run the CLI: exit code 2 and exactly one line on stderr, an error."""
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("inertial-dr: error: "), err
    return err[0].removeprefix("inertial-dr: error: ")


@pytest.fixture
def no_run(monkeypatch):
    """Bad input is found before any simulation."""
    import inertial_dr.sim

    def refuse(*args, **kwargs):
        raise AssertionError("a simulation started")

    monkeypatch.setattr(inertial_dr.sim, "simulate", refuse)


@pytest.mark.parametrize("argv, message", [
    (["--base", "log"], "--base log needs --motion-log FILE.csv (columns t,x,y,z,roll,pitch,yaw)"),
    (["--base", "log", "--motion-log", "{tmp}/none.csv"], "no motion log at {tmp}/none.csv"),
    (["--base", "log", "--motion-log", "{tmp}/unsorted.csv"], "{tmp}/unsorted.csv: times must increase; row 3 goes "
                                                              "back from t = 0.05 s"),
    (["--base", "log", "--motion-log", "{tmp}/header.csv"], "{tmp}/header.csv: the header needs roll (rad) or roll_deg"),
    (["--motion-log", "{tmp}/unsorted.csv"], "--motion-log is an option of --base log; this run's base is cart"),
    (["--hs", "2"], "--hs is an option of --base ship; this run's base is cart"),
    (["--base", "microsat", "--deck-position", "0", "0", "1"],
     "--deck-position is an option of --base ship or log; this run's base is spacecraft"),
    (["--sensor", "mru5"], "--sensor is an option of --base ship; this run's base is cart"),
    (["--base", "log", "--motion-log", "{tmp}/log.csv", "--sensor", "perfect"],
     "--sensor is an option of --base ship; this run's base is log"),
    (["--base", "ship", "--strength", "2"], "--strength is an option of --base microsat or spacecraft; this run's "
                                            "base is ship"),
    (["--base", "ship", "--case", "step_10deg"], "--case step_10deg is not a case of the ship base, which takes no "
                                                 "--case (its motion is its case)"),
    (["--base", "microsat", "--case", "step_10deg"], "--case step_10deg is not a case of the microsat base, which "
                                                     "takes slew, sine, thruster, reach"),
    (["--case", "slew"], "--case slew is not a case of the cart base, which takes step_10deg, "),
    (["--base", "ship", "--robot", "{tmp}/arm.urdf"], "URDF file not found: {tmp}/arm.urdf"),
    (["--base", "ship", "--hs", "10", "--tp", "4"], "base.sea: Hs 10 m with Tp 4 s is steeper than a sea can be"),
    (["--base", "microsat", "--case", "slew", "--duration", "1"], "the 'slew' case needs at least 3 s, got 1 s"),
    (["--base", "log", "--motion-log", "{tmp}/log.csv", "--duration", "9"],
     "duration_s = 9 s is longer than the 1.5 s the recorded base's motion covers"),
])
def test_bad_base_input_is_one_line_before_any_run(tmp_path, capsys, motion_log, no_run, argv, message):
    (tmp_path / "log.csv").write_text(motion_log.read_text())
    lines = motion_log.read_text().splitlines()
    (tmp_path / "unsorted.csv").write_text("\n".join(lines[:3] + [lines[3].replace("0.10,", "0.02,", 1)] + lines[4:]))
    (tmp_path / "header.csv").write_text("t,x,y,z,r,pitch,yaw\n" + "\n".join(lines[1:]))
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert _one_line(capsys, ["simulate", "--quiet", *argv]).startswith(message.replace("{tmp}", str(tmp_path)))


# ------------------------------------------------------------------- scenario files, --set


def _saved(tmp_path, capsys, *argv) -> Scenario:
    """The scenario `simulate` runs for ``argv`` (as --save-scenario writes it), its run kept short."""
    out = tmp_path / "ran.toml"
    assert main(["simulate", "--quiet", *argv, "--save-scenario", str(out)]) == 0, capsys.readouterr().err
    return load_scenario(out)


def test_options_beside_a_scenario_file_change_it_and_its_name(tmp_path, capsys):
    sc = _saved(tmp_path, capsys, "--scenario", str(STEP), "--robot", "ur5", "--law", "dls", "--duration", "0.2")
    assert (sc.robot, type(sc.law), sc.duration_s) == ("cart_ur5", DlsLaw, 0.2)
    assert sc.disturbance.amplitude == load_scenario(STEP).disturbance.amplitude  # the rest is the file's
    assert sc.name == "step_10deg_with [robot=cart_ur5, law=DlsLaw, duration_s=0.2]"
    sc = _saved(tmp_path, capsys, "--scenario", str(STEP), "--kc", "0.5", "--sigma-min", "0.05", "--servo-inertia",
                "full", "--duration", "0.2")
    assert type(sc.law) is JddagLaw and sc.servo_inertia == "full" and sc.law.sigma_min == 0.05
    np.testing.assert_array_equal(sc.law.Kc, 0.5 * np.eye(6))
    assert _saved(tmp_path, capsys, "--scenario", str(STEP), "--no-rejection", "--duration", "0.2").law is None


def test_servo_and_integrator_beside_a_file_change_it_only_when_given(tmp_path, capsys):
    assert load_scenario(STEP).servo_inertia == "diagonal" and load_scenario(STEP).integrator == "event_rk4"
    sc = _saved(tmp_path, capsys, "--scenario", str(STEP), "--duration", "0.2")
    assert (sc.servo_inertia, sc.integrator) == ("diagonal", "event_rk4")  # the file's, not the options' defaults
    sc = _saved(tmp_path, capsys, "--scenario", str(STEP), "--servo-inertia", "auto", "--integrator", "rk4",
                "--duration", "0.2")
    assert (sc.servo_inertia, sc.integrator) == ("auto", "rk4")  # auto, the default, given: the file's changed
    assert sc.name == "step_10deg_with [servo_inertia=auto, integrator=rk4, duration_s=0.2]"


def test_the_integrator_option_runs_that_scheme_on_any_base(tmp_path, capsys):
    sc = _saved(tmp_path, capsys, "--case", "step_10deg", "--duration", "0.2", "--integrator", "semi_implicit_euler")
    assert sc.integrator == "semi_implicit_euler"
    sc = _saved(tmp_path, capsys, "--base", "microsat", "--robot", "ur5", "--case", "thruster", "--duration", "1",
                "--integrator", "rk4")
    assert (sc.integrator, sc.robot) == ("rk4", "microsat_ur5")
    assert _saved(tmp_path, capsys, "--case", "step_10deg", "--duration", "0.2").integrator == "event_rk4"


@pytest.mark.parametrize("name, mount, on_it", [
    ("cart_puma", "ship", "ship_cart_puma"), ("ur5", "cart", "cart_ur5"), ("cart_ur5", "microsat", "microsat_ur5"),
    ("ship_ur5", "cart", "cart_ur5"), ("ship_cart_puma", "cart", "cart_puma"), ("arm.urdf", "cart", "arm.urdf"),
    ("arm.urdf", "ship", "ship_arm.urdf"),
])
def test_a_robot_on_another_base_is_its_arm_there(name, mount, on_it):
    from inertial_dr.cli.scenarios import mount_of, robot_on

    assert robot_on(name, mount) == on_it and mount_of(on_it) == mount


def test_sea_options_beside_a_ship_scenario_change_its_sea(tmp_path, capsys):
    ship = Scenario(duration_s=0.2, base=ShipBase(SeaState(1.0, 8.0, n_frequencies=10), ramp_s=0.2),
                    law=JddagLaw(), robot="ship_cart_puma", name="aft deck")
    path = save_scenario(ship, tmp_path / "ship.toml")
    sc = _saved(tmp_path, capsys, "--scenario", str(path), "--heading", "45", "--tp", "6", "--spreading", "2",
                "--seed", "4")
    assert sc.base.sea.heading_rad == pytest.approx(math.pi / 4, rel=1e-15)
    assert (sc.base.sea.tp_s, sc.base.sea.spreading_s, sc.base.sea.n_directions) == (6.0, 2.0, WIND_SEA_DIRECTIONS)
    assert (sc.base.sea.seed, sc.base.sea.hs_m, sc.sensor.seed) == (4, 1.0, 4)
    assert sc.name == ("aft deck [base.sea.tp_s=6, base.sea.heading_deg=45, base.sea.spreading_s=2, "
                       f"base.sea.n_directions={WIND_SEA_DIRECTIONS}] [seed=4]")


def test_a_ship_run_measures_through_the_sensor_seastate_names(tmp_path, capsys):
    """`--sensor mru5` runs the Python API's ship scenario with an MRU 5 (the run equal to the
    bit), `--sensor perfect` is the default run; beside a ship's scenario file it changes the
    file's sensor, and `--seed` its seed."""
    from inertial_dr.sim import SensorModel

    ship = ["--base", "ship", "--hs", "2", "--frequencies", "10", "--ramp", "0.5", "--duration", "2"]
    saved = tmp_path / "mru.npz"
    assert main(["simulate", "--quiet", *ship, "--sensor", "mru5", "--save", str(saved)]) == 0
    assert "sensor: mru5: Kongsberg Seatex MRU 5 (datasheet: roll and pitch 0.02°" in capsys.readouterr().out
    sea = SeaState(hs_m=2.0, tp_s=8.0, n_frequencies=10)
    expected = Scenario(duration_s=2.0, base=ShipBase(sea, ramp_s=0.5), law=JddagLaw(), robot="ship_cart_puma",
                        sensor=SensorModel.mru("mru5"))
    run = SimResult.load(saved)
    assert run.scenario().sensor == SensorModel.mru("mru5") and run.t[-1] > 1.99
    np.testing.assert_array_equal(run.q, simulate(expected).q)
    assert not np.array_equal(run.q, simulate(expected.with_(sensor=SensorModel())).q)  # the MRU moved the run
    short = [*ship[:-1], "0.2"]
    assert _saved(tmp_path, capsys, *short, "--sensor", "perfect").sensor == SensorModel() == \
        _saved(tmp_path, capsys, *short).sensor
    path = save_scenario(expected.with_(duration_s=0.2, name="aft deck"), tmp_path / "ship.toml")
    sc = _saved(tmp_path, capsys, "--scenario", str(path), "--sensor", "mru3", "--seed", "7")
    assert sc.sensor == SensorModel.mru("mru3", seed=7)


def test_set_changes_a_scenario_file_or_the_options_run_in_degrees_where_the_key_says(tmp_path, capsys):
    sc = _saved(tmp_path, capsys, "--scenario", str(STEP), "--set", "duration_s=0.2", "--set",
                "disturbance.amplitude_deg=5", "--set", "law={kind = 'JdaggerLaw', sigma_min = 0.05}")
    assert sc.duration_s == 0.2 and sc.disturbance.amplitude == pytest.approx(math.pi / 36, rel=1e-15)
    assert type(sc.law) is JdaggerLaw and sc.law.sigma_min == 0.05
    sc = _saved(tmp_path, capsys, "--base", "ship", "--duration", "0.2", "--frequencies", "10", "--set",
                "base.sea.hs_m=0.5", "--set", "base.ramp_s=0.1")
    assert (sc.base.sea.hs_m, sc.base.ramp_s, sc.base.sea.n_frequencies) == (0.5, 0.1, 10)
    assert sc.name == "ship Hs 2 m Tp 8 s heading 180 deg [base.sea.hs_m=0.5, base.ramp_s=0.1]"


@pytest.mark.parametrize("argv, message", [
    (["--scenario", str(STEP), "--set", "speed=2"],
     "a scenario has no field(s) ['speed']; fields: ['arm_gains', 'base', 'disturbance', 'duration_s', 'friction', "),
    (["--scenario", str(STEP), "--set", "disturbance.amp=0.1"],
     "disturbance: Step has no field(s) ['amp']; fields: ['amplitude', 'joint', 'start_s']"),
    (["--scenario", str(STEP), "--set", "duration_s=abc"], "duration_s: expected a number, got 'abc'"),
    (["--scenario", str(STEP), "--set", "law.sigma_min=-1"], "law: sigma_min must be >= 0"),
    (["--scenario", str(STEP), "--set", "duration_s"], "expected path.to.field=value (e.g. duration_s=2), got "),
    (["--scenario", str(STEP), "--set", "disturbance.amplitude_deg=5", "--set", "disturbance.amplitude=0.1"],
     "disturbance: give amplitude or amplitude_deg, not both"),
    (["--scenario", str(STEP), "--duration", "1", "--set", "duration_s=2"], "duration_s is set twice: give it once"),
    (["--duration", "1", "--set", "duration_s=2"], "duration_s is set twice, by an option and by --set: give it once"),
    (["--integrator", "rk4", "--set", "integrator=rk4"],
     "integrator is set twice, by an option and by --set: give it once"),
    (["--scenario", str(STEP), "--case", "step_20deg"], "--case does not apply beside --scenario, whose file has "
                                                        "chosen it; change the file's fields with --set"),
    (["--scenario", str(STEP), "--base", "ship"], "--base does not apply beside --scenario"),
    (["--scenario", str(STEP), "--strength", "2"], "--strength does not apply beside --scenario"),
    (["--scenario", str(STEP), "--hs", "2"], "--hs is an option of --base ship; this run's base is cart"),
])
def test_bad_scenario_changes_are_one_line_before_any_run(capsys, no_run, argv, message):
    assert _one_line(capsys, ["simulate", "--quiet", *argv]).startswith(message)


def test_another_robot_beside_a_file_keeps_the_files_law_which_may_refuse_it(capsys):
    line = _one_line(capsys, ["simulate", "--quiet", "--scenario", str(STEP), "--robot", "ur5"])
    assert line.startswith("the J‡ law needs a spherical wrist; cart_ur5 has") and "--law jdagger" in line


def test_every_base_the_option_offers_is_run_here():
    from inertial_dr.cli.options import BASE_KINDS

    assert BASES == list(BASE_KINDS)

"""Scenario files: a Scenario round-trips through TOML exactly, and the shipped case files are
the report's cases."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from inertial_dr.bases.disturbances import RandomSteps, Sampled, Sine, Step
from inertial_dr.bases.cart import CartBase
from inertial_dr.cli import main
from inertial_dr.control import JdaggerLaw, PIDGains, default_arm_gains
from inertial_dr.core.errors import ConfigurationError, ResultFileNotFoundError
from inertial_dr.sim import Scenario, Schedule, SensorModel, SimResult, simulate
from inertial_dr.sim.scenario_file import load_scenario, save_scenario, scenario_to_dict
from inertial_dr.sim.scenario_overrides import with_seed
from inertial_dr.studies.cirsse130 import cases as X

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "scenarios"


def _rich_scenario():
    """Every kind of part, with values that do not print exactly in decimal."""
    return Scenario(
        duration_s=0.25,
        disturbance=Sine("pan", np.radians(7.3), 1.7, phase_rad=0.1) + Step("tilt", 1 / 3, 0.05)
        + RandomSteps("track", "normal", 1e-3, 0.01, 1.0, seed=11)
        + Sampled(np.array([0.0, 0.1, 0.2]), np.array([0.0, 0.01, -0.02]), joint="pan"),
        law=JdaggerLaw(Kc=np.diag([1.0, 0.9, 0.8, 1.1, 1.2, 2 / 3]), sigma_min=0.07),
        base=CartBase(eta0=[0.01, 0.02, -0.03], gains=PIDGains([4e4, 2e3, 3e3], [1e4, 5e2, 6e2], [9e3, 4e2, 5e2])),
        theta0=np.radians([4.1, -20.2, 160.3, 0.4, 40.5, 0.6]),
        arm_gains=default_arm_gains(6).scaled(1.1),
        schedule=Schedule(0.0003, 15, 12, 17),
        sensor=SensorModel(noise_position_m=1e-4, noise_angle_rad=2e-4, delay_s=0.0072, seed=5),
        name="every part",
    )


def test_scenario_to_toml_to_scenario_simulates_bit_identically(tmp_path, robot):
    sc = _rich_scenario()
    back = load_scenario(save_scenario(sc, tmp_path / "s.toml"))
    assert scenario_to_dict(back) == scenario_to_dict(sc)
    a, b = simulate(sc, robot), simulate(back, robot)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.error, b.error)


def test_a_saved_run_reruns_from_its_own_record(tmp_path, robot):
    sc = X.scenario("sine_10deg_4s", duration_s=0.2)
    saved = SimResult.load(simulate(sc, robot).save(tmp_path / "run.npz"))
    np.testing.assert_array_equal(simulate(saved.scenario(), robot).q, saved.q)


def test_shipped_case_files_are_the_reports_cases():
    files = X.case_files()
    assert sorted(p.name for p in EXAMPLES.glob("*.toml")) == sorted(files)
    for name, text in files.items():
        assert (EXAMPLES / name).read_text() == text
    sc = load_scenario(EXAMPLES / "step_10deg_with.toml")
    assert scenario_to_dict(sc) == scenario_to_dict(X.scenario("step_10deg"))


def test_seed_sets_every_seed():
    sc = with_seed(_rich_scenario(), 42)
    d = scenario_to_dict(sc)
    assert d["sensor"]["seed"] == 42
    assert [t["seed"] for t in d["disturbance"]["terms"] if t["kind"] == "RandomSteps"] == [42]


@pytest.mark.parametrize("text, message", [
    ("duration_s = ", "not a TOML file"),
    ("name = 'x'", "needs duration_s"),
    ("duration_s = 1.0\nspeed = 2", r"no field\(s\) \['speed'\]"),
    ("duration_s = 1.0\n[law]\nkind = 'Foo'", "unknown kind 'Foo'"),
    ("duration_s = 1.0\n[law]\nkind = 'JddagLaw'\nsigma = 0.1", r"JddagLaw has no field\(s\) \['sigma'\]"),
    ("duration_s = 1.0\n[law]\nkind = 'JddagLaw'\nsigma_min = -1.0", "sigma_min must be >= 0"),
    ("duration_s = -1.0", "duration_s must be > 0"),
])
def test_bad_scenario_files_are_one_line_errors(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigurationError, match=message):
        load_scenario(path)


def test_missing_file_and_callable_disturbance_are_refused(tmp_path):
    with pytest.raises(ResultFileNotFoundError):
        load_scenario(tmp_path / "none.toml")
    with pytest.raises(ConfigurationError, match="cannot be written"):
        save_scenario(Scenario(duration_s=1.0, disturbance=lambda t: np.zeros(3)), tmp_path / "c.toml")


def test_simulate_command_runs_a_scenario_file_with_a_seed_and_writes_csv(tmp_path, capsys):
    csv = tmp_path / "run.csv"
    assert main(["simulate", "--scenario", str(EXAMPLES / "random_uniform_0.5deg_with.toml"), "--duration", "0.2",
                 "--seed", "3", "--quiet", "--csv", str(csv)]) == 0
    lines = csv.read_text().splitlines()  # a plain CSV: the header first, the provenance in run.csv.json
    assert (tmp_path / "run.csv.json").is_file()
    header = lines[0].split(",")
    assert header[:5] == ["t_s", "error_x_m", "error_y_m", "error_z_m", "error_phi_rad"]
    assert "q_joint_2" in header and "tau_joint_9" in header and len(lines) - 1 == 56
    data = np.loadtxt(lines[1:], delimiter=",")
    assert data.shape == (56, len(header)) and data[1, 0] == pytest.approx(0.0036)


def test_to_dataframe_has_the_columns_or_names_the_missing_extra(robot, monkeypatch):
    from inertial_dr.core.errors import MissingDependencyError

    result = simulate(X.scenario("step_10deg", duration_s=0.1), robot)
    cols = result.columns()
    assert all(v.shape == (len(result),) for v in cols.values())
    np.testing.assert_array_equal(cols["q_joint_5"], result.q[:, 4])
    np.testing.assert_array_equal(cols["error_phi_rad"], result.error[:, 3])
    pd = pytest.importorskip("pandas", reason="pandas is the optional 'data' extra")
    frame = result.to_dataframe()
    assert isinstance(frame, pd.DataFrame) and list(frame.columns) == list(cols)
    monkeypatch.setitem(__import__("sys").modules, "pandas", None)
    with pytest.raises(MissingDependencyError, match=r"inertial_dr\[data\]"):
        result.to_dataframe()


LAW = "duration_s = 1.0\n[law]\n"
SUM = "duration_s = 1.0\n[disturbance]\nkind = 'Sum'\n"
STEPS = "duration_s = 1.0\n[disturbance]\nkind = 'RandomSteps'\njoint = 'pan'\ndistribution = 'normal'\nscale = 0.01\n"


@pytest.mark.parametrize("text, message", [
    (LAW + "kind = 'JddagLaw'\nKc = ['a', 'b']", "law.Kc: expected a number or an array of numbers, got ['a', 'b']"),
    (LAW + "kind = 'JddagLaw'\nKc = [[1.0, 0.0], [1.0]]", "law.Kc: rows of unequal lengths, got [[1.0, 0.0], [1.0]]"),
    (LAW + "kind = 'JddagLaw'\nKc = [[[1.0]]]", "law.Kc: at most 2 nested lists (a matrix), got [[[1.0]]]"),
    (LAW + "kind = 'JddagLaw'\nKc = [1.0, nan]", "law.Kc: values must be finite, got [1.0, nan]"),
    (LAW + "kind = 'JddagLaw'\nsigma_min = 'x'", "law.sigma_min: expected a number, got 'x'"),
    (LAW + "kind = ['JddagLaw']", "law: kind must be the name of a part, got ['JddagLaw']"),
    ("duration_s = 1.0\ntheta0 = ['x', 'y']", "theta0: expected an array of numbers, got ['x', 'y']"),
    ("duration_s = 1.0\ntheta0 = 3.0", "theta0: expected an array of numbers, got 3.0"),
    ("duration_s = 1.0\nname = 3", "name: expected a string, got 3"),
    ("duration_s = 1.0\ngravity = 1", "gravity: expected true or false, got 1"),
    ("duration_s = 1.0\n[sensor]\nkind = 'Schedule'", "sensor: expected a SensorModel table, got a Schedule"),
    (SUM + "terms = [{kind = 'Step', joint = 'pan', amplitude = 0.1}, 3]",
     "disturbance.terms: expected a list of Disturbance tables, got [{'kind': 'Step', 'joint': 'pan', 'amplitude': 0.1}, 3]"),
    (SUM + "terms = []", "disturbance: a Sum needs at least one term"),
    (STEPS + "sample_period_s = 0.1\nduration_s = 1.0\nseed = -5", "disturbance: seed must be >= 0, got -5"),
    (STEPS + "sample_period_s = 1e-300\nduration_s = 1e300",
     "disturbance: a RandomSteps of 1e+300 s every 1e-300 s draws inf samples; at most 10000000 are allowed"),
    ("duration_s = 2.0\nlog_every = 100000000000",
     "log_every must be at most 555 for a 2 s run to log at least 2 samples, got 100000000000"),
    ("duration_s = 2.0\n[sensor]\nkind = 'SensorModel'\ndelay_s = 1e12",
     "sensor delay_s (1e+12 s) must be at most the run's duration_s (2 s)"),
    ("duration_s = 1e400", "duration_s: expected a finite number, got inf"),
    ("duration_s = 1.0\nlog_every = 100000000000000000000000000000000000000", "log_every must be at most "),
])
def test_hostile_values_in_a_scenario_file_are_one_line_errors_naming_the_field(tmp_path, text, message):
    path = tmp_path / "T.toml"
    path.write_text(text)
    with pytest.raises(ConfigurationError) as info:
        load_scenario(path)
    assert message in str(info.value) and "\n" not in str(info.value)


def _nested_sums(n: int) -> str:
    """n Sums, each the only term of the one above, written with table headers."""
    header, lines = "disturbance", ["duration_s = 1.0"]
    for _ in range(n):
        lines += [f"[{header}]" if header == "disturbance" else f"[[{header}]]", "kind = 'Sum'"]
        header += ".terms"
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("text, message", [
    (LAW + "kind = 'JddagLaw'\nKc = " + "[" * 5000 + "1.0" + "]" * 5000, "nested too deeply"),
    ("duration_s = 1.0\ndisturbance = " + "{kind = 'Sum', terms = [" * 3000 + "{kind = 'Zero'}" + "]}" * 3000,
     "nested too deeply"),
    (_nested_sums(3000), "nested too deeply"),  # tomllib alone would take most of a minute on these headers
    (_nested_sums(40), "disturbance.terms[0].terms[0]"),
    (_nested_sums(40), "parts nested deeper than 16"),
])
def test_deeply_nested_arrays_and_sums_are_refused_not_a_recursion_error(tmp_path, text, message):
    path = tmp_path / "T.toml"
    path.write_text(text)
    with pytest.raises(ConfigurationError, match=re.escape(message)):
        load_scenario(path)


def test_the_cli_shows_a_scenario_files_error_in_one_line(tmp_path, capsys):
    path = tmp_path / "T.toml"
    path.write_text(LAW + "kind = 'JddagLaw'\nKc = [[1.0, 0.0], [1.0]]\n")
    assert main(["simulate", "--scenario", str(path), "--quiet"]) == 2
    assert capsys.readouterr().err == (
        "inertial-dr: error: law.Kc: rows of unequal lengths, got [[1.0, 0.0], [1.0]]\n")


@pytest.mark.parametrize("name", ["run\u0000\r1", "tab\there", "bell\u0007 del\u007f", "quote\" back\\slash", "é ü ∞"])
def test_a_name_with_control_characters_round_trips_through_the_file(tmp_path, name):
    sc = Scenario(duration_s=0.1, name=name)
    assert load_scenario(save_scenario(sc, tmp_path / "s.toml")).name == name


def test_a_name_that_is_not_unicode_text_is_refused_when_saving(tmp_path):
    with pytest.raises(ConfigurationError, match="lone surrogate"):
        save_scenario(Scenario(duration_s=0.1, name="bad \ud800"), tmp_path / "s.toml")
    assert not (tmp_path / "s.toml").exists()


def test_a_scenario_file_that_is_not_utf8_or_too_large_is_refused(tmp_path, monkeypatch):
    from inertial_dr.core import inputs

    path = tmp_path / "T.toml"
    path.write_bytes(b"duration_s = 1.0\nname = '\xff'\n")
    with pytest.raises(ConfigurationError, match=rf"scenario file {path} is not UTF-8 text: byte 0xff at offset 25"):
        load_scenario(path)
    monkeypatch.setattr(inputs, "MAX_TEXT_BYTES", 8)
    with pytest.raises(ConfigurationError, match=rf"scenario file {path} is larger than 8 bytes"):
        load_scenario(path)


def test_a_scenario_from_python_data_nested_thousands_deep_is_refused():
    from inertial_dr.sim.scenario_file import scenario_from_dict

    deep = 1.0
    for _ in range(5000):
        deep = [deep]
    with pytest.raises(ConfigurationError, match=r"^theta0: at most 2 nested lists \(a matrix\), got a list nested too"):
        scenario_from_dict({"duration_s": 1.0, "theta0": deep})

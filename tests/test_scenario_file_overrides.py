"""Scenario files: angles in degrees where the key says so, and changes by dotted path
(``with_overrides``, the reading of ``simulate --set``) checked exactly as the file is."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from inertial_dr.bases.disturbances import Sine, Step
from inertial_dr.bases.ship import ShipBase
from inertial_dr.bases.waves import SeaState
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.core.toml_writer import dumps
from inertial_dr.sim import Scenario
from inertial_dr.sim.scenario_file import load_scenario, save_scenario, scenario_to_dict
from inertial_dr.sim.scenario_overrides import parse_override, with_overrides, with_seed

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "scenarios"
STEP = EXAMPLES / "step_10deg_with.toml"


def _file(tmp_path, text: str) -> Path:
    path = tmp_path / "s.toml"
    path.write_text(text)
    return path


def test_an_amplitude_in_degrees_reads_as_the_shipped_file_in_radians(tmp_path):
    text = STEP.read_text().replace("amplitude = 0.17453292519943295", "amplitude_deg = 10")
    assert "amplitude_deg = 10" in text
    sc = load_scenario(_file(tmp_path, text))
    assert scenario_to_dict(sc) == scenario_to_dict(load_scenario(STEP))
    assert sc.disturbance.amplitude == pytest.approx(math.pi / 18, rel=1e-15, abs=0)


@pytest.mark.parametrize("table, key, field, degrees", [
    ("[disturbance]\nkind = 'Sine'\njoint = 'tilt'\namplitude = 0.1\nperiod_s = 4.0\n", "phase_deg", "phase_rad", 30.0),
    ("[disturbance]\nkind = 'Sine'\njoint = 'pan'\nperiod_s = 4.0\n", "amplitude_deg", "amplitude", -7.5),
    ("[disturbance]\nkind = 'RandomSteps'\njoint = 'pan'\ndistribution = 'normal'\nsample_period_s = 0.1\n"
     "duration_s = 1.0\n", "scale_deg", "scale", 0.25),
    ("[sensor]\nkind = 'SensorModel'\n", "noise_angle_deg", "noise_angle_rad", 0.5),
])
def test_each_angle_key_in_degrees_gives_its_radian_field(tmp_path, table, key, field, degrees):
    sc = load_scenario(_file(tmp_path, f"duration_s = 1.0\n{table}{key} = {degrees}\n"))
    part = sc.sensor if table.startswith("[sensor]") else sc.disturbance
    assert getattr(part, field) == pytest.approx(degrees * math.pi / 180, rel=1e-15)


def test_a_ships_heading_in_degrees_is_its_heading_in_radians(tmp_path):
    text = ("duration_s = 1.0\nrobot = 'ship_cart_puma'\nlaw = 'none'\n[base]\nkind = 'ShipBase'\n"
            "[base.sea]\nkind = 'SeaState'\nhs_m = 1.0\ntp_s = 8.0\nheading_deg = 90\n")
    assert load_scenario(_file(tmp_path, text)).base.sea.heading_rad == pytest.approx(math.pi / 2, rel=1e-15)


@pytest.mark.parametrize("table, message", [
    ("[disturbance]\nkind = 'Step'\njoint = 'pan'\namplitude = 0.1\namplitude_deg = 5\n",
     "disturbance: give amplitude or amplitude_deg, not both"),
    ("[disturbance]\nkind = 'Sine'\njoint = 'pan'\namplitude = 0.1\nperiod_s = 2.0\nphase_rad = 0.0\nphase_deg = 5\n",
     "disturbance: give phase_rad or phase_deg, not both"),
    ("[disturbance]\nkind = 'Step'\njoint = 'track'\namplitude_deg = 5\n",
     "disturbance: amplitude_deg is an angle, but joint 'track' slides (m): give amplitude"),
    ("[disturbance]\nkind = 'Step'\njoint = 'pan'\namplitude_deg = 'x'\n",
     "disturbance.amplitude_deg: expected a number, got 'x'"),
    ("[disturbance]\nkind = 'Step'\njoint = 'pan'\namplitude = 0.1\nt0_deg = 5\n",
     "disturbance: Step has no field(s) ['t0_deg']; fields: ['amplitude', 'joint', 'start_s']"),
])
def test_degrees_beside_radians_or_on_a_sliding_joint_are_refused_in_one_line(tmp_path, table, message):
    with pytest.raises(ConfigurationError) as info:
        load_scenario(_file(tmp_path, f"duration_s = 1.0\n{table}"))
    assert str(info.value) == message


# ----------------------------------------------------------------------------- overrides


@pytest.mark.parametrize("text, expected", [
    ("duration_s=2", ("duration_s", 2)),
    (" law.sigma_min = 0.05 ", ("law.sigma_min", 0.05)),
    ("law=none", ("law", "none")),
    ("robot=ur5", ("robot", "ur5")),
    ("theta0=[0.1, -0.2]", ("theta0", [0.1, -0.2])),
    ("gravity=false", ("gravity", False)),
    ("name='a b'", ("name", "a b")),
    ("law={kind = 'DlsLaw', damping = 0.1}", ("law", {"kind": "DlsLaw", "damping": 0.1})),
    ("name=x\ny = 2", ("name", "x\ny = 2")),  # one value, never a second key
])
def test_an_override_is_a_path_and_a_toml_value_or_a_word(text, expected):
    assert parse_override(text) == expected


@pytest.mark.parametrize("text", ["duration_s", "=2", " =2"])
def test_an_override_without_a_path_is_refused(text):
    with pytest.raises(ConfigurationError, match=r"expected path.to.field=value \(e.g. duration_s=2\)"):
        parse_override(text)


def test_overrides_change_only_their_fields_and_the_name_says_so():
    sc = load_scenario(STEP)
    out = with_overrides(sc, [("duration_s", 2), ("law.sigma_min", 0.05), ("disturbance.amplitude_deg", 5)])
    before, after = scenario_to_dict(sc), scenario_to_dict(out)
    assert out.duration_s == 2.0 and out.law.sigma_min == 0.05
    assert out.disturbance.amplitude == pytest.approx(math.pi / 36, rel=1e-15)  # the degrees replaced the radians
    assert out.name == "step_10deg_with [duration_s=2, law.sigma_min=0.05, disturbance.amplitude_deg=5]"
    changed = {k for k in before if before[k] != after[k]}
    assert changed == {"duration_s", "law", "disturbance", "name"}
    assert {k for k in before["law"] if before["law"][k] != after["law"][k]} == {"sigma_min"}
    assert with_overrides(sc, [("duration_s", 2), ("name", "mine")]).name == "mine"
    assert with_overrides(sc, [("duration_s", 2)], rename=False).name == sc.name


def test_overrides_reach_parts_absent_from_the_scenario_and_items_of_a_list():
    sc = Scenario(duration_s=1.0, disturbance=Step("pan", 0.1) + Sine("tilt", 0.05, 2.0), name="two")
    out = with_overrides(sc, [("disturbance.terms.1.period_s", 4), ("reference", {"kind": "ToolPath",
                                                                                  "displacement_m": [0, 0.1, 0],
                                                                                  "duration_s": 1.0})])
    assert out.disturbance.terms[1].period_s == 4.0 and out.disturbance.terms[0].amplitude == 0.1
    np.testing.assert_array_equal(out.reference.displacement_m, [0.0, 0.1, 0.0])


def _file_error(tmp_path, sc, path: str, value) -> str:
    """The error load_scenario gives for a file of ``sc`` with ``path`` set to ``value`` by hand."""
    data = scenario_to_dict(sc)
    node, keys = data, path.split(".")
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = value
    with pytest.raises(ConfigurationError) as info:
        load_scenario(_file(tmp_path, dumps(data)))
    return str(info.value)


@pytest.mark.parametrize("path, value", [
    ("duration_s", "abc"),
    ("duration_s", -1.0),
    ("law.sigma_min", -1.0),
    ("law.Kc", [[1.0, 0.0], [1.0]]),
    ("disturbance.joint", "elbow"),
    ("schedule.servo_ticks", 0),
    ("gravity", 1),
    ("sensor.delay_s", 1e12),
])
def test_a_bad_override_value_is_refused_exactly_as_the_file_would_be(tmp_path, path, value):
    sc = load_scenario(STEP)
    with pytest.raises(ConfigurationError) as info:
        with_overrides(sc, [(path, value)])
    assert str(info.value) == _file_error(tmp_path, sc, path, value) and "\n" not in str(info.value)


@pytest.mark.parametrize("path, message", [
    ("speed", "a scenario has no field(s) ['speed']; fields: ['arm_gains', 'base', 'disturbance', 'duration_s', "),
    ("law.sigma", "law: JddagLaw has no field(s) ['sigma']; fields: ['Kc', 'sigma_min']"),
    ("base.sea.hs_m", "base: CartBase has no field(s) ['sea']; fields: ['eta0', 'gains']"),
    ("disturbance.amplitude_rad", "disturbance: Step has no field(s) ['amplitude_rad']; fields: ['amplitude', 'joint'"),
    ("law..Kc", "'law..Kc': a path is field names joined by dots, e.g. base.sea.hs_m"),
])
def test_a_bad_override_key_is_one_line_naming_it_and_the_keys_there_are(path, message):
    with pytest.raises(ConfigurationError) as info:
        with_overrides(load_scenario(STEP), [(path, 1.0)])
    assert str(info.value).startswith(message) and "\n" not in str(info.value)


def test_a_field_set_twice_is_refused():
    with pytest.raises(ConfigurationError, match=r"^duration_s is set twice: give it once$"):
        with_overrides(load_scenario(STEP), [("duration_s", 1.0), (" duration_s", 2.0)])


def test_an_overridden_scenario_round_trips_through_its_file(tmp_path):
    sc = with_overrides(load_scenario(STEP), [("disturbance.amplitude_deg", 3), ("law", {"kind": "DlsLaw"})])
    assert scenario_to_dict(load_scenario(save_scenario(sc, tmp_path / "o.toml"))) == scenario_to_dict(sc)


def test_the_seed_reaches_a_ships_sea():
    sc = Scenario(duration_s=1.0, base=ShipBase(SeaState(1.0, 8.0, seed=1)), robot="ship_cart_puma", law=None)
    assert with_seed(sc, 9).base.sea.seed == 9 and sc.base.sea.seed == 1

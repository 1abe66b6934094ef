"""`inertial-dr seastate --configurations FILE.toml`: the ranking is a second path to each
configuration's own map, so its figures and order must be those of the plain command run on
each configuration alone; a bad file is refused in one line before any run."""

from __future__ import annotations

import csv
import re

import pytest

from inertial_dr.cli import main
from inertial_dr.studies.seastate.estimates import Cell

#: The map of the tests: 2 Hs x 2 Tp, head seas.
GRID = ("hs = [1.0, 2.0]\ntp = [6.0, 8.0]\nrecords = 2\nrecord = 1.0\nramp = 0.5\nfrequencies = 20\n"
        "long-crested = true\n")
#: Three configurations, told apart by robot and law.
CONFIGS = [("ur5-dls", "ur5", "dls", []), ("ur5-jdagger", "ur5", "jdagger", []),
           ("puma-midship", "cart_puma", "jddag", ["--deck-position", "0", "0", "4"])]


def _record(within, errors=None, status="ok", **scores):
    s = {"within_tolerance_pct": within, "error_within_pct": within if errors is None else errors,
         "p95_position_m": 0.01, "p95_angle_rad": 0.001, "lost_to_joint_pct": 0.0, "lost_to_speed_pct": 0.0,
         "lost_to_torque_pct": 0.0, "joint_limit_hits": 0, "speed_limit_hits": 0, "torque_limit_hits": 0, **scores}
    return {"status": status, "seastate": s, "integration_error_rad": 1e-9}


#: Each configuration's cells {(hs, tp): records}: ur5-dls fails at Hs 2 Tp 8 by joint speed;
#: ur5-jdagger fails at Hs 1 Tp 8 and every Hs 2 cell by the law; the PUMA is operable everywhere but Hs 2 Tp 6,
#: which diverged (reach), and its Hs 1 Tp 8 cell is narrower than ur5-dls's.
SHARES = {
    ("cart_ur5", "dls"): {(1.0, 6.0): [_record(99.0), _record(99.5)], (1.0, 8.0): [_record(97.0), _record(99.0)],
                          (2.0, 6.0): [_record(96.0), _record(98.0)],
                          (2.0, 8.0): [_record(80.0, 99.0, lost_to_speed_pct=19.0),
                                       _record(82.0, 99.5, lost_to_speed_pct=17.5)]},
    ("cart_ur5", "jdagger"): {(1.0, 6.0): [_record(99.0), _record(99.5)], (1.0, 8.0): [_record(70.0), _record(75.0)],
                              (2.0, 6.0): [_record(60.0), _record(70.0)], (2.0, 8.0): [_record(50.0), _record(55.0)]},
    ("cart_puma", "jddag"): {(1.0, 6.0): [_record(99.9), _record(99.8)], (1.0, 8.0): [_record(99.0), _record(99.2)],
                               (2.0, 6.0): [_record(99.0), _record(30.0, status="diverged")],
                               (2.0, 8.0): [_record(98.0), _record(98.5)]},
}


@pytest.fixture
def fake_map(monkeypatch):
    """Every map on the cells of SHARES instead of runs, its figures not drawn; the maps asked for
    are kept."""
    import inertial_dr.studies.seastate.report as report
    import inertial_dr.sweep.seastate as sweep_seastate

    monkeypatch.setattr(report, "operability_heatmaps", lambda *args, **kwargs: None)
    monkeypatch.setattr(report, "convergence_plot", lambda *args, **kwargs: None)

    asked = []

    def fake(robot, laws, hs, tp, headings, setup, **kwargs):
        asked.append((robot, tuple(laws), setup))
        (law,) = laws
        return [Cell(f"ship_{robot}", law, h, t, 180.0, tuple(records))
                for (h, t), records in SHARES[(robot, law)].items()]

    monkeypatch.setattr(sweep_seastate, "operability_map", fake)
    return asked


def _file(tmp_path, text: str):
    path = tmp_path / "configurations.toml"
    path.write_text(text)
    return str(path)


def _configurations() -> str:
    text = GRID
    for name, robot, law, extra in CONFIGS:
        text += f'[[configuration]]\nname = "{name}"\nrobot = "{robot}"\nlaw = "{law}"\n'
        if extra:
            text += f"deck-position = [{', '.join(extra[1:])}]\n"
    return text


def _plain(tmp_path, capsys, robot, law, extra) -> tuple[float, float, float, float]:
    """The plain command on one configuration: its printed yearly figures and Hs limit."""
    argv = ["seastate", "--robot", robot, "--law", law, "--hs", "1", "2", "--tp", "6", "8", "--records", "2",
            "--record", "1", "--ramp", "0.5", "--frequencies", "20", "--long-crested", "--quiet", *extra,
            "--out", str(tmp_path / law)]
    assert main(argv) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if "yearly operability" in x)
    m = re.search(r"yearly operability ([\d.]+) % \(on the estimates ([\d.]+) %, at most ([\d.]+) %\), "
                  r"Hs limit ([\d.]+) m", line)
    return tuple(float(x) for x in m.groups())


def test_the_ranking_has_the_figures_and_order_of_each_configurations_own_map(tmp_path, capsys, fake_map):
    plain = {name: _plain(tmp_path / name, capsys, robot, law, extra) for name, robot, law, extra in CONFIGS}
    out = tmp_path / "ranked"
    assert main(["seastate", "--configurations", _file(tmp_path, _configurations()), "--quiet",
                 "--out", str(out)]) == 0
    setups = [setup for _, _, setup in fake_map]
    assert setups[:3] == setups[3:]  # the plain maps' setups, cell for cell
    with open(out / "configurations.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["scatter"] for r in rows] == ["north_atlantic"] * 3
    expected = sorted(plain, key=lambda n: (-plain[n][0], -plain[n][1], -plain[n][2]))
    assert [r["configuration"] for r in rows] == expected
    for r in rows:
        low, est, high, limit = plain[r["configuration"]]
        assert [round(float(r[k]), 1) for k in ("operability_pct", "estimate_pct", "high_pct")] == [low, est, high]
        assert float(r["hs_limit_m"]) == limit
    limiting = {r["configuration"]: r["limiting"] for r in rows}
    assert limiting == {"ur5-dls": "joint speed (1) at Hs 2 m", "ur5-jdagger": "the law (1) at Hs 1 m",
                        "puma-midship": "reach (1) at Hs 2 m"}
    assert (out / "puma-midship" / "SEASTATE.md").exists()
    assert not any(plain[n][0] == plain[m][0] for n in plain for m in plain if n < m)  # the order is decided


def test_the_markdown_shows_each_configurations_interval_and_the_statistic(tmp_path, capsys, fake_map):
    out = tmp_path / "ranked"
    assert main(["seastate", "--configurations", _file(tmp_path, _configurations()), "--quiet",
                 "--out", str(out)]) == 0
    md = (out / "CONFIGURATIONS.md").read_text()
    with open(out / "configurations.csv") as f:
        for r in csv.DictReader(f):
            low, est, high = (f"{float(r[k]):.1f}" for k in ("operability_pct", "estimate_pct", "high_pct"))
            assert re.search(rf"\| {r['rank']} \| {r['configuration']} \| .* \| {low} \| {est} / {high} \| "
                             rf"{r['hs_limit_m']} \| {re.escape(r['limiting'])} \|", md), r
    assert "the 3-hour statistic of offshore practice is `--records 9 --record 1200`" in md
    assert "world-wide scatter table" in md and "not bundled" in md


def test_the_command_line_overrides_the_file_and_a_configuration_the_top_level(tmp_path, capsys, fake_map):
    text = _configurations().replace("records = 2\n", "records = 4\nseed = 3\n")
    assert main(["seastate", "--configurations", _file(tmp_path, text), "--records", "2", "--quiet",
                 "--out", str(tmp_path / "o")]) == 0
    setups = [setup for _, _, setup in fake_map]
    assert [(s.records, s.seed) for s in setups] == [(2, 3)] * 3
    assert [s.deck_position_m for s in setups] == [(-20.0, 0.0, 4.0), (-20.0, 0.0, 4.0), (0.0, 0.0, 4.0)]


def _refused(capsys, fake_map, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("inertial-dr: error: "), err
    assert fake_map == []  # before any run
    return err.strip()


ONE = '[[configuration]]\nname = "a"\nrobot = "ur5"\nlaw = "dls"\n'


@pytest.mark.parametrize("text, message", [
    (GRID + ONE.replace('law = "dls"', 'lawz = "dls"'), "configuration 1 (a): unknown key 'lawz'; keys: name, "),
    ("colour = 1\n" + GRID + ONE, "configurations.toml: unknown key 'colour'"),
    (GRID + ONE.replace('"ur5"', '"nosuchrobot"'), "configuration a: "),
    (GRID + ONE + ONE, "two configurations are named 'a'; give each its own name"),
    (GRID.replace("hs = [1.0, 2.0]", "hs = []") + ONE, "hs takes a non-empty list, got []"),
    (GRID, "give the configurations as a non-empty list of [[configuration]] tables"),
    (GRID + "configuration = []\n", "give the configurations as a non-empty list of [[configuration]] tables"),
    (GRID.replace("records = 2", 'records = "two"') + ONE, "records takes an integer, got 'two'"),
    (GRID.replace("records = 2", "records = 2.5") + ONE, "records takes an integer, got 2.5"),
    (GRID + ONE + "long-crested = 1\n", "long-crested takes true or false, got 1"),
    (GRID + ONE + "deck-position = [1, 2]\n", "deck-position takes a list of 3 numbers, got [1, 2]"),
    (GRID + ONE + 'pose = "upside-down"\n', "pose: invalid choice: 'upside-down'"),
    (GRID + ONE + "record = -1\n", "record: must be a positive number, got -1"),
    (GRID + ONE.replace('law = "dls"', 'law = "dls,jdagger"'), "law takes one name (a string)"),
    (GRID + ONE.replace('law = "dls"', 'law = "predictive"') + "posture-gain = 0.1\n",
     "law 'predictive' has no posture term"),
    (GRID + ONE.replace('name = "a"', 'name = "a b"'), "give it a name of letters, digits"),
    (GRID + ONE.replace('robot = "ur5"\n', ""), "configuration 1 (a): give its robot"),
    ("hs = [1.0, 2.0\n" + ONE, "is not a TOML file"),
])
def test_a_bad_configurations_file_is_refused_in_one_line_before_any_run(tmp_path, capsys, fake_map, text,
                                                                         message):
    err = _refused(capsys, fake_map, ["seastate", "--configurations", _file(tmp_path, text), "--quiet",
                                      "--out", str(tmp_path / "o")])
    assert message in err


def test_a_law_on_the_command_line_beside_the_file_is_refused(tmp_path, capsys, fake_map):
    err = _refused(capsys, fake_map, ["seastate", "--configurations", _file(tmp_path, GRID + ONE), "--law", "dls",
                                      "--out", str(tmp_path / "o")])
    assert err.endswith("--law beside --configurations: each configuration names its law in the file")


def test_the_example_file_reads_as_the_issues_configurations(tmp_path):
    from pathlib import Path

    from inertial_dr.cli import build_parser
    from inertial_dr.cli.configurations import read_configurations

    example = Path(__file__).resolve().parents[1] / "examples" / "configurations_hs25.toml"
    args = build_parser().parse_args(["seastate", "--configurations", str(example), "--out", str(tmp_path)])
    got = [(ns.robot, ns.law, ns.pose, ns.platform, ns.posture_gain) for ns in read_configurations(example, args)]
    assert got == [("cart_ur10", ["jdagger"], "sea", "none", 0.0), ("cart_ur5", ["jdagger"], "sea", "none", 0.0),
                   ("cart_panda", ["jdagger"], "sea", "none", 0.1), ("cart_xarm7", ["jdagger"], "sea", "none", 0.1),
                   ("cart_kinova", ["jdagger"], "sea", "none", 0.0), ("cart_ur5", ["dls"], "sea", "none", 0.0),
                   ("cart_ur5", ["predictive"], "sea", "none", 0.0), ("cart_ur5", ["jdagger"], "sea", "hexapod", 0.0)]
    ns = read_configurations(example, args)[0]
    assert (ns.hs, ns.tp, ns.heading, ns.deck_position, ns.records, ns.record) == (
        [0.5, 1.0, 1.5, 2.0, 2.5, 3.0], [6.0, 8.0, 10.0, 12.0], [180.0], [-20.0, 0.0, 4.0], 9, 1200.0)


def test_a_posture_gain_reaches_every_cells_jdagger_law_and_is_refused_without_one():
    from inertial_dr.core.errors import ConfigurationError
    from inertial_dr.studies.seastate.cells import SeaStateSetup, cell_scenario, ship_robot

    robot = ship_robot("ur5")
    setup = SeaStateSetup(record_s=1.0, n_frequencies=20, spreading_s=0.0, posture_gain=0.1)
    assert cell_scenario(robot, "jdagger", 1.0, 8.0, 180.0, setup).law.posture_gain == 0.1
    assert cell_scenario(robot, "jdagger", 1.0, 8.0, 180.0, SeaStateSetup(record_s=1.0)).law.posture_gain == 0.0
    with pytest.raises(ConfigurationError, match="law 'dls' has no posture term"):
        cell_scenario(robot, "dls", 1.0, 8.0, 180.0, setup)
    with pytest.raises(ConfigurationError, match="posture_gain"):
        SeaStateSetup(record_s=1.0, posture_gain=-0.1)


def test_a_map_with_a_posture_gain_runs_and_says_so(tmp_path, capsys, fake_map):
    """The servo line's scenario has no law ("none"): the posture gain must leave it alone."""
    argv = ["seastate", "--robot", "ur5", "--law", "jdagger", "--posture-gain", "0.1", "--hs", "1", "2", "--tp", "6",
            "8", "--records", "2", "--record", "1", "--ramp", "0.5", "--frequencies", "20", "--long-crested", "--quiet",
            "--out", str(tmp_path)]
    assert main(argv) == 0
    assert [setup.posture_gain for _, _, setup in fake_map] == [0.1]
    assert "* **Posture term** of the law: k = 0.1," in (tmp_path / "SEASTATE.md").read_text()

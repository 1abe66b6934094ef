"""Every command speaks one option vocabulary: the table below names each option a command may
have and what it means; a command with an option outside it fails. The shared options
(``--out``, ``--robot``, ``--law``, ``--case``, ``--servo-inertia``) are held to one definition
(cli/options.py), and each old spelling still reads, with one warning line."""

from __future__ import annotations

import argparse
import json

import pytest

from inertial_dr import cli
from inertial_dr.cli import build_parser, options

#: Every option of every command, and what it means. One name, one meaning.
VOCABULARY = {
    "--help": "show the command's help",
    # the shared vocabulary, each defined once in cli/options.py
    "--out": "the output folder (DIR), default out/<command>; a one-file command writes DIR/<its file>",
    "--robot": "the robot: a registered name (cart_puma, ur5, cart_ur5, ...) or a URDF path",
    "--law": "a kinematic law by name (auto: the robot's own; none: off); several where a command compares them",
    "--case": "a case of the command's study by name; several where the study runs several",
    "--servo-inertia": "the arm servo's inertia scaling: auto (diag M where stable, else full), diagonal, full",
    # the run
    "--duration": "each run's length, s",
    "--kc": "the scalar gain k_c (a sweep: one run per value)",
    "--sigma-min": "the law's singular-value threshold σ_min",
    "--no-rejection": "no law (the same as --law none)",
    "--seed": "the seed of the command's random parts",
    "--quick": "coarse and short: a smoke run",
    "--quiet": "no progress output",
    "--scenario": "a scenario file (TOML) to run",
    "--save-scenario": "write the scenario as a TOML file",
    "--save": "also save the run as .npz (seastate: each cell's first record, into a folder)",
    "--csv": "also save the run as CSV",
    "--base": "the base the robot stands on (cart, ship, microsat, spacecraft, a recorded motion)",
    "--set": "override one scenario field: path.to.field=value",
    "--motion-log": "the recorded 6-DOF base motion (CSV) that --base log runs on",
    # the viewer
    "--load": "a run saved by simulate --save",
    "--html": "write a self-contained HTML file of the run",
    "--speed": "playback speed, x real time",
    "--fps": "frames drawn per second",
    "--host": "the address the viewer's page listens on",
    "--port": "the viewer's web port",
    "--open": "open the page in the browser",
    "--no-wait": "do not wait for a browser",
    "--exit": "exit once the run is shown",
    # many runs
    "--workers": "local worker processes",
    "--scheduler": "a Dask scheduler to run on",
    "--stall-timeout": "stop when no run has finished (or moved) for this long, s",
    "--amplitude-deg": "sine amplitudes, deg",
    "--period": "sine periods, s",
    "--seeds": "this many seeds of the random disturbance (Monte Carlo)",
    "--joint": "the disturbed platform joint",
    "--sections": "only these benchmark sections",
    # the report's study
    "--q-deg": "a configuration of the bundled robot (q1 in m, others in deg)",
    "--plant": "the plant model: testbed or ideal",
    "--no-ablation": "skip the runs with each testbed effect off",
    "--no-limit": "skip the step probes of the stability limit",
    "--no-stability": "leave the stability analysis out of REPORT.md",
    "--no-sim": "skip the validation by nonlinear simulation",
    "--maxiter": "generations of the fit",
    "--popsize": "members per parameter of the fit",
    "--store": "replace the stored calibration",
    "--check": "only check that the generated files are up to date",
    # a ship at sea (one value each for a run, several for a map)
    "--hs": "significant wave height(s), m",
    "--tp": "peak period(s), s",
    "--heading": "wave direction(s) relative to the bow, deg",
    "--gamma": "JONSWAP peak enhancement",
    "--spreading": "cos-2s directional spreading exponent",
    "--long-crested": "long-crested seas (the same as --spreading 0)",
    "--directions": "directions of a spread sea",
    "--frequencies": "frequency components of the sea",
    "--vessel": "the RAO table: a name or a CSV",
    "--deck-position": "the arm's mount on the deck (or from a motion log's reference point), m",
    "--ramp": "the sea's smooth start, s",
    "--record": "each record's scored length, s",
    "--records": "independent records per cell, each its own seed",
    "--limit-share-pct": "the share of samples at an actuator limit still counted within tolerance, %",
    "--tolerance-cm": "position tolerance, cm",
    "--tolerance-deg": "angle tolerance, deg",
    "--required-pct": "the time within tolerance an operable cell needs (the lower bound of its 90 % interval), %",
    "--scatter": "the wave scatter diagram: a name or a CSV",
    "--sensor": "what the law measures the tool with: a motion reference unit preset, or perfect",
    "--pose": "the arm's start pose: nominal (the robot's) or sea (the largest deck-motion envelope)",
    "--platform": "what carries the arm on the deck: nothing, or a motion-compensated hexapod",
    "--posture-gain": "the J† law's null-space posture gain",
    "--configurations": "a file (TOML) of configurations, each run as its own map and ranked",
    # a spacecraft in orbit
    "--bus": "the spacecraft bus",
    "--bus-mass": "another bus mass, kg",
    "--integrator": "the plant's integration scheme (beside a scenario file: instead of the file's)",
    "--strength": "scales the bus actuators",
}
#: Old spellings, read for one deprecation period (hidden from --help): old → the option it is now.
DEPRECATED = {"--json": "--out", "--laws": "--law", "--cases": "--case", "--urdf": "--robot"}
#: Commands that take several laws or cases; everywhere else one.
MANY = {"--law": {"seastate", "compare"}, "--case": {"reproduce", "compare"}}
#: Commands that run the closed loop (they take --servo-inertia).
CLOSED_LOOP = {"simulate", "view", "sweep", "seastate", "space", "stability"}
#: Commands that write only the files their options name (no --out folder).
NO_OUT = {"summary", "simulate", "view", "completion"}
#: --out's default where it is not out/<command>: urdf keeps the repository's own folder up to date.
OUT_DEFAULT = {"urdf": "urdf"}


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


SUBS = _subparsers()


def _option(command: str, name: str) -> argparse.Action | None:
    return next((a for a in SUBS[command]._actions if name in a.option_strings), None)


@pytest.mark.parametrize("command", sorted(SUBS))
def test_every_option_is_in_the_vocabulary(command):
    names = {o for a in SUBS[command]._actions for o in a.option_strings if o.startswith("--")}
    outside = sorted(names - set(VOCABULARY) - set(DEPRECATED))
    assert outside == [], f"`inertial-dr {command}` has options outside the vocabulary: {outside}"


@pytest.mark.parametrize("command", sorted(SUBS))
def test_out_is_a_folder_defaulting_to_out_command(command):
    out = _option(command, "--out")
    assert (out is None) == (command in NO_OUT)
    if out is not None:
        assert out.metavar == "DIR" and out.type is options.file_path
        assert out.default == OUT_DEFAULT.get(command, f"out/{command}")


@pytest.mark.parametrize("command", sorted(SUBS))
def test_robot_law_case_and_servo_come_from_the_shared_definitions(command):
    robot = _option(command, "--robot")
    if robot is not None:
        assert robot.type is options.robot_spec and robot.metavar == "NAME_OR_URDF"
    for name in ("--law", "--case"):
        action = _option(command, name)
        if action is not None:
            assert isinstance(action, options.Names)
            assert action.many == (command in MANY[name]), f"{command} {name}"
    servo = _option(command, "--servo-inertia")
    assert (servo is not None) == (command in CLOSED_LOOP)
    if servo is not None:
        assert tuple(servo.choices) == ("auto", "diagonal", "full") and servo.default == "auto"


@pytest.mark.parametrize("command", sorted(SUBS))
def test_old_spellings_are_hidden_and_read_as_the_new_option(command):
    for old, new in DEPRECATED.items():
        action = _option(command, old)
        if action is not None:
            assert action.help == argparse.SUPPRESS
            assert action.dest == _option(command, new).dest


def _parse(argv):
    return build_parser().parse_args(argv)


@pytest.mark.parametrize("argv", [["compare", "--law", "jddag,dls"], ["compare", "--law", "jddag", "--law", "dls"],
                                  ["compare", "--law", "jddag", "dls"]])
def test_several_laws_are_comma_separated_repeated_or_spaced(argv):
    assert _parse(argv).law == ["jddag", "dls"]


def test_one_law_where_one_makes_sense_and_several_are_refused_in_one_line(capsys):
    assert _parse(["simulate", "--law", "dls"]).law == "dls"
    assert _parse(["simulate"]).law == "auto"
    for argv in (["simulate", "--law", "jddag,dls"], ["space", "--law", "jddag", "--law", "dls"]):
        with pytest.raises(SystemExit) as exit_:
            _parse(argv)
        assert exit_.value.code == 2
        assert capsys.readouterr().err.splitlines()[-1].endswith("argument --law: takes one law here, got jddag, dls")


def test_an_unknown_name_in_a_list_is_refused(capsys):
    with pytest.raises(SystemExit):
        _parse(["seastate", "--law", "jddag,nope"])
    assert "argument --law: invalid choice: 'jddag,nope'" in capsys.readouterr().err


def test_cases_take_the_same_form(capsys):
    assert _parse(["reproduce", "--case", "step_10deg,sine_10deg_16s"]).case == ["step_10deg", "sine_10deg_16s"]
    assert _parse(["reproduce"]).case is None
    assert _parse(["space", "--case", "sine"]).case == "sine"


@pytest.mark.parametrize("argv, dest, value", [
    (["compare", "--laws", "jddag", "dls"], "law", ["jddag", "dls"]),
    (["reproduce", "--cases", "step_10deg"], "case", ["step_10deg"]),
    (["compare", "--cases", "step_10deg"], "case", ["step_10deg"]),
    (["bench", "--json", "b.json"], "out", "b.json"),
    (["summary", "--urdf", "x.urdf"], "robot", "x.urdf"),
])
def test_an_old_spelling_still_works_with_one_warning_line(capsys, argv, dest, value):
    assert getattr(_parse(argv), dest) == value
    (line,) = capsys.readouterr().err.splitlines()
    assert line == f"inertial-dr: warning: {argv[1]} is deprecated: use {DEPRECATED[argv[1]]}"


def test_robot_names_are_kept_as_their_registered_name():
    assert _parse(["simulate", "--robot", "ur5"]).robot == "cart_ur5"
    assert _parse(["seastate", "--robot", "cart_puma"]).robot == "cart_puma"
    assert _parse(["space"]).robot == "cart_ur5"  # its default arm, named as everywhere
    assert _parse(["simulate", "--robot", "my/arm.urdf"]).robot == "my/arm.urdf"


def test_a_one_file_output_goes_into_the_folder_and_the_old_file_spelling_warns(tmp_path, capsys):
    assert options.out_file(str(tmp_path / "o"), "sweep.json") == tmp_path / "o" / "sweep.json"
    assert capsys.readouterr().err == ""
    assert options.out_file(str(tmp_path / "o.json"), "sweep.json") == tmp_path / "o.json"
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"inertial-dr: warning: --out {tmp_path / 'o.json'} is deprecated: --out takes a folder")
    (tmp_path / "d.json").mkdir()  # a folder that happens to look like a file is a folder
    assert options.out_file(str(tmp_path / "d.json"), "sweep.json") == tmp_path / "d.json" / "sweep.json"


def test_bench_writes_its_json_into_the_folder(tmp_path, monkeypatch):
    import inertial_dr.bench as bench

    written = []
    monkeypatch.setattr(bench, "run", lambda quick, json_path, sections: written.append(json_path))
    assert cli.main(["bench", "--out", str(tmp_path / "b")]) == 0
    assert written == [tmp_path / "b" / "bench.json"]


def test_simulate_runs_the_panda_by_default_and_says_its_servo(capsys):
    """The Panda's diagonal-M servo is unstable: auto chooses the full inertia, and says so."""
    assert cli.main(["simulate", "--robot", "panda", "--duration", "0.05", "--quiet"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("servo inertia: full (auto: the diagonal M's sampled loop is unstable on cart_panda")
    assert out[1].startswith("sine_10deg_16s_with on cart_panda (jdagger)")
    assert cli.main(["simulate", "--robot", "panda", "--servo-inertia", "diagonal", "--duration", "0.05"]) == 2
    assert "spectral radius is 1.4882 >= 1" in capsys.readouterr().err


def test_sweep_writes_its_table_into_its_folder(tmp_path, capsys):
    assert cli.main(["sweep", "--duration", "0.05", "--workers", "1", "--quiet", "--servo-inertia", "diagonal",
                     "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "servo inertia" not in out  # given, not chosen
    rows = json.loads((tmp_path / "sweep.json").read_text())
    assert rows and all(r["status"] == "ok" for r in (rows["rows"] if isinstance(rows, dict) else rows))


#: Commands whose --integrator defaults to the runs' own scheme (None): a scenario's (told apart
#: from one given beside its file), the testbed calibration's.
OWN_INTEGRATOR = {"simulate", "view", "reproduce"}


@pytest.mark.parametrize("command", sorted(SUBS))
def test_the_integrator_comes_from_the_shared_definition(command):
    from inertial_dr.sim.integrators import DEFAULT_INTEGRATOR, INTEGRATORS

    action = _option(command, "--integrator")
    assert (action is not None) >= (command in OWN_INTEGRATOR)
    if action is not None:
        assert tuple(action.choices) == tuple(INTEGRATORS) and DEFAULT_INTEGRATOR in action.help
        assert action.help.startswith("integration scheme (default")
        assert action.default == (None if command in OWN_INTEGRATOR else DEFAULT_INTEGRATOR)


@pytest.mark.parametrize("argv, dest", [
    (["simulate", "--servo-inertia", "auto"], "servo_inertia"),
    (["simulate", "--robot", "cart_puma"], "robot"),
    (["simulate", "--law", "auto"], "law"),
])
def test_an_option_given_at_its_default_is_told_apart_from_the_default(argv, dest):
    assert getattr(_parse(argv), dest) == getattr(_parse(argv[:1]), dest)
    assert options.given(_parse(argv), dest) and not options.given(_parse(argv[:1]), dest)


@pytest.mark.parametrize("argv, dest", [(["compare", "--laws", "jddag"], "law"), (["summary", "--urdf", "x.urdf"], "robot")])
def test_an_old_spelling_counts_as_given(argv, dest):
    assert options.given(_parse(argv), dest) and not options.given(_parse(argv[:1]), dest)

"""The core commands of ``inertial-dr``: summary, urdf, and their error handling."""

from __future__ import annotations

import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

import inertial_dr as idr
from inertial_dr import cli
from inertial_dr.studies.cirsse130.cart_puma import NOMINAL_THETA_DEG, generate_urdf

REPO = Path(__file__).resolve().parents[1]


def _number(pattern: str, text: str) -> float:
    return float(re.search(pattern, text).group(1))


def test_summary_prints_the_model_and_the_chapter_2_analysis(capsys):
    assert cli.main(["summary"]) == 0
    out = capsys.readouterr().out
    assert "9 joints; platform ('joint_1', 'joint_2', 'joint_3')" in out
    assert "T_0_E position (m)" in out
    # The printed determinant and the (corrected) closed form agree.
    det = _number(r"det 6J_3,9 = (\S+)", out)
    closed = _number(r"closed form (\S+)\)", out)
    assert det == pytest.approx(closed, rel=1e-5)
    q_nominal = np.r_[0.0, 0.0, 0.0, np.radians(NOMINAL_THETA_DEG)]  # the default configuration
    assert det == pytest.approx(np.linalg.det(idr.jacobian(idr.load_robot(), q_nominal, "3", "9", "6")), rel=1e-5)
    for kind in ("arm_fully_stretched", "hand_over_head", "wrist"):
        assert kind in out


def test_summary_at_a_given_configuration(capsys):
    assert cli.main(["summary", "--q-deg", "0", "0", "0", "4", "-20", "160", "0", "40", "0"]) == 0
    out = capsys.readouterr().out
    assert _number(r"singularity factor wrist\s+(\S+)", out) == pytest.approx(np.sin(np.radians(40)), abs=1e-5)
    assert "manipulability" in out and "condition number" in out


def test_summary_takes_the_track_in_metres(capsys):
    args = ["summary", "--q-deg", "0.5", "0", "0", "4", "-20", "160", "0", "40", "0"]
    assert cli.main(args) == 0
    y = float(re.search(r"T_0_E position \(m\): \[\s*\S+\s+(\S+)", capsys.readouterr().out).group(1))
    q = np.r_[0.5, 0.0, 0.0, np.radians(NOMINAL_THETA_DEG)]
    assert y == pytest.approx(idr.frame_pose(idr.load_robot(), q, "E")[1, 3], abs=1e-5)


def test_no_arguments_runs_the_main_job(monkeypatch):
    calls = []
    monkeypatch.setattr(cli.study_commands, "_cmd_reproduce", lambda args: calls.append(args.command) or 0)
    assert cli.main([]) == 0
    assert calls == ["reproduce"]


def test_installed_console_script_runs_summary():
    script = Path(sys.executable).with_name("inertial-dr")
    entry = {ep.name: ep.value for ep in metadata.entry_points(group="console_scripts")}
    assert entry.get("inertial-dr") == "inertial_dr.cli:main"
    assert script.is_file()
    result = subprocess.run([str(script), "summary"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "T_0_E position" in result.stdout


def test_summary_with_missing_urdf_exits_2_with_one_line(capsys):
    assert cli.main(["summary", "--robot", "missing.urdf"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("inertial-dr: error: URDF file not found: missing.urdf")


def test_summary_with_a_malformed_urdf_exits_2_with_one_line(tmp_path, capfd):
    """capfd: also catches anything the C++ URDF parser would print to file descriptor 2."""
    path = tmp_path / "bad.urdf"
    path.write_text('<robot name="r"><link name="a"/><joint name="j" type="fixed"><parent link="a"/>'
                    '<child link="b"/></joint></robot>')
    assert cli.main(["summary", "--robot", str(path)]) == 2
    err = capfd.readouterr().err
    assert err.count("\n") == 1
    assert "joint 'j' references missing child link 'b'" in err


def test_summary_with_nan_configuration_exits_2(capsys):
    assert cli.main(["summary", "--q-deg", "0", "0", "0", "0", "0", "0", "0", "nan", "0"]) == 2
    assert "--q-deg contains NaN" in capsys.readouterr().err


def test_summary_of_another_robot(capsys):
    ur5 = Path(str(metadata.distribution("example-robot-data").locate_file("cmeel.prefix"))) / (
        "share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
    )
    assert cli.main(["summary", "--robot", str(ur5)]) == 0
    out = capsys.readouterr().out
    assert "6 joints; platform (); arm ('shoulder_pan_joint'" in out


def test_urdf_check_passes_on_the_repository_file(capsys):
    assert cli.main(["urdf", "--check", "--out", str(REPO / "urdf")]) == 0
    assert "are up to date" in capsys.readouterr().out


def test_urdf_check_fails_on_a_stale_file_and_regenerates_it(tmp_path, capsys):
    path = tmp_path / "cart_puma.urdf"
    path.write_text(generate_urdf().replace("0.43182", "0.4318"))
    assert cli.main(["urdf", "--check", "--out", str(tmp_path)]) == 1
    assert "differs from the generator's output" in capsys.readouterr().err
    assert cli.main(["urdf", "--out", str(tmp_path)]) == 0
    assert path.read_text() == generate_urdf()
    assert cli.main(["urdf", "--check", "--out", str(tmp_path)]) == 0

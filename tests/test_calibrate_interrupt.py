"""The calibration has the sweep's guarantees: its evaluations are kept in a journal as they finish
and a rerun resumes from them; Ctrl-C stops it at once and leaves no worker behind. Every wait
polls with a deadline; nothing here times the code."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from inertial_dr.core.errors import ConfigurationError
from inertial_dr.core.journal import read_records
from inertial_dr.studies.cirsse130 import calibrate as C

psutil = pytest.importorskip("psutil")

SRC = Path(__file__).resolve().parents[1] / "src"
TINY = dict(popsize=1, names=("arm_omega_rad_s", "latency_s"), cases=("step_10deg",), overrides={"duration_s": 0.6})
#: A calibration on two worker processes, long enough that it is still running when interrupted.
DRIVER = f"""
import sys
from inertial_dr.studies.cirsse130 import calibrate as C
try:
    C.calibrate(seed=7, maxiter=50, workers=2, journal=sys.argv[1], resume=True, **{TINY!r})
except C.CalibrationInterrupted as exc:
    print(exc, file=sys.stderr)
    sys.exit(128 + exc.signum)
"""


def _until(condition, timeout_s: float, what: str):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    pytest.fail(f"timed out after {timeout_s} s waiting for {what}")


def _alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def _evaluations(journal: Path) -> list[dict]:
    return read_records(journal)[1] if journal.is_file() else []


def test_a_rerun_from_the_journal_evaluates_nothing_again_and_gives_the_same_fit(tmp_path):
    journal = tmp_path / "c.json.partial.jsonl"
    first = C.calibrate(seed=7, maxiter=0, journal=journal, resume=True, **TINY)
    assert first["evaluations_resumed"] == 0 and len(_evaluations(journal)) == first["evaluations"]
    again = C.calibrate(seed=7, maxiter=0, journal=journal, resume=True, **TINY)
    assert again["evaluations_resumed"] == again["evaluations"] == first["evaluations"]
    assert again["parameters"] == first["parameters"] and again["loss"] == first["loss"]
    assert len(_evaluations(journal)) == first["evaluations"]  # nothing appended twice


def test_the_journal_of_another_calibration_is_refused_in_one_line(tmp_path):
    journal = tmp_path / "c.json.partial.jsonl"
    C.calibrate(seed=7, maxiter=0, journal=journal, resume=True, **TINY)
    before = journal.read_text()
    other = dict(TINY, names=("arm_omega_rad_s",))
    with pytest.raises(ConfigurationError) as info:
        C.calibrate(seed=7, maxiter=0, journal=journal, resume=True, **other)
    assert str(info.value) == (f"{journal} holds 5 evaluations of another calibration (other parameters, cases, "
                               "overrides or version); remove it to start this one")
    assert journal.read_text() == before


def test_ctrl_c_stops_the_calibration_at_once_keeps_its_evaluations_and_leaves_no_worker(tmp_path):
    journal = tmp_path / "c.json.partial.jsonl"
    env = {**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    proc = subprocess.Popen([sys.executable, "-c", DRIVER, str(journal)], env=env, cwd=tmp_path, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    try:
        _until(lambda: len(_evaluations(journal)) >= 2, 60, "two finished evaluations")
        family = [p.pid for p in psutil.Process(proc.pid).children(recursive=True)]
        assert len(family) >= 2  # the workers (and multiprocessing's resource tracker)
        os.killpg(proc.pid, signal.SIGINT)  # as Ctrl-C in a terminal: the whole process group
        _, stderr = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == 128 + signal.SIGINT, stderr
    kept = len(_evaluations(journal))
    assert f"calibration interrupted by SIGINT; {kept} evaluations kept in {journal}" in stderr
    assert "Traceback" not in stderr
    _until(lambda: not any(_alive(p) for p in family), 10, "the workers to exit")

    resumed = C.calibrate(seed=7, maxiter=0, journal=journal, resume=True, **TINY)  # the first generation: 5
    assert resumed["evaluations_resumed"] == min(5, kept)


def test_the_calibrate_command_says_where_an_interrupted_fit_is_kept(tmp_path, capsys, monkeypatch):
    from inertial_dr.cli import main

    out = tmp_path / "calibration.json"

    def interrupted(**kw):
        raise C.CalibrationInterrupted(signal.SIGTERM, 3, kw["journal"])

    monkeypatch.setattr(C, "calibrate", interrupted)
    assert main(["calibrate", "--maxiter", "1", "--out", str(tmp_path)]) == 128 + signal.SIGTERM
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"inertial-dr: calibration interrupted by SIGTERM; 3 evaluations kept in {out}.partial.jsonl: "
                   "rerun the same command to resume"]
    assert not out.exists()

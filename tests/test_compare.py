"""`inertial-dr compare` on two laws and two short cases: its rows against the same runs and
sweeps computed directly."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from inertial_dr.cli import main
from inertial_dr.control.laws import DlsLaw
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.kinematics.attitude import inertial_error
from inertial_dr.metrics import mse
from inertial_dr.sim import Scenario, simulate
from inertial_dr.studies.cirsse130.cases import OPEN_LOOP_ERROR, singularity_sweep
from inertial_dr.studies.compare import COLUMNS, compare, sweep_error_pose
from inertial_dr.studies.compare_cases import QUICK_DURATION_S, QUICK_SWEEP_POINTS, compare_cases


@pytest.fixture(scope="module")
def comparison():
    return compare(laws=["jddag", "dls"], cases=["sine_10deg_4s", "sweep_wrist"], quick=True, with_variants=False)


def test_attenuation_rows_equal_the_runs_done_directly(comparison, robot):
    case = compare_cases()["sine_10deg_4s"]
    base = Scenario(duration_s=QUICK_DURATION_S, disturbance=case.disturbance, law=None)
    without = simulate(base, robot)
    with_ = simulate(base.with_(law=DlsLaw()), robot)
    ratio = mse(with_.error) / mse(without.error)
    for i, axis in enumerate(("X", "Y", "Z", "phi")):
        assert comparison.value("dls", case.name, "a_mse_db", axis) == pytest.approx(20 * math.log10(ratio[i]), abs=1e-9)
        assert comparison.value("dls", case.name, "a_mse_db_10log", axis) == pytest.approx(10 * math.log10(ratio[i]), abs=1e-9)
        assert comparison.value("dls", case.name, "efficiency_pct", axis) == pytest.approx(100 * (1 - math.sqrt(ratio[i])))
    assert comparison.value("dls", case.name, "peak_dtheta") == pytest.approx(np.abs(with_.delta_theta_d).max())
    assert comparison.value("dls", case.name, "converged") == 1.0
    assert comparison.value("dls", case.name, "limit_violations") == 0


def test_sweep_rows_equal_the_report_sweep_of_jddag(comparison, robot):
    sweep = singularity_sweep(robot, "wrist", n=QUICK_SWEEP_POINTS)
    d = sweep.delta_theta_d
    assert comparison.value("jddag", "sweep_wrist", "peak_dtheta") == pytest.approx(np.abs(d).max(), rel=1e-9)
    assert comparison.value("jddag", "sweep_wrist", "dtheta_jump") == pytest.approx(np.abs(np.diff(d, axis=0)).max(), rel=1e-9)
    assert comparison.value("dls", "sweep_wrist", "dtheta_jump") < comparison.value("jddag", "sweep_wrist", "dtheta_jump")


def test_sweep_error_pose_has_exactly_the_open_loop_error():
    np.testing.assert_allclose(inertial_error(np.eye(4), sweep_error_pose()), OPEN_LOOP_ERROR, atol=1e-16)


def test_cli_writes_the_table_and_the_csv(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", "--law", "jddag,dls", "--case", "sweep_wrist", "--quick", "--quiet",
                 "--out", str(out)]) == 0
    rows = list(csv.DictReader(open(out / "compare.csv")))
    assert tuple(rows[0]) == COLUMNS
    laws = {r["law"] for r in rows}
    assert {"jddag", "dls", "none"} <= laws  # "none": the velocity-estimator rows
    md = (out / "COMPARE.md").read_text()
    assert "Singular sweeps" in md and "| dls |" in md and "smaller" in capsys.readouterr().out


def test_unknown_laws_and_cases_are_refused():
    with pytest.raises(ConfigurationError, match="unknown law"):
        compare(laws=["jdd"], cases=["sweep_wrist"], quick=True)
    with pytest.raises(ConfigurationError, match="unknown compare case"):
        compare(laws=["dls"], cases=["sine_3s"], quick=True)


def test_latency_sweep_starts_at_the_stand_in_and_degrades_with_latency(monkeypatch):
    """With no delay the direct sensor sees what the stand-in sees, so its A_MSE is the stand-in's
    (computed here from two plain runs); each added 5-10 ms of latency costs rejection."""
    from inertial_dr import metrics
    from inertial_dr.sim import Scenario, robot_for, simulate
    from inertial_dr.studies import compare as C

    monkeypatch.setattr(C, "LATENCY_CASES", ("sine_10deg_4s",))
    monkeypatch.setattr(C, "LATENCIES_S", (0.0, 0.01, 0.03))
    robot = robot_for(Scenario(duration_s=1.0))
    rows = C.latency_rows(robot, "cart_puma", quick=True)
    y = {r["sensor"]: r["value"] for r in rows if r["axis"] == "Y"}
    (case,) = C.select_cases(["sine_10deg_4s"])
    v = C.Variant("jddag")
    with_law = simulate(C._scenario(case, v, robot, "cart_puma", True, True), robot)
    without = simulate(C._scenario(case, v, robot, "cart_puma", True, False), robot)
    expected = metrics.a_mse_db(metrics.mse(with_law.error), metrics.mse(without.error))[1]
    assert y["direct_0ms"] == pytest.approx(expected, abs=1e-9)
    assert y["direct_0ms"] < y["direct_10ms"] < y["direct_30ms"] < 0


def test_a_law_that_refuses_the_arm_is_one_line_and_a_row_with_its_status(tmp_path):
    """J‡ on a UR5 (no spherical wrist): not `jddag nan dB` on screen, but one line with the reason,
    and in compare.csv a row per case with status ``refused`` and no value."""
    from inertial_dr.studies.compare import answers, write

    comparison = compare(robot="ur5", laws=["jddag"], cases=["sine_10deg_4s"], quick=True, with_variants=False)
    lines = answers(comparison)
    refused = [line for line in lines if line.startswith("jddag")]
    assert len(refused) == 1 and refused[0].startswith("jddag: not run on ur5 (1 case): the J‡ law needs a spherical wrist")
    assert not any("nan" in line for line in lines)
    _, table = write(comparison, tmp_path)
    rows = [r for r in csv.DictReader(open(table)) if r["law"] == "jddag"]
    assert [(r["case"], r["metric"], r["value"], r["status"]) for r in rows] == [("sine_10deg_4s", "run", "", "refused")]
    assert rows[0]["message"].startswith("the J‡ law needs a spherical wrist") and "--law jdagger" in rows[0]["message"]


def test_batched_rows_equal_the_rows_of_runs_one_at_a_time(monkeypatch):
    """The closed-loop runs go in lockstep batches (of several cases), and the rows are those
    of the runs made one at a time, to 1e-9; the law that refuses the arm is set aside with its
    refused row (timings differ run to run and are not compared)."""
    from inertial_dr.sim import batch

    sizes = []
    real = batch.simulate_batch
    monkeypatch.setattr(batch, "simulate_batch", lambda scs, *a, **k: sizes.append(len(scs)) or real(scs, *a, **k))
    kw = dict(robot="ur5", laws=["jddag", "jdagger"], cases=["sine_10deg_4s", "pan_step_40deg"], quick=True,
              with_variants=False)
    batched = compare(**kw)
    assert sorted(sizes) == [1, 2]  # the sine without rejection; J† on both cases in one batch (J‡ set aside)
    sizes.clear()
    alone = compare(**kw, batch_size=1)
    assert set(sizes) == {1}
    assert batched.skipped == alone.skipped and len(batched.skipped) == 2
    assert len(batched.rows) == len(alone.rows)
    for a, b in zip(batched.rows, alone.rows):
        assert {k: v for k, v in a.items() if k != "value"} == {k: v for k, v in b.items() if k != "value"}
        if a["metric"] != "us_per_call":
            assert a["value"] == pytest.approx(b["value"], abs=1e-9, nan_ok=True), a

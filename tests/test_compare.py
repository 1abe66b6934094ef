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
    assert main(["compare", "--laws", "jddag", "dls", "--cases", "sweep_wrist", "--quick", "--quiet",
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

"""Every CSV the toolkit writes reads with ``pandas.read_csv`` and ``csv.DictReader`` with no
options: the header is the first line, and the provenance is in the sidecar ``NAME.csv.json``."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

from inertial_dr.core.csv_files import csv_body, read_sidecar, sidecar_path, write_csv_text
from inertial_dr.core.provenance import provenance

pd = pytest.importorskip("pandas")


def _sim_result(path):
    from inertial_dr.sim.result import SimResult

    n = 3
    run = SimResult(t=np.arange(n) * 0.1, q=np.ones((n, 2)), v=np.zeros((n, 2)), tau=np.full((n, 2), 0.5),
                    q_setpoint=np.ones((n, 2)), T_0_E=np.tile(np.eye(4), (n, 1, 1)), T_0_E_desired=np.eye(4),
                    error=np.zeros((n, 4)), delta_theta_d=np.zeros((n, 1)),
                    meta={"provenance": provenance(), "scenario": {"name": "mine"}, "q_names": ["a", "b"],
                          "v_names": ["a", "b"], "arm_v_names": ["b"]})
    return run.to_csv(path), n, "t_s"


def _sweep_table(path):
    from inertial_dr.sweep import SweepTable

    rows = [{"name": f"run{i}", "params": {"kc": i}, "status": "ok", "message": "", "max_error": [0.1] * 4,
             "mse": [0.01] * 4, "samples": 10, "wall_s": 0.1} for i in range(2)]
    return SweepTable.from_rows(rows).to_csv(path), 2, "name"


def _reproduce_metrics(path):
    from inertial_dr.studies.cirsse130.report import write_metrics

    rows = [{"table": "5.1", "case": "step_10deg", "axis": "X", "quantity": "overshoot", "condition": "with",
             "value": 1.5, "unit": "cm"}]
    return write_metrics(path, rows, provenance()), 1, "table"


def _seastate(path):
    from inertial_dr.studies.seastate.cells import SeaStateSetup
    from inertial_dr.studies.seastate.report import Cell, metrics_csv, operability_csv

    cells = [Cell("ur5", "jdagger", 1.0, 8.0, 180.0, ({"status": "ok", "seastate": {"within_tolerance_pct": 99.0}},)),
             Cell("ur5", "jdagger", 2.0, 8.0, 180.0, ({"status": "lost"},))]
    write_csv_text(path.with_name("operability.csv"), operability_csv(cells, SeaStateSetup()), provenance=provenance())
    return write_csv_text(path, metrics_csv(cells), provenance=provenance()), 2, "robot"


def _compare(path):
    from inertial_dr.studies.compare import Comparison, _row, Variant, write_csv

    rows = [_row(Variant("jdagger"), "step_10deg", "a_mse_db", "X", -20.0, "dB"),
            _row(Variant("jddag"), "step_10deg", "run", "all", float("nan"), "", status="refused", message="why")]
    return write_csv(Comparison(rows=rows, robot="ur5"), path), 2, "law"


WRITERS = {"SimResult.to_csv": _sim_result, "SweepTable.to_csv": _sweep_table,
           "reproduce metrics.csv": _reproduce_metrics, "seastate metrics.csv": _seastate,
           "compare.csv": _compare}


@pytest.mark.parametrize("name", WRITERS)
def test_every_csv_reads_with_no_options_and_its_provenance_is_beside_it(name, tmp_path):
    path, n_rows, first_column = WRITERS[name](tmp_path / "out.csv")
    text = path.read_text()
    assert not any(line.startswith("#") for line in text.splitlines())
    frame = pd.read_csv(path)
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(frame) == len(rows) == n_rows and list(frame.columns)[0] == first_column == list(rows[0])[0]
    side = json.loads(sidecar_path(path).read_text())
    assert side["csv"] == "out.csv" and side["provenance"]["inertial_dr"] == provenance()["inertial_dr"]


def test_a_runs_sidecar_holds_its_scenario(tmp_path):
    path, _, _ = _sim_result(tmp_path / "run.csv")
    assert (tmp_path / "run.csv.json").is_file() and read_sidecar(path)["scenario"] == {"name": "mine"}


def test_the_seastate_operability_csv_is_plain_too(tmp_path):
    _seastate(tmp_path / "metrics.csv")
    frame = pd.read_csv(tmp_path / "operability.csv")
    assert list(frame["status"]) == ["ok", "lost"] and read_sidecar(tmp_path / "operability.csv")["provenance"]


@pytest.mark.parametrize("fields, named", [({}, ("mru5", "none", "nominal")),
                                           (dict(sensor="mru3", platform="hexapod", theta0=(0.1, -0.2, 0.3)),
                                            ("mru3", "hexapod", "sea"))])
def test_the_seastate_operability_csv_names_the_sensor_platform_and_pose(fields, named):
    from inertial_dr.studies.seastate.cells import SeaStateSetup
    from inertial_dr.studies.seastate.report import Cell, operability_csv

    cells = [Cell("ur5", "dls", 1.0, 8.0, 180.0, ({"status": "ok", "seastate": {"within_tolerance_pct": 99.0}},))]
    frame = pd.read_csv(io.StringIO(operability_csv(cells, SeaStateSetup(**fields))), keep_default_na=False)
    assert tuple(frame.loc[0, ["sensor", "platform", "pose"]]) == named
    assert list(frame.columns[:8]) == ["robot", "law", "sensor", "platform", "pose", "hs_m", "tp_s", "heading_deg"]


def test_the_sidecar_is_the_csvs_full_name_with_json_appended(tmp_path):
    assert sidecar_path("out/metrics.csv").as_posix() == "out/metrics.csv.json"
    assert read_sidecar(tmp_path / "none.csv") == {}


def test_files_of_the_old_form_still_read_without_their_comment_lines():
    old = "# inertial_dr: 0.3.0\n# numpy: 2.0\nname,value\na,1\n\n"
    assert list(csv.DictReader(csv_body(old))) == [{"name": "a", "value": "1"}]

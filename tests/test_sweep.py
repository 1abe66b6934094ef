"""Sweeps: one table from many closed-loop runs, the same on a local process pool and on a
Dask cluster (a LocalCluster on loopback), with failed runs reported, not lost."""

from __future__ import annotations


import numpy as np
import pytest

from inertial_dr.bases.disturbances import RandomSteps, Sine, Step
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.metrics import max_error, mse
from inertial_dr.sim.loop import Scenario, simulate
from inertial_dr.sweep import InvalidScenario, SweepTable, grid, monte_carlo, run_one, seeded, sine_grid, sweep

DURATION = 0.3


@pytest.fixture(scope="module")
def scenarios():
    """Two good runs, one that diverges (a 70° pan step, beyond the loop's stability limit) and
    one grid point with an invalid gain."""
    good = sine_grid(DURATION, kc=[0.5, 1.0], amplitudes_deg=[5.0], periods_s=[2.0])
    unstable = Scenario(duration_s=2.5, disturbance=Step("pan", np.radians(70.0), 0.0), name="unstable_step")
    invalid = grid(Scenario(duration_s=DURATION, name="bad"), Kc=[-1.0])
    return good + [unstable] + invalid


@pytest.fixture(scope="module")
def local_table(scenarios):
    return sweep(scenarios, workers=2, progress=False)


def test_grid_is_the_cartesian_product_named_by_point():
    base = Scenario(duration_s=1.0, name="b")
    sc = grid(base, Kc=[0.5, 1.0, 2.0], sigma_min=[0.05, 0.1])
    assert len(sc) == 6
    assert [s.name for s in sc[:2]] == ["b[Kc=0.5,sigma_min=0.05]", "b[Kc=0.5,sigma_min=0.1]"]
    assert np.allclose(sc[5].law.Kc, 2.0 * np.eye(6)) and sc[5].law.sigma_min == 0.1
    with pytest.raises(ConfigurationError, match="unknown Scenario fields"):
        grid(base, gain=[1.0])
    with pytest.raises(ConfigurationError, match="sequence"):
        grid(base, Kc=1.0)


def test_seeded_and_monte_carlo_vary_only_the_seed():
    dist = RandomSteps("pan", "uniform", 0.01, 0.1, 1.0)
    a, b = seeded(dist, [1, 2])
    t = np.linspace(0, 1, 50)
    assert not np.array_equal(a(t), b(t))
    assert np.array_equal(a(t), RandomSteps("pan", "uniform", 0.01, 0.1, 1.0, seed=1)(t))
    mc = monte_carlo(1.0, range(3), kc=[1.0, 2.0])
    assert len(mc) == 6 and {s.disturbance.seed for s in mc} == {0, 1, 2}
    with pytest.raises(ConfigurationError):
        seeded(Sine("pan", 0.1, 1.0), [1])


def test_failed_runs_are_reported_with_their_parameters_and_the_others_complete(scenarios, local_table):
    table = local_table
    assert list(table.status) == ["ok", "ok", "diverged", "error"]
    failures = {f["name"]: f for f in table.failures()}
    assert "diverged" in failures["unstable_step"]["message"]
    assert failures["unstable_step"]["params"]["duration_s"] == 2.5
    assert "Kc" in failures["bad[Kc=-1]"]["message"]
    assert failures["bad[Kc=-1]"]["params"]["Kc"] == "-1.0"
    assert np.isnan(table.max_error[2:]).all()
    # The good rows hold the metrics of the run itself (simulate + metrics, run here).
    for i in (0, 1):
        result = simulate(scenarios[i])
        assert np.array_equal(table.max_error[i], max_error(result.error))
        assert np.array_equal(table.mse[i], mse(result.error))
        assert table.samples[i] == len(result)


def test_a_scenario_the_pool_cannot_ship_becomes_an_error_row():
    ok = Scenario(duration_s=DURATION, name="ok")
    unpicklable = Scenario(duration_s=DURATION, disturbance=lambda t: np.zeros((np.size(t), 3)), name="lambda")
    table = sweep([ok, unpicklable], workers=2, progress=False)
    assert list(table.status) == ["ok", "error"]
    assert "lambda" in table.failures()[0]["name"]


def test_rows_round_trip_through_json(tmp_path, local_table):
    path = local_table.save_json(tmp_path / "sweep.json")
    import json

    again = SweepTable.from_rows(json.loads(path.read_text())["rows"])
    assert again.same_results(local_table)
    assert "diverged" in local_table.text()


def test_invalid_grid_points_need_no_worker():
    (bad,) = grid(Scenario(duration_s=1.0), log_every=[0])
    assert isinstance(bad, InvalidScenario)
    row = run_one(bad)
    assert row["status"] == "error" and "log_every" in row["message"]


def test_dask_cluster_gives_the_same_table_as_the_local_pool(scenarios, local_table):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, host="127.0.0.1",
                                  protocol="tcp://", dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        remote = sweep(scenarios, executor=cluster.scheduler_address, progress=False)
        with distributed.Client(cluster) as client:
            via_client = sweep(scenarios[:2], executor=client, progress=False)
    assert remote.same_results(local_table)
    assert via_client.same_results(SweepTable.from_rows(local_table.rows()[:2]))


def test_an_unreachable_scheduler_is_a_clear_error():
    pytest.importorskip("dask.distributed")
    with pytest.raises(ConfigurationError, match="cannot reach the Dask scheduler"):
        sweep([Scenario(duration_s=0.1)], executor="tcp://127.0.0.1:9", progress=False, connect_timeout_s=1.0)


def test_sweep_table_to_csv_and_dataframe_carry_every_run(tmp_path):
    from inertial_dr.sweep import SweepTable

    rows = [run_one(s) for s in sine_grid(0.05, kc=[0.5, 1.0])]
    table = SweepTable.from_rows(rows)
    text = table.to_csv(tmp_path / "t.csv").read_text().splitlines()
    import csv
    import json

    body = list(csv.reader(text))  # a plain CSV: the header first
    assert json.loads((tmp_path / "t.csv.json").read_text())["provenance"]["numpy"]
    assert body[0][:4] == ["name", "status", "message", "max_error_X_m"] and len(body) == 3
    assert [row[0] for row in body[1:]] == list(table.name)
    np.testing.assert_allclose([float(row[3]) for row in body[1:]], table.max_error[:, 0], rtol=1e-15)
    pytest.importorskip("pandas", reason="pandas is the optional 'data' extra")
    frame = table.to_dataframe()
    assert list(frame["status"]) == ["ok", "ok"] and np.array_equal(frame["mse_phi_rad2"], table.mse[:, 3])


UNGUARDED_SCRIPT = """
from inertial_dr.sim import Scenario
from inertial_dr.sweep import sweep

table = sweep([Scenario(duration_s=0.05), Scenario(duration_s=0.05)], workers=2, progress=False)
print("rows:", len(table))
"""


def test_a_script_without_the_main_guard_stops_with_one_line_that_names_it(tmp_path):
    """Spawned workers import the script and would start the sweep again: rather than their
    tracebacks and rows marked lost, the script stops with one line naming the guard."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    import inertial_dr
    from inertial_dr.sweep.pool import UNGUARDED_MESSAGE

    script = tmp_path / "unguarded.py"
    script.write_text(UNGUARDED_SCRIPT)
    env = dict(os.environ, PYTHONPATH=str(Path(inertial_dr.__file__).resolve().parents[1]))
    proc = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 1 and proc.stdout == ""
    assert proc.stderr.splitlines() == [UNGUARDED_MESSAGE]
    assert 'if __name__ == "__main__":' in UNGUARDED_MESSAGE


def test_the_guard_check_does_nothing_outside_a_workers_import(monkeypatch):
    from inertial_dr.core.errors import InertialDRError, MainGuardError
    from inertial_dr.sweep.pool import exit_if_importing_main

    exit_if_importing_main()  # the test process is not a spawned worker: it returns
    error = MainGuardError("one line")
    assert isinstance(error, InertialDRError) and isinstance(error, SystemExit) and error.code == "one line"


def test_a_workers_runs_report_their_simulated_time_through_the_pipe():
    import multiprocessing
    import pickle

    from inertial_dr.sweep import pool

    parent, child = multiprocessing.Pipe()
    bar = pool._PipeBar(child, (3, 4), 10.0)
    bar._sent -= 1.0  # as if the last word had gone a second ago
    bar.update(2.5)
    bar.update(0.5)  # within _POLL_S of the last: not sent
    assert parent.poll(1.0)
    assert pickle.loads(parent.recv_bytes()) == pool.Progress((3, 4), 0.25)
    assert not parent.poll(0.0) and bar.n == 3.0


def test_progress_moves_the_bar_by_shares_of_runs_and_restarts_the_no_progress_clock():
    from inertial_dr.sweep.progress import _Rows

    class Bar:
        n = 0.0

        def update(self, k):
            self.n += k

        def close(self):
            pass

    rows = _Rows([Scenario(duration_s=1.0)] * 3, None, Bar(), stall_timeout_s=60.0)
    rows.last_progress -= 100.0
    assert rows.stalled()
    rows.progress((0, 1), 0.4)
    assert rows.bar.n == pytest.approx(0.8) and not rows.stalled()
    rows.progress((0, 1), 0.3)  # never backwards
    rows.done(0, {"status": "ok"})
    assert rows.bar.n == pytest.approx(1.4)
    rows.done(1, {"status": "ok"})
    rows.done(2, {"status": "ok"})
    assert rows.bar.n == pytest.approx(3.0)

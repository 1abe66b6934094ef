"""Sea-state operability: the run's scores against direct computations, the scatter diagram
against its published totals and the Tz/Tp rule against spectral moments, and two short cells of
`inertial-dr seastate` end to end."""

from __future__ import annotations

import csv
import math
from importlib import resources

import numpy as np
import pinocchio as pin
import pytest

import inertial_dr as idr
from inertial_dr.bases.waves import jonswap
from inertial_dr.cli import main
from inertial_dr.metrics import mse
from inertial_dr.studies.seastate.cells import SeaStateSetup, cell_scenario, ship_robot
from inertial_dr.studies.seastate.metrics import Tolerance, seastate_metrics
from inertial_dr.studies.seastate.report import COLUMNS
from inertial_dr.studies.seastate.scatter import load_scatter, tz_over_tp, yearly_operability

#: DNV-RP-C205 Table C-2's published row (Hs class) and column (Tz class) totals, per 100 000.
HS_TOTALS = [3050, 22575, 23810, 19128, 13289, 8328, 4806, 2586, 1309, 626, 285, 124, 51, 21, 8, 3, 1]
TZ_TOTALS = [0, 0, 1, 165, 2091, 9280, 19922, 24879, 20870, 12898, 6245, 2479, 837, 247, 66, 16, 3, 1]


def _scatter_rows():
    text = resources.files("inertial_dr.data").joinpath("scatter_north_atlantic.csv").read_text()
    return list(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))


def test_the_bundled_scatter_diagram_adds_up_to_the_published_totals():
    rows = _scatter_rows()
    by_hs, by_tz = {}, {}
    for r in rows:
        by_hs[float(r["hs_m"])] = by_hs.get(float(r["hs_m"]), 0.0) + float(r["occurrences"])
        by_tz[float(r["tz_s"])] = by_tz.get(float(r["tz_s"]), 0.0) + float(r["occurrences"])
    np.testing.assert_allclose([by_hs[k] for k in sorted(by_hs)], HS_TOTALS, atol=0.51)  # rounded cells
    np.testing.assert_allclose([by_tz[k] for k in sorted(by_tz)], TZ_TOTALS, atol=0.51)
    assert sum(by_hs.values()) == pytest.approx(100000, abs=1e-6)
    scatter = load_scatter()
    assert scatter.hs_below(2.0) == pytest.approx((3050 + 22575) / 1e5, abs=1e-5)
    assert scatter.hs_below(1.5) == pytest.approx((3050 + 22575 / 2) / 1e5, abs=1e-5)


@pytest.mark.parametrize("gamma", [1.0, 3.3, 5.0])
def test_dnv_tz_over_tp_matches_the_spectral_moments(gamma):
    omega = np.linspace(0.2, 20.0, 40000)
    s = jonswap(omega, 2.0, 10.0, gamma)
    tz = 2 * math.pi * math.sqrt(np.trapezoid(s, omega) / np.trapezoid(omega**2 * s, omega))
    assert tz / 10.0 == pytest.approx(tz_over_tp(gamma), rel=0.01)


def test_yearly_operability_counts_a_class_at_the_map_hs_at_or_above_its_upper_edge():
    scatter = load_scatter()
    hs, tp = [1.0, 2.0, 3.0], [6.0, 8.0, 10.0]
    ok = np.array([[True, True, True], [True, True, False], [False, False, False]])
    share, outside = yearly_operability(scatter, hs, tp, ok, 3.3)
    tp_class = scatter.tz_s / tz_over_tp(3.3)
    nearest = np.abs(tp_class[:, None] - np.array(tp)).argmin(axis=1)
    expected = scatter.probability[0].sum() + scatter.probability[1][nearest != 2].sum()
    assert share == pytest.approx(expected, abs=1e-12)
    assert outside == pytest.approx(scatter.probability[:, (tp_class < 6) | (tp_class > 10)].sum(), abs=1e-12)


@pytest.fixture(scope="module")
def short_run():
    robot = ship_robot("cart_puma")
    # the perfect sensor and a calm long-crested start: errors small enough for the tight tolerance
    # the scores are checked at
    setup = SeaStateSetup(record_s=3.0, ramp_s=2.0, n_frequencies=40, sensor="perfect", spreading_s=0.0)
    scenario = cell_scenario(robot, "jddag", 1.5, 8.0, 180.0, setup)
    return robot, scenario, idr.simulate(scenario, robot)


def test_the_scores_equal_direct_computations_on_the_run(short_run):
    robot, scenario, run = short_run
    tol = Tolerance(0.004, math.radians(0.05))  # tight enough that some samples fall outside
    log_dt = scenario.schedule.sensor_ticks * scenario.schedule.base_dt_s
    m = seastate_metrics(robot, run, scenario.base, scenario.duration_s, log_dt, tol)
    keep = run.t >= scenario.base.ramp_s
    # the uncompensated tool: Pinocchio's FK with the arm held at θ0 and the deck as logged
    model, data = robot.model, robot.model.createData()
    tool, q0 = robot.frame_id(robot.roles.tool), run.q[0].copy()
    free = []
    for q in run.q[keep]:
        qq = q0.copy()
        qq[robot.base_q] = q[robot.base_q]
        pin.framesForwardKinematics(model, data, qq)
        free.append(data.oMf[tool].translation - run.T_0_E_desired[:3, 3])
    free = np.array(free)
    err = run.error[keep]
    pos = np.linalg.norm(err[:, :3], axis=1)
    rms = lambda x: math.sqrt(np.mean(x**2))  # noqa: E731
    assert m.efficiency_pct == pytest.approx(100 * (1 - rms(pos) / rms(np.linalg.norm(free, axis=1))), rel=1e-9)
    assert m.heave_efficiency_pct == pytest.approx(100 * (1 - rms(err[:, 2]) / rms(free[:, 2])), rel=1e-9)
    assert m.a_mse_db[2] == pytest.approx(10 * math.log10(mse(err[:, 2]) / mse(free[:, 2])), rel=1e-9)
    assert m.a_mse_report_db[2] == pytest.approx(2 * m.a_mse_db[2], rel=1e-12)
    assert m.p95_position_m == pytest.approx(np.sort(pos)[int(round(0.95 * (pos.size - 1)))], rel=0.02)
    inside = ((pos <= tol.position_m) & (err[:, 3] <= tol.angle_rad)).sum()
    assert 0 < inside < keep.sum()
    assert m.within_tolerance_pct == pytest.approx(100 * inside / keep.sum(), rel=1e-9)
    assert m.samples == keep.sum() and m.limit_hits == 0
    assert 80 < m.efficiency_pct < 100  # the law compensates most of the deck's motion


def test_a_diverged_run_counts_its_missing_time_as_out_of_tolerance(short_run):
    robot, scenario, run = short_run
    log_dt = scenario.schedule.sensor_ticks * scenario.schedule.base_dt_s
    half = run.t <= 3.5
    partial = idr.SimResult(**{k: (getattr(run, k)[half] if getattr(run, k).shape[:1] == run.t.shape else getattr(run, k))
                               for k in ("t", "q", "v", "tau", "q_setpoint", "T_0_E", "T_0_E_desired", "error",
                                         "delta_theta_d")})
    full = seastate_metrics(robot, run, scenario.base, scenario.duration_s, log_dt)
    cut = seastate_metrics(robot, partial, scenario.base, scenario.duration_s, log_dt)
    assert full.within_tolerance_pct == pytest.approx(100.0, abs=0.1)
    assert cut.within_tolerance_pct == pytest.approx(100 * 1.5 / 3.0, abs=0.5)
    assert math.isfinite(full.p95_position_m) and cut.p95_position_m == math.inf  # half the record is missing


def test_the_seastate_command_writes_the_map_of_two_short_cells(tmp_path, capsys):
    from inertial_dr.sim import SimResult

    out, saved = tmp_path / "sea", tmp_path / "runs"
    code = main(["seastate", "--robot", "cart_puma", "--law", "auto", "--hs", "1", "2", "--tp", "8", "--heading",
                 "180", "--record", "2.5", "--records", "2", "--ramp", "1.5", "--frequencies", "40", "--workers", "1",
                 "--sensor", "perfect", "--long-crested", "--quiet", "--save", str(saved), "--out", str(out)])
    assert code == 0  # the maps are written, whatever the cells' outcomes
    with open(out / "operability.csv") as f:
        rows = list(csv.reader(f))
    assert tuple(rows[0]) == COLUMNS
    assert rows[0][:9] == ["robot", "law", "sensor", "platform", "pose", "hs_m", "tp_s", "heading_deg", "records"]
    assert [tuple(r[1:9]) for r in rows[1:]] == [("jddag", "perfect", "none", "nominal", "1", "8", "180", "2"),
                                                 ("jddag", "perfect", "none", "nominal", "2", "8", "180", "2")]
    first = dict(zip(COLUMNS, rows[1]))
    assert first["status"] == "ok" and float(first["within_tolerance_pct"]) > 90
    assert float(first["within_tolerance_pct_low"]) <= float(first["within_tolerance_pct"]) <= float(
        first["within_tolerance_pct_high"])
    with open(out / "metrics.csv") as f:
        records = list(csv.DictReader(f))
    assert [(r["hs_m"], r["record"], r["seed"]) for r in records] == [("1", "0", "0"), ("1", "1", "1"),
                                                                      ("2", "0", "0"), ("2", "1", "1")]
    assert all(float(r["integration_error_rad"]) > 0 for r in records)
    mean = sum(float(r["within_tolerance_pct"]) for r in records[:2]) / 2
    assert float(first["within_tolerance_pct"]) == pytest.approx(mean, rel=1e-3)
    assert (out / "operability.png").stat().st_size > 1000 and (out / "convergence.png").stat().st_size > 1000
    md = (out / "SEASTATE.md").read_text()
    assert "Marine Systems Simulator" in md and "DNV-RP-C205" in md and "## Yearly operability" in md
    assert "* **Sensor**: perfect: the law sees the tool's true pose" in md
    assert "auto" not in md.split("## Provenance")[0]  # the law that ran, by its name
    assert "a yearly figure needs at least two Hs and two Tp values; this map has 2 Hs and 1 Tp" in md
    assert not (out / "seastate.partial.jsonl").exists()
    stdout = capsys.readouterr().out
    assert "ship_cart_puma jddag heading 180 deg: no yearly operability: a yearly figure needs" in stdout
    files = sorted(saved.glob("*.npz"))
    assert len(files) == 2 and "record_0" in files[0].name
    assert SimResult.load(files[0]).t[-1] == pytest.approx(4.0, abs=0.01)


def test_a_sample_at_a_torque_limit_counts_out_of_tolerance_beyond_the_share_allowed(short_run):
    robot, scenario, run = short_run
    log_dt = scenario.schedule.sensor_ticks * scenario.schedule.base_dt_s
    keep = np.flatnonzero(run.t >= scenario.base.ramp_s)
    tau = run.tau.copy()
    hit = keep[::10]  # every tenth scored sample saturates the first arm joint
    tau[hit, robot.arm_v[0]] = -robot.effort_limits[robot.arm_v[0]]
    saturated = idr.SimResult(**{k: getattr(run, k) for k in ("t", "q", "v", "q_setpoint", "T_0_E", "T_0_E_desired",
                                                              "error", "delta_theta_d")}, tau=tau)
    tol = Tolerance(0.05, math.radians(2.0))
    m = seastate_metrics(robot, saturated, scenario.base, scenario.duration_s, log_dt, tol)
    err = run.error[keep]
    inside = (np.linalg.norm(err[:, :3], axis=1) <= tol.position_m) & (err[:, 3] <= tol.angle_rad)
    at_limit = np.isin(keep, hit)
    assert inside.all()  # a calm run: only the limit takes time
    assert m.torque_limit_hits == hit.size and m.lost_to_torque_pct == pytest.approx(100 * hit.size / keep.size)
    assert m.within_tolerance_pct == pytest.approx(100 * (inside & ~at_limit).sum() / keep.size)
    assert m.error_within_pct == pytest.approx(100.0)
    half = Tolerance(0.05, math.radians(2.0), limit_share=0.5 * hit.size / keep.size)
    m = seastate_metrics(robot, saturated, scenario.base, scenario.duration_s, log_dt, half)
    allowed = math.floor(0.5 * hit.size)
    assert m.within_tolerance_pct == pytest.approx(100 * ((inside & ~at_limit).sum() + allowed) / keep.size)


@pytest.mark.parametrize("argv, match", [
    (["--robot", "r2d2"], "unknown robot 'r2d2': not a URDF file; robots by name: cart_puma, ur3"),
    (["--law", "nope"], "argument --law: invalid choice: 'nope'"),
    (["--records", "0"], "--records must be >= 1"),
    (["--hs", "1", "1"], "distinct positive numbers"),
    (["--vessel", "titanic"], "vessel must be one of"),
    (["--sensor", "gyro"], "argument --sensor: invalid choice: 'gyro'"),
])
def test_bad_seastate_input_is_one_line(tmp_path, capsys, argv, match):
    try:
        code = main(["seastate", "--out", str(tmp_path / "x"), "--record", "30", *argv])
    except SystemExit as exc:  # argparse: its usage lines, then one error line
        code = exc.code
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and match in lines[-1] and (len(lines) == 1 or lines[0].startswith("usage:"))


def test_a_cell_names_every_limit_it_hit():
    from inertial_dr.studies.seastate.report import Cell

    def cell(status, **hits):
        scores = {"joint_limit_hits": 0, "speed_limit_hits": 0, "torque_limit_hits": 0, "within_tolerance_pct": 50.0}
        return Cell("ur5", "dls", 1.0, 8.0, 180.0, ({"status": status, "seastate": {**scores, **hits}},) * 2)

    assert cell("ok").limits_hit() == ["the law"]
    assert cell("diverged").limits_hit() == ["reach"]
    assert cell("ok", speed_limit_hits=3, torque_limit_hits=1).limits_hit() == ["joint speed", "torque"]
    assert not cell("ok").operable(90.0) and cell("ok", within_tolerance_pct=95.0).operable(90.0)
    assert not cell("error", within_tolerance_pct=95.0).operable(90.0)

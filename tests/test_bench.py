"""The benchmark's parts that are not timings: the interleaving schedule, the ratio arithmetic,
target status and JSON, the candidates' numbers against the library's, the loop call counts."""

from __future__ import annotations

import json

import numpy as np
import pytest

import inertial_dr as idr
from inertial_dr.bench import SECTIONS, run
from inertial_dr.bench.closed_loop import loop_counts
from inertial_dr.bench.inverses import inverse_inputs, pinv_numpy
from inertial_dr.bench.report import TARGETS, Report, Row, format_row
from inertial_dr.bench.scenario import bench_scenario
from inertial_dr.core.timing import cycling, fastest, interleaved, median_ratio
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.inverses.fast import numba_available
from inertial_dr.inverses.reference import pseudo_inverse


def test_interleaved_calls_each_function_number_times_per_round_in_rotating_order():
    calls = []
    funcs = {name: (lambda name=name: calls.append(name)) for name in "abc"}
    times = interleaved(funcs, number=2, rounds=3)
    assert calls == list("aabbcc" "bbccaa" "ccaabb")
    assert set(times) == set("abc") and all(t.shape == (3,) and np.all(t >= 0) for t in times.values())


def test_median_ratio_is_the_median_of_per_round_ratios_and_fastest_the_smallest_median():
    times = {"a": np.array([2.0, 9.0, 3.0]), "b": np.array([1.0, 1.0, 3.0]), "c": np.array([0.5, 5.0, 0.5])}
    assert median_ratio(times, "a", "b") == 2.0  # ratios 2, 9, 1 (not median(a) / median(b) = 3)
    assert fastest(times, ["a", "b", "c"]) == "c"
    assert fastest(times, ["a", "b"]) == "b"


def test_cycling_applies_the_function_to_the_items_in_turn():
    f = cycling(lambda x, y: x + y, [(1, 2), (3, 4), (5, 6)])
    assert [f() for _ in range(7)] == [3, 7, 11, 3, 7, 11, 3]


@pytest.mark.parametrize("key, value, status", [
    ("tick_over_floor", 1.2, "met"), ("tick_over_floor", 1.6, "MISSED"),
    ("sweep_scaling_2_over_1", 1.8, "met"), ("sweep_scaling_2_over_1", 1.6, "MISSED"),
    ("tick_over_floor", None, "n/a"), ("tick_over_floor", float("nan"), "n/a"), ("realtime_factor", 40.0, ""),
])
def test_row_status_compares_with_its_target(key, value, status):
    row = Row("s", "label", value, "×", key)
    assert row.status == status
    line = format_row(row)
    assert line.startswith("  label")
    assert (f": {status}" in line) == (key in TARGETS)


def test_a_missing_peer_prints_not_installed():
    line = format_row(Row("s", "MuJoCo / ours", None, key="mujoco_over_ours_closed_loop",
                          note="not installed: pip install 'inertial_dr[bench]'"))
    assert "not installed" in line.splitlines()[0] and line.endswith("pip install 'inertial_dr[bench]'")


def test_report_json_holds_the_keyed_values_targets_status_table_and_machine(capsys):
    rep = Report(quick=True)
    rep.add("s", "tick / floor", 1.25, "×", key="tick_over_floor")
    rep.add("s", "unkeyed", 3.0)
    out = json.loads(json.dumps(rep.to_json(), allow_nan=True, default=str))
    assert out["tick_over_floor"] == 1.25
    assert out["status"] == {"tick_over_floor": "met"}
    assert out["targets"]["tick_over_floor"] == "<= 1.5" and set(out["targets"]) == set(TARGETS)
    assert [r["label"] for r in out["table"]] == ["tick / floor", "unkeyed"]
    assert out["meta"]["quick"] is True and out["meta"]["cpus"] >= 1
    assert "tick / floor" in capsys.readouterr().out  # rows print as they are added


def test_run_refuses_an_unknown_section_before_doing_anything(capsys):
    with pytest.raises(ConfigurationError, match="section must be one of inverses"):
        run(sections=["inverses", "gpu"])
    assert capsys.readouterr().out == ""


def test_run_of_no_sections_writes_the_json(tmp_path, capsys):
    path = tmp_path / "bench.json"
    run(quick=True, json_path=path, sections=[])
    out = json.loads(path.read_text())
    assert out["table"] == [] and out["meta"]["quick"] is True
    assert SECTIONS == ("inverses", "closed_loop", "batch", "bases", "integration", "rtb", "mujoco", "stability", "sweep",
                        "memory")


def test_lean_numpy_pinv_equals_the_reference_pseudo_inverse(rng):
    J = rng.normal(size=(50, 6, 6))
    J[:10, :, 0] = J[:10, :, 1]  # rank deficient
    J[10:20] *= np.r_[1.0, 1.0, 1.0, 1.0, 1.0, 1e-3]  # a column below the threshold
    for sigma_min in (0.0, 0.1):
        np.testing.assert_allclose(pinv_numpy(J, sigma_min), pseudo_inverse(J, sigma_min), rtol=0, atol=1e-12)
        np.testing.assert_allclose(pinv_numpy(J[3], sigma_min), pseudo_inverse(J[3], sigma_min), rtol=0, atol=1e-12)


def test_inverse_inputs_equal_the_librarys_kinematics(robot):
    inp = inverse_inputs(robot, 4)
    for i, q in enumerate(inp.q):
        T_6_E, T_6_9 = idr.relative_pose(robot, q, "6", "E"), idr.relative_pose(robot, q, "6", "9")
        np.testing.assert_allclose(inp.J_3_9_in_6[i], idr.jacobian(robot, q, "3", "9", "6"), rtol=0, atol=1e-12)
        np.testing.assert_allclose(inp.p_9_E_in_6[i], T_6_E[:3, 3] - T_6_9[:3, 3], rtol=0, atol=1e-12)
        for k in ("0", "6"):
            np.testing.assert_allclose(inp.J_3_E_in[k][i], idr.jacobian(robot, q, "3", "E", k), rtol=0, atol=1e-12)
            np.testing.assert_allclose(inp.R_6_k[k][i], idr.relative_pose(robot, q, "6", k)[:3, :3], rtol=0,
                                       atol=1e-12)


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
def test_compiled_competitors_equal_numpy(robot):
    from inertial_dr.bench import _kernels as bk
    from inertial_dr.inverses.reference import WRIST_BLOCK_TOL

    inp = inverse_inputs(robot, 20)
    JE = inp.J_3_E_in["0"]
    inv = np.linalg.inv(JE)
    scale = np.abs(inv).max(axis=(1, 2), keepdims=True)
    np.testing.assert_allclose(bk.lapack_inv_batch(JE) / scale, inv / scale, rtol=0, atol=1e-12)
    out, codes = np.empty_like(JE), np.empty(20, dtype=np.int64)
    bk.block_inv_3_E_batch(inp.J_3_9_in_6, inp.p_9_E_in_6, inp.R_6_k["0"], WRIST_BLOCK_TOL, out, codes)
    assert np.all(codes == 0)
    # A different algorithm: agreement to cond(J) · eps, cond ≤ ~2e3 for these poses.
    np.testing.assert_allclose(out / scale, inv / scale, rtol=0, atol=1e-11)
    np.testing.assert_allclose(bk.svd_pinv_batch(JE, 0.1), pseudo_inverse(JE, 0.1), rtol=0, atol=1e-12)


def test_memory_child_runs_the_bench_scenario_and_reports_its_peak():
    from inertial_dr.bench.memory import memory_run

    out = memory_run(0.2, 1)
    assert out["samples"] == loop_counts(bench_scenario(0.2)).sensor  # every sensor sample logged
    assert 0 < out["baseline_mb"] <= out["peak_mb"] < 2000


def test_loop_counts_equal_a_tick_by_tick_count():
    sc = bench_scenario(1.0)
    r = sc.schedule
    n = int(round(sc.duration_s / r.base_dt_s))
    ticks = np.arange(n)
    counts = loop_counts(sc)
    assert (counts.ticks, counts.aba) == (n, n)
    assert counts.sensor == np.count_nonzero(ticks % r.sensor_ticks == 0)
    assert counts.jddag == np.count_nonzero(ticks % r.law_ticks == 0)
    assert counts.servo == np.count_nonzero(ticks % r.servo_ticks == 0)
    assert loop_counts(sc.with_(law=None)).jddag == 0
    assert loop_counts(sc.with_(integrator="rk4")).aba == 4 * n

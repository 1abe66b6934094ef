"""`inertial-dr reproduce` end to end on a subset of cases, and the `simulate` command."""

from __future__ import annotations

import csv
import json
import math

import pytest

from inertial_dr.cli import main
from inertial_dr.studies.cirsse130.report import COLUMNS, reference_rows, render_markdown, reproduce, table_2_2_rows


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory, robot):
    out = tmp_path_factory.mktemp("reproduce")
    return reproduce(out, robot=robot, cases=["step_10deg", "step_20deg", "step_30deg", "sine_10deg_4s"],
                     progress=False, probe_limit=False, timings=False)


def test_metrics_csv_has_the_reference_columns_and_joins_row_by_row(reproduction):
    path = reproduction.out_dir / "metrics.csv"
    record = json.loads((reproduction.out_dir / "metrics.csv.json").read_text())["provenance"]
    assert record["inertial_dr"] and record["numpy"]  # the provenance beside the file, not in it
    reader = csv.DictReader(open(path))  # a plain CSV: the header is the first line
    assert tuple(reader.fieldnames) == COLUMNS
    rows = list(reader)
    ref = {tuple(r[c] for c in COLUMNS[:5]): r["unit"] for r in reference_rows()}
    assert rows and all(tuple(r[c] for c in COLUMNS[:5]) in ref for r in rows)
    assert all(ref[tuple(r[c] for c in COLUMNS[:5])] == r["unit"] for r in rows)


def test_report_states_the_conclusions_and_links_existing_figures(reproduction):
    text = (reproduction.out_dir / "REPORT.md").read_text()
    assert "Relative stability falls as the step amplitude grows" in text and "Holds." in text
    assert "weak near singularities" in text
    assert "### Table 5.1" in text and "### Table 5.6" in text and "### Table 5.7" in text
    assert "## How this report was made" in text and "seeded with 130" in text and "numba" in text
    for path in reproduction.figures.values():
        assert path.is_file() and path.stat().st_size > 1000
        assert path.relative_to(reproduction.out_dir).as_posix() in text


def test_simulate_command_prints_errors_and_saves(tmp_path, capsys):
    out = tmp_path / "run.npz"
    assert main(["simulate", "--case", "step_10deg", "--duration", "1.0", "--quiet", "--save", str(out)]) == 0
    assert "max |error|" in capsys.readouterr().out and out.is_file()


def test_simulate_command_refuses_a_bad_duration_with_a_one_line_error(capsys):
    assert main(["simulate", "--case", "step_10deg", "--duration", "-2", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "duration_s must be > 0" in err and "Traceback" not in err


def test_table_2_2_rows_join_the_reference_and_render_with_ratios(robot, reproduction):
    rows = table_2_2_rows(robot, number=3, rounds=2)
    ref = {tuple(r[c] for c in COLUMNS[:5]) for r in reference_rows() if r["table"] == "2.2"}
    assert {tuple(r[c] for c in COLUMNS[:5]) for r in rows} == ref
    assert all(r["unit"] == "ms" and r["value"] > 0 for r in rows)
    reproduction.rows += rows
    try:
        text = render_markdown(reproduction)
    finally:
        del reproduction.rows[-len(rows):]
    assert "### Table 2.2" in text and "Frame 0: J†/J‡ ours" in text and "(report 3.97)" in text


@pytest.mark.parametrize("command", [["reproduce", "--case", "step_10deg", "--no-stability", "--no-limit", "--quiet"],
                                     ["stability", "--quick", "--no-sim", "--quiet"]])
def test_an_output_folder_that_cannot_be_created_is_a_one_line_error_before_any_work(tmp_path, capsys, command):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert main([command[0], "--out", str(blocker / "out"), *command[1:]]) == 2
    err = capsys.readouterr().err
    assert err.startswith("inertial-dr: error:") and "Traceback" not in err and "a_file" in err


def _intervals_on(rows):
    """An intervals result for ``rows``' held-out non-Z rows whose i-th interval holds the report's value
    well inside, ends exactly on it, or starts one ulp past it, in turn."""
    from inertial_dr.studies.cirsse130 import uncertainty as U
    from inertial_dr.studies.cirsse130.heldout import KEY, is_training

    report = {tuple(r[k] for k in KEY): r["value"] for r in reference_rows()}
    out = []
    for r in rows:
        key = tuple(r[k] for k in KEY)
        if not r["table"].startswith("5.") or r["axis"] == "Z" or is_training(r) or key not in report:
            continue
        p, i = report[key], len(out)
        low, high = [(p - abs(p), p + abs(p)), (p - abs(p), p), (math.nextafter(p, math.inf), p + 2 * abs(p))][i % 3]
        out.append({**dict(zip(KEY, key)), "ours": r["value"], "report": p,
                    **{f"{c}: {t}": {"low": low, "high": high} for c in (U.LINEARISED, U.WITH_RANGES) for t in U.TERMS}})
    return {"rows": out, "seeds": list(U.SEEDS), "training_residuals": 21, "residual_variance": 0.1, "dof": 13,
            "wall_time_s": 1.0, "cpu_time_s": 1.0, "parameters": {}, "standard_errors": {U.LINEARISED: {}, U.WITH_RANGES: {}}, "gradient": {}}


def test_report_shows_each_held_out_rows_interval_and_counts_the_rows_inside(reproduction):
    from dataclasses import replace

    from inertial_dr.studies.cirsse130 import testbed as T

    result = _intervals_on(reproduction.rows)
    rows = result["rows"]
    assert len(rows) >= 9  # the 20° and 30° steps and the 4 s sine
    text = render_markdown(replace(reproduction, plant="testbed", config=T.testbed_config(), intervals=result))
    lines = text.splitlines()
    full = "ranges as prior: parameters + seeds + scatter"
    for r in rows:
        iv = r[full]
        inside = iv["low"] <= r["report"] <= iv["high"]
        line, = [s for s in lines if s.startswith(f"| {r['case']} | {r['axis']} | {r['quantity']} | {r['condition']} |")]
        assert line.endswith(f"| [{iv['low']:.3g}, {iv['high']:.3g}] | {'yes' if inside else '**no**'} |")
    inside = sum(r[full]["low"] <= r["report"] <= r[full]["high"] for r in rows)
    assert inside == len(rows) - len(rows) // 3  # the one-ulp-short rows are out, the ones ending on it in
    n = len(rows)
    assert f"**{inside} of {n} ({100 * inside / n:.0f} %) non-Z held-out rows have the report's value inside" in text
    steps = [r for r in rows if r["case"].startswith("step")]
    k = sum(r[full]["low"] <= r["report"] <= r[full]["high"] for r in steps)
    assert f"| steps | {k} of {len(steps)} ({100 * k / len(steps):.0f} %) | {k} of {len(steps)}" in text
    assert 'covariance and terms "ranges as prior: parameters + seeds + scatter"' in text
    training = next(s for s in lines if s.startswith("| step_10deg | X | max_overshoot | with_rejection |"))
    assert training.endswith("| — | — |")  # a training row has no interval

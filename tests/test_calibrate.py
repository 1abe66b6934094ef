"""The calibration: seeded and reproducible, inside its ranges, and its stored residuals follow
from its stored parameters; the held-out statistics count what they say."""

from __future__ import annotations

import math

import pytest

from inertial_dr.core.errors import ConfigurationError
from inertial_dr.studies.cirsse130 import calibrate as C
from inertial_dr.studies.cirsse130 import heldout as H
from inertial_dr.studies.cirsse130 import testbed as T
from inertial_dr.studies.cirsse130.report import reference_rows

TINY = dict(maxiter=1, popsize=1, names=("arm_omega_rad_s", "latency_s"), cases=("step_10deg",),
            overrides={"duration_s": 0.6})


def test_a_tiny_calibration_gives_the_same_result_from_the_same_seed():
    a, b = C.calibrate(seed=7, **TINY), C.calibrate(seed=7, **TINY)
    assert a["parameters"] == b["parameters"] and a["residuals"] == b["residuals"]
    for name, value in a["parameters"].items():
        assert T.PARAMETERS[name].low <= value <= T.PARAMETERS[name].high


def test_the_stored_calibration_is_inside_its_ranges_and_reproduces_its_residuals():
    stored = T.stored_calibration()
    assert stored, "no stored calibration: run `inertial-dr calibrate`"
    assert 0 < len(stored["parameters"]) <= 8
    for name, value in stored["parameters"].items():
        p = T.PARAMETERS[name]
        assert p.calibrated and p.low <= value <= p.high
        assert stored["ranges"][name]["low"] == p.low and stored["ranges"][name]["high"] == p.high
    config = T.testbed_config()
    again = C.residuals(C.case_rows(config, tuple(stored["training"]["cases"])), reference_rows())
    assert again.keys() == stored["residuals"].keys()
    for key, value in stored["residuals"].items():
        assert again[key] == pytest.approx(value, abs=1e-9), key
    assert stored["loss"] == pytest.approx(sum(r * r for r in again.values()), abs=1e-9)


def test_residuals_are_log_ratios_and_relative_db_errors_on_training_rows_only():
    ref = [dict(table="5.1", case="step_10deg", axis="X", quantity="max_overshoot", condition="with_rejection", value=2.0),
           dict(table="5.1", case="step_10deg", axis="Z", quantity="max_overshoot", condition="with_rejection", value=2.0),
           dict(table="5.7", case="sine_10deg_16s", axis="Y", quantity="a_mse", condition="ratio", value=-50.0),
           dict(table="5.5", case="sine_10deg_8s", axis="X", quantity="mse", condition="with_rejection", value=1.0)]
    ours = [dict(r, value=v) for r, v in zip(ref, (4.0, 1.0, -40.0, 3.0))]
    ours[0]["value"] = 4.0
    res = C.residuals(ours, ref)
    assert res == {"5.1/step_10deg/X/max_overshoot/with_rejection": pytest.approx(math.log(2.0)),
                   "5.7/sine_10deg_16s/Y/a_mse/ratio": pytest.approx(0.2)}
    ours[0]["value"] = math.inf  # never settled
    assert C.residuals(ours, ref)["5.1/step_10deg/X/max_overshoot/with_rejection"] == C.RESIDUAL_CAP


def test_calibrate_refuses_parameters_it_does_not_fit():
    with pytest.raises(ConfigurationError, match="not calibrated"):
        C.calibrate(names=("stale_probability",), maxiter=0)
    assert len(C.calibrated_names()) <= 8


def test_held_out_counts_split_training_from_held_out_and_leave_z_out():
    ref = [dict(table="5.1", case="step_10deg", axis="X", quantity="max_overshoot", condition="with_rejection", value=1.0),
           dict(table="5.5", case="sine_10deg_8s", axis="X", quantity="mse", condition="with_rejection", value=1.0),
           dict(table="5.5", case="sine_10deg_8s", axis="Y", quantity="mse", condition="with_rejection", value=1.0),
           dict(table="5.5", case="sine_10deg_8s", axis="Z", quantity="mse", condition="with_rejection", value=1.0),
           dict(table="5.7", case="sine_10deg_8s", axis="X", quantity="a_mse", condition="ratio", value=-40.0),
           dict(table="5.7", case="sine_10deg_16s", axis="X", quantity="a_mse", condition="ratio", value=-60.0)]
    ours = [dict(r, value=v) for r, v in zip(ref, (1.2, 1.5, 2.5, 1.0, -60.0, -60.0))]
    s = H.scores(ours, ref)
    assert s["all Chapter 5 rows", "training"] == H.GroupScore(2, 2, 2)
    assert s["all Chapter 5 rows", "held-out"] == H.GroupScore(3, 0, 2)  # 1.5 is within 2×, 2.5 and -60/-40 not
    assert s["with rejection", "held-out"] == H.GroupScore(2, 0, 1)
    assert s["A_MSE", "held-out"] == H.GroupScore(1, 0, 1)
    assert s["sines", "held-out"] == H.GroupScore(3, 0, 2)  # the 8 s sine's X, Y and A_MSE rows
    assert s["steps with rejection", "training"] == H.GroupScore(1, 1, 1)
    assert s["steps with rejection", "held-out"] == H.GroupScore(0, 0, 0)
    assert s["random cases", "held-out"] == H.GroupScore(0, 0, 0)
    lines = H.scores_markdown(s)
    assert "| sines | held-out | 3 | 0 (0 %) | 2 (67 %) |" in lines
    assert not any("random cases" in line or "nan" in line for line in lines)  # no row: no line
    assert H.within(1.29, 1.0, 0.3) and not H.within(math.inf, 1.0, 0.3)
    assert H.within_factor(-20.0, -40.0) and not H.within_factor(1.0, -1.0)


def test_the_calibrate_command_refuses_a_bad_budget_in_one_line(tmp_path, capsys):
    from inertial_dr.cli import main

    assert main(["calibrate", "--maxiter", "-1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["inertial-dr: error: --maxiter must be >= 0, got -1"]
    assert not (tmp_path / "calibration.json").exists()


def test_the_calibrate_command_writes_beside_the_user_unless_told_to_store(capsys):
    from inertial_dr.cli import build_parser

    parser = build_parser()
    args = parser.parse_args(["calibrate"])
    assert args.out == "out/calibrate" and not args.store  # the stored calibration is left alone
    assert parser.parse_args(["calibrate", "--store"]).store
    with pytest.raises(SystemExit):
        parser.parse_args(["calibrate", "--store", "--out", "x"])
    assert "not allowed with argument" in capsys.readouterr().err


def test_a_generation_runs_batched_and_fits_as_one_run_at_a_time(monkeypatch):
    """The population's runs of one case go in one lockstep batch though every point's robot has
    its own payload; the fit, its loss and its residuals are those of one run at a time."""
    from inertial_dr.sim import batch

    sizes = []
    real = batch.simulate_batch
    monkeypatch.setattr(batch, "simulate_batch", lambda scs, *a, **k: sizes.append(len(scs)) or real(scs, *a, **k))
    tiny = dict(seed=3, maxiter=0, popsize=1, names=("arm_omega_rad_s", "payload_mass_scale"),
                cases=("sine_10deg_16s",), overrides={"duration_s": 0.6})
    batched = C.calibrate(**tiny)
    assert max(sizes) == batched["evaluations"] == 5  # with, and without, rejection: five points each
    sizes.clear()
    alone = C.calibrate(**tiny, batch_size=1)
    assert set(sizes) == {1}
    for name, value in alone["parameters"].items():
        assert batched["parameters"][name] == pytest.approx(value, abs=1e-9)
    assert batched["loss"] == pytest.approx(alone["loss"], abs=1e-9)
    assert batched["residuals"].keys() == alone["residuals"].keys()
    for key, value in alone["residuals"].items():
        assert batched["residuals"][key] == pytest.approx(value, abs=1e-9), key

"""A sea-state cell's statistics: the interval over independent records against closed forms and
its coverage on synthetic records of known probability; the operability rule (the lower bound),
what decided a cell, the yearly figure with its interval and what a small map lacks; and the
command's exit codes and screen on cells that diverged, errored or were too few."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lfilter
from scipy.stats import norm

from inertial_dr.cli import main
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.studies.seastate.estimates import Cell
from inertial_dr.studies.seastate.intervals import mean_interval
from inertial_dr.studies.seastate.scatter import load_scatter, yearly_operability
from inertial_dr.studies.seastate.yearly import yearly_table

# ------------------------------------------------------------------ the interval


def test_the_interval_of_two_and_three_records_is_students_closed_form():
    # t with 1 degree of freedom is Cauchy's: t_0.95 = tan(0.45 pi); with 2: (2p - 1) / sqrt(2 p (1 - p))
    iv = mean_interval([96.0, 98.0])
    half = math.tan(0.45 * math.pi) * math.sqrt(2.0) / math.sqrt(2.0)
    assert (iv.estimate, iv.low, iv.high, iv.n) == pytest.approx((97.0, 97.0 - half, 97.0 + half, 2), rel=1e-12)
    x = np.array([1.0, 2.0, 6.0])
    t2 = 0.9 / math.sqrt(2 * 0.95 * 0.05)
    half = t2 * x.std(ddof=1) / math.sqrt(3)
    iv = mean_interval(x)
    assert (iv.low, iv.high) == pytest.approx((3.0 - half, 3.0 + half), rel=1e-12)
    assert mean_interval(x, lower=2.0).low == 2.0  # clipped to the figure's range


def test_one_record_gives_no_interval_and_an_unbounded_record_an_unbounded_estimate():
    iv = mean_interval([97.0], lower=0.0, upper=100.0)
    assert (iv.estimate, iv.low, iv.high) == (97.0, 0.0, 100.0)
    iv = mean_interval([0.01, math.inf], lower=0.0)
    assert iv.estimate == math.inf and iv.high == math.inf and math.isnan(iv.low)
    with pytest.raises(ConfigurationError, match="a record's figure is NaN"):
        mean_interval([1.0, math.nan])
    with pytest.raises(ConfigurationError, match=r"level must be in \(0, 1\), got 1"):
        mean_interval([1.0, 2.0], level=1.0)


def _records(rng, n: int, samples: int, rho: float, p: float) -> np.ndarray:
    """n records' time within tolerance (%) of a stationary AR(1) error (unit variance,
    correlation rho per sample), within tolerance while |x| < c, P(|x| < c) = p."""
    c = norm.ppf((1 + p) / 2)
    e = rng.standard_normal((n, samples))
    e[:, 0] /= math.sqrt(1 - rho**2)  # the first sample from the stationary law
    x = lfilter([math.sqrt(1 - rho**2)], [1.0, -rho], e, axis=1)
    return 100.0 * (np.abs(x) < c).mean(axis=1)


@pytest.mark.parametrize("p, rho", [(0.9, 0.95), (0.97, 0.9)])
def test_the_90_pct_interval_covers_the_known_probability_in_85_to_95_pct_of_200_trials(p, rho):
    rng = np.random.default_rng(24)
    covered = 0
    for _ in range(200):
        iv = mean_interval(_records(rng, 9, 2000, rho, p), lower=0.0, upper=100.0)
        covered += iv.low <= 100 * p <= iv.high
    assert 170 <= covered <= 190, covered


# ------------------------------------------------------------------ cells


def _record(within, errors=None, status="ok", **scores):
    s = {"within_tolerance_pct": within, "error_within_pct": within if errors is None else errors,
         "p95_position_m": 0.01, "p95_angle_rad": 0.001, "lost_to_joint_pct": 0.0, "lost_to_speed_pct": 0.0,
         "lost_to_torque_pct": 0.0, "joint_limit_hits": 0, "speed_limit_hits": 0, "torque_limit_hits": 0, **scores}
    return {"status": status, "seastate": s, "integration_error_rad": 1e-9}


def _cell(records, hs=1.0, tp=8.0, law="dls"):
    return Cell("ship_ur5", law, hs, tp, 180.0, tuple(records))


def test_a_cell_is_operable_when_the_lower_bound_of_its_interval_meets_the_requirement():
    cell = _cell([_record(96.0), _record(98.0)])  # 97 ± 6.3138: the lower bound 90.686
    assert cell.within.low == pytest.approx(97.0 - math.tan(0.45 * math.pi), rel=1e-12)
    assert cell.operable(90.0) and not cell.operable(91.0)
    assert not _cell([_record(99.0)]).operable(90.0)  # one record proves nothing
    assert not _cell([_record(99.0), {"status": "error", "message": "boom"}]).operable(90.0)


def test_what_decided_a_cell_is_the_limit_that_took_its_time_or_the_law_or_its_reach():
    speed = [_record(80.0, errors=99.0, lost_to_speed_pct=15.0, lost_to_torque_pct=4.0),
             _record(82.0, errors=99.5, lost_to_speed_pct=14.0, lost_to_torque_pct=5.0)]
    assert _cell(speed).decided_by(90.0) == "joint speed"
    assert _cell([_record(50.0), _record(60.0)]).decided_by(90.0) == "the law"
    assert _cell([_record(99.0), _record(40.0, status="diverged")]).decided_by(90.0) == "reach"
    assert _cell([_record(99.0), {"status": "lost"}]).decided_by(90.0) == "lost"
    assert _cell([_record(99.0), _record(99.5)]).decided_by(90.0) == ""


def test_a_cell_takes_the_worst_status_of_its_records():
    assert _cell([_record(99.0), _record(40.0, status="diverged")]).status == "diverged"
    assert _cell([_record(99.0, status="diverged"), {"status": "error"}]).status == "error"
    assert _cell([]).status == "lost"


def _map(shares):
    """A (law dls, heading 180) map from {(hs, tp): [record shares]}."""
    return [_cell([_record(x) for x in xs], hs, tp) for (hs, tp), xs in shares.items()]


def test_the_yearly_operability_is_given_on_the_lower_bounds_the_estimates_and_the_upper_bounds():
    scatter = load_scatter()
    shares = {(1.0, 6.0): [99.0, 99.5, 99.8], (1.0, 8.0): [92.0, 95.0, 89.0], (2.0, 6.0): [80.0, 95.0, 99.0],
              (2.0, 8.0): [70.0, 95.0, 85.0]}
    (row,) = yearly_table(_map(shares), scatter, 3.3, 90.0)
    direct = []
    for bound in ("low", "estimate", "high"):
        ok = np.array([[getattr(mean_interval(shares[(h, t)], lower=0, upper=100), bound) >= 90.0 for t in (6.0, 8.0)]
                       for h in (1.0, 2.0)])
        direct.append(yearly_operability(scatter, [1.0, 2.0], [6.0, 8.0], ok, 3.3)[0])
    assert [row["operability"], row["estimate"], row["high"]] == pytest.approx(direct, abs=1e-15)
    assert direct[0] < direct[1] < direct[2]  # the three verdicts differ on this map
    assert row["missing"] == "" and row["decided"] == {"the law": 3}


@pytest.mark.parametrize("shares, lack", [
    ({(1.0, 8.0): [99.0, 99.0]}, "this map has 1 Hs and 1 Tp"),
    ({(1.0, 6.0): [99.0], (1.0, 8.0): [99.0], (2.0, 6.0): [99.0], (2.0, 8.0): [99.0]}, None),
])
def test_a_map_too_small_or_with_a_cell_that_did_not_run_gives_no_yearly_figure(shares, lack):
    cells = _map(shares)
    if lack is None:
        cells[-1] = _cell([{"status": "error", "message": "boom"}], 2.0, 8.0)
        lack = "no yearly figure while cells have no estimate: Hs 2 Tp 8 (error)"
    (row,) = yearly_table(cells, load_scatter(), 3.3, 90.0)
    assert lack in row["missing"] and row["operability"] is None


# ------------------------------------------------------------------ the command


@pytest.fixture
def fake_map(monkeypatch):
    """The command on cells given here instead of run."""
    import inertial_dr.sweep.seastate as sweep_seastate

    given = {}

    def fake(robot, laws, hs, tp, headings, setup, **kwargs):
        return given["cells"]

    monkeypatch.setattr(sweep_seastate, "operability_map", fake)
    return given


ARGV = ["seastate", "--robot", "ur5", "--hs", "1", "2", "--tp", "6", "8", "--records", "2", "--record", "1", "--ramp",
        "0.5", "--frequencies", "20", "--quiet"]


def test_the_command_exits_0_on_diverged_cells_and_3_on_a_cell_that_errored(tmp_path, capsys, fake_map):
    fake_map["cells"] = _map({(1.0, 6.0): [99.0, 99.5], (1.0, 8.0): [99.0, 98.0], (2.0, 6.0): [97.0, 99.0]})
    fake_map["cells"].append(_cell([_record(99.0), _record(30.0, status="diverged")], 2.0, 8.0))
    assert main([*ARGV, "--out", str(tmp_path / "a")]) == 0
    out = capsys.readouterr().out
    assert "ship_ur5 dls heading 180 deg: yearly operability" in out
    assert "1 records of 1 cells diverged" in out
    fake_map["cells"][-1] = _cell([_record(99.0), {"status": "error", "message": "ValueError: boom\nmore"}], 2.0, 8.0)
    assert main([*ARGV, "--out", str(tmp_path / "b")]) == 3
    captured = capsys.readouterr()
    assert "inertial-dr: cell dls Hs 2 Tp 8 heading 180: error: ValueError: boom\n" in captured.err
    assert "no yearly operability: no yearly figure while cells have no estimate: Hs 2 Tp 8 (error)" in captured.out
    md = (tmp_path / "b" / "SEASTATE.md").read_text()
    assert "## Cells that did not run" in md and "ValueError: boom" in md


def test_the_old_duration_is_read_as_the_record_with_one_warning(tmp_path, capsys, fake_map):
    fake_map["cells"] = _map({(1.0, 8.0): [99.0, 99.5]})
    argv = ARGV[:ARGV.index("--record")] + ["--duration", "3"] + ARGV[ARGV.index("--record") + 2:]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert captured.err.splitlines() == ["inertial-dr: warning: --duration is deprecated: use --record (the scored "
                                         "length: --record = --duration - --ramp)"]
    assert "2 independent records of 2.5 s per cell" in (tmp_path / "SEASTATE.md").read_text()

"""The Chapter 5 cases as data, their metric rows, and the Section 5.4 singularity sweeps."""

from __future__ import annotations

import numpy as np
import pytest

from inertial_dr.studies.cirsse130 import cases as X
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.studies.cirsse130.closed_forms import SINGULARITIES, singularity_factors
from inertial_dr.studies.cirsse130.chapter2 import REPORT_HALF_WIDTH_DEG
from inertial_dr.studies.cirsse130.report import reference_rows
from inertial_dr.sim.loop import simulate


def test_case_metrics_produce_exactly_the_reference_keys_and_units(robot):
    """Short real runs of every case: the rows join the reference table row by row."""
    rows = []
    for case in X.chapter5_cases().values():
        results = {c: simulate(X.scenario(case, c, duration_s=0.6), robot) for c in case.conditions}
        rows += X.case_metrics(case, results)
    ours = {(r["table"], r["case"], r["axis"], r["quantity"], r["condition"]): r["unit"] for r in rows}
    ref = {(r["table"], r["case"], r["axis"], r["quantity"], r["condition"]): r["unit"]
           for r in reference_rows() if r["table"] != "2.2"}
    assert ours == ref
    assert len(rows) == len(ours)


def test_unknown_case_is_a_clear_error():
    with pytest.raises(ConfigurationError, match="unknown case 'sine_1s'"):
        X.scenario("sine_1s")


def test_the_platform_rotation_is_the_pan_joint_about_the_vertical(robot):
    from inertial_dr.kinematics.poses import frame_pose

    z2 = frame_pose(robot, np.zeros(9), "2")[:3, 2]
    np.testing.assert_allclose(z2, [0, 0, 1], atol=1e-15)
    for case in X.chapter5_cases().values():
        d = case.disturbance(np.linspace(0, case.duration_s, 50))
        assert np.all(d[:, [0, 2]] == 0) and np.abs(d[:, 1]).max() > 0


def test_nominal_pose_is_within_limits_and_away_from_singularities(robot):
    q = np.r_[0, 0, 0, np.radians(X.NOMINAL_THETA_DEG)]
    assert np.all(q >= robot.lower_limits) and np.all(q <= robot.upper_limits)
    assert min(abs(v) for v in singularity_factors(q).values()) > 0.3


@pytest.fixture(scope="module")
def sweeps(robot):
    return {kind: X.singularity_sweep(robot, kind) for kind in SINGULARITIES}


@pytest.mark.parametrize("kind", SINGULARITIES)
def test_singular_wells_have_the_reports_half_widths(sweeps, kind):
    """Section 5.4: control becomes weak ≈ 30°, 10°, 8° from the singular point (σ_min = 0.1)."""
    sw = sweeps[kind]
    assert sw.half_width_deg == pytest.approx(REPORT_HALF_WIDTH_DEG[kind], abs=3.0)
    assert sw.well_start_deg < sw.singular_angle_deg < sw.well_end_deg
    assert np.isinf(sw.inv_det[sw.angle_deg.size // 2]) or abs(sw.inv_det[sw.angle_deg.size // 2]) > 1e6


def test_wrist_well_shuts_off_joints_7_and_9(sweeps):
    """Fig. 5.20: Δθd(4) and Δθd(6) go (nearly) to zero inside the wrist well."""
    sw = sweeps["wrist"]
    inside = (sw.angle_deg > sw.well_start_deg + 0.5) & (sw.angle_deg < sw.well_end_deg - 0.5)
    edge = (sw.angle_deg < sw.well_start_deg) & (sw.angle_deg > sw.well_start_deg - 1.0)
    for j in (3, 5):
        assert np.abs(sw.delta_theta_d[inside, j]).max() < 0.1 * np.abs(sw.delta_theta_d[edge, j]).max()


def test_arm_stretched_well_shuts_off_the_elbow(sweeps):
    """Fig. 5.18: the elbow command Δθd(3) shuts off in the workspace-boundary well."""
    sw = sweeps["arm_fully_stretched"]
    inside = (sw.angle_deg > sw.well_start_deg + 0.5) & (sw.angle_deg < sw.well_end_deg - 0.5)
    outside = sw.angle_deg < sw.well_start_deg
    assert np.abs(sw.delta_theta_d[inside, 2]).max() < 0.25 * np.abs(sw.delta_theta_d[outside, 2]).max()

"""Figures 2.2–2.4: the norm sweeps and well widths, against closed forms and numpy, and the
report's qualitative claims (Section 2.4.1, Section 5.4)."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from inertial_dr import jacobian
from inertial_dr.studies.cirsse130.chapter2 import FIGURES, chapter2_sweeps, norm_sweep, well_width
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.studies.cirsse130.cart_puma import NOMINAL_THETA_DEG

REPO = Path(__file__).resolve().parents[1]
SIGMA_MIN = 0.1


@pytest.fixture(scope="module")
def sweeps():
    return chapter2_sweeps(sigma_min=SIGMA_MIN, n=801)


def test_well_width_of_a_known_curve():
    """σ = |sin x|: σ < σ_min on |x| < asin(σ_min)."""
    x = np.linspace(-40, 40, 801)
    sigma = np.abs(np.sin(np.radians(x)))
    assert well_width(x, sigma, 0.1, 0.0) == pytest.approx(2 * math.degrees(math.asin(0.1)), abs=1e-3)
    assert well_width(x, sigma + 0.2, 0.1, 0.0) == 0.0
    assert math.isnan(well_width(x, sigma, 0.9, 0.0))  # wider than the sweep


@pytest.mark.parametrize("sigma_min", [0.05, 0.1, 0.2])
def test_wrist_well_has_the_closed_form_width(robot, sigma_min):
    """E's columns are unit vectors with one product C8, so σ_3(E) = sqrt(1 − |C8|) for any q7:
    the J‡ well is |q8| < acos(1 − σ_min²)."""
    s = norm_sweep(robot, "wrist", sigma_min=sigma_min, n=801)
    assert s.joint == 8 and s.singular_angle_deg == 0.0
    np.testing.assert_allclose(s.sigma_E, np.sqrt(1 - np.abs(np.cos(np.radians(s.angle_deg)))), atol=1e-12)
    assert s.well_width_deg == pytest.approx(2 * math.degrees(math.acos(1 - sigma_min**2)), abs=2e-3)


def test_sweeps_pass_through_the_singular_angle(robot, sweeps):
    for kind, s in sweeps.items():
        assert s.kind == kind and s.joint == {"hand_over_head": 5, "arm_fully_stretched": 6, "wrist": 8}[kind]
        i = int(np.argmin(np.abs(s.angle_deg - s.singular_angle_deg)))
        assert s.sigma_J[i] < 1e-12 and s.norm_inverse[i] > 1e12
        assert s.angle_deg[0] == pytest.approx(s.singular_angle_deg - 40) and s.angle_deg[-1] == pytest.approx(
            s.singular_angle_deg + 40
        )


def test_norm_curves_against_numpy(robot, sweeps):
    """Outside its well each map is J⁻¹ (same norm); ‖J⁻¹‖₂ is numpy's on the same J; ‖J†‖₂
    never exceeds 1/σ_min."""
    for s in sweeps.values():
        outside_ddag = s.sigma_blocks >= SIGMA_MIN
        outside_dag = s.sigma_J >= SIGMA_MIN
        np.testing.assert_allclose(s.norm_approx_pseudo_inverse[outside_ddag], s.norm_inverse[outside_ddag], rtol=1e-9)
        np.testing.assert_allclose(s.norm_pseudo_inverse[outside_dag], s.norm_inverse[outside_dag], rtol=1e-9)
        assert np.all(s.norm_pseudo_inverse <= 1 / SIGMA_MIN * (1 + 1e-12))
        assert np.all(s.sigma_J <= s.sigma_blocks * (1 + 1e-12) + 1e-15)
    s = sweeps["hand_over_head"]
    q = np.r_[0.0, 0.0, 0.0, np.radians(NOMINAL_THETA_DEG)]
    for m in (0, 100, 700):
        q[4] = math.radians(s.angle_deg[m])
        assert s.norm_inverse[m] == pytest.approx(np.linalg.norm(np.linalg.inv(jacobian(robot, q, "3", "9", "6")), 2), rel=1e-9)


def test_section_2_4_1_norms_drop_at_the_well_edges(sweeps):
    """"The discontinuities in ‖J†‖₂ and ‖J‡‖₂ occur when σ_r falls below σ_min"."""
    for s in sweeps.values():
        for sigma, norm in ((s.sigma_blocks, s.norm_approx_pseudo_inverse), (s.sigma_J, s.norm_pseudo_inverse)):
            inside = sigma < SIGMA_MIN
            edges = np.flatnonzero(np.diff(inside.astype(int)))
            assert len(edges) == 2
            for e in edges:
                out_i, in_i = (e, e + 1) if inside[e + 1] else (e + 1, e)
                assert norm[out_i] / norm[in_i] > 1.5


def test_section_2_4_1_larger_sigma_min_widens_the_well(robot):
    for kind in FIGURES:
        widths = [norm_sweep(robot, kind, sigma_min=s, n=401).well_width_deg for s in (0.02, 0.05, 0.1)]
        assert widths[0] < widths[1] < widths[2]


def test_J_dagger_well_contains_the_J_ddag_well(sweeps):
    for s in sweeps.values():
        assert np.all((s.sigma_blocks < SIGMA_MIN) <= (s.sigma_J < SIGMA_MIN))
        assert s.well_width_pinv_deg >= s.well_width_deg


def test_section_5_4_well_half_widths(sweeps):
    """Section 5.4 (σ_min = 0.1): control becomes very weak ≈30° (arm fully stretched), ≈10°
    (hand over head) and ≈8° (wrist) from the singular point. Measured at the nominal pose:
    ±30.5°, ±8.2°, ±8.1° (full widths 61.0°, 16.4°, 16.2°)."""
    half = {k: s.well_width_deg / 2 for k, s in sweeps.items()}
    assert half["arm_fully_stretched"] == pytest.approx(30, abs=2.5)
    assert half["hand_over_head"] == pytest.approx(10, abs=2.5)
    assert half["wrist"] == pytest.approx(8, abs=2.5)
    assert half["arm_fully_stretched"] > 3 * max(half["hand_over_head"], half["wrist"])


def test_unknown_singularity_and_bad_sweep_are_refused(robot):
    with pytest.raises(ConfigurationError, match="unknown singularity 'elbow'; expected one of"):
        norm_sweep(robot, "elbow")
    with pytest.raises(ConfigurationError, match="need half_width_deg > 0 and n >= 3"):
        norm_sweep(robot, "wrist", n=1)


def test_analysis_script_writes_the_three_figures(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("chapter2_norms", REPO / "analysis" / "chapter2_norms.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert script.main(["--out", str(tmp_path), "--points", "201"]) == 0
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == ["figure_2_2_hand_over_head.png", "figure_2_3_arm_fully_stretched.png", "figure_2_4_wrist.png"]
    for name in pngs:
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out = capsys.readouterr().out
    assert "J‡ well" in out and "wrist" in out

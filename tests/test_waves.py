"""Sea states: wavespectra's JONSWAP against the DNV-RP-C205 closed form, the realised Hs and
spectral peak over many seeded realisations, and cos-2s spreading."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import welch

from inertial_dr.bases.waves import SeaState, jonswap, realise, significant_height, spreading_weights


def _dnv_jonswap(omega, hs, tp, gamma):
    """DNV-RP-C205 (2010) Eq. 3.5.5.2-3: S_J = A_γ S_PM γ^exp(−(ω − ω_p)² / (2σ²ω_p²))."""
    wp = 2 * math.pi / tp
    s_pm = 5 / 16 * hs**2 * wp**4 * omega**-5 * np.exp(-5 / 4 * (omega / wp) ** -4)
    sigma = np.where(omega <= wp, 0.07, 0.09)
    return (1 - 0.287 * math.log(gamma)) * s_pm * gamma ** np.exp(-0.5 * ((omega - wp) / (sigma * wp)) ** 2)


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 7.0])
def test_the_spectrum_has_the_dnv_jonswap_shape_and_gamma_1_is_pierson_moskowitz(gamma):
    omega = np.linspace(0.25, 30.0, 20000)  # wide and fine: the integral is the spectrum's m0
    ours, dnv = jonswap(omega, 2.0, 8.0, gamma), _dnv_jonswap(omega, 2.0, 8.0, gamma)
    ratio = ours / dnv
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-9)  # the same shape
    assert 4 * math.sqrt(np.trapezoid(ours, omega)) == pytest.approx(2.0, rel=1e-4)  # scaled to Hs
    # DNV's normalisation A_γ = 1 − 0.287 ln γ is an approximation of that scaling: within 2 %
    assert ratio[0] == pytest.approx(1.0, abs=0.02)


def test_realised_hs_is_within_5_percent_over_many_realisations_and_the_peak_sits_at_tp():
    hs, tp, dt = 2.5, 9.0, 0.5
    t = np.arange(0.0, 1800.0, dt)
    heights, psd = [], 0.0
    for seed in range(20):
        z = realise(SeaState(hs, tp, seed=seed, n_frequencies=150)).elevation(t)
        heights.append(significant_height(z))
        f, p = welch(z, fs=1 / dt, nperseg=1024)
        psd = psd + p
    assert np.mean(heights) == pytest.approx(hs, rel=0.05)
    assert np.std(heights) < 0.1 * hs
    omega = 2 * math.pi * f
    resolution = 2 * math.pi / (1024 * dt)
    assert abs(omega[np.argmax(psd)] - 2 * math.pi / tp) <= 1.5 * resolution


def test_components_carry_exactly_the_target_variance_and_seeds_repeat():
    a, b = realise(SeaState(1.5, 7.0, seed=4)), realise(SeaState(1.5, 7.0, seed=4))
    assert 16 * a.m0 == pytest.approx(1.5**2, rel=1e-12)
    np.testing.assert_array_equal(a.phase, b.phase)
    c = realise(SeaState(1.5, 7.0, seed=5))
    assert not np.array_equal(a.phase, c.phase)
    wp = 2 * math.pi / 7.0
    assert a.omega.min() >= wp / 3 and a.omega.max() <= 4 * wp


def test_cos_2s_spreading_weights_follow_the_closed_form_and_split_the_energy():
    s, m = 4.0, 15
    theta = np.pi + 2 * np.pi * (np.arange(m) - m // 2) / m
    w = spreading_weights(theta, np.pi, s)
    expected = np.cos((theta - np.pi) / 2) ** (2 * s)
    np.testing.assert_allclose(w, expected / expected.sum(), rtol=1e-9)
    sea = realise(SeaState(2.0, 8.0, spreading_s=s, n_directions=m, n_frequencies=40))
    assert sea.amplitude.size == 40 * m
    assert 16 * sea.m0 == pytest.approx(4.0, rel=1e-12)
    per_direction = (sea.amplitude**2).reshape(40, m).sum(axis=0)
    np.testing.assert_allclose(per_direction / per_direction.sum(), w, rtol=1e-9)


def test_without_the_wave_library_a_sea_state_setup_is_refused_before_any_run(monkeypatch):
    import sys

    from inertial_dr.core.errors import ConfigurationError
    from inertial_dr.studies.seastate.cells import SeaStateSetup

    for name in {"wavespectra", *(m for m in sys.modules if m.startswith("wavespectra."))}:
        monkeypatch.setitem(sys.modules, name, None)  # as if the [marine] extra were not installed
    with pytest.raises(ConfigurationError, match=r'sea states need wavespectra: pip install "inertial_dr\[marine\]"'):
        SeaStateSetup(record_s=30.0)

"""Short-crested seas: DNV's cos^n and the cos-2s law matched by their directional spread
(numerical integration), the weights against cos-2s's analytic spread, a spread sea's deck motion
against closed forms (Parseval over one record, the spectral sum over seeds, a double integral over
frequency and direction), the study's default, and the long-crested option bit for bit as before."""

from __future__ import annotations

import dataclasses
import hashlib
import math

import numpy as np
import pytest
from scipy import integrate
from scipy.special import gammaln

from inertial_dr import cli
from inertial_dr.bases.deck_response import deck_rms, deck_transfer
from inertial_dr.bases.rao import load_rao
from inertial_dr.bases.ship import ShipBase
from inertial_dr.bases.waves import (BAND, WIND_SEA_DIRECTIONS, WIND_SEA_SPREADING_S, SeaState, cos2s_exponent,
                                     directional_spread, jonswap, realise, spreading_weights)
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.studies.seastate.cells import SeaStateSetup, cell_scenario, ship_robot


def _circular_spread(density, lo, hi):
    """sqrt(2 (1 − m1)) of a density on [lo, hi] about 0, by quadrature (normalised here)."""
    area = integrate.quad(density, lo, hi, epsabs=0, epsrel=1e-12, limit=200)[0]
    m1 = integrate.quad(lambda t: density(t) * math.cos(t), lo, hi, epsabs=0, epsrel=1e-12, limit=200)[0] / area
    return math.sqrt(2.0 * (1.0 - m1))


@pytest.mark.parametrize("n", [1.0, 2.0, 4.0, 10.0])
def test_the_cos_2s_exponent_has_the_directional_spread_of_dnvs_cos_n(n):
    s = cos2s_exponent(n)
    cos_n = _circular_spread(lambda t: math.cos(t) ** n, -math.pi / 2, math.pi / 2)
    cos_2s = _circular_spread(lambda t: math.cos(t / 2) ** (2 * s), -math.pi, math.pi)
    assert cos_2s == pytest.approx(cos_n, rel=1e-9)
    assert directional_spread(s) == pytest.approx(cos_n, rel=1e-9)


def test_the_wind_sea_is_cos_squared_s_8_over_3pi_minus_8():
    assert WIND_SEA_SPREADING_S == pytest.approx(8.0 / (3.0 * math.pi - 8.0), rel=1e-12)
    assert math.degrees(directional_spread(WIND_SEA_SPREADING_S)) == pytest.approx(31.50, abs=0.01)


@pytest.mark.parametrize("s, m, tol", [(1.0, 721, 1e-9), (WIND_SEA_SPREADING_S, 721, 1e-9),
                                       (WIND_SEA_SPREADING_S, WIND_SEA_DIRECTIONS, 1e-6), (20.0, 721, 1e-9)])
def test_spreading_weights_sum_to_one_and_have_cos_2s_analytic_spread(s, m, tol):
    theta = 0.7 + 2 * np.pi * (np.arange(m) - m // 2) / m
    w = spreading_weights(theta, 0.7, s)
    assert w.sum() == pytest.approx(1.0, abs=1e-12)
    # the analytic density Γ(s+1) / (2√π Γ(s+1/2)) cos^{2s}(θ/2) at the nodes, times Δθ
    density = np.exp(gammaln(s + 1) - gammaln(s + 0.5)) / (2 * math.sqrt(math.pi)) * np.cos((theta - 0.7) / 2) ** (2 * s)
    np.testing.assert_allclose(w, density * 2 * np.pi / m, rtol=1e-9 if m > 100 else 1e-6)
    m1 = abs(np.sum(w * np.exp(1j * (theta - 0.7))))
    assert math.sqrt(2 * (1 - m1)) == pytest.approx(math.sqrt(2 / (s + 1)), rel=tol)


SPREAD = SeaState(hs_m=0.5, tp_s=10.0, heading_rad=math.radians(135), spreading_s=WIND_SEA_SPREADING_S,
                  n_frequencies=30, n_directions=7, seed=3)


def test_a_spread_seas_deck_variance_is_the_closed_form_over_seeds_and_parseval_over_one_record():
    """A spread sea's directions share their frequencies: one record's variance (10 hours) is
    Parseval's over the merged components, Σ_i |Σ_j C_ij|²/2, and over seeds that averages to the
    closed form Σ_ij S_i Δω D_j Δθ |H_ij|² (not one seed's: its amplitudes per frequency are random)."""
    rao = load_rao("supply")
    base = ShipBase(SPREAD, ramp_s=1.0)
    omega, merged = base._model()[1:]
    assert omega.size == SPREAD.n_frequencies  # the directions of a frequency are one component
    t = np.arange(1.0, 36000.0, 1.0)  # the band ends at 4 ω_p = 2.5 rad/s, below Nyquist's π
    x = np.concatenate([base.ship_motion(chunk)[0] for chunk in np.array_split(t, 8)])
    np.testing.assert_allclose(x.var(axis=0)[2:5], 0.5 * (np.abs(merged) ** 2).sum(axis=0)[2:5], rtol=0.01)
    q = base.trajectory(t[::10])[0]  # the deck point (exact rigid-body motion) against the linear lever arm
    waves = base.waves
    linear = deck_transfer(rao, waves.omega, waves.direction, base.deck_position_m)[:, 2]
    c = (linear * waves.amplitude * np.exp(1j * waves.phase)).reshape(SPREAD.n_frequencies, -1).sum(axis=1)
    assert q[:, 2].var() == pytest.approx(0.5 * (np.abs(c) ** 2).sum(), rel=0.02)
    rms = deck_rms(SPREAD, deck_position_m=base.deck_position_m)
    closed = np.array([rms["roll"], rms["pitch"], rms["heave"]]) ** 2
    per_seed, unmerged = [], []
    for seed in range(30):
        w = realise(dataclasses.replace(SPREAD, seed=seed))
        h = deck_transfer(rao, w.omega, w.direction, base.deck_position_m) * (w.amplitude * np.exp(1j * w.phase))[:, None]
        unmerged.append(0.5 * (np.abs(h) ** 2).sum(axis=0))  # the variance averaged over the phases
        per_seed.append(0.5 * (np.abs(h.reshape(SPREAD.n_frequencies, -1, 3).sum(axis=1)) ** 2).sum(axis=0))
    np.testing.assert_allclose(np.mean(unmerged, axis=0), closed, rtol=0.02)  # frequencies within their bins
    per_seed = np.array(per_seed)
    spread = per_seed.std(axis=0, ddof=1)
    assert (np.abs(per_seed.mean(axis=0) - closed) < 4 * spread / np.sqrt(len(per_seed))).all()
    assert (spread / closed > 0.1).all()  # one seed is not the closed form


def test_the_deck_rms_closed_form_matches_a_double_integral_over_frequency_and_direction():
    rao = load_rao("supply")
    r = np.array([-20.0, 0.0, 4.0])
    sea = SeaState(hs_m=1.0, tp_s=8.0, heading_rad=math.radians(135), spreading_s=WIND_SEA_SPREADING_S,
                   n_frequencies=200, n_directions=WIND_SEA_DIRECTIONS)
    lo, hi = BAND[0] * sea.omega_peak, BAND[1] * sea.omega_peak
    w = np.linspace(lo, hi, 801)
    s_w = jonswap(w, 1.0, 8.0, 3.3)
    s_w *= (1.0 / 16.0) / integrate.trapezoid(s_w, w)  # Hs²/16 over the band
    theta = np.linspace(-math.pi, math.pi, 721)
    s = WIND_SEA_SPREADING_S
    d = math.exp(gammaln(s + 1) - gammaln(s + 0.5)) / (2 * math.sqrt(math.pi)) * np.cos(theta / 2) ** (2 * s)
    ww, tt = np.meshgrid(w, sea.heading_rad + theta, indexing="ij")
    h2 = np.abs(deck_transfer(rao, ww.ravel(), tt.ravel(), r)).reshape(w.size, theta.size, 3) ** 2
    variance = integrate.trapezoid(integrate.trapezoid(h2 * d[None, :, None], theta, axis=1) * s_w[:, None], w, axis=0)
    got = deck_rms(sea, deck_position_m=r)
    np.testing.assert_allclose([got["roll"], got["pitch"], got["heave"]], np.sqrt(variance), rtol=0.006)
    head = [deck_rms(SeaState(hs_m=1.0, tp_s=8.0, spreading_s=s, n_directions=m))["roll"]
            for s, m in ((0.0, 1), (WIND_SEA_SPREADING_S, WIND_SEA_DIRECTIONS))]
    assert head[1] > 3 * head[0]  # head seas roll the deck once they are spread


def test_the_study_is_short_crested_by_default_and_long_crested_on_request():
    setup = SeaStateSetup(record_s=1.0)
    assert (setup.spreading_s, setup.n_directions) == (WIND_SEA_SPREADING_S, WIND_SEA_DIRECTIONS)
    assert SeaStateSetup(record_s=1.0, spreading_s=0).n_directions == 1
    assert SeaStateSetup(record_s=1.0, spreading_s=2.0, n_directions=9).n_directions == 9
    sea = cell_scenario(ship_robot("ur5"), "dls", 1.0, 8.0, 180.0, setup).base.sea
    assert (sea.spreading_s, sea.n_directions) == (WIND_SEA_SPREADING_S, WIND_SEA_DIRECTIONS)
    from inertial_dr.cli.seastate_map import _spreading

    parse = cli.build_parser().parse_args
    assert _spreading(parse(["seastate"])) == {}
    assert _spreading(parse(["seastate", "--long-crested"])) == {"spreading_s": 0.0}
    assert _spreading(parse(["seastate", "--spreading", "3", "--directions", "9"])) == {"spreading_s": 3.0,
                                                                                          "n_directions": 9}


def _digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    return h.hexdigest()[:16]


#: The long-crested seas of the code before short-crested seas were the study's default (sha256
#: of the float64 arrays of their components, computed on that code).
LONG_CRESTED = [((1.0, 8.0, 180.0, 0), "dcc027de07a64c53"), ((2.0, 8.0, 90.0, 3), "845a4e5e66e410ba")]


@pytest.mark.parametrize("cell, waves_digest", LONG_CRESTED)
def test_the_long_crested_option_is_bit_identical_to_the_earlier_seas(cell, waves_digest):
    from inertial_dr.cli.seastate_map import _spreading

    hs, tp, heading_deg, seed = cell
    setup = SeaStateSetup(record_s=1.0, seed=seed, **_spreading(cli.build_parser().parse_args(["seastate",
                                                                                               "--long-crested"])))
    base = cell_scenario(ship_robot("ur5"), "dls", hs, tp, heading_deg, setup).base
    waves = realise(base.sea)
    assert _digest(waves.omega, waves.direction, waves.amplitude, waves.phase) == waves_digest
    earlier = ShipBase(SeaState(hs, tp, heading_rad=math.radians(heading_deg), seed=seed))  # the earlier default cell's
    t = np.linspace(0.0, 140.0, 701)
    for got, want in zip(base.trajectory(t), earlier.trajectory(t)):
        assert np.array_equal(got, want)


@pytest.mark.parametrize("make, message", [
    (lambda: cos2s_exponent(0.0), "n must be > 0"),
    (lambda: cos2s_exponent(float("nan")), "n must be finite"),
    (lambda: SeaStateSetup(record_s=1.0, spreading_s=-1.0), "spreading_s must be >= 0"),
    (lambda: SeaStateSetup(record_s=1.0, n_directions=4), "odd n_directions >= 3, got 4"),
    (lambda: SeaStateSetup(record_s=1.0, spreading_s=0.0, n_directions=5), "has n_directions = 1, got 5"),
    (lambda: SeaStateSetup(record_s=1.0, n_frequencies=300), "= 6300 wave components; at most 5000"),
    (lambda: deck_rms(SPREAD, n_directions=4), "odd n_directions >= 3, got 4"),
])
def test_bad_spreading_is_refused_in_one_line(make, message):
    with pytest.raises(ConfigurationError) as err:
        make()
    assert message in str(err.value) and "\n" not in str(err.value)


def _one_line(capsys, argv) -> str:
    assert cli.main(argv) == 2
    (line,) = capsys.readouterr().err.splitlines()
    return line


def test_the_command_refuses_contradictory_spreading_in_one_line(tmp_path, capsys):
    line = _one_line(capsys, ["seastate", "--long-crested", "--spreading", "3", "--out", str(tmp_path)])
    assert line == "inertial-dr: error: --long-crested is --spreading 0; give one of them, not --spreading 3 beside it"
    line = _one_line(capsys, ["seastate", "--long-crested", "--directions", "5", "--out", str(tmp_path)])
    assert line.endswith("a long-crested sea (spreading_s = 0) has n_directions = 1, got 5")


def test_a_table_that_spans_the_heading_but_not_the_spread_sea_says_so(tmp_path, capsys):
    from inertial_dr.bases.rao import write_rao_csv

    full = load_rao("supply")
    keep = (np.degrees(full.heading) >= 150) & (np.degrees(full.heading) <= 210.5)
    path = tmp_path / "narrow.csv"
    write_rao_csv(path, full.omega, full.heading[keep], full.values[:, keep], ["vessel: narrow"])
    line = _one_line(capsys, ["seastate", "--vessel", str(path), "--hs", "1", "--tp", "8", "--heading", "180",
                              "--out", str(tmp_path / "o")])
    assert line.endswith("(a direction of the short-crested sea about heading 180 deg; a long-crested sea has "
                         "its heading only)")
    assert "is outside the RAO table's headings (150 to 210 deg" in line

"""Chapter 5 metrics against closed forms and against the report's own tables."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inertial_dr.metrics import a_mse_db, max_error, max_overshoot, mse, settling_time
from inertial_dr.studies.cirsse130.report import reference_rows


def test_settling_time_of_an_exponential_is_tau_ln_25():
    """e^{-t/τ} enters the 4 % band for good at τ·ln(25)."""
    tau, t0 = 0.3, 0.5
    t = np.linspace(0, 5, 500001)
    x = np.where(t >= t0, np.exp(-(t - t0) / tau), 0.0)
    assert settling_time(t, x, t0)[()] == pytest.approx(tau * math.log(25), abs=2e-5)


def test_settling_time_counts_the_last_exit_of_an_oscillation():
    t = np.linspace(0, 10, 100001)
    x = np.exp(-t) * np.cos(2 * np.pi * t)
    ts = settling_time(t, x, 0.0)[()]
    # after ts the envelope may touch but never exceed the band; just before ts it does
    assert np.all(np.abs(x[t >= ts]) <= 0.04 + 1e-12)
    assert np.abs(x[(t > ts - 0.2) & (t < ts)]).max() > 0.04


def test_settling_time_is_inf_when_unsettled_and_zero_for_a_zero_signal():
    t = np.linspace(0, 1, 101)
    assert math.isinf(settling_time(t, t, 0.0)[()])
    assert settling_time(t, np.zeros_like(t), 0.0)[()] == 0.0


def test_overshoot_max_error_and_mse_per_column():
    t = np.linspace(0, 1, 11)
    x = np.column_stack([np.sin(t), -2 * t])
    np.testing.assert_allclose(max_overshoot(t, x, 0.5), [np.sin(1.0), 2.0])
    np.testing.assert_allclose(max_error(x), [np.sin(1.0), 2.0])
    np.testing.assert_allclose(mse(x), [np.mean(np.sin(t) ** 2), np.mean(4 * t**2)])


def test_a_mse_is_the_reports_20_log10_of_the_mse_ratio():
    """Every A_MSE row of Tables 5.7 and 5.10 follows from its table's MSE rows with Eq. 5.2 as
    the report computed it (20·log10 of a ratio of powers, not 10·log10)."""
    rows = reference_rows()
    mse_rows = {(r["case"], r["axis"], r["condition"]): r["value"] for r in rows if r["quantity"] == "mse"}
    checked = 0
    for r in rows:
        if r["quantity"] != "a_mse":
            continue
        ratio = a_mse_db(mse_rows[(r["case"], r["axis"], "with_rejection")],
                         mse_rows[(r["case"], r["axis"], "without_rejection")])
        assert ratio == pytest.approx(r["value"], abs=0.01), r
        assert 10 * math.log10(10 ** (ratio / 20)) != pytest.approx(r["value"], abs=0.5)
        checked += 1
    assert checked == 20

"""The performance measures of Chapter 5, on sampled error signals.

* maximum overshoot: the peak absolute error after the disturbance starts (the report
  tabulates it for steps; the error starts at zero, so its largest excursion is the peak). The
  report does not define it; the other reading, [`overshoot_past_zero`][inertial_dr.metrics.overshoot_past_zero], is how far the
  error swings past zero to the side opposite its peak;
* 4 % settling time (Section 5.1.1): the time for the error to enter and remain within ±ε
  of zero, ε = 4 % of the peak absolute error, measured from the disturbance onset;
* maximum error and mean-square error (MSE) over the run;
* A_MSE (Eq. 5.2): 20·log10(MSE with / MSE without). This is the report's own definition, and
  what its Table 5.7 holds (e.g. X, T = 16 s: 20·log10(7.220e-3 / 9.641) = −62.51 dB). Note that
  MSE is already a power, so the conventional decibel ratio would be 10·log10; A_MSE as defined
  is twice that.
"""

from __future__ import annotations

import math

import numpy as np

from inertial_dr.core.errors import ShapeError


def _signal(t, x) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or x.shape[:1] != t.shape:
        raise ShapeError(f"t must be (N,) and x (N, ...), got {t.shape} and {x.shape}")
    if t.size == 0:
        raise ShapeError("empty signal")
    return t, x


def max_overshoot(t, x, t0: float = 0.0) -> np.ndarray:
    """Peak |x| for t ≥ t0 (per column).

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (s), increasing.
    x : array_like, shape (N, ...)
        The error signal, one row per sample (e.g. (N, 4): X, Y, Z in m and φ_e in rad).
    t0 : float, optional
        Disturbance onset (s); earlier samples are ignored (default 0).

    Returns
    -------
    numpy.ndarray, shape x.shape[1:]
        The peak absolute error per column, in the units of ``x``.

    Raises
    ------
    ShapeError
        ``t`` is not 1-D, ``x`` does not have one row per time, or the signal is empty.
    """
    t, x = _signal(t, x)
    return np.abs(x[t >= t0]).max(axis=0)


def overshoot_past_zero(t, x, t0: float = 0.0) -> np.ndarray:
    """The classical overshoot: the largest excursion, for t ≥ t0, on the side of zero opposite
    the peak (0 for an error that never crosses zero), per column.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (s), increasing.
    x : array_like, shape (N, ...)
        The error signal, one row per sample.
    t0 : float, optional
        Disturbance onset (s).

    Returns
    -------
    numpy.ndarray, shape x.shape[1:]
        In the units of ``x`` (≥ 0).

    Raises
    ------
    ShapeError
        ``t`` is not 1-D, ``x`` does not have one row per time, or the signal is empty.
    """
    t, x = _signal(t, x)
    x = x[t >= t0]
    peak_sign = np.sign(np.take_along_axis(x, np.abs(x).argmax(axis=0)[None], axis=0)[0])
    return np.maximum((-peak_sign * x).max(axis=0), 0.0)


def settling_time(t, x, t0: float = 0.0, fraction: float = 0.04) -> np.ndarray:
    """Time after ``t0`` from which |x| stays within ``fraction`` × peak |x| (per column).

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (s), increasing.
    x : array_like, shape (N, ...)
        The error signal, one row per sample (e.g. (N, 4): X, Y, Z in m and φ_e in rad).
    t0 : float, optional
        Disturbance onset (s), from which the time is measured (default 0).
    fraction : float, optional
        Half-width of the band as a fraction of the peak |x| (default 0.04, the report's 4 %).

    Returns
    -------
    numpy.ndarray, shape x.shape[1:]
        Settling time per column (s): inf for a column that has not settled by the end of
        the record, 0 for one that never leaves the band (e.g. an identically zero error).

    Raises
    ------
    ShapeError
        ``t`` is not 1-D, ``x`` does not have one row per time, or the signal is empty.
    """
    t, x = _signal(t, x)
    keep = t >= t0
    t, x = t[keep], np.abs(x[keep])
    x2 = x.reshape(x.shape[0], -1)
    out = np.empty(x2.shape[1])
    for j in range(x2.shape[1]):
        peak = x2[:, j].max()
        outside = np.flatnonzero(x2[:, j] > fraction * peak)
        if peak == 0.0 or outside.size == 0:
            out[j] = 0.0
        elif outside[-1] == t.size - 1:
            out[j] = math.inf
        else:
            out[j] = t[outside[-1] + 1] - t0
    return out.reshape(x.shape[1:])


def max_error(x) -> np.ndarray:
    """Largest |x| over the run (per column).

    Parameters
    ----------
    x : array_like, shape (N, ...)
        The error signal, one row per sample.

    Returns
    -------
    numpy.ndarray, shape x.shape[1:]
        max |x| per column, in the units of ``x``.
    """
    return np.abs(np.asarray(x, dtype=float)).max(axis=0)


def mse(x) -> np.ndarray:
    """Mean-square error over the run (per column).

    Parameters
    ----------
    x : array_like, shape (N, ...)
        The error signal, one row per sample.

    Returns
    -------
    numpy.ndarray, shape x.shape[1:]
        mean(x²) per column, in the square of the units of ``x``.
    """
    x = np.asarray(x, dtype=float)
    return (x**2).mean(axis=0)


def a_mse_db(mse_with, mse_without) -> np.ndarray:
    """Eq. 5.2 as the report computes it: 20·log10(ε′_MS / ε_MS) dB.

    Parameters
    ----------
    mse_with : array_like
        MSE with disturbance rejection, ε′_MS.
    mse_without : array_like
        MSE without it, ε_MS (same units and a broadcastable shape).

    Returns
    -------
    numpy.ndarray
        A_MSE in dB (negative when rejection reduces the error).
    """
    return 20.0 * np.log10(np.asarray(mse_with, dtype=float) / np.asarray(mse_without, dtype=float))

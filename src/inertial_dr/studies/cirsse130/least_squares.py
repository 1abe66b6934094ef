"""Linearised least squares: a model's Jacobian by central differences, the parameters' covariance
(Gauss–Newton, with an optional Gaussian prior per parameter: a Laplace posterior) and a
prediction interval on a linear or a log scale. The held-out rows' intervals
([`inertial_dr.studies.cirsse130.uncertainty`][inertial_dr.studies.cirsse130.uncertainty]) are built from these.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.stats

from inertial_dr.core.errors import ConfigurationError

#: The interval's coverage.
COVERAGE = 0.90


def central_jacobian(f, x, steps, value=None) -> tuple[np.ndarray, np.ndarray]:
    """Central-difference Jacobian of a batched vector function.

    Parameters
    ----------
    f : callable
        Sequence of points (each shape (p,)) → array (n_points, m) of their values, all at once.
    x : array_like, shape (p,)
        Where to differentiate.
    steps : array_like, shape (p,)
        Positive step of each coordinate.
    value : array_like, shape (m,), optional
        f at ``x`` if already known: then ``f`` is called on the stepped points only.

    Returns
    -------
    value : numpy.ndarray, shape (m,)
        f at ``x``.
    jacobian : numpy.ndarray, shape (m, p)

    Raises
    ------
    ConfigurationError
        Steps not positive and finite, or of another length than ``x``.
    """
    x = np.asarray(x, dtype=float)
    steps = np.asarray(steps, dtype=float)
    if x.ndim != 1 or steps.shape != x.shape:
        raise ConfigurationError(f"steps of shape {steps.shape} for a point of shape {x.shape}")
    if not np.all(np.isfinite(steps) & (steps > 0)):
        raise ConfigurationError(f"central-difference steps must be positive and finite, got {steps.tolist()}")
    points = []
    for i, h in enumerate(steps):
        e = np.zeros_like(x)
        e[i] = h
        points += [x + e, x - e]
    if value is None:
        values = np.asarray(f([x] + points), dtype=float)
        value, values = values[0], values[1:]
    else:
        value, values = np.asarray(value, dtype=float), np.asarray(f(points), dtype=float)
    plus, minus = values[0::2], values[1::2]
    return value, ((plus - minus) / (2.0 * steps[:, None])).T


def gauss_newton_covariance(jacobian, residuals, prior_variance=None) -> tuple[np.ndarray, float]:
    """Linearised covariance of a least-squares fit, s² (JᵀJ)⁻¹ with s² = Σr² / (m − p); with a
    Gaussian prior of variances v on the parameters, (JᵀJ / s² + diag(1/v))⁻¹.

    Parameters
    ----------
    jacobian : array_like, shape (m, p)
        Of the residuals in the parameters, at the optimum.
    residuals : array_like, shape (m,)
    prior_variance : array_like, shape (p,), optional
        Positive (inf: no prior on that parameter).

    Returns
    -------
    covariance : numpy.ndarray, shape (p, p)
    variance : float
        s².

    Raises
    ------
    ConfigurationError
        Fewer residuals than parameters plus one, mismatched shapes, non-finite values or a
        Jacobian of rank below p (a parameter the residuals do not see).
    """
    J = np.asarray(jacobian, dtype=float)
    r = np.asarray(residuals, dtype=float)
    if J.ndim != 2 or r.shape != (J.shape[0],):
        raise ConfigurationError(f"a Jacobian of shape {J.shape} for {r.shape} residuals")
    m, p = J.shape
    if m <= p:
        raise ConfigurationError(f"{m} residuals cannot give the covariance of {p} parameters (need more than {p})")
    if not (np.all(np.isfinite(J)) and np.all(np.isfinite(r))):
        raise ConfigurationError("the Jacobian or the residuals hold non-finite values")
    variance = float(r @ r) / (m - p)
    if prior_variance is not None:
        v = np.asarray(prior_variance, dtype=float)
        if v.shape != (p,) or not np.all(v > 0):
            raise ConfigurationError(f"prior variances must be {p} positive values, got {np.ravel(v).tolist()}")
        # the posterior's information as a stacked least-squares system: J/s above diag(1/√v)
        J = np.vstack([J / math.sqrt(variance), np.diag(1.0 / np.sqrt(v))])
        variance = 1.0
    _, sv, vt = np.linalg.svd(J, full_matrices=False)
    if sv[-1] <= sv[0] * max(m, p) * np.finfo(float).eps:
        raise ConfigurationError(f"the Jacobian has rank below {p}: some parameter leaves the residuals unchanged")
    return variance * (vt.T / sv**2) @ vt, float(r @ r) / (m - p)


def prediction_interval(value: float, scale: str, variance: float, coverage: float = COVERAGE,
                        dof: float = math.inf) -> tuple[float, float]:
    """The interval of a row whose variance is ``variance`` on its scale.

    Parameters
    ----------
    value : float
        The model's value (natural units).
    scale : {"log", "linear"}
        The variance is of log(value) or of value.
    variance : float
        ≥ 0.
    coverage : float
        In (0, 1).
    dof : float
        Degrees of freedom of Student's t (inf: normal).

    Returns
    -------
    (low, high) : tuple of float
    """
    if not 0.0 < coverage < 1.0 or not variance >= 0.0 or scale not in ("log", "linear"):
        raise ConfigurationError(f"an interval needs 0 < coverage < 1, variance ≥ 0 and scale log or linear; "
                                 f"got {coverage}, {variance}, {scale!r}")
    half = scipy.stats.t.ppf(0.5 + coverage / 2.0, dof) * math.sqrt(variance)
    if scale == "log":
        return value * math.exp(-half), value * math.exp(half)
    return value - half, value + half

"""Confidence intervals from independent records.

A cell of an operability map is estimated from n records of its sea state, each with its own
seed, so each record's figure (its time within tolerance, its 95th-percentile errors) is an
independent draw of a random variable whose mean is the figure sought. The estimate is the mean
of the n record figures and its interval Student's t on them:

    x̄ ± t_{(1 + level)/2, n − 1} · s / √n,   s the records' sample standard deviation,

clipped to the figure's range (0–100 % for a share of time). Why not the bootstrap over records:
with the few records a map can afford (nine by default), the percentile bootstrap's interval is
too narrow by √((n − 1)/n) and takes the normal quantile where t's belongs, so a nominal 90 %
interval covers about 84 % at n = 9; Student's interval covers at its level when the record
figures are close to normal, which sums over hundreds of wave periods are (tests/
test_seastate_statistics.py measures the coverage on synthetic records of known probability).
One record gives no interval: its bounds are the figure's whole range.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.stats import t as student_t

from inertial_dr.core.checks import check_number
from inertial_dr.core.errors import ConfigurationError

#: The intervals' confidence level: a cell is operable when the lower bound of its 90 % interval
#: meets the requirement.
LEVEL = 0.90


@dataclass(frozen=True)
class Interval:
    """An estimate and its confidence interval.

    Parameters
    ----------
    estimate : float
        The mean of the record figures (inf when a record's figure is unbounded: it diverged).
    low, high : float
        The interval's bounds (nan for no records; ``low`` nan when the estimate is inf).
    n : int
        Records behind it.
    level : float
        Confidence level.
    """

    estimate: float
    low: float
    high: float
    n: int
    level: float = LEVEL

    def as_dict(self) -> dict:
        """Plain data.

        Returns
        -------
        dict
        """
        return asdict(self)


def mean_interval(values, level: float = LEVEL, lower: float = -math.inf, upper: float = math.inf) -> Interval:
    """The mean of independent record figures and its Student-t interval (see the module note).

    Parameters
    ----------
    values : array_like, shape (n,)
        One figure per record (inf: unbounded, e.g. a diverged record's p95 error).
    level : float
        Confidence level, in (0, 1).
    lower, upper : float
        The figure's range: the interval is clipped to it (and is all of it for one record).

    Returns
    -------
    Interval

    Raises
    ------
    ConfigurationError
        A level outside (0, 1), or a NaN figure.
    """
    level = check_number(level, "level", positive=True)
    if level >= 1.0:
        raise ConfigurationError(f"level must be in (0, 1), got {level:g}")
    x = np.asarray(values, dtype=float).ravel()
    if np.isnan(x).any():
        raise ConfigurationError("a record's figure is NaN; an interval needs every record's figure")
    n = int(x.size)
    if n == 0:
        return Interval(math.nan, math.nan, math.nan, 0, level)
    mean = float(x.mean()) if np.isfinite(x).all() else float(np.inf if (x == np.inf).any() else -np.inf)
    if not math.isfinite(mean):
        return Interval(mean, math.nan, mean, n, level)
    if n == 1:
        return Interval(mean, lower, upper, 1, level)
    half = float(student_t.ppf(0.5 + level / 2, n - 1)) * float(x.std(ddof=1)) / math.sqrt(n)
    return Interval(mean, max(lower, mean - half), min(upper, mean + half), n, level)

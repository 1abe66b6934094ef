"""Input checks at the toolkit's boundary: each turns bad input into one of its own errors,
naming what was expected and what came."""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

from inertial_dr.core.errors import ConfigurationError, ShapeError


def check_vector(x, n: int, name: str) -> np.ndarray:
    """A finite real float vector of length ``n``, or [`ShapeError`][inertial_dr.core.errors.ShapeError] naming what was expected.

    Parameters
    ----------
    x : array_like
        The input.
    n : int
        Required length.
    name : str
        The input's name, for the error message.

    Returns
    -------
    numpy.ndarray, shape (n,)
        ``x`` as float64.

    Raises
    ------
    ShapeError
        ``x`` is complex, not numeric, not of shape (n,), or has NaN/inf.
    """
    try:
        complex_values = np.iscomplexobj(x)
        arr = None if complex_values else np.asarray(x, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:  # strings, ragged lists, huge integers
        raise ShapeError(f"{name} must be a numeric vector of length {n}: {exc}") from None
    if complex_values:
        raise ShapeError(f"{name} must be real, got complex values")
    if arr.shape != (n,):
        raise ShapeError(f"{name} must have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError(f"{name} contains NaN or inf: {arr}")
    return arr


def check_number(value, name: str, *, minimum: float | None = None, positive: bool = False,
                 maximum: float | None = None) -> float:
    """A finite real number (not a bool, not a string), optionally bounded, as a float.

    Parameters
    ----------
    value : object
        The input.
    name : str
        The input's name, for the error message.
    minimum : float, optional
        Smallest value allowed.
    positive : bool, optional
        Require ``value > 0`` (default False).
    maximum : float, optional
        Largest value allowed.

    Returns
    -------
    float
        ``value`` as a float.

    Raises
    ------
    ConfigurationError
        ``value`` is not a real number, not finite, or out of bounds.
    """
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise ConfigurationError(f"{name} must be a number, got {value!r:.80}")
    try:
        v = float(value)
    except OverflowError:  # an integer beyond float range
        v = math.inf
    if not math.isfinite(v):
        raise ConfigurationError(f"{name} must be finite, got {value!r}")
    if positive and v <= 0:
        raise ConfigurationError(f"{name} must be > 0, got {value!r}")
    if minimum is not None and v < minimum:
        raise ConfigurationError(f"{name} must be >= {minimum:g}, got {value!r}")
    if maximum is not None and v > maximum:
        raise ConfigurationError(f"{name} must be <= {maximum:g}, got {value!r}")
    return v


def check_int(value, name: str, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """An integer (not a bool, not a float), optionally bounded.

    Parameters
    ----------
    value : object
        The input.
    name : str
        The input's name, for the error message.
    minimum : int, optional
        Smallest value allowed.
    maximum : int, optional
        Largest value allowed.

    Returns
    -------
    int
        ``value`` as a Python int.

    Raises
    ------
    ConfigurationError
        ``value`` is not an integer or is out of bounds.
    """
    if isinstance(value, bool) or not isinstance(value, (Integral, np.integer)):
        raise ConfigurationError(f"{name} must be an integer, got {value!r:.80}")
    v = int(value)
    if minimum is not None and v < minimum:
        raise ConfigurationError(f"{name} must be >= {minimum}, got {value!r}")
    if maximum is not None and v > maximum:
        raise ConfigurationError(f"{name} must be <= {maximum}, got {value!r}")
    return v


def check_bool(value, name: str) -> bool:
    """A real bool: ``"no"`` or ``0`` are refused rather than read as truthy or falsy.

    Parameters
    ----------
    value : object
        The input (``bool`` or ``numpy.bool_``).
    name : str
        The input's name, for the error message.

    Returns
    -------
    bool
        ``value`` as a Python bool.

    Raises
    ------
    ConfigurationError
        ``value`` is not a bool.
    """
    if not isinstance(value, (bool, np.bool_)):
        raise ConfigurationError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_choice(value, choices, name: str):
    """``value`` if it is one of ``choices``, else a clear error listing them.

    Parameters
    ----------
    value : object
        The input (a str).
    choices : collection of str
        The allowed values.
    name : str
        The input's name, for the error message.

    Returns
    -------
    str
        ``value`` unchanged.

    Raises
    ------
    ConfigurationError
        ``value`` is not a str among ``choices``.
    """
    if not isinstance(value, str) or value not in choices:
        raise ConfigurationError(f"{name} must be one of {', '.join(map(str, choices))}; got {value!r}")
    return value


def check_distinct(values, name: str, what: str = "value") -> list:
    """``values`` as a list, if none is given twice.

    Parameters
    ----------
    values : iterable of hashable
        The input (e.g. law names).
    name : str
        The input's name, for the error message.
    what : str
        What one value is, for the error message (e.g. ``"law"``).

    Returns
    -------
    list
        ``values``, in order.

    Raises
    ------
    ConfigurationError
        A value appears more than once (the first such is named).
    """
    values = list(values)
    seen = set()
    for v in values:
        if v in seen:
            raise ConfigurationError(f"{name} lists {v} twice; give each {what} once")
        seen.add(v)
    return values

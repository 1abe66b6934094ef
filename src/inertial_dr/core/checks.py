"""Input checks at the toolkit's boundary: each turns bad input into one of its own errors,
naming what was expected and what came."""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

from inertial_dr.core.errors import ConfigurationError, ShapeError


def check_vector(x, n: int, name: str) -> np.ndarray:
    """A finite real float vector of length ``n``, or :class:`ShapeError` naming what was expected."""
    if np.iscomplexobj(x):
        raise ShapeError(f"{name} must be real, got complex values")
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name} must be a numeric vector of length {n}: {exc}") from None
    if arr.shape != (n,):
        raise ShapeError(f"{name} must have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError(f"{name} contains NaN or inf: {arr}")
    return arr


def check_number(value, name: str, *, minimum: float | None = None, positive: bool = False,
                 maximum: float | None = None) -> float:
    """A finite real number (not a bool, not a string), optionally bounded, as a float."""
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise ConfigurationError(f"{name} must be a number, got {value!r}")
    v = float(value)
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
    """An integer (not a bool, not a float), optionally bounded."""
    if isinstance(value, bool) or not isinstance(value, (Integral, np.integer)):
        raise ConfigurationError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if minimum is not None and v < minimum:
        raise ConfigurationError(f"{name} must be >= {minimum}, got {value!r}")
    if maximum is not None and v > maximum:
        raise ConfigurationError(f"{name} must be <= {maximum}, got {value!r}")
    return v


def check_bool(value, name: str) -> bool:
    """A real bool: ``"no"`` or ``0`` are refused rather than read as truthy or falsy."""
    if not isinstance(value, (bool, np.bool_)):
        raise ConfigurationError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_choice(value, choices, name: str):
    """``value`` if it is one of ``choices``, else a clear error listing them."""
    if not isinstance(value, str) or value not in choices:
        raise ConfigurationError(f"{name} must be one of {', '.join(map(str, choices))}; got {value!r}")
    return value

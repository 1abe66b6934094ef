"""The reference: the tool's target in the inertial frame, fixed or moving.

By default a run holds the tool's start pose (the report's task). A scenario's ``reference``
moves the target: every law follows it (the loop hands each law the target at its tick through
[`set_target`][inertial_dr.control.laws.base.BoundLaw.set_target]), and the run's errors are taken
against the target at each logged instant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inertial_dr.core.checks import check_number, check_vector
from inertial_dr.core.errors import ConfigurationError, ShapeError


def half_cosine_offset(displacement_m: np.ndarray, duration_s: float, t) -> np.ndarray:
    """The offset ``d (1 − cos(π s)) / 2`` with ``s = clip(t / T, 0, 1)``: from rest to rest, held
    at ``d`` after ``T``.

    Parameters
    ----------
    displacement_m : numpy.ndarray, shape (3,)
        d, m.
    duration_s : float
        T, s.
    t : float or array_like
        s.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
    """
    s = np.clip(np.asarray(t, dtype=float) / duration_s, 0.0, 1.0)
    return np.multiply.outer(0.5 * (1.0 - np.cos(np.pi * s)), displacement_m)


@dataclass(frozen=True, eq=False)
class ToolPath:
    """A target that moves the start pose's position along a straight line, in inertial
    coordinates, from rest to rest over ``duration_s`` after ``start_s``
    ([`half_cosine_offset`][inertial_dr.sim.reference.half_cosine_offset]); the orientation is held.

    Parameters
    ----------
    displacement_m : array_like, shape (3,)
        Where the target ends, from the start pose, in frame 0, m.
    duration_s : float
        How long the move takes, s (> 0).
    start_s : float
        When it starts, s (≥ 0).

    Raises
    ------
    ConfigurationError
        A displacement that is not a finite 3-vector, or a non-positive duration.
    """

    displacement_m: np.ndarray
    duration_s: float
    start_s: float = 0.0

    def __post_init__(self):
        try:
            object.__setattr__(self, "displacement_m", check_vector(self.displacement_m, 3, "displacement_m"))
        except ShapeError as exc:
            raise ConfigurationError(str(exc)) from None
        object.__setattr__(self, "duration_s", check_number(self.duration_s, "duration_s", positive=True))
        object.__setattr__(self, "start_s", check_number(self.start_s, "start_s", minimum=0.0))

    def poses(self, t, T_start: np.ndarray) -> np.ndarray:
        """The target at times ``t``.

        Parameters
        ----------
        t : array_like, shape (k,)
            s.
        T_start : numpy.ndarray, shape (4, 4)
            The tool's start pose.

        Returns
        -------
        numpy.ndarray, shape (k, 4, 4)
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.repeat(T_start[None], t.size, axis=0)
        out[:, :3, 3] += half_cosine_offset(self.displacement_m, self.duration_s, t - self.start_s)
        return out

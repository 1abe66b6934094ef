"""The tool moving in inertial space: the arm carries it along a straight line, the bus reacts to
the arm's motion, and the law compensates (the orbit case ``reach``).

The loop holds a fixed desired pose, so the motion is a law that wraps another: each call moves
the inner law's desired pose along the path (``displacement_m`` in inertial coordinates, a
half-cosine in time over ``duration_s``), the call count times the law period being the time
(the schedule calls a bound law once a law period from t = 0). The tool's error is then taken
against the same path ([`reach_errors`][inertial_dr.studies.orbit.reach.reach_errors]).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from inertial_dr.control.laws import KinematicLaw
from inertial_dr.control.laws.base import BoundLaw
from inertial_dr.core.checks import check_number, check_vector
from inertial_dr.core.errors import ConfigurationError, ShapeError
from inertial_dr.robots import Robot
from inertial_dr.sim.result import SimResult, errors_from_poses


def path_offset(displacement_m: np.ndarray, duration_s: float, t) -> np.ndarray:
    """The target's offset from the start at ``t``: ``d (1 − cos(π t / T)) / 2``, held at ``d``
    after ``T``.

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
class ReachLaw(KinematicLaw):
    """``inner`` holding a desired pose that moves along a line.

    Parameters
    ----------
    inner : KinematicLaw
        The law that does the work (its gains are the run's).
    displacement_m : array_like, shape (3,)
        Where the tool goes, relative to its start, inertial coordinates, m.
    duration_s : float
        How long it takes, s (> 0).
    law_period_s : float
        The schedule's law period, s (> 0).
    """

    inner: KinematicLaw | None = None
    displacement_m: np.ndarray = field(default_factory=lambda: np.array([0.1, 0.0, 0.0]))
    duration_s: float = 2.0
    law_period_s: float = 0.0051
    name: ClassVar[str] = "reach"

    def __post_init__(self):
        if not isinstance(self.inner, KinematicLaw):
            raise ConfigurationError(f"ReachLaw needs an inner KinematicLaw, got {self.inner!r}")
        object.__setattr__(self, "Kc", self.inner.Kc)
        object.__setattr__(self, "sigma_min", self.inner.sigma_min)
        try:
            object.__setattr__(self, "displacement_m", check_vector(self.displacement_m, 3, "displacement_m"))
        except ShapeError as exc:
            raise ConfigurationError(str(exc)) from None
        object.__setattr__(self, "duration_s", check_number(self.duration_s, "duration_s", positive=True))
        object.__setattr__(self, "law_period_s", check_number(self.law_period_s, "law_period_s", positive=True))

    def bind(self, robot: Robot, q_nominal, T_0_E_desired) -> "BoundReach":
        return BoundReach(self, robot, q_nominal, T_0_E_desired)

    def describe(self) -> dict:
        """As [`KinematicLaw.describe`][inertial_dr.control.laws.base.KinematicLaw.describe], with the inner law and the path.

        Returns
        -------
        dict
        """
        return {**self.inner.describe(), "name": self.name, "inner": self.inner.name,
                "displacement_m": self.displacement_m.tolist(), "duration_s": self.duration_s}


class BoundReach(BoundLaw):
    """[`ReachLaw`][inertial_dr.studies.orbit.reach.ReachLaw] bound to a robot: the inner law bound, its desired pose moved each call.

    Parameters
    ----------
    law : ReachLaw
    robot, q_nominal, T_0_E_desired
        As [`BoundLaw`][inertial_dr.control.laws.base.BoundLaw]; ``T_0_E_desired`` is the path's start.
    """

    takes_generalized_jacobian = True

    def __init__(self, law, robot, q_nominal, T_0_E_desired):
        super().__init__(law, robot, q_nominal, T_0_E_desired)
        self.inner = law.inner.bind(robot, q_nominal, T_0_E_desired)
        self.calls = 0

    def use_jacobian(self, kind: str) -> None:
        """As [`BoundLaw.use_jacobian`][inertial_dr.control.laws.base.BoundLaw.use_jacobian], passed to the inner law.

        Parameters
        ----------
        kind : {"fixed", "generalized"}
        """
        self.inner.use_jacobian(kind)
        self.jacobian = self.inner.jacobian

    def jacobian_inverse(self, theta):
        """The inner law's inverse.

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates.

        Returns
        -------
        numpy.ndarray, shape (n_arm, 6)
        """
        return self.inner.jacobian_inverse(theta)

    def delta_theta(self, theta, T_0_E):
        """The inner law's Δθ_d towards the path's point at this call's time.

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates from the encoders.
        T_0_E : numpy.ndarray, shape (4, 4)
            Measured tool pose in frame 0.

        Returns
        -------
        numpy.ndarray, shape (n_arm,)
        """
        law = self.law
        target = self.T_0_E_desired.copy()
        target[:3, 3] += path_offset(law.displacement_m, law.duration_s, self.calls * law.law_period_s)
        self.inner.T_0_E_desired = target
        self.calls += 1
        return self.inner.delta_theta(theta, T_0_E)


def reach_errors(result: SimResult, law: ReachLaw) -> np.ndarray:
    """[X, Y, Z, φ_e] of the tool against the path at each logged sample (the path's point at the
    law's last update, as the law saw it).

    Parameters
    ----------
    result : SimResult
    law : ReachLaw

    Returns
    -------
    numpy.ndarray, shape (N, 4)
        m and rad.
    """
    updated = np.floor(result.t / law.law_period_s + 1e-9) * law.law_period_s  # the last law call at or before t
    offset = path_offset(law.displacement_m, law.duration_s, updated)
    targets = np.repeat(result.T_0_E_desired[None], len(result.t), axis=0)
    targets[:, :3, 3] += offset
    out = np.empty((len(result.t), 4))
    for k in range(len(result.t)):
        out[k] = errors_from_poses(result.T_0_E[k:k + 1], targets[k])[0]
    return out

"""Eq. 3.6 with J† and joint clamping: the simpler joint-limit variant (no QP).

The J† step is computed; every joint it would carry past its bound (position limits shrunk by a
margin, the target's speed limit over the law period, as [`StepBounds`][inertial_dr.control.laws.limits.StepBounds]) is clamped onto that
bound and its column removed; the remaining error e − J_c Δθ_c is re-solved with J† of the
remaining columns, until no free joint leaves its bounds (at most n_arm rounds). This is the
clamping loop of Baerlocher & Boulic's task-priority IK; with a square arm Jacobian a weighted
least-norm inverse (Chan & Dubey 1995) would not change the step, so clamping is the variant
that acts on a 6-DOF arm. Away from the bounds it is J† (σ_min as for J†), its linearisation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from inertial_dr.control.laws.base import KinematicLaw
from inertial_dr.control.laws.limits import REPORT_LAW_PERIOD_S, StepBounds
from inertial_dr.control.laws.mount import MountJacobianLaw
from inertial_dr.core.checks import check_number
from inertial_dr.inverses.reference import pseudo_inverse
from inertial_dr.robots import Robot


def clamped_step(J: np.ndarray, e: np.ndarray, lower: np.ndarray, upper: np.ndarray, sigma_min: float) -> np.ndarray:
    """J†-step of ``e`` with joints clamped to [lower, upper] and the rest re-solved.

    Parameters
    ----------
    J : ndarray, shape (6, n)
    e : ndarray, shape (6,)
    lower, upper : ndarray, shape (n,)
        Bounds on the step, lower ≤ upper.
    sigma_min : float
        J†'s singular-value threshold.

    Returns
    -------
    ndarray, shape (n,), within [lower, upper]
    """
    n = J.shape[1]
    step = np.zeros(n)
    free = np.ones(n, dtype=bool)
    for _ in range(n):
        residual = e - J[:, ~free] @ step[~free]
        step[free] = pseudo_inverse(J[:, free], sigma_min) @ residual
        out = free & ((step < lower) | (step > upper))
        if not out.any():
            break
        step[out] = np.clip(step[out], lower[out], upper[out])
        free &= ~out
        if not free.any():
            break
    return np.clip(step, lower, upper)


@dataclass(frozen=True, eq=False)
class ClampedLaw(KinematicLaw):
    """Eq. 3.6 with J† and joints clamped at their limits.

    Parameters
    ----------
    Kc, sigma_min
        As [`KinematicLaw`][inertial_dr.control.laws.base.KinematicLaw].
    margin_rad, period_s, velocity_scale
        As [`QpLaw`][inertial_dr.control.laws.qp.QpLaw].
    """

    margin_rad: float = float(np.radians(2.0))
    period_s: float = REPORT_LAW_PERIOD_S
    velocity_scale: float = 1.0
    name: ClassVar[str] = "clamped"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "margin_rad", check_number(self.margin_rad, "margin_rad", minimum=0.0))
        object.__setattr__(self, "period_s", check_number(self.period_s, "period_s", positive=True))
        object.__setattr__(self, "velocity_scale", check_number(self.velocity_scale, "velocity_scale", positive=True))

    def bind(self, robot: Robot, q_nominal, T_0_E_desired) -> "BoundClamped":
        return BoundClamped(self, robot, q_nominal, T_0_E_desired)

    def describe(self) -> dict:
        return {**super().describe(), "margin_rad": self.margin_rad, "period_s": self.period_s,
                "velocity_scale": self.velocity_scale}


class BoundClamped(MountJacobianLaw):
    """[`ClampedLaw`][inertial_dr.control.laws.clamped.ClampedLaw] bound to a robot (made by its ``bind``). It keeps
    the previous target for the speed bounds, so one bound law serves one run.

    Parameters
    ----------
    law : ClampedLaw
    robot, q_nominal, T_0_E_desired
        As [`BoundLaw`][inertial_dr.control.laws.base.BoundLaw].
    """

    def __init__(self, law, robot, q_nominal, T_0_E_desired):
        super().__init__(law, robot, q_nominal, T_0_E_desired)
        self.bounds = StepBounds.of_robot(robot, law.margin_rad, law.period_s, law.velocity_scale)

    def jacobian_inverse(self, theta):
        """J† of ᵐJ_{m,E}(η0, θ) (σ_min threshold): the step with no joint clamped.

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates.

        Returns
        -------
        numpy.ndarray, shape (n_arm, 6)
        """
        return pseudo_inverse(self.mount_jacobian(theta), self.sigma_min)

    def delta_theta(self, theta, T_0_E):
        """The J† step with joints clamped to their bounds ([`clamped_step`][inertial_dr.control.laws.clamped.clamped_step]); the target
        θ + Δθ is committed to the bounds.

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
        lb, ub = self.bounds(theta)
        step = clamped_step(self.mount_jacobian(theta), self.mount_error(T_0_E), lb, ub, self.sigma_min)
        self.bounds.commit(theta + step)
        return step

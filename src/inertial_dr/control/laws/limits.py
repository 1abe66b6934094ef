"""Joint bounds for one law period, shared by the joint-limit-aware laws.

A law's step Δθ sets the servo's next target θ + Δθ (reached by the setpoint ramp over one law
period). The target must stay inside the position limits shrunk by a margin (the servo
overshoots its setpoint a little), and must move no faster than the joint's speed limit: at
most v·T from the previous target. (Bounding Δθ itself by v·T would be wrong: Δθ also holds
the servo's tracking lag, the gap between encoder and setpoint, and is larger than one period's
motion.) Where the previous target and the position range are more than v·T apart (a joint
pushed outside its range), the target moves toward the range at the speed limit, so the bounds
never cross (lower ≤ upper always).
"""

from __future__ import annotations

import numpy as np

from inertial_dr.core.checks import check_number
from inertial_dr.core.errors import ConfigurationError


class StepBounds:
    """Per-joint bounds on Δθ for an arm.

    Parameters
    ----------
    lower, upper : ndarray, shape (n_arm,)
        Joint position limits (rad or m; ±inf for none).
    velocity : ndarray, shape (n_arm,)
        Joint speed limits (rad/s or m/s; inf or 0 for none, as URDFs write "no limit").
    margin : float
        Distance kept from each position limit, >= 0.
    period_s : float
        The law period the speed limit is applied over, > 0.
    """

    def __init__(self, lower, upper, velocity, margin: float, period_s: float):
        margin = check_number(margin, "margin", minimum=0.0)
        period_s = check_number(period_s, "period_s", positive=True)
        self.lower = np.asarray(lower, dtype=float) + margin
        self.upper = np.asarray(upper, dtype=float) - margin
        if np.any(self.lower > self.upper):
            bad = np.flatnonzero(self.lower > self.upper)
            raise ConfigurationError(f"a limit margin of {margin:g} leaves no range for arm joint(s) "
                                     f"{[int(i) + 1 for i in bad]}")
        v = np.asarray(velocity, dtype=float)
        self.max_step = np.where(v > 0, v * period_s, np.inf)

        self.previous_target: np.ndarray | None = None

    def __call__(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) on Δθ at ``theta`` (n_arm,), each (n_arm,), lower ≤ upper. The first
        call takes ``theta`` as the previous target; call [`commit`][inertial_dr.control.laws.limits.StepBounds.commit] with each target chosen."""
        prev = theta if self.previous_target is None else self.previous_target
        s = self.max_step
        lo, hi = np.clip(self.lower, prev - s, prev + s), np.clip(self.upper, prev - s, prev + s)
        return lo - theta, hi - theta

    def commit(self, target: np.ndarray) -> None:
        """Remember the target θ + Δθ the law sent (the next call's speed bound starts from it).

        Parameters
        ----------
        target : array_like, shape (n_arm,)
        """
        self.previous_target = np.array(target, dtype=float)

    @classmethod
    def of_robot(cls, robot, margin: float, period_s: float, velocity_scale: float = 1.0) -> "StepBounds":
        """The arm's bounds from the robot model (vector-space arm joints only).

        Parameters
        ----------
        robot : Robot
        margin : float
            Distance kept from each position limit (rad, or m), ≥ 0.
        period_s : float
            The law period, s.
        velocity_scale : float
            Fraction (> 0) of the model's joint speed limits allowed.

        Returns
        -------
        StepBounds

        Raises
        ------
        ConfigurationError
            Joints on a manifold, a bad number, or a margin that leaves a joint no range.
        """
        if not robot.is_vector_space:
            raise ConfigurationError(f"joint-limit laws need plain angle/length joints; {robot.name} has "
                                     "joints on a manifold (continuous joints)")
        velocity_scale = check_number(velocity_scale, "velocity_scale", positive=True)
        return cls(robot.lower_limits[robot.arm_q], robot.upper_limits[robot.arm_q],
                   robot.model.velocityLimit[robot.arm_v] * velocity_scale, margin, period_s)

#: The report's law period (Section 4.2, 5.1 ms): the default span the joint-limit laws apply
#: the speed limits over (set ``period_s`` to the scenario's law period when it differs).
REPORT_LAW_PERIOD_S = 0.0051

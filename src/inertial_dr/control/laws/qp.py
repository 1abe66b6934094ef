"""Eq. 3.6 as a quadratic programme with joint position and velocity limits (the report's
future-research item 2: "augmenting the kinematic control law with joint limit constraints").

    min_Δθ  ½‖J Δθ − e‖² + ½ λ²‖Δθ‖²
    s.t.    θ_lo + m ≤ θ + Δθ ≤ θ_hi − m,   |θ + Δθ − θ_target,prev| ≤ v T      (per joint)

with J = ᵐJ_{m,tool}(η0, θ), e = ᵐ₀R K_c (⁰u_d − ⁰u_k), m the margin kept from each limit,
v the joint speed limits and T the law period, applied to the target's motion from the previous
target ([`StepBounds`][inertial_dr.control.laws.limits.StepBounds]). λ regularises
the Hessian JᵀJ + λ²I so that it stays positive definite at singularities. Solved by a
maintained QP solver through qpsolvers (default ProxQP, from proxsuite; install the ``laws``
extra). Away from the bounds the solution is the damped least-squares step (JᵀJ + λ²I)⁻¹Jᵀ e,
which is the law's linearisation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from inertial_dr.control.laws.base import KinematicLaw
from inertial_dr.control.laws.dls import damped_inverse
from inertial_dr.control.laws.limits import REPORT_LAW_PERIOD_S, StepBounds
from inertial_dr.control.laws.mount import MountJacobianLaw
from inertial_dr.core.checks import check_number
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import Robot

#: Absolute tolerance the QP solver is run to; the solution is then polished on its active set.
QP_TOLERANCE = 1e-9
#: A joint within this of a bound (rad) is taken as on it when polishing.
ACTIVE_TOLERANCE = 1e-7


def polish(H: np.ndarray, g: np.ndarray, x: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
    """The exact minimiser of ½xᵀHx + gᵀx on the solver's active set (joints on a bound held
    there, the others solved from H_ff x_f = −g_f − H_fa x_a), as OSQP's solution polishing does.

    Parameters
    ----------
    H : numpy.ndarray, shape (n, n)
        Hessian (positive definite).
    g : numpy.ndarray, shape (n,)
        Linear term.
    x : numpy.ndarray, shape (n,)
        The solver's solution.
    lb, ub : numpy.ndarray, shape (n,)
        Bounds on x.

    Returns
    -------
    numpy.ndarray, shape (n,)
        The polished solution, or ``x`` clipped to the bounds if the polished free joints leave
        them (the active set was wrong).
    """
    at_lb, at_ub = x <= lb + ACTIVE_TOLERANCE, x >= ub - ACTIVE_TOLERANCE
    active = at_lb | at_ub
    out = np.where(at_lb, lb, np.where(at_ub, ub, x))
    free = ~active
    if free.any():
        rhs = -g[free] - H[np.ix_(free, active)] @ out[active]
        out[free] = np.linalg.solve(H[np.ix_(free, free)], rhs)
    if np.any(out < lb) or np.any(out > ub):
        return np.clip(x, lb, ub)
    return out


def _qpsolvers():
    try:
        import qpsolvers
    except ImportError:
        raise ConfigurationError("the qp law needs qpsolvers and a QP solver: pip install 'inertial_dr[laws]'") from None
    return qpsolvers


@dataclass(frozen=True, eq=False)
class QpLaw(KinematicLaw):
    """Eq. 3.6 as a QP with joint position and speed limits.

    Parameters
    ----------
    Kc, sigma_min
        As [`KinematicLaw`][inertial_dr.control.laws.base.KinematicLaw] (σ_min is not used).
    damping : float
        λ > 0 of the regularisation.
    margin_rad : float
        Distance kept from each position limit, rad (m for a prismatic joint).
    period_s : float
        The law period the speed limits apply over, s.
    velocity_scale : float
        Fraction of the model's joint speed limits allowed.
    solver : str
        A qpsolvers solver name (default ``"proxqp"``).
    """

    damping: float = 0.01
    margin_rad: float = float(np.radians(2.0))
    period_s: float = REPORT_LAW_PERIOD_S
    velocity_scale: float = 1.0
    solver: str = "proxqp"
    name: ClassVar[str] = "qp"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "damping", check_number(self.damping, "damping", positive=True))
        object.__setattr__(self, "margin_rad", check_number(self.margin_rad, "margin_rad", minimum=0.0))
        object.__setattr__(self, "period_s", check_number(self.period_s, "period_s", positive=True))
        object.__setattr__(self, "velocity_scale", check_number(self.velocity_scale, "velocity_scale", positive=True))
        available = _qpsolvers().available_solvers
        if self.solver not in available:
            raise ConfigurationError(f"QP solver {self.solver!r} is not installed; available: {', '.join(available)}")

    def bind(self, robot: Robot, q_nominal, T_0_E_desired) -> "BoundQp":
        return BoundQp(self, robot, q_nominal, T_0_E_desired)

    def describe(self) -> dict:
        return {**super().describe(), "damping": self.damping, "margin_rad": self.margin_rad,
                "period_s": self.period_s, "velocity_scale": self.velocity_scale, "solver": self.solver}


class BoundQp(MountJacobianLaw):
    """[`QpLaw`][inertial_dr.control.laws.qp.QpLaw] bound to a robot (made by its ``bind``). It keeps
    the previous target for the speed bounds, so one bound law serves one run.

    Parameters
    ----------
    law : QpLaw
    robot, q_nominal, T_0_E_desired
        As [`BoundLaw`][inertial_dr.control.laws.base.BoundLaw].
    """

    def __init__(self, law, robot, q_nominal, T_0_E_desired):
        super().__init__(law, robot, q_nominal, T_0_E_desired)
        self.bounds = StepBounds.of_robot(robot, law.margin_rad, law.period_s, law.velocity_scale)
        self._solve_qp = _qpsolvers().solve_qp
        self._reg = law.damping**2 * np.eye(robot.n_arm)

    def jacobian_inverse(self, theta):
        """(JᵀJ + λ²I)⁻¹Jᵀ of ᵐJ_{m,E}(η0, θ): the QP's solution with no bound active.

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates.

        Returns
        -------
        numpy.ndarray, shape (n_arm, 6)
        """
        return damped_inverse(self.mount_jacobian(theta), self.law.damping)

    def delta_theta(self, theta, T_0_E):
        """The QP step within the joint bounds, polished on its active set ([`polish`][inertial_dr.control.laws.qp.polish]); the
        target θ + Δθ is committed to the bounds.

        Parameters
        ----------
        theta : numpy.ndarray, shape (n_arm,)
            Arm configuration coordinates from the encoders.
        T_0_E : numpy.ndarray, shape (4, 4)
            Measured tool pose in frame 0.

        Returns
        -------
        numpy.ndarray, shape (n_arm,)

        Raises
        ------
        ConfigurationError
            The QP solver returned no solution.
        """
        J, e = self.mount_jacobian(theta), self.mount_error(T_0_E)
        lb, ub = self.bounds(theta)
        H, g = J.T @ J + self._reg, -(J.T @ e)
        x = self._solve_qp(H, g, lb=lb, ub=ub, solver=self.law.solver, eps_abs=QP_TOLERANCE, eps_rel=0.0)
        if x is None:  # the bounds are always feasible (lb ≤ ub): the solver itself failed
            raise ConfigurationError(f"QP solver {self.law.solver!r} found no step at θ = {np.round(theta, 4)}")
        step = polish(H, g, x, lb, ub)
        self.bounds.commit(theta + step)
        return step

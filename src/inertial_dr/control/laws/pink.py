"""Eq. 3.6 through pink, the field's differential inverse-kinematics library (Caron et al.): a
``FrameTask`` on the tool frame, solved by ``pink.solve_ik`` as a QP (ProxQP via qpsolvers;
install the ``laws`` extra).

Each law period the measured error, scaled by K_c, becomes the task's target, placed from the
*nominal-base* model's tool pose at θ as the ik law places it
([`BoundIk.target_pose`][inertial_dr.control.laws.ik.BoundIk.target_pose]):

    u = K_c [p_d − p; log(R_d Rᵀ)],   T_t = (p(η0, θ) + u_p,  exp(u_R) R(η0, θ)),

and pink's QP step on the arm's own model (the arm joints only; every other joint locked where
the law assumes it, at η0) is the law's Δθ_d:

    Δθ_d = argmin ½‖J_t Δθ + e_t‖² + ½ λ²‖Δθ‖²,   e_t = log(T(η0, θ)⁻¹ T_t),  J_t = ∂e_t/∂θ.

To first order in e this is the damped least-squares step (JᵀJ + λ²I)⁻¹Jᵀ e of the dls law with
the same λ (pink's body-frame task is the world one rotated, which the damping does not see),
so that is the law's linearisation. The law sets no joint limits (the qp law's job): the QP has
no constraints and the step does not depend on pink's ``dt``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pinocchio as pin

from inertial_dr.control.laws.base import KinematicLaw
from inertial_dr.control.laws.dls import damped_inverse
from inertial_dr.control.laws.mount import MountJacobianLaw
from inertial_dr.core.checks import check_number
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.kinematics.attitude import pose_residual
from inertial_dr.robots import Robot
from inertial_dr.robots.robot import configuration_indices, velocity_indices

#: The QP solver pink's problems go to (qpsolvers' name for ProxQP).
PINK_SOLVER = "proxqp"
#: ProxQP's tolerance on the QP's residual, relative to its terms: an absolute one would leave the
#: small steps near equilibrium (1e-8 rad) with only a few digits.
QP_RELATIVE_TOLERANCE = 1e-10
#: ProxQP's options. The QP goes to it divided by λ² (task costs 1/λ, Tikhonov weight 1): the
#: same minimiser, with a Hessian ⪰ I. At λ² ≈ 1e-4 its test for an unbounded problem (a direction
#: with ‖H dx‖ ≤ 1e-4 ‖dx‖) took a well-posed step for one; its preconditioner would rescale the
#: Hessian back, so it is off.
_SOLVER_OPTIONS = {"eps_abs": 0.0, "eps_rel": QP_RELATIVE_TOLERANCE, "compute_preconditioner": False}
#: pink's time step: with no limits the step Δθ = v·dt is the same for any dt.
_DT = 1.0


def arm_model(robot: Robot, q_nominal: np.ndarray) -> pin.Model:
    """The arm's own model as the laws see it: the arm joints alone, each placed on its nearest arm
    ancestor (or the world) as every other joint holds it at ``q_nominal``, with the tool frame.
    (``pin.buildReducedModel`` does the same but needs a frame per joint, which the deck and the
    bus, built in code, do not have.)

    Parameters
    ----------
    robot : Robot
    q_nominal : numpy.ndarray, shape (nq,)

    Returns
    -------
    pinocchio.Model
        nq and nv those of the arm; no joint limits (this law poses none).
    """
    m, d = robot.model, robot.model.createData()
    pin.forwardKinematics(m, d, q_nominal)
    arm, ids = pin.Model(), {0: 0}  # joint ids: robot's -> arm model's

    def placed(j: int, placement: pin.SE3):
        """(the nearest kept ancestor of j, ``placement`` on joint j re-expressed on it)."""
        a = j
        while a not in ids:
            a = m.parents[a]
        return ids[a], d.oMi[a].actInv(d.oMi[j]) * placement

    for j in sorted(m.getJointId(name) for name in robot.arm_joints):  # parents first
        parent, placement = placed(m.parents[j], m.jointPlacements[j])
        ids[j] = arm.addJoint(parent, m.joints[j], placement, m.names[j])
    tool = m.frames[robot.frame_id(robot.roles.tool)]
    arm.addFrame(pin.Frame(tool.name, *placed(tool.parentJoint, tool.placement), pin.FrameType.OP_FRAME))
    # no limits are posed, so pink's check of the configuration against them has none to refuse
    arm.lowerPositionLimit = np.full(arm.nq, -np.inf)
    arm.upperPositionLimit = np.full(arm.nq, np.inf)
    return arm


def _pink():
    """pink, once it and its QP solver are known to be installed."""
    try:
        import pink
        import qpsolvers
    except ImportError:
        pink = None
    if pink is None or PINK_SOLVER not in qpsolvers.available_solvers:
        raise ConfigurationError("the pink law needs pink and ProxQP: pip install 'inertial_dr[laws]'")
    return pink


@dataclass(frozen=True, eq=False)
class PinkLaw(KinematicLaw):
    """Eq. 3.6 as pink's frame task on the tool, one ``solve_ik`` QP per law period.

    Parameters
    ----------
    Kc, sigma_min
        As [`KinematicLaw`][inertial_dr.control.laws.base.KinematicLaw] (σ_min is not used).
    damping : float
        λ > 0, as the dls law's (and its default): the Tikhonov weight relative to the task's
        (it keeps the QP's Hessian positive definite at a singularity).

    Raises
    ------
    ConfigurationError
        pink or ProxQP is not installed, or λ is not a positive number.
    """

    damping: float = 0.05  # the dls law's: the two then differ only in second order
    name: ClassVar[str] = "pink"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "damping", check_number(self.damping, "damping", positive=True))
        _pink()

    def bind(self, robot: Robot, q_nominal, T_0_E_desired) -> "BoundPink":
        return BoundPink(self, robot, q_nominal, T_0_E_desired)

    def describe(self) -> dict:
        return {**super().describe(), "damping": self.damping}


class BoundPink(MountJacobianLaw):
    """[`PinkLaw`][inertial_dr.control.laws.pink.PinkLaw] bound to a robot (made by its ``bind``).
    ``configuration`` is its ``pink.Configuration``, on the arm's own model
    ([`arm_model`][inertial_dr.control.laws.pink.arm_model]); ``task`` its ``pink.FrameTask`` on the tool.

    Parameters
    ----------
    law : PinkLaw
    robot, q_nominal, T_0_E_desired
        As [`BoundLaw`][inertial_dr.control.laws.base.BoundLaw].
    """

    # pink's configuration is the arm on the nominal base, which a free bus does not keep: no J* form.
    takes_generalized_jacobian = False

    def __init__(self, law, robot, q_nominal, T_0_E_desired):
        super().__init__(law, robot, q_nominal, T_0_E_desired)
        self._pink = pink = _pink()
        arm = arm_model(robot, self._q)
        self._pink_q = configuration_indices(arm, robot.arm_joints)
        self._pink_v = velocity_indices(arm, robot.arm_joints)
        self._q_arm = pin.neutral(arm)
        self.configuration = pink.Configuration(arm, arm.createData(), self._q_arm)
        weight = 1.0 / law.damping  # the task's cost per m and per rad (see _SOLVER_OPTIONS)
        self.task = pink.FrameTask(robot.model.frames[self._f_tool].name, position_cost=weight,
                                   orientation_cost=weight)
        self._tool_frame = arm.getFrameId(self.task.frame)

    def jacobian_inverse(self, theta):
        """(JᵀJ + λ²I)⁻¹Jᵀ of ᵐJ_{m,E}(η0, θ): pink's step to first order in the error.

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
        """pink's QP step for the frame task whose target is the measured error, scaled by K_c,
        applied to the model's tool pose at (η0, θ).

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
            pink found no step (its solver failed).
        """
        self._q_arm[self._pink_q] = theta
        config = self.configuration
        config.update(self._q_arm)
        T = config.data.oMf[self._tool_frame]
        u = self.law.Kc @ pose_residual(self.T_0_E_desired, T_0_E)
        self.task.set_target(pin.SE3(pin.exp3(u[3:]) @ T.rotation, T.translation + u[:3]))
        try:
            v = self._pink.solve_ik(config, [self.task], _DT, PINK_SOLVER, damping=1.0, limits=[], **_SOLVER_OPTIONS)
        except self._pink.PinkError as exc:
            reason = str(exc).split("\n")[0]
            raise ConfigurationError(f"pink found no step at θ = {np.round(theta, 4)}: {reason}") from None
        return v[self._pink_v] * _DT

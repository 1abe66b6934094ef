"""Control: the kinematic laws (Eq. 3.6 and others), the joint servo (Eq. 4.1) and the setpoint
interpolation between them."""

from inertial_dr.control.interpolation import ArmSpace, LinearInterpolator
from inertial_dr.control.joint_servo import JointServo, check_servo_stable, default_arm_gains
from inertial_dr.control.laws import (
    DEFAULT_SIGMA_MIN,
    LAWS,
    BoundLaw,
    JdaggerLaw,
    JddagLaw,
    KinematicLaw,
    check_gain_matrix,
    default_law,
    law_by_name,
    step_function,
)
from inertial_dr.control.servo import PIDGains, PIDServo, pid_step, servo_loop_poles

__all__ = ["DEFAULT_SIGMA_MIN", "LAWS", "ArmSpace", "BoundLaw", "JdaggerLaw", "JddagLaw", "JointServo", "KinematicLaw",
           "LinearInterpolator", "PIDGains", "PIDServo", "check_gain_matrix", "check_servo_stable",
           "default_arm_gains", "default_law", "law_by_name", "pid_step", "servo_loop_poles", "step_function"]

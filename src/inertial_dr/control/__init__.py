"""The two control loops of the report: the J‡ kinematic law (Eq. 3.6) and the joint servo (Eq. 4.1)."""

from inertial_dr.control.interpolation import LinearInterpolator
from inertial_dr.control.kinematic_law import JddagLaw, check_gain_matrix
from inertial_dr.control.servo import PIDGains, PIDServo, servo_loop_poles

__all__ = ["JddagLaw", "LinearInterpolator", "PIDGains", "PIDServo", "check_gain_matrix", "servo_loop_poles"]

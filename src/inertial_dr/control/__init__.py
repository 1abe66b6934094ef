"""The two control loops of the report: the J‡ kinematic law (Eq. 3.6) and the joint servo (Eq. 4.1)."""

from .interpolation import LinearInterpolator
from .kinematic_law import JddagLaw, check_gain_matrix
from .servo import PIDGains, PIDServo, servo_loop_poles

__all__ = ["JddagLaw", "LinearInterpolator", "PIDGains", "PIDServo", "check_gain_matrix", "servo_loop_poles"]

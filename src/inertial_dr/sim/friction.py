"""Joint friction: viscous plus Coulomb, with a different Coulomb level for each direction.

    τ_f(v) = −(B v + C⁺ s(v) [v > 0] − C⁻ s(v) [v < 0]),   s(v) = tanh(|v| / v_s)

(C⁺ ≥ 0 the Coulomb torque moving forward, C⁻ ≥ 0 backward, both joint-side, N·m). The sign
function of the Coulomb term is smoothed over ``v_s``: a plant integrated at a fixed 0.3 ms tick
chatters around v = 0 on a discontinuous sign, and for |v| ≫ v_s the two agree to
1 − tanh(|v|/v_s). Stiction is not modelled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inertial_dr.core.checks import check_number, check_vector
from inertial_dr.core.errors import ConfigurationError, ShapeError


@dataclass(frozen=True, eq=False)
class JointFriction:
    """Per-joint friction of ``n`` joints (joint-side values).

    Parameters
    ----------
    viscous : array_like, shape (n,)
        B, N·m·s/rad (≥ 0).
    coulomb_forward, coulomb_backward : array_like, shape (n,)
        C⁺ and C⁻, N·m (≥ 0): the Coulomb torque opposing forward and backward motion.
    smoothing_rad_s : float
        v_s, rad/s (> 0).

    Raises
    ------
    ConfigurationError
        Negative or non-finite values, or arrays of unequal length.
    """

    viscous: np.ndarray
    coulomb_forward: np.ndarray
    coulomb_backward: np.ndarray
    smoothing_rad_s: float = 0.01

    def __post_init__(self):
        n = np.size(self.viscous)
        for name in ("viscous", "coulomb_forward", "coulomb_backward"):
            try:
                value = check_vector(getattr(self, name), n, f"friction {name}")
            except ShapeError as exc:
                raise ConfigurationError(str(exc)) from None
            if np.any(value < 0):
                raise ConfigurationError(f"friction {name} must be >= 0, got {value}")
            object.__setattr__(self, name, value)
        check_number(self.smoothing_rad_s, "friction smoothing_rad_s", positive=True)

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.viscous.size

    def scaled(self, factor: float) -> "JointFriction":
        """Every coefficient times ``factor`` (≥ 0).

        Parameters
        ----------
        factor : float

        Returns
        -------
        JointFriction
        """
        factor = check_number(factor, "friction scale", minimum=0.0)
        return JointFriction(self.viscous * factor, self.coulomb_forward * factor, self.coulomb_backward * factor,
                             self.smoothing_rad_s)

    def torque(self, v: np.ndarray) -> np.ndarray:
        """τ_f(v), the friction torque acting on the joints (opposing the motion).

        Parameters
        ----------
        v : numpy.ndarray, shape (n,)
            Joint rates, rad/s.

        Returns
        -------
        numpy.ndarray, shape (n,)
            N·m.
        """
        return _torque(v, self.viscous, self.coulomb_forward, self.coulomb_backward, self.smoothing_rad_s)


class FrictionStack:
    """The frictions of a batch's members as (N, n) stacks: every member's τ_f in one call,
    element for element the arithmetic of [`JointFriction.torque`][inertial_dr.sim.friction.JointFriction.torque] (so bit for bit its values).

    Parameters
    ----------
    frictions : sequence of JointFriction
        One per member, all of ``n`` joints.
    """

    def __init__(self, frictions):
        frictions = list(frictions)
        self.viscous = np.stack([f.viscous for f in frictions])
        self.coulomb_forward = np.stack([f.coulomb_forward for f in frictions])
        self.coulomb_backward = np.stack([f.coulomb_backward for f in frictions])
        self.smoothing_rad_s = np.array([[f.smoothing_rad_s] for f in frictions])

    def torque(self, V: np.ndarray) -> np.ndarray:
        """τ_f of each member's row.

        Parameters
        ----------
        V : numpy.ndarray, shape (N, n)
            Joint rates, rad/s, one row per member.

        Returns
        -------
        numpy.ndarray, shape (N, n)
            N·m.
        """
        return _torque(V, self.viscous, self.coulomb_forward, self.coulomb_backward, self.smoothing_rad_s)


def _torque(v, viscous, forward, backward, smoothing):
    """−(B v + C± tanh(v / v_s)) elementwise (one member's row or a batch's stack)."""
    s = np.tanh(v / smoothing)
    coulomb = np.where(v > 0, forward, backward) * s
    return -(viscous * v + coulomb)

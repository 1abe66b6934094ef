"""Joint friction: viscous plus Coulomb, with a different Coulomb level for each direction.

    τ_f(v) = −(B v + C⁺ s(v) [v > 0] − C⁻ s(v) [v < 0]),   s(v) = tanh(|v| / v_s)

(C⁺ ≥ 0 the Coulomb torque moving forward, C⁻ ≥ 0 backward, both joint-side, N·m). The sign
function of the Coulomb term is smoothed over ``v_s``: a plant integrated at a fixed 0.3 ms tick
chatters around v = 0 on a discontinuous sign, and for |v| ≫ v_s the two agree to
1 − tanh(|v|/v_s).

Stiction (optional): a joint given breakaway torques S⁺ ≥ C⁺, S⁻ ≥ C⁻ sticks while it is slow
and the friction that would hold it still is within its breakaway torque; the plant applies that
rule ([`FrictionPlant`][inertial_dr.sim.friction_plant.FrictionPlant]). Without breakaway torques a joint has
viscous and Coulomb friction only.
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
    breakaway_forward, breakaway_backward : array_like, shape (n,), optional
        S⁺ ≥ C⁺ and S⁻ ≥ C⁻, N·m: the torque that starts a stuck joint forward and backward
        (stiction). None (both): no stiction.

    Raises
    ------
    ConfigurationError
        Negative or non-finite values, arrays of unequal length, one breakaway array without the
        other, or a breakaway torque below its Coulomb torque.
    """

    viscous: np.ndarray
    coulomb_forward: np.ndarray
    coulomb_backward: np.ndarray
    smoothing_rad_s: float = 0.01
    breakaway_forward: np.ndarray | None = None
    breakaway_backward: np.ndarray | None = None

    def __post_init__(self):
        n = np.size(self.viscous)
        if (self.breakaway_forward is None) != (self.breakaway_backward is None):
            raise ConfigurationError("friction needs both breakaway_forward and breakaway_backward, or neither")
        names = ("viscous", "coulomb_forward", "coulomb_backward")
        if self.breakaway_forward is not None:
            names += ("breakaway_forward", "breakaway_backward")
        for name in names:
            try:
                value = check_vector(getattr(self, name), n, f"friction {name}")
            except ShapeError as exc:
                raise ConfigurationError(str(exc)) from None
            if np.any(value < 0):
                raise ConfigurationError(f"friction {name} must be >= 0, got {value}")
            object.__setattr__(self, name, value)
        check_number(self.smoothing_rad_s, "friction smoothing_rad_s", positive=True)
        for side in ("forward", "backward") if self.has_stiction else ():
            below = getattr(self, f"breakaway_{side}") < getattr(self, f"coulomb_{side}")
            if below.any():
                raise ConfigurationError(f"friction breakaway_{side} must be >= coulomb_{side} "
                                         f"(joints {(np.flatnonzero(below) + 1).tolist()})")

    @property
    def has_stiction(self) -> bool:
        """Breakaway torques are given."""
        return self.breakaway_forward is not None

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
        breakaway = ((self.breakaway_forward * factor, self.breakaway_backward * factor) if self.has_stiction
                     else (None, None))
        return JointFriction(self.viscous * factor, self.coulomb_forward * factor, self.coulomb_backward * factor,
                             self.smoothing_rad_s, *breakaway)

    def with_breakaway(self, ratio: float) -> "JointFriction":
        """The same friction with stiction: breakaway torques ``ratio`` times the Coulomb torques.

        Parameters
        ----------
        ratio : float
            S± / C± (≥ 1).

        Returns
        -------
        JointFriction

        Raises
        ------
        ConfigurationError
            ``ratio`` below 1 or not a number.
        """
        ratio = check_number(ratio, "breakaway ratio", minimum=1.0)
        return JointFriction(self.viscous, self.coulomb_forward, self.coulomb_backward, self.smoothing_rad_s,
                             self.coulomb_forward * ratio, self.coulomb_backward * ratio)

    def holds(self, tau_hold: np.ndarray, joints=None) -> np.ndarray:
        """Which joints stiction holds still: the friction torque ``tau_hold`` that would keep each
        at rest is within its breakaway torque (S⁻ when it pushes forward, against a backward
        pull; S⁺ when it pushes backward). All False without stiction.

        Parameters
        ----------
        tau_hold : numpy.ndarray, shape (k,)
            N·m.
        joints : array_like of int, shape (k,), optional
            Which of the n joints ``tau_hold`` is for (default all, k = n).

        Returns
        -------
        numpy.ndarray of bool, shape (k,)
        """
        tau_hold = np.asarray(tau_hold, dtype=float)
        if not self.has_stiction:
            return np.zeros(tau_hold.shape, dtype=bool)
        joints = slice(None) if joints is None else np.asarray(joints, dtype=int)
        forward, backward = self.breakaway_forward[joints], self.breakaway_backward[joints]
        return np.where(tau_hold >= 0, tau_hold <= backward, -tau_hold <= forward)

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

"""Linear setpoint interpolation between law updates, evaluated at the servo rate (the
testbed's interpLib): each new target is approached in a straight line over one law period.

"Straight" is in the arm's configuration space: plain arithmetic for angles, and the geodesic
``start ⊕ s·(target ⊖ start)`` for joints on a manifold (an [`ArmSpace`][inertial_dr.control.interpolation.ArmSpace] does ⊕ and ⊖).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.robots import Robot


class ArmSpace:
    """⊕ and ⊖ on the arm's configuration coordinates (``robot.arm_q``), the base held at
    ``q_reference``'s values (the arm's part of the manifold does not depend on them).

    Parameters
    ----------
    robot : Robot
    q_reference : numpy.ndarray, shape (nq,)
        A full configuration supplying the base coordinates.
    """

    def __init__(self, robot: Robot, q_reference: np.ndarray):
        self._model = robot.model
        self._aq, self._av = robot.arm_q, robot.arm_v
        self._a = np.array(q_reference, dtype=float)
        self._b = self._a.copy()

    def difference(self, start: np.ndarray, target: np.ndarray) -> np.ndarray:
        """target ⊖ start, in velocity coordinates.

        Parameters
        ----------
        start, target : numpy.ndarray, shape (arm nq,)
            Arm configuration coordinates.

        Returns
        -------
        numpy.ndarray, shape (n_arm,)
        """
        self._a[self._aq], self._b[self._aq] = start, target
        return pin.difference(self._model, self._a, self._b)[self._av]

    def integrate(self, start: np.ndarray, step: np.ndarray) -> np.ndarray:
        """start ⊕ step.

        Parameters
        ----------
        start : numpy.ndarray, shape (arm nq,)
            Arm configuration coordinates.
        step : numpy.ndarray, shape (n_arm,)
            Arm velocity coordinates.

        Returns
        -------
        numpy.ndarray, shape (arm nq,)
        """
        self._a[self._aq] = start
        v = np.zeros(self._model.nv)
        v[self._av] = step
        return pin.integrate(self._model, self._a, v)[self._aq]


class LinearInterpolator:
    """Ramps from the current value to each new target over ``period_s``.

    Parameters
    ----------
    initial : ndarray
        The value before the first target (arm configuration coordinates).
    period_s : float
        Duration of each ramp, s.
    space : ArmSpace, optional
        The manifold to ramp on; None for plain vectors.
    """

    def __init__(self, initial: np.ndarray, period_s: float, space: ArmSpace | None = None):
        self._start = np.array(initial, dtype=float)
        self._target = self._start.copy()
        self._step = np.zeros(self._start.size if space is None else 0)
        self._t0 = 0.0
        self._period = float(period_s)
        self._space = space
        if space is not None:
            self._step = space.difference(self._start, self._target)

    def value(self, t: float) -> np.ndarray:
        """The setpoint at time ``t``: on the ramp, or the target once the ramp has ended.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        numpy.ndarray
            Arm configuration coordinates (a new array).
        """
        s = (t - self._t0) / self._period
        if s >= 1.0:
            return self._target.copy()
        return self.blend(self._start, self._step, max(s, 0.0), self._space)

    @staticmethod
    def blend(start, step, s: float, space: ArmSpace | None = None):
        """The ramp's value at phase ``s`` ∈ [0, 1]: start + s·step (⊕ on a manifold). The
        stability analysis applies the same ramp to linear deviations.

        Parameters
        ----------
        start : numpy.ndarray
            Ramp start (arm configuration coordinates).
        step : numpy.ndarray
            target ⊖ start (velocity coordinates).
        s : float
            Phase in [0, 1].
        space : ArmSpace, optional
            The manifold; None for plain vectors.

        Returns
        -------
        numpy.ndarray
        """
        return start + s * step if space is None else space.integrate(start, s * step)

    def set_target(self, t: float, target: np.ndarray) -> None:
        """Start a new ramp at time ``t`` from the current interpolated value to ``target``.

        Parameters
        ----------
        t : float
            Time, s.
        target : numpy.ndarray
            Arm configuration coordinates; kept by reference, so the caller must not change it.
        """
        self._start = self.value(t)
        self._target = np.asarray(target, dtype=float)  # the caller's array: it must not change it
        self._step = self._target - self._start if self._space is None else \
            self._space.difference(self._start, self._target)
        self._t0 = t

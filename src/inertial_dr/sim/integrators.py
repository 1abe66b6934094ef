"""The integrators every plant calls: semi-implicit Euler and classical RK4 on the configuration
manifold, over a batch of states with the torques held.

A plant supplies its dynamics as [`Dynamics`][inertial_dr.sim.integrators.Dynamics]: the accelerations of a stack of states at a
time, the manifold's ⊕, and a projection that puts prescribed coordinates (a ship's deck) on
their values at a time. The integrators here are the only place a step is written; the plants
differ only in their accelerations.

States are stacked row-wise, ``Q`` (N, nq) and ``V`` (N, nv), and are updated in place.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

INTEGRATORS = ("semi_implicit_euler", "rk4")


class Dynamics(Protocol):
    """What an integrator needs of a plant."""

    def acceleration(self, Q: np.ndarray, V: np.ndarray, TAU: np.ndarray, t: float) -> np.ndarray:
        """v̇ of each member at time ``t``, shape (N, nv) (may be a reused buffer).

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq)
        V : numpy.ndarray, shape (N, nv)
        TAU : numpy.ndarray, shape (N, nv)
            Joint torques/forces (N·m, N).
        t : float
            s.

        Returns
        -------
        numpy.ndarray, shape (N, nv)
            May be a buffer the next call reuses.
        """

    def integrate(self, Q: np.ndarray, dQ: np.ndarray) -> np.ndarray:
        """Q ⊕ dQ per member (a new array).

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq) or (nq,)
        dQ : numpy.ndarray, shape (N, nv) or (nv,)

        Returns
        -------
        numpy.ndarray
            A new array, shaped as ``Q``.
        """

    def constrain(self, Q: np.ndarray, V: np.ndarray, t: float) -> None:
        """Set the prescribed coordinates of ``Q`` and ``V`` to their values at ``t``, in place
        (called only where ``constrained`` is true).

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq)
        V : numpy.ndarray, shape (N, nv)
        t : float
            s.
        """

    constrained: bool


def semi_implicit_euler(dyn: Dynamics, Q: np.ndarray, V: np.ndarray, TAU: np.ndarray, t0: float, h: float,
                        count: int, vector_space: bool) -> None:
    """``count`` steps of ``v += h·a(q, v); q ← q ⊕ h·v`` from time ``t0`` (symplectic, one
    acceleration a step).

    Parameters
    ----------
    dyn : Dynamics
    Q : numpy.ndarray, shape (N, nq)
        Configurations, updated in place.
    V : numpy.ndarray, shape (N, nv)
        Velocities, updated in place.
    TAU : numpy.ndarray, shape (N, nv)
        Joint torques/forces (N·m, N), held.
    t0 : float
        Time of the first step, s.
    h : float
        Step, s.
    count : int
        Number of steps.
    vector_space : bool
        The configuration is a plain vector (⊕ is +, done in place).

    Notes
    -----
    ``acceleration`` may return shape (nv,) for a batch of one (it broadcasts).
    """
    accel = dyn.acceleration
    if vector_space and not dyn.constrained:  # the common case, kept lean: it runs every tick
        for i in range(count):
            V += h * accel(Q, V, TAU, t0 + i * h)
            Q += h * V
        return
    constrain = dyn.constrain if dyn.constrained else _unconstrained
    for i in range(count):
        t = t0 + i * h
        constrain(Q, V, t)
        V += h * accel(Q, V, TAU, t)
        if vector_space:
            Q += h * V
        else:
            Q[:] = dyn.integrate(Q, h * V)
    if count:
        constrain(Q, V, t0 + count * h)


def rk4(dyn: Dynamics, Q: np.ndarray, V: np.ndarray, TAU: np.ndarray, t0: float, h: float, count: int,
        vector_space: bool) -> None:
    """``count`` classical RK4 steps on the manifold (stages ⊕ from the step's start).

    Parameters
    ----------
    dyn : Dynamics
    Q : numpy.ndarray, shape (N, nq)
        Configurations, updated in place.
    V : numpy.ndarray, shape (N, nv)
        Velocities, updated in place.
    TAU : numpy.ndarray, shape (N, nv)
        Joint torques/forces (N·m, N), held.
    t0 : float
        Time of the first step, s.
    h : float
        Step, s.
    count : int
        Number of steps.
    vector_space : bool
        The configuration is a plain vector.
    """
    accel, integrate = dyn.acceleration, dyn.integrate
    constrain = dyn.constrain if dyn.constrained else _unconstrained
    for i in range(count):
        t = t0 + i * h
        constrain(Q, V, t)
        a1 = accel(Q, V, TAU, t).copy()
        v2 = V + 0.5 * h * a1
        q2 = integrate(Q, 0.5 * h * V)
        constrain(q2, v2, t + 0.5 * h)
        a2 = accel(q2, v2, TAU, t + 0.5 * h).copy()
        v3 = V + 0.5 * h * a2
        q3 = integrate(Q, 0.5 * h * v2)
        constrain(q3, v3, t + 0.5 * h)
        a3 = accel(q3, v3, TAU, t + 0.5 * h).copy()
        v4 = V + h * a3
        q4 = integrate(Q, h * v3)
        constrain(q4, v4, t + h)
        a4 = accel(q4, v4, TAU, t + h).copy()
        Q[:] = integrate(Q, h / 6.0 * (V + 2 * v2 + 2 * v3 + v4))
        V += h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
    if count:
        constrain(Q, V, t0 + count * h)


def _unconstrained(Q, V, t) -> None:
    """No prescribed coordinates."""


STEPPERS = {"semi_implicit_euler": semi_implicit_euler, "rk4": rk4}

"""The integrators every plant calls: semi-implicit Euler and classical RK4 on the configuration
manifold, over a batch of states with the torques held, and the schemes a scenario chooses.

A scheme is a stepper and a step layout ([`SCHEMES`][inertial_dr.sim.integrators.SCHEMES]):

* ``"semi_implicit_euler"`` and ``"rk4"`` step once per base tick (the report's 0.3 ms);
* ``"event_rk4"`` takes one RK4 step from each event of the schedule to the next: the torques
  only change at servo ticks, and the sensor reads the state at its own instants, so the steps
  end exactly where a task reads or changes the state, and no per-tick loop runs.

A plant supplies its dynamics as [`Dynamics`][inertial_dr.sim.integrators.Dynamics]: the accelerations of a stack of states at a
time, the manifold's ⊕, and a projection that puts prescribed coordinates (a ship's deck) on
their values at a time. The integrators here are the only place a step is written; the plants
differ only in their accelerations.

States are stacked row-wise, ``Q`` (N, nq) and ``V`` (N, nv), and are updated in place.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from inertial_dr.core.checks import check_choice
from inertial_dr.sim._kernels import rk4_stage, rk4_update

#: Each scheme's stepper and step layout: ``"tick"`` (``count`` steps of the base tick) or
#: ``"event"`` (one step per interval between the schedule's events).
SCHEMES = {"semi_implicit_euler": ("semi_implicit_euler", "tick"), "rk4": ("rk4", "tick"),
           "event_rk4": ("rk4", "event")}
#: The integration schemes a scenario may name.
INTEGRATORS = tuple(SCHEMES)
#: Every study's scheme unless told otherwise (its accuracy: docs/integration.md).
DEFAULT_INTEGRATOR = "event_rk4"
#: Each stepper's order of accuracy (for the step-doubling error estimate).
ORDERS = {"semi_implicit_euler": 1, "rk4": 4}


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

    def chart_rate(self, Q: np.ndarray, U: np.ndarray, V: np.ndarray) -> np.ndarray:
        """The rate of U that moves Q ⊕ U at velocity V: dexp⁻¹, ``J⁻¹ V`` with J the Jacobian
        of Q ⊕ U in U (V itself on a vector space).

        Parameters
        ----------
        Q : numpy.ndarray, shape (N, nq)
        U, V : numpy.ndarray, shape (N, nv)

        Returns
        -------
        numpy.ndarray, shape (N, nv)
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
    """``count`` classical RK4 steps on the manifold: Munthe-Kaas's form (RKMK4), the stages in
    the chart Q ⊕ U at the step's start, the rates of U mapped by dexp⁻¹
    ([`chart_rate`][inertial_dr.sim.integrators.Dynamics.chart_rate]). Without that map a
    Lie group's RK4 is of order 2 (measured on the free-floating bus: halving the step quartered
    the error); on a vector space the chart is the identity and this is classical RK4.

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
    if vector_space and not dyn.constrained:  # the common case, kept lean (Nyström's form of the same stages)
        hh, h6 = 0.5 * h, h / 6.0
        q, v, A = np.empty_like(Q), np.empty_like(V), np.empty((3,) + V.shape)
        Qf, Vf, qf, vf, (a1, a2, a3) = Q.reshape(-1), V.reshape(-1), q.reshape(-1), v.reshape(-1), A.reshape(3, -1)
        for i in range(count):
            t = t0 + i * h
            A[0] = accel(Q, V, TAU, t)
            rk4_stage(Qf, Vf, a1, a1, hh, 0.0, qf, vf)
            A[1] = accel(q, v, TAU, t + hh)
            rk4_stage(Qf, Vf, a1, a2, hh, hh, qf, vf)
            A[2] = accel(q, v, TAU, t + hh)
            rk4_stage(Qf, Vf, a2, a3, h, hh, qf, vf)
            rk4_update(Qf, Vf, a1, a2, a3, accel(q, v, TAU, t + h).reshape(-1), h, h6)
        return
    constrain = dyn.constrain if dyn.constrained else _unconstrained
    rate = (lambda Q, U, V: V) if vector_space else dyn.chart_rate
    for i in range(count):
        t = t0 + i * h
        constrain(Q, V, t)
        a1 = accel(Q, V, TAU, t).copy()
        u1 = V.copy()  # the chart's rate at U = 0 is V
        v2 = V + 0.5 * h * a1
        q2 = integrate(Q, 0.5 * h * u1)
        constrain(q2, v2, t + 0.5 * h)
        a2 = accel(q2, v2, TAU, t + 0.5 * h).copy()
        u2 = rate(Q, 0.5 * h * u1, v2)
        v3 = V + 0.5 * h * a2
        q3 = integrate(Q, 0.5 * h * u2)
        constrain(q3, v3, t + 0.5 * h)
        a3 = accel(q3, v3, TAU, t + 0.5 * h).copy()
        u3 = rate(Q, 0.5 * h * u2, v3)
        v4 = V + h * a3
        q4 = integrate(Q, h * u3)
        constrain(q4, v4, t + h)
        a4 = accel(q4, v4, TAU, t + h).copy()
        u4 = rate(Q, h * u3, v4)
        Q[:] = integrate(Q, h / 6.0 * (u1 + 2 * u2 + 2 * u3 + u4))
        V += h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
    if count:
        constrain(Q, V, t0 + count * h)


def _unconstrained(Q, V, t) -> None:
    """No prescribed coordinates."""


STEPPERS = {"semi_implicit_euler": semi_implicit_euler, "rk4": rk4}


def stepper_of(scheme: str) -> str:
    """The stepper a scheme (or a stepper's own name) integrates with.

    Parameters
    ----------
    scheme : str
        One of `INTEGRATORS`.

    Returns
    -------
    str
        A key of `STEPPERS`.

    Raises
    ------
    ConfigurationError
        An unknown scheme.
    """
    return SCHEMES[check_choice(scheme, INTEGRATORS, "integrator")][0]

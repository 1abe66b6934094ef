"""Stability of the full loop from its linearisation: maps over (axis, servo gain, δ, k_c),
the first offset at which asymptotic stability is lost, and why it is lost there."""

from __future__ import annotations

import math

import numpy as np

from inertial_dr.bases.cart import CART_ROTATION_AXES
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import Robot
from inertial_dr.stability.kinematic import axis_offset
from inertial_dr.stability.linear_loop import linearize_loop
from inertial_dr.stability.maps import MARGINAL_TOL, StabilityMap, first_crossing, rows
from inertial_dr.stability.single_rate import single_rate_radius


def _check_method(method: str) -> None:
    if method not in ("lifted", "single_rate"):
        raise ConfigurationError(f"method must be 'lifted' or 'single_rate', got {method!r}")


def _loop_radius(robot: Robot, scenario, delta, kc, servo_gain: float, method: str) -> np.ndarray:
    """Radius per J‡ period for each k_c at offset δ; NaN where no arm pose holds the
    end-effector at its desired pose (no equilibrium)."""
    try:
        loop = linearize_loop(robot, scenario, delta, servo_gain=servo_gain)
    except ConfigurationError:
        return np.full(np.size(kc), math.nan)
    return loop.radius(kc) if method == "lifted" else single_rate_radius(loop, kc)


def dynamic_map(robot: Robot, scenario, kc, delta_rad, axes=tuple(CART_ROTATION_AXES), servo_gains=(1.0,),
                *, method: str = "lifted") -> StabilityMap:
    """Spectral radius (per J‡ period) of the linearised full loop over (axis, servo gain, δ, k_c).

    Where no arm pose holds the end-effector at its desired pose (the platform offset puts it
    out of reach) the radius is NaN and the point is not stable.

    Parameters
    ----------
    robot : Robot
    scenario : Scenario
        The loop to linearise (schedule, gains, sensor delay).
    kc : float or array_like
        Scalar gains.
    delta_rad : float or array_like
        Platform offsets, rad.
    axes : sequence of str
        Platform axes ("pan", "tilt").
    servo_gains : sequence of float
        Servo gain scales.
    method : {"lifted", "single_rate"}
        "lifted": exact multi-rate; "single_rate": every block at the servo period.

    Returns
    -------
    StabilityMap

    Raises
    ------
    ConfigurationError
        An unknown method or axis.
    """
    _check_method(method)
    kc = np.atleast_1d(np.asarray(kc, dtype=float))
    delta_rad = np.atleast_1d(np.asarray(delta_rad, dtype=float))
    maps = []
    for axis in axes:
        for g in servo_gains:
            radius = np.array([_loop_radius(robot, scenario, axis_offset(axis, d), kc, g, method) for d in delta_rad])
            maps.append(rows(axis, kc, delta_rad, g, radius.reshape(delta_rad.size, kc.size)))
    return StabilityMap.concatenate(maps)


def boundary_cause(robot: Robot, scenario, delta, kc: float = 1.0) -> str:
    """Why the full loop is not asymptotically stable at ``delta``.

    Parameters
    ----------
    robot : Robot
    scenario : Scenario
    delta : array_like, shape (3,)
        Platform offset [track m, pan rad, tilt rad].
    kc : float
        Scalar gain.

    Returns
    -------
    str
        "unstable" (radius > 1), "marginal (sigma_min well)" (radius 1: J‡ drops a singular
        direction, the error there is left alone), "no equilibrium" (the desired pose is out of
        reach), or "stable".
    """
    try:
        r = float(linearize_loop(robot, scenario, delta).radius([kc])[0])
    except ConfigurationError:
        return "no equilibrium"
    if abs(r - 1.0) <= MARGINAL_TOL:
        return "marginal (sigma_min well)"
    return "unstable" if r > 1.0 else "stable"


def dynamic_boundary(robot: Robot, scenario, axis: str, kc: float = 1.0, *, sign: float = 1.0,
                     servo_gain: float = 1.0, step_deg: float = 2.5, max_deg: float = 85.0,
                     method: str = "lifted") -> float:
    """The smallest |δ| on the side ``sign`` at which the linearised full loop with K_c = k_c I
    stops being asymptotically stable: a grid search refined by bisection.

    Parameters
    ----------
    robot : Robot
    scenario : Scenario
    axis : {"pan", "tilt"}
    kc : float
        Scalar gain.
    sign : float
        +1 or −1: the side of δ searched.
    servo_gain : float
        Servo gain scale.
    step_deg, max_deg : float
        The search grid: 0 to ``max_deg`` in steps of ``step_deg``, degrees.
    method : {"lifted", "single_rate"}
        As in [`dynamic_map`][inertial_dr.stability.dynamic.dynamic_map].

    Returns
    -------
    float
        rad; NaN if the loop stays stable up to ``max_deg``.

    Raises
    ------
    ConfigurationError
        An unknown method or axis.
    """

    _check_method(method)

    def radius_of(d):
        return float(_loop_radius(robot, scenario, axis_offset(axis, sign * d), [kc], servo_gain, method)[0])

    return first_crossing(radius_of, np.radians(np.arange(0.0, max_deg + 1e-9, step_deg)), xtol=2e-4)

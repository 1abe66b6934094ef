"""Section 4a: the kinematic stability map, vectorised against a per-point python-control loop
[stability_vectorised_over_loop]."""

from __future__ import annotations

import numpy as np

from inertial_dr.bench.report import Report
from inertial_dr.core.timing import interleaved
from inertial_dr.robots import Robot


def bench_stability(rep: Report, robot: Robot) -> None:
    """``kinematic_map`` over a K_c × δ grid against python-control's poles point by point
    (every 8th grid point), timed in the same rounds; the radii agree on the shared points.

    Parameters
    ----------
    rep : Report
        Receives the rows.
    robot : Robot
        The cart + PUMA.
    """
    sec = "Sweeps: stability map"
    print(f"\n{sec}")
    from inertial_dr.stability import axis_offset, closed_loop_matrix, closed_loop_system, kinematic_map
    from inertial_dr.studies.cirsse130.cart_puma import NOMINAL_ETA0, NOMINAL_THETA_DEG

    theta = np.radians(NOMINAL_THETA_DEG)
    eta0 = np.array(NOMINAL_ETA0, dtype=float)
    kc = np.linspace(0.1, 2.5, 25 if rep.quick else 49)
    delta = np.radians(np.linspace(-60, 60, 25 if rep.quick else 49))
    axes = ("pan", "tilt")
    loop_kc, loop_delta = kc[::8], delta[::8]

    def vectorised():
        return kinematic_map(robot, theta, eta0, kc, delta, axes)

    def per_point():
        out = []
        for axis in axes:
            for d in loop_delta:
                for k in loop_kc:
                    sys_ = closed_loop_system(closed_loop_matrix(robot, theta, eta0, axis_offset(axis, d), Kc=k))
                    out.append(np.abs(sys_.poles()).max())
        return np.array(out)

    n_vec = len(axes) * kc.size * delta.size
    n_loop = len(axes) * loop_kc.size * loop_delta.size
    times = interleaved({"vec": vectorised, "loop": per_point}, 1, 3)
    vec_rate = n_vec / float(np.median(times["vec"]))
    loop_rate = n_loop / float(np.median(times["loop"]))
    # Same radii on the shared grid points.
    smap = vectorised()
    loop = per_point()
    vec_pts = []
    for axis in axes:
        _, _, radius = smap.select(axis)
        vec_pts.append(radius[::8, ::8].ravel())
    rep.add(sec, "agreement, max |radius vectorised − python-control loop|",
            float(np.abs(np.concatenate(vec_pts) - loop).max()))
    rep.add(sec, f"vectorised kinematic_map ({n_vec} points)", vec_rate, "points/s")
    rep.add(sec, f"per-point python-control loop ({n_loop} points)", loop_rate, "points/s")
    rep.add(sec, "vectorised / loop (points per second)", vec_rate / loop_rate, "×", key="stability_vectorised_over_loop")

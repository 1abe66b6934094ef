"""Table 2.2 on this machine: the time of one call of the inverse maps, and their ratios beside
the report's."""

from __future__ import annotations

import numpy as np

from inertial_dr.control.laws import DEFAULT_SIGMA_MIN
from inertial_dr.robots import Robot
from inertial_dr.studies.cirsse130 import cases as X

TABLE_2_2_QUANTITIES = {"inverse": "inverse_time", "pseudo_inverse": "pseudoinverse_time",
                        "approx_pseudo_inverse": "approx_pseudoinverse_time"}


def table_2_2_rows(robot: Robot, sigma_min: float = DEFAULT_SIGMA_MIN, number: int = 2000, rounds: int = 7) -> list[dict]:
    """Table 2.2 on this machine: one call of ᵏJ⁻¹_{3,E}, ᵏJ†_{3,E} and ᵏJ‡_{3,E} for k = 0 and 6, in
    ms (median over interleaved rounds; the Jacobians are computed beforehand). As in the
    benchmark, each map is its lean form without input validation: LAPACK's inverse, the
    thresholded SVD pseudoinverse, the fast J‡. The rows keep the reference table's keys
    (condition ``mc68030``) so they join it row by row; the values are ours.

    Parameters
    ----------
    robot : Robot
        The bundled cart + PUMA (its frames 3, 6, 9, E).
    sigma_min : float
        The pseudoinverses' threshold.
    number, rounds : int
        Calls per round and interleaved rounds.

    Returns
    -------
    list of dict
    """
    from inertial_dr.core.timing import interleaved
    from inertial_dr.inverses.reference import pseudo_inverse_unchecked as pseudo_inverse
    from inertial_dr.inverses.fast import approx_pseudo_inverse_3_E
    from inertial_dr.kinematics.jacobians import jacobian
    from inertial_dr.kinematics.poses import relative_pose

    inverse = np.linalg.inv

    q = np.r_[0.0, 0.0, 0.0, np.radians(X.NOMINAL_THETA_DEG)]
    J_3_9_in_6 = jacobian(robot, q, "3", "9", "6")
    T_6_E, T_6_9 = relative_pose(robot, q, "6", "E"), relative_pose(robot, q, "6", "9")
    p_9_E_in_6 = T_6_E[:3, 3] - T_6_9[:3, 3]
    rows = []
    for k in ("0", "6"):
        J = jacobian(robot, q, "3", "E", k)
        R_6_k = relative_pose(robot, q, "6", k)[:3, :3]
        funcs = {
            "inverse": lambda J=J: inverse(J),
            "pseudo_inverse": lambda J=J: pseudo_inverse(J, sigma_min),
            "approx_pseudo_inverse": lambda R=R_6_k: approx_pseudo_inverse_3_E(J_3_9_in_6, p_9_E_in_6, R, sigma_min),
        }
        for f in funcs.values():
            f()  # warm up (the compiled J‡ kernel loads on first use)
        times = interleaved(funcs, number, rounds)
        for name, quantity in TABLE_2_2_QUANTITIES.items():
            rows.append(X.metric_row("2.2", f"frame_{k}", "-", quantity, "mc68030", float(np.median(times[name])) * 1e3, "ms"))
    return rows


def ratios_markdown(ref: dict, ours: dict) -> list[str]:
    """The J†/J‡ and J‡/J⁻¹ time ratios per frame, ours beside the report's, and how ours were timed.

    Parameters
    ----------
    ref, ours : dict
        Row key (``table, case, axis, quantity, condition``) → row, the report's and ours.

    Returns
    -------
    list of str
    """
    def ratio(src, k, a, b):
        ka, kb = ("2.2", f"frame_{k}", "-", a, "mc68030"), ("2.2", f"frame_{k}", "-", b, "mc68030")
        return src[ka]["value"] / src[kb]["value"]

    out = []
    for k in ("0", "6"):
        out.append(
            f"Frame {k}: J†/J‡ ours {ratio(ours, k, 'pseudoinverse_time', 'approx_pseudoinverse_time'):.2f} "
            f"(report {ratio(ref, k, 'pseudoinverse_time', 'approx_pseudoinverse_time'):.2f}), "
            f"J‡/J⁻¹ ours {ratio(ours, k, 'approx_pseudoinverse_time', 'inverse_time'):.2f} "
            f"(report {ratio(ref, k, 'approx_pseudoinverse_time', 'inverse_time'):.2f}).")
    return out + ["", "For Table 2.2 the *condition* column keeps the report's `mc68030` so the rows join; *ours*"
                      " is one call on this machine in Python (median of interleaved rounds; LAPACK's inverse, the"
                      " thresholded SVD pseudoinverse, and J‡ on the compiled kernel when numba is installed). `inertial-dr bench` measures the same side by side,"
                      " single and batched.", ""]

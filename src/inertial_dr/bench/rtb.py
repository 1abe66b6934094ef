"""Section 3a, peer: Robotics Toolbox for Python, per call against ours and against the bare
Pinocchio call [rtb_over_ours_jacobian, rtb_over_ours_mass_matrix, rtb_over_ours_fdyn]."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin

from inertial_dr.bench.report import Report
from inertial_dr.core.timing import interleaved, median_ratio
from inertial_dr.robots import Robot


def rtb_robot():
    """The cart + PUMA as an rtb.DHRobot of MDH links from mdh.CART_PUMA_MDH, same inertials."""
    import roboticstoolbox as rtb
    from spatialmath import SE3

    from inertial_dr.studies.cirsse130.cart_puma import CART_PUMA_MDH, PLATFORM_INERTIALS, TOOL_OFFSET_M, load_akb

    akb = load_akb()
    inertials = list(PLATFORM_INERTIALS) + [link.inertial for link in akb]
    motors = [(0.0, 1.0)] * len(PLATFORM_INERTIALS) + [(link.motor_inertia, link.gear_ratio) for link in akb]
    links = []
    for row, li, (jm, gear) in zip(CART_PUMA_MDH, inertials, motors):
        kw = dict(a=row.a_prev, alpha=row.alpha_prev, m=li.mass, r=list(li.com), I=list(li.inertia_diag),
                  Jm=jm, G=gear, B=0.0, Tc=[0.0, 0.0])
        if row.prismatic:
            links.append(rtb.PrismaticMDH(theta=row.theta, offset=row.d, **kw))
        else:
            links.append(rtb.RevoluteMDH(d=row.d, offset=row.theta, **kw))
    return rtb.DHRobot(links, name="cart_puma560", tool=SE3.Tz(TOOL_OFFSET_M), gravity=[0.0, 0.0, -9.81])


def bench_rtb(rep: Report, robot: Robot) -> None:
    """Agreement, then Jacobian, mass matrix and forward dynamics timed: rtb, ours, bare Pinocchio.

    Parameters
    ----------
    rep : Report
        Receives the rows ("not installed" without roboticstoolbox-python).
    robot : Robot
        The cart + PUMA.
    """
    sec = "Peers: Robotics Toolbox for Python (per call, rtb / ours)"
    print(f"\n{sec}")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            bot = rtb_robot()
    except ImportError:
        for key in ("jacobian", "mass_matrix", "fdyn"):
            rep.add(sec, f"rtb {key}", None, key=f"rtb_over_ours_{key}",
                    note="not installed: pip install 'inertial_dr[bench]'")
        return
    from inertial_dr import kinematics as K

    rng = np.random.default_rng(5)
    q = robot.random_configuration(rng)
    v = rng.normal(size=robot.nv)
    tau = rng.normal(size=robot.nv) * 10.0
    M = K.mass_matrix(robot, q)
    M_diff = np.abs(bot.inertia(q) - M)
    nv = robot.nv
    checks = {
        "Jacobian ⁰J_{0,E}": np.abs(bot.jacob0(q) - K.jacobian(robot, q, "0", "E", "0")).max(),
        "mass matrix": M_diff.max(),
        "forward dynamics": np.abs(bot.accel(q, v, tau) - K.forward_dynamics(robot, q, v, tau)).max(),
        "mass matrix via rtb's rne_python": np.abs(
            np.column_stack([bot.rne_python(q, np.zeros(nv), e, gravity=[0, 0, 0]) for e in np.eye(nv)]) - M).max(),
    }
    for name, err in checks.items():
        rep.add(sec, f"agreement, max |rtb − ours|: {name}", float(err))
    if checks["mass matrix"] > 1e-9:
        bad = np.argwhere(M_diff > 1e-9)
        rep.details["rtb_mass_matrix_mismatch_entries"] = bad.tolist()
        print("  note: rtb's compiled RNE (used by inertia() and accel()) disagrees here, its rne_python does "
              f"not: mismatching entries {bad.tolist()[:6]} (joint 1 is the prismatic MDH track)")
    m, d = robot.model, robot.model.createData()
    fE = robot.frame_id("E")
    funcs = {
        "rtb jacob0": lambda: bot.jacob0(q),
        "ours jacobian(q, '0', 'E', '0')": lambda: K.jacobian(robot, q, "0", "E", "0"),
        "bare Pinocchio frame Jacobian": lambda: (pin.computeJointJacobians(m, d, q), pin.updateFramePlacements(m, d),
                                                  pin.getFrameJacobian(m, d, fE, pin.LOCAL_WORLD_ALIGNED)),
        "rtb inertia": lambda: bot.inertia(q),
        "ours mass_matrix": lambda: K.mass_matrix(robot, q),
        "bare Pinocchio crba": lambda: pin.crba(m, d, q),
        "rtb accel": lambda: bot.accel(q, v, tau),
        "ours forward_dynamics": lambda: K.forward_dynamics(robot, q, v, tau),
        "bare Pinocchio aba": lambda: pin.aba(m, d, q, v, tau),
    }
    times = interleaved(funcs, 100 if rep.quick else 300, 5)
    for name, t in times.items():
        rep.add(sec, name, float(np.median(t)) * 1e6, "µs/call")
    for key, (a, b, c) in {
        "jacobian": ("rtb jacob0", "ours jacobian(q, '0', 'E', '0')", "bare Pinocchio frame Jacobian"),
        "mass_matrix": ("rtb inertia", "ours mass_matrix", "bare Pinocchio crba"),
        "fdyn": ("rtb accel", "ours forward_dynamics", "bare Pinocchio aba"),
    }.items():
        rep.add(sec, f"{a} / {b}", median_ratio(times, a, b), "×", key=f"rtb_over_ours_{key}")
        rep.add(sec, f"{a} / {c}", median_ratio(times, a, c), "×")

"""Section 2, the closed loop: one simulated second against the bare Pinocchio calls that second
makes [tick_over_floor, realtime_factor]."""

from __future__ import annotations

import cProfile
import pstats
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from inertial_dr.bench.report import TARGETS, Report
from inertial_dr.bench.scenario import bench_scenario
from inertial_dr.core.timing import interleaved
from inertial_dr.robots import Robot
from inertial_dr.sim.loop import initial_configuration


@dataclass(frozen=True)
class LoopCounts:
    """How often one run calls each model routine (as simulate() schedules them)."""

    ticks: int
    aba: int
    sensor: int
    jddag: int
    servo: int


def loop_counts(scenario) -> LoopCounts:
    """The calls a run of ``scenario`` makes: ABA per tick (4 with RK4), one FK per sensor
    sample, one Jacobian per J‡ update (none without rejection), one M + g per servo update.

    Parameters
    ----------
    scenario : inertial_dr.sim.loop.Scenario

    Returns
    -------
    LoopCounts
    """
    r = scenario.schedule
    n = scenario.n_ticks
    per_tick = 4 if scenario.integrator == "rk4" else 1
    ev = lambda every: len(range(0, n, every))  # noqa: E731
    return LoopCounts(n, per_tick * n, ev(r.sensor_ticks), ev(r.law_ticks) if scenario.law is not None else 0,
                      ev(r.servo_ticks))


def floor_run(robot: Robot, scenario, counts: LoopCounts) -> float:
    """Wall seconds of the bare Pinocchio calls a run makes, in the same counts: sensor FK,
    the law's Jacobian, the servo's M and g, and ABA + integration per tick.

    Parameters
    ----------
    robot : Robot
    scenario : inertial_dr.sim.loop.Scenario
        Its start pose, rates, integrator and gravity.
    counts : LoopCounts
        From [`loop_counts`][inertial_dr.bench.closed_loop.loop_counts].

    Returns
    -------
    float
        Wall seconds.
    """
    from inertial_dr.sim.plant import without_gravity

    m = robot.model
    d, dc = m.createData(), m.createData()
    q = initial_configuration(robot, scenario)
    v = np.zeros(m.nv)
    tau = pin.computeGeneralizedGravity(m, dc, q).copy()
    fE, f9 = robot.frame_id("E"), robot.frame_id("9")
    lwa = pin.LOCAL_WORLD_ALIGNED
    mp = robot.model if scenario.gravity else without_gravity(robot.model)
    dp, h, aba = mp.createData(), scenario.schedule.base_dt_s, pin.aba
    t0 = time.perf_counter()
    for _ in range(counts.sensor):
        pin.forwardKinematics(m, d, q)
        pin.updateFramePlacement(m, d, fE)
    for _ in range(counts.jddag):
        pin.computeJointJacobians(m, dc, q)
        pin.updateFramePlacements(m, dc)
        pin.getFrameJacobian(m, dc, f9, lwa)
    for _ in range(counts.servo):
        pin.crba(m, dc, q)
        pin.computeGeneralizedGravity(m, dc, q)
    for _ in range(counts.aba):  # the bare dynamics: ABA and a vector-space update per call
        v += h * aba(mp, dp, q, v, tau)
        q += h * v
    return time.perf_counter() - t0


def bench_closed_loop(rep: Report, robot: Robot) -> None:
    """simulate() against [`floor_run`][inertial_dr.bench.closed_loop.floor_run] in alternating rounds; where the time goes if the
    ratio misses its target.

    Parameters
    ----------
    rep : Report
        Receives the rows.
    robot : Robot
        The cart + PUMA.
    """
    from inertial_dr.sim.loop import simulate

    sec = "Closed loop: one simulated second vs its bare Pinocchio calls"
    print(f"\n{sec}")
    sc = bench_scenario(2.0 if rep.quick else 10.0)
    counts = loop_counts(sc)
    simulate(sc.with_(duration_s=0.2), robot)  # warm-up
    rounds = 3 if rep.quick else 5
    t_sim, t_floor = np.empty(rounds), np.empty(rounds)
    for r in range(rounds):
        t0 = time.perf_counter()
        simulate(sc, robot)
        t_sim[r] = time.perf_counter() - t0
        t_floor[r] = floor_run(robot, sc, counts)
    ratio = float(np.median(t_sim / t_floor))
    rep.details["closed_loop_counts_per_run"] = asdict(counts) | {"duration_s": sc.duration_s}
    rep.add(sec, f"simulated s per wall s ({sc.duration_s:g} s run, {sc.integrator})",
            float(np.median(sc.duration_s / t_sim)), "×", key="realtime_factor")
    rep.add(sec, "floor: simulated s per wall s of the bare calls", float(np.median(sc.duration_s / t_floor)), "×")
    rep.add(sec, "tick / floor", ratio, "×", key="tick_over_floor",
            note=f"per simulated second: {counts.aba / sc.duration_s:.0f} ABA, {counts.sensor / sc.duration_s:.0f} FK, "
                 f"{counts.jddag / sc.duration_s:.0f} Jacobians, {counts.servo / sc.duration_s:.0f} M + g")
    if ratio > TARGETS["tick_over_floor"][1]:
        _where_the_time_goes(rep, sec, robot, sc, counts, float(np.median(t_sim)))


def _where_the_time_goes(rep: Report, sec: str, robot: Robot, sc, counts: LoopCounts, t_sim: float) -> None:
    """The J‡ law's share measured directly, then cProfile's top entries of a short run."""
    from inertial_dr.sim.loop import simulate

    q = initial_configuration(robot, sc)
    pin.framesForwardKinematics(robot.model, robot.data, q)
    T = robot.data.oMf[robot.frame_id(robot.roles.tool)].homogeneous.copy()
    law = sc.law.bind(robot, q, T)
    theta = q[robot.arm_q].copy()
    times = interleaved({"law": lambda: law.delta_theta(theta, T)}, 500, 5)
    t_law = float(np.median(times["law"]))
    rep.add(sec, "J‡ law (BoundJddag.delta_theta) per call", t_law * 1e6, "µs/call")
    rep.add(sec, "J‡ law share of the run", t_law * counts.jddag / t_sim * 100, "%")
    prof = cProfile.Profile()
    short = sc.with_(duration_s=2.0)
    prof.enable()
    simulate(short, robot)
    prof.disable()
    stats = pstats.Stats(prof)
    total = stats.total_tt
    entries = sorted(stats.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:10]
    lines = []
    for (fname, line, func), (_, nc, tt, ct, _) in entries:
        lines.append(f"{tt / total * 100:5.1f}% self {ct / total * 100:5.1f}% cum  {nc:7d} calls  "
                     f"{Path(fname).name}:{line}({func})")
    rep.details["closed_loop_profile_top"] = lines
    print("  cProfile of a 2 s run (self time; the profiler inflates small calls):")
    for ln in lines:
        print("    " + ln)

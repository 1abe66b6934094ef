"""Section 2d, the integration scheme: simulated seconds per wall second of the default scheme
(``event_rk4``) against Euler at the base tick, on the cart, in a batch, on the ship and in one
sea-state cell, and our closed loop against the same loop on MuJoCo's plant at equal accuracy
[sim_speed_single, sim_speed_batch, sim_speed_ship_single, new_over_euler_single,
ours_over_mujoco_equal_accuracy, seastate_cell_speedup].

Every pair is timed in interleaved rounds ([`interleaved`][inertial_dr.core.timing.interleaved]).
"Equal accuracy" is the largest step of each plant that keeps the max joint error within
``EQUAL_ACCURACY_RAD`` of its own converged reference (the plant's RK4 at 1/16 of the tick, the same
events): the two models differ by about 3e-6 rad (MuJoCo's armature and contact-free joints are
written from Pinocchio's model, not bit for bit), which is not an integration error.
"""

from __future__ import annotations

import numpy as np

from inertial_dr.bench.report import Report
from inertial_dr.bench.scenario import bench_scenario
from inertial_dr.core.timing import interleaved, median_ratio

#: The joint error both plants must reach for ``ours_over_mujoco_equal_accuracy``, rad.
EQUAL_ACCURACY_RAD = 1e-6
#: MuJoCo's candidates: (its integrator, the base tick's refinement); the event layout steps
#: MuJoCo's RK4 from event to event.
MUJOCO_CANDIDATES = (("semi_implicit_euler", 1), ("semi_implicit_euler", 2), ("semi_implicit_euler", 4),
                     ("semi_implicit_euler", 8), ("rk4", 1), ("event_rk4", 1))


def _speed(duration_s: float, times: np.ndarray, members: int = 1) -> float:
    return float(np.median(members * duration_s / times))


def bench_integration(rep: Report, robot) -> None:
    """The scheme's speed on every base, and against MuJoCo at equal accuracy.

    Parameters
    ----------
    rep : Report
        Receives the rows.
    robot : Robot
        The cart + PUMA.
    """
    from inertial_dr.sim.batch import simulate_batch
    from inertial_dr.sim.loop import simulate

    sec = "Integration: the default scheme (event_rk4) against Euler at the 0.3 ms tick"
    print(f"\n{sec}")
    quick = rep.quick
    sc = bench_scenario(10.0 if quick else 60.0)
    simulate(sc.with_(duration_s=0.3), robot)  # warm-up: kernels loaded
    rounds = 2 if quick else 3
    t = interleaved({"new": lambda: simulate(sc, robot),
                     "euler": lambda: simulate(sc.with_(integrator="semi_implicit_euler"), robot)}, 1, rounds)
    rep.add(sec, f"cart + PUMA, J‡, {sc.duration_s:g} s sine: simulated s per wall s", _speed(sc.duration_s, t["new"]),
            "×", key="sim_speed_single", note="target >= 100")
    rep.add(sec, "the same, Euler at the tick", _speed(sc.duration_s, t["euler"]), "×")
    rep.add(sec, "Euler / event_rk4 (wall time, same run)", median_ratio(t, "euler", "new"), "×",
            key="new_over_euler_single", note="target >= 3")

    n = 32 if quick else 256
    short = sc.with_(duration_s=2.0 if quick else 10.0)
    members = [short.with_(name=f"m{k}", disturbance=type(short.disturbance)(
        short.disturbance.joint, short.disturbance.amplitude * (0.5 + k / n), short.disturbance.period_s))
        for k in range(n)]
    tb = interleaved({"batch": lambda: simulate_batch(members, robot)}, 1, 1)
    rep.add(sec, f"the same in a batch of {n} ({short.duration_s:g} s each): simulated s per wall s, 1 core",
            _speed(short.duration_s, tb["batch"], n), "×", key="sim_speed_batch", note="target >= 300")

    _ship(rep, sec, quick)
    _mujoco(rep, sec, robot, quick)


def _ship(rep: Report, sec: str, quick: bool) -> None:
    """The UR5 on the ship at Hs 2 m, and one UR5 sea-state cell, each against Euler."""
    from inertial_dr.sim.loop import simulate
    from inertial_dr.studies.seastate.cells import SeaStateSetup, cell_scenario, ship_robot

    robot = ship_robot("ur5")
    run = cell_scenario(robot, "auto", 2.0, 8.0, 180.0, SeaStateSetup(record_s=5.0 if quick else 55.0, ramp_s=5.0))
    simulate(run.with_(duration_s=0.5))
    t = interleaved({"new": lambda: simulate(run)}, 1, 1)
    rep.add(sec, f"UR5 on the ship, Hs 2 m, {run.duration_s:g} s: simulated s per wall s",
            _speed(run.duration_s, t["new"]), "×", key="sim_speed_ship_single", note="target >= 40")
    cell = cell_scenario(robot, "auto", 2.0, 8.0, 180.0, SeaStateSetup(record_s=40.0 if quick else 580.0, ramp_s=20.0))
    t = interleaved({"new": lambda: simulate(cell),
                     "euler": lambda: simulate(cell.with_(integrator="semi_implicit_euler"))}, 1, 1)
    rep.add(sec, f"one UR5 sea-state cell ({cell.duration_s:g} s): Euler / event_rk4 (wall time)",
            median_ratio(t, "euler", "new"), "×", key="seastate_cell_speedup", note="target >= 3")


def _mujoco(rep: Report, sec: str, robot, quick: bool) -> None:
    """Each plant at the largest step that reaches ``EQUAL_ACCURACY_RAD``; the ratio of their speeds."""
    from inertial_dr.sim.loop import simulate
    from inertial_dr.sim.mujoco_plant import mujoco_plant_for

    try:
        import mujoco  # noqa: F401
    except ImportError:
        rep.add(sec, "ours / MuJoCo at equal accuracy", None, "×", key="ours_over_mujoco_equal_accuracy",
                note="MuJoCo not installed (the bench extra)")
        return
    sc = bench_scenario(2.0 if quick else 5.0)
    ref = simulate(sc.with_(integrator="rk4", schedule=sc.schedule.refined(16)), robot)

    def mujoco_run(integrator, k):
        s = sc.with_(integrator=integrator, schedule=sc.schedule.refined(k))
        return lambda: simulate(s, robot, plant=mujoco_plant_for(robot, s.base, integrator, s.gravity))

    mujoco_ref = mujoco_run("rk4", 16)()
    print(f"    MuJoCo's converged run against ours: {np.abs(mujoco_ref.q - ref.q).max():.2g} rad (the models)")
    accurate = {}
    for integrator, k in MUJOCO_CANDIDATES:
        err = float(np.abs(mujoco_run(integrator, k)().q - mujoco_ref.q).max())
        print(f"    MuJoCo {integrator} at tick/{k}: max joint error {err:.2g} rad")
        if err <= EQUAL_ACCURACY_RAD:
            accurate[f"mujoco {integrator} tick/{k}"] = mujoco_run(integrator, k)
    ours_err = float(np.abs(simulate(sc, robot).q - ref.q).max())
    if not accurate or ours_err > EQUAL_ACCURACY_RAD:
        rep.add(sec, "ours / MuJoCo at equal accuracy", None, "×", key="ours_over_mujoco_equal_accuracy",
                note=f"no MuJoCo step reached {EQUAL_ACCURACY_RAD:g} rad" if not accurate else "ours missed it")
        return
    times = interleaved({"ours": lambda: simulate(sc, robot), **accurate}, 1, 2 if quick else 3)
    best = min(accurate, key=lambda name: np.median(times[name]))
    rep.add(sec, f"ours (event_rk4, {ours_err:.1g} rad) / {best} at ≤ {EQUAL_ACCURACY_RAD:g} rad: "
            "simulated s per wall s", median_ratio(times, best, "ours"), "×", key="ours_over_mujoco_equal_accuracy",
            note="target >= 2")

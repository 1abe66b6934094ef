"""Section 3b, peer: MuJoCo as the plant of the same closed loop [mujoco_over_ours_closed_loop].

Only the plant differs: ``simulate(scenario, robot, plant=MujocoPlant(robot))`` beside
``simulate(scenario, robot)``, so the schedule, sensor, J‡ law and servos are the toolkit's own
in both runs, and the ratio measures MuJoCo's ``mj_step`` against Pinocchio's ABA and integration
inside the same loop. MuJoCo is given the robot's Pinocchio model written as MJCF
([`mjcf_from_model`][inertial_dr.sim.mjcf.mjcf_from_model]), its one non-physical body made physical; the oracle,
``pinocchio_twin``, is the robot with that same model.
"""

from __future__ import annotations

import importlib.util
import time

import numpy as np

from inertial_dr.bench.report import Report
from inertial_dr.bench.scenario import bench_scenario
from inertial_dr.core.timing import interleaved, median_ratio
from inertial_dr.robots import Robot
from inertial_dr.sim.loop import initial_configuration


def bench_mujoco(rep: Report, robot: Robot) -> None:
    """The MuJoCo model against Pinocchio's twin, the plants alone, then the closed loop on each.

    Parameters
    ----------
    rep : Report
        Receives the rows ("not installed" without MuJoCo).
    robot : Robot
        The cart + PUMA.
    """
    sec = "Peers: MuJoCo, the same closed loop (simulated s per wall s)"
    print(f"\n{sec}")
    if importlib.util.find_spec("mujoco") is None:
        rep.add(sec, "MuJoCo / ours", None, key="mujoco_over_ours_closed_loop",
                note="not installed: pip install 'inertial_dr[bench]'")
        return
    from inertial_dr.kinematics.dynamics import mass_matrix
    from inertial_dr.sim.loop import simulate
    from inertial_dr.sim.mjcf import pinocchio_twin
    from inertial_dr.sim.mujoco_plant import MujocoPlant
    from inertial_dr.sim.plant import RigidBodyPlant

    sc = bench_scenario(2.0 if rep.quick else 10.0)
    plant = MujocoPlant(robot, sc.integrator, sc.gravity)
    rep.details["mujoco_inertial_adjustments"] = plant.adjustments
    # Same model? M from MuJoCo against Pinocchio's on the same (adjusted) model.
    twin = pinocchio_twin(robot)
    q = twin.random_configuration(np.random.default_rng(6))
    M_mj = plant.mass_matrix(q)
    M_twin = mass_matrix(twin, q)
    rep.add(sec, "agreement, max |M_mujoco − M_pinocchio| (same adjusted model)", float(np.abs(M_mj - M_twin).max()))
    rep.add(sec, "link-1 adjustment: max |ΔM| it causes in our model", float(np.abs(M_twin - mass_matrix(robot, q)).max()))

    # The plants alone, one servo period (15 ticks) a call, from the start pose at rest.
    q0 = initial_configuration(robot, sc)
    ours = RigidBodyPlant(robot, sc.integrator, sc.gravity)
    h, ticks = sc.schedule.base_dt_s, sc.schedule.servo_ticks
    tau0 = np.zeros(robot.nv)
    times = interleaved({"mujoco": lambda: plant.step(q0.copy(), np.zeros(robot.nv), tau0, h, ticks),
                         "ours": lambda: ours.step(q0.copy(), np.zeros(robot.nv), tau0, h, ticks)}, 200, 5)
    rep.add(sec, "plant alone, per tick: MuJoCo mj_step", float(np.median(times["mujoco"])) / ticks * 1e6, "µs/tick")
    rep.add(sec, "plant alone, per tick: ours (ABA + integration)", float(np.median(times["ours"])) / ticks * 1e6,
            "µs/tick")
    rep.add(sec, "plant alone: MuJoCo / ours (ticks per wall s)", median_ratio(times, "ours", "mujoco"), "×")

    # The closed loop, only the plant swapped; alternating rounds after a warm-up of each.
    simulate(sc.with_(duration_s=0.2), robot, plant=plant)
    simulate(sc.with_(duration_s=0.2), robot)
    rounds = 3
    t_mj, t_ours = np.empty(rounds), np.empty(rounds)
    for r in range(rounds):
        t0 = time.perf_counter()
        res_mj = simulate(sc, robot, plant=plant)
        t_mj[r] = time.perf_counter() - t0
        t0 = time.perf_counter()
        res = simulate(sc, robot)
        t_ours[r] = time.perf_counter() - t0
    # Untimed: the same loop on our plant of exactly MuJoCo's model (the adjusted one).
    res_twin = simulate(sc, robot, plant=RigidBodyPlant(twin, sc.integrator, sc.gravity))
    err_mj, err_ours = np.abs(res_mj.error).max(axis=0), np.abs(res.error).max(axis=0)
    rep.add(sec, "our loop on MuJoCo's plant: simulated s per wall s", float(np.median(sc.duration_s / t_mj)), "×")
    rep.add(sec, "our loop on our plant: simulated s per wall s", float(np.median(sc.duration_s / t_ours)), "×")
    rep.add(sec, "MuJoCo / ours (simulated s per wall s)", float(np.median(t_ours / t_mj)), "×",
            key="mujoco_over_ours_closed_loop",
            note=f"same loop, only the plant swapped: max |error| MuJoCo {np.round(err_mj[:3] * 100, 3)} cm, "
                 f"ours {np.round(err_ours[:3] * 100, 3)} cm")
    # The runs' errors: apart by what the link-1 adjustment changes, identical on the same model.
    for name, other in (("ours", res), ("ours, same adjusted model", res_twin)):
        diff = np.abs(res_mj.error - other.error).max(axis=0)
        rep.add(sec, f"max |error MuJoCo − {name}|, position", float(diff[:3].max()), "m")
        rep.add(sec, f"max |error MuJoCo − {name}|, angle", float(diff[3]), "rad")

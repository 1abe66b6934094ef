"""Section 2b, batches: [`simulate_batch`][inertial_dr.sim.batch.simulate_batch] of N runs against the
per-run loop, the batched plant alone, two threads, and MuJoCo's ``rollout``
[batch_over_single_throughput, batch_over_floor, batch_threads_2_over_1,
ours_batch_over_mujoco_rollout].

Throughput is robot-ticks per wall second (one robot-tick: one member advanced one base tick,
with its share of the sensor, law and servo events). Every ratio is timed in the same
interleaved rounds ([`interleaved`][inertial_dr.core.timing.interleaved]); set-up (building each
member's servo, law and sensor) is inside the timed calls, for the batch and the single runs
alike.
"""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pinocchio as pin

from inertial_dr.bench.report import Report
from inertial_dr.bench.scenario import bench_scenario
from inertial_dr.core.timing import interleaved, median_ratio
from inertial_dr.robots import Robot
from inertial_dr.sim.loop import initial_configuration

#: Members of the timed batch (the targets are stated at N = 256).
N_BATCH = 256
#: Steps of the timed ``mujoco.rollout`` (it stores every state: ~100 floats a step and member).
ROLLOUT_STEPS = 500


def batch_scenarios(duration_s: float, n: int) -> list:
    """``n`` members of the bench run: the 10° pan sine with amplitudes spread over 5–15° and
    gains K_c over 0.5–2 (one robot, schedule and duration).

    Parameters
    ----------
    duration_s : float
        Simulated seconds.
    n : int
        Members.

    Returns
    -------
    list of Scenario
    """
    from inertial_dr.bases.disturbances import Sine

    base = bench_scenario(duration_s)
    out = []
    for k in range(n):
        f = k / max(n - 1, 1)
        out.append(base.with_(disturbance=Sine("pan", math.radians(5.0 + 10.0 * f), 16.0),
                              law=base.law.with_(Kc=0.5 + 1.5 * f), name=f"batch_{k}"))
    return out


def bench_batch(rep: Report, robot: Robot) -> None:
    """simulate_batch at N = 256 beside the per-run loop, the batched plant floor, two threads
    and ``mujoco.rollout``, all in the same rounds.

    Parameters
    ----------
    rep : Report
        Receives the rows.
    robot : Robot
        The cart + PUMA.
    """
    from inertial_dr.sim.batch import simulate_batch
    from inertial_dr.sim.loop import simulate
    from inertial_dr.sim.plant import RigidBodyPlant

    sec = f"Batches: simulate_batch of N = {N_BATCH} runs (robot-ticks per wall s)"
    print(f"\n{sec}")
    duration = 0.3 if rep.quick else 1.0
    n_single = 4 if rep.quick else 8
    scenarios = batch_scenarios(duration, N_BATCH)
    sc = scenarios[0]
    ticks = sc.n_ticks
    simulate_batch(batch_scenarios(0.05, 4), robot)  # warm-up: kernels loaded, caches filled
    simulate(sc.with_(duration_s=0.05), robot)

    # The floor: the batched plant alone, N members from the start pose under gravity torques.
    plant = RigidBodyPlant(robot, sc.integrator, sc.gravity, threads=1)
    q0 = initial_configuration(robot, sc)
    Q0 = np.tile(q0, (N_BATCH, 1))
    TAU = np.tile(pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q0), (N_BATCH, 1))
    h = sc.schedule.base_dt_s

    def floor():
        plant.advance(Q0.copy(), np.zeros(Q0.shape), TAU, 0.0, h, ticks)

    funcs = {
        "batch": lambda: simulate_batch(scenarios, robot),
        "batch_2_threads": lambda: simulate_batch(scenarios, robot, threads=2),
        "single": lambda: [simulate(s, robot) for s in scenarios[:n_single]],
        "floor": floor,
    }
    rollout_steps = min(ticks, ROLLOUT_STEPS)
    rollout = _mujoco_rollout(robot, sc, N_BATCH, rollout_steps)
    if rollout is not None:
        funcs["mujoco_rollout"] = rollout
    times = interleaved(funcs, 1, 2 if rep.quick else 3)
    robot_ticks = {"batch": N_BATCH * ticks, "batch_2_threads": N_BATCH * ticks, "single": n_single * ticks,
                   "floor": N_BATCH * ticks, "mujoco_rollout": N_BATCH * rollout_steps}
    rate = {k: robot_ticks[k] / times[k] for k in times}  # per round
    for name, label in (("batch", "simulate_batch, 1 thread"), ("batch_2_threads", "simulate_batch, 2 threads"),
                        ("single", f"simulate, one run after another ({n_single} runs)"),
                        ("floor", "floor: batched ABA + integration alone, 1 thread")):
        rep.add(sec, label, float(np.median(rate[name])), "ticks/s")
    rep.add(sec, "batch / single (throughput, 1 core)", float(np.median(rate["batch"] / rate["single"])), "×",
            key="batch_over_single_throughput", note=f"target >= 2.2; {N_BATCH} members × {duration:g} s")
    rep.add(sec, "batch / floor (time per robot-tick)", float(np.median(rate["floor"] / rate["batch"])), "×",
            key="batch_over_floor", note="target <= 1.3; the rest is per-member Pinocchio kinematics "
                                         "(sensor FK, law Jacobian, servo M) called from Python")
    rep.add(sec, "2 threads / 1 thread", median_ratio(times, "batch", "batch_2_threads"), "×",
            key="batch_threads_2_over_1", note="target >= 1.7; only the batched ABA and gravity use the threads")
    if rollout is None:
        rep.add(sec, "ours batch / mujoco.rollout", None, key="ours_batch_over_mujoco_rollout",
                note="not installed: pip install 'inertial_dr[bench]'")
        return
    rep.add(sec, "mujoco.rollout, open-loop held torques, 1 thread", float(np.median(rate["mujoco_rollout"])),
            "ticks/s")
    rep.add(sec, "ours batch (closed loop) / mujoco.rollout (open loop)",
            float(np.median(rate["batch"] / rate["mujoco_rollout"])), "×", key="ours_batch_over_mujoco_rollout",
            note="target >= 1; rollout cannot host our controller: it runs the same plant, N and tick on "
                 "open-loop torques (gravity at the start pose, held), so it does less work than ours; "
                 f"{rollout_steps} steps a member")


def _mujoco_rollout(robot: Robot, sc, n: int, ticks: int):
    """A no-argument call of ``mujoco.rollout`` on the same plant ([`MujocoPlant`][inertial_dr.sim.mujoco_plant.MujocoPlant]'s model),
    ``n`` members for ``ticks`` steps of open-loop torques, one thread; None without MuJoCo."""
    if importlib.util.find_spec("mujoco") is None:
        return None
    import mujoco
    from mujoco import rollout

    from inertial_dr.sim.mujoco_plant import MujocoPlant

    plant = MujocoPlant(robot, sc.integrator, sc.gravity)
    m, d = plant.model, plant.data
    m.opt.timestep = sc.schedule.base_dt_s
    q0 = initial_configuration(robot, sc)
    d.qpos[plant._order] = q0
    d.qvel[:] = 0.0
    spec = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, state0, spec)
    tau = np.zeros(m.nv)
    tau[plant._order] = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q0)
    control = np.tile(tau, (n, ticks, 1))
    initial = np.tile(state0, (n, 1))
    out = np.empty((n, ticks, state0.size))
    control_spec = int(mujoco.mjtState.mjSTATE_QFRC_APPLIED)

    def call():
        rollout.rollout(m, d, initial, control, control_spec=control_spec, state=out)

    return call

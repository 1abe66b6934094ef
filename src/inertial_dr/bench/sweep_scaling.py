"""Section 4b: closed-loop Monte-Carlo runs per second on 1 and 2 worker processes (warm,
and new), beside the machine's own 2-over-1 capacity measured in the same rounds
[sweep_scaling_2_over_1]."""

from __future__ import annotations

import math
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pinocchio as pin

from inertial_dr.bench.report import Report, load_text
from inertial_dr.bench.scenario import bench_scenario


def _plant_task(n_ticks: int) -> int:
    """The plant alone (ABA + integration, no controller, nothing to ship back): the ideal
    parallel task of the same kind of work as a run."""
    from inertial_dr.sim.plant import RigidBodyPlant
    from inertial_dr.sim.loop import load_cached

    robot = load_cached("cart_puma")  # loaded once per worker process
    m = robot.model
    d = m.createData()
    q = robot.neutral()
    v = np.zeros(m.nv)
    tau = pin.computeGeneralizedGravity(m, d, q).copy()
    RigidBodyPlant(robot).step(q, v, tau, 0.0003, n_ticks)
    return n_ticks


def _capacity_rate(pool: ProcessPoolExecutor, n_tasks: int, n_ticks: int) -> float:
    """Tasks per second of ``_plant_task`` on ``pool`` (its workers already started)."""
    t0 = time.perf_counter()
    list(pool.map(_plant_task, [n_ticks] * n_tasks))
    return n_tasks / (time.perf_counter() - t0)


def bench_sweep_scaling(rep: Report) -> None:
    """Monte-Carlo runs per second on 1 and 2 worker processes, warm (kept between the sweeps
    of one process, as every sweep but a process's first runs) and new (a first sweep, which
    also pays the workers' start). On a shared machine other jobs take CPU too, so the same
    rounds also measure the machine's own 2-over-1 capacity (the plant alone, as long as one
    run, on warm pools of the same sizes).

    Parameters
    ----------
    rep : Report
        Receives the rows.
    """
    from inertial_dr.bases.disturbances import RandomSteps
    from inertial_dr.sim.loop import simulate
    from inertial_dr.sweep import grid, seeded, stop_workers, sweep

    sec = "Sweeps: closed-loop Monte-Carlo runs (process pool)"
    print(f"\n{sec}")
    duration = 1.0 if rep.quick else 3.0
    n_runs = 16 if rep.quick else 12  # a warm sweep of 8 quick runs is 0.2 s: too short to time here
    base = bench_scenario(duration).with_(name="mc")
    dist = RandomSteps("pan", "uniform", math.radians(0.5), 0.1, duration)
    scenarios = grid(base, disturbance=seeded(dist, range(n_runs)))
    # An ideal task as long as one run (the second: the first also loads the kernels).
    simulate(scenarios[0])
    t0 = time.perf_counter()
    simulate(scenarios[0])
    t_run = time.perf_counter() - t0
    t0 = time.perf_counter()
    _plant_task(5000)
    n_iter = max(1000, int(5000 * t_run / (time.perf_counter() - t0)))
    warm = {1: [], 2: []}
    new = {1: [], 2: []}
    capacity = {1: [], 2: []}
    tables = {}

    def timed(workers: int) -> float:
        t0 = time.perf_counter()
        tables[workers] = sweep(scenarios, workers=workers, progress=False)
        return time.perf_counter() - t0

    spawn = multiprocessing.get_context("spawn")  # as the sweep's workers
    pools = {w: ProcessPoolExecutor(max_workers=w, mp_context=spawn) for w in (1, 2)}
    try:
        for w, pool in pools.items():
            list(pool.map(_plant_task, [1000] * w))  # start its workers
        for r in range(3):
            for workers in ((1, 2) if r % 2 == 0 else (2, 1)):
                stop_workers()
                new[workers].append(timed(workers))
                warm[workers].append(timed(workers))
                capacity[workers].append(_capacity_rate(pools[workers], n_runs, n_iter))
    finally:
        stop_workers()
        for pool in pools.values():
            pool.shutdown()
    same = tables[1].same_results(tables[2])
    warm_rate = {w: n_runs / np.array(t) for w, t in warm.items()}
    scaling = warm_rate[2] / warm_rate[1]
    machine = np.array(capacity[2]) / np.array(capacity[1])
    rep.add(sec, f"1 warm worker: runs per second ({n_runs} × {duration:g} s runs)", float(np.median(warm_rate[1])),
            "runs/s")
    rep.add(sec, "2 warm workers: runs per second", float(np.median(warm_rate[2])), "runs/s")
    rep.add(sec, "2 workers / 1 worker (warm: kept between sweeps)", float(np.median(scaling)), "×",
            key="sweep_scaling_2_over_1",
            note=f"identical tables: {same}; cpus: {os.cpu_count()}, load average {load_text()}")
    rep.add(sec, "2 / 1 new workers (a process's first sweep)", float(np.median(np.array(new[1]) / new[2])), "×")
    rep.add(sec, "a first sweep's worker start (new − warm sweep, 1 worker)",
            float(np.median(np.array(new[1]) - warm[1])), "s")
    rep.add(sec, "machine capacity, same rounds: plant-only task, 2 / 1 workers", float(np.median(machine)), "×")
    rep.add(sec, "sweep scaling / machine capacity", float(np.median(scaling / machine)), "×")

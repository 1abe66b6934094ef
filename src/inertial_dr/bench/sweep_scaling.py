"""Section 4b: closed-loop Monte-Carlo runs per second on 1 and 2 worker processes, beside the
machine's own 2-over-1 capacity measured in the same rounds [sweep_scaling_2_over_1]."""

from __future__ import annotations

import math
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


def _capacity_rate(workers: int, n_tasks: int, n_ticks: int) -> float:
    """Tasks per second of ``_plant_task`` on a fresh pool of ``workers`` processes."""
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=workers) as pool:
        list(pool.map(_plant_task, [n_ticks] * n_tasks))
    return n_tasks / (time.perf_counter() - t0)


def bench_sweep_scaling(rep: Report) -> None:
    """Monte-Carlo runs per second on 1 and 2 worker processes. On a shared machine other
    jobs take CPU too, so the same rounds also measure the machine's own 2-over-1 capacity
    (the plant alone, as long as one run, through the same kind of pool).

    Parameters
    ----------
    rep : Report
        Receives the rows.
    """
    from inertial_dr.bases.disturbances import RandomSteps
    from inertial_dr.sim.loop import simulate
    from inertial_dr.sweep import grid, seeded, sweep

    sec = "Sweeps: closed-loop Monte-Carlo runs (process pool)"
    print(f"\n{sec}")
    duration = 1.0 if rep.quick else 3.0
    n_runs = 8 if rep.quick else 12
    base = bench_scenario(duration).with_(name="mc")
    dist = RandomSteps("pan", "uniform", math.radians(0.5), 0.1, duration)
    scenarios = grid(base, disturbance=seeded(dist, range(n_runs)))
    # An ideal task as long as one run.
    t0 = time.perf_counter()
    simulate(scenarios[0])
    t_run = time.perf_counter() - t0
    t0 = time.perf_counter()
    _plant_task(5000)
    n_iter = max(1000, int(5000 * t_run / (time.perf_counter() - t0)))
    rates = {1: [], 2: []}
    capacity = {1: [], 2: []}
    tables = {}
    for r in range(2 if rep.quick else 3):
        for workers in ((1, 2) if r % 2 == 0 else (2, 1)):
            t0 = time.perf_counter()
            tables[workers] = sweep(scenarios, workers=workers, progress=False)
            rates[workers].append(n_runs / (time.perf_counter() - t0))
            capacity[workers].append(_capacity_rate(workers, n_runs, n_iter))
    same = tables[1].same_results(tables[2])
    scaling = np.array(rates[2]) / np.array(rates[1])
    machine = np.array(capacity[2]) / np.array(capacity[1])
    rep.add(sec, f"1 worker: runs per second ({n_runs} × {duration:g} s runs)", float(np.median(rates[1])), "runs/s")
    rep.add(sec, "2 workers: runs per second", float(np.median(rates[2])), "runs/s")
    rep.add(sec, "2 workers / 1 worker", float(np.median(scaling)), "×", key="sweep_scaling_2_over_1",
            note=f"identical tables: {same}; cpus: {os.cpu_count()}, load average {load_text()}")
    rep.add(sec, "machine capacity, same rounds: plant-only task, 2 / 1 workers", float(np.median(machine)), "×")
    rep.add(sec, "sweep scaling / machine capacity", float(np.median(scaling / machine)), "×")


"""``inertial-dr bench``: performance as ratios, every figure measured side by side in one run.

The machine is shared and noisy, so nothing here is a single absolute time: competitors run
interleaved in rounds (A B C, B C A, ...), each figure is a median over rounds, and every
target is a ratio of two things timed in the same rounds ([`timing`][inertial_dr.core.timing]; rows, targets and the
JSON in [`report`][inertial_dr.bench.report]).

Sections (JSON keys in brackets):

1. [`inverses`][inertial_dr.bench.inverses]: Table 2.2 on this machine, one ᵏJ⁻¹_{3,E}, ᵏJ†_{3,E}, ᵏJ‡_{3,E} in frames 6
   and 0, and a batch of configurations [jpinv_over_jddag_*, jddag_over_jinv_*].
2. [`closed_loop`][inertial_dr.bench.closed_loop]: one simulated second against the bare Pinocchio calls that second
   makes [tick_over_floor, realtime_factor]; [`batch`][inertial_dr.bench.batch], simulate_batch of 256 runs against
   the per-run loop, the batched plant, two threads and ``mujoco.rollout``
   [batch_over_single_throughput, batch_over_floor, batch_threads_2_over_1,
   ours_batch_over_mujoco_rollout].
   [`integration`][inertial_dr.bench.integration], the default scheme against Euler and against
   MuJoCo at equal accuracy [sim_speed_single, sim_speed_batch, sim_speed_ship_single,
   new_over_euler_single, ours_over_mujoco_equal_accuracy, seastate_cell_speedup].
3. Peers (optional ``bench`` extra): [`rtb`][inertial_dr.bench.rtb], Robotics Toolbox for Python [rtb_over_ours_*];
   [`mujoco`][inertial_dr.bench.mujoco], the same closed loop on MuJoCo's plant [mujoco_over_ours_closed_loop].
4. Sweeps: [`stability`][inertial_dr.bench.stability] [stability_vectorised_over_loop], [`sweep_scaling`][inertial_dr.bench.sweep_scaling]
   [sweep_scaling_2_over_1], [`calibrate`][inertial_dr.bench.calibrate] [calibrate_speedup].
5. [`memory`][inertial_dr.bench.memory]: long runs, in child processes [peak_rss_mb_60s, peak_rss_mb_1h].
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from inertial_dr.bench.report import QUIET_LOAD, TARGETS, Report, format_row, load_text
from inertial_dr.core.files import atomic_write_text

#: The benchmark's sections, in the order they run and print.
SECTIONS = ("inverses", "closed_loop", "batch", "bases", "integration", "rtb", "mujoco", "stability", "sweep", "memory")


def _section(name: str, rep: Report, robot) -> None:
    """Run one section (its module imported only when it runs)."""
    if name == "inverses":
        from inertial_dr.bench.inverses import bench_inverses
        bench_inverses(rep, robot)
    elif name == "closed_loop":
        from inertial_dr.bench.closed_loop import bench_closed_loop
        bench_closed_loop(rep, robot)
    elif name == "batch":
        from inertial_dr.bench.batch import bench_batch
        bench_batch(rep, robot)
    elif name == "bases":
        from inertial_dr.bench.bases import bench_bases
        bench_bases(rep)
    elif name == "integration":
        from inertial_dr.bench.integration import bench_integration

        bench_integration(rep, robot)
    elif name == "rtb":
        from inertial_dr.bench.rtb import bench_rtb
        bench_rtb(rep, robot)
    elif name == "mujoco":
        from inertial_dr.bench.mujoco import bench_mujoco
        bench_mujoco(rep, robot)
    elif name == "stability":
        from inertial_dr.bench.stability import bench_stability
        bench_stability(rep, robot)
    elif name == "sweep":
        from inertial_dr.bench.calibrate import bench_calibrate
        from inertial_dr.bench.sweep_scaling import bench_sweep_scaling
        bench_sweep_scaling(rep)
        bench_calibrate(rep)
    else:
        from inertial_dr.bench.memory import bench_memory
        bench_memory(rep)


def run(quick: bool = False, json_path: str | Path | None = None, sections=None) -> Report:
    """Run the benchmark, print the table, write the JSON (atomically) if asked.

    Parameters
    ----------
    quick : bool
        Smaller batches and shorter runs.
    json_path : str or Path, optional
        Where to write the JSON.
    sections : sequence of str, optional
        Names from [`SECTIONS`][inertial_dr.bench.SECTIONS] (default: all, in that order).

    Returns
    -------
    Report

    Raises
    ------
    ConfigurationError
        An unknown section name.
    """
    from inertial_dr.core.checks import check_choice
    from inertial_dr.robots import load_robot

    names = [check_choice(s, SECTIONS, "section") for s in (SECTIONS if sections is None else sections)]
    rep = Report(quick=quick)
    robot = load_robot()
    print(f"inertial-dr bench ({'quick' if quick else 'full'}); {os.cpu_count()} CPUs, load average "
          f"{load_text()}; ratios are medians over interleaved rounds")
    for name in names:
        _section(name, rep, robot)
    print("\nTargets")
    for r in rep.rows:
        if r.key in TARGETS:
            print(format_row(r))
    print(f"\nbench took {time.time() - rep.started:.0f} s; load average {rep.load_at_start} at the start, "
          f"{load_text()} at the end (targets count from a start below {QUIET_LOAD:g})")
    if json_path is not None:
        atomic_write_text(json_path, json.dumps(rep.to_json(), indent=1, allow_nan=True, default=str) + "\n")
        print(f"wrote {json_path}")
    return rep

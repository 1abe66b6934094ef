"""Section 5: peak resident memory of long runs, each in a fresh child process
[peak_rss_mb_60s, peak_rss_mb_1h]."""

from __future__ import annotations

import json
import subprocess
import sys

from inertial_dr.bench.report import Report

_MEMORY_CHILD = """
import json, sys, time
from inertial_dr.bench.scenario import bench_scenario
from inertial_dr.robots import load_robot
from inertial_dr.sim.loop import simulate

def status_kb(field):
    # Linux: VmRSS (resident now) and VmHWM (peak) of this process image. ru_maxrss is no use
    # here: it survives exec, so a child would report the RSS of the process that forked it.
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return float(line.split()[1])
    except OSError:
        pass
    return float("nan")  # no /proc/self/status: not measurable this way
duration, log_every = float(sys.argv[1]), int(sys.argv[2])
robot = load_robot()
sc = bench_scenario(duration).with_(log_every=log_every)
simulate(sc.with_(duration_s=0.2), robot)  # warm-up; long enough to log two samples
base = status_kb("VmRSS")
t0 = time.perf_counter()
res = simulate(sc, robot)
wall = time.perf_counter() - t0
peak = status_kb("VmHWM")
print(json.dumps({"baseline_mb": base / 1024, "peak_mb": peak / 1024, "wall_s": wall, "samples": len(res)}))
"""


def memory_run(duration_s: float, log_every: int) -> dict:
    """Peak resident memory (VmHWM) of one run of [`bench_scenario`][inertial_dr.bench.scenario.bench_scenario] in a fresh child process.

    Parameters
    ----------
    duration_s : float
        Simulated seconds.
    log_every : int
        Log one sensor sample in this many.

    Returns
    -------
    dict
        ``baseline_mb`` (resident after imports and a warm-up), ``peak_mb``, ``wall_s``, ``samples``;
        NaN memory where the platform has no ``/proc/self/status``.

    Raises
    ------
    RuntimeError
        The child failed (the end of its stderr is in the message).
    """
    out = subprocess.run([sys.executable, "-c", _MEMORY_CHILD, str(duration_s), str(log_every)],
                         capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise RuntimeError(f"memory child failed: {out.stderr.strip()[-500:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_memory(rep: Report) -> None:
    """A 60 s run logging every sample, and a 1 h run (300 s with ``--quick``) logging every 0.1 s.

    Parameters
    ----------
    rep : Report
        Receives the rows.
    """
    sec = "Memory: peak RSS of long runs (fresh child process each)"
    print(f"\n{sec}")
    short = memory_run(60.0, 1)
    rep.add(sec, f"60 s run, every sample logged ({short['samples']} samples)", short["peak_mb"], "MB",
            key="peak_rss_mb_60s", note=f"resident before the run {short['baseline_mb']:.0f} MB; "
                                        f"run took {short['wall_s']:.1f} s")
    long_s = 300.0 if rep.quick else 3600.0
    log_every = 28  # one sample in 28 sensor periods: 0.1008 s
    long = memory_run(long_s, log_every)
    rep.add(sec, f"{long_s / 3600:g} h run, logged every {log_every * 3.6:g} ms ({long['samples']} samples)",
            long["peak_mb"], "MB", key="peak_rss_mb_1h",
            note=f"resident before the run {long['baseline_mb']:.0f} MB; run took {long['wall_s']:.0f} s"
                 + ("; --quick: 300 s instead of 1 h" if rep.quick else ""))
    rep.details["memory"] = {"60s": short, f"{long_s:g}s": long}


"""Soak run of the local sweep pool: many short runs while worker processes are killed at
random, then a count of what was lost (target: 0) and a check of every row against the
same runs done serially in this process.

    python benchmarks/soak.py                       # 1000 runs, 2 workers, 10 kills (Linux)
    python benchmarks/soak.py --runs 200 --kills 5 --seed 3

The kills are SIGKILLs of a worker chosen at random, at random intervals (both seeded);
the sweep must retry the run each killed worker held and report any run it gives up on.
Exit status 0 when no row is lost and every row matches the serial run, 1 otherwise.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np

from inertial_dr.sweep import SweepTable, run_one, sine_grid, sweep


def worker_pids(parent: int) -> list[int]:
    """The sweep's worker processes: spawned multiprocessing children of ``parent`` (Linux /proc)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            ppid = int(stat[stat.rindex(")") + 2:].split()[1])
            cmdline = (entry / "cmdline").read_bytes()
        except (OSError, ValueError):
            continue
        if ppid == parent and b"spawn_main" in cmdline:
            pids.append(int(entry.name))
    return sorted(pids)


def scenarios(n: int, rng: np.random.Generator) -> list:
    """``n`` short sine runs: 0.05-0.2 s simulated each, random gain, amplitude and period."""
    out = []
    for _ in range(n):
        out += sine_grid(float(rng.uniform(0.05, 0.2)), kc=[float(rng.uniform(0.3, 1.8))],
                         amplitudes_deg=[float(rng.uniform(1.0, 20.0))], periods_s=[float(rng.uniform(0.5, 16.0))])
    return out


class Killer(threading.Thread):
    """SIGKILLs a random worker ``kills`` times, at random intervals, until stopped."""

    def __init__(self, kills: int, rng: np.random.Generator, interval_s: tuple[float, float]):
        super().__init__(daemon=True)
        self.kills, self.rng, self.interval_s = kills, rng, interval_s
        self.done = threading.Event()
        self.killed: list[int] = []

    def run(self) -> None:
        while len(self.killed) < self.kills and not self.done.wait(self.rng.uniform(*self.interval_s)):
            pids = worker_pids(os.getpid())
            if not pids:
                continue
            pid = pids[int(self.rng.integers(len(pids)))]
            try:
                os.kill(pid, signal.SIGKILL)
                self.killed.append(pid)
            except ProcessLookupError:
                pass


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=1000, help="runs in the sweep (default 1000)")
    p.add_argument("--workers", type=int, default=2, help="local worker processes (default 2)")
    p.add_argument("--kills", type=int, default=10, help="workers killed during the sweep, at most (default 10)")
    p.add_argument("--interval", type=float, nargs=2, default=(0.2, 1.0), metavar=("MIN", "MAX"),
                   help="seconds between kills, drawn uniformly (default 0.2 1.0)")
    p.add_argument("--max-retries", type=int, default=2, help="retries of a run whose worker died (default 2)")
    p.add_argument("--seed", type=int, default=0, help="seed of the runs and of the kills (default 0)")
    args = p.parse_args(argv)
    if not sys.platform.startswith("linux"):
        print("soak: finds the workers through /proc, so it runs on Linux only", file=sys.stderr)
        return 2

    rng = np.random.default_rng(args.seed)
    runs = scenarios(args.runs, rng)
    killer = Killer(args.kills, rng, tuple(args.interval))
    t0 = time.perf_counter()
    killer.start()
    table = sweep(runs, workers=args.workers, progress=False, max_retries=args.max_retries)
    wall = time.perf_counter() - t0
    killer.done.set()
    killer.join()

    serial = SweepTable.from_rows([run_one(sc) for sc in runs])
    counts = {s: int((table.status == s).sum()) for s in ("ok", "diverged", "error", "lost")}
    mismatched = [table.name[i] for i in range(len(table)) if table.status[i] != "lost" and not
                  SweepTable.from_rows([table.rows()[i]]).same_results(SweepTable.from_rows([serial.rows()[i]]))]
    print(f"soak: {len(table)} runs on {args.workers} workers in {wall:.1f} s, {len(killer.killed)} workers killed "
          f"(seed {args.seed}, max_retries {args.max_retries})")
    print("  rows: " + ", ".join(f"{k} {v}" for k, v in counts.items()) + f"; rows missing {args.runs - len(table)}")
    print(f"  rows differing from the same runs done serially: {len(mismatched)}")
    for f in table.failures():
        print(f"  {f['status']}: {f['name']}: {f['message']}")
    return 0 if counts["lost"] == 0 and not mismatched and len(table) == args.runs else 1


if __name__ == "__main__":
    sys.exit(main())

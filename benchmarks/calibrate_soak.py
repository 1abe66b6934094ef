"""Soak run of the calibration's interrupts: a calibration on worker processes, interrupted at
random (Ctrl-C of its process group, SIGTERM or SIGKILL of its process) and rerun into the same
journal, many times over; then a count of orphans and lost evaluations (target: 0 of each) and
a check that the resumed fit ends where an uninterrupted one does.

    python benchmarks/calibrate_soak.py                      # 20 interrupts, 2 workers (Linux)
    python benchmarks/calibrate_soak.py --interrupts 5 --seed 3

Each round starts ``calibrate(..., journal=J, resume=True)`` in a fresh process and waits for a
random number (0-2, seeded) of new evaluations in J (once the run has started its workers) plus a
random delay (0-0.5 s), so some interrupts land while the workers are still starting; then it
sends the round's signal. After
each round it checks:

* **orphans**: every process of the run's tree (workers, multiprocessing's resource tracker) is
  gone within 10 s of its parent;
* **lost evaluations**: every evaluation J held before the signal is still there; after SIGINT or
  SIGTERM the process exits with 128 + signal and says how many evaluations it kept (= J's);
* **evaluations done twice**: none, over all rounds (a resumed run takes J's points, never
  computes them again).

The budget is tiny (two parameters, the 10° step cut to 0.6 s, ``--maxiter`` generations of 5):
about 1 s an evaluation on a shared 2-core machine. At the end one uninterrupted rerun finishes
the fit from J; its result must equal a calibration from scratch without a journal. Exit status
0 when all holds, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)
#: The calibration every round runs (a tiny budget; see the module note).
BUDGET = dict(seed=7, popsize=1, names=("arm_omega_rad_s", "latency_s"), cases=("step_10deg",),
              overrides={"duration_s": 0.6})


def child(journal: str | None, maxiter: int, workers: int) -> int:
    """The calibration of one round, in this process; prints its result as JSON."""
    from inertial_dr.studies.cirsse130 import calibrate as C

    try:
        result = C.calibrate(maxiter=maxiter, workers=workers, journal=journal, resume=journal is not None, **BUDGET)
    except C.CalibrationInterrupted as exc:
        print(exc, file=sys.stderr)
        return 128 + exc.signum
    print(json.dumps({k: result[k] for k in ("parameters", "loss", "evaluations", "evaluations_resumed")}))
    return 0


def _records(journal: Path) -> list[tuple]:
    from inertial_dr.core.journal import read_records

    if not journal.is_file():
        return []
    return [tuple(r["x"]) for r in read_records(journal)[1] if "x" in r]


def _tree(proc, seen: set[int]) -> None:
    import psutil

    try:
        seen.update(p.pid for p in psutil.Process(proc.pid).children(recursive=True))
    except psutil.NoSuchProcess:
        pass


def _alive(pids) -> list[int]:
    import psutil

    out = []
    for pid in pids:
        try:
            if psutil.Process(pid).status() != psutil.STATUS_ZOMBIE:
                out.append(pid)
        except psutil.NoSuchProcess:
            pass
    return out


def _start(journal: Path | None, maxiter: int, workers: int) -> subprocess.Popen:
    argv = [sys.executable, __file__, "--child", "--maxiter", str(maxiter), "--workers", str(workers)]
    if journal is not None:
        argv += ["--journal", str(journal)]
    return subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)


def interrupt_round(journal: Path, maxiter: int, workers: int, rng: np.random.Generator, signum: int) -> dict:
    """One round: start, wait for the round's progress, signal, check (see the module note)."""
    proc = _start(journal, maxiter, workers)
    want = len(_records(journal)) + int(rng.integers(0, 3))
    delay = float(rng.uniform(0.0, 0.5))
    seen: set[int] = set()
    deadline = time.monotonic() + 120
    # the calibration has started once it has started its workers; then the round's progress
    while proc.poll() is None and (not seen or len(_records(journal)) < want) and time.monotonic() < deadline:
        _tree(proc, seen)
        time.sleep(0.02)
    end = time.monotonic() + delay
    while proc.poll() is None and time.monotonic() < end:
        _tree(proc, seen)
        time.sleep(0.02)
    _tree(proc, seen)
    before = set(_records(journal))
    finished = proc.poll() is not None
    if not finished:
        if signum == signal.SIGINT:
            os.killpg(proc.pid, signal.SIGINT)  # as Ctrl-C in a terminal
        else:
            os.kill(proc.pid, signum)
    try:
        _, stderr = proc.communicate(timeout=30)
        hung = False
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        _, stderr = proc.communicate()
        hung = True
    wait_until = time.monotonic() + 10
    while _alive(seen) and time.monotonic() < wait_until:
        time.sleep(0.05)
    orphans = _alive(seen)
    for pid in orphans:  # leave nothing behind, whatever the outcome
        os.kill(pid, signal.SIGKILL)
    after = _records(journal)
    problems = []
    if hung:
        problems.append("did not exit within 30 s of the signal")
    if orphans:
        problems.append(f"orphans {orphans}")
    if not before <= set(after):
        problems.append(f"{len(before - set(after))} evaluations lost")
    if not finished and signum != signal.SIGKILL:
        if proc.returncode != 128 + signum:
            problems.append(f"exit code {proc.returncode}, not {128 + signum}")
        if f"{len(after)} evaluations kept in {journal}" not in stderr:
            problems.append(f"message {stderr.strip()!r} does not count the journal's {len(after)} evaluations")
    if "Traceback" in stderr:
        problems.append("a traceback: " + stderr.strip().splitlines()[-1])
    return {"signal": "none (the fit finished first)" if finished else signal.Signals(signum).name,
            "before": len(before), "after": len(after), "processes": len(seen), "problems": problems}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--interrupts", type=int, default=20, help="interrupted rounds (default 20)")
    p.add_argument("--workers", type=int, default=2, help="calibration worker processes (default 2)")
    p.add_argument("--maxiter", type=int, default=10, help="generations of the fit (default 10: 55 evaluations)")
    p.add_argument("--seed", type=int, default=0, help="seed of the signals and their timing (default 0)")
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--journal", default=None, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        return child(args.journal, args.maxiter, args.workers)
    if not sys.platform.startswith("linux"):
        print("calibrate_soak: needs Linux (process groups, the parent-death signal)", file=sys.stderr)
        return 2

    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        journal = Path(tmp) / "calibration.json.partial.jsonl"
        for k in range(args.interrupts):
            r = interrupt_round(journal, args.maxiter, args.workers, rng, SIGNALS[int(rng.integers(len(SIGNALS)))])
            failures += bool(r["problems"])
            print(f"round {k + 1:2d}: {r['signal']:7s} evaluations {r['before']:3d} before, {r['after']:3d} after, "
                  f"{r['processes']} processes in its tree; " + ("; ".join(r["problems"]) or "ok"), flush=True)
        points = _records(journal)
        twice = len(points) - len(set(points))
        finish = _start(journal, args.maxiter, args.workers)
        out_resumed, err = finish.communicate()
        scratch = _start(None, args.maxiter, args.workers)
        out_scratch, err2 = scratch.communicate()
    if finish.returncode or scratch.returncode:
        print(f"calibrate_soak: the final runs failed: {err.strip()} {err2.strip()}", file=sys.stderr)
        return 1
    resumed, fresh = json.loads(out_resumed), json.loads(out_scratch)
    same = resumed["parameters"] == fresh["parameters"] and resumed["loss"] == fresh["loss"]
    print(f"calibrate_soak: {args.interrupts} interrupts (seed {args.seed}) in {time.perf_counter() - t0:.0f} s; "
          f"rounds with a problem: {failures}; evaluations done twice: {twice}")
    print(f"  the final rerun took {resumed['evaluations_resumed']} of its {resumed['evaluations']} evaluations from "
          f"the journal ({len(set(points))} journaled); its fit equals one from scratch: {same} "
          f"(loss {resumed['loss']:.6g} / {fresh['loss']:.6g})")
    return 0 if failures == 0 and twice == 0 and same else 1


if __name__ == "__main__":
    sys.exit(main())

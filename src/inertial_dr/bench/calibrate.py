"""Section 4c: the testbed calibration with each generation's runs in lockstep batches against
one run at a time [calibrate_speedup], at the stored calibration's budget and seed (``--quick``:
its first generation, on shortened runs); both fits must end on the same parameters.
"""

from __future__ import annotations

from inertial_dr.bench.report import Report
from inertial_dr.core.timing import interleaved, median_ratio

#: ``--quick``: the first generation only, every training run this long (s).
QUICK_MAXITER = 0
QUICK_DURATION_S = 3.0


def bench_calibrate(rep: Report) -> None:
    """``calibrate`` at the stored budget and seed, batched and one run at a time, in the same
    rounds; the agreement row is the largest difference of their parameters.

    Parameters
    ----------
    rep : Report
        Receives the rows.
    """
    from inertial_dr.studies.cirsse130 import calibrate as C
    from inertial_dr.studies.cirsse130 import testbed as T

    sec = "Sweeps: the testbed calibration"
    print(f"\n{sec}")
    stored = T.stored_calibration()
    budget = stored.get("budget", {})
    seed = int(stored.get("seed", 130))
    maxiter = QUICK_MAXITER if rep.quick else int(budget.get("maxiter", C.DEFAULT_MAXITER))
    popsize = int(budget.get("popsize", C.DEFAULT_POPSIZE))
    overrides = {"duration_s": QUICK_DURATION_S} if rep.quick else {}
    C.calibrate(seed=seed, maxiter=0, popsize=1, names=("arm_omega_rad_s",), overrides={"duration_s": 0.6})  # warm-up
    fits = {}

    def fit(batch_size: int):
        def run():
            fits[batch_size] = C.calibrate(seed=seed, maxiter=maxiter, popsize=popsize, overrides=overrides,
                                           batch_size=batch_size)
        return run

    times = interleaved({"batched": fit(C.BATCH_SIZE), "one_at_a_time": fit(1)}, 1, 1)
    batched, alone = fits[C.BATCH_SIZE], fits[1]
    gap = max(abs(batched["parameters"][n] - alone["parameters"][n]) for n in batched["parameters"])
    what = f"{batched['evaluations']} evaluations" + (f", {QUICK_DURATION_S:g} s runs" if rep.quick else "")
    rep.add(sec, "agreement, max |parameter batched − one at a time|", gap)
    rep.add(sec, "loss, batched − one at a time", batched["loss"] - alone["loss"])
    rep.add(sec, "calibrate: one run at a time / batched (wall time)", median_ratio(times, "one_at_a_time", "batched"),
            "×", key="calibrate_speedup", note=f"target >= 2.0; seed {seed}, maxiter {maxiter}, popsize {popsize}, {what}")

"""``inertial-dr bench``: performance as ratios, every figure measured side by side in one run.

The machine is shared and noisy, so nothing here is a single absolute time: competitors run
interleaved in rounds (A B C, B C A, ...), each figure is a median over rounds, and every
target is a ratio of two things timed in the same rounds.

Sections (JSON keys in brackets):

1. Table 2.2 on this machine: one ᵏJ⁻¹_{3,E}, ᵏJ†_{3,E}, ᵏJ‡_{3,E} in frames 6 and 0, and a
   batch of configurations [jpinv_over_jddag_*, jddag_over_jinv_*]. Each method is its best
   implementation here (numpy and compiled candidates); the inputs are the Jacobians each
   method needs (Pinocchio's ᵏJ_{3,E} for J⁻¹ and J†; ⁶J_{3,9}, ⁶p_{9,E}, ⁶ₖR for J‡ and the
   block inverse), computed once beforehand.
2. The closed loop: one simulated second against the bare Pinocchio calls that second makes
   [tick_over_floor, realtime_factor].
3. Peers: Robotics Toolbox for Python and MuJoCo (optional ``bench`` extra)
   [rtb_over_ours_*, mujoco_over_ours_closed_loop].
4. Sweeps [stability_vectorised_over_loop, sweep_scaling_2_over_1].
5. Memory of long runs, in child processes [peak_rss_mb_60s, peak_rss_mb_1h].
"""

from __future__ import annotations

import cProfile
import functools
import json
import math
import os
import platform
import pstats
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from inertial_dr.core.files import atomic_write_text
from inertial_dr.inverses.reference import WRIST_BLOCK_TOL, approx_pseudo_inverse, pseudo_inverse
from inertial_dr.inverses.fast import _as_float_array, approx_pseudo_inverse_3_E, frame_map_9_E, numba_available
from inertial_dr.robots import Robot, load_robot

SIGMA_MIN = 0.1  # the report's threshold (Section 2.4)
#: The report's Table 2.2 (MVME 147, C), ms per call: frame → (J⁻¹, J†, J‡).
REPORT_TABLE_2_2_MS = {"0": (1.31, 25.31, 6.38), "6": (0.88, 24.98, 5.98)}

TARGETS = {
    "jpinv_over_jddag_single": (">=", 4.0),
    "jpinv_over_jddag_batch": (">=", 4.0),
    "jddag_over_jinv_single": ("<=", 2.0),
    "jddag_over_jinv_batch": ("<=", 2.0),
    "tick_over_floor": ("<=", 1.5),
    "mujoco_over_ours_closed_loop": ("<=", 1.0),
    "sweep_scaling_2_over_1": (">=", 1.7),
    "peak_rss_mb_1h": ("<=", 500.0),
}


# ------------------------------------------------------------------------ plumbing


@dataclass
class Row:
    section: str
    label: str
    value: float | None
    unit: str = ""
    key: str | None = None
    note: str = ""

    @property
    def status(self) -> str:
        if self.key not in TARGETS:
            return ""
        if self.value is None or not math.isfinite(self.value):
            return "n/a"
        op, bound = TARGETS[self.key]
        met = self.value >= bound if op == ">=" else self.value <= bound
        return "met" if met else "MISSED"


@dataclass
class Report:
    quick: bool
    rows: list[Row] = field(default_factory=list)
    details: dict = field(default_factory=dict)
    started: float = field(default_factory=time.time)

    def add(self, section, label, value, unit="", key=None, note="") -> Row:
        v = None if value is None else float(value)
        row = Row(section, label, v, unit, key, note)
        self.rows.append(row)
        print(_format_row(row), flush=True)
        return row

    def keys(self) -> dict:
        return {r.key: r.value for r in self.rows if r.key}

    def to_json(self) -> dict:
        out = dict(self.keys())
        out["targets"] = {k: f"{op} {b:g}" for k, (op, b) in TARGETS.items()}
        out["status"] = {r.key: r.status for r in self.rows if r.key in TARGETS}
        out["table"] = [asdict(r) | {"status": r.status} for r in self.rows]
        out["details"] = self.details
        out["meta"] = {
            "quick": self.quick,
            "started_unix_s": self.started,
            "bench_wall_s": time.time() - self.started,
            "python": sys.version.split()[0],
            "numpy": np.__version__,
            "pinocchio": pin.__version__,
            "numba": _version("numba"),
            "machine": platform.machine(),
            "cpus": os.cpu_count(),
            "load_average": os.getloadavg() if hasattr(os, "getloadavg") else None,
        }
        return out


def _version(module: str) -> str | None:
    try:
        return __import__(module).__version__
    except ImportError:
        return None


def _format_row(row: Row) -> str:
    if row.value is None:
        value = "not installed" if "not installed" in row.note else "n/a"
    elif abs(row.value) >= 1e4 or (abs(row.value) < 1e-2 and row.value != 0):
        value = f"{row.value:.3g}"
    else:
        value = f"{row.value:.3f}"
    target = ""
    if row.key in TARGETS:
        op, bound = TARGETS[row.key]
        target = f"target {'≥' if op == '>=' else '≤'} {bound:g}: {row.status}"
    text = f"  {row.label:58s} {value:>13s} {row.unit:8s} {target}"
    if row.note:
        text += f"\n  {'':58s}   {row.note}"
    return text


def interleaved(funcs: dict[str, Callable[[], object]], number: int, rounds: int) -> dict[str, np.ndarray]:
    """Seconds per call of every function, per round; within a round each runs ``number``
    times, and the order rotates between rounds so drift hits all alike."""
    names = list(funcs)
    out = {n: np.empty(rounds) for n in names}
    for r in range(rounds):
        k = r % len(names)
        for name in names[k:] + names[:k]:
            f = funcs[name]
            t0 = time.perf_counter()
            for _ in range(number):
                f()
            out[name][r] = (time.perf_counter() - t0) / number
    return out


def median_ratio(times: dict[str, np.ndarray], a: str, b: str) -> float:
    """Median over rounds of t_a / t_b (both timed in the same rounds)."""
    return float(np.median(times[a] / times[b]))


def fastest(times: dict[str, np.ndarray], names) -> str:
    return min(names, key=lambda n: float(np.median(times[n])))


# ----------------------------------------------------- 1. J⁻¹, J†, J‡ (Table 2.2)


@dataclass(frozen=True)
class InverseInputs:
    """What each method needs, for n configurations (arrays with a leading axis n)."""

    q: np.ndarray
    J_3_E_in: dict  # frame "0"/"6" → (n, 6, 6)
    J_3_9_in_6: np.ndarray
    p_9_E_in_6: np.ndarray
    R_6_k: dict  # frame → (n, 3, 3)


def inverse_inputs(robot: Robot, n: int, seed: int = 22) -> InverseInputs:
    """Jacobians at n random configurations, from Pinocchio directly (fast enough for 1e5)."""
    rng = np.random.default_rng(seed)
    qs = rng.uniform(robot.lower_limits, robot.upper_limits, size=(n, robot.nq))
    m, d = robot.model, robot.model.createData()
    f6, f9, fE = robot.frame_id("6"), robot.frame_id("9"), robot.frame_id("E")
    arm = robot.arm_v
    JE0 = np.empty((n, 6, 6))
    J9 = np.empty((n, 6, 6))
    p = np.empty((n, 3))
    R60 = np.empty((n, 3, 3))
    lwa = pin.LOCAL_WORLD_ALIGNED
    for i, q in enumerate(qs):
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        JE0[i] = pin.getFrameJacobian(m, d, fE, lwa)[:, arm]
        J9[i] = pin.getFrameJacobian(m, d, f9, lwa)[:, arm]
        R06 = d.oMf[f6].rotation
        R60[i] = R06.T
        p[i] = R06.T @ (d.oMf[fE].translation - d.oMf[f9].translation)
    rot = lambda R, J: np.concatenate([R @ J[:, :3], R @ J[:, 3:]], axis=1)  # noqa: E731
    J96 = rot(R60, J9)
    JE6 = rot(R60, JE0)
    J96[:, :3, 3:] = 0.0  # exactly zero in exact arithmetic (spherical wrist); rounding leaves ~1e-17
    return InverseInputs(qs, {"0": JE0, "6": JE6}, J96, p, {"0": R60, "6": np.broadcast_to(np.eye(3), (n, 3, 3)).copy()})


def _pinv_numpy(J, sigma_min: float):
    """The leanest thresholded SVD pseudoinverse in numpy (no validation), single or batch."""
    U, s, Vt = np.linalg.svd(J)
    floor = np.finfo(float).eps * 6 * s[..., :1]
    keep = (s >= sigma_min) & (s > floor)
    s_inv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
    return np.swapaxes(Vt, -1, -2) @ (s_inv[..., :, None] * np.swapaxes(U, -1, -2))


def _jddag_reference(J96, p, R, sigma_min: float):
    """The reference path: approx_pseudo_inverse then the frame change (as inverse_jacobian_3_E)."""
    return approx_pseudo_inverse(J96, sigma_min) @ frame_map_9_E(p, R)


SINGLE_CONFIGS = 100  # single calls cycle through this many configurations


def _competitors(inp: InverseInputs, k: str, single: bool):
    """name → (method, callable) for frame k. Batch: one call over all configurations.
    Single: each call takes the next of SINGLE_CONFIGS configurations (so a mix of regular,
    singular-region and fallback cases, as a controller meets them)."""
    s = SIGMA_MIN
    c = {
        "J⁻¹ np.linalg.inv": ("inv", lambda JE, J96, p, R: np.linalg.inv(JE)),
        "J† numpy SVD (lean)": ("pinv", lambda JE, J96, p, R: _pinv_numpy(JE, s)),
        "J† inertial_dr.pseudo_inverse": ("pinv_info", lambda JE, J96, p, R: pseudo_inverse(JE, s)),
        "J‡ reference (approx_pseudo_inverse)": ("jddag_info", lambda JE, J96, p, R: _jddag_reference(J96, p, R, s)),
        "J‡ fast, numpy backend": (
            "jddag", lambda JE, J96, p, R: approx_pseudo_inverse_3_E(J96, p, R, s, backend="numpy")),
    }
    if single:
        c["J† np.linalg.pinv (stand-in, relative cutoff)"] = ("pinv_info", lambda JE, J96, p, R: np.linalg.pinv(JE))
    if numba_available():
        from inertial_dr import _bench_kernels as bk

        if single:
            c["J⁻¹ compiled LAPACK inv"] = ("inv", lambda JE, J96, p, R: bk.lapack_inv(JE))
            c["J⁻¹ compiled block inverse"] = ("inv", lambda JE, J96, p, R: _block_inverse_3_E(J96, p, R))
            c["J† compiled SVD"] = ("pinv", lambda JE, J96, p, R: _compiled_pinv(JE, s))
        else:
            n = len(inp.q)
            out, codes = np.empty((n, 6, 6)), np.empty(n, dtype=np.int64)
            c["J⁻¹ compiled LAPACK inv"] = ("inv", lambda JE, J96, p, R: bk.lapack_inv_batch(JE))
            c["J⁻¹ compiled block inverse"] = (
                "inv", lambda JE, J96, p, R: bk.block_inv_3_E_batch(J96, p, R, WRIST_BLOCK_TOL, out, codes))
            c["J† compiled SVD"] = ("pinv", lambda JE, J96, p, R: bk.svd_pinv_batch(JE, s))
        c["J‡ fast, compiled backend"] = (
            "jddag", lambda JE, J96, p, R: approx_pseudo_inverse_3_E(J96, p, R, s, backend="numba"))
    arrays = [np.ascontiguousarray(a) for a in (inp.J_3_E_in[k], inp.J_3_9_in_6, inp.p_9_E_in_6, inp.R_6_k[k])]
    if not single:
        return {name: (m, functools.partial(f, *arrays)) for name, (m, f) in c.items()}
    items = [tuple(np.ascontiguousarray(a[i]) for a in arrays) for i in range(min(SINGLE_CONFIGS, len(inp.q)))]
    return {name: (m, _cycling(f, items)) for name, (m, f) in c.items()}


def _cycling(f, items):
    """A no-argument callable that applies f to the next item on each call."""
    state = [0]
    n = len(items)

    def call():
        j = state[0]
        state[0] = j + 1 if j + 1 < n else 0
        return f(*items[j])

    return call


_F64 = np.dtype(np.float64)


def _block_inverse_3_E(J96, p, R):
    """ᵏJ⁻¹_{3,E} by the block inverse, behind the same input checks as the fast J‡'s
    single-call path (so the ratio compares the kernels' work)."""
    from inertial_dr import _bench_kernels as bk

    if not (type(J96) is np.ndarray and type(p) is np.ndarray and type(R) is np.ndarray
            and J96.shape == (6, 6) and J96.dtype is _F64 and p.shape == (3,) and p.dtype is _F64
            and R.shape == (3, 3) and R.dtype is _F64):
        J96 = _as_float_array(J96, (6, 6), "J_3_9_in_6")
        p = _as_float_array(p, (3,), "p_9_E_in_6")
        R = _as_float_array(R, (3, 3), "R_6_k")
    out = np.empty((6, 6))
    if bk.block_inv_3_E(J96, p, R, WRIST_BLOCK_TOL, out):
        raise np.linalg.LinAlgError("singular or not block-triangular")
    return out


def _compiled_pinv(J, s):
    from inertial_dr import _bench_kernels as bk

    if not (type(J) is np.ndarray and J.shape == (6, 6) and J.dtype is _F64):
        J = _as_float_array(J, (6, 6), "J")
    return bk.svd_pinv(J, s)


def _warm_up_compiled() -> float:
    """Compile (or load from numba's cache) every kernel once; returns the seconds it took."""
    if not numba_available():
        return 0.0
    t0 = time.perf_counter()
    robot = load_robot()
    inp = inverse_inputs(robot, 3)
    for k in ("0", "6"):
        for single in (True, False):
            for _, f in _competitors(inp, k, single).values():
                f()
    return time.perf_counter() - t0


def bench_inverses(rep: Report, robot: Robot) -> None:
    sec = "Table 2.2: J⁻¹, J†, J‡ (ratios of medians, same rounds)"
    print(f"\n{sec}")
    if not numba_available():
        rep.add(sec, "compiled candidates (numba)", None, note="not installed: pip install 'inertial_dr[fast]'")
    else:
        rep.add(sec, "one-off compile/cache load of the compiled kernels", _warm_up_compiled(), "s")
    n_batch = 20_000 if rep.quick else 100_000
    t0 = time.perf_counter()
    inp = inverse_inputs(robot, n_batch)
    rep.details["inverse_inputs_s"] = time.perf_counter() - t0
    # The inputs agree with the library's own Jacobians (kinematics.jacobian / relative_pose).
    from inertial_dr.kinematics.jacobians import jacobian

    q0 = inp.q[0]
    err_in = max(np.abs(jacobian(robot, q0, "3", "E", "0") - inp.J_3_E_in["0"][0]).max(),
                 np.abs(jacobian(robot, q0, "3", "9", "6") - inp.J_3_9_in_6[0]).max())
    rep.details["inputs_vs_kinematics_jacobian_max_abs"] = float(err_in)

    # Correctness over the whole batch before any timing.
    ref = _jddag_reference(inp.J_3_9_in_6, inp.p_9_E_in_6, inp.R_6_k["0"], SIGMA_MIN)
    scale = np.maximum(1.0, np.abs(ref).max(axis=(1, 2)))
    for backend in ("numpy", "numba") if numba_available() else ("numpy",):
        fast = approx_pseudo_inverse_3_E(inp.J_3_9_in_6, inp.p_9_E_in_6, inp.R_6_k["0"], SIGMA_MIN, backend=backend)
        err = float((np.abs(fast - ref).max(axis=(1, 2)) / scale).max())
        rep.add(sec, f"max |J‡ fast ({backend}) − reference| / max(1, |J‡|), {n_batch} configs", err)
    if numba_available():
        from inertial_dr.inverses import _kernels as kern
        from inertial_dr.inverses.fast import _kernel_params

        out, codes = np.empty(inp.J_3_9_in_6.shape), np.empty(n_batch, dtype=np.int64)
        kern.jddag_3_E_batch(inp.J_3_9_in_6, inp.p_9_E_in_6, inp.R_6_k["0"], _kernel_params(SIGMA_MIN), out, codes)
        sB = np.linalg.svd(inp.J_3_9_in_6[:, :3, :3], compute_uv=False)[:, -1]
        sE = np.linalg.svd(inp.J_3_9_in_6[:, 3:, 3:], compute_uv=False)[:, -1]
        rep.add(sec, "configurations with a block below σ_min = 0.1 (singular region)",
                float(np.mean(np.minimum(sB, sE) < SIGMA_MIN) * 100), "%")
        rep.add(sec, "configurations where the compiled kernel calls LAPACK's SVD for a block",
                float(np.mean(codes == 1) * 100), "%")
        rep.add(sec, "configurations it hands to the reference (threshold ties)", float(np.mean(codes >= 2) * 100), "%")

    single_number = 1000 if rep.quick else 3000
    rounds = 5 if rep.quick else 9
    for k in ("6", "0"):
        for mode, number, rnd in (("single", single_number, rounds), ("batch", 1, 3 if rep.quick else 7)):
            comp = _competitors(inp, k, mode == "single")
            times = interleaved({n: f for n, (_, f) in comp.items()}, number, rnd)
            rep.details[f"times_frame{k}_{mode}_s"] = {n: float(np.median(t)) for n, t in times.items()}
            best = {}
            for method in ("inv", "pinv", "jddag"):
                names = [n for n, (m, _) in comp.items() if m == method]
                best[method] = fastest(times, names)
            unit = "µs/call" if mode == "single" else f"ms/{n_batch}"
            factor = 1e6 if mode == "single" else 1e3
            for name in comp:
                mark = " ← best" if name in best.values() else ""
                rep.add(sec, f"frame {k}, {mode}: {name}{mark}", float(np.median(times[name])) * factor, unit)
            suffix = mode if k == "0" else f"{mode}_frame6"
            r1 = median_ratio(times, best["pinv"], best["jddag"])
            r2 = median_ratio(times, best["jddag"], best["inv"])
            rep_ms = REPORT_TABLE_2_2_MS[k]
            rep.add(sec, f"frame {k}, {mode}: J†/J‡ (report {rep_ms[1] / rep_ms[2]:.2f})", r1, "×",
                    key=f"jpinv_over_jddag_{suffix}")
            rep.add(sec, f"frame {k}, {mode}: J‡/J⁻¹ (report {rep_ms[2] / rep_ms[0]:.2f})", r2, "×",
                    key=f"jddag_over_jinv_{suffix}")
            if "J‡ reference (approx_pseudo_inverse)" in times:
                rep.add(sec, f"frame {k}, {mode}: reference J‡ / fast J‡", median_ratio(
                    times, "J‡ reference (approx_pseudo_inverse)", best["jddag"]), "×")
    # Python's own call overhead, for scale: an empty call, the cycling wrapper every single
    # call above includes, and an np.empty((6, 6)).
    items = [(None,)] * SINGLE_CONFIGS
    times = interleaved({"noop": lambda: None, "cycle": _cycling(lambda x: None, items),
                         "np.empty": lambda: np.empty((6, 6))}, 20000, rounds)
    rep.add(sec, "for scale: an empty Python call (lambda)", float(np.median(times["noop"])) * 1e6, "µs/call")
    rep.add(sec, "for scale: the configuration-cycling wrapper (in every single call)",
            float(np.median(times["cycle"])) * 1e6, "µs/call")
    rep.add(sec, "for scale: np.empty((6, 6))", float(np.median(times["np.empty"])) * 1e6, "µs/call")


# ------------------------------------------------------------------ 2. closed loop


@dataclass(frozen=True)
class LoopCounts:
    """How often one run calls each model routine (as simulate() schedules them)."""

    ticks: int
    aba: int
    sensor: int
    jddag: int
    servo: int


def loop_counts(scenario) -> LoopCounts:
    r = scenario.rates
    n = int(round(scenario.duration_s / r.base_dt_s))
    per_tick = 4 if scenario.integrator == "rk4" else 1
    ev = lambda every: len(range(0, n, every))  # noqa: E731
    return LoopCounts(n, per_tick * n, ev(r.sensor_ticks), ev(r.jddag_ticks) if scenario.rejection else 0,
                      ev(r.servo_ticks))


def floor_run(robot: Robot, scenario, counts: LoopCounts) -> float:
    """Wall seconds of the bare Pinocchio calls a run makes, in the same counts: sensor FK,
    the law's Jacobian, the servo's M and g, and ABA + integration per tick."""
    from inertial_dr.sim.plant import RigidBodyPlant

    m = robot.model
    d, dc = m.createData(), m.createData()
    q = robot.neutral()
    q[robot.base_v] = scenario.eta0
    q[robot.arm_v] = scenario.theta0
    v = np.zeros(m.nv)
    tau = pin.computeGeneralizedGravity(m, dc, q).copy()
    fE, f9 = robot.frame_id("E"), robot.frame_id("9")
    lwa = pin.LOCAL_WORLD_ALIGNED
    plant = RigidBodyPlant(robot, scenario.integrator, scenario.gravity)
    t0 = time.perf_counter()
    for _ in range(counts.sensor):
        pin.forwardKinematics(m, d, q)
        pin.updateFramePlacement(m, d, fE)
    for _ in range(counts.jddag):
        pin.computeJointJacobians(m, dc, q)
        pin.updateFramePlacements(m, dc)
        pin.getFrameJacobian(m, dc, f9, lwa)
    for _ in range(counts.servo):
        pin.crba(m, dc, q)
        pin.computeGeneralizedGravity(m, dc, q)
    plant.step(q, v, tau, scenario.rates.base_dt_s, counts.ticks)
    return time.perf_counter() - t0


def bench_scenario(duration_s: float):
    """The report's 10°, 16 s sine in platform rotation, with rejection (Table 5.4)."""
    from inertial_dr.bases.disturbances import Sine
    from inertial_dr.sim.loop import Scenario

    return Scenario(duration_s=duration_s, disturbance=Sine("pan", math.radians(10.0), 16.0), name="bench_sine")


def bench_closed_loop(rep: Report, robot: Robot) -> None:
    from inertial_dr.sim.loop import simulate

    sec = "Closed loop: one simulated second vs its bare Pinocchio calls"
    print(f"\n{sec}")
    sc = bench_scenario(2.0 if rep.quick else 10.0)
    counts = loop_counts(sc)
    simulate(sc.with_(duration_s=0.2), robot)  # warm-up
    rounds = 3 if rep.quick else 5
    t_sim, t_floor = np.empty(rounds), np.empty(rounds)
    for r in range(rounds):
        t0 = time.perf_counter()
        simulate(sc, robot)
        t_sim[r] = time.perf_counter() - t0
        t_floor[r] = floor_run(robot, sc, counts)
    ratio = float(np.median(t_sim / t_floor))
    rep.details["closed_loop_counts_per_run"] = asdict(counts) | {"duration_s": sc.duration_s}
    rep.add(sec, f"simulated s per wall s ({sc.duration_s:g} s run, {sc.integrator})",
            float(np.median(sc.duration_s / t_sim)), "×", key="realtime_factor")
    rep.add(sec, "floor: simulated s per wall s of the bare calls", float(np.median(sc.duration_s / t_floor)), "×")
    rep.add(sec, "tick / floor", ratio, "×", key="tick_over_floor",
            note=f"per simulated second: {counts.aba / sc.duration_s:.0f} ABA, {counts.sensor / sc.duration_s:.0f} FK, "
                 f"{counts.jddag / sc.duration_s:.0f} Jacobians, {counts.servo / sc.duration_s:.0f} M + g")
    if ratio > TARGETS["tick_over_floor"][1]:
        _where_the_time_goes(rep, sec, robot, sc, counts, float(np.median(t_sim)))


def _where_the_time_goes(rep: Report, sec: str, robot: Robot, sc, counts: LoopCounts, t_sim: float) -> None:
    """The J‡ law's share measured directly, then cProfile's top entries of a short run."""
    from inertial_dr.control import JddagLaw
    from inertial_dr.sim.loop import simulate

    q = robot.neutral()
    q[robot.base_v] = sc.eta0
    q[robot.arm_v] = sc.theta0
    pin.framesForwardKinematics(robot.model, robot.data, q)
    T = robot.data.oMf[robot.frame_id("E")].homogeneous.copy()
    law = JddagLaw(robot, sc.eta0, sc.Kc, sc.sigma_min, T)
    theta = sc.theta0.copy()
    times = interleaved({"law": lambda: law.delta_theta(theta, T)}, 500, 5)
    t_law = float(np.median(times["law"]))
    rep.add(sec, "J‡ law (JddagLaw.delta_theta) per call", t_law * 1e6, "µs/call")
    rep.add(sec, "J‡ law share of the run", t_law * counts.jddag / t_sim * 100, "%")
    prof = cProfile.Profile()
    short = sc.with_(duration_s=2.0)
    prof.enable()
    simulate(short, robot)
    prof.disable()
    stats = pstats.Stats(prof)
    total = stats.total_tt
    entries = sorted(stats.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:10]
    lines = []
    for (fname, line, func), (_, nc, tt, ct, _) in entries:
        lines.append(f"{tt / total * 100:5.1f}% self {ct / total * 100:5.1f}% cum  {nc:7d} calls  "
                     f"{Path(fname).name}:{line}({func})")
    rep.details["closed_loop_profile_top"] = lines
    print("  cProfile of a 2 s run (self time; the profiler inflates small calls):")
    for ln in lines:
        print("    " + ln)


# ---------------------------------------------------------------------- 3. peers


def rtb_robot():
    """The cart + PUMA as an rtb.DHRobot of MDH links from mdh.CART_PUMA_MDH, same inertials."""
    import roboticstoolbox as rtb
    from spatialmath import SE3

    from inertial_dr.studies.cirsse130.cart_puma import CART_PUMA_MDH, PLATFORM_INERTIALS, TOOL_OFFSET_M, load_akb

    akb = load_akb()
    inertials = list(PLATFORM_INERTIALS) + [link.inertial for link in akb]
    motors = [(0.0, 1.0)] * len(PLATFORM_INERTIALS) + [(link.motor_inertia, link.gear_ratio) for link in akb]
    links = []
    for row, li, (jm, gear) in zip(CART_PUMA_MDH, inertials, motors):
        kw = dict(a=row.a_prev, alpha=row.alpha_prev, m=li.mass, r=list(li.com), I=list(li.inertia_diag),
                  Jm=jm, G=gear, B=0.0, Tc=[0.0, 0.0])
        if row.prismatic:
            links.append(rtb.PrismaticMDH(theta=row.theta, offset=row.d, **kw))
        else:
            links.append(rtb.RevoluteMDH(d=row.d, offset=row.theta, **kw))
    return rtb.DHRobot(links, name="cart_puma560", tool=SE3.Tz(TOOL_OFFSET_M), gravity=[0.0, 0.0, -9.81])


def bench_rtb(rep: Report, robot: Robot) -> None:
    sec = "Peers: Robotics Toolbox for Python (per call, rtb / ours)"
    print(f"\n{sec}")
    try:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            bot = rtb_robot()
    except ImportError:
        for key in ("jacobian", "mass_matrix", "fdyn"):
            rep.add(sec, f"rtb {key}", None, key=f"rtb_over_ours_{key}",
                    note="not installed: pip install 'inertial_dr[bench]'")
        return
    from inertial_dr import kinematics as K

    rng = np.random.default_rng(5)
    q = robot.random_configuration(rng)
    v = rng.normal(size=robot.nv)
    tau = rng.normal(size=robot.nv) * 10.0
    checks = {
        "Jacobian ⁰J_{0,E}": np.abs(bot.jacob0(q) - K.jacobian(robot, q, "0", "E", "0")).max(),
        "mass matrix": np.abs(bot.inertia(q) - K.mass_matrix(robot, q)).max(),
        "forward dynamics": np.abs(bot.accel(q, v, tau) - K.forward_dynamics(robot, q, v, tau)).max(),
        "mass matrix via rtb's rne_python": np.abs(
            np.column_stack([bot.rne_python(q, np.zeros(9), e, gravity=[0, 0, 0]) for e in np.eye(9)])
            - K.mass_matrix(robot, q)).max(),
    }
    for name, err in checks.items():
        rep.add(sec, f"agreement, max |rtb − ours|: {name}", float(err))
    if checks["mass matrix"] > 1e-9:
        M_diff = np.abs(bot.inertia(q) - K.mass_matrix(robot, q))
        bad = np.argwhere(M_diff > 1e-9)
        rep.details["rtb_mass_matrix_mismatch_entries"] = bad.tolist()
        print("  note: rtb's compiled RNE (used by inertia() and accel()) disagrees here, its rne_python does "
              f"not: mismatching entries {bad.tolist()[:6]} (joint 1 is the prismatic MDH track)")
    m, d = robot.model, robot.model.createData()
    fE = robot.frame_id("E")
    funcs = {
        "rtb jacob0": lambda: bot.jacob0(q),
        "ours jacobian(q, '0', 'E', '0')": lambda: K.jacobian(robot, q, "0", "E", "0"),
        "bare Pinocchio frame Jacobian": lambda: (pin.computeJointJacobians(m, d, q), pin.updateFramePlacements(m, d),
                                                  pin.getFrameJacobian(m, d, fE, pin.LOCAL_WORLD_ALIGNED)),
        "rtb inertia": lambda: bot.inertia(q),
        "ours mass_matrix": lambda: K.mass_matrix(robot, q),
        "bare Pinocchio crba": lambda: pin.crba(m, d, q),
        "rtb accel": lambda: bot.accel(q, v, tau),
        "ours forward_dynamics": lambda: K.forward_dynamics(robot, q, v, tau),
        "bare Pinocchio aba": lambda: pin.aba(m, d, q, v, tau),
    }
    times = interleaved(funcs, 100 if rep.quick else 300, 5)
    for name, t in times.items():
        rep.add(sec, name, float(np.median(t)) * 1e6, "µs/call")
    for key, (a, b, c) in {
        "jacobian": ("rtb jacob0", "ours jacobian(q, '0', 'E', '0')", "bare Pinocchio frame Jacobian"),
        "mass_matrix": ("rtb inertia", "ours mass_matrix", "bare Pinocchio crba"),
        "fdyn": ("rtb accel", "ours forward_dynamics", "bare Pinocchio aba"),
    }.items():
        rep.add(sec, f"{a} / {b}", median_ratio(times, a, b), "×", key=f"rtb_over_ours_{key}")
        rep.add(sec, f"{a} / {c}", median_ratio(times, a, c), "×")


def mujoco_model(robot: Robot):
    """The same URDF in MuJoCo: contacts and joint-limit constraints off, Euler (semi-implicit,
    as ours) at our base tick, reflected rotor inertia as armature.

    MuJoCo refuses AKB's PUMA link 1 (mass 0, Ixx = Iyy = 0, Izz = 0.35: not a physical rigid
    body), so here it gets mass 1e-6 kg and Ixx = Iyy = Izz/2 (the nearest physical inertia).
    """
    import mujoco

    text = robot.source.read_text()
    text = text.replace(
        "<robot name=\"cart_puma560\">",
        "<robot name=\"cart_puma560\">\n  <mujoco><compiler fusestatic=\"false\" discardvisual=\"true\"/></mujoco>", 1)
    link4 = text.index('<link name="link_4">')
    end = text.index("</link>", link4)
    block = text[link4:end]
    fixed = block.replace('<mass value="0"/>', '<mass value="1e-6"/>').replace(
        'ixx="0" ixy="0" ixz="0" iyy="0"', 'ixx="0.175" ixy="0" ixz="0" iyy="0.175"')
    text = text[:link4] + fixed + text[end:]
    m = mujoco.MjModel.from_xml_string(text)
    m.opt.timestep = 0.0003
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
    m.dof_armature[:] = robot.model.armature
    m.dof_damping[:] = 0.0
    return m, text


def mujoco_closed_loop(robot: Robot, scenario, m) -> tuple[float, np.ndarray]:
    """The simulate() loop written against MuJoCo: the same schedule, the same J‡ law (its
    Jacobians from mj_jacBody), the same servos (M from mj_fullM, g from mj_rne), mj_step
    between events. Returns (wall seconds, max |error| per axis)."""
    import mujoco

    from inertial_dr.kinematics.attitude import inertial_error, rotation_angles
    from inertial_dr.control import LinearInterpolator, PIDServo
    from inertial_dr.control import kinematic_law
    from inertial_dr.inverses.fast import jddag_law_kernel
    from inertial_dr.sim.loop import default_arm_gains, default_platform_gains, event_pattern

    sc = scenario
    rates = sc.rates
    h = rates.base_dt_s
    m.opt.timestep = h
    # The J‡ the law itself uses, so both loops do the same work.
    if hasattr(kinematic_law, "approx_pseudo_inverse_3_E"):
        def jddag_3_E(J, p, R, s):
            return kinematic_law.approx_pseudo_inverse_3_E(J, p, R, s)
    else:
        def jddag_3_E(J, p, R, s):
            Phi = np.eye(6)
            Phi[:3, 3:] = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
            R6 = np.zeros((6, 6))
            R6[:3, :3] = R6[3:, 3:] = R
            return kinematic_law.approx_pseudo_inverse(J, s) @ Phi @ R6
    d, dc = mujoco.MjData(m), mujoco.MjData(m)
    body = {name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"link_{name}") for name in ("3", "6", "9", "E")}
    pv, av = robot.base_v, robot.arm_v
    q = robot.neutral()
    q[pv] = sc.eta0
    q[av] = sc.theta0
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)

    def pose(data, b):
        T = np.eye(4)
        T[:3, :3] = data.xmat[b].reshape(3, 3)
        T[:3, 3] = data.xpos[b]
        return T

    T_des = pose(d, body["E"])
    plat_gains = sc.platform_gains or default_platform_gains(robot, q)
    dc.qpos[:] = q
    mujoco.mj_kinematics(m, dc)
    mujoco.mj_comPos(m, dc)
    g0 = np.zeros(m.nv)
    mujoco.mj_rne(m, dc, 0, g0)
    integral0 = np.zeros(m.nv)
    integral0[pv] = np.divide(g0[pv], plat_gains.ki, out=np.zeros(3), where=plat_gains.ki > 0)
    servo = PIDServo.stacked([(pv, plat_gains), (av, sc.arm_gains or default_arm_gains())],
                             rates.servo_period_s, q, integral0)
    interp = LinearInterpolator(sc.theta0, rates.jddag_period_s)
    R_3_0 = dc.xmat[body["3"]].reshape(3, 3).T.copy()
    Rb = np.zeros((6, 6))
    Rb[:3, :3] = Rb[3:, 3:] = R_3_0
    R30_Kc = Rb @ sc.Kc
    n_ticks = int(round(sc.duration_s / h))
    effort = robot.effort_limits
    q_nom = q.copy()
    M = np.zeros((m.nv, m.nv))
    g = np.zeros(m.nv)
    tau = np.zeros(m.nv)
    scale = np.ones(m.nv)
    gcomp = np.zeros(m.nv)
    setpoint = q.copy()
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    theta_enc = sc.theta0.copy()
    T_meas = T_des.copy()
    max_err = np.zeros(4)
    pattern = event_pattern(rates, sc.rejection)
    period = rates.hyperperiod_ticks
    kernel = jddag_law_kernel(sc.sigma_min)
    law_kernel, law_params = kernel if kernel is not None else (None, None)
    J6_scratch, JD_scratch = np.empty((6, 6)), np.empty((6, 6))
    n_done = 0
    t0 = time.perf_counter()
    for block in range(0, n_ticks, period):  # the same schedule as simulate()
        platform_sp = sc.eta0 + sc.disturbance(np.arange(block, min(block + period, n_ticks), rates.servo_ticks) * h)
        servo_k = 0
        for offset, is_sensor, is_jddag, is_servo in pattern:
            n = block + offset
            if n >= n_ticks:
                break
            mujoco.mj_step(m, d, n - n_done)
            n_done = n
            t = n * h
            if is_sensor:
                mujoco.mj_kinematics(m, d)
                T_meas = pose(d, body["E"])
                dR = T_des[:3, :3] @ T_meas[:3, :3].T
                err = np.r_[np.abs(T_meas[:3, 3] - T_des[:3, 3]), rotation_angles(dR[None])[0]]
                np.maximum(max_err, err, out=max_err)
            if is_jddag:
                q_nom[av] = theta_enc
                dc.qpos[:] = q_nom
                mujoco.mj_kinematics(m, dc)
                mujoco.mj_comPos(m, dc)
                mujoco.mj_jacBody(m, dc, jacp, jacr, body["9"])
                R_0_6 = dc.xmat[body["6"]].reshape(3, 3)
                J9 = np.vstack([jacp, jacr])[:, av]
                dtheta = None
                if law_kernel is not None:  # the compiled law step JddagLaw uses, on MuJoCo's inputs
                    out = np.empty(6)
                    code = law_kernel(J9, R_0_6, dc.xpos[body["9"]], dc.xpos[body["E"]],
                                      dc.xmat[body["3"]].reshape(3, 3), T_meas, T_des, R30_Kc, law_params,
                                      J6_scratch, JD_scratch, out)
                    dtheta = out if code < 2 else None
                if dtheta is None:
                    J_3_9_in_6 = np.concatenate([R_0_6.T @ J9[:3], R_0_6.T @ J9[3:]])
                    J_3_9_in_6[:3, 3:] = 0.0
                    p_9_E_in_6 = R_0_6.T @ (dc.xpos[body["E"]] - dc.xpos[body["9"]])
                    R_6_3 = R_0_6.T @ dc.xmat[body["3"]].reshape(3, 3)
                    J_ddag = jddag_3_E(J_3_9_in_6, p_9_E_in_6, R_6_3, sc.sigma_min)
                    dtheta = J_ddag @ (R30_Kc @ inertial_error(T_des, T_meas))
                interp.set_target(t, theta_enc + dtheta)
            if is_servo:
                qpos = d.qpos.copy()
                theta_enc = qpos[av]
                setpoint[av] = interp.value(t) if sc.rejection else sc.theta0
                setpoint[pv] = platform_sp[servo_k]
                servo_k += 1
                u = servo.update(qpos, setpoint)
                q_nom[av] = theta_enc
                dc.qpos[:] = q_nom
                mujoco.mj_kinematics(m, dc)
                mujoco.mj_comPos(m, dc)
                mujoco.mj_crb(m, dc)
                mujoco.mj_fullM(m, dc, M)
                mujoco.mj_rne(m, dc, 0, g)
                scale[av] = M.diagonal()[av]
                gcomp[av] = g[av]
                np.multiply(scale, u, out=tau)
                tau += gcomp
                np.clip(tau, -effort, effort, out=tau)
                d.qfrc_applied[:] = tau
    mujoco.mj_step(m, d, n_ticks - n_done)
    return time.perf_counter() - t0, max_err


def bench_mujoco(rep: Report, robot: Robot) -> None:
    from inertial_dr.sim.loop import simulate

    sec = "Peers: MuJoCo, the same closed loop (simulated s per wall s)"
    print(f"\n{sec}")
    try:
        import mujoco
    except ImportError:
        rep.add(sec, "MuJoCo / ours", None, key="mujoco_over_ours_closed_loop",
                note="not installed: pip install 'inertial_dr[bench]'")
        return
    m, text = mujoco_model(robot)
    # Same model? Compare M and ABA with Pinocchio on the same (adjusted) URDF.
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "cart_puma_mujoco.urdf"
        path.write_text(text)
        twin = load_robot(path)
    rng = np.random.default_rng(6)
    q = twin.random_configuration(rng)
    dm = mujoco.MjData(m)
    dm.qpos[:] = q
    mujoco.mj_forward(m, dm)
    Mm = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, dm, Mm)
    from inertial_dr.kinematics.dynamics import mass_matrix

    M_twin = mass_matrix(twin, q)
    rep.add(sec, "agreement, max |M_mujoco − M_pinocchio| (same adjusted URDF)", float(np.abs(Mm - M_twin).max()))
    rep.add(sec, "link-1 adjustment: max |ΔM| it causes in our model", float(np.abs(M_twin - mass_matrix(robot, q)).max()))
    sc = bench_scenario(2.0 if rep.quick else 10.0)
    mujoco_closed_loop(robot, sc.with_(duration_s=0.2), m)
    simulate(sc.with_(duration_s=0.2), robot)
    rounds = 3
    t_mj, t_ours = np.empty(rounds), np.empty(rounds)
    for r in range(rounds):
        t_mj[r], err_mj = mujoco_closed_loop(robot, sc, m)
        t0 = time.perf_counter()
        res = simulate(sc, robot)
        t_ours[r] = time.perf_counter() - t0
    err_ours = np.abs(res.error).max(axis=0)
    rep.add(sec, "MuJoCo loop: simulated s per wall s", float(np.median(sc.duration_s / t_mj)), "×")
    rep.add(sec, "our loop: simulated s per wall s", float(np.median(sc.duration_s / t_ours)), "×")
    rep.add(sec, "MuJoCo / ours (simulated s per wall s)", float(np.median(t_ours / t_mj)), "×",
            key="mujoco_over_ours_closed_loop",
            note=f"same controller: max |error| MuJoCo {np.round(err_mj[:3] * 100, 3)} cm, "
                 f"ours {np.round(err_ours[:3] * 100, 3)} cm")


# --------------------------------------------------------------------- 4. sweeps


def bench_stability(rep: Report, robot: Robot) -> None:
    sec = "Sweeps: stability map"
    print(f"\n{sec}")
    from inertial_dr.studies.cirsse130.cart_puma import NOMINAL_ETA0, NOMINAL_THETA_DEG
    from inertial_dr.stability.analysis import closed_loop_matrix, closed_loop_system, kinematic_map

    theta = np.radians(NOMINAL_THETA_DEG)
    eta0 = np.array(NOMINAL_ETA0, dtype=float)
    kc = np.linspace(0.1, 2.5, 25 if rep.quick else 49)
    delta = np.radians(np.linspace(-60, 60, 25 if rep.quick else 49))
    axes = ("pan", "tilt")
    loop_kc, loop_delta = kc[::8], delta[::8]

    def vectorised():
        return kinematic_map(robot, theta, eta0, kc, delta, axes)

    def per_point():
        out = []
        for axis in axes:
            i = {"pan": 1, "tilt": 2}[axis]
            for d in loop_delta:
                dv = np.zeros(3)
                dv[i] = d
                for k in loop_kc:
                    sys_ = closed_loop_system(closed_loop_matrix(robot, theta, eta0, dv, Kc=k))
                    out.append(np.abs(sys_.poles()).max())
        return np.array(out)

    n_vec = len(axes) * kc.size * delta.size
    n_loop = len(axes) * loop_kc.size * loop_delta.size
    times = interleaved({"vec": vectorised, "loop": per_point}, 1, 3)
    vec_rate = n_vec / float(np.median(times["vec"]))
    loop_rate = n_loop / float(np.median(times["loop"]))
    # Same radii on the shared grid points.
    smap = vectorised()
    loop = per_point()
    vec_pts = []
    for axis in axes:
        _, _, radius = smap.select(axis)
        vec_pts.append(radius[::8, ::8].ravel())
    rep.add(sec, "agreement, max |radius vectorised − python-control loop|",
            float(np.abs(np.concatenate(vec_pts) - loop).max()))
    rep.add(sec, f"vectorised kinematic_map ({n_vec} points)", vec_rate, "points/s")
    rep.add(sec, f"per-point python-control loop ({n_loop} points)", loop_rate, "points/s")
    rep.add(sec, "vectorised / loop (points per second)", vec_rate / loop_rate, "×", key="stability_vectorised_over_loop")


def _plant_task(n_ticks: int) -> int:
    """The plant alone (ABA + integration, no controller, nothing to ship back): the ideal
    parallel task of the same kind of work as a run."""
    from inertial_dr.sim.plant import RigidBodyPlant
    from inertial_dr.sweep import _robot

    robot = _robot()
    m = robot.model
    d = m.createData()
    q = robot.neutral()
    v = np.zeros(m.nv)
    tau = pin.computeGeneralizedGravity(m, d, q).copy()
    RigidBodyPlant(robot).step(q, v, tau, 0.0003, n_ticks)
    return n_ticks


def _capacity_rate(workers: int, n_tasks: int, n_ticks: int) -> float:
    """Tasks per second of ``_plant_task`` on a fresh pool of ``workers`` processes."""
    from concurrent.futures import ProcessPoolExecutor

    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=workers) as pool:
        list(pool.map(_plant_task, [n_ticks] * n_tasks))
    return n_tasks / (time.perf_counter() - t0)


def bench_sweep_scaling(rep: Report) -> None:
    """Monte-Carlo runs per second on 1 and 2 worker processes. On a shared machine other
    jobs take CPU too, so the same rounds also measure the machine's own 2-over-1 capacity
    (the plant alone, as long as one run, through the same kind of pool)."""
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
            note=f"identical tables: {same}; cpus: {os.cpu_count()}, load average {os.getloadavg()[0]:.2f}")
    rep.add(sec, "machine capacity, same rounds: plant-only task, 2 / 1 workers", float(np.median(machine)), "×")
    rep.add(sec, "sweep scaling / machine capacity", float(np.median(scaling / machine)), "×")


# --------------------------------------------------------------------- 5. memory

_MEMORY_CHILD = """
import json, resource, sys, time
from inertial_dr.bench import bench_scenario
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
    return float(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
duration, log_every = float(sys.argv[1]), int(sys.argv[2])
robot = load_robot()
sc = bench_scenario(duration).with_(log_every=log_every)
simulate(sc.with_(duration_s=0.1), robot)
base = status_kb("VmRSS")
t0 = time.perf_counter()
res = simulate(sc, robot)
wall = time.perf_counter() - t0
peak = status_kb("VmHWM")
print(json.dumps({"baseline_mb": base / 1024, "peak_mb": peak / 1024, "wall_s": wall, "samples": len(res)}))
"""


def memory_run(duration_s: float, log_every: int) -> dict:
    """Peak resident memory (VmHWM) of one run in a fresh child process."""
    out = subprocess.run([sys.executable, "-c", _MEMORY_CHILD, str(duration_s), str(log_every)],
                         capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise RuntimeError(f"memory child failed: {out.stderr.strip()[-500:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_memory(rep: Report) -> None:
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


# ----------------------------------------------------------------------- driver


def run(quick: bool = False, json_path: str | Path | None = None, sections=None) -> Report:
    """Run the benchmark, print the table, write the JSON (atomically) if asked."""
    rep = Report(quick=quick)
    robot = load_robot()
    print(f"inertial-dr bench ({'quick' if quick else 'full'}); {os.cpu_count()} CPUs, load average "
          f"{os.getloadavg()[0]:.2f}; ratios are medians over interleaved rounds")
    all_sections = {
        "inverses": lambda: bench_inverses(rep, robot),
        "closed_loop": lambda: bench_closed_loop(rep, robot),
        "rtb": lambda: bench_rtb(rep, robot),
        "mujoco": lambda: bench_mujoco(rep, robot),
        "stability": lambda: bench_stability(rep, robot),
        "sweep": lambda: bench_sweep_scaling(rep),
        "memory": lambda: bench_memory(rep),
    }
    for name in sections or all_sections:
        all_sections[name]()
    summary = [r for r in rep.rows if r.key in TARGETS]
    print("\nTargets")
    for r in summary:
        print(_format_row(r))
    print(f"\nbench took {time.time() - rep.started:.0f} s")
    if json_path is not None:
        atomic_write_text(json_path, json.dumps(rep.to_json(), indent=1, allow_nan=True, default=str) + "\n")
        print(f"wrote {json_path}")
    return rep


SECTIONS = ("inverses", "closed_loop", "rtb", "mujoco", "stability", "sweep", "memory")

"""Section 1, Table 2.2 on this machine: one ᵏJ⁻¹_{3,E}, ᵏJ†_{3,E}, ᵏJ‡_{3,E} in frames 6 and 0,
and a batch of configurations [jpinv_over_jddag_*, jddag_over_jinv_*].

Each method is its best implementation here (numpy and compiled candidates); the inputs are the
Jacobians each method needs (Pinocchio's ᵏJ_{3,E} for J⁻¹ and J†; ⁶J_{3,9}, ⁶p_{9,E}, ⁶ₖR for J‡
and the block inverse), computed once beforehand.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from inertial_dr.bench.report import Report
from inertial_dr.control.laws import DEFAULT_SIGMA_MIN
from inertial_dr.core.timing import cycling, fastest, interleaved, median_ratio
from inertial_dr.inverses.fast import _as_float_array, approx_pseudo_inverse_3_E, frame_map_9_E, numba_available
from inertial_dr.inverses.reference import WRIST_BLOCK_TOL, approx_pseudo_inverse, pseudo_inverse
from inertial_dr.inverses.reference import pseudo_inverse_unchecked as pinv_numpy
from inertial_dr.robots import Robot, load_robot

SIGMA_MIN = DEFAULT_SIGMA_MIN  # the report's threshold (Section 2.4)
#: The report's Table 2.2 (MVME 147, C), ms per call: frame → (J⁻¹, J†, J‡).
REPORT_TABLE_2_2_MS = {"0": (1.31, 25.31, 6.38), "6": (0.88, 24.98, 5.98)}
SINGLE_CONFIGS = 100  # single calls cycle through this many configurations
_F64 = np.dtype(np.float64)


@dataclass(frozen=True)
class InverseInputs:
    """What each method needs, for n configurations (arrays with a leading axis n)."""

    q: np.ndarray
    J_3_E_in: dict  # frame "0"/"6" → (n, 6, 6)
    J_3_9_in_6: np.ndarray
    p_9_E_in_6: np.ndarray
    R_6_k: dict  # frame → (n, 3, 3)


def inverse_inputs(robot: Robot, n: int, seed: int = 22) -> InverseInputs:
    """Jacobians at ``n`` random configurations, from Pinocchio directly (fast enough for 1e5).

    Parameters
    ----------
    robot : Robot
        The cart + PUMA (frames 6, 9 and E).
    n : int
        Number of configurations, uniform within the joint limits.
    seed : int
        Seed of the configurations.

    Returns
    -------
    InverseInputs
        ᵏJ_{3,E} for k = 0, 6 and ⁶J_{3,9}, ⁶p_{9,E}, ⁶ₖR, each with a leading axis n.
    """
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


def _jddag_reference(J96, p, R, sigma_min: float):
    """The reference path: approx_pseudo_inverse then the frame change (as inverse_jacobian_3_E)."""
    return approx_pseudo_inverse(J96, sigma_min) @ frame_map_9_E(p, R)


def _competitors(inp: InverseInputs, k: str, single: bool):
    """name → (method, callable) for frame k. Batch: one call over all configurations.
    Single: each call takes the next of SINGLE_CONFIGS configurations (so a mix of regular,
    singular-region and fallback cases, as a controller meets them)."""
    s = SIGMA_MIN
    c = {
        "J⁻¹ np.linalg.inv": ("inv", lambda JE, J96, p, R: np.linalg.inv(JE)),
        "J† numpy SVD (lean)": ("pinv", lambda JE, J96, p, R: pinv_numpy(JE, s)),
        "J† inertial_dr.pseudo_inverse": ("pinv_info", lambda JE, J96, p, R: pseudo_inverse(JE, s)),
        "J‡ reference (approx_pseudo_inverse)": ("jddag_info", lambda JE, J96, p, R: _jddag_reference(J96, p, R, s)),
        "J‡ fast, numpy backend": (
            "jddag", lambda JE, J96, p, R: approx_pseudo_inverse_3_E(J96, p, R, s, backend="numpy")),
    }
    if single:
        c["J† np.linalg.pinv (stand-in, relative cutoff)"] = ("pinv_info", lambda JE, J96, p, R: np.linalg.pinv(JE))
    if numba_available():
        from inertial_dr.bench import _kernels as bk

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
    return {name: (m, cycling(f, items)) for name, (m, f) in c.items()}


def _block_inverse_3_E(J96, p, R):
    """ᵏJ⁻¹_{3,E} by the block inverse, behind the same input checks as the fast J‡'s
    single-call path (so the ratio compares the kernels' work)."""
    from inertial_dr.bench import _kernels as bk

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
    """The compiled SVD pseudoinverse behind the same input checks as the fast J‡."""
    from inertial_dr.bench import _kernels as bk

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
    """Correctness of the fast J‡ over the batch, then every candidate timed, single and batch.

    Parameters
    ----------
    rep : Report
        Receives the rows.
    robot : Robot
        The cart + PUMA.
    """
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
    # The inputs agree with the library's own Jacobians.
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
            rep.add(sec, f"frame {k}, {mode}: reference J‡ / fast J‡", median_ratio(
                times, "J‡ reference (approx_pseudo_inverse)", best["jddag"]), "×")
    # Python's own call overhead, for scale: an empty call, the cycling wrapper every single
    # call above includes, and an np.empty((6, 6)).
    items = [(None,)] * SINGLE_CONFIGS
    times = interleaved({"noop": lambda: None, "cycle": cycling(lambda x: None, items),
                         "np.empty": lambda: np.empty((6, 6))}, 20000, rounds)
    rep.add(sec, "for scale: an empty Python call (lambda)", float(np.median(times["noop"])) * 1e6, "µs/call")
    rep.add(sec, "for scale: the configuration-cycling wrapper (in every single call)",
            float(np.median(times["cycle"])) * 1e6, "µs/call")
    rep.add(sec, "for scale: np.empty((6, 6))", float(np.median(times["np.empty"])) * 1e6, "µs/call")
    _bench_public(rep, inp, single_number, rounds)


def _bench_public(rep: Report, inp, number: int, rounds: int) -> None:
    """What a user calls: ``inertial_dr.approx_pseudo_inverse`` (one ⁶J_{3,9} or a batch) against
    numpy's ``pinv`` and ``inv`` on the same matrices, side by side."""
    import inertial_dr as idr

    sec = "Public functions: inertial_dr.approx_pseudo_inverse against numpy"
    print(f"\n{sec}")
    J = np.ascontiguousarray(inp.J_3_9_in_6)
    items = [(np.ascontiguousarray(J[i]),) for i in range(min(SINGLE_CONFIGS, len(J)))]
    single = interleaved({"np.linalg.pinv": cycling(lambda j: np.linalg.pinv(j), items),
                          "np.linalg.inv": cycling(lambda j: np.linalg.inv(j), items),
                          "approx_pseudo_inverse": cycling(lambda j: idr.approx_pseudo_inverse(j, SIGMA_MIN), items)},
                         number, rounds)
    batch = interleaved({"np.linalg.pinv": lambda: np.linalg.pinv(J),
                         "approx_pseudo_inverse": lambda: idr.approx_pseudo_inverse(J, SIGMA_MIN)}, 1, max(3, rounds // 2))
    for name, t in single.items():
        rep.add(sec, f"single: {name}", float(np.median(t)) * 1e6, "µs/call")
    for name, t in batch.items():
        rep.add(sec, f"batch of {len(J)}: {name}", float(np.median(t)) / len(J) * 1e6, "µs/matrix")
    rep.add(sec, "single: pinv / approx_pseudo_inverse", median_ratio(single, "np.linalg.pinv", "approx_pseudo_inverse"),
            "×", key="public_jpinv_over_jddag_single")
    rep.add(sec, "batch: pinv / approx_pseudo_inverse", median_ratio(batch, "np.linalg.pinv", "approx_pseudo_inverse"),
            "×", key="public_jpinv_over_jddag_batch")
    rep.add(sec, "single: approx_pseudo_inverse / inv", median_ratio(single, "approx_pseudo_inverse", "np.linalg.inv"),
            "×", key="public_jddag_over_jinv_single")

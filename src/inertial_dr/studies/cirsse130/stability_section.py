"""The stability section of REPORT.md, written from the files the ``stability`` command saved."""

from __future__ import annotations

import json
import math
from pathlib import Path

from inertial_dr.core.errors import ConfigurationError

#: The figures the ``stability`` command draws, with their REPORT.md captions.
FIGURES = {
    "stability_lambda_plane.png": "Figure 3.2: eigenvalues of M_k (pan 30°, K_c = I) in the stable disc |λ − 1| ≤ 1",
    "stability_kinematic.png": "kinematic (perfect-servo) map: spectral radius of I − M_k over (δ, k_c), analytic 2 cos δ",
    "stability_dynamic.png": "full sampled-data loop (lifted, exact multi-rate) over (δ, k_c), kinematic boundary dashed",
    "stability_servo_gain.png": "full loop over (servo gain scale, k_c) at δ = 15° and 45°",
    "stability_validation.png": "nonlinear simulations (o converged, x not) over both predicted boundaries",
}


def _fmt_range(r) -> str:
    return f"[{r[0]:.3g}, {r[1]:.3g}]" if len(r) == 2 else "none"


def report_section(out_dir) -> str:
    """Markdown for REPORT.md from the files the ``stability`` command wrote in ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        Folder holding ``stability_summary.json`` and, optionally, the figures of [`FIGURES`][inertial_dr.studies.cirsse130.stability_section.FIGURES].

    Returns
    -------
    str
        The section's markdown; a figure is linked only if its file exists.

    Raises
    ------
    ConfigurationError
        If ``out_dir`` holds no stability summary.
    """
    out = Path(out_dir)
    path = out / "stability_summary.json"
    if not path.is_file():
        raise ConfigurationError(f"no stability results in {out} (run `inertial-dr stability --out {out}` first)")
    s = json.loads(path.read_text())
    kb, db, cause = s["kinematic_boundary_deg_at_Kc_I"], s["dynamic_boundary_deg_at_Kc_I"], s["dynamic_boundary_cause"]
    bg = s["dynamic_pan_boundary_deg_at_Kc_I_by_servo_gain"]
    lo, hi = (s["dynamic_stable_kc_range_at_delta0"] + [math.nan, math.nan])[:2]
    sc = s["single_rate_cost"]
    pd = s["dynamic_pan_boundary_deg_at_Kc_I_without_integral"]
    lines = [
        "## Stability (Sections 3.2–3.4)",
        "",
        f"Nominal pose θ = {s['nominal_theta_deg']}°, η0 = {s['eta0']}, σ_min = {s['sigma_min']}. "
        "Kinematic loop: perfect servo (Eq. 3.7), spectral radius of I − M_k. Full loop: the 9-DOF plant, "
        "PID servos, end-point sensor and J‡ law with their own periods, linearised about the equilibrium "
        "with the platform held at η0 + δ, lifted exactly over the hyperperiod "
        f"({s['hyperperiod_s']:.3f} s = lcm of 4.5, 3.6 and 5.1 ms).",
        "",
        "| K_c = I | pan, δ > 0 | pan, δ < 0 | tilt, δ > 0 | tilt, δ < 0 |",
        "|---|---|---|---|---|",
        f"| kinematic boundary (report: 60°) | {kb['pan']:.3f}° | {kb['pan']:.3f}° | {kb['tilt']:.3f}° | {kb['tilt']:.3f}° |",
        f"| full loop: first loss of asymptotic stability | {db['pan+']:.2f}° | {db['pan-']:.2f}° | "
        f"{db['tilt+']:.2f}° | {db['tilt-']:.2f}° |",
        f"| cause | {cause['pan+']} | {cause['pan-']} | {cause['tilt+']} | {cause['tilt-']} |",
        "",
        "Full-loop pan boundary at K_c = I against the arm servo gain scale (Kp, Ki, Kd together): "
        + ", ".join(f"×{g}: {v:.1f}°" for g, v in bg.items())
        + (f"; without the servo's integral action: {pd:.1f}°. " if pd is not None else ". ")
        + f"At δ = 0 the full loop is stable from the grid's smallest k_c = {lo:.3g} up to k_c = {hi:.3g} "
        "(perfect servo: 0 < k_c < 2).",
        "",
        "Single-rate approximation (every block at the servo period 4.5 ms, python-control `interconnect`): "
        f"pan boundary at K_c = I {sc['pan_boundary_deg_at_Kc_I']:.2f}° (exact: {db['pan+']:.2f}°), stable "
        f"k_c range at δ = 0 {_fmt_range(sc['stable_kc_range_at_delta0'])} (exact: {_fmt_range([lo, hi])}); "
        f"up to {sc['max_abs_radius_difference']:.3g} off in radius per J‡ period, "
        f"{sc['classification_disagreement_percent']:.1f} % of the grid points classified differently.",
    ]
    if "validation" in s:
        v = s["validation"]
        a = v["agreement_percent"]
        lines += [
            "",
            f"Validation: {v['runs']} nonlinear runs ({v['duration_s']:g} s, offset ramped in over {v['ramp_s']:g} s); "
            f"{v['rule']}. Agreement with the prediction: full loop {a['dynamic']:.0f} % "
            f"(pan {a['dynamic_pan']:.0f} %, tilt {a['dynamic_tilt']:.0f} %), kinematic {a['kinematic']:.0f} % "
            f"(pan {a['kinematic_pan']:.0f} %, tilt {a['kinematic_tilt']:.0f} %).",
        ]
        miss = v.get("dynamic_mismatches", [])
        if miss:
            lines.append("Full-loop mispredictions: " + "; ".join(
                f"{m['axis']} {m['delta_deg']:g}°, k_c = {m['kc']:g} (predicted "
                f"{'stable' if m['predicted_stable'] else 'unstable'}, {m['outcome']})" for m in miss) + ".")
    lines.append("")
    for name, caption in FIGURES.items():
        if (out / name).is_file():
            lines += [f"![{caption}]({name})", ""]
    return "\n".join(lines)

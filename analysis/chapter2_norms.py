"""Figures 2.2–2.4 of the report: ‖J†‖₂, ‖J‡‖₂ and ‖J⁻¹‖₂ of ⁶J_{3,9} through each PUMA
singularity, written as PNGs, and the widths of the singular wells beside the report's claims.

    python analysis/chapter2_norms.py [--out out/chapter2] [--sigma-min 0.1]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from inertial_dr.studies.cirsse130.chapter2 import FIGURES, REPORT_HALF_WIDTH_DEG, chapter2_sweeps
from inertial_dr.viz.plots import save_figure as save
from inertial_dr.viz.plots.chapter2 import norm_sweep_figure


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/chapter2", help="output folder (default: out/chapter2)")
    parser.add_argument("--sigma-min", type=float, default=0.1, help="singular value threshold (default 0.1)")
    parser.add_argument("--half-width-deg", type=float, default=40.0, help="sweep half-width (default 40)")
    parser.add_argument("--points", type=int, default=1601, help="samples per sweep (default 1601)")
    args = parser.parse_args(argv)

    sweeps = chapter2_sweeps(sigma_min=args.sigma_min, half_width_deg=args.half_width_deg, n=args.points)
    out = Path(args.out)
    print(f"singular wells at sigma_min = {args.sigma_min:g} (full widths; Section 5.4 quotes half-widths):")
    print(f"  {'singularity':20s} {'joint':>5s} {'at (deg)':>9s} {'J‡ well':>9s} {'J† well':>9s} {'report':>9s}")
    for kind, s in sweeps.items():
        path = save(norm_sweep_figure(s, FIGURES[kind]), out / f"figure_{FIGURES[kind].replace('.', '_')}_{kind}.png")
        report = f"±{REPORT_HALF_WIDTH_DEG[kind]:g}°"
        print(
            f"  {kind:20s} {'q' + str(s.joint):>5s} {s.singular_angle_deg:9.3f} {s.well_width_deg:8.2f}° "
            f"{s.well_width_pinv_deg:8.2f}° {report:>9s}   -> {path}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

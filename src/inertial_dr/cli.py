"""The ``inertial-dr`` command."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from .errors import InertialDRError


def _cmd_summary(args) -> int:
    from . import kinematics as K
    from .inverses import approx_pseudo_inverse, pseudo_inverse
    from .model import load_robot

    robot = load_robot(args.urdf)
    m = robot.model
    print(f"model: {robot.urdf_path}")
    print(f"  {m.nq} joints; platform {robot.platform_joints}; arm {robot.arm_joints}")
    print(f"  total mass {sum(i.mass for i in m.inertias):.2f} kg")
    if not robot.is_cart_puma:
        return 0
    q = np.zeros(9) if args.q_deg is None else np.radians(np.asarray(args.q_deg, dtype=float))
    q = robot.check_q(q, "--q-deg")
    T = K.frame_pose(robot, q, "E")
    J = K.jacobian(robot, q, "3", "9", "6")
    print(f"configuration q (deg, track in m for q1): {np.round(np.r_[q[0], np.degrees(q[1:])], 3)}")
    print(f"  T_0_E position (m): {np.round(T[:3, 3], 5)}")
    print(f"  det 6J_3,9 = {np.linalg.det(J):.6g} (closed form {K.det_closed_form(q):.6g})")
    for name, value in K.singularity_factors(q).items():
        print(f"  singularity factor {name:20s} {value:+.5f}")
    print(f"  manipulability {K.manipulability(J):.5g}, condition number {K.condition_number(J):.5g}")
    for sigma_min in (0.0, 0.1):
        n_dag = np.linalg.norm(pseudo_inverse(J, sigma_min), 2)
        n_ddag = np.linalg.norm(approx_pseudo_inverse(J, sigma_min), 2)
        print(f"  sigma_min={sigma_min}: |J†|2 = {n_dag:.4g}, |J‡|2 = {n_ddag:.4g}")
    print("singular configurations (Eq. 2.11-2.13, n = 0):")
    for kind in K.SINGULARITIES:
        angle = K.singular_angle(kind, q)
        joint = K.SINGULAR_JOINT[kind] + 4
        print(f"  {kind:20s} q{joint} = {math.degrees(angle):+.3f} deg")
    return 0


def _cmd_urdf(args) -> int:
    from .mdh import generate_urdf

    text = generate_urdf()
    if args.check:
        on_disk = Path(args.out).read_text() if Path(args.out).is_file() else ""
        if on_disk != text:
            print(f"{args.out} differs from the generator's output", file=sys.stderr)
            return 1
        print(f"{args.out} is up to date")
        return 0
    from .files import atomic_write_text

    atomic_write_text(Path(args.out), text)
    print(f"wrote {args.out}")
    return 0


def _cmd_reproduce(args) -> int:
    from .report import reproduce

    sections = []
    if not args.no_stability:
        try:
            from .stability import report_section
        except ImportError:  # the stability module is optional for a partial install
            report_section = None
        if report_section is not None:
            sections.append(report_section)
    rep = reproduce(args.out, cases=args.cases, progress=not args.quiet, probe_limit=not args.no_limit,
                    extra_sections=sections)
    print(f"wrote {rep.out_dir / 'REPORT.md'}, {rep.out_dir / 'metrics.csv'} and {len(rep.figures)} figures")
    return 0


def _cmd_simulate(args) -> int:
    from . import experiments as X
    from .simulate import simulate

    overrides = {}
    if args.duration is not None:
        overrides["duration_s"] = args.duration
    if args.kc is not None:
        overrides["Kc"] = args.kc
    scenario = X.scenario(args.case, rejection=not args.no_rejection, **overrides)
    result = simulate(scenario, progress=not args.quiet)
    e = result.error
    print(f"{scenario.name}: {len(result)} samples over {result.t[-1]:.3f} s")
    print(f"  max |error| X {abs(e[:, 0]).max() * 100:.4g} cm, Y {abs(e[:, 1]).max() * 100:.4g} cm, "
          f"Z {abs(e[:, 2]).max() * 100:.4g} cm, phi_e {math.degrees(e[:, 3].max()):.4g} deg")
    if args.save:
        print(f"saved {result.save(args.save)}")
    return 0


def add_scenario_arguments(p: argparse.ArgumentParser) -> None:
    """The options that pick a Chapter 5 case (shared by `simulate` and `view`)."""
    from .experiments import chapter5_cases

    p.add_argument("--case", default="sine_10deg_16s", choices=list(chapter5_cases()),
                   help="a Chapter 5 experiment (default: sine_10deg_16s)")
    p.add_argument("--no-rejection", action="store_true", help="arm holds its initial setpoint (J‡ law off)")
    p.add_argument("--duration", type=float, default=None, help="override the run length (s)")
    p.add_argument("--kc", type=float, default=None, help="scalar gain k_c (K_c = k_c I; default 1)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="inertial-dr",
        description="Inertial-space disturbance rejection for a PUMA 560 on a platform cart (CIRSSE #130).",
    )
    sub = parser.add_subparsers(dest="command")

    p = sub.add_parser("summary", help="model summary and the Chapter 2 analysis at one configuration")
    p.add_argument("--urdf", default=None, help="URDF file (default: the bundled cart + PUMA)")
    p.add_argument("--q-deg", nargs=9, default=None, metavar="Q", help="configuration (q1 in m, others in deg)")
    p.set_defaults(func=_cmd_summary)

    p = sub.add_parser("reproduce", help="run the report's Chapter 5 experiments; write REPORT.md, metrics.csv, figures")
    p.add_argument("--out", default="out/reproduce", help="output folder (default: out/reproduce)")
    p.add_argument("--cases", nargs="+", default=None, help="only these Chapter 5 cases")
    p.add_argument("--no-limit", action="store_true", help="skip the step probes of the stability limit")
    p.add_argument("--no-stability", action="store_true", help="leave the stability analysis out of REPORT.md")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("simulate", help="run one closed-loop case and print its errors")
    add_scenario_arguments(p)
    p.add_argument("--save", default=None, help="save the run as .npz (atomic)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("urdf", help="regenerate urdf/cart_puma.urdf from Table 2.1 and the AKB data")
    p.add_argument("--out", default="urdf/cart_puma.urdf")
    p.add_argument("--check", action="store_true", help="only check that the file is up to date")
    p.set_defaults(func=_cmd_urdf)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:  # the main job
        args = parser.parse_args(["reproduce"])
    try:
        return args.func(args)
    except InertialDRError as exc:
        print(f"inertial-dr: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("inertial-dr: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

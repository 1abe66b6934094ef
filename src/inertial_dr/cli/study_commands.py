"""The ``inertial-dr`` commands of the report's study: the model summary, the main job, the
calibration, stability, the law comparison and the URDF."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from inertial_dr.control.laws import DEFAULT_SIGMA_MIN

#: The file calibrate writes into its --out folder, and urdf's first file.
CALIBRATION_FILE = "calibration.json"
URDF_FILE = "cart_puma.urdf"
from inertial_dr.cli.options import (add_case_argument, add_deprecated_option, add_integrator_argument,
                                     add_law_argument, add_out_argument,
                                     add_robot_argument, add_robot_law_arguments, add_servo_inertia_argument, file_path,
                                     law_from_args, out_file, say_servo_inertia)


def add_commands(sub) -> None:
    """Add the ``summary``, ``reproduce``, ``calibrate``, ``stability``, ``compare`` and ``urdf``
    subcommands to ``sub`` (the parser's subparsers)."""
    p = sub.add_parser("summary", help="model summary and the Chapter 2 analysis at one configuration",
                       description="The model's joints and mass, and at one configuration: the end-effector pose, "
                                   "det J, the singularity factors (Eq. 2.11-2.13) and the norms of J† and J‡.",
                       epilog="example: inertial-dr summary --q-deg 0 0 0 0 -45 180 0 45 0")
    add_robot_argument(p, carried="(the Chapter 2 analysis needs the report's frames: cart_puma)")
    add_deprecated_option(p, "--urdf", "--robot", type=file_path)
    p.add_argument("--q-deg", nargs=9, type=float, default=None, metavar="Q",
                   help="configuration (q1 in m, others in deg; default: the nominal pose)")
    p.set_defaults(func=_cmd_summary)

    p = sub.add_parser("reproduce", help="run the report's Chapter 5 experiments; write REPORT.md, metrics.csv, figures",
                       description="Run the Chapter 5 experiments of CIRSSE #130 with and without rejection, the "
                                   "singularity sweeps, Table 2.2 timings and the stability analysis; write REPORT.md "
                                   "(ours beside the report's numbers), metrics.csv and the figures.",
                       epilog="example: inertial-dr reproduce --case step_10deg,sine_10deg_16s --out out/quick")
    add_out_argument(p, "reproduce")
    from inertial_dr.studies.cirsse130.cases import chapter5_cases

    add_case_argument(p, chapter5_cases(), many=True, deprecated="--cases",
                      help="only these Chapter 5 cases: " + ", ".join(chapter5_cases()))
    p.add_argument("--plant", default="testbed", choices=["testbed", "ideal"],
                   help="the plant model: testbed (the calibrated testbed configuration; the default) or ideal "
                        "(rigid bodies, exact sensor)")
    p.add_argument("--no-ablation", action="store_true",
                   help="testbed: skip the runs with each effect switched off, the large-signal and random-reading "
                        "runs and the held-out rows' 90 %% intervals (a quick run)")
    p.add_argument("--no-limit", action="store_true", help="skip the step probes of the stability limit")
    p.add_argument("--no-stability", action="store_true", help="leave the stability analysis out of REPORT.md")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_integrator_argument(p, own="event_rk4 on the ideal plant, the calibration's semi_implicit_euler on the testbed")
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("calibrate", help="fit the testbed's parameters on Tables 5.1 and 5.4; store them with their residuals",
                       description="Fit the testbed configuration's calibrated parameters (each inside its physical "
                                   "range) on the training set, Tables 5.1 (10° step) and 5.4 (16 s sine), by seeded "
                                   "differential evolution; write the result, its residuals and the ranges as JSON "
                                   "(--store: over the stored calibration that `reproduce` loads).",
                       epilog="example: inertial-dr calibrate --workers 2 --out out/calibrate")
    p.add_argument("--seed", type=int, default=130, help="seed of the fit (default 130)")
    p.add_argument("--maxiter", type=int, default=None, help="generations (default: the stored calibration's budget)")
    p.add_argument("--popsize", type=int, default=None, help="members per parameter (default: the stored budget)")
    p.add_argument("--workers", type=int, default=2, help="processes (default 2; the result does not depend on it)")
    where = p.add_mutually_exclusive_group()
    add_out_argument(where, "calibrate", file_name=CALIBRATION_FILE)
    where.add_argument("--store", action="store_true",
                       help="replace the stored calibration (the package's testbed_calibration.json) instead")
    p.set_defaults(func=_cmd_calibrate)

    p = sub.add_parser("stability", help="stability maps of the kinematic and the full loop (Sections 3.2-3.4)",
                       description="Stability of the kinematic loop (Section 3.2) and of the full sampled-data loop "
                                   "over the disturbance offset and k_c, checked by nonlinear simulation; writes CSVs, "
                                   "a JSON summary and figures.",
                       epilog="example: inertial-dr stability --quick --out out/stability")
    add_out_argument(p, "stability")
    p.add_argument("--quick", action="store_true", help="coarse grids and few simulations (about 10 s)")
    p.add_argument("--no-sim", action="store_true", help="skip the validation by nonlinear simulation")
    add_robot_law_arguments(p, with_none=False)
    add_servo_inertia_argument(p)
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.set_defaults(func=_cmd_stability)

    from inertial_dr.studies.compare import DEFAULT_LAWS
    from inertial_dr.studies.compare_cases import compare_cases

    p = sub.add_parser("compare", help="every kinematic law, servo and sensor variant on the same cases; COMPARE.md + compare.csv",
                       description="Run every kinematic law (and the servo and sensor variants on the default law) "
                                   "on the report's Chapter 5 cases, the singular sweeps, a joint-limit case and "
                                   "pan steps of 40-60 deg; write DIR/COMPARE.md and DIR/compare.csv.",
                       epilog="example: inertial-dr compare --law jddag,dls,qp --quick --out out/compare")
    add_robot_argument(p)
    add_law_argument(p, many=True, with_none=False, with_auto=False, default=None, deprecated="--laws",
                     help=f"laws to compare (default: {','.join(DEFAULT_LAWS)})")
    add_case_argument(p, compare_cases(), many=True, deprecated="--cases", help="only these cases")
    add_out_argument(p, "compare")
    p.add_argument("--quick", action="store_true", help="1.5 s runs and coarse sweeps (numbers are not the report's cases)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser("urdf", help="regenerate urdf/cart_puma.urdf (+ .srdf, cart.urdf) from Table 2.1 and the AKB data",
                       description="Write the cart + PUMA URDF generated from the report's Table 2.1 (modified DH) "
                                   "and the Armstrong-Khatib-Burdick inertial data, or check the file is up to date.",
                       epilog="example: inertial-dr urdf --check")
    add_out_argument(p, "urdf", file_name=URDF_FILE, default="urdf")  # the repository's own folder
    p.add_argument("--check", action="store_true", help="only check that the file is up to date")
    p.set_defaults(func=_cmd_urdf)



def _cmd_summary(args) -> int:
    from inertial_dr import kinematics as K
    from inertial_dr.core.errors import ConfigurationError
    from inertial_dr.studies.cirsse130 import closed_forms as CF
    from inertial_dr.inverses import approx_pseudo_inverse, pseudo_inverse
    from inertial_dr.robots import load_robot

    robot = load_robot(args.robot)
    m = robot.model
    print(f"model: {robot.source}")
    print(f"  {m.nq} joints; platform {robot.base_joints}; arm {robot.arm_joints}")
    print(f"  total mass {sum(i.mass for i in m.inertias):.2f} kg")
    if not all(f in robot.frames for f in ("3", "6", "9", "E")):
        return 0
    if args.q_deg is None:  # the nominal pose of the reproduction
        from inertial_dr.studies.cirsse130.cart_puma import NOMINAL_ETA0, NOMINAL_THETA_DEG

        q = np.r_[NOMINAL_ETA0, np.radians(NOMINAL_THETA_DEG)]
    else:
        q = np.asarray(args.q_deg, dtype=float)
        q = np.r_[q[:1], np.radians(q[1:])]  # q1 is the track, in m
    q = robot.check_q(q, "--q-deg")
    outside = np.flatnonzero((q < robot.lower_limits) | (q > robot.upper_limits))
    if outside.size:  # huge angles would give numbers, but meaningless ones
        j = outside[0]
        unit, scale = ("m", 1.0) if j == 0 else ("deg", 180.0 / math.pi)
        raise ConfigurationError(
            f"--q-deg: q{j + 1} = {q[j] * scale:.6g} {unit} is outside its joint limits "
            f"[{robot.lower_limits[j] * scale:.6g}, {robot.upper_limits[j] * scale:.6g}] {unit}")
    T = K.frame_pose(robot, q, "E")
    J = K.jacobian(robot, q, "3", "9", "6")
    print(f"configuration q (deg, track in m for q1): {np.round(np.r_[q[0], np.degrees(q[1:])], 3)}")
    print(f"  T_0_E position (m): {np.round(T[:3, 3], 5)}")
    print(f"  det 6J_3,9 = {np.linalg.det(J):.6g} (closed form {CF.det_closed_form(q):.6g})")
    for name, value in CF.singularity_factors(q).items():
        print(f"  singularity factor {name:20s} {value:+.5f}")
    print(f"  manipulability {K.manipulability(J):.5g}, condition number {K.condition_number(J):.5g}")
    for sigma_min in (0.0, DEFAULT_SIGMA_MIN):
        n_dag = np.linalg.norm(pseudo_inverse(J, sigma_min), 2)
        n_ddag = np.linalg.norm(approx_pseudo_inverse(J, sigma_min), 2)
        print(f"  sigma_min={sigma_min}: |J†|2 = {n_dag:.4g}, |J‡|2 = {n_ddag:.4g}")
    print("singular configurations (Eq. 2.11-2.13, n = 0):")
    for kind in CF.SINGULARITIES:
        angle = CF.singular_angle(kind, q)
        joint = CF.SINGULAR_JOINT[kind] + 4
        print(f"  {kind:20s} q{joint} = {math.degrees(angle):+.3f} deg")
    return 0


def _cmd_urdf(args) -> int:
    from inertial_dr.core.files import atomic_write_text
    from inertial_dr.studies.cirsse130.cart_puma import generate_cart_urdf, generate_srdf, generate_urdf

    urdf = out_file(args.out, URDF_FILE)
    files = {urdf: generate_urdf(), urdf.with_suffix(".srdf"): generate_srdf(), urdf.parent / "cart.urdf": generate_cart_urdf()}
    if args.check:
        stale = [p for p, text in files.items() if not p.is_file() or p.read_text() != text]
        for p in stale:
            print(f"{p} {'differs from' if p.is_file() else 'is missing; expected'} the generator's output",
                  file=sys.stderr)
        if not stale:
            print(f"{', '.join(map(str, files))} are up to date")
        return 1 if stale else 0
    for p, text in files.items():
        atomic_write_text(p, text)
        print(f"wrote {p}")
    return 0


def _cmd_reproduce(args) -> int:
    from inertial_dr.studies.cirsse130.report import reproduce

    # --plant: "testbed" is the calibrated testbed configuration, "ideal" the rigid-body model with a
    # perfect end-point sensor (tests/test_regression.py pins its numbers)
    sections = []
    testbed = args.plant == "testbed"
    if not args.quiet:  # the first screen: what runs, where it writes, about how long
        n_cases = f"{len(args.case)} of the 8" if args.case else "the 8"
        runs = ("on the testbed and the ideal plant" + (" (about 3 min)" if args.no_ablation else
                ", once per testbed effect switched off (about 3 min)" + ("" if args.case else ", and around the "
                "calibration for the held-out rows' intervals (2-3 min)"))) if testbed else "(about 20 s)"
        print(f"inertial-dr reproduce: CIRSSE #130 on the bundled cart + PUMA 560, plant {args.plant}\n"
              f"  {n_cases} Chapter 5 cases with and without rejection {runs}"
              + ("" if args.no_limit else ", the step-limit probes (about 20 s)")
              + ", the Chapter 2 sweeps and Table 2.2 timings (about 20 s)"
              + ("" if args.no_stability else ",\n  the stability maps and 70 validation runs (2-4 min on 2 cores)")
              + f"\n  writing {Path(args.out) / 'REPORT.md'}, metrics.csv, figures/ and the stability files", flush=True)
    if not args.no_stability:
        say = None if args.quiet else (lambda msg: print(f"  stability: {msg}", flush=True))
        # runs `stability` into the same folder unless a manifest proves its results are this run's
        sections.append(lambda out: stability_report_section(out, progress=say))
    rep = reproduce(args.out, cases=args.case, progress=not args.quiet, probe_limit=not args.no_limit,
                    extra_sections=sections, plant=args.plant, ablation=testbed and not args.no_ablation,
                    integrator=args.integrator)
    print(f"wrote {rep.out_dir / 'REPORT.md'}, {rep.out_dir / 'metrics.csv'} and {len(rep.figures)} figures")
    return 0


def _cmd_calibrate(args) -> int:
    from inertial_dr.core.checks import check_int
    from inertial_dr.core.files import check_writable, exclusive_lock
    from inertial_dr.studies.cirsse130 import calibrate as C

    out = C.default_path() if args.store else out_file(args.out, CALIBRATION_FILE)
    check_writable(out)
    maxiter = check_int(C.DEFAULT_MAXITER if args.maxiter is None else args.maxiter, "--maxiter", minimum=0)
    popsize = check_int(C.DEFAULT_POPSIZE if args.popsize is None else args.popsize, "--popsize", minimum=1)
    check_int(args.workers, "--workers", minimum=1)
    check_int(args.seed, "--seed", minimum=0)
    journal = Path(f"{out}.partial.jsonl")  # the evaluations as they finish; a rerun resumes from them
    with exclusive_lock(f"{out}.lock", "inertial-dr calibrate", out):  # one command per output at a time
        print(f"inertial-dr calibrate: {len(C.calibrated_names())} parameters on {', '.join(C.TRAINING_CASES)}, "
              f"seed {args.seed}, {maxiter} generations of {popsize * len(C.calibrated_names())} on {args.workers} "
              "processes (a few minutes)", flush=True)
        try:
            result = C.calibrate(seed=args.seed, maxiter=maxiter, popsize=popsize, workers=args.workers,
                                 journal=journal, resume=True)
        except C.CalibrationInterrupted as exc:
            print(f"inertial-dr: {exc}: rerun the same command to resume", file=sys.stderr)
            return 128 + exc.signum
        for name, value in result["parameters"].items():
            r = result["ranges"][name]
            print(f"  {name} = {value:.4g} {r['unit']}  (range [{r['low']:g}, {r['high']:g}])")
        resumed = f" ({result['evaluations_resumed']} from {journal})" if result["evaluations_resumed"] else ""
        print(f"loss {result['loss']:.4g} over {len(result['residuals'])} training rows, {result['evaluations']} "
              f"evaluations{resumed}, {result['wall_time_s']:.0f} s; wrote {C.save_calibration(result, out)}")
        journal.unlink(missing_ok=True)
    return 0


def _stability_outputs(out_dir, quick: bool = False, validate: bool = True, progress=None, reuse: bool = False,
                       scenario=None):
    """Run the stability analysis of ``scenario``'s robot and law (default: the report's) and write
    its CSVs, summary, figures and, last, ``stability_manifest.json`` into ``out_dir``.

    With ``reuse``, results already in ``out_dir`` are kept (and ``None`` returned) only if
    their manifest proves they came from the same package version, options, robot model and
    scenario, and that no file changed since; anything else is recomputed.
    """
    import inertial_dr
    from inertial_dr.core.files import file_digest, manifest_matches, write_manifest
    from inertial_dr.sim import Scenario, robot_for
    from inertial_dr.stability import analysis as stability
    from inertial_dr.viz.plots.stability import write_figures

    scenario = scenario or Scenario(duration_s=1.0)  # the analysis' default
    robot = robot_for(scenario)
    inputs = {"package": "inertial_dr", "version": inertial_dr.__version__, "analysis": "stability",
              "options": {"quick": bool(quick), "validate": bool(validate)},
              "robot_sha256": file_digest(robot.source) if robot.source else repr(robot.model),
              "scenario": scenario.describe()}
    manifest = Path(out_dir) / "stability_manifest.json"
    if reuse and manifest_matches(manifest, inputs):
        return None
    Path(out_dir).mkdir(parents=True, exist_ok=True)  # fail before a minute of analysis, not after
    manifest.unlink(missing_ok=True)  # the old results stop counting from now on
    results = stability.analyse(robot, scenario, quick=quick, validate=validate, progress=progress)
    paths = stability.save_results(results, out_dir) + write_figures(results, out_dir)
    write_manifest(manifest, inputs, paths)
    return results, paths + [manifest]


def stability_report_section(out_dir, progress=None) -> str:
    """REPORT.md section for ``reproduce``: reuses the analysis in ``out_dir`` only if its
    manifest matches this run's inputs, and computes (and draws) it otherwise."""
    from inertial_dr.studies.cirsse130.stability_section import report_section

    _stability_outputs(out_dir, progress=progress, reuse=True)
    return report_section(out_dir)


def _cmd_stability(args) -> int:
    from inertial_dr.sim.scenario import Scenario

    say = None if args.quiet else (lambda msg: print(f"  {msg}", flush=True))
    scenario = Scenario(duration_s=1.0, robot=args.robot, law=law_from_args(args), servo_inertia=args.servo_inertia)
    say_servo_inertia(scenario)
    results, paths = _stability_outputs(args.out, quick=args.quick, validate=not args.no_sim, progress=say,
                                        scenario=scenario)
    s = results.summary
    kb, db = s["kinematic_boundary_deg_at_Kc_I"], s["dynamic_boundary_deg_at_Kc_I"]
    print(f"kinematic boundary at K_c = I: pan {kb['pan']:.3f} deg, tilt {kb['tilt']:.3f} deg (report: 60 deg)")
    print("full loop at K_c = I loses asymptotic stability at: "
          + ", ".join(f"{k} {v:.2f} deg" for k, v in db.items()))
    if "validation" in s:
        a = s["validation"]["agreement_percent"]
        print(f"simulation agreement ({s['validation']['runs']} runs): full loop {a['dynamic']:.0f} %, "
              f"kinematic {a['kinematic']:.0f} %")
    print(f"wrote {len(paths)} files to {args.out} in {s['runtime_s']:.0f} s")
    return 0


def _cmd_compare(args) -> int:
    from inertial_dr.core.files import check_writable
    from inertial_dr.studies.compare import answers, compare, outputs, write

    for path in outputs(args.out):
        check_writable(path)  # before the runs, not after them
    say = None if args.quiet else (lambda msg: print(f"  {msg}", flush=True))
    comparison = compare(args.robot, laws=args.law, cases=args.case, quick=args.quick, progress=say)
    md, table = write(comparison, args.out)
    for line in answers(comparison):
        print(line)
    print(f"wrote {md} and {table}")
    return 0

"""Stability maps of Sections 3.2–3.4: the kinematic (perfect-servo) loop, the full linearised
sampled-data loop over (k_c, δ) and the servo gain scale, and their check against nonlinear
simulations. Same outputs as ``inertial-dr stability``.

    python analysis/stability_maps.py [--out out/stability] [--quick] [--no-sim]
"""

from __future__ import annotations

import argparse

from inertial_dr.cli import main as cli_main


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/stability", help="output folder (default: out/stability)")
    parser.add_argument("--quick", action="store_true", help="coarse grids and few simulations")
    parser.add_argument("--no-sim", action="store_true", help="skip the validation by simulation")
    args = parser.parse_args(argv)
    return cli_main(["stability", "--out", args.out] + ["--quick"] * args.quick + ["--no-sim"] * args.no_sim)


if __name__ == "__main__":
    raise SystemExit(main())

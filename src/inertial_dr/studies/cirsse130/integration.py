"""How far the default scheme moves the report's numbers: every Chapter 5 metric under the report's
semi-implicit Euler at its 0.3 ms tick, under Euler at half that tick, and under the default scheme
([`DEFAULT_INTEGRATOR`][inertial_dr.sim.integrators.DEFAULT_INTEGRATOR]).

Euler is of order 1, so Richardson's rule estimates its error at the tick as
2·|E(h) − E(h/2)|; the default scheme (error ~1e-12 rad, [`IntegrationError`][inertial_dr.sim.integration_error.IntegrationError])
must move each metric from E(h) by no more than that estimate. The estimate is itself exact only
to first order (E(h) = x + C·h + D·h² makes it C·h + 1.5·D·h² where the error is C·h + D·h²), so
a scheme that lands on the exact value moves by the estimate times 1 + O(h): each row gives the
ratio, and ``within`` allows ``RICHARDSON_SLACK`` for that term. Run it with::

    python -m inertial_dr.studies.cirsse130.integration --out out/integration

which writes ``integration.csv`` and ``INTEGRATION.md`` (about 3 min on the ideal plant).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from inertial_dr.core.csv_files import write_csv_text
from inertial_dr.core.files import atomic_write_text
from inertial_dr.sim.integrators import DEFAULT_INTEGRATOR
from inertial_dr.sim.schedule import Schedule
from inertial_dr.studies.cirsse130.report import COLUMNS, reproduce

#: Differences below this are rounding (the metrics are printed to 1e-12 relative).
ROUNDING = 1e-12
#: The Richardson estimate's own relative error allowed (its O(h) term; 1.6 % the largest seen).
RICHARDSON_SLACK = 0.02
FIELDS = COLUMNS[:5] + ("euler", "euler_half_tick", "euler_error_estimate", "default", "moved", "ratio", "within")


def integration_check(out_dir: str | Path, cases: list[str] | None = None) -> list[dict]:
    """The Chapter 5 metrics under the three integrations, and whether each moved within Euler's
    own error estimate.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Where ``integration.csv`` and ``INTEGRATION.md`` go (the reproductions' own files in
        sub-folders).
    cases : list of str, optional
        Some Chapter 5 cases (default all).

    Returns
    -------
    list of dict
        One row per metric: its key, the three values, the estimate, the move and ``within``.
    """
    out = Path(out_dir)
    plain = Schedule()
    half = plain.refined(2)

    def values(name, **fields):
        rep = reproduce(out / name, cases=cases, progress=False, probe_limit=False, singularities=False,
                        timings=False, **fields)
        return {tuple(r[c] for c in COLUMNS[:5]): float(r["value"]) for r in rep.rows if r["table"] != "2.2"}

    euler = values("euler", integrator="semi_implicit_euler")
    euler_half = values("euler_half_tick", integrator="semi_implicit_euler", schedule=half)
    default = values(DEFAULT_INTEGRATOR, integrator=DEFAULT_INTEGRATOR)
    rows = []
    for key, e in euler.items():
        estimate = 2.0 * abs(e - euler_half[key])
        moved = abs(default[key] - e)
        floor = ROUNDING * max(1.0, abs(e))
        rows.append(dict(zip(COLUMNS[:5], key)) | {
            "euler": e, "euler_half_tick": euler_half[key], "euler_error_estimate": estimate,
            "default": default[key], "moved": moved, "ratio": moved / estimate if estimate > floor else 0.0,
            "within": moved <= (1 + RICHARDSON_SLACK) * estimate + floor})
    _write(out, rows)
    return rows


def _write(out: Path, rows: list[dict]) -> None:
    lines = [",".join(FIELDS)] + [",".join(f"{r[k]:.12g}" if isinstance(r[k], float) else str(r[k]) for k in FIELDS)
                                  for r in rows]
    write_csv_text(out / "integration.csv", "\n".join(lines) + "\n")
    n_in = sum(r["within"] for r in rows)
    n_strict = sum(r["moved"] <= r["euler_error_estimate"] + ROUNDING * max(1.0, abs(r["euler"])) for r in rows)
    ratios = sorted(r["ratio"] for r in rows if r["ratio"] > 0)
    worst = max(rows, key=lambda r: r["ratio"])
    md = [f"# The default scheme ({DEFAULT_INTEGRATOR}) against the report's Euler", "",
          f"{n_in} of {len(rows)} Chapter 5 metrics moved from Euler at the 0.3 ms tick by no more than "
          f"Euler's own step-halving estimate, 2·|E(h) − E(h/2)|, times {1 + RICHARDSON_SLACK:g} (the estimate's own "
          f"O(h) term); {n_strict} by no more than the estimate itself. The ratio moved / estimate: median "
          f"{ratios[len(ratios) // 2]:.4f}, largest {worst['ratio']:.4f} ({worst['case']} {worst['axis']} "
          f"{worst['quantity']}, {worst['condition']}): the default lands where Richardson's extrapolation of "
          "Euler puts the exact value. Settling times move by whole samples (ratio 0.5 or 0).", "",
          "| case | axis | quantity | condition | Euler h | Euler h/2 | estimate | default | moved | ratio | within |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    md += [f"| {r['case']} | {r['axis']} | {r['quantity']} | {r['condition']} | {r['euler']:.6g} | "
           f"{r['euler_half_tick']:.6g} | {r['euler_error_estimate']:.3g} | {r['default']:.6g} | {r['moved']:.3g} | "
           f"{r['ratio']:.4f} | {'yes' if r['within'] else '**no**'} |" for r in rows]
    atomic_write_text(out / "INTEGRATION.md", "\n".join(md) + "\n")


def main(argv=None) -> int:
    """``python -m inertial_dr.studies.cirsse130.integration [--out DIR] [--cases ...]``.

    Parameters
    ----------
    argv : list of str, optional

    Returns
    -------
    int
        0 when every metric moved within the estimate, 1 otherwise.
    """
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="out/integration")
    p.add_argument("--cases", nargs="+", default=None)
    args = p.parse_args(argv)
    rows = integration_check(args.out, args.cases)
    print((Path(args.out) / "INTEGRATION.md").read_text().split("\n\n")[1])
    return 0 if all(r["within"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())

"""The sweep's result: [`SweepTable`][inertial_dr.sweep.table.SweepTable], one row per scenario, and its text, CSV, JSON
and pandas outputs."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from inertial_dr.core.tables import dataframe
from inertial_dr.core.files import atomic_write_text
from inertial_dr.core.csv_files import write_csv_text
from inertial_dr.core.provenance import provenance

AXES = ("X", "Y", "Z", "phi")
STATUSES = ("ok", "diverged", "error", "lost")


@dataclass(frozen=True, eq=False)
class SweepTable:
    """One row per scenario, in the order given. Failed runs have NaN metrics."""

    name: tuple[str, ...]
    params: tuple[dict, ...]
    status: np.ndarray  # "ok" | "diverged" | "error" | "lost" (its worker died, or the sweep stopped)
    message: tuple[str, ...]
    max_error: np.ndarray  # (n, 4): X, Y, Z (m), φ_e (rad)
    mse: np.ndarray  # (n, 4): m², rad²
    samples: np.ndarray  # logged samples per run
    wall_s: np.ndarray

    def __len__(self) -> int:
        return len(self.name)

    @property
    def ok(self) -> np.ndarray:
        return self.status == "ok"

    def failures(self) -> list[dict]:
        """The failed runs: name, status, message and parameters."""
        return [
            {"name": self.name[i], "status": str(self.status[i]), "message": self.message[i], "params": self.params[i]}
            for i in np.flatnonzero(~self.ok)
        ]

    def same_results(self, other: "SweepTable") -> bool:
        """Same scenarios, statuses and metrics (exactly; wall times aside)."""
        return (
            self.name == other.name
            and np.array_equal(self.status, other.status)
            and np.array_equal(self.max_error, other.max_error, equal_nan=True)
            and np.array_equal(self.mse, other.mse, equal_nan=True)
            and np.array_equal(self.samples, other.samples)
        )

    def rows(self) -> list[dict]:
        out = []
        for i in range(len(self)):
            out.append({
                "name": self.name[i], "status": str(self.status[i]), "message": self.message[i],
                "max_error": self.max_error[i].tolist(), "mse": self.mse[i].tolist(),
                "samples": int(self.samples[i]), "wall_s": float(self.wall_s[i]), "params": self.params[i],
            })
        return out

    def text(self) -> str:
        """A plain-text table in report units (cm, deg)."""
        head = f"{'run':46s} {'status':8s} " + " ".join(f"{'max ' + a:>9s}" for a in AXES) + " " + \
            " ".join(f"{'mse ' + a:>10s}" for a in AXES)
        units = f"{'':46s} {'':8s} " + " ".join(f"{u:>9s}" for u in ("cm", "cm", "cm", "deg")) + " " + \
            " ".join(f"{u:>10s}" for u in ("cm2", "cm2", "cm2", "deg2"))
        lines = [head, units]
        scale = np.array([100.0, 100.0, 100.0, 180.0 / math.pi])
        for i in range(len(self)):
            mx = self.max_error[i] * scale
            ms = self.mse[i] * scale**2
            lines.append(f"{self.name[i][:46]:46s} {self.status[i]:8s} " + " ".join(f"{x:9.4g}" for x in mx) + " " +
                         " ".join(f"{x:10.4g}" for x in ms))
        for f in self.failures():
            lines.append(f"  {f['status']}: {f['name']}: {f['message']}")
        return "\n".join(lines)

    def columns(self) -> dict[str, list]:
        """One column per field, one entry per run: name, status, message, the max error and
        the MSE per axis (SI units in the names), samples and wall time."""
        cols: dict[str, list] = {"name": list(self.name), "status": [str(s) for s in self.status],
                                 "message": list(self.message)}
        for what, arr, units in (("max_error", self.max_error, ("m", "m", "m", "rad")),
                                 ("mse", self.mse, ("m2", "m2", "m2", "rad2"))):
            for i, (axis, unit) in enumerate(zip(AXES, units)):
                cols[f"{what}_{axis}_{unit}"] = arr[:, i].tolist()
        cols["samples"] = self.samples.tolist()
        cols["wall_s"] = self.wall_s.tolist()
        return cols

    def to_dataframe(self):
        """The table as a pandas DataFrame ([`columns`][inertial_dr.sweep.table.SweepTable.columns]).

        Raises
        ------
        MissingDependencyError
            pandas is not installed (``pip install "inertial_dr[data]"``).
        """
        return dataframe(self.columns())

    def to_csv(self, path: str | Path) -> Path:
        """Write [`columns`][inertial_dr.sweep.table.SweepTable.columns] as a plain CSV (atomically), the header first; the
        provenance goes beside it in ``PATH.json`` ([`sidecar_path`][inertial_dr.core.csv_files.sidecar_path])."""
        cols = self.columns()
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(cols)
        writer.writerows(zip(*cols.values()))
        return write_csv_text(path, buf.getvalue(), provenance=provenance())

    def save_json(self, path: str | Path) -> Path:
        return atomic_write_text(path, json.dumps({"provenance": provenance(), "rows": self.rows()}, indent=1,
                                                  allow_nan=True) + "\n")

    @classmethod
    def from_rows(cls, rows: Sequence[dict]) -> "SweepTable":
        rows = list(rows)
        return cls(
            name=tuple(r["name"] for r in rows),
            params=tuple(r["params"] for r in rows),
            status=np.array([r["status"] for r in rows], dtype=object),
            message=tuple(r["message"] for r in rows),
            max_error=np.array([r["max_error"] for r in rows], dtype=float).reshape(len(rows), 4),
            mse=np.array([r["mse"] for r in rows], dtype=float).reshape(len(rows), 4),
            samples=np.array([r["samples"] for r in rows], dtype=int),
            wall_s=np.array([r["wall_s"] for r in rows], dtype=float),
        )

"""`inertial-dr seastate` across reruns and concurrent runs: an interrupted map resumes from its
journal in --out, and a second command writing into the same --out is refused at once."""

from __future__ import annotations

import csv
from concurrent.futures import ThreadPoolExecutor

from inertial_dr.cli import main
from inertial_dr.core.files import exclusive_lock
from inertial_dr.studies.seastate.cells import SeaStateSetup
from inertial_dr.sweep import read_journal
from inertial_dr.sweep.seastate import operability_map

#: SS of the issue: one short cell.
SS = ["seastate", "--robot", "cart_puma", "--law", "jddag", "--hs", "1", "--tp", "8", "--record", "1.5", "--records", "1",
      "--ramp", "0.5", "--frequencies", "20", "--workers", "1", "--quiet"]
SETUP = SeaStateSetup(record_s=1.5, records=1, ramp_s=0.5, n_frequencies=20)


def test_a_rerun_into_the_same_out_keeps_the_cells_its_journal_holds(tmp_path, capsys):
    out = tmp_path / "sea"
    journal = out / "seastate.partial.jsonl"
    with ThreadPoolExecutor(1) as pool:  # the first, interrupted run: its cell finished, the outputs not written
        operability_map("cart_puma", ["jddag"], [1.0], [8.0], [180.0], SETUP, executor=pool, progress=False,
                        journal=journal, resume=True)
    kept = read_journal(journal)[0]
    assert main([*SS, "--out", str(out)]) == 0
    with open(out / "metrics.csv") as f:
        row = next(csv.DictReader(line for line in f if not line.startswith("#")))
    assert row["status"] == "ok" and row["wall_s"] == f"{kept['wall_s']:.3g}"  # the journal's row, not a new run
    assert not journal.exists()


def test_a_second_command_into_the_same_out_is_refused_at_once(tmp_path, capsys):
    out = tmp_path / "sea"
    with exclusive_lock(out / "seastate.lock", "inertial-dr seastate"):  # the first command, still running
        assert main([*SS, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith(f"inertial-dr: error: {out} is in use by another inertial-dr seastate (pid ")
    assert not (out / "operability.csv").exists()

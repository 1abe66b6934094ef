"""The ideal plant's `inertial-dr reproduce` numbers, pinned: every Chapter 5 row of metrics.csv
equals the one saved before the toolkit redesign (tests/data/reproduce_ideal_metrics.csv) to 1e-9.
Table 2.2 rows are timings of this machine and are not compared."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from inertial_dr.studies.cirsse130.report import COLUMNS, reproduce

REFERENCE = Path(__file__).parent / "data" / "reproduce_ideal_metrics.csv"


def _rows(path):
    return {tuple(r[c] for c in COLUMNS[:5]): float(r["value"]) for r in csv.DictReader(open(path))}


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    rep = reproduce(out, progress=False, probe_limit=False, singularities=False, timings=False)
    return {tuple(r[c] for c in COLUMNS[:5]): float(r["value"]) for r in rep.rows}


def test_every_chapter5_row_matches_the_saved_reproduction_to_1e_9(reproduced):
    reference = {k: v for k, v in _rows(REFERENCE).items() if k[0] != "2.2"}
    assert len(reference) == 124 and set(reproduced) == set(reference)
    worst = max(abs(reproduced[k] - v) for k, v in reference.items())
    assert worst <= 1e-9, worst

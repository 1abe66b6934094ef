"""The ideal plant's `inertial-dr reproduce` numbers, pinned: every Chapter 5 row of metrics.csv
equals its saved reproduction to 1e-9, under each scheme that has one:

* the report's semi-implicit Euler at the 0.3 ms tick: tests/data/reproduce_ideal_metrics.csv,
  saved before the toolkit redesign and unchanged since;
* the default, event_rk4: tests/data/reproduce_ideal_metrics_event_rk4.csv (how far each value
  moved from Euler's, against Euler's own step-halving estimate:
  ``python -m inertial_dr.studies.cirsse130.integration``).

Table 2.2 rows are timings of this machine and are not compared."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from inertial_dr.sim.integrators import DEFAULT_INTEGRATOR
from inertial_dr.studies.cirsse130.report import COLUMNS, reproduce

DATA = Path(__file__).parent / "data"
REFERENCES = {"semi_implicit_euler": DATA / "reproduce_ideal_metrics.csv",
              "event_rk4": DATA / "reproduce_ideal_metrics_event_rk4.csv"}


def _rows(path):
    return {tuple(r[c] for c in COLUMNS[:5]): float(r["value"]) for r in csv.DictReader(open(path))}


@pytest.fixture(scope="module", params=sorted(REFERENCES))
def reproduced(request, tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    rep = reproduce(out, progress=False, probe_limit=False, singularities=False, timings=False,
                    integrator=request.param)
    return request.param, {tuple(r[c] for c in COLUMNS[:5]): float(r["value"]) for r in rep.rows}


def test_every_chapter5_row_matches_the_saved_reproduction_to_1e_9(reproduced):
    integrator, rows = reproduced
    reference = {k: v for k, v in _rows(REFERENCES[integrator]).items() if k[0] != "2.2"}
    assert len(reference) == 124 and set(rows) == set(reference)
    worst = max(abs(rows[k] - v) for k, v in reference.items())
    assert worst <= 1e-9, worst


def test_the_default_scheme_is_pinned():
    assert DEFAULT_INTEGRATOR in REFERENCES

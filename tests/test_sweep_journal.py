"""A sweep's journal across reruns: the finished rows of the same grid are kept and not run
again (also after a kill cut its last line short), another grid's journal is refused, and one
output folder is written by one command at a time."""

from __future__ import annotations

import json
import threading
from concurrent.futures import ThreadPoolExecutor

import pytest

from inertial_dr.core.errors import ConfigurationError
from inertial_dr.core.files import exclusive_lock
from inertial_dr.sweep import read_journal, run_one, sine_grid, sweep

CALLS: list[str] = []
_CALLS_LOCK = threading.Lock()


def _counted_run(scenario):
    """run_one, recording which scenarios were run (the sweeps here run in threads of this process)."""
    with _CALLS_LOCK:
        CALLS.append(scenario.name)
    return run_one(scenario)


def _sweep(scenarios, journal, **kw):
    CALLS.clear()
    with ThreadPoolExecutor(1) as pool:
        return sweep(scenarios, pool, progress=False, run=_counted_run, journal=journal, **kw)


def test_a_rerun_resumes_from_the_journal_and_runs_only_what_was_not_finished(tmp_path):
    scenarios = sine_grid(0.05, kc=[0.5, 1.0, 1.5, 2.0])
    journal = tmp_path / "j.jsonl"
    first = _sweep(scenarios, journal, resume=True)
    lines = journal.read_text().splitlines(keepends=True)
    header, rows = lines[0], lines[1:]
    assert "index" not in json.loads(header) and len(rows) == 4
    # as if the first run had been killed after two rows, in the middle of writing the third
    journal.write_text(header + rows[0] + rows[1] + rows[2][: len(rows[2]) // 2])
    kept = {r["index"]: r for r in read_journal(journal)}
    assert len(kept) == 2  # the two whole rows (rows land in the order they finish, not by index)

    second = _sweep(scenarios, journal, resume=True)
    rest = [s.name for i, s in enumerate(scenarios) if i not in kept]
    assert sorted(CALLS) == sorted(rest)  # the finished two are not run again
    assert [second.rows()[i]["wall_s"] for i in sorted(kept)] == [kept[i]["wall_s"] for i in sorted(kept)]
    assert second.same_results(first)
    assert sorted(r["index"] for r in read_journal(journal)) == [0, 1, 2, 3]  # no line lost to the cut

    _sweep(scenarios, journal, resume=True)
    assert CALLS == []  # everything was finished


def test_a_lost_row_in_the_journal_is_run_again(tmp_path):
    scenarios = sine_grid(0.05, kc=[0.5, 1.0])
    journal = tmp_path / "j.jsonl"
    _sweep(scenarios, journal, resume=True)
    header, *rows = journal.read_text().splitlines(keepends=True)
    by_index = {json.loads(r)["index"]: r for r in rows}  # rows land in the order they finish
    lost = {**json.loads(by_index[1]), "status": "lost", "message": "not finished: the sweep was interrupted by SIGINT"}
    journal.write_text(header + by_index[0] + json.dumps(lost) + "\n")
    table = _sweep(scenarios, journal, resume=True)
    assert CALLS == [scenarios[1].name] and list(table.status) == ["ok", "ok"]


def test_the_journal_of_another_grid_is_refused_in_one_line_and_left_alone(tmp_path):
    journal = tmp_path / "j.jsonl"
    _sweep(sine_grid(0.05, kc=[0.5, 1.0]), journal, resume=True)
    before = journal.read_text()
    with pytest.raises(ConfigurationError) as info:
        _sweep(sine_grid(0.05, kc=[0.5, 2.0]), journal, resume=True)
    assert str(info.value) == (f"{journal} is the journal of another grid (2 of its 2 runs finished); rerun that "
                               "grid to finish it, or remove the file to start this one")
    assert journal.read_text() == before and CALLS == []


def test_a_file_that_is_not_a_journal_is_refused(tmp_path):
    journal = tmp_path / "j.jsonl"
    journal.write_text('{"index": 0, "status": "ok"}\n')
    with pytest.raises(ConfigurationError, match="is not a sweep journal"):
        _sweep(sine_grid(0.05, kc=[0.5]), journal, resume=True)


def test_without_resume_the_journal_is_started_afresh(tmp_path):
    scenarios = sine_grid(0.05, kc=[0.5])
    journal = tmp_path / "j.jsonl"
    _sweep(scenarios, journal)
    _sweep(scenarios, journal)
    assert CALLS == [scenarios[0].name] and len(read_journal(journal)) == 1


def test_a_held_lock_refuses_a_second_holder_at_once_and_is_removed_after(tmp_path):
    lock = tmp_path / "out" / "x.lock"
    with exclusive_lock(lock, "inertial-dr seastate"):
        with pytest.raises(ConfigurationError) as info:
            with exclusive_lock(lock, "inertial-dr seastate"):
                pass
        message = str(info.value)
        assert message.startswith(f"{lock.parent} is in use by another inertial-dr seastate (pid ")
        assert message.endswith("); wait for it to finish, or write elsewhere")
    assert not lock.exists()
    with exclusive_lock(lock, "inertial-dr seastate"):  # free again
        assert lock.exists()


def test_a_second_sweep_command_into_the_same_out_is_refused_at_once(tmp_path, capsys):
    from inertial_dr.cli import main

    out = tmp_path / "sweep.json"
    with exclusive_lock(f"{out}.lock", "inertial-dr sweep", out):  # the first command, still running
        assert main(["sweep", "--duration", "0.05", "--workers", "1", "--quiet", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"inertial-dr: error: {out} is in use by another inertial-dr sweep (pid ")
    assert err.count("\n") == 1 and not out.exists()

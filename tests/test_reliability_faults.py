"""Fault tests, each bounded in time: killed parents, killed workers, lost Dask clusters,
SIGTERM during a save. Every wait polls with a deadline; nothing here times the code."""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import subprocess
import sys
import threading
import time
import types
from pathlib import Path

import pytest

from inertial_dr.sweep import SweepInterrupted, SweepTable, read_journal, run_one, sine_grid, stop_workers, sweep
from inertial_dr.sweep import workers as W

psutil = pytest.importorskip("psutil")  # comes with dask.distributed (the test extra)

SRC = Path(__file__).resolve().parents[1] / "src"
ENV = {**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}


def _until(condition, timeout_s: float, what: str, poll_s: float = 0.05):
    """Poll ``condition()`` until it is truthy; fail the test after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(poll_s)
    pytest.fail(f"timed out after {timeout_s} s waiting for {what}")


def _alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def _workers(pid: int) -> list[int]:
    """Live sweep worker processes under ``pid`` (spawned multiprocessing children)."""
    out = []
    for child in psutil.Process(pid).children(recursive=True):
        try:
            if "spawn_main" in " ".join(child.cmdline()) and child.status() != psutil.STATUS_ZOMBIE:
                out.append(child.pid)
        except psutil.NoSuchProcess:
            pass
    return out


def _cli(*args: str, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "inertial_dr.cli", *args], cwd=cwd, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


# ------------------------------------------------------------------ local pool


def test_sigkill_of_the_sweep_leaves_no_worker_behind(tmp_path):
    # runs of 600 s simulated take far longer than this test may
    proc = _cli("sweep", "--workers", "2", "--duration", "600", "--kc", "0.5", "1", "--quiet", cwd=tmp_path)
    try:
        workers = _until(lambda: len(_workers(proc.pid)) >= 2 and _workers(proc.pid), 20, "two workers")
        proc.send_signal(signal.SIGKILL)
        proc.wait(5)
        _until(lambda: not any(_alive(p) for p in workers), 10, "the orphaned workers to exit")
    finally:
        proc.kill()
        proc.communicate()


def test_sigterm_stops_the_pool_and_keeps_the_finished_rows(tmp_path):
    out = tmp_path / "sweep.json"
    journal = tmp_path / "sweep.json.partial.jsonl"
    proc = _cli("sweep", "--workers", "2", "--duration", "8", "--seeds", "40", "--quiet", "--out", str(tmp_path),
                cwd=tmp_path)
    try:
        _until(lambda: journal.is_file() and len(read_journal(journal)) >= 2, 25, "two finished rows")
        workers = _workers(proc.pid)
        proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=15)
    finally:
        proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM
    assert "interrupted by SIGTERM" in stderr and "Traceback" not in stderr
    assert not any(_alive(p) for p in workers)
    rows = json.loads(out.read_text())["rows"]
    statuses = [r["status"] for r in rows]
    assert len(rows) == 40 and set(statuses) <= {"ok", "lost"}
    assert 2 <= statuses.count("ok") < 40
    assert all("interrupted by SIGTERM" in r["message"] for r in rows if r["status"] == "lost")
    assert not journal.exists()  # the final table holds everything


def _run_or_die(scenario):
    """A run that kills its own worker process when the scenario's gain is 1.5."""
    if "Kc=1.5," in scenario.name:
        os.kill(os.getpid(), signal.SIGKILL)
    return run_one(scenario)


def test_a_run_that_kills_its_worker_is_retried_then_lost_and_the_others_complete(tmp_path):
    scenarios = sine_grid(0.05, kc=[0.5, 1.5, 1.0, 2.0])
    good = scenarios[:1] + scenarios[2:]
    table = sweep(scenarios, workers=2, progress=False, run=_run_or_die, max_retries=1,
                  journal=tmp_path / "j.jsonl", stall_timeout_s=20)
    assert list(table.status) == ["ok", "lost", "ok", "ok"]
    assert "died (exit code -9) on each of 2 attempts" in table.message[1]
    reference = SweepTable.from_rows([run_one(s) for s in good])
    assert SweepTable.from_rows([table.rows()[i] for i in (0, 2, 3)]).same_results(reference)
    assert sorted(r["index"] for r in read_journal(tmp_path / "j.jsonl")) == [0, 1, 2, 3]


def test_a_worker_killed_from_outside_costs_no_row(tmp_path):
    scenarios = sine_grid(4.0, kc=[0.5, 0.75, 1.0, 1.25, 1.5, 2.0])
    journal = tmp_path / "j.jsonl"
    killed = []

    def kill_one():  # as soon as the first row is in, while both workers are busy
        _until(lambda: journal.is_file() and read_journal(journal), 25, "a finished row")
        pid = _workers(os.getpid())[0]
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    killer = threading.Thread(target=kill_one, daemon=True)
    killer.start()
    table = sweep(scenarios, workers=2, progress=False, journal=journal, stall_timeout_s=20)
    killer.join(5)
    assert killed and not _alive(killed[0])
    assert table.same_results(SweepTable.from_rows([run_one(s) for s in scenarios]))


def test_workers_that_cannot_start_end_the_sweep_with_lost_rows(monkeypatch):
    import types

    ghost = types.ModuleType("ghost_module_only_in_this_process")  # the workers cannot import it
    exec("from inertial_dr.sweep import run_one\ndef run(scenario):\n    return run_one(scenario)\n", ghost.__dict__)
    monkeypatch.setitem(sys.modules, ghost.__name__, ghost)
    table = sweep(sine_grid(0.05, kc=[0.5, 1.0]), workers=2, progress=False, run=ghost.run, stall_timeout_s=20)
    assert list(table.status) == ["lost", "lost"]
    assert "worker processes in a row exited while starting (last exit code 1)" in table.message[0]


# ------------------------------------------------- warm workers, kept between sweeps


@pytest.fixture
def cold():
    """No warm worker from an earlier test before, none left after."""
    stop_workers()
    yield
    stop_workers()


def _parked() -> set[int]:
    return {w.process.pid for w in W._parked}


def _pid_run(scenario):
    """A run whose row says which process ran it."""
    row = run_one(scenario)
    row["message"] = str(os.getpid())
    return row


def test_the_next_sweep_runs_on_the_same_warm_workers(cold):
    first = sweep(sine_grid(0.05, kc=[0.5, 1.0, 2.0, 3.0]), workers=2, progress=False, run=_pid_run)
    parked, children = _parked(), set(_workers(os.getpid()))
    second = sweep(sine_grid(0.05, kc=[0.75, 1.5, 2.5, 4.0]), workers=2, progress=False, run=_pid_run)
    assert first.ok.all() and second.ok.all()
    assert len(parked) == 2 and {int(m) for m in second.message} <= parked
    assert set(_workers(os.getpid())) == children and _parked() == parked  # no process started or lost
    assert stop_workers() == 2
    assert not any(_alive(p) for p in parked)


def test_a_warm_worker_killed_between_sweeps_costs_no_row(cold):
    scenarios = sine_grid(0.05, kc=[0.5, 1.0, 2.0])
    sweep(scenarios, workers=2, progress=False)
    victim = sorted(_parked())[0]
    os.kill(victim, signal.SIGKILL)
    _until(lambda: not _alive(victim), 10, "the killed worker to exit")
    table = sweep(scenarios, workers=2, progress=False, max_retries=0, stall_timeout_s=20)
    assert table.same_results(SweepTable.from_rows([run_one(s) for s in scenarios]))
    assert len(_parked()) == 2 and victim not in _parked()


def test_a_warm_worker_killed_mid_sweep_costs_no_row(tmp_path, cold):
    sweep(sine_grid(0.05, kc=[0.5, 1.0]), workers=2, progress=False)
    warm = sorted(_parked())
    scenarios = sine_grid(4.0, kc=[0.5, 0.75, 1.0, 1.25, 1.5, 2.0])
    journal = tmp_path / "j.jsonl"
    killed = []

    def kill_one():  # as soon as the first row is in, while both are busy
        _until(lambda: journal.is_file() and read_journal(journal), 25, "a finished row")
        os.kill(warm[0], signal.SIGKILL)
        killed.append(warm[0])

    killer = threading.Thread(target=kill_one, daemon=True)
    killer.start()
    table = sweep(scenarios, workers=2, progress=False, journal=journal, stall_timeout_s=20)
    killer.join(5)
    assert killed and not _alive(killed[0])
    assert table.same_results(SweepTable.from_rows([run_one(s) for s in scenarios]))


def test_a_run_that_kills_its_warm_worker_is_retried_then_lost_and_the_others_complete(cold):
    sweep(sine_grid(0.05, kc=[0.5, 1.0]), workers=2, progress=False, run=_run_or_die)
    warm = _parked()
    scenarios = sine_grid(0.05, kc=[0.5, 1.5, 1.0, 2.0])
    table = sweep(scenarios, workers=2, progress=False, run=_run_or_die, max_retries=1, stall_timeout_s=20)
    assert list(table.status) == ["ok", "lost", "ok", "ok"]
    assert "died (exit code -9) on each of 2 attempts" in table.message[1]
    assert len(warm) == 2 and not warm <= _parked() and len(_parked()) == 2  # a killed one replaced


def test_an_interrupted_sweep_stops_its_warm_workers_and_keeps_none(tmp_path, cold):
    sweep(sine_grid(0.05, kc=[0.5, 1.0]), workers=2, progress=False)
    warm = _parked()
    journal = tmp_path / "j.jsonl"
    scenarios = sine_grid(0.05, kc=[0.5, 1.0]) + sine_grid(600.0, kc=[0.5, 1.0])  # the long ones cannot end

    def interrupt():  # Ctrl-C once the short runs are in, while the long ones run
        _until(lambda: journal.is_file() and len(read_journal(journal)) >= 2, 25, "the short runs")
        os.kill(os.getpid(), signal.SIGINT)

    threading.Thread(target=interrupt, daemon=True).start()
    with pytest.raises(SweepInterrupted) as caught:
        sweep(scenarios, workers=2, progress=False, journal=journal, stall_timeout_s=60)
    assert list(caught.value.table.status) == ["ok", "ok", "lost", "lost"]
    assert len(warm) == 2 and not any(_alive(p) for p in warm)
    assert not _parked() and stop_workers() == 0


def test_a_run_that_warm_workers_cannot_load_ends_the_sweep_with_lost_rows(monkeypatch, cold):
    sweep(sine_grid(0.05), workers=1, progress=False)
    assert len(_parked()) == 1
    ghost = types.ModuleType("ghost_module_for_warm_workers")  # the workers cannot import it
    exec("from inertial_dr.sweep import run_one\ndef run(scenario):\n    return run_one(scenario)\n", ghost.__dict__)
    monkeypatch.setitem(sys.modules, ghost.__name__, ghost)
    table = sweep(sine_grid(0.05, kc=[0.5, 1.0]), workers=1, progress=False, run=ghost.run, stall_timeout_s=20)
    assert list(table.status) == ["lost", "lost"]
    assert "worker processes in a row exited while starting (last exit code 1)" in table.message[0]
    assert sweep(sine_grid(0.05), workers=1, progress=False).ok.all()  # new workers take over


def test_a_parked_worker_exits_by_itself_after_the_idle_timeout(monkeypatch, cold):
    monkeypatch.setattr(W, "IDLE_TIMEOUT_S", 0.2)
    sweep(sine_grid(0.05, kc=[0.5, 1.0]), workers=2, progress=False)
    parked = _parked()
    assert len(parked) == 2
    _until(lambda: not any(w.process.is_alive() for w in W._parked), 20, "the idle workers to exit")
    assert sweep(sine_grid(0.05), workers=2, progress=False).ok.all()  # new workers replace them
    assert _parked() and not parked & _parked()


def test_a_forked_child_neither_uses_nor_stops_its_parents_warm_workers(cold):
    sweep(sine_grid(0.05), workers=1, progress=False)
    parked = _parked()
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: it sees no warm worker of its own
        os.write(write, f"{len(W._parked)} {stop_workers()}".encode())
        os._exit(0)
    os.close(write)
    os.waitpid(pid, 0)
    assert os.read(read, 100).decode() == "0 0"
    os.close(read)
    assert len(parked) == 1 and _parked() == parked and all(_alive(p) for p in parked)


def test_a_ready_answers_only_the_run_sent_last():
    worker = W._LocalWorker(multiprocessing.get_context("spawn"), W.pickled_run(run_one))
    try:
        worker.load(W.pickled_run(_pid_run))  # the next sweep's run, before the first was answered
        answers = []
        while len(answers) < 2:
            _until(lambda: worker.conn.poll(0.1), 60, "an answer")
            answers.append(worker.receive())
        assert answers == [W._STALE, W._READY] and worker.ready
        assert worker.assign((0,), sine_grid(0.05)) == ""
        _until(lambda: worker.conn.poll(0.1), 30, "the row")
        unit, (row,) = worker.receive()
        assert unit == (0,) and row["message"] == str(worker.process.pid)  # the last run sent ran it
    finally:
        worker.stop()


# ------------------------------------------------------------------------ Dask


def test_losing_every_dask_worker_ends_the_sweep_and_keeps_its_finished_rows(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    short = sine_grid(0.05, kc=[0.5, 1.0])
    long = sine_grid(900.0, kc=[0.5, 1.0])  # minutes each: they can only end as lost
    journal = tmp_path / "dask.jsonl"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:

        def kill_all():
            _until(lambda: journal.is_file() and len(read_journal(journal)) >= 2, 25, "the short runs")
            for nanny in list(cluster.workers.values()):
                nanny.close_gracefully()  # a dead machine: no nanny brings its worker back
                os.kill(nanny.pid, signal.SIGKILL)

        killer = threading.Thread(target=kill_all, daemon=True)
        killer.start()
        table = sweep(short + long, executor=cluster.scheduler_address, progress=False, connect_timeout_s=2.0,
                      journal=journal, stall_timeout_s=20)
        killer.join(5)
    assert list(table.status) == ["ok", "ok", "lost", "lost"]
    assert all("no worker for 2 s" in m for m in table.message[2:])
    assert SweepTable.from_rows(table.rows()[:2]).same_results(SweepTable.from_rows([run_one(s) for s in short]))
    assert sorted(r["index"] for r in read_journal(journal)) == [0, 1, 2, 3]


def test_a_scheduler_without_workers_gives_lost_rows_not_a_hang():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=0, processes=False, host="127.0.0.1", protocol="tcp://",
                                  dashboard_address=None) as cluster:
        table = sweep(sine_grid(0.05), executor=cluster.scheduler_address, progress=False, connect_timeout_s=1.0)
    assert list(table.status) == ["lost"]
    assert "no Dask worker joined the scheduler" in table.message[0]


# ---------------------------------------------------------------------- saves

_SLOW_SAVE = """
import sys, time
from pathlib import Path
from inertial_dr.core.files import atomic_write

def write(f):
    f.write(b"new" * 1000)
    f.flush()
    Path(sys.argv[2]).write_text("writing")
    time.sleep(30)

atomic_write(sys.argv[1], write)
"""


def test_sigterm_during_a_save_leaves_neither_a_temporary_nor_a_half_file(tmp_path):
    target, ready = tmp_path / "ST" / "run.npz", tmp_path / "ready"
    target.parent.mkdir()
    target.write_bytes(b"old")
    proc = subprocess.Popen([sys.executable, "-c", _SLOW_SAVE, str(target), str(ready)], env=ENV,
                            stderr=subprocess.PIPE, text=True)
    try:
        _until(ready.is_file, 20, "the save to start")
        assert len(list(target.parent.iterdir())) == 2  # the target and its temporary file
        proc.send_signal(signal.SIGTERM)
        _, stderr = proc.communicate(timeout=10)
    finally:
        proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM and "Traceback" not in stderr
    assert [p.name for p in target.parent.iterdir()] == ["run.npz"]
    assert target.read_bytes() == b"old"

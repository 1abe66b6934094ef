"""core.provenance against independent facts; and the default install's compiled J‡ path."""

from __future__ import annotations

import datetime as dt
import json
import os
import platform
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

import inertial_dr
from inertial_dr.core import provenance as P
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.inverses import _compiled, fast

ROOT = Path(__file__).resolve().parents[1]


def _run_python(code: str, **env) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          check=True, env={**os.environ, **env})


def test_versions_host_and_python_match_independent_sources():
    p = P.provenance()
    for name in ("pin", "numpy", "control", "scipy"):
        assert p[name] == metadata.version(name)
    numba = pytest.importorskip("numba")
    assert p["numba"] == numba.__version__
    tomllib = pytest.importorskip("tomllib")
    assert p["inertial_dr"] == tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert p["python"] == "{}.{}.{}".format(*sys.version_info[:3])
    assert p["cpu_count"] == os.cpu_count()
    assert platform.machine() in p["platform"]
    assert json.loads(json.dumps(p)) == p


def test_a_missing_package_reads_none():
    assert P.package_version("surely-not-an-installed-distribution") is None


def test_git_commit_is_the_checkouts_head():
    if not (ROOT / ".git").exists() or Path(inertial_dr.__file__).resolve().parents[1] != ROOT / "src":
        pytest.skip("not running from a git checkout")
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True,
                          timeout=30, check=True).stdout.strip()
    assert P.provenance()["git_commit"] == head and len(head) == 40


def test_git_commit_is_none_outside_a_checkout_or_without_git(tmp_path, monkeypatch):
    monkeypatch.setattr(P, "_PACKAGE_DIR", tmp_path / "src" / "inertial_dr")
    assert P.provenance()["git_commit"] is None
    monkeypatch.undo()
    monkeypatch.setenv("PATH", str(tmp_path))  # no git on PATH
    P._git_commit_of.cache_clear()  # asked once per process: ask again without git
    try:
        assert P.provenance()["git_commit"] is None
    finally:
        P._git_commit_of.cache_clear()


def test_a_project_repository_around_an_installed_copy_is_not_its_commit(tmp_path, monkeypatch):
    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True, timeout=30)
    subprocess.run(["git", "-C", str(tmp_path), "-c", "user.email=a@b", "-c", "user.name=a", "commit", "-q",
                    "--allow-empty", "-m", "x"], check=True, timeout=30)
    site = tmp_path / ".venv" / "lib" / "site-packages" / "inertial_dr"
    site.mkdir(parents=True)
    monkeypatch.setattr(P, "_PACKAGE_DIR", site)
    assert P.provenance()["git_commit"] is None


def test_started_gives_iso_start_and_wall_time():
    started = time.time() - 5.0
    p = P.provenance(started=started)
    assert dt.datetime.fromisoformat(p["started_at"]).timestamp() == pytest.approx(started, abs=1.0)
    assert 5.0 <= p["wall_time_s"] < 5.0 + 120.0


@pytest.mark.parametrize("bad", ["now", float("nan"), True])
def test_a_bad_start_is_a_configuration_error(bad):
    with pytest.raises(ConfigurationError, match="started"):
        P.provenance(started=bad)


def test_context_manager_records_on_exit():
    with P.Provenance() as run:
        assert run.record is None
        before = time.time()
    assert run.started_at <= before
    assert 0.0 <= run.record["wall_time_s"] < 120.0
    assert set(P.PACKAGES) <= set(run.record)


def test_kernels_in_use_only_after_a_compiled_jddag():
    code = (
        "import numpy as np\n"
        "from inertial_dr.core.provenance import provenance\n"
        "from inertial_dr.inverses import approx_pseudo_inverse_3_E\n"
        "print(provenance()['numba_kernels_in_use'])\n"
        "J = np.eye(6); J[3:, :3] = 0.1\n"
        "approx_pseudo_inverse_3_E(J, np.zeros(3), sigma_min=0.1, backend='numba')\n"
        "print(provenance()['numba_kernels_in_use'])\n"
    )
    assert _run_python(code).stdout.split() == ["False", "True"]


def test_the_markdown_table_carries_every_key_on_one_line():
    p = {"numpy": "2.0", "numba": None, "platform": "a|b", "note": "two\nlines"}
    rows = P.provenance_markdown(p).splitlines()
    assert rows[:2] == ["| provenance | value |", "|---|---|"]
    assert [[c.strip() for c in r.strip("|").split("|")] for r in rows[2:]] == [
        ["numpy", "2.0"], ["numba", "none"], ["platform", "a∣b"], ["note", "two lines"]]


# ------------------------------------------------------------ the default install is the fast one

def test_numba_is_a_runtime_dependency():
    tomllib = pytest.importorskip("tomllib")
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    assert any(d.split(">")[0].split("=")[0].strip() == "numba" for d in deps)


def test_approx_pseudo_inverse_3_E_runs_the_compiled_kernel_by_default(monkeypatch):
    assert fast.numba_available()
    J = np.eye(6) + np.tril(np.full((6, 6), 0.1), -1)
    J[:3, 3:] = 0.0
    p, R = np.array([0.0, 0.0, 0.239]), np.eye(3)
    fast.approx_pseudo_inverse_3_E(J, p, R, 0.1)  # loads the kernels
    compiled, calls = _compiled.KERNELS["jddag_3_E"], []

    def spy(*args):
        calls.append(args)
        return compiled(*args)

    monkeypatch.setitem(_compiled.KERNELS, "jddag_3_E", spy)
    out = fast.approx_pseudo_inverse_3_E(J, p, R, 0.1)
    assert len(calls) == 1
    np.testing.assert_allclose(out, fast.approx_pseudo_inverse_3_E(J, p, R, 0.1, backend="numpy"), rtol=1e-12,
                               atol=1e-12)


def test_a_cold_kernel_cache_says_so_once(tmp_path):
    code = "from inertial_dr.inverses._compiled import load_kernels\nload_kernels()\nload_kernels()\n"
    err = _run_python(code, NUMBA_CACHE_DIR=str(tmp_path)).stderr.splitlines()
    assert [line for line in err if "compiling" in line] == ["inertial_dr: compiling J‡ kernels (first run only, ~20 s)"]


def test_a_warm_kernel_cache_is_silent(monkeypatch, capsys):
    fast.approx_pseudo_inverse_3_E(np.eye(6), np.zeros(3), None, 0.1, backend="numba")  # compiled or cached now
    capsys.readouterr()
    monkeypatch.setattr(_compiled, "KERNELS", {})
    _compiled.load_kernels()
    assert capsys.readouterr().err == ""


def test_a_saved_run_and_its_csv_record_the_versions_and_the_seeds(tmp_path):
    from inertial_dr.sim import SimResult, simulate
    from inertial_dr.studies.cirsse130 import cases as X

    result = simulate(X.scenario("random_uniform_0.5deg", duration_s=0.1))
    back = SimResult.load(result.save(tmp_path / "run.npz"))
    record = back.meta["provenance"]
    assert record["numpy"] == metadata.version("numpy") and record["pin"] == metadata.version("pin")
    assert record["inertial_dr"] == inertial_dr.__version__ and record["wall_time_s"] >= 0
    assert back.meta["scenario"]["disturbance"]["seed"] == X.RANDOM_SEED
    assert back.meta["scenario"]["sensor"]["seed"] == 0
    from inertial_dr.core.csv_files import read_sidecar

    side = read_sidecar(result.to_csv(tmp_path / "run.csv"))  # the CSV's record: run.csv.json
    assert side["provenance"]["numpy"] == metadata.version("numpy")
    assert side["scenario"]["disturbance"]["seed"] == X.RANDOM_SEED

"""The example notebooks (examples/*.py, jupytext percent format) run as plain scripts: each in a
fresh interpreter, in an empty folder, without MPLBACKEND (so nothing may need a display), and
each prints its key result, which is checked here against closed forms."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import inertial_dr

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
NOTEBOOKS = sorted(p.name for p in EXAMPLES.glob("[0-9][0-9]_*.py"))
TIMEOUT_S = 180  # each finishes in ~5-10 s here; the bound only stops a hung run


def run_example(name: str, cwd: Path) -> str:
    """Run one notebook as a script; its stdout (the test fails, with stderr, on a non-zero exit)."""
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    src = str(Path(inertial_dr.__file__).resolve().parents[1])  # the package under test
    env["PYTHONPATH"] = os.pathsep.join([src] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    proc = subprocess.run([sys.executable, str(EXAMPLES / name)], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=TIMEOUT_S)
    assert proc.returncode == 0, f"{name} exited {proc.returncode}:\n{proc.stderr[-3000:]}"
    return proc.stdout


def numbers(pattern: str, text: str) -> list[tuple[float, ...]]:
    """Every match of ``pattern`` in ``text``, its groups as floats."""
    return [tuple(float(g) for g in m) if isinstance(m, tuple) else (float(m),) for m in re.findall(pattern, text)]


def is_png(path: Path) -> bool:
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_every_notebook_is_in_percent_format_and_tested():
    assert NOTEBOOKS == ["01_simulate_plot_view.py", "02_stability_map.py", "03_sweep.py", "04_another_arm.py",
                         "05_your_own_loop.py"]
    for name in NOTEBOOKS:
        text = (EXAMPLES / name).read_text(encoding="utf-8")
        assert "format_name: percent" in text and "# %% [markdown]" in text and text.count("\n# %%\n") >= 2


def test_01_step_with_and_without_rejection_plot_and_viewer_page(tmp_path):
    out = run_example("01_simulate_plot_view.py", tmp_path)
    finals = dict(zip(("with", "without"), numbers(r"(?:with|without) rejection: .*?\|position error\| = ([\d.]+) mm, "
                                                    r"φe = (-?[\d.]+)°", out)))
    # held still, the arm turns with the cart: the tool's attitude error is the step itself
    assert finals["without"][1] == pytest.approx(10.0, abs=1e-3) and finals["without"][0] > 10.0
    assert finals["with"][0] < 1.0 and abs(finals["with"][1]) < 0.01  # rejected: back to < 1 mm, 0.01°
    assert is_png(tmp_path / "step_10deg.png")
    page = (tmp_path / "step_10deg.html").read_text(encoding="utf-8")
    assert page.lstrip().startswith("<!DOCTYPE html>") and "<title>MeshCat</title>" in page
    assert page.count("data:application/octet-binary;base64,") > 10  # the scene and its animation, inlined
    assert "viewer page: step_10deg.html" in out


def test_02_kinematic_boundary_is_the_closed_form_and_both_maps_are_drawn(tmp_path):
    out = run_example("02_stability_map.py", tmp_path)
    boundaries = numbers(r"kinematic boundary at k_c = 1, (?:pan|tilt): δ = ([\d.]+)°", out)
    assert [b[0] for b in boundaries] == pytest.approx([60.0, 60.0], abs=1e-3)  # 2 cos δ = 1
    # the kinematic map's stable k_c on its grid 0.1, 0.2, ..., 3.0: those strictly below 2 cos δ
    grid = [k / 10 for k in range(1, 31)]
    for delta_deg, lo, hi in numbers(r"pan δ = ([\d.]+)°: stable k_c on the grid: kinematic ([\d.]+) to ([\d.]+)", out):
        bound = 2 * math.cos(math.radians(delta_deg))
        assert lo == pytest.approx(0.1) and hi == pytest.approx(max(k for k in grid if k < bound - 1e-9))
    assert len(numbers(r"pan δ = ([\d.]+)°: stable", out)) == 2
    assert is_png(tmp_path / "stability_kinematic.png") and is_png(tmp_path / "stability_full_loop.png")


def test_03_sweep_runs_on_the_pool_and_the_peak_error_is_linear_in_the_amplitude(tmp_path):
    out = run_example("03_sweep.py", tmp_path)
    assert "9 of 9 runs ok" in out
    assert out.count("9 scenarios:") == 1  # the spawned workers did not run the guarded cells
    table = out.split("columns amplitude (deg):\n", 1)[1].splitlines()
    assert table[0].split() == ["amplitude_deg", "2.5", "5.0", "10.0"]
    rows = {float(r.split()[0]): [float(x) for x in r.split()[1:]] for r in table[2:5]}
    assert sorted(rows) == [0.5, 1.0, 1.5]
    for k_c, peaks in rows.items():
        # small angles: the loop is linear, so the peak scales with the amplitude (within the 3-decimal print)
        assert peaks[1] / peaks[0] == pytest.approx(2.0, rel=0.01) and peaks[2] / peaks[0] == pytest.approx(4.0, rel=0.01)
    assert rows[0.5][2] > rows[1.0][2] > rows[1.5][2]  # a higher gain rejects more


def test_04_ur5_kinova_and_panda_reject_the_step(tmp_path):
    out = run_example("04_another_arm.py", tmp_path)
    assert "ur5: 6 arm joints, spherical wrist: False, law: jdagger" in out
    assert "kinova: 6 arm joints, spherical wrist: True, law: jddag" in out
    finals = re.findall(r"^(\w+)[^:\n]*: peak \|Y\| = ([\d.]+) cm, .*\|position error\| = ([\d.]+) mm, "
                        r"φe = (-?[\d.]+)°$", out, re.M)
    assert [f[0] for f in finals] == ["ur5", "kinova", "panda"]
    for _, peak_cm, final_mm, final_deg in finals:
        # disturbed by centimetres, back to < 1 mm and 0.01°
        assert float(peak_cm) > 1.0 and float(final_mm) < 1.0 and abs(float(final_deg)) < 0.01
    assert re.search(r'diagonal servo refused: .*servo_inertia="full"', out)
    assert is_png(tmp_path / "arms_step_10deg.png")


def test_05_the_step_function_in_a_plain_loop_leaves_one_periods_base_motion(tmp_path):
    out = run_example("05_your_own_loop.py", tmp_path)
    peaks = dict(re.findall(r"^(with(?:out)? the law): peak position error [\d.]+ mm, peak angle ([\d.]+)°$", out, re.M))
    assert float(peaks["without the law"]) == pytest.approx(10.0, abs=1e-4)  # the sway's amplitude
    # with the law the tool lags the base by one 5 ms period: A·ω·T of a 10°, 4 s sway
    assert float(peaks["with the law"]) == pytest.approx(10.0 * 2 * math.pi / 4.0 * 0.005, rel=0.01)
    assert float(re.search(r"position error RMS (-[\d.]+) dB", out).group(1)) < -30.0
    assert is_png(tmp_path / "own_loop.png")

"""viz.plots: figures for notebooks and scripts alike (no backend forced, no pyplot state)."""

from __future__ import annotations

import math
import subprocess
import sys
from types import SimpleNamespace

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure

from inertial_dr.stability import StabilityMap, ValidationRuns
from inertial_dr.studies.cirsse130.cases import SingularitySweep
from inertial_dr.studies.cirsse130.chapter2 import NormSweep
from inertial_dr.viz.plots import chapter2, chapter5, save_figure, stability

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_importing_the_plots_leaves_the_backend_alone():
    code = (
        "import matplotlib; matplotlib.use('svg');"
        "import inertial_dr.viz.plots.chapter2, inertial_dr.viz.plots.chapter5, inertial_dr.viz.plots.stability;"
        "print(matplotlib.get_backend())"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.split() == ["svg"]


def _run(n=50, seed=0):
    rng = np.random.default_rng(seed)
    return SimpleNamespace(t=np.linspace(0.0, 1.0, n), error=rng.normal(size=(n, 4)) * 1e-3,
                           delta_theta_d=rng.normal(size=(n, 6)) * 1e-2)


def _map(axes=("pan", "tilt"), gains=(1.0,)):
    a, kc, d, g = (x.ravel() for x in np.meshgrid(np.array(axes), [0.5, 1.0, 2.0], [-30.0, 0.0, 30.0],
                                                      np.array(gains), indexing="ij"))
    radius = np.abs(1.0 - kc * np.cos(np.radians(d)))
    return StabilityMap(a, kc, d, g, radius, radius < 1)


def _norm_sweep():
    x = np.linspace(-10.0, 10.0, 41)
    s = np.abs(np.radians(x)) + 1e-3
    return NormSweep("wrist", 8, 0.1, x, 0.0, 1 / s, np.minimum(1 / s, 10.0), 1 / s, s, s + 1, s, 11.5, 11.5)


def _singularity_sweep():
    x = np.linspace(-10.0, 10.0, 41)
    return SingularitySweep("wrist", 8, x, 0.0, np.outer(x, np.ones(6)) * 1e-3, 1 / (x + 0.25), 11.5, -5.75, 5.75)


def _validation():
    m = _map()
    return ValidationRuns(m.axis, m.kc, m.delta_deg, m.servo_gain, m.stable, m.stable, m.spectral_radius,
                          m.stable, np.full(len(m), ""))


FIGURES = {
    "norm_sweep": lambda path: chapter2.norm_sweep_figure(_norm_sweep(), "2.2", path),
    "error": lambda path: chapter5.error_figure({"a": _run(), "b": _run(seed=1)}, "t", path),
    "control": lambda path: chapter5.control_figure(_run(), "t", path),
    "xy": lambda path: chapter5.xy_figure({"a": _run()}, "t", path),
    "singularity": lambda path: chapter5.singularity_figure(_singularity_sweep(), "t", path),
    "step_limit": lambda path: chapter5.step_limit_figure({"a": _run()}, "t", path),
    "lambda_plane": lambda path: stability.lambda_plane([1 + 0.5j, 1 - 0.5j], math.radians(30), path=path),
    "kinematic_maps": lambda path: stability.kinematic_maps(_map(), {"pan": 60.0}, path),
    "dynamic_vs_kinematic": lambda path: stability.dynamic_vs_kinematic(_map(), _map(), path=path),
    "servo_gain_maps": lambda path: stability.servo_gain_maps(_map(gains=(0.5, 1.0, 2.0)), [0.0, 30.0], path),
    "validation": lambda path: stability.validation(_map(), _map(), _validation(), path),
}


@pytest.mark.parametrize("name", FIGURES)
def test_every_plot_returns_a_figure_and_writes_a_png_only_when_asked(name, tmp_path):
    fig = FIGURES[name](None)
    assert isinstance(fig, Figure) and fig.axes
    assert plt.get_fignums() == []  # made without pyplot: nothing to close, no display needed
    assert list(tmp_path.iterdir()) == []
    path = tmp_path / "sub" / f"{name}.png"
    assert isinstance(FIGURES[name](path), Figure)
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporary file left behind


def test_error_figure_draws_position_in_cm_and_orientation_in_degrees():
    r = _run()
    ax_p, ax_o = chapter5.error_figure({"run": r}, "t").axes
    for i in range(3):
        np.testing.assert_allclose(ax_p.lines[i].get_ydata(), r.error[:, i] * 100)
    np.testing.assert_allclose(ax_o.lines[0].get_ydata(), r.error[:, 3] * 180 / math.pi)


def test_save_figure_follows_the_suffix(tmp_path):
    fig = chapter5.control_figure(_run(), "t")
    assert save_figure(fig, tmp_path / "c.svg").read_text().lstrip().startswith("<?xml")
    assert save_figure(fig, tmp_path / "c").read_bytes()[:8] == PNG_SIGNATURE


def test_write_figures_writes_each_stability_figure(tmp_path):
    m = _map(gains=(0.5, 1.0, 2.0))
    results = SimpleNamespace(
        kinematic=_map(), dynamic=m, validation=_validation(), example_eigenvalues=np.array([1 + 0.5j]),
        example_alpha_rad=0.5,
        summary={"example": {"axis": "pan", "delta_deg": 30.0}, "kinematic_boundary_deg_at_Kc_I": {"pan": 60.0},
                 "grids": {"servo_gain_deltas_deg": [0.0, 30.0]}})
    paths = stability.write_figures(results, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in paths)
    assert len(paths) == 5 and all(p.read_bytes()[:8] == PNG_SIGNATURE for p in paths)


def test_a_returned_figure_renders_inline_in_ipython():
    globalipapp = pytest.importorskip("IPython.testing.globalipapp")
    ip = globalipapp.get_ipython()
    previous = matplotlib.get_backend()
    try:
        ip.run_line_magic("matplotlib", "inline")
        png = ip.display_formatter.formatters["image/png"]
        enabled, png.enabled = png.enabled, True  # a Jupyter kernel's formatter (the test shell's is off)
        data, _ = ip.display_formatter.format(chapter5.control_figure(_run(), "t"))
        png.enabled = enabled
    finally:
        matplotlib.use(previous)
    assert "image/png" in data and len(data["image/png"]) > 1000

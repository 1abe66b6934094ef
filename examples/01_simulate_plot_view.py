# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Simulate, plot, view: the report's 10° pan step
#
# The cart + PUMA 560 of CIRSSE report #130: at t = 0.5 s the cart's pan joint steps by 10°.
# With rejection (the report's J‡ law, K_c = I, σ_min = 0.1) the arm brings its end-effector
# back to where it was in inertial space; without it the arm holds its joints and the tool is
# carried round with the cart.
#
# Runs as a notebook (`jupytext --to notebook`) or as a script (`python 01_simulate_plot_view.py`);
# it writes `step_10deg.png` and `step_10deg.html` in the current folder.

# %%
# %matplotlib inline
import html
import math

import numpy as np
from IPython.display import HTML, display

from inertial_dr.sim import simulate
from inertial_dr.studies.cirsse130 import cases
from inertial_dr.viz.plots.chapter5 import error_figure
from inertial_dr.viz.viewer import export_html

# %% [markdown]
# ## The two runs
#
# `cases.scenario` gives the report's experiment as a `Scenario` (5 s, step at 0.5 s);
# `rejection=False` drops the law. Errors are logged in SI units: X, Y, Z in m, φ_e in rad.

# %%
runs = {label: simulate(cases.scenario("step_10deg", rejection=rejection))
        for label, rejection in (("with rejection", True), ("without rejection", False))}

for label, run in runs.items():
    peak = np.abs(run.error).max(axis=0)
    print(f"{label}: peak |X|, |Y| = {100 * peak[0]:.2f}, {100 * peak[1]:.2f} cm, "
          f"peak φe = {math.degrees(peak[3]):.2f}°; at {run.t[-1]:.1f} s: "
          f"|position error| = {1000 * np.linalg.norm(run.error[-1, :3]):.3f} mm, "
          f"φe = {math.degrees(run.error[-1, 3]):.3f}°")

# %% [markdown]
# Without rejection the final orientation error is the step itself (10°): the arm did not move.
#
# ## The errors, in the style of the report's Figure 5.1
#
# Plot functions return a `matplotlib.figure.Figure` (no pyplot, no display needed); the last
# expression of a cell shows it inline, and a path also writes the file. Jupyter draws such
# figures once `%matplotlib inline` has run (the first code cell; in the script it is a comment).

# %%
fig = error_figure(runs, "10° step in platform rotation", "step_10deg.png")
fig

# %% [markdown]
# ## The run in 3-D
#
# `export_html` writes one self-contained page (meshcat, animated; no server needed to open
# it). In Jupyter the frame below shows it inline; in a script `display` just prints a line.

# %%
page = export_html(runs["with rejection"], "step_10deg.html")
print(f"viewer page: {page.name} ({page.stat().st_size / 1e6:.1f} MB)")
srcdoc = html.escape(page.read_text(encoding="utf-8"))  # the whole page inside the notebook's output
display(HTML('<div style="height: 480px; resize: both; overflow: hidden">'
             f'<iframe srcdoc="{srcdoc}" style="width: 100%; height: 100%; border: none"></iframe></div>'))

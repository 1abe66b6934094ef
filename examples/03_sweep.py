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
# # A sweep: law gain × disturbance amplitude, on the local process pool
#
# Nine runs of the cart + PUMA under a 4 s-period sine on the pan joint, for three gains
# K_c = k_c I and three amplitudes, run in parallel and gathered into one table.
#
# **Why the `if __name__ == "__main__":` lines.** The local pool starts its workers with
# *spawn*: each worker imports this file afresh (as `__mp_main__`) to find its definitions, so
# the top-level code that starts the sweep, and what uses its result, must not run there. In a
# Jupyter kernel `__name__` is `"__main__"` as well (and workers do not import the notebook),
# so the same guarded cells run unchanged in both.

# %%
import math

from IPython.display import display

from inertial_dr.control.laws import JddagLaw
from inertial_dr.sim import Scenario
from inertial_dr.sweep import grid, sine_disturbances, sweep

GAINS = [0.5, 1.0, 1.5]
AMPLITUDES_DEG = [2.5, 5.0, 10.0]

base = Scenario(duration_s=4.0, law=JddagLaw(), name="sine")
scenarios = grid(base, Kc=GAINS, disturbance=sine_disturbances("pan", [math.radians(a) for a in AMPLITUDES_DEG],
                                                               [4.0]))

# %%
if __name__ == "__main__":
    print(f"{len(scenarios)} scenarios: {scenarios[0].name} ... {scenarios[-1].name}")
    table = sweep(scenarios, workers=2, progress=False)
    print(f"{int(table.ok.sum())} of {len(table)} runs ok")

# %% [markdown]
# ## The table as a DataFrame
#
# `SweepTable.to_dataframe()` has one row per run (SI units in the column names); the grid's
# parameters come from the scenarios themselves. Below it, the peak orientation error in
# degrees for each gain and amplitude: it falls with the gain and, in this small-angle range,
# grows in proportion to the amplitude.

# %%
if __name__ == "__main__":
    df = table.to_dataframe()
    df["k_c"] = [s.law.Kc[0, 0] for s in scenarios]  # K_c = k_c I
    df["amplitude_deg"] = [math.degrees(s.disturbance.amplitude) for s in scenarios]
    df["max_error_phi_deg"] = df["max_error_phi_rad"].map(math.degrees)
    peak = df.pivot(index="k_c", columns="amplitude_deg", values="max_error_phi_deg")
    print("peak orientation error φe (deg), rows k_c, columns amplitude (deg):")
    display(peak.round(3))  # a table in Jupyter, its text in a script

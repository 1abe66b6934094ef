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
# # Stability maps: where the J‡ loop holds, over the platform offset δ and the gain k_c
#
# Two maps of the cart + PUMA at its nominal pose, for a platform held at an offset δ from
# where the law's fixed rotation ³₀R(η0) assumes it is:
#
# * the **kinematic** loop (a perfect servo, the report's Eq. 3.7): spectral radius of I − M_k;
#   its boundary is k_c = 2 cos δ in closed form;
# * the **full** sampled-data loop (servo, sensor delay, the multi-rate schedule), linearised
#   about its equilibrium: the boundary moves, and offsets that put the pose out of reach have
#   no equilibrium at all.
#
# Quick grids here (a few seconds); `inertial-dr stability` runs the fine ones.

# %%
# %matplotlib inline
import math

import numpy as np

from inertial_dr.sim import robot_for
from inertial_dr.stability import dynamic_map, kinematic_boundary, kinematic_map, stable_kc_range
from inertial_dr.studies.cirsse130 import cases
from inertial_dr.viz.plots.stability import dynamic_vs_kinematic, kinematic_maps

scenario = cases.scenario("step_10deg")  # the report's law, servo and schedule
robot = robot_for(scenario)
theta = robot.nominal_q[robot.arm_q]
eta0 = scenario.base.eta0

# %% [markdown]
# ## The kinematic map
#
# One eigenvalue problem per (axis, δ, k_c); the bisected boundary at k_c = 1 should be
# arccos(1/2) = 60°.

# %%
kin = kinematic_map(robot, theta, eta0, np.linspace(0.1, 3.0, 30), np.radians(np.linspace(-85, 85, 35)),
                    law=scenario.law)
boundary_deg = {axis: math.degrees(kinematic_boundary(robot, theta, eta0, axis, law=scenario.law))
                for axis in ("pan", "tilt")}
for axis, b in boundary_deg.items():
    print(f"kinematic boundary at k_c = 1, {axis}: δ = {b:.4f}° (closed form 60°)")

# %%
kinematic_maps(kin, boundary_deg, "stability_kinematic.png")

# %% [markdown]
# ## The full-loop map
#
# The linearised multi-rate loop's spectral radius per J‡ period, on a log grid of k_c.

# %%
dyn = dynamic_map(robot, scenario, np.geomspace(0.1, 10.0, 13), np.radians(np.linspace(-80, 80, 9)))


def kc_range(smap, delta_deg):
    """The stable k_c of a map's pan axis at δ, as text."""
    kc = stable_kc_range(smap, "pan", delta_deg)
    return f"{kc[0]:.3g} to {kc[1]:.3g}" if kc else "none"


for delta_deg in (0.0, 40.0):
    print(f"pan δ = {delta_deg:g}°: stable k_c on the grid: kinematic {kc_range(kin, delta_deg)}, "
          f"full loop {kc_range(dyn, delta_deg)}")
print(f"full-loop map: {int(dyn.stable.sum())} of {len(dyn)} grid points stable")

# %%
dynamic_vs_kinematic(kin, dyn, path="stability_full_loop.png")

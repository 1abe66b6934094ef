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
# # Other arms on the report's cart
#
# Any arm of `available_arms()` (from example-robot-data) is mounted on the report's 3-DOF cart
# by `load_robot(name)`. The law has to suit the wrist:
#
# * **J‡** (`jddag`, the report's approximate pseudoinverse) needs a spherical wrist, as the
#   Kinova Jaco's j2s6s200 has;
# * **J†** (`jdagger`, the thresholded SVD pseudoinverse) works for any arm: the UR5, whose
#   wrist axes do not meet, and the 7-DOF Franka Panda.
#
# Each arm takes the report's 10° pan step; the errors are compared at the end.

# %%
# %matplotlib inline
import math

import numpy as np

from inertial_dr.control.laws import LAWS
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots import available_arms, load_robot
from inertial_dr.sim import simulate
from inertial_dr.studies.cirsse130 import cases
from inertial_dr.viz.plots.chapter5 import error_figure

print("arms:", ", ".join(available_arms()), "| laws:", ", ".join(LAWS))

# %%
ARMS = {"ur5": "jdagger", "kinova": "jddag"}
robots = {arm: load_robot(arm) for arm in ARMS}
for arm, robot in robots.items():
    print(f"{arm}: {robot.n_arm} arm joints, spherical wrist: {robot.wrist.spherical}, law: {ARMS[arm]}")

runs = {arm: simulate(cases.scenario("step_10deg", law=LAWS[law](), robot=arm), robots[arm])
        for arm, law in ARMS.items()}


def summary(label, run):
    """Peak and final errors of a run, in cm and degrees."""
    peak = np.abs(run.error).max(axis=0)
    return (f"{label}: peak |Y| = {100 * peak[1]:.2f} cm, peak φe = {math.degrees(peak[3]):.2f}°; final "
            f"|position error| = {1000 * np.linalg.norm(run.error[-1, :3]):.4f} mm, "
            f"φe = {math.degrees(run.error[-1, 3]):.4f}°")


for arm, run in runs.items():
    print(summary(arm, run))

# %% [markdown]
# ## A 7-DOF arm: the Panda, with the full-inertia servo
#
# The report's servo (Eq. 4.1) scales each joint's command by its own diagonal inertia. On the
# Panda at its nominal pose the coupled modes of that servo are unstable, and `simulate` refuses
# the report's case (which keeps the report's servo) up front; `servo_inertia="full"` scales by the
# whole arm inertia (computed torque) instead. A `Scenario`'s default, `servo_inertia="auto"`, makes
# that choice by itself.

# %%
panda = load_robot("panda")
step = cases.scenario("step_10deg", law=LAWS["jdagger"](), robot="panda")
try:
    simulate(step, panda)
except ConfigurationError as refused:
    print("diagonal servo refused:", refused)

runs["panda"] = simulate(step.with_(servo_inertia="full"), panda)
print(summary("panda (servo_inertia='full')", runs["panda"]))

# %% [markdown]
# ## The errors side by side
#
# Each arm's error through the same step (one colour per arm), as in the report's Figure 5.1.

# %%
error_figure(runs, "10° pan step: UR5 (J†), Kinova (J‡), Panda (J†, full-inertia servo)", "arms_step_10deg.png")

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
# # A law in your own loop
#
# `simulate` runs the law inside the toolkit's loop. On a robot the loop is someone else's: a
# ROS node, a Drake system, a driver's callback. `step_function` gives the law as a plain
# function for such a loop: given the arm's encoder readings θ, the measured tool pose and the
# time, it returns Δθ_d, the joint step to command over the next law period. It is the same call
# the engine makes, so on the same inputs it returns what the law returns in `simulate`.
#
# Here the loop is a plain Pinocchio kinematic one: the cart's pan joint sways by 10° over 4 s,
# the arm reaches each commanded setpoint within one period (a perfect servo), and the "sensor"
# is the forward kinematics of the true configuration.

# %%
# %matplotlib inline
import math

import numpy as np
import pinocchio as pin
from matplotlib.figure import Figure

import inertial_dr as idr

robot = idr.load_robot()  # the report's cart + PUMA
step = idr.step_function("jdagger", robot)  # J†, about the nominal pose, holding its tool pose
print(f"law: {step.law.law.name}, {robot.n_arm} arm joints; the tool held at "
      f"{np.round(step.T_start[:3, 3], 3)} m")

# %% [markdown]
# ## The loop
#
# Each period: the base moves, the sensor reads the tool, the law gives Δθ_d, the arm goes there.
# Without the law the arm holds its joints and the tool swings with the cart.

# %%
PERIOD_S, DURATION_S = 0.005, 4.0
AMPLITUDE_RAD, SWAY_PERIOD_S = math.radians(10.0), 4.0
data, tool = robot.model.createData(), robot.frame_id(robot.roles.tool)


def base_at(t):
    """The cart's (track, pan, tilt) at t: a pan sway."""
    return np.array([0.0, AMPLITUDE_RAD * math.sin(2 * math.pi * t / SWAY_PERIOD_S), 0.0])


def measured_tool_pose(q):
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[tool].homogeneous.copy()


def run(with_law):
    """Tool errors (position in m, angle in rad) at each period of the loop."""
    theta = robot.nominal_q[robot.arm_q].copy()
    errors = []
    for k in range(int(round(DURATION_S / PERIOD_S))):
        t = k * PERIOD_S
        T = measured_tool_pose(robot.configuration(base=base_at(t), arm=theta))
        errors.append((np.linalg.norm(T[:3, 3] - step.T_start[:3, 3]),
                       np.linalg.norm(pin.log3(T[:3, :3] @ step.T_start[:3, :3].T))))
        if with_law:
            theta = theta + step(theta, T, t)  # the setpoint, reached by the next period
    return np.array(errors)


runs = {"without the law": run(False), "with the law": run(True)}
for label, e in runs.items():
    print(f"{label}: peak position error {1000 * e[:, 0].max():.2f} mm, peak angle "
          f"{math.degrees(e[:, 1].max()):.4f}°")
rms = {label: np.sqrt(np.mean(e[:, 0] ** 2)) for label, e in runs.items()}
print(f"position error RMS {20 * math.log10(rms['with the law'] / rms['without the law']):.1f} dB with the law")

# %% [markdown]
# With the law the tool lags the base by one period: the error left is the cart's motion in
# 5 ms, at most 10° · 2π/4 s · 5 ms = 0.0785°, as printed above.

# %%
t = np.arange(len(runs["with the law"])) * PERIOD_S
fig = Figure(figsize=(7, 3), layout="constrained")
ax = fig.add_subplot()
for label, e in runs.items():
    ax.semilogy(t, 1000 * np.maximum(e[:, 0], 1e-6), label=label)
ax.set(xlabel="t (s)", ylabel="tool position error (mm)", title="10° pan sway, the law in a plain loop")
ax.legend()
fig.savefig("own_loop.png", dpi=100)
print("figure: own_loop.png")

"""The single-rate approximation of the linearised loop: every block at one period (the servo
period by default), assembled from python-control blocks with ``control.interconnect``. The
cost of the approximation against the exact lifted loop is in the analysis summary
(``single_rate_cost``)."""

from __future__ import annotations

import math

import control
import numpy as np

from inertial_dr.stability.kinematic import spectral_radius
from inertial_dr.stability.linear_loop import LinearLoop



def single_rate_loop(loop: LinearLoop, kc: float, period_s: float | None = None) -> control.StateSpace:
    """The same loop with every block at one period T (default: the servo period), built
    from python-control blocks (plant sampled with ZOH, servo PID with its velocity filter,
    sensor, law with one-period setpoint hold) and ``control.interconnect``.

    At one rate the schedule within a tick is: sensor samples q_k, the law sets the new
    target from the encoder value of the previous tick, the servo tracks the previous target
    (the interpolation ramp is one period long, so it has just reached it).
    With every block at T, this equals the lifted model for Schedule(T, 1, 1, 1).

    Parameters
    ----------
    loop : LinearLoop
        The linearised loop.
    kc : float
        Scalar gain k_c.
    period_s : float, optional
        T, s.

    Returns
    -------
    control.StateSpace
        Discrete-time, period T, no inputs, outputs the joint deviations q1..qn.
    """
    T = loop.schedule.servo_period_s if period_s is None else float(period_s)
    robot = loop.robot
    arm, plat = robot.arm_v, robot.base_v
    n = robot.nv
    qn = [f"q{i + 1}" for i in range(n)]
    tn = [f"tau{i + 1}" for i in range(n)]
    th = [qn[i] for i in arm]
    na, nb = robot.n_arm, robot.base_v.size
    en = [f"e{i}" for i in range(6)]
    sp = [f"sp{i}" for i in range(na)]
    un = [f"u{i}" for i in range(na)]
    Ia, Za, Za6 = np.eye(na), np.zeros((na, na)), np.zeros((na, 6))

    plant_c = loop.plant[:n, :]  # outputs dq only
    plant = control.sample_system(plant_c, T, method="zoh", name="plant")
    sensor = control.ss([], [], [], -loop.J_pose, dt=T, inputs=qn, outputs=en, name="sensor")
    G = float(kc) * loop.G1
    # x = [target, encoder of the previous tick]; the target is set from the previous encoder value
    law = control.ss(np.block([[Za, Ia], [Za, Za]]), np.block([[G, Za], [Za6, Ia]]), np.hstack([Ia, Za]),
                     np.zeros((na, 6 + na)), dt=T, inputs=en + th, outputs=sp, name="law")

    def pid(gains, n_j, inputs, outputs, name, with_setpoint=True):
        a = 1.0 - math.exp(-2 * math.pi * gains.velocity_filter_hz * T)
        Kp, Ki, Kd = (np.diag(x) for x in (gains.kp, gains.ki, gains.kd))
        I, Z = np.eye(n_j), np.zeros((n_j, n_j))
        # x = [θ_prev, v_f, integral]; inputs [θ, θ_d]; u uses the updated v_f and integral
        A = np.block([[Z, Z, Z], [-a / T * I, (1 - a) * I, Z], [Z, Z, I]])
        B = np.block([[I, Z], [a / T * I, Z], [-T * I, T * I]])
        C = np.hstack([Kd * a / T, -Kd * (1 - a), Ki])
        D = np.hstack([-Kp - Ki * T - Kd * a / T, Kp + Ki * T])
        keep = np.r_[np.ones(2 * n_j, bool), gains.ki > 0]  # no integral state without K_I
        A, B, C = A[np.ix_(keep, keep)], B[keep], C[:, keep]
        if not with_setpoint:
            B, D = B[:, :n_j], D[:, :n_j]
        return control.ss(A, B, C, D, dt=T, inputs=inputs, outputs=outputs, name=name)

    arm_servo = pid(loop.arm_gains, na, th + sp, un, "arm_servo")
    arm_torque = control.ss([], [], [], np.hstack([loop.arm_mass, loop.arm_torque_gradient]), dt=T,
                            inputs=un + th, outputs=[tn[i] for i in arm], name="arm_torque")
    plat_servo = pid(loop.base_gains, nb, [qn[i] for i in plat], [tn[i] for i in plat], "base_servo",
                     with_setpoint=False)
    return control.interconnect([plant, sensor, law, arm_servo, arm_torque, plat_servo],
                                inplist=[], outlist=qn, name="single_rate_loop", check_unused=False)


def single_rate_radius(loop: LinearLoop, kc, period_s: float | None = None) -> np.ndarray:
    """Spectral radius of [`single_rate_loop`][inertial_dr.stability.single_rate.single_rate_loop] for each k_c, converted to one law period.

    The closed-loop matrix is affine in k_c (the law has no feedthrough), so two
    interconnections give A(k_c) = A(0) + k_c (A(1) − A(0)) and one batched eig does the rest.

    Parameters
    ----------
    loop : LinearLoop
    kc : float or array_like, shape (n_kc,)
    period_s : float, optional
        T, s (default: the servo period).

    Returns
    -------
    numpy.ndarray, shape (n_kc,)
    """
    T = loop.schedule.servo_period_s if period_s is None else float(period_s)
    A0 = np.asarray(single_rate_loop(loop, 0.0, T).A)
    A1 = np.asarray(single_rate_loop(loop, 1.0, T).A) - A0
    kc = np.atleast_1d(np.asarray(kc, dtype=float))
    return spectral_radius(A0 + kc[:, None, None] * A1) ** (loop.schedule.law_period_s / T)

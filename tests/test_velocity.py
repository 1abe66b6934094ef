"""Velocity estimators against closed forms: the report's filter's frequency response and noise
gain, the Kalman gain from the Riccati recursion run by hand, and the servo fed by each."""

from __future__ import annotations

import cmath
import math

import numpy as np
import pinocchio as pin
import pytest

from inertial_dr.control.joint_servo import JointServo, default_arm_gains
from inertial_dr.control.servo import PIDGains, PIDServo
from inertial_dr.control.velocity import (BackwardDifference, KalmanVelocity, Tachometer, kinematic_model,
                                          noise_and_lag)
from inertial_dr.core.errors import ConfigurationError

T, FC, RES = 0.0045, 20.0, 1e-4


def _report_filter_response(f_hz):
    """H(z) = (a/T)(1 − z⁻¹)/(1 − (1 − a) z⁻¹) over the true derivative jω, at z = e^{jωT}."""
    a = 1 - math.exp(-2 * math.pi * FC * T)
    w = 2 * math.pi * f_hz
    z = cmath.exp(1j * w * T)
    return (a / T) * (1 - 1 / z) / (1 - (1 - a) / z) / (1j * w)


def test_backward_difference_is_the_servos_own_filter(rng):
    g = PIDGains([1.0, 2.0], [0.0, 0.0], [0.5, 0.5], velocity_filter_hz=FC)
    servo = PIDServo(g, T, np.zeros(2))
    est = BackwardDifference().start(T, np.full(2, FC))
    q = np.zeros(2)
    for _ in range(50):
        q_new = q + rng.normal(0, 1e-3, 2)
        servo.update(q_new, np.zeros(2))
        v = est.update(q_new - q)
        q = q_new
    np.testing.assert_allclose(v, servo.velocity, rtol=1e-14)


def test_measured_lag_and_gain_of_the_report_filter_equal_its_transfer_function():
    H = _report_filter_response(5.0)
    r = noise_and_lag(BackwardDifference(), resolution_rad=0.0)
    assert r.lag_deg == pytest.approx(-math.degrees(cmath.phase(H)), abs=1e-6)
    assert r.gain == pytest.approx(abs(H), rel=1e-8)
    assert r.noise_rms < 1e-9


def test_measured_noise_of_the_report_filter_equals_its_white_noise_gain():
    # quantisation error ~ white, variance Δ²/12; Σh² of H(z)·jω... = (a/T)² · 2/(2 − a)
    a = 1 - math.exp(-2 * math.pi * FC * T)
    want = math.sqrt(RES**2 / 12 * (a / T) ** 2 * 2 / (2 - a))
    got = noise_and_lag(BackwardDifference(), resolution_rad=RES, duration_s=60.0).noise_rms
    assert got == pytest.approx(want, rel=0.05)


@pytest.mark.parametrize("model, n", [("constant_velocity", 2), ("constant_acceleration", 3)])
def test_kalman_gain_is_the_limit_of_the_riccati_recursion(model, n):
    est = KalmanVelocity(model=model, psd=1.0)
    F, Q = kinematic_model(T, n, 1.0)
    H = np.eye(1, n)
    r = RES**2 / 12
    P = np.eye(n)
    for _ in range(20000):  # predict/update by hand
        K = P @ H.T / (H @ P @ H.T + r)
        P = F @ ((np.eye(n) - K @ H) @ P) @ F.T + Q
    np.testing.assert_allclose(est.gain(T), (P @ H.T / (H @ P @ H.T + r)).ravel(), rtol=1e-6)


def test_kinematic_model_noise_is_the_integral_of_the_continuous_one():
    """Q = ∫₀ᵀ e^{As} G Gᵀ e^{Aᵀs} ds by the trapezoid rule on a fine grid (q = 1)."""
    for n in (2, 3):
        A = np.diag(np.ones(n - 1), 1)
        G = np.eye(n)[:, -1:]
        s = np.linspace(0, T, 4001)
        E = np.eye(n) + A * s[:, None, None] + (A @ A) * (s[:, None, None] ** 2 / 2)  # A is nilpotent: exact
        integrand = E @ G @ G.T @ np.swapaxes(E, 1, 2)
        want = np.trapezoid(integrand, s, axis=0)
        np.testing.assert_allclose(kinematic_model(T, n, 1.0)[1], want, rtol=1e-6)
        np.testing.assert_allclose(kinematic_model(T, n, 1.0)[0], E[-1], atol=1e-15)


@pytest.mark.parametrize("model", ["constant_velocity", "constant_acceleration"])
def test_kalman_tracks_a_ramp_exactly_in_steady_state(model):
    est = KalmanVelocity(model=model, psd=1.0).start(T, np.array([FC]))
    for _ in range(3000):
        v = est.update(np.array([0.3 * T]))  # θ = 0.3 t, unquantised
    assert v[0] == pytest.approx(0.3, rel=1e-9)


def test_kalman_lags_no_more_than_the_report_filter_at_5_hz_with_less_noise():
    report = noise_and_lag(BackwardDifference())
    kalman = noise_and_lag(KalmanVelocity())
    assert kalman.lag_deg <= report.lag_deg + 0.05
    assert kalman.noise_rms < report.noise_rms


def test_servo_with_the_explicit_report_filter_equals_the_default_servo(robot, q_nominal, rng):
    model = robot.model
    gains = default_arm_gains(robot.n_arm)
    base = PIDGains.from_bandwidth(omega=10.0, zeta=1.0, n=3)
    a = JointServo(robot, model, gains, base, T, q_nominal)
    b = JointServo(robot, model, gains, base, T, q_nominal, velocity_estimator=BackwardDifference())
    ta, tb = np.zeros((1, robot.nv)), np.zeros((1, robot.nv))  # the servo runs on (N, ·) stacks
    q = q_nominal.copy()
    for _ in range(40):
        q = q + rng.normal(0, 1e-3, robot.nq)
        a.torque(q[None], q_nominal[None], ta)
        b.torque(q[None], q_nominal[None], tb)
        np.testing.assert_allclose(tb, ta, rtol=1e-12, atol=1e-9)


def test_servo_with_a_tachometer_uses_the_true_rates_and_refuses_to_run_without(robot, q_nominal):
    gains = PIDGains([1.0] * 6, [0.0] * 6, [2.0] * 6)
    base = PIDGains([1.0] * 3, [0.0] * 3, [2.0] * 3)
    servo = JointServo(robot, robot.model, gains, base, T, q_nominal, torque_limits=False,
                       velocity_estimator=Tachometer())
    still = JointServo(robot, robot.model, gains, base, T, q_nominal, torque_limits=False,
                       velocity_estimator=Tachometer())
    v = np.linspace(-1, 1, robot.nv)
    t1, t0 = np.zeros((1, robot.nv)), np.zeros((1, robot.nv))  # the servo runs on (N, ·) stacks
    qn = q_nominal[None]
    servo.torque(qn, qn, t1, v[None])
    still.torque(qn, qn, t0, np.zeros((1, robot.nv)))
    data = robot.model.createData()
    M = pin.crba(robot.model, data, q_nominal).diagonal()
    scale = np.r_[np.ones(3), M[3:]]
    np.testing.assert_allclose((t1 - t0)[0], -2.0 * v * scale, rtol=1e-12)  # only the K_D term differs
    with pytest.raises(ConfigurationError, match="tachometer estimator needs the true joint velocities"):
        servo.torque(qn, qn, t1)


def test_bad_estimator_settings_are_refused():
    with pytest.raises(ConfigurationError, match="Kalman model"):
        KalmanVelocity(model="constant_jerk")
    with pytest.raises(ConfigurationError, match="psd"):
        KalmanVelocity(psd=-1.0)

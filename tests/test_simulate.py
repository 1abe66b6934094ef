"""The closed-loop simulation: physics checks, the report's geometry, convergence, bad input."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from inertial_dr.sim.plant import RigidBodyPlant
import pytest

from inertial_dr.studies.cirsse130 import cases as X
from inertial_dr.kinematics.attitude import inertial_error
from inertial_dr import sim as S
from inertial_dr.bases.cart import CartBase
from inertial_dr.control import JdaggerLaw, JddagLaw, PIDGains, default_arm_gains
from inertial_dr.bases.disturbances import Sine, Step
from inertial_dr.core.errors import ConfigurationError, SimulationDivergedError
from inertial_dr.kinematics.poses import frame_pose
from inertial_dr.kinematics.jacobians import jacobian
from inertial_dr.studies.cirsse130.cart_puma import NOMINAL_THETA_DEG
from inertial_dr.metrics import settling_time

DEG = math.pi / 180


@pytest.fixture(scope="module")
def step10(robot):
    return S.simulate(X.scenario("step_10deg", duration_s=10.0), robot)


@pytest.fixture(scope="module")
def sine16_without(robot):
    return S.simulate(X.scenario("sine_10deg_16s", rejection=False), robot)


def q_nominal():
    return np.r_[0.0, 0.0, 0.0, np.radians(NOMINAL_THETA_DEG)]


def test_without_rejection_errors_are_pure_geometry(robot, sine16_without):
    """Without rejection the arm holds still: the error is the nominal end-effector rotated
    about the pan axis by the platform's actual angle, in closed form."""
    r = sine16_without
    q0 = q_nominal()
    p0 = frame_pose(robot, q0, "E")[:3, 3]
    axis_point = frame_pose(robot, q0, "2")[:3, 3]  # z_2 is the vertical pan axis
    pan = r.q[:, 1]
    c, s = np.cos(pan), np.sin(pan)
    rel = p0 - axis_point
    geometric = np.column_stack([c * rel[0] - s * rel[1], s * rel[0] + c * rel[1], np.full_like(c, rel[2])]) - rel
    # The arm servo deflects slightly under the platform's acceleration: a few mm at most.
    assert np.abs(r.error[:, :3] - geometric).max() < 3e-3
    np.testing.assert_allclose(r.error[:, 3], np.abs(pan), atol=0.1 * DEG)


def test_without_rejection_matches_table_5_4_in_magnitude(sine16_without):
    """The nominal pose was chosen so these magnitudes match (Y ≈ 12 cm, X ≈ 4.4 cm, φe ≈ 10°)."""
    e = sine16_without.error
    assert np.abs(e[:, 1]).max() == pytest.approx(0.1200, rel=0.15)
    assert np.abs(e[:, 0]).max() == pytest.approx(0.04414, rel=0.15)
    assert math.degrees(e[:, 3].max()) == pytest.approx(10.34, rel=0.05)


def test_10deg_step_converges_to_target(step10):
    e = step10.error
    assert np.abs(e[-1, :3]).max() < 1e-3  # within 1 mm
    assert e[-1, 3] < 0.1 * DEG  # within 0.1°
    assert np.abs(e[:, 1]).max() > 0.01  # the step did disturb the end-effector


def test_10deg_step_settling_times_are_in_the_required_band(step10):
    t_s = settling_time(step10.t, step10.error, X.STEP_ONSET_S)
    assert np.all((0.4 <= t_s) & (t_s <= 3.5)), t_s


def test_halving_the_step_changes_the_trajectory_by_less_than_0_1_mm(robot, step10):
    fine = S.simulate(X.scenario("step_10deg", duration_s=10.0, schedule=S.Schedule().refined(2)), robot)
    np.testing.assert_array_equal(fine.t, step10.t)  # the same controller schedule
    assert np.abs(fine.T_0_E[:, :3, 3] - step10.T_0_E[:, :3, 3]).max() < 1e-4


def _free_motion(robot, integrator, seconds=10.0, h=3e-4):
    plant = RigidBodyPlant(robot, integrator, gravity=False)
    model, data = plant.model, plant.data
    q = q_nominal()
    v = np.array([0.02, 0.1, -0.05, 0.5, -0.4, 0.3, 0.8, -0.6, 0.9])
    energy0 = pin.computeKineticEnergy(model, data, q, v)
    energies = []
    for _ in range(100):
        plant.step(q, v, np.zeros(9), h, int(round(seconds / h / 100)))
        energies.append(pin.computeKineticEnergy(model, data, q, v))
    return np.abs(np.array(energies) - energy0).max() / energy0


def test_semi_implicit_euler_conserves_energy_to_2e_4_without_torque_or_gravity(robot):
    """Symplectic Euler: the energy error stays bounded (measured 6e-5 over 10 s), no drift."""
    assert _free_motion(robot, "semi_implicit_euler") < 2e-4


def test_rk4_conserves_energy_to_1e_10_without_torque_or_gravity(robot):
    assert _free_motion(robot, "rk4", seconds=2.0) < 1e-10


def test_jddag_law_cancels_the_error_when_the_platform_is_nominal(robot, rng):
    """At η0 = true platform, ⁰J_{3,E} Δθ_d = K_c e exactly (J nonsingular): Eq. 3.6 inverts Eq. 3.1."""
    q = q_nominal()
    T_d = frame_pose(robot, q, "E")
    law = JddagLaw(Kc=0.7, sigma_min=0.1).bind(robot, q, T_d)
    for _ in range(5):
        T = T_d.copy()
        T[:3, 3] += rng.normal(0, 1e-3, 3)
        T[:3, :3] = pin.exp3(rng.normal(0, 1e-3, 3)) @ T[:3, :3]
        dtheta = law.delta_theta(q[3:], T)
        J = jacobian(robot, q, "3", "E", "0")
        np.testing.assert_allclose(J @ dtheta, 0.7 * inertial_error(T_d, T), atol=1e-12)


def test_save_and_load_round_trip(tmp_path, step10):
    path = step10.save(tmp_path / "run.npz")
    back = S.SimResult.load(path)
    for name in ("t", "q", "v", "tau", "q_setpoint", "T_0_E", "T_0_E_desired", "error", "delta_theta_d"):
        np.testing.assert_array_equal(getattr(back, name), getattr(step10, name))
    assert back.meta["scenario"]["name"] == "step_10deg_with"


def test_an_interrupted_save_leaves_no_file(tmp_path, step10, monkeypatch):
    target = tmp_path / "run.npz"

    def explode(f, **kwargs):
        f.write(b"half")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez_compressed", explode)
    with pytest.raises(KeyboardInterrupt):
        step10.save(target)
    assert list(tmp_path.iterdir()) == []


def test_loading_something_else_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, x=np.zeros(3))
    with pytest.raises(ConfigurationError, match="not a saved SimResult"):
        S.SimResult.load(bad)
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(ConfigurationError, match="is not a readable .npz archive"):
        S.SimResult.load(broken)
    with pytest.raises(FileNotFoundError, match="no saved run"):
        S.SimResult.load(tmp_path / "missing.npz")


def test_saved_files_get_the_usual_permissions(tmp_path, step10):
    """Atomic saves go through mkstemp (mode 0600); the final file must be shareable as usual."""
    import os

    mask = os.umask(0o022)
    try:
        path = step10.save(tmp_path / "run.npz")
    finally:
        os.umask(mask)
    assert (path.stat().st_mode & 0o777) == 0o644


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: S.Scenario(duration_s=1.0, disturbance=Step("elbow", 0.1)), "unknown platform joint"),
        (lambda: S.Scenario(duration_s=1.0, disturbance=Sine("pan", 0.1, -4.0)), "period_s must be > 0, got -4.0"),
        (lambda: JddagLaw(Kc=np.eye(5)), r"shape \(6, 6\)"),
        (lambda: JddagLaw(Kc=-np.eye(6)), "negative real part"),
        (lambda: JddagLaw(Kc=np.full((6, 6), np.nan)), "NaN"),
        (lambda: JddagLaw(Kc=None), "real number"),
        (lambda: JdaggerLaw(sigma_min="abc"), "sigma_min must be a number"),
        (lambda: JdaggerLaw(sigma_min=None), "sigma_min must be a number"),
        (lambda: JddagLaw(sigma_min=-0.1), "sigma_min"),
        (lambda: S.Scenario(duration_s=-1.0), "duration_s must be > 0"),
        (lambda: S.Scenario(duration_s=float("nan")), "duration_s must be finite"),
        (lambda: S.Scenario(duration_s="10"), "duration_s must be a number"),
        (lambda: S.Scenario(duration_s=1e-6), "between one base tick"),
        (lambda: S.Scenario(duration_s=1e300), "between one base tick"),
        (lambda: S.Scenario(duration_s=1.0, theta0=[1j, 0, 0, 0, 0, 0]), "theta0 must be a finite real"),
        (lambda: S.Scenario(duration_s=1.0, base=CartBase(eta0=np.zeros(2))), r"eta0 must have shape \(3,\)"),
        (lambda: S.Scenario(duration_s=1.0, base={"kind": "cart"}), "base must be a Base, got dict"),
        (lambda: S.Scenario(duration_s=1.0, integrator="euler"), "integrator"),
        (lambda: S.Scenario(duration_s=1.0, gravity="false"), "gravity must be True or False"),
        (lambda: S.Scenario(duration_s=1.0, law="jddag"), "law must be a KinematicLaw"),
        (lambda: S.Scenario(duration_s=1.0, log_every=0), "log_every must be >= 1"),
        (lambda: S.SensorModel(seed=-1), "seed must be >= 0"),
        (lambda: S.Schedule(servo_ticks=997, sensor_ticks=991, law_ticks=983), "repeat only every"),
    ],
)
def test_invalid_scenarios_are_refused_before_anything_runs(make, message):
    with pytest.raises(ConfigurationError, match=message):
        make()


def test_a_diverging_run_stops_with_when_and_where_and_keeps_the_partial_result(robot):
    with pytest.raises(SimulationDivergedError) as info:
        S.simulate(X.step_scenario(70.0, duration_s=6.0), robot)
    err = info.value
    assert "diverged at t =" in str(err) and "past its limit" in str(err)
    assert 0.5 < err.time_s < 6.0
    assert len(err.partial) > 10 and err.partial.t[-1] <= err.time_s
    assert np.all(np.isfinite(err.partial.q))


def test_sensor_delay_degrades_rejection_and_noise_is_seeded(robot):
    base = X.scenario("step_10deg", duration_s=2.0)
    clean = S.simulate(base, robot)
    delayed = S.simulate(base.with_(sensor=S.SensorModel(delay_s=0.05)), robot)
    assert np.abs(delayed.error[:, 1]).max() > np.abs(clean.error[:, 1]).max()
    noisy = base.with_(sensor=S.SensorModel(noise_position_m=1e-3, seed=3))
    a, b = S.simulate(noisy, robot), S.simulate(noisy, robot)
    np.testing.assert_array_equal(a.q, b.q)
    assert not np.array_equal(a.q, clean.q)


def test_the_logged_schedule_is_the_sensor_rate_and_setpoints_follow_the_disturbance(step10):
    np.testing.assert_allclose(np.diff(step10.t), 0.0036, atol=1e-12)
    sp = step10.q_setpoint[:, 1]
    assert sp[step10.t < X.STEP_ONSET_S - 0.01].max() == 0.0
    assert sp[-1] == pytest.approx(10 * DEG)


def test_the_event_pattern_is_the_reports_multi_rate_schedule():
    schedule = S.Schedule()
    assert schedule.hyperperiod_ticks == 1020 and schedule.hyperperiod_s == pytest.approx(0.306)
    pattern = [(e.tick, e.sensor, e.law, e.servo) for e in schedule.events()]
    offsets = [p[0] for p in pattern]
    assert offsets == sorted(set(offsets)) and pattern[0] == (0, True, True, True)
    for column, every in ((1, 12), (2, 17), (3, 15)):
        hits = [p[0] for p in pattern if p[column]]
        assert hits == list(range(0, 1020, every))
    assert not any(e.law for e in schedule.events(law=False))
    phases = [e.law_phase for e in schedule.events() if e.servo]
    assert phases[:3] == [0.0, 15 / 17, 13 / 17]  # servo ticks 0, 15, 30 within law periods of 17


def test_servo_gains_outside_their_stable_range_are_refused(robot):
    too_stiff = default_arm_gains(6).scaled(60.0)
    with pytest.raises(ConfigurationError, match="arm_gains are outside their stable range"):
        S.simulate(S.Scenario(duration_s=0.1, arm_gains=too_stiff), robot)
    q0 = q_nominal()
    soft = CartBase().servo_gains(robot, q0)
    wild = PIDGains(soft.kp * 1e4, soft.ki, soft.kd, soft.velocity_filter_hz)
    with pytest.raises(ConfigurationError, match="base gains are outside their stable range"):
        S.simulate(S.Scenario(duration_s=0.1, base=CartBase(gains=wild)), robot)
    S.simulate(S.Scenario(duration_s=0.1, base=CartBase(gains=soft)), robot)  # the defaults pass


def test_a_base_motion_no_plant_integrates_is_refused_by_name(robot):
    from dataclasses import dataclass
    from typing import ClassVar

    from inertial_dr.sim.batch import simulate_batch
    from inertial_dr.sim.plant import plant_for

    @dataclass(frozen=True)
    class Teleported(CartBase):  # a base kind the plants do not know
        kind: ClassVar[str] = "teleported"
        motion: ClassVar[str] = "magic"

    with pytest.raises(ConfigurationError, match="no plant integrates a 'teleported' base whose joints are magic"):
        plant_for(robot, Teleported())
    with pytest.raises(ConfigurationError, match="no plant integrates a 'teleported' base whose joints are magic"):
        simulate_batch([S.Scenario(duration_s=0.1, base=Teleported())] * 2, robot)


def test_a_state_that_blows_up_between_checks_is_a_divergence_not_a_law_error():
    """A plant whose state turns NaN mid-hyperperiod: the law must not see it (its kernels refuse
    non-finite input with a ShapeError); the run is reported as diverged, with its partial log."""
    class Exploding(RigidBodyPlant):
        def acceleration(self, Q, V, TAU, t):
            a = super().acceleration(Q, V, TAU, t)
            return a * np.nan if t > 0.05 else a

    from inertial_dr.robots import load_robot

    robot = load_robot()
    sc = S.Scenario(duration_s=0.3, disturbance=Sine("pan", 0.05, 1.0))
    with pytest.raises(SimulationDivergedError, match="the state became NaN/inf") as caught:
        S.simulate(sc, robot, plant=Exploding(robot))
    assert 0.05 < caught.value.time_s < 0.07 and len(caught.value.partial) > 5

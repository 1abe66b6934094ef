"""The MRU sensor source against independent oracles: its noise and bias RMS within chi-square
intervals of the stated figures (the deck reading recovered through matrix inverses and SciPy's
Euler angles), its lag against the first-order response to a ramp and a sine in closed form, its
own samples at k / rate against exact fractions (in a run, too: the deck's state there), and a
perfect MRU's run bit for bit the stand-in's."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import chi2

import inertial_dr as idr
from inertial_dr.bases.ship import ShipBase
from inertial_dr.bases.waves import SeaState
from inertial_dr.control.laws import LAWS
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.sim import Scenario, SensorModel, simulate
from inertial_dr.sim.sensor import EndPointSensor

DT, TICKS = 0.0003, 12  # the report's base tick and sensor period (3.6 ms)
PERIOD = DT * TICKS
FIELDS = ("t", "q", "v", "tau", "q_setpoint", "T_0_E", "error", "delta_theta_d")


def _pose(angles_zyx, p) -> np.ndarray:
    """Trans(p) Rz Ry Rx, built by SciPy (an independent Euler convention)."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("ZYX", angles_zyx).as_matrix()
    T[:3, 3] = p
    return T


DECK = _pose([0.3, -0.05, 0.08], [1.0, -2.0, 0.4])  # yaw, pitch, roll; x, y, z
TOOL = DECK @ _pose([0.4, 0.2, -0.1], [0.3, 0.1, 0.6])  # the arm's part T_m_E, fixed


def _deck_true(T_0_m: np.ndarray) -> np.ndarray:
    """[roll, pitch, yaw, x, y, z] of poses (..., 4, 4), by SciPy."""
    yaw, pitch, roll = np.moveaxis(Rotation.from_matrix(T_0_m[..., :3, :3]).as_euler("ZYX"), -1, 0)
    return np.concatenate([np.stack([roll, pitch, yaw], -1), T_0_m[..., :3, 3]], -1)


def _deck_read(reading: np.ndarray, T_0_m: np.ndarray, T_true: np.ndarray) -> np.ndarray:
    """The MRU's deck readings behind tool readings (..., 4, 4), [roll, pitch, yaw, x, y, z]:
    T̂_0_m = T̂_0_E (T_0_m⁻¹ T_0_E)⁻¹, by matrix inverses."""
    return _deck_true(reading @ np.linalg.inv(np.linalg.inv(T_0_m) @ T_true))


def _chi2_bounds(n: int, level: float = 0.999) -> tuple[float, float]:
    """The two-sided interval of s/σ for n samples of known mean 0 (n s² / σ² ~ χ²_n)."""
    a = (1 - level) / 2
    return math.sqrt(chi2.ppf(a, n) / n), math.sqrt(chi2.ppf(1 - a, n) / n)


NOISE = np.array([3e-4, 5e-4, 8e-4, 0.02, 0.03, 0.05])  # roll, pitch, yaw (rad); surge, sway, heave (m)


def test_the_noise_rms_of_many_samples_is_the_stated_one_on_each_axis():
    model = SensorModel(source="mru", mru_noise_angle_rad=NOISE[:3], mru_noise_position_m=NOISE[3:], seed=11)
    sensor = EndPointSensor(model, np.eye(4), DT, TICKS)
    n = 4000
    errors = _deck_read(np.array([sensor.read(TOOL, DECK) for _ in range(n)]), DECK, TOOL) - _deck_true(DECK)
    ratio = np.sqrt((errors**2).mean(axis=0)) / NOISE
    low, high = _chi2_bounds(n)
    assert np.all((low < ratio) & (ratio < high)), ratio
    # white: successive samples uncorrelated (|r| < 4/√n)
    r = [np.corrcoef(errors[:-1, i], errors[1:, i])[0, 1] for i in range(6)]
    assert np.abs(r).max() < 4 / math.sqrt(n)


def test_slow_noise_is_the_gauss_markov_recurrence_sampled_at_its_own_instants():
    """A second implementation: the exact recurrence written out on the generator's own draws
    (the bias first, then one standard normal per axis per sample), at uneven instants."""
    from inertial_dr.sim.mru import MotionReference

    tau_n = 0.4
    t = np.cumsum(np.r_[0.0, np.random.default_rng(3).uniform(0.001, 0.05, 300)])
    mru = MotionReference(NOISE, np.zeros(6), 0.0, np.random.default_rng(8), correlation_s=tau_n)
    got = np.array([mru.sample(DECK, tk) for tk in t]) - C0_OF_DECK
    draws = np.random.default_rng(8)
    draws.standard_normal(6)  # the bias draw (times a zero bias)
    n = draws.standard_normal(6) * NOISE
    expected = [n]
    for dt in np.diff(t):
        phi = math.exp(-dt / tau_n)
        n = phi * n + math.sqrt(1 - phi**2) * draws.standard_normal(6) * NOISE
        expected.append(n)
    np.testing.assert_allclose(got, np.array(expected), rtol=0, atol=1e-12)


def test_slow_noise_keeps_its_rms_and_decorrelates_as_exp_minus_lag_over_tau():
    """Stationary statistics, against the closed forms: RMS = noise (χ² interval on the
    effective number of independent samples) and the lag-k autocorrelation exp(−kΔ/τ_n)."""
    from inertial_dr.sim.mru import MotionReference

    tau_n, dt, n = 0.05, 0.005, 60_000
    mru = MotionReference(NOISE, np.zeros(6), 0.0, np.random.default_rng(21), correlation_s=tau_n)
    e = np.array([mru.sample(DECK, k * dt) for k in range(n)]) - C0_OF_DECK
    phi = math.exp(-dt / tau_n)
    independent = int(n * (1 - phi) / (1 + phi))  # the AR(1) variance's effective sample size
    low, high = _chi2_bounds(independent)
    ratio = np.sqrt((e**2).mean(axis=0)) / NOISE
    assert np.all((low < ratio) & (ratio < high)), ratio
    for k in (1, 10, 20):
        r = np.array([np.corrcoef(e[:-k, i], e[k:, i])[0, 1] for i in range(6)])
        assert np.abs(r - phi**k).max() < 0.06, (k, r, phi**k)  # Bartlett: 1σ ≈ 0.013 here


def test_presets_take_the_slow_noise_and_zero_correlation_is_the_white_model():
    from inertial_dr.sim.mru import PRESET_CORRELATION_S, MotionReference

    assert SensorModel.mru("mru5").mru_noise_correlation_s == PRESET_CORRELATION_S == 2.0
    white = MotionReference(NOISE, NOISE, 0.0, np.random.default_rng(5))
    zero = MotionReference(NOISE, NOISE, 0.0, np.random.default_rng(5), correlation_s=0.0)
    for k in range(20):
        np.testing.assert_array_equal(white.sample(DECK, k * 0.005), zero.sample(DECK, k * 0.005))


def test_the_bias_is_drawn_once_per_run_with_the_stated_spread():
    bias = np.array([2e-4, 4e-4, 1e-3, 0.01, 0.02, 0.03])
    model = lambda seed: SensorModel(source="mru", mru_bias_angle_rad=bias[:3],  # noqa: E731
                                     mru_bias_position_m=bias[3:], seed=seed)
    runs = 1000
    readings = []
    for seed in range(runs):
        sensor = EndPointSensor(model(seed), np.eye(4), DT, TICKS)
        readings.append([sensor.read(TOOL, DECK) for _ in range(2)])
    first, later = np.moveaxis(_deck_read(np.array(readings), DECK, TOOL), 1, 0)
    np.testing.assert_allclose(later, first, atol=1e-12)  # no noise: the bias holds through the run
    ratio = np.sqrt(((first - _deck_true(DECK)) ** 2).mean(axis=0)) / bias
    low, high = _chi2_bounds(runs)
    assert np.all((low < ratio) & (ratio < high)), ratio


def _deck_at(c) -> np.ndarray:
    """The deck pose of coordinates [roll, pitch, yaw, x, y, z] (SciPy's Euler angles)."""
    return _pose(np.asarray(c)[2::-1], np.asarray(c)[3:])


C0 = _deck_true(DECK)
C0_OF_DECK = C0  # what MotionReference reads from DECK exactly, as SciPy's Euler angles give it
SLOPE = np.array([0.01, -0.02, 0.03, 0.05, -0.1, 0.2])  # per second: rad/s, m/s


@pytest.mark.parametrize("lag_s", [0.005, 0.02])
def test_the_lag_of_a_ramp_is_the_closed_form_first_order_response(lag_s):
    """A deck at rest, then a ramp from t = 0 on, read at the sensor ticks (a sample each): each
    axis lags as τ ẏ = c − y from y(0) = c(0), y(t) = c0 + a (t − τ (1 − e^{−t/τ})), to rounding.
    A lag that held each tick's input over the interval before it would be off by 1.6e-4 m of
    heave at the first tick, far beyond the 1e-12."""
    sensor = EndPointSensor(SensorModel(source="mru", lag_s=lag_s), np.eye(4), DT, TICKS)
    arm = np.linalg.inv(DECK) @ TOOL
    for k in range(40):
        t = k * PERIOD
        deck = _deck_at(C0 + SLOPE * t)
        got = _deck_read(sensor.read(deck @ arm, deck), deck, deck @ arm)
        want = C0 + SLOPE * (t - lag_s * (1 - math.exp(-t / lag_s)))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12, err_msg=f"tick {k}")


def test_the_lag_of_a_sine_at_the_mrus_own_rate_is_the_closed_form_response():
    """A sine c = A sin ωt on each axis, sampled at 200 Hz (Δ = 5 ms) through τ = 20 ms:
    y = A (sin ωt − ωτ cos ωt + ωτ e^{−t/τ}) / (1 + ω²τ²). The lag is exact for an input linear
    between samples; the sine is off its chords by at most A ω² Δ² / 8, and a filter of unit DC
    gain and positive impulse response passes at most that (the tolerance). Holding each
    sample's input over the interval before it would be off by about A ω Δ / 2 = 1.6e-3."""
    amplitude, omega, tau, rate = np.array([0.05, 0.1, 0.02, 0.1, 0.05, 0.1]), 2 * math.pi, 0.02, 200.0
    model = SensorModel(source="mru", rate_hz=rate, lag_s=tau)
    sensor = EndPointSensor(model, np.eye(4), DT, TICKS)
    arm = np.linalg.inv(DECK) @ TOOL
    bound = amplitude.max() * omega**2 / rate**2 / 8
    for k in range(200):
        t = k / rate
        deck = _deck_at(C0 + amplitude * math.sin(omega * t))
        sensor.sample(deck @ arm, t, deck)
        got = _deck_read(sensor.read(deck @ arm, deck, t), deck, deck @ arm) - C0
        wt = omega * tau
        want = amplitude * (math.sin(omega * t) - wt * math.cos(omega * t) + wt * math.exp(-t / tau)) / (1 + wt**2)
        np.testing.assert_allclose(got, want, rtol=0, atol=bound, err_msg=f"sample {k}")


def test_the_lag_weights_are_the_integral_of_the_impulse_response():
    """a and b against the convolution of e^{−s/τ}/τ with the chord, by SciPy's quadrature."""
    from scipy.integrate import quad

    from inertial_dr.sim.mru import lag_weights

    for interval, tau in ((0.005, 0.005), (0.005, 0.02), (1e-6, 0.02), (0.1, 0.005)):
        beta, a, b = lag_weights(interval, tau)
        kernel = lambda s: math.exp(-(interval - s) / tau) / tau  # noqa: E731
        want_a = quad(lambda s: kernel(s) * s / interval, 0, interval, epsabs=1e-14)[0]
        want_b = quad(lambda s: kernel(s) * (1 - s / interval), 0, interval, epsabs=1e-14)[0]
        assert (beta, a, b) == pytest.approx((math.exp(-interval / tau), want_a, want_b), rel=1e-9, abs=1e-14)


@pytest.mark.parametrize("rate_hz, delay_s", [(50.0, 0.0), (120.0, 0.007), (200.0, 0.0), (1000.0, 0.0021)])
def test_the_mru_reads_its_newest_own_sample_arrived_while_the_encoders_stay_fresh(rate_hz, delay_s):
    """Own samples of the deck at j / rate (its task's instants), each arriving delay_s later; the
    deck and the arm move every tick: a sensor tick at t_k reads the deck pose of the newest
    sample arrived by then (exact in fractions) composed with the arm's part now, and the initial
    pose before the first. Rates above the sensor tick's (277.8 Hz) sample between the ticks."""
    model = SensorModel(source="mru", rate_hz=rate_hz, delay_s=delay_s)
    (task,) = model.tasks()
    assert task.period_s == 1.0 / rate_hz
    start = _pose([0.0, 0.0, 0.0], [9.0, 9.0, 9.0])
    sensor = EndPointSensor(model, start, DT, TICKS)
    period, rate = Fraction(3, 10000) * TICKS, Fraction(rate_hz).limit_denominator()
    delay = Fraction(delay_s).limit_denominator()
    deck = lambda t: _deck_at(C0 + SLOPE * t + [0.0, 0.0, 0.0, 0.0, 0.3 * t * t, 0.0])  # noqa: E731
    arm = lambda t: _pose([0.0, 0.5 * t, 0.0], [0.5, 0.0, 0.3 + t])  # noqa: E731
    samples = iter(task.times(-1.0, 1.0))
    tau = next(samples)
    for k in range(120):
        t_k = k * period
        while tau <= float(t_k) + 1e-12:  # the schedule runs each own sample before the tick's reading
            sensor.sample(deck(tau) @ arm(tau), tau, deck(tau))
            tau = next(samples)
        got = sensor.read(deck(float(t_k)) @ arm(float(t_k)), deck(float(t_k)), float(t_k))
        newest = math.floor((t_k - delay) * rate)
        want = start if newest < 0 else deck(float(Fraction(newest) / rate)) @ arm(float(t_k))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12, err_msg=f"tick {k}")


def _deck_samples(scenario, monkeypatch) -> dict:
    """The true deck poses an MRU's own samples took in a run, by instant (exact to 1e-12)."""
    from inertial_dr.sim.mru import MotionReference

    seen, original = {}, MotionReference.sample

    def record(self, T_0_m, t):
        seen[t] = np.array(T_0_m)
        return original(self, T_0_m, t)

    monkeypatch.setattr(MotionReference, "sample", record)
    simulate(scenario)
    monkeypatch.undo()
    return seen


def test_in_a_run_the_mru_samples_the_deck_at_its_own_instants(monkeypatch):
    """An MRU 5 at 200 Hz (5 ms: 16⅔ base ticks) samples at k / 200 s exactly (fractions) under event
    steps, and the deck it samples equals a tick-RK4 reference's on a grid (1/3 of the tick) on
    which the instants are ticks; Euler at the tick samples at the first tick at or after each."""
    robot = idr.load_robot(base="ship")
    sc = Scenario(duration_s=0.06, robot=robot, base=_ship(robot), law=LAWS["dls"](), sensor=SensorModel.mru("mru5"))
    got = _deck_samples(sc, monkeypatch)
    last_event = max(n for n in range(sc.n_ticks) if n % 12 == 0 or n % 15 == 0 or n % 17 == 0) * Fraction(3, 10000)
    want = [k * Fraction(1, 200) for k in range(100) if k * Fraction(1, 200) <= last_event]
    assert len(got) == len(want) == 12
    np.testing.assert_allclose(sorted(got), [float(t) for t in want], rtol=0, atol=1e-12)
    ref = _deck_samples(sc.with_(integrator="rk4", schedule=sc.schedule.refined(3)), monkeypatch)
    for t, t_ref in zip(sorted(got), sorted(ref), strict=True):
        assert t == pytest.approx(t_ref, abs=1e-12)
        np.testing.assert_allclose(got[t], ref[t_ref], rtol=0, atol=1e-9)
    assert np.abs(got[sorted(got)[1]] - got[0.0]).max() > 1e-6  # the deck moves between samples
    euler = _deck_samples(sc.with_(integrator="semi_implicit_euler"), monkeypatch)
    np.testing.assert_allclose(sorted(euler), [math.ceil(t / Fraction(3, 10000)) * 3e-4 for t in want], atol=1e-12)


def _ship(robot):
    return ShipBase(SeaState(hs_m=1.0, tp_s=6.0, n_frequencies=20, seed=4), ramp_s=0.1)


@pytest.mark.parametrize("delay_s", [0.0, 0.0036])
def test_a_perfect_mru_runs_bit_for_bit_as_the_standin(delay_s):
    robot = idr.load_robot(base="ship")
    sc = Scenario(duration_s=0.25, robot=robot, base=_ship(robot), law=LAWS["dls"](),
                  sensor=SensorModel(delay_s=delay_s))
    standin = simulate(sc)
    mru = simulate(sc.with_(sensor=SensorModel(source="mru", delay_s=delay_s, seed=3)))
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(mru, name), getattr(standin, name), err_msg=name)
    noisy = simulate(sc.with_(sensor=SensorModel.mru("mru5")))
    assert not np.array_equal(noisy.q, standin.q)  # the comparison can fail


def test_presets_have_the_datasheet_figures():
    """Kongsberg Seatex, "5th generation MRU products" (2013): roll and pitch 0.02° (MRU 5),
    0.01° (MRU 5+), 0.08° (MRU 3); heave 5 cm; 200 Hz."""
    for name, roll_pitch_deg in (("mru5", 0.02), ("mru5plus", 0.01), ("mru3", 0.08)):
        m = SensorModel.mru(name, seed=2)
        assert (m.source, m.rate_hz, m.seed) == ("mru", 200.0, 2)
        assert m.mru_noise_angle_rad[:2] == pytest.approx((math.radians(roll_pitch_deg),) * 2, rel=1e-12)
        assert m.mru_noise_position_m[2] == 0.05
        assert m.mru_bias_position_m == (0.0, 0.0, 0.0)  # heave, surge and sway are zero-mean outputs


@pytest.mark.parametrize("kwargs, message", [
    (dict(source="mru", mru_noise_position_m=(0.01, -0.02, 0.05)), "mru_noise_position_m must be >= 0 on every axis"),
    (dict(source="mru", mru_bias_angle_rad=(0.01, 0.02)), r"mru_bias_angle_rad must have shape \(3,\)"),
    (dict(source="mru", mru_noise_angle_rad=(0.0, math.nan, 0.0)), "mru_noise_angle_rad contains NaN"),
    (dict(source="mru", lag_s=-0.01), "lag_s must be >= 0"),
    (dict(source="mru", mru_noise_correlation_s=-1.0), "mru_noise_correlation_s must be >= 0"),
    (dict(source="direct", mru_noise_correlation_s=1.0), "MRU parameters apply to the 'mru' sensor source"),
    (dict(source="direct", lag_s=0.01), "MRU parameters apply to the 'mru' sensor source, not 'direct'"),
    (dict(mru_noise_angle_rad=(0.0, 0.0, 0.0)), "MRU parameters apply to the 'mru' sensor source, not 'standin'"),
    (dict(source="mru", noise_position_m=0.01), "an MRU's is mru_noise_position_m and mru_noise_angle_rad"),
])
def test_bad_mru_settings_are_refused_in_one_line(kwargs, message):
    with pytest.raises(ConfigurationError, match=message) as info:
        SensorModel(**kwargs)
    assert "\n" not in str(info.value)


def test_an_unknown_preset_is_refused():
    with pytest.raises(ConfigurationError, match="MRU preset must be one of mru5, mru5plus, mru3, got 'mru9'"):
        SensorModel.mru("mru9")


def test_an_mru_on_a_base_with_no_deck_is_refused():
    with pytest.raises(ConfigurationError, match=r"the MRU sensor needs the deck mount .*cart_puma has base joints") \
            as info:
        simulate(Scenario(duration_s=0.05, sensor=SensorModel.mru()))
    assert "\n" not in str(info.value)


def test_an_mru_read_without_the_mount_pose_is_refused():
    sensor = EndPointSensor(SensorModel.mru(), np.eye(4), DT, TICKS)
    with pytest.raises(ConfigurationError, match="the mru sensor needs the mount pose"):
        sensor.read(np.eye(4))


def test_the_sea_state_map_measures_through_an_mru5_unless_told_otherwise():
    from inertial_dr.studies.seastate.cells import SeaStateSetup, cell_scenario, ship_robot

    robot = ship_robot("cart_puma")
    setup = SeaStateSetup(record_s=2.0, ramp_s=1.0, n_frequencies=20, seed=5)
    assert setup.sensor == "mru5"
    first, second = (cell_scenario(robot, "dls", 1.0, 8.0, 180.0, setup, k).sensor for k in (0, 1))
    assert first == SensorModel.mru("mru5", seed=5) and second.seed == 6  # each record its own draws
    assert "Kongsberg Seatex MRU 5" in setup.sensor_summary()
    perfect = SeaStateSetup(record_s=2.0, ramp_s=1.0, n_frequencies=20, sensor="perfect")
    assert cell_scenario(robot, "dls", 1.0, 8.0, 180.0, perfect).sensor == SensorModel()
    with pytest.raises(ConfigurationError, match="sensor must be one of"):
        SeaStateSetup(sensor="gyro")


def test_an_mru_scenario_round_trips_through_a_file(tmp_path):
    from inertial_dr.sim.scenario_file import load_scenario, save_scenario, scenario_to_dict

    robot = idr.load_robot(base="ship")
    sc = Scenario(duration_s=0.1, robot="ship_cart_puma", base=_ship(robot), sensor=SensorModel.mru("mru3", seed=4))
    back = load_scenario(save_scenario(sc, tmp_path / "mru.toml"))
    assert back.sensor == sc.sensor and scenario_to_dict(back) == scenario_to_dict(sc)
    np.testing.assert_array_equal(simulate(back).q, simulate(sc).q)


def test_pinocchio_builds_the_deck_rotation_the_mru_reads():
    """The MRU reads the deck frame's Z-Y-X angles: they are the deck joints' (yaw, pitch, roll)."""
    from inertial_dr.sim.mru import deck_angles

    from inertial_dr.studies.seastate.cells import ship_robot

    robot = ship_robot("cart_puma")
    q = robot.nominal_q.copy()
    q[robot.base_q] = [0.1, 0.2, 0.3, 0.25, -0.15, 0.05]  # x, y, z, yaw, pitch, roll
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    R = data.oMf[robot.frame_id(robot.roles.mount)].rotation
    np.testing.assert_allclose(deck_angles(R), [0.05, -0.15, 0.25], atol=1e-14)

"""The recorded-motion base: a 6-DOF motion log (t, x, y, z, roll, pitch, yaw) as a prescribed
base. Oracles: the analytic motion the log was sampled from (the cubic spline's error bounds),
the ship base whose own motion the log records, and the refusals of bad logs."""

from __future__ import annotations

import numpy as np
import pytest

import inertial_dr as idr
from inertial_dr.bases.recorded import MotionLog, RecordedMotionBase
from inertial_dr.bases.ship import ShipBase, deck_coordinates
from inertial_dr.bases.waves import SeaState
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.sim import Scenario, simulate

OMEGA = np.array([0.9, 1.1, 0.7, 1.3, 0.8, 0.5])  # rad/s, one per degree of freedom
AMPLITUDE = np.array([0.3, 0.2, 0.5, 0.05, 0.04, 0.02])  # m, rad
R_DECK = np.array([5.0, 2.0, 3.0])


def analytic(t):
    s, c = np.sin(np.outer(t, OMEGA)), np.cos(np.outer(t, OMEGA))
    return AMPLITUDE * s, AMPLITUDE * OMEGA * c, -AMPLITUDE * OMEGA**2 * s


def write_log(path, t, eta, degrees=False):
    names = ["t", "x", "y", "z"] + ([f"{a}_deg" for a in ("roll", "pitch", "yaw")] if degrees else ["roll", "pitch", "yaw"])
    values = eta.copy()
    if degrees:
        values[:, 3:] = np.degrees(values[:, 3:])
    rows = [",".join(names)] + [",".join(repr(float(x)) for x in (ti, *row)) for ti, row in zip(t, values)]
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def log_path(tmp_path_factory):
    t = np.arange(0.0, 30.0 + 1e-9, 0.01)  # 100 Hz, as an MRU writes
    return write_log(tmp_path_factory.mktemp("log") / "mru.csv", t, analytic(t)[0])


@pytest.mark.parametrize("degrees", [False, True])
def test_the_spline_reproduces_the_motion_the_log_sampled(tmp_path, log_path, degrees):
    """Cubic-spline bounds at 100 Hz for these frequencies: positions ~1e-10, rates ~1e-7,
    accelerations ~1e-4 of the amplitudes (O(h⁴), O(h³), O(h²))."""
    path = log_path if not degrees else write_log(tmp_path / "deg.csv", np.arange(0, 30.001, 0.01),
                                                  analytic(np.arange(0, 30.001, 0.01))[0], degrees=True)
    base = RecordedMotionBase(str(path), deck_position_m=R_DECK)
    t = np.linspace(1.0, 29.0, 997)  # between samples, away from the spline's end conditions
    got = base.trajectory(t)
    want = deck_coordinates(*analytic(t), R_DECK)
    for g, w, tol in zip(got, want, (1e-9, 1e-6, 1e-4)):
        np.testing.assert_allclose(g, w, rtol=0, atol=tol)


def test_a_run_on_the_log_of_a_ships_motion_follows_the_ship_run(tmp_path):
    """The log records the ship base's own motion; the closed loop on it gives the ship run's tool
    error to the spline's accuracy, which converges as the log's sample period shrinks (O(h³) for
    the accelerations the arm's dynamics see: 1.0e-7 m at 100 Hz, 1.4e-8 m at 200 Hz)."""
    ship = ShipBase(SeaState(hs_m=1.5, tp_s=7.0, n_frequencies=30, seed=1), deck_position_m=R_DECK, ramp_s=2.0)
    robot = idr.load_robot(base="ship")
    a = simulate(Scenario(duration_s=2.5, robot=robot, base=ship))
    assert np.abs(a.error).max() > 1e-2  # the sea does move the tool
    gaps = []
    for dt in (0.01, 0.005):
        t = np.arange(0.0, 3.02, dt)
        base = RecordedMotionBase(str(write_log(tmp_path / "ship.csv", t, ship.ship_motion(t)[0])), R_DECK)
        gaps.append(np.abs(simulate(Scenario(duration_s=2.5, robot=robot, base=base)).error - a.error).max())
    assert gaps[0] < 3e-7 and gaps[1] < gaps[0] / 4


@pytest.mark.parametrize("edit, message", [
    (lambda t, e: (t[::-1].copy(), e), "times must increase; row 2 goes back"),
    (lambda t, e: (np.r_[t[:5], t[4], t[6:]], e), "row 6 repeats"),
    (lambda t, e: (t, np.where(np.arange(t.size)[:, None] == 7, np.nan, e)), "row 8 has a value that is not finite"),
    (lambda t, e: (np.r_[t[:50], t[50:] + 2.0], e), "a gap of 2.01 s"),
    (lambda t, e: (t, e + np.where(np.arange(t.size)[:, None] >= 9, [0, 0, 0, 0, 0, 2 * np.pi], 0)),
     "yaw jumps by 6.28 rad.*unwrap"),
    (lambda t, e: (t[:3], e[:3]), "at least 4 samples"),
])
def test_a_bad_log_is_refused_with_one_line(tmp_path, edit, message):
    t = np.arange(0.0, 2.0, 0.01)
    t, eta = edit(t, analytic(t)[0])
    with pytest.raises(ConfigurationError, match=message):
        RecordedMotionBase(str(write_log(tmp_path / "bad.csv", t, eta)))


@pytest.mark.parametrize("text, message", [
    (b"t,x,y,z,roll,pitch\n0,0,0,0,0,0\n", "the header needs yaw"),
    (b"t,x,y,z,roll,pitch,yaw\n0,0,0,0,0,0,abc\n", "row 2 is not all numbers"),
    (b"t,x,y,z,roll,pitch,yaw\n0,0,0\n", "row 2 has 3 values"),
    (b"t,x,y,z,roll,pitch,yaw\n0,0,0,0,0,0,\xff\n", "not UTF-8"),
    (b"", "empty"),
])
def test_a_malformed_file_is_refused_with_one_line(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_bytes(text)
    with pytest.raises(ConfigurationError, match=message):
        MotionLog.read(path)


def test_a_run_longer_than_the_log_and_a_robot_off_the_deck_are_refused(log_path):
    base = RecordedMotionBase(str(log_path), start_s=25.0)
    with pytest.raises(ConfigurationError, match="longer than the 5 s the recorded base.s motion covers"):
        simulate(Scenario(duration_s=6.0, robot="ship_cart_puma", base=base))
    with pytest.raises(ConfigurationError, match="recorded-motion base needs the deck mount"):
        simulate(Scenario(duration_s=0.1, base=base))
    with pytest.raises(ConfigurationError, match="outside the log"):
        RecordedMotionBase(str(log_path), start_s=40.0)


def test_a_scenario_file_names_the_log_and_runs_as_from_python(tmp_path, log_path):
    from inertial_dr.sim.scenario_file import load_scenario, save_scenario

    sc = Scenario(duration_s=0.3, robot="ship_cart_puma", base=RecordedMotionBase(str(log_path), R_DECK))
    back = load_scenario(save_scenario(sc, tmp_path / "rec.toml"))
    assert back.base.log == str(log_path) and np.array_equal(back.base.deck_position_m, R_DECK)
    np.testing.assert_array_equal(simulate(back).q, simulate(sc).q)

"""A part's own periodic task (a direct sensor at 20 Hz) runs at its own instants: between the
schedule's events when the scheme steps from event to event, at the first tick at or after them
when it steps on the tick; the sample it takes is the state at that instant."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from inertial_dr.bases.ship import ShipBase
from inertial_dr.bases.waves import SeaState
from inertial_dr.control.laws import JdaggerLaw
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.sim import Scenario, SensorModel, simulate
from inertial_dr.sim.schedule import PeriodicTask, Schedule
from inertial_dr.sim.sensor import EndPointSensor


class _Recorder:
    """Tasks that record what runs, with the walk's own tick count."""

    def __init__(self):
        self.calls, self.tick = [], 0

    def block(self, start, stop):
        pass

    def advance(self, ticks):
        self.tick += ticks

    def periodic(self, name, t):
        self.calls.append(("periodic", name, t, self.tick))

    def sensor(self, n):
        self.calls.append(("sensor", None, n, self.tick))

    def law(self, n):
        pass

    def servo(self, n, k):
        pass

    def end_block(self, n):
        pass


@pytest.mark.parametrize("on_ticks", [False, True])
def test_the_walk_runs_each_task_at_its_instants_in_time_order(on_ticks):
    sched, n_ticks = Schedule(), 2000  # 0.6 s: about two hyperperiods
    tasks = (PeriodicTask("a", 0.05), PeriodicTask("b", 0.0071, offset_s=0.003))
    rec = _Recorder()
    sched.walk(n_ticks, rec, periodic=tasks, on_ticks=on_ticks)
    h = Fraction(3, 10000)
    events = sorted({n for p in (12, 15, 17) for n in range(0, n_ticks, p)})
    last = Fraction(events[-1]) * h
    for task, (period, offset) in zip(tasks, [(Fraction(1, 20), Fraction(0)), (Fraction(71, 10000), Fraction(3, 1000))]):
        want = [offset + k * period for k in range(1000) if offset + k * period <= last]
        if on_ticks:  # the first tick at or after
            want = [math.ceil(t / h) * h for t in want]
        got = [c[2] for c in rec.calls if c[1] == task.name]
        np.testing.assert_allclose(got, [float(t) for t in want], rtol=0, atol=1e-12)
    # in time order with the sensor ticks; a task at a sensor tick runs first
    times = [c[2] if c[0] == "periodic" else c[2] * 3e-4 for c in rec.calls]
    assert all(b >= a - 1e-12 for a, b in zip(times, times[1:]))
    at_zero = [c[0] for c in rec.calls[:3]]
    assert at_zero[:2] == ["periodic", "periodic"] or at_zero[0] == "periodic"
    # a task between events runs before the walk advances past it
    for kind, _, t, tick in rec.calls:
        if kind == "periodic":
            assert tick * 3e-4 <= t + 1e-12


def _samples(scenario, monkeypatch) -> dict:
    """The true tool poses a direct sensor's own samples took, by instant."""
    seen = {}
    original = EndPointSensor.sample

    def record(self, T_true, t, T_0_m=None):
        seen[round(t, 9)] = np.array(T_true)
        original(self, T_true, t, T_0_m)

    monkeypatch.setattr(EndPointSensor, "sample", record)
    simulate(scenario)
    monkeypatch.undo()
    return seen


def test_an_own_rate_sample_is_the_state_at_its_instant(monkeypatch):
    """At 20 Hz (166⅔ base ticks) the event steps end at each sample; the sampled pose equals a
    tick-RK4 reference on a grid (1/12 of the tick) on which the instants are ticks. A sample one
    tick off would be more than 1e-8 away (the pose moves more than 1.7e-6 in 50 ms: asserted)."""
    sea = SeaState(hs_m=2.0, tp_s=6.0, n_frequencies=20, seed=4)
    sc = Scenario(duration_s=0.36, robot="ship_cart_puma", base=ShipBase(sea, ramp_s=1.0), law=JdaggerLaw(),
                  sensor=SensorModel(source="direct", rate_hz=20.0))
    got = _samples(sc, monkeypatch)
    ref = _samples(sc.with_(integrator="rk4", schedule=sc.schedule.refined(12)), monkeypatch)
    assert sorted(got) == sorted(ref) == pytest.approx([0.05 * k for k in range(8)])
    for t in got:
        np.testing.assert_allclose(got[t], ref[t], rtol=0, atol=1e-9)
    euler = _samples(sc.with_(integrator="semi_implicit_euler"), monkeypatch)
    assert sorted(euler) == pytest.approx([math.ceil(0.05 * k / 3e-4 - 1e-9) * 3e-4 for k in range(8)])
    moved = max(np.abs(got[t] - ref[t_next]).max() for t, t_next in zip(sorted(got), sorted(ref)[1:]))
    assert moved / (0.05 / 3e-4) > 1e-8  # about how far one tick moves the pose: far beyond the 1e-9


@pytest.mark.parametrize("bad, message", [
    (dict(name="", period_s=0.1), "needs a name"),
    (dict(name="a", period_s=0.0), "period_s must be > 0"),
    (dict(name="a", period_s=0.1, offset_s=-1.0), "offset_s must be >= 0"),
])
def test_a_bad_task_is_refused_in_one_line(bad, message):
    with pytest.raises(ConfigurationError, match=message):
        PeriodicTask(**bad)


def test_a_task_no_part_runs_is_refused_at_the_start(monkeypatch):
    monkeypatch.setattr(Scenario, "periodic_tasks", lambda self: (PeriodicTask("logger.flush", 0.1),))
    with pytest.raises(ConfigurationError, match=r"no part of the loop runs the periodic task\(s\) \['logger.flush'\]"):
        simulate(Scenario(duration_s=0.01))


def test_a_prescribed_base_is_sampled_once_per_block_at_the_steps_an_own_rate_sample_ends(monkeypatch):
    """An MRU at 200 Hz ends event steps off the tick grid: each block announces those instants
    (and the stages of the steps they end), so the ship's trajectory is evaluated once per block,
    never instant by instant; the run equals one with no instants announced (every instant
    evaluated on its own) to rounding."""
    from inertial_dr.sim.prescribed_plant import PrescribedBasePlant

    sea = SeaState(hs_m=2.0, tp_s=6.0, n_frequencies=20, seed=4)
    sc = Scenario(duration_s=0.4, robot="ship_cart_puma", base=ShipBase(sea, ramp_s=1.0), law=JdaggerLaw(),
                  sensor=SensorModel.mru("mru5"))
    sizes, original = [], ShipBase.trajectory

    def counted(self, t):
        sizes.append(np.size(t))
        return original(self, t)

    monkeypatch.setattr(ShipBase, "trajectory", counted)
    announced = simulate(sc)
    blocks = -(-sc.n_ticks // sc.schedule.hyperperiod_ticks)
    assert len(sizes) == blocks and min(sizes) > 100
    monkeypatch.setattr(PrescribedBasePlant, "prepare", lambda self, times: None)
    sizes.clear()
    each = simulate(sc)
    assert sizes.count(1) > 100  # the oracle did evaluate instant by instant
    np.testing.assert_allclose(announced.q, each.q, rtol=0, atol=1e-12)

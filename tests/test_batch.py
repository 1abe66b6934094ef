"""simulate_batch: N scenarios of one robot in lockstep, each member equal to its own
simulate() (the oracle: the single run, with Pinocchio's LOCAL-convention ABA and the scalar
compiled law), a diverging member frozen and reported, mismatched members refused."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from inertial_dr.bases.disturbances import RandomSteps, Sine, Step
from inertial_dr.control.joint_servo import default_arm_gains
from inertial_dr.control.laws import JdaggerLaw, JddagLaw
from inertial_dr.core.errors import ConfigurationError, SimulationDivergedError
from inertial_dr.robots import load_robot
from inertial_dr.sim import Scenario, Schedule, SensorModel, simulate
from inertial_dr.sim.batch import simulate_batch
from inertial_dr.sim.plant import RigidBodyPlant
from inertial_dr.sweep import SweepTable, grid, jobs, run_batch, run_one, sweep

DURATION = 0.8
FIELDS = ("t", "q", "v", "tau", "q_setpoint", "T_0_E", "error", "delta_theta_d")


def _close(a, b, tol=1e-10):
    assert len(a) == len(b)
    for name in FIELDS:
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=tol, err_msg=name)


@pytest.fixture(scope="module")
def mixed():
    """Different disturbances, gains, servo gains, sensor noise/delay/seeds, and a 70° pan step
    that diverges (beyond the loop's stability limit)."""
    base = Scenario(duration_s=DURATION, disturbance=Sine("pan", math.radians(5.0), 2.0))
    return [
        base,
        base.with_(disturbance=Sine("tilt", math.radians(3.0), 1.0), law=JddagLaw(Kc=2.0)),
        base.with_(sensor=SensorModel(noise_position_m=1e-4, noise_angle_rad=2e-4, delay_s=0.004, seed=3)),
        base.with_(disturbance=Step("pan", math.radians(70.0), 0.0), name="unstable"),
        base.with_(sensor=SensorModel(noise_position_m=1e-4, seed=11), law=JddagLaw(Kc=0.5, sigma_min=0.05),
                   disturbance=RandomSteps("pan", "uniform", 0.01, 0.1, DURATION, seed=2)),
        base.with_(arm_gains=default_arm_gains(6).scaled(0.6), torque_limits=False),
    ]


@pytest.fixture(scope="module")
def mixed_results(mixed):
    return simulate_batch(mixed)


def test_each_member_equals_its_own_simulate(mixed, mixed_results):
    for i, (sc, got) in enumerate(zip(mixed, mixed_results)):
        if sc.name == "unstable":
            continue
        assert not isinstance(got, Exception), i
        _close(got, simulate(sc))


def test_a_diverging_member_is_reported_and_frozen_the_others_run_to_the_end(mixed, mixed_results):
    i = [sc.name for sc in mixed].index("unstable")
    err = mixed_results[i]
    assert isinstance(err, SimulationDivergedError)
    with pytest.raises(SimulationDivergedError) as ref:
        simulate(mixed[i])
    assert str(err) == str(ref.value) and err.time_s == ref.value.time_s
    _close(err.partial, ref.value.partial)
    full = len(simulate(mixed[0]))
    assert all(len(r) == full for j, r in enumerate(mixed_results) if j != i)


def test_an_exact_batch_is_bit_for_bit_its_single_runs(mixed):
    """exact=True: each member, the diverging one's partial run and its time included, is its
    simulate() run to the last bit (the batched ABA, gravity and J‡ kernel sum in other orders)."""
    for sc, got in zip(mixed, simulate_batch(mixed, exact=True)):
        try:
            single = simulate(sc)
        except SimulationDivergedError as exc:
            assert isinstance(got, SimulationDivergedError) and got.time_s == exc.time_s
            got, single = got.partial, exc.partial
        for name in FIELDS:
            np.testing.assert_array_equal(getattr(got, name), getattr(single, name), err_msg=f"{sc.name} {name}")


def test_without_a_law_and_with_rk4_and_the_jdagger_law_members_still_equal_simulate():
    for base in (Scenario(duration_s=0.2, law=None, disturbance=Sine("pan", 0.05, 1.0)),
                 Scenario(duration_s=0.1, integrator="rk4", disturbance=Sine("tilt", 0.05, 1.0)),
                 Scenario(duration_s=0.2, law=JdaggerLaw(), disturbance=Sine("pan", 0.05, 1.0))):
        members = [base, base.with_(disturbance=Sine("track", 0.05, 0.7))]
        for sc, got in zip(members, simulate_batch(members)):
            _close(got, simulate(sc))


@pytest.mark.parametrize("change, field", [
    ({"duration_s": 0.3}, "duration_s"), ({"schedule": Schedule(servo_ticks=10)}, "schedule"),
    ({"robot": "ur5"}, "robot"), ({"law": None}, r"law \(one or none\)"),
    ({"log_every": 2}, "log_every"),
])
def test_members_that_do_not_share_the_batch_fields_are_refused(change, field):
    base = Scenario(duration_s=0.2)
    with pytest.raises(ConfigurationError, match=f"must share {field}: member 0 has .*member 1 has"):
        simulate_batch([base, base.with_(**change)])


def test_no_scenarios_or_a_non_scenario_is_refused():
    with pytest.raises(ConfigurationError, match="at least one scenario"):
        simulate_batch([])
    with pytest.raises(ConfigurationError, match="member 1 is a dict"):
        simulate_batch([Scenario(duration_s=0.1), {}])
    with pytest.raises(ConfigurationError, match="threads"):
        simulate_batch([Scenario(duration_s=0.1)], threads=0)


@pytest.mark.parametrize("integrator", ["semi_implicit_euler", "rk4"])
def test_the_batched_plant_steps_each_member_as_the_single_plant(integrator):
    robot = load_robot()
    rng = np.random.default_rng(4)
    Q = robot.nominal_q + 0.2 * rng.standard_normal((5, robot.nq))
    V = rng.standard_normal((5, robot.nv))
    TAU = 20.0 * rng.standard_normal((5, robot.nv))
    Qb, Vb = Q.copy(), V.copy()
    RigidBodyPlant(robot, integrator, threads=2).advance(Qb, Vb, TAU, 0.0, 3e-4, 7)
    single = RigidBodyPlant(robot, integrator)
    for k in range(5):
        q, v = Q[k].copy(), V[k].copy()
        single.step(q, v, TAU[k], 3e-4, 7)
        np.testing.assert_allclose(Qb[k], q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(Vb[k], v, rtol=0, atol=1e-10)


def test_the_batched_jddag_law_equals_the_scalar_compiled_law():
    robot = load_robot()
    rng = np.random.default_rng(9)
    q0 = robot.nominal_q.copy()
    pin.framesForwardKinematics(robot.model, robot.data, q0)
    T_des = robot.data.oMf[robot.frame_id(robot.roles.tool)].homogeneous.copy()
    laws = [JddagLaw(Kc=k, sigma_min=s).bind(robot, q0, T_des) for k, s in ((1.0, 0.1), (2.0, 0.1), (0.5, 0.05))] * 3
    theta = q0[robot.arm_q] + 0.3 * rng.standard_normal((len(laws), robot.n_arm))
    theta[-1, 4] = 0.0  # a wrist singularity: the threshold drops a direction
    T = np.stack([T_des] * len(laws))
    T[:, :3, 3] += 0.01 * rng.standard_normal((len(laws), 3))
    got = type(laws[0]).delta_theta_batch(laws, theta, T)
    for j, law in enumerate(laws):
        np.testing.assert_allclose(got[j], law.delta_theta(theta[j], T[j]), rtol=0, atol=1e-12)


# ------------------------------------------------------------------- sweeps send batches


def test_jobs_batch_scenarios_that_share_a_key_and_send_the_rest_alone():
    a = [Scenario(duration_s=0.1, disturbance=Sine("pan", 0.01 * k, 1.0)) for k in range(40)]
    b = [Scenario(duration_s=0.2)] * 3  # too few to batch
    invalid = grid(Scenario(duration_s=0.1), Kc=[-1.0])
    units = jobs(a + b + invalid, n_workers=1, batch_size=16)
    assert sorted(i for u in units for i in u) == list(range(44))
    assert [len(u) for u in units if u[0] < 40] == [10, 10, 10, 10]  # four per worker, <= 16
    assert [u for u in units if u[0] >= 40] == [(40,), (41,), (42,), (43,)]
    assert all(len(u) == 1 for u in jobs(a, n_workers=1, batch_size=1))


@pytest.fixture(scope="module")
def batched_sweep_scenarios(mixed):
    """32 runs that share a batch key, one of them diverging: one worker takes 4 batches of 8."""
    return [mixed[k % len(mixed)].with_(name=f"m{k}") for k in range(32)]


def _assert_rows_match(table, reference):
    assert list(table.status) == list(reference.status) and table.name == reference.name
    np.testing.assert_allclose(table.max_error, reference.max_error, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(table.mse, reference.mse, rtol=1e-9, atol=1e-15)
    assert np.array_equal(table.samples, reference.samples)


def test_a_sweep_in_batches_gives_the_rows_of_single_runs(batched_sweep_scenarios):
    scenarios = batched_sweep_scenarios
    assert {len(u) for u in jobs(scenarios, 1)} == {8}
    table = sweep(scenarios, workers=1, progress=False)
    reference = SweepTable.from_rows([run_one(s) for s in scenarios])
    _assert_rows_match(table, reference)
    assert "diverged" in table.status and "simulation diverged" in table.failures()[0]["message"]


def test_dask_runs_the_same_batches(batched_sweep_scenarios):
    distributed = pytest.importorskip("dask.distributed")
    scenarios = batched_sweep_scenarios
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, host="127.0.0.1",
                                  protocol="tcp://", dashboard_address=None) as cluster:
        table = sweep(scenarios, executor=cluster.scheduler_address, progress=False)
    _assert_rows_match(table, SweepTable.from_rows([run_one(s) for s in scenarios]))


def test_a_batch_whose_member_the_robot_refuses_gives_each_member_its_own_row():
    good = Scenario(duration_s=0.1)
    bad = good.with_(theta0=np.zeros(4))  # the arm has 6 joints
    rows = run_batch([good, bad])
    assert [r["status"] for r in rows] == ["ok", "error"]
    assert rows[0]["max_error"] == run_one(good)["max_error"]


def test_a_batch_down_to_one_live_member_goes_on_as_its_single_run(robot):
    """Members freeze as they diverge; the last one left runs to the end exactly as alone."""
    import math

    from inertial_dr.core.errors import SimulationDivergedError
    from inertial_dr.sim import simulate
    from inertial_dr.sim.batch import simulate_batch
    from inertial_dr.studies.cirsse130 import cases as X

    steady = X.step_scenario(10.0, duration_s=3.0)
    diverging = [X.step_scenario(a, duration_s=3.0) for a in (70.0, 80.0)]
    out = simulate_batch([diverging[0], steady, diverging[1]], robot)
    assert isinstance(out[0], SimulationDivergedError) and isinstance(out[2], SimulationDivergedError)
    np.testing.assert_allclose(out[1].q, simulate(steady, robot).q, rtol=0, atol=1e-10)
    (alone,) = simulate_batch([steady], robot)
    np.testing.assert_allclose(alone.error, simulate(steady, robot).error, rtol=0, atol=1e-10)
    assert math.isfinite(alone.error[-1, 0])


def test_a_batch_whose_every_member_diverges_reports_each_one(robot):
    from inertial_dr.core.errors import SimulationDivergedError
    from inertial_dr.sim import simulate
    from inertial_dr.sim.batch import simulate_batch
    from inertial_dr.studies.cirsse130 import cases as X

    runs = [X.step_scenario(a, duration_s=3.0) for a in (70.0, 80.0)]
    out = simulate_batch(runs, robot)
    assert all(isinstance(o, SimulationDivergedError) for o in out)
    for o, sc in zip(out, runs):
        with pytest.raises(SimulationDivergedError) as alone:
            simulate(sc, robot)
        assert o.time_s == pytest.approx(alone.value.time_s) and len(o.partial) == len(alone.value.partial)


def test_jobs_keep_a_groups_runs_together_whatever_its_size():
    a = [Scenario(duration_s=0.1, disturbance=Sine("pan", 0.01 * k, 1.0)) for k in range(12)]
    groups = [k // 3 for k in range(12)]  # four groups of three: too few each for a batch without groups
    assert jobs(a, n_workers=2, batch_size=16, groups=groups) == [(0, 1, 2), (3, 4, 5), (6, 7, 8), (9, 10, 11)]
    assert jobs(a, n_workers=2, batch_size=2, groups=groups)[:2] == [(0, 1), (2,)]  # cut at batch_size only
    assert jobs(a, n_workers=2, batch_size=16) == [(k,) for k in range(12)]


class _Bar:
    """A progress bar that records what it was moved to."""

    def __init__(self):
        self.n, self.seen, self.closed = 0.0, [], False

    def update(self, seconds):
        self.n += seconds
        self.seen.append(self.n)

    def close(self):
        self.closed = True


def test_a_batch_moves_the_bar_it_is_given_through_its_simulated_time():
    bar = _Bar()
    scenarios = [Scenario(duration_s=2.0, disturbance=Sine("pan", 0.01 * k, 1.0)) for k in range(2)]
    simulate_batch(scenarios, progress=bar)
    assert len(bar.seen) > 2 and 0.0 < bar.seen[1] < 2.0  # it moved within the run
    assert bar.n == pytest.approx(2.0) and bar.closed


def test_simulate_many_batches_by_key_sets_refused_runs_aside_and_caps_the_batch(monkeypatch):
    """Five runs of two durations (the law classes mixed) and a J‡ run on a UR5-like arm that
    refuses it: the refused one gets its error, the others go in batches of at most two, one key
    each, and each result is its own simulate() run."""
    import inertial_dr.sim.batch as B
    from inertial_dr.control.laws import DlsLaw
    from inertial_dr.core.errors import NotSphericalWristError

    sizes = []
    real = B.simulate_batch
    monkeypatch.setattr(B, "simulate_batch", lambda scs, *a, **k: sizes.append(len(scs)) or real(scs, *a, **k))
    ur5 = load_robot("ur5")
    base = Scenario(duration_s=0.3, robot=ur5, law=JdaggerLaw(), disturbance=Sine("pan", math.radians(5.0), 1.0))
    runs = [base, base.with_(law=JddagLaw()), base.with_(duration_s=0.2), base.with_(law=DlsLaw()),
            base.with_(disturbance=Step("pan", math.radians(5.0), 0.1)), base.with_(duration_s=0.2, law=None)]
    out = dict(B.simulate_many(runs, batch_size=2))
    assert sorted(out) == list(range(6))
    assert isinstance(out[1], NotSphericalWristError)
    assert sorted(sizes) == [1, 1, 1, 2]  # durations 0.3 (three runs, cap 2) and 0.2 with a law; 0.2 without
    for i in (0, 2, 3, 4, 5):
        _close(out[i], simulate(runs[i]))
    with pytest.raises(ConfigurationError, match="batch_size"):
        list(B.simulate_many(runs, batch_size=0))

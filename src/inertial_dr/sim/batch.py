"""Many scenarios of one robot in lockstep: [`simulate_batch`][inertial_dr.sim.batch.simulate_batch], the loop's one body
([`Run`][inertial_dr.sim.engine.Run]) over N members, as [`simulate`][inertial_dr.sim.loop.simulate]
is over one. A member's result equals its own ``simulate`` run to rounding (~1e-12: a batch of
more than one evaluates the dynamics and gravity with Pinocchio's batched routines, which sum in
another order).

Members may differ in every part that need not be shared: the robot's mass properties (copies of
one robot with another payload: [`kinematics_key`][inertial_dr.sim.batch.kinematics_key]), disturbance, base (of one motion),
nominal η0, start pose, law (class, gains, threshold), servo gains, inertia scaling and velocity
estimator, torque limits, sensor (source, noise, rate, delay, seed), testbed effects and friction.
[`SHARED_FIELDS`][inertial_dr.sim.batch.SHARED_FIELDS] fix the event pattern, the plant and the log; [`batch_key`][inertial_dr.sim.batch.batch_key] groups
scenarios into batches by them, and [`simulate_many`][inertial_dr.sim.batch.simulate_many] runs any scenarios so grouped.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Iterator, Sequence

import pinocchio as pin

from inertial_dr.core.checks import check_int
from inertial_dr.core.errors import ConfigurationError, InertialDRError, SimulationDivergedError
from inertial_dr.core.provenance import provenance
from inertial_dr.robots import Robot
from inertial_dr.sim.engine import Run
from inertial_dr.sim.member import setup_refusal
from inertial_dr.sim.loop import check_robot_matches, robot_for, walk
from inertial_dr.sim.result import SimResult
from inertial_dr.sim.scenario import Scenario

#: What all members of a batch share, by name and how it is read from a scenario.
SHARED_FIELDS = {
    "robot": lambda sc: sc.robot if isinstance(sc.robot, str) else kinematics_key(sc.robot),
    "schedule": lambda sc: sc.schedule,
    "duration_s": lambda sc: sc.duration_s,
    "integrator": lambda sc: sc.integrator,
    "gravity": lambda sc: sc.gravity,
    "log_every": lambda sc: sc.log_every,
    "base motion": lambda sc: sc.base.motion,
    "base breakpoints (a ship's ramp, a bus's actuator switchings)": lambda sc: sc.base.breakpoints_s(),
    "periodic tasks (a sensor at its own rate)": lambda sc: sc.periodic_tasks(),
    "law (one or none)": lambda sc: sc.law is None,
    "law ticks ending the integrator's steps (a law reading the state there: predictive)":
        lambda sc: sc.law is not None and sc.law.reads_state_at_tick,
    "friction (on or off)": lambda sc: sc.friction is None,
}


def kinematics_key(robot: Robot) -> tuple:
    """What robots must share to be one batch's: name, joints, frames, limits and gravity, all of
    the model but the bodies' inertias (so a payload's copies share it). Kept in the robot's cache.

    Parameters
    ----------
    robot : Robot

    Returns
    -------
    tuple
        Hashable: the name and a digest of the model without its inertias.
    """
    key = robot.cache.get("kinematics_key")
    if key is None:
        model = robot.model.copy()
        for j in range(model.njoints):
            model.inertias[j] = pin.Inertia.Zero()
        digest = hashlib.sha256(model.saveToString().encode()).hexdigest()
        key = robot.cache["kinematics_key"] = (robot.name, robot.roles, robot.base_joints, robot.arm_joints, digest)
    return key


def batch_key(scenario: Scenario) -> tuple:
    """What scenarios must share to run in one batch ([`SHARED_FIELDS`][inertial_dr.sim.batch.SHARED_FIELDS]). Scenarios with
    equal keys can go to [`simulate_batch`][inertial_dr.sim.batch.simulate_batch] together.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    tuple
        Hashable.
    """
    return tuple(read(scenario) for read in SHARED_FIELDS.values())


def simulate_batch(scenarios: Sequence[Scenario], robot: Robot | None = None, *, threads: int = 1,
                   progress=False, exact: bool = False) -> list[SimResult | SimulationDivergedError]:
    """Run N scenarios of one robot in lockstep; each member's result is its
    [`simulate`][inertial_dr.sim.loop.simulate] result (to rounding, ~1e-12).

    Parameters
    ----------
    scenarios : sequence of Scenario
        N >= 1 scenarios with one [`batch_key`][inertial_dr.sim.batch.batch_key].
    robot : Robot, optional
        Default: the robot ``scenarios[0].robot`` names (cached per process).
    threads : int
        Threads for Pinocchio's batched dynamics and gravity (the rest runs on one).
    progress : bool or object
        As [`simulate`][inertial_dr.sim.loop.simulate]'s: a bar of the batch's simulated time.
    exact : bool
        Each member bit for bit its ``simulate`` run (its own Pinocchio calls and law call, no
        parallel routine or vectorised kernel): for runs whose instability would grow the
        batch's rounding until it decides what they log.

    Returns
    -------
    list of SimResult or SimulationDivergedError
        One entry per scenario, in order: its result (its provenance recorded as ``simulate``
        records it), or, for a member that diverged, the
        [`SimulationDivergedError`][inertial_dr.core.errors.SimulationDivergedError] that ``simulate`` would raise (partial result in
        ``.partial``). A diverged member is frozen; it does not stop the others.

    Raises
    ------
    ConfigurationError
        No scenarios, a non-Scenario, members that differ in a shared field (the one-line error
        names it), a member that does not fit the robot, or logs that would not fit in memory.
    """
    scenarios = list(scenarios)
    if not scenarios:
        raise ConfigurationError("simulate_batch needs at least one scenario, got none")
    for i, sc in enumerate(scenarios):
        if not isinstance(sc, Scenario):
            raise ConfigurationError(f"simulate_batch needs Scenarios; member {i} is a {type(sc).__name__}")
    first = scenarios[0]
    for i, sc in enumerate(scenarios[1:], 1):
        for name, read in SHARED_FIELDS.items():
            if read(sc) != read(first):
                raise ConfigurationError(f"a batch's members must share {name}: member 0 has "
                                         f"{_shown(name, first)!r}, member {i} has {_shown(name, sc)!r}")
    threads = check_int(threads, "threads", minimum=1)
    if robot is None:
        robot = robot_for(first)
    else:
        check_robot_matches(first, robot)
    started = time.time()
    run = Run(robot, scenarios, threads=threads, exact=exact)
    walk(run, first, progress)
    results = run.results()
    for result in results:
        if isinstance(result, SimResult):  # as simulate records it
            result.meta["provenance"] = provenance(started)
    return results


#: The most members [`simulate_many`][inertial_dr.sim.batch.simulate_many] runs in one batch: each member
#: holds its own log, so this bounds a batch's memory (32 runs of 32 s on the cart: ~0.1 GB).
BATCH_SIZE = 32


def simulate_many(scenarios: Sequence[Scenario], robot: Robot | None = None, *, batch_size: int = BATCH_SIZE,
                  exact: bool = False) -> Iterator[tuple[int, SimResult | InertialDRError]]:
    """Run scenarios batched where they may be: those that share a [`batch_key`][inertial_dr.sim.batch.batch_key], in batches
    of up to ``batch_size`` ([`simulate_batch`][inertial_dr.sim.batch.simulate_batch]; members of different law classes
    share one). A scenario refused at its start (a law that refuses the arm) is set aside with its
    error; a batch that fails on the way runs its members one by one, so each gets its own.

    Parameters
    ----------
    scenarios : sequence of Scenario
    robot : Robot, optional
        The robot every scenario names (default: each one's, [`robot_for`][inertial_dr.sim.loop.robot_for]).
    batch_size : int
        The most members per batch (1: every run on its own, as [`simulate`][inertial_dr.sim.loop.simulate]
        runs it).
    exact : bool
        Each member bit for bit its single run ([`simulate_batch`][inertial_dr.sim.batch.simulate_batch]).

    Yields
    ------
    tuple of (int, SimResult or InertialDRError)
        A scenario's index and its result, a batch at a time: the result, the
        [`SimulationDivergedError`][inertial_dr.core.errors.SimulationDivergedError] of a member that diverged (partial result in
        ``.partial``), or the error ``simulate`` would raise for it.

    Raises
    ------
    ConfigurationError
        A ``batch_size`` below 1, or a non-Scenario.
    """
    batch_size = check_int(batch_size, "batch_size", minimum=1)
    groups: dict[tuple, list[int]] = {}
    for i, sc in enumerate(scenarios):
        if not isinstance(sc, Scenario):
            raise ConfigurationError(f"simulate_many needs Scenarios; member {i} is a {type(sc).__name__}")
        groups.setdefault(batch_key(sc), []).append(i)
    for members in groups.values():
        ready = []
        for i in members:
            refusal = setup_refusal(robot_for(scenarios[i]) if robot is None else robot, scenarios[i])
            if refusal is None:
                ready.append(i)
            else:
                yield i, refusal
        for start in range(0, len(ready), batch_size):
            rows = ready[start:start + batch_size]
            yield from _run_chunk(scenarios, rows, robot_for(scenarios[rows[0]]) if robot is None else robot, exact)


def _run_chunk(scenarios, rows: list[int], robot: Robot, exact: bool):
    """(index, outcome) of one batch; a batch that fails runs its members alone."""
    try:
        outcomes = simulate_batch([scenarios[i] for i in rows], robot, exact=exact)
    except InertialDRError as exc:
        if len(rows) == 1:
            yield rows[0], exc
            return
        for i in rows:
            yield from _run_chunk(scenarios, [i], robot, exact)
        return
    yield from zip(rows, outcomes)


def _shown(name: str, sc: Scenario):
    """A shared field's value as the error shows it."""
    return {"base motion": sc.base.motion, "law (one or none)": None if sc.law is None else type(sc.law).__name__,
            "friction (on or off)": "on" if sc.friction is not None else "off",
            "robot": sc.robot if isinstance(sc.robot, str) else sc.robot.name}.get(name, SHARED_FIELDS[name](sc))

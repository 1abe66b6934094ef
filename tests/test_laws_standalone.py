"""A law outside the engine (``step_function``): on the inputs the engine gave its law in a run
(θ, the measured pose, the time, the base rate), the step function returns the engine's Δθ_d
bit for bit, for every registered law, with a moving target and on a free-floating base."""

from __future__ import annotations

import math

import numpy as np
import pytest

import inertial_dr as idr
from inertial_dr.bases.disturbances import Sine
from inertial_dr.bases.spacecraft import FreeFloatingBase, WheelTorque
from inertial_dr.control.laws import LAWS, step_function
from inertial_dr.core.errors import ConfigurationError, ShapeError
from inertial_dr.sim.engine import Run
from inertial_dr.sim.reference import ToolPath
from inertial_dr.sim.servo_setup import initial_configuration


def _engine_calls(monkeypatch, scenario, robot):
    """Every law call of a run: its time and what the engine passed and got back."""
    calls = []
    law_tick, batch_class = Run.law, type(scenario.law.bind(robot, robot.nominal_q, np.eye(4)))
    batch = batch_class.delta_theta_batch  # bound to the class

    def law(self, n):
        calls.append({"t": n * self.h})  # the engine's own clock at this tick
        law_tick(self, n)

    def recorded(cls, laws, theta, T_0_E, **inputs):
        out = batch(laws, theta, T_0_E, **inputs)
        calls[-1].update(theta=theta[0].copy(), T=T_0_E[0].copy(), out=out[0].copy(),
                         inputs={k: v[0].copy() for k, v in inputs.items()})
        return out

    with monkeypatch.context() as m:
        m.setattr(Run, "law", law)
        m.setattr(batch_class, "delta_theta_batch", classmethod(recorded))
        idr.simulate(scenario, robot)
    return [c for c in calls if "out" in c]


@pytest.mark.parametrize("name", sorted(LAWS))
def test_the_step_function_returns_the_engines_law_calls(monkeypatch, robot, name):
    if name in ("qp", "pink"):
        pytest.importorskip({"qp": "qpsolvers", "pink": "pink"}[name])  # the `laws` extra
    path = ToolPath([0.0, 0.02, 0.0], 0.1, start_s=0.02)
    scenario = idr.Scenario(duration_s=0.2, robot=robot, law=LAWS[name](), disturbance=Sine("pan", 0.05, 0.5),
                            reference=path)
    calls = _engine_calls(monkeypatch, scenario, robot)
    assert len(calls) == 40  # t = 0, 5.1 ms, ..., 198.9 ms
    step = step_function(LAWS[name](), robot, initial_configuration(robot, scenario), target=path)
    for c in calls:
        assert np.array_equal(step(c["theta"], c["T"], c["t"], **c["inputs"]), c["out"]), c["t"]
    moved = [np.abs(c["out"]).max() for c in calls]
    assert max(moved) > 1e-4  # the law was working: the base and the target moved


def test_on_a_free_floating_base_the_step_function_inverts_the_generalized_jacobian(monkeypatch):
    robot = idr.load_robot(base="microsat")
    scenario = idr.Scenario(duration_s=0.2, robot=robot, law=LAWS["dls"](), gravity=False,
                            base=FreeFloatingBase(actuators=(WheelTorque(0.02, 0.1, [0, 0, 20.0]),)))
    calls = _engine_calls(monkeypatch, scenario, robot)
    q0 = initial_configuration(robot, scenario)
    step = step_function("dls", robot, q0, jacobian=scenario.base.law_jacobian)
    fixed = step_function("dls", robot, q0)
    for c in calls:
        assert np.array_equal(step(c["theta"], c["T"], c["t"]), c["out"])
    last = calls[-1]
    assert not np.allclose(fixed(last["theta"], last["T"], last["t"]), last["out"])  # J* is not J


def test_a_step_function_holds_a_given_pose_and_follows_a_callable_target(robot):
    q0 = robot.nominal_q
    pose = step_function("dls", robot, q0).T_start.copy()
    pose[:3, 3] += [0.0, 0.01, 0.0]
    held = step_function("dls", robot, target=pose)
    follows = step_function("dls", robot, target=lambda t: pose)
    theta, T = q0[robot.arm_q], step_function("dls", robot).T_start
    dtheta = held(theta, T, 0.0)
    assert np.array_equal(follows(theta, T, 3.0), dtheta) and np.abs(dtheta).max() > 1e-3
    assert held.law.law.name == "dls" and step_function("auto", robot).law.law.name == "jddag"


@pytest.mark.parametrize("call, match", [
    (lambda s, th, T: s(th[:5], T, 0.0), "theta must have shape"),
    (lambda s, th, T: s(th, T[:3], 0.0), "T_0_E must be a 4×4 pose"),
    (lambda s, th, T: s(th, np.full((4, 4), np.nan), 0.0), "T_0_E contains NaN"),
    (lambda s, th, T: s(th, T, math.inf), "t"),
    (lambda s, th, T: s(th, T, 0.0, base_velocity=np.zeros(3)), "takes no base_velocity"),
    (lambda s, th, T: step_function("feedforward", s.law.robot)(th, T, 0.0, base_velocity="fast"), "base_velocity"),
])
def test_a_step_function_refuses_bad_inputs_with_one_line(robot, call, match):
    step = step_function("dls", robot)
    with pytest.raises((ShapeError, ConfigurationError), match=match):
        call(step, robot.nominal_q[robot.arm_q], step.T_start)


@pytest.mark.parametrize("kwargs, match", [
    (dict(law="none"), "needs a law"), (dict(law="dsl"), "unknown law"), (dict(law=3), "KinematicLaw"),
    (dict(target="up"), "target must be"), (dict(jacobian="free"), "jacobian"),
    (dict(law="ik", jacobian="generalized"), "no generalized-Jacobian form"),
])
def test_a_step_function_refuses_a_bad_law_target_or_jacobian(robot, kwargs, match):
    args = {"law": "dls", **kwargs}
    with pytest.raises(ConfigurationError, match=match):
        step_function(args.pop("law"), robot, **args)

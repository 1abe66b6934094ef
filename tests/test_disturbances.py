"""Platform disturbance signals."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from inertial_dr.bases.disturbances import (FromCallable, RandomSteps, Sampled, Sine, Step, Sum, Zero, as_disturbance,
                                            platform_index)
from inertial_dr.core.errors import ConfigurationError


def test_step_and_sine_values_on_their_joint_only():
    t = np.array([0.0, 0.49, 0.5, 2.0])
    np.testing.assert_array_equal(Step("pan", 0.2, 0.5)(t)[:, 1], [0, 0, 0.2, 0.2])
    assert np.all(Step("pan", 0.2)(t)[:, [0, 2]] == 0)
    s = Sine("tilt", 0.1, 4.0)
    assert s(1.0)[2] == pytest.approx(0.1)
    assert s(3.0)[2] == pytest.approx(-0.1)
    assert s(1.0).shape == (3,) and s(t).shape == (4, 3)


def test_disturbances_compose_by_addition():
    d = Step("track", 0.1) + Sine("pan", 0.2, 8.0) + Step("pan", 0.05, 0.0)
    v = d(2.0)
    assert v == pytest.approx([0.1, 0.2 * math.sin(math.pi / 2) + 0.05, 0.0])


def test_random_steps_are_seeded_held_and_accumulate():
    a = RandomSteps("pan", "uniform", 0.01, 0.1, 5.0, seed=4)
    b = RandomSteps("pan", "uniform", 0.01, 0.1, 5.0, seed=4)
    t = np.arange(0, 5, 0.01)
    np.testing.assert_array_equal(a(t), b(t))
    held = a(np.array([0.1, 0.15, 0.199]))[:, 1]
    assert held[0] == held[1] == held[2]
    increments = np.diff(a(np.arange(0, 5, 0.1) + 1e-9)[:, 1])
    assert np.abs(increments).max() <= 0.01
    positions = RandomSteps("pan", "uniform", 0.01, 0.1, 5.0, seed=4, accumulate=False)
    assert np.abs(positions(t)[:, 1]).max() <= 0.01
    normal = RandomSteps("pan", "normal", 0.01, 0.1, 200.0, seed=1, accumulate=False)
    assert np.std(normal(np.arange(0, 200, 0.1) + 1e-9)[:, 1]) == pytest.approx(0.01, rel=0.1)


def test_sampled_and_callable_signals():
    s = Sampled(np.array([0.0, 1.0]), np.array([0.0, 2.0]), joint="pan")
    assert s(0.25)[1] == pytest.approx(0.5) and s(5.0)[1] == 2.0
    c = FromCallable(lambda t: np.array([t, 0.0, 0.0]))
    assert c(0.3)[0] == pytest.approx(0.3)
    assert np.all(Zero()(np.arange(3.0)) == 0)


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: Step("wrist", 0.1), "unknown platform joint"),
        (lambda: Step(5, 0.1), "unknown platform joint"),
        (lambda: Sine("pan", 0.1, 0.0), "period_s"),
        (lambda: Sine("pan", float("nan"), 1.0), "amplitude"),
        (lambda: RandomSteps("pan", "cauchy", 0.1, 0.1, 1.0), "distribution"),
        (lambda: RandomSteps("pan", "normal", -0.1, 0.1, 1.0), "scale"),
        (lambda: Sampled(np.array([1.0, 0.0]), np.zeros(2), "pan"), "strictly increasing"),
        (lambda: Sampled(np.array([0.0, 1.0]), np.zeros(3)), "shape"),
    ],
)
def test_bad_disturbances_are_refused(make, message):
    with pytest.raises(ConfigurationError, match=message):
        make()


def test_callables_returning_garbage_are_refused():
    with pytest.raises(ConfigurationError, match="3 finite"):
        FromCallable(lambda t: np.array([np.nan, 0, 0]))(0.0)


def test_platform_index_accepts_roles_names_and_indices():
    assert [platform_index(x) for x in ("track", "PAN", "joint_3", 1)] == [0, 1, 2, 1]


@pytest.mark.parametrize("make, message", [
    (lambda: RandomSteps("pan", "normal", 0.01, 0.1, 1.0, seed=-5), "seed must be >= 0, got -5"),
    (lambda: RandomSteps("pan", "normal", 0.01, 1e-300, 1e300),
     "a RandomSteps of 1e+300 s every 1e-300 s draws inf samples; at most 10000000 are allowed"),
    (lambda: RandomSteps("pan", "normal", "big", 0.1, 1.0), "scale must be a number, got 'big'"),
    (lambda: Step("pan", [1.0, 2.0]), "amplitude must be a number, got [1.0, 2.0]"),
    (lambda: Sum(()), "a Sum needs at least one term"),
    (lambda: Sum((Step("pan", 0.1), 3)), "Sum terms must be Disturbances, got int"),
    (lambda: Sampled(["a", "b"], [0.0, 1.0], joint="pan"), "t_s must be an array of real numbers"),
    (lambda: Sampled([0.0, 1.0, 2.0], [[0.0], [1.0, 2.0]]), "values must be an array of real numbers"),
])
def test_hostile_disturbance_values_are_configuration_errors(make, message):
    with pytest.raises(ConfigurationError, match=re.escape(message)):
        make()


@pytest.mark.parametrize("returned", ["abc", [1.0, 2.0], None, [1.0, float("nan"), 0.0]])
def test_a_callable_returning_garbage_is_a_configuration_error(returned):
    with pytest.raises(ConfigurationError, match="a disturbance callable must return 3 finite platform offsets"):
        as_disturbance(lambda t: returned)(0.5)

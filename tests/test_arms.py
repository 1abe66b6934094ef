"""Arms from example-robot-data on the report's cart, each with the law that suits its wrist: the
report's cases run, a 10° pan step converges, and both stability maps are produced."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inertial_dr.control import default_law
from inertial_dr.sim import Scenario, robot_for, simulate
from inertial_dr.stability import STABLE_BELOW, dynamic_map, kinematic_map
from inertial_dr.studies.cirsse130 import cases as X

DEG = math.pi / 180
#: (arm, the law its wrist calls for, the servo's inertia scaling): the diagonal-M servo of
#: Eq. 4.1 is unstable on the Panda and the xArm7 at their nominal poses (refused, see
#: test_the_diagonal_servo_is_refused_where_its_modes_are_unstable), so they use the full M.
ARMS = [("ur5", "jdagger", "diagonal"), ("panda", "jdagger", "full"), ("kinova", "jddag", "diagonal"),
        ("xarm7", "jdagger", "full")]


def _scenario(arm, servo_inertia, case, **overrides):
    robot = robot_for(Scenario(duration_s=1.0, robot=arm))
    return X.scenario(case, law=default_law(robot), robot=arm, servo_inertia=servo_inertia, **overrides), robot


@pytest.mark.parametrize("arm, law, servo_inertia", ARMS)
def test_the_law_suits_the_wrist(arm, law, servo_inertia):
    robot = robot_for(Scenario(duration_s=1.0, robot=arm))
    assert default_law(robot).name == law
    assert robot.wrist.spherical == (law == "jddag")


@pytest.mark.parametrize("arm, law, servo_inertia", ARMS)
def test_a_10_degree_pan_step_converges_to_1_mm_and_0_1_degree(arm, law, servo_inertia):
    sc, robot = _scenario(arm, servo_inertia, "step_10deg")
    result = simulate(sc, robot)
    assert result.t[-1] == pytest.approx(5.0, abs=0.004)
    peak = np.abs(result.error[:, :3]).max()
    assert peak > 0.01  # the step did disturb the tool (centimetres)
    assert np.linalg.norm(result.error[-1, :3]) < 1e-3 and result.error[-1, 3] < 0.1 * DEG


@pytest.mark.parametrize("arm, law, servo_inertia", ARMS)
def test_the_16_s_sine_is_rejected(arm, law, servo_inertia):
    sc, robot = _scenario(arm, servo_inertia, "sine_10deg_16s", duration_s=16.0)
    with_law = simulate(sc, robot)
    without = simulate(sc.with_(law=None), robot)
    e_with, e_without = np.abs(with_law.error).max(axis=0), np.abs(without.error).max(axis=0)
    assert e_without[3] == pytest.approx(10 * DEG, rel=0.05)  # held still, the tool turns with the cart
    assert np.all(e_with[:2] < 0.1 * e_without[:2]) and e_with[3] < 0.1 * e_without[3]


@pytest.mark.parametrize("arm, law, servo_inertia", ARMS)
def test_kinematic_and_full_loop_maps_are_produced(arm, law, servo_inertia):
    sc, robot = _scenario(arm, servo_inertia, "step_10deg")
    theta = robot.nominal_q[robot.arm_q]
    kc, delta = [0.5, 1.0], np.radians([10.0, 30.0])
    kin = kinematic_map(robot, theta, sc.base.eta0, kc, delta, law=sc.law)
    dyn = dynamic_map(robot, sc, kc, delta[:1], axes=("pan",))
    assert len(kin) == 8 and len(dyn) == 2 and np.all(np.isfinite(dyn.spectral_radius))
    # a pure rotation of the mount by δ about the vertical: the kinematic boundary is 2 cos δ > 1
    assert kin.stable.all()
    # a 6-DOF arm's loop is asymptotically stable; a 7-DOF one is marginal, since J† leaves the
    # self-motion to the servo, which holds the encoders the law hands back (no null-space term)
    if robot.n_arm == 6:
        assert np.all(dyn.spectral_radius < STABLE_BELOW)
    else:
        assert np.all(dyn.spectral_radius < 1 + 1e-9)


def test_the_diagonal_servo_is_refused_where_its_modes_are_unstable():
    from inertial_dr.core.errors import ConfigurationError

    sc, robot = _scenario("panda", "diagonal", "step_10deg")
    with pytest.raises(ConfigurationError, match=r'unstable on cart_panda.*servo_inertia="full"'):
        simulate(sc, robot)

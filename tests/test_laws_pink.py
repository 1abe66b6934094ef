"""The pink law (pink's FrameTask solved by pink.solve_ik) against the project's own first-order
laws: for a small error it is the dls law's step with the same λ, and within the damping's
bound of the ik law's step; in the closed loop it holds the tool as the dls law does."""

from __future__ import annotations

import functools
import math
import sys

import numpy as np
import pinocchio as pin
import pytest

import inertial_dr as idr
from inertial_dr.bases.disturbances import Step
from inertial_dr.control.laws import DlsLaw, IkLaw, PinkLaw
from inertial_dr.core.errors import ConfigurationError

pytest.importorskip("pink")  # the `laws` extra

KC = np.diag([1.0, 0.8, 1.2, 0.9, 1.1, 1.0])


@functools.lru_cache(maxsize=None)
def _robot(base):
    return idr.load_robot(base=base) if base else idr.load_robot()


def _tool(robot, q):
    d = robot.model.createData()
    pin.framesForwardKinematics(robot.model, d, q)
    return d.oMf[robot.frame_id(robot.roles.tool)].homogeneous.copy()


def _singular_values(robot, q):
    """σ of the arm's tool Jacobian at q (world-aligned: the mount rotation leaves σ as it is)."""
    J = pin.computeFrameJacobian(robot.model, robot.model.createData(), q, robot.frame_id(robot.roles.tool),
                                 pin.LOCAL_WORLD_ALIGNED)[:, robot.arm_v]
    return np.linalg.svd(J, compute_uv=False)


def _cases(robot, rng, size):
    """(q_bind, θ, T_des, T_meas, |u|): the law bound on a moved nominal base, the arm off its
    nominal pose, and a measured pose ``size`` (m and rad) from the target."""
    for _ in range(4):
        q = robot.nominal_q.copy()
        q[robot.base_q] += rng.uniform(-0.3, 0.3, robot.base_q.size)  # the law must use the base where it assumes it is
        q[robot.arm_q] += rng.uniform(-0.2, 0.2, robot.arm_q.size)
        T_des = _tool(robot, q)
        xi = rng.normal(size=6)
        xi *= size / np.linalg.norm(xi)
        T_meas = T_des.copy()
        T_meas[:3, 3] += xi[:3]
        T_meas[:3, :3] = pin.exp3(xi[3:]) @ T_des[:3, :3]
        yield q, q[robot.arm_q].copy(), T_des, T_meas, np.linalg.norm(KC @ xi)


@pytest.mark.parametrize("base", [None, "ship"])
@pytest.mark.parametrize("damping", [0.01, 0.1])
def test_pink_step_is_the_dls_step_with_the_same_damping_to_second_order(rng, base, damping):
    """Both solve min ‖J Δθ − e‖² + λ²‖Δθ‖²; pink's error is the log of the pose error in the
    tool frame, the dls law's the small-angle vector in frame 0, the same to first order. So the
    steps differ by O(|u|²): relatively by at most |u|/σ_min, and ten times less error gives a
    difference at least thirty times smaller (a first-order mismatch would give ten). On the cart
    and on the ship's deck (six base joints, which pink's model of the arm holds at η0)."""
    robot = _robot(base)
    for size in (1e-3, 1e-5):
        for q, theta, T_des, T_meas, u in _cases(robot, rng, size):
            pink = PinkLaw(Kc=KC, damping=damping).bind(robot, q, T_des)
            dls = DlsLaw(Kc=KC, damping=damping).bind(robot, q, T_des)
            sigma_min = _singular_values(robot, q).min()
            step = dls.delta_theta(theta, T_meas)
            near = np.linalg.norm(pink.delta_theta(theta, T_meas) - step)
            assert near <= u / sigma_min * np.linalg.norm(step)
            T_tenth = T_des.copy()  # the same error direction, a tenth of the size
            T_tenth[:3, 3] = T_des[:3, 3] + 0.1 * (T_meas[:3, 3] - T_des[:3, 3])
            T_tenth[:3, :3] = pin.exp3(0.1 * pin.log3(T_meas[:3, :3] @ T_des[:3, :3].T)) @ T_des[:3, :3]
            nearer = np.linalg.norm(pink.delta_theta(theta, T_tenth) - dls.delta_theta(theta, T_tenth))
            if size == 1e-3:  # at 1e-5 the difference is at the solver's and rounding's level
                assert nearer < near / 30


@pytest.mark.parametrize("damping", [1e-4, 0.01, 0.1])
def test_pink_step_is_within_the_dampings_bound_of_the_ik_step(robot, rng, damping):
    """The ik law lands on the pose (J⁺ u to first order); damping shrinks each singular
    direction's step by λ²/(σ² + λ²), so |Δθ_pink − Δθ_ik| ≤ λ²/(σ_min² + λ²)·|Δθ_ik|, plus the
    second-order terms (|u|²/σ_min at |u| = 1e-5)."""
    for q, theta, T_des, T_meas, u in _cases(robot, rng, 1e-5):
        sigma_min = _singular_values(robot, q).min()
        pink = PinkLaw(Kc=KC, damping=damping).bind(robot, q, T_des).delta_theta(theta, T_meas)
        ik = IkLaw(Kc=KC).bind(robot, q, T_des)
        step = ik.delta_theta(theta, T_meas)
        assert ik.converged
        bound = damping**2 / (sigma_min**2 + damping**2) * np.linalg.norm(step) + u**2 / sigma_min
        assert np.linalg.norm(pink - step) <= bound


def test_pink_step_is_its_qps_minimiser_where_proxqp_by_default_finds_no_step(robot):
    """A state of a diverging 50° pan step: a large error (body twist ``e``) at an arm pose whose
    QP has condition 4e4, which ProxQP on pink's default scaling calls unbounded. The step is the
    minimiser of ½‖J_t Δθ + e‖² + ½λ²‖Δθ‖², J_t = −Jlog6(T_t⁻¹T)·J_tool (pink's task), here from
    Pinocchio on the full model and a linear solve."""
    theta = np.array([-0.5929, 0.1577, 1.6254, -0.0141, 1.3131, 0.082])
    q = robot.configuration(base=np.zeros(3), arm=theta)
    d = robot.model.createData()
    f = robot.frame_id(robot.roles.tool)
    pin.framesForwardKinematics(robot.model, d, q)
    T = d.oMf[f].copy()
    J = pin.computeFrameJacobian(robot.model, d, q, f, pin.LOCAL)[:, robot.arm_v]
    e = np.array([-0.1234, -0.2198, 0.0497, 0.0467, 0.0408, 0.2129])
    T_target = T * pin.exp6(e)
    # held at T_target and measured at T (K_c = I): the law's target is T_target itself
    step = PinkLaw(damping=0.01).bind(robot, q, T_target.homogeneous).delta_theta(theta, T.homogeneous)
    J_t = -pin.Jlog6(T_target.actInv(T)) @ J
    expected = -np.linalg.solve(J_t.T @ J_t + 1e-4 * np.eye(6), J_t.T @ e)
    np.testing.assert_allclose(step, expected, rtol=1e-9, atol=1e-12)


def test_pink_law_holds_the_tool_through_a_pan_step_as_the_dls_law_does(robot):
    """A 2° pan step at 0.1 s. Held still, the tool turns with the cart (its attitude error stays
    near the step). With the pink law it is back within 1 mm and 0.05° by 2 s, and its error
    follows the dls law's (same λ): the steps differ relatively by at most |u|/σ_min (the test
    above), so the errors may differ by that fraction of their peak, |u| the peak error."""
    step = math.radians(2.0)
    base = idr.Scenario(duration_s=2.0, robot=robot, disturbance=Step("pan", step, start_s=0.1))
    held = idr.simulate(base.with_(law=None))
    pink = idr.simulate(base.with_(law=PinkLaw(damping=0.01)))
    dls = idr.simulate(base.with_(law=DlsLaw(damping=0.01)))
    assert held.error[-1, 3] == pytest.approx(step, rel=0.05)  # error columns X, Y, Z (m), φ (rad)
    assert np.linalg.norm(pink.error[-1, :3]) < 1e-3 and pink.error[-1, 3] < math.radians(0.05)
    peak = np.abs(pink.error).max(axis=0)
    sigma_min = min(_singular_values(robot, q).min() for q in pink.q[::50])
    assert np.all(np.abs(pink.error - dls.error).max(axis=0) <= np.linalg.norm(peak) / sigma_min * peak)


def test_pink_law_refuses_a_free_floating_base(robot, q_nominal):
    bound = PinkLaw().bind(robot, q_nominal, _tool(robot, q_nominal))
    with pytest.raises(ConfigurationError, match="no generalized-Jacobian form"):
        bound.use_jacobian("generalized")


@pytest.mark.parametrize("damping", [0.0, -0.1, math.nan])
def test_pink_law_refuses_a_damping_that_is_not_positive(damping):
    with pytest.raises(ConfigurationError, match="damping"):
        PinkLaw(damping=damping)


def test_without_pink_the_law_and_the_command_line_name_the_extra(monkeypatch, capsys, tmp_path):
    from inertial_dr.cli import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setitem(sys.modules, "pink", None)  # import pink now fails
    with pytest.raises(ConfigurationError, match=r"pip install 'inertial_dr\[laws\]'"):
        PinkLaw()
    assert main(["simulate", "--law", "pink", "--duration", "0.1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "the pink law needs pink" in err and "inertial_dr[laws]" in err

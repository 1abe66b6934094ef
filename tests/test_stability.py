"""Stability analysis: the kinematic loop of Sections 3.2–3.4 against closed forms (ρ = 2 cos α,
Theorem 3.1, the 60° claim), python-control against numpy, and the linearised full loop
against finite differences, a second (single-rate, python-control) implementation and the
nonlinear simulation itself."""

from __future__ import annotations

import math
import warnings

import control
import numpy as np
import pinocchio as pin
import pytest

from inertial_dr import stability as S
from inertial_dr.kinematics.attitude import rotation_angles
from inertial_dr.control import PIDGains
from inertial_dr.bases.cart import CART_ROTATION_AXES
from inertial_dr.bases.disturbances import Step
from inertial_dr.core.errors import ConfigurationError, SimulationDivergedError, UnstableGainWarning
from inertial_dr.inverses.reference import wrist_blocks
from inertial_dr.kinematics.jacobians import jacobian
from inertial_dr.stability.linear_loop import _nominal_gravity
from inertial_dr.studies.cirsse130.closed_forms import singular_configuration
from inertial_dr.studies.cirsse130.stability_section import report_section
from inertial_dr.control import default_arm_gains
from inertial_dr.sim import Scenario, Schedule, SensorModel, simulate

from conftest import random_configurations

DEG = math.pi / 180


@pytest.fixture(scope="module")
def scenario():
    return Scenario(duration_s=1.0)


def _nonsingular(robot, q, sigma_min=0.1, margin=1.5):
    B, _, E = wrist_blocks(jacobian(robot, q, "3", "9", "6"))
    return min(np.linalg.svd(B, compute_uv=False)[-1], np.linalg.svd(E, compute_uv=False)[-1]) > margin * sigma_min


# ------------------------------------------------------------------ α and ρ


def test_rho_is_two_cos_alpha_and_lies_on_the_shifted_unit_circle():
    alpha = np.linspace(-89.9, 89.9, 721) * DEG
    r = S.rho(alpha)
    np.testing.assert_allclose(S.rho_eq_3_19(alpha), 2 * np.cos(alpha), rtol=1e-12)
    np.testing.assert_allclose(r, 2 * np.cos(alpha), rtol=1e-12)
    # Eq. 3.15–3.17: the point at distance ρ along the ray at angle α is on |λ − 1| = 1
    np.testing.assert_allclose(np.abs(r * np.exp(1j * alpha) - 1.0), 1.0, atol=1e-12)
    # Eq. 3.18 inverts it
    np.testing.assert_allclose(np.arctan(np.sqrt(4 / r**2 - 1)), np.abs(alpha), atol=1e-9)


def test_no_positive_gain_is_stable_beyond_90_degrees():
    alpha = np.linspace(90.5, 180, 50) * DEG
    k = np.linspace(1e-3, 3, 300)
    assert np.all(np.abs(1 - k[None, :] * np.exp(1j * alpha[:, None])) > 1)
    assert np.all(S.rho(alpha) == 0.0)
    assert np.all(S.rho_eq_3_19(alpha) > 0)  # the printed formula alone would claim a stable gain


# ---------------------------------------------------------------- Theorem 3.1


def test_undisturbed_nonsingular_spectrum_is_kc(robot, rng):
    qs = [q for q in random_configurations(robot, rng, 40) if _nonsingular(robot, q)][:8]
    assert len(qs) >= 5
    for q in qs:
        kc = rng.uniform(0.05, 2.0)
        lam = np.linalg.eigvals(S.closed_loop_matrix(robot, q[3:], q[:3], Kc=kc))
        np.testing.assert_allclose(lam, kc, atol=1e-9)
        # a full gain matrix: J J‡ = I, so M_k is similar to K_c
        A = rng.normal(size=(6, 6))
        Kc = A @ A.T + 0.1 * np.eye(6)
        M = S.closed_loop_matrix(robot, q[3:], q[:3], Kc=Kc)
        np.testing.assert_allclose(np.sort(np.linalg.eigvals(M).real), np.sort(np.linalg.eigvalsh(Kc)), rtol=1e-8)


@pytest.mark.parametrize("kind", ["wrist", "arm_fully_stretched", "hand_over_head"])
def test_singular_spectrum_has_zeros_for_the_dropped_directions(robot, rng, kind):
    q = singular_configuration(kind, random_configurations(robot, rng, 1)[0])
    B, _, E = wrist_blocks(jacobian(robot, q, "3", "9", "6"))
    rank = sum(int(np.sum(np.linalg.svd(X, compute_uv=False) >= 0.1)) for X in (B, E))  # r + s of Eq. 3.31
    assert rank < 6
    lam = np.sort(np.abs(np.linalg.eigvals(S.closed_loop_matrix(robot, q[3:], q[:3], Kc=0.7))))
    np.testing.assert_allclose(lam[: 6 - rank], 0.0, atol=1e-9)
    np.testing.assert_allclose(lam[6 - rank:], 0.7, atol=1e-9)


# ------------------------------------------------------------- python-control


def test_python_control_poles_and_response_match_the_recursion(robot, q_nominal):
    M = S.closed_loop_matrix(robot, q_nominal[3:], q_nominal[:3], [0.0, 35 * DEG, 10 * DEG], Kc=1.3)
    sys = S.closed_loop_system(M)
    assert sys.dt == pytest.approx(S.T_LAW_S)
    poles, eig = sys.poles(), np.linalg.eigvals(np.eye(6) - M)
    assert max(np.abs(poles[:, None] - eig[None, :]).min(axis=1)) < 1e-10
    # forced response from u0 = 0 toward u_d: Eq. 3.10 iterated by hand
    u_d = np.array([0.1, -0.05, 0.02, 0.01, 0.03, -0.02])
    n = 20
    resp = control.forced_response(sys, T=np.arange(n) * S.T_LAW_S, U=np.tile(u_d, (n, 1)).T, X0=np.zeros(6))
    u, by_hand = np.zeros(6), []
    for _ in range(n):
        by_hand.append(u.copy())
        u = (np.eye(6) - M) @ u + M @ u_d
    np.testing.assert_allclose(resp.outputs.T, by_hand, atol=1e-12)


# ------------------------------------------------------------ the 60° claim


@pytest.mark.parametrize("axis", ["pan", "tilt"])
def test_kinematic_boundary_for_unit_gain_is_60_degrees(robot, q_nominal, axis):
    # a rotation δ about one axis has eigenvalues e^{±iδ}; |1 − e^{iδ}| = 1 at δ = 60°
    delta = S.kinematic_boundary(robot, q_nominal[3:], q_nominal[:3], axis, kc=1.0)
    assert abs(math.degrees(delta) - 60.0) < 1.0


def test_kinematic_map_equals_pointwise_eigenvalues_and_the_analytic_boundary(robot, q_nominal, rng):
    kc = np.linspace(0.0, 3.0, 31)
    delta = np.linspace(-85, 85, 35) * DEG
    smap = S.kinematic_map(robot, q_nominal[3:], q_nominal[:3], kc, delta)
    assert len(smap) == 2 * kc.size * delta.size
    for i in rng.choice(len(smap), 12, replace=False):
        d = np.zeros(3)
        d[CART_ROTATION_AXES[smap.axis[i]]] = math.radians(smap.delta_deg[i])
        M = S.closed_loop_matrix(robot, q_nominal[3:], q_nominal[:3], d, Kc=smap.kc[i])
        assert smap.spectral_radius[i] == pytest.approx(S.spectral_radius(np.eye(6) - M), abs=1e-10)
    bound = 2 * np.cos(np.radians(smap.delta_deg))
    clear = np.abs(smap.kc - bound) > 1e-6
    assert np.array_equal(smap.stable[clear], ((smap.kc > 0) & (smap.kc < bound))[clear])


def test_gain_choice_of_eq_3_42_sits_on_the_boundary(robot, q_nominal):
    eta0, theta = q_nominal[:3], q_nominal[3:]
    choice = S.choose_gain(robot, eta0, [0.0, 40 * DEG, 0.0])
    assert choice.alpha_rad == pytest.approx(40 * DEG, abs=1e-9)
    assert choice.kc == pytest.approx(2 * math.cos(40 * DEG), rel=1e-9)
    r = S.kinematic_radius(robot, theta, eta0, "pan", [0.99 * choice.kc, 1.01 * choice.kc], [40 * DEG])[0]
    assert r[0] < 1 < r[1]
    # pan and tilt together: α is the equivalent angle of the composed rotation
    both = S.choose_gain(robot, eta0, [0.0, 25 * DEG, 20 * DEG])
    R = S.disturbance_rotation(robot, eta0, both.worst_delta)
    assert both.alpha_rad == pytest.approx(float(rotation_angles(R)), abs=1e-9)
    assert both.alpha_rad > 25 * DEG


def test_gain_above_the_bound_is_reported(robot, q_nominal):
    eta0 = q_nominal[:3]
    bound = 2 * math.cos(50 * DEG)
    with pytest.warns(UnstableGainWarning, match=f"{bound:.4g}"):
        assert S.check_gain(1.5, robot, eta0, [0.0, 50 * DEG, 0.0]) is False
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert S.check_gain(1.2, robot, eta0, [0.0, 50 * DEG, 0.0]) is True


@pytest.mark.parametrize("Kc", [np.eye(5), np.full((6, 6), np.nan), -np.eye(6), np.diag([1, 1, 1, 1, 1, -0.2]),
                                "stiff", np.ones(6)])
def test_malformed_gain_is_refused(robot, q_nominal, Kc):
    with pytest.raises(ConfigurationError, match="Kc"):
        S.closed_loop_matrix(robot, q_nominal[3:], q_nominal[:3], Kc=Kc)
    with pytest.raises(ConfigurationError, match="Kc"):
        S.check_gain(Kc, robot, q_nominal[:3], [0.0, 0.1, 0.0])


# --------------------------------------------------------------- the full loop


def test_linearised_plant_matches_central_differences_of_aba(robot, rng):
    q = random_configurations(robot, rng, 1)[0]
    tau = rng.normal(scale=20.0, size=robot.nv)
    sys = S.linearize_plant(robot, q, tau)
    A, B = np.asarray(sys.A), np.asarray(sys.B)
    n, h = robot.nv, 1e-6
    v0 = np.zeros(n)
    aba = lambda qq, vv, tt: pin.aba(robot.model, robot.data, qq, vv, tt).copy()  # noqa: E731
    fd = np.zeros((n, 3 * n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        fd[:, i] = (aba(q + e, v0, tau) - aba(q - e, v0, tau)) / (2 * h)
        fd[:, n + i] = (aba(q, v0 + e, tau) - aba(q, v0 - e, tau)) / (2 * h)
        fd[:, 2 * n + i] = (aba(q, v0, tau + e * 1e3) - aba(q, v0, tau - e * 1e3)) / (2 * h * 1e3)
    analytic = np.hstack([A[n:, :n], A[n:, n:], B[n:]])
    np.testing.assert_allclose(analytic, fd, atol=1e-5 * np.abs(fd).max())
    np.testing.assert_array_equal(A[:n], np.hstack([np.zeros((n, n)), np.eye(n)]))


@pytest.mark.parametrize("inertia", ["diagonal", "full"])
def test_servo_torque_gradient_matches_central_differences(robot, scenario, inertia):
    loop = S.linearize_loop(robot, scenario.with_(servo_inertia=inertia), [0.0, 0.0, 20 * DEG])
    q_nom = loop.q_eq.copy()
    q_nom[:3] = scenario.base.eta0
    u = np.linalg.solve(loop.arm_mass, loop.tau_eq[3:] - _nominal_gravity(robot, loop.q_eq, scenario.base.eta0)[3:])
    assert np.abs(u).max() > 1e-3  # the gravity mismatch makes the M-derivative term matter

    def tau(theta):
        qq = q_nom.copy()
        qq[3:] = theta
        M = pin.crba(robot.model, robot.data, qq)
        M = (np.triu(M) + np.triu(M, 1).T)[3:, 3:]
        S_ = np.diag(np.diag(M)) if inertia == "diagonal" else M
        return S_ @ u + pin.computeGeneralizedGravity(robot.model, robot.data, qq)[3:]

    h = 1e-6
    fd = np.column_stack([(tau(q_nom[3:] + h * e) - tau(q_nom[3:] - h * e)) / (2 * h) for e in np.eye(6)])
    np.testing.assert_allclose(loop.arm_torque_gradient, fd, atol=1e-6 * np.abs(fd).max())


@pytest.mark.parametrize("integral", [True, False])
def test_lifted_loop_equals_python_control_interconnection_at_one_rate(robot, scenario, integral):
    g = default_arm_gains(6)
    gains = g if integral else PIDGains(g.kp, 0 * g.ki, g.kd, g.velocity_filter_hz)
    sc = scenario.with_(schedule=Schedule(0.0045, 1, 1, 1), arm_gains=gains)
    loop = S.linearize_loop(robot, sc, [0.0, 30 * DEG, 0.0])
    for kc in (0.4, 2.5):
        ev = np.linalg.eigvals(loop.monodromy([kc])[0])
        ev = ev[np.abs(ev) > 1e-8]
        poles = control.poles(S.single_rate_loop(loop, kc))
        poles = poles[np.abs(poles) > 1e-8]
        assert ev.size == poles.size
        assert max(np.abs(ev[:, None] - poles[None, :]).min(axis=1)) < 1e-8
        assert S.single_rate_radius(loop, [kc])[0] == pytest.approx(loop.radius([kc])[0], abs=1e-12)


def test_linear_loop_predicts_the_nonlinear_simulation_to_second_order(robot, scenario):
    """The lifted model run from the simulation's initial state reproduces simulate()'s pose
    deviations; the mismatch is the neglected second-order term, so it scales with δ²."""
    mismatch = []
    for amp in (0.5 * DEG, 1.0 * DEG):
        sc = scenario.with_(duration_s=0.306, disturbance=Step("pan", amp, 0.0), torque_limits=False)
        res = simulate(sc, robot)
        loop = S.linearize_loop(robot, sc, [0.0, amp, 0.0])
        pin.framesForwardKinematics(robot.model, robot.data, loop.q_eq)
        T_eq = robot.data.oMf[robot.frame_id("E")].homogeneous.copy()
        assert np.abs(T_eq - res.T_0_E_desired).max() < 1e-10  # the equilibrium holds the desired pose
        ticks, lin = loop.simulate_linear(loop.initial_deviation(sc), 1.0)
        n = len(res.t)
        np.testing.assert_allclose(ticks[:n] * sc.schedule.base_dt_s, res.t, atol=1e-12)
        nl = np.array([np.r_[T[:3, 3] - T_eq[:3, 3], pin.log3(T[:3, :3] @ T_eq[:3, :3].T)] for T in res.T_0_E])
        mismatch.append(np.abs(nl - lin[:n]).max() / np.abs(nl).max())
    assert mismatch[0] < 0.01
    assert 1.6 < mismatch[1] / mismatch[0] < 2.4  # relative mismatch ∝ δ: absolute ∝ δ²


def test_linear_loop_with_a_delayed_sensor_follows_the_simulation(robot, scenario):
    """A 5 ms transport delay: readings in flight become states of the lifted model."""
    amp = 0.5 * DEG
    sc = scenario.with_(duration_s=0.306, disturbance=Step("pan", amp, 0.0), torque_limits=False,
                        sensor=SensorModel(delay_s=0.005))
    res = simulate(sc, robot)
    loop = S.linearize_loop(robot, sc, [0.0, amp, 0.0])
    # 5 ms = 17 base ticks: the law uses the reading from ⌈17/12⌉ = 2 sensor periods back
    assert loop.n_states == S.linearize_loop(robot, scenario, [0.0, amp, 0.0]).n_states + 2 * 6
    pin.framesForwardKinematics(robot.model, robot.data, loop.q_eq)
    T_eq = robot.data.oMf[robot.frame_id("E")].homogeneous.copy()
    _, lin = loop.simulate_linear(loop.initial_deviation(sc), 1.0)
    nl = np.array([np.r_[T[:3, 3] - T_eq[:3, 3], pin.log3(T[:3, :3] @ T_eq[:3, :3].T)] for T in res.T_0_E])
    assert np.abs(nl - lin[: len(nl)]).max() / np.abs(nl).max() < 0.01


@pytest.mark.parametrize("delta_deg, expect_stable", [(40.0, True), (57.0, False)])
def test_full_loop_prediction_matches_simulation(robot, scenario, delta_deg, expect_stable):
    """K_c = I on the pan axis: 57° is inside the kinematic bound (60°) but beyond the full loop's (≈ 50°)."""
    d = delta_deg * DEG
    radius = S.linearize_loop(robot, scenario, [0.0, d, 0.0]).radius([1.0])[0]
    assert (radius < 1) == expect_stable
    assert S.kinematic_radius(robot, robot.nominal_q[3:], scenario.base.eta0, "pan", [1.0], [d])[0, 0] < 1
    sc = scenario.with_(duration_s=7.0, disturbance=S.ramped_offset("pan", d, 2.0))
    try:
        converged, _ = S.classify_run(simulate(sc, robot))
    except SimulationDivergedError as exc:
        converged, _ = S.classify_run(error=exc)
    assert converged == expect_stable


def test_stability_map_csv_has_one_row_per_point(robot, q_nominal, tmp_path):
    smap = S.kinematic_map(robot, q_nominal[3:], q_nominal[:3], [0.5, 1.0, 1.5], np.radians([-30, 0, 70]))
    path = smap.save_csv(tmp_path / "k.csv")
    lines = path.read_text().splitlines()
    assert lines[0] == "axis,kc,delta_deg,servo_gain,spectral_radius,stable"
    assert len(lines) == 1 + len(smap) == 1 + 18
    rows = [ln.split(",") for ln in lines[1:]]
    np.testing.assert_allclose([float(r[4]) for r in rows], smap.spectral_radius, rtol=1e-8)
    assert [int(r[5]) for r in rows] == smap.stable.astype(int).tolist()
    assert list(tmp_path.iterdir()) == [path]  # written atomically: no temporary left behind


def test_report_section_without_results_says_how_to_make_them(tmp_path):
    with pytest.raises(ConfigurationError, match="inertial-dr stability"):
        report_section(tmp_path)


def test_stability_command_writes_the_maps_and_a_report_section(tmp_path, capsys):
    from inertial_dr.cli import main

    assert main(["stability", "--quick", "--no-sim", "--quiet", "--out", str(tmp_path)]) == 0
    assert "pan 60.000 deg" in capsys.readouterr().out
    header = "axis,kc,delta_deg,servo_gain,spectral_radius,stable"
    for name in ("stability_kinematic.csv", "stability_dynamic.csv"):
        lines = (tmp_path / name).read_text().splitlines()
        assert lines[0] == header and len(lines) > 100
    dyn = [ln.split(",") for ln in (tmp_path / "stability_dynamic.csv").read_text().splitlines()[1:]]
    radius = np.array([float(r[4]) for r in dyn])
    stable = np.array([r[5] == "1" for r in dyn])
    assert np.array_equal(stable, radius < S.STABLE_BELOW)  # NaN (no equilibrium) is not stable
    assert {r[0] for r in dyn} == {"pan", "tilt"} and len({r[3] for r in dyn}) > 1
    text = report_section(tmp_path)
    for fig in ("stability_lambda_plane.png", "stability_kinematic.png", "stability_dynamic.png"):
        assert (tmp_path / fig).stat().st_size > 10_000 and f"]({fig})" in text
    assert "60.000°" in text

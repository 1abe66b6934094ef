"""Deck-motion envelopes and the sea pose against independent oracles: a planar two-link arm on a
heaving deck (closed-form inverse kinematics, point-mass dynamics by virtual work, brute-force grids
over amplitudes and over poses), the first-order phasors against the exact trajectory at a small
amplitude, and the envelope's edge by closed-loop simulation."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from inertial_dr.bases.rao import write_rao_csv
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.robots.deck import DECK_JOINTS, mount_on_deck
from inertial_dr.robots.loading import build_robot
from inertial_dr.robots.srdf import SemanticInfo
from inertial_dr.studies.seastate.envelope import (Band, arm_angles, joint_phasors, linear_envelope,
                                                   with_arm_angles)
from inertial_dr.studies.seastate.sea_pose import DECK_CLEARANCE_M, SearchBudget, find_sea_pose
from inertial_dr.studies.seastate.trajectory import exact_envelope, trajectory_use, wave_trajectory

L1, L2, M1, M2, PEDESTAL, G = 0.4, 0.3, 3.0, 2.0, 0.5, 9.81
PLANAR_TASK = (0, 2)  # the tool point's world x and z


def _planar_urdf(lower, upper, speed, effort) -> str:
    inertia = '<inertia ixx="1e-9" iyy="1e-9" izz="1e-9" ixy="0" ixz="0" iyz="0"/>'
    limit = f'<limit lower="{lower}" upper="{upper}" effort="{effort}" velocity="{speed}"/>'
    return f"""<robot name="planar"><link name="root"/>
<joint name="j1" type="revolute"><parent link="root"/><child link="l1"/><axis xyz="0 1 0"/>{limit}</joint>
<link name="l1"><inertial><origin xyz="{L1} 0 0"/><mass value="{M1}"/>{inertia}</inertial></link>
<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="{L1} 0 0"/><axis xyz="0 1 0"/>{limit}</joint>
<link name="l2"><inertial><origin xyz="{L2} 0 0"/><mass value="{M2}"/>{inertia}</inertial></link>
<joint name="tj" type="fixed"><parent link="l2"/><child link="tool"/><origin xyz="{L2} 0 0"/></joint>
<link name="tool"/></robot>"""


def planar_robot(lower=-3.0, upper=3.0, speed=100.0, effort=1e4):
    """Two links in the deck's x-z plane (axes along y) on a 0.5 m pedestal, point masses at the
    links' ends."""
    arm = pin.buildModelFromXML(_planar_urdf(lower, upper, speed, effort))
    model, _ = mount_on_deck(arm, PEDESTAL)
    return build_robot(model, "planar", None, SemanticInfo({"base": DECK_JOINTS, "arm": ("j1", "j2")}, "tool"))


@pytest.fixture(scope="module")
def heave_band(tmp_path_factory) -> Band:
    """A vessel that only heaves, one for one and in phase with the wave; the arm at its motion centre."""
    path = tmp_path_factory.mktemp("rao") / "heave.csv"
    values = np.zeros((2, 2, 6), dtype=complex)
    values[..., 2] = 1.0
    write_rao_csv(path, [0.1, 10.0], [0.0, math.pi], values, ["vessel: heave only"])
    return Band(vessel=str(path), deck_position_m=(0.0, 0.0, 0.0), periods_s=(2.0,))


def closed_form(theta0, amplitude, omega, t):
    """Joint angles, speeds and torques holding the tool of pose ``theta0`` while the deck heaves
    ``amplitude cos(ω t)``: planar IK (same elbow branch) and τ = Σ m (p̈ + g e_z) · ∂p/∂θ, with
    p̈ and θ̇ by central differences of the closed forms (h = 1e-4 s)."""
    t1, t2 = theta0
    u = L1 * math.cos(t1) + L2 * math.cos(t1 + t2)  # the tool, in joint 1's plane: x and down
    w = L1 * math.sin(t1) + L2 * math.sin(t1 + t2)
    branch = 1.0 if t2 >= 0 else -1.0

    def angles(tt):
        ww = w + amplitude * np.cos(omega * tt)  # the mount rises by the heave: the tool sits lower
        c2 = (u**2 + ww**2 - L1**2 - L2**2) / (2 * L1 * L2)
        q2 = branch * np.arccos(c2)  # nan out of reach
        q1 = np.arctan2(ww, u) - np.arctan2(L2 * np.sin(q2), L1 + L2 * np.cos(q2))
        return np.stack([q1, q2], -1)

    def elbow(tt):
        q = angles(tt)
        z = PEDESTAL + amplitude * np.cos(omega * tt) - L1 * np.sin(q[..., 0])
        return np.stack([L1 * np.cos(q[..., 0]), z], -1)

    h = 1e-4
    q = angles(t)
    qd = (angles(t + h) - angles(t - h)) / (2 * h)
    acc1 = (elbow(t + h) - 2 * elbow(t) + elbow(t - h)) / h**2  # the tool's point mass does not move
    s1, c1, s12, c12 = np.sin(q[:, 0]), np.cos(q[:, 0]), np.sin(q.sum(1)), np.cos(q.sum(1))
    # ∂p/∂θ in (x, z): elbow (−L1 s1, −L1 c1) on θ1; tool (−L1 s1 − L2 s12, −L1 c1 − L2 c12) and (−L2 s12, −L2 c12)
    f1 = M1 * np.stack([acc1[:, 0], acc1[:, 1] + G], 1)
    f2 = M2 * np.stack([np.zeros_like(t), np.full_like(t, G)], 1)
    tau1 = (f1 * np.stack([-L1 * s1, -L1 * c1], 1)).sum(1) + (f2 * np.stack([-L1 * s1 - L2 * s12, -L1 * c1 - L2 * c12], 1)).sum(1)
    tau2 = (f2 * np.stack([-L2 * s12, -L2 * c12], 1)).sum(1)
    return q, qd, np.stack([tau1, tau2], 1)


THETA0 = (0.6, 1.2)


def test_the_held_trajectory_is_the_closed_form_ik_and_point_mass_dynamics(heave_band):
    robot = planar_robot()
    q0 = with_arm_angles(robot, THETA0)
    amplitude, omega = 0.08, math.pi
    tr = wave_trajectory(robot, q0, heave_band, amplitude, 2.0, 180.0, steps=32, task=PLANAR_TASK)
    s = tr.scored
    q, qd, tau = closed_form(THETA0, amplitude, omega, tr.t[s])
    assert tr.converged
    np.testing.assert_allclose(np.array([arm_angles(robot, x) for x in tr.q[s]]), q, atol=1e-9)
    np.testing.assert_allclose(tr.v[s][:, robot.arm_v], qd, atol=1e-6)
    np.testing.assert_allclose(tr.tau[s], tau, rtol=1e-5, atol=1e-5)


def _grid_use(theta0, amplitude, robot, omega=math.pi):
    """The closed forms' limit use over one dense period (inf out of reach)."""
    t = np.linspace(0.0, 2 * math.pi / omega, 401)
    q, qd, tau = closed_form(theta0, amplitude, omega, t)
    if not np.all(np.isfinite(q)):
        return math.inf
    lo, hi = robot.model.lowerPositionLimit[robot.arm_q], robot.model.upperPositionLimit[robot.arm_q]
    start = np.asarray(theta0)
    moved = q - start
    position = np.where(moved >= 0, moved / (hi - start), -moved / (start - lo)).max()
    speed = (np.abs(qd) / robot.model.velocityLimit[robot.arm_v]).max()
    torque = (np.abs(tau) / robot.model.effortLimit[robot.arm_v]).max()
    return max(position, speed, torque)


@pytest.mark.parametrize("limits, kind", [({"lower": -3.0, "upper": 1.5}, "position"),
                                           ({"speed": 0.4}, "speed"),
                                           ({"effort": 14.0}, "torque")])
def test_the_exact_envelope_is_the_brute_force_grid_over_amplitudes(heave_band, limits, kind):
    robot = planar_robot(**limits)
    q0 = with_arm_angles(robot, THETA0)
    e = exact_envelope(robot, q0, heave_band, steps=64, task=PLANAR_TASK, sigma_min=0.0)
    grid = np.arange(0.0, 0.4, 0.001)
    uses = np.array([_grid_use(THETA0, c, robot) for c in grid])
    edge = grid[np.argmax(uses >= 1.0)]  # the first amplitude of the grid at a limit
    assert e.kind == kind
    assert edge - 0.002 <= e.amplitude_m <= edge + 0.001


def _grid_envelopes(robot, theta1, theta2, sigma_min, step=0.002, largest=0.9):
    """Each grid pose's envelope by brute force: the largest c whose heave range ±c keeps the held
    tool reachable on the pose's branch, the joints within limits and the Jacobian's smallest
    singular value above ``sigma_min`` (poses above the deck only)."""
    lo, hi = robot.model.lowerPositionLimit[robot.arm_q], robot.model.upperPositionLimit[robot.arm_q]
    T1, T2 = np.meshgrid(theta1, theta2, indexing="ij")
    u = L1 * np.cos(T1) + L2 * np.cos(T1 + T2)
    w = L1 * np.sin(T1) + L2 * np.sin(T1 + T2)
    above = (PEDESTAL - w >= DECK_CLEARANCE_M) & (PEDESTAL - L1 * np.sin(T1) >= DECK_CLEARANCE_M)
    s = np.arange(0.0, largest, step)
    best = None
    for sign in (1.0, -1.0):
        ww = w[..., None] + sign * s
        c2 = (u[..., None] ** 2 + ww**2 - L1**2 - L2**2) / (2 * L1 * L2)
        with np.errstate(invalid="ignore"):
            q2 = np.sign(T2)[..., None] * np.arccos(c2)
        q1 = np.arctan2(ww, u[..., None]) - np.arctan2(L2 * np.sin(q2), L1 + L2 * np.cos(q2))
        s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(q1 + q2), np.cos(q1 + q2)
        a, b, c, d = -L1 * s1 - L2 * s12, -L2 * s12, -L1 * c1 - L2 * c12, -L2 * c12  # d(x, z)/dθ
        frob, det = a**2 + b**2 + c**2 + d**2, a * d - b * c  # σ_min² of a 2 x 2 matrix, in closed form
        with np.errstate(invalid="ignore"):
            sigma = np.sqrt(np.maximum(0.5 * (frob - np.sqrt(np.maximum(frob**2 - 4 * det**2, 0.0))), 0.0))
        ok = ((np.abs(c2) <= 1) & (q1 >= lo[0]) & (q1 <= hi[0]) & (q2 >= lo[1]) & (q2 <= hi[1])
              & (sigma >= sigma_min))
        first_bad = np.where(ok.all(-1), s.size, np.argmin(ok, axis=-1))
        reach = s[np.maximum(first_bad - 1, 0)]
        best = reach if best is None else np.minimum(best, reach)
    return np.where(above & (T2 != 0), best, 0.0)


def test_the_sea_pose_matches_a_brute_force_grid_over_poses(heave_band):
    robot = planar_robot(lower=-2.5, upper=2.5)
    band = Band(vessel=heave_band.vessel, deck_position_m=(0.0, 0.0, 0.0), periods_s=(6.0,))
    grid = np.linspace(-2.5, 2.5, 61)
    envelopes = _grid_envelopes(robot, grid, grid, sigma_min=0.05, step=0.003)
    found = find_sea_pose(robot, band, SearchBudget(starts=3, iterations=15, rounds=1, steps=16), task=PLANAR_TASK,
                          pointing=False, sigma_min=0.05)
    assert found.envelope.amplitude_m >= 0.95 * envelopes.max() - 0.004
    assert found.envelope.amplitude_m <= 1.03 * envelopes.max() + 0.004  # the grid's best, to its resolution
    assert found.envelope.amplitude_m >= found.nominal.amplitude_m


@pytest.fixture(scope="module")
def ur5():
    from inertial_dr.studies.seastate.cells import ship_robot

    return ship_robot("ur5")


def test_the_first_order_phasors_are_the_exact_trajectory_at_a_small_amplitude(ur5):
    band, period, eps = Band(), 8.0, 1e-4
    q0 = ur5.nominal_q
    tr = wave_trajectory(ur5, q0, band, eps, period, 180.0, steps=32)
    omega = 2 * math.pi / period
    ph = joint_phasors(ur5, q0, band.deck_phasors([omega], 180.0), [omega])
    s = tr.scored
    wave = np.exp(1j * omega * tr.t[s])[:, None]
    moved = (np.array([arm_angles(ur5, q) for q in tr.q[s]]) - arm_angles(ur5, q0)) / eps
    scale = np.abs(ph.position).max()
    np.testing.assert_allclose(moved, (wave * ph.position).real, atol=1e-3 * scale)
    np.testing.assert_allclose((tr.tau[s] - ph.gravity) / eps, (wave * ph.torque).real, atol=1e-3 * np.abs(ph.torque).max())


def test_the_linear_envelope_is_the_exact_one_for_a_small_linear_limit(heave_band):
    """With a speed limit so low the motion stays tiny, the first-order envelope is exact."""
    robot = planar_robot(speed=0.01)
    q0 = with_arm_angles(robot, THETA0)
    lin = linear_envelope(robot, q0, heave_band, task=PLANAR_TASK)
    exact = exact_envelope(robot, q0, heave_band, steps=256, task=PLANAR_TASK, sigma_min=0.0)
    assert lin.kind == exact.kind == "speed"
    assert exact.amplitude_m == pytest.approx(lin.amplitude_m, rel=2e-3)


def test_the_edge_holds_just_inside_and_fails_just_outside_in_the_closed_loop(ur5):
    from inertial_dr.studies.seastate.arms_table import check_edge

    band = Band(periods_s=(4.0,))
    e = exact_envelope(ur5, ur5.nominal_q, band, steps=32)
    check = check_edge(ur5, ur5.nominal_q, e, band, periods=1)
    assert check.inside_holds, check
    assert check.outside_fails, check


def test_a_trajectory_out_of_reach_uses_the_envelope_up(heave_band):
    robot = planar_robot()
    q0 = with_arm_angles(robot, THETA0)
    tr = wave_trajectory(robot, q0, heave_band, 0.5, 2.0, 180.0, steps=16, task=PLANAR_TASK)
    assert not tr.converged
    assert trajectory_use(robot, q0, tr, 0.0) == (math.inf, "tool", "reach")


def test_bad_input_is_refused_in_one_line(heave_band, robot):
    with pytest.raises(ConfigurationError):
        Band(periods_s=())
    with pytest.raises(ConfigurationError):
        Band(periods_s=(-1.0,))
    planar = planar_robot()
    with pytest.raises(ConfigurationError):
        wave_trajectory(planar, planar.nominal_q, heave_band, -0.1, 2.0, 180.0)
    with pytest.raises(ConfigurationError):
        linear_envelope(robot, robot.nominal_q)  # the cart's PUMA is not on a deck
    with pytest.raises(ConfigurationError):
        SearchBudget(starts=0)


def test_seastate_pose_sea_starts_every_record_from_the_sea_pose(capsys, monkeypatch, ur5):
    from inertial_dr.cli import build_parser, seastate_map
    from inertial_dr.studies.seastate import sea_pose
    from inertial_dr.studies.seastate.cells import SeaStateSetup, cell_scenario
    from inertial_dr.studies.seastate.envelope import Envelope

    q = ur5.nominal_q.copy()
    q[ur5.arm_q[1]] += 0.1
    asked = {}

    def found(robot, band, *args, **kwargs):  # the search itself is tested above: here, what is done with it
        asked.update(robot=robot.name, periods=band.periods_s, headings=band.headings_deg, deck=band.deck_position_m)
        return sea_pose.SeaPose(q, Envelope(0.5, 8.0, 180.0, "tool", "singular"),
                                Envelope(0.3, 8.0, 180.0, "tool", "singular"), 1)

    monkeypatch.setattr(sea_pose, "find_sea_pose", found)
    args = build_parser().parse_args(["seastate", "--robot", "ur5", "--tp", "7", "9", "--heading", "510", "--pose",
                                      "sea", "--deck-position", "-10", "0", "3"])
    theta0 = seastate_map.sea_pose(args.robot, args.vessel, tuple(args.deck_position), tuple(args.tp),
                                   tuple(args.heading), args.gamma)
    assert asked == {"robot": "ship_ur5", "periods": (7.0, 9.0), "headings": (150.0,), "deck": (-10.0, 0.0, 3.0)}
    assert capsys.readouterr().out.startswith("sea pose: deck-motion envelope 0.500 m of regular-wave amplitude "
                                              "(nominal pose 0.300 m)")
    sc = cell_scenario(ur5, "jdagger", 0.5, 8.0, 180.0, SeaStateSetup(record_s=1.0, theta0=theta0))
    np.testing.assert_array_equal(sc.theta0, q[ur5.arm_q])
    assert build_parser().parse_args(["seastate"]).pose == "nominal"


def test_the_table_writes_one_row_per_arm_with_its_limits(tmp_path):
    import csv

    from inertial_dr.studies.seastate.arms_table import COLUMNS, ArmRow, EdgeCheck, write_table
    from inertial_dr.studies.seastate.envelope import Envelope, HsLimit
    from inertial_dr.studies.seastate.sea_pose import SearchBudget

    row = ArmRow("ur5", 6, Envelope(0.3, 10.0, 180.0, "tool", "singular"), Envelope(0.6, 10.0, 180.0, "elbow_joint", "speed"),
                 Envelope(0.8, 9.0, 180.0, "tool", "reach"), HsLimit(2.5, 10.0, 180.0, "elbow_joint", "speed"),
                 (1.0,) * 6, EdgeCheck(True, True, 0.004, 0.09, 0, 12))
    csv_path, md_path = write_table([row], tmp_path, Band(), SearchBudget())
    (read,) = list(csv.DictReader(csv_path.open()))
    assert list(read) == list(COLUMNS)
    assert (read["nominal_m"], read["sea_m"], read["sea_hs_m"], read["hardware_kind"]) == ("0.3", "0.6", "1.2", "reach")
    assert "| ur5 | 6 | 0.300 | tool singular (T 10 s) | 0.60 | 0.600 | elbow_joint speed (T 10 s) | 1.20 |" in md_path.read_text()


def test_wrapping_a_joint_of_more_than_a_turn_keeps_the_pose_and_widens_its_margin(ur5):
    from inertial_dr.robots.nominal import wrap_angles

    q = ur5.nominal_q.copy()
    i = ur5.arm_q[5]  # wrist 3, ±2π
    q[i] = np.radians(-313.0)
    wrapped = wrap_angles(ur5.model, q)
    assert wrapped[i] == pytest.approx(np.radians(47.0))
    pin.framesForwardKinematics(ur5.model, ur5.data, q)
    before = ur5.data.oMf[ur5.frame_id(ur5.roles.tool)].copy()
    pin.framesForwardKinematics(ur5.model, ur5.data, wrapped)
    assert np.allclose(ur5.data.oMf[ur5.frame_id(ur5.roles.tool)].homogeneous, before.homogeneous, atol=1e-12)

"""Loading URDFs into a Robot (bundled model, example-robot-data, broken files) and the
dynamics of the loaded model against independent oracles: a plain-numpy composite-inertia
model built from the AKB table, constants from AKB (1986) derived by hand, energy
derivatives by finite differences, and Pinocchio identities between algorithms."""

from __future__ import annotations

import csv
import math
from importlib import metadata, resources
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

import inertial_dr as idr
from conftest import NOMINAL_THETA_DEG, fd_jacobian, random_configurations
from inertial_dr.core.errors import ModelFileNotFoundError, ShapeError, UnknownFrameError, URDFError
from inertial_dr.kinematics.dynamics import potential_energy
from inertial_dr.studies.cirsse130.cart_puma import CART_PUMA_MDH

G = 9.81  # Pinocchio's default gravity, m/s²


# ----------------------------------------------------------- AKB reference (plain numpy)


def akb_rows() -> list[dict[str, float]]:
    text = resources.files("inertial_dr.data").joinpath("puma560_akb.csv").read_text()
    return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(text.splitlines())]


def _mdh(alpha, a, theta, d) -> np.ndarray:
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    Rx = np.array([[1, 0, 0, 0], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1.0]])
    Rz = np.array([[ct, -st, 0, 0], [st, ct, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    Tx, Tz = np.eye(4), np.eye(4)
    Tx[0, 3], Tz[2, 3] = a, d
    return Rx @ Tx @ Rz @ Tz


def composite_mass_matrix(theta, geometry: str = "akb", armature: bool = True) -> np.ndarray:
    """M(θ) of the 6-link PUMA = Σ m Jvᵀ Jv + Jωᵀ R I Rᵀ Jω (+ diag(Jm G²)), from the AKB CSV.

    ``geometry="akb"`` uses AKB's own a/alpha/d columns (they differ slightly from Table 2.1);
    ``geometry="table_2_1"`` uses the report's PUMA rows instead.
    """
    rows = akb_rows()
    if geometry == "akb":
        dh = [(r["alpha_prev_rad"], r["a_prev_m"], r["d_m"]) for r in rows]
    else:
        dh = [(0.0, 0.0, 0.0)] + [(row.alpha_prev, row.a_prev, row.d) for row in CART_PUMA_MDH[4:]]
    T = np.eye(4)
    z, o, R, c = [], [], [], []
    for (alpha, a, d), row, th in zip(dh, rows, theta):
        T = T @ _mdh(alpha, a, th, d)
        z.append(T[:3, 2])
        o.append(T[:3, 3])
        R.append(T[:3, :3])
        c.append(T[:3, 3] + T[:3, :3] @ [row["com_x_m"], row["com_y_m"], row["com_z_m"]])
    M = np.zeros((6, 6))
    for i, row in enumerate(rows):
        Jv, Jw = np.zeros((3, 6)), np.zeros((3, 6))
        for j in range(i + 1):
            Jv[:, j] = np.cross(z[j], c[i] - o[j])
            Jw[:, j] = z[j]
        I_world = R[i] @ np.diag([row["Ixx_kgm2"], row["Iyy_kgm2"], row["Izz_kgm2"]]) @ R[i].T
        M += row["mass_kg"] * Jv.T @ Jv + Jw.T @ I_world @ Jw
    if armature:
        M += np.diag([r["Jm_kgm2"] * r["gear_ratio"] ** 2 for r in rows])
    return M


ARM_POSES_DEG = {"zero": (0.0,) * 6, "nominal": NOMINAL_THETA_DEG}


def _q(theta_deg) -> np.ndarray:
    return np.r_[0.0, 0.0, 0.0, np.radians(theta_deg)]


# ------------------------------------------------------------------------- loading


def test_bundled_robot_has_the_reports_frames_and_groups(robot):
    assert (robot.nq, robot.nv) == (9, 9)
    assert robot.roles.tool == "E" and robot.roles.mount == "3"
    assert robot.base_joints == ("joint_1", "joint_2", "joint_3")
    assert robot.arm_joints == tuple(f"joint_{i}" for i in range(4, 10))
    np.testing.assert_array_equal(robot.base_v, [0, 1, 2])
    np.testing.assert_array_equal(robot.arm_v, [3, 4, 5, 6, 7, 8])
    for name in [str(i) for i in range(10)] + ["E"]:
        assert robot.frame_id(name) == robot.frame_id(f"link_{name}")


def test_bundled_robot_armature_is_jm_g2_from_the_akb_table(robot):
    expected = [r["Jm_kgm2"] * r["gear_ratio"] ** 2 for r in akb_rows()]
    np.testing.assert_allclose(robot.model.armature, [0, 0, 0] + expected, rtol=1e-12)


def test_random_configuration_is_within_limits_and_reproducible(robot):
    a = robot.random_configuration(np.random.default_rng(5))
    b = robot.random_configuration(np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)
    assert np.all(a >= robot.lower_limits) and np.all(a <= robot.upper_limits)
    assert np.all(np.isfinite(robot.effort_limits)) and np.array_equal(robot.neutral(), np.zeros(9))


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ModelFileNotFoundError, match="URDF file not found: .*missing.urdf"):
        idr.load_robot(tmp_path / "missing.urdf")
    with pytest.raises(FileNotFoundError):
        idr.load_robot(tmp_path / "missing.urdf")


GOOD_JOINT = (
    '<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
    '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
)
BROKEN_URDFS = {
    "not_xml": ("this is < not xml", "not well-formed XML"),
    "empty": ("", "not well-formed XML"),
    "binary": (b"\xff\xfe\x00<robot", "is not UTF-8 text: byte 0xff at offset 0"),
    "not_a_robot": ("<?xml version='1.0'?><html><body/></html>", "expected a <robot> root element, got <html>"),
    "no_links": ('<robot name="r"></robot>', "has no <link> elements"),
    "missing_child_link": (
        f'<robot name="r"><link name="a"/>{GOOD_JOINT}</robot>',
        "joint 'j' references missing child link 'b'; links: a",
    ),
    "missing_parent_link": (
        '<robot name="r"><link name="b"/><joint name="j" type="fixed"><child link="b"/></joint></robot>',
        "joint 'j' references missing parent link None",
    ),
    "no_movable_joints": ('<robot name="r"><link name="a"/></robot>', "has no movable joints"),
    "transmission_unknown_joint": (
        f'<robot name="r"><link name="a"/><link name="b"/>{GOOD_JOINT}<transmission name="t">'
        '<joint name="nope"/><actuator name="m"><motorInertia>1e-4</motorInertia></actuator>'
        "</transmission></robot>",
        "transmission names unknown joint 'nope'",
    ),
    "transmission_not_a_number": (
        f'<robot name="r"><link name="a"/><link name="b"/>{GOOD_JOINT}<transmission name="t">'
        '<joint name="j"/><actuator name="m"><motorInertia>heavy</motorInertia></actuator>'
        "</transmission></robot>",
        "motorInertia and mechanicalReduction must be numbers",
    ),
}


@pytest.mark.parametrize("case", sorted(BROKEN_URDFS))
def test_malformed_urdf_is_a_clear_error(tmp_path, case):
    content, fragment = BROKEN_URDFS[case]
    path = tmp_path / f"{case}.urdf"
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    with pytest.raises(URDFError, match=fragment):
        idr.load_robot(path)
    with pytest.raises(ValueError):  # catchable as the builtin too
        idr.load_robot(path)


def test_minimal_valid_urdf_loads(tmp_path):
    path = tmp_path / "one_joint.urdf"
    path.write_text(f'<robot name="r"><link name="a"/><link name="b"/>{GOOD_JOINT}</robot>')
    r = idr.load_robot(path)
    assert r.arm_joints == ("j",) and r.wrist is None and r.roles.tool == "b"


def test_unknown_platform_joint_lists_the_joints(tmp_path):
    with pytest.raises(UnknownFrameError, match=r"unknown base joints \['track'\]; joints: \['joint_1'"):
        idr.load_robot(idr.default_urdf_path(), base_joints=("track",))


# ------------------------------------------------------------- example-robot-data


@pytest.fixture(scope="module")
def ur5_path() -> Path:
    robots = Path(str(metadata.distribution("example-robot-data").locate_file("cmeel.prefix"))) / (
        "share/example-robot-data/robots"
    )
    path = robots / "ur_description" / "urdf" / "ur5_robot.urdf"
    assert path.is_file(), f"example-robot-data has no {path}"
    return path


@pytest.fixture(scope="module")
def ur5(ur5_path):
    return idr.load_robot(ur5_path)


def test_ur5_loads_with_generic_groups(ur5):
    assert ur5.nv == 6 and "E" not in ur5.frames
    assert ur5.base_joints == ()
    assert ur5.arm_joints[0] == "shoulder_pan_joint" and len(ur5.arm_joints) == 6


def test_ur5_frame_pose_equals_yourdfpy(ur5, ur5_path, rng):
    urdf = yourdfpy.URDF.load(str(ur5_path), load_meshes=False, load_collision_meshes=False)
    for q in random_configurations(ur5, rng, 3):
        urdf.update_cfg(q)
        for link in ("upper_arm_link", "wrist_2_link", "tool0"):
            np.testing.assert_allclose(
                idr.frame_pose(ur5, q, link), urdf.get_transform(link, "world"), atol=1e-12
            )


@pytest.mark.parametrize(
    "i,j,k,cols",
    [
        ("base_link", "tool0", "base_link", [0, 1, 2, 3, 4, 5]),
        ("upper_arm_link", "tool0", "wrist_1_link", [2, 3, 4, 5]),
        ("forearm_link", "wrist_3_link", "tool0", [3, 4, 5]),
    ],
)
def test_ur5_jacobian_with_urdf_link_names_equals_finite_differences(ur5, rng, i, j, k, cols):
    q = random_configurations(ur5, rng, 1)[0]
    J = idr.jacobian(ur5, q, i, j, k)
    np.testing.assert_allclose(J, fd_jacobian(ur5, q, i, j, k, cols), atol=1e-8)


def test_ur5_mass_matrix_is_spd_and_equals_rnea_columns(ur5, rng):
    q = random_configurations(ur5, rng, 1)[0]
    M = idr.mass_matrix(ur5, q)
    g = idr.gravity(ur5, q)
    cols = np.column_stack([idr.inverse_dynamics(ur5, q, np.zeros(6), e) - g for e in np.eye(6)])
    np.testing.assert_allclose(M, cols, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_ur5_unknown_frame_lists_its_link_names(ur5):
    with pytest.raises(UnknownFrameError, match="unknown frame 'E'; valid frames: .*tool0"):
        idr.frame_pose(ur5, np.zeros(6), "E")


# -------------------------------------------------------------------------- dynamics


def test_mass_matrix_is_symmetric_positive_definite(robot, random_qs):
    for q in random_qs:
        M = idr.mass_matrix(robot, q)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0


def test_armature_sits_on_the_diagonal_of_M(robot, random_qs):
    bare = pin.Model(robot.model)
    bare.armature = np.zeros(robot.nv)
    bare_data = bare.createData()
    for q in random_qs[:5]:
        M_bare = pin.crba(bare, bare_data, q)
        M_bare = np.triu(M_bare) + np.triu(M_bare, 1).T
        np.testing.assert_allclose(idr.mass_matrix(robot, q) - M_bare, np.diag(robot.model.armature), atol=1e-12)


def test_mass_matrix_equals_rnea_columns(robot, random_qs):
    """M e_i = rnea(q, 0, e_i) − g(q): a different algorithm (RNEA) than CRBA."""
    for q in random_qs[:5]:
        g = idr.gravity(robot, q)
        cols = np.column_stack([idr.inverse_dynamics(robot, q, np.zeros(9), e) - g for e in np.eye(9)])
        np.testing.assert_allclose(idr.mass_matrix(robot, q), cols, atol=1e-10)


def test_mass_matrix_is_the_hessian_of_kinetic_energy(robot, random_qs):
    """T(q, v) is quadratic in v, so ∂²T/∂v_i∂v_j = T(e_i + e_j) − T(e_i) − T(e_j) exactly;
    T comes from body velocities and inertias (plus armature), not from CRBA."""
    E = np.eye(robot.nv)
    for q in random_qs[:3]:

        def T(v):
            return pin.computeKineticEnergy(robot.model, robot.data, q, v)

        H = np.array([[T(E[i] + E[j]) - T(E[i]) - T(E[j]) for j in range(9)] for i in range(9)])
        np.testing.assert_allclose(idr.mass_matrix(robot, q), H, atol=1e-9)


def test_aba_inverts_rnea(robot, rng, random_qs):
    for q in random_qs[:5]:
        v, a = rng.normal(size=9), rng.normal(size=9)
        tau = idr.inverse_dynamics(robot, q, v, a)
        np.testing.assert_allclose(idr.forward_dynamics(robot, q, v, tau), a, atol=1e-9)


def test_gravity_is_the_gradient_of_potential_energy(robot, random_qs):
    h = 1e-5
    for q in random_qs[:5]:
        grad = np.array(
            [
                (potential_energy(robot, q + h * e) - potential_energy(robot, q - h * e)) / (2 * h)
                for e in np.eye(9)
            ]
        )
        np.testing.assert_allclose(idr.gravity(robot, q), grad, atol=1e-5)


def test_total_mass_is_akb_arm_plus_platform(robot):
    platform = 450.0 + 120.0 + 80.0  # the documented cart, turntable and tilt head
    arm = sum(r["mass_kg"] for r in akb_rows())
    assert sum(inertia.mass for inertia in robot.model.inertias) == pytest.approx(platform + arm, rel=1e-12)


@pytest.mark.parametrize("pose", sorted(ARM_POSES_DEG))
def test_arm_block_of_M_matches_the_akb_composite_within_1_percent(robot, pose):
    """AKB's own kinematics (0.2435 vs 0.243, −0.0934 vs −0.09391, ...) differ slightly from
    Table 2.1; measured differences are ~0.1 % (Frobenius), 0.2 % without armature."""
    theta = np.radians(ARM_POSES_DEG[pose])
    M = idr.mass_matrix(robot, _q(ARM_POSES_DEG[pose]))[3:, 3:]
    ref = composite_mass_matrix(theta, "akb")
    assert np.linalg.norm(M - ref) <= 0.01 * np.linalg.norm(ref)
    np.testing.assert_allclose(np.diag(M), np.diag(ref), rtol=0.01)
    rigid = M - np.diag(robot.model.armature[3:])
    ref_rigid = composite_mass_matrix(theta, "akb", armature=False)
    assert np.linalg.norm(rigid - ref_rigid) <= 0.01 * np.linalg.norm(ref_rigid)


def test_arm_block_of_M_equals_the_composite_on_table_2_1_geometry(robot, rng):
    """Same composite on the report's geometry: agreement to rounding, for any platform pose
    (the arm-arm block does not depend on the platform joints)."""
    for q in random_configurations(robot, rng, 5):
        np.testing.assert_allclose(
            idr.mass_matrix(robot, q)[3:, 3:], composite_mass_matrix(q[3:], "table_2_1"), atol=1e-12
        )


def test_gravity_at_zero_pose_gives_akb_constants_g1_and_g4(robot):
    """AKB (1986): g1 = −37.2 N·m = −g (m2 rx2 + (m3+m4+m5+m6) a2), g4 = 0.249 N·m =
    −g (m4+m5+m6) a3. At q = 0 the PUMA base is vertical and the upper arm horizontal, so the
    shoulder (q5) carries g1 + g4 and the elbow (q6) carries g4."""
    rows = akb_rows()
    m = [r["mass_kg"] for r in rows]
    a2, a3 = CART_PUMA_MDH[5].a_prev, CART_PUMA_MDH[6].a_prev
    g1_hand = -G * (m[1] * rows[1]["com_x_m"] + sum(m[2:]) * a2)
    g4_hand = -G * sum(m[3:]) * a3
    tau = idr.gravity(robot, np.zeros(9))
    assert g1_hand == pytest.approx(-37.2, rel=2e-3)
    assert g4_hand == pytest.approx(0.249, rel=2e-3)
    assert tau[4] == pytest.approx(g1_hand + g4_hand, rel=1e-12)
    assert tau[5] == pytest.approx(g4_hand, rel=1e-12)
    np.testing.assert_allclose(tau[[3, 6, 7, 8]], 0.0, atol=1e-12)  # vertical base axis, wrist at rest


def test_reflected_inertia_vs_akb_published_im():
    """AKB's published reflected inertias Im = 1.14, 4.71, 0.827, 0.200, 0.179, 0.193 kg·m²
    (identified directly) are not exactly Jm·G² of the same table: Jm·G² = 1.1408, 4.7542,
    0.8624, 0.2024, 0.1811, 0.2058, i.e. +0.07, +0.94, +4.3, +1.2, +1.2, +6.6 %. The model
    uses Jm·G² (one consistent source); this test pins the size of the discrepancy."""
    published = np.array([1.14, 4.71, 0.827, 0.200, 0.179, 0.193])
    jm_g2 = np.array([r["Jm_kgm2"] * r["gear_ratio"] ** 2 for r in akb_rows()])
    deviation = jm_g2 / published - 1
    assert np.all(deviation > 0) and deviation.max() < 0.07
    assert abs(deviation[0]) < 0.001  # joint 1 agrees to the printed precision
    assert np.argmax(deviation) == 5


# ------------------------------------------------------------------------ bad input


def test_dynamics_refuse_bad_vectors(robot, q_nominal):
    with pytest.raises(ShapeError, match=r"v must have shape \(9,\)"):
        idr.inverse_dynamics(robot, q_nominal, np.zeros(6), np.zeros(9))
    with pytest.raises(ShapeError, match="a contains NaN"):
        idr.inverse_dynamics(robot, q_nominal, np.zeros(9), np.full(9, np.nan))
    with pytest.raises(ShapeError, match=r"tau must have shape \(9,\)"):
        idr.forward_dynamics(robot, q_nominal, np.zeros(9), np.zeros(3))
    with pytest.raises(ShapeError, match="q contains NaN"):
        idr.mass_matrix(robot, np.full(9, np.nan))
    with pytest.raises(ShapeError, match=r"q must have shape \(9,\)"):
        idr.gravity(robot, np.zeros(10))

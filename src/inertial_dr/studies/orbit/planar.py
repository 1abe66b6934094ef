"""The planar two-link arm on a free-floating base, the literature's first example of dynamic
singularities (Papadopoulos & Dubowsky 1991; the barycentric "virtual manipulator" of Vafa &
Dubowsky 1990), built in code as a Pinocchio model and in closed form.

Bodies k = 0 (the base), 1, 2 move in a plane; φ_0 is the base's attitude, φ_1 = φ_0 + q_1,
φ_2 = φ_1 + q_2 the links' absolute angles, u_j = (cos φ_j, sin φ_j). Joint 1 sits ``b`` from the
base's centre of mass along its x axis; link i has length L_i, its centre of mass c_i from its
joint, mass m_i and inertia I_i about its centre. Each body's centre of mass and the tool are
fixed combinations Σ_j σ_kj u_j of the u_j relative to the base's; relative to the system's
centre G they are ρ_k = Σ_j a_kj u_j with a_kj = σ_kj − Σ_i m_i σ_ij / M (the tool's: the
virtual link lengths ℓ_j). Zero linear momentum keeps G fixed; zero angular momentum about G,

    H = Σ_l d_l φ̇_l = 0,   d_l = I_l + Σ_j K_jl cos(φ_j − φ_l),   K_jl = Σ_k m_k a_kj a_kl,

fixes φ̇_0 = −((d_1 + d_2) q̇_1 + d_2 q̇_2) / (d_0 + d_1 + d_2), and the tool moves as
ṙ_E = Σ_l ℓ_l φ̇_l u⊥_l. Its 2×2 Jacobian J*(q_1, q_2) is singular where det J* = 0: a curve
in (q_1, q_2) that depends on the masses and is not the fixed arm's q_2 ∈ {0, π}; it does not
depend on φ_0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from inertial_dr.robots import Robot, build_robot
from inertial_dr.robots.spacecraft import SPACECRAFT_JOINT
from inertial_dr.robots.srdf import SemanticInfo

ARM_JOINTS = ("joint_1", "joint_2")


@dataclass(frozen=True)
class PlanarFreeFloater:
    """The planar system's parameters (SI).

    Parameters
    ----------
    m0, I0 : float
        Base mass (kg) and inertia about its centre, about the plane's normal (kg·m²).
    b : float
        Joint 1's distance from the base's centre along the base's x, m.
    m1, L1, c1, I1, m2, L2, c2, I2 : float
        Each link's mass, length, centre-of-mass distance from its joint and inertia about its
        centre (about the normal).
    """

    m0: float = 40.0
    I0: float = 6.0
    b: float = 0.5
    m1: float = 8.0
    L1: float = 1.0
    c1: float = 0.5
    I1: float = 0.7
    m2: float = 6.0
    L2: float = 0.9
    c2: float = 0.45
    I2: float = 0.4


def planar_robot(p: PlanarFreeFloater = PlanarFreeFloater()) -> Robot:
    """The system as a Pinocchio model: a free-flyer base and two revolute joints about z, the
    plane z = 0, zero gravity. Moving from rest under joint torques it stays in the plane.

    Parameters
    ----------
    p : PlanarFreeFloater

    Returns
    -------
    Robot
        Base joint [`SPACECRAFT_JOINT`][inertial_dr.robots.spacecraft.SPACECRAFT_JOINT], arm joints
        ``joint_1``, ``joint_2``, tool frame ``tool``.
    """
    model = pin.Model()
    model.gravity = pin.Motion.Zero()
    x = np.array([1.0, 0.0, 0.0])
    base = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), SPACECRAFT_JOINT)
    model.appendBodyToJoint(base, pin.Inertia(p.m0, np.zeros(3), np.diag([p.I0, p.I0, p.I0])), pin.SE3.Identity())
    model.addBodyFrame("bus", base, pin.SE3.Identity(), model.addJointFrame(base))
    parent, offset = base, p.b
    for i, (m, L, c, I) in enumerate(((p.m1, p.L1, p.c1, p.I1), (p.m2, p.L2, p.c2, p.I2)), start=1):
        j = model.addJoint(parent, pin.JointModelRZ(), pin.SE3(np.eye(3), offset * x), f"joint_{i}")
        model.appendBodyToJoint(j, pin.Inertia(m, c * x, np.diag([I, I, I])), pin.SE3.Identity())
        model.addBodyFrame(f"link_{i}", j, pin.SE3.Identity(), model.addJointFrame(j))
        parent, offset = j, L
    model.addFrame(pin.Frame("tool", parent, model.getFrameId("link_2"), pin.SE3(np.eye(3), p.L2 * x),
                             pin.FrameType.OP_FRAME))
    model.lowerPositionLimit[7:] = -np.pi
    model.upperPositionLimit[7:] = np.pi
    semantic = SemanticInfo(groups={"base": (SPACECRAFT_JOINT,), "arm": ARM_JOINTS}, end_effector_link="tool")
    return build_robot(model, "planar_free_floater", None, semantic, roles={"tool": "tool", "mount": "bus"})


def planar_configuration(robot: Robot, q1: float, q2: float, phi0: float = 0.0) -> np.ndarray:
    """The planar model's configuration: base at the origin turned by ``phi0`` about z.

    Parameters
    ----------
    robot : Robot
        [`planar_robot`][inertial_dr.studies.orbit.planar.planar_robot]'s.
    q1, q2, phi0 : float
        rad.

    Returns
    -------
    numpy.ndarray, shape (9,)
    """
    q = pin.neutral(robot.model)
    q[3:7] = pin.Quaternion(pin.utils.rotate("z", phi0)).coeffs()
    q[robot.arm_q] = [q1, q2]
    return q


def _virtual_links(p: PlanarFreeFloater):
    """(a, ℓ, masses, inertias): a_kj of the bodies and ℓ_j of the tool relative to G."""
    sigma = np.array([[0.0, 0.0, 0.0], [p.b, p.c1, 0.0], [p.b, p.L1, p.c2]])
    tool = np.array([p.b, p.L1, p.L2])
    m = np.array([p.m0, p.m1, p.m2])
    mean = m @ sigma / m.sum()
    return sigma - mean, tool - mean, m, np.array([p.I0, p.I1, p.I2])


def planar_jacobian_closed_form(p: PlanarFreeFloater, q1, q2, phi0=0.0) -> np.ndarray:
    """J* of the tool's planar velocity [ẋ, ẏ] per [q̇_1, q̇_2] at zero momentum, in closed form
    (the module note).

    Parameters
    ----------
    p : PlanarFreeFloater
    q1, q2 : float or array_like
        Joint angles, rad (broadcast together).
    phi0 : float or array_like
        Base attitude, rad.

    Returns
    -------
    numpy.ndarray, shape (..., 2, 2)
    """
    a, ell, m, inertia = _virtual_links(p)
    q1, q2, phi0 = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (q1, q2, phi0)))
    phi = np.stack([phi0, phi0 + q1, phi0 + q1 + q2], axis=-1)  # (..., 3)
    K = np.einsum("k,kj,kl->jl", m, a, a)
    d = inertia + np.einsum("jl,...jl->...l", K, np.cos(phi[..., :, None] - phi[..., None, :]))
    D = d.sum(axis=-1)
    g1, g2 = -(d[..., 1] + d[..., 2]) / D, -d[..., 2] / D
    dphi = np.stack([np.stack([g1, g1 + 1, g1 + 1], -1), np.stack([g2, g2, g2 + 1], -1)], -1)  # (..., 3 φ, 2 q)
    u_perp = np.stack([-np.sin(phi), np.cos(phi)], axis=-2)  # (..., 2 xy, 3 φ)
    return np.einsum("...xl,l,...lq->...xq", u_perp, ell, dphi)


def planar_dynamic_singularity(p: PlanarFreeFloater, q1, q2) -> np.ndarray:
    """det J*(q_1, q_2): zero on the dynamic singularities (independent of the base attitude).

    Parameters
    ----------
    p : PlanarFreeFloater
    q1, q2 : float or array_like
        rad.

    Returns
    -------
    numpy.ndarray
        m², broadcast shape of ``q1`` and ``q2``.
    """
    return np.linalg.det(planar_jacobian_closed_form(p, q1, q2))

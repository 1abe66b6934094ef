"""Shared fixtures: the bundled robot (loaded once), a seeded generator, random configurations."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import inertial_dr as idr
from inertial_dr.studies.cirsse130.cart_puma import NOMINAL_THETA_DEG  # the project's nominal arm pose θ = (q4..q9), deg


@pytest.fixture(scope="session")
def robot() -> idr.Robot:
    return idr.load_robot()


@pytest.fixture
def rng() -> np.random.Generator:
    """A fresh generator per test, so every test is reproducible on its own."""
    return np.random.default_rng(20240613)


def random_configurations(robot: idr.Robot, rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, nq) configurations uniform within the joint limits."""
    return rng.uniform(robot.lower_limits, robot.upper_limits, size=(n, robot.nq))


@pytest.fixture
def random_qs(robot, rng) -> np.ndarray:
    """Twenty random configurations of the cart + PUMA."""
    return random_configurations(robot, rng, 20)


@pytest.fixture
def q_nominal() -> np.ndarray:
    """Platform at zero, arm at the nominal pose (away from all three singularities)."""
    return np.r_[0.0, 0.0, 0.0, np.radians(NOMINAL_THETA_DEG)]


def near_singular_configurations(robot, rng, n: int, max_offset: float = math.radians(20)) -> list:
    """(kind, q) pairs: random q put into one singularity (or two at once), then nudged.

    The singular joint gets an offset in ±max_offset, so the set covers configurations at,
    near and outside the σ_min wells.
    """
    from inertial_dr.studies.cirsse130.closed_forms import SINGULAR_JOINT, SINGULARITIES, singular_configuration

    kinds = list(SINGULARITIES) + ["arm_fully_stretched+wrist", "hand_over_head+wrist"]
    out = []
    for i in range(n):
        kind = kinds[i % len(kinds)]
        q = random_configurations(robot, rng, 1)[0]
        for part in kind.split("+"):
            q = singular_configuration(part, q)
            if rng.random() < 0.7:
                q[3 + SINGULAR_JOINT[part]] += rng.uniform(-max_offset, max_offset)
        out.append((kind, q))
    return out


def fd_jacobian(robot, q, i, j, k, cols, h: float = 1e-6) -> np.ndarray:
    """ᵏJ_{i,j} for the velocity indices ``cols`` by central differences on the manifold
    (pin.integrate): dp from the position of j in frame i, dφ from log3 of the relative
    rotation R_i_j(q+) R_i_j(q−)ᵀ, both rotated into frame k at q. Pinocchio is used only
    for forward kinematics (itself checked against the MDH product)."""

    def T(qq, a, b):
        pin.framesForwardKinematics(robot.model, robot.data, qq)
        return robot.data.oMf[robot.frame_id(a)].actInv(robot.data.oMf[robot.frame_id(b)])

    R_k_i = T(q, k, i).rotation
    J = np.zeros((6, len(cols)))
    for c, col in enumerate(cols):
        dq = np.zeros(robot.nv)
        dq[col] = h
        plus = T(pin.integrate(robot.model, q, dq), i, j)
        minus = T(pin.integrate(robot.model, q, -dq), i, j)
        J[:3, c] = R_k_i @ (plus.translation - minus.translation) / (2 * h)
        J[3:, c] = R_k_i @ pin.log3(plus.rotation @ minus.rotation.T) / (2 * h)
    return J

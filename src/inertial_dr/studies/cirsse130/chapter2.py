"""Chapter 2, Figures 2.2–2.4: the 2-norms of J†, J‡ and J⁻¹ of ⁶J_{3,9} as the arm sweeps
through each PUMA singularity, and the width of the "well" where the threshold σ_min bites.

Section 2.4.1: the norms of J† and J‡ drop when the smallest non-zero singular value σ_r falls
below σ_min. For J‡ the singular values are those of the 3×3 blocks B and E (Eq. 2.27); for J†
they are those of the whole 6×6 J, whose smallest is never larger (σ_6(J) ≤ min(σ_3(B), σ_3(E))
for a block-triangular J), so the J† well is at least as wide as the J‡ well.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from inertial_dr.control.laws import DEFAULT_SIGMA_MIN
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.inverses import approx_pseudo_inverse, pseudo_inverse, wrist_blocks
from inertial_dr.studies.cirsse130.closed_forms import SINGULAR_JOINT, SINGULARITIES, arm_angles, singular_angle
from inertial_dr.kinematics.jacobians import jacobian
from inertial_dr.studies.cirsse130.cart_puma import NOMINAL_ETA0, NOMINAL_THETA_DEG
from inertial_dr.robots import Robot, load_robot

#: Figure number of each singularity in the report.
FIGURES = {"hand_over_head": "2.2", "arm_fully_stretched": "2.3", "wrist": "2.4"}
#: Section 5.4: distance from the singular point at which the control becomes very weak
#: (σ_min = 0.1), i.e. half the width of the J‡ well.
REPORT_HALF_WIDTH_DEG = {"arm_fully_stretched": 30.0, "hand_over_head": 10.0, "wrist": 8.0}


@dataclass(frozen=True)
class NormSweep:
    """One sweep of joint ``joint`` (report numbering: q5, q6 or q8) through singularity ``kind``.

    Angles in degrees (plot edge); norms are 2-norms of the three maps of ⁶J_{3,9}. Widths are
    NaN if the well is wider than the sweep.
    """

    kind: str
    joint: int
    sigma_min: float
    angle_deg: np.ndarray
    singular_angle_deg: float
    norm_pseudo_inverse: np.ndarray
    norm_approx_pseudo_inverse: np.ndarray
    norm_inverse: np.ndarray
    sigma_B: np.ndarray  # σ_3(B)
    sigma_E: np.ndarray  # σ_3(E)
    sigma_J: np.ndarray  # σ_6(J): the σ_r of J†
    well_width_deg: float  # J‡: sigma_blocks < σ_min, around the singular angle
    well_width_pinv_deg: float  # J†: σ_J < σ_min

    @property
    def sigma_blocks(self) -> np.ndarray:
        """min(σ_3(B), σ_3(E)): the σ_r of J‡."""
        return np.minimum(self.sigma_B, self.sigma_E)


def well_edges(angle, sigma, sigma_min: float, center: float) -> tuple[float, float]:
    """Edges of the contiguous interval around ``center`` where ``sigma < sigma_min``.

    Edges are placed by linear interpolation of σ − σ_min between grid points. (NaN, NaN) when
    the interval reaches an end of the grid (the well is wider than the sweep); (center, center)
    when σ ≥ σ_min at the grid point nearest ``center``.
    """
    angle, sigma = np.asarray(angle, dtype=float), np.asarray(sigma, dtype=float)
    inside = sigma < sigma_min
    i = int(np.argmin(np.abs(angle - center)))
    if not inside[i]:
        return float(center), float(center)
    lo, hi = i, i
    while lo > 0 and inside[lo - 1]:
        lo -= 1
    while hi < len(angle) - 1 and inside[hi + 1]:
        hi += 1
    if lo == 0 or hi == len(angle) - 1:
        return math.nan, math.nan

    def crossing(a, b):  # a outside, b inside
        f_a, f_b = sigma[a] - sigma_min, sigma[b] - sigma_min
        return angle[a] + (angle[b] - angle[a]) * f_a / (f_a - f_b)

    return float(crossing(lo - 1, lo)), float(crossing(hi + 1, hi))


def well_width(angle, sigma, sigma_min: float, center: float) -> float:
    """Width of the well of [`well_edges`][inertial_dr.studies.cirsse130.chapter2.well_edges] (NaN if wider than the sweep, 0 if absent)."""
    lo, hi = well_edges(angle, sigma, sigma_min, center)
    return hi - lo


def norm_sweep(
    robot: Robot,
    kind: str,
    theta=None,
    half_width_deg: float = 40.0,
    n: int = 1601,
    sigma_min: float = DEFAULT_SIGMA_MIN,
    eta=NOMINAL_ETA0,
) -> NormSweep:
    """Sweep the joint that crosses ``kind`` over the singular angle ± ``half_width_deg``.

    The other joints stay at ``theta`` (default: the nominal pose). The branch n of Eq. 2.11–2.13
    is the one within the joint's limits nearest the swept joint's angle in ``theta`` (nearest
    overall if no branch is within the limits).
    """
    if kind not in SINGULARITIES:
        raise ConfigurationError(f"unknown singularity {kind!r}; expected one of {SINGULARITIES}")
    if not (half_width_deg > 0 and n >= 3):
        raise ConfigurationError(f"need half_width_deg > 0 and n >= 3, got {half_width_deg!r} and {n!r}")
    theta = np.radians(NOMINAL_THETA_DEG) if theta is None else arm_angles(theta)
    idx = SINGULAR_JOINT[kind]
    lo, hi = robot.lower_limits[robot.arm_v][idx], robot.upper_limits[robot.arm_v][idx]
    branches = [singular_angle(kind, theta, b) for b in range(-3, 4)]
    reachable = [a for a in branches if lo <= a <= hi] or branches
    center = min(reachable, key=lambda a: abs(a - theta[idx]))
    angles = center + np.radians(np.linspace(-half_width_deg, half_width_deg, n))

    q = np.r_[np.asarray(eta, dtype=float), theta]
    Js = np.empty((n, 6, 6))
    for m, a in enumerate(angles):
        q[3 + idx] = a
        Js[m] = jacobian(robot, q, "3", "9", "6")

    B, _, E = wrist_blocks(Js)
    sigma_B = np.linalg.svd(B, compute_uv=False)[:, -1]
    sigma_E = np.linalg.svd(E, compute_uv=False)[:, -1]
    sigma_J = np.linalg.svd(Js, compute_uv=False)[:, -1]
    with np.errstate(divide="ignore"):
        norm_inv = 1.0 / sigma_J  # ‖J⁻¹‖₂ = 1/σ_6
    angle_deg = np.degrees(angles)
    center_deg = math.degrees(center)
    return NormSweep(
        kind=kind,
        joint=4 + idx,
        sigma_min=float(sigma_min),
        angle_deg=angle_deg,
        singular_angle_deg=center_deg,
        norm_pseudo_inverse=np.linalg.norm(pseudo_inverse(Js, sigma_min), ord=2, axis=(-2, -1)),
        norm_approx_pseudo_inverse=np.linalg.norm(approx_pseudo_inverse(Js, sigma_min), ord=2, axis=(-2, -1)),
        norm_inverse=norm_inv,
        sigma_B=sigma_B,
        sigma_E=sigma_E,
        sigma_J=sigma_J,
        well_width_deg=well_width(angle_deg, np.minimum(sigma_B, sigma_E), sigma_min, center_deg),
        well_width_pinv_deg=well_width(angle_deg, sigma_J, sigma_min, center_deg),
    )


def chapter2_sweeps(robot: Robot | None = None, **kwargs) -> dict[str, NormSweep]:
    """The three sweeps of Figures 2.2–2.4, keyed by singularity (options as [`norm_sweep`][inertial_dr.studies.cirsse130.chapter2.norm_sweep])."""
    robot = load_robot() if robot is None else robot
    return {kind: norm_sweep(robot, kind, **kwargs) for kind in FIGURES}

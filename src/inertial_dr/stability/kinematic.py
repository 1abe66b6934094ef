"""Stability of the kinematic J‡ loop.

Kinematic loop (Sections 3.2–3.4, perfect servo, Eq. 3.7):

    ⁰u_k = (I − M_{k,k−1}) ⁰u_{k−1} + M_{k,k−1} ⁰u_d + Δv_k                    (3.10)
    M_{k,k−1} = ⁰₃R(η0+δ_k) ³J_{3,E}(θ_k) ³J‡_{3,E}(θ_{k−1}) ³₀R(η0) K_c          (3.9)

is stable when every eigenvalue λ of M lies in the disc |λ − 1| ≤ 1 (3.11–3.12). With
α the largest eigenvalue rotation (3.13), the disc's radius along the ray at angle α is
ρ(α) = 2/√(tan²α + 1) = 2 cos α (3.19), so σ̄(K_c) ≤ ρ(α) is sufficient (3.36).

Erratum/precision: Eq. 3.19 is only meaningful for |α| < 90°. Its literal value
2/√(tan²α + 1) = 2|cos α| stays positive beyond 90°, but an eigenvalue with Re λ < 0 lies
outside the disc for every gain k_c > 0, so [`rho`][inertial_dr.stability.kinematic.rho] returns 0 there.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import bisect

from inertial_dr.bases.cart import CART_ROTATION_AXES
from inertial_dr.control.laws import JddagLaw, KinematicLaw, check_gain_matrix
from inertial_dr.core.checks import check_vector
from inertial_dr.core.errors import ConfigurationError, ShapeError, UnstableGainWarning
from inertial_dr.kinematics.jacobians import coordinate_frame_transform, jacobian
from inertial_dr.kinematics.poses import frame_pose
from inertial_dr.robots import Robot
from inertial_dr.sim.schedule import Schedule
from inertial_dr.stability.maps import StabilityMap, rows

#: Period of the kinematic law (Section 4.3.4), s: the simulator's schedule.
T_LAW_S = Schedule().law_period_s

#: |eigenvalues| below this are "at zero" (J singular) and have no meaningful argument.
_ZERO_EIGENVALUE = 1e-9


# ------------------------------------------------------------------------ inputs


def _check_delta(delta, name: str = "delta") -> np.ndarray:
    if np.ndim(delta) == 0:
        raise ShapeError(f"{name} must be a 3-vector of platform offsets [track m, pan rad, tilt rad]")
    return check_vector(delta, 3, name)


def _full_q(robot: Robot, eta, theta) -> np.ndarray:
    return robot.configuration(base=check_vector(eta, 3, "eta0"), arm=theta)


def _axis_index(axis) -> int:
    if axis in CART_ROTATION_AXES:
        return CART_ROTATION_AXES[axis]
    raise ConfigurationError(f"unknown platform rotational axis {axis!r}; expected one of {tuple(CART_ROTATION_AXES)}")


def axis_offset(axis: str, d: float) -> np.ndarray:
    """The platform offset δ with ``d`` on one rotational axis and 0 elsewhere.

    Parameters
    ----------
    axis : str
        "pan" or "tilt" ([`CART_ROTATION_AXES`][inertial_dr.bases.cart.CART_ROTATION_AXES]).
    d : float
        Offset, rad.

    Returns
    -------
    ndarray, shape (3,)
        δ = (track m, pan rad, tilt rad).

    Raises
    ------
    ConfigurationError
        For an unknown axis.
    """
    delta = np.zeros(3)
    delta[_axis_index(axis)] = d
    return delta


# --------------------------------------------------------------- M_k and spectra


def platform_rotation(robot: Robot, eta) -> np.ndarray:
    """⁰ₘR(η): orientation of the mount frame m (the report's frame 3) for the base at η
    (independent of the arm).

    Parameters
    ----------
    robot : Robot
        A robot on the 3-joint cart.
    eta : array_like, shape (3,)
        Base configuration [track m, pan rad, tilt rad].

    Returns
    -------
    numpy.ndarray, shape (3, 3)

    Raises
    ------
    ShapeError
        ``eta`` is not a finite 3-vector.
    """
    return frame_pose(robot, robot.configuration(base=check_vector(eta, 3, "eta")), robot.roles.mount)[:3, :3]


def disturbance_rotation(robot: Robot, eta0, delta) -> np.ndarray:
    """⁰₃R(η0+δ) ³₀R(η0), the 3×3 rotation whose spectrum gives α in Eq. 3.42.

    Parameters
    ----------
    robot : Robot
    eta0 : array_like, shape (3,)
        Nominal base configuration.
    delta : array_like, shape (3,)
        Base offset δ [track m, pan rad, tilt rad].

    Returns
    -------
    numpy.ndarray, shape (3, 3)

    Raises
    ------
    ShapeError
        ``eta0`` or ``delta`` is not a finite 3-vector.
    """
    eta0 = check_vector(eta0, 3, "eta0")
    return platform_rotation(robot, eta0 + _check_delta(delta)) @ platform_rotation(robot, eta0).T


def closed_loop_matrix(
    robot: Robot,
    theta,
    eta0,
    delta=(0.0, 0.0, 0.0),
    Kc=1.0,
    *,
    theta_prev=None,
    law: KinematicLaw | None = None,
) -> np.ndarray:
    """M_k (Eq. 3.33) or, with ``theta_prev``, M_{k,k−1} (Eq. 3.9); 6×6.

    Parameters
    ----------
    robot : Robot
    theta : array_like
        Arm configuration θ_k (arm configuration coordinates).
    eta0 : array_like, shape (3,)
        Nominal base configuration.
    delta : array_like, shape (3,)
        True base offset δ: the base is at η0 + δ.
    Kc : float or array_like, shape (6, 6)
    theta_prev : array_like, optional
        θ_{k−1}, where the law's inverse is taken (default θ_k).
    law : KinematicLaw, optional
        Whose inverse (default J‡, σ_min = 0.1); its own K_c is not used.

    Returns
    -------
    ndarray, shape (6, 6)
        ⁰ₘR(η0+δ) ᵐJ_{m,E}(θ_k) ᵐJ⁻(θ_{k−1}) ᵐ₀R(η0) K_c.
    """
    Kc = check_gain_matrix(Kc)
    eta0 = check_vector(eta0, 3, "eta0")
    q = _full_q(robot, eta0, theta)
    theta_prev = q[robot.arm_q] if theta_prev is None else theta_prev
    mount = robot.roles.mount
    J = jacobian(robot, q, mount, robot.roles.tool, mount)
    G = (law or JddagLaw()).bind(robot, q, np.eye(4)).linearization(theta_prev)  # ᵐJ⁻ ᵐ₀R(η0)
    R_dist = coordinate_frame_transform(platform_rotation(robot, eta0 + _check_delta(delta)))
    return R_dist @ J @ G @ Kc


def closed_loop_system(M, dt: float = T_LAW_S) -> control.StateSpace:
    """Eq. 3.10 as a discrete-time python-control system: state ⁰u, input ⁰u_d.

    (The disturbance term Δv_k enters like a second input and does not change the poles.)

    Parameters
    ----------
    M : array_like, shape (6, 6)
        M_{k,k−1} ([`closed_loop_matrix`][inertial_dr.stability.kinematic.closed_loop_matrix]).
    dt : float
        Sample period, s (default: the law period).

    Returns
    -------
    control.StateSpace
        A = I − M, B = M, C = I, D = 0.

    Raises
    ------
    ShapeError
        ``M`` is not a finite 6×6 matrix.
    """
    M = np.asarray(M, dtype=float)
    if M.shape != (6, 6) or not np.all(np.isfinite(M)):
        raise ShapeError(f"M must be a finite 6×6 matrix, got shape {M.shape}")
    return control.ss(np.eye(6) - M, M, np.eye(6), np.zeros((6, 6)), dt=dt)


def spectral_radius(A) -> np.ndarray:
    """max |eig| of a matrix or of each matrix in a batch.

    Parameters
    ----------
    A : array_like, shape (..., n, n)

    Returns
    -------
    numpy.ndarray, shape (...)
    """
    return np.abs(np.linalg.eigvals(np.asarray(A, dtype=float))).max(axis=-1)


def eigen_rotation(eigenvalues) -> float:
    """α = max |arg λ| over the non-zero eigenvalues (Eq. 3.13); 0 if all are zero.

    Parameters
    ----------
    eigenvalues : array_like of complex

    Returns
    -------
    float
        rad, in [0, π].
    """
    lam = np.asarray(eigenvalues, dtype=complex).ravel()
    lam = lam[np.abs(lam) > _ZERO_EIGENVALUE]
    return float(np.abs(np.angle(lam)).max()) if lam.size else 0.0


def rho(alpha):
    """ρ(α) of Eq. 3.19: the distance from 0 to the disc boundary |λ − 1| = 1 along the ray
    at angle α; equals 2 cos α for |α| < 90° and 0 beyond (see the module note).

    Parameters
    ----------
    alpha : float or array_like
        rad.

    Returns
    -------
    float or numpy.ndarray
        Shaped as ``alpha``.
    """
    a = np.abs(np.asarray(alpha, dtype=float))
    out = np.where(a < math.pi / 2, 2.0 * np.cos(np.minimum(a, math.pi / 2)), 0.0)
    return float(out) if out.ndim == 0 else out


def rho_eq_3_19(alpha):
    """Eq. 3.19 exactly as printed, 2/√(tan²α + 1); for the test that it equals 2 cos α.

    Parameters
    ----------
    alpha : float or array_like
        rad.

    Returns
    -------
    numpy.ndarray
    """
    return 2.0 / np.sqrt(np.tan(np.asarray(alpha, dtype=float)) ** 2 + 1.0)


@dataclass(frozen=True)
class GainChoice:
    """The gain of Eq. 3.42–3.43 for a maximum platform deviation δ̄.

    Parameters
    ----------
    alpha_rad : float
        Largest eigenvalue rotation of ⁰₃R(η0+δ) ³₀R(η0) over the corners δ of the box
        |δ_i| ≤ δ̄_i (the report evaluates δ = δ̄ only; the sign of each offset can matter), rad.
    kc : float
        2 cos α, the largest stable scalar gain.
    eigenvalues : numpy.ndarray of complex, shape (3,)
        The spectrum at the worst corner.
    worst_delta : numpy.ndarray, shape (3,)
        That corner δ.
    """

    alpha_rad: float
    kc: float
    eigenvalues: np.ndarray
    worst_delta: np.ndarray


def choose_gain(robot: Robot, eta0, delta_max) -> GainChoice:
    """k_c = 2 cos α with α from the spectrum of ⁰₃R(η0+δ) ³₀R(η0) over the corners of the box
    |δ| ≤ δ̄ (Eq. 3.42–3.43).

    Parameters
    ----------
    robot : Robot
    eta0 : array_like, shape (3,)
        Nominal base configuration.
    delta_max : array_like, shape (3,)
        δ̄ [track m, pan rad, tilt rad] (signs ignored).

    Returns
    -------
    GainChoice

    Raises
    ------
    ShapeError
        ``eta0`` or ``delta_max`` is not a finite 3-vector.
    """
    eta0 = check_vector(eta0, 3, "eta0")
    delta_max = np.abs(_check_delta(delta_max, "delta_max"))
    best = None
    for signs in np.array(np.meshgrid([1, -1], [1, -1], [1, -1])).T.reshape(-1, 3):
        delta = signs * delta_max
        lam = np.linalg.eigvals(disturbance_rotation(robot, eta0, delta))
        a = eigen_rotation(lam)
        if best is None or a > best[0] + 1e-15:
            best = (a, lam, delta)
    alpha, lam, delta = best
    return GainChoice(alpha_rad=alpha, kc=float(rho(alpha)), eigenvalues=lam, worst_delta=delta)


def check_gain(Kc, robot: Robot, eta0, delta_max) -> bool:
    """True if K_c meets Eq. 3.36 for disturbances up to δ̄; otherwise warn
    ([`UnstableGainWarning`][inertial_dr.core.errors.UnstableGainWarning], with the bound) and return False.

    Parameters
    ----------
    Kc : float or array_like, shape (6, 6)
    robot : Robot
    eta0 : array_like, shape (3,)
        Nominal base configuration.
    delta_max : array_like, shape (3,)
        δ̄ [track m, pan rad, tilt rad].

    Returns
    -------
    bool

    Raises
    ------
    ConfigurationError
        ``Kc`` is not a valid gain ([`check_gain_matrix`][inertial_dr.control.laws.base.check_gain_matrix]).
    """
    Kc = check_gain_matrix(Kc)
    choice = choose_gain(robot, eta0, delta_max)
    sigma = float(np.linalg.norm(Kc, 2))
    if sigma <= choice.kc + 1e-12:
        return True
    warnings.warn(
        f"σ̄(Kc) = {sigma:.4g} exceeds the stability bound ρ(α) = 2 cos α = {choice.kc:.4g} "
        f"(Eq. 3.36) for the platform deviation δ̄ = {np.round(delta_max, 6).tolist()} "
        f"(α = {math.degrees(choice.alpha_rad):.3f}°); the kinematic loop may be unstable",
        UnstableGainWarning,
        stacklevel=2,
    )
    return False


def unit_gain_matrices(robot: Robot, theta, eta0, axis: str, delta_rad, *, law: KinematicLaw | None = None) -> np.ndarray:
    """M_k with K_c = I for a batch of offsets δ on one platform axis.

    J J‡ depends on θ only, so it is computed once; only ⁰₃R(η0+δ) changes with δ.

    Parameters
    ----------
    robot : Robot
    theta : array_like
        Arm configuration coordinates.
    eta0 : array_like, shape (3,)
        Nominal base configuration.
    axis : {"pan", "tilt"}
    delta_rad : float or array_like, shape (n_delta,)
        Offsets on ``axis``, rad.
    law : KinematicLaw, optional
        Whose inverse (default J‡).

    Returns
    -------
    numpy.ndarray, shape (n_delta, 6, 6)

    Raises
    ------
    ConfigurationError
        An unknown axis.
    """
    eta0 = check_vector(eta0, 3, "eta0")
    i = _axis_index(axis)
    base = closed_loop_matrix(robot, theta, eta0, Kc=1.0, law=law)  # R0 JJ‡ R0ᵀ
    R0 = platform_rotation(robot, eta0)
    out = np.empty((np.size(delta_rad), 6, 6))
    for n, d in enumerate(np.atleast_1d(delta_rad)):
        eta = eta0.copy()
        eta[i] += d
        out[n] = coordinate_frame_transform(platform_rotation(robot, eta) @ R0.T) @ base
    return out


def kinematic_radius(robot: Robot, theta, eta0, axis: str, kc, delta_rad, *, law: KinematicLaw | None = None) -> np.ndarray:
    """Spectral radius of I − k_c M_k(δ) over the grid.

    M_k is linear in k_c for K_c = k_c I, so eig(I − k_c M) = 1 − k_c eig(M): one batched
    eig over δ, then broadcasting over k_c.

    Parameters
    ----------
    robot : Robot
    theta : array_like
        Arm configuration coordinates.
    eta0 : array_like, shape (3,)
        Nominal base configuration.
    axis : {"pan", "tilt"}
    kc : float or array_like, shape (n_kc,)
        Scalar gains.
    delta_rad : float or array_like, shape (n_delta,)
        Offsets on ``axis``, rad.
    law : KinematicLaw, optional
        Whose inverse (default J‡).

    Returns
    -------
    numpy.ndarray, shape (n_delta, n_kc)
    """
    lam = np.linalg.eigvals(unit_gain_matrices(robot, theta, eta0, axis, delta_rad, law=law))
    kc = np.atleast_1d(np.asarray(kc, dtype=float))
    return np.abs(1.0 - kc[None, :, None] * lam[:, None, :]).max(axis=-1)


def kinematic_map(
    robot: Robot, theta, eta0, kc, delta_rad, axes=tuple(CART_ROTATION_AXES), *, law: KinematicLaw | None = None
) -> StabilityMap:
    """The kinematic stability map over (k_c, δ) for each platform axis (servo_gain = 1,
    i.e. the perfect servo of Eq. 3.7).

    Parameters
    ----------
    robot : Robot
    theta : array_like
        Arm configuration coordinates.
    eta0 : array_like, shape (3,)
        Nominal base configuration.
    kc : float or array_like
        Scalar gains.
    delta_rad : float or array_like
        Offsets, rad.
    axes : sequence of str
        Platform axes ("pan", "tilt").
    law : KinematicLaw, optional
        Whose inverse (default J‡).

    Returns
    -------
    StabilityMap
    """
    kc = np.atleast_1d(np.asarray(kc, dtype=float))
    delta_rad = np.atleast_1d(np.asarray(delta_rad, dtype=float))
    return StabilityMap.concatenate(
        rows(a, kc, delta_rad, 1.0, kinematic_radius(robot, theta, eta0, a, kc, delta_rad, law=law))
        for a in axes
    )


def analytic_boundary_kc(delta_rad):
    """The boundary k_c = 2 cos δ (Eq. 3.42–3.43 for a rotation δ about one axis, whose
    eigenvalues are e^{±iδ}); 0 beyond 90°.

    Parameters
    ----------
    delta_rad : float or array_like
        rad.

    Returns
    -------
    float or numpy.ndarray
    """
    return rho(delta_rad)


def kinematic_boundary(
    robot: Robot, theta, eta0, axis: str, kc: float = 1.0, *, law: KinematicLaw | None = None,
    xtol_rad: float = 1e-9
) -> float:
    """The smallest δ > 0 at which I − k_c M_k(δ) reaches spectral radius 1, by bisection on
    [0, 90°].

    Parameters
    ----------
    robot : Robot
    theta : array_like
        Arm configuration coordinates.
    eta0 : array_like, shape (3,)
        Nominal base configuration.
    axis : {"pan", "tilt"}
    kc : float
        Scalar gain.
    law : KinematicLaw, optional
        Whose inverse (default J‡).
    xtol_rad : float
        Bisection tolerance, rad.

    Returns
    -------
    float
        δ, rad.

    Raises
    ------
    ConfigurationError
        The loop is unstable at δ = 0 or stable at 90°.
    """

    def f(d):
        return float(kinematic_radius(robot, theta, eta0, axis, [kc], [d], law=law)[0, 0]) - 1.0

    lo, hi = 0.0, math.pi / 2
    if f(lo) >= 0 or f(hi) < 0:
        raise ConfigurationError(f"k_c = {kc} has no stability boundary on 0 ≤ δ ≤ 90° for axis {axis!r}")
    return float(bisect(f, lo, hi, xtol=xtol_rad))

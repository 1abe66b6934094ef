"""What a run in a sea state scores: how well the tool held still, against how far the deck would
have carried it, and what limited the arm.

All over the samples after the base's ramp (the sea at full height):

* **compensation efficiency** 1 − RMS_with / RMS_without of the tool's position error norm (and of
  its vertical error alone, the heave figure), where "without" is the tool carried by the deck
  with the arm held at its start configuration (the deck's rigid-body transform of the start pose);
* **A_MSE** per axis (X, Y, Z, φ_e) in both conventions: the report's 20·log10 of the MSE ratio
  (its Eq. 5.2, [`inertial_dr.metrics.a_mse_db`][inertial_dr.metrics.a_mse_db]) and the conventional 10·log10;
* the **95th percentiles** of the tool's position error norm and of its angle φ_e (a run that
  diverged counts its missing samples as unbounded errors);
* **limit hits**: samples with an arm joint past its position limit, faster than its velocity
  limit, or a servo torque at its effort limit (hardware at such a sample faults or saturates);
* the **fraction of time within tolerance**: samples with both the position and the angle within
  theirs and no actuator at a limit, over the whole post-ramp interval the scenario asked for, so
  a run that diverged early counts its missing time as out of tolerance. A share of the samples
  ([`Tolerance.limit_share`][inertial_dr.studies.seastate.metrics.Tolerance], 0 by default) may sit at a limit and still count;
  the share within the error tolerance alone, and what each limit took from it, are kept beside.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from inertial_dr.bases.ship import euler_zyx
from inertial_dr.bases.waves import significant_height
from inertial_dr.core.checks import check_number
from inertial_dr.metrics import a_mse_db, mse
from inertial_dr.robots import Robot
from inertial_dr.sim.result import SimResult, errors_from_poses

#: The sampling of the sea's elevation for the realised Hs, s (its frequencies are below 5 rad/s).
HS_SAMPLE_S = 0.1


@dataclass(frozen=True)
class Tolerance:
    """How still the tool must be held.

    Parameters
    ----------
    position_m : float
        Position error norm limit, m (default 5 cm).
    angle_rad : float
        Angle φ_e limit, rad (default 2°).
    limit_share : float
        The share of the scored samples (0–1) that may sit at a joint position, speed or torque
        limit and still count as within tolerance (default 0: every such sample is out; 1: the
        limits are ignored).
    """

    position_m: float = 0.05
    angle_rad: float = math.radians(2.0)
    limit_share: float = 0.0

    def __post_init__(self):
        check_number(self.position_m, "position tolerance", positive=True)
        check_number(self.angle_rad, "angle tolerance", positive=True)
        check_number(self.limit_share, "limit share", minimum=0.0, maximum=1.0)


@dataclass(frozen=True)
class SeaStateMetrics:
    """One run's scores (see the module note; SI units).

    Parameters
    ----------
    hs_realised_m : float
        4·std of the sea's elevation at the motion centre over the scored interval (the whole
        interval the run was to cover, sampled every [`HS_SAMPLE_S`][inertial_dr.studies.seastate.metrics.HS_SAMPLE_S]), m.
    efficiency_pct, heave_efficiency_pct : float
        1 − RMS_with / RMS_without of the position error norm, and of its Z component, %.
    rms_with_m, rms_without_m : float
        The RMS position error norms, m.
    a_mse_report_db, a_mse_db : tuple of float
        A_MSE per axis X, Y, Z, φ_e: 20·log10 (the report's) and 10·log10 of MSE_with / MSE_without.
    p95_position_m, p95_angle_rad : float
        95th percentiles of the position error norm (m) and φ_e (rad); inf when more than 5 %
        of the interval is missing (the run diverged).
    within_tolerance_pct : float
        Share of the scored interval with both errors within tolerance and no actuator at a
        limit (beyond the share allowed), %: the operability criterion.
    error_within_pct : float
        Share with both errors within tolerance, limits aside, %.
    lost_to_joint_pct, lost_to_speed_pct, lost_to_torque_pct : float
        Share with both errors within tolerance but a joint past its position limit, past its
        speed limit, or a torque at its limit, % (a sample may count in several).
    joint_limit_hits, speed_limit_hits, torque_limit_hits : int
        Samples with an arm joint past its position limit, past its velocity limit, or a torque at
        its effort limit.
    limit_hits : int
        Samples with any of the three.
    samples : int
        Samples scored (logged after the ramp).
    """

    hs_realised_m: float
    efficiency_pct: float
    heave_efficiency_pct: float
    rms_with_m: float
    rms_without_m: float
    a_mse_report_db: tuple
    a_mse_db: tuple
    p95_position_m: float
    p95_angle_rad: float
    within_tolerance_pct: float
    error_within_pct: float
    lost_to_joint_pct: float
    lost_to_speed_pct: float
    lost_to_torque_pct: float
    joint_limit_hits: int
    speed_limit_hits: int
    torque_limit_hits: int
    limit_hits: int
    samples: int

    def as_dict(self) -> dict:
        """Plain data (tuples as lists).

        Returns
        -------
        dict
        """
        out = asdict(self)
        out["a_mse_report_db"], out["a_mse_db"] = list(self.a_mse_report_db), list(self.a_mse_db)
        return out


def uncompensated_errors(robot: Robot, result: SimResult) -> np.ndarray:
    """The errors of the tool carried by the deck with the arm held at its start configuration:
    T_0_E = T_0_deck(t) · T_0_E(0), the deck pose from the logged deck joints (at rest the deck
    frame is the world frame).

    Parameters
    ----------
    robot : Robot
        On the deck mount.
    result : SimResult

    Returns
    -------
    numpy.ndarray, shape (N, 4)
        X, Y, Z (m) and φ_e (rad), as ``result.error``.
    """
    qb = result.q[:, robot.base_q]
    T = np.zeros((qb.shape[0], 4, 4))
    T[:, :3, :3] = euler_zyx(qb[:, 3], qb[:, 4], qb[:, 5])
    T[:, :3, 3] = qb[:, :3]
    T[:, 3, 3] = 1.0
    return errors_from_poses(T @ result.T_0_E_desired, result.T_0_E_desired)


def _efficiency(with_, without) -> float:
    rms_with, rms_without = math.sqrt(np.mean(with_**2)), math.sqrt(np.mean(without**2))
    return 100.0 * (1.0 - rms_with / rms_without) if rms_without > 0 else math.nan


def _p95(x: np.ndarray, expected: int) -> float:
    """The 95th percentile of ``x`` with the samples a diverged run did not log counted as
    unbounded: inf once they are more than 5 % of the ``expected``."""
    missing = expected - x.size
    if missing <= 0:
        return float(np.percentile(x, 95)) if x.size else math.nan
    rank = math.ceil(0.95 * expected) - 1  # the nearest rank of the full record's sorted errors
    return float(np.sort(x)[rank]) if rank < x.size else math.inf


def seastate_metrics(robot: Robot, result: SimResult, base, duration_s: float, log_dt_s: float,
                     tolerance: Tolerance = Tolerance()) -> SeaStateMetrics:
    """Score a run on a [`ShipBase`][inertial_dr.bases.ship.ShipBase] (see the module note).

    Parameters
    ----------
    robot : Robot
    result : SimResult
        The run (or a diverged run's partial result).
    base : ShipBase
        The run's base (its ramp and its sea).
    duration_s : float
        The run's intended length, s.
    log_dt_s : float
        The time between logged samples, s.
    tolerance : Tolerance

    Returns
    -------
    SeaStateMetrics
    """
    keep = result.t >= base.ramp_s
    # the samples a full run logs at k·dt in [ramp, duration)
    expected = max(1, math.ceil(duration_s / log_dt_s - 1e-9) - math.ceil(base.ramp_s / log_dt_s - 1e-9))
    err, free = result.error[keep], uncompensated_errors(robot, result)[keep]
    pos, pos_free = np.linalg.norm(err[:, :3], axis=1), np.linalg.norm(free[:, :3], axis=1)
    ok = (pos <= tolerance.position_m) & (err[:, 3] <= tolerance.angle_rad)
    q, v, tau = result.q[keep][:, robot.arm_q], result.v[keep][:, robot.arm_v], result.tau[keep][:, robot.arm_v]
    lo, hi = robot.lower_limits[robot.arm_q], robot.upper_limits[robot.arm_q]
    speed = np.asarray(robot.model.velocityLimit)[robot.arm_v]
    effort = robot.effort_limits[robot.arm_v]
    joint = ((q < lo) | (q > hi)).any(axis=1)
    fast = (np.abs(v) > speed).any(axis=1)
    saturated = (np.abs(tau) >= effort * (1 - 1e-9)).any(axis=1)
    n = int(keep.sum())
    report_db = db = np.full(4, math.nan)
    if n:  # a run that diverged during the ramp has no samples to score
        m_with, m_without = mse(err), mse(free)
        with np.errstate(divide="ignore", invalid="ignore"):
            report_db, db = a_mse_db(m_with, m_without), 10.0 * np.log10(m_with / m_without)
    at_limit = joint | fast | saturated
    allowed = min(int((ok & at_limit).sum()), math.floor(tolerance.limit_share * expected + 1e-9))
    share = (lambda count: 100.0 * min(1.0, count / expected))
    return SeaStateMetrics(
        hs_realised_m=significant_height(base.waves.elevation(np.arange(base.ramp_s, duration_s, HS_SAMPLE_S))),
        efficiency_pct=_efficiency(pos, pos_free) if n else math.nan,
        heave_efficiency_pct=_efficiency(err[:, 2], free[:, 2]) if n else math.nan,
        rms_with_m=float(np.sqrt(np.mean(pos**2))) if n else math.nan,
        rms_without_m=float(np.sqrt(np.mean(pos_free**2))) if n else math.nan,
        a_mse_report_db=tuple(float(x) for x in report_db), a_mse_db=tuple(float(x) for x in db),
        p95_position_m=_p95(pos, expected), p95_angle_rad=_p95(err[:, 3], expected),
        within_tolerance_pct=share(int((ok & ~at_limit).sum()) + allowed), error_within_pct=share(int(ok.sum())),
        lost_to_joint_pct=share(int((ok & joint).sum())), lost_to_speed_pct=share(int((ok & fast).sum())),
        lost_to_torque_pct=share(int((ok & saturated).sum())),
        joint_limit_hits=int(joint.sum()), speed_limit_hits=int(fast.sum()), torque_limit_hits=int(saturated.sum()),
        limit_hits=int((joint | fast | saturated).sum()), samples=n)

"""Wrist detection: where the last three arm axes come closest to one point, and how far they miss.

The centre is the least-squares point of the three axis lines, fixed in the link before them
(the forearm) and fitted over several configurations at once, so for a non-spherical wrist it
is the single forearm-fixed point of least offset. A spherical wrist misses by 0 (to rounding),
and so does its per-configuration axes offset ([`fit_wrist_centre`][inertial_dr.robots.wrist.fit_wrist_centre]).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.core.errors import URDFError
from inertial_dr.robots.robot import sample_configuration

#: Configurations sampled (seeded) to fit the centre and measure the miss distance.
SAMPLES = 16
#: An existing frame is used as the wrist centre when its origin is this close (m) to it.
SAME_POINT_TOL_M = 1e-9


def _axes_in_forearm(model, data, q, wrist_ids, forearm_id):
    """(points, directions) of the wrist axes in forearm coordinates at q."""
    pin.forwardKinematics(model, data, q)
    pin.computeJointJacobians(model, data, q)
    fM = data.oMi[forearm_id]
    points, dirs = [], []
    for j in wrist_ids:
        J = pin.getJointJacobian(model, data, j, pin.LOCAL_WORLD_ALIGNED)
        idx = model.joints[j].idx_v
        w = J[3:, idx]
        if np.linalg.norm(w) < 0.5:
            raise URDFError(f"wrist joint {model.names[j]!r} is not revolute: the wrist centre needs three rotation axes")
        points.append(fM.rotation.T @ (data.oMi[j].translation - fM.translation))
        dirs.append(fM.rotation.T @ (w / np.linalg.norm(w)))
    return np.array(points), np.array(dirs)


def _least_squares_point(lines) -> np.ndarray:
    """The point of least summed squared distance to the lines ``[(point, unit direction), ...]``."""
    A, b = np.zeros((3, 3)), np.zeros(3)
    for c, a in lines:
        P = np.eye(3) - np.outer(a, a)
        A += P
        b += P @ c
    return np.linalg.lstsq(A, b, rcond=None)[0]


def _largest_distance(point, lines) -> float:
    return float(max(np.linalg.norm((np.eye(3) - np.outer(a, a)) @ (point - c)) for c, a in lines))


def fit_wrist_centre(model: pin.Model, wrist_joints, rng_seed: int = 0):
    """Wrist geometry of three joints.

    The centre is the least-squares point of the axes over ``SAMPLES`` seeded configurations of
    the three wrist joints at once (neutral, then draws), fixed in the forearm; the miss distance
    is its largest distance to an axis over them (what the wrist joints' motion moves that point
    by, per rad/s). The axes offset says how nearly the axes meet in each configuration: the
    largest distance from that configuration's own least-squares point to an axis, maximised
    over the configurations (UR5: 47.3 mm, half the 94.65 mm between its two axis crossings).

    Parameters
    ----------
    model : pinocchio.Model
    wrist_joints : sequence of 3 str
        The last three arm joints.
    rng_seed : int
        Seed of the sampled configurations.

    Returns
    -------
    centre : numpy.ndarray, shape (3,)
        In the forearm frame, m.
    miss_distance : float
        m.
    forearm_id : int
        Joint id of the forearm (the first wrist joint's parent).
    axes_offset : float
        m.

    Raises
    ------
    URDFError
        Not three joints, or a wrist joint that is not revolute.
    """
    if len(wrist_joints) != 3:
        raise URDFError(f"a wrist has three joints, got {list(wrist_joints)}")
    data = model.createData()
    wrist_ids = [model.getJointId(n) for n in wrist_joints]
    forearm_id = model.parents[wrist_ids[0]]
    rng = np.random.default_rng(rng_seed)
    # only the wrist joints move the axes relative to the forearm: draw those alone, so the fit
    # is the same whatever carries the arm
    configs = [pin.neutral(model)] + [sample_configuration(model, rng, wrist_ids) for _ in range(SAMPLES - 1)]
    per_config = [list(zip(*_axes_in_forearm(model, data, q, wrist_ids, forearm_id))) for q in configs]
    lines = [line for group in per_config for line in group]
    centre = _least_squares_point(lines)
    offset = max(_largest_distance(_least_squares_point(group), group) for group in per_config)
    return centre, _largest_distance(centre, lines), forearm_id, offset


def wrist_centre_frame(model: pin.Model, forearm_id: int, centre: np.ndarray, frames: dict[str, int],
                       wrist_joints) -> str:
    """The name of a frame at the wrist centre that every arm joint moves (so its Jacobian has a
    column for each, the wrist's with zero linear part): an existing frame of the last wrist link
    whose origin stays on the centre (e.g. the report's frame 9), or a new operational frame
    ``wrist_centre`` on that link. A frame of an earlier wrist link would do for the point but
    not for the Jacobian: the last wrist joint does not move it.

    Parameters
    ----------
    model : pinocchio.Model
        A new frame is added to it when none fits.
    forearm_id : int
        Joint id of the forearm.
    centre : numpy.ndarray, shape (3,)
        The centre in the forearm frame, m.
    frames : dict of str to int
        Frame ids by name; a new frame is added to it too.
    wrist_joints : sequence of 3 str

    Returns
    -------
    str
    """
    data = model.createData()
    last = model.getJointId(wrist_joints[-1])
    rng = np.random.default_rng(1)
    configs = [pin.neutral(model)] + [sample_configuration(model, rng) for _ in range(3)]
    ok = {n for n, f in frames.items() if model.frames[f].parentJoint == last}
    for q in configs:
        pin.framesForwardKinematics(model, data, q)
        c = data.oMi[forearm_id].act(centre)
        ok = {n for n in ok if np.linalg.norm(data.oMf[frames[n]].translation - c) < SAME_POINT_TOL_M}
    if ok:
        return max(ok, key=lambda n: frames[n])
    pin.forwardKinematics(model, data, pin.neutral(model))
    in_last = data.oMi[last].actInv(data.oMi[forearm_id].act(centre))  # fixed there only if the axes meet
    name = "wrist_centre"
    fid = model.addFrame(pin.Frame(name, last, pin.SE3(np.eye(3), in_last), pin.FrameType.OP_FRAME))
    frames[name] = fid
    return name

"""Runs the viewer plays: a ``SimResult``'s arrays checked against its robot, and a saved run
loaded with the robot it was computed on."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from inertial_dr.core.errors import ConfigurationError, ShapeError
from inertial_dr.core.inputs import input_path
from inertial_dr.robots import Robot, load_robot

_ZIP_MAGIC = b"PK\x03\x04"  # a saved run is an .npz, i.e. a zip archive
_INDEX = re.compile(r"\[\d+\]$")  # the "[k]" of a joint's k-th coordinate in a run's q_names


def check_result(result, robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t, q, T_0_E)`` of a ``SimResult``, checked for shape, finiteness and order.

    Parameters
    ----------
    result : SimResult
        Anything with ``t`` (N,), ``q`` (N, nq) and ``T_0_E`` (N, 4, 4).
    robot : Robot
        The robot the run was computed on.

    Returns
    -------
    tuple of ndarray
        ``t`` (N,) s, ``q`` (N, nq), ``T_0_E`` (N, 4, 4) as float arrays.

    Raises
    ------
    ShapeError
        A field is missing, of the wrong shape, non-finite, or the times decrease.
    """
    try:
        t = np.asarray(result.t, dtype=float)
        q = np.asarray(result.q, dtype=float)
        T = np.asarray(result.T_0_E, dtype=float)
    except AttributeError as exc:
        raise ShapeError(f"expected a SimResult with t, q and T_0_E: {exc}") from None
    n = len(t)
    if t.ndim != 1 or n == 0 or q.shape != (n, robot.nq) or T.shape != (n, 4, 4):
        raise ShapeError(
            f"SimResult arrays must be t (N,), q (N, {robot.nq}), T_0_E (N, 4, 4); "
            f"got {t.shape}, {q.shape}, {T.shape}"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q)) and np.all(np.isfinite(T))):
        raise ShapeError("SimResult contains NaN or inf (a diverged run? view its .partial up to the failure)")
    back = np.flatnonzero(np.diff(t) < 0)
    if back.size:
        k = int(back[0]) + 1
        raise ShapeError(f"the run's times t must increase: sample {k} (t = {t[k]:.6g} s) follows t = {t[k - 1]:.6g} s")
    return t, q, T


def load_run(path: str | Path):
    """A run saved by ``simulate --save`` (``SimResult.save``) and the robot it names.

    Parameters
    ----------
    path : path
        The .npz file.

    Returns
    -------
    result : SimResult
    robot : Robot
        ``load_robot(result.meta.get("robot"))``: the bundled cart + PUMA when the run names none;
        a name ``"<base>_<arm>"`` of an arm on another base of ``arms.MOUNTS`` (a spacecraft bus:
        ``"microsat_ur5"``) is that arm on that base.

    Raises
    ------
    ResultFileNotFoundError
        No file at ``path``.
    ConfigurationError
        The file is not a saved run (not an .npz archive, one without a run's arrays or with
        damaged ones), its coordinates are not its robot's joints, or its arrays are of the
        wrong shape, not finite, or its times decrease.
    """
    from inertial_dr.sim.loop import SimResult

    path = input_path(path, "saved run")
    with open(path, "rb") as f:
        head = f.read(len(_ZIP_MAGIC))
    if head != _ZIP_MAGIC:
        raise ConfigurationError(f"{path} is not a saved run (expected an .npz written by `simulate --save`)")
    result = SimResult.load(path)
    robot = load_robot(result.meta.get("robot"))
    joints = [_INDEX.sub("", name) for name in result.meta.get("q_names", _coordinate_joints(robot))]
    if joints != _coordinate_joints(robot):
        raise ConfigurationError(f"{path}: its coordinates ({', '.join(joints)}) are not those of robot "
                                 f"{robot.name!r} ({', '.join(_coordinate_joints(robot))})")
    try:
        check_result(result, robot)
    except ShapeError as exc:
        raise ConfigurationError(f"{path}: {exc}") from None
    return result, robot


def _coordinate_joints(robot: Robot) -> list[str]:
    """The joint each configuration coordinate belongs to (as a run's ``q_names`` name them,
    without the ``[k]`` of a joint with several)."""
    out = [""] * robot.nq
    for j in range(1, robot.model.njoints):
        joint = robot.model.joints[j]
        out[joint.idx_q:joint.idx_q + joint.nq] = [robot.model.names[j]] * joint.nq
    return out

"""The [`Robot`][inertial_dr.robots.robot.Robot]: a Pinocchio model plus the frame roles and joint groups the loop needs.

Frame roles (names in ``Robot.frames``):

* ``world``: the inertial frame the tool pose is held in;
* ``mount``: where the arm sits on its base (moves with the base);
* ``arm_root``: the arm's own first link (``mount`` unless the arm was mounted on a pedestal);
* ``wrist_centre``: the point of least offset from the last three arm axes, fixed in the link
  before them (``WristGeometry`` says how far the axes miss it);
* ``tool``: the controlled end-effector frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from inertial_dr.core.checks import check_vector
from inertial_dr.core.errors import UnknownFrameError


@dataclass(frozen=True)
class FrameRoles:
    """Frame names by role (see the module note).

    Parameters
    ----------
    world, mount, arm_root, wrist_centre, tool : str
        Names in ``Robot.frames`` of the inertial frame, the arm's mount on the base, the arm's
        first link, the wrist centre and the controlled tool frame.
    """

    world: str
    mount: str
    arm_root: str
    wrist_centre: str
    tool: str


@dataclass(frozen=True)
class WristGeometry:
    """How nearly the last three arm axes meet in one point.

    Parameters
    ----------
    joints : tuple of 3 str
        The wrist joints.
    miss_distance_m : float
        The largest distance from the wrist centre to any of the three axes over the sampled
        configurations, m: 0 (to rounding) for a spherical wrist.
    forearm_frame : str
        The frame the centre is fixed in (the link before the three axes).
    centre_in_forearm : numpy.ndarray, shape (3,)
        The centre in ``forearm_frame`` coordinates, m.
    axes_offset_m : float
        How nearly the axes meet in one configuration (the largest distance from that
        configuration's least-squares point to an axis, maximised over the same
        configurations), m: the usual wrist offset figure (UR5 47 mm); the forearm-fixed centre
        misses by more (UR5 104 mm) since the axes' near-meeting point moves in the forearm as
        the wrist turns.
    """

    joints: tuple[str, str, str]
    miss_distance_m: float
    forearm_frame: str
    centre_in_forearm: np.ndarray  # (3,) m
    axes_offset_m: float

    #: Axes closer than this (m) count as meeting: a spherical wrist.
    SPHERICAL_TOL_M = 1e-6

    @property
    def spherical(self) -> bool:
        """Whether the axes meet: ``miss_distance_m`` ≤ ``SPHERICAL_TOL_M`` (1 µm)."""
        return self.miss_distance_m <= self.SPHERICAL_TOL_M


@dataclass(frozen=True)
class Assembly:
    """How a catalog arm was put together ([`inertial_dr.robots.arms`][inertial_dr.robots.arms]): enough to rebuild
    its visual geometry the same way.

    Parameters
    ----------
    arm : str
        Catalog name, e.g. ``"ur5"``.
    base : str or None
        ``"cart"``, or None for the arm fixed at the world origin.
    pedestal_height_m : float
        h in T_3_root = Rx(90°) Tz(h) (the height it would have on the cart), m.
    locked_joints : tuple of str
        Joints held at neutral (gripper fingers).
    tool_target_in_root : numpy.ndarray, shape (3,)
        Where the nominal pose holds the tool, in the arm root frame, m.
    """

    arm: str  # catalog name, e.g. "ur5"
    base: str | None  # "cart", or None for the arm fixed at the world origin
    pedestal_height_m: float  # h in T_3_root = Rx(90 deg) Tz(h) (the height it would have on the cart)
    locked_joints: tuple[str, ...]  # held at neutral (gripper fingers)
    tool_target_in_root: np.ndarray  # (3,) m: where the nominal pose holds the tool, arm root frame


@dataclass(frozen=True)
class Robot:
    """A Pinocchio model with named frames, frame roles and joint groups.

    Parameters
    ----------
    model : pinocchio.Model
    name : str
        ``"cart_<arm>"`` or ``"<arm>"`` for a catalog arm.
    source : pathlib.Path or None
        The URDF it was read from.
    frames : dict of str to int
        Frame ids by name (``"E"``, ``"6"``, URDF links).
    roles : FrameRoles
    base_joints : tuple of str
        Joints that move the mount (the cart's track, pan and tilt; none for a fixed arm).
    arm_joints : tuple of str
        The actuated arm joints the kinematic law commands.
    base_v, arm_v : numpy.ndarray of int
        Their velocity indices.
    base_q, arm_q : numpy.ndarray of int
        Their configuration indices (they differ from the velocity ones where nq ≠ nv, e.g. a
        continuous joint stores cos and sin).
    nominal_q : numpy.ndarray, shape (nq,)
        The configuration scenarios start from unless they say otherwise: the SRDF's
        ``nominal`` state for the bundled cart + PUMA, the automatic pose of
        [`inertial_dr.robots.nominal`][inertial_dr.robots.nominal] (base at 0) for a catalog arm.
    wrist : WristGeometry or None
        None for an arm of fewer than three joints.
    data : pinocchio.Data
        A workspace for ``model``.
    cache : dict
        Derived, per-model lookups (e.g. the columns of J_i_j_in_k per reference frame).
    assembly : Assembly or None
        How a catalog arm was built; None for a URDF read as it is.
    """

    model: pin.Model
    name: str
    source: Path | None
    frames: dict[str, int]
    roles: FrameRoles
    base_joints: tuple[str, ...]
    arm_joints: tuple[str, ...]
    base_v: np.ndarray
    arm_v: np.ndarray
    base_q: np.ndarray
    arm_q: np.ndarray
    nominal_q: np.ndarray
    wrist: WristGeometry | None  # None for an arm of fewer than three joints
    data: pin.Data = field(repr=False, compare=False)
    #: derived, per-model lookups (e.g. the columns of J_i_j_in_k per reference frame)
    cache: dict = field(default_factory=dict, repr=False, compare=False)
    #: set for the arms of [`inertial_dr.robots.catalog`][inertial_dr.robots.catalog]; None for a URDF read as it is
    assembly: Assembly | None = None

    def __repr__(self) -> str:  # one line: the Pinocchio model's own repr runs to pages
        arm = self.assembly.arm + ", " if self.assembly else ""
        joints = f"{self.arm_joints[0]}..{self.arm_joints[-1]}" if self.arm_joints else "none"
        return (f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, arm: {arm}{self.n_arm} joints {joints}, "
                f"base: {self.base_kind})")

    @property
    def base_kind(self) -> str:
        """The base the arm is mounted on: a name of ``arms.MOUNTS`` (``"cart"``, ``"ship"``,
        ``"microsat"``, ...), ``"fixed"`` for no base joints, ``"custom"`` for others."""
        from inertial_dr.robots.arms import MOUNTS  # it builds Robots

        if self.assembly is not None and self.assembly.base is not None:
            return self.assembly.base
        if not self.base_joints:
            return "fixed"
        return next((kind for kind, (_, joints) in MOUNTS.items() if tuple(joints) == self.base_joints), "custom")

    @property
    def nq(self) -> int:
        """Configuration size."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Velocity size."""
        return self.model.nv

    @property
    def n_arm(self) -> int:
        """Number of arm degrees of freedom (columns of the law's Jacobian)."""
        return int(self.arm_v.size)

    @property
    def is_vector_space(self) -> bool:
        """True when every joint's configuration is a plain vector (q + v is integration)."""
        return bool(self.cache.setdefault("vector_space", _is_vector_space(self.model)))

    def frame_id(self, frame: str | int) -> int:
        """Pinocchio frame id of a frame given by name (``"E"``, ``"6"``, ``6`` or a URDF link).

        Parameters
        ----------
        frame : str or int

        Returns
        -------
        int

        Raises
        ------
        UnknownFrameError
            No frame of that name; the message lists the valid ones.
        """
        key = str(frame)
        try:
            return self.frames[key]
        except KeyError:
            valid = ", ".join(sorted(self.frames, key=_frame_sort_key))
            raise UnknownFrameError(f"unknown frame {frame!r}; valid frames: {valid}") from None

    def check_q(self, q, name: str = "q") -> np.ndarray:
        """``q`` as a float array of shape (nq,), or a clear error.

        Parameters
        ----------
        q : array_like
        name : str
            What ``q`` is, for the message.

        Returns
        -------
        numpy.ndarray, shape (nq,)

        Raises
        ------
        ShapeError
            Wrong shape, or not finite and real.
        """
        return check_vector(q, self.nq, name)

    def check_v(self, v, name: str = "v") -> np.ndarray:
        """``v`` as a float array of shape (nv,), or a clear error.

        Parameters
        ----------
        v : array_like
        name : str
            What ``v`` is, for the message.

        Returns
        -------
        numpy.ndarray, shape (nv,)

        Raises
        ------
        ShapeError
            Wrong shape, or not finite and real.
        """
        return check_vector(v, self.nv, name)

    @property
    def lower_limits(self) -> np.ndarray:
        """Lower position limits, shape (nq,)."""
        return np.asarray(self.model.lowerPositionLimit)

    @property
    def upper_limits(self) -> np.ndarray:
        """Upper position limits, shape (nq,)."""
        return np.asarray(self.model.upperPositionLimit)

    @property
    def effort_limits(self) -> np.ndarray:
        """Torque (N·m) or force (N) limits, shape (nv,)."""
        return np.asarray(self.model.effortLimit)

    def neutral(self) -> np.ndarray:
        """Pinocchio's neutral configuration.

        Returns
        -------
        numpy.ndarray, shape (nq,)
        """
        return pin.neutral(self.model)

    def configuration(self, base=None, arm=None) -> np.ndarray:
        """``nominal_q`` with the base and/or arm coordinates replaced (configuration space).

        Parameters
        ----------
        base : array_like, shape (base nq,), optional
        arm : array_like, shape (arm nq,), optional

        Returns
        -------
        numpy.ndarray, shape (nq,)

        Raises
        ------
        ShapeError
            A part of the wrong size, or not finite.
        """
        q = self.nominal_q.copy()
        if base is not None:
            q[self.base_q] = check_vector(base, self.base_q.size, "base configuration")
        if arm is not None:
            q[self.arm_q] = check_vector(arm, self.arm_q.size, "arm configuration")
        return q

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """Uniform within the joint limits (seeded by the caller's generator); joints on a manifold
        as [`sample_configuration`][inertial_dr.robots.robot.sample_configuration].

        Parameters
        ----------
        rng : numpy.random.Generator

        Returns
        -------
        numpy.ndarray, shape (nq,)
        """
        if self.is_vector_space:
            return rng.uniform(self.lower_limits, self.upper_limits)
        return sample_configuration(self.model, rng)


def sample_configuration(model: pin.Model, rng: np.random.Generator, joint_ids=None) -> np.ndarray:
    """A configuration drawn from ``rng`` alone (Pinocchio's sampler uses a global C generator):
    one-coordinate joints uniform within their limits (±π where unbounded), every other joint
    (continuous: a cos/sin pair; free) moved from neutral by a velocity uniform in ±π.

    Parameters
    ----------
    model : pinocchio.Model
    rng : numpy.random.Generator
    joint_ids : sequence of int, optional
        Draw only these joints, in this order; the others stay at neutral (default: all).

    Returns
    -------
    ndarray, shape (nq,)
        A valid configuration.
    """
    v = np.zeros(model.nv)
    direct = {}
    for j in range(1, model.njoints) if joint_ids is None else joint_ids:
        jm = model.joints[j]
        if jm.nq == 1 and jm.nv == 1:
            lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
            lo = lo if np.isfinite(lo) and lo > -1e10 else -np.pi
            hi = hi if np.isfinite(hi) and hi < 1e10 else np.pi
            direct[jm.idx_q] = rng.uniform(lo, hi)
        else:
            v[jm.idx_v:jm.idx_v + jm.nv] = rng.uniform(-np.pi, np.pi, jm.nv)
    q = pin.integrate(model, pin.neutral(model), v)
    for i, value in direct.items():
        q[i] = value
    return q


def _is_vector_space(model: pin.Model) -> bool:
    vector = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelPX", "JointModelPY", "JointModelPZ",
              "JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned")
    return model.nq == model.nv and all(model.joints[j].shortname() in vector for j in range(1, model.njoints))


def _frame_sort_key(name: str):
    return (0, int(name)) if name.isdigit() else (1 if name == "E" else 2, name)


def velocity_indices(model: pin.Model, joints) -> np.ndarray:
    """Velocity indices of the named joints, in order.

    Parameters
    ----------
    model : pinocchio.Model
    joints : iterable of str

    Returns
    -------
    numpy.ndarray of int
    """
    return np.array([model.joints[model.getJointId(n)].idx_v + k for n in joints
                     for k in range(model.joints[model.getJointId(n)].nv)], dtype=int)


def configuration_indices(model: pin.Model, joints) -> np.ndarray:
    """Configuration indices of the named joints, in order.

    Parameters
    ----------
    model : pinocchio.Model
    joints : iterable of str

    Returns
    -------
    numpy.ndarray of int
    """
    return np.array([model.joints[model.getJointId(n)].idx_q + k for n in joints
                     for k in range(model.joints[model.getJointId(n)].nq)], dtype=int)

"""The 6- and 7-DOF arms of example-robot-data (a data-only package: URDF, SRDF and meshes), by name.

The robots folder is found from the installed distribution's own file list
(``importlib.metadata``), and ``package://example-robot-data/...`` mesh paths resolve against
its ``share`` folder ([`package_dirs`][inertial_dr.robots.catalog.package_dirs], Pinocchio's ``package_dirs``).

The tool of each arm is its natural end-effector frame: the SRDF's ``<end_effector>`` link where
example-robot-data's SRDF names one (panda ``panda_hand_tcp``, kinova ``j2s6s200_end_effector``,
z1 ``gripperMover``), else the maker's flange frame (Universal Robots ``tool0``, the ROS-Industrial
tool flange; xArm ``link_eef``). The arm joints are the first ``dof`` actuated joints on the path
from the root to the tool; every other actuated joint (gripper fingers) is locked at its
neutral position when the arm loads.

Arms it ships and this catalog leaves out: ``so100``/``so101`` (5 arm joints and a gripper),
``talos_left_arm`` (a humanoid's arm without its first shoulder joint), and arms that are part
of a larger robot (baxter, tiago, pr2, b1-z1, anymal-kinova).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import metadata
from pathlib import Path

from inertial_dr.core.checks import check_choice
from inertial_dr.core.errors import ModelFileNotFoundError

DISTRIBUTION = "example-robot-data"


@dataclass(frozen=True)
class ArmEntry:
    """One arm: its files (relative to the robots folder), tool frame and number of arm joints.

    Parameters
    ----------
    name : str
        Catalog name.
    urdf : str
        URDF path, relative to [`robots_dir`][inertial_dr.robots.catalog.robots_dir].
    srdf : str or None
        SRDF path, relative to [`robots_dir`][inertial_dr.robots.catalog.robots_dir]; None where there is none.
    tool : str
        The tool frame (URDF link).
    dof : int
        Number of arm joints.
    """

    name: str
    urdf: str
    srdf: str | None
    tool: str
    dof: int


ARMS: dict[str, ArmEntry] = {e.name: e for e in (
    ArmEntry("ur3", "ur_description/urdf/ur3_robot.urdf", None, "tool0", 6),
    ArmEntry("ur5", "ur_description/urdf/ur5_robot.urdf", "ur_description/srdf/ur5.srdf", "tool0", 6),
    ArmEntry("ur10", "ur_description/urdf/ur10_robot.urdf", None, "tool0", 6),
    ArmEntry("panda", "panda_description/urdf/panda.urdf", "panda_description/srdf/panda.srdf", "panda_hand_tcp", 7),
    ArmEntry("kinova", "kinova_description/robots/kinova.urdf", "kinova_description/srdf/kinova.srdf",
             "j2s6s200_end_effector", 6),
    ArmEntry("z1", "z1_description/urdf/z1.urdf", "z1_description/srdf/z1.srdf", "gripperMover", 6),
    ArmEntry("xarm7", "xarm_description/urdf/xarm7.urdf", "xarm_description/srdf/xarm7.srdf", "link_eef", 7),
)}


@lru_cache(maxsize=1)
def share_dir() -> Path:
    """The installed distribution's ``share`` folder (it holds ``example-robot-data/robots``).

    Raises
    ------
    ModelFileNotFoundError
        example-robot-data is not installed, or ships no robots folder.
    """
    try:
        dist = metadata.distribution(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        raise ModelFileNotFoundError(f"{DISTRIBUTION} is not installed (pip install {DISTRIBUTION})") from None
    marker = "/example-robot-data/robots/"
    for f in dist.files or ():
        text = str(f).replace("\\", "/")
        if marker in text and text.endswith(".urdf"):
            return Path(str(dist.locate_file(text[: text.index(marker)])))
    raise ModelFileNotFoundError(f"{DISTRIBUTION} {dist.version} ships no example-robot-data/robots folder")


def robots_dir() -> Path:
    """The installed ``example-robot-data/robots`` folder.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ModelFileNotFoundError
        example-robot-data is not installed, or ships no robots folder.
    """
    return share_dir() / "example-robot-data" / "robots"


def package_dirs() -> list[str]:
    """Folders ``package://example-robot-data/...`` resolves against (Pinocchio's ``package_dirs``).

    Returns
    -------
    list of str

    Raises
    ------
    ModelFileNotFoundError
        example-robot-data is not installed, or ships no robots folder.
    """
    return [str(share_dir())]


def available_arms() -> tuple[str, ...]:
    """Names of the catalog's arms whose URDF is in the installed package, in catalog order.

    Returns
    -------
    tuple of str
        Empty when example-robot-data is not installed.
    """
    try:
        root = robots_dir()
    except ModelFileNotFoundError:
        return ()
    return tuple(name for name, e in ARMS.items() if (root / e.urdf).is_file())


def arm_entry(name: str) -> ArmEntry:
    """The catalog entry of an installed arm.

    Parameters
    ----------
    name : str

    Returns
    -------
    ArmEntry

    Raises
    ------
    ConfigurationError
        ``name`` is not one of [`available_arms`][inertial_dr.robots.catalog.available_arms].
    """
    return ARMS[check_choice(name, available_arms(), "arm")]


def arm_urdf(name: str) -> Path:
    """The URDF file of an arm.

    Parameters
    ----------
    name : str

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ConfigurationError
        ``name`` is not one of [`available_arms`][inertial_dr.robots.catalog.available_arms].
    """
    return robots_dir() / arm_entry(name).urdf


def arm_srdf(name: str) -> Path | None:
    """The SRDF file of an arm, or None where example-robot-data has none for it.

    Parameters
    ----------
    name : str

    Returns
    -------
    pathlib.Path or None

    Raises
    ------
    ConfigurationError
        ``name`` is not one of [`available_arms`][inertial_dr.robots.catalog.available_arms].
    """
    entry = arm_entry(name)
    return None if entry.srdf is None else robots_dir() / entry.srdf

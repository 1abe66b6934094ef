"""The parts of an SRDF file the toolkit reads: joint groups ``base`` and ``arm``, the ``tool``
end-effector link, and named configurations (``<group_state>``)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from inertial_dr.core.errors import ModelFileNotFoundError, URDFError
from inertial_dr.core.inputs import read_input_text


@dataclass(frozen=True)
class SemanticInfo:
    """What the toolkit reads from an SRDF.

    Parameters
    ----------
    groups : dict of str to tuple of str
        Joint names per group (``"base"``, ``"arm"``, ...).
    end_effector_link : str or None
        The first end-effector's parent link.
    states : dict of str to dict of str to float
        Named configurations: joint values (rad, m) per ``<group_state>``.
    """

    groups: dict[str, tuple[str, ...]] = field(default_factory=dict)
    end_effector_link: str | None = None
    states: dict[str, dict[str, float]] = field(default_factory=dict)


def read_srdf(path: str | Path) -> SemanticInfo:
    """Groups (by joint), the first end-effector's parent link, and group states of an SRDF.

    Parameters
    ----------
    path : str or pathlib.Path

    Returns
    -------
    SemanticInfo

    Raises
    ------
    URDFError
        Unreadable or malformed XML, or a group-state value that is not a number.
    """
    path = Path(path)
    text = read_input_text(path, "SRDF file", missing=ModelFileNotFoundError, error=URDFError)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise URDFError(f"{path} is not a readable SRDF file: {exc}") from None
    groups = {g.get("name"): tuple(j.get("name") for j in g.findall("joint")) for g in root.findall("group")}
    ee = root.find("end_effector")
    states = {}
    for s in root.findall("group_state"):
        try:
            states[s.get("name")] = {j.get("name"): float(j.get("value")) for j in s.findall("joint")}
        except (TypeError, ValueError):
            raise URDFError(f"{path}: group_state {s.get('name')!r} has a joint value that is not a number") from None
    return SemanticInfo(groups, None if ee is None else ee.get("parent_link"), states)

"""Physical consistency of a URDF, checked on its XML before Pinocchio reads it (Pinocchio and
urdfdom take a mass of ``nan`` as 0 and a negative mass or a lower limit above the upper one
without a word).

Rules, each refused with a [`URDFError`][inertial_dr.core.errors.URDFError] naming the link or joint:

* no numeric attribute is NaN (positions, axes, masses, inertias, limits, dynamics, shapes);
* a mass is finite and >= 0;
* the inertia of a link with mass > 0 is finite and positive semi-definite, and its principal
  moments obey the triangle inequality (each at most the sum of the other two). Semi-definite,
  not definite: a point mass (zero inertia) or a thin rod is the physical limit of a body and
  URDFs use it for sensor and flange links (e.g. TALOS's force-torque link);
* a link of mass 0 may still carry inertia about its own axes: the model of a link whose mass
  cannot be identified (AKB's PUMA link 1 has only Izz, the one parameter seen about a fixed
  vertical axis). Its inertia must be diagonal, as written in the file, and positive
  semi-definite; the triangle inequality does not apply to it;
* position limits are ordered (lower <= upper; either may be infinite); velocity and effort
  limits are >= 0.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from inertial_dr.core.errors import URDFError

#: Attributes that hold numbers (space-separated lists for xyz, rpy, size, scale).
NUMERIC_ATTRIBUTES = frozenset({
    "xyz", "rpy", "value", "ixx", "ixy", "ixz", "iyy", "iyz", "izz", "lower", "upper", "effort", "velocity",
    "damping", "friction", "radius", "length", "size", "scale", "multiplier", "offset", "rising", "falling",
    "soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity",
})
#: Slack for the semi-definite and triangle-inequality tests, relative to the trace plus an
#: absolute floor (kg*m^2), so inertias rounded to a few digits (rods, plates) pass.
INERTIA_RTOL = 1e-6
INERTIA_ATOL = 1e-12


def _numbers(text: str, what: str) -> list[float]:
    try:
        return [float(t) for t in text.split()]
    except ValueError:
        raise URDFError(f"{what} must be numeric, got {text!r}") from None


def _is_nan(token: str) -> bool:
    try:
        return math.isnan(float(token))
    except ValueError:  # not a number at all: the element's own check says so where it matters
        return False


def _check_no_nan(root: ET.Element, path: Path) -> None:
    for kind in ("link", "joint"):
        for element in root.findall(kind):
            for sub in element.iter():
                for attr, text in sub.attrib.items():
                    if attr in NUMERIC_ATTRIBUTES and any(_is_nan(t) for t in text.split()):
                        raise URDFError(f"{path}: {kind} {element.get('name')!r} has <{sub.tag} {attr}=\"{text}\">: "
                                        "NaN is not a number a model can use")


def _inertia_matrix(element: ET.Element, what: str) -> np.ndarray:
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    v = {k: _numbers(element.get(k, "0"), f"{what} <inertia {k}>")[0] for k in keys}
    return np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]], [v["ixz"], v["iyz"], v["izz"]]])


def _check_link(link: ET.Element, path: Path) -> None:
    inertial = link.find("inertial")
    if inertial is None:
        return
    what = f"{path}: link {link.get('name')!r}"
    mass_el = inertial.find("mass")
    mass = 0.0 if mass_el is None else _numbers(mass_el.get("value", "0"), f"{what} <mass value>")[0]
    if not math.isfinite(mass) or mass < 0:
        raise URDFError(f"{what} has mass {mass!r} kg: a mass must be finite and >= 0")
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        return
    I = _inertia_matrix(inertia_el, what)
    if not np.all(np.isfinite(I)):
        raise URDFError(f"{what} has a non-finite inertia {I.ravel().tolist()}")
    moments = np.linalg.eigvalsh(I)
    slack = INERTIA_RTOL * float(np.trace(np.abs(I))) + INERTIA_ATOL
    if mass == 0.0:
        if np.any(I - np.diag(np.diag(I)) != 0.0) or moments.min() < -slack:
            raise URDFError(f"{what} has mass 0 and inertia {I.ravel().tolist()}: a massless link may carry "
                            "only a diagonal, positive semi-definite inertia")
        return
    if moments.min() < -slack:
        raise URDFError(f"{what} has an inertia that is not positive semi-definite (principal moments "
                        f"{moments.tolist()} kg*m^2)")
    if moments[2] > moments[0] + moments[1] + slack:
        raise URDFError(f"{what} has principal moments {moments.tolist()} kg*m^2 that break the triangle "
                        "inequality (each must be at most the sum of the other two)")


def _check_joint(joint: ET.Element, path: Path) -> None:
    limit = joint.find("limit")
    if limit is None:
        return
    what = f"{path}: joint {joint.get('name')!r}"
    values = {k: _numbers(limit.get(k), f"{what} <limit {k}>")[0] for k in ("lower", "upper", "velocity", "effort")
              if limit.get(k) is not None}
    if "lower" in values and "upper" in values and values["lower"] > values["upper"]:
        raise URDFError(f"{what} has lower limit {values['lower']!r} above upper limit {values['upper']!r}")
    for key in ("velocity", "effort"):
        if values.get(key, 0.0) < 0:
            raise URDFError(f"{what} has a negative {key} limit {values[key]!r}: limits must be >= 0")


def check_physical_consistency(root: ET.Element, path: str | Path) -> None:
    """Refuse a URDF whose numbers are not a physical robot (see the module note).

    Parameters
    ----------
    root : xml.etree.ElementTree.Element
        The ``<robot>`` element.
    path : str or Path
        The file, for the messages.

    Raises
    ------
    URDFError
        Naming the first link or joint that breaks a rule, and the rule.
    """
    path = Path(path)
    _check_no_nan(root, path)
    for link in root.findall("link"):
        _check_link(link, path)
    for joint in root.findall("joint"):
        _check_joint(joint, path)

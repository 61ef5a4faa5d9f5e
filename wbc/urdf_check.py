"""The jumper's URDF checked as a whole robot before Pinocchio (urdfdom) reads it.

urdfdom zeroes the values it cannot parse (``mass="inf"``, ``iyy="nan"``) and accepts a chain
that is not the jumper's: such a file would load as another robot and run. Here every number
the models use is read and checked first, and each failure names the element and what was
expected (:class:`~wbc.exceptions.UrdfError`):

- the kinematic tree: the root link is ``foot``; each link is the child of one joint at most;
  the moving joints are exactly ankle (foot → shank), knee (shank → thigh), hip (thigh → trunk),
  revolute about +y; other joints are fixed (frames such as ``heel``);
- the sagittal plane: every joint origin at y = 0 with a rotation about y only (roll = yaw = 0),
  so the chain stays planar;
- the limits: ``lower <= upper``, ``effort > 0`` and ``velocity > 0``, all finite;
- the inertias: finite masses (>= 1e-6 kg for the four segments, >= 0 elsewhere) and inertia tensors
  that are symmetric positive definite (positive semidefinite for a massless link); every
  origin's ``xyz`` and ``rpy`` three finite numbers.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .exceptions import UrdfError

SEGMENTS = ("foot", "shank", "thigh", "trunk")
CHAIN = (("ankle", "foot", "shank"), ("knee", "shank", "thigh"), ("hip", "thigh", "trunk"))
MIN_SEGMENT_MASS = 1e-6
"""A segment's smallest mass [kg]: below, Pinocchio treats a body as massless (its COM is
lost: measured with 1e-139 kg), so the file would load as another robot."""
_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _number(path: Path, where: str, element, attribute: str, default: str | None = None) -> float:
    text = element.get(attribute, default) if element is not None else default
    if text is None:
        raise UrdfError(path, where, f"{attribute} missing")
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise UrdfError(path, where, f"{attribute}={text!r}, expected a finite number")
    return value


def _triple(path: Path, where: str, element, attribute: str) -> np.ndarray:
    text = element.get(attribute, "0 0 0") if element is not None else "0 0 0"
    parts = text.split()
    try:
        values = np.array([float(p) for p in parts])
    except ValueError:
        values = np.array([math.nan])
    if values.shape != (3,) or not np.all(np.isfinite(values)):
        raise UrdfError(path, where, f"{attribute}={text!r}, expected three finite numbers")
    return values


def _check_inertial(path: Path, name: str, link) -> None:
    inertial = link.find("inertial")
    where = f"<link name={name!r}><inertial>"
    if inertial is None:
        if name in SEGMENTS:
            raise UrdfError(path, where, "missing (a segment needs its mass and inertia)")
        return
    _triple(path, f"{where}<origin>", inertial.find("origin"), "xyz")
    _triple(path, f"{where}<origin>", inertial.find("origin"), "rpy")
    mass_el = inertial.find("mass")
    mass = _number(path, f"{where}<mass>", mass_el, "value")
    if name in SEGMENTS and not mass >= MIN_SEGMENT_MASS:
        raise UrdfError(
            path, f"{where}<mass>", f"value={mass}, expected a mass >= {MIN_SEGMENT_MASS} kg"
        )
    if mass < 0.0:
        raise UrdfError(path, f"{where}<mass>", f"value={mass}, expected a mass >= 0")
    tensor = inertial.find("inertia")
    if tensor is None:
        raise UrdfError(path, f"{where}<inertia>", "missing")
    xx, xy, xz, yy, yz, zz = (_number(path, f"{where}<inertia>", tensor, k, "0") for k in _INERTIA)
    matrix = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    eigenvalues = np.linalg.eigvalsh(matrix)
    positive = eigenvalues.min() > 0.0 if mass > 0.0 else eigenvalues.min() >= 0.0
    if not positive:
        expected = "positive definite" if mass > 0.0 else "positive semidefinite"
        shown = ", ".join(f"{x:.6g}" for x in eigenvalues.tolist())  # round(6) overflows at 1e303
        raise UrdfError(path, f"{where}<inertia>", f"eigenvalues [{shown}], expected {expected}")


def _check_joint(path: Path, name: str, joint, moving: bool) -> None:
    where = f"<joint name={name!r}>"
    origin = joint.find("origin")
    xyz = _triple(path, f"{where}<origin>", origin, "xyz")
    rpy = _triple(path, f"{where}<origin>", origin, "rpy")
    if abs(xyz[1]) > 1e-12 or abs(rpy[0]) > 1e-12 or abs(rpy[2]) > 1e-12:
        raise UrdfError(
            path,
            f"{where}<origin>",
            f"xyz={xyz.tolist()} rpy={rpy.tolist()}, expected y = 0 and a rotation about y only "
            "(roll = yaw = 0): the jumper is planar",
        )
    if not moving:
        return
    if joint.get("type") != "revolute":
        raise UrdfError(path, where, "must be type='revolute'")
    axis_el = joint.find("axis")
    axis = _triple(path, f"{where}<axis>", axis_el, "xyz")
    if axis_el is None or not np.allclose(axis, [0.0, 1.0, 0.0]):
        text = axis_el.get("xyz") if axis_el is not None else "(no axis: x)"
        raise UrdfError(path, f"{where}<axis>", f"xyz={text!r}, expected '0 1 0'")
    limit = joint.find("limit")
    if limit is None:
        raise UrdfError(path, f"{where}<limit>", "missing")
    lower = _number(path, f"{where}<limit>", limit, "lower")
    upper = _number(path, f"{where}<limit>", limit, "upper")
    if lower > upper:
        raise UrdfError(path, f"{where}<limit>", f"lower={lower} > upper={upper}")
    for attribute in ("effort", "velocity"):
        value = _number(path, f"{where}<limit>", limit, attribute)
        if not value > 0.0:
            raise UrdfError(path, f"{where}<limit>", f"{attribute}={value}, expected > 0")


def check_urdf(path: Path) -> None:
    """Validate the URDF as the jumper's robot (the module docstring), naming the element."""
    if not path.is_file():
        what = "is a folder, expected a URDF file" if path.is_dir() else "does not exist"
        raise UrdfError(path, "file", what)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise UrdfError(path, "XML", f"malformed ({exc})") from None
    if root.tag != "robot":
        raise UrdfError(path, f"<{root.tag}>", "root element must be <robot>")
    links = {link.get("name"): link for link in root.findall("link")}
    for name in (*SEGMENTS, "heel"):
        if name not in links:
            raise UrdfError(path, f"<link name={name!r}>", "missing (required by jumper)")
    joints = {}
    children: dict[str, str] = {}
    for joint in root.findall("joint"):
        name = joint.get("name")
        joints[name] = joint
        parent = joint.find("parent")
        child = joint.find("child")
        p = parent.get("link") if parent is not None else None
        c = child.get("link") if child is not None else None
        if p not in links or c not in links:
            raise UrdfError(path, f"<joint name={name!r}>", f"links {p!r} -> {c!r}: not both links")
        if c in children:
            raise UrdfError(
                path,
                f"<joint name={name!r}>",
                f"link {c!r} is already the child of {children[c]!r}",
            )
        children[c] = name
    roots = [name for name in links if name not in children]
    if roots != ["foot"]:
        raise UrdfError(path, "<robot>", f"root links {roots}, expected the one root 'foot'")
    moving = {n for n, j in joints.items() if j.get("type") != "fixed"}
    expected = {name for name, _, _ in CHAIN}
    if moving != expected:
        raise UrdfError(
            path, "<joint>", f"moving joints {sorted(moving)}, expected {sorted(expected)}"
        )
    for name, parent, child in CHAIN:
        joint = joints[name]
        got = (joint.find("parent").get("link"), joint.find("child").get("link"))
        if got != (parent, child):
            raise UrdfError(
                path,
                f"<joint name={name!r}>",
                f"links {got[0]} -> {got[1]}, expected {parent} -> {child}",
            )
    for name, joint in joints.items():
        _check_joint(path, name, joint, name in moving)
    for name, link in links.items():
        _check_inertial(path, name, link)

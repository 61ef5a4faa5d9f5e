"""The jumper's URDF checked as a whole robot, before Pinocchio (urdfdom) reads it and after.

urdfdom zeroes the values it cannot parse (``mass="inf"``, ``iyy="0.020 "``, ``"1e-320"``),
printing a line or not, and accepts a chain that is not the jumper's: such a file would load as
another robot and run. Python's ``float()`` reads more than urdfdom does (spaces, underscores,
non-ASCII digits), so the file is checked with urdfdom's spellings (:func:`parse_number`), and
then again on the numbers Pinocchio built (:func:`check_model`): what the models use. Each
failure names the element and what was expected (:class:`~wbc.exceptions.UrdfError`); whatever
urdfdom prints while parsing is an error too (:mod:`wbc.robot`).

- the kinematic tree: the root link is ``foot``; each link is the child of one joint at most;
  the moving joints are exactly ankle (foot → shank), knee (shank → thigh), hip (thigh → trunk),
  revolute about +y; other joints are fixed (frames such as ``heel``);
- the sagittal plane: every joint origin at y = 0 with a rotation about y only (roll = yaw = 0),
  so the chain stays planar;
- the limits: ``lower <= upper``, ``effort > 0`` and ``velocity > 0``, all finite;
- the inertias: finite masses (>= 1e-6 kg for the four segments, >= 0 elsewhere) and inertia tensors
  that are symmetric positive definite (positive semidefinite for a massless link) and physical
  (the principal moments satisfy the triangle inequality); every origin's ``xyz`` and ``rpy``
  three finite numbers;
- the numbers themselves: decimal ASCII as urdfdom reads them (``[+-]digits[.digits][e[+-]digits]``;
  no spaces inside a number, no ``inf``/``nan``, no subnormal that urdfdom reads as 0);
- the size: at most :data:`MAX_URDF_BYTES` and :data:`MAX_LINKS` links.
"""

from __future__ import annotations

import math
import re
import sys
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
MAX_URDF_BYTES = 8 << 20
"""The largest URDF read [bytes]: the jumper's is 6 kB; a larger file is not a four-link robot."""
MAX_LINKS = 1000
"""The most links a jumper URDF may have (four segments, the heel and any frames)."""

_SPELLING = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
"""A number as urdfdom reads it (``std::istream >> double`` that must end the text): ASCII
digits, one point, an exponent. Python's ``float()`` also takes spaces, ``_``, non-ASCII
digits, ``inf`` and ``nan``: urdfdom zeroes those."""

_SPELLED = "a finite number, in digits as urdfdom reads them (e.g. 0.02, -1.5e-3)"


def parse_number(text: str) -> float | None:
    """The number urdfdom reads from ``text``, or None where urdfdom does not read one.

    None also for a subnormal (below 2.2e-308 and not 0): urdfdom reads it as 0 and says
    nothing. An overflow (``1e400``) is ``inf``: not finite, refused by the caller.
    """
    if not isinstance(text, str) or _SPELLING.match(text) is None:
        return None
    value = float(text)
    if value != 0.0 and abs(value) < sys.float_info.min:
        return None
    return value


def _number(path: Path, where: str, element, attribute: str, default: str | None = None) -> float:
    text = element.get(attribute, default) if element is not None else default
    if text is None:
        raise UrdfError(path, where, f"{attribute} missing")
    value = parse_number(text)
    if value is None or not math.isfinite(value):
        raise UrdfError(path, where, f"{attribute}={text!r}, expected {_SPELLED}")
    return value


def _triple(path: Path, where: str, element, attribute: str) -> np.ndarray:
    text = element.get(attribute, "0 0 0") if element is not None else "0 0 0"
    parts = [part for part in text.split(" ") if part]  # urdfdom splits at spaces only
    values = [parse_number(part) for part in parts]
    if len(values) != 3 or any(v is None or not math.isfinite(v) for v in values):
        raise UrdfError(
            path, where, f"{attribute}={text!r}, expected three of {_SPELLED}, spaces between"
        )
    return np.array(values)


def _physical(path: Path, where: str, matrix: np.ndarray, massless: bool) -> None:
    """Raise UrdfError unless ``matrix`` is a rotational inertia a body can have.

    Finite, symmetric positive definite (semidefinite where ``massless``), and its principal
    moments satisfy the triangle inequality (each at most the sum of the two others).
    """
    if not np.all(np.isfinite(matrix)):
        raise UrdfError(path, where, f"{matrix.tolist()}: expected finite values")
    eigenvalues = np.linalg.eigvalsh((matrix + matrix.T) / 2)
    shown = ", ".join(f"{x:.6g}" for x in eigenvalues.tolist())  # round(6) overflows at 1e303
    positive = eigenvalues.min() >= 0.0 if massless else eigenvalues.min() > 0.0
    if not positive:
        expected = "positive semidefinite" if massless else "positive definite"
        raise UrdfError(path, where, f"eigenvalues [{shown}], expected {expected}")
    a, b, c = eigenvalues
    if c > (a + b) * (1 + 1e-9):  # sorted: the largest is the only one that can break it
        raise UrdfError(
            path,
            where,
            f"principal moments [{shown}], expected each <= the sum of the two others "
            "(the triangle inequality of a physical body)",
        )


def _check_inertial(path: Path, name: str | None, link) -> None:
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
    xx, xy, xz, yy, yz, zz = (_number(path, f"{where}<inertia>", tensor, k) for k in _INERTIA)
    matrix = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    _physical(path, f"{where}<inertia>", matrix, massless=mass == 0.0)


def _check_joint(path: Path, name: str | None, joint, moving: bool) -> None:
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


def read_urdf(path: Path) -> bytes:
    """The URDF's bytes, read once (at most :data:`MAX_URDF_BYTES`).

    Raises:
        UrdfError: not a regular file, too large, or unreadable.
    """
    if not path.is_file():
        if path.is_dir():
            what = "is a folder, expected a URDF file"
        elif path.exists():
            what = "is not a regular file (a pipe, a socket or a device), expected a URDF file"
        else:
            what = "does not exist"
        raise UrdfError(path, "file", what)
    try:
        with open(path, "rb") as handle:
            data = handle.read(MAX_URDF_BYTES + 1)
    except OSError as exc:
        raise UrdfError(path, "file", f"cannot be read ({exc.strerror or exc})") from None
    if len(data) > MAX_URDF_BYTES:
        raise UrdfError(
            path, "file", f"larger than {MAX_URDF_BYTES >> 20} MiB: expected the jumper's URDF"
        )
    return data


def check_urdf(path: Path, data: bytes | None = None) -> None:
    """Validate the URDF as the jumper's robot (the module docstring), naming the element.

    ``data``: the file's bytes where already read (:func:`read_urdf`); else they are read.
    """
    if data is None:
        data = read_urdf(path)
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise UrdfError(path, "XML", f"malformed ({exc})") from None
    if root.tag != "robot":
        raise UrdfError(path, f"<{root.tag}>", "root element must be <robot>")
    if len(root.findall("link")) > MAX_LINKS:
        raise UrdfError(path, "<robot>", f"more than {MAX_LINKS} links: expected the jumper's")
    # an element's name is None where it has no name attribute
    links = {link.get("name"): link for link in root.findall("link")}
    name: str | None
    for name in (*SEGMENTS, "heel"):
        if name not in links:
            raise UrdfError(path, f"<link name={name!r}>", "missing (required by jumper)")
    joints: dict[str | None, ET.Element] = {}
    children: dict[str | None, str | None] = {}
    for joint in root.findall("joint"):
        name = joint.get("name")
        joints[name] = joint
        parent_el = joint.find("parent")
        child_el = joint.find("child")
        p = parent_el.get("link") if parent_el is not None else None
        c = child_el.get("link") if child_el is not None else None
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
        # key=str: a joint without a name is None among the names
        listed = sorted(moving, key=str)
        raise UrdfError(path, "<joint>", f"moving joints {listed}, expected {sorted(expected)}")
    for name, parent, child in CHAIN:
        joint = joints[name]
        parent_el, child_el = joint.find("parent"), joint.find("child")
        if parent_el is None or child_el is None:  # only with a link without a name
            raise UrdfError(path, f"<joint name={name!r}>", "missing <parent> or <child>")
        got = (parent_el.get("link"), child_el.get("link"))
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


def check_model(path: Path, model, root_joints: int = 1) -> None:
    """Check the numbers Pinocchio built (what the simulation uses), naming the element.

    ``model``: the stance model of :mod:`wbc.robot` (the toe hinge, then ankle, knee, hip:
    ``root_joints`` joints before the ankle). Each segment's body (its link with the fixed
    links Pinocchio merged into it) has a finite mass >= :data:`MIN_SEGMENT_MASS`, a finite COM
    and a physical rotational inertia (:func:`_physical`); each joint's placement and every
    frame's are finite; each joint's limits are finite, ``lower <= upper``, effort and
    velocity > 0.
    """
    for segment, joint in zip(
        SEGMENTS, range(root_joints, root_joints + len(SEGMENTS)), strict=True
    ):
        where = f"<link name={segment!r}><inertial> (as Pinocchio built it)"
        body = model.inertias[joint]
        mass = float(body.mass)
        if not (math.isfinite(mass) and mass >= MIN_SEGMENT_MASS):
            raise UrdfError(path, where, f"mass {mass}, expected a mass >= {MIN_SEGMENT_MASS} kg")
        if not np.all(np.isfinite(body.lever)):
            raise UrdfError(path, where, f"COM {body.lever.tolist()}, expected finite values")
        _physical(path, where, np.array(body.inertia), massless=False)
    for joint in range(1, model.njoints):
        name = model.names[joint]
        placement = model.jointPlacements[joint]
        if not (
            np.all(np.isfinite(placement.translation)) and np.all(np.isfinite(placement.rotation))
        ):
            raise UrdfError(path, f"<joint name={name!r}><origin>", "expected finite values")
    for frame in model.frames:
        if not np.all(np.isfinite(frame.placement.homogeneous)):
            raise UrdfError(path, f"frame {frame.name!r}", "placement: expected finite values")
    for name, _, _ in CHAIN:
        joint = model.getJointId(name)
        q, v = model.joints[joint].idx_q, model.joints[joint].idx_v
        where = f"<joint name={name!r}><limit> (as Pinocchio built it)"
        lower, upper = float(model.lowerPositionLimit[q]), float(model.upperPositionLimit[q])
        effort, velocity = float(model.effortLimit[v]), float(model.velocityLimit[v])
        if not all(math.isfinite(x) for x in (lower, upper, effort, velocity)):
            raise UrdfError(
                path,
                where,
                f"lower={lower} upper={upper} effort={effort} velocity={velocity}, "
                "expected finite numbers",
            )
        if lower > upper:
            raise UrdfError(path, where, f"lower={lower} > upper={upper}")
        for attribute, value in (("effort", effort), ("velocity", velocity)):
            if not value > 0.0:
                raise UrdfError(path, where, f"{attribute}={value}, expected > 0")

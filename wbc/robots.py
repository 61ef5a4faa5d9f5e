"""Robots from the ``example-robot-data`` PyPI package (URDFs only; no Python loader needed)."""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

import pinocchio as pin

from .exceptions import InvalidInput, UrdfError

EXAMPLE_ROBOTS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", False),
    "panda": ("panda_description/urdf/panda.urdf", False),
    "solo12": ("solo_description/robots/solo12.urdf", True),
    "talos": ("talos_data/robots/talos_reduced.urdf", True),
    "g1": ("g1_description/urdf/g1_29dof_rev_1_0.urdf", True),
}
"""Name -> (path under the package's ``robots/`` folder, free-flyer base)."""


def example_robots_dir() -> Path:
    """Return the ``robots/`` folder of the installed ``example-robot-data`` package."""
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise UrdfError("example-robot-data", "package", "not installed") from None
    # locate_file is typed as returning a SimplePath: a pathlib.Path here, str() for its type
    path = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not path.is_dir():
        raise UrdfError(path, "robots folder", "not found in example-robot-data")
    return path


def load_example_robot(name: str) -> pin.Model:
    """Build the Pinocchio model of an example robot (free-flyer base where it has one).

    Raises:
        InvalidInput: unknown name (the valid names are listed).
    """
    if not isinstance(name, str) or name not in EXAMPLE_ROBOTS:
        raise InvalidInput("robot", name, f"one of {', '.join(sorted(EXAMPLE_ROBOTS))}")
    relative, floating = EXAMPLE_ROBOTS[name]
    path = example_robots_dir() / relative
    if floating:
        return pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    return pin.buildModelFromUrdf(str(path))

"""sim: hybrid simulation of the whole jump, its outputs and the CLI; ``sim.viz`` draws it."""

import logging as _logging
import sys as _sys
import types as _types

from wbc._deprecated import forwarder

from . import outputs, simulator
from .custom import TaskStack
from .exceptions import (
    InvalidParameter,
    OutputError,
    SimError,
    SweepError,
    UnknownChoice,
    UnreachableJump,
)
from .profiles import VerticalProfile
from .result import JumpResult
from .schema import COLUMNS, Phase, Status
from .simulator import JumpParameters, Simulator, largest_reachable_jump, simulate
from .sweeps import sweep
from .trajectory import load_trajectory

__version__ = "0.1.0"

_logging.getLogger("jumper").addHandler(_logging.NullHandler())  # the application's to show


_old = _types.ModuleType("sim.simulate", "Deprecated: renamed sim.simulator.")
_names = [name for name in vars(simulator) if not name.startswith("__")]
_old.__dict__["__getattr__"] = forwarder("sim.simulate", dict.fromkeys(_names, "sim.simulator"))
"""``sim.simulate`` the module, renamed ``sim.simulator``: ``import sim.simulate`` gave the
function of the same name. ``from sim.simulate import X`` still works for one release."""
_sys.modules.setdefault("sim.simulate", _old)

__all__ = [
    "COLUMNS",
    "InvalidParameter",
    "JumpParameters",
    "JumpResult",
    "OutputError",
    "Phase",
    "SimError",
    "Simulator",
    "Status",
    "SweepError",
    "TaskStack",
    "UnknownChoice",
    "UnreachableJump",
    "VerticalProfile",
    "__version__",
    "largest_reachable_jump",
    "load_trajectory",
    "outputs",
    "simulate",
    "sweep",
]

"""sim: hybrid simulation of the whole jump, its outputs and the CLI; ``sim.viz`` draws it."""

from . import outputs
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
from .simulate import JumpParameters, Simulator, largest_reachable_jump, simulate
from .sweeps import sweep
from .trajectory import load_trajectory

__version__ = "0.1.0"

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

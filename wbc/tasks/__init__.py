"""Tasks: each one linear equation ``A q̈ = b`` in the joint accelerations."""

from .base import Task, TaskRows
from .com import ComTask
from .coupling import CouplingTask
from .frame import FrameTask
from .joint import JointTask
from .momentum import AngularMomentumTask
from .posture import CoordinateTask, PostureTask
from .zmp import ZmpTask

__all__ = [
    "AngularMomentumTask",
    "ComTask",
    "CoordinateTask",
    "CouplingTask",
    "FrameTask",
    "JointTask",
    "PostureTask",
    "Task",
    "TaskRows",
    "ZmpTask",
]

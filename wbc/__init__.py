"""wbc: whole-body control on Pinocchio and ProxSuite.

The generic stack is here: tasks, limits, contacts, the two controllers, their results and
errors. The paper's closed forms and planar stance quantities are in ``wbc.paper``, the
paper's robot (its URDF and models) in ``wbc.jumper``.
"""

from . import jumper, paper
from ._compiled import compiled_available, compiled_import_error
from ._deprecated import forwarder
from .backends.rows import build_qp
from .contact_qp import ContactQPController, ContactQPResult
from .contacts import Contact, ContactState, LineContact, PointContact, SurfaceContact
from .exceptions import (
    CompiledBackendError,
    InfeasibleQP,
    InvalidInput,
    JumperError,
    LimitsInfeasible,
    OverdeterminedStack,
    QPError,
    QPNotConverged,
    SingularTaskMatrix,
    UnknownJoint,
    UnsupportedJoint,
    UrdfError,
    WbcError,
)
from .formulation import QPProblem, StackLayout, TaskEntry
from .limits import (
    CoordinateBarrier,
    CopLimit,
    ForceRampLimit,
    FrictionLimit,
    JointAccelerationLimit,
    JointRangeLimit,
    Limit,
    LimitRows,
    NormalForceLimit,
    SurfaceWrenchLimit,
    TorqueLimit,
)
from .qp import QPController, QPResult
from .solver import SolverSettings, SolveStatus
from .state import RobotState
from .tasks import (
    AngularMomentumTask,
    ComTask,
    CoordinateTask,
    CouplingTask,
    FrameTask,
    JointTask,
    PostureTask,
    Task,
    TaskRows,
    ZmpTask,
)

__version__ = "0.1.0"

__getattr__ = forwarder(
    "wbc",
    {name: "wbc.paper" for name in paper.__all__} | {name: "wbc.jumper" for name in jumper.__all__},
)
"""Names that were ``wbc.X`` until 0.1 and are now ``wbc.paper.X`` or ``wbc.jumper.X``."""

__all__ = [
    "jumper",
    "paper",
    "AngularMomentumTask",
    "build_qp",
    "compiled_available",
    "compiled_import_error",
    "CompiledBackendError",
    "ComTask",
    "Contact",
    "ContactQPController",
    "ContactQPResult",
    "ContactState",
    "CoordinateBarrier",
    "CoordinateTask",
    "CopLimit",
    "CouplingTask",
    "ForceRampLimit",
    "FrameTask",
    "FrictionLimit",
    "InfeasibleQP",
    "InvalidInput",
    "JointAccelerationLimit",
    "JointRangeLimit",
    "JointTask",
    "JumperError",
    "Limit",
    "LimitRows",
    "LimitsInfeasible",
    "LineContact",
    "NormalForceLimit",
    "OverdeterminedStack",
    "PointContact",
    "PostureTask",
    "QPController",
    "QPError",
    "QPNotConverged",
    "QPProblem",
    "QPResult",
    "RobotState",
    "SingularTaskMatrix",
    "SolverSettings",
    "SolveStatus",
    "StackLayout",
    "SurfaceContact",
    "SurfaceWrenchLimit",
    "Task",
    "TaskEntry",
    "TaskRows",
    "TorqueLimit",
    "UnknownJoint",
    "UnsupportedJoint",
    "UrdfError",
    "WbcError",
    "ZmpTask",
    "__version__",
]

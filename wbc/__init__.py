"""wbc: whole-body control of the human-inspired jumping robot (Pinocchio + ProxSuite)."""

from ._compiled import compiled_available, compiled_import_error
from .closed_form import (
    CONDITION_THRESHOLD,
    ClosedFormResult,
    com_control,
    com_zmp_control,
    zmp_control,
)
from .contact_qp import ContactQPController, ContactQPResult
from .contacts import ContactState, PointContact
from .dynamics import (
    GroundReaction,
    ground_reaction,
    stance_torques,
    zmp_from_centroidal,
    zmp_from_segments,
    zmp_from_toe_torque,
)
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
from .formulation import QPProblem, StackLayout, TaskEntry, build_qp
from .limits import (
    CoordinateBarrier,
    CopLimit,
    FrictionLimit,
    JointAccelerationLimit,
    JointRangeLimit,
    Limit,
    LimitRows,
    NormalForceLimit,
    TorqueLimit,
)
from .qp import QPController, QPResult
from .robot import (
    BodyScales,
    JumperModels,
    default_urdf_path,
    flight_to_stance,
    load_models,
    stance_to_flight,
)
from .solver import SolverSettings, SolveStatus
from .state import RobotState
from .tasks import ComTask, CoordinateTask, CouplingTask, PostureTask, Task, TaskRows, ZmpTask

__version__ = "0.1.0"

__all__ = [
    "BodyScales",
    "TorqueLimit",
    "NormalForceLimit",
    "JointRangeLimit",
    "CoordinateBarrier",
    "FrictionLimit",
    "CopLimit",
    "LimitsInfeasible",
    "PointContact",
    "ContactState",
    "ContactQPResult",
    "ContactQPController",
    "OverdeterminedStack",
    "CONDITION_THRESHOLD",
    "ClosedFormResult",
    "ComTask",
    "CompiledBackendError",
    "CouplingTask",
    "GroundReaction",
    "InfeasibleQP",
    "InvalidInput",
    "JointAccelerationLimit",
    "JumperError",
    "JumperModels",
    "Limit",
    "LimitRows",
    "PostureTask",
    "CoordinateTask",
    "QPController",
    "QPError",
    "QPNotConverged",
    "QPProblem",
    "QPResult",
    "RobotState",
    "SingularTaskMatrix",
    "SolveStatus",
    "SolverSettings",
    "StackLayout",
    "Task",
    "TaskEntry",
    "TaskRows",
    "UnknownJoint",
    "UnsupportedJoint",
    "UrdfError",
    "WbcError",
    "ZmpTask",
    "__version__",
    "build_qp",
    "com_control",
    "com_zmp_control",
    "compiled_available",
    "compiled_import_error",
    "default_urdf_path",
    "flight_to_stance",
    "ground_reaction",
    "load_models",
    "stance_to_flight",
    "stance_torques",
    "zmp_control",
    "zmp_from_centroidal",
    "zmp_from_segments",
    "zmp_from_toe_torque",
]

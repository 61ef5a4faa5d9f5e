"""What every backend of :class:`~wbc.QPController` implements, and the result it returns."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..exceptions import InfeasibleQP, InvalidInput, QPNotConverged
from ..formulation import QPProblem, StackLayout
from ..solver import SolverSettings, SolveStatus
from ..state import RobotState


@dataclass
class QPResult:
    """One QP solve.

    Attributes:
        qdd: joint accelerations [rad/s^2] (and base accelerations for floating models).
        tau: Eq. 18 torques ``H q̈ + C + g`` [N·m]; on the stance model ``tau[0]`` is the
            virtual toe torque.
        toe_torque: ``tau[0]`` [N·m].
        residuals: task name -> ``||A q̈ - b||`` (a read-only mapping, computed on first use).
        status: :class:`~wbc.solver.SolveStatus` ``SOLVED`` ("solved"), or ``LEAST_SQUARES``
            ("least_squares") where the hard tasks could only be met in the least-squares sense.
        iterations: ProxSuite iterations.
        solve_time_us: wall time of update + solve [µs].
    """

    qdd: np.ndarray
    tau: np.ndarray
    toe_torque: float
    residuals: Mapping[str, float] = field(default_factory=dict)
    status: SolveStatus = SolveStatus.SOLVED
    iterations: int = 0
    solve_time_us: float = 0.0


@dataclass(frozen=True)
class StackConfig:
    """What a backend is built from: the model, its layout, damping and solver settings.

    ``state`` is the controller's own :class:`~wbc.state.RobotState` (the Python backend
    updates it at each solve; the compiled one reads the constant rows from it once).
    """

    model: pin.Model
    state: RobotState
    layout: StackLayout
    damping: float
    settings: SolverSettings


def raise_for_status(status: SolveStatus, solver_status: str, iterations: int, residuals):
    """Raise the error of a failed solve (nothing for SOLVED and LEAST_SQUARES).

    Raises:
        QPNotConverged: the solver hit its iteration limit.
        InfeasibleQP: no answer, not even in the least-squares sense.
    """
    if status is SolveStatus.NOT_CONVERGED:
        raise QPNotConverged(solver_status, residuals, f"after {iterations} iterations")
    if status is SolveStatus.INFEASIBLE:
        raise InfeasibleQP(solver_status, residuals)


def check_model(state: RobotState, model: pin.Model) -> None:
    """Raise :class:`InvalidInput` when the state is of another model than the controller's."""
    if not isinstance(state, RobotState):
        raise InvalidInput("state", type(state).__name__, "a wbc.RobotState")
    if state.model is not model:
        raise InvalidInput("state.model", state.model.name, "the controller's model")


class Backend(ABC):
    """A backend solves the stack of a :class:`StackConfig`; QPController delegates to it."""

    name: str

    @abstractmethod
    def solve(self, q: np.ndarray, v: np.ndarray) -> QPResult:
        """Update the terms at ``(q, v)`` and solve."""

    @abstractmethod
    def solve_state(self, state: RobotState) -> QPResult:
        """Solve at an already updated state of the controller's model."""

    @abstractmethod
    def prepare(self, q: np.ndarray, v: np.ndarray):
        """Update the terms at ``(q, v)``; return (COM, COM velocity, centroidal momentum)."""

    @abstractmethod
    def solve_prepared(self) -> QPResult:
        """Solve at the state of the last :meth:`prepare`."""

    @property
    @abstractmethod
    def problem(self) -> QPProblem | None:
        """The QP of the last solve (None before the first)."""

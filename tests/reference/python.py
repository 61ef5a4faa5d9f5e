"""The pure-Python backend: numpy assembly (wbc.formulation) and ProxSuite's Python bindings.

The reference of the compiled backend and the extension point: any :class:`~wbc.tasks.Task`
and :class:`~wbc.limits.Limit` runs here.
"""

from __future__ import annotations

import numpy as np

from wbc.backends.base import Backend, QPResult, StackConfig, check_model, raise_for_status
from wbc.formulation import QPProblem, TaskResiduals
from wbc.solver import SolveStatus
from wbc.state import RobotState

from .assembly import StackAssembly
from .solver import ProxQPSolver

_SOLVED, _LEAST_SQUARES = SolveStatus.SOLVED, SolveStatus.LEAST_SQUARES


class PythonBackend(Backend):
    """The stack assembled in numpy and solved by :class:`~wbc.solver.ProxQPSolver`."""

    name = "python"

    def __init__(self, config: StackConfig):
        self.config = config
        self.model = config.model
        self.state = config.state
        layout = config.layout
        self.layout = layout
        self.solver = ProxQPSolver(self.model.nv, layout.n_eq, layout.n_in, config.settings)
        self.assembly: StackAssembly | None = None  # built at the first solve

    @property
    def problem(self) -> QPProblem | None:
        """The QP of the last solve (None before the first).

        The assembly's own buffers, overwritten by the next solve (copy them to keep them);
        the compiled backend's :attr:`problem` is a copy.
        """
        return None if self.assembly is None else self.assembly.problem

    def solve(self, q: np.ndarray, v: np.ndarray) -> QPResult:
        """Update the controller's state at ``(q, v)`` and solve."""
        return self.solve_state(self.state.update(q, v))

    def solve_state(self, state: RobotState) -> QPResult:
        """Assemble in place at the state, solve, check the hard rows, Eq. 18 torques."""
        if state.model is not self.model:
            check_model(state, self.model)
        asm = self.assembly
        if asm is None:
            asm = self.assembly = StackAssembly(self.layout, state, self.config.damping)
        h_changed, g_changed = asm.assemble(state)
        solver = self.solver
        status = solver.solve(asm.problem, h_changed, g_changed)
        x = solver.x
        r = asm.rows_A @ x
        r -= asm.rows_b
        residuals = TaskResiduals(r, self.layout.ranges)
        if status is _SOLVED:
            n_eq = self.layout.n_eq
            if n_eq and not solver.hard_rows_met(r[:n_eq].tolist(), asm.rows_b[:n_eq].tolist()):
                status = SolveStatus.LEAST_SQUARES
        elif status is not _LEAST_SQUARES:
            raise_for_status(status, solver.solver_status, solver.iterations, residuals)
        tau = state.mass_matrix @ x
        tau += state.bias
        return QPResult(
            x, tau, float(tau[0]), residuals, status, solver.iterations, solver.solve_time_us
        )

    def prepare(self, q: np.ndarray, v: np.ndarray):
        """Update the state; return its (COM, COM velocity, centroidal momentum) views."""
        state = self.state.update(q, v)
        return state.com, state.com_velocity, state.centroidal_momentum

    def solve_prepared(self) -> QPResult:
        """Solve at the state of the last :meth:`prepare` (neutral before one)."""
        return self.solve_state(self.state)

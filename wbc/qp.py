"""Task-space QP over the joint accelerations: :class:`QPController`, the front users call.

A stack of task entries (hard or soft), regularization tasks and limits becomes one QP
(:mod:`wbc.formulation`), solved by ProxSuite's dense ProxQP (:mod:`wbc.solver`, settings
defined once, warm-started, least-squares fallback, typed status), in the engine
(:mod:`wbc.backends`, C++). The controller validates its arguments, fixes the layout and the
settings at construction and delegates each solve to the engine.

With the paper's tasks hard and its coupling as the regularization the QP returns the closed
form's answer (Eq. 11, 14, 17); where the hard rows are rank-deficient and inconsistent (the
closed form is singular) it returns a least-squares answer and says so
(``status == "least_squares"``), with every task's residual.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any, cast

import numpy as np

from . import backends
from .backends.base import QPResult, StackConfig
from .backends.rows import build_qp
from .exceptions import InvalidInput, OverdeterminedStack
from .formulation import (
    QPProblem,
    StackLayout,
    TaskEntry,
    TaskResiduals,
    stack_arguments,
)
from .limits.base import Limit
from .solver import SolverSettings
from .state import RobotState
from .tasks.base import Task

__all__ = [
    "QPController",
    "QPProblem",
    "QPResult",
    "TaskEntry",
    "TaskResiduals",
    "build_qp",
]


_DELEGATED = ("solve", "solve_state", "prepare", "solve_prepared")


class QPController:
    """A task stack solved as one ProxSuite dense QP, built once and warm-started.

    Args:
        model: the Pinocchio model (the controller owns its own state and data).
        tasks: Tasks (hard) or :class:`TaskEntry` (hard or soft with a weight).
        regularization: tasks added with weight ``regularization_weight`` (the couplings).
        regularization_weight: ε > 0.
        damping: λ >= 0 added to the Hessian's diagonal (0: none, exact closed-form answer).
        eps_abs: ProxSuite's absolute tolerance (default: :class:`~wbc.solver.SolverSettings`'s,
            1e-11).
        max_iter: ProxSuite's iteration limit (default: SolverSettings's, 1000).
        limits: :class:`~wbc.limits.Limit` objects: hard inequality rows.

    The stack runs in the engine (``wbc._core``): the built-in tasks' and limits' rows are
    computed there; any other :class:`~wbc.Task` or :class:`~wbc.Limit` (a user's subclass)
    runs inside it, its rows taken from its ``rows(state)`` at each tick, :attr:`state` updated
    at the tick's ``(q, v)`` for it (without one, :meth:`solve` does not update :attr:`state`:
    the terms are computed in C++). The model is copied into the engine here: edit it (masses,
    gravity, armature) before building the controller. The engine takes any model of the
    joints Pinocchio's URDF parser makes (revolute, continuous, prismatic, about any axis;
    composites of them) and a free-flyer base.

    Attributes:
        n_eq: the hard tasks' rows.
        overdetermined: more hard rows than accelerations (``n_eq > model.nv``): the hard tasks
            can only be met where they agree (:class:`~wbc.exceptions.OverdeterminedStack`,
            warned once at construction).
        layout: the :class:`~wbc.formulation.StackLayout` (the order of the stacked rows).
        settings: the :class:`~wbc.solver.SolverSettings` of the solve.
    """

    def __init__(
        self,
        model,
        tasks: Sequence[Task | TaskEntry],
        regularization: Sequence[Task] = (),
        regularization_weight: float = 1e-2,
        damping: float = 0.0,
        eps_abs: float | None = None,
        max_iter: int | None = None,
        limits: Sequence[Limit] = (),
    ):
        self.entries, regularization, limits, w = stack_arguments(
            tasks,
            regularization,
            limits,
            regularization_weight=(regularization_weight, True),
            damping=(damping, False),
        )
        regularization_weight, damping = w["regularization_weight"], w["damping"]
        if not self.entries and not regularization:
            raise InvalidInput("tasks", tasks, "at least one task")
        # (an entry's priority is an int once built: TaskEntry.__post_init__ sets it)
        levels = {cast(int, e.priority) for e in self.entries}
        soft_levels = sorted({p for p in levels if p > 0})
        if len(soft_levels) > 1:  # never merged silently into one weighted level
            raise InvalidInput(
                "task priorities",
                soft_levels,
                "at most one level below the hard one in QPController "
                "(strict levels: wbc.ContactQPController)",
            )
        self.regularization = list(regularization)
        self.limits = list(limits)
        # fixed at construction (read-only properties below): the engine builds its
        # Hessian's constant part and their ProxSuite objects from them once
        self._regularization_weight = float(regularization_weight)
        self._damping = float(damping)
        given: dict[str, Any] = {"eps_abs": eps_abs, "max_iter": max_iter}
        self.settings = SolverSettings(**{k: v for k, v in given.items() if v is not None})
        self.state = RobotState(model)
        self.model = model
        tasks = [e.task for e in self.entries] + self.regularization
        for item in [*tasks, *self.limits]:  # rows that depend on the model (joints, frames)
            bind = getattr(item, "bind", None)
            if bind is not None:
                bind(self.state)
        self.layout = StackLayout(
            self.entries, self.regularization, self._regularization_weight, self.limits
        )
        self.n_eq = self.layout.n_eq
        self.overdetermined = self.n_eq > model.nv
        if self.overdetermined:
            hard = ", ".join(f"{e.task.name} ({e.task.dim})" for e in self.entries if e.hard)
            warnings.warn(
                OverdeterminedStack(
                    f"QPController: the hard tasks give {self.n_eq} rows for {model.nv} "
                    f"accelerations ({hard}): they can be met together only where they agree, "
                    "else the answer is their least-squares one (status least_squares, see the "
                    "residuals); make some of them soft (TaskEntry(task, hard=False))"
                ),
                stacklevel=2,
            )
        config = StackConfig(model, self.state, self.layout, self._damping, self.settings)
        self._config = config
        self._backend = backends.build(config)
        # each tick goes straight to the backend's method (one Python call less per solve),
        # unless a subclass overrides any of them (its override then sees every call)
        if all(getattr(type(self), n) is getattr(QPController, n) for n in _DELEGATED):
            for name in _DELEGATED:
                setattr(self, name, getattr(self._backend, name))

    @property
    def regularization_weight(self) -> float:
        """ε of the regularization tasks (read-only: set at construction)."""
        return self._regularization_weight

    @property
    def damping(self) -> float:
        """λ on the Hessian's diagonal (read-only: set at construction)."""
        return self._damping

    @property
    def eps_abs(self) -> float:
        """ProxSuite's absolute tolerance (read-only: set at construction)."""
        return self.settings.eps_abs

    @property
    def max_iter(self) -> int:
        """ProxSuite's iteration limit (read-only: set at construction)."""
        return self.settings.max_iter

    @property
    def problem(self) -> QPProblem | None:
        """The QP of the last solve (None before the first): H, g, A_hard, b_hard (C, l, u)."""
        return self._backend.problem

    def solve(self, q: np.ndarray, v: np.ndarray) -> QPResult:
        """Update the state at ``(q, v)``, solve the stack, return q̈ and the Eq. 18 torques.

        Raises:
            QPNotConverged: the solver hit its iteration limit.
            InfeasibleQP: no answer, not even in the least-squares sense.
            InvalidInput: a wrong shape or a non-finite entry in ``q`` or ``v``.
        """
        return self._backend.solve(q, v)

    def solve_state(self, state: RobotState) -> QPResult:
        """Solve the stack at an already updated state (the controller's own or a shared one).

        Raises:
            InvalidInput: the state is of another model.
        """
        return self._backend.solve_state(state)

    def prepare(self, q: np.ndarray, v: np.ndarray):
        """Update the terms at ``(q, v)``; return (COM, COM velocity, centroidal momentum).

        Then set the task references from them and call :meth:`solve_prepared`. With the
        engine the three are tuples computed in C++.
        """
        return self._backend.prepare(q, v)

    def solve_prepared(self) -> QPResult:
        """Solve the stack at the state of the last :meth:`prepare` (neutral before one)."""
        return self._backend.solve_prepared()

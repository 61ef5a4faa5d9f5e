"""A built-in task's rows at a Python state, computed by the engine: the task's one formula.

:class:`~wbc.ComTask`, :class:`~wbc.ZmpTask` and :class:`~wbc.PostureTask` hand their
``rows(state)`` here (a user's subclass that calls ``super().rows(state)``, the closed-form
landing's KKT system, the paper's closed forms): the task goes over to a one-task engine stack
(``wbc._core.Stack``, built once per task and model) whose ``task_rows(q, v, params)`` assembles
the rows the controllers' stacks use, at the state's ``(q, v)``, without a solve.
:func:`build_qp` assembles a stack's rows into the matrices of one QP, in new arrays.
"""

from __future__ import annotations

import dataclasses
import weakref
from collections.abc import Sequence

import numpy as np

from .. import _compiled
from ..exceptions import CompiledBackendError, InvalidInput
from ..formulation import QPProblem, StackLayout, TaskEntry, stack_arguments
from ..solver import SolverSettings, SolveStatus
from ..state import RobotState
from ..tasks.base import Task, TaskRows

_STACKS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""task -> (its model, its one-task stack, its parameters' gather)."""

_GROUPS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""first task -> {the list's shape: (its stack, each task's gather, the row ranges)}: nothing in
an entry refers to a task, so a controller's group goes with its tasks."""


def _shape(tasks, model) -> tuple:
    """What a group's stack is built from: each task's id, class and structure, the model."""
    return (
        id(model),
        *(
            (
                id(t),
                type(t),
                getattr(t, "axis", None),
                tuple(getattr(t, "joints", ())),
                getattr(t, "frame", None),
                getattr(t, "axes", None),
            )
            for t in tasks
        ),
    )


def engine_rows_of(tasks, state) -> list[TaskRows] | None:
    """Several tasks' rows at ``state`` from one engine call (one Pinocchio update for all).

    For a stack's rows at each tick (``build_qp``): the tasks must be built-ins exactly or
    constant; None otherwise (the caller then asks each task). The stack is built once per
    list of tasks and model.
    """
    tasks = list(tasks)
    if not tasks:
        return None
    groups = _GROUPS.get(tasks[0])
    if groups is None:
        groups = _GROUPS[tasks[0]] = {}
    key = _shape(tasks, state.model)
    entry = groups.get(key)
    if entry is None:
        entry = _group(tasks, state)
        if entry is None:
            return None
        groups[key] = entry
    stack, gathers, ranges = entry
    params: list[float] = []
    for k, get in gathers:
        params += get(tasks[k])
    A, b = stack.task_rows(state.q, state.v, params)
    return [TaskRows(A[i:j], b[i:j]) for i, j in ranges]


def _group(tasks, state):
    from .compiled import compiled_kind

    if not all(t.constant or compiled_kind(type(t)) is not None for t in tasks):
        return None
    layout = StackLayout([TaskEntry(t) for t in tasks], (), 1.0)
    stack, getters = _stack(layout, state)
    index = {id(t): k for k, t in enumerate(tasks)}
    gathers = [(index[id(task)], get) for get, task in getters]
    ranges, r = [], 0
    for t in tasks:
        ranges.append((r, r + t.dim))
        r += t.dim
    return stack, gathers, ranges


def engine_rows(task, state) -> TaskRows:
    """The rows ``A q̈ = b`` of the built-in ``task`` at ``state``'s ``(q, v)``, by the engine.

    Raises:
        CompiledBackendError: the engine is not built.
    """
    entry = _STACKS.get(task)
    if entry is None or entry[0] is not state.model:
        entry = _STACKS[task] = (state.model, *_build(task, state))
    _, stack, gather = entry
    params = list(gather(task)) if gather is not None else []
    A, b = stack.task_rows(state.q, state.v, params)
    return TaskRows(A, b)


def _build(task, state):
    from .compiled import built_in_kind

    layout = StackLayout([TaskEntry(task)], (), 1.0)
    stack, getters = _stack(layout, state, built_in_kind)
    gather = getters[0][0] if getters else None
    return stack, gather


def _stack(layout: StackLayout, state, kind_of=None):
    """An engine stack of the layout's tasks (all hard, in order), and their getters."""
    from .compiled import task_specs

    core = _compiled._core
    if core is None:
        raise CompiledBackendError("build of wbc._core", _compiled.IMPORT_ERROR)
    model = state.model
    specs, getters = task_specs(layout, state, model, kind_of)
    stack = core.Stack(
        model=_compiled.export_model(model),
        tasks=specs,
        n_eq=layout.n_eq,
        n_var=layout.n_var,
        damping=0.0,
        settings=core.SolverSettings(**dataclasses.asdict(SolverSettings())),
        limits=[],
        statuses={member.name: member for member in SolveStatus},
    )
    return stack, getters


def build_qp(
    state: RobotState,
    entries: Sequence[TaskEntry],
    regularization: Sequence[Task] = (),
    regularization_weight: float = 1e-2,
    damping: float = 0.0,
) -> QPProblem:
    """Assemble the QP of the task stack at the state into new arrays.

    The rows of built-ins come from one engine call (:func:`engine_rows_of`), a user's task's
    from its ``rows(state)``; soft entries and the regularization go into the cost, hard
    entries into the equalities (:mod:`wbc.formulation`'s conventions).
    """
    if not isinstance(state, RobotState):
        raise InvalidInput("state", type(state).__name__, "a wbc.RobotState")
    if not isinstance(entries, Sequence) or not all(isinstance(e, TaskEntry) for e in entries):
        raise InvalidInput("entries", entries, "a list of wbc.TaskEntry")
    entries, regularization, _, w = stack_arguments(
        list(entries),
        regularization,
        regularization_weight=(regularization_weight, False),
        damping=(damping, False),
    )
    regularization_weight, damping = w["regularization_weight"], w["damping"]
    nv = state.model.nv
    H = np.zeros((nv, nv))
    g = np.zeros(nv)
    hard_A = []
    hard_b = []
    tasks = [entry.task for entry in entries] + list(regularization)
    # built-ins: every row from one engine call (one Pinocchio update), else task by task
    rows = engine_rows_of(tasks, state) or [task.rows(state) for task in tasks]
    for entry, (A, b) in zip(entries, rows, strict=False):
        if entry.hard:
            hard_A.append(A)
            hard_b.append(b)
        else:
            H += entry.weight * (A.T @ A)
            g -= entry.weight * (A.T @ b)
    for A, b in rows[len(entries) :]:
        H += regularization_weight * (A.T @ A)
        g -= regularization_weight * (A.T @ b)
    if damping > 0.0:
        H[np.diag_indices(nv)] += damping
    A_eq = np.vstack(hard_A) if hard_A else np.zeros((0, nv))
    b_eq = np.concatenate(hard_b) if hard_b else np.zeros(0)
    return QPProblem(H, g, A_eq, b_eq)

"""A built-in task's rows at a Python state, computed by the engine: the task's one formula.

:class:`~wbc.ComTask`, :class:`~wbc.ZmpTask` and :class:`~wbc.PostureTask` hand their
``rows(state)`` here (a user's subclass that calls ``super().rows(state)``, the closed-form
landing's KKT system, the paper's closed forms): the task goes over to a one-task engine stack
(``wbc._core.Stack``, built once per task and model) whose ``task_rows(q, v, params)`` assembles
the rows the controllers' stacks use, at the state's ``(q, v)``, without a solve.
"""

from __future__ import annotations

import dataclasses
import weakref

from .. import _compiled
from ..formulation import StackLayout, TaskEntry
from ..solver import SolverSettings, SolveStatus
from ..tasks.base import TaskRows

_STACKS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""task -> (its model, its one-task stack, its parameters' gather)."""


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
    from .compiled import COMPILED_KINDS, task_specs

    def built_in_kind(t):  # a subclass's super().rows(): the built-in class it derives from
        return next(COMPILED_KINDS[c] for c in type(t).__mro__ if c in COMPILED_KINDS)

    model = state.model
    spec = _compiled.export_model(model)
    layout = StackLayout([TaskEntry(task)], (), 1.0)
    specs, getters = task_specs(layout, state, model, built_in_kind)
    stack = _compiled._core.Stack(
        model=spec,
        tasks=specs,
        n_eq=layout.n_eq,
        n_var=layout.n_var,
        damping=0.0,
        settings=_compiled._core.SolverSettings(**dataclasses.asdict(SolverSettings())),
        limits=[],
        statuses={member.name: member for member in SolveStatus},
    )
    gather = getters[0][0] if getters else None
    return stack, gather

"""The formulation: a stack of task entries as the matrices of one QP over the accelerations.

Problem (``x = q̈``)::

    minimize    1/2 x^T H x + g^T x
    subject to  A_hard x = b_hard,    l <= C x <= u

    H = sum_soft w_k A_k^T A_k + ε sum_reg A_r^T A_r + λ I,   g = -(sum_soft w_k A_k^T b_k + ...)

Hard tasks are equality constraints; soft tasks are weighted least squares; the posture
couplings of Eq. 9 / Eq. 15 enter as a regularization with a small weight ε. With the paper's
tasks hard and its coupling as the regularization, the hard rows and the coupling rows together
are exactly the square system the closed form inverts: the QP's minimum is the closed form's
answer (the coupling residual is zero there, whatever ε). Limits (:class:`wbc.limits.Limit`)
add the inequality rows ``l <= C x <= u``.

:class:`StackLayout` orders the rows once (hard, soft whose matrix varies, soft whose matrix is
constant); :class:`StackAssembly` fills them in place, into buffers it allocates once, at every
tick: tasks whose matrix is constant (:attr:`Task.constant_matrix`: the couplings, the posture
selection) enter the Hessian once, and the assembly says whether H and g can have changed (so
that the solver sends ProxSuite only what did). :func:`wbc.build_qp`
(:mod:`wbc.backends.rows`) assembles the same task rows (H, g, A, b; no limits) into new
arrays, in the order the entries are given: the reference tests and the closed-form landing
controller read.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .checks import at_least, names, positive, real
from .exceptions import InvalidInput
from .limits.base import Limit
from .tasks.base import Task


@dataclass(frozen=True)
class TaskEntry:
    """A task in the stack, at a priority level, with a weight within its level.

    ``priority`` 0 is the hard level (equality constraints, beside the limits); 1, 2, … are
    solved lexicographically by :class:`~wbc.ContactQPController` (no task at a level is traded
    for one at a lower level); within a level the weights decide. ``hard=True`` is priority 0
    and ``hard=False`` priority 1 (the soft tasks of a two-level stack); give either, or both
    when they agree. Both default: hard, priority 0.
    """

    task: Task
    hard: bool | None = None
    weight: float = 1.0
    priority: int | None = None

    def __post_init__(self):
        if not isinstance(self.task, Task):
            raise InvalidInput("task", self.task, "a wbc.tasks.Task")
        name = self.task.name
        label = f"weight of {name!r}"
        weight = real(label, self.weight, "a finite weight > 0")
        if weight <= 0.0:
            raise InvalidInput(label, weight, "a finite weight > 0")
        object.__setattr__(self, "weight", weight)
        hard, priority = self.hard, self.priority
        if hard is not None and not isinstance(hard, bool | np.bool_):
            raise InvalidInput(f"hard of {name!r}", hard, "True or False (or None: from priority)")
        if priority is not None:
            integer = isinstance(priority, int | np.integer) and not isinstance(priority, bool)
            if not integer or not 0 <= priority <= _PRIORITY_LIMIT:
                raise InvalidInput(
                    f"priority of {name!r}", priority, f"an integer in [0, {_PRIORITY_LIMIT}]"
                )
            priority = int(priority)
            if hard is not None and bool(hard) != (priority == 0):
                raise InvalidInput(
                    f"hard of {name!r}",
                    hard,
                    f"{priority == 0} at priority {priority} (priority 0 is the hard level)",
                )
            hard = priority == 0
        else:
            hard = True if hard is None else bool(hard)
            priority = 0 if hard else 1
        object.__setattr__(self, "hard", hard)
        object.__setattr__(self, "priority", priority)


@dataclass
class QPProblem:
    """The assembled QP (inspectable): ``min 1/2 x^T H x + g^T x  s.t.  A x = b, l <= C x <= u``.

    ``C``, ``l``, ``u`` are None when the stack has no limit.
    """

    H: np.ndarray
    g: np.ndarray
    A: np.ndarray
    b: np.ndarray
    C: np.ndarray | None = None
    l: np.ndarray | None = None  # noqa: E741 (the QP literature's name)
    u: np.ndarray | None = None


_PRIORITY_LIMIT = 2**31 - 1


def _sequence(name: str, value) -> list:
    """A list of the items of ``value`` (a list or tuple; None, a str or a mapping refused)."""
    if isinstance(value, str | bytes | Mapping) or not isinstance(value, Sequence):
        raise InvalidInput(name, value, "a list of them")
    return list(value)


def stack_arguments(
    tasks, regularization=(), limits=(), **weights
) -> tuple[list[TaskEntry], list[Task], list[Limit], dict[str, float]]:
    """The arguments of a task stack, checked once for every controller and :func:`build_qp`.

    ``tasks`` (wbc tasks or :class:`TaskEntry`), ``regularization`` (tasks) and ``limits``:
    lists; each task's and limit's name a non-empty string; ``weights``: name ->
    ``(value, strictly_positive)``, each a finite number (> 0, or >= 0).

    Raises:
        InvalidInput: naming the bad argument.
    """
    entries = [t if isinstance(t, TaskEntry) else TaskEntry(t) for t in _sequence("tasks", tasks)]
    regularization = _sequence("regularization", regularization)
    for task in regularization:
        if not isinstance(task, Task):
            raise InvalidInput("regularization", task, "wbc.tasks.Task objects")
    limits = _sequence("limits", limits)
    for limit in limits:
        if not isinstance(limit, Limit):
            raise InvalidInput("limits", limit, "wbc.limits.Limit objects")
    names("task", [e.task.name for e in entries] + [t.name for t in regularization])
    names("limit", [limit.name for limit in limits])
    checked = {}
    for label, (value, strict) in weights.items():
        expected = "a finite value > 0" if strict else "a finite value >= 0"
        checked[label] = (
            positive(label, value, expected) if strict else at_least(label, value, 0.0, expected)
        )
    return entries, regularization, limits, checked


@dataclass(frozen=True)
class StackItem:
    """One task of the layout: its weight (1 for hard ones), whether it is hard, and its place.

    ``origin`` is the task's place in the user's order (the entries, then the regularization).
    """

    task: Task
    weight: float
    hard: bool
    origin: int


class StackLayout:
    """The order of the stacked rows, fixed once: hard, soft varying, soft constant matrix.

    Args:
        entries: the task entries, in the user's order.
        regularization: tasks added with ``regularization_weight``.
        limits: :class:`~wbc.limits.Limit` objects (their inequality rows, in this order).

    Attributes:
        items: the :class:`StackItem` in row order.
        n_eq: rows of the hard tasks (the first rows).
        n_var: ``n_eq`` plus the rows of the soft tasks whose matrix varies (the next rows).
        n_rows: all task rows; n_in: the limits' rows.
        ranges: task name -> its (first, end) row, in the user's order; for a name used
            twice, the later task's rows.
    """

    def __init__(
        self,
        entries: Sequence[TaskEntry],
        regularization: Sequence[Task],
        regularization_weight: float,
        limits: Sequence[Limit] = (),
    ):
        n = len(entries)
        hard = [StackItem(e.task, 1.0, True, i) for i, e in enumerate(entries) if e.hard]
        soft = [StackItem(e.task, e.weight, False, i) for i, e in enumerate(entries) if not e.hard]
        soft += [
            StackItem(t, regularization_weight, False, n + j) for j, t in enumerate(regularization)
        ]
        varying = [item for item in soft if not item.task.constant_matrix]
        fixed = [item for item in soft if item.task.constant_matrix]
        self.items = tuple(hard + varying + fixed)
        self.n_eq = sum(item.task.dim for item in hard)
        self.n_var = self.n_eq + sum(item.task.dim for item in varying)
        self.n_rows = sum(item.task.dim for item in self.items)
        self.g_varies = any(not item.task.constant for item in soft)
        self.limits = tuple(limits)
        self.n_in = sum(limit.dim for limit in self.limits)
        rows = {}
        r = 0
        for item in self.items:
            rows[item.origin] = (r, r + item.task.dim)
            r += item.task.dim
        self.ranges = {}
        for item in sorted(self.items, key=lambda i: i.origin):
            self.ranges[item.task.name] = rows[item.origin]


class TaskResiduals(Mapping):
    """Task name -> ``||A q̈ - b||``, computed from the stacked residual on first access."""

    def __init__(self, residual: np.ndarray, ranges: dict[str, tuple[int, int]]):
        self._residual = residual
        self._ranges = ranges
        self._values: dict[str, float] | None = None

    def _dict(self) -> dict[str, float]:
        if self._values is None:
            r = self._residual.tolist()
            self._values = {
                name: math.sqrt(sum(v * v for v in r[a:b])) for name, (a, b) in self._ranges.items()
            }
        return self._values

    @property
    def stacked(self) -> np.ndarray:
        """The stacked residual ``A q̈ - b`` of every task row, in layout order."""
        return self._residual

    @property
    def ranges(self) -> dict[str, tuple[int, int]]:
        """Task name -> its rows ``(start, stop)`` in :attr:`stacked`."""
        return self._ranges

    def __getitem__(self, name: str) -> float:
        return self._dict()[name]

    def __iter__(self):
        return iter(self._ranges)

    def __len__(self) -> int:
        return len(self._ranges)

    def __repr__(self) -> str:
        return repr(self._dict())

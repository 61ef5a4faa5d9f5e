"""The reference of strict priorities: the shortcut, then the levels by :class:`HierarchicalQP`.

The engine's is :mod:`wbc.backends.contact_strict` (the levels in C++); this one solves them in
Python on the reference backend, an independent second computation for the tests.

The method (as the engine's):

A stack with two or more levels below the hard one (priorities ``0 < p_1 < … < p_K``) is solved
in two steps:

1. **The shortcut**: stage 0 alone (one KKT solve) of the stack's one QP with every level above
   the last as hard rows and the last level (with the regularization and the damping) as the
   objective, on the controller's backend (compiled where it can be). Where it answers, no limit
   is active and every level above the last is met exactly (zero is the least a least-squares
   level can reach), and the last level is at its minimum over the points that meet them: the
   lexicographic optimum, no level traded. No conflict, no extra cost. (Stage 1 is not tried:
   where the levels above the last cannot all be met, its infeasible first stage ran ProxSuite
   to the iteration limit, 0.3 s a tick.)
2. **The levels**, where the shortcut has no answer: the dynamics' unactuated rows and the
   contact rows as the equalities, the limits as the inequalities, then each level in turn at its
   least-squares optimum: :class:`~wbc.hqp.HierarchicalQP` on the Python backend,
   ``ContactStack::solve_levels`` (the same method, for levels of equality tasks) in C++ on the
   compiled one.

The result's :attr:`~wbc.ContactQPResult.levels` says how each level ended.
"""

from __future__ import annotations

import numpy as np

from wbc.backends.contact_base import (
    ContactQPResult,
    ContactStackConfig,
    LevelSolution,
    infeasible_what,
)
from wbc.exceptions import InfeasibleQP, LimitsInfeasible
from wbc.formulation import TaskEntry
from wbc.solver import SolveStatus

from .contact_python import ContactPythonBackend
from .hqp import HierarchicalQP, HierarchyLevel


def shortcut_entries(entries: list[TaskEntry]) -> list[TaskEntry]:
    """The shortcut's stack: every level above the last hard, the last soft (its weights)."""
    last = max(e.priority for e in entries)
    return [TaskEntry(e.task, hard=e.priority < last, weight=e.weight) for e in entries]


class StrictStack:
    """The two steps of the module docstring, for one controller.

    Args:
        backend: the reference backend, built on the shortcut's stack.
        config: its config.
        entries: the user's entries (with their priorities), in the layout's origin order.
        unactuated: the controller's unactuated joints (None: the root joint).
        damping, force_reg: the last level's extra terms (rows ``I`` on q̈ and on f).
    """

    def __init__(
        self, backend, config: ContactStackConfig, entries, unactuated, damping, force_reg
    ):
        self.backend = backend
        self.entries = list(entries)
        self.priorities = sorted({e.priority for e in self.entries})
        if not isinstance(backend, ContactPythonBackend):
            raise TypeError("the reference's levels run on the reference backend")
        backend.direct_only = True  # where stage 0 has no answer, the levels
        self.python = backend
        py = self.python
        nv, n = config.model.nv, py.n_x
        self.nv, self.n = nv, n
        self.hqp = HierarchicalQP(n, config.settings)
        self._what = infeasible_what(py.limits, py.contacts)
        # each level's rows of the assembly's stacked task rows (regularization: the last level)
        layout = py.layout
        last = self.priorities[-1]
        n_entries = len(self.entries)
        per_level: dict[int, list] = {p: [] for p in self.priorities}
        names: dict[int, list] = {p: [] for p in self.priorities}
        for item in layout.items:
            a, b = layout_rows(layout, item)
            if item.origin < n_entries:
                entry = self.entries[item.origin]
                p, w = entry.priority, entry.weight
            else:
                p, w = last, item.weight
            per_level[p].append((a, b, w))
            names[p].append(item.task.name)
        self._levels = []
        for p in self.priorities:
            rows = np.concatenate([np.arange(a, b) for a, b, _ in per_level[p]]).astype(int)
            w = np.concatenate([np.full(b - a, w) for a, b, w in per_level[p]])
            self._levels.append((p, rows, w, tuple(names[p])))
        self._A = np.zeros((layout.n_rows, n))
        extra_rows, extra_w = [], []  # the damping and the force regularization: rows I
        if damping > 0.0:
            extra_rows.append(np.eye(nv, n))
            extra_w.append(np.full(nv, damping))
        if force_reg > 0.0 and n > nv:
            extra_rows.append(np.eye(n - nv, n, nv))
            extra_w.append(np.full(n - nv, force_reg))
        self._extra = (np.vstack(extra_rows), np.concatenate(extra_w)) if extra_rows else None
        # the shortcut's levels report: task name ranges per level
        self._ranges = [(p, names_, w) for p, _, w, names_ in self._levels]
        settings = config.settings
        self._tol = settings.hard_residual_factor * settings.eps_abs

    def finish_shortcut(self, res: ContactQPResult) -> ContactQPResult:
        """The shortcut's answer (status SOLVED) with its levels' report.

        The levels above the last are met (the shortcut's hard rows, checked); the last is at
        its least-squares optimum over them, met where its residual is within the tolerance.
        """
        stacked = res.residuals.stacked
        levels = []
        last = self.priorities[-1]
        for p, rows, _, names in self._levels:
            r = float(np.linalg.norm(stacked[rows]))
            met = p != last or r <= self._tol
            status = SolveStatus.SOLVED if met else SolveStatus.LEAST_SQUARES
            levels.append(LevelSolution(r, 0.0, met, status, 0, p, names))
        res.levels = tuple(levels)
        return res

    def solve_levels(self) -> ContactQPResult:
        """The levels one after another at the reference backend's state (of the shortcut)."""
        py = self.python
        state = py.state
        asm = py._tasks
        A = self._A
        A[:, : self.nv] = asm.rows_A
        b_all = asm.rows_b
        levels = []
        last = self.priorities[-1]
        for p, rows, w, _ in self._levels:
            Ak, bk, wk = A[rows], b_all[rows], w
            if p == last and self._extra is not None:
                E_rows, E_w = self._extra
                Ak = np.vstack([Ak, E_rows])
                bk = np.concatenate([bk, np.zeros(E_rows.shape[0])])
                wk = np.concatenate([wk, E_w])
            levels.append(HierarchyLevel(Ak, bk, wk))
        prob = py.problem
        n_task = py.layout.n_eq
        try:
            sol = self.hqp.solve(levels, prob.A[n_task:], prob.b[n_task:], prob.C, prob.l, prob.u)
        except InfeasibleQP as exc:
            raise LimitsInfeasible(self._what, exc.status) from None
        reports = []
        for (p, rows, _, names), lv in zip(self._levels, sol.levels, strict=True):
            if p == last and self._extra is not None:  # the level's tasks, without the damping
                lv.residual = float(np.linalg.norm(A[rows] @ sol.x - b_all[rows]))
            lv.priority, lv.tasks = p, names
            reports.append(lv)
        above = reports[:-1]
        status = SolveStatus.SOLVED if all(lv.met for lv in above) else SolveStatus.LEAST_SQUARES
        iterations = sum(lv.iterations for lv in reports)
        res = py._result(state, sol.x, status, iterations, sol.solve_time_us)
        res.levels = tuple(reports)
        return res


def layout_rows(layout, item) -> tuple[int, int]:
    """The rows ``(start, stop)`` of one layout item in the stacked task rows."""
    r = 0
    for other in layout.items:
        if other is item:
            return r, r + item.task.dim
        r += other.task.dim
    raise KeyError(item.task.name)

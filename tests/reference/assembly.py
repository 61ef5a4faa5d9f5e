"""The reference backends' assembly of a stack's QP in numpy (the engine's is ``TaskBlock``)."""

from __future__ import annotations

import numpy as np

from wbc.formulation import QPProblem, StackLayout
from wbc.state import RobotState

from .rows import reference_limit_rows, reference_rows


class StackAssembly:
    """The layout's QP, assembled in place at each tick into buffers allocated once.

    Every task's rows are stacked in layout order with their weights; :attr:`problem` holds H,
    g and views of the hard rows (and the limits' C, l, u). Constant rows are filled once, at
    construction, from the state given there.
    """

    def __init__(self, layout: StackLayout, state: RobotState, damping: float = 0.0):
        nv = state.model.nv
        self.layout = layout
        n_rows, n_eq, n_var = layout.n_rows, layout.n_eq, layout.n_var
        self.rows_A = rows_A = np.zeros((n_rows, nv))
        self.rows_b = rows_b = np.zeros(n_rows)
        weights = np.zeros(n_rows)
        self.fill = []  # (task, A view, b view, whether A varies)
        r = 0
        for item in layout.items:
            task, k = item.task, item.task.dim
            A, b = reference_rows(task, state)
            rows_A[r : r + k] = A
            rows_b[r : r + k] = b
            weights[r : r + k] = item.weight
            if not task.constant:
                self.fill.append(
                    (task, rows_A[r : r + k], rows_b[r : r + k], not task.constant_matrix)
                )
            r += k
        self.neg_weights = -weights[n_eq:]
        self.H_fixed = np.zeros((nv, nv))
        if damping > 0.0:
            self.H_fixed[np.diag_indices(nv)] = damping
        Af = rows_A[n_var:]
        self.H_fixed += Af.T @ (weights[n_var:, None] * Af)
        C = lo = up = None
        if layout.n_in:
            C, lo, up = np.zeros((layout.n_in, nv)), np.zeros(layout.n_in), np.zeros(layout.n_in)
        self.problem = QPProblem(self.H_fixed.copy(), np.zeros(nv), rows_A[:n_eq], rows_b[:n_eq])
        self.problem.C, self.problem.l, self.problem.u = C, lo, up
        self._limit_views = []  # (limit, its rows of C, l, u)
        r = 0
        for limit in layout.limits:
            k = limit.dim
            self._limit_views.append((limit, C[r : r + k], lo[r : r + k], up[r : r + k]))
            r += k
        # views and scratch arrays for the in-place products of assemble()
        self._S_var = rows_A[n_eq:n_var]
        self._w_var = weights[n_eq:n_var, None].copy()
        self._WS = np.zeros((n_var - n_eq, nv))
        self._H_var = np.zeros((nv, nv))
        self._A_soft_T = rows_A[n_eq:].T
        self._b_soft = rows_b[n_eq:]
        self._wb = np.zeros(n_rows - n_eq)
        self._assembled = False

    def assemble(self, state: RobotState) -> tuple[bool, bool]:
        """Fill the buffers at the state; return whether H and g changed."""
        for task, A_out, b_out, fill_A in self.fill:
            A, b = reference_rows(task, state)
            if fill_A:
                A_out[:] = A
            b_out[:] = b  # constant matrix: only b can change
        layout, problem = self.layout, self.problem
        h_changed = layout.n_var > layout.n_eq
        if h_changed:  # H = H_fixed + S^T W S over the soft rows whose matrix varies
            np.multiply(self._S_var, self._w_var, out=self._WS)
            np.matmul(self._S_var.T, self._WS, out=self._H_var)
            np.add(self.H_fixed, self._H_var, out=problem.H)
        if layout.g_varies:  # g = -A_soft^T W b_soft
            np.multiply(self.neg_weights, self._b_soft, out=self._wb)
            np.matmul(self._A_soft_T, self._wb, out=problem.g)
        first = not self._assembled
        if first:
            # g holds the constant terms too: compute it once even if it never varies
            np.matmul(self._A_soft_T, self.neg_weights * self._b_soft, out=problem.g)
            self._assembled = True
        for limit, C, lo, up in self._limit_views:
            if first or not limit.constant:
                C[:], lo[:], up[:] = reference_limit_rows(limit, state)
        return h_changed, layout.g_varies

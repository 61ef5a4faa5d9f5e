"""Strict priorities: a hierarchical QP solved level by level (the sequential method).

Levels ``1, 2, …, K`` are solved lexicographically under the constraints::

    E x = e,   gl <= G x <= gu                              (level 0: dynamics, contacts, limits)

    level k:   minimize   1/2 sum_i w_i (A_i x - b_i)^2 + 1/2 sum_j c_j s_j^2
               subject to l_j <= C_j x - s_j <= u_j          (its inequality tasks, slacks s)
                          and every level above at its optimum

No task at a level is ever traded for one at a lower level; within a level the weights decide.
A level's optimum fixes what the levels below may still move (Kanoun et al. 2011, Escande et
al. 2014): its equality rows ``A_k x`` (the least-squares residual is unique, so the optimal
set is ``{x : A_k x = A_k x_k*}``) and its inequality rows' slacks (``s_k*`` is unique:
``l + s* <= C_k x <= u + s*``).

The equalities are eliminated rather than stacked: the points left are ``x = x_p + Z z`` with
``Z`` an orthonormal basis of the null space of every equality so far (from an SVD, with a
relative rank tolerance :data:`RANK_TOLERANCE`), so the rows a level fixes are never redundant
with those above (redundant equality rows are what makes ProxSuite's infeasibility verdicts
unreliable, :mod:`wbc.backends.contact_python`). A level then is a small QP over ``z`` (and its
slacks) with the inequality rows only:

- without inequality tasks, its least-squares minimizer over the affine set comes from the same
  SVD; where it meets every inequality row (to ``eps_abs``) it is the level's answer (no
  inequality is active: the convex level's constrained optimum is the unconstrained one) and
  no QP is solved;
- otherwise ProxSuite solves it: one dense QP object per level and null-space dimension, built
  at its first use and warm-started from then on.

A level whose tasks cannot all be met is reported (status ``least_squares``, its residual) and
the levels below are still solved over what it leaves free.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from wbc.backends.contact_base import LevelSolution
from wbc.exceptions import InfeasibleQP, InvalidInput
from wbc.formulation import QPProblem
from wbc.solver import SolverSettings, SolveStatus

from .hqp_faces import POLISH_ACTIVE, RANK_TOLERANCE, null_split, polish
from .solver import ProxQPSolver

__all__ = ["RANK_TOLERANCE", "HierarchicalQP", "HierarchyLevel", "HierarchySolution"]


@dataclass
class HierarchyLevel:
    """One level's tasks: equality rows and inequality rows, either part empty (None).

    Equality rows ``A x ≈ b`` with weights ``w``; inequality rows ``l <= C x <= u`` with
    weights ``c`` on their slacks (weights default to 1).
    """

    A: np.ndarray | None = None
    b: np.ndarray | None = None
    w: np.ndarray | None = None
    C: np.ndarray | None = None
    l: np.ndarray | None = None  # noqa: E741 (the QP literature's name)
    u: np.ndarray | None = None
    c: np.ndarray | None = None


@dataclass
class HierarchySolution:
    """The hierarchy's answer ``x`` and one :class:`LevelSolution` per level."""

    x: np.ndarray
    levels: list[LevelSolution] = field(default_factory=list)
    solve_time_us: float = 0.0


def _column(name: str, value, m: int) -> np.ndarray:
    if value is None:
        return np.ones(m)
    a = np.asarray(value, dtype=float).reshape(-1)
    if a.shape != (m,) or not (np.all(np.isfinite(a)) and np.all(a > 0.0)):
        raise InvalidInput(name, value, f"{m} finite weights > 0")
    return a


LEVEL_EPS_ABS = 1e-9
"""ProxSuite's ``eps_abs`` in the levels' QPs (at the least; the answer is then polished, below).
A level's QP is flat along what it leaves to the levels below (a COM height row over three free
directions) and its rows are large (torques: bounds of 1e2-1e4). Measured on 30 such QPs of the
jumper's push-off at 60 % effort, cold-started: at 1e-11 ProxSuite did not converge on 7 (1.5
million inner iterations, 7 s), at 1e-10 on 2, at 1e-9 all in at most 15 iterations (0.1 ms),
with the objective values of daqp to 1e-11."""

FEASIBLE_EPS_PRIMAL_INF = 1e-14
"""ProxSuite's ``eps_primal_inf`` in a level's QP known to be feasible (the levels above met
the rows): at the contact QP's 1e-8 it called 2 of 16 random such QPs infeasible."""

WIDEN = (LEVEL_EPS_ABS, POLISH_ACTIVE)
"""The margins (times ``max(1, |bound|)``) a level's QP widens its rows' bounds by: ProxSuite's
tolerance first, then, where ProxSuite found no point, :data:`POLISH_ACTIVE`. The levels above
can pin the point to a vertex, a feasible set 1e-9 wide, which ProxSuite's infeasibility test
(``eps_primal_inf`` 1e-8) calls empty (measured: 2 of 16 random hierarchies). The polish then
puts the active rows back on their bounds exactly."""


class HierarchicalQP:
    """The sequential hierarchical QP over ``n`` variables (the module docstring).

    Args:
        n: the number of variables.
        settings: ProxSuite's settings for the levels' QPs (:class:`~wbc.SolverSettings`);
            ``eps_abs`` is also the tolerance of the inequality checks, and
            ``hard_residual_factor * eps_abs`` that of a level being met and of the
            equality constraints' consistency.
    """

    def __init__(self, n: int, settings: SolverSettings | None = None):
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise InvalidInput("n", n, "an integer >= 1")
        self.n = int(n)
        self.settings = settings = settings or SolverSettings()
        self._qp_settings = settings
        if settings.eps_abs < LEVEL_EPS_ABS:
            self._qp_settings = dataclasses.replace(settings, eps_abs=LEVEL_EPS_ABS)
        # a level below one whose point met the rows has a feasible QP (that point, z = 0):
        # ProxSuite's infeasibility test is then only rounding, and is made too fine to fire
        self._feasible_settings = dataclasses.replace(
            self._qp_settings, eps_primal_inf=FEASIBLE_EPS_PRIMAL_INF
        )
        self._solvers: dict[tuple, tuple[ProxQPSolver, ProxQPSolver]] = {}

    def _solver_pair(self, key: tuple, n: int, n_in: int):
        pair = self._solvers.get(key)
        if pair is None:
            s = self._feasible_settings if key[-1] else self._qp_settings
            # ProxSuite's own rho, mu_eq, mu_in first: on these flat problems the settings' tiny
            # proximal step (rho 1e-9) took 10-1000 times more iterations (the same 20 QPs)
            # (then the settings', then ProxSuite's own with its Ruiz equilibration)
            pair = tuple(
                ProxQPSolver(n, 0, n_in, s, fallback=False, tuned=t, precondition=pre)
                for t, pre in ((False, False), (True, False), (False, True))
            )
            self._solvers[key] = pair
        return pair

    def solve(
        self,
        levels: Sequence[HierarchyLevel],
        E: np.ndarray | None = None,
        e: np.ndarray | None = None,
        G: np.ndarray | None = None,
        gl: np.ndarray | None = None,
        gu: np.ndarray | None = None,
    ) -> HierarchySolution:
        """Solve the levels in order under ``E x = e`` and ``gl <= G x <= gu``.

        Raises:
            InfeasibleQP: the constraints have no common point (the equalities are inconsistent,
                or a level's QP finds no point within the inequality rows).
            InvalidInput: a row block of the wrong width.
        """
        start = time.perf_counter()
        n, s = self.n, self.settings
        tol = s.hard_residual_factor * s.eps_abs
        x = np.zeros(n)
        Z = np.eye(n)
        if E is not None and E.shape[0]:
            E = self._rows("E", E)
            e = np.asarray(e, dtype=float)
            Ur, sr, Vr, Vn = null_split(E)
            x = Vr @ ((Ur.T @ e) / sr)
            if not np.abs(E @ x - e).max() <= tol * max(1.0, float(np.abs(e).max())):
                raise InfeasibleQP("infeasible", {}, "the equality constraints are inconsistent")
            Z = Vn
        # the inequality rows so far, over x: the constraints', then each inequality level's
        D: list[np.ndarray] = []
        lo: list[np.ndarray] = []
        up: list[np.ndarray] = []
        if G is not None and G.shape[0]:
            D.append(self._rows("G", G))
            lo.append(np.asarray(gl, dtype=float))
            up.append(np.asarray(gu, dtype=float))
        out = HierarchySolution(x)
        self._feasible = False  # whether the point meets the inequality rows (to rounding)
        for k, level in enumerate(levels):
            x, Z, result = self._level(k, level, x, Z, D, lo, up, tol)
            out.levels.append(result)
        out.x = x
        for level, result in zip(levels, out.levels, strict=True):  # at the final answer
            if level.A is not None and level.A.shape[0]:
                result.residual = float(np.linalg.norm(level.A @ x - level.b))
        out.solve_time_us = (time.perf_counter() - start) * 1e6
        return out

    def _rows(self, name: str, M) -> np.ndarray:
        M = np.asarray(M, dtype=float)
        if M.ndim != 2 or M.shape[1] != self.n:
            raise InvalidInput(f"{name} shape", M.shape, f"(rows, {self.n})")
        return M

    def _level(self, k, level, x, Z, D, lo, up, tol):
        """One level: its answer, the null space it leaves, and its report."""
        s = self.settings
        d = Z.shape[1]
        has_eq = level.A is not None and level.A.shape[0] > 0
        has_in = level.C is not None and level.C.shape[0] > 0
        if has_eq:
            A = self._rows(f"level {k} A", level.A)
            b = np.asarray(level.b, dtype=float)
            sw = np.sqrt(_column(f"level {k} weights", level.w, A.shape[0]))
            M = (A @ Z) * sw[:, None]
            r0 = (A @ x - b) * sw
            m_scale = float(np.linalg.norm(A * sw[:, None]))  # before the projection
        else:
            M, r0 = np.zeros((0, d)), np.zeros(0)
            m_scale = 0.0
        if has_in:
            C = self._rows(f"level {k} C", level.C)
            cl = np.asarray(level.l, dtype=float)
            cu = np.asarray(level.u, dtype=float)
            cw = _column(f"level {k} slack weights", level.c, C.shape[0])
        p = C.shape[0] if has_in else 0
        split = null_split(M, m_scale) if M.shape[0] and d else None
        if split is not None:
            Ur, sr, Vr, Vn = split
            z = -(Vr @ ((Ur.T @ r0) / sr))  # the least-squares minimizer over the affine set
        else:
            z = np.zeros(d)
            Vn = np.eye(d)
        iterations = 0
        slack = np.zeros(p)
        point = x + Z @ z
        rows = [*D, C] if has_in else D
        rlo = [*lo, cl] if has_in else lo
        rup = [*up, cu] if has_in else up
        if rows and d + p and not self._within(rows, rlo, rup, point):
            # an inequality is active: the level's QP over (z, slacks), the rows over x mapped
            DZ = np.vstack([R @ Z for R in rows])
            Dx = np.concatenate([R @ x for R in rows])
            # the bounds widened by ProxSuite's tolerance: the point the levels above left meets
            # them to rounding only, and where they pin it (no room left) ProxSuite's
            # infeasibility test would otherwise decide on that rounding
            # (and where the point misses a row of the levels above by its rounding, by that)
            lo0, up0 = np.concatenate(rlo) - Dx, np.concatenate(rup) - Dx
            n_d = lo0.size - p  # the rows of the constraints and the levels above
            m = d + p
            H = np.zeros((m, m))
            g = np.zeros(m)
            H[:d, :d] = M.T @ M
            g[:d] = M.T @ r0
            Cm = np.zeros((DZ.shape[0], m))
            Cm[:, :d] = DZ
            if p:
                H[d:, d:] = np.diag(cw)
                Cm[-p:, d:] = -np.eye(p)
            scale_lo = np.maximum(1.0, np.abs(lo0 + Dx))
            scale_up = np.maximum(1.0, np.abs(up0 + Dx))
            cws = cw if p else np.zeros(0)
            scales = (  # the objective's and the rows' sizes before the projection
                float(np.sqrt(m_scale**2 + cws.sum())),
                float(np.sqrt(sum(np.linalg.norm(R) ** 2 for R in rows) + p)),
            )
            eps = self._qp_settings.eps_abs
            w_here = None
            if self._feasible:  # first, the face of the rows the point is at (often the answer)
                here = np.zeros(m)
                if p:  # the least slacks at z = 0
                    y = Cm[-p:, :d] @ np.zeros(d)
                    here[d:] = y - np.clip(y, lo0[-p:], up0[-p:])
                w_here, certified = polish(M, r0, cws, Cm, lo0, up0, here, None, eps, scales)
                if not certified:
                    w_here = None
            solvers = self._solver_pair((k, d, Cm.shape[0], self._feasible), m, Cm.shape[0])
            for margin in WIDEN if w_here is None else ():
                lo_z, up_z = lo0 - margin * scale_lo, up0 + margin * scale_up
                if self._feasible:  # (the first point, x_p from the equalities, need not be)
                    with np.errstate(invalid="ignore"):
                        lo_z[:n_d] = np.minimum(lo_z[:n_d], 0.0)
                        up_z[:n_d] = np.maximum(up_z[:n_d], 0.0)
                qp = QPProblem(H, g, np.zeros((0, m)), np.zeros(0), Cm, lo_z, up_z)
                solved = False
                for solver in solvers:
                    if solver.solve(qp) is SolveStatus.SOLVED:
                        solved = True
                        break
                if solved:
                    break
            else:
                if w_here is None:
                    raise InfeasibleQP(
                        "infeasible",
                        {},
                        f"level {k} found no point within the inequality rows "
                        f"({solver.solver_status})",
                    )
            if w_here is not None:
                w, iterations = w_here, 0
            else:
                iterations = solver.iterations
                w, _ = polish(M, r0, cws, Cm, lo0, up0, solver.x, solver.last_duals(), eps, scales)
            z, slack = w[:d], w[d:]
            point = x + Z @ z
        self._feasible = self._feasible or bool(rows)
        if has_in:  # what the levels below may still do with these rows: s* fixed
            shift = slack
            margin = s.eps_abs * np.maximum(1.0, np.abs(np.concatenate([cl, cu])))
            D.append(C)
            lo.append(cl + shift - margin[:p])
            up.append(cu + shift + margin[p:])
        residual = float(np.linalg.norm(M @ z + r0)) if has_eq else 0.0
        b_scale = max(1.0, float(np.abs(level.b).max())) if has_eq else 1.0
        slack_norm = float(np.linalg.norm(slack))
        met = residual <= tol * b_scale and slack_norm <= tol
        status = SolveStatus.SOLVED if met else SolveStatus.LEAST_SQUARES
        result = LevelSolution(residual, slack_norm, met, status, iterations)
        return point, Z @ Vn, result

    def _within(self, rows, lo, up, x) -> bool:
        eps = self._qp_settings.eps_abs
        for R, a, b in zip(rows, lo, up, strict=True):
            y = R @ x
            with np.errstate(invalid="ignore"):
                if np.any(y < a - eps * np.maximum(1.0, np.abs(a))):
                    return False
                if np.any(y > b + eps * np.maximum(1.0, np.abs(b))):
                    return False
        return True

"""The Python ProxSuite wrapper of the reference backends (the engine's is ``configure_qp`` in C++).

Main and least-squares fallback QPs built once and warm-started, with the one
:class:`wbc.SolverSettings` and the same :class:`wbc.SolveStatus` verdicts as the engine.
"""

from __future__ import annotations

import math
import time

import numpy as np
import proxsuite

from wbc.solver import SolverSettings, SolveStatus

DUALITY_GAP_REL = 1e-9
"""The reference's main QPs stop only where ProxSuite's duality gap closes, besides the primal
and dual residuals: on the residuals alone ProxSuite called "solved" a point of the contact QP
7e-4 N inside a torque bound whose multiplier was 16 (complementarity not met, the objective
1.2e-2 above the optimum), depending on where its workspace lay in memory, and the reference's
answer differed between processes (``tests/test_certify.py``). Relative, for large asks: a
target of 1e12 makes the gap's terms ~1e24. Not in the least-squares fallback, whose
inconsistent rows leave a gap. The engine keeps the residuals alone: with the gap checked,
its warm-started first stages ran 1000-1500 iterations before "primal infeasible" on some
ticks, 20 times slower (``docs/tolerances.md``)."""

CHECK_DUALITY_GAP = True
"""Whether the main QPs check the gap (:data:`DUALITY_GAP_REL`); False: the residuals alone, as
the engine's do (tests/test_certify.py sets it so to test the engine's retry of an answer no
face certifies, which the reference shares)."""


def proxsuite_qp(
    n: int,
    n_eq: int,
    n_in: int = 0,
    settings: SolverSettings | None = None,
    fallback=False,
    tuned: bool = True,
):
    """A ProxSuite dense QP (``n`` variables, ``n_eq`` equalities, ``n_in`` inequalities).

    ``fallback``: ProxSuite's ``primal_infeasibility_solving`` with its default rho and mu_eq
    (the least-squares answer of an inconsistent hard stack); otherwise the settings' rho,
    mu_eq and mu_in, unless ``tuned`` is False (ProxSuite's defaults, whose infeasibility
    verdicts are the reliable ones: see :mod:`wbc.backends.contact_python`).
    """
    settings = SolverSettings() if settings is None else settings
    qp = proxsuite.proxqp.dense.QP(n, n_eq, n_in)
    qp.settings.eps_abs = settings.eps_abs
    qp.settings.eps_rel = settings.eps_rel
    qp.settings.max_iter = int(settings.max_iter)
    qp.settings.verbose = False
    qp.settings.eps_dual_inf = settings.eps_dual_inf
    qp.settings.eps_primal_inf = settings.eps_primal_inf
    qp.settings.primal_infeasibility_solving = fallback
    # the reference's own choice, as an oracle: a main QP's "solved" also closes ProxSuite's
    # duality gap (eps_duality_gap_abs 1e-4 + DUALITY_GAP_REL times its largest term)
    qp.settings.check_duality_gap = CHECK_DUALITY_GAP and not fallback
    qp.settings.eps_duality_gap_rel = DUALITY_GAP_REL
    if tuned and not fallback:
        qp.settings.default_rho = settings.rho
        qp.settings.default_mu_eq = settings.mu_eq
        qp.settings.default_mu_in = settings.mu_in
    return qp


_SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
_CLOSEST = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE
_MAX_ITER = proxsuite.proxqp.QPSolverOutput.PROXQP_MAX_ITER_REACHED
_WARM = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
_STATUS_SOLVED = SolveStatus.SOLVED


class ProxQPSolver:
    """A main and a fallback ProxSuite QP for problems of one size, each built once.

    Args:
        n: number of variables; n_eq, n_in: equality and inequality rows.
        settings: :class:`SolverSettings`.
        fallback: False: no least-squares fallback (a failed main solve is ``INFEASIBLE`` or
            ``NOT_CONVERGED``, for a caller with its own second stage).
        precondition: ProxSuite's Ruiz equilibration, computed at the first solve (False:
            none).
        tuned: False: ProxSuite's default rho, mu_eq, mu_in instead of the settings'.
    """

    def __init__(
        self,
        n: int,
        n_eq: int,
        n_in: int = 0,
        settings: SolverSettings | None = None,
        fallback: bool = True,
        tuned: bool = True,
        precondition: bool = True,
    ):
        self.n, self.n_eq, self.n_in = int(n), int(n_eq), int(n_in)
        self.fallback, self.tuned, self.precondition = fallback, tuned, precondition
        self.settings = settings or SolverSettings()
        self._qp = None  # built at the first solve
        self._qp_fallback = None
        self.x = np.zeros(self.n)  # the last solve's answer, iterations, time, raw status
        self.iterations = 0
        self.solve_time_us = 0.0
        self._raw = None
        self._zero = np.zeros(self.n)  # x · 0 is NaN iff x has a NaN or an infinity
        self._hard_tolerance = self.settings.hard_residual_factor * self.settings.eps_abs

    def _first(self, fallback: bool, problem):
        """Build the main or the fallback QP, solve it once, warm-start it from then on."""
        qp = proxsuite_qp(self.n, self.n_eq, self.n_in, self.settings, fallback, self.tuned)
        p = problem
        qp.init(p.H, p.g, p.A, p.b, p.C, p.l, p.u, compute_preconditioner=self.precondition)
        qp.solve()
        # warm start only once a previous result exists (ProxSuite 0.8 crashes otherwise)
        qp.settings.initial_guess = _WARM
        if fallback:
            self._qp_fallback = qp
        else:
            self._qp = qp
        return qp

    def solve(self, problem, h_changed: bool = True, g_changed: bool = True) -> SolveStatus:
        """Solve ``problem`` (a :class:`~wbc.formulation.QPProblem` of this size).

        Returns the status, ``SOLVED``, ``LEAST_SQUARES`` (the fallback answered),
        ``NOT_CONVERGED`` or ``INFEASIBLE``; the answer and the rest are attributes until the
        next solve (no object per solve): :attr:`x` (a new array), :attr:`iterations`,
        :attr:`solve_time_us`, :attr:`solver_status`. The hard-residual check that can demote
        ``SOLVED`` to ``LEAST_SQUARES`` is :meth:`hard_rows_met`, done by the caller, which
        has the residuals. ProxSuite is sent H and g only where they changed (None keeps its
        copy).
        """
        start = time.perf_counter()
        qp = self._qp
        if qp is None:
            qp = self._first(False, problem)
        else:
            H = problem.H if h_changed else None
            g = problem.g if g_changed else None
            qp.update(H, g, problem.A, problem.b, problem.C, problem.l, problem.u)
            qp.solve()
        raw = qp.results.info.status
        status = _STATUS_SOLVED
        if raw != _SOLVED and self.fallback:
            # the main QP's own iterate failed: it must not warm-start the next solve
            self._qp = None
            qp = self._qp_fallback
            if qp is None:
                qp = self._first(True, problem)
            else:
                qp.update(
                    problem.H, problem.g, problem.A, problem.b, problem.C, problem.l, problem.u
                )
                qp.solve()
            raw = qp.results.info.status
            status = SolveStatus.LEAST_SQUARES
        self.solve_time_us = (time.perf_counter() - start) * 1e6
        results = qp.results
        self.x = x = results.x.copy()
        self.iterations = results.info.iter
        self._raw = raw
        if (raw != _SOLVED and raw != _CLOSEST) or not math.isfinite(x.dot(self._zero)):
            status = SolveStatus.NOT_CONVERGED if raw == _MAX_ITER else SolveStatus.INFEASIBLE
            self.reset()
        return status

    def reset(self) -> None:
        """Forget both ProxSuite objects: the next solve builds them again, cold.

        Done after every failed solve, so that a failed answer (a NaN, or the iterate where the
        iteration limit stopped) is never the next solve's warm start: one bad reference or
        state does not fail every later solve. The main QP alone is dropped whenever its own
        solve fails and the fallback answers (an inconsistent hard stack): once the stack is
        consistent again, the main QP starts cold and solves it, instead of warm-starting from
        its failed iterate.
        """
        self._qp = self._qp_fallback = None

    def last_duals(self) -> np.ndarray | None:
        """The inequality multipliers ``z`` of the last solve (None after a failed one).

        ProxSuite's sign: ``z_i > 0`` where row i is at its upper bound, ``< 0`` at its lower.
        """
        qp = self._qp if self._qp is not None else self._qp_fallback
        return None if qp is None or self.n_in == 0 else qp.results.z.copy()

    @property
    def solver_status(self) -> str:
        """ProxSuite's own status of the last solve (e.g. ``PROXQP_SOLVED``)."""
        return str(self._raw).rsplit(".", 1)[-1]

    def hard_rows_met(self, hard_residual: list[float], hard_b: list[float]) -> bool:
        """True when the hard rows are met: ``|r|_inf <= factor eps_abs max(1, |b|_inf)``.

        Python floats: for a few rows they are cheaper than numpy reductions.
        """
        if not hard_residual:
            return True
        b_max = max(1.0, max(map(abs, hard_b)))
        return max(map(abs, hard_residual)) <= self._hard_tolerance * b_max

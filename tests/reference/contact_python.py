"""The pure-Python backend of :class:`~wbc.ContactQPController`: numpy and ProxSuite's bindings.

The reference of the compiled one and the extension point (any task, any limit). Both QPs are
ProxSuite dense objects built once and warm-started; each tick assembles the matrices in place:

- stage 0: the equality-constrained optimum by one KKT solve, the answer where it meets every
  limit (:class:`~wbc.backends.contact_base.EqualityStage`: no limit is active there);
- stage 1: the hard tasks, the dynamics' unactuated rows and the contact rows as equalities,
  the limits as inequalities, the soft tasks and the regularization in the objective;
- stage 2, when stage 1 has no answer (or its equalities are not met to the tolerance): the
  hard tasks in the objective with weight ``hard_weight``; when that fails too,
  :class:`~wbc.LimitsInfeasible`. Its objective is divided by ``hard_weight``
  (``H / w + A_tᵀ A_t``, ``g / w - A_tᵀ b_t``: the same minimizer), so that the hard rows
  weigh 1 and the rest 1 / w: with ``w`` in the Hessian ProxSuite's proximal steps are tiny
  against it and it stalled (measured: a knee pressed against its range with the torques
  limited, primal residual 0.5 after 1000 iterations, where quadprog and daqp solve it); scaled,
  it solves in 5-10 iterations to the first stage's tolerance.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import scipy.linalg

from wbc.backends.base import Backend
from wbc.backends.contact_base import (
    PIVOT_RATIO_MIN,
    ContactQPResult,
    ContactStackConfig,
    at_bound,
    first_stage_settings,
    infeasible_what,
    retry_settings,
)
from wbc.contacts import ContactState
from wbc.exceptions import InvalidInput, LimitsInfeasible
from wbc.formulation import QPProblem, TaskResiduals
from wbc.solver import SolveStatus

from .assembly import StackAssembly
from .certify import certified_face
from .hqp_faces import null_split
from .rows import reference_limit_rows
from .solver import ProxQPSolver


class EqualityStage:
    """Stage 0 of the contact QP: the equality-constrained optimum, by one KKT solve.

    The QP is convex, so where the minimizer of the objective under the equality rows alone
    (hard tasks, dynamics, contacts) already meets every limit row, it is the minimizer of the
    whole QP: no limit is active and none needs ProxSuite. That point solves the KKT system
    ``[[H, Aᵀ], [A, 0]] (x, ν) = (-g, b)`` (one LU factorization with partial pivoting: LAPACK's
    here, Eigen's in C++). It is the answer when the system is regular (its pivots,
    :data:`PIVOT_RATIO_MIN`), the point is certified as ProxSuite's own answers are, by its
    residuals (the equality rows ``|A x - b|_inf`` and the stationarity
    ``|H x + g + Aᵀ ν|_inf`` within ``hard_residual_factor * eps_abs``, times ``max(1, |b|_inf)``
    and ``max(1, |g|_inf)``), and every limit row holds to ``eps_abs`` (times
    ``max(1, |bound|)``). Otherwise (a singular system, a limit that would be violated) the
    ProxSuite stages run as before. Active-set solvers start the
    same way (the unconstrained optimum, then the violated rows): TSID's eiquadprog, daqp.
    """

    def __init__(self, n: int, n_eq: int, eps_abs: float, hard_tolerance: float):
        self.n = n
        self.K = np.zeros((n + n_eq, n + n_eq))
        self.rhs = np.zeros(n + n_eq)
        self.eps_abs = eps_abs
        self.hard_tolerance = hard_tolerance

    def solve(self, H, g, A, b, C, lo, up) -> np.ndarray | None:
        """The QP's answer x where stage 0 finds it, else None (then ProxSuite)."""
        n, K, rhs, tol = self.n, self.K, self.rhs, self.hard_tolerance
        K[:n, :n] = H
        K[:n, n:] = A.T
        K[n:, :n] = A
        np.negative(g, out=rhs[:n])
        rhs[n:] = b
        with warnings.catch_warnings():  # an exactly zero pivot: refused below, not a warning
            warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
            lu = scipy.linalg.lu_factor(K, check_finite=False)
        pivots = np.abs(np.diagonal(lu[0]))
        if not pivots.min() >= PIVOT_RATIO_MIN * pivots.max():  # also NaN
            return None
        z = scipy.linalg.lu_solve(lu, rhs, check_finite=False)
        x, nu = z[:n], z[n:]
        stationarity = float(np.abs(H @ x + g + A.T @ nu).max(initial=0.0))
        if not stationarity <= tol * max(1.0, float(np.abs(g).max(initial=0.0))):
            return None  # also NaN
        if b.size and not float(np.abs(A @ x - b).max()) <= tol * max(1.0, float(np.abs(b).max())):
            return None
        if C is not None and C.shape[0]:
            y = C @ x
            eps = self.eps_abs  # an open side (inf) stays open
            below = y < lo - eps * np.maximum(1.0, np.abs(lo))
            above = y > up + eps * np.maximum(1.0, np.abs(up))
            if below.any() or above.any():
                return None
        return x


class ContactPythonBackend(Backend):
    """The inverse-dynamics QP assembled in numpy, solved by two :class:`ProxQPSolver`."""

    name = "python"

    def __init__(self, config: ContactStackConfig):
        self.config = config
        self.model = config.model
        self.state = state = config.state
        self.contacts = state.contacts
        self.limits = list(config.limits)
        self.layout = config.layout
        self.settings = config.settings
        self.hard_weight = config.hard_weight
        self._tasks = StackAssembly(self.layout, state, config.damping)
        self._force_reg = config.force_regularization
        # True: stage 0 alone, a tick it cannot answer ends as LEAST_SQUARES with no answer
        # (x NaN): the shortcut of a strict stack, which then solves the levels (contact_strict)
        self.direct_only = False
        self._build(state)

    def _build(self, state: ContactState) -> None:
        """Allocate both QPs' buffers once and the views each tick writes into."""
        nv, n = self.model.nv, state.n_x
        layout = self.layout
        n_task = layout.n_eq
        n_u = len(state.unactuated_rows)
        n_c = state.contact_jacobian.shape[0]
        n_phys = n_u + n_c
        n_in = sum(limit.dim for limit in self.limits)
        self.n_x, self.n_eq, self.n_in = n, n_task + n_phys, n_in
        H = np.zeros((n, n))
        g = np.zeros(n)
        A = np.zeros((n_task + n_phys, n))
        b = np.zeros(n_task + n_phys)
        C = np.zeros((n_in, n)) if n_in else None
        lo = np.zeros(n_in) if n_in else None
        up = np.zeros(n_in) if n_in else None
        self._problem = QPProblem(H, g, A, b, C, lo, up)
        # stage 2: the hard tasks in the objective, the physics rows alone as equalities
        self.relaxed = QPProblem(np.zeros((n, n)), np.zeros(n), A[n_task:], b[n_task:], C, lo, up)
        self._A_task, self._b_task = A[:n_task, :nv], b[:n_task]
        self._A_dyn_q = A[n_task : n_task + n_u, :nv]
        self._A_dyn_f = A[n_task : n_task + n_u, nv:]
        self._b_dyn = b[n_task : n_task + n_u]
        self._A_con = A[n_task + n_u :, :nv]
        self._b_con = b[n_task + n_u :]
        self._limit_views = []
        r = 0
        for limit in self.limits:
            k = limit.dim
            width = limit.rows(state).C.shape[1]
            if width not in (nv, n):
                raise InvalidInput(f"limit {limit.name!r} columns", width, f"{nv} or {n}")
            self._limit_views.append((limit, C[r : r + k, :width], lo[r : r + k], up[r : r + k]))
            r += k
        self._limit_names = [limit.name for limit in self.limits]
        # reduceat over the limits that have rows (a limit without rows counts 0)
        self._counted = [limit for limit in self.limits if limit.dim > 0]
        self._limit_starts = np.cumsum([0] + [limit.dim for limit in self._counted])[:-1]
        self._force_diag = (np.arange(nv, n), np.arange(nv, n))
        # No Ruiz equilibration in either stage. Measured on 200 push-off states: with it, a
        # first stage whose equality rows are rank-deficient (the ZMP task at the toe of a
        # passive toe is a multiple of the foot's dynamics row) ended 3 feasible problems as
        # "primal infeasible" (daqp solves them); without, none, and the same answers.
        # A first stage that fails with the settings is tried once more with ProxSuite's
        # defaults before it is given up (the second stage's answer is another point where
        # soft tasks are present): its verdicts too depend on the settings (below).
        self.solvers = tuple(
            ProxQPSolver(n, self.n_eq, n_in, s, fallback=False, tuned=t, precondition=False)
            for s, t in (
                (first_stage_settings(self.settings), True),
                (first_stage_settings(retry_settings(self.settings)), False),
            )
        )
        self.solver = self.solvers[0]
        # The second stage decides LimitsInfeasible, so a verdict must not depend on one set
        # of ProxSuite settings: measured on random second stages, the settings' small mu_eq
        # and mu_in called a feasible one "primal infeasible" (ProxSuite's defaults solve it in
        # 9 iterations), and the defaults stalled on another (dual residual 2e-8 after 10000
        # iterations; the settings solve it in 51). So the settings first, then the defaults:
        # infeasible only when both fail (daqp confirms it in the tests).
        relaxed = self.settings
        self.relaxed_solvers = tuple(
            ProxQPSolver(n, n_phys, n_in, relaxed, fallback=False, tuned=tuned, precondition=False)
            for tuned in (True, False)
        )
        # stage 0: where no limit is active, the equality-constrained optimum (one KKT solve)
        hard = self.settings.hard_residual_factor * self.settings.eps_abs
        self.direct = EqualityStage(n, self.n_eq, self.settings.eps_abs, hard)
        self._eps = self.settings.eps_abs
        self._reduced: dict[int, tuple[ProxQPSolver, ...]] = {}  # stage 1 by the rows' rank
        self._nan = np.full(n, np.nan)
        self._assembled = False

    @property
    def problem(self) -> QPProblem:
        """The first stage's QP: the backend's own buffers, overwritten by the next solve."""
        return self._problem

    def assemble(self, state: ContactState) -> None:
        """Write both QPs at the state (in place)."""
        asm = self._tasks
        asm.assemble(state)
        nv = self.model.nv
        p = self._problem
        p.H[:nv, :nv] = asm.problem.H
        if self._force_reg:
            p.H[self._force_diag] = self._force_reg
        p.g[:nv] = asm.problem.g
        self._A_task[:] = asm.problem.A
        self._b_task[:] = asm.problem.b
        u = state.unactuated_rows
        self._A_dyn_q[:] = state.mass_matrix[u]
        self._A_dyn_f[:] = state.force_jacobian[:, u].T
        self._A_dyn_f *= -1.0
        np.negative(state.bias[u], out=self._b_dyn)
        self._A_con[:] = state.contact_jacobian
        self._b_con[:] = state.contact_rhs
        first = not self._assembled
        for limit, C, lo, up in self._limit_views:
            if first or not limit.constant:
                C[:], lo[:], up[:] = reference_limit_rows(limit, state)
        self._assembled = True

    def _relax(self) -> None:
        """Stage 2's objective: ``H / w + A_tᵀ A_t``, ``g / w - A_tᵀ b_t`` (module docstring)."""
        nv = self.model.nv
        p, r = self._problem, self.relaxed
        inv_w = 1.0 / self.hard_weight
        A, b = self._A_task, self._b_task
        np.multiply(p.H, inv_w, out=r.H)
        r.H[:nv, :nv] += A.T @ A
        np.multiply(p.g, inv_w, out=r.g)
        r.g[:nv] -= A.T @ b

    def solve(self, q: np.ndarray, v: np.ndarray) -> ContactQPResult:
        """Update the state at ``(q, v)`` and solve (:meth:`solve_state`)."""
        return self.solve_state(self.state.update(q, v))

    def solve_state(self, state: ContactState) -> ContactQPResult:
        """Solve at the controller's own, already updated state.

        Raises:
            LimitsInfeasible: the limits, the dynamics and the contacts cannot be met together.
            InvalidInput: a state of another model or contact set.
        """
        if state is not self.state:
            raise InvalidInput("state", type(state).__name__, "the controller's own state")
        self.assemble(state)
        p = self._problem
        start = time.perf_counter()
        x = self.direct.solve(p.H, p.g, p.A, p.b, p.C, p.l, p.u)
        if x is not None:
            us = (time.perf_counter() - start) * 1e6
            return self._result(state, x, SolveStatus.SOLVED, 0, us)
        if self.direct_only:
            us = (time.perf_counter() - start) * 1e6
            return self._result(state, self._nan, SolveStatus.LEAST_SQUARES, 0, us)
        first, solvers = self._independent(p)
        status = SolveStatus.LEAST_SQUARES  # (no solver: the hard rows contradict each other)
        # the second only where the first fails, or where no face certifies the first's
        # "solved" answer (kept for when the second fails): wbc/engine/contact_stages.hpp
        kept = None
        for solver in solvers:
            status = solver.solve(first)
            if status is SolveStatus.SOLVED:
                r = (p.A @ solver.x - p.b).tolist()
                if solver.hard_rows_met(r, p.b.tolist()):
                    x, certified = self._certified(p, solver)
                    if certified or not solver.tuned:
                        break
                    kept = x, solver.iterations, solver.solve_time_us
                status = SolveStatus.LEAST_SQUARES
        if status is not SolveStatus.SOLVED and kept is not None:
            x, iterations, us = kept
            return self._result(state, x, SolveStatus.SOLVED, iterations, us)
        if status is not SolveStatus.SOLVED:
            self._relax()
            for solver in self.relaxed_solvers:  # the second only where the first fails
                if solver.solve(self.relaxed) is SolveStatus.SOLVED:
                    break
            else:
                raise LimitsInfeasible(self._violated(state), solver.solver_status)
            x, _ = self._certified(self.relaxed, solver)
            status = SolveStatus.LEAST_SQUARES
        return self._result(state, x, status, solver.iterations, solver.solve_time_us)

    def _independent(self, p: QPProblem):
        """Stage 1's QP with independent equality rows, and its solvers.

        Dependent but consistent hard rows (a physical toe's ZMP row at F is a multiple of the
        base's rotation row of the dynamics) are replaced by the independent rows
        ``diag(s) Vᵀ x = Uᵀ b`` of their SVD (:func:`wbc.hqp_faces.null_split`, the same set of
        points): with them ProxSuite's infeasibility test called feasible first stages
        infeasible, and whether it did depended on rounding. Inconsistent rows: no solver (the
        hard tasks cannot be met: stage 2).
        """
        A, b = p.A, p.b
        if not A.shape[0]:
            return p, self.solvers
        Ur, sr, Vr, _ = null_split(A)
        rank = sr.size
        if rank == A.shape[0]:
            return p, self.solvers
        x0 = Vr @ ((Ur.T @ b) / sr) if rank else np.zeros(A.shape[1])
        tol = self.settings.hard_residual_factor * self.settings.eps_abs
        if not np.abs(A @ x0 - b).max() <= tol * max(1.0, float(np.abs(b).max())):
            return p, ()
        solvers = self._reduced.get(rank)
        if solvers is None:
            solvers = self._reduced[rank] = tuple(
                ProxQPSolver(
                    self.n_x, rank, self.n_in, s, fallback=False, tuned=t, precondition=False
                )
                for s, t in (
                    (first_stage_settings(self.settings), True),
                    (first_stage_settings(retry_settings(self.settings)), False),
                )
            )
        return QPProblem(p.H, p.g, sr[:, None] * Vr.T, Ur.T @ b, p.C, p.l, p.u), solvers

    def _certified(self, problem, solver) -> tuple[np.ndarray, bool]:
        """ProxSuite's answer, made exact on its active face where KKT certifies it.

        :mod:`wbc.certify`: the face's own optimum, not a point within ProxSuite's tolerance.
        Returns ``(x, certified)``; with no inequality rows the residuals certify it.
        """
        p = problem
        if p.C is None or not p.C.shape[0]:
            return solver.x, True
        return certified_face(
            p.H, p.g, p.A, p.b, p.C, p.l, p.u, solver.x, solver.last_duals(), self._eps
        )

    def prepare(self, q: np.ndarray, v: np.ndarray):
        """Update the state; return its (COM, COM velocity, centroidal momentum) views."""
        state = self.state.update(q, v)
        return state.com, state.com_velocity, state.centroidal_momentum

    def solve_prepared(self) -> ContactQPResult:
        """Solve at the state of the last :meth:`prepare` (the construction's before one)."""
        return self.solve_state(self.state)

    def _result(self, state, x, status, iterations: int, us: float) -> ContactQPResult:
        nv = self.model.nv
        qdd = x[:nv]
        tau = np.zeros(nv)
        tau[state.actuated] = state.torque_map @ x + state.torque_offset
        asm = self._tasks
        residuals = TaskResiduals(asm.rows_A @ qdd - asm.rows_b, self.layout.ranges)
        forces = {c.name: x[state.force_slices[c.name]] for c in self.contacts}
        toe_torque = next(  # the first force through the angular y row (the engine's rule)
            (
                float(forces[c.name][c.force_rows.index(4)])
                for c in self.contacts
                if 4 in c.force_rows
            ),
            0.0,
        )
        active, violation = {}, 0.0
        if self.n_in:
            p = self._problem
            y = p.C @ x
            at = at_bound(y, p.l) | at_bound(-y, -p.u)
            counts = np.add.reduceat(at, self._limit_starts).tolist() if at.size else []
            active = dict.fromkeys(self._limit_names, 0)
            active.update(zip((x.name for x in self._counted), counts, strict=True))
            violation = max(0.0, float(np.max(p.l - y)), float(np.max(y - p.u)))
        dyn = state.mass_matrix @ qdd + state.bias - tau - state.force_jacobian.T @ x[nv:]
        return ContactQPResult(
            qdd,
            tau,
            toe_torque,
            residuals,
            status,
            iterations,
            us,
            x=x,
            forces=forces,
            active_limits=active,
            limit_violation=violation,
            dynamics_residual=float(np.max(np.abs(dyn))),
            com=tuple(state.com.tolist()),
            com_velocity=tuple(state.com_velocity.tolist()),
        )

    def _violated(self, state) -> str:
        """A one-line account of what could not be met (for LimitsInfeasible)."""
        return infeasible_what(self.limits, self.contacts)

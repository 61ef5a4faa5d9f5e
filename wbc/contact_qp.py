"""The inverse-dynamics QP with contact forces and limits: ``x = (q̈, f)`` on a floating model.

Problem, at a :class:`~wbc.contacts.ContactState`::

    minimize    1/2 x^T H x + g^T x                 (the soft tasks and the regularization, on q̈)
    subject to  A_hard q̈ = b_hard                   (the hard tasks)
                M_u q̈ + h_u = J_f,uᵀ f              (the unactuated rows of the dynamics)
                J_c q̈ + J̇_c q̇ = a_des               (each contact point held)
                l <= C x <= u                        (the limits: torques, ranges, forces, CoP)

The torques are recovered as ``τ = S (M q̈ + h - J_fᵀ f)``, so ``M q̈ + h = Sᵀ τ + J_fᵀ f``
holds exactly. The tasks are the ones of :class:`~wbc.QPController` (rows over q̈, unchanged).

**Limits win over tasks.** The first solve has the hard tasks as equalities. When ProxSuite
finds no answer (the hard tasks and the limits conflict: e.g. the effort limits cannot give the
COM acceleration asked for), the same QP is solved again with the hard tasks moved into the
objective with weight :attr:`ContactQPController.hard_weight` (the dynamics, the contacts and
the limits stay constraints): the hard tasks are met as well as the limits allow, and the
result's status is ``least_squares``. When even that has no answer the limits (with the
dynamics and the contacts) cannot be met at this state: :class:`~wbc.LimitsInfeasible`.

Both QPs are ProxSuite dense objects built once and warm-started; each tick assembles the
matrices in place.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from .backends.base import QPResult
from .contacts import ContactState, PointContact
from .exceptions import InvalidInput, LimitsInfeasible
from .formulation import QPProblem, StackAssembly, StackLayout, TaskEntry, TaskResiduals
from .limits.base import Limit
from .solver import ProxQPSolver, SolverSettings, SolveStatus
from .tasks.base import Task

RELAXED_TOLERANCE_FACTOR = 100.0
"""The second stage's ``eps_abs`` is the settings' times this (1e-9 by default)."""

ACTIVE_TOLERANCE = 1e-6
"""A limit row is active when ``C x`` is within this (times ``max(1, |bound|)``) of a bound."""


def _at_bound(y: np.ndarray, lo: np.ndarray) -> np.ndarray:
    """Rows with ``y`` within :data:`ACTIVE_TOLERANCE` of a finite lower bound ``lo``."""
    with np.errstate(invalid="ignore"):  # inf - inf where a side is open
        return np.isfinite(lo) & (y - lo <= ACTIVE_TOLERANCE * np.maximum(1.0, np.abs(lo)))


@dataclass
class ContactQPResult(QPResult):
    """One solve of the inverse-dynamics QP (a :class:`~wbc.QPResult` with forces and limits).

    Attributes (besides QPResult's; ``tau`` has zeros on the unactuated rows and
    ``toe_torque`` is the first moment contact's ``m_y``, 0 without one):
        x: the whole answer ``(q̈, f)``.
        forces: contact name -> its force (``f_x, f_z`` [N], and ``m_y`` [N·m]).
        active_limits: limit name -> number of its rows at a bound (0: inactive).
        limit_violation: the largest amount a limit row leaves its bounds by (0 within).
        dynamics_residual: ``|M q̈ + h - Sᵀ τ - J_fᵀ f|_inf`` [N, N·m].
    """

    x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    forces: Mapping[str, np.ndarray] = field(default_factory=dict)
    active_limits: Mapping[str, int] = field(default_factory=dict)
    limit_violation: float = 0.0
    dynamics_residual: float = 0.0


class ContactQPController:
    """Tasks, contacts and limits on a floating model, solved for ``(q̈, f)`` with ProxSuite.

    Args:
        model: a floating-base Pinocchio model (the jumper's flight model).
        contacts: :class:`~wbc.contacts.PointContact` objects (the active contact set; another
            set is another controller).
        tasks: Tasks (hard) or :class:`~wbc.TaskEntry` (hard or soft), rows over q̈.
        regularization: tasks with weight ``regularization_weight`` (the couplings).
        limits: :class:`~wbc.limits.Limit` objects: over q̈ (:class:`JointRangeLimit`,
            :class:`JointAccelerationLimit`) or over ``x`` (torques, forces, CoP).
        unactuated: joints without a torque (default: the root joint, the floating base).
        damping: λ >= 0 on the accelerations' diagonal of H.
        force_regularization: >= 0 on the forces' diagonal of H (0: none; needed when the
            forces are not fixed by the dynamics, e.g. two contacts).
        hard_weight: > 0, the weight of the hard tasks when the limits do not let them be met.
        eps_abs, max_iter: ProxSuite's settings (defaults: :class:`~wbc.SolverSettings`).

    Raises:
        InvalidInput: a bad argument, named.
    """

    backend = "python"

    def __init__(
        self,
        model,
        contacts: Sequence[PointContact],
        tasks: Sequence[Task | TaskEntry],
        regularization: Sequence[Task] = (),
        regularization_weight: float = 1e-2,
        limits: Sequence[Limit] = (),
        unactuated: Sequence[str] | None = None,
        damping: float = 0.0,
        force_regularization: float = 0.0,
        hard_weight: float = 1e4,
        eps_abs: float | None = None,
        max_iter: int | None = None,
    ):
        self.entries = [t if isinstance(t, TaskEntry) else TaskEntry(t) for t in tasks]
        if not self.entries and not regularization:
            raise InvalidInput("tasks", tasks, "at least one task")
        for task in regularization:
            if not isinstance(task, Task):
                raise InvalidInput("regularization", task, "wbc.tasks.Task objects")
        for limit in limits:
            if not isinstance(limit, Limit):
                raise InvalidInput("limits", limit, "wbc.limits.Limit objects")
        for label, value, positive in (
            ("regularization_weight", regularization_weight, True),
            ("damping", damping, False),
            ("force_regularization", force_regularization, False),
            ("hard_weight", hard_weight, True),
        ):
            ok = isinstance(value, int | float) and math.isfinite(value)
            if not ok or value < 0.0 or (positive and value == 0.0):
                raise InvalidInput(label, value, "a finite value > 0" if positive else ">= 0")
        given = {"eps_abs": eps_abs, "max_iter": max_iter}
        self.settings = SolverSettings(**{k: v for k, v in given.items() if v is not None})
        self.model = model
        self.state = state = ContactState(model, contacts, unactuated)
        self.contacts = state.contacts
        self.limits = list(limits)
        for limit in self.limits:
            bind = getattr(limit, "bind", None)
            if bind is not None:
                bind(state)
        self.hard_weight = float(hard_weight)
        self.layout = StackLayout(self.entries, list(regularization), float(regularization_weight))
        self._tasks = StackAssembly(self.layout, state, float(damping))
        self._force_reg = float(force_regularization)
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
        self.problem = QPProblem(H, g, A, b, C, lo, up)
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
        self._limit_starts = np.cumsum([0] + [limit.dim for limit in self.limits])[:-1]
        self._force_diag = (np.arange(nv, n), np.arange(nv, n))
        self.solver = ProxQPSolver(n, self.n_eq, n_in, self.settings, fallback=False)
        # its Hessian carries hard_weight: its dual residual cannot reach the first stage's
        # absolute tolerance (measured: it stalls at ~1e-10 with hard_weight 1e4); and with
        # ProxSuite's Ruiz equilibration it can stall on a feasible problem (measured: a joint
        # pressed against its range with the torques limited, primal residual stuck at 0.5
        # after 6000 iterations, where quadprog and daqp solve it): so no preconditioner and
        # ProxSuite's own rho, mu (47 iterations there)
        relaxed = dataclasses.replace(
            self.settings, eps_abs=RELAXED_TOLERANCE_FACTOR * self.settings.eps_abs
        )
        self.relaxed_solver = ProxQPSolver(
            n, n_phys, n_in, relaxed, fallback=False, tuned=False, precondition=False
        )
        self._assembled = False

    def assemble(self, state: ContactState) -> None:
        """Write both QPs at the state (in place)."""
        asm = self._tasks
        asm.assemble(state)
        nv = self.model.nv
        p = self.problem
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
                limit.write_rows(state, C, lo, up)
        self._assembled = True

    def _relax(self) -> None:
        """Stage 2's objective: the hard tasks' rows weighted by :attr:`hard_weight`."""
        nv = self.model.nv
        p, r = self.problem, self.relaxed
        w = self.hard_weight
        A, b = self._A_task, self._b_task
        r.H[:] = p.H
        r.H[:nv, :nv] += w * (A.T @ A)
        r.g[:] = p.g
        r.g[:nv] -= w * (A.T @ b)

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
        status = self.solver.solve(self.problem)
        x = self.solver.x
        solver = self.solver
        if status is SolveStatus.SOLVED:
            p = self.problem
            r = (p.A @ x - p.b).tolist()
            if not solver.hard_rows_met(r, p.b.tolist()):
                status = SolveStatus.LEAST_SQUARES
        if status is not SolveStatus.SOLVED:
            self._relax()
            solver = self.relaxed_solver
            relaxed = solver.solve(self.relaxed)
            if relaxed is not SolveStatus.SOLVED:
                raise LimitsInfeasible(self._violated(state), solver.solver_status)
            x = solver.x
            status = SolveStatus.LEAST_SQUARES
        return self._result(state, x, status, solver)

    def _result(self, state, x, status, solver) -> ContactQPResult:
        nv = self.model.nv
        qdd = x[:nv]
        tau = np.zeros(nv)
        tau[state.actuated] = state.torque_map @ x + state.torque_offset
        asm = self._tasks
        residuals = TaskResiduals(asm.rows_A @ qdd - asm.rows_b, self.layout.ranges)
        forces = {c.name: x[state.force_slices[c.name]] for c in self.contacts}
        toe_torque = next((float(forces[c.name][2]) for c in self.contacts if c.moment), 0.0)
        active, violation = {}, 0.0
        if self.n_in:
            p = self.problem
            y = p.C @ x
            at = _at_bound(y, p.l) | _at_bound(-y, -p.u)
            counts = np.add.reduceat(at, self._limit_starts).tolist() if at.size else []
            active = dict(zip(self._limit_names, counts, strict=True))
            violation = max(0.0, float(np.max(p.l - y)), float(np.max(y - p.u)))
        dyn = state.mass_matrix @ qdd + state.bias - tau - state.force_jacobian.T @ x[nv:]
        return ContactQPResult(
            qdd,
            tau,
            toe_torque,
            residuals,
            status,
            solver.iterations,
            solver.solve_time_us,
            x=x,
            forces=forces,
            active_limits=active,
            limit_violation=violation,
            dynamics_residual=float(np.max(np.abs(dyn))),
        )

    def _violated(self, state) -> str:
        """A one-line account of what could not be met (for LimitsInfeasible)."""
        names = ", ".join(limit.name for limit in self.limits)
        contacts = ", ".join(c.name for c in self.contacts)
        return f"the limits ({names}) with the dynamics and the contacts ({contacts})"

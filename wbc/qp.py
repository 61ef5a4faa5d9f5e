"""Task-space QP over the joint accelerations, solved with ProxSuite's dense ProxQP.

Problem (``x = q̈``)::

    minimize    1/2 x^T H x + g^T x
    subject to  A_hard x = b_hard

    H = sum_soft w_k A_k^T A_k + ε sum_reg A_r^T A_r + λ I,   g = -(sum_soft w_k A_k^T b_k + ...)

Hard tasks are equality constraints; soft tasks are weighted least squares; the posture
couplings of Eq. 9 / Eq. 15 enter as a regularization with a small weight ε. With the paper's
tasks hard and its coupling as the regularization, the hard rows and the coupling rows together
are exactly the square system the closed form inverts: the QP's minimum is the closed form's
answer (the coupling residual is zero there, whatever ε).

Where the hard rows are rank-deficient and inconsistent (the closed form is singular), the QP is
solved with ProxSuite's ``primal_infeasibility_solving``: it returns the minimizer over the
closest feasible problem, i.e. an ``x`` whose hard residual ``A x - b`` is minimal in the
least-squares sense, then the objective over that set. The result says so
(``status == "least_squares"``) and carries every task's residual.

The ProxSuite object is built on the first solve and then updated and warm-started
(``WARM_START_WITH_PREVIOUS_RESULT``) at every later solve: no QP object per step. The
controller assembles the QP in place, into buffers it allocates once: tasks whose matrix is
constant (:attr:`Task.constant_matrix`: the couplings, the posture selection) enter the Hessian
once, and ProxSuite's ``update`` is sent H and g only when they can have changed.

Backends: the same stack, layout, settings and answers in pure Python (numpy, ProxSuite's
Python bindings) or compiled (``wbc._core``: Pinocchio and ProxSuite in C++, one call per
tick); see :class:`QPController`'s ``backend``.
"""

from __future__ import annotations

import math
import operator
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import proxsuite

from . import _compiled
from .exceptions import CompiledBackendError, InfeasibleQP, InvalidInput, QPNotConverged
from .state import RobotState
from .tasks.base import Task
from .tasks.com import ComTask
from .tasks.posture import PostureTask
from .tasks.zmp import ZmpTask


@dataclass(frozen=True)
class TaskEntry:
    """A task in the stack: hard (equality constraint) or soft with a weight."""

    task: Task
    hard: bool = True
    weight: float = 1.0

    def __post_init__(self):
        if not isinstance(self.task, Task):
            raise InvalidInput("task", self.task, "a wbc.tasks.Task")
        if not np.isfinite(self.weight) or self.weight <= 0.0:
            raise InvalidInput(f"weight of {self.task.name!r}", self.weight, "a finite weight > 0")


@dataclass
class QPProblem:
    """The assembled QP (inspectable): ``min 1/2 x^T H x + g^T x  s.t.  A x = b``."""

    H: np.ndarray
    g: np.ndarray
    A: np.ndarray
    b: np.ndarray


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

    def __getitem__(self, name: str) -> float:
        return self._dict()[name]

    def __iter__(self):
        return iter(self._ranges)

    def __len__(self) -> int:
        return len(self._ranges)

    def __repr__(self) -> str:
        return repr(self._dict())


@dataclass
class QPResult:
    """One QP solve.

    Attributes:
        qdd: joint accelerations [rad/s^2] (and base accelerations for floating models).
        tau: Eq. 18 torques ``H q̈ + C + g`` [N·m]; on the stance model ``tau[0]`` is the
            virtual toe torque.
        toe_torque: ``tau[0]`` [N·m].
        residuals: task name -> ``||A q̈ - b||`` (a read-only mapping, computed on first use).
        status: "solved", or "least_squares" where the hard tasks could only be met in the
            least-squares sense.
        iterations: ProxSuite iterations.
        solve_time_us: wall time of update + solve [µs].
    """

    qdd: np.ndarray
    tau: np.ndarray
    toe_torque: float
    residuals: Mapping[str, float] = field(default_factory=dict)
    status: str = "solved"
    iterations: int = 0
    solve_time_us: float = 0.0


def build_qp(
    state: RobotState,
    entries: Sequence[TaskEntry],
    regularization: Sequence[Task] = (),
    regularization_weight: float = 1e-2,
    damping: float = 0.0,
) -> QPProblem:
    """Assemble the QP of the task stack at the state (see the module docstring)."""
    nv = state.model.nv
    H = np.zeros((nv, nv))
    g = np.zeros(nv)
    hard_A = []
    hard_b = []
    for entry in entries:
        A, b = entry.task.rows(state)
        if entry.hard:
            hard_A.append(A)
            hard_b.append(b)
        else:
            H += entry.weight * (A.T @ A)
            g -= entry.weight * (A.T @ b)
    for task in regularization:
        A, b = task.rows(state)
        H += regularization_weight * (A.T @ A)
        g -= regularization_weight * (A.T @ b)
    if damping > 0.0:
        H[np.diag_indices(nv)] += damping
    A_eq = np.vstack(hard_A) if hard_A else np.zeros((0, nv))
    b_eq = np.concatenate(hard_b) if hard_b else np.zeros(0)
    return QPProblem(H, g, A_eq, b_eq)


def proxsuite_qp(
    nv: int, n_eq: int, eps_abs: float = 1e-11, max_iter: int = 1000, least_squares: bool = False
):
    """A ProxSuite dense QP (``nv`` variables, ``n_eq`` equalities) with the controller's settings.

    ``least_squares``: ProxSuite's ``primal_infeasibility_solving`` (the fallback of an
    inconsistent hard stack). Otherwise a small proximal term and equality penalty (rho 1e-9,
    mu_eq 1e-8 against ProxSuite's 1e-6 and 1e-3): the equality-constrained problems of a task
    stack then converge in 1-3 ALM iterations instead of 3-6, and closer to the closed form (the
    least-squares fallback keeps ProxSuite's defaults, which its search needs).
    """
    qp = proxsuite.proxqp.dense.QP(nv, n_eq, 0)
    qp.settings.eps_abs = eps_abs
    qp.settings.eps_rel = 0.0
    qp.settings.max_iter = max_iter
    qp.settings.verbose = False
    qp.settings.primal_infeasibility_solving = least_squares
    if not least_squares:
        qp.settings.default_rho = 1e-9
        qp.settings.default_mu_eq = 1e-8
    return qp


class QPController:
    """A task stack solved as one ProxSuite dense QP, built once and warm-started.

    Args:
        model: the Pinocchio model (the controller owns its own state and data).
        tasks: Tasks (hard) or :class:`TaskEntry` (hard or soft with a weight).
        regularization: tasks added with weight ``regularization_weight`` (the couplings).
        regularization_weight: ε > 0.
        damping: λ >= 0 added to the Hessian's diagonal (0: none, exact closed-form answer).
        eps_abs: ProxSuite's absolute tolerance.
        max_iter: ProxSuite's iteration limit.
        backend: "python", "compiled" (``wbc._core``; raises
            :class:`~wbc.exceptions.CompiledBackendError` if it is not built or a task or joint
            is unsupported) or "auto" (compiled where it can be, else Python; the environment
            variable ``JUMPER_BACKEND`` overrides "auto"). The compiled backend supports
            :class:`ComTask`, :class:`ZmpTask`, :class:`PostureTask` and any task with
            ``constant = True``, on models of revolute and prismatic joints about x, y, z and
            composites of them. Both give the same answers (to ~1e-12, so a tolerance or an
            iteration limit at the edge of machine precision can end one solve differently);
            with the compiled one, :meth:`solve` does not update :attr:`state` (the terms are
            computed in C++), and the model is copied into C++ here: edit the model (masses,
            gravity, armature) before building the controller, not after.

    Attributes:
        backend: "python" or "compiled", the one in use.
        backend_reason: why "auto" chose Python (None otherwise).
    """

    def __init__(
        self,
        model,
        tasks: Sequence[Task | TaskEntry],
        regularization: Sequence[Task] = (),
        regularization_weight: float = 1e-2,
        damping: float = 0.0,
        eps_abs: float = 1e-11,
        max_iter: int = 1000,
        backend: str = "auto",
    ):
        self.entries = [t if isinstance(t, TaskEntry) else TaskEntry(t) for t in tasks]
        if not self.entries and not regularization:
            raise InvalidInput("tasks", tasks, "at least one task")
        for task in regularization:
            if not isinstance(task, Task):
                raise InvalidInput("regularization", task, "wbc.tasks.Task objects")
        if not np.isfinite(regularization_weight) or regularization_weight <= 0.0:
            raise InvalidInput("regularization_weight", regularization_weight, "a weight > 0")
        if not np.isfinite(damping) or damping < 0.0:
            raise InvalidInput("damping", damping, "a finite value >= 0")
        if not (np.isfinite(eps_abs) and eps_abs > 0.0):
            raise InvalidInput("eps_abs", eps_abs, "a tolerance > 0")
        self.regularization = list(regularization)
        # fixed at construction (read-only properties below): both backends build their
        # Hessian's constant part and their ProxSuite objects from them once
        self._regularization_weight = float(regularization_weight)
        self._damping = float(damping)
        self._eps_abs = float(eps_abs)
        self._max_iter = int(max_iter)
        self.state = RobotState(model)
        self.model = model
        self.n_eq = sum(e.task.dim for e in self.entries if e.hard)
        self._qp = None
        self._qp_ls = None
        self._layout: _Layout | None = None
        self._problem: QPProblem | None = None
        self._stack = None  # the compiled stack, built at the first solve
        self.backend, self.backend_reason = self._choose_backend(backend)
        if self.backend == "compiled":
            self.solve = self._solve_compiled
            self.solve_state = self._solve_state_compiled

    # -- backend selection -------------------------------------------------------------------
    def _choose_backend(self, backend: str) -> tuple[str, str | None]:
        requested = _compiled.requested_backend(backend)
        if requested == "python":
            return "python", "backend python requested"
        try:
            self._check_compiled()
        except CompiledBackendError as exc:
            if requested == "compiled":
                raise
            return "python", str(exc)
        return "compiled", None

    def _check_compiled(self) -> None:
        if not _compiled.compiled_available():
            raise CompiledBackendError("build of wbc._core", _compiled.compiled_import_error())
        self._export = _compiled.export_model(self.model)
        for _, task, _ in self._ordered()[0]:
            if type(task) not in _KINDS and not task.constant:
                raise CompiledBackendError(
                    "task", f"{task.name!r} is a {type(task).__name__}, which varies"
                )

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
        return self._eps_abs

    @property
    def max_iter(self) -> int:
        """ProxSuite's iteration limit (read-only: set at construction)."""
        return self._max_iter

    @property
    def problem(self) -> QPProblem | None:
        """The QP of the last solve (None before the first): H, g, A_hard, b_hard."""
        if self._stack is not None:
            return QPProblem(*self._stack.problem())
        return self._problem

    def _ordered(self):
        """The stacked tasks (origin, task, weight): hard, soft varying, soft constant matrix."""
        entries = list(enumerate(self.entries))
        hard = [(("e", i), e.task, 1.0) for i, e in entries if e.hard]
        soft = [(("e", i), e.task, e.weight) for i, e in entries if not e.hard]
        soft += [
            (("r", j), t, self.regularization_weight) for j, t in enumerate(self.regularization)
        ]
        varying = [item for item in soft if not item[1].constant_matrix]
        fixed = [item for item in soft if item[1].constant_matrix]
        return hard + varying + fixed, hard, varying, soft

    def _new_qp(self, least_squares: bool):
        return proxsuite_qp(self.model.nv, self.n_eq, self.eps_abs, self.max_iter, least_squares)

    def _make_layout(self, state: RobotState) -> _Layout:
        """Buffers and row ranges, built at the first solve (constant rows filled once)."""
        nv = self.model.nv
        # (origin, task, weight); origin says which entry or regularization the rows are of
        entries = list(enumerate(self.entries))
        hard = [(("e", i), e.task, 1.0) for i, e in entries if e.hard]
        soft = [(("e", i), e.task, e.weight) for i, e in entries if not e.hard]
        soft += [
            (("r", j), t, self.regularization_weight) for j, t in enumerate(self.regularization)
        ]
        varying = [item for item in soft if not item[1].constant_matrix]
        fixed = [item for item in soft if item[1].constant_matrix]
        ordered = hard + varying + fixed
        n_rows = sum(t.dim for _, t, _ in ordered)
        rows_A = np.zeros((n_rows, nv))
        rows_b = np.zeros(n_rows)
        weights = np.zeros(n_rows)
        ranges = {}
        fill = []
        r = 0
        for origin, task, w in ordered:
            A, b = task.rows(state)
            rows_A[r : r + task.dim] = A
            rows_b[r : r + task.dim] = b
            weights[r : r + task.dim] = w
            ranges[origin] = (r, r + task.dim)
            if not task.constant:
                A_view, b_view = rows_A[r : r + task.dim], rows_b[r : r + task.dim]
                fill.append((task, A_view, b_view, not task.constant_matrix))
            r += task.dim
        n_eq = self.n_eq
        n_var = n_eq + sum(t.dim for _, t, _ in varying)
        H_fixed = np.zeros((nv, nv))
        if self.damping > 0.0:
            H_fixed[np.diag_indices(nv)] = self.damping
        Af = rows_A[n_var:]
        H_fixed += Af.T @ (weights[n_var:, None] * Af)
        H = H_fixed.copy()
        g = np.zeros(nv)
        named = [(("e", i), e.task.name) for i, e in entries]
        named += [(("r", j), t.name) for j, t in enumerate(self.regularization)]
        return _Layout(
            rows_A=rows_A,
            rows_b=rows_b,
            neg_weights=-weights[n_eq:],
            fill=fill,
            n_eq=n_eq,
            n_var=n_var,
            H_fixed=H_fixed,
            problem=QPProblem(H, g, rows_A[:n_eq], rows_b[:n_eq]),
            residual_ranges={name: ranges[origin] for origin, name in named},
            zero=np.zeros(nv),
            S_var=rows_A[n_eq:n_var],
            w_var=weights[n_eq:n_var, None].copy(),
            WS=np.zeros((n_var - n_eq, nv)),
            H_var=np.zeros((nv, nv)),
            A_soft_T=rows_A[n_eq:].T,
            b_soft=rows_b[n_eq:],
            wb=np.zeros(n_rows - n_eq),
            g_varies=any(not t.constant for _, t, _ in soft),
        )

    def _assemble(self, state: RobotState) -> tuple[bool, bool]:
        """Fill the buffers at the state; return whether H and g changed."""
        lay = self._layout
        for task, A_out, b_out, fill_A in lay.fill:
            if fill_A:
                task.write_rows(state, A_out, b_out)
            else:  # constant matrix, only b can change
                b_out[:] = task.rows(state).b
        problem = lay.problem
        h_changed = lay.n_var > lay.n_eq
        if h_changed:  # H = H_fixed + S^T W S over the soft rows whose matrix varies
            np.multiply(lay.S_var, lay.w_var, out=lay.WS)
            np.matmul(lay.S_var.T, lay.WS, out=lay.H_var)
            np.add(lay.H_fixed, lay.H_var, out=problem.H)
        if lay.g_varies:  # g = -A_soft^T W b_soft
            np.multiply(lay.neg_weights, lay.b_soft, out=lay.wb)
            np.matmul(lay.A_soft_T, lay.wb, out=problem.g)
        return h_changed, lay.g_varies

    def _solve_with(self, least_squares: bool, problem: QPProblem, h_changed=True, g_changed=True):
        attr = "_qp_ls" if least_squares else "_qp"
        qp = getattr(self, attr)
        if qp is None:
            qp = self._new_qp(least_squares)
            qp.init(problem.H, problem.g, problem.A, problem.b, None, None, None)
            qp.solve()
            # Warm start only once a previous result exists (ProxSuite 0.8 crashes otherwise).
            qp.settings.initial_guess = (
                proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            )
            setattr(self, attr, qp)
            return qp
        # only what changed: None keeps ProxSuite's copy of H or g
        qp.update(
            problem.H if h_changed else None,
            problem.g if g_changed else None,
            problem.A,
            problem.b,
            None,
            None,
            None,
        )
        qp.solve()
        return qp

    def solve(self, q: np.ndarray, v: np.ndarray) -> QPResult:
        """Update the state at ``(q, v)``, solve the stack, return q̈ and the Eq. 18 torques.

        Raises:
            QPNotConverged: the solver hit its iteration limit.
            InfeasibleQP: no answer, not even in the least-squares sense.
        """
        state = self.state.update(q, v)
        return self.solve_state(state)

    def solve_state(self, state: RobotState) -> QPResult:
        """Solve the stack at an already updated state (the controller's own or a shared one).

        The QP is assembled in place into buffers the controller owns (:attr:`problem` holds
        them; :func:`build_qp` assembles the same problem into new arrays); H and g are sent to
        ProxSuite only when they can have changed.

        Raises:
            InvalidInput: the state is of another model.
        """
        if state.model is not self.model:
            raise InvalidInput("state.model", state.model.name, "the controller's model")
        first = self._layout is None
        if first:
            self._layout = self._make_layout(state)
        h_changed, g_changed = self._assemble(state)
        if first:
            # H and g hold the constant terms too: compute g once even if it never varies
            lay = self._layout
            np.matmul(
                lay.rows_A[lay.n_eq :].T,
                lay.neg_weights * lay.rows_b[lay.n_eq :],
                out=lay.problem.g,
            )
        lay = self._layout
        problem = self._problem = lay.problem
        start = time.perf_counter()
        qp = self._solve_with(False, problem, h_changed, g_changed)
        status = qp.results.info.status
        label = "solved"
        if status != _SOLVED:
            qp = self._solve_with(True, problem, True, True)
            status = qp.results.info.status
            label = "least_squares"
        elapsed = (time.perf_counter() - start) * 1e6
        x = qp.results.x.copy()
        r = lay.rows_A @ x
        r -= lay.rows_b
        residuals = TaskResiduals(r, lay.residual_ranges)
        if (status != _SOLVED and status != _CLOSEST) or not math.isfinite(x.dot(lay.zero)):
            name = str(status).rsplit(".", 1)[-1]
            if status == proxsuite.proxqp.QPSolverOutput.PROXQP_MAX_ITER_REACHED:
                raise QPNotConverged(name, residuals, f"after {qp.results.info.iter} iterations")
            raise InfeasibleQP(name, residuals)
        if label == "solved" and lay.n_eq:
            # largest hard-row residual |A x - b|_inf against the tolerance, scaled by |b|_inf
            n_eq = lay.n_eq  # a few rows: Python floats are cheaper than numpy reductions
            hard_res = max(map(abs, r[:n_eq].tolist()))
            b_max = max(1.0, max(map(abs, lay.rows_b[:n_eq].tolist())))
            if hard_res > 1e3 * self.eps_abs * b_max:
                label = "least_squares"
        tau = state.mass_matrix @ x
        tau += state.bias
        return QPResult(
            qdd=x,
            tau=tau,
            toe_torque=float(tau[0]),
            residuals=residuals,
            status=label,
            iterations=int(qp.results.info.iter),
            solve_time_us=elapsed,
        )

    # -- compiled backend ----------------------------------------------------------------------
    def _build_stack(self):
        """The compiled stack: the layout of :meth:`_make_layout`, built at the first solve."""
        state = self.state
        ordered, hard, varying, _ = self._ordered()
        specs, getters = [], []
        ranges = {}
        r = 0
        for origin, task, w in ordered:
            kind = _KINDS.get(type(task), _CONSTANT) if not task.constant else _CONSTANT
            ints: list[int] = []
            if kind == _COM:
                ints = [task._i]
                getters.append((_COM_PARAMS, task))
            elif kind == _ZMP:
                ints = [0 if task.axis == "x" else 1]
                getters.append((_ZMP_PARAMS, task))
            elif kind == _POSTURE:
                model = self.model
                vidx = [state.velocity_index(j) for j in task.reference]
                qidx = [model.joints[model.getJointId(j)].idx_q for j in task.reference]
                ints = qidx + vidx
                getters.append((_posture_params, task))
            A = b = None
            if task.constant_matrix or task.constant:
                rows = task.rows(state)
                A = np.asarray(rows.A, dtype=float)
                b = np.asarray(rows.b, dtype=float) if task.constant else None
            specs.append(
                (kind, task.dim, w, bool(task.constant_matrix), bool(task.constant), ints, A, b)
            )
            ranges[origin] = (r, r + task.dim)
            r += task.dim
        named = [(("e", i), e.task.name) for i, e in enumerate(self.entries)]
        named += [(("r", j), t.name) for j, t in enumerate(self.regularization)]
        self._ranges = {name: ranges[origin] for origin, name in named}
        self._getters = getters
        n_var = self.n_eq + sum(t.dim for _, t, _ in varying)
        joints, gravity, armature = self._export
        self._stack = _compiled._core.Stack(
            joints,
            gravity,
            armature,
            specs,
            self.n_eq,
            n_var,
            self.damping,
            self.eps_abs,
            self.max_iter,
        )
        return self._stack

    def _params(self) -> list[float]:
        """The varying task parameters, gathered at each solve (set_reference between solves)."""
        out: list[float] = []
        for get, task in self._getters:
            out += get(task)
        return out

    def _compiled_result(self, out) -> QPResult:
        x, tau, r, code, status, iterations, elapsed = out
        residuals = TaskResiduals(r, self._ranges)
        if code >= 2:
            name = _compiled._core.status_name(status)
            if code == 2:
                raise QPNotConverged(name, residuals, f"after {iterations} iterations")
            raise InfeasibleQP(name, residuals)
        return QPResult(
            qdd=x,
            tau=tau,
            toe_torque=float(tau[0]),
            residuals=residuals,
            status="solved" if code == 0 else "least_squares",
            iterations=iterations,
            solve_time_us=elapsed,
        )

    def _bad_state(self, q, v) -> None:
        """The compiled side refused (q, v): raise what the Python state raises for them."""
        try:
            self.state.update(q, v)
        except InvalidInput as exc:
            raise exc from None

    def _solve_compiled(self, q: np.ndarray, v: np.ndarray) -> QPResult:
        stack = self._stack or self._build_stack()
        try:
            out = stack.solve(q, v, self._params())
        except (ValueError, TypeError):
            self._bad_state(q, v)
            raise
        return self._compiled_result(out)

    def _solve_state_compiled(self, state: RobotState) -> QPResult:
        if state.model is not self.model:
            raise InvalidInput("state.model", state.model.name, "the controller's model")
        return self._solve_compiled(state.q, state.v)

    # -- two-step tick (feedback from the state, then solve), for either backend ---------------
    def prepare(self, q: np.ndarray, v: np.ndarray):
        """Update the terms at ``(q, v)``; return (COM, COM velocity, centroidal momentum).

        Then set the task references from them and call :meth:`solve_prepared`. With the
        compiled backend the three are tuples computed in C++ (no Python state update).
        """
        if self.backend == "compiled":
            stack = self._stack or self._build_stack()
            try:
                return stack.update(q, v)
            except (ValueError, TypeError):
                self._bad_state(q, v)
                raise
        state = self.state.update(q, v)
        return state.com, state.com_velocity, state.centroidal_momentum

    def solve_prepared(self) -> QPResult:
        """Solve the stack at the state of the last :meth:`prepare` (neutral before one)."""
        if self.backend == "compiled":
            if self._stack is None:  # as the Python state, which starts at the neutral state
                self.prepare(self.state.q, self.state.v)
            return self._compiled_result(self._stack.solve_current(self._params()))
        return self.solve_state(self.state)


_COM, _ZMP, _POSTURE, _CONSTANT = 0, 1, 2, 3
_KINDS = {ComTask: _COM, ZmpTask: _ZMP, PostureTask: _POSTURE}
# the per-tick parameters of each kind, in the order wbc/_core.cpp reads them
_COM_PARAMS = operator.attrgetter("acceleration", "position", "velocity", "kp", "kd")
_ZMP_PARAMS = operator.attrgetter("point", "ground_height")


def _posture_params(task: PostureTask) -> tuple[float, ...]:
    return (task.kp, task.kd, *task.reference.values())


_SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
_CLOSEST = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE


@dataclass
class _Layout:
    """The controller's QP buffers and row ranges.

    Every task's rows are stacked (hard, then soft whose matrix varies, then soft whose matrix
    is constant) with their weights; ``problem`` holds H, g and views of the hard rows.
    """

    rows_A: np.ndarray
    rows_b: np.ndarray
    neg_weights: np.ndarray
    fill: list
    n_eq: int
    n_var: int
    H_fixed: np.ndarray
    problem: QPProblem
    residual_ranges: dict
    zero: np.ndarray  # x · 0 is NaN iff x has a NaN or an infinity
    # views of the buffers and scratch arrays for the in-place products of _assemble
    S_var: np.ndarray
    w_var: np.ndarray
    WS: np.ndarray
    H_var: np.ndarray
    A_soft_T: np.ndarray
    b_soft: np.ndarray
    wb: np.ndarray
    g_varies: bool

"""The engine's face for :class:`~wbc.ContactQPController`: one C++ call per tick.

``wbc._core.ContactStack`` does the whole tick: the robot
terms, each contact's Jacobian rows and drift, the task rows, the dynamics' and the contacts'
equality rows, the limits' rows, stage 0's KKT solve, both ProxSuite stages (built once,
warm-started, reset after a failure) and the result's terms (torques, task residual, active limit
rows, limit violation, dynamics residual). The seam is typed as :mod:`wbc.backends.compiled`'s:
the model as a ``ModelSpec``, each task as a ``TaskSpec`` (the same kinds), each contact as a
``ContactSpec`` (its frame's parent joint and placement, exported by
:func:`wbc._compiled.export_contact`), each limit as a ``TorqueLimitSpec``
(:class:`~wbc.TorqueLimit`: its bounds), a ``JointRangeLimitSpec``
(:class:`~wbc.JointRangeLimit`: its joints, ranges, velocity limits and rate) or, for any limit
with ``constant = True``, its ``LimitSpec`` rows (width ``nv`` or ``n_x``), both stages'
:class:`~wbc.SolverSettings`; the answer is a ``wbc._core.ContactSolution``.

Per tick the tasks' parameters and each contact's ``kp``, ``kd`` and reference are read by C++
from the objects (a ``wbc._core.ParameterReader``, as in :mod:`wbc.backends.compiled`), in the
order ``wbc._core.contact_parameter_names()`` declares. Any other limit or task (a user's own
class, a subclass of a built-in one) runs inside the stack through its ``checked_rows``, as in
:mod:`wbc.backends.compiled` (a limit's rows of width ``nv`` or ``n_x``).

The result's ``solve_time_us`` is stage 0's KKT solve and the ProxSuite stages' update and solve;
``iterations`` are the answering stage's (0: stage 0 answered). The unoptimized Python
reference this engine is tested against is ``tests/reference/contact_python.py``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import _compiled
from ..checks import CHANGES
from ..exceptions import CompiledBackendError, InvalidInput, LimitsInfeasible, QPNotConverged
from ..formulation import QPProblem, TaskResiduals
from ..limits.dynamics import JointRangeLimit, TorqueLimit
from ..solver import SolveStatus
from ..state import real_arrays
from .base import Backend
from .compiled import (
    limit_spec,
    parameter_reader,
    parameter_source,
    python_items,
    raise_refused,
    task_specs,
)
from .contact_base import (
    ACTIVE_TOLERANCE,
    PIVOT_RATIO_MIN,
    ContactQPResult,
    ContactStackConfig,
    first_stage_settings,
    infeasible_what,
    retry_settings,
)

_core = _compiled._core

COMPILED_LIMITS = (TorqueLimit, JointRangeLimit)
"""The limit classes (exactly) whose varying rows the contact stack computes; any limit with
``constant = True`` goes over as its rows."""

CONTACT_PARAMETERS = ("kp", "kd", "has_reference", "reference")
"""The per-tick parameters of a contact as :func:`contact_gather` gathers them (checked against
``wbc._core.contact_parameter_names()`` at build): "reference" stands for one value per axis
of the contact's ``reference_axes``."""


def contact_gather(c) -> tuple:
    """A contact's :data:`CONTACT_PARAMETERS` (its reference may be None: where it is now)."""
    ref = c.reference
    if ref is None:
        return (c.kp, c.kd, 0.0, *(0.0 for _ in c.reference_axes))
    return (c.kp, c.kd, 1.0, *(float(r) for r in ref))


def contact_source(c):
    """The C++ reader's source of a contact: its gains' fields, its reference (None or a point)."""
    n = len(c.reference_axes)
    return _core.ParameterSource(
        obj=c,
        fields=["_kp", "_kd"],
        point="reference",
        point_dim=n,
        gather=contact_gather,
        count=3 + n,
    )


_SOLVED, _LEAST_SQUARES = SolveStatus.SOLVED, SolveStatus.LEAST_SQUARES
_NOT_CONVERGED = SolveStatus.NOT_CONVERGED


def _settings(settings):
    # every field of the one Python definition (a field C++ lacks fails here)
    return _core.SolverSettings(**dataclasses.asdict(settings))


class ContactCompiledBackend(Backend):
    """The contact stack built once as a ``wbc._core.ContactStack``, then one call a tick.

    Built at construction (the Python backend's errors, e.g. an unknown joint or contact, come
    at the same time). With it, :meth:`solve` does not update the controller's Python state
    (the terms are computed in C++), and the model and the limits' bounds are copied into C++
    at construction: edit them before building the controller, not after (the tasks' and the
    contacts' parameters are read at every solve).
    """

    name = "compiled"

    def __init__(self, config: ContactStackConfig, model_spec):
        self.config = config
        self.model = config.model
        self.state = state = config.state
        self.layout = config.layout
        self.limits = list(config.limits)
        self._contacts = state.contacts
        self._nv = self.model.nv
        self._ranges = self.layout.ranges
        self._limit_names = [limit.name for limit in self.limits]
        self._what = infeasible_what(self.limits, self._contacts)
        self._updated = False  # the C++ state was updated once (prepare or solve)
        self._model_spec = model_spec
        self.on_build: list = []  # called with each rebuilt stack (the strict levels' setup)
        self._stack = self._build(model_spec)
        sources = [parameter_source(task, get) for get, task in self._getters]
        sources += [contact_source(c) for c in self._contacts]
        self._reader = parameter_reader(sources, self._params())

    def _build(self, model_spec):
        state, model, layout = self.state, self.model, self.layout
        specs, self._getters = task_specs(layout, state, model)
        declared = tuple(_core.contact_parameter_names())
        if declared != CONTACT_PARAMETERS:  # a build of another engine
            raise CompiledBackendError("build of wbc._core", f"contact {declared}")
        limits = []
        for limit in self.limits:
            if type(limit) is TorqueLimit:
                bound = limit.bound_for(state)
                limits.append(_core.TorqueLimitSpec(bound=np.asarray(bound, dtype=float)))
            elif type(limit) is JointRangeLimit:
                iq, iv, lo, hi, vmax = limit.barrier_terms(state)
                limits.append(
                    _core.JointRangeLimitSpec(
                        qidx=[int(i) for i in iq],
                        vidx=[int(i) for i in iv],
                        lower=np.asarray(lo, dtype=float),
                        upper=np.asarray(hi, dtype=float),
                        vmax=np.asarray(vmax, dtype=float),
                        rate=limit.rate,
                    )
                )
            else:  # constant rows, or a user's limit: its rows from Python at each tick
                widths = (self._nv, state.n_x)
                limits.append(limit_spec(limit, state, widths))
        settings = self.config.settings
        relaxed = settings  # both stages: the contact QP's settings (contact_settings)
        stack = _core.ContactStack(
            model=model_spec,
            tasks=specs,
            n_eq=layout.n_eq,
            n_var=layout.n_var,
            damping=self.config.damping,
            contacts=[_compiled.export_contact(model, c) for c in self._contacts],
            unactuated=[int(i) for i in state.unactuated_rows],
            force_regularization=self.config.force_regularization,
            hard_weight=self.config.hard_weight,
            settings=_settings(first_stage_settings(settings)),
            retry_settings=_settings(retry_settings(settings)),
            relaxed_settings=_settings(relaxed),
            limits=limits,
            active_tolerance=ACTIVE_TOLERANCE,
            statuses={member.name: member for member in SolveStatus},
            limit_names=self._limit_names,
            contact_names=[c.name for c in self._contacts],
            pivot_ratio_min=PIVOT_RATIO_MIN,
        )
        varying = [limit for limit in self.limits if type(limit) not in COMPILED_LIMITS]
        if python_items(layout, varying):  # the Python state their rows(state) read, per update
            stack.on_update = state.update
        self._revisions = self._limit_revisions()
        self._changes = CHANGES[0]
        return stack

    def _limit_revisions(self) -> tuple[int, ...]:
        return tuple(limit.revision for limit in self.limits)

    def _follow_limits(self) -> None:
        """Rebuild the stack where a limit's parameter was set since (:attr:`Limit.revision`).

        At each solve and prepare (a parameter set between a prepare and its
        :meth:`solve_prepared` is followed from the next prepare).

        The limits' bounds go into C++ when the stack is built; a ``scale``, ``mu`` or CoP
        bound set afterwards was ignored, silently. The rebuilt stack starts cold (no warm
        start), and its state is updated at the next solve or prepare.
        """
        if CHANGES[0] == self._changes:  # nothing checked was set anywhere since
            return
        self._changes = CHANGES[0]
        if self._limit_revisions() == self._revisions:
            return
        self._stack = self._build(self._model_spec)
        self._updated = False
        for hook in self.on_build:
            hook(self._stack)

    @property
    def problem(self) -> QPProblem | None:
        """The first stage's QP of the last solve, copied out of C++ (None before the first)."""
        return None if not self._solved else QPProblem(**self._stack.problem())

    _solved = False

    def _params(self) -> list[float]:
        """The tasks' and the contacts' parameters as Python gathers them (what C++ reads)."""
        out: list[float] = []
        for get, task in self._getters:
            out += get(task)
        for c in self._contacts:
            out += contact_gather(c)
        return out

    def _take_references(self) -> None:
        """Contacts with gains and no reference: where they are (ContactState's first update)."""
        for k, c in enumerate(self._contacts):
            if c.reference is None and (c.kp or c.kd):
                c.set_reference(self._stack.contact_position(k))

    def _raise_if_limits_have_a_point(self, solver_status: str, iterations: int) -> None:
        """Raise :class:`QPNotConverged` if the limits, dynamics and contacts have a point.

        The last solve's, found by an independent solver (HiGHS's LP, zero objective) and
        checked row by row. Asked only when ProxSuite stopped at its iteration limit in every
        stage, where both limits that cannot be met and a QP ProxSuite cannot resolve end: a
        task asking for an extreme value (a COM acceleration of 1e12 beside torque limits,
        whose gradient no absolute tolerance resolves) was reported as limits that cannot be
        met.
        """
        from scipy.optimize import linprog

        p = self._stack.problem()
        A, b = p["A"][self.layout.n_eq :], p["b"][self.layout.n_eq :]  # dynamics, contacts
        C, lo, up = p["C"], p["l"], p["u"]
        ub, lb = np.isfinite(up), np.isfinite(lo)
        rows = np.vstack((C[ub], -C[lb])) if C is not None else None
        found = linprog(
            np.zeros(A.shape[1]),
            A_ub=rows,
            b_ub=None if rows is None else np.concatenate((up[ub], -lo[lb])),
            A_eq=A,
            b_eq=b,
            bounds=(None, None),
            method="highs",
        )
        if found.status != 0:
            return
        x, tol = found.x, 1e-6
        if np.any(np.abs(A @ x - b) > tol * np.maximum(1.0, np.abs(b))):
            return
        if C is not None and (
            np.any((C @ x < lo - tol * np.maximum(1.0, np.abs(lo))) & lb)
            or np.any((C @ x > up + tol * np.maximum(1.0, np.abs(up))) & ub)
        ):
            return
        hard = np.abs(p["b"][: self.layout.n_eq])
        ask = max(hard.max(initial=0.0), np.abs(p["g"]).max(initial=0.0))
        raise QPNotConverged(
            solver_status,
            {},
            f"after {iterations} iterations, and not for the limits: they, the dynamics and "
            f"the contacts have a common point (HiGHS found one); the largest target or "
            f"gradient the tasks ask is {ask:.3g}",
        )

    def _refused(self, q, v) -> None:
        """The compiled side refused a call: raise the project's error for what it refused."""
        raise_refused(self.model, q, v, self._getters)
        for c in self._contacts:
            for label in ("kp", "kd"):
                value = getattr(c, label)
                if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
                    raise InvalidInput(f"contact {c.name!r} {label}", value, "a number")

    def _result(self, sol) -> ContactQPResult:
        x, tau, residual, status, solver_status, iterations, us, _, violation, dyn, *rest = sol
        if status is not _SOLVED and status is not _LEAST_SQUARES:  # SolveStatus members
            if status is _NOT_CONVERGED:
                self._raise_if_limits_have_a_point(solver_status, iterations)
            raise LimitsInfeasible(self._what, solver_status)
        qdd, forces, active, toe_torque, com, vcom = rest
        residuals = TaskResiduals(residual, self._ranges)
        return ContactQPResult(
            qdd,
            tau,
            toe_torque,
            residuals,
            status,
            iterations,
            us,
            x,
            forces,
            active,
            violation,
            dyn,
            com,
            vcom,
            answered_by=solver_status,
        )

    def solve(self, q: np.ndarray, v: np.ndarray) -> ContactQPResult:
        """Update the C++ terms at ``(q, v)`` and solve, in one call."""
        self._follow_limits()
        try:
            sol = self._stack.solve(*real_arrays(q, v), self._reader)
        except (ValueError, TypeError):
            self._refused(q, v)
            raise
        self._updated = self._solved = True
        if self._reader.pending:  # a contact with gains and no reference: where it is now
            self._take_references()
        return self._result(sol)

    def solve_state(self, state) -> ContactQPResult:
        """Solve at the controller's own state's ``(q, v)`` (the terms recomputed in C++)."""
        if state is not self.state:
            raise InvalidInput("state", type(state).__name__, "the controller's own state")
        return self.solve(state.q, state.v)

    def prepare(self, q: np.ndarray, v: np.ndarray):
        """Update the C++ terms; return (COM, COM velocity, momentum) as tuples of floats."""
        self._follow_limits()
        try:
            out = self._stack.update(*real_arrays(q, v))
        except (ValueError, TypeError):
            self._refused(q, v)
            raise
        self._updated = True
        for c in self._contacts:
            if c.reference is None and (c.kp or c.kd):
                self._take_references()
                break
        return out

    def solve_prepared(self) -> ContactQPResult:
        """Solve at the state of the last :meth:`prepare` (the Python state's before one)."""
        if not self._updated:
            self.prepare(self.state.q, self.state.v)
        try:
            sol = self._stack.solve_current(self._reader)
        except (ValueError, TypeError):
            self._refused(self.state.q, self.state.v)
            raise
        self._solved = True
        return self._result(sol)

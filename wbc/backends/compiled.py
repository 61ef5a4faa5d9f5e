"""The engine's face for a task stack: the tick in C++ (``wbc._core.Stack``), one call a solve.

The seam with the C++ side is typed: the model goes over as a ``ModelSpec``, each task as a
``TaskSpec`` of a ``TaskKind`` (:func:`compiled_kind`: the task classes the C++ side computes
rows for, by their declared ``engine_kind``; any task with ``constant = True`` goes over as its
constant rows), the solver settings as the one :class:`~wbc.solver.SolverSettings`, the layout as
:class:`~wbc.formulation.StackLayout`'s row counts. At each tick the tasks' current parameters
are those ``wbc._core.parameter_names(kind)`` declares, in its order: C++ reads them straight
from the tasks' fields (a ``wbc._core.ParameterReader``, :func:`parameter_reader`), where
anything unexpected takes the task's Python gather (which checks and names a bad value), and the
answer comes back as a ``wbc._core.Solution`` whose ``status`` is a
:class:`~wbc.solver.SolveStatus` member (the stack is given the members by name).

A task of another class (a user's own, a subclass of a built-in one) goes over as a
``TaskKind.PYTHON`` spec whose callable is its :meth:`~wbc.Task.checked_rows`, and a limit whose
rows vary as a ``LimitSpec`` with such a callable (:meth:`~wbc.Limit.checked_rows`; constant
limits go over once, as rows): the engine calls them at each tick, inside the stack, after it
has updated the controller's Python state at the tick's ``(q, v)`` (the stack's
``on_update``, set only where such a task or limit exists). That is the extension point: no
second implementation of the stack runs it.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import operator
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from .. import _compiled
from ..checks import CHANGES
from ..exceptions import CompiledBackendError, InvalidInput
from ..formulation import QPProblem, StackLayout, TaskResiduals
from ..solver import SolveStatus
from ..state import RobotState, real_arrays
from .base import Backend, QPResult, StackConfig, check_model, raise_for_status

if TYPE_CHECKING:  # the casts below name the built-in classes; the engine imports none of them
    from ..tasks.com import ComTask
    from ..tasks.frame import FrameTask
    from ..tasks.joint import JointTask
    from ..tasks.momentum import AngularMomentumTask
    from ..tasks.posture import PostureTask
    from ..tasks.zmp import ZmpTask

# the engine (no stubs: its attributes are untyped); None where it did not import, and then
# nothing here is called (the backend is chosen only when compiled_available())
_core: Any = _compiled._core


def compiled_kind(cls: type):
    """The ``wbc._core.TaskKind`` of a task class whose rows the engine computes, or None.

    The class's own ``engine_kind`` (:attr:`wbc.Task.engine_kind`), not an inherited one: a
    subclass of a built-in may change its rows, so it goes over as ``TaskKind.PYTHON``.
    """
    name = cls.__dict__.get("engine_kind")
    return None if name is None or _core is None else getattr(_core.TaskKind, name)


def built_in_kind(task):
    """The kind of the built-in class ``task``'s class derives from (``super().rows()``)."""
    return next(k for c in type(task).__mro__ if (k := compiled_kind(c)) is not None)


_SOLVED, _LEAST_SQUARES = SolveStatus.SOLVED, SolveStatus.LEAST_SQUARES


def python_items(layout: StackLayout, limits=None) -> bool:
    """Whether a task or a limit of the stack has its rows from Python (a user's subclass).

    The engine then updates the Python state at each tick, for their ``rows(state)``.
    """
    limits = layout.limits if limits is None else limits
    return any(task_kind(item.task) == _core.TaskKind.PYTHON for item in layout.items) or any(
        not limit.constant and limit.reads_state for limit in limits
    )


def task_kind(task):
    """The ``wbc._core.TaskKind`` of a task: CONSTANT, a built-in's, else PYTHON."""
    if task.constant:
        return _core.TaskKind.CONSTANT
    kind = compiled_kind(type(task))
    return _core.TaskKind.PYTHON if kind is None else kind


def limit_spec(limit, state, widths: tuple[int, ...]):
    """A limit's ``wbc._core.LimitSpec``: its rows now, and a varying limit's callable.

    The engine takes a varying limit's rows from that callable at each tick
    (:meth:`~wbc.limits.Limit.checked_rows`).
    """
    C, lo, up = limit.checked_rows(state, widths)
    fn = None if limit.constant else functools.partial(limit.checked_rows, state, (C.shape[1],))
    return _core.LimitSpec(C=C, l=lo, u=up, fn=fn)


def _gather(kind, task):
    """A function of the task that returns its per-tick parameters as one flat tuple."""
    params = _core.parameter_names(kind)
    names = [p.name for p in params]
    per_row = [p.per_row or p.count != 1 for p in params]  # the vectors
    if not names:
        return None
    get = operator.attrgetter(*names) if len(names) > 1 else (lambda t: (getattr(t, names[0]),))
    if not any(per_row):
        return get
    if per_row[-1] and not any(per_row[:-1]):  # the posture's case: (kp, kd, *values)
        last = names[-1]
        if len(names) == 1:
            return lambda t: tuple(getattr(t, last))
        if len(names) == 2:
            first = names[0]
            return lambda t: (getattr(t, first), *getattr(t, last))
        head = operator.attrgetter(*names[:-1])
        return lambda t: (*head(t), *getattr(t, last))
    k = per_row.index(True)
    if k and all(per_row[k:]):  # numbers, then vectors: a COM's (kp, kd, *a, *p, *v), a joint's
        first = operator.attrgetter(*names[:k]) if k > 1 else (lambda t: (getattr(t, names[0]),))
        array = getattr(type(task), "engine_array", None)
        declared = getattr(type(task), "engine_fields", ())
        if array is not None and [f.lstrip("_") for f in declared] == names[:k]:
            # the vectors are the class's one array (its properties are views of it): read
            # it once, as the engine's fast read does
            size = len(getattr(task, array))
            fields = operator.attrgetter(*declared)
            first = fields if k > 1 else (lambda t: (fields(t),))

            def fields_then_array(t):
                values = getattr(t, array)
                if type(values) is not np.ndarray or values.shape != (size,):
                    raise InvalidInput(
                        f"{array.lstrip('_')} of task {t.name!r}",
                        values,
                        f"a float64 array of {size}",
                    )
                return (*first(t), *values.tolist())

            return fields_then_array
        rest = operator.attrgetter(*names[k:])
        return lambda t: (*first(t), *itertools.chain.from_iterable(rest(t)))

    def flat(t):
        out = []
        for value, vector in zip(get(t), per_row, strict=True):
            out.extend(value) if vector else out.append(value)
        return out

    return flat


def parameter_source(task, gather):
    """A ``wbc._core.ParameterSource`` for a built-in task: its declared fields, else ``gather``.

    The fields are the class's ``engine_fields`` (the floats its checked setters store), which
    the C++ reader takes directly; a posture's reference values follow, read from its
    ``reference`` dict by joint name, a frame's and a momentum task's from their float64 array
    (``engine_array``).
    """
    fields = type(task).engine_fields
    extra = {}
    count = len(fields)
    array_name = type(task).engine_array
    if compiled_kind(type(task)) == _core.TaskKind.POSTURE:
        extra = {"mapping": "reference", "keys": list(task.joints)}
        count += len(task.joints)
    elif array_name is not None:
        array = getattr(task, array_name)
        extra = {"array": array_name, "array_dim": len(array)}
        count += len(array)
    return _core.ParameterSource(obj=task, fields=list(fields), gather=gather, count=count, **extra)


def parameter_reader(sources, expected: list[float]):
    """A ``wbc._core.ParameterReader`` of the sources, checked once against ``expected``.

    ``expected`` is the Python gather's values now: a field renamed on one side fails here, not
    in a run.
    """
    reader = _core.ParameterReader(sources)
    if not np.array_equal(reader.read(), np.asarray(expected, dtype=float), equal_nan=True):
        raise CompiledBackendError("build of wbc._core", "a parameter reader unlike Python's")
    return reader


def task_specs(layout: StackLayout, state: RobotState, model, kind_of=None) -> tuple[list, list]:
    """The layout's tasks as ``wbc._core.TaskSpec`` and their per-tick parameter getters.

    Constant rows are read from the state once; the getters are (gather, task) pairs of the
    tasks with per-tick parameters, in layout order. ``kind_of(task)``: the task's kind
    (default :func:`task_kind`).
    """
    specs, getters = [], []
    for item in layout.items:
        task = item.task
        kind = (kind_of or task_kind)(task)
        extra: dict[str, Any] = {}
        # a built-in kind is that of the task's class or of a class it derives from
        # (task_kind, rows.py's built_in_kind): the casts name that class
        if kind == _core.TaskKind.COM:
            extra["axes"] = list(cast("ComTask", task).axes)
        elif kind == _core.TaskKind.ZMP:
            extra["axis"] = "xy".index(cast("ZmpTask", task).axis)
        elif kind in (_core.TaskKind.POSTURE, _core.TaskKind.JOINT):
            joints = cast("PostureTask | JointTask", task).joints
            extra["vidx"] = [state.velocity_index(j) for j in joints]
            extra["qidx"] = [model.joints[model.getJointId(j)].idx_q for j in joints]
        elif kind == _core.TaskKind.FRAME:
            frame_task = cast("FrameTask", task)
            frame_task.bind(state)
            joint, placement = _compiled.export_frame(model, frame_task.frame)
            modes = {"pose": 0, "position": 1, "orientation": 2}
            extra.update(
                joint=joint,
                placement=placement,
                mode=modes[frame_task.mode],
                axes=list(frame_task.axes),
            )
        elif kind == _core.TaskKind.MOMENTUM:
            extra["axes"] = list(cast("AngularMomentumTask", task).axes)
        elif kind == _core.TaskKind.PYTHON:  # its rows at each tick, from its rows(state)
            extra["fn"] = functools.partial(task.checked_rows, state, model.nv)
        if kind in (_core.TaskKind.POSTURE, _core.TaskKind.JOINT):  # the joints' selection rows
            A = np.zeros((task.dim, model.nv))
            A[np.arange(task.dim), extra["vidx"]] = 1.0
            extra["A"] = A
        elif task.constant_matrix or task.constant:
            rows = task.checked_rows(state, model.nv)
            extra["A"] = np.asarray(rows.A, dtype=float)
            if task.constant:
                extra["b"] = np.asarray(rows.b, dtype=float)
        specs.append(
            _core.TaskSpec(
                kind=kind,
                dim=task.dim,
                weight=item.weight,
                constant_matrix=bool(task.constant_matrix),
                constant=bool(task.constant),
                **extra,
            )
        )
        get = _gather(kind, task)
        if get is not None:
            getters.append((get, task))
    return specs, getters


def raise_refused(model, q, v, getters) -> None:
    """The compiled side refused a call: raise the project's error for what it refused.

    Only on that error path: (q, v) as the Python state checks them, then each task's
    parameters (an attribute set to something other than a finite number).

    Raises:
        InvalidInput: naming the bad state or task parameter.
    """
    check = RobotState(model)
    try:
        check.update(q, v)
    except InvalidInput as exc:
        raise exc from None
    for get, task in getters:
        for value in get(task):
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
                raise InvalidInput(f"a parameter of task {task.name!r}", value, "a number")


class CompiledBackend(Backend):
    """The stack built once as a ``wbc._core.Stack`` at the first solve, then one call a tick.

    With it, :meth:`solve` does not update the controller's Python state (the terms are
    computed in C++), and the model is copied into C++ at construction: edit the model (masses,
    gravity, armature) before building the controller, not after.
    """

    name = "compiled"

    def __init__(self, config: StackConfig, model_spec):
        self.config = config
        self.model = config.model
        self.state = config.state
        self.layout = config.layout
        self._model_spec = model_spec
        self._stack: Any = None  # the engine's wbc._core.Stack (untyped), built at the first solve
        self._getters: list = []
        self._reader = None  # the tasks' parameters, read by C++ (built with the stack)

    def _build(self):
        specs, self._getters = task_specs(self.layout, self.state, self.model)
        sources = [parameter_source(task, get) for get, task in self._getters]
        self._reader = parameter_reader(sources, self._params())
        layout = self.layout
        state = self.state
        limits = [limit_spec(limit, state, (self.model.nv,)) for limit in layout.limits]
        stack = _core.Stack(
            model=self._model_spec,
            tasks=specs,
            n_eq=layout.n_eq,
            n_var=layout.n_var,
            damping=self.config.damping,
            # every field of the one Python definition (a field C++ lacks fails here)
            settings=_core.SolverSettings(**dataclasses.asdict(self.config.settings)),
            limits=limits,
            statuses={member.name: member for member in SolveStatus},
        )
        if python_items(layout):  # the Python state their rows(state) read, at each update
            stack.on_update = state.update
        self._stack = stack
        self._revisions = self._limit_revisions()
        self._changes = CHANGES[0]
        return stack

    def _limit_revisions(self) -> tuple[int, ...]:
        return tuple(limit.revision for limit in self.layout.limits)

    def _current(self):
        """The stack, built (again, where a limit's parameter was set since it was built)."""
        if self._stack is None:
            return self._build()
        if CHANGES[0] != self._changes:  # something checked was set: a limit of this stack?
            self._changes = CHANGES[0]
            if self._limit_revisions() != self._revisions:
                return self._build()
        return self._stack

    @property
    def problem(self) -> QPProblem | None:
        """The QP of the last solve, copied out of C++ (None before the first)."""
        return None if self._stack is None else QPProblem(**self._stack.problem())

    def _params(self) -> list[float]:
        """The varying task parameters as Python gathers them (what the C++ reader reads)."""
        out: list[float] = []
        for get, task in self._getters:
            out += get(task)
        return out

    def _result(self, sol) -> QPResult:
        status = sol.status  # a SolveStatus member (the stack was given them by name)
        residuals = TaskResiduals(sol.residual, self.layout.ranges)
        if status is not _SOLVED and status is not _LEAST_SQUARES:
            raise_for_status(status, sol.solver_status, sol.iterations, residuals)
        tau = sol.tau
        return QPResult(sol.x, tau, float(tau[0]), residuals, status, sol.iterations, sol.solve_us)

    def _refused(self, q, v) -> None:
        """The compiled side refused a call: raise the project's error (:func:`raise_refused`)."""
        raise_refused(self.model, q, v, self._getters)

    def solve(self, q: np.ndarray, v: np.ndarray) -> QPResult:
        """Update the C++ terms at ``(q, v)`` and solve, in one call."""
        stack = self._current()
        try:
            sol = stack.solve(*real_arrays(q, v), self._reader)
        except (ValueError, TypeError):
            self._refused(q, v)
            raise
        return self._result(sol)

    def solve_state(self, state: RobotState) -> QPResult:
        """Solve at the state's ``(q, v)`` (the terms are recomputed in C++)."""
        check_model(state, self.model)
        return self.solve(state.q, state.v)

    def prepare(self, q: np.ndarray, v: np.ndarray):
        """Update the C++ terms; return (COM, COM velocity, momentum) as tuples of floats."""
        stack = self._current()
        try:
            return stack.update(*real_arrays(q, v))
        except (ValueError, TypeError):
            self._refused(q, v)
            raise

    def solve_prepared(self) -> QPResult:
        """Solve at the state of the last :meth:`prepare` (neutral before one, as Python)."""
        if self._stack is None:
            self.prepare(self.state.q, self.state.v)
        try:
            sol = self._stack.solve_current(self._reader)
        except (ValueError, TypeError):
            self._refused(self.state.q, self.state.v)
            raise
        return self._result(sol)

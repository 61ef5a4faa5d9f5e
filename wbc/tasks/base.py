"""Common base of the tasks: each is one linear equation ``A q̈ = b`` in the accelerations."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar, NamedTuple

import numpy as np

from ..exceptions import InvalidInput
from ..state import RobotState


class TaskRows(NamedTuple):
    """The rows of a task: ``A q̈ = b`` with ``A`` of shape (k, nv) and ``b`` of shape (k,)."""

    A: np.ndarray
    b: np.ndarray


class Task(ABC):
    """A task: from a :class:`~wbc.state.RobotState`, the rows ``A q̈ = b``.

    Attributes:
        name: a label used in results (residuals per task).
        dim: number of rows.
        constant_matrix: True when ``A`` depends on the model only, never on the state (the QP
            controller then adds its ``A^T A`` to the Hessian once, not at every solve).
        constant: True when ``A`` and ``b`` both depend on the model only.
        engine_kind: the name of the ``wbc._core.TaskKind`` whose rows the engine computes for
            this class exactly (a built-in's); None: the engine calls :meth:`checked_rows`.
        engine_fields: a built-in's instance fields that hold its engine parameters
            (``wbc._core.parameter_names(kind)``) in order, which the engine reads directly.
        engine_array: the float64 array field that holds the rest of them, if any (a
            posture's reference values follow its fields, read from ``reference`` by joint).
    """

    name: str
    dim: int
    constant_matrix: bool = False
    constant: bool = False
    engine_kind: ClassVar[str | None] = None
    engine_fields: ClassVar[tuple[str, ...]] = ()
    engine_array: ClassVar[str | None] = None

    @abstractmethod
    def rows(self, state: RobotState) -> TaskRows:
        """Return the task's rows at the state's current ``(q, v)``."""

    def checked_rows(self, state: RobotState, nv: int) -> TaskRows:
        """:meth:`rows` as the engine takes them: float arrays ``A`` (dim, nv), ``b`` (dim,).

        The engine calls this at each tick for a task whose rows it does not compute itself
        (a user's subclass): the extension point. A subclass overrides :meth:`rows`, not this.

        Raises:
            InvalidInput: rows of another shape, or not finite, naming the task.
        """
        A, b = self.rows(state)
        A = np.ascontiguousarray(A, dtype=float)
        b = np.ascontiguousarray(b, dtype=float)
        if A.shape != (self.dim, nv) or b.shape != (self.dim,):
            raise InvalidInput(
                f"task {self.name!r} rows",
                (A.shape, b.shape),
                f"A ({self.dim}, {nv}), b ({self.dim},)",
            )
        if not (np.isfinite(A).all() and np.isfinite(b).all()):
            raise InvalidInput(f"task {self.name!r} rows", "non-finite values", "finite A and b")
        return TaskRows(A, b)

    def write_rows(self, state: RobotState, A_out: np.ndarray, b_out: np.ndarray) -> None:
        """Write the rows into ``A_out`` (dim, nv) and ``b_out`` (dim,) (the QP's buffers).

        The same numbers as :meth:`rows`; tasks override it to skip temporary arrays.
        """
        A, b = self.rows(state)
        A_out[:] = A
        b_out[:] = b

    def residual(self, state: RobotState, qdd: np.ndarray) -> np.ndarray:
        """Return ``A q̈ - b`` at the state (zero when the task is met)."""
        A, b = self.rows(state)
        return A @ qdd - b

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, dim={self.dim})"

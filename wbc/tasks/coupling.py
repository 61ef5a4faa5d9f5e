"""Posture couplings (Eq. 9 and 15): joint accelerations tied in fixed ratios."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..checks import real
from ..exceptions import InvalidInput
from ..state import RobotState
from .base import Task, TaskRows


class CouplingTask(Task):
    """Rows ``q̈_follower - ratio q̈_leader = 0``, one per (follower, leader, ratio).

    Eq. 9: ``γ̈ = c1 β̈``, ``δ̈ = c2 β̈`` (:meth:`eq9`); Eq. 15: ``γ̈ = C1 β̈`` (:meth:`eq15`).
    The paper substitutes them into the closed forms; the QP uses them as a regularization.
    The rows are constant (they depend on the model's joint indices only).
    """

    constant_matrix = True
    constant = True

    def __init__(self, couplings: Sequence[tuple[str, str, float]], name: str = "coupling"):
        expected = "a list of (follower, leader, ratio), at least one"
        if isinstance(couplings, str | bytes) or not isinstance(couplings, Sequence):
            raise InvalidInput("couplings", couplings, expected)
        if len(couplings) == 0:
            raise InvalidInput("couplings", couplings, expected)
        self.couplings = []
        for item in couplings:
            if isinstance(item, str) or not isinstance(item, Sequence) or len(item) != 3:
                raise InvalidInput("coupling", item, "(follower, leader, ratio)")
            f, lead, r = item
            if not isinstance(f, str) or not isinstance(lead, str) or f == lead:
                raise InvalidInput("coupling", item, "two different joint names and a ratio")
            self.couplings.append((f, lead, real(f"ratio {f}/{lead}", r)))
        self.name = name
        self.dim = len(self.couplings)
        self._cache: tuple[int, np.ndarray, np.ndarray] | None = None

    @classmethod
    def eq9(cls, c1: float, c2: float) -> CouplingTask:
        """Eq. 9: ``γ̈ = c1 β̈`` (knee on ankle) and ``δ̈ = c2 β̈`` (hip on ankle)."""
        return cls([("knee", "ankle", c1), ("hip", "ankle", c2)], name="coupling_eq9")

    @classmethod
    def eq15(cls, C1: float) -> CouplingTask:
        """Eq. 15: ``γ̈ = C1 β̈`` (knee on ankle)."""
        return cls([("knee", "ankle", C1)], name="coupling_eq15")

    def rows(self, state: RobotState) -> TaskRows:
        """Return the constant coupling rows (built once per model)."""
        key = id(state.model)
        if self._cache is None or self._cache[0] != key:
            A = np.zeros((self.dim, state.model.nv))
            for k, (follower, leader, ratio) in enumerate(self.couplings):
                A[k, state.velocity_index(follower)] = 1.0
                A[k, state.velocity_index(leader)] = -ratio
            self._cache = (key, A, np.zeros(self.dim))
        return TaskRows(self._cache[1], self._cache[2])

"""Joint posture task: PD towards a posture (flight, landing, regularization)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..exceptions import InvalidInput
from ..state import RobotState
from .base import Task, TaskRows


class PostureTask(Task):
    """``q̈_j = kp (q_ref,j - q_j) - kd q̇_j`` for each named 1-DoF joint j.

    Args:
        reference: joint name -> reference angle [rad].
        kp [1/s^2], kd [1/s]: gains, >= 0.
    """

    constant_matrix = True

    def __init__(
        self,
        reference: Mapping[str, float],
        kp: float = 0.0,
        kd: float = 0.0,
        name: str = "posture",
    ):
        if not reference:
            raise InvalidInput("reference", reference, "at least one joint name -> angle")
        for label, value in (("kp", kp), ("kd", kd)):
            if not np.isfinite(value) or value < 0.0:
                raise InvalidInput(label, value, "a finite gain >= 0")
        for joint, value in reference.items():
            if not np.isfinite(value):
                raise InvalidInput(f"reference[{joint!r}]", value, "a finite angle [rad]")
        self.reference = {k: float(v) for k, v in reference.items()}
        self.kp = float(kp)
        self.kd = float(kd)
        self.name = name
        self.dim = len(self.reference)
        self._cache: tuple | None = None
        self._ref: tuple | None = None  # (reference values, as an array)

    def rows(self, state: RobotState) -> TaskRows:
        """Return selection rows and the PD acceleration."""
        key = id(state.model)
        if self._cache is None or self._cache[0] != key:
            idx = np.array([state.velocity_index(j) for j in self.reference])
            A = np.zeros((self.dim, state.model.nv))
            A[np.arange(self.dim), idx] = 1.0
            model = state.model
            qidx = np.array([model.joints[model.getJointId(j)].idx_q for j in self.reference])
            # consecutive indices (the usual case) as slices: views instead of gathers
            self._cache = (key, A, _as_slice(idx), _as_slice(qidx))
        _, A, idx, qidx = self._cache
        values = tuple(self.reference.values())
        if self._ref is None or self._ref[0] != values:
            self._ref = (values, np.array(values))
        b = self.kp * (self._ref[1] - state.q[qidx])
        b -= self.kd * state.v[idx]
        return TaskRows(A, b)


def _as_slice(idx: np.ndarray) -> slice | np.ndarray:
    """``idx`` as a slice where it is a run of consecutive indices, else unchanged."""
    first = int(idx[0])
    if np.array_equal(idx, np.arange(first, first + len(idx))):
        return slice(first, first + len(idx))
    return idx

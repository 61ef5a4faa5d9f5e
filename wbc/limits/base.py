"""Common base of the limits: each is inequality rows ``l <= C q̈ <= u`` at a state."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

from ..state import RobotState


class LimitRows(NamedTuple):
    """The rows of a limit: ``l <= C q̈ <= u``, ``C`` of shape (k, nv), ``l`` and ``u`` (k,)."""

    C: np.ndarray
    l: np.ndarray  # noqa: E741 (the QP literature's name)
    u: np.ndarray


class Limit(ABC):
    """A limit: from a :class:`~wbc.state.RobotState`, the rows ``l <= C q̈ <= u``.

    A stack's limits are hard: the QP's answer satisfies them (to the solver's tolerance) or
    the solve fails. ``-inf`` and ``inf`` in ``l`` or ``u`` leave a side open.

    Attributes:
        name: a label used in results.
        dim: number of rows.
        constant: True when ``C``, ``l`` and ``u`` depend on the model only, never on the
            state: the QP takes them once (and the compiled backend can run them).
    """

    name: str
    dim: int
    constant: bool = False

    @abstractmethod
    def rows(self, state: RobotState) -> LimitRows:
        """Return the limit's rows at the state's current ``(q, v)``."""

    def write_rows(
        self, state: RobotState, C_out: np.ndarray, l_out: np.ndarray, u_out: np.ndarray
    ) -> None:
        """Write the rows into the QP's buffers (the same numbers as :meth:`rows`)."""
        C, lo, up = self.rows(state)
        C_out[:] = C
        l_out[:] = lo
        u_out[:] = up

    def violation(self, state: RobotState, qdd: np.ndarray) -> float:
        """Largest amount by which ``q̈`` leaves the rows' bounds (0 when within)."""
        C, lo, up = self.rows(state)
        y = C @ qdd
        return float(max(0.0, np.max(lo - y, initial=0.0), np.max(y - up, initial=0.0)))

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, dim={self.dim})"

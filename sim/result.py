"""A simulated (or read back) jump: its trajectory rows and its summary."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .schema import Phase, Status


@dataclass
class JumpResult:
    """A simulated jump: the trajectory (rows in :data:`~sim.schema.COLUMNS`) and its summary.

    ``summary`` is the ``summary.json`` dict.
    """

    columns: list[str]
    rows: list[list]
    summary: dict = field(default_factory=dict)

    @property
    def status(self) -> Status:
        """``landed``, ``fallen`` or ``slipped``."""
        return Status(self.summary["status"])

    def column(self, name: str) -> np.ndarray:
        """One column as an array (``phase`` as an array of strings)."""
        i = self.columns.index(name)
        values = [row[i] for row in self.rows]
        return np.array(values, dtype=object if name == "phase" else float)

    def phase_mask(self, *phases: Phase | str) -> np.ndarray:
        """Boolean mask of the rows in the given phases."""
        return np.isin(self.column("phase"), phases)
